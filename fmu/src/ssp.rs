//! SSP 1.0 files of a [`SystemEntry`] (docs/fmu.md, "SSP package"): the
//! system structure (`SystemStructure.ssd`: components, their connectors, the
//! connections, a parameter binding per component and the default
//! experiment) and one parameter-value file (`.ssv`) per component. Written
//! from the model tables; `scripts/package-fmus.sh` adds the FMUs and zips.

use std::fmt::Write as _;

use rotorsim_model::cosim::{Causality, Kind, SystemEntry};

const NS: &str = "xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\"";

use rotorsim_model::cosim::xml_escape as esc;

fn type_tag(k: Kind) -> &'static str {
    match k {
        Kind::Real => "Real",
        Kind::Integer => "Integer",
        Kind::Boolean => "Boolean",
    }
}

fn value(k: Kind, v: f64) -> String {
    match k {
        Kind::Real => format!("{v:?}"),
        Kind::Integer => format!("{}", v as i64),
        Kind::Boolean => format!("{}", v != 0.0),
    }
}

/// Path of component `inst`'s parameter set inside the package.
pub fn ssv_path(sys: &SystemEntry, inst: &str) -> String {
    format!("resources/{}_{inst}.ssv", sys.scenario)
}

/// Path of a model's FMU inside the package (FMI 2.0 co-simulation).
pub fn fmu_path(model: &str) -> String {
    format!("resources/{model}.fmu")
}

/// `SystemStructure.ssd`.
pub fn ssd(sys: &SystemEntry) -> Result<String, String> {
    let infos = sys.infos()?;
    let conns = sys.connections()?;
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssd:SystemStructureDescription {NS} version=\"1.0\" name=\"{}\" generationTool=\"rotorsim fmu-tool (from rotorsim_model::cosim::SYSTEMS)\">\n  <ssd:System name=\"{}\" description=\"{}\">\n    <ssd:Elements>\n",
        sys.name,
        sys.name,
        esc(sys.description)
    );
    for ((inst, model), info) in sys.components.iter().zip(&infos) {
        let _ = writeln!(
            s,
            "      <ssd:Component name=\"{inst}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">\n        <ssd:Connectors>",
            fmu_path(model)
        );
        // the connected variables: the component's end of every connection
        for v in &info.vars {
            let kind = match v.causality {
                Causality::Input if conns.iter().any(|c| c.to == *inst && c.input == v.name) => {
                    "input"
                }
                Causality::Output
                    if conns.iter().any(|c| c.from == *inst && c.output == v.name) =>
                {
                    "output"
                }
                _ => continue,
            };
            let _ = writeln!(
                s,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:{}/></ssd:Connector>",
                esc(&v.name),
                type_tag(v.kind)
            );
        }
        let _ = writeln!(
            s,
            "        </ssd:Connectors>\n        <ssd:ParameterBindings>\n          <ssd:ParameterBinding type=\"application/x-ssp-parameter-set\" source=\"{}\"/>\n        </ssd:ParameterBindings>\n      </ssd:Component>",
            ssv_path(sys, inst)
        );
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for c in &conns {
        let _ = writeln!(
            s,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
            c.from,
            esc(&c.output),
            c.to,
            esc(&c.input)
        );
    }
    let _ = write!(
        s,
        "    </ssd:Connections>\n  </ssd:System>\n  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\"/>\n</ssd:SystemStructureDescription>\n",
        sys.stop_time
    );
    Ok(s)
}

/// The parameter set of component `k` (`.ssv`), named after the scenario.
pub fn ssv(sys: &SystemEntry, k: usize) -> Result<String, String> {
    let params = sys.parameters(k)?;
    let (inst, model) = sys.components[k];
    let mut s = format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<ssv:ParameterSet {NS} version=\"1.0\" name=\"{}\" description=\"{}\">\n  <ssv:Parameters>\n",
        sys.scenario,
        esc(&format!(
            "{model} `{inst}` of {}: the parameters of scenario {} (plant, controller, timing, initial state) with the set-point {}",
            sys.name,
            sys.scenario,
            sys.setpoint
                .iter()
                .map(|(n, v)| format!("{n} = {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        ))
    );
    for (name, kind, v) in params {
        let _ = writeln!(
            s,
            "    <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>",
            esc(&name),
            type_tag(kind),
            value(kind, v)
        );
    }
    s.push_str("  </ssv:Parameters>\n</ssv:ParameterSet>\n");
    Ok(s)
}

/// Write the SSD and the parameter sets of `sys` into `dir` (the FMUs are
/// added by the packaging script at [`fmu_path`]).
pub fn write(sys: &SystemEntry, dir: &std::path::Path) -> Result<(), String> {
    let io = |e: std::io::Error| format!("{}: {e}", dir.display());
    std::fs::create_dir_all(dir.join("resources")).map_err(io)?;
    std::fs::write(dir.join("SystemStructure.ssd"), ssd(sys)?).map_err(io)?;
    for (k, (inst, _)) in sys.components.iter().enumerate() {
        std::fs::write(dir.join(ssv_path(sys, inst)), ssv(sys, k)?).map_err(io)?;
    }
    Ok(())
}
