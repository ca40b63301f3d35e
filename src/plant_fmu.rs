//! A co-simulation plant FMU (FMI 2.0) flown by our controllers: the plant side
//! of the one loop ([`rotorsim_model::Plant`]) behind the `fmi` importer, with a
//! map TOML that names the FMU's variables for our signals and converts their
//! units and frames (docs/plant-fmu.md). Each control period sets the held
//! command and disturbance on the FMU's inputs, calls `fmi2DoStep` over the
//! period and reads the 12 states from its outputs.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _, Instance};
use fmi::fmi2::schema::Causality;
use fmi::fmi2::Fmi2Error;
use fmi::traits::FmiImport;
use fmi::CS;
use rotorsim_model::params::{unknown_name_message, ParamTable, VarSpec};
use rotorsim_model::quadrotor::{MixOutput, QuadParams, DISTURBANCE_VARS, STATE_VARS};
use rotorsim_model::scenario::Scenario;
use rotorsim_model::stepper::CONTROL_VARS;
use rotorsim_model::{Plant, StepStatus};
use serde::Deserialize;

/// Which controller output drives the plant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CommandKind {
    /// Rotor-speed commands omega1..omega4 [rad/s] (after the mixer's saturation).
    #[default]
    Omega,
    /// The wrench U1 [N], U2..U4 [N·m] the saturated rotor speeds give.
    Wrench,
}

/// One mapped variable: `fmu = scale · ours + offset` (inputs are sent that way,
/// outputs read back as `ours = (fmu − offset) / scale`); a negative scale flips
/// a frame's sign. `unit` is the unit the map expects the FMU to declare
/// (default: our signal's unit).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VarMap {
    pub var: String,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub offset: f64,
    pub unit: Option<String>,
}

fn one() -> f64 {
    1.0
}

/// A parameter value: a number, or a scenario quantity (`plant.<name>`,
/// `sim.integration_dt`, `sim.control_dt`, `initial.<state>`).
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum ParamValue {
    Number(f64),
    From(String),
}

/// The map TOML (docs/plant-fmu.md).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantMap {
    #[serde(default)]
    pub command: CommandKind,
    /// Our inputs (omega1..4 or U1..U4, d_*, mass_scale, inertia_scale,
    /// drag_scale) → FMU input variables.
    #[serde(default)]
    pub inputs: BTreeMap<String, VarMap>,
    /// The 12 states (x, y, z, phi, ...) → FMU output variables.
    #[serde(default)]
    pub outputs: BTreeMap<String, VarMap>,
    /// FMU parameters set before initialization.
    #[serde(default)]
    pub parameters: BTreeMap<String, ParamValue>,
}

const SCALES: [&str; 3] = ["mass_scale", "inertia_scale", "drag_scale"];

/// Our signal names that may be inputs, with their units.
fn input_signals() -> Vec<(&'static str, &'static str)> {
    let mut v: Vec<(&str, &str)> = CONTROL_VARS
        .iter()
        .filter(|c| c.name.starts_with("omega") || ["U1", "U2", "U3", "U4"].contains(&c.name))
        .map(|c| (c.name, c.unit))
        .collect();
    v.extend(DISTURBANCE_VARS.iter().map(|d| (d.name, d.unit)));
    v.extend(SCALES.iter().map(|s| (*s, "1")));
    v
}

/// A resolved variable: value reference and conversion.
#[derive(Clone, Copy, Debug)]
struct Conv {
    vr: u32,
    scale: f64,
    offset: f64,
}

impl Conv {
    #[inline]
    fn sent(self, v: f64) -> f64 {
        self.scale * v + self.offset
    }
    #[inline]
    fn read(self, v: f64) -> f64 {
        (v - self.offset) / self.scale
    }
}

/// Name, causality and declared unit of each variable of a modelDescription.xml
/// (the `fmi` schema does not keep the `unit` attribute of `<Real>`).
fn declared_units(xml: &str) -> Result<BTreeMap<String, Option<String>>> {
    use xmlparser::{ElementEnd, Token, Tokenizer};
    let mut units = BTreeMap::new();
    let mut current: Option<String> = None;
    let mut elem = String::new();
    for tok in Tokenizer::from(xml) {
        match tok.context("modelDescription.xml")? {
            Token::ElementStart { local, .. } => elem = local.as_str().to_string(),
            Token::Attribute { local, value, .. } => match (elem.as_str(), local.as_str()) {
                ("ScalarVariable", "name") => {
                    let n = unescape(value.as_str());
                    units.insert(n.clone(), None);
                    current = Some(n);
                }
                ("Real", "unit") => {
                    if let Some(n) = &current {
                        units.insert(n.clone(), Some(unescape(value.as_str())));
                    }
                }
                _ => {}
            },
            Token::ElementEnd { end, .. } => match end {
                ElementEnd::Close(_, local) if local.as_str() == "ScalarVariable" => current = None,
                ElementEnd::Empty if elem == "ScalarVariable" => current = None,
                _ => {}
            },
            _ => {}
        }
    }
    Ok(units)
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// The plant behind a co-simulation FMU.
pub struct FmuPlant {
    // dropped before the import (whose directory holds the shared library)
    inst: Instance<CS>,
    _import: Fmi2Import,
    command: CommandKind,
    cmd: [Conv; 4],
    d: [Option<Conv>; 6],
    scales: [Option<Conv>; 3],
    out: [Conv; 12],
    vrs_in: Vec<u32>,
    vals_in: Vec<f64>,
    vrs_out: [u32; 12],
    raw_out: [f64; 12],
    x: [f64; 12],
    time: f64,
    fault: Option<String>,
    /// Parameters set before each initialization (at load and on a reset).
    params: Vec<ParamSet>,
    /// Mean acceleration [m/s², ENU] over the last period, from the velocity
    /// states before and after it (the FMU's derivatives are not outputs).
    acc: [f64; 3],
    /// The last rotor-speed command held over a period.
    omega: [f64; 4],
}

/// One FMU parameter set before initialization: a value, or an initial state
/// that a reset replaces by the state it resets to.
#[derive(Clone, Debug)]
struct ParamSet {
    field: String,
    vr: u32,
    value: f64,
    initial_state: Option<usize>,
}

impl FmuPlant {
    /// Load `fmu`, check the map against its model description (every name,
    /// causality and unit), set the parameters from the scenario `s` and
    /// initialize. Errors name the map entry or FMU variable at fault.
    pub fn load(fmu: &Path, map_path: &Path, s: &Scenario) -> Result<FmuPlant> {
        let text = std::fs::read_to_string(map_path)
            .with_context(|| format!("reading {}", map_path.display()))?;
        let map: PlantMap =
            toml::from_str(&text).map_err(|e| anyhow!("{}: {e}", map_path.display()))?;
        let import: Fmi2Import = fmi::import::from_path(fmu)
            .map_err(|e| anyhow!("{}: not an FMI 2.0 FMU: {e}", fmu.display()))?;
        let xml = std::fs::read_to_string(import.archive_path().join("modelDescription.xml"))?;
        let units = declared_units(&xml)?;
        let md = import.model_description();
        if md.co_simulation.is_none() {
            bail!("{}: no co-simulation interface", fmu.display());
        }
        let resolve = |section: &str,
                       ours: &str,
                       our_unit: &str,
                       m: &VarMap,
                       causality: Causality|
         -> Result<Conv> {
            let field = format!("{section}.{ours}");
            let v = md
                .model_variable_by_name(&m.var)
                .map_err(|_| anyhow!("map {field}: the FMU has no variable `{}`", m.var))?;
            if v.causality != causality {
                bail!(
                    "map {field}: FMU variable `{}` is {:?}, not {:?}",
                    m.var,
                    v.causality,
                    causality
                );
            }
            if !matches!(v.elem, fmi::fmi2::schema::ScalarVariableElement::Real(_)) {
                bail!("map {field}: FMU variable `{}` is not Real", m.var);
            }
            if !(m.scale.is_finite() && m.scale != 0.0 && m.offset.is_finite()) {
                bail!("map {field}: scale must be finite and non-zero, offset finite");
            }
            let want = m.unit.as_deref().unwrap_or(our_unit);
            let declared = units.get(&m.var).cloned().flatten();
            match declared.as_deref() {
                Some(u) if u != want => bail!(
                    "map {field}: unit mismatch: FMU variable `{}` is in `{u}`, the map expects `{want}`",
                    m.var
                ),
                _ => {}
            }
            Ok(Conv {
                vr: v.value_reference,
                scale: m.scale,
                offset: m.offset,
            })
        };

        // inputs
        let known = input_signals();
        for k in map.inputs.keys() {
            if !known.iter().any(|(n, _)| n == k) {
                bail!(
                    "map inputs.{k}: {}",
                    unknown_name_message("input", k, known.iter().map(|(n, _)| *n))
                );
            }
        }
        let mut seen: BTreeMap<&str, &str> = BTreeMap::new();
        for (k, m) in &map.inputs {
            if let Some(first) = seen.insert(m.var.as_str(), k.as_str()) {
                bail!(
                    "map inputs.{k}: FMU variable `{}` is already the input of inputs.{first}",
                    m.var
                );
            }
        }
        let input = |name: &str| -> Result<Option<Conv>> {
            let unit = known
                .iter()
                .find(|(n, _)| *n == name)
                .map_or("1", |(_, u)| u);
            map.inputs
                .get(name)
                .map(|m| resolve("inputs", name, unit, m, Causality::Input))
                .transpose()
        };
        let cmd_names: [&str; 4] = match map.command {
            CommandKind::Omega => ["omega1", "omega2", "omega3", "omega4"],
            CommandKind::Wrench => ["U1", "U2", "U3", "U4"],
        };
        let other: [&str; 4] = match map.command {
            CommandKind::Omega => ["U1", "U2", "U3", "U4"],
            CommandKind::Wrench => ["omega1", "omega2", "omega3", "omega4"],
        };
        if let Some(n) = other.iter().find(|n| map.inputs.contains_key(**n)) {
            bail!(
                "map inputs.{n}: not a command input with command = {:?}",
                map.command
            );
        }
        let mut cmd = [Conv {
            vr: 0,
            scale: 1.0,
            offset: 0.0,
        }; 4];
        for (c, n) in cmd.iter_mut().zip(cmd_names) {
            *c = input(n)?.ok_or_else(|| anyhow!("map inputs.{n}: missing (the command)"))?;
        }
        let mut d = [None; 6];
        for (c, v) in d.iter_mut().zip(DISTURBANCE_VARS.iter()) {
            *c = input(v.name)?;
            if c.is_none()
                && !matches!(
                    s.disturbance,
                    rotorsim_model::disturbance::Disturbance::None {}
                )
            {
                bail!(
                    "map inputs.{}: missing, and scenario `{}` has a disturbance",
                    v.name,
                    s.name
                );
            }
        }
        let mut scales = [None; 3];
        for (i, (c, n)) in scales.iter_mut().zip(SCALES).enumerate() {
            *c = input(n)?;
            let used = s
                .events
                .param_change
                .iter()
                .any(|e| [e.mass, e.inertia, e.drag][i] != 1.0);
            if c.is_none() && used {
                bail!(
                    "map inputs.{n}: missing, and scenario `{}` has a parameter-change event on it",
                    s.name
                );
            }
        }

        // outputs: the 12 states
        for k in map.outputs.keys() {
            if !STATE_VARS.iter().any(|v| v.name == k) {
                bail!(
                    "map outputs.{k}: {}",
                    unknown_name_message("state", k, STATE_VARS.iter().map(|v| v.name))
                );
            }
        }
        let mut out = [Conv {
            vr: 0,
            scale: 1.0,
            offset: 0.0,
        }; 12];
        for (c, v) in out.iter_mut().zip(STATE_VARS.iter()) {
            let m = map
                .outputs
                .get(v.name)
                .ok_or_else(|| anyhow!("map outputs.{}: missing (a state)", v.name))?;
            *c = resolve("outputs", v.name, v.unit, m, Causality::Output)?;
        }

        // parameters
        let mut params = Vec::new();
        for (name, value) in &map.parameters {
            let field = format!("parameters.{name}");
            let v = md
                .model_variable_by_name(name)
                .map_err(|_| anyhow!("map {field}: the FMU has no variable `{name}`"))?;
            if v.causality != Causality::Parameter {
                bail!(
                    "map {field}: FMU variable `{name}` is {:?}, not a parameter",
                    v.causality
                );
            }
            let (x, unit) = match value {
                ParamValue::Number(x) => (*x, None),
                ParamValue::From(q) => {
                    let (x, u) = scenario_quantity(s, q)
                        .ok_or_else(|| anyhow!("map {field}: unknown scenario quantity `{q}` (plant.<name>, sim.integration_dt, sim.control_dt, initial.<state>)"))?;
                    (x, Some(u))
                }
            };
            let initial_state = match value {
                ParamValue::From(q) => q
                    .strip_prefix("initial.")
                    .and_then(|n| STATE_VARS.iter().position(|v| v.name == n)),
                ParamValue::Number(_) => None,
            };
            if let (Some(want), Some(Some(u))) = (unit, units.get(name)) {
                if want != u {
                    bail!("map {field}: unit mismatch: FMU variable `{name}` is in `{u}`, the scenario quantity in `{want}`");
                }
            }
            params.push(ParamSet {
                field,
                vr: v.value_reference,
                value: x,
                initial_state,
            });
        }

        let mut inst = import
            .instantiate_cs("plant", false, false)
            .map_err(|e| anyhow!("{}: instantiate: {e}", fmu.display()))?;
        initialize(&mut inst, 0.0, &params, None)?;

        let mut vrs_in: Vec<u32> = cmd.iter().map(|c| c.vr).collect();
        vrs_in.extend(d.iter().flatten().map(|c| c.vr));
        let n_in = vrs_in.len();
        let vrs_out = out.map(|c| c.vr);
        let mut p = FmuPlant {
            inst,
            _import: import,
            command: map.command,
            cmd,
            d,
            scales,
            out,
            vals_in: vec![0.0; n_in],
            vrs_in,
            vrs_out,
            raw_out: [0.0; 12],
            x: [0.0; 12],
            time: 0.0,
            fault: None,
            params,
            acc: [0.0; 3],
            omega: [0.0; 4],
        };
        p.read_outputs()
            .map_err(|e| anyhow!("reading the initial outputs: {e}"))?;
        Ok(p)
    }

    fn read_outputs(&mut self) -> Result<(), Fmi2Error> {
        self.inst.get_real(&self.vrs_out, &mut self.raw_out)?;
        for i in 0..12 {
            self.x[i] = self.out[i].read(self.raw_out[i]);
        }
        Ok(())
    }

    fn failed(&mut self, what: String) -> StepStatus {
        self.fault = Some(what);
        StepStatus::PlantFault
    }
}

/// setupExperiment at `start`, the map's parameters (initial states from `x`
/// where given), and the initialization mode entered and left.
fn initialize(
    inst: &mut Instance<CS>,
    start: f64,
    params: &[ParamSet],
    x: Option<&[f64; 12]>,
) -> Result<()> {
    inst.setup_experiment(None, start, None)
        .map_err(|e| anyhow!("setupExperiment: {e}"))?;
    for p in params {
        let v = match (p.initial_state, x) {
            (Some(i), Some(x)) => x[i],
            _ => p.value,
        };
        inst.set_real(&[p.vr], &[v])
            .map_err(|e| anyhow!("map {}: the FMU refused {v}: {e}", p.field))?;
    }
    inst.enter_initialization_mode()
        .map_err(|e| anyhow!("enterInitializationMode: {e}"))?;
    inst.exit_initialization_mode()
        .map_err(|e| anyhow!("exitInitializationMode: {e}"))?;
    Ok(())
}

/// A scenario quantity by name, with its unit.
fn scenario_quantity(s: &Scenario, q: &str) -> Option<(f64, &'static str)> {
    if let Some(n) = q.strip_prefix("plant.") {
        let i = QuadParams::index_of(n)?;
        return Some((s.plant.get(i)?, QuadParams::VARS[i].unit));
    }
    if let Some(n) = q.strip_prefix("initial.") {
        let i = STATE_VARS.iter().position(|v: &VarSpec| v.name == n)?;
        return Some((s.sim.initial_state()[i], STATE_VARS[i].unit));
    }
    match q {
        "sim.integration_dt" => Some((s.sim.integration_dt, "s")),
        "sim.control_dt" => Some((s.sim.control_dt, "s")),
        _ => None,
    }
}

impl Plant for FmuPlant {
    #[inline]
    fn state(&self) -> [f64; 12] {
        self.x
    }

    fn advance(&mut self, cmd: &MixOutput, d: &[f64; 6], dt: f64, _substeps: usize) -> StepStatus {
        if self.fault.is_some() {
            return StepStatus::PlantFault;
        }
        let u = match self.command {
            CommandKind::Omega => cmd.omega,
            CommandKind::Wrench => cmd.wrench,
        };
        for ((v, c), u) in self.vals_in.iter_mut().zip(&self.cmd).zip(u) {
            *v = c.sent(u);
        }
        let mut k = 4;
        for (c, v) in self.d.iter().zip(d) {
            if let Some(c) = c {
                self.vals_in[k] = c.sent(*v);
                k += 1;
            }
        }
        if let Err(e) = self.inst.set_real(&self.vrs_in, &self.vals_in) {
            let t = self.time;
            return self.failed(format!(
                "fmi2SetReal of the inputs at t = {t:.6} s returned {e}"
            ));
        }
        self.omega = cmd.omega;
        let v0 = [self.x[6], self.x[7], self.x[8]];
        match self.inst.do_step(self.time, dt, true) {
            Ok(_) => {}
            Err(e) => {
                let t = self.time;
                let why = match e {
                    Fmi2Error::Discard => {
                        let terminated = self.inst.terminated().unwrap_or(false);
                        format!(
                            "fmi2DoStep(t = {t:.6} s, h = {dt} s) returned Discard{}",
                            if terminated {
                                " (the FMU terminated the simulation)"
                            } else {
                                ""
                            }
                        )
                    }
                    e => format!("fmi2DoStep(t = {t:.6} s, h = {dt} s) returned {e}"),
                };
                return self.failed(why);
            }
        }
        self.time += dt;
        if let Err(e) = self.read_outputs() {
            let t = self.time;
            return self.failed(format!(
                "fmi2GetReal of the states at t = {t:.6} s returned {e}"
            ));
        }
        if self.x.iter().any(|v| !v.is_finite()) {
            return StepStatus::NonFinite;
        }
        self.acc = std::array::from_fn(|i| (self.x[6 + i] - v0[i]) / dt);
        StepStatus::Ok
    }

    fn scale_params(&mut self, _base: &QuadParams, mass: f64, inertia: f64, drag: f64) {
        // the FMU scales its own parameters (its base is the one set at load)
        for (c, f) in self.scales.iter().zip([mass, inertia, drag]) {
            let Some(c) = c else { continue };
            if let Err(e) = self.inst.set_real(&[c.vr], &[c.sent(f)]) {
                self.fault = Some(format!("fmi2SetReal of a scale input ({f}) returned {e}"));
            }
        }
    }

    fn fault(&self) -> Option<String> {
        self.fault.clone()
    }

    /// The mean over the last period (the argument is not used).
    fn acceleration(&self, _omega_cmd: &[f64; 4]) -> [f64; 3] {
        self.acc
    }

    /// The last command held: the map has no rotor-speed outputs.
    fn rotor_speeds(&self) -> [f64; 4] {
        self.omega
    }

    /// fmi2Reset, then the map's parameters with its `initial.<state>` ones
    /// taken from `x`, and initialization at the current time. States the map
    /// does not set start where the FMU's own start values put them.
    fn reset(&mut self, x: &[f64; 12]) -> Result<(), String> {
        let run = |p: &mut FmuPlant| -> Result<()> {
            p.inst.reset().map_err(|e| anyhow!("fmi2Reset: {e}"))?;
            initialize(&mut p.inst, p.time, &p.params, Some(x))?;
            p.read_outputs()
                .map_err(|e| anyhow!("fmi2GetReal of the states: {e}"))?;
            Ok(())
        };
        self.acc = [0.0; 3];
        self.omega = [0.0; 4];
        match run(self) {
            Ok(()) => {
                self.fault = None;
                Ok(())
            }
            Err(e) => {
                let why = format!("{e:#}");
                self.fault = Some(why.clone());
                Err(why)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declared_units_are_read_per_variable_and_units_of_unit_definitions_are_not_variables() {
        let xml = r#"<?xml version="1.0"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <UnitDefinitions><Unit name="rad/s"><BaseUnit s="-1"/></Unit></UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="omega1" valueReference="1" causality="input"><Real unit="rad/s" start="0"/></ScalarVariable>
    <ScalarVariable name="flag" valueReference="2" causality="input"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="der(x&amp;y)" valueReference="3"><Real unit='m/s'/></ScalarVariable>
    <ScalarVariable name="plain" valueReference="4"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;
        let u = declared_units(xml).unwrap();
        assert_eq!(u.len(), 4, "{u:?}");
        assert_eq!(u["omega1"].as_deref(), Some("rad/s"));
        assert_eq!(u["flag"], None);
        assert_eq!(u["der(x&y)"].as_deref(), Some("m/s"));
        assert_eq!(u["plain"], None);
        assert!(declared_units("<a b=></a>").is_err());
    }

    #[test]
    fn a_conversion_reads_back_what_it_sends() {
        let c = Conv {
            vr: 0,
            scale: -0.3048,
            offset: 2.5,
        };
        for v in [0.0, 1.0, -17.25, 1e3] {
            assert!((c.read(c.sent(v)) - v).abs() <= 1e-12 * v.abs().max(1.0));
        }
        assert_eq!(c.sent(1.0), -0.3048 + 2.5);
    }
}
