//! FMU pipeline, step 1: generate the FMI 2.0 and FMI 3.0 model descriptions of
//! every co-simulation model from its one variable table
//! (`rotorsim_model::cosim::MODELS`). The GUID / instantiationToken is the
//! table's hash (`ModelInfo::token`), which the FMU binary recomputes from the
//! same table at instantiation, so the XML and the binary cannot disagree.
//!
//! Output: `<target-dir>/fmu/xml/fmi2/<Model>.xml` and `.../fmi3/<Model>.xml`;
//! `scripts/package-fmus.sh` packs them (see `docs/fmu.md`).

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::PathBuf;

use rotorsim_model::cosim::{Causality, CosimVar, Kind, ModelInfo, Variability, MODELS};

use rotorsim_model::cosim::xml_escape as esc;

fn num(v: f64) -> String {
    format!("{v:?}")
}

/// SI base-unit exponents (kg, m, s, A, rad) of the units the tables use
/// (`N.m.s/rad`, `kg.m2`, `1/s`, `V`, ...).
fn base_unit(unit: &str) -> String {
    let mut e = [0i32; 5]; // kg m s A rad
    let (num_part, den) = match unit.split_once('/') {
        Some((n, d)) => (n, d),
        None => (unit, ""),
    };
    for (part, sign) in [(num_part, 1), (den, -1)] {
        for tok in part.split('.').filter(|t| !t.is_empty() && *t != "1") {
            let split = tok.find(|c: char| c.is_ascii_digit()).unwrap_or(tok.len());
            let (sym, pow) = tok.split_at(split);
            let p: i32 = if pow.is_empty() {
                1
            } else {
                pow.parse().expect("unit exponent")
            } * sign;
            match sym {
                "kg" => e[0] += p,
                "m" => e[1] += p,
                "s" => e[2] += p,
                "A" => e[3] += p,
                "rad" => e[4] += p,
                "N" => {
                    e[0] += p;
                    e[1] += p;
                    e[2] -= 2 * p;
                }
                // V = W/A = kg m2 s-3 A-1
                "V" => {
                    e[0] += p;
                    e[1] += 2 * p;
                    e[2] -= 3 * p;
                    e[3] -= p;
                }
                other => panic!("unit `{unit}`: unknown symbol `{other}`"),
            }
        }
    }
    let mut s = String::from("<BaseUnit");
    for (name, x) in ["kg", "m", "s", "A", "rad"].iter().zip(e) {
        if x != 0 {
            let _ = write!(s, " {name}=\"{x}\"");
        }
    }
    s.push_str("/>");
    s
}

fn units(info: &ModelInfo, extra: &[&str]) -> String {
    let set: BTreeSet<&str> = info
        .vars
        .iter()
        .map(|v| v.unit)
        .chain(extra.iter().copied())
        .collect();
    let mut s = String::from("  <UnitDefinitions>\n");
    for u in set {
        let _ = writeln!(s, "    <Unit name=\"{}\">{}</Unit>", esc(u), base_unit(u));
    }
    s.push_str("  </UnitDefinitions>\n");
    s
}

/// FMI 3.0: one `Float64Type` per unit; variables refer to it through
/// `declaredType` (as the Reference FMUs do, and as importers that do not read
/// `unit` on `Float64` need).
fn type_name(unit: &str) -> String {
    format!("Real_{unit}")
}

fn type_definitions(info: &ModelInfo) -> String {
    let set: BTreeSet<&str> = info
        .vars
        .iter()
        .filter(|v| v.kind == Kind::Real)
        .map(|v| v.unit)
        .chain(["s"])
        .collect();
    let mut s = String::from("  <TypeDefinitions>\n");
    for u in set {
        let _ = writeln!(
            s,
            "    <Float64Type name=\"{}\" unit=\"{}\"/>",
            esc(&type_name(u)),
            esc(u)
        );
    }
    s.push_str("  </TypeDefinitions>\n");
    s
}

fn log_categories() -> String {
    let mut s = String::from("  <LogCategories>\n");
    for (n, d) in rotorsim_model::cosim::LOG_CATEGORIES {
        let _ = writeln!(s, "    <Category name=\"{n}\" description=\"{}\"/>", esc(d));
    }
    s.push_str("  </LogCategories>\n");
    s
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Continuous => "continuous",
    }
}

fn range(min: f64, max: f64) -> String {
    let mut s = String::new();
    if min.is_finite() {
        let _ = write!(s, " min=\"{}\"", num(min));
    }
    if max.is_finite() {
        let _ = write!(s, " max=\"{}\"", num(max));
    }
    s
}

fn int_range(min: f64, max: f64) -> String {
    format!(" min=\"{}\" max=\"{}\"", min as i64, max as i64)
}

fn header(info: &ModelInfo, version: &str) -> String {
    let id = if version == "2.0" {
        "guid"
    } else {
        "instantiationToken"
    };
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"{version}\" modelName=\"{}\" {id}=\"{}\" description=\"{}\" author=\"rotorsim\" version=\"{}\" generationTool=\"rotorsim build.rs (from rotorsim_model::cosim)\" variableNamingConvention=\"flat\"{}>\n",
        info.name,
        info.token(),
        esc(info.description),
        env!("CARGO_PKG_VERSION"),
        if version == "2.0" {
            format!(
                " numberOfEventIndicators=\"{}\"",
                info.me.as_ref().map_or(0, |m| m.indicators.len())
            )
        } else {
            String::new()
        },
    )
}

fn experiment(info: &ModelInfo) -> String {
    format!(
        "  <DefaultExperiment startTime=\"0.0\" stopTime=\"{}\" stepSize=\"{}\"/>\n",
        num(info.default_stop),
        num(info.default_step)
    )
}

/// `derivative="vr"` of a state derivative (Model Exchange), else nothing.
fn derivative_of(info: &ModelInfo, i: usize) -> String {
    let Some(me) = &info.me else {
        return String::new();
    };
    match me.derivatives.iter().position(|&d| d == i) {
        Some(k) => format!(" derivative=\"{}\"", me.states[k] + 1),
        None => String::new(),
    }
}

/// Whether variable `i` carries a start value (not computed).
fn has_start(info: &ModelInfo, i: usize) -> bool {
    !matches!(info.vars[i].causality, Causality::Output | Causality::Local)
}

/// The initial unknowns: the outputs, and with Model Exchange the continuous
/// states and their derivatives (FMI 2.0 §3.2, FMI 3.0 §2.4.8), in index order.
fn initial_unknowns(info: &ModelInfo) -> Vec<usize> {
    let mut set: BTreeSet<usize> = (0..info.vars.len())
        .filter(|&i| info.vars[i].causality == Causality::Output)
        .collect();
    if let Some(me) = &info.me {
        set.extend(me.states.iter().chain(&me.derivatives).copied());
    }
    set.into_iter().collect()
}

fn vr_list(indices: &[usize]) -> String {
    indices
        .iter()
        .map(|i| (i + 1).to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The attributes every version gives a variable: name, value reference,
/// description, causality, variability (and `initial="exact"` for a parameter).
fn variable_attributes(v: &CosimVar, vr: usize) -> String {
    let mut a = format!(
        " name=\"{}\" valueReference=\"{vr}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
        esc(&v.name),
        esc(&v.description),
        causality(v.causality),
        variability(v.variability),
    );
    if v.causality == Causality::Parameter {
        a.push_str(" initial=\"exact\"");
    }
    a
}

/// The capability attributes of each interface, per FMI version.
const FMI2_MODEL_EXCHANGE: &str = "completedIntegratorStepNotNeeded=\"true\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"true\"";
const FMI2_CO_SIMULATION: &str = "canHandleVariableCommunicationStepSize=\"true\" canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"";
const FMI3_MODEL_EXCHANGE: &str = "needsCompletedIntegratorStep=\"false\" providesEvaluateDiscreteStates=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"true\" providesAdjointDerivatives=\"true\"";
const FMI3_CO_SIMULATION: &str = "canHandleVariableCommunicationStepSize=\"true\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"false\" providesAdjointDerivatives=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\" providesEvaluateDiscreteStates=\"false\"";

/// The `<ModelExchange>` element (for a model that has it) and `<CoSimulation>`.
fn interfaces(info: &ModelInfo, model_exchange: &str, co_simulation: &str) -> String {
    let mut s = String::new();
    if info.me.is_some() {
        let _ = writeln!(
            s,
            "  <ModelExchange modelIdentifier=\"{}\" {model_exchange}/>",
            info.name
        );
    }
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{}\" {co_simulation}/>",
        info.name
    );
    s
}

fn fmi2(info: &ModelInfo) -> String {
    let mut s = header(info, "2.0");
    s += &interfaces(info, FMI2_MODEL_EXCHANGE, FMI2_CO_SIMULATION);
    s += &units(info, &[]);
    s += &log_categories();
    s += &experiment(info);
    s.push_str("  <ModelVariables>\n");
    for (i, v) in info.vars.iter().enumerate() {
        let vr = i + 1;
        let _ = writeln!(s, "    <!-- index {vr} -->");
        let _ = write!(s, "    <ScalarVariable{}", variable_attributes(v, vr));
        s.push_str(">\n      ");
        let start = has_start(info, i);
        match v.kind {
            Kind::Real => {
                let _ = write!(
                    s,
                    "<Real unit=\"{}\"{}{}",
                    esc(v.unit),
                    range(v.min, v.max),
                    derivative_of(info, i)
                );
                if start {
                    let _ = write!(s, " start=\"{}\"", num(v.start));
                }
                s.push_str("/>");
            }
            Kind::Integer => {
                let _ = write!(s, "<Integer{}", int_range(v.min, v.max));
                if start {
                    let _ = write!(s, " start=\"{}\"", v.start as i64);
                }
                s.push_str("/>");
            }
            Kind::Boolean => {
                s.push_str("<Boolean");
                if start {
                    let _ = write!(s, " start=\"{}\"", v.start != 0.0);
                }
                s.push_str("/>");
            }
        }
        s.push_str("\n    </ScalarVariable>\n");
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n    <Outputs>\n");
    let outputs: Vec<usize> = (0..info.vars.len())
        .filter(|&i| info.vars[i].causality == Causality::Output)
        .collect();
    for i in &outputs {
        let _ = writeln!(s, "      <Unknown index=\"{}\"/>", i + 1);
    }
    s.push_str("    </Outputs>\n");
    if let Some(me) = &info.me {
        s.push_str("    <Derivatives>\n");
        for (d, deps) in me.derivatives.iter().zip(&me.dependencies) {
            // FMI 2.0 dependencies are variable indices (= value references here).
            let _ = writeln!(
                s,
                "      <Unknown index=\"{}\" dependencies=\"{}\"/>",
                d + 1,
                vr_list(deps)
            );
        }
        s.push_str("    </Derivatives>\n");
    }
    s.push_str("    <InitialUnknowns>\n");
    for i in initial_unknowns(info) {
        let _ = writeln!(s, "      <Unknown index=\"{}\"/>", i + 1);
    }
    s.push_str("    </InitialUnknowns>\n  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

fn fmi3(info: &ModelInfo) -> String {
    let mut s = header(info, "3.0");
    s += &interfaces(info, FMI3_MODEL_EXCHANGE, FMI3_CO_SIMULATION);
    s += &units(info, &["s"]);
    s += &type_definitions(info);
    s += &log_categories();
    s += &experiment(info);
    s.push_str("  <ModelVariables>\n");
    s.push_str("    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" variability=\"continuous\" declaredType=\"Real_s\" description=\"Simulation time\"/>\n");
    for (i, v) in info.vars.iter().enumerate() {
        let vr = i + 1;
        let tag = match v.kind {
            Kind::Real => "Float64",
            Kind::Integer => "Int32",
            Kind::Boolean => "Boolean",
        };
        let _ = write!(s, "    <{tag}{}", variable_attributes(v, vr));
        match v.kind {
            Kind::Real => {
                let _ = write!(
                    s,
                    " declaredType=\"{}\"{}{}",
                    esc(&type_name(v.unit)),
                    range(v.min, v.max),
                    derivative_of(info, i)
                );
            }
            Kind::Integer => s += &int_range(v.min, v.max),
            Kind::Boolean => {}
        }
        if has_start(info, i) {
            match v.kind {
                Kind::Real => {
                    let _ = write!(s, " start=\"{}\"", num(v.start));
                }
                Kind::Integer => {
                    let _ = write!(s, " start=\"{}\"", v.start as i64);
                }
                Kind::Boolean => {
                    let _ = write!(s, " start=\"{}\"", v.start != 0.0);
                }
            }
        }
        s.push_str("/>\n");
    }
    s.push_str("  </ModelVariables>\n  <ModelStructure>\n");
    let outputs: Vec<usize> = (0..info.vars.len())
        .filter(|&i| info.vars[i].causality == Causality::Output)
        .collect();
    for i in &outputs {
        let _ = writeln!(s, "    <Output valueReference=\"{}\"/>", i + 1);
    }
    if let Some(me) = &info.me {
        for (d, deps) in me.derivatives.iter().zip(&me.dependencies) {
            let _ = writeln!(
                s,
                "    <ContinuousStateDerivative valueReference=\"{}\" dependencies=\"{}\"/>",
                d + 1,
                vr_list(deps)
            );
        }
    }
    for i in initial_unknowns(info) {
        let _ = writeln!(s, "    <InitialUnknown valueReference=\"{}\"/>", i + 1);
    }
    if let Some(me) = &info.me {
        for i in &me.indicators {
            let _ = writeln!(s, "    <EventIndicator valueReference=\"{}\"/>", i + 1);
        }
    }
    s.push_str("  </ModelStructure>\n</fmiModelDescription>\n");
    s
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("OUT_DIR"));
    // OUT_DIR = <target>/<profile>/build/<pkg>-<hash>/out
    let target = out.ancestors().nth(4).expect("target dir").to_path_buf();
    // The registry-test build (feature `dummy-controller`, tests/dummy_controller.rs)
    // has one controller more: it must not overwrite the descriptions that packaging
    // and the FMU tests read from target/fmu/xml, so it writes into OUT_DIR only.
    let packaged = std::env::var_os("CARGO_FEATURE_DUMMY_CONTROLLER").is_none();
    for (version, gen) in [("fmi2", fmi2 as fn(&ModelInfo) -> String), ("fmi3", fmi3)] {
        let shared = target.join("fmu").join("xml").join(version);
        let dirs = if packaged {
            vec![shared, out.join(version)]
        } else {
            vec![out.join(version)]
        };
        for dir in dirs {
            std::fs::create_dir_all(&dir).expect("create description dir");
            for m in MODELS {
                let info = (m.info)();
                std::fs::write(dir.join(format!("{}.xml", m.name)), gen(&info))
                    .expect("write model description");
            }
        }
    }
}
