//! Python values to scenario TOML: a preset name, a TOML file or a dict, with
//! overrides (nested or dotted keys) merged in. Type errors name the key.

use std::path::Path;

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rotorsim_model::scenario::{self, Scenario};

/// How deep a scenario value may nest: a scenario's deepest value is a few
/// tables down. A dict or list that contains itself would recurse for ever.
const MAX_DEPTH: usize = 32;

fn too_deep(path: &str) -> PyErr {
    // the first levels name where it starts; a cycle repeats the same keys
    let shown: Vec<&str> = path.split('.').take(4).collect();
    PyValueError::new_err(format!(
        "`{}…`: nested more than {MAX_DEPTH} levels deep (a dict or list that contains itself?)",
        shown.join(".")
    ))
}

/// A Python value as TOML at this nesting depth; `path` names it in errors.
fn to_toml_at(v: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<toml::Value> {
    if depth > MAX_DEPTH {
        return Err(too_deep(path));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        // past i64 (a TOML integer) an int is the float nearest to it, so that
        // the field's own check names it (`plant.mass` out of range, `sim.seed`
        // not an integer of its range) instead of a type error
        return match v.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => v.extract::<f64>().map(toml::Value::Float).map_err(|_| {
                PyValueError::new_err(format!("`{path}`: {v} is beyond the float range"))
            }),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return table_at(d, path, depth + 1).map(toml::Value::Table);
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, x) in v.try_iter()?.enumerate() {
            out.push(to_toml_at(&x?, &format!("{path}[{i}]"), depth + 1)?);
        }
        return Ok(toml::Value::Array(out));
    }
    // numpy arrays and scalars: `tolist()` gives Python lists, ints, floats and
    // bools (an np.int64 seed stays an integer, an array of positions a list)
    if let Ok(l) = v.call_method0("tolist") {
        return to_toml_at(&l, path, depth + 1);
    }
    // other numbers: anything float() accepts
    if let Ok(f) = v.call_method0("__float__").and_then(|f| f.extract::<f64>()) {
        return Ok(toml::Value::Float(f));
    }
    Err(PyTypeError::new_err(format!(
        "`{path}`: a {} is not a scenario value (expected a number, string, bool, list or dict)",
        v.get_type().name()?
    )))
}

/// A dict as a TOML table; a dotted key (`"sim.duration"`) is a nested one.
/// The dict `d` as a TOML table; `what` names it in errors about its own keys
/// (`overrides`, `scenario`).
pub fn table(d: &Bound<'_, PyDict>, what: &str) -> PyResult<toml::Table> {
    for (k, _) in d.iter() {
        if k.extract::<String>().is_err() {
            return Err(PyTypeError::new_err(format!(
                "{what}: every key must be a string, got {} ({})",
                k.repr()?,
                k.get_type().name()?
            )));
        }
    }
    table_at(d, "", 0)
}

fn table_at(d: &Bound<'_, PyDict>, path: &str, depth: usize) -> PyResult<toml::Table> {
    if depth > MAX_DEPTH {
        return Err(too_deep(path));
    }
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("`{path}`: every key must be a string, got {k}"))
        })?;
        let full = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts.pop().unwrap_or_default();
        let value = to_toml_at(&v, &full, depth + 1)?;
        let mut nested = toml::Table::new();
        nested.insert(last.to_string(), value);
        for p in parts.into_iter().rev() {
            let mut up = toml::Table::new();
            up.insert(p.to_string(), toml::Value::Table(nested));
            nested = up;
        }
        merge(&mut t, nested);
    }
    Ok(t)
}

/// The scenario files' merge (a table whose `kind` changes is replaced whole).
pub fn merge(into: &mut toml::Table, from: toml::Table) {
    let mut v = toml::Value::Table(std::mem::take(into));
    scenario::merge(&mut v, toml::Value::Table(from));
    if let toml::Value::Table(t) = v {
        *into = t;
    }
}

/// The scenario a Python caller names: a preset name, a path to a TOML file, the
/// text of one, or a
/// dict (a scenario file's tables, `preset` optional), with `overrides` merged
/// in. A preset without overrides is the preset itself, as `--scenario` gives it.
pub fn scenario(
    source: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<anyhow::Result<Scenario>> {
    Ok(scenario_and_metrics_start(source, overrides)?.map(|(s, _)| s))
}

/// [`scenario`], and whether `overrides` set `sim.metrics_start` (a scenario
/// file, text or dict is taken whole, as `--config` takes a file).
pub fn scenario_and_metrics_start(
    source: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<anyhow::Result<(Scenario, bool)>> {
    // a path into an array (`events.param_change[0].t`) is set on the whole
    // scenario after the merge, as a campaign's [set] sets it
    let (over, indexed) = match overrides {
        Some(d) => {
            let (plain, indexed) = split_indexed(d)?;
            (Some(plain), indexed)
        }
        None => (None, Vec::new()),
    };
    let mut over = over.map(|d| table(&d, "overrides")).transpose()?;
    let metrics_start = over
        .as_ref()
        .and_then(|o| o.get("sim"))
        .and_then(toml::Value::as_table)
        .is_some_and(|s| s.contains_key("metrics_start"));
    // `sim.duration` without `sim.metrics_start` is applied as `duration=` and
    // `--duration` apply it: the source's metrics_start (a preset's transient)
    // at or past the new end becomes 0. It failed on a setting the caller never
    // made ("sim.metrics_start: must be in [0, duration)").
    let duration = match over.as_mut().and_then(|o| o.get_mut("sim")) {
        Some(toml::Value::Table(sim)) if !metrics_start => match sim.get("duration") {
            Some(toml::Value::Float(d)) => {
                let d = *d;
                sim.remove("duration");
                Some(d)
            }
            Some(toml::Value::Integer(d)) => {
                let d = *d as f64;
                sim.remove("duration");
                Some(d)
            }
            _ => None,
        },
        _ => None,
    };
    let mut t = match source {
        None => preset_table("seed000"),
        Some(v) if v.is_instance_of::<PyString>() => {
            let name: String = v.extract()?;
            if scenario::preset(&name).is_some() {
                if over.is_none() {
                    return Ok(Ok((scenario::preset(&name).expect("checked"), false)));
                }
                preset_table(&name)
            } else if !name.contains('\n') && Path::new(&name).is_file() {
                // a file first: a path may hold an `=` too
                let text = match std::fs::read_to_string(&name) {
                    Ok(t) => t,
                    Err(e) => return Ok(Err(anyhow::anyhow!("reading {name}: {e}"))),
                };
                match text.parse::<toml::Table>() {
                    Ok(t) => t,
                    Err(e) => return Ok(Err(anyhow::anyhow!("{name}: TOML syntax: {e}"))),
                }
            } else if name.contains('\n') || name.contains('=') {
                // scenario file text, as `Result.scenario_toml` or a file holds it
                match name.parse::<toml::Table>() {
                    Ok(t) => t,
                    Err(e) => return Ok(Err(anyhow::anyhow!("scenario text: TOML syntax: {e}"))),
                }
            } else {
                return Ok(Err(anyhow::anyhow!(
                    "scenario `{name}` is neither a preset ({}) nor a file",
                    scenario::preset_names().collect::<Vec<_>>().join(", ")
                )));
            }
        }
        Some(v) => match v.cast::<PyDict>() {
            Ok(d) => table(d, "scenario")?,
            Err(_) => {
                return Err(PyTypeError::new_err(format!(
                    "scenario: expected a preset name, a TOML path or a dict, got a {}",
                    v.get_type().name()?
                )))
            }
        },
    };
    if let Some(o) = over {
        merge(&mut t, o);
    }
    let parsed = Scenario::from_toml(&t.to_string())
        .and_then(|s| match indexed.is_empty() {
            true => Ok(s),
            false => rotorsim_model::campaign::apply_set(&s, &indexed),
        })
        .map_err(|e| anyhow::anyhow!("{e}"));
    Ok(parsed.and_then(|mut s| {
        if let Some(d) = duration {
            rotorsim::simulate::set_controller_and_duration(&mut s, None, Some(d))
                .map_err(|e| anyhow::anyhow!("{e}"))?;
        }
        Ok((s, metrics_start))
    }))
}

/// The entries of `overrides` whose key indexes an array (`a.b[0].c`), apart
/// from the others.
#[allow(clippy::type_complexity)]
fn split_indexed<'py>(
    d: &Bound<'py, PyDict>,
) -> PyResult<(Bound<'py, PyDict>, Vec<(String, toml::Value)>)> {
    let plain = PyDict::new(d.py());
    let mut indexed = Vec::new();
    for (k, v) in d.iter() {
        match k.extract::<String>() {
            Ok(key) if key.contains('[') => {
                indexed.push((key.clone(), to_toml_at(&v, &key, 1)?));
            }
            _ => plain.set_item(k, v)?,
        }
    }
    Ok((plain, indexed))
}

fn preset_table(name: &str) -> toml::Table {
    let mut t = toml::Table::new();
    t.insert("preset".into(), toml::Value::String(name.into()));
    t.insert("name".into(), toml::Value::String(name.into()));
    t
}
