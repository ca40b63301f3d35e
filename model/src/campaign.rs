//! Monte Carlo campaigns: a base scenario, distributions over its fields
//! (addressed by config path, `plant.mass`), reference families, and a pass rule.
//!
//! Pure: no I/O. A sample's scenario depends only on (campaign seed, sample
//! index): every varied field draws from its own ChaCha8 stream, keyed by the
//! sample and the field's path, so adding a field does not change the others'
//! draws, and the thread that draws it does not matter.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::metrics::Metrics;
use crate::reference::Reference;
use crate::scenario::{ConfigError, Scenario};

fn err<T>(field: impl Into<String>, message: impl Into<String>) -> Result<T, ConfigError> {
    Err(ConfigError {
        field: field.into(),
        message: message.into(),
    })
}

/// A distribution of one varied field.
#[derive(Clone, Debug, PartialEq)]
pub enum Dist {
    Uniform(f64, f64),
    /// mean, standard deviation
    Normal(f64, f64),
    /// mu, sigma of ln x
    LogNormal(f64, f64),
    LogUniform(f64, f64),
    Choice(Vec<toml::Value>),
}

/// `[vary]` entry: one draw, applied to every path of the key (`"a, b"`).
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The key as written (the CSV column name).
    pub key: String,
    pub paths: Vec<Vec<Seg>>,
    pub dist: Dist,
    /// Multiply the base value by the draw.
    pub relative: bool,
}

/// One step of a config path: a table key or an array index.
#[derive(Clone, Debug, PartialEq)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// Reference families (`[reference]` of a campaign): a family and its numbers
/// are drawn per sample and replace the base's reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Families {
    pub families: Vec<String>,
    /// Path speed [m/s].
    pub speed: [f64; 2],
    /// Circle and helix radius, figure-8 amplitude, half-width of the waypoint box [m].
    pub radius: [f64; 2],
    /// Flight altitude [m].
    pub altitude: [f64; 2],
    /// Yaw: constant for circle, figure-8 and helix; per waypoint otherwise [rad].
    pub yaw: [f64; 2],
    /// Helix climb rate [m/s].
    pub climb_rate: [f64; 2],
    /// Number of random waypoints after the take-off point.
    pub points: [u64; 2],
    /// Take-off ramp and circle start of circle, helix and figure-8 [s].
    pub ramp_time: f64,
    pub circle_start: f64,
}

pub const FAMILIES: &[&str] = &["circle", "figure8", "helix", "waypoints"];

/// `[pass]`: what counts as a successful flight (besides no crash, no divergence
/// and finite values).
#[derive(Clone, Debug, PartialEq)]
pub struct PassRule {
    /// Position RMSE limit [m].
    pub max_rmse: f64,
    /// Maximum position error limit [m].
    pub max_error: f64,
    /// Largest share of the window with the mixer saturated [0, 1].
    pub max_saturation: f64,
}

impl Default for PassRule {
    fn default() -> Self {
        PassRule {
            max_rmse: f64::INFINITY,
            max_error: f64::INFINITY,
            max_saturation: 1.0,
        }
    }
}

impl PassRule {
    /// `status` is the run status of `compare::run_one` ("ok", "crashed", …).
    pub fn passes(&self, status: &str, m: Option<&Metrics>) -> bool {
        match m {
            Some(m) if status == "ok" => {
                m.position_rmse <= self.max_rmse
                    && m.position_max <= self.max_error
                    && m.saturation_fraction <= self.max_saturation
            }
            _ => false,
        }
    }
}

/// A parsed campaign file.
#[derive(Clone, Debug, PartialEq)]
pub struct Campaign {
    pub name: String,
    pub description: String,
    /// A preset name or a scenario file (resolved by the caller).
    pub base: String,
    pub controllers: Vec<String>,
    pub samples: u64,
    pub seed: u64,
    /// `[set]`: fixed overrides by path, applied to the base first.
    pub set: Vec<(String, Vec<Seg>, toml::Value)>,
    pub vary: Vec<Vary>,
    pub reference: Option<Families>,
    pub pass: PassRule,
}

/// Parse `plant.mass` or `disturbance.parts[1].accel`.
pub fn parse_path(text: &str) -> Result<Vec<Seg>, String> {
    let mut out = Vec::new();
    for part in text.trim().split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if key.is_empty()
            || !key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(format!("`{text}` is not a config path"));
        }
        out.push(Seg::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .ok_or_else(|| format!("`{text}`: unclosed ["))?;
            let n: usize = rest[1..close]
                .parse()
                .map_err(|_| format!("`{text}`: bad index `{}`", &rest[1..close]))?;
            out.push(Seg::Index(n));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(format!("`{text}` is not a config path"));
            }
        }
    }
    Ok(out)
}

fn get_mut<'a>(v: &'a mut toml::Value, path: &[Seg]) -> Option<&'a mut toml::Value> {
    let mut cur = v;
    for s in path {
        cur = match (s, cur) {
            (Seg::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (Seg::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// Set an existing field; an absent one is an error naming it.
fn set_path(
    v: &mut toml::Value,
    path: &[Seg],
    field: &str,
    value: toml::Value,
) -> Result<(), ConfigError> {
    match get_mut(v, path) {
        Some(slot) => {
            *slot = match (&*slot, value) {
                // keep the field's type: numbers into floats stay floats, into integers round
                (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
                (toml::Value::Integer(_), toml::Value::Float(f)) if f.is_finite() => {
                    toml::Value::Integer(f.round() as i64)
                }
                (_, x) => x,
            };
            Ok(())
        }
        None => err(
            field,
            "no such field in the base scenario (see `rotorsim scenarios --show <base>`)",
        ),
    }
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn pair(v: &toml::Value, field: &str) -> Result<[f64; 2], ConfigError> {
    match v
        .as_array()
        .map(|a| a.iter().map(as_f64).collect::<Option<Vec<_>>>())
    {
        Some(Some(x)) if x.len() == 2 && x.iter().all(|v| v.is_finite()) => Ok([x[0], x[1]]),
        _ => err(field, format!("expects two finite numbers [a, b], got {v}")),
    }
}

fn range(v: &toml::Value, field: &str) -> Result<[f64; 2], ConfigError> {
    let [a, b] = pair(v, field)?;
    if a > b {
        return err(field, format!("inverted range [{a}, {b}] (needs a <= b)"));
    }
    Ok([a, b])
}

fn parse_dist(key: &str, v: &toml::Value) -> Result<(Dist, bool), ConfigError> {
    let field = format!("vary.\"{key}\"");
    let Some(t) = v.as_table() else {
        return err(
            field,
            "expects a table such as { uniform = [0.8, 1.2], relative = true }",
        );
    };
    let mut dist = None;
    let mut relative = false;
    for (k, x) in t {
        let f = format!("{field}.{k}");
        let d = match k.as_str() {
            "relative" => {
                relative = x
                    .as_bool()
                    .ok_or_else(|| ConfigError {
                        field: f.clone(),
                        message: "must be true or false".into(),
                    })?;
                continue;
            }
            "uniform" => {
                let [a, b] = range(x, &f)?;
                Dist::Uniform(a, b)
            }
            "loguniform" => {
                let [a, b] = range(x, &f)?;
                if a <= 0.0 {
                    return err(f, format!("needs 0 < a <= b, got [{a}, {b}]"));
                }
                Dist::LogUniform(a, b)
            }
            "normal" | "lognormal" => {
                let [m, s] = pair(x, &f)?;
                if s < 0.0 {
                    return err(f, format!("negative standard deviation {s}"));
                }
                if k == "normal" {
                    Dist::Normal(m, s)
                } else {
                    Dist::LogNormal(m, s)
                }
            }
            "choice" => match x.as_array() {
                Some(a) if !a.is_empty() => Dist::Choice(a.clone()),
                _ => return err(f, "expects a non-empty array of values"),
            },
            other => {
                return err(
                    f,
                    format!(
                        "unknown key `{other}`; expected one of uniform, normal, lognormal, loguniform, choice, relative"
                    ),
                )
            }
        };
        if dist.replace(d).is_some() {
            return err(field, "gives more than one distribution");
        }
    }
    let dist = dist.ok_or_else(|| ConfigError {
        field: field.clone(),
        message: "gives no distribution (uniform, normal, lognormal, loguniform or choice)".into(),
    })?;
    if relative {
        if let Dist::Choice(xs) = &dist {
            if xs.iter().any(|x| as_f64(x).is_none()) {
                return err(field, "relative = true needs numeric choices");
            }
        }
    }
    Ok((dist, relative))
}

fn parse_families(v: &toml::Value) -> Result<Families, ConfigError> {
    let Some(t) = v.as_table() else {
        return err("reference", "expects a table");
    };
    let mut f = Families {
        families: FAMILIES.iter().map(|s| s.to_string()).collect(),
        speed: [0.5, 2.0],
        radius: [0.5, 1.5],
        altitude: [1.0, 1.5],
        yaw: [0.0, 0.0],
        climb_rate: [0.0, 0.1],
        points: [3, 5],
        ramp_time: 5.0,
        circle_start: 3.0,
    };
    for (k, x) in t {
        let field = format!("reference.{k}");
        match k.as_str() {
            "families" => {
                let names: Option<Vec<String>> = x
                    .as_array()
                    .map(|a| a.iter().map(|s| s.as_str().map(String::from)).collect())
                    .unwrap_or(None);
                match names {
                    Some(n) if !n.is_empty() => {
                        if let Some(bad) = n.iter().find(|s| !FAMILIES.contains(&s.as_str())) {
                            return err(
                                field,
                                format!("unknown family `{bad}`; known: {}", FAMILIES.join(", ")),
                            );
                        }
                        f.families = n;
                    }
                    _ => return err(field, "expects a non-empty array of family names"),
                }
            }
            "speed" => f.speed = range(x, &field)?,
            "radius" => f.radius = range(x, &field)?,
            "altitude" => f.altitude = range(x, &field)?,
            "yaw" => f.yaw = range(x, &field)?,
            "climb_rate" => f.climb_rate = range(x, &field)?,
            "points" => {
                let [a, b] = range(x, &field)?;
                if a < 1.0 || a.fract() != 0.0 || b.fract() != 0.0 {
                    return err(field, "expects two whole numbers >= 1");
                }
                f.points = [a as u64, b as u64];
            }
            "ramp_time" | "circle_start" => {
                let v = as_f64(x).filter(|v| v.is_finite() && *v >= 0.0);
                let v = v.ok_or_else(|| ConfigError {
                    field: field.clone(),
                    message: format!("must be a number >= 0, got {x}"),
                })?;
                if k == "ramp_time" {
                    f.ramp_time = v
                } else {
                    f.circle_start = v
                }
            }
            other => {
                return err(
                    field,
                    format!("unknown key `{other}`; expected families, speed, radius, altitude, yaw, climb_rate, points, ramp_time, circle_start"),
                )
            }
        }
    }
    for (name, r) in [
        ("speed", f.speed),
        ("radius", f.radius),
        ("altitude", f.altitude),
    ] {
        if r[0] <= 0.0 {
            return err(
                format!("reference.{name}"),
                format!("must be > 0, got {}", r[0]),
            );
        }
    }
    Ok(f)
}

impl Campaign {
    /// Parse a campaign file. Errors name the field.
    pub fn from_toml(text: &str) -> Result<Campaign, ConfigError> {
        let mut t: toml::Table = text.parse().map_err(|e: toml::de::Error| ConfigError {
            field: String::new(),
            message: format!("TOML syntax: {e}"),
        })?;
        let string = |t: &mut toml::Table, k: &str, default: Option<&str>| match t.remove(k) {
            Some(toml::Value::String(s)) => Ok(s),
            Some(other) => err(k, format!("must be a string, got {other}")),
            None => match default {
                Some(d) => Ok(d.to_string()),
                None => err(k, "is required"),
            },
        };
        let name = string(&mut t, "name", Some("campaign"))?;
        let description = string(&mut t, "description", Some(""))?;
        let base = string(&mut t, "base", Some("seed000"))?;
        let controllers = match t.remove("controllers") {
            None => vec![crate::controller::REGISTRY[0].name.to_string()],
            Some(toml::Value::String(s)) if s == "all" => {
                crate::controller::names().map(String::from).collect()
            }
            Some(toml::Value::Array(a)) => {
                let mut v = Vec::new();
                for x in a {
                    match x.as_str() {
                        Some("all") => v.extend(crate::controller::names().map(String::from)),
                        Some(s) => v.push(s.to_string()),
                        None => return err("controllers", format!("must hold names, got {x}")),
                    }
                }
                v
            }
            Some(other) => {
                return err(
                    "controllers",
                    format!("must be a list of registry names or \"all\", got {other}"),
                )
            }
        };
        let int = |t: &mut toml::Table, k: &str, default: i64| match t.remove(k) {
            None => Ok(default),
            Some(toml::Value::Integer(i)) => Ok(i),
            Some(other) => err(k, format!("must be an integer, got {other}")),
        };
        let samples = int(&mut t, "samples", 100)?;
        let seed = int(&mut t, "seed", 1)?;
        if seed < 0 {
            return err("seed", format!("must be >= 0, got {seed}"));
        }
        let mut set = Vec::new();
        if let Some(v) = t.remove("set") {
            let Some(tab) = v.as_table() else {
                return err("set", "expects a table of path = value");
            };
            for (k, x) in tab {
                let p = parse_path(k).map_err(|m| ConfigError {
                    field: format!("set.\"{k}\""),
                    message: m,
                })?;
                set.push((k.clone(), p, x.clone()));
            }
        }
        let mut vary = Vec::new();
        if let Some(v) = t.remove("vary") {
            let Some(tab) = v.as_table() else {
                return err("vary", "expects a table of path = distribution");
            };
            for (k, x) in tab {
                let field = format!("vary.\"{k}\"");
                let paths = k
                    .split(',')
                    .map(parse_path)
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|m| ConfigError {
                        field: field.clone(),
                        message: m,
                    })?;
                let (dist, relative) = parse_dist(k, x)?;
                vary.push(Vary {
                    key: k.clone(),
                    paths,
                    dist,
                    relative,
                });
            }
        }
        let reference = t
            .remove("reference")
            .map(|v| parse_families(&v))
            .transpose()?;
        let mut pass = PassRule::default();
        if let Some(v) = t.remove("pass") {
            let Some(tab) = v.as_table() else {
                return err("pass", "expects a table");
            };
            for (k, x) in tab {
                let field = format!("pass.{k}");
                let val = as_f64(x).filter(|v| !v.is_nan() && *v >= 0.0);
                let val = val.ok_or_else(|| ConfigError {
                    field: field.clone(),
                    message: format!("must be a number >= 0, got {x}"),
                })?;
                match k.as_str() {
                    "max_rmse" => pass.max_rmse = val,
                    "max_error" => pass.max_error = val,
                    "max_saturation" if val <= 1.0 => pass.max_saturation = val,
                    "max_saturation" => return err(field, format!("must be in [0, 1], got {val}")),
                    other => {
                        return err(
                            field,
                            format!(
                            "unknown key `{other}`; expected max_rmse, max_error, max_saturation"
                        ),
                        )
                    }
                }
            }
        }
        if let Some(k) = t.keys().next() {
            return err(
                k.clone(),
                "unknown key; expected name, description, base, controllers, samples, seed, [set], [vary], [reference], [pass]",
            );
        }
        let c = Campaign {
            name,
            description,
            base,
            controllers,
            samples: 0,
            seed: seed as u64,
            set,
            vary,
            reference,
            pass,
        };
        c.with_samples(samples)
    }

    /// Replace N (the `--samples` flag), checking it.
    pub fn with_samples(mut self, n: i64) -> Result<Campaign, ConfigError> {
        if n <= 0 {
            return err("samples", format!("must be >= 1, got {n}"));
        }
        self.samples = n as u64;
        Ok(self)
    }

    /// Check the controllers, the paths against `base`, and draw sample 0 to
    /// catch a value the scenario refuses. Returns the sampler.
    pub fn prepare(&self, base: &Scenario) -> Result<Sampler, ConfigError> {
        if self.controllers.is_empty() {
            return err("controllers", "is empty");
        }
        for c in &self.controllers {
            if crate::controller::lookup(c).is_none() {
                return err(
                    "controllers",
                    format!(
                        "unknown controller `{c}`; known: {}",
                        crate::controller::names().collect::<Vec<_>>().join(", ")
                    ),
                );
            }
        }
        let mut seen = std::collections::BTreeSet::new();
        if let Some(c) = self.controllers.iter().find(|c| !seen.insert(c.as_str())) {
            return err("controllers", format!("`{c}` is listed twice"));
        }
        let mut value = toml::Value::try_from(base).map_err(|e| ConfigError {
            field: String::new(),
            message: format!("internal: base scenario does not serialise: {e}"),
        })?;
        for (k, p, x) in &self.set {
            set_path(&mut value, p, &format!("set.\"{k}\""), x.clone())?;
        }
        for v in &self.vary {
            for p in &v.paths {
                if self.reference.is_some()
                    && matches!(p.first(), Some(Seg::Key(k)) if k == "reference")
                {
                    return err(
                        format!("vary.\"{}\"", v.key),
                        "the campaign's [reference] families replace the reference; vary them there",
                    );
                }
                let field = format!("vary.\"{}\"", v.key);
                let slot = get_mut(&mut value, p).ok_or_else(|| ConfigError {
                    field: field.clone(),
                    message: "no such field in the base scenario (see `rotorsim scenarios --show <base>`)".into(),
                })?;
                if v.relative && as_f64(slot).is_none() {
                    return err(
                        field,
                        format!("relative = true needs a numeric field, found {slot}"),
                    );
                }
            }
        }
        let s = Sampler {
            campaign: self.clone(),
            base: value,
        };
        // a bad value (e.g. a negative mass) shows on the first draw
        s.sample(0).map_err(|e| ConfigError {
            field: e.field.clone(),
            message: format!("{} (in sample 0)", e.message),
        })?;
        Ok(s)
    }
}

/// The campaign bound to its base scenario: draws samples.
#[derive(Clone, Debug)]
pub struct Sampler {
    pub campaign: Campaign,
    base: toml::Value,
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
    /// The varied-value columns of the CSV, in order.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = self.campaign.vary.iter().map(|v| v.key.clone()).collect();
        if self.campaign.reference.is_some() {
            for k in ["family", "speed", "radius", "altitude", "yaw"] {
                c.push(format!("reference.{k}"));
            }
        }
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
            values.push((v.key.clone(), x));
        }
        let mut scenario: Scenario =
            serde_path_to_error::deserialize(value).map_err(|e| ConfigError {
                field: e.path().to_string(),
                message: e.into_inner().to_string(),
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
        Ok(Sample {
            index,
            scenario,
            values,
        })
    }
}

fn reseed(d: &mut crate::disturbance::Disturbance, rng: &mut ChaCha8Rng) {
    use crate::disturbance::Disturbance as D;
    match d {
        D::Dryden { seed, .. } => *seed = rng.gen::<u32>() as u64,
        D::Sum { parts } => parts.iter_mut().for_each(|p| reseed(p, rng)),
        _ => {}
    }
}

fn uniform(r: [f64; 2], rng: &mut ChaCha8Rng) -> f64 {
    r[0] + (r[1] - r[0]) * rng.gen::<f64>()
}

/// Draw a family and its numbers. Speeds are path speeds: circle and helix
/// ω = v/r; figure-8 ω = v/(A√2) (its peak speed); waypoints: the prefilter
/// bandwidth gives the longest segment a peak speed of v (a critically damped
/// step of size Δ peaks at ωΔ/e), one segment every 7/ω s.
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
    let r = match family.as_str() {
        "circle" => Reference::Circle {
            center,
            radius,
            omega: speed / radius,
            ramp_time: f.ramp_time,
            circle_start: f.circle_start,
            start_altitude: 0.0,
            yaw,
        },
        "helix" => Reference::Helix {
            center,
            radius,
            omega: speed / radius,
            climb_rate: climb,
            ramp_time: f.ramp_time,
            circle_start: f.circle_start,
            start_altitude: 0.0,
            yaw,
        },
        "figure8" => Reference::Figure8 {
            center,
            amplitude: radius,
            omega: speed / (radius * std::f64::consts::SQRT_2),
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
            let omega = std::f64::consts::E * speed / longest;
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

/// Wilson score interval (95 %, z = 1.96) of k successes in n trials.
pub fn wilson(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054;
    let n = n as f64;
    let p = k as f64 / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / d;
    ((c - h).max(0.0), (c + h).min(1.0))
}

/// Quantile q ∈ [0, 1] of sorted data (linear interpolation); NaN if empty.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos.fract());
    if i + 1 < sorted.len() {
        sorted[i] + frac * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::preset;

    const TEXT: &str = r#"
name = "t"
base = "circle"
controllers = ["pd", "dual-nn-smc"]
samples = 10
seed = 3
[set]
"sim.duration" = 12.0
[vary]
"plant.mass" = { uniform = [0.8, 1.2], relative = true }
"plant.ixx, plant.iyy" = { normal = [1.0, 0.1], relative = true }
"disturbance.scale" = { choice = [0.0, 1.0, 2.0] }
[reference]
families = ["circle", "waypoints"]
speed = [0.5, 3.0]
[pass]
max_rmse = 0.3
"#;

    fn sampler() -> Sampler {
        let c = Campaign::from_toml(TEXT).unwrap();
        c.prepare(&preset("circle").unwrap()).unwrap()
    }

    #[test]
    fn sample_depends_only_on_seed_and_index() {
        let s = sampler();
        let a = s.sample(7).unwrap();
        let _ = s.sample(3).unwrap();
        let b = s.sample(7).unwrap();
        assert_eq!(a.scenario, b.scenario);
        assert_ne!(a.scenario, s.sample(8).unwrap().scenario);
        let base = preset("circle").unwrap();
        let col = |k: &str| a.values.iter().find(|(c, _)| c == k).unwrap().1.clone();
        let f = col("plant.mass").as_float().unwrap();
        assert!([0.0, 1.0, 2.0].contains(&col("disturbance.scale").as_float().unwrap()));
        assert_eq!(a.scenario.plant.mass, base.plant.mass * f);
        assert!((0.8..=1.2).contains(&f));
        assert_eq!(
            a.scenario.plant.ixx / base.plant.ixx,
            a.scenario.plant.iyy / base.plant.iyy
        );
        assert_eq!(a.scenario.sim.duration, 12.0);
    }

    #[test]
    fn errors_name_the_field() {
        let base = preset("circle").unwrap();
        let check = |text: &str, field: &str| {
            let e = Campaign::from_toml(text).and_then(|c| c.prepare(&base).map(|_| ()));
            let e = e.expect_err(text);
            assert!(e.field.contains(field), "{text}: {e}");
        };
        check("[vary]\n\"plant.mas\" = { uniform = [1, 2] }", "plant.mas");
        check(
            "[vary]\n\"plant.mass\" = { uniform = [2, 1] }",
            "plant.mass",
        );
        check(
            "[vary]\n\"plant.mass\" = { normal = [1, -1] }",
            "plant.mass",
        );
        check("samples = 0", "samples");
        check("controllers = [\"nope\"]", "controllers");
        check("[pass]\nmax_rmse = -1", "pass.max_rmse");
        check("[set]\n\"plant.mass\" = -1.0", "plant.mass");
    }

    #[test]
    fn wilson_interval() {
        let (lo, hi) = wilson(8, 10);
        assert!((lo - 0.4902).abs() < 1e-3 && (hi - 0.9433).abs() < 1e-3);
    }
}
