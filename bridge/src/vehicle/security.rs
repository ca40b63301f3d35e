//! The security policy: which messages change state, and who may send them
//! (signed frames when a key is configured, else an allow-list of ids).

use mavlink::dialects::common::*;
use mavlink::MessageData;

use super::Vehicle;
use crate::codec::{inc, Decoded, Inbound};

/// Who may send state-changing messages.
#[derive(Clone, Debug)]
pub struct Security {
    /// A signing key is configured: state-changing messages must be signed.
    pub signing: bool,
    /// Without a key: (system, component) ids allowed to change state.
    pub allow: Vec<(u8, u8)>,
}

/// Message ids that change the vehicle's state (security policy applies).
pub fn is_state_changing(msgid: u32) -> bool {
    matches!(
        msgid,
        SET_MODE_DATA::ID
            | PARAM_SET_DATA::ID
            | MISSION_ITEM_DATA::ID
            | MISSION_SET_CURRENT_DATA::ID
            | MISSION_COUNT_DATA::ID
            | MISSION_CLEAR_ALL_DATA::ID
            | MANUAL_CONTROL_DATA::ID
            | RC_CHANNELS_OVERRIDE_DATA::ID
            | MISSION_ITEM_INT_DATA::ID
            | COMMAND_INT_DATA::ID
            | COMMAND_LONG_DATA::ID
            | MANUAL_SETPOINT_DATA::ID
            | SET_ATTITUDE_TARGET_DATA::ID
            | SET_POSITION_TARGET_LOCAL_NED_DATA::ID
            | SET_POSITION_TARGET_GLOBAL_INT_DATA::ID
            | SETUP_SIGNING_DATA::ID
            | SET_GPS_GLOBAL_ORIGIN_DATA::ID
            | SET_HOME_POSITION_DATA::ID
    )
}

impl Vehicle {
    /// The sender may change state.
    pub(super) fn authorized(&self, m: &Inbound) -> bool {
        if self.cfg.security.signing {
            m.signed
        } else {
            self.cfg.security.allow.contains(&(m.sysid, m.compid))
        }
    }

    /// A state-changing message from a sender that may not change state:
    /// counted, logged, and a command to us is answered DENIED.
    pub(super) fn refuse(&mut self, m: &Inbound) {
        let command = match &m.msg {
            Decoded::Msg(b) => match b.as_ref() {
                MavMessage::COMMAND_LONG(c) => Some((c.command as u32 as u16, c.target_system)),
                MavMessage::COMMAND_INT(c) => Some((c.command as u32 as u16, c.target_system)),
                _ => None,
            },
            Decoded::UnknownCommand {
                command,
                target_system,
                ..
            } => Some((*command, *target_system)),
        };
        let signed_needed = self.cfg.security.signing;
        if signed_needed {
            inc(&self.counters.refused_unsigned);
        } else {
            inc(&self.counters.refused_not_allowed);
        }
        self.log(&format!(
            "refused msg {} from {}/{}: {}",
            m.msgid,
            m.sysid,
            m.compid,
            if signed_needed {
                "not signed"
            } else {
                "not in the allow-list"
            }
        ));
        if let Some((cmd, ts)) = command {
            if ts == self.cfg.system_id || ts == 0 {
                self.raw_ack(
                    m.link,
                    cmd,
                    MavResult::MAV_RESULT_DENIED,
                    (m.sysid, m.compid),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    #[test]
    fn refusals_and_rejections_are_counted() {
        let mut v = vehicle();
        // not in the allow-list
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 42),
            Some(MavResult::MAV_RESULT_DENIED)
        );
        assert!(!v.armed);
        assert_eq!(count(&v.counters.refused_not_allowed), 1);
        // OFFBOARD without a set-point stream (PX4: temporarily rejected)
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, OFFBOARD, 255),
            Some(MavResult::MAV_RESULT_TEMPORARILY_REJECTED)
        );
        // a NaN set-point is rejected and does not make the stream live
        v.handle(inbound(position_setpoint([f32::NAN, 0.0, 0.0]), 255));
        assert_eq!(count(&v.counters.rejected_values), 1);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, OFFBOARD, 255),
            Some(MavResult::MAV_RESULT_TEMPORARILY_REJECTED)
        );
    }

    #[test]
    fn state_changing_ids_are_the_named_messages() {
        assert!(is_state_changing(COMMAND_LONG_DATA::ID));
        assert!(is_state_changing(76));
        assert!(!is_state_changing(HEARTBEAT_DATA::ID));
        assert!(!is_state_changing(PARAM_REQUEST_LIST_DATA::ID));
    }
}
