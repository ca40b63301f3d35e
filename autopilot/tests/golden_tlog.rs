//! Replays the recorded PX4 exchange (tests/golden/px4_lockstep.tlog, written by
//! `rotorsim px4-sim --tlog` under the PX4 stand-in) through the simulator core:
//! every frame the simulator sends must come out byte for byte as recorded,
//! given the recorded actuator replies. A change of the plant, the airframe map,
//! the sensor models or the message encoding shows up here.

use mavlink::dialects::common::MavMessage;
use rotorsim_autopilot::airframe::AirframeMap;
use rotorsim_autopilot::px4::{Px4Sim, STEP_US};
use rotorsim_autopilot::sensors::SensorParams;
use rotorsim_bridge::codec::{self, Counters, Decoded, Parser};
use rotorsim_model::quadrotor::QuadParams;

/// (stamp µs, frame bytes) of each .tlog entry (MAVLink 2, unsigned).
fn entries(b: &[u8]) -> Vec<(u64, Vec<u8>)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let t = u64::from_be_bytes(b[i..i + 8].try_into().unwrap());
        assert_eq!(b[i + 8], 0xFD, "MAVLink 2 frame at {}", i + 8);
        let len = 12 + b[i + 9] as usize;
        out.push((t, b[i + 8..i + 8 + len].to_vec()));
        i += 8 + len;
    }
    out
}

fn decode(frame: &[u8]) -> MavMessage {
    let mut p = Parser::new(None, 0);
    let mut v = Vec::new();
    p.parse_stream(frame, &Counters::default(), &mut v);
    match v.pop().expect("a valid frame").msg {
        Decoded::Msg(m) => *m,
        Decoded::UnknownCommand { .. } => panic!("unknown command"),
    }
}

#[test]
fn the_simulator_reproduces_the_recorded_exchange() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/golden/px4_lockstep.tlog"
    );
    let log = entries(&std::fs::read(path).unwrap());
    // as recorded: `rotorsim px4-sim --seed 3` (iris, default map and sensors)
    let mut sim = Px4Sim::new(
        QuadParams::iris(),
        AirframeMap::default(),
        SensorParams::default(),
        3,
    );
    let mut seq = 0u8;
    let mut next = 0;
    let expect = |sim: &Px4Sim, msg: &MavMessage, next: &mut usize, seq: &mut u8| {
        let mut bytes = Vec::new();
        codec::encode(msg, *seq, None, &mut bytes);
        *seq = seq.wrapping_add(1);
        let (t, rec) = &log[*next];
        assert_eq!(*t, sim.time_us(), "stamp of entry {next}");
        assert!(
            bytes == *rec,
            "entry {next} at t = {t} us differs: {msg:?} vs {:?}",
            decode(rec)
        );
        *next += 1;
    };
    let mut steps = 0;
    while next < log.len() {
        for m in sim.outgoing() {
            expect(&sim, &m, &mut next, &mut seq);
        }
        // the peer's messages up to its actuator reply
        while let Some((_, frame)) = log.get(next) {
            next += 1;
            match decode(frame) {
                MavMessage::HIL_ACTUATOR_CONTROLS(a) => {
                    assert_eq!(a.time_usec, sim.time_us(), "reply to this step's sensors");
                    let _ = sim.apply(&a);
                    break;
                }
                other => {
                    if let Some(reply) = sim.handle_other(&other) {
                        expect(&sim, &reply, &mut next, &mut seq);
                    }
                }
            }
        }
        sim.step();
        steps += 1;
    }
    assert_eq!(steps, 500);
    assert_eq!(sim.time_us(), 501 * STEP_US);
    // the stand-in was climbing by then
    assert!(sim.plant.x[2] > 0.2, "{}", sim.plant.x[2]);
}
