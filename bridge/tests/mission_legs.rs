//! The MAVSDK test's mission (take-off to 3 m, 3.3 m north, 3 m east and up
//! to 3.5 m), flown headless: deterministic, no sockets, no real time. The
//! vehicle flies every leg and holds at the last item, as PX4 loiters there.
//!
//! Before the robust dual-NN SMC this failed: on the first leg the roll reached
//! 0.47 rad, on the second the vehicle climbed away and crashed. Until the
//! mission hold was mended it then ended 0.98 m short of the last item, where
//! the smoothed set-point was when the 1 m acceptance radius was reached.

use std::sync::Arc;

use mavlink::dialects::common::*;
use mavlink::Message;
use rotorsim_bridge::codec::{Counters, Decoded, Inbound};
use rotorsim_bridge::vehicle::{Mode, Vehicle};
use rotorsim_bridge::{build_closed_loop, BridgeConfig};

fn inbound(msg: MavMessage) -> Inbound {
    Inbound {
        link: 1,
        version: mavlink::MavlinkVersion::V2,
        sysid: 255,
        compid: 190,
        msgid: msg.message_id(),
        signed: false,
        msg: Decoded::Msg(Box::new(msg)),
    }
}

fn command(command: MavCmd, param1: f32, param7: f32) -> MavMessage {
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1,
        param7,
        command,
        target_system: 1,
        target_component: 1,
        ..COMMAND_LONG_DATA::DEFAULT
    })
}

fn item(seq: u16, command: MavCmd, lat: f64, lon: f64, z: f32) -> MavMessage {
    MavMessage::MISSION_ITEM_INT(MISSION_ITEM_INT_DATA {
        seq,
        command,
        x: (lat * 1e7) as i32,
        y: (lon * 1e7) as i32,
        z,
        target_system: 1,
        frame: MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT, // MAVSDK sends the _INT synonym
        mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
        autocontinue: 1,
        ..MISSION_ITEM_INT_DATA::DEFAULT
    })
}

#[test]
fn mavsdk_mission_is_flown_to_its_last_item() {
    let cfg = BridgeConfig::default();
    let cl = build_closed_loop(&cfg).unwrap();
    let mut v = Vehicle::new(cl, cfg.vehicle_config(), Arc::new(Counters::default()));
    let (lat, lon) = (cfg.home.lat_deg, cfg.home.lon_deg);
    for m in [
        MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: 3.0,
            target_system: 1,
            target_component: 1,
            param_id: "MIS_TAKEOFF_ALT".into(),
            param_type: MavParamType::MAV_PARAM_TYPE_REAL32,
        }),
        MavMessage::MISSION_COUNT(MISSION_COUNT_DATA {
            count: 3,
            target_system: 1,
            target_component: 1,
            mission_type: MavMissionType::MAV_MISSION_TYPE_MISSION,
            opaque_id: 0,
        }),
        item(0, MavCmd::MAV_CMD_NAV_TAKEOFF, lat, lon, 3.0),
        item(1, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + 3e-5, lon, 3.0),
        item(2, MavCmd::MAV_CMD_NAV_WAYPOINT, lat + 3e-5, lon + 4e-5, 3.5),
        command(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 1.0, 0.0),
        command(MavCmd::MAV_CMD_NAV_TAKEOFF, 0.0, f32::NAN),
    ] {
        v.handle(inbound(m));
    }
    let mut started = false;
    let mut max_tilt: f64 = 0.0;
    for _ in 0..(30.0 / v.cl.control_dt) as usize {
        v.tick();
        v.out.clear();
        if !started && v.mode == Mode::Hold && v.flying {
            v.handle(inbound(command(MavCmd::MAV_CMD_MISSION_START, 0.0, 0.0)));
            started = true;
        }
        let s = v.cl.plant.state();
        if started {
            max_tilt = max_tilt.max(s[3].abs()).max(s[4].abs());
        }
    }
    let p = v.ned_position();
    println!(
        "end {p:?}, crashed {}, max tilt {max_tilt:.3} rad",
        v.crashed
    );
    assert!(started && !v.crashed, "crashed");
    assert!((-p[2] - 3.5).abs() < 0.3, "altitude {}", -p[2]);
    // the last item, in metres north and east of home
    let last = cfg
        .home
        .global_to_ned(lat + 3e-5, lon + 4e-5, cfg.home.alt_m);
    let off = (p[0] - last[0]).hypot(p[1] - last[1]);
    assert!(
        off < 0.1,
        "holding {off:.3} m from the last item ({last:?})"
    );
    assert!(max_tilt < 0.5, "max tilt {max_tilt} rad");
}
