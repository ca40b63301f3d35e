//! Turning a deserialisation error of a scenario file into a [`ConfigError`] that
//! names the full path of the bad value and suggests the key or name meant.
//!
//! serde loses the path inside an internally tagged table (`[disturbance]`,
//! `[reference]`: `kind = "..."` selects the variant, and serde buffers the table
//! before it knows the variant), so an error there arrives as `disturbance` alone.
//! The path is completed from the message: the key it names (unknown or missing
//! field), or the one value in that table that the message describes (an array of
//! the wrong length, a value of the wrong type).

use super::ConfigError;
use crate::params::did_you_mean;

/// Keys of the top level that serde does not see (removed before deserialising).
const TOP_LEVEL_EXTRA: &[&str] = &["preset"];

/// The error for `message` at serde's `path` (`.` for the top level), with the
/// merged document `doc` the scenario was deserialised from.
pub(super) fn explain(path: &str, message: &str, doc: &toml::Value) -> ConfigError {
    if let Some((part, own)) = part_at_fault(path, doc) {
        return explain(&part, &own, doc);
    }
    // toml's value deserializer appends "\nin `key`" (the path we already give)
    let message = message.split("\nin `").next().unwrap_or(message).trim_end();
    let mut field = if path == "." {
        String::new()
    } else {
        path.to_string()
    };
    let named = backticked_after(message, "unknown field `")
        .or_else(|| backticked_after(message, "missing field `"));
    if let Some(key) = named {
        if field.rsplit('.').next() != Some(key) {
            field = join(&field, key);
        }
    } else if let Some(sub) = lookup(doc, &field) {
        match innermost_matches(sub, message).as_slice() {
            [one] if !one.is_empty() => field = join(&field, one),
            // several values fit the message (two arrays of the wrong length):
            // the error names the table, and the message the candidates
            many @ [_, _, ..] if many.len() <= 4 && many.iter().all(|m| !m.is_empty()) => {
                let named: Vec<String> = many
                    .iter()
                    .map(|m| format!("`{}`", join(&field, m)))
                    .collect();
                let message = format!("{message} (in {})", named.join(" or "));
                return ConfigError { field, message };
            }
            _ => {}
        }
    }
    ConfigError {
        message: whole_number_range(&with_suggestion(&field, message)),
        field,
    }
}

/// serde names an unsigned integer field's type (`expected u64`); a TOML file
/// can hold integers up to i64::MAX only, so that is the range to give.
fn whole_number_range(message: &str) -> String {
    if message.ends_with("expected u64") {
        format!(
            "{message} (a whole number from 0 to {}, the largest TOML integer)",
            i64::MAX
        )
    } else {
        message.to_string()
    }
}

/// An error in one of a sum's `parts` (`[[disturbance.parts]]`, each an
/// internally tagged table of its own) arrives at the sum's table: the first
/// part that does not read alone, at its own path (`disturbance.parts[1]`), and
/// its own error. `None` when every part reads (the error is the sum table's).
fn part_at_fault(path: &str, doc: &toml::Value) -> Option<(String, String)> {
    if path != "disturbance" && !path.ends_with(']') {
        return None;
    }
    let table = lookup(doc, path)?;
    if table.get("kind")?.as_str()? != "sum" {
        return None;
    }
    let parts = table.get("parts")?.as_array()?;
    parts.iter().enumerate().find_map(|(i, part)| {
        serde_path_to_error::deserialize::<_, crate::disturbance::Disturbance>(part.clone())
            .err()
            .map(|e| {
                let at = join(path, &format!("parts[{i}]"));
                let inner = e.path().to_string();
                let at = if inner == "." { at } else { join(&at, &inner) };
                (at, e.inner().to_string())
            })
    })
}

/// For "unknown field/variant `x`, expected one of `a`, `b`": the full list of
/// accepted names (the top level's includes `preset`) and the closest one.
fn with_suggestion(field: &str, message: &str) -> String {
    let (what, word) = match (
        backticked_after(message, "unknown field `"),
        backticked_after(message, "unknown variant `"),
    ) {
        (Some(w), _) => ("field", w),
        (None, Some(w)) => ("variant", w),
        _ => return message.to_string(),
    };
    let mut expected: Vec<&str> = match message.find("expected") {
        Some(i) => message[i..].split('`').skip(1).step_by(2).collect(),
        None => Vec::new(),
    };
    if what == "field" && !field.contains('.') && !field.contains('[') {
        for k in TOP_LEVEL_EXTRA {
            if !expected.contains(k) {
                expected.insert(0, k);
            }
        }
    }
    let hint = did_you_mean(word, expected.iter().copied())
        .map(|s| format!(" (did you mean `{s}`?)"))
        .unwrap_or_default();
    let list = if expected.is_empty() {
        "there are none".to_string()
    } else {
        let quoted: Vec<String> = expected.iter().map(|k| format!("`{k}`")).collect();
        format!("expected one of {}", quoted.join(", "))
    };
    format!("unknown {what} `{word}`{hint}, {list}")
}

/// The text between the backticks that follow `prefix` in `s`.
fn backticked_after<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    let start = s.find(prefix)? + prefix.len();
    let len = s[start..].find('`')?;
    Some(&s[start..start + len])
}

fn join(base: &str, rel: &str) -> String {
    match (base.is_empty(), rel.starts_with('[')) {
        (true, _) => rel.to_string(),
        (false, true) => format!("{base}{rel}"),
        (false, false) => format!("{base}.{rel}"),
    }
}

/// The value at a dotted path such as `disturbance.parts[1]`.
fn lookup<'a>(doc: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut v = doc;
    if path.is_empty() {
        return Some(v);
    }
    for seg in path.split('.') {
        let (key, indices) = match seg.find('[') {
            Some(i) => (&seg[..i], &seg[i..]),
            None => (seg, ""),
        };
        if !key.is_empty() {
            v = v.get(key)?;
        }
        for idx in indices.split('[').filter(|s| !s.is_empty()) {
            let i: usize = idx.trim_end_matches(']').parse().ok()?;
            v = v.get(i)?;
        }
    }
    Some(v)
}

/// The relative paths of the values below `v` that `message` describes
/// (counting only the innermost of nested matches), in document order.
fn innermost_matches(v: &toml::Value, message: &str) -> Vec<String> {
    let pred: Box<dyn Fn(&toml::Value) -> bool> =
        if let Some(rest) = message.strip_prefix("invalid length ") {
            let n: Option<usize> = rest
                .split(|c: char| !c.is_ascii_digit())
                .next()
                .and_then(|d| d.parse().ok());
            let Some(n) = n else { return Vec::new() };
            Box::new(move |x| x.as_array().is_some_and(|a| a.len() == n))
        } else if let Some(rest) = message.strip_prefix("invalid type: ") {
            let got = rest
                .split(", expected")
                .next()
                .unwrap_or_default()
                .to_string();
            Box::new(move |x| describes(&got, x))
        } else {
            return Vec::new();
        };
    let mut found = Vec::new();
    collect(v, String::new(), &*pred, &mut found);
    // serde reports the innermost value it could not read: drop a match that
    // holds another one (`parts`, a list of one table, above `parts[0].value`)
    found
        .iter()
        .filter(|a| {
            !found.iter().any(|b| {
                b.len() > a.len()
                    && b.starts_with(a.as_str())
                    && (a.is_empty() || b[a.len()..].starts_with(['.', '[']))
            })
        })
        .cloned()
        .collect()
}

/// Does serde's description of an unexpected value (`string "a"`, `integer `5``,
/// `floating point `1.5``, `boolean `true``, `sequence`, `map`) fit `x`?
fn describes(got: &str, x: &toml::Value) -> bool {
    let quoted = |p: &str| got.strip_prefix(p).map(|s| s.trim_matches('`'));
    match x {
        toml::Value::String(s) => got.strip_prefix("string ") == Some(&format!("{s:?}")),
        toml::Value::Integer(i) => quoted("integer ").and_then(|s| s.parse().ok()) == Some(*i),
        toml::Value::Float(f) => {
            quoted("floating point ").and_then(|s| s.parse::<f64>().ok()) == Some(*f)
        }
        toml::Value::Boolean(b) => quoted("boolean ").and_then(|s| s.parse().ok()) == Some(*b),
        toml::Value::Array(_) => got == "sequence",
        toml::Value::Table(_) => got == "map",
        toml::Value::Datetime(_) => got.starts_with("string") || got == "map",
    }
}

fn collect(
    v: &toml::Value,
    at: String,
    pred: &dyn Fn(&toml::Value) -> bool,
    out: &mut Vec<String>,
) {
    if pred(v) {
        out.push(at.clone());
    }
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                collect(x, join(&at, k), pred, out);
            }
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                collect(x, format!("{at}[{i}]"), pred, out);
            }
        }
        _ => {}
    }
}
