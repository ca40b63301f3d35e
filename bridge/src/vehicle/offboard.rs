//! OFFBOARD set-points: SET_POSITION_TARGET_LOCAL_NED and SET_ATTITUDE_TARGET,
//! validated, converted to ENU by `frames` and held until the next one.

use mavlink::dialects::common::*;
use rotorsim_model::controller::AttitudeSetpoint;

use super::Vehicle;
use crate::frames;
use crate::prefilter::AxisTarget;

#[derive(Clone, Debug)]
pub(super) struct Offboard {
    /// Time of the last accepted set-point.
    last: Option<f64>,
    /// Time of the last set-point refused for leaving the fence: a stream
    /// that goes on outside it is not a lost stream.
    pub(super) fenced: Option<f64>,
    pub(super) target: [AxisTarget; 3],
    yaw: Option<f64>,
    yaw_rate: Option<f64>,
    pub(super) attitude: Option<AttitudeSetpoint>,
}

impl Offboard {
    pub(super) fn new() -> Self {
        Offboard {
            last: None,
            fenced: None,
            target: [AxisTarget::Velocity(0.0); 3],
            yaw: None,
            yaw_rate: None,
            attitude: None,
        }
    }
}

impl Vehicle {
    /// A set-point arrived within COM_OF_LOSS_T.
    pub(super) fn offboard_alive(&self) -> bool {
        self.within_offboard_loss_time(self.ob.last)
    }

    /// `t` is a time no longer than COM_OF_LOSS_T ago.
    pub(super) fn within_offboard_loss_time(&self, t: Option<f64>) -> bool {
        matches!(t, Some(t) if self.t() - t <= self.params.get("COM_OF_LOSS_T"))
    }

    /// The yaw target of this period in OFFBOARD and its rate feed-forward. A
    /// yaw with a rate moves at that rate; a rate alone (yaw ignored) is flown
    /// from where the reference is, so the reference turns at the rate whatever
    /// the set-points' spacing (re-based on each set-point without the
    /// feed-forward, it led by rate × 1/stream rate only and turned at 2 %).
    pub(super) fn offboard_yaw(&mut self, dt: f64) -> (f64, f64) {
        match (self.ob.yaw, self.ob.yaw_rate) {
            (Some(y), Some(r)) => {
                self.ob.yaw = Some(y + r * dt);
                (y + r * dt, r)
            }
            (None, Some(r)) => (self.pf.sp.yaw, r),
            (Some(y), None) => (y, 0.0),
            (None, None) => (self.pf.sp.yaw, 0.0),
        }
    }

    pub(super) fn position_target(&mut self, d: &SET_POSITION_TARGET_LOCAL_NED_DATA) {
        let tm = d.type_mask.bits() as u32;
        let ign = |bit: u32| tm & bit != 0;
        // a field the mask uses must be finite and within `limit`
        let valid = |x: f64, limit: f64| x.is_finite() && x.abs() <= limit;
        let bad = |bit: u32, x: f64, limit: f64| tm & bit == 0 && !valid(x, limit);
        let pos = [d.x as f64, d.y as f64, d.z as f64];
        let vel = [d.vx as f64, d.vy as f64, d.vz as f64];
        let acc = [d.afx as f64, d.afy as f64, d.afz as f64];
        for i in 0..3 {
            if bad(1 << i, pos[i], 1e4) || bad(8 << i, vel[i], 50.0) || bad(64 << i, acc[i], 50.0) {
                return self.reject_value("SET_POSITION_TARGET_LOCAL_NED");
            }
        }
        if bad(1024, d.yaw as f64, 7.0) || bad(2048, d.yaw_rate as f64, 10.0) {
            return self.reject_value("SET_POSITION_TARGET_LOCAL_NED yaw");
        }
        let cur_ned = frames::enu_to_ned(self.ref_or_pos());
        let yaw_ned = frames::yaw_enu_to_ned(self.cl.plant.state()[5]);
        let offset = |p: [f64; 3]| [cur_ned[0] + p[0], cur_ned[1] + p[1], cur_ned[2] + p[2]];
        let (pos, vel) = match d.coordinate_frame {
            MavFrame::MAV_FRAME_LOCAL_NED => (pos, vel),
            MavFrame::MAV_FRAME_LOCAL_OFFSET_NED => (offset(pos), vel),
            MavFrame::MAV_FRAME_BODY_NED | MavFrame::MAV_FRAME_BODY_OFFSET_NED => (
                offset(frames::body_ned_to_local_ned(pos, yaw_ned)),
                frames::body_ned_to_local_ned(vel, yaw_ned),
            ),
            _ => return self.reject_value("SET_POSITION_TARGET_LOCAL_NED frame"),
        };
        // per NED axis: position (with velocity feed-forward), else velocity, else hold
        let hold = cur_ned;
        let axes: [AxisTarget; 3] = std::array::from_fn(|i| {
            if !ign(1 << i) {
                AxisTarget::Position {
                    pos: pos[i],
                    vel: if ign(8 << i) { 0.0 } else { vel[i] },
                }
            } else if !ign(8 << i) {
                AxisTarget::Velocity(vel[i])
            } else {
                AxisTarget::Position {
                    pos: hold[i],
                    vel: 0.0,
                }
            }
        });
        if tm & 7 != 7 {
            let target_enu = frames::ned_to_enu([
                if ign(1) { hold[0] } else { pos[0] },
                if ign(2) { hold[1] } else { pos[1] },
                if ign(4) { hold[2] } else { pos[2] },
            ]);
            if !self.in_fence(target_enu) {
                self.ob.fenced = Some(self.t());
                return self.fence_reject();
            }
        }
        let neg = |a: AxisTarget| match a {
            AxisTarget::Position { pos, vel } => AxisTarget::Position {
                pos: -pos,
                vel: -vel,
            },
            AxisTarget::Velocity(v) => AxisTarget::Velocity(-v),
            AxisTarget::Track { pos, vel, acc } => AxisTarget::Track {
                pos: -pos,
                vel: -vel,
                acc: -acc,
            },
        };
        self.ob.target = frames::ned_axes_to_enu(axes, neg);
        self.ob.yaw = if ign(1024) {
            None
        } else {
            Some(frames::yaw_ned_to_enu(d.yaw as f64))
        };
        self.ob.yaw_rate = if ign(2048) {
            None
        } else {
            Some(-(d.yaw_rate as f64))
        };
        self.ob.attitude = None;
        self.ob.last = Some(self.t());
    }

    /// SET_POSITION_TARGET_GLOBAL_INT: the position converted to local NED
    /// (GLOBAL_INT: AMSL; RELATIVE_ALT_INT: above home; TERRAIN_ALT_INT: above
    /// the flat ground), then handled as SET_POSITION_TARGET_LOCAL_NED with the
    /// same type mask, velocities and yaw.
    pub(super) fn global_position_target(&mut self, d: &SET_POSITION_TARGET_GLOBAL_INT_DATA) {
        use MavFrame::*;
        let o = self.cfg.home;
        let amsl = match d.coordinate_frame {
            MAV_FRAME_GLOBAL_INT | MAV_FRAME_GLOBAL => d.alt as f64,
            MAV_FRAME_GLOBAL_RELATIVE_ALT_INT | MAV_FRAME_GLOBAL_RELATIVE_ALT => {
                d.alt as f64 + o.alt_m + self.nav.home[2]
            }
            MAV_FRAME_GLOBAL_TERRAIN_ALT_INT | MAV_FRAME_GLOBAL_TERRAIN_ALT => {
                d.alt as f64 + o.alt_m
            }
            _ => return self.reject_value("SET_POSITION_TARGET_GLOBAL_INT frame"),
        };
        let (lat, lon) = (d.lat_int as f64 * 1e-7, d.lon_int as f64 * 1e-7);
        let uses_pos = d.type_mask.bits() & 7 != 7;
        if uses_pos
            && (!(-90.0..=90.0).contains(&lat)
                || !(-180.0..=180.0).contains(&lon)
                || !amsl.is_finite())
        {
            return self.reject_value("SET_POSITION_TARGET_GLOBAL_INT position");
        }
        let ned = o.global_to_ned(lat, lon, amsl);
        self.position_target(&SET_POSITION_TARGET_LOCAL_NED_DATA {
            time_boot_ms: d.time_boot_ms,
            x: ned[0] as f32,
            y: ned[1] as f32,
            z: ned[2] as f32,
            vx: d.vx,
            vy: d.vy,
            vz: d.vz,
            afx: d.afx,
            afy: d.afy,
            afz: d.afz,
            yaw: d.yaw,
            yaw_rate: d.yaw_rate,
            type_mask: d.type_mask,
            target_system: d.target_system,
            target_component: d.target_component,
            coordinate_frame: MAV_FRAME_LOCAL_NED,
        });
    }

    pub(super) fn attitude_target(&mut self, d: &SET_ATTITUDE_TARGET_DATA) {
        let tm = d.type_mask.bits() as u32;
        let q = [d.q[0] as f64, d.q[1] as f64, d.q[2] as f64, d.q[3] as f64];
        let use_att = tm & 128 == 0;
        let use_thr = tm & 64 == 0;
        let qn = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        if use_att && !(q.iter().all(|v| v.is_finite()) && (qn - 1.0).abs() < 0.1) {
            return self.reject_value("SET_ATTITUDE_TARGET quaternion");
        }
        if use_thr && !(d.thrust.is_finite() && (0.0..=1.0).contains(&d.thrust)) {
            return self.reject_value("SET_ATTITUDE_TARGET thrust");
        }
        let angles = if use_att {
            frames::euler_ned_to_enu(frames::quat_to_euler(q))
        } else {
            let s = self.cl.plant.state();
            [0.0, 0.0, s[5]]
        };
        if angles[0].abs() > 0.8 || angles[1].abs() > 0.8 {
            return self.reject_value("SET_ATTITUDE_TARGET tilt");
        }
        let p = &self.cl.mixer_params;
        // normalised thrust: 0.5 = hover (documented mapping)
        let thrust = if use_thr {
            Some(d.thrust as f64 * 2.0 * p.mass * p.g)
        } else {
            None
        };
        self.ob.target = super::hold(self.ref_or_pos());
        self.ob.yaw = Some(angles[2]);
        self.ob.yaw_rate = None;
        self.ob.attitude = Some(AttitudeSetpoint {
            angles,
            rates: [0.0; 3],
            accels: [0.0; 3],
            thrust,
        });
        self.ob.last = Some(self.t());
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::Mode;
    use super::*;

    fn setpoint(v: &mut Vehicle, ned: [f32; 3]) {
        v.handle(inbound(position_setpoint(ned), 255));
    }

    #[test]
    fn offboard_flies_to_the_set_point_and_holds_when_the_stream_stops() {
        let mut v = vehicle();
        arm_and_take_off(&mut v);
        run(&mut v, 6.0);
        let goal = [1.0, -0.5, -3.0];
        setpoint(&mut v, goal);
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, OFFBOARD, 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        for _ in 0..80 {
            setpoint(&mut v, goal);
            run(&mut v, 0.1);
        }
        assert_eq!(v.mode, Mode::Offboard);
        let p = v.ned_position();
        let err = ((p[0] - 1.0).powi(2) + (p[1] + 0.5).powi(2) + (p[2] + 3.0).powi(2)).sqrt();
        assert!(err < 0.05, "offboard position error {err} m at {p:?}");
        // no more set-points: after COM_OF_LOSS_T the vehicle holds where it is
        run(&mut v, 2.0);
        assert_eq!(v.mode, Mode::Hold);
        let q = v.ned_position();
        let moved = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2)).sqrt();
        assert!(moved < 0.05, "moved {moved} m after the stream stopped");
    }

    #[test]
    fn a_yaw_rate_set_point_turns_at_that_rate() {
        let mut v = vehicle();
        arm_and_take_off(&mut v);
        run(&mut v, 6.0);
        // zero velocity, yaw ignored, 0.3 rad/s (NED: clockwise seen from above)
        let rate = MavMessage::SET_POSITION_TARGET_LOCAL_NED(SET_POSITION_TARGET_LOCAL_NED_DATA {
            target_system: 1,
            coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
            type_mask: PositionTargetTypemask::from_bits_truncate(0b010111000111),
            yaw_rate: 0.3,
            ..SET_POSITION_TARGET_LOCAL_NED_DATA::DEFAULT
        });
        v.handle(inbound(rate.clone(), 255));
        assert_eq!(
            cmd(&mut v, MavCmd::MAV_CMD_DO_SET_MODE, OFFBOARD, 255),
            Some(MavResult::MAV_RESULT_ACCEPTED)
        );
        // 20 Hz set-points for 2 s to spin up, then 4 s measured
        let yaw = |v: &Vehicle| -v.cl.plant.state()[5]; // ENU yaw, NED sense
        let mut turned = 0.0f64;
        for k in 0..120 {
            let before = yaw(&v);
            v.handle(inbound(rate.clone(), 255));
            run(&mut v, 0.05);
            if k >= 40 {
                turned += rotorsim_model::controller::wrap_angle(yaw(&v) - before);
            }
        }
        assert_eq!(v.mode, Mode::Offboard);
        // it turned at 2 % of the rate (1.1 deg/s for 1 rad/s) before
        assert!(
            (turned / 4.0 - 0.3).abs() < 0.015,
            "turned at {} rad/s",
            turned / 4.0
        );
    }
}
