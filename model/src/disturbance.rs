//! External disturbances d_x … d_psi of seed 000 eq. 1 (docs/model.md#disturbances) (accelerations).

use serde::{Deserialize, Serialize};

use crate::params::Num;

fn one() -> f64 {
    1.0
}

/// The `[disturbance]` table. `kind` selects the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Disturbance {
    /// No disturbance. (Braces, not a unit variant: serde takes any key beside
    /// the tag of a unit variant, so `scale = 3` went unread.)
    None {},
    /// Constant [d_x, d_y, d_z (m/s²), d_phi, d_theta, d_psi (rad/s²)].
    Constant { value: [f64; 6] },
    /// offset + amplitude sin(frequency t + phase), per channel (frequency in rad/s).
    Sinusoid {
        offset: [f64; 6],
        amplitude: [f64; 6],
        frequency: [f64; 6],
        #[serde(default)]
        phase: [f64; 6],
    },
    /// Seed 000 eq. 33 as read in docs/model.md#disturbances: d_x = d_y = d_z = 0.5 + sin(0.5 t) and
    /// d_phi = d_theta = d_psi = 0.3 + sin(0.3 t), times `scale`. The extraction
    /// order is ambiguous; this preset is that reading, in this one place.
    Seed000 {
        #[serde(default = "one")]
        scale: f64,
    },
    /// A constant horizontal wind acceleration of magnitude `accel` [m/s²] towards
    /// `direction` [rad, from the x axis towards y]: d_x = accel cos, d_y = accel sin.
    Wind {
        accel: f64,
        #[serde(default)]
        direction: f64,
    },
    /// Dryden turbulence (MIL-F-8785C / MIL-HDBK-1797 low-altitude form, exact
    /// discretization; see `dryden.rs`). The gust velocity g enters eq. 1 through
    /// the translational drag: the relative air velocity is v − g, so the
    /// acceleration added is c·g with c = kft/m per axis (seed 000 eq. 1), or
    /// `coupling` [1/s] on every axis when given.
    Dryden {
        /// Mean wind at 20 ft (6.1 m) [m/s]: 7.72 light (15 kt), 15.43 moderate
        /// (30 kt), 23.15 severe (45 kt).
        w20: f64,
        /// Altitude at which scale lengths and intensities are evaluated [m].
        #[serde(default = "two")]
        altitude: f64,
        /// Mean-wind direction, the u axis [rad from x towards y].
        #[serde(default)]
        direction: f64,
        /// Airspeed floor of the filters [m/s].
        #[serde(default = "one")]
        min_airspeed: f64,
        /// Acceleration per m/s of gust [1/s]; absent = kft/m of the plant.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        coupling: Option<f64>,
        /// Seed of the gust noise.
        #[serde(default)]
        seed: u64,
    },
    /// The sum of several disturbances (`[[disturbance.parts]]`, each with its `kind`).
    Sum { parts: Vec<Disturbance> },
}

fn two() -> f64 {
    2.0
}

/// The running state of the stochastic disturbances (the `dryden` parts, in the
/// order they appear in the table). Built by [`Disturbance::state`].
#[derive(Clone, Debug, Default)]
pub struct DisturbanceState {
    gusts: Vec<Gust>,
}

#[derive(Clone, Debug)]
struct Gust {
    filters: crate::dryden::DrydenState,
    coupling: [f64; 3],
    cos_sin: (f64, f64),
}

impl Default for Disturbance {
    fn default() -> Self {
        Disturbance::None {}
    }
}

impl Disturbance {
    /// The deterministic, time-only part at time t (`dryden` parts give zero here;
    /// a run samples them through [`Disturbance::sample`]).
    #[inline]
    pub fn at(&self, t: f64) -> [f64; 6] {
        match self {
            Disturbance::None {} => [0.0; 6],
            Disturbance::Constant { value } => *value,
            Disturbance::Sinusoid {
                offset,
                amplitude,
                frequency,
                phase,
            } => std::array::from_fn(|i| {
                offset[i] + amplitude[i] * (frequency[i] * t + phase[i]).sin()
            }),
            Disturbance::Seed000 { scale } => {
                let lin = scale * (0.5 + (0.5 * t).sin()); // seed 000 eq. 33 (docs/model.md#disturbances reading)
                let ang = scale * (0.3 + (0.3 * t).sin());
                [lin, lin, lin, ang, ang, ang]
            }
            Disturbance::Wind { accel, direction } => {
                let (s, c) = direction.sin_cos();
                [accel * c, accel * s, 0.0, 0.0, 0.0, 0.0]
            }
            Disturbance::Dryden { .. } => [0.0; 6],
            Disturbance::Sum { parts } => {
                let mut d = [0.0; 6];
                for p in parts {
                    let x = p.at(t);
                    for i in 0..6 {
                        d[i] += x[i];
                    }
                }
                d
            }
        }
    }

    /// The state the stochastic parts need, for a run on `plant`.
    pub fn state(&self, plant: &crate::quadrotor::QuadParams) -> DisturbanceState {
        let mut st = DisturbanceState::default();
        self.collect_gusts(plant, &mut st.gusts);
        st
    }

    fn collect_gusts(&self, plant: &crate::quadrotor::QuadParams, out: &mut Vec<Gust>) {
        match self {
            Disturbance::Dryden {
                w20,
                altitude,
                direction,
                min_airspeed,
                coupling,
                seed,
            } => out.push(Gust {
                filters: crate::dryden::DrydenState::new(*altitude, *w20, *min_airspeed, *seed),
                coupling: match coupling {
                    Some(c) => [*c; 3],
                    None => [
                        plant.kftx / plant.mass,
                        plant.kfty / plant.mass,
                        plant.kftz / plant.mass,
                    ],
                },
                cos_sin: (direction.cos(), direction.sin()),
            }),
            Disturbance::Sum { parts } => {
                for p in parts {
                    p.collect_gusts(plant, out);
                }
            }
            _ => {}
        }
    }

    /// The whole disturbance at the start of a control period of length `dt`,
    /// with the vehicle's velocity (the Dryden airspeed); advances the gusts.
    #[inline]
    pub fn sample(
        &self,
        state: &mut DisturbanceState,
        t: f64,
        dt: f64,
        velocity: &[f64; 3],
    ) -> [f64; 6] {
        let mut d = self.at(t);
        if state.gusts.is_empty() {
            return d;
        }
        let airspeed =
            (velocity[0] * velocity[0] + velocity[1] * velocity[1] + velocity[2] * velocity[2])
                .sqrt();
        for g in state.gusts.iter_mut() {
            let [u, v, w] = g.filters.gust();
            let (c, s) = g.cos_sin;
            let gust = [u * c - v * s, u * s + v * c, w];
            for i in 0..3 {
                d[i] += g.coupling[i] * gust[i];
            }
            g.filters.advance(dt, airspeed);
        }
        d
    }

    pub fn validate(&self) -> Result<(), crate::params::ParamError> {
        let check = |field: &str, xs: &[f64]| match xs.iter().find(|x| !x.is_finite()) {
            Some(x) => Err(crate::params::ParamError {
                field: format!("disturbance.{field}"),
                message: format!("must be finite, got {}", Num(*x)),
            }),
            None => Ok(()),
        };
        match self {
            Disturbance::None {} => Ok(()),
            Disturbance::Constant { value } => check("value", value),
            Disturbance::Sinusoid {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                check("offset", offset)?;
                check("amplitude", amplitude)?;
                check("frequency", frequency)?;
                check("phase", phase)
            }
            Disturbance::Seed000 { scale } => check("scale", &[*scale]),
            Disturbance::Wind { accel, direction } => {
                check("accel", &[*accel])?;
                check("direction", &[*direction])
            }
            Disturbance::Dryden {
                w20,
                altitude,
                direction,
                min_airspeed,
                coupling,
                ..
            } => {
                let range = |field: &str, v: f64, lo: f64, hi: f64| {
                    if v.is_finite() && v >= lo && v <= hi {
                        Ok(())
                    } else {
                        Err(crate::params::ParamError {
                            field: format!("disturbance.{field}"),
                            message: format!("{} is out of range [{lo}, {hi}]", Num(v)),
                        })
                    }
                };
                range("w20", *w20, 0.0, 100.0)?;
                // the low-altitude form holds below 1000 ft
                range("altitude", *altitude, 0.5, 304.8)?;
                check("direction", &[*direction])?;
                range("min_airspeed", *min_airspeed, 0.01, 100.0)?;
                if let Some(c) = coupling {
                    range("coupling", *c, 0.0, 100.0)?;
                }
                Ok(())
            }
            Disturbance::Sum { parts } => {
                for (i, p) in parts.iter().enumerate() {
                    p.validate().map_err(|mut e| {
                        e.field = e.field.replacen(
                            "disturbance.",
                            &format!("disturbance.parts[{i}]."),
                            1,
                        );
                        e
                    })?;
                }
                Ok(())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quadrotor::QuadParams;

    fn sum() -> Disturbance {
        Disturbance::Sum {
            parts: vec![
                Disturbance::Seed000 { scale: 2.0 },
                Disturbance::Wind {
                    accel: 1.5,
                    direction: std::f64::consts::FRAC_PI_2,
                },
                Disturbance::Dryden {
                    w20: 10.0,
                    altitude: 2.0,
                    direction: 0.0,
                    min_airspeed: 1.0,
                    coupling: Some(0.3),
                    seed: 4,
                },
            ],
        }
    }

    #[test]
    fn sum_adds_its_parts_and_gusts_are_seeded() {
        let d = sum();
        let t = 1.3;
        let s = Disturbance::Seed000 { scale: 2.0 }.at(t);
        let a = d.at(t);
        assert!((a[0] - s[0]).abs() < 1e-12);
        assert!((a[1] - s[1] - 1.5).abs() < 1e-12);
        assert_eq!(a[3], s[3]);
        let p = QuadParams::default();
        let (mut x, mut y) = (d.state(&p), d.state(&p));
        let v = [0.5, 0.0, 0.0];
        let mut differs = false;
        for k in 0..100 {
            let t = k as f64 * 0.01;
            let (dx, dy) = (d.sample(&mut x, t, 0.01, &v), d.sample(&mut y, t, 0.01, &v));
            assert_eq!(dx, dy);
            differs |= dx != d.at(t);
        }
        assert!(differs, "the gusts add something");
        let text = toml::to_string(&sum()).unwrap();
        assert_eq!(toml::from_str::<Disturbance>(&text).unwrap(), sum());
    }

    #[test]
    fn nested_errors_name_the_part() {
        let mut d = sum();
        if let Disturbance::Sum { parts } = &mut d {
            if let Disturbance::Dryden { altitude, .. } = &mut parts[2] {
                *altitude = 1000.0;
            }
        }
        let e = d.validate().unwrap_err();
        assert_eq!(e.field, "disturbance.parts[2].altitude");
    }
}
