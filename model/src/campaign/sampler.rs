//! Drawing a campaign's samples: one stream per (seed, sample, key), so a
//! sample depends only on the campaign seed and its index.

use crate::reference::Reference;
use crate::scenario::{ConfigError, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::*;

/// The campaign bound to its base scenario: draws samples.
#[derive(Clone, Debug)]
pub struct Sampler {
    pub campaign: Campaign,
    pub(super) base: toml::Value,
    /// The base's `nominal` table is a copy of its `plant` (see
    /// [`keep_the_nominal_model`]): an error there names the `plant` field the
    /// campaign wrote.
    pub(super) nominal_from_plant: bool,
}

/// One drawn sample.
#[derive(Clone, Debug)]
pub struct Sample {
    pub index: u64,
    pub scenario: Scenario,
    /// (column, value) of every varied quantity, in [`Sampler::columns`] order.
    pub values: Vec<(String, toml::Value)>,
}

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn fnv1a(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01B3)
    })
}

/// The RNG of one (seed, sample, stream name): depends on nothing else.
pub fn stream(seed: u64, index: u64, name: &str) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(splitmix(seed ^ splitmix(index)));
    r.set_stream(fnv1a(name));
    r
}

fn draw(d: &Dist, rng: &mut ChaCha8Rng) -> toml::Value {
    let n = |rng: &mut ChaCha8Rng| -> f64 { StandardNormal.sample(rng) };
    let x = match d {
        Dist::Uniform(a, b) => a + (b - a) * rng.gen::<f64>(),
        Dist::Normal(m, s) => m + s * n(rng),
        Dist::LogNormal(m, s) => (m + s * n(rng)).exp(),
        Dist::LogUniform(a, b) => (a.ln() + (b.ln() - a.ln()) * rng.gen::<f64>()).exp(),
        Dist::Choice(xs) => return xs[rng.gen_range(0..xs.len())].clone(),
    };
    toml::Value::Float(x)
}

impl Sampler {
    /// The base scenario the draws start from, as its TOML.
    pub fn base_toml(&self) -> String {
        self.base.to_string()
    }

    /// What the campaign's flights are judged on: an attitude task when the base
    /// flies one and `[reference]` draws no routes (its families are all
    /// position tasks).
    pub fn focus(&self) -> crate::compare::Focus {
        let kind = self.base.get("reference").and_then(|r| r.get("kind"));
        match (&self.campaign.reference, kind.and_then(|k| k.as_str())) {
            (None, Some("attitude")) => crate::compare::Focus::Attitude,
            _ => crate::compare::Focus::Position,
        }
    }

    /// The varied-value columns of the CSV, in order.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.campaign.vary.iter().map(|v| v.key.clone()).collect();
        if self.campaign.reference.is_some() {
            for k in ["family", "speed", "radius", "altitude", "yaw"] {
                c.push(format!("reference.{k}"));
            }
        }
        // the lean exact tracking needs (see `feasibility`), and whether it is
        // within the controllers' tilt limit
        c.push("required_tilt".into());
        c.push("feasible".into());
        c
    }

    /// Sample `index`: the scenario and the drawn values.
    pub fn sample(&self, index: u64) -> Result<Sample, ConfigError> {
        let seed = self.campaign.seed;
        let mut value = self.base.clone();
        let mut values = Vec::new();
        for v in &self.campaign.vary {
            let mut rng = stream(seed, index, &v.key);
            let x = draw(&v.dist, &mut rng);
            let field = format!("vary.\"{}\"", v.key);
            for p in &v.paths {
                let slot = get_mut(&mut value, p).ok_or_else(|| ConfigError {
                    field: field.clone(),
                    message: "no such field in the base scenario".into(),
                })?;
                let put = if v.relative {
                    let base = as_f64(slot).unwrap_or(f64::NAN);
                    toml::Value::Float(base * as_f64(&x).unwrap_or(f64::NAN))
                } else {
                    x.clone()
                };
                set_path(&mut value, p, &field, put)?;
            }
            // an absolute draw is recorded as it was set: rounded into an
            // integer field (a relative one is its factor)
            let recorded = match v.paths.first() {
                Some(p) if !v.relative => get_mut(&mut value, p).cloned().unwrap_or(x),
                _ => x,
            };
            values.push((v.key.clone(), recorded));
        }
        let mut scenario = Scenario::from_document(value).map_err(|mut e| {
            if self.nominal_from_plant {
                if let Some(rest) = e.field.strip_prefix("nominal.") {
                    e.field = format!("plant.{rest}");
                }
            }
            e
        })?;
        scenario.name = format!("{}-{index}", self.campaign.name);
        if let Some(f) = &self.campaign.reference {
            let mut rng = stream(seed, index, "reference");
            let (r, drawn) = family_reference(f, scenario.sim.duration, &mut rng);
            scenario.reference = r;
            values.extend(drawn);
        }
        // per-sample seeds: the controller's initial weights and each gust field
        let mut rng = stream(seed, index, "seeds");
        scenario.sim.seed = rng.gen::<u32>() as u64;
        reseed(&mut scenario.disturbance, &mut rng);
        scenario.validate()?;
        let tilt = super::feasibility::required_tilt(&scenario);
        values.push(("required_tilt".into(), toml::Value::Float(tilt)));
        values.push((
            "feasible".into(),
            toml::Value::Boolean(tilt <= scenario.controller.tilt_max),
        ));
        Ok(Sample {
            index,
            scenario,
            values,
        })
    }
}

/// The checks of one path of a `[vary]` key against its base value `slot`: a
/// relative draw needs a number, and one other than 0 (every draw times 0 is
/// 0, and nothing would be varied); and no path is drawn by two keys (or twice
/// by one), which would compound the factors or keep the last draw while the
/// CSV column of each key showed its own. `drawn` maps the paths seen to their key.
pub(super) fn check_draw(
    field: &str,
    v: &Vary,
    slot: &toml::Value,
    p: &[Seg],
    drawn: &mut std::collections::BTreeMap<String, String>,
) -> Result<(), ConfigError> {
    let fail = |message: String| {
        Err(ConfigError {
            field: field.to_string(),
            message,
        })
    };
    match (v.relative, as_f64(slot)) {
        (true, None) => return fail(format!("relative = true needs a numeric field, found {slot}")),
        (true, Some(0.0)) => {
            return fail(
                "relative = true on a field whose base value is 0: every draw gives 0 (draw the value itself)"
                    .into(),
            )
        }
        _ => {}
    }
    if let Some(other) = drawn.insert(format!("{p:?}"), v.key.clone()) {
        return fail(format!("a path of it is varied by `{other}` too"));
    }
    Ok(())
}

/// A draw of `plant.*` is the vehicle that flies, not what the controllers know:
/// they keep the base's model (its `[nominal]`, else its plant with the `[set]`
/// values), written into the base document as `[nominal]`. To tell them a draw,
/// vary `nominal.*` with it (`"plant.mass, nominal.mass"`).
/// Returns whether it copied the plant.
pub(super) fn keep_the_nominal_model(base: &mut toml::Value, vary: &[Vary]) -> bool {
    let draws_vehicle = vary.iter().any(|v| {
        v.paths
            .iter()
            .any(|p| matches!(p.first(), Some(Seg::Key(k)) if k == "plant" || k == "nominal"))
    });
    if let (true, Some(t)) = (draws_vehicle, base.as_table_mut()) {
        if !t.contains_key("nominal") {
            if let Some(plant) = t.get("plant").cloned() {
                t.insert("nominal".into(), plant);
                return true;
            }
        }
    }
    false
}

fn reseed(d: &mut crate::disturbance::Disturbance, rng: &mut ChaCha8Rng) {
    use crate::disturbance::Disturbance as D;
    match d {
        D::Dryden { seed, .. } => *seed = rng.gen::<u32>() as u64,
        D::Sum { parts } => parts.iter_mut().for_each(|p| reseed(p, rng)),
        _ => {}
    }
}

/// max over u of |(sin u, 2 sin 2u)| = 17/8 (at sin²u = 17/32): the figure-8's
/// peak acceleration over Aω².
const FIGURE8_PEAK_ACCEL: f64 = 2.125;

fn uniform(r: [f64; 2], rng: &mut ChaCha8Rng) -> f64 {
    r[0] + (r[1] - r[0]) * rng.gen::<f64>()
}

/// Draw a family and its numbers. Speeds are path speeds: circle and helix
/// ω = v/r; figure-8 ω = v/(A√2) (its peak speed); waypoints: the prefilter
/// bandwidth gives the longest segment a peak speed of v (a critically damped
/// step of size Δ peaks at ωΔ/e), one segment every 7/ω s.
///
/// With `max_accel`, ω is lowered until the steady route's peak acceleration (the
/// take-off ramp adds to it while it lasts) is at most
/// that: circle and helix rω², figure-8 A ω² max|(sin u, 2 sin 2u)| = 17/8 Aω²,
/// waypoints ω²Δ (the prefilter's step response starts at that acceleration).
fn family_reference(
    f: &Families,
    duration: f64,
    rng: &mut ChaCha8Rng,
) -> (Reference, Vec<(String, toml::Value)>) {
    let family = f.families[rng.gen_range(0..f.families.len())].clone();
    let speed = uniform(f.speed, rng);
    let radius = uniform(f.radius, rng);
    let altitude = uniform(f.altitude, rng);
    let yaw = uniform(f.yaw, rng);
    let climb = uniform(f.climb_rate, rng);
    let center = [0.0, 0.0, altitude];
    // the largest ω whose peak acceleration, `gain`·ω², stays within max_accel
    let cap = |omega: f64, gain: f64| match f.max_accel {
        Some(a) if gain > 0.0 => omega.min((a / gain).sqrt()),
        _ => omega,
    };
    let r = match family.as_str() {
        "circle" => Reference::Circle {
            center,
            radius,
            omega: cap(speed / radius, radius),
            ramp_time: f.ramp_time,
            circle_start: f.circle_start,
            start_altitude: 0.0,
            yaw,
        },
        "helix" => Reference::Helix {
            center,
            radius,
            omega: cap(speed / radius, radius),
            climb_rate: climb,
            ramp_time: f.ramp_time,
            circle_start: f.circle_start,
            start_altitude: 0.0,
            yaw,
        },
        "figure8" => Reference::Figure8 {
            center,
            amplitude: radius,
            omega: cap(
                speed / (radius * std::f64::consts::SQRT_2),
                FIGURE8_PEAK_ACCEL * radius,
            ),
            ramp_time: f.ramp_time,
            circle_start: f.circle_start,
            start_altitude: 0.0,
            yaw,
        },
        _ => {
            let n = rng.gen_range(f.points[0]..=f.points[1]) as usize;
            let mut points = vec![[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, altitude, 0.0]];
            for _ in 0..n {
                points.push([
                    uniform([-radius, radius], rng),
                    uniform([-radius, radius], rng),
                    (altitude + uniform([-0.5, 0.5], rng)).max(0.5),
                    uniform(f.yaw, rng),
                ]);
            }
            let longest = points
                .windows(2)
                .map(|w| {
                    ((w[1][0] - w[0][0]).powi(2)
                        + (w[1][1] - w[0][1]).powi(2)
                        + (w[1][2] - w[0][2]).powi(2))
                    .sqrt()
                })
                .fold(0.0, f64::max)
                .max(1e-3);
            let omega = cap(std::f64::consts::E * speed / longest, longest);
            let segment_time = (7.0 / omega).min(duration / 2.0).max(0.5);
            Reference::Waypoints {
                points,
                segment_time,
                prefilter_omega: omega,
            }
        }
    };
    let values = vec![
        ("reference.family".to_string(), toml::Value::String(family)),
        ("reference.speed".to_string(), toml::Value::Float(speed)),
        ("reference.radius".to_string(), toml::Value::Float(radius)),
        (
            "reference.altitude".to_string(),
            toml::Value::Float(altitude),
        ),
        ("reference.yaw".to_string(), toml::Value::Float(yaw)),
    ];
    (r, values)
}
