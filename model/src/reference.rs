//! Reference trajectories with analytic first and second derivatives.

use serde::{Deserialize, Serialize};

use crate::controller::Setpoint;
use crate::params::Num;

/// A scalar signal with its first two time derivatives.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Jet {
    pub v: f64,
    pub d: f64,
    pub dd: f64,
}

impl Jet {
    pub const fn constant(v: f64) -> Self {
        Jet { v, d: 0.0, dd: 0.0 }
    }
    fn mul(self, o: Jet) -> Jet {
        Jet {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + 2.0 * self.d * o.d + self.v * o.dd,
        }
    }
    fn scale(self, k: f64) -> Jet {
        Jet {
            v: k * self.v,
            d: k * self.d,
            dd: k * self.dd,
        }
    }
    fn add(self, o: Jet) -> Jet {
        Jet {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
    /// sin(w t + p) and cos(w t + p) as jets.
    fn sin(w: f64, t: f64, p: f64) -> Jet {
        let (s, c) = (w * t + p).sin_cos();
        Jet {
            v: s,
            d: w * c,
            dd: -w * w * s,
        }
    }
    fn cos(w: f64, t: f64, p: f64) -> Jet {
        let (s, c) = (w * t + p).sin_cos();
        Jet {
            v: c,
            d: -w * s,
            dd: -w * w * c,
        }
    }
}

/// Quintic smooth ramp 0 → 1 over [t0, t0 + T]: zero velocity and acceleration at
/// both ends. T <= 0 gives an instant step.
pub fn ramp(t: f64, t0: f64, duration: f64) -> Jet {
    if duration <= 0.0 {
        return Jet::constant(if t >= t0 { 1.0 } else { 0.0 });
    }
    let tau = (t - t0) / duration;
    if tau <= 0.0 {
        return Jet::constant(0.0);
    }
    if tau >= 1.0 {
        return Jet::constant(1.0);
    }
    let (t2, t3) = (tau * tau, tau * tau * tau);
    Jet {
        v: t3 * (10.0 - 15.0 * tau + 6.0 * t2),
        d: 30.0 * t2 * (1.0 - tau) * (1.0 - tau) / duration,
        dd: 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (duration * duration),
    }
}

/// Integral of [`ramp`]: a speed that ramps smoothly from 0 to 1.
fn ramp_integral(t: f64, t0: f64, duration: f64) -> Jet {
    let r = ramp(t, t0, duration);
    if duration <= 0.0 {
        return Jet {
            v: (t - t0).max(0.0),
            d: r.v,
            dd: 0.0,
        };
    }
    let tau = ((t - t0) / duration).clamp(0.0, 1.0);
    let within = duration * tau.powi(4) * (2.5 - 3.0 * tau + tau * tau);
    let after = (t - t0 - duration).max(0.0);
    Jet {
        v: within + after,
        d: r.v,
        dd: r.d,
    }
}

fn default_ramp() -> f64 {
    5.0
}

/// The `[reference]` table. `kind` selects the trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Reference {
    /// Hold a position and yaw.
    Hover {
        position: [f64; 3],
        #[serde(default)]
        yaw: f64,
    },
    /// Smoothed (quintic) step from `from` to `to`, starting at `t0`.
    Step {
        from: [f64; 3],
        to: [f64; 3],
        #[serde(default)]
        t0: f64,
        #[serde(default = "default_ramp")]
        rise_time: f64,
        #[serde(default)]
        yaw: f64,
    },
    /// Straight line from `start` at constant `velocity`, reached smoothly over `accel_time`.
    Line {
        start: [f64; 3],
        velocity: [f64; 3],
        #[serde(default)]
        t0: f64,
        #[serde(default = "default_ramp")]
        accel_time: f64,
        #[serde(default)]
        yaw: f64,
    },
    /// Horizontal circle around `center`. The altitude ramps in from
    /// `start_altitude` over [0, ramp_time] (take-off); the radius ramps in over
    /// [circle_start, circle_start + ramp_time].
    Circle {
        center: [f64; 3],
        radius: f64,
        omega: f64,
        #[serde(default = "default_ramp")]
        ramp_time: f64,
        #[serde(default)]
        circle_start: f64,
        #[serde(default)]
        start_altitude: f64,
        #[serde(default)]
        yaw: f64,
    },
    /// Circle that climbs at `climb_rate` once the ramp is done.
    Helix {
        center: [f64; 3],
        radius: f64,
        omega: f64,
        climb_rate: f64,
        #[serde(default = "default_ramp")]
        ramp_time: f64,
        #[serde(default)]
        circle_start: f64,
        #[serde(default)]
        start_altitude: f64,
        #[serde(default)]
        yaw: f64,
    },
    /// Lemniscate x = A sin(w t), y = (A/2) sin(2 w t), ramped in like the circle.
    Figure8 {
        center: [f64; 3],
        amplitude: f64,
        omega: f64,
        #[serde(default = "default_ramp")]
        ramp_time: f64,
        #[serde(default)]
        circle_start: f64,
        #[serde(default)]
        start_altitude: f64,
        #[serde(default)]
        yaw: f64,
    },
    /// Waypoints [x, y, z, yaw], one every `segment_time` seconds, smoothed by a
    /// critically damped second-order prefilter of bandwidth `prefilter_omega`.
    /// The route starts at t = 0 from its first point (a scenario prepends the
    /// initial pose when the first point is elsewhere, see
    /// [`Reference::from_initial_pose`]); leg k starts at (k-1)·segment_time and the
    /// last point is held. Yaw turns the shortest way between points, and the yaw
    /// reference is continuous (it is not wrapped to ±π).
    Waypoints {
        points: Vec<[f64; 4]>,
        segment_time: f64,
        prefilter_omega: f64,
    },
    /// Attitude task (seed 001 §5.1): roll, pitch and yaw follow
    /// offset + amplitude sin(omega t + phase) through `Setpoint.attitude`; the
    /// altitude loop holds `position[2]` (x, y are not controlled). Regulation to
    /// a target attitude is amplitude = 0, offset = target.
    Attitude {
        position: [f64; 3],
        offset: [f64; 3],
        #[serde(default)]
        amplitude: [f64; 3],
        #[serde(default)]
        omega: [f64; 3],
        #[serde(default)]
        phase: [f64; 3],
    },
}

impl Default for Reference {
    fn default() -> Self {
        Reference::Hover {
            position: [0.0, 0.0, 1.0],
            yaw: 0.0,
        }
    }
}

fn setpoint(axes: [Jet; 3], yaw: Jet) -> Setpoint {
    Setpoint {
        pos: [axes[0].v, axes[1].v, axes[2].v],
        vel: [axes[0].d, axes[1].d, axes[2].d],
        acc: [axes[0].dd, axes[1].dd, axes[2].dd],
        yaw: yaw.v,
        yaw_rate: yaw.d,
        yaw_acc: yaw.dd,
        attitude: None,
    }
}

/// Step response of the critically damped prefilter, h(τ) = 1 − (1 + ωτ) e^(−ωτ).
fn prefilter_step(w: f64, tau: f64) -> Jet {
    if tau <= 0.0 {
        return Jet::constant(0.0);
    }
    let e = (-w * tau).exp();
    Jet {
        v: 1.0 - (1.0 + w * tau) * e,
        d: w * w * tau * e,
        dd: w * w * (1.0 - w * tau) * e,
    }
}

impl Reference {
    /// Validate the numbers; errors name the field under `reference`.
    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        let bad = |field: &str, msg: String| {
            Err(crate::params::ParamError {
                field: format!("reference.{field}"),
                message: msg,
            })
        };
        let finite = |field: &str, xs: &[f64]| -> Result<(), crate::params::ParamError> {
            match xs.iter().find(|x| !x.is_finite()) {
                Some(x) => bad(field, format!("must be finite, got {}", Num(*x))),
                None => Ok(()),
            }
        };
        // a fixed point of the route below the ground is unreachable: the vehicle
        // would sit on the ground with status "ok" (a NED z, down positive, is the
        // usual slip)
        let above_ground = |field: &str, z: f64| -> Result<(), crate::params::ParamError> {
            if z >= 0.0 {
                Ok(())
            } else {
                bad(
                    field,
                    format!("z = {} m is below the ground (z = 0, up positive)", Num(z)),
                )
            }
        };
        let nonneg = |field: &str, x: f64| -> Result<(), crate::params::ParamError> {
            if x.is_finite() && x >= 0.0 {
                Ok(())
            } else {
                bad(field, format!("must be >= 0, got {}", Num(x)))
            }
        };
        match self {
            Reference::Hover { position, yaw } => {
                finite("position", position)?;
                above_ground("position", position[2])?;
                finite("yaw", &[*yaw])
            }
            Reference::Step {
                from,
                to,
                t0,
                rise_time,
                yaw,
            } => {
                finite("from", from)?;
                finite("to", to)?;
                above_ground("from", from[2])?;
                above_ground("to", to[2])?;
                finite("t0", &[*t0])?;
                finite("yaw", &[*yaw])?;
                nonneg("rise_time", *rise_time)
            }
            Reference::Line {
                start,
                velocity,
                t0,
                accel_time,
                yaw,
            } => {
                finite("start", start)?;
                above_ground("start", start[2])?;
                finite("velocity", velocity)?;
                finite("t0", &[*t0])?;
                finite("yaw", &[*yaw])?;
                nonneg("accel_time", *accel_time)
            }
            Reference::Circle {
                center,
                radius: size,
                omega,
                ramp_time,
                circle_start,
                start_altitude,
                yaw,
            }
            | Reference::Helix {
                center,
                radius: size,
                omega,
                ramp_time,
                circle_start,
                start_altitude,
                yaw,
                ..
            }
            | Reference::Figure8 {
                center,
                amplitude: size,
                omega,
                ramp_time,
                circle_start,
                start_altitude,
                yaw,
            } => {
                let size_field = match self {
                    Reference::Figure8 { .. } => "amplitude",
                    _ => "radius",
                };
                finite("center", center)?;
                above_ground("center", center[2])?;
                nonneg("circle_start", *circle_start)?;
                nonneg(size_field, *size)?;
                finite("omega", &[*omega])?;
                finite("start_altitude", &[*start_altitude])?;
                above_ground("start_altitude", *start_altitude)?;
                finite("yaw", &[*yaw])?;
                if let Reference::Helix { climb_rate, .. } = self {
                    finite("climb_rate", &[*climb_rate])?;
                }
                nonneg("ramp_time", *ramp_time)
            }
            Reference::Waypoints {
                points,
                segment_time,
                prefilter_omega,
            } => {
                if points.is_empty() {
                    return bad("points", "needs at least one waypoint".into());
                }
                for (i, p) in points.iter().enumerate() {
                    finite("points", p)?;
                    above_ground(&format!("points[{i}]"), p[2])?;
                }
                if !(segment_time.is_finite() && *segment_time > 0.0) {
                    return bad(
                        "segment_time",
                        format!("must be > 0, got {}", Num(*segment_time)),
                    );
                }
                if !(prefilter_omega.is_finite() && *prefilter_omega > 0.0) {
                    return bad(
                        "prefilter_omega",
                        format!("must be > 0, got {}", Num(*prefilter_omega)),
                    );
                }
                Ok(())
            }
            Reference::Attitude {
                position,
                offset,
                amplitude,
                omega,
                phase,
            } => {
                finite("position", position)?;
                above_ground("position", position[2])?;
                finite("offset", offset)?;
                finite("amplitude", amplitude)?;
                finite("omega", omega)?;
                finite("phase", phase)
            }
        }
    }

    /// The reference as flown from the initial pose [x, y, z, yaw]: a waypoint
    /// route whose first point is not that pose starts there and reaches its
    /// first point after one segment. Other references are unchanged.
    pub fn from_initial_pose(&self, pose: [f64; 4]) -> Reference {
        match self {
            Reference::Waypoints {
                points,
                segment_time,
                prefilter_omega,
            } if points.first().is_some_and(|p| *p != pose) => {
                let mut route = Vec::with_capacity(points.len() + 1);
                route.push(pose);
                route.extend_from_slice(points);
                Reference::Waypoints {
                    points: route,
                    segment_time: *segment_time,
                    prefilter_omega: *prefilter_omega,
                }
            }
            other => other.clone(),
        }
    }

    /// The set-point at time t.
    pub fn sample(&self, t: f64) -> Setpoint {
        match *self {
            Reference::Hover { position, yaw } => {
                setpoint(position.map(Jet::constant), Jet::constant(yaw))
            }
            Reference::Step {
                from,
                to,
                t0,
                rise_time,
                yaw,
            } => {
                let r = ramp(t, t0, rise_time);
                let ax = |i: usize| Jet::constant(from[i]).add(r.scale(to[i] - from[i]));
                setpoint([ax(0), ax(1), ax(2)], Jet::constant(yaw))
            }
            Reference::Line {
                start,
                velocity,
                t0,
                accel_time,
                yaw,
            } => {
                let g = ramp_integral(t, t0, accel_time);
                let ax = |i: usize| Jet::constant(start[i]).add(g.scale(velocity[i]));
                setpoint([ax(0), ax(1), ax(2)], Jet::constant(yaw))
            }
            Reference::Circle {
                center,
                radius,
                omega,
                ramp_time,
                circle_start,
                start_altitude,
                yaw,
            }
            | Reference::Helix {
                center,
                radius,
                omega,
                ramp_time,
                circle_start,
                start_altitude,
                yaw,
                ..
            } => {
                // a circle is a helix that does not climb
                let climb_rate = match *self {
                    Reference::Helix { climb_rate, .. } => climb_rate,
                    _ => 0.0,
                };
                orbit(
                    t,
                    center,
                    radius,
                    omega,
                    climb_rate,
                    ramp_time,
                    circle_start,
                    start_altitude,
                    yaw,
                )
            }
            Reference::Figure8 {
                center,
                amplitude,
                omega,
                ramp_time,
                circle_start,
                start_altitude,
                yaw,
            } => {
                let a = ramp(t, circle_start, ramp_time);
                let x = Jet::constant(center[0]).add(
                    a.mul(Jet::sin(omega, t - circle_start, 0.0))
                        .scale(amplitude),
                );
                let y = Jet::constant(center[1]).add(
                    a.mul(Jet::sin(2.0 * omega, t - circle_start, 0.0))
                        .scale(0.5 * amplitude),
                );
                let z = Jet::constant(start_altitude)
                    .add(ramp(t, 0.0, ramp_time).scale(center[2] - start_altitude));
                setpoint([x, y, z], Jet::constant(yaw))
            }
            Reference::Waypoints {
                ref points,
                segment_time,
                prefilter_omega,
            } => {
                let p0 = points[0];
                let mut axes = [0, 1, 2, 3].map(|i| Jet::constant(p0[i]));
                for k in 1..points.len() {
                    // leg k (point k-1 -> k) starts at (k-1)·segment_time
                    let tk = (k - 1) as f64 * segment_time;
                    if t <= tk {
                        break;
                    }
                    let h = prefilter_step(prefilter_omega, t - tk);
                    for (i, a) in axes.iter_mut().enumerate() {
                        let mut step = points[k][i] - points[k - 1][i];
                        if i == 3 {
                            // yaw turns the shortest way, and stays continuous
                            step = crate::controller::wrap_angle(step);
                        }
                        *a = a.add(h.scale(step));
                    }
                }
                setpoint([axes[0], axes[1], axes[2]], axes[3])
            }
            Reference::Attitude {
                position,
                offset,
                amplitude,
                omega,
                phase,
            } => {
                let ang: [Jet; 3] = std::array::from_fn(|i| {
                    Jet::constant(offset[i])
                        .add(Jet::sin(omega[i], t, phase[i]).scale(amplitude[i]))
                });
                let mut sp = setpoint(position.map(Jet::constant), ang[2]);
                sp.attitude = Some(crate::controller::AttitudeSetpoint {
                    angles: ang.map(|j| j.v),
                    rates: ang.map(|j| j.d),
                    accels: ang.map(|j| j.dd),
                    thrust: None,
                });
                sp
            }
        }
    }
}

/// Circle or helix: altitude ramps over [0, T], radius over [t_c, t_c + T]; the
/// angle is ω (t − t_c), so the orbit starts at (center + [r, 0]) direction.
#[allow(clippy::too_many_arguments)]
fn orbit(
    t: f64,
    center: [f64; 3],
    radius: f64,
    omega: f64,
    climb_rate: f64,
    ramp_time: f64,
    circle_start: f64,
    start_altitude: f64,
    yaw: f64,
) -> Setpoint {
    let a = ramp(t, circle_start, ramp_time);
    let tc = t - circle_start;
    let x = Jet::constant(center[0]).add(a.mul(Jet::cos(omega, tc, 0.0)).scale(radius));
    let y = Jet::constant(center[1]).add(a.mul(Jet::sin(omega, tc, 0.0)).scale(radius));
    let z = Jet::constant(start_altitude)
        .add(ramp(t, 0.0, ramp_time).scale(center[2] - start_altitude))
        .add(ramp_integral(t, circle_start, ramp_time).scale(climb_rate));
    setpoint([x, y, z], Jet::constant(yaw))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of the position agree with the analytic derivatives.
    #[test]
    fn analytic_derivatives_match_finite_differences() {
        let refs = [
            Reference::Step {
                from: [0.0; 3],
                to: [1.0, -2.0, 3.0],
                t0: 0.5,
                rise_time: 2.0,
                yaw: 0.0,
            },
            Reference::Line {
                start: [0.0; 3],
                velocity: [1.0, 0.5, 0.2],
                t0: 0.0,
                accel_time: 2.0,
                yaw: 0.0,
            },
            Reference::Circle {
                center: [0.0, 0.0, 1.0],
                radius: 1.0,
                omega: 0.5,
                ramp_time: 5.0,
                circle_start: 1.0,
                start_altitude: 0.0,
                yaw: 0.0,
            },
            Reference::Helix {
                center: [0.0, 0.0, 1.0],
                radius: 1.0,
                omega: 0.5,
                climb_rate: 0.1,
                ramp_time: 5.0,
                circle_start: 1.0,
                start_altitude: 0.0,
                yaw: 0.0,
            },
            Reference::Figure8 {
                center: [0.0, 0.0, 1.0],
                amplitude: 1.0,
                omega: 0.5,
                ramp_time: 5.0,
                circle_start: 1.0,
                start_altitude: 0.0,
                yaw: 0.0,
            },
            Reference::Waypoints {
                points: vec![
                    [0.0, 0.0, 0.0, 0.0],
                    [1.0, 0.0, 1.0, 0.5],
                    [1.0, 1.0, 1.0, 0.0],
                ],
                segment_time: 3.0,
                prefilter_omega: 2.0,
            },
        ];
        let h = 1e-5;
        for r in &refs {
            for &t in &[0.7, 1.3, 2.9, 4.1, 6.5, 9.0] {
                let (a, b, c) = (r.sample(t - h), r.sample(t), r.sample(t + h));
                for i in 0..3 {
                    let d = (c.pos[i] - a.pos[i]) / (2.0 * h);
                    let dd = (c.vel[i] - a.vel[i]) / (2.0 * h);
                    assert!(
                        (d - b.vel[i]).abs() < 1e-6,
                        "{r:?} vel {i} at {t}: {d} vs {}",
                        b.vel[i]
                    );
                    assert!(
                        (dd - b.acc[i]).abs() < 1e-5,
                        "{r:?} acc {i} at {t}: {dd} vs {}",
                        b.acc[i]
                    );
                }
            }
        }
    }

    #[test]
    fn circle_reaches_radius_and_altitude() {
        let r = Reference::Circle {
            center: [0.0, 0.0, 1.0],
            radius: 1.0,
            omega: 0.5,
            ramp_time: 5.0,
            circle_start: 0.0,
            start_altitude: 0.0,
            yaw: 0.0,
        };
        let s0 = r.sample(0.0);
        assert_eq!(s0.pos, [0.0, 0.0, 0.0]);
        let s = r.sample(7.0);
        assert!(((s.pos[0].powi(2) + s.pos[1].powi(2)).sqrt() - 1.0).abs() < 1e-12);
        assert!((s.pos[2] - 1.0).abs() < 1e-12);
        let speed = (s.vel[0].powi(2) + s.vel[1].powi(2)).sqrt();
        assert!((speed - 0.5).abs() < 1e-12);
    }

    fn route(points: Vec<[f64; 4]>) -> Reference {
        Reference::Waypoints {
            points,
            segment_time: 4.0,
            prefilter_omega: 3.0,
        }
    }

    #[test]
    fn waypoint_yaw_turns_the_shortest_way_and_stays_continuous() {
        // 3.1 -> -1.6 rad is a turn of +1.58 rad (through ±π), not -4.7
        let (from, to) = (3.1, -1.6);
        let r = route(vec![[0.0, 0.0, 1.0, from], [0.0, 0.0, 1.0, to]]);
        let end = r.sample(60.0);
        let turn = to - from + 2.0 * std::f64::consts::PI;
        assert!((end.yaw - (from + turn)).abs() < 1e-9, "{}", end.yaw);
        let mut last = r.sample(0.0).yaw;
        for k in 1..=4000 {
            let y = r.sample(k as f64 * 1e-3).yaw;
            assert!(
                y >= last - 1e-12 && (y - last).abs() < 0.01,
                "jump at {k}: {last} -> {y}"
            );
            last = y;
        }
    }

    #[test]
    fn a_route_starts_at_once_from_the_initial_pose() {
        let r = route(vec![[0.0, 0.0, 1.5, 0.0], [1.0, 0.0, 1.5, 0.0]]);
        let flown = r.from_initial_pose([0.0, 0.0, 0.0, 0.0]);
        // the vehicle sits on the ground at t = 0, and the route climbs at once
        assert_eq!(flown.sample(0.0).pos, [0.0, 0.0, 0.0]);
        assert!(flown.sample(0.1).vel[2] > 0.0);
        assert!((flown.sample(3.9).pos[2] - 1.5).abs() < 0.01);
        assert!((flown.sample(60.0).pos[0] - 1.0).abs() < 1e-9);
        // a route that already starts at the initial pose is flown as given
        assert_eq!(r.from_initial_pose([0.0, 0.0, 1.5, 0.0]), r);
        assert!(r.sample(0.1).vel[0] > 0.0);
    }
}
