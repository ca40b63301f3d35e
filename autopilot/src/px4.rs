//! `rotorsim px4-sim`: PX4's simulator MAVLink API (PX4 `SimulatorMavlink`, as
//! `make px4_sitl none_iris` expects it) on the model crate's plant.
//!
//! - The simulator is the TCP server on `4560 + instance`; PX4 connects to it.
//! - Every 4 ms step it sends HIL_SENSOR (accel and gyro every step, mag at
//!   `mag_rate`, baro at `baro_rate`, each with its whole `fields_updated` group),
//!   HIL_GPS at `gps_rate`, HIL_STATE_QUATERNION at the interval PX4 asks for
//!   with SET_MESSAGE_INTERVAL, and a HEARTBEAT at 1 Hz.
//! - It consumes HIL_ACTUATOR_CONTROLS: controls 0..3 are motors 1..4 of the
//!   X airframe ([`crate::airframe`]); `mode` bit 128 is armed; `flags` bit 0 is
//!   lockstep.
//! - Lockstep: until the first actuator message with the lockstep flag the
//!   simulator free-runs at real time; from then on simulated time advances by
//!   exactly one 4 ms step per actuator reply, and never ahead of it. A peer
//!   silent for `lost_after` (1 s) is reported and waited for.
//! - Bad input is dropped and counted: frames by the bridge's codec (CRC,
//!   length), actuator messages with a non-finite or out-of-range control by
//!   [`Px4Sim::apply`]. A rejected actuator message still answers its step (the
//!   previous outputs are held), so lockstep does not stall.

use std::io::{ErrorKind, Write};
use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::common::*;
use mavlink::MessageData;
use rotorsim_bridge::codec::{self, Counters, CountersSnapshot, Parser};
use rotorsim_bridge::frames::{self, Home};
use rotorsim_bridge::vehicle::sensors::attitude_and_body_rates;
use rotorsim_model::quadrotor::QuadParams;
use rotorsim_model::{QuadPlant, StepStatus};
use serde::Serialize;

use crate::airframe::AirframeMap;
use crate::sensors::{ned_pos_vel, Baro, SensorModel, SensorParams};
use crate::{PX4_DT, SUBSTEPS};

mod link;
use link::{Link, Taken};

/// The step in microseconds.
pub const STEP_US: u64 = 4000;
/// fields_updated groups PX4 requires whole.
pub const ACCEL: u32 = 0x7;
pub const GYRO: u32 = 0x38;
pub const MAG: u32 = 0x1C0;
pub const BARO: u32 = 0x1A00;

/// TCP port of instance `n` (PX4: 4560 + instance); None past 65535.
pub fn port(instance: u16) -> Option<u16> {
    4560u16.checked_add(instance)
}

/// Counts of the lockstep exchange.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Px4Stats {
    pub steps: u64,
    pub lockstep_steps: u64,
    pub actuator_msgs: u64,
    /// Actuator messages dropped for a non-finite or out-of-range control.
    pub actuator_rejected: u64,
    /// Actuator frames dropped for a bad CRC or payload (each answers its step).
    pub actuator_malformed: u64,
    pub lost_peer_reports: u64,
    /// Lockstep replies to an older sensor message than the latest (taken, no step).
    pub stale_replies: u64,
    pub heartbeats_rx: u64,
    pub crashes: u64,
}

/// The pure simulator state (no I/O).
pub struct Px4Sim {
    pub plant: QuadPlant,
    pub map: AirframeMap,
    pub sensors: SensorModel,
    pub home: Home,
    /// Steps taken; time is `(ticks + 1) · 4 ms` (never accumulated).
    pub ticks: u64,
    /// X rotor speeds commanded by the last accepted outputs.
    omega_x: [f64; 4],
    /// Plant rotor speeds of the last step.
    omega_plant: [f64; 4],
    pub armed: bool,
    /// HIL_STATE_QUATERNION interval [µs] (0: off until PX4 asks).
    pub state_interval_us: u64,
    baro: Baro,
    mag: [f64; 3],
    pub stats: Px4Stats,
    /// When a rejected message was last logged, and how many were not since.
    drop_logged: (Option<u64>, u64),
}

/// Whether a periodic message of `period_us` is due at `t_us` (on the 4 ms grid).
fn due(t_us: u64, period_us: u64) -> bool {
    period_us > 0 && (t_us / period_us != (t_us - STEP_US) / period_us || t_us == STEP_US)
}

impl Px4Sim {
    pub fn new(params: QuadParams, map: AirframeMap, sensors: SensorParams, seed: u64) -> Self {
        let plant = QuadPlant::new(params, &[0.0; 12]);
        let home = Home {
            lat_deg: 47.397742,
            lon_deg: 8.545594,
            alt_m: 488.0,
        };
        let mut sensors = SensorModel::new(sensors, seed);
        let baro = sensors.baro(home.alt_m);
        Px4Sim {
            plant,
            map,
            sensors,
            home,
            ticks: 0,
            omega_x: [0.0; 4],
            omega_plant: [0.0; 4],
            armed: false,
            state_interval_us: 0,
            baro,
            mag: [0.0; 3],
            stats: Px4Stats::default(),
            drop_logged: (None, 0),
        }
    }

    /// Simulated time of the current state [µs].
    pub fn time_us(&self) -> u64 {
        (self.ticks + 1) * STEP_US
    }

    /// The messages of the current step, in order.
    pub fn outgoing(&mut self) -> Vec<MavMessage> {
        let t = self.time_us();
        let p = self.sensors.p.clone();
        let imu = self.sensors.imu(&self.plant, &self.omega_plant, PX4_DT);
        let mut fields = ACCEL | GYRO;
        if due(t, (1e6 / p.mag_rate).round() as u64) {
            self.mag = self.sensors.mag(imu.mag);
            fields |= MAG;
        }
        let amsl = self.home.alt_m + self.plant.x[2];
        if due(t, (1e6 / p.baro_rate).round() as u64) {
            self.baro = self.sensors.baro(amsl);
            fields |= BARO;
        }
        let f = |v: f64| v as f32;
        let mut out = vec![MavMessage::HIL_SENSOR(HIL_SENSOR_DATA {
            time_usec: t,
            xacc: f(imu.acc[0]),
            yacc: f(imu.acc[1]),
            zacc: f(imu.acc[2]),
            xgyro: f(imu.gyro[0]),
            ygyro: f(imu.gyro[1]),
            zgyro: f(imu.gyro[2]),
            xmag: f(self.mag[0]),
            ymag: f(self.mag[1]),
            zmag: f(self.mag[2]),
            abs_pressure: f(self.baro.pressure_hpa),
            diff_pressure: 0.0,
            pressure_alt: f(self.baro.altitude),
            temperature: f(self.baro.temperature_c),
            fields_updated: HilSensorUpdatedFlags::from_bits_truncate(fields),
            id: 0,
        })];
        let s = self.plant.state();
        let (pos, vel) = ned_pos_vel(&s);
        self.sensors.record(t, pos, vel);
        if due(t, (1e6 / p.gps_rate).round() as u64) {
            if let Some(fix) = self.sensors.gps(t) {
                let (lat, lon, alt) = self.home.ned_to_global(fix.pos_ned);
                let [vn, ve, vd] = fix.vel_ned;
                let cms = |v: f64| (v * 100.0).round() as i16;
                let cog = (ve.atan2(vn).to_degrees().rem_euclid(360.0) * 100.0).round() as u16;
                out.push(MavMessage::HIL_GPS(HIL_GPS_DATA {
                    time_usec: t,
                    lat: (lat * 1e7).round() as i32,
                    lon: (lon * 1e7).round() as i32,
                    alt: (alt * 1000.0).round() as i32,
                    eph: 30,
                    epv: 40,
                    vel: (vn.hypot(ve) * 100.0).round() as u16,
                    vn: cms(vn),
                    ve: cms(ve),
                    vd: cms(vd),
                    cog: cog % 36000,
                    fix_type: 3,
                    satellites_visible: 10,
                    id: 0,
                    yaw: 0,
                }));
            }
        }
        if due(t, self.state_interval_us) {
            let (att, w) = attitude_and_body_rates(&s);
            let (lat, lon, alt) = self.home.ned_to_global(pos);
            let g = self.plant.params.g;
            let true_acc = rotorsim_bridge::vehicle::sensors::true_imu(
                &self.plant,
                &self.omega_plant,
                g,
                p.field_ned(),
            )
            .acc;
            let mg = |a: f64| (a / g * 1000.0).round() as i16;
            let cms = |v: f64| (v * 100.0).round() as i16;
            let speed = (vel[0].hypot(vel[1]) * 100.0).round() as u16;
            out.push(MavMessage::HIL_STATE_QUATERNION(
                HIL_STATE_QUATERNION_DATA {
                    time_usec: t,
                    attitude_quaternion: frames::euler_to_quat(att).map(|x| x as f32),
                    rollspeed: f(w[0]),
                    pitchspeed: f(w[1]),
                    yawspeed: f(w[2]),
                    lat: (lat * 1e7).round() as i32,
                    lon: (lon * 1e7).round() as i32,
                    alt: (alt * 1000.0).round() as i32,
                    vx: cms(vel[0]),
                    vy: cms(vel[1]),
                    vz: cms(vel[2]),
                    ind_airspeed: speed,
                    true_airspeed: speed,
                    xacc: mg(true_acc[0]),
                    yacc: mg(true_acc[1]),
                    zacc: mg(true_acc[2]),
                },
            ));
        }
        if due(t, 1_000_000) {
            out.push(MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                custom_mode: 0,
                mavtype: MavType::MAV_TYPE_QUADROTOR,
                autopilot: MavAutopilot::MAV_AUTOPILOT_INVALID,
                base_mode: MavModeFlag::empty(),
                system_status: MavState::MAV_STATE_ACTIVE,
                mavlink_version: 3,
            }));
        }
        out
    }

    /// Take an actuator message's outputs. Err names the bad control; the
    /// previous outputs are then held.
    pub fn apply(&mut self, m: &HIL_ACTUATOR_CONTROLS_DATA) -> Result<(), String> {
        self.stats.actuator_msgs += 1;
        // disarmed, the motors stop whatever the controls hold (a peer may mark
        // stopped or unused outputs NaN): the controls are read only when armed
        if !m.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED) {
            self.armed = false;
            self.omega_x = self.map.px4_rotor_speeds(&[0.0; 4], false);
            return Ok(());
        }
        let u: [f64; 4] = std::array::from_fn(|i| m.controls[i] as f64);
        if let Some(i) = (0..4).find(|&i| !u[i].is_finite() || !(-1.0..=1.0).contains(&u[i])) {
            self.stats.actuator_rejected += 1;
            return Err(format!(
                "HIL_ACTUATOR_CONTROLS.controls[{i}] = {} is not a finite output in [-1, 1]",
                u[i]
            ));
        }
        self.armed = true;
        self.omega_x = self.map.px4_rotor_speeds(&u, true);
        Ok(())
    }

    /// The log line of a rejected message: the first, then at most one per
    /// simulated second with the count of those not logged (PX4 sends 250 a
    /// second, and a peer that keeps sending a bad one flooded the log).
    pub fn drop_line(&mut self, e: &str) -> Option<String> {
        let t = self.time_us();
        let (last, quiet) = &mut self.drop_logged;
        if last.is_some_and(|l| t < l + 1_000_000) {
            *quiet += 1;
            return None;
        }
        *last = Some(t);
        Some(match std::mem::take(quiet) {
            0 => e.to_string(),
            n => format!("{e} ({n} more since the last line)"),
        })
    }

    /// Advance the plant one 4 ms step under the held outputs.
    pub fn step(&mut self) -> StepStatus {
        self.omega_plant = self
            .map
            .plant_rotor_speeds(&self.plant.params, &self.omega_x);
        let st = self
            .plant
            .advance(&self.omega_plant, &[0.0; 6], PX4_DT, SUBSTEPS);
        if matches!(st, StepStatus::Crashed { .. }) {
            self.stats.crashes += 1;
        }
        self.ticks += 1;
        self.stats.steps += 1;
        st
    }

    /// Handle a message other than the actuator outputs; returns a reply.
    pub fn handle_other(&mut self, msg: &MavMessage) -> Option<MavMessage> {
        match msg {
            MavMessage::HEARTBEAT(_) => {
                self.stats.heartbeats_rx += 1;
                None
            }
            MavMessage::COMMAND_LONG(c) => {
                // SET_MESSAGE_INTERVAL for HIL_STATE_QUATERNION (0: its default,
                // off; -1: off); any other command is answered UNSUPPORTED
                let ok = c.command == MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL
                    && c.param1 as u32 == HIL_STATE_QUATERNION_DATA::ID
                    && c.param2.is_finite();
                if ok {
                    self.state_interval_us = if c.param2 > 0.0 {
                        (c.param2 as u64).max(STEP_US)
                    } else {
                        0
                    };
                }
                Some(MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                    command: c.command,
                    result: if ok {
                        MavResult::MAV_RESULT_ACCEPTED
                    } else {
                        MavResult::MAV_RESULT_UNSUPPORTED
                    },
                    ..COMMAND_ACK_DATA::DEFAULT
                }))
            }
            _ => None,
        }
    }
}

/// Settings of [`serve`].
pub struct ServeConfig {
    pub bind: SocketAddr,
    /// A peer silent this long is reported (PX4 / Gazebo: 1 s).
    pub lost_after: Duration,
    /// Stop after this much simulated time [s] (None: when the peer closes).
    pub duration: Option<f64>,
    /// Write what the simulator sends as a .tlog (stamped with simulated time).
    pub tlog: Option<std::path::PathBuf>,
    /// Set from outside (the CLI's SIGINT and SIGTERM handlers): `serve` ends
    /// within [`crate::STOP_POLL`] and returns its summary.
    pub stop: Arc<AtomicBool>,
}

impl Summary {
    /// The summary of a run stopped before PX4 connected.
    fn unconnected(sim: &Px4Sim) -> Self {
        Summary {
            sim_time_s: sim.ticks as f64 * PX4_DT,
            lockstep_sim_s: 0.0,
            lockstep_wall_s: 0.0,
            speedup: 0.0,
            stats: sim.stats.clone(),
            frames: Counters::default().snapshot(),
        }
    }
}

/// What a run did (printed as JSON at the end).
#[derive(Debug, Serialize)]
pub struct Summary {
    pub sim_time_s: f64,
    /// Simulated and wall time of the lockstep part.
    pub lockstep_sim_s: f64,
    pub lockstep_wall_s: f64,
    pub speedup: f64,
    pub stats: Px4Stats,
    pub frames: CountersSnapshot,
}

enum Wait {
    Reply,
    Closed,
}

/// What [`drain`] found.
#[derive(PartialEq)]
enum Drained {
    Nothing,
    /// An actuator message (applied, or rejected and counted).
    Reply,
    /// A lockstep reply stamped with an older sensor time than the latest sent
    /// (sensor messages queued while free-running): its outputs are taken, but
    /// the latest sensor message still awaits its reply.
    Stale,
}

/// Handle pending messages until an actuator message has been taken.
fn drain(
    sim: &mut Px4Sim,
    link: &mut Link,
    lockstep: &mut bool,
    log: &mut dyn Write,
) -> std::io::Result<Drained> {
    while let Some(taken) = link.pending.pop_front() {
        let (sysid, compid, m) = match taken {
            Taken::Msg(s, c, m) => (s, c, *m),
            Taken::MalformedActuator => {
                // the peer's reply, unreadable: the step goes on with the previous outputs
                sim.stats.actuator_malformed += 1;
                let _ = writeln!(log, "px4-sim: dropped: malformed HIL_ACTUATOR_CONTROLS");
                if *lockstep {
                    return Ok(Drained::Reply);
                }
                continue;
            }
        };
        link.record_in(sysid, compid, &m, sim.time_us())?;
        match &m {
            MavMessage::HIL_ACTUATOR_CONTROLS(a) => {
                if let Some(line) = sim.apply(a).err().and_then(|e| sim.drop_line(&e)) {
                    let _ = writeln!(log, "px4-sim: dropped: {line}");
                }
                if a.flags
                    .contains(HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP)
                    && !*lockstep
                {
                    *lockstep = true;
                    let _ = writeln!(log, "px4-sim: lockstep from t = {} us", sim.time_us());
                }
                // PX4 stamps its reply with its lockstep clock, the time of the
                // sensor message it answers: an older stamp answers one queued
                // while free-running, unless this peer was found not to stamp
                // with its lockstep clock (the lockstep wait in `serve`)
                if *lockstep && a.time_usec != 0 && a.time_usec < sim.time_us() {
                    sim.stats.stale_replies += 1;
                    if !link.ignore_stamps {
                        return Ok(Drained::Stale);
                    }
                }
                return Ok(Drained::Reply);
            }
            other => {
                if matches!(
                    other,
                    MavMessage::COMMAND_LONG(_) | MavMessage::COMMAND_INT(_)
                ) {
                    codec::inc(&link.counters.commands);
                }
                if let Some(reply) = sim.handle_other(other) {
                    link.send(&[reply], sim.time_us())?;
                }
            }
        }
    }
    Ok(Drained::Nothing)
}

/// Serve one PX4 connection on `cfg.bind` until it closes (or `cfg.duration`).
/// `log` gets the progress lines ("listening on", lockstep start, lost peer).
pub fn serve(sim: &mut Px4Sim, cfg: &ServeConfig, log: &mut dyn Write) -> anyhow::Result<Summary> {
    // the .tlog first: a path that cannot be written fails before PX4 connects
    let tlog = match &cfg.tlog {
        Some(p) => Some(std::io::BufWriter::new(
            std::fs::File::create(p).map_err(|e| anyhow::anyhow!("--tlog {}: {e}", p.display()))?,
        )),
        None => None,
    };
    let listener = TcpListener::bind(cfg.bind)
        .map_err(|e| anyhow::anyhow!("listening on tcp {}: {e}", cfg.bind))?;
    writeln!(log, "px4-sim: listening on {}", listener.local_addr()?)?;
    // accept, looking at the stop flag every STOP_POLL
    listener.set_nonblocking(true)?;
    let (stream, peer) = loop {
        match listener.accept() {
            Ok(x) => break x,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::Interrupted) => {
                if cfg.stop.load(Ordering::Relaxed) {
                    return Ok(Summary::unconnected(sim));
                }
                std::thread::sleep(crate::STOP_POLL);
            }
            Err(e) => return Err(e.into()),
        }
    };
    // one PX4 per simulator: a second one connecting is refused at once (it
    // sat in the backlog, silent, until this run ended)
    drop(listener);
    stream.set_nonblocking(false)?;
    stream.set_nodelay(true)?;
    writeln!(log, "px4-sim: connected: {peer}")?;
    let mut link = Link {
        stream,
        parser: Parser::new(None, 0),
        counters: Counters::default(),
        buf: Vec::new(),
        pending: Default::default(),
        seq: 0,
        tlog,
        ignore_stamps: false,
    };
    let mut lockstep = false;
    let mut lock_start: Option<(Instant, u64)> = None;
    // the first step at or past the duration, as ardupilot-sim stops (rounded,
    // a duration under half a step ran none); a step count within 1e-9 of a
    // whole one is that one (0.24 s / 4 ms is 59.99… in floating point)
    let max_ticks = cfg
        .duration
        .map(|d| ((d / PX4_DT) - 1e-9).ceil().max(1.0) as u64);
    let free_start = Instant::now();
    let mut free_ticks = 0u64;
    let mut send = true;
    'run: loop {
        if max_ticks.is_some_and(|m| sim.ticks >= m) || cfg.stop.load(Ordering::Relaxed) {
            break;
        }
        if send {
            match link.send(&sim.outgoing(), sim.time_us()) {
                Ok(()) => {}
                // PX4 went away (shut down): the run ends as when it closes
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::BrokenPipe
                            | ErrorKind::ConnectionReset
                            | ErrorKind::ConnectionAborted
                    ) =>
                {
                    writeln!(log, "px4-sim: peer gone: {e}")?;
                    break;
                }
                Err(e) => return Err(e.into()),
            }
        }
        send = true;
        if lockstep {
            // exactly one step per reply; wait for it
            let mut heard = Instant::now();
            let mut stale = false;
            let got = loop {
                match drain(sim, &mut link, &mut lockstep, log)? {
                    Drained::Reply => break Wait::Reply,
                    Drained::Stale => {
                        stale = true;
                        continue; // more may be queued
                    }
                    Drained::Nothing => {}
                }
                if cfg.stop.load(Ordering::Relaxed) {
                    break Wait::Closed;
                }
                link.stream
                    .set_read_timeout(Some(cfg.lost_after.min(crate::STOP_POLL)))?;
                match link.fill() {
                    Ok(true) => heard = Instant::now(),
                    Ok(false) => break Wait::Closed,
                    Err(e)
                        if matches!(
                            e.kind(),
                            // a signal (Interrupted): the loop looks at the stop flag
                            ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                        ) =>
                    {
                        if heard.elapsed() < cfg.lost_after {
                            continue;
                        }
                        heard = Instant::now();
                        if link.resync() {
                            writeln!(
                                log,
                                "px4-sim: dropped: an incomplete frame waited {:.1} s for its end at t = {} us",
                                cfg.lost_after.as_secs_f64(),
                                sim.time_us()
                            )?;
                            continue;
                        }
                        if stale {
                            // nothing came after a reply stamped before the latest
                            // sensor message: this peer does not stamp with its
                            // lockstep clock (PX4 does); that reply was the answer
                            link.ignore_stamps = true;
                            writeln!(
                                log,
                                "px4-sim: a reply stamped before its sensor message, then nothing for {:.1} s at t = {} us: taken as the answer; replies are no longer judged by their stamps",
                                cfg.lost_after.as_secs_f64(),
                                sim.time_us()
                            )?;
                            break Wait::Reply;
                        }
                        sim.stats.lost_peer_reports += 1;
                        writeln!(
                            log,
                            "px4-sim: lost peer: no actuator reply for {:.1} s at t = {} us; waiting",
                            cfg.lost_after.as_secs_f64(),
                            sim.time_us()
                        )?;
                    }
                    Err(e) if e.kind() == ErrorKind::ConnectionReset => break Wait::Closed,
                    Err(e) => return Err(e.into()),
                }
            };
            if let Wait::Closed = got {
                // (also the way out on SIGINT or SIGTERM, which is not the peer's doing)
                if !cfg.stop.load(Ordering::Relaxed) {
                    let t = sim.time_us();
                    writeln!(log, "px4-sim: the peer closed the connection at t = {t} us")?;
                }
                break 'run;
            }
            sim.stats.lockstep_steps += 1;
        } else {
            // free-run at real time until the first lockstep reply
            free_ticks += 1;
            let deadline = free_start + Duration::from_micros(free_ticks * STEP_US);
            loop {
                match drain(sim, &mut link, &mut lockstep, log)? {
                    Drained::Stale => {
                        // wait (in lockstep) for the reply to the latest sensor message
                        send = false;
                        continue 'run;
                    }
                    Drained::Reply if lockstep => {
                        sim.stats.lockstep_steps += 1;
                        break;
                    }
                    _ => {}
                }
                let now = Instant::now();
                if now >= deadline {
                    break;
                }
                link.stream.set_read_timeout(Some(deadline - now))?;
                match link.fill() {
                    Ok(true) => {}
                    Err(e)
                        if matches!(
                            e.kind(),
                            // a signal (Interrupted): the loop looks at the stop flag
                            ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted
                        ) =>
                    {
                        break
                    }
                    Ok(false) => {
                        let t = sim.time_us();
                        writeln!(log, "px4-sim: the peer closed the connection at t = {t} us")?;
                        break 'run;
                    }
                    Err(e) if e.kind() == ErrorKind::ConnectionReset => {
                        writeln!(log, "px4-sim: peer gone: {e}")?;
                        break 'run;
                    }
                    Err(e) => return Err(e.into()),
                }
            }
        }
        if lockstep && lock_start.is_none() {
            lock_start = Some((Instant::now(), sim.ticks));
        }
        if let StepStatus::Crashed { impact_speed } = sim.step() {
            let c = sim.plant.params.crash_speed;
            writeln!(
                log,
                "{}",
                crate::crash_line("px4-sim", impact_speed, c, sim.time_us())
            )?;
        }
    }
    if let Some(w) = &mut link.tlog {
        w.flush()?;
    }
    let (wall, lsteps) = lock_start
        .map(|(i, k)| (i.elapsed().as_secs_f64(), sim.ticks - k))
        .unwrap_or((0.0, 0));
    let lockstep_sim_s = lsteps as f64 * PX4_DT;
    Ok(Summary {
        sim_time_s: sim.ticks as f64 * PX4_DT,
        lockstep_sim_s,
        lockstep_wall_s: wall,
        speedup: if wall > 0.0 {
            lockstep_sim_s / wall
        } else {
            0.0
        },
        stats: sim.stats.clone(),
        frames: link.counters.snapshot(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sim() -> Px4Sim {
        Px4Sim::new(
            QuadParams::iris(),
            AirframeMap::default(),
            SensorParams::default().noiseless(),
            1,
        )
    }

    fn controls(u: f32, armed: bool) -> HIL_ACTUATOR_CONTROLS_DATA {
        let mut c = [0.0f32; 16];
        c[..4].fill(u);
        HIL_ACTUATOR_CONTROLS_DATA {
            time_usec: 0,
            flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
            controls: c,
            mode: if armed {
                MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED
            } else {
                MavModeFlag::empty()
            },
        }
    }

    #[test]
    fn sensor_groups_rates_and_exact_readings_at_rest() {
        let mut s = sim();
        let mut n = [0u32; 4];
        let mut times = Vec::new();
        for _ in 0..250 {
            for m in s.outgoing() {
                match m {
                    MavMessage::HIL_SENSOR(h) => {
                        let f = h.fields_updated.bits();
                        // only whole groups
                        for g in [ACCEL, GYRO, MAG, BARO] {
                            assert!(f & g == 0 || f & g == g, "{f:#x}");
                        }
                        assert_eq!(f & (ACCEL | GYRO), ACCEL | GYRO);
                        n[0] += (f & MAG != 0) as u32;
                        n[1] += (f & BARO != 0) as u32;
                        times.push(h.time_usec);
                        assert!((h.zacc + 9.81).abs() < 1e-5 && h.xacc == 0.0 && h.xgyro == 0.0);
                        if f & BARO != 0 {
                            assert!((h.abs_pressure - 955.98).abs() < 0.01);
                        }
                        if f & MAG != 0 {
                            let b = (h.xmag.powi(2) + h.ymag.powi(2) + h.zmag.powi(2)).sqrt();
                            assert!((b - 0.48).abs() < 1e-6);
                        }
                    }
                    MavMessage::HIL_GPS(g) => {
                        n[2] += 1;
                        assert_eq!((g.lat, g.lon, g.alt), (473977420, 85455940, 488000));
                    }
                    MavMessage::HEARTBEAT(_) => n[3] += 1,
                    _ => {}
                }
            }
            s.step();
        }
        // t = 4 ms .. 1 s: every stream at the first step, then 100 mag (one per
        // 10 ms crossed on the 4 ms grid), 50 baro, 5 GPS (none at the first step:
        // the 120 ms delay) and 1 heartbeat
        assert_eq!(n, [101, 51, 5, 2]);
        assert!(times.windows(2).all(|w| w[1] - w[0] == STEP_US));
    }

    #[test]
    fn instance_ports_follow_px4_and_ardupilot() {
        assert_eq!((port(0), port(3)), (Some(4560), Some(4563)));
        assert_eq!(
            (crate::ardupilot::port(0), crate::ardupilot::port(2)),
            (Some(9002), Some(9022))
        );
        // past 65535: none (they wrapped, to 4559 and 9006)
        assert_eq!((port(60975), port(60976)), (Some(65535), None));
        assert_eq!(crate::ardupilot::port(6554), None);
    }

    #[test]
    fn bad_controls_are_dropped_and_the_previous_outputs_held() {
        let mut s = sim();
        s.apply(&controls(0.7, true)).unwrap();
        let held = s.omega_x;
        let mut bad = controls(0.7, true);
        bad.controls[2] = f32::NAN;
        assert!(s.apply(&bad).unwrap_err().contains("controls[2]"));
        bad.controls[2] = 3.0;
        assert!(s.apply(&bad).is_err());
        assert_eq!(s.omega_x, held);
        assert_eq!((s.stats.actuator_msgs, s.stats.actuator_rejected), (3, 2));
        // logged: the first, then one a simulated second with the count between
        let e = "HIL_ACTUATOR_CONTROLS.controls[2] = NaN";
        assert_eq!(s.drop_line(e).as_deref(), Some(e));
        assert_eq!(s.drop_line(e), None);
        s.ticks += 250;
        assert_eq!(
            s.drop_line(e).unwrap(),
            format!("{e} (1 more since the last line)")
        );
        // a disarm is taken whatever its controls hold: the motors stop
        let mut off = controls(0.7, false);
        off.controls[0] = f32::NAN;
        off.controls[1] = 3.0;
        s.apply(&off).unwrap();
        assert!(!s.armed && s.omega_x == [0.0; 4]);
        assert_eq!(s.stats.actuator_rejected, 2);
    }

    #[test]
    fn full_outputs_climb_and_disarmed_stays_on_the_ground() {
        let mut s = sim();
        s.apply(&controls(1.0, false)).unwrap();
        for _ in 0..100 {
            s.step();
        }
        assert_eq!(s.plant.x[2], 0.0);
        s.apply(&controls(0.9, true)).unwrap();
        for _ in 0..250 {
            s.step();
        }
        assert!(s.plant.x[2] > 1.0, "{}", s.plant.x[2]);
        // level climb: no rotation
        assert!(s.plant.x[3].abs() < 1e-9 && s.plant.x[4].abs() < 1e-9);
    }
}
