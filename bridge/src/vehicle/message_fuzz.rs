//! Well-formed frames with any field values: every message of the common dialect,
//! decoded from random payload bytes (so its floats are NaN, ±inf, subnormal or
//! huge, its enums unknown values, its strings unterminated), and COMMAND_LONG /
//! COMMAND_INT for every command id the vehicle knows, with params drawn from
//! the values a client sends by mistake. A flying vehicle takes thousands of
//! them between control periods without a panic: it answers, its clock
//! advances, and its state stays finite.

use mavlink::dialects::common::*;
use mavlink::{MavlinkVersion, Message};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::test_util::*;
use super::Vehicle;

/// The values a client sends by mistake, and ordinary ones.
fn nasty(rng: &mut ChaCha8Rng) -> f32 {
    const V: [f32; 11] = [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        0.0,
        -0.0,
        1.0,
        -1.0,
        1e30,
        -1e30,
        f32::MIN_POSITIVE / 4.0,
        f32::MAX,
    ];
    if rng.gen_bool(0.7) {
        V[rng.gen_range(0..V.len())]
    } else {
        rng.gen_range(-1000.0..1000.0)
    }
}

/// Every message id of the common dialect.
fn dialect_ids() -> Vec<u32> {
    (0..=u16::MAX as u32)
        .filter(|&id| MavMessage::default_message_from_id(id).is_some())
        .collect()
}

/// Every command id the dialect names.
fn command_ids() -> Vec<u32> {
    (0..=u16::MAX as u32)
        .filter(|&id| {
            num_traits::FromPrimitive::from_u32(id)
                .map(|_: MavCmd| ())
                .is_some()
        })
        .collect()
}

/// Armed, taken off and 3 s in the air.
fn flying() -> Vehicle {
    let mut v = vehicle();
    arm_and_take_off(&mut v);
    run(&mut v, 3.0);
    v
}

fn assert_finite(v: &Vehicle, what: &str) {
    let x = v.cl.plant.state();
    assert!(
        x.iter().all(|s| s.is_finite()),
        "{what}: the state is not finite: {x:?}"
    );
}

#[test]
fn any_field_values_of_any_message_are_taken_without_a_panic() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let ids = dialect_ids();
    assert!(
        ids.len() > 200,
        "the common dialect has {} messages",
        ids.len()
    );
    let mut v = flying();
    let t0 = v.t();
    let mut decoded = 0;
    for round in 0..20 {
        for &id in &ids {
            let len = rng.gen_range(0..=255);
            let payload: Vec<u8> = (0..len).map(|_| rng.gen()).collect();
            if let Ok(mut msg) = MavMessage::parse(MavlinkVersion::V2, id, &payload) {
                decoded += 1;
                // addressed to this vehicle (or to all) most of the time
                let (system, component) = match rng.gen_range(0..4) {
                    0 => (0, 0),
                    1 | 2 => (1, 1),
                    _ => (rng.gen(), rng.gen()),
                };
                if let Some(t) = msg.target_system_id_mut() {
                    *t = system;
                }
                if let Some(c) = msg.target_component_id_mut() {
                    *c = component;
                }
                v.handle(inbound(msg, if rng.gen_bool(0.5) { 255 } else { 1 }));
            }
        }
        run(&mut v, 0.05);
        assert_finite(&v, &format!("round {round}"));
    }
    assert!(decoded > 1000, "only {decoded} payloads decoded");
    assert!(v.t() > t0 + 0.9, "the clock stopped at {}", v.t());
    // and it still answers a well-formed request
    let heartbeat = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert_eq!(
        cmd(&mut v, MavCmd::MAV_CMD_REQUEST_MESSAGE, heartbeat, 255),
        Some(MavResult::MAV_RESULT_ACCEPTED)
    );
}

#[test]
fn every_command_with_mistaken_params_is_answered() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let commands = command_ids();
    let mut answered = 0;
    for round in 0..10 {
        // a terminated, disarmed or landed vehicle refuses most commands: each
        // round starts in the air
        let mut v = flying();
        for &id in &commands {
            let command: MavCmd = num_traits::FromPrimitive::from_u32(id).unwrap();
            let p: [f32; 7] = std::array::from_fn(|_| nasty(&mut rng));
            if cmd(&mut v, command, p, 255).is_some() {
                answered += 1;
            }
            let frame = num_traits::FromPrimitive::from_u8(rng.gen_range(0..30))
                .unwrap_or(MavFrame::MAV_FRAME_GLOBAL_INT);
            let (x, y) = (rng.gen(), rng.gen());
            let q: [f32; 4] = std::array::from_fn(|_| nasty(&mut rng));
            cmd_int(&mut v, command, q, x, y, nasty(&mut rng), frame);
            v.tick();
        }
        run(&mut v, 0.05);
        assert_finite(&v, &format!("round {round}"));
    }
    // COMMAND_LONG is always acknowledged (MAV_RESULT_UNSUPPORTED for the rest)
    assert_eq!(answered, 10 * commands.len());
}
