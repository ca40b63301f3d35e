//! System commands: PREFLIGHT_REBOOT_SHUTDOWN (a clean restart of the
//! simulated vehicle that keeps its parameters and stored lists, or the end of
//! the bridge), DO_FLIGHTTERMINATION, DO_MOTOR_TEST and PREFLIGHT_CALIBRATION.

use mavlink::dialects::common::*;
use rotorsim_model::quadrotor::ix;

use super::commands::Answer;
use super::{nav, offboard, Mode, RtlPhase, Vehicle};

/// PX4 caps a motor test at this long [s].
const MOTOR_TEST_MAX_S: f64 = 3.0;

#[derive(Clone, Debug, Default)]
pub(super) struct SystemState {
    /// DO_FLIGHTTERMINATION ran: motors off, arming refused until a reboot.
    pub(super) terminated: bool,
    /// PREFLIGHT_REBOOT_SHUTDOWN param1 = 2: the bridge should stop.
    pub(super) shutdown_requested: bool,
    /// Flights since start-up (arming count).
    pub(super) flights: u64,
    /// (motor index, rotor speed [rad/s], until [s]) of a running motor test.
    motor_test: Option<(usize, f64, f64)>,
}

impl Vehicle {
    /// The system commands; None for a command that is not one of them.
    pub(super) fn system_command(
        &mut self,
        link: usize,
        from: (u8, u8),
        cmd: MavCmd,
        p: &[f32; 7],
    ) -> Option<Answer> {
        use MavCmd::*;
        use MavResult::*;
        Some(Answer::Ack(match cmd {
            MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN => {
                let what = p[0];
                if what == 0.0 || what.is_nan() {
                    MAV_RESULT_ACCEPTED // nothing for the autopilot
                } else if self.armed {
                    self.text(MavSeverity::MAV_SEVERITY_WARNING, "Reboot denied: armed");
                    MAV_RESULT_DENIED
                } else if what == 1.0 {
                    self.ack(link, from, cmd, MAV_RESULT_ACCEPTED);
                    self.reboot();
                    return Some(Answer::Sent);
                } else if what == 2.0 {
                    self.ack(link, from, cmd, MAV_RESULT_ACCEPTED);
                    self.text(
                        MavSeverity::MAV_SEVERITY_INFO,
                        "Shutting down (the bridge stops)",
                    );
                    self.sys.shutdown_requested = true;
                    return Some(Answer::Sent);
                } else {
                    MAV_RESULT_UNSUPPORTED // 3: stay in the bootloader
                }
            }
            // PX4: terminate an armed vehicle; param1 ≤ 0.5 or disarmed is denied
            MAV_CMD_DO_FLIGHTTERMINATION => {
                if p[0] > 0.5 && self.armed {
                    self.terminate_flight();
                    MAV_RESULT_ACCEPTED
                } else {
                    MAV_RESULT_DENIED
                }
            }
            MAV_CMD_RUN_PREARM_CHECKS => {
                let ok = !self.crashed && !self.sys.terminated;
                self.text(
                    if ok {
                        MavSeverity::MAV_SEVERITY_INFO
                    } else {
                        MavSeverity::MAV_SEVERITY_CRITICAL
                    },
                    if ok {
                        "Preflight checks passed"
                    } else {
                        "Preflight fail: crashed or terminated, reboot"
                    },
                );
                MAV_RESULT_ACCEPTED
            }
            // the simulated magnetometer is exact: nothing to correct
            MAV_CMD_FIXED_MAG_CAL_YAW if self.armed => MAV_RESULT_TEMPORARILY_REJECTED,
            MAV_CMD_FIXED_MAG_CAL_YAW => MAV_RESULT_ACCEPTED,
            // PX4's default (SYS_FAILURE_EN = 0): failure injection is off
            MAV_CMD_INJECT_FAILURE => {
                self.text(
                    MavSeverity::MAV_SEVERITY_WARNING,
                    "Failure injection disabled",
                );
                MAV_RESULT_DENIED
            }
            // parameters live for the whole run (reboots included): load and save
            // have nothing to do; resets are not offered
            MAV_CMD_PREFLIGHT_STORAGE if self.armed => MAV_RESULT_TEMPORARILY_REJECTED,
            MAV_CMD_PREFLIGHT_STORAGE => match p[0] as i64 {
                0 | 1 => MAV_RESULT_ACCEPTED,
                _ => MAV_RESULT_UNSUPPORTED,
            },
            MAV_CMD_REQUEST_FLIGHT_INFORMATION => {
                self.ack(link, from, cmd, MAV_RESULT_ACCEPTED);
                let m = self.flight_information();
                self.send(Some(link), m);
                return Some(Answer::Sent);
            }
            MAV_CMD_DO_MOTOR_TEST => self.motor_test(p),
            MAV_CMD_ACTUATOR_TEST => self.actuator_test(p),
            MAV_CMD_PREFLIGHT_CALIBRATION => self.calibration(p),
            _ => return None,
        }))
    }

    /// PX4's flight termination: motors off (a vehicle in the air falls), and
    /// arming refused until a reboot.
    pub(super) fn terminate_flight(&mut self) {
        self.sys.terminated = true;
        self.text(
            MavSeverity::MAV_SEVERITY_CRITICAL,
            "Flight termination: motors off",
        );
        self.disarm("flight termination");
    }

    /// DO_MOTOR_TEST: param1 motor (1-based, the mixer's numbering), param2
    /// throttle type (0 percent only, as PX4), param3 throttle [%], param4
    /// timeout [s] (≤ 3 s); disarmed only.
    fn motor_test(&mut self, p: &[f32; 7]) -> MavResult {
        use MavResult::*;
        if self.armed {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Motor test denied: armed",
            );
            return MAV_RESULT_DENIED;
        }
        if p[1] != 0.0 {
            return MAV_RESULT_UNSUPPORTED;
        }
        let motor = p[0] as i64;
        let (thr, timeout) = (p[2] as f64, p[3] as f64);
        if !(1..=4).contains(&motor)
            || !(0.0..=100.0).contains(&thr)
            || timeout.is_nan()
            || timeout < 0.0
        {
            self.reject_value("DO_MOTOR_TEST");
            return MAV_RESULT_DENIED;
        }
        let w = thr / 100.0 * self.plant_params().omega_max;
        self.sys.motor_test = Some((
            motor as usize - 1,
            w,
            self.t() + timeout.min(MOTOR_TEST_MAX_S),
        ));
        MAV_RESULT_ACCEPTED
    }

    /// FLIGHT_INFORMATION: arming and take-off times (UTC unknown: 0, as PX4
    /// without a GPS time), the flight number as its id, time since boot.
    pub(super) fn flight_information(&self) -> MavMessage {
        MavMessage::FLIGHT_INFORMATION(FLIGHT_INFORMATION_DATA {
            arming_time_utc: 0,
            takeoff_time_utc: 0,
            flight_uuid: self.sys.flights,
            time_boot_ms: (self.t() * 1000.0) as u32,
            landing_time: 0,
        })
    }

    /// ACTUATOR_TEST, PX4's motor test: param1 value in [−1, 1] (NaN: off),
    /// param2 timeout [s] (≤ 0 ends the test; at most 3 s), param5 the output
    /// function (1..4 = motor 1..4, 1001..1004 the same raw); disarmed only.
    fn actuator_test(&mut self, p: &[f32; 7]) -> MavResult {
        use MavResult::*;
        if self.armed {
            return MAV_RESULT_DENIED;
        }
        let f = p[4] as i64;
        let motor = match f {
            1..=4 => f,
            1001..=1004 => f - 1000,
            _ => return MAV_RESULT_UNSUPPORTED,
        } as usize;
        let (value, timeout) = (p[0] as f64, p[1] as f64);
        if value.is_nan() || timeout <= 0.0 {
            self.sys.motor_test = None;
            return MAV_RESULT_ACCEPTED;
        }
        if !(-1.0..=1.0).contains(&value) || !timeout.is_finite() {
            self.reject_value("ACTUATOR_TEST");
            return MAV_RESULT_DENIED;
        }
        let w = value.max(0.0) * self.plant_params().omega_max;
        self.sys.motor_test = Some((motor - 1, w, self.t() + timeout.min(MOTOR_TEST_MAX_S)));
        MAV_RESULT_ACCEPTED
    }

    /// The ground rotor speeds with a running motor test applied.
    pub(super) fn motor_test_speeds(&mut self, mut omega: [f64; 4]) -> [f64; 4] {
        if let Some((i, w, until)) = self.sys.motor_test {
            if self.armed || self.t() >= until {
                self.sys.motor_test = None;
            } else {
                omega[i] = w;
            }
        }
        omega
    }

    /// PREFLIGHT_CALIBRATION: the simulated sensors are exact, so a gyro,
    /// magnetometer, barometer, accelerometer or level calibration finishes at
    /// once (with PX4's "[cal]" status texts); RC and ESC calibrations need
    /// hardware the simulation has not and are refused. Armed: temporarily
    /// rejected, as in PX4.
    fn calibration(&mut self, p: &[f32; 7]) -> MavResult {
        use MavResult::*;
        if self.armed {
            return MAV_RESULT_TEMPORARILY_REJECTED;
        }
        let on = |x: f32| x.is_finite() && x != 0.0;
        let what = if on(p[0]) {
            "gyro"
        } else if on(p[1]) {
            "mag"
        } else if on(p[2]) {
            "baro"
        } else if p[4] == 1.0 || p[4] == 4.0 {
            "accel"
        } else if p[4] == 2.0 {
            "level"
        } else if on(p[3]) || on(p[4]) || on(p[5]) || on(p[6]) {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "[cal] calibration refused: no RC, ESC or airspeed hardware in the simulation",
            );
            return MAV_RESULT_UNSUPPORTED;
        } else {
            return MAV_RESULT_ACCEPTED; // all zero: cancel, nothing running
        };
        self.text(
            MavSeverity::MAV_SEVERITY_INFO,
            &format!("[cal] calibration started: 2 {what}"),
        );
        self.text(MavSeverity::MAV_SEVERITY_INFO, "[cal] progress <100>");
        self.text(
            MavSeverity::MAV_SEVERITY_INFO,
            &format!("[cal] calibration done: {what}"),
        );
        MAV_RESULT_ACCEPTED
    }

    /// Restart the simulated vehicle: at rest on the ground where it is, rotors
    /// stopped, controller re-initialised, modes, streams, home and failsafes
    /// as after start-up. Parameters and the stored mission, fence and rally
    /// lists are kept (PX4 keeps them in its parameter file and dataman); the
    /// simulation clock runs on.
    pub(super) fn reboot(&mut self) {
        let s = self.cl.plant.state();
        let mut init = [0.0; 12];
        init[ix::X] = s[ix::X];
        init[ix::Y] = s[ix::Y];
        init[ix::PSI] = s[ix::PSI];
        self.reset_plant(&init);
        self.cl.controller.init();
        let here = [init[0], init[1], 0.0];
        self.armed = false;
        self.flying = false;
        self.crashed = false;
        self.sys = SystemState {
            flights: self.sys.flights,
            ..SystemState::default()
        };
        self.landed_at = None;
        self.touchdown_since = None;
        self.hold_pos = here;
        self.pf.reset(here, init[ix::PSI]);
        self.ob = offboard::Offboard::new();
        self.nav = nav::Nav::new(here);
        self.mission.restart();
        self.mission_seq = 0;
        self.rtl_phase = RtlPhase::Climb;
        self.fence_breached = false;
        self.streams = super::streams::per_link(self.cfg.links);
        self.link = Default::default();
        self.mode = Mode::Hold;
        self.text(
            MavSeverity::MAV_SEVERITY_INFO,
            "Rebooted (simulated): parameters and stored lists kept",
        );
        let hb = self.heartbeat();
        self.send(None, hb);
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;
    use MavCmd::*;
    use MavResult::*;

    #[test]
    fn terminate_then_reboot_keeps_parameters_and_lists() {
        let mut v = vehicle();
        v.params.set_own("MIS_TAKEOFF_ALT", 3.5);
        v.mission.items[2].push(MISSION_ITEM_INT_DATA::DEFAULT);
        arm_and_take_off(&mut v);
        run(&mut v, 4.0);
        let reboot =
            |v: &mut Vehicle| cmd(v, MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, params(&[1.0]), 255);
        assert_eq!(reboot(&mut v), Some(MAV_RESULT_DENIED), "armed");
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_FLIGHTTERMINATION, params(&[1.0]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        assert!(!v.armed && !v.flying);
        run(&mut v, 3.0);
        assert!(v.pos()[2] < 0.01, "fell: {:?}", v.pos());
        assert_eq!(
            cmd(&mut v, MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255),
            Some(MAV_RESULT_DENIED)
        );
        assert_eq!(reboot(&mut v), Some(MAV_RESULT_ACCEPTED));
        assert!(!v.sys.terminated && !v.crashed);
        assert_eq!(v.params.get("MIS_TAKEOFF_ALT"), 3.5);
        assert_eq!(v.mission.items[2].len(), 1);
        // flies again after the reboot
        arm_and_take_off(&mut v);
        run(&mut v, 10.0);
        assert!((v.pos()[2] - 3.5).abs() < 0.05, "{:?}", v.pos());
    }

    #[test]
    fn motor_test_spins_one_rotor_on_the_ground_for_its_timeout() {
        let mut v = vehicle();
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_MOTOR_TEST,
                [2.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0],
                255
            ),
            Some(MAV_RESULT_ACCEPTED)
        );
        run(&mut v, 0.5);
        let w = v.cl.plant.rotor_speeds();
        println!("rotor speeds during the test {w:?}");
        assert!(w[1] > 0.15 * v.plant_params().omega_max && w[0] == 0.0 && w[2] == 0.0);
        assert!(v.pos()[2] < 1e-9, "stays on the ground");
        run(&mut v, 1.0);
        assert!(v.sys.motor_test.is_none());
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_DO_MOTOR_TEST,
                [9.0, 0.0, 20.0, 1.0, 0.0, 0.0, 0.0],
                255
            ),
            Some(MAV_RESULT_DENIED)
        );
    }

    #[test]
    fn actuator_test_and_calibration() {
        let mut v = vehicle();
        let p = params;
        // ACTUATOR_TEST motor 3 at 30 % for 1 s, then the test ends by itself
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_ACTUATOR_TEST,
                p(&[0.3, 1.0, 0.0, 0.0, 3.0]),
                255
            ),
            Some(MAV_RESULT_ACCEPTED)
        );
        run(&mut v, 0.5);
        assert!(v.cl.plant.rotor_speeds()[2] > 0.25 * v.plant_params().omega_max);
        run(&mut v, 1.0);
        assert!(v.sys.motor_test.is_none());
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_ACTUATOR_TEST,
                p(&[0.3, 1.0, 0.0, 0.0, 33.0]),
                255
            ),
            Some(MAV_RESULT_UNSUPPORTED),
            "servos: none"
        );
        // gyro calibration finishes at once with PX4's status texts
        assert_eq!(
            cmd(&mut v, MAV_CMD_PREFLIGHT_CALIBRATION, p(&[1.0]), 255),
            Some(MAV_RESULT_ACCEPTED)
        );
        let texts: Vec<String> = sent(&v)
            .filter_map(|m| match m {
                MavMessage::STATUSTEXT(t) => t.text.to_str().ok().map(|s| s.to_string()),
                _ => None,
            })
            .collect();
        assert!(
            texts.iter().any(|t| t == "[cal] calibration done: gyro"),
            "{texts:?}"
        );
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_PREFLIGHT_CALIBRATION,
                p(&[0.0, 0.0, 0.0, 1.0]),
                255
            ),
            Some(MAV_RESULT_UNSUPPORTED),
            "RC"
        );
        cmd(&mut v, MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255);
        assert_eq!(
            cmd(&mut v, MAV_CMD_PREFLIGHT_CALIBRATION, p(&[1.0]), 255),
            Some(MAV_RESULT_TEMPORARILY_REJECTED)
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_DO_FLIGHTTERMINATION, p(&[0.0]), 255),
            Some(MAV_RESULT_DENIED),
            "param1 0 is denied, as in PX4"
        );
    }

    #[test]
    fn prearm_checks_storage_failure_injection_and_flight_information() {
        let mut v = vehicle();
        let ok = Some(MAV_RESULT_ACCEPTED);
        assert_eq!(cmd(&mut v, MAV_CMD_RUN_PREARM_CHECKS, [0.0; 7], 255), ok);
        assert_eq!(cmd(&mut v, MAV_CMD_FIXED_MAG_CAL_YAW, [0.0; 7], 255), ok);
        assert_eq!(
            cmd(&mut v, MAV_CMD_PREFLIGHT_STORAGE, params(&[1.0]), 255),
            ok
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_PREFLIGHT_STORAGE, params(&[2.0]), 255),
            Some(MAV_RESULT_UNSUPPORTED)
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_INJECT_FAILURE, params(&[1.0, 1.0]), 255),
            Some(MAV_RESULT_DENIED)
        );
        arm_and_take_off(&mut v);
        assert_eq!(
            cmd(
                &mut v,
                MAV_CMD_REQUEST_FLIGHT_INFORMATION,
                params(&[1.0]),
                255
            ),
            ok
        );
        assert!(
            sent(&v).any(|m| matches!(m, MavMessage::FLIGHT_INFORMATION(f) if f.flight_uuid == 1))
        );
        assert_eq!(
            cmd(&mut v, MAV_CMD_FIXED_MAG_CAL_YAW, [0.0; 7], 255),
            Some(MAV_RESULT_TEMPORARILY_REJECTED)
        );
    }
}
