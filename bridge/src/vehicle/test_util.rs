//! Shared by the vehicle's tests: a default vehicle, inbound frames, commands.

use std::sync::Arc;

use mavlink::dialects::common::*;
use mavlink::Message;

use super::{OutMsg, Vehicle};
use crate::codec::{Counters, Decoded, Inbound};
use crate::{build_closed_loop, BridgeConfig};

/// ARM_DISARM params: arm.
pub const ARM: [f32; 7] = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
/// NAV_TAKEOFF params with a NaN altitude (MIS_TAKEOFF_ALT).
pub const TAKEOFF_NAN: [f32; 7] = [0.0, 0.0, 0.0, f32::NAN, f32::NAN, f32::NAN, f32::NAN];

pub fn vehicle() -> Vehicle {
    // no signing key, GCS loss action off, two links
    let cfg = BridgeConfig::default();
    Vehicle::new(
        build_closed_loop(&cfg).unwrap(),
        cfg.vehicle_config(),
        Arc::new(Counters::default()),
    )
}

pub fn inbound(msg: MavMessage, sysid: u8) -> Inbound {
    Inbound {
        link: 1,
        version: mavlink::MavlinkVersion::V2,
        sysid,
        compid: 190,
        msgid: msg.message_id(),
        signed: false,
        msg: Decoded::Msg(Box::new(msg)),
    }
}

/// The dialect messages in the output queue.
pub fn sent(v: &Vehicle) -> impl Iterator<Item = &MavMessage> {
    v.out.iter().filter_map(|o| match &o.msg {
        OutMsg::Msg(m) => Some(m.as_ref()),
        OutMsg::RawAck { .. } => None,
    })
}

/// Send COMMAND_LONG from `sysid`; the result of its acknowledgement.
pub fn cmd(v: &mut Vehicle, command: MavCmd, p: [f32; 7], sysid: u8) -> Option<MavResult> {
    v.out.clear();
    v.handle(inbound(
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            param5: p[4],
            param6: p[5],
            param7: p[6],
            command,
            target_system: 1,
            target_component: 1,
            confirmation: 0,
        }),
        sysid,
    ));
    v.out.iter().find_map(|o| match &o.msg {
        OutMsg::Msg(m) => match m.as_ref() {
            MavMessage::COMMAND_ACK(a) if a.command == command => Some(a.result),
            _ => None,
        },
        OutMsg::RawAck { result, .. } => Some(if *result == 2 {
            MavResult::MAV_RESULT_DENIED
        } else {
            MavResult::MAV_RESULT_FAILED
        }),
    })
}

/// Run `seconds` of control periods, dropping the output.
pub fn run(v: &mut Vehicle, seconds: f64) {
    for _ in 0..(seconds / v.cl.control_dt) as usize {
        v.tick();
        v.out.clear();
    }
}

/// Arm and take off to MIS_TAKEOFF_ALT, both acknowledged ACCEPTED.
pub fn arm_and_take_off(v: &mut Vehicle) {
    for (c, p) in [
        (MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM),
        (MavCmd::MAV_CMD_NAV_TAKEOFF, TAKEOFF_NAN),
    ] {
        assert_eq!(cmd(v, c, p, 255), Some(MavResult::MAV_RESULT_ACCEPTED));
    }
}

/// SET_POSITION_TARGET_LOCAL_NED with the position used (velocity,
/// acceleration and yaw ignored).
pub fn position_setpoint(ned: [f32; 3]) -> MavMessage {
    MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        x: ned[0],
        y: ned[1],
        z: ned[2],
        target_system: 1,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
        type_mask: PositionTargetTypemask::from_bits_truncate(0b110111111000),
        ..SET_POSITION_TARGET_LOCAL_NED_DATA::DEFAULT
    })
}

/// DO_SET_MODE params: OFFBOARD.
pub const OFFBOARD: [f32; 7] = [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// A counter's value.
pub fn count(c: &std::sync::atomic::AtomicU64) -> u64 {
    c.load(std::sync::atomic::Ordering::Relaxed)
}

/// COMMAND_INT from 255 with x/y/z and a frame; the result of its acknowledgement.
pub fn cmd_int(
    v: &mut Vehicle,
    command: MavCmd,
    p: [f32; 4],
    x: i32,
    y: i32,
    z: f32,
    frame: MavFrame,
) -> Option<MavResult> {
    v.out.clear();
    v.handle(inbound(
        MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            param1: p[0],
            param2: p[1],
            param3: p[2],
            param4: p[3],
            x,
            y,
            z,
            command,
            target_system: 1,
            target_component: 1,
            frame,
            current: 0,
            autocontinue: 0,
        }),
        255,
    ));
    sent(v).find_map(|m| match m {
        MavMessage::COMMAND_ACK(a) if a.command == command => Some(a.result),
        _ => None,
    })
}

/// Latitude/longitude [1e-7 deg] of a point `north`, `east` metres from the origin.
pub fn latlon(v: &Vehicle, north: f64, east: f64) -> (i32, i32) {
    let (lat, lon, _) = v.cfg.home.ned_to_global([north, east, 0.0]);
    ((lat * 1e7).round() as i32, (lon * 1e7).round() as i32)
}

/// Arm, take off to MIS_TAKEOFF_ALT and hover there in HOLD.
pub fn hover(v: &mut Vehicle) {
    arm_and_take_off(v);
    run(v, 8.0);
    assert_eq!(v.mode, super::Mode::Hold);
}

/// COMMAND_LONG params: the given leading ones, the rest 0.
pub fn params(p: &[f32]) -> [f32; 7] {
    let mut a = [0.0; 7];
    a[..p.len()].copy_from_slice(p);
    a
}

/// DO_REPOSITION as MAVSDK sends it (COMMAND_INT, GLOBAL_INT, speed and yaw
/// unset, altitude unchanged) to `north`, `east` metres from the origin.
pub fn reposition(v: &mut Vehicle, north: f64, east: f64) -> Option<MavResult> {
    let (x, y) = latlon(v, north, east);
    cmd_int(
        v,
        MavCmd::MAV_CMD_DO_REPOSITION,
        [-1.0, 1.0, 0.0, f32::NAN],
        x,
        y,
        f32::NAN,
        MavFrame::MAV_FRAME_GLOBAL_INT,
    )
}

/// The STATUSTEXT texts in the output queue (each chunk as it is).
pub fn texts(v: &Vehicle) -> Vec<String> {
    sent(v)
        .filter_map(|m| match m {
            MavMessage::STATUSTEXT(t) => Some(t.text.to_str().unwrap_or("").to_string()),
            _ => None,
        })
        .collect()
}
