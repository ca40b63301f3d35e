//! Failsafes and limits: offboard and GCS link loss (NAV_DLL_ACT), the
//! geofence, crash and non-finite state, auto-disarm, and the battery model.

use mavlink::dialects::common::*;
use rotorsim_model::StepStatus;

use super::{Mode, Vehicle};
use crate::codec::inc;

/// GCS heartbeats seen and whether the link is counted as lost.
#[derive(Clone, Debug, Default)]
pub(super) struct LinkWatch {
    last_gcs_heartbeat: Option<f64>,
    lost: bool,
}

/// State of charge, current and charge drawn of the simulated battery.
#[derive(Clone, Debug)]
pub(super) struct Battery {
    pub(super) soc: f64,
    pub(super) current_a: f64,
    pub(super) consumed_mah: f64,
    /// PX4's battery warning; it only rises (PX4's `Battery::determineWarning`).
    pub(super) warning: BatteryWarning,
}

impl Default for Battery {
    fn default() -> Self {
        Battery {
            soc: 1.0,
            current_a: 0.0,
            consumed_mah: 0.0,
            warning: BatteryWarning::None,
        }
    }
}

/// PX4's battery warning levels (`battery_status_s::BATTERY_WARNING_*`): the
/// state of charge below `BAT_LOW_THR`, `BAT_CRIT_THR`, `BAT_EMERGEN_THR`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) enum BatteryWarning {
    None,
    Low,
    Critical,
    Emergency,
}

impl BatteryWarning {
    /// BATTERY_STATUS.charge_state for the level.
    pub(super) fn charge_state(self) -> MavBatteryChargeState {
        use MavBatteryChargeState::*;
        match self {
            BatteryWarning::None => MAV_BATTERY_CHARGE_STATE_OK,
            BatteryWarning::Low => MAV_BATTERY_CHARGE_STATE_LOW,
            BatteryWarning::Critical => MAV_BATTERY_CHARGE_STATE_CRITICAL,
            BatteryWarning::Emergency => MAV_BATTERY_CHARGE_STATE_EMERGENCY,
        }
    }
}

/// What the battery failsafe does at a level.
#[derive(Clone, Copy)]
enum BatteryAction {
    Warn,
    Return,
    Land,
}

impl Vehicle {
    pub(super) fn gcs_heartbeat(&mut self, h: &HEARTBEAT_DATA) {
        if h.mavtype == MavType::MAV_TYPE_GCS {
            self.link.last_gcs_heartbeat = Some(self.t());
            if self.link.lost {
                self.link.lost = false;
                self.text(MavSeverity::MAV_SEVERITY_INFO, "GCS link regained");
            }
        }
    }

    /// Offboard set-point loss, GCS link loss and a geofence breach, checked
    /// every period.
    pub(super) fn failsafes(&mut self) {
        self.geofence_breach();
        if self.mode == Mode::Offboard && !self.offboard_alive() {
            // set-points still coming, but each refused for leaving the fence
            let fenced = self.within_offboard_loss_time(self.ob.fenced);
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                if fenced {
                    "Offboard set-points outside the fence: holding"
                } else {
                    "Offboard set-points lost: holding"
                },
            );
            self.enter_hold();
        }
        let act = self.params.get("NAV_DLL_ACT") as i32;
        let timeout = self.params.get("COM_DL_LOSS_T");
        if let Some(t) = self.link.last_gcs_heartbeat {
            if !self.link.lost && self.t() - t > timeout {
                self.link.lost = true;
                if act != 0 && self.flying {
                    if act == 3 {
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, "GCS link lost: landing");
                        self.start_land();
                    } else {
                        self.text(MavSeverity::MAV_SEVERITY_WARNING, "GCS link lost: holding");
                        self.enter_hold();
                    }
                } else {
                    self.text(MavSeverity::MAV_SEVERITY_WARNING, "GCS link lost");
                }
            }
        }
    }

    /// The vehicle itself outside the fence (a fence uploaded around it, or
    /// drift): GF_ACTION as in PX4 (0 none, 1 warning, 2 hold, 3 return,
    /// 4 terminate, 5 land), once per breach.
    fn geofence_breach(&mut self) {
        if !self.flying {
            self.fence_breached = false;
            return;
        }
        let outside = !self.in_fence(self.pos());
        if outside && !self.fence_breached {
            self.fence_breached = true;
            let act = self.params.get("GF_ACTION") as i32;
            let what = match act {
                0 => return,
                2 => {
                    self.enter_hold();
                    "holding"
                }
                3 => {
                    let _ = self.start_rtl();
                    "returning"
                }
                5 => {
                    self.start_land();
                    "landing"
                }
                4 => "terminating",
                _ => "warning only",
            };
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("Geofence breached: {what}"),
            );
            if act == 4 {
                self.terminate_flight();
            }
        } else if !outside {
            self.fence_breached = false;
        }
    }

    /// Count a set-point outside the fence; warn at most once a second.
    pub(super) fn fence_reject(&mut self) {
        inc(&self.counters.rejected_fence);
        let t = self.t();
        if t - self.last_warn > 1.0 {
            self.last_warn = t;
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Geofence: set-point outside the fence rejected",
            );
        }
    }

    pub(super) fn check_status(&mut self, st: StepStatus) {
        match st {
            StepStatus::Ok => {}
            StepStatus::Crashed { impact_speed } => {
                if !self.crashed {
                    self.crashed = true;
                    self.text(
                        MavSeverity::MAV_SEVERITY_CRITICAL,
                        &format!("Crashed at {impact_speed:.1} m/s"),
                    );
                }
                self.disarm("crash");
            }
            StepStatus::NonFinite => {
                self.crashed = true;
                self.text(
                    MavSeverity::MAV_SEVERITY_EMERGENCY,
                    "Simulation state became non-finite",
                );
                self.disarm("non-finite state");
                let s = self.cl.plant.state();
                let mut init = [0.0; 12];
                if s[0].is_finite() && s[1].is_finite() {
                    init[0] = s[0];
                    init[1] = s[1];
                }
                self.reset_plant(&init);
            }
            StepStatus::PlantFault => {
                // only an imported plant fails this way; the native one never
                // does. It stays failed until a reboot resets it.
                if !self.crashed {
                    self.crashed = true;
                    let why = self.cl.plant.fault().unwrap_or_default();
                    self.text(
                        MavSeverity::MAV_SEVERITY_EMERGENCY,
                        &format!("Plant fault: {why}"),
                    );
                    self.log(&format!("plant fault: {why}"));
                }
                self.disarm("plant fault");
            }
        }
    }

    /// Put the plant back at rest at `x` (rotors stopped). A plant that cannot
    /// be placed stays where it is, and the ground station is told why.
    pub(super) fn reset_plant(&mut self, x: &[f64; 12]) {
        if let Err(why) = self.cl.plant.reset(x) {
            self.text(
                MavSeverity::MAV_SEVERITY_CRITICAL,
                &format!("Plant reset failed: {why}"),
            );
        }
    }

    /// COM_DISARM_LAND after landing, COM_DISARM_PRFLT after arming without take-off.
    pub(super) fn auto_disarm(&mut self) {
        if !self.armed || self.flying {
            return;
        }
        let t_land = self.params.get("COM_DISARM_LAND");
        let t_pre = self.params.get("COM_DISARM_PRFLT");
        let now = self.t();
        match self.landed_at {
            Some(t) if t_land >= 0.0 && now - t > t_land => self.disarm("auto, landed"),
            None if t_pre > 0.0 && now - self.armed_at > t_pre => self.disarm("auto, no take-off"),
            _ => {}
        }
    }

    /// Battery over one period: current from the rotor speeds, charge drawn from BAT1_CAPACITY.
    pub(super) fn battery_step(&mut self, dt: f64) {
        let w = self.cl.plant.rotor_speeds();
        let wh = self.plant_params().hover_omega();
        let w2: f64 = w.iter().map(|x| x * x).sum();
        let cap = self.params.get("BAT1_CAPACITY");
        let b = &mut self.battery;
        b.current_a = 0.3 + 8.0 * w2 / (4.0 * wh * wh);
        // an empty battery gives no more charge
        b.consumed_mah = (b.consumed_mah + b.current_a * dt / 3.6).min(cap);
        b.soc = (1.0 - b.consumed_mah / cap).clamp(0.0, 1.0);
        let soc = b.soc;
        let level = if soc < self.params.get("BAT_EMERGEN_THR") {
            BatteryWarning::Emergency
        } else if soc < self.params.get("BAT_CRIT_THR") {
            BatteryWarning::Critical
        } else if soc < self.params.get("BAT_LOW_THR") {
            BatteryWarning::Low
        } else {
            BatteryWarning::None
        };
        if level > self.battery.warning {
            self.battery.warning = level;
            self.battery_failsafe(level);
        } else if !self.armed {
            // PX4 (Battery::determineWarning): only while armed does the
            // warning not go down; disarmed it follows the charge
            self.battery.warning = level;
        }
    }

    /// PX4's battery failsafe, once per level as it is reached: a warning at
    /// low; at critical and emergency `COM_LOW_BAT_ACT` (PX4's
    /// `fromBatteryWarningActParam`: 0 warn, 1 return, 2 land, 3 return at
    /// critical and land at emergency), with the commander's texts.
    fn battery_failsafe(&mut self, level: BatteryWarning) {
        use MavSeverity::*;
        let act = self.params.get("COM_LOW_BAT_ACT") as i32;
        let action = match (level, act) {
            (BatteryWarning::None | BatteryWarning::Low, _) => BatteryAction::Warn,
            (_, 1) | (BatteryWarning::Critical, 3) => BatteryAction::Return,
            (_, 2 | 3) => BatteryAction::Land,
            _ => BatteryAction::Warn,
        };
        let action = if self.flying {
            action
        } else {
            BatteryAction::Warn
        };
        let (severity, text) = match (level, action) {
            (BatteryWarning::None, _) => return,
            (BatteryWarning::Low, _) => {
                (MAV_SEVERITY_CRITICAL, "Low battery level! Return advised")
            }
            (BatteryWarning::Critical, BatteryAction::Warn) => (
                MAV_SEVERITY_CRITICAL,
                "Critical battery level!, landing advised",
            ),
            (BatteryWarning::Critical, BatteryAction::Return) => (
                MAV_SEVERITY_CRITICAL,
                "Critical battery level!, executing RTL",
            ),
            (BatteryWarning::Critical, BatteryAction::Land) => {
                (MAV_SEVERITY_EMERGENCY, "Critical battery level!, landing")
            }
            (BatteryWarning::Emergency, BatteryAction::Warn) => (
                MAV_SEVERITY_EMERGENCY,
                "Dangerous battery level!, please land!",
            ),
            (BatteryWarning::Emergency, BatteryAction::Return) => (
                MAV_SEVERITY_CRITICAL,
                "Dangerous battery level!, executing RTL",
            ),
            (BatteryWarning::Emergency, BatteryAction::Land) => {
                (MAV_SEVERITY_EMERGENCY, "Dangerous battery level!, landing")
            }
        };
        self.text(severity, text);
        // already landing: it goes on; a return becomes a landing where the
        // level's action is to land (PX4: land overrides return)
        match action {
            BatteryAction::Return if !matches!(self.mode, Mode::Rtl | Mode::Land) => {
                let _ = self.start_rtl();
            }
            BatteryAction::Land if self.mode != Mode::Land => self.start_land(),
            _ => {}
        }
    }

    pub(super) fn voltage(&self) -> f64 {
        self.params.get("BAT1_N_CELLS") * (3.6 + 0.6 * self.battery.soc)
            - 0.01 * self.battery.current_a
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;

    fn gcs_heartbeat(v: &mut Vehicle) {
        v.handle(inbound(
            MavMessage::HEARTBEAT(HEARTBEAT_DATA {
                mavtype: MavType::MAV_TYPE_GCS,
                ..HEARTBEAT_DATA::DEFAULT
            }),
            255,
        ));
    }

    #[test]
    fn gcs_link_loss_lands_when_nav_dll_act_is_3() {
        let mut v = vehicle();
        v.params.set_own("NAV_DLL_ACT", 3.0);
        gcs_heartbeat(&mut v);
        arm_and_take_off(&mut v);
        let timeout = v.params.get("COM_DL_LOSS_T");
        run(&mut v, timeout - 0.1);
        assert!(v.flying && v.mode != Mode::Land, "{:?}", v.mode);
        run(&mut v, 0.2);
        assert_eq!(v.mode, Mode::Land);
        assert!(v.link.lost);
        gcs_heartbeat(&mut v);
        assert!(!v.link.lost);
    }

    #[test]
    fn setpoints_outside_the_fence_are_refused_and_counted() {
        let mut v = vehicle();
        v.params.set_own("GF_MAX_HOR_DIST", 10.0);
        assert!(v.in_fence([6.0, 8.0, 5.0]));
        assert!(!v.in_fence([6.0, 8.1, 5.0]));
        cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255);
        v.handle(inbound(position_setpoint([20.0, 0.0, -2.0]), 255));
        assert_eq!(count(&v.counters.rejected_fence), 1);
        assert!(!v.offboard_alive());
    }

    #[test]
    fn an_offboard_stream_that_leaves_the_fence_holds_and_says_why() {
        let mut v = vehicle();
        v.params.set_own("GF_MAX_HOR_DIST", 10.0);
        arm_and_take_off(&mut v);
        run(&mut v, 6.0);
        v.handle(inbound(position_setpoint([1.0, 0.0, -2.5]), 255));
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, OFFBOARD, 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        // the client streams on at 20 Hz, every set-point 20 m out
        let mut said = Vec::new();
        for _ in 0..40 {
            v.out.clear();
            v.handle(inbound(position_setpoint([20.0, 0.0, -2.5]), 255));
            for _ in 0..(0.05 / v.cl.control_dt) as usize {
                v.tick();
            }
            said.extend(texts(&v));
        }
        assert_eq!(v.mode, Mode::Hold);
        assert!(
            said.iter()
                .any(|t| t == "Offboard set-points outside the fence: holding"),
            "{said:?}"
        );
        assert!(!said.iter().any(|t| t.contains("lost")), "{said:?}");
    }

    #[test]
    fn battery_drains_faster_in_the_air() {
        let mut v = vehicle();
        run(&mut v, 5.0);
        let idle = v.battery.consumed_mah;
        arm_and_take_off(&mut v);
        run(&mut v, 5.0);
        let flying = v.battery.consumed_mah - idle;
        println!("mAh in 5 s: disarmed {idle:.3}, flying {flying:.3}");
        // disarmed: 0.3 A; hovering: about 8.3 A
        assert!((idle - 0.3 * 5.0 / 3.6).abs() < 1e-6, "{idle}");
        assert!(flying > 20.0 * idle, "{flying} vs {idle}");
        assert!(v.battery.soc < 1.0 && v.voltage() < v.params.get("BAT1_N_CELLS") * 4.2);
    }

    #[test]
    fn battery_levels_warn_once_each_and_run_com_low_bat_act() {
        use mavlink::MessageData;
        for act in [0.0, 3.0] {
            let mut v = vehicle();
            v.params.set_own("COM_LOW_BAT_ACT", act);
            v.params.set_own("BAT1_CAPACITY", 100.0);
            hover(&mut v);
            // 16 % left: low, critical and emergency are a few seconds away
            v.battery.consumed_mah = 84.0;
            let mut said = Vec::new();
            let mut modes = Vec::new();
            for _ in 0..(8.0 / v.cl.control_dt) as usize {
                v.tick();
                said.extend(texts(&v).into_iter().filter(|t| t.contains("battery")));
                if modes.last() != Some(&v.mode) {
                    modes.push(v.mode);
                }
                v.out.clear();
            }
            println!("COM_LOW_BAT_ACT {act}: {said:?}, modes {modes:?}");
            let expected: &[&str] = if act == 0.0 {
                &[
                    "Low battery level! Return advised",
                    "Critical battery level!, landing advised",
                    "Dangerous battery level!, please land!",
                ]
            } else {
                &[
                    "Low battery level! Return advised",
                    "Critical battery level!, executing RTL",
                    "Dangerous battery level!, landing",
                ]
            };
            assert_eq!(said, expected);
            let want: &[Mode] = if act == 0.0 {
                &[Mode::Hold]
            } else {
                &[Mode::Hold, Mode::Rtl, Mode::Land]
            };
            assert_eq!(modes, want);
            let status = v.build_message(BATTERY_STATUS_DATA::ID).unwrap();
            let MavMessage::BATTERY_STATUS(b) = status else {
                panic!("{status:?}")
            };
            assert_eq!(
                b.charge_state,
                MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_EMERGENCY
            );
            // an empty battery gives no more than its capacity
            run(&mut v, 5.0);
            assert_eq!(v.battery.consumed_mah, 100.0);
            assert_eq!(v.battery.soc, 0.0);
        }
    }

    /// PX4's battery arming check: no arming at the critical level and below
    /// (a vehicle landed at 0 % was armed again). Disarmed, the warning follows
    /// the charge: a larger BAT1_CAPACITY (a fresh battery) clears it.
    #[test]
    fn an_empty_battery_refuses_arming_until_it_is_charged() {
        let mut v = vehicle();
        v.params.set_own("BAT1_CAPACITY", 100.0);
        v.battery.consumed_mah = 96.0;
        run(&mut v, 0.1);
        assert_eq!(v.battery.warning, BatteryWarning::Emergency);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255),
            Some(MavResult::MAV_RESULT_DENIED)
        );
        assert!(texts(&v).contains(&"Arming denied: battery level critical".to_string()));
        assert!(!v.armed);
        v.params.set_own("BAT1_CAPACITY", 5000.0);
        run(&mut v, 0.1);
        assert_eq!(v.battery.warning, BatteryWarning::None);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
    }

    #[test]
    fn gf_action_4_terminates_the_flight() {
        let mut v = vehicle();
        v.params.set_own("GF_ACTION", 4.0);
        v.params.set_own("GF_MAX_VER_DIST", 2.0);
        // take off under the fence's 2 m ceiling, then climb through it
        v.params.set_own("MIS_TAKEOFF_ALT", 1.9);
        arm_and_take_off(&mut v);
        run(&mut v, 6.0);
        assert!(v.flying);
        v.hold_pos[2] = 2.3;
        let mut said = Vec::new();
        for _ in 0..(3.0 / v.cl.control_dt) as usize {
            v.tick();
            said.extend(texts(&v));
            v.out.clear();
        }
        println!("{said:?}");
        assert!(said.contains(&"Geofence breached: terminating".to_string()));
        assert!(said.contains(&"Flight termination: motors off".to_string()));
        assert!(!v.armed && !v.flying && v.sys.terminated);
        // it falls, and stays disarmed
        run(&mut v, 3.0);
        assert!(v.ned_position()[2].abs() < 0.05, "{:?}", v.ned_position());
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ARM, 255),
            Some(MavResult::MAV_RESULT_DENIED)
        );
    }
}
