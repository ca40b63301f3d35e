//! COMMAND_LONG / COMMAND_INT / SET_MODE: arming, take-off, land, RTL, the PX4
//! flight modes and the mode changes every other part of the vehicle uses.

use mavlink::dialects::common::*;

use super::{RtlPhase, Vehicle};
use crate::codec::inc;

/// Force value of ARM_DISARM param2 (PX4).
const FORCE_MAGIC: f32 = 21196.0;

/// PX4 flight modes we emulate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    Takeoff,
    Hold,
    Mission,
    Rtl,
    Land,
    Offboard,
    /// PX4's orbit (POSCTL sub-mode ORBIT), entered only by DO_ORBIT.
    Orbit,
}

impl Mode {
    /// PX4 custom_mode = main << 16 | sub << 24.
    pub fn custom_mode(self) -> u32 {
        let (main, sub) = match self {
            Mode::Takeoff => (4, 2),
            Mode::Hold => (4, 3),
            Mode::Mission => (4, 4),
            Mode::Rtl => (4, 5),
            Mode::Land => (4, 6),
            Mode::Offboard => (6, 0),
            Mode::Orbit => (3, 1),
        };
        (main << 16) | (sub << 24)
    }

    pub fn from_px4(main: u32, sub: u32) -> Option<Mode> {
        match (main, sub) {
            (4, 2) => Some(Mode::Takeoff),
            (4, 3) => Some(Mode::Hold),
            (4, 4) => Some(Mode::Mission),
            (4, 5) => Some(Mode::Rtl),
            (4, 6) => Some(Mode::Land),
            (6, _) => Some(Mode::Offboard),
            (3, 1) => Some(Mode::Orbit),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Mode::Takeoff => "TAKEOFF",
            Mode::Hold => "HOLD",
            Mode::Mission => "MISSION",
            Mode::Rtl => "RTL",
            Mode::Land => "LAND",
            Mode::Offboard => "OFFBOARD",
            Mode::Orbit => "ORBIT",
        }
    }
}

/// How a sub-protocol answered a command.
pub(super) enum Answer {
    /// Acknowledge with this result.
    Ack(MavResult),
    /// The ACK and what follows it are queued already.
    Sent,
}

impl Vehicle {
    /// COMMAND_LONG, COMMAND_INT and SET_MODE (the dispatch sends only these).
    pub(super) fn on_command(&mut self, link: usize, from: (u8, u8), msg: MavMessage) {
        match msg {
            MavMessage::COMMAND_LONG(c) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7,
                ];
                self.command(link, from, c.command, p, None);
            }
            MavMessage::COMMAND_INT(c) => {
                let p = [
                    c.param1, c.param2, c.param3, c.param4, c.x as f32, c.y as f32, c.z,
                ];
                self.command(link, from, c.command, p, Some((c.x, c.y, c.frame)));
            }
            // PX4 turns SET_MODE into a DO_SET_MODE from outside, which its
            // commander acknowledges (MavlinkReceiver::handle_message_set_mode)
            MavMessage::SET_MODE(s) => {
                let main = (s.custom_mode >> 16) & 0xff;
                let sub = (s.custom_mode >> 24) & 0xff;
                let r = self.set_mode_command(s.base_mode.bits() as u32, main, sub);
                self.ack(link, from, MavCmd::MAV_CMD_DO_SET_MODE, r);
            }
            _ => {}
        }
    }

    pub(super) fn ack(&mut self, link: usize, from: (u8, u8), command: MavCmd, result: MavResult) {
        self.send(
            Some(link),
            MavMessage::COMMAND_ACK(COMMAND_ACK_DATA {
                command,
                result,
                progress: 0,
                result_param2: 0,
                target_system: from.0,
                target_component: from.1,
            }),
        );
    }

    fn command(
        &mut self,
        link: usize,
        from: (u8, u8),
        cmd: MavCmd,
        p: [f32; 7],
        int: Option<(i32, i32, MavFrame)>,
    ) {
        inc(&self.counters.commands);
        use MavCmd::*;
        use MavResult::*;
        let result = match cmd {
            MAV_CMD_COMPONENT_ARM_DISARM => {
                // PX4 Commander: param1 rounds to 1 (arm) or 0 (disarm), anything
                // else is unsupported; param2 rounds to the force value
                let forced = p[1].round() == FORCE_MAGIC;
                let action = p[0].round();
                if action == 1.0 {
                    self.arm()
                } else if action != 0.0 {
                    self.text(
                        MavSeverity::MAV_SEVERITY_CRITICAL,
                        &format!("Unsupported ARM_DISARM param: {:.3}", p[0]),
                    );
                    MAV_RESULT_UNSUPPORTED
                } else if self.flying && !forced {
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Disarming denied: not landed",
                    );
                    MAV_RESULT_DENIED
                } else {
                    self.disarm(if forced { "forced" } else { "command" });
                    MAV_RESULT_ACCEPTED
                }
            }
            MAV_CMD_NAV_TAKEOFF => self.takeoff_command(p[6], int.map(|i| i.2)),
            MAV_CMD_NAV_LAND => {
                self.start_land();
                MAV_RESULT_ACCEPTED
            }
            MAV_CMD_NAV_RETURN_TO_LAUNCH => self.start_rtl(),
            MAV_CMD_DO_SET_MODE => self.set_mode_command(p[0] as u32, p[1] as u32, p[2] as u32),
            MAV_CMD_MISSION_START => self.mission_start(p[0]),
            MAV_CMD_REQUEST_MESSAGE
            | MAV_CMD_SET_MESSAGE_INTERVAL
            | MAV_CMD_GET_MESSAGE_INTERVAL => {
                return self.stream_command(link, from, cmd, p);
            }
            MAV_CMD_REQUEST_PROTOCOL_VERSION => {
                self.ack(link, from, cmd, MAV_RESULT_ACCEPTED);
                self.send(Some(link), super::telemetry::protocol_version());
                return;
            }
            MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES => {
                self.ack(link, from, cmd, MAV_RESULT_ACCEPTED);
                let m = self.autopilot_version();
                self.send(Some(link), m);
                return;
            }
            _ => {
                let handled = match self.nav_command(link, from, cmd, &p, int) {
                    Some(r) => Some(r),
                    None => self.system_command(link, from, cmd, &p),
                };
                match handled {
                    Some(Answer::Ack(r)) => r,
                    Some(Answer::Sent) => return,
                    None => {
                        inc(&self.counters.commands_unsupported);
                        MAV_RESULT_UNSUPPORTED
                    }
                }
            }
        };
        self.ack(link, from, cmd, result);
    }

    /// NAV_TAKEOFF to `alt` (param7; NaN: MIS_TAKEOFF_ALT). COMMAND_INT carries
    /// its frame; COMMAND_LONG's param7 is AMSL (PX4). As PX4's navigator
    /// (Takeoff::set_takeoff_position), an altitude below home + MIS_TAKEOFF_ALT
    /// is raised to it, and the ground station told so.
    fn takeoff_command(&mut self, alt: f32, frame: Option<MavFrame>) -> MavResult {
        use MavResult::*;
        if !self.armed {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Takeoff denied: disarmed",
            );
            return MAV_RESULT_DENIED;
        }
        let min = self.params.get("MIS_TAKEOFF_ALT");
        let above_home = if alt.is_finite() {
            let local = match frame {
                Some(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT)
                | Some(MavFrame::MAV_FRAME_GLOBAL_RELATIVE_ALT_INT) => alt as f64,
                _ => alt as f64 - self.cfg.home.alt_m - self.nav.home[2],
            };
            // PX4 says nothing about a difference under 10 cm
            if local < min - 0.1 {
                self.text(
                    MavSeverity::MAV_SEVERITY_CRITICAL,
                    &format!("Using minimum takeoff altitude: {min:.2} m"),
                );
            }
            local.max(min)
        } else {
            self.text(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("Using minimum takeoff altitude: {min:.2} m"),
            );
            min
        };
        if above_home > 1000.0 {
            self.reject_value("takeoff altitude");
            return MAV_RESULT_DENIED;
        }
        let alt = self.takeoff_altitude(self.nav.home[2] + above_home);
        let pos = self.ref_or_pos();
        let target = [pos[0], pos[1], alt];
        if !self.in_fence(target) {
            self.fence_reject();
            return MAV_RESULT_DENIED;
        }
        self.start_flying();
        self.takeoff_target = target;
        self.set_mode(Mode::Takeoff);
        MAV_RESULT_ACCEPTED
    }

    /// DO_SET_MODE (base mode, PX4 main and sub mode) as PX4's commander reads it
    /// (Commander::handle_command). With MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, the
    /// main and sub mode, AUTO without a sub mode being MISSION; without it, the
    /// base mode alone: AUTO_ENABLED is MISSION, MANUAL_INPUT_ENABLED a manual
    /// mode. PX4's manual modes (MANUAL, ALTCTL, POSCTL, ACRO, STABILIZED) need a
    /// manual control input, which this vehicle has none of, and an AUTO sub-mode
    /// it lacks (follow-target, precision land) cannot be entered: PX4 answers a
    /// mode it cannot switch to TEMPORARILY_REJECTED, whatever stops it (OFFBOARD
    /// without a set-point stream, MISSION without a mission, also refused here).
    /// A request that names no mode changes nothing and is ACCEPTED, as PX4
    /// answers it.
    pub(super) fn set_mode_command(&mut self, base: u32, main: u32, sub: u32) -> MavResult {
        use MavResult::*;
        const CUSTOM_MODE_ENABLED: u32 = 1;
        const AUTO_ENABLED: u32 = 4;
        const MANUAL_INPUT_ENABLED: u32 = 64;
        const AUTO: u32 = 4;
        const MISSION: u32 = 4;
        let (main, sub) = if base & CUSTOM_MODE_ENABLED != 0 {
            (
                main,
                if main == AUTO && sub == 0 {
                    MISSION
                } else {
                    sub
                },
            )
        } else if base & AUTO_ENABLED != 0 {
            (AUTO, MISSION)
        } else if base & MANUAL_INPUT_ENABLED != 0 {
            return MAV_RESULT_TEMPORARILY_REJECTED;
        } else {
            return MAV_RESULT_ACCEPTED;
        };
        match main {
            // MANUAL, ALTCTL, POSCTL (whatever its sub-mode), ACRO, STABILIZED
            1 | 2 | 3 | 5 | 7 => MAV_RESULT_TEMPORARILY_REJECTED,
            4 | 6 if Mode::from_px4(main, sub).is_some() => match self.request_mode(main, sub) {
                MAV_RESULT_DENIED => MAV_RESULT_TEMPORARILY_REJECTED,
                r => r,
            },
            4 => MAV_RESULT_TEMPORARILY_REJECTED,
            _ => MAV_RESULT_ACCEPTED,
        }
    }

    pub(super) fn request_mode(&mut self, main: u32, sub: u32) -> MavResult {
        use MavResult::*;
        let Some(m) = Mode::from_px4(main, sub) else {
            return MAV_RESULT_UNSUPPORTED;
        };
        match m {
            // PX4: orbit is entered with DO_ORBIT only, not selectable as a mode
            Mode::Orbit => {
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "Orbit denied: it is entered with DO_ORBIT, not as a mode",
                );
                return MAV_RESULT_DENIED;
            }
            Mode::Offboard => {
                if !self.offboard_alive() {
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Offboard denied: no set-point stream",
                    );
                    return MAV_RESULT_DENIED;
                }
                if self.armed {
                    self.start_flying();
                }
                self.set_mode(Mode::Offboard);
            }
            Mode::Hold => self.enter_hold(),
            Mode::Land => self.start_land(),
            Mode::Rtl => return self.start_rtl(),
            Mode::Mission => {
                if self.mission.items[0].is_empty() {
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Mission denied: no mission uploaded",
                    );
                    return MAV_RESULT_DENIED;
                }
                self.mission.done = false;
                self.mission.land_started = false;
                if self.armed && !self.flying {
                    self.start_flying();
                }
                self.set_mode(Mode::Mission);
            }
            Mode::Takeoff => {
                if !self.armed {
                    self.text(
                        MavSeverity::MAV_SEVERITY_WARNING,
                        "Takeoff denied: not armed",
                    );
                    return MAV_RESULT_DENIED;
                }
                let pos = self.ref_or_pos();
                let alt =
                    self.takeoff_altitude(self.nav.home[2] + self.params.get("MIS_TAKEOFF_ALT"));
                self.start_flying();
                self.takeoff_target = [pos[0], pos[1], alt];
                self.set_mode(Mode::Takeoff);
            }
        }
        MAV_RESULT_ACCEPTED
    }

    /// A take-off to `alt` (z up, local) from where the vehicle is: in the
    /// air above it, the vehicle stays at its altitude, as PX4's navigator does
    /// (Takeoff::set_takeoff_position, "Already higher than takeoff altitude");
    /// it took the take-off down to `alt`.
    fn takeoff_altitude(&mut self, alt: f64) -> f64 {
        let here = self.pos()[2];
        if self.flying && here > alt {
            self.text(
                MavSeverity::MAV_SEVERITY_INFO,
                "Already higher than takeoff altitude",
            );
            here
        } else {
            alt
        }
    }

    fn arm(&mut self) -> MavResult {
        if self.sys.terminated {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Arming denied: flight terminated, reboot to clear",
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        if self.crashed {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Arming denied: vehicle crashed",
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        // PX4's battery arming check fails at the critical level and below
        if !self.armed && self.battery.warning >= super::failsafe::BatteryWarning::Critical {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                "Arming denied: battery level critical",
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        if !self.armed {
            self.armed = true;
            self.armed_at = self.t();
            self.landed_at = None;
            self.cl.controller.init();
            self.sys.flights += 1;
            self.home_at_arming();
            if self.mode == Mode::Offboard && self.offboard_alive() {
                // PX4: armed in OFFBOARD, the vehicle follows the set-points (take-off)
                self.start_flying();
            } else {
                self.enter_hold();
            }
            self.text(MavSeverity::MAV_SEVERITY_INFO, "Armed");
            let hb = self.heartbeat();
            self.send(None, hb);
        }
        MavResult::MAV_RESULT_ACCEPTED
    }

    pub(super) fn disarm(&mut self, why: &str) {
        if self.armed {
            self.armed = false;
            self.flying = false;
            self.text(MavSeverity::MAV_SEVERITY_INFO, &format!("Disarmed ({why})"));
            let hb = self.heartbeat();
            self.send(None, hb);
        }
    }

    pub(super) fn set_mode(&mut self, m: Mode) {
        if self.mode != m {
            self.mode = m;
            self.log(&format!("mode {}", m.name()));
            // tell clients at once (PX4 streams the heartbeat at 1 Hz; an extra one is harmless)
            let hb = self.heartbeat();
            self.send(None, hb);
        }
    }

    /// Hold where the reference is, at its heading.
    pub(super) fn enter_hold(&mut self) {
        self.hold_pos = self.ref_or_pos();
        self.nav.yaw = None;
        self.set_mode(Mode::Hold);
    }

    pub(super) fn start_land(&mut self) {
        let p = self.ref_or_pos();
        self.land_xy = [p[0], p[1]];
        self.set_mode(Mode::Land);
    }

    /// RTL: climb, return, descend; only in the air.
    pub(super) fn start_rtl(&mut self) -> MavResult {
        if !self.flying {
            self.text(MavSeverity::MAV_SEVERITY_WARNING, "RTL denied: not flying");
            return MavResult::MAV_RESULT_DENIED;
        }
        self.rtl_phase = RtlPhase::Climb;
        self.choose_rtl_destination();
        self.set_mode(Mode::Rtl);
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// Start the controller from the current state (take-off from the ground).
    pub(super) fn start_flying(&mut self) {
        if self.flying {
            return;
        }
        self.cl.controller.init();
        self.cl.t0 = self.t() - self.cl.steps as f64 * self.cl.control_dt;
        let s = self.cl.plant.state();
        self.pf.reset([s[0], s[1], s[2]], s[5]);
        self.flying = true;
        self.landed_at = None;
        self.touchdown_since = None;
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    #[test]
    fn takeoff_with_nan_altitude_hovers_at_mis_takeoff_alt() {
        let mut v = vehicle();
        arm_and_take_off(&mut v);
        run(&mut v, 12.0);
        assert_eq!(v.mode, Mode::Hold);
        let p = v.ned_position();
        // hover error well under 0.1 m without disturbances
        let err = (p[0].powi(2) + p[1].powi(2) + (p[2] + 2.5).powi(2)).sqrt();
        assert!(err < 0.05, "hover error {err}");
    }

    #[test]
    fn force_disarm_and_do_set_mode() {
        let mut v = vehicle();
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        // arming twice is harmless and acknowledged
        arm_and_take_off(&mut v);
        run(&mut v, 4.0);
        assert!(v.flying);
        // LAND, RTL and HOLD through DO_SET_MODE (base CUSTOM, main 4, sub)
        for (sub, mode) in [(6.0, Mode::Land), (5.0, Mode::Rtl), (3.0, Mode::Hold)] {
            assert_eq!(
                cmd(
                    &mut v,
                    MavCmd::MAV_CMD_DO_SET_MODE,
                    [1.0, 4.0, sub, 0.0, 0.0, 0.0, 0.0],
                    255
                ),
                Some(MavResult::MAV_RESULT_ACCEPTED)
            );
            assert_eq!(v.mode, mode);
        }
        // MISSION without a mission cannot be entered (PX4: temporarily rejected)
        assert_eq!(
            cmd(
                &mut v,
                MavCmd::MAV_CMD_DO_SET_MODE,
                [1.0, 4.0, 4.0, 0.0, 0.0, 0.0, 0.0],
                255
            ),
            Some(MavResult::MAV_RESULT_TEMPORARILY_REJECTED)
        );
        // disarming in the air needs the force value
        let disarm = [0.0; 7];
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, disarm, 255),
            Some(MavResult::MAV_RESULT_DENIED)
        );
        assert!(v.armed);
        // param1 is 0 or 1 once rounded (PX4): 2, -1 and NaN are unsupported,
        // whatever param2 says, and change nothing
        for p1 in [2.0, -1.0, f32::NAN, 281.3] {
            let p = [p1, FORCE_MAGIC, 0.0, 0.0, 0.0, 0.0, 0.0];
            assert_eq!(
                cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, p, 255),
                Some(MavResult::MAV_RESULT_UNSUPPORTED),
                "param1 = {p1}"
            );
            assert!(v.armed && v.flying);
        }
        // the force value is read rounded, like param1
        let force = [0.3, FORCE_MAGIC + 0.2, 0.0, 0.0, 0.0, 0.0, 0.0];
        let before = v.ned_position();
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, force, 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert!(!v.armed && !v.flying);
        // rotors stopped: it falls straight down onto the ground and stays there
        run(&mut v, 3.0);
        let p = v.ned_position();
        let drift = (p[0] - before[0]).hypot(p[1] - before[1]);
        println!(
            "fell from {:.3} m; drift {drift:.2e} m; z {:.2e} m",
            -before[2], p[2]
        );
        assert!(-before[2] > 1.0, "was in the air: {before:?}");
        assert!(p[2].abs() < 0.01, "on the ground: z = {}", p[2]);
        assert!(drift < 0.01, "fell straight: horizontal drift {drift} m");
        assert!(!v.armed && !v.flying);
    }

    /// DO_SET_MODE and SET_MODE answered as PX4's commander answers them.
    #[test]
    fn set_mode_reads_the_base_mode_as_px4_does() {
        use MavResult::*;
        let mode = |v: &mut Vehicle, base: f32, main: f32, sub: f32| {
            let p = [base, main, sub, 0.0, 0.0, 0.0, 0.0];
            cmd(v, MavCmd::MAV_CMD_DO_SET_MODE, p, 255)
        };
        let mut v = vehicle();
        arm_and_take_off(&mut v);
        run(&mut v, 4.0);
        // no mode named (neither CUSTOM nor AUTO nor MANUAL_INPUT): nothing changes, accepted
        let before = v.mode;
        assert_eq!(mode(&mut v, 0.0, 0.0, 0.0), Some(MAV_RESULT_ACCEPTED));
        assert_eq!(mode(&mut v, 1.0, 9.0, 0.0), Some(MAV_RESULT_ACCEPTED));
        assert_eq!(v.mode, before);
        // (base, main, sub) PX4 cannot switch to here, each TEMPORARILY_REJECTED:
        // the manual modes, which need a manual control input (MANUAL, ALTCTL,
        // POSCTL, ACRO, STABILIZED, MANUAL_INPUT_ENABLED alone or with GUIDED);
        // POSCTL's ORBIT sub-mode, POSCTL to PX4; an AUTO sub-mode this vehicle
        // lacks; and MISSION without a mission, named as AUTO with no sub-mode or
        // by the base mode AUTO_ENABLED alone
        for (base, main, sub) in [
            (1.0, 1.0, 0.0),
            (1.0, 2.0, 0.0),
            (1.0, 3.0, 0.0),
            (1.0, 5.0, 0.0),
            (1.0, 7.0, 0.0),
            (64.0, 0.0, 0.0),
            (72.0, 0.0, 0.0),
            (1.0, 3.0, 1.0),
            (1.0, 4.0, 8.0),
            (1.0, 4.0, 0.0),
            (4.0, 0.0, 0.0),
        ] {
            assert_eq!(
                mode(&mut v, base, main, sub),
                Some(MAV_RESULT_TEMPORARILY_REJECTED),
                "{base} {main} {sub}"
            );
        }
        assert_eq!(v.mode, before);
        // SET_MODE is read the same way: LAND named by its custom mode is entered,
        // and without the CUSTOM flag the custom mode is not read
        let set_mode = |v: &mut Vehicle, mode: Mode, base: MavModeFlag| {
            v.handle(inbound(
                MavMessage::SET_MODE(SET_MODE_DATA {
                    custom_mode: mode.custom_mode(),
                    target_system: 1,
                    base_mode: base,
                }),
                255,
            ))
        };
        v.out.clear();
        set_mode(
            &mut v,
            Mode::Land,
            MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
        );
        assert_eq!(v.mode, Mode::Land);
        // and acknowledged as the DO_SET_MODE it becomes, as PX4's commander does
        let acks: Vec<_> = sent(&v)
            .filter_map(|m| match m {
                MavMessage::COMMAND_ACK(a) => Some((a.command, a.result)),
                _ => None,
            })
            .collect();
        assert_eq!(
            acks,
            [(MavCmd::MAV_CMD_DO_SET_MODE, MavResult::MAV_RESULT_ACCEPTED)]
        );
        set_mode(&mut v, Mode::Hold, MavModeFlag::empty());
        assert_eq!(v.mode, Mode::Land);
    }

    #[test]
    fn custom_modes_round_trip() {
        for m in [
            Mode::Takeoff,
            Mode::Hold,
            Mode::Mission,
            Mode::Rtl,
            Mode::Land,
            Mode::Offboard,
            Mode::Orbit,
        ] {
            let c = m.custom_mode();
            assert_eq!(Mode::from_px4((c >> 16) & 0xff, (c >> 24) & 0xff), Some(m));
        }
        assert_eq!(Mode::Hold.custom_mode(), (4 << 16) | (3 << 24));
    }

    #[test]
    fn a_takeoff_below_the_minimum_climbs_to_mis_takeoff_alt() {
        let mut v = vehicle();
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255);
        // MAVProxy's `takeoff 5`: param7 5 m AMSL, far below home
        assert_eq!(
            cmd(
                &mut v,
                MavCmd::MAV_CMD_NAV_TAKEOFF,
                params(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 5.0]),
                255
            ),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert!(texts(&v).contains(&"Using minimum takeoff altitude: 2.50 m".to_string()));
        run(&mut v, 10.0);
        assert_eq!(v.mode, Mode::Hold);
        assert!(
            (v.ned_position()[2] + 2.5).abs() < 0.05,
            "{:?}",
            v.ned_position()
        );
        // the lowest MIS_TAKEOFF_ALT the table takes is one a take-off reaches
        let i = v.params.index_of("MIS_TAKEOFF_ALT").unwrap();
        let lowest = v.params.params[i].min;
        let mut v = vehicle();
        v.params.set_own("MIS_TAKEOFF_ALT", lowest);
        arm_and_take_off(&mut v);
        run(&mut v, 10.0);
        println!("lowest MIS_TAKEOFF_ALT {lowest}: at {:?}", v.ned_position());
        assert!(v.flying && v.mode == Mode::Hold);
        assert!((v.ned_position()[2] + lowest).abs() < 0.05);
    }

    /// NAV_TAKEOFF in the air, above the take-off altitude: the vehicle stays
    /// where it is, as PX4's navigator says ("Already higher than takeoff
    /// altitude"); it went down to MIS_TAKEOFF_ALT.
    #[test]
    fn a_takeoff_in_the_air_above_its_altitude_does_not_descend() {
        let mut v = vehicle();
        hover(&mut v);
        let z0 = v.pos()[2] + 5.0;
        v.hold_pos[2] = z0;
        run(&mut v, 8.0);
        assert!((v.pos()[2] - z0).abs() < 0.1, "climbed to {}", v.pos()[2]);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_NAV_TAKEOFF, TAKEOFF_NAN, 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        assert!(texts(&v).contains(&"Already higher than takeoff altitude".to_string()));
        run(&mut v, 8.0);
        assert!((v.pos()[2] - z0).abs() < 0.2, "went to {}", v.pos()[2]);
    }
}
