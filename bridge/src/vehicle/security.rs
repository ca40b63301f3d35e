//! The security policy: which messages change state, and who may send them
//! (signed frames when a key is configured, else an allow-list of ids).

use mavlink::dialects::common::*;
use mavlink::{Message, MessageData};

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

/// PX4 answers what is addressed to its own component or to all (0); its mission
/// manager also takes the mission planner's id (`MAV_COMP_ID_MISSIONPLANNER`,
/// 190). A command for a camera or a gimbal of this system is not the
/// autopilot's: a force-disarm sent to component 99 must not stop the rotors.
pub fn for_this_component(msg: &MavMessage) -> bool {
    match msg.target_component_id() {
        None | Some(0) | Some(crate::codec::COMPONENT_ID) => true,
        Some(190) => is_mission_message(msg),
        Some(_) => false,
    }
}

/// The messages of the mission protocol (`mission.rs`).
pub fn is_mission_message(msg: &MavMessage) -> bool {
    use MavMessage as M;
    matches!(
        msg,
        M::MISSION_COUNT(_)
            | M::MISSION_ITEM_INT(_)
            | M::MISSION_ITEM(_)
            | M::MISSION_REQUEST_LIST(_)
            | M::MISSION_REQUEST_INT(_)
            | M::MISSION_REQUEST(_)
            | M::MISSION_CLEAR_ALL(_)
            | M::MISSION_SET_CURRENT(_)
            | M::MISSION_ACK(_)
    )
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
    fn a_command_for_another_component_is_not_the_autopilots() {
        let mut v = vehicle();
        arm_and_take_off(&mut v);
        let force_disarm = |component: u8| {
            inbound(
                MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
                    param1: 0.0,
                    param2: 21196.0,
                    command: MavCmd::MAV_CMD_COMPONENT_ARM_DISARM,
                    target_system: 1,
                    target_component: component,
                    ..Default::default()
                }),
                255,
            )
        };
        // a camera (100) and a gimbal (154) of this system: dropped, counted,
        // not acknowledged, and the rotors keep turning
        for component in [100, 154] {
            v.out.clear();
            v.handle(force_disarm(component));
            assert!(
                v.armed,
                "a force-disarm for component {component} stopped the rotors"
            );
            assert_eq!(
                sent(&v)
                    .filter(|m| matches!(m, MavMessage::COMMAND_ACK(_)))
                    .count(),
                0
            );
        }
        assert_eq!(count(&v.counters.drop_not_for_us), 2);
        // a mission for the mission planner's id is the autopilot's, as in PX4
        let list = MavMessage::MISSION_REQUEST_LIST(MISSION_REQUEST_LIST_DATA {
            target_system: 1,
            target_component: 190,
            ..Default::default()
        });
        assert!(for_this_component(&list));
        // to all components (0) or to the autopilot (1): executed
        v.handle(force_disarm(0));
        assert!(!v.armed);
    }

    #[test]
    fn state_changing_ids_are_the_named_messages() {
        assert!(is_state_changing(COMMAND_LONG_DATA::ID));
        assert!(is_state_changing(76));
        assert!(!is_state_changing(HEARTBEAT_DATA::ID));
        assert!(!is_state_changing(PARAM_REQUEST_LIST_DATA::ID));
    }
}
