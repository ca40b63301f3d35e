//! DO_ORBIT as PX4's orbit flight task flies it on a multicopter: a circle of
//! a given radius and tangential speed (the radius' sign gives the direction),
//! a yaw behaviour, a centre; ORBIT_EXECUTION_STATUS while it runs.

use mavlink::dialects::common::*;

use super::{hold, Mode, Vehicle};
use crate::frames;
use crate::prefilter::{AxisTarget, Limits};

/// PX4's orbit limits (FlightTaskOrbit): radius [m] and the default speed [m/s].
pub(super) const ORBIT_RADIUS_MIN: f64 = 1.0;
pub(super) const ORBIT_RADIUS_MAX: f64 = 1000.0;
const ORBIT_SPEED_DEFAULT: f64 = 1.0;
/// FlightTaskOrbit's speed limits: at most 10 m/s, and v²/r below 2 m/s².
const ORBIT_SPEED_MAX: f64 = 10.0;
const ORBIT_ACC_MAX: f64 = 2.0;
/// An orbit in progress: the reference moves on the circle at a constant
/// angular rate from where the vehicle joined it.
#[derive(Clone, Debug)]
pub(super) struct Orbit {
    pub(super) centre: [f64; 2],
    pub(super) radius: f64,
    /// Tangential speed [m/s], positive clockwise seen from above (MAVLink's sign
    /// convention for DO_ORBIT's radius).
    pub(super) speed: f64,
    pub(super) alt: f64,
    pub(super) yaw_behaviour: OrbitYawBehaviour,
    /// Angle of the joining point from the centre (ENU, CCW from East) and when.
    pub(super) phase0: f64,
    pub(super) t0: f64,
    pub(super) initial_yaw: f64,
}

impl Orbit {
    /// Angular rate of the reference around the centre (ENU: CCW positive).
    pub(super) fn rate(&self) -> f64 {
        -self.speed / self.radius
    }

    pub(super) fn phase(&self, t: f64) -> f64 {
        self.phase0 + self.rate() * (t - self.t0)
    }
}

impl Vehicle {
    /// DO_ORBIT: param1 radius [m] (sign: positive clockwise), param2 tangential
    /// speed [m/s] (NaN: 1 m/s, or the current orbit's), param3 yaw behaviour
    /// (ORBIT_YAW_BEHAVIOUR; NaN: face the centre), param5..7 the centre
    /// (unset: the current position, or the current orbit's centre).
    pub(super) fn start_orbit(
        &mut self,
        p: &[f32; 7],
        int: Option<(i32, i32, MavFrame)>,
    ) -> MavResult {
        if !self.flying {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                "Orbit denied: not flying",
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        let c = match self.command_position(p, int, false) {
            Ok(c) => c,
            Err(r) => return r,
        };
        let current = self.nav.orbit.clone().filter(|_| self.mode == Mode::Orbit);
        let r = p[0] as f64;
        let here = self.ref_or_pos();
        let radius = if r.is_finite() && r != 0.0 {
            r.abs()
        } else {
            current
                .as_ref()
                .map_or(ORBIT_RADIUS_MIN * 5.0, |o| o.radius)
        };
        if !(ORBIT_RADIUS_MIN..=ORBIT_RADIUS_MAX).contains(&radius) {
            self.text(
                MavSeverity::MAV_SEVERITY_WARNING,
                &format!("Orbit denied: radius {radius:.1} m outside [1, 1000] m"),
            );
            return MavResult::MAV_RESULT_DENIED;
        }
        let clockwise = if r.is_finite() && r != 0.0 {
            r > 0.0
        } else {
            current.as_ref().is_none_or(|o| o.speed >= 0.0)
        };
        let v = p[1] as f64;
        let mut speed = if v.is_finite() && v != 0.0 {
            v.abs()
        } else {
            current
                .as_ref()
                .map_or(ORBIT_SPEED_DEFAULT, |o| o.speed.abs())
        };
        let yaw_behaviour = if p[2].is_finite() {
            match p[2] as u32 {
                0 => OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER,
                1 => OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_INITIAL_HEADING,
                2 | 4 => OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_UNCONTROLLED,
                3 => OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TANGENT_TO_CIRCLE,
                _ => current.as_ref().map_or(
                    OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER,
                    |o| o.yaw_behaviour,
                ),
            }
        } else {
            OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER
        };
        let centre_default = current.as_ref().map_or([here[0], here[1], here[2]], |o| {
            [o.centre[0], o.centre[1], o.alt]
        });
        let centre = Self::fill(c, centre_default);
        if let Err(r) = self.check_target(centre) {
            return r;
        }
        // the speed the reference can fly: the horizontal speed limit, the
        // acceleration limit for the centripetal acceleration v²/r, and the
        // yaw-rate limit when the heading turns with the orbit
        let mut cap = self
            .params
            .get("MPC_XY_VEL_MAX")
            .min(ORBIT_SPEED_MAX)
            .min((ORBIT_ACC_MAX * radius).sqrt());
        if matches!(
            yaw_behaviour,
            OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TO_CIRCLE_CENTER
                | OrbitYawBehaviour::ORBIT_YAW_BEHAVIOUR_HOLD_FRONT_TANGENT_TO_CIRCLE
        ) {
            cap = cap.min(Limits::default().yaw_rate_max * radius);
        }
        if speed > cap {
            self.text(
                MavSeverity::MAV_SEVERITY_INFO,
                &format!("Orbit speed limited to {cap:.2} m/s"),
            );
            speed = cap;
        }
        // the edge of the circle must be inside the fence too (its farthest point)
        let far = [
            centre[0] + radius * (centre[0] - self.nav.home[0]).signum(),
            centre[1] + radius * (centre[1] - self.nav.home[1]).signum(),
            centre[2],
        ];
        if let Err(r) = self.check_target(far) {
            return r;
        }
        let d = [here[0] - centre[0], here[1] - centre[1]];
        let phase0 = if d[0].hypot(d[1]) > 1e-3 {
            d[1].atan2(d[0])
        } else {
            0.0
        };
        self.nav.orbit = Some(Orbit {
            centre: [centre[0], centre[1]],
            radius,
            speed: if clockwise { speed } else { -speed },
            alt: centre[2],
            yaw_behaviour,
            phase0: current.as_ref().map_or(phase0, |o| o.phase(self.t())),
            t0: self.t(),
            initial_yaw: self.pf.sp.yaw,
        });
        self.nav.paused_mission = false;
        self.set_mode(Mode::Orbit);
        MavResult::MAV_RESULT_ACCEPTED
    }

    /// The orbit's reference point: on the circle, with the tangential velocity
    /// and the centripetal acceleration fed forward.
    pub(super) fn orbit_target(&mut self) -> [AxisTarget; 3] {
        let Some(o) = &self.nav.orbit else {
            return hold(self.hold_pos);
        };
        let (phase, w, r) = (o.phase(self.t()), o.rate(), o.radius);
        let (s, c) = phase.sin_cos();
        let track = |pos: f64, vel: f64, acc: f64| AxisTarget::Track { pos, vel, acc };
        [
            track(o.centre[0] + r * c, -r * w * s, -r * w * w * c),
            track(o.centre[1] + r * s, r * w * c, -r * w * w * s),
            AxisTarget::Position {
                pos: o.alt,
                vel: 0.0,
            },
        ]
    }

    /// ORBIT_EXECUTION_STATUS while orbiting, as PX4 fills it: radius signed
    /// (positive clockwise), centre lat/lon ·1e7 and altitude AMSL, frame
    /// MAV_FRAME_GLOBAL.
    pub(super) fn orbit_status(&self) -> Option<MavMessage> {
        let o = self
            .nav
            .orbit
            .as_ref()
            .filter(|_| self.mode == Mode::Orbit)?;
        let (lat, lon, alt) =
            self.cfg
                .home
                .ned_to_global(frames::enu_to_ned([o.centre[0], o.centre[1], o.alt]));
        Some(MavMessage::ORBIT_EXECUTION_STATUS(
            ORBIT_EXECUTION_STATUS_DATA {
                time_usec: (self.t() * 1e6) as u64,
                radius: (o.radius * o.speed.signum()) as f32,
                x: (lat * 1e7).round() as i32,
                y: (lon * 1e7).round() as i32,
                z: alt as f32,
                frame: MavFrame::MAV_FRAME_GLOBAL,
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::*;
    use MavCmd::*;
    use MavResult::*;

    #[test]
    fn orbit_flies_its_radius_at_its_speed_facing_the_centre() {
        let mut v = vehicle();
        hover(&mut v);
        // centre 4 m east of the vehicle, radius 3 m clockwise, 1.2 m/s
        let (x, y) = latlon(&v, 0.0, 4.0);
        let r = cmd_int(
            &mut v,
            MAV_CMD_DO_ORBIT,
            [3.0, 1.2, 0.0, f32::NAN],
            x,
            y,
            f32::NAN,
            MavFrame::MAV_FRAME_GLOBAL_INT,
        );
        assert_eq!(r, Some(MAV_RESULT_ACCEPTED));
        assert_eq!(v.mode, Mode::Orbit);
        run(&mut v, 15.0);
        let (mut rmin, mut rmax, mut vsum, mut n, mut yaw_err): (f64, f64, f64, f64, f64) =
            (1e9, 0.0, 0.0, 0.0, 0.0);
        let mut turned = 0.0;
        let mut last = None;
        for _ in 0..(20.0 / v.cl.control_dt) as usize {
            v.tick();
            v.out.clear();
            let s = v.cl.plant.state();
            let d = [s[0] - 4.0, s[1]];
            let rr = d[0].hypot(d[1]);
            rmin = rmin.min(rr);
            rmax = rmax.max(rr);
            vsum += s[6].hypot(s[7]);
            n += 1.0;
            let to_centre = (-d[1]).atan2(-d[0]);
            yaw_err = yaw_err.max(rotorsim_model::controller::wrap_angle(s[5] - to_centre).abs());
            let a = d[1].atan2(d[0]);
            if let Some(l) = last {
                turned += rotorsim_model::controller::wrap_angle(a - l);
            }
            last = Some(a);
        }
        println!("radius {rmin:.3}..{rmax:.3} m, mean speed {:.3} m/s, yaw error {:.3} rad, turned {turned:.2} rad", vsum / n, yaw_err);
        assert!(rmin > 2.85 && rmax < 3.15, "radius {rmin}..{rmax}");
        assert!((vsum / n - 1.2).abs() < 0.06, "speed {}", vsum / n);
        assert!(
            turned < -7.0,
            "clockwise seen from above (ENU angle decreasing): {turned}"
        );
        assert!(yaw_err < 0.1, "{yaw_err}");
        let st = v.orbit_status().expect("orbit status while orbiting");
        match st {
            MavMessage::ORBIT_EXECUTION_STATUS(o) => assert_eq!(o.radius, 3.0),
            _ => unreachable!(),
        }
    }
}

#[cfg(test)]
mod long_orbits {
    use super::super::test_util::*;
    use super::*;
    use MavCmd::*;

    /// Orbits past the example: the smallest and a large radius, both
    /// directions, every yaw behaviour, five minutes each; the radius and the
    /// speed stay within 5 % once joined, and nothing diverges.
    #[test]
    fn five_minute_orbits_of_every_kind_stay_on_their_circle() {
        for (radius, speed, yaw) in [
            (1.0, 1.0, 0.0),
            (-3.0, 1.5, 1.0),
            (12.0, 3.0, 3.0),
            (-25.0, 2.5, 2.0),
            (6.0, 8.0, 0.0),
        ] {
            let mut v = vehicle();
            hover(&mut v);
            let r = cmd(
                &mut v,
                MAV_CMD_DO_ORBIT,
                [radius, speed, yaw, 0.0, f32::NAN, f32::NAN, f32::NAN],
                255,
            );
            assert_eq!(r, Some(MavResult::MAV_RESULT_ACCEPTED));
            let o = v.nav.orbit.clone().unwrap();
            run(&mut v, 30.0);
            let (mut rmin, mut rmax, mut vsum, mut n) = (f64::INFINITY, 0.0f64, 0.0, 0.0);
            for _ in 0..(300.0 / v.cl.control_dt) as usize {
                v.tick();
                v.out.clear();
                let s = v.cl.plant.state();
                let d = (s[0] - o.centre[0]).hypot(s[1] - o.centre[1]);
                rmin = rmin.min(d);
                rmax = rmax.max(d);
                vsum += s[6].hypot(s[7]);
                n += 1.0;
                assert!(
                    !v.crashed && v.flying,
                    "r {radius}: crashed at t = {}",
                    v.t()
                );
            }
            let (r, vm) = (o.radius, vsum / n);
            println!(
                "r {radius} v {speed} yaw {yaw}: flown at {:.2} m/s (asked {speed}), radius {rmin:.3}..{rmax:.3} m, mean speed {vm:.3} m/s",
                o.speed.abs()
            );
            assert!(rmin > 0.95 * r && rmax < 1.05 * r, "{rmin}..{rmax} for {r}");
            assert!(
                (vm - o.speed.abs()).abs() < 0.05 * o.speed.abs(),
                "{vm} for {}",
                o.speed
            );
        }
    }
}
