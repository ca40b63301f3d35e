//! PX4 emulation around the model crate's [`ClosedLoop`]. Pure logic: MAVLink
//! in ([`Vehicle::handle`]), one control period ([`Vehicle::tick`]), MAVLink
//! out ([`Vehicle::out`]). No sockets here: `lib.rs` moves the frames.
//!
//! This file holds the state, the dispatch of an incoming message to its
//! sub-protocol (after `security.rs` has let it through) and the control
//! period with the per-mode targets. The sub-protocols:
//! `commands.rs` (COMMAND_LONG/INT, SET_MODE, arming, modes), `offboard.rs`
//! (SET_POSITION_TARGET_LOCAL_NED/GLOBAL_INT, SET_ATTITUDE_TARGET), `nav.rs`
//! (the navigator's commands: reposition, speed, altitude, yaw, region of
//! interest, pause, home, the return destination), `orbit.rs` (DO_ORBIT), `system.rs` (reboot, shutdown, flight termination,
//! motor test, calibration, pre-arm checks, flight information),
//! `mission.rs` (the mission protocol for the mission, fence and rally
//! lists), `mission_flight.rs` (flying the mission items), `fence.rs` (the
//! geofence from the fence list), `param_protocol.rs` (PARAM_* over the table
//! in `crate::params`), `streams.rs` (per-link
//! streams, SET/GET_MESSAGE_INTERVAL, REQUEST_MESSAGE), `telemetry.rs` (the
//! message builder, TIMESYNC, PING, FTP), `sensors.rs` (IMU, baro, odometry,
//! range finder) and `failsafe.rs` (link loss, geofence breach, crash, auto-disarm,
//! battery).

use std::sync::Arc;

use mavlink::dialects::common::*;
use mavlink::Message;
use rotorsim_model::controller::Setpoint;
use rotorsim_model::params::ParamTable;
use rotorsim_model::quadrotor::{MixOutput, QuadParams};
use rotorsim_model::{ClosedLoop, Plant};

use crate::codec::{inc, Counters, Decoded, Inbound, COMPONENT_ID};
use crate::frames::{self, Home};
use crate::params::ParamStore;
use crate::prefilter::{AxisTarget, Prefilter};

mod commands;
mod failsafe;
mod fence;
#[cfg(test)]
mod message_fuzz;
mod mission;
mod mission_flight;
mod nav;
mod offboard;
mod orbit;
mod param_protocol;
mod security;
pub mod sensors;
mod streams;
mod system;
mod telemetry;
#[cfg(test)]
mod test_util;

pub use commands::Mode;
use security::{for_this_component, is_mission_message};
pub use security::{is_state_changing, Security};

/// An outgoing message: `link` None = every link.
#[derive(Clone, Debug)]
pub struct Out {
    pub link: Option<usize>,
    pub msg: OutMsg,
}

#[derive(Clone, Debug)]
pub enum OutMsg {
    Msg(Box<MavMessage>),
    /// COMMAND_ACK for a command id outside the dialect.
    RawAck {
        command: u16,
        result: u8,
        target: (u8, u8),
    },
}

/// What to do on GCS link loss (CLI default; parameter NAV_DLL_ACT at run time).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GcsLoss {
    Off,
    Hold,
    Land,
}

/// Log lines per window of [`LOG_WINDOW`] simulated seconds.
const LOG_LINES: u32 = 50;
/// The log budget's window [s].
const LOG_WINDOW: f64 = 10.0;

#[derive(Clone, Debug)]
pub struct VehicleConfig {
    /// MAVLink system id (PX4 instance N: N + 1).
    pub system_id: u8,
    pub home: Home,
    pub security: Security,
    pub gcs_loss: GcsLoss,
    pub links: usize,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum RtlPhase {
    Climb,
    Return,
    Descend,
}

/// The vehicle's one closed loop; its plant is chosen at start-up (the native
/// [`rotorsim_model::QuadPlant`] or an imported one, see `crate::PlantSource`).
pub type VehicleLoop = ClosedLoop<Box<dyn Plant>>;

pub struct Vehicle {
    pub cl: VehicleLoop,
    pub pf: Prefilter,
    pub params: ParamStore,
    pub cfg: VehicleConfig,
    pub counters: Arc<Counters>,
    pub out: Vec<Out>,
    /// Control periods run so far; the time is `ticks · control_dt` ([`Vehicle::t`]).
    ticks: u64,
    pub armed: bool,
    /// Controller running (in the air or taking off).
    pub flying: bool,
    pub mode: Mode,
    pub crashed: bool,
    armed_at: f64,
    landed_at: Option<f64>,
    touchdown_since: Option<f64>,
    hold_pos: [f64; 3],
    takeoff_target: [f64; 3],
    land_xy: [f64; 2],
    rtl_phase: RtlPhase,
    ob: offboard::Offboard,
    nav: nav::Nav,
    sys: system::SystemState,
    /// The geofence built from the stored fence list.
    geofence: fence::Geofence,
    /// The vehicle is outside the fence (the breach action has run).
    fence_breached: bool,
    mission: mission::Missions,
    /// The current mission item.
    pub mission_seq: usize,
    /// One stream table per link (PX4: one mavlink instance per link).
    streams: Vec<streams::LinkStreams>,
    /// Unix time [µs] at simulated time 0 (SYSTEM_TIME); `lib.rs` sets it
    /// from the wall clock at start, 0 keeps unit tests deterministic.
    pub epoch_us: u64,
    link: failsafe::LinkWatch,
    battery: failsafe::Battery,
    /// Log lines left in the current window of [`LOG_WINDOW`] simulated
    /// seconds (the window's index), and the lines it suppressed.
    log_budget: u32,
    log_window: u64,
    log_suppressed: u64,
    last_warn: f64,
    /// The `id` of the last chunked STATUSTEXT (0 is a text in one message).
    text_id: u16,
    /// Log lines go here when set (see [`Vehicle::emit`]).
    pub log_tx: Option<std::sync::mpsc::Sender<String>>,
}

/// The plant's own parameters where it exposes them (the native plant), else
/// the nominal ones the mixer uses (an imported plant keeps its own inside).
fn plant_params(cl: &VehicleLoop) -> &QuadParams {
    cl.plant.params().unwrap_or(&cl.mixer_params)
}

impl Vehicle {
    /// See [`plant_params`].
    pub fn plant_params(&self) -> &QuadParams {
        plant_params(&self.cl)
    }

    pub fn new(cl: VehicleLoop, cfg: VehicleConfig, counters: Arc<Counters>) -> Self {
        let c = &cl.controller;
        let gv: Vec<f64> = (0..c.gain_vars().len())
            .map(|i| c.gain(i).unwrap_or(f64::NAN))
            .collect();
        let pv: Vec<f64> = (0..QuadParams::VARS.len())
            .map(|i| plant_params(&cl).get(i).unwrap_or(f64::NAN))
            .collect();
        let params = ParamStore::new(c.gain_vars(), &gv, QuadParams::VARS, &pv);
        let s = cl.plant.state();
        let pf = Prefilter::new([s[0], s[1], s[2]], s[5]);
        let streams = streams::per_link(cfg.links);
        let mut v = Vehicle {
            cl,
            pf,
            params,
            cfg,
            counters,
            out: Vec::new(),
            ticks: 0,
            armed: false,
            flying: false,
            mode: Mode::Hold,
            crashed: false,
            armed_at: 0.0,
            landed_at: None,
            touchdown_since: None,
            hold_pos: [s[0], s[1], s[2]],
            takeoff_target: [0.0; 3],
            land_xy: [0.0; 2],
            rtl_phase: RtlPhase::Climb,
            ob: offboard::Offboard::new(),
            nav: nav::Nav::new([s[0], s[1], 0.0]),
            sys: system::SystemState::default(),
            geofence: fence::Geofence::default(),
            fence_breached: false,
            mission: mission::Missions::default(),
            mission_seq: 0,
            streams,
            epoch_us: 0,
            link: failsafe::LinkWatch::default(),
            battery: failsafe::Battery::default(),
            log_budget: LOG_LINES,
            log_window: 0,
            log_suppressed: 0,
            last_warn: -10.0,
            text_id: 0,
            log_tx: None,
        };
        let dll = match v.cfg.gcs_loss {
            GcsLoss::Off => 0.0,
            GcsLoss::Hold => 1.0,
            GcsLoss::Land => 3.0,
        };
        v.params.set_own("NAV_DLL_ACT", dll);
        v.params.set_own("MAV_SYS_ID", v.cfg.system_id as f64);
        v.apply_limits();
        v.text(
            MavSeverity::MAV_SEVERITY_INFO,
            "rotorsim bridge: simulated vehicle (not PX4), PX4-compatible MAVLink",
        );
        v
    }

    /// Simulation time [s]: a whole number of control periods, never accumulated.
    pub fn t(&self) -> f64 {
        self.ticks as f64 * self.cl.control_dt
    }

    /// A log line, at most [`LOG_LINES`] per [`LOG_WINDOW`] simulated seconds:
    /// a flood of bad frames cannot fill the disk, and the state events after
    /// it (modes, arming) are logged again from the next window on.
    fn log(&mut self, s: &str) {
        let window = (self.t() / LOG_WINDOW) as u64;
        if window != self.log_window {
            if self.log_suppressed > 0 {
                self.emit(format!(
                    "rotorsim-bridge t={:.3}: {} log lines suppressed in the last window; see the counters in --stats",
                    self.t(),
                    self.log_suppressed
                ));
            }
            (self.log_window, self.log_budget, self.log_suppressed) = (window, LOG_LINES, 0);
        }
        if self.log_budget > 0 {
            self.log_budget -= 1;
            self.emit(format!("rotorsim-bridge t={:.3}: {s}", self.t()));
            if self.log_budget == 0 {
                self.emit(format!(
                    "rotorsim-bridge: log budget of {LOG_LINES} lines per {LOG_WINDOW} s exhausted; see the counters in --stats"
                ));
            }
        } else {
            self.log_suppressed += 1;
        }
    }

    /// A log line: to the logger thread when there is one (the control thread
    /// never writes to stderr itself: a slow terminal or disk would stall it).
    fn emit(&self, line: String) {
        match &self.log_tx {
            Some(tx) => {
                let _ = tx.send(line);
            }
            None => eprintln!("{line}"),
        }
    }

    // ---------------------------------------------------------------- output

    fn send(&mut self, link: Option<usize>, msg: MavMessage) {
        self.out.push(Out {
            link,
            msg: OutMsg::Msg(Box::new(msg)),
        });
    }

    fn raw_ack(&mut self, link: usize, command: u16, result: MavResult, target: (u8, u8)) {
        self.out.push(Out {
            link: Some(link),
            msg: OutMsg::RawAck {
                command,
                result: result as u8,
                target,
            },
        });
    }

    /// A STATUSTEXT to every link. A text longer than the 50-byte field goes
    /// as MAVLink 2 chunks (the STATUSTEXT spec, as PX4 sends them): one
    /// non-zero `id` for all, `chunk_seq` from 0, 50 bytes each (the bytes are
    /// joined again, so a character may straddle two chunks) but the last,
    /// which is shorter (an empty one after a text that fills its last chunk):
    /// the NUL that ends the text ends the sequence.
    pub fn text(&mut self, severity: MavSeverity, s: &str) {
        self.emit(format!("rotorsim-bridge t={:.3}: {s}", self.t()));
        let bytes = s.as_bytes();
        let mut chunks: Vec<&[u8]> = bytes.chunks(50).collect();
        let id = if bytes.len() > 50 {
            if bytes.len().is_multiple_of(50) {
                chunks.push(&[]);
            }
            self.text_id = self.text_id.checked_add(1).unwrap_or(1);
            self.text_id
        } else {
            0
        };
        if chunks.is_empty() {
            chunks.push(&[]);
        }
        for (k, c) in chunks.iter().enumerate() {
            let mut text = [0u8; 50];
            text[..c.len()].copy_from_slice(c);
            self.send(
                None,
                MavMessage::STATUSTEXT(STATUSTEXT_DATA {
                    severity,
                    text: text.into(),
                    id,
                    chunk_seq: k as u8,
                }),
            );
        }
    }

    fn reject_value(&mut self, what: &str) {
        inc(&self.counters.rejected_values);
        self.log(&format!("rejected {what}: NaN or out-of-range value"));
    }

    // ---------------------------------------------------------------- state helpers

    fn pos(&self) -> [f64; 3] {
        let s = self.cl.plant.state();
        [s[0], s[1], s[2]]
    }

    /// Where the vehicle is meant to be: the reference when flying, else the plant.
    fn ref_or_pos(&self) -> [f64; 3] {
        if self.flying {
            self.pf.sp.pos
        } else {
            self.pos()
        }
    }

    /// A client asked the bridge to stop (PREFLIGHT_REBOOT_SHUTDOWN param1 = 2).
    pub fn shutdown_requested(&self) -> bool {
        self.sys.shutdown_requested
    }

    /// Horizontal and vertical distance of the vehicle from the reference it holds.
    pub fn tracking_error(&self) -> f64 {
        dist(self.pos(), self.pf.sp.pos)
    }

    pub fn ned_position(&self) -> [f64; 3] {
        frames::enu_to_ned(self.pos())
    }

    // ---------------------------------------------------------------- input

    /// Handle one decoded frame (security policy first), then hand it to its
    /// sub-protocol.
    pub fn handle(&mut self, m: Inbound) {
        let from = (m.sysid, m.compid);
        let link = m.link;
        let me = self.cfg.system_id;
        if m.sysid == me && m.compid == COMPONENT_ID {
            return; // our own echo
        }
        if is_state_changing(m.msgid) && !self.authorized(&m) {
            return self.refuse(&m);
        }
        let msg = match m.msg {
            Decoded::UnknownCommand {
                command,
                target_system,
                target_component,
                ..
            } => {
                if (target_system == me || target_system == 0)
                    && matches!(target_component, 0 | COMPONENT_ID)
                {
                    inc(&self.counters.commands);
                    inc(&self.counters.commands_unsupported);
                    self.raw_ack(link, command, MavResult::MAV_RESULT_UNSUPPORTED, from);
                }
                return;
            }
            Decoded::Msg(b) => *b,
        };
        let for_us = match msg.target_system_id() {
            Some(ts) => ts == me || ts == 0,
            None => true,
        };
        if !for_us || !for_this_component(&msg) {
            inc(&self.counters.drop_not_for_us);
            return;
        }
        use MavMessage as M;
        match msg {
            M::HEARTBEAT(h) => self.gcs_heartbeat(&h),
            M::COMMAND_LONG(_) | M::COMMAND_INT(_) | M::SET_MODE(_) => {
                self.on_command(link, from, msg)
            }
            M::SET_POSITION_TARGET_LOCAL_NED(d) => self.position_target(&d),
            M::SET_POSITION_TARGET_GLOBAL_INT(d) => self.global_position_target(&d),
            M::SET_ATTITUDE_TARGET(d) => self.attitude_target(&d),
            M::PARAM_REQUEST_LIST(_) | M::PARAM_REQUEST_READ(_) | M::PARAM_SET(_) => {
                self.on_param(link, msg)
            }
            msg if is_mission_message(&msg) => self.on_mission(link, from, msg),
            M::FILE_TRANSFER_PROTOCOL(_) | M::TIMESYNC(_) | M::PING(_) => {
                self.on_link_service(link, from, msg)
            }
            M::SET_GPS_GLOBAL_ORIGIN(d) => self.set_gps_origin(&d),
            M::SETUP_SIGNING(_) => {
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "SETUP_SIGNING refused: keys come from --signing-key-file or the environment",
                );
            }
            _ => {}
        }
    }

    // ---------------------------------------------------------------- the control period

    /// One control period of the simulation plus the vehicle logic.
    pub fn tick(&mut self) {
        let dt = self.cl.control_dt;
        self.ticks += 1;
        self.failsafes();
        self.upload_timeouts();

        if self.flying {
            let target = self.targets();
            let (yaw_t, yaw_rate_ff) = match self.mode {
                Mode::Offboard => self.offboard_yaw(dt),
                _ => self.nav_yaw(),
            };
            self.nav_limits();
            self.pf.step_yaw_rate(&target, yaw_t, yaw_rate_ff, dt);
            let sp = Setpoint {
                attitude: if self.mode == Mode::Offboard {
                    self.ob.attitude
                } else {
                    None
                },
                ..self.pf.sp
            };
            let st = self.cl.step(&sp, &[0.0; 6]);
            self.check_status(st);
            self.landing_detector();
        } else {
            // on the ground (or falling, disarmed): rotors at idle when armed, a
            // motor under test at its throttle, else stopped
            let idle = if self.armed {
                0.3 * self.plant_params().hover_omega()
            } else {
                0.0
            };
            let omega = self.motor_test_speeds([idle; 4]);
            let cmd = MixOutput::of_rotor_speeds(self.plant_params(), &omega);
            let st = self.cl.plant.advance(&cmd, &[0.0; 6], dt, self.cl.substeps);
            self.check_status(st);
        }
        self.auto_disarm();
        self.battery_step(dt);
        self.streams_due();
    }

    /// The position targets of this period for the current mode.
    fn targets(&mut self) -> [AxisTarget; 3] {
        let here = self.pos();
        match self.mode {
            Mode::Hold => hold(self.hold_pos),
            Mode::Takeoff => {
                let t = self.takeoff_target;
                let s = self.cl.plant.state();
                if (here[2] - t[2]).abs() < 0.1 && s[8].abs() < 0.2 {
                    self.text(MavSeverity::MAV_SEVERITY_INFO, "Takeoff complete, holding");
                    self.hold_pos = t;
                    self.set_mode(Mode::Hold);
                }
                hold(t)
            }
            Mode::Land => self.descend_at(self.land_xy),
            Mode::Rtl => {
                // return altitude above home, never below the current reference
                let dest = self.nav.rtl_dest;
                let alt =
                    (self.nav.home[2] + self.params.get("RTL_RETURN_ALT")).max(self.pf.sp.pos[2]);
                match self.rtl_phase {
                    RtlPhase::Climb => {
                        if here[2] > alt - 0.3 {
                            self.rtl_phase = RtlPhase::Return;
                        }
                        hold([self.pf.sp.pos[0], self.pf.sp.pos[1], alt])
                    }
                    RtlPhase::Return => {
                        if (here[0] - dest[0]).hypot(here[1] - dest[1]) < 0.5 {
                            self.rtl_phase = RtlPhase::Descend;
                            self.land_xy = [dest[0], dest[1]];
                        }
                        hold([dest[0], dest[1], alt])
                    }
                    RtlPhase::Descend => self.descend_at([dest[0], dest[1]]),
                }
            }
            Mode::Orbit => self.orbit_target(),
            Mode::Mission => self.mission_target(),
            Mode::Offboard => self.ob.target,
        }
    }

    /// Hold `xy` and sink at MPC_LAND_SPEED.
    fn descend_at(&self, xy: [f64; 2]) -> [AxisTarget; 3] {
        let v = self.params.get("MPC_LAND_SPEED");
        [
            AxisTarget::Position {
                pos: xy[0],
                vel: 0.0,
            },
            AxisTarget::Position {
                pos: xy[1],
                vel: 0.0,
            },
            AxisTarget::Velocity(-v),
        ]
    }

    fn landing(&self) -> bool {
        match self.mode {
            Mode::Land => true,
            Mode::Rtl => self.rtl_phase == RtlPhase::Descend,
            Mode::Mission => self.mission.land_started,
            _ => false,
        }
    }

    fn landing_detector(&mut self) {
        let s = self.cl.plant.state();
        let down = self.landing() || (self.mode == Mode::Offboard && self.pf.sp.vel[2] < 0.0);
        let t = self.t();
        if down && s[2] < 0.02 && s[8].abs() < 0.3 {
            let since = *self.touchdown_since.get_or_insert(t);
            if t - since > 0.3 {
                self.flying = false;
                self.touchdown_since = None;
                self.landed_at = Some(t);
                if self.mode == Mode::Mission && self.mission.land_started {
                    self.item_reached();
                    self.mission.land_started = false;
                }
                self.text(MavSeverity::MAV_SEVERITY_INFO, "Landing detected");
            }
        } else {
            self.touchdown_since = None;
        }
    }
}

/// Hold position `p` on every axis.
pub(super) fn hold(p: [f64; 3]) -> [AxisTarget; 3] {
    std::array::from_fn(|i| AxisTarget::Position {
        pos: p[i],
        vel: 0.0,
    })
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::test_util::*;

    /// A flood's log lines spent the budget for the rest of the run, and the
    /// mode changes after it were never logged: the budget is per window.
    #[test]
    fn the_log_budget_is_spent_per_window_and_the_next_window_counts_what_it_suppressed() {
        let mut v = vehicle();
        let (tx, rx) = std::sync::mpsc::channel();
        v.log_tx = Some(tx);
        for k in 0..80 {
            v.log(&format!("bad set-point {k}"));
        }
        let first: Vec<String> = rx.try_iter().collect();
        assert_eq!(first.len(), 51, "{first:?}");
        assert!(first[50].contains("log budget of 50 lines per 10 s exhausted"));
        // the next window (ticks set directly: time is a step count)
        v.ticks = (10.0 / v.cl.control_dt).round() as u64;
        v.log("mode TAKEOFF");
        let next: Vec<String> = rx.try_iter().collect();
        assert_eq!(next.len(), 2, "{next:?}");
        assert!(next[0]
            .ends_with("30 log lines suppressed in the last window; see the counters in --stats"));
        assert!(next[1].ends_with("mode TAKEOFF"));
    }

    #[test]
    fn a_long_statustext_goes_in_chunks() {
        use mavlink::dialects::common::*;
        let mut v = vehicle();
        let texts_sent = |v: &super::Vehicle| -> Vec<(u16, u8, Vec<u8>)> {
            sent(v)
                .filter_map(|m| match m {
                    MavMessage::STATUSTEXT(t) => {
                        let n = t.text.iter().position(|&b| b == 0).unwrap_or(50);
                        Some((t.id, t.chunk_seq, t.text[..n].to_vec()))
                    }
                    _ => None,
                })
                .collect()
        };
        // (the start-up text, 70 bytes, took id 1)
        let long = format!("{}é{}", "a".repeat(49), "b".repeat(60));
        for (s, ids) in [
            ("short".to_string(), vec![0]),
            ("x".repeat(50), vec![0]),
            (long.clone(), vec![2, 2, 2]),
            ("y".repeat(100), vec![3, 3, 3]),
        ] {
            v.out.clear();
            v.text(MavSeverity::MAV_SEVERITY_INFO, &s);
            let got = texts_sent(&v);
            println!("{got:?}");
            assert_eq!(got.iter().map(|c| c.0).collect::<Vec<_>>(), ids);
            assert!(got.iter().enumerate().all(|(k, c)| c.1 as usize == k));
            // every chunk but the last is full, the last is not (unless alone)
            let n = got.len();
            assert!(got[..n - 1].iter().all(|c| c.2.len() == 50));
            assert!(n == 1 || got[n - 1].2.len() < 50);
            let joined: Vec<u8> = got.iter().flat_map(|c| c.2.clone()).collect();
            assert_eq!(String::from_utf8(joined).unwrap(), s);
        }
    }

    #[test]
    fn time_is_a_whole_number_of_periods() {
        let mut v = vehicle();
        run(&mut v, 1.0);
        let n = (1.0 / v.cl.control_dt) as u64;
        assert_eq!(v.t(), n as f64 * v.cl.control_dt);
    }
}
