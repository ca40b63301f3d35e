//! Cost of the bridge's per-period work and of frame parsing.
//! `cargo bench -p rotorsim-bridge --bench bridge`

use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use mavlink::dialects::common::*;
use mavlink::MessageData;
use rotorsim_bridge::codec::{encode, Counters, Decoded, Inbound, Parser};
use rotorsim_bridge::vehicle::Vehicle;
use rotorsim_bridge::{build_closed_loop, BridgeConfig};

fn hovering_vehicle() -> Vehicle {
    let cfg = BridgeConfig::default();
    let cl = build_closed_loop(&cfg).unwrap();
    let mut v = Vehicle::new(cl, cfg.vehicle_config(), Arc::new(Counters::default()));
    let cmd = |command, p7: f32, p1: f32| Inbound {
        link: 1,
        version: mavlink::MavlinkVersion::V2,
        sysid: 255,
        compid: 190,
        msgid: COMMAND_LONG_DATA::ID,
        signed: false,
        msg: Decoded::Msg(Box::new(MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: p1,
            param7: p7,
            command,
            target_system: 1,
            target_component: 1,
            ..COMMAND_LONG_DATA::DEFAULT
        }))),
    };
    v.handle(cmd(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, 0.0, 1.0));
    v.handle(cmd(MavCmd::MAV_CMD_NAV_TAKEOFF, f32::NAN, 0.0));
    for _ in 0..5000 {
        v.tick();
        v.out.clear();
    }
    assert!(v.flying);
    v
}

fn benches(c: &mut Criterion) {
    let mut v = hovering_vehicle();
    c.bench_function("vehicle_tick_hover_500hz", |b| {
        b.iter(|| {
            v.tick();
            v.out.clear();
        })
    });
    let counters = Counters::default();
    let mut p = Parser::new(None, 0);
    let mut buf = Vec::new();
    let msg = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
        target_system: 1,
        target_component: 1,
        x: 1.0,
        ..SET_POSITION_TARGET_LOCAL_NED_DATA::DEFAULT
    });
    encode(&msg, 0, None, &mut buf);
    let mut out = Vec::new();
    c.bench_function("parse_set_position_target", |b| {
        b.iter(|| {
            out.clear();
            p.parse_datagram(0, &buf, &counters, &mut out)
        })
    });
    let mut bad = buf.clone();
    bad[12] ^= 0x40;
    c.bench_function("parse_bad_crc_frame", |b| {
        b.iter(|| {
            out.clear();
            p.parse_datagram(0, &bad, &counters, &mut out)
        })
    });
}

criterion_group!(g, benches);
criterion_main!(g);
