//! `rotorsim ardupilot-sim`: ArduPilot's JSON SITL backend (`--model JSON`,
//! ArduPilot `libraries/SITL/SIM_JSON.cpp` and its `examples/JSON/readme.md`)
//! on the model crate's plant.
//!
//! - The physics listens on UDP `9002 + 10·instance` and answers the sender.
//! - ArduPilot sends a binary servo packet per frame: magic 18458, frame_rate
//!   (u16), frame_count (u32) and 16 PWM values (u16, µs), 40 bytes; with
//!   `SERVO_32_ENABLE` magic 29569 and 32 PWM values, 72 bytes. Little endian.
//! - Each new frame advances the plant by exactly 1/frame_rate and is answered by
//!   one JSON line: `timestamp` [s], `imu.gyro` [rad/s] and `imu.accel_body`
//!   [m/s², specific force] in body FRD, `position` and `velocity` in NED [m,
//!   m/s] from home, `attitude` (roll, pitch, yaw) [rad] and `quaternion`
//!   [w, x, y, z]. ArduPilot derives its GPS, baro and mag from these.
//! - A repeated frame_count (ArduPilot resends when no reply comes) is answered
//!   again without stepping; a smaller one (SITL restarted) resets the vehicle.
//! - A packet with a wrong magic, a wrong size or a zero frame rate is dropped
//!   and counted.
//! - Motors 1..4 (PWM channels 1..4) are the X airframe's ([`crate::airframe`]).

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rotorsim_bridge::frames;
use rotorsim_bridge::vehicle::sensors::attitude_and_body_rates;
use rotorsim_model::integrator::substeps;
use rotorsim_model::quadrotor::QuadParams;
use rotorsim_model::{QuadPlant, StepStatus};
use serde::Serialize;

use crate::airframe::AirframeMap;
use crate::sensors::{ned_pos_vel, SensorModel, SensorParams};

pub const MAGIC_16: u16 = 18458;
pub const MAGIC_32: u16 = 29569;
/// Longest RK4 step [s] (the bridge's integration step).
const INTEGRATION_DT: f64 = 0.001;

/// UDP port of instance `n` (ArduPilot: 9002 + 10·instance); None past 65535.
pub fn port(instance: u16) -> Option<u16> {
    instance.checked_mul(10)?.checked_add(9002)
}

/// One servo packet.
#[derive(Clone, Debug, PartialEq)]
pub struct ServoPacket {
    pub frame_rate: u16,
    pub frame_count: u32,
    pub pwm: Vec<u16>,
}

/// Why a packet was dropped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BadPacket {
    /// Shorter than its magic's layout, or not that length (`magic` None: too
    /// short to hold one).
    Size {
        magic: Option<u16>,
        len: usize,
    },
    Magic(u16),
    /// frame_rate 0.
    Rate,
}

impl std::fmt::Display for BadPacket {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            BadPacket::Size {
                magic: Some(magic),
                len,
            } => write!(f, "servo packet of {len} bytes for magic {magic}"),
            BadPacket::Size { magic: None, len } => {
                write!(f, "servo packet of {len} bytes (too short for its magic)")
            }
            BadPacket::Magic(m) => write!(
                f,
                "servo packet magic {m} (expected {MAGIC_16} or {MAGIC_32})"
            ),
            BadPacket::Rate => write!(f, "servo packet frame_rate 0"),
        }
    }
}

/// Parse a servo packet (little endian).
pub fn parse_servo(b: &[u8]) -> Result<ServoPacket, BadPacket> {
    if b.len() < 2 {
        return Err(BadPacket::Size {
            magic: None,
            len: b.len(),
        });
    }
    let u16_at = |i: usize| u16::from_le_bytes([b[i], b[i + 1]]);
    let magic = u16_at(0);
    let channels = match magic {
        MAGIC_16 => 16,
        MAGIC_32 => 32,
        m => return Err(BadPacket::Magic(m)),
    };
    if b.len() != 8 + 2 * channels {
        return Err(BadPacket::Size {
            magic: Some(magic),
            len: b.len(),
        });
    }
    let frame_rate = u16_at(2);
    if frame_rate == 0 {
        return Err(BadPacket::Rate);
    }
    Ok(ServoPacket {
        frame_rate,
        frame_count: u32::from_le_bytes([b[4], b[5], b[6], b[7]]),
        pwm: (0..channels).map(|i| u16_at(8 + 2 * i)).collect(),
    })
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct ArduStats {
    pub frames: u64,
    pub duplicates: u64,
    pub resets: u64,
    /// Frames ArduPilot sent that never arrived (gaps in frame_count).
    pub missed: u64,
    pub bad_magic: u64,
    pub bad_size: u64,
    pub bad_rate: u64,
    pub lost_peer_reports: u64,
    /// Servo packets from another address than the one before (a second SITL on
    /// this port, or the first restarted on a new port); each is answered.
    pub peer_changes: u64,
    pub crashes: u64,
}

/// The pure simulator state (no I/O).
pub struct ArduSim {
    params: QuadParams,
    pub plant: QuadPlant,
    pub map: AirframeMap,
    pub sensors: SensorModel,
    seed: u64,
    /// Simulated time [µs] since SITL (re)started, the sum of the frames'
    /// whole-microsecond steps: the JSON `timestamp`.
    pub t_us: u64,
    /// Simulated time [µs] flown in the sessions before the last restart.
    pub t_before_us: u64,
    /// What the last packet did that the log should say (a restart, a crash).
    pub event: Option<String>,
    last_frame: Option<u32>,
    last_reply: String,
    omega_plant: [f64; 4],
    pub stats: ArduStats,
}

impl ArduSim {
    pub fn new(params: QuadParams, map: AirframeMap, sensors: SensorParams, seed: u64) -> Self {
        ArduSim {
            plant: QuadPlant::new(params.clone(), &[0.0; 12]),
            params,
            map,
            sensors: SensorModel::new(sensors, seed),
            seed,
            t_us: 0,
            t_before_us: 0,
            event: None,
            last_frame: None,
            last_reply: String::new(),
            omega_plant: [0.0; 4],
            stats: ArduStats::default(),
        }
    }

    /// Handle one datagram: the JSON line to send back, or the reason it was dropped.
    pub fn handle(&mut self, b: &[u8]) -> Result<&str, BadPacket> {
        let pkt = parse_servo(b).inspect_err(|e| match e {
            BadPacket::Size { .. } => self.stats.bad_size += 1,
            BadPacket::Magic(_) => self.stats.bad_magic += 1,
            BadPacket::Rate => self.stats.bad_rate += 1,
        })?;
        match self.last_frame {
            Some(last) if pkt.frame_count == last => {
                self.stats.duplicates += 1;
                return Ok(&self.last_reply);
            }
            Some(last) if pkt.frame_count < last => {
                // SITL restarted (ArduPilot's JSON example backends do the same on
                // a smaller frame_count): the vehicle, its sensors and the clock
                // start again as at the first packet
                self.stats.resets += 1;
                self.event = Some(format!(
                    "ardupilot-sim: frame_count {} after {last}: SITL restarted; the vehicle \
                     starts again on the ground at t = 0 ({} us flown before)",
                    pkt.frame_count, self.t_us
                ));
                self.plant = QuadPlant::new(self.params.clone(), &[0.0; 12]);
                self.sensors = SensorModel::new(self.sensors.p.clone(), self.seed);
                self.t_before_us += self.t_us;
                self.t_us = 0;
            }
            Some(last) => self.stats.missed += (pkt.frame_count - last - 1) as u64,
            None => {}
        }
        self.last_frame = Some(pkt.frame_count);
        self.stats.frames += 1;
        let pwm = [pkt.pwm[0], pkt.pwm[1], pkt.pwm[2], pkt.pwm[3]];
        let omega_x = self.map.ardupilot_rotor_speeds(&pwm);
        self.omega_plant = self.map.plant_rotor_speeds(&self.plant.params, &omega_x);
        let step_us = (1e6 / pkt.frame_rate as f64).round() as u64;
        let dt = step_us as f64 * 1e-6;
        let st = self.plant.advance(
            &self.omega_plant,
            &[0.0; 6],
            dt,
            substeps(dt, INTEGRATION_DT),
        );
        self.t_us += step_us;
        if let StepStatus::Crashed { impact_speed } = st {
            self.stats.crashes += 1;
            let c = self.plant.params.crash_speed;
            let line = crate::crash_line("ardupilot-sim", impact_speed, c, self.t_us);
            self.event = Some(match self.event.take() {
                Some(reset) => format!("{reset}\n{line}"),
                None => line,
            });
        }
        self.last_reply = self.reply(dt);
        Ok(&self.last_reply)
    }

    /// Simulated time flown over every session [µs].
    pub fn flown_us(&self) -> u64 {
        self.t_before_us + self.t_us
    }

    fn reply(&mut self, dt: f64) -> String {
        let imu = self.sensors.imu(&self.plant, &self.omega_plant, dt);
        let s = self.plant.state();
        let (att, _) = attitude_and_body_rates(&s);
        let (pos, vel) = ned_pos_vel(&s);
        let q = frames::euler_to_quat(att);
        // the layout SIM_JSON's parser reads: "key":value, vectors as "[a, b, c]";
        // a frame "preceded by and terminated with" a newline (ArduPilot's
        // libraries/SITL/examples/JSON/readme.md): recv_fdm parses between two,
        // and the first reply of a session had none before it
        let v3 = |v: [f64; 3]| format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2]);
        format!(
            "\n{{\"timestamp\":{:?},\"imu\":{{\"gyro\":{},\"accel_body\":{}}},\"position\":{},\"velocity\":{},\"attitude\":{},\"quaternion\":[{:?}, {:?}, {:?}, {:?}]}}\n",
            self.t_us as f64 * 1e-6,
            v3(imu.gyro),
            v3(imu.acc),
            v3(pos),
            v3(vel),
            v3(att),
            q[0],
            q[1],
            q[2],
            q[3]
        )
    }
}

/// Settings of [`serve`].
pub struct ServeConfig {
    pub bind: SocketAddr,
    pub lost_after: Duration,
    /// Stop after this much simulated time [s] (None: run until stopped).
    pub duration: Option<f64>,
    /// Set from outside (the CLI's SIGINT and SIGTERM handlers): `serve` ends
    /// within [`crate::STOP_POLL`] and returns its summary.
    pub stop: Arc<AtomicBool>,
}

#[derive(Debug, Serialize)]
pub struct Summary {
    pub sim_time_s: f64,
    pub wall_s: f64,
    pub speedup: f64,
    pub stats: ArduStats,
}

/// Serve ArduPilot on `cfg.bind`; `log` gets the progress lines.
pub fn serve(
    sim: &mut ArduSim,
    cfg: &ServeConfig,
    log: &mut dyn std::io::Write,
) -> anyhow::Result<Summary> {
    let sock = UdpSocket::bind(cfg.bind)
        .map_err(|e| anyhow::anyhow!("listening on udp {}: {e}", cfg.bind))?;
    writeln!(log, "ardupilot-sim: listening on {}", sock.local_addr()?)?;
    sock.set_read_timeout(Some(cfg.lost_after.min(crate::STOP_POLL)))?;
    // the largest UDP datagram: a longer packet is logged at its own size (a
    // 5048-byte one was "a servo packet of 2048 bytes")
    let mut buf = vec![0u8; 65_536];
    let mut start: Option<Instant> = None;
    let mut heard = Instant::now();
    // the latest sender, and when (simulated µs) a change of sender was last logged
    let mut peer: Option<SocketAddr> = None;
    let (mut changes_unlogged, mut change_logged_at) = (0u64, None::<u64>);
    while !cfg.stop.load(Ordering::Relaxed) {
        let (n, from) = match sock.recv_from(&mut buf) {
            Ok(x) => x,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        // a signal: the loop's condition looks at the stop flag
                        | std::io::ErrorKind::Interrupted
                ) =>
            {
                if heard.elapsed() < cfg.lost_after {
                    continue;
                }
                heard = Instant::now();
                if start.is_some() {
                    sim.stats.lost_peer_reports += 1;
                    writeln!(
                        log,
                        "ardupilot-sim: lost peer: no servo packet for {:.1} s at t = {} us; waiting",
                        cfg.lost_after.as_secs_f64(),
                        sim.t_us
                    )?;
                }
                continue;
            }
            Err(e) => return Err(e.into()),
        };
        start.get_or_insert_with(Instant::now);
        heard = Instant::now();
        if let Some(was) = peer.filter(|p| *p != from) {
            // logged at the first change, then at most once per simulated second
            // (two SITLs on one port alternate at their frame rate)
            sim.stats.peer_changes += 1;
            changes_unlogged += 1;
            if change_logged_at.is_none_or(|t| sim.t_us >= t + 1_000_000) {
                writeln!(
                    log,
                    "ardupilot-sim: servo packets now come from {from}, not {was}, at t = {} us \
                     ({changes_unlogged} change{} of sender since the last such line: a second \
                     SITL on this port, or the first restarted on a new port); each packet is \
                     answered to its sender",
                    sim.t_us,
                    if changes_unlogged == 1 { "" } else { "s" }
                )?;
                changes_unlogged = 0;
                change_logged_at = Some(sim.t_us);
            }
        }
        peer = Some(from);
        match sim.handle(&buf[..n]) {
            Ok(line) => {
                sock.send_to(line.as_bytes(), from)?;
            }
            Err(e) => writeln!(log, "ardupilot-sim: dropped: {e}")?,
        }
        if let Some(e) = sim.event.take() {
            writeln!(log, "{e}")?;
        }
        if cfg
            .duration
            .is_some_and(|d| sim.flown_us() as f64 * 1e-6 >= d - 1e-9)
        {
            break;
        }
    }
    let wall = start.map_or(0.0, |s| s.elapsed().as_secs_f64());
    let sim_time_s = sim.flown_us() as f64 * 1e-6;
    Ok(Summary {
        sim_time_s,
        wall_s: wall,
        speedup: if wall > 0.0 { sim_time_s / wall } else { 0.0 },
        stats: sim.stats.clone(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(magic: u16, rate: u16, count: u32, pwm: &[u16]) -> Vec<u8> {
        let mut b = Vec::new();
        b.extend_from_slice(&magic.to_le_bytes());
        b.extend_from_slice(&rate.to_le_bytes());
        b.extend_from_slice(&count.to_le_bytes());
        for p in pwm {
            b.extend_from_slice(&p.to_le_bytes());
        }
        b
    }

    fn sim() -> ArduSim {
        ArduSim::new(
            QuadParams::iris(),
            AirframeMap::default(),
            SensorParams::default().noiseless(),
            1,
        )
    }

    #[test]
    fn both_layouts_parse_and_bad_packets_are_named() {
        let p = parse_servo(&packet(MAGIC_16, 400, 7, &[1500; 16])).unwrap();
        assert_eq!((p.frame_rate, p.frame_count, p.pwm.len()), (400, 7, 16));
        assert_eq!(packet(MAGIC_16, 400, 7, &[1500; 16]).len(), 40);
        let p = parse_servo(&packet(MAGIC_32, 1000, 1, &[1100; 32])).unwrap();
        assert_eq!(p.pwm.len(), 32);
        assert_eq!(
            parse_servo(&packet(1234, 400, 1, &[1000; 16])),
            Err(BadPacket::Magic(1234))
        );
        let mut t = packet(MAGIC_16, 400, 1, &[1000; 16]);
        t.truncate(30);
        assert_eq!(
            parse_servo(&t),
            Err(BadPacket::Size {
                magic: Some(MAGIC_16),
                len: 30
            })
        );
        let empty = parse_servo(&[]).unwrap_err();
        assert_eq!(
            empty.to_string(),
            "servo packet of 0 bytes (too short for its magic)"
        );
        assert_eq!(
            parse_servo(&packet(MAGIC_16, 0, 1, &[1000; 16])),
            Err(BadPacket::Rate)
        );
    }

    #[test]
    fn one_step_per_new_frame_of_its_rate_and_duplicates_answered_again() {
        let mut s = sim();
        let line = s
            .handle(&packet(MAGIC_16, 400, 1, &[1000; 16]))
            .unwrap()
            .to_string();
        let v: serde_json::Value = serde_json::from_str(&line).unwrap();
        assert_eq!(v["timestamp"], 0.0025);
        // at rest: specific force (0, 0, -g) FRD, at home
        assert_eq!(v["imu"]["accel_body"][2].as_f64().unwrap(), -9.81);
        assert_eq!(v["position"][2], 0.0);
        let again = s
            .handle(&packet(MAGIC_16, 400, 1, &[1000; 16]))
            .unwrap()
            .to_string();
        assert_eq!(line, again);
        assert_eq!(s.stats.duplicates, 1);
        s.handle(&packet(MAGIC_16, 1000, 3, &[1000; 16])).unwrap();
        assert_eq!((s.t_us, s.stats.missed), (3500, 1));
        assert!(s
            .handle(&packet(MAGIC_16 + 1, 400, 4, &[1000; 16]))
            .is_err());
        assert_eq!((s.t_us, s.stats.bad_magic), (3500, 1));
        // full throttle climbs; a smaller frame count resets
        for k in 4..404 {
            s.handle(&packet(MAGIC_16, 400, k, &[1900; 16])).unwrap();
        }
        assert!(s.plant.x[2] > 0.5, "{}", s.plant.x[2]);
        let flown = s.t_us;
        let first = s.handle(&packet(MAGIC_16, 400, 0, &[1000; 16])).unwrap();
        // vehicle, sensors and clock as at the first packet: the same reply
        assert_eq!(first, line);
        assert_eq!((s.stats.resets, s.t_us), (1, 2500));
        assert_eq!(s.plant.x[2], 0.0);
        assert_eq!(s.flown_us(), flown + 2500);
        let e = s.event.take().expect("the restart is told");
        assert!(e.contains("frame_count 0 after 403: SITL restarted"), "{e}");
    }

    #[test]
    fn a_hard_touchdown_is_told() {
        let mut s = sim();
        let mut k = 1;
        let mut step = |s: &mut ArduSim, pwm: u16| {
            s.handle(&packet(MAGIC_16, 400, k, &[pwm; 16])).unwrap();
            k += 1;
        };
        for _ in 0..800 {
            step(&mut s, 2000);
        }
        assert!(s.event.take().is_none() && s.plant.x[2] > 5.0);
        let mut told = None;
        for _ in 0..8000 {
            step(&mut s, 1000);
            if let Some(e) = s.event.take() {
                told = Some(e);
                break;
            }
        }
        let e = told.expect("a crash line");
        assert!(e.starts_with("ardupilot-sim: crashed at t = "), "{e}");
        assert!(e.contains("faster than crash_speed 3 m/s"), "{e}");
        assert_eq!(s.stats.crashes, 1);
    }
}
