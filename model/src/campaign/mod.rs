//! Monte Carlo campaigns: a base scenario, distributions over its fields
//! (addressed by config path, `plant.mass`), reference families, and a pass rule.
//!
//! Pure: no I/O. A sample's scenario depends only on (campaign seed, sample
//! index): every varied field draws from its own ChaCha8 stream, keyed by the
//! sample and the field's path, so adding a field does not change the others'
//! draws, and the thread that draws it does not matter.

use crate::compare::Focus;
use crate::metrics::Metrics;
use crate::scenario::{ConfigError, Scenario};

/// The most samples a campaign draws. A run keeps the list of its (sample,
/// controller) pairs and the report reads every row back, so 10^10 samples
/// would exhaust the memory before the first flight; a million samples of
/// every registry controller is some 11 million rows.
pub const MAX_SAMPLES: i64 = 1_000_000;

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
    /// Largest path acceleration of a drawn route [m/s²], as a trajectory planner
    /// bounds it (PX4: MPC_ACC_HOR); the drawn speed is lowered to keep it. `None`:
    /// no bound.
    pub max_accel: Option<f64>,
}

pub const FAMILIES: &[&str] = &["circle", "figure8", "helix", "waypoints"];

/// Most random waypoints of a `[reference]` route (`points`).
pub const MAX_ROUTE_POINTS: u64 = 10_000;

/// `[pass]`: what counts as a successful flight (besides no crash, no divergence
/// and finite values). The error limits apply to what a flight is judged on
/// ([`crate::compare::Focus`]): the 3-D position [m], or for an attitude task,
/// whose x and y are not controlled (seed 001 §5.1), the attitude φ, θ, ψ [rad].
#[derive(Clone, Debug, PartialEq)]
pub struct PassRule {
    /// RMSE limit of the judged error [m, or rad for an attitude task].
    pub max_rmse: f64,
    /// Limit of the judged error's largest value [m, or rad for an attitude task].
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
    /// `status` is the run status of `compare::run_one` ("ok", "crashed", …),
    /// `focus` what the flight is judged on.
    pub fn passes(&self, status: &str, m: Option<&Metrics>, focus: Focus) -> bool {
        match m {
            Some(m) if status == "ok" => {
                let (rmse, max) = judged_error(m, focus);
                rmse <= self.max_rmse
                    && max <= self.max_error
                    && m.saturation_fraction <= self.max_saturation
            }
            _ => false,
        }
    }
}

/// The judged error's (RMSE, largest value): the 3-D position's [m], or the
/// attitude's over φ, θ, ψ [rad] ([`crate::compare::primary_metric`], the RMS
/// of the error's norm, and the largest norm).
pub fn judged_error(m: &Metrics, focus: Focus) -> (f64, f64) {
    match focus {
        Focus::Position => (m.position_rmse, m.position_max),
        Focus::Attitude => (crate::compare::primary_metric(m, focus), m.attitude_max),
    }
}

/// `[claim]`: a paper's claim the campaign tests, and the rule that gives its
/// verdict from the first controller's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct ClaimRule {
    /// The claim, in the campaign author's words (with its seed and section).
    pub text: String,
    /// Supported when the Wilson 95 % lower bound of the success rate is at least this.
    pub supported_min_success: f64,
    /// Otherwise partly supported when the median judged RMSE (position [m], or
    /// attitude [rad] for an attitude task) is at most this.
    pub partly_max_median_rmse: f64,
}

impl ClaimRule {
    /// The verdict from the success rate's Wilson lower bound and the median RMSE.
    pub fn verdict(&self, wilson_low: f64, median_rmse: Option<f64>) -> &'static str {
        if wilson_low >= self.supported_min_success {
            "supported"
        } else if median_rmse.is_some_and(|m| m <= self.partly_max_median_rmse) {
            "partly supported"
        } else {
            "not supported"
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
    pub claim: Option<ClaimRule>,
}

/// `[claim]`: text, supported_min_success (a share in [0, 1]), partly_max_median_rmse [m, or rad for an attitude task].
fn parse_claim(v: &toml::Value) -> Result<ClaimRule, ConfigError> {
    let Some(tab) = v.as_table() else {
        return err("claim", "expects a table");
    };
    let mut text = None;
    let (mut sup, mut partly) = (None, None);
    for (k, x) in tab {
        let field = format!("claim.{k}");
        match k.as_str() {
            "text" => match x.as_str() {
                Some(s) => text = Some(s.to_string()),
                None => return err(field, format!("must be a string, got {x}")),
            },
            "supported_min_success" => match as_f64(x).filter(|v| (0.0..=1.0).contains(v)) {
                Some(v) => sup = Some(v),
                None => return err(field, format!("must be a number in [0, 1], got {x}")),
            },
            "partly_max_median_rmse" => match as_f64(x).filter(|v| *v >= 0.0) {
                Some(v) => partly = Some(v),
                None => return err(field, format!("must be a number >= 0, got {x}")),
            },
            other => {
                return err(
                    field,
                    format!("unknown key `{other}`; expected text, supported_min_success, partly_max_median_rmse"),
                )
            }
        }
    }
    let need = |o: Option<f64>, k: &str| {
        o.ok_or_else(|| ConfigError {
            field: format!("claim.{k}"),
            message: "is required".into(),
        })
    };
    Ok(ClaimRule {
        text: text.ok_or_else(|| ConfigError {
            field: "claim.text".into(),
            message: "is required".into(),
        })?,
        supported_min_success: need(sup, "supported_min_success")?,
        partly_max_median_rmse: need(partly, "partly_max_median_rmse")?,
    })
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
        max_accel: None,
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
                                crate::params::unknown_name_message("family", bad, FAMILIES.iter().copied()),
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
                if b > MAX_ROUTE_POINTS as f64 {
                    return err(
                        field,
                        format!(
                            "at most {MAX_ROUTE_POINTS} random waypoints (each run holds its route; 10^8 took 18 GB), got {}",
                            crate::params::Num(b)
                        ),
                    );
                }
                f.points = [a as u64, b as u64];
            }
            "max_accel" => {
                let v = as_f64(x).filter(|v| v.is_finite() && *v > 0.0);
                f.max_accel = Some(v.ok_or_else(|| ConfigError {
                    field: field.clone(),
                    message: format!("must be a number > 0 [m/s²], got {x}"),
                })?);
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
                    format!("unknown key `{other}`; expected families, speed, radius, altitude, yaw, climb_rate, points, ramp_time, circle_start, max_accel"),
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
        // the name makes a folder (`out/sweep-<name>`) and the markers of a results
        // section (`<!-- sweep:<name>:begin -->`): "" and "x-->y" broke them
        let name_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
        if name.is_empty() || !name.chars().all(name_char) || name.contains("--") {
            return err(
                "name",
                format!(
                    "`{name}`: a campaign name is letters, digits, `_`, `.` and single `-` \
                     (it names the output folder and the results section)"
                ),
            );
        }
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
        let claim = t.remove("claim").map(|v| parse_claim(&v)).transpose()?;
        if let Some(k) = t.keys().next() {
            return err(
                k.clone(),
                "unknown key; expected name, description, base, controllers, samples, seed, [set], [vary], [reference], [pass], [claim]",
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
            claim,
        };
        c.with_samples(samples)
    }

    /// Replace N (the `--samples` flag), checking it.
    pub fn with_samples(mut self, n: i64) -> Result<Campaign, ConfigError> {
        if n <= 0 {
            return err("samples", format!("must be >= 1, got {n}"));
        }
        if n > MAX_SAMPLES {
            return err(
                "samples",
                format!(
                    "at most {MAX_SAMPLES}, got {n} (the run lists its samples, and the \
                     report reads every row of samples.csv)"
                ),
            );
        }
        self.samples = n as u64;
        Ok(self)
    }

    /// Check the controllers, the paths against `base`, and draw the first
    /// samples to catch a campaign none of whose samples the scenario accepts.
    /// Returns the sampler.
    pub fn prepare(&self, base: &Scenario) -> Result<Sampler, ConfigError> {
        if self.controllers.is_empty() {
            return err("controllers", "is empty");
        }
        for c in &self.controllers {
            if crate::controller::lookup(c).is_none() {
                return err(
                    "controllers",
                    crate::params::unknown_name_message(
                        "controller",
                        c,
                        crate::controller::names(),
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
            if let Some(why) = overwritten(p) {
                return err(format!("set.\"{k}\""), why);
            }
            set_path(&mut value, p, &format!("set.\"{k}\""), x.clone())?;
        }
        let nominal_from_plant = sampler::keep_the_nominal_model(&mut value, &self.vary);
        let mut drawn = std::collections::BTreeMap::new();
        for v in &self.vary {
            for p in &v.paths {
                if let Some(why) = overwritten(p) {
                    return err(format!("vary.\"{}\"", v.key), why);
                }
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
                sampler::check_draw(&field, v, slot, p, &mut drawn)?;
            }
        }
        let s = Sampler {
            campaign: self.clone(),
            base: value,
            nominal_from_plant,
        };
        // A bad [set] value, a drawn value of the wrong type or a distribution
        // wholly outside a field's range makes every sample invalid: refused here,
        // from the first draws. A draw that is out of range by chance (a
        // negative mass from a `normal`) is that sample's, counted as invalid.
        let n = self.samples.min(PROBE_SAMPLES);
        let mut errors = Vec::new();
        for k in 0..n {
            match s.sample(k) {
                Ok(_) => return Ok(s),
                Err(e) => errors.push((k, e)),
            }
        }
        // the field most of them name (a [set] error names one field in all,
        // whatever another draw may add), at its first sample
        let count = |f: &str| errors.iter().filter(|(_, e)| e.field == f).count();
        let (k, e) = errors
            .iter()
            .max_by_key(|(k, e)| (count(&e.field), std::cmp::Reverse(*k)))
            .expect("a campaign has at least one sample");
        let c = count(&e.field) as u64;
        let why = match (n, c) {
            (1, _) => "the only one".to_string(),
            _ if c == n => format!("each of the first {n} samples is invalid for this field"),
            _ => format!("each of the first {n} samples is invalid, {c} of them for this field"),
        };
        Err(ConfigError {
            field: e.field.clone(),
            message: format!("{} (in sample {k}; {why})", e.message),
        })
    }
}

/// How many of the first samples [`Campaign::prepare`] draws before it calls the
/// campaign invalid as a whole (all of them invalid).
pub const PROBE_SAMPLES: u64 = 32;

pub mod feasibility;
mod paths;
mod sampler;
mod stats;
/// A path the sampler sets itself, so that a `[set]` or `[vary]` value there
/// would be overwritten without a word: the seeds (drawn per sample from the
/// campaign's `seed`) and the controller (the campaign's `controllers` list).
fn overwritten(p: &[Seg]) -> Option<&'static str> {
    let key = |i: usize| match p.get(i) {
        Some(Seg::Key(k)) => Some(k.as_str()),
        _ => None,
    };
    match (key(0), p.last()) {
        (Some("sim"), Some(Seg::Key(k))) if k == "seed" && p.len() == 2 => Some(
            "each sample draws its own sim.seed from the campaign's `seed`; a value here would be overwritten",
        ),
        (Some("disturbance"), Some(Seg::Key(k))) if k == "seed" => Some(
            "each sample draws its own Dryden seed from the campaign's `seed`; a value here would be overwritten",
        ),
        (Some("controller"), Some(Seg::Key(k))) if k == "name" && p.len() == 2 => Some(
            "the campaign's `controllers` list chooses the controller; a value here would be overwritten",
        ),
        _ => None,
    }
}

#[cfg(test)]
mod tests;

pub use paths::{apply_set, parse_path};
use paths::{get_mut, set_path};
pub use sampler::*;
pub use stats::{mean_ci95, quantile, t_975, wilson};
