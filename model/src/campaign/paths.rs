//! Config paths (`plant.mass`, `disturbance.parts[1].accel`): parsed, and set
//! in a scenario document, as a campaign's `[set]` and `[vary]` and Python's
//! `overrides` name fields.

use super::{err, Seg};
use crate::scenario::{ConfigError, Scenario};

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

/// `base` with each (path, value) of `sets` set as a campaign's `[set]` sets
/// it (`events.param_change[0].t`, `disturbance.parts[1].accel`: a path into
/// an array too), then validated. An error names the path as written.
pub fn apply_set(base: &Scenario, sets: &[(String, toml::Value)]) -> Result<Scenario, ConfigError> {
    let mut value = toml::Value::try_from(base).map_err(|e| ConfigError {
        field: String::new(),
        message: format!("internal: the scenario does not serialise: {e}"),
    })?;
    for (key, x) in sets {
        let path = parse_path(key).map_err(|message| ConfigError {
            field: key.clone(),
            message: message
                .strip_prefix(&format!("`{key}`: "))
                .map_or(message.clone(), str::to_string),
        })?;
        set_path(&mut value, &path, key, x.clone())?;
    }
    let s = Scenario::from_document(value)?;
    s.validate()?;
    Ok(s)
}

pub(super) fn get_mut<'a>(v: &'a mut toml::Value, path: &[Seg]) -> Option<&'a mut toml::Value> {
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
pub(super) fn set_path(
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
