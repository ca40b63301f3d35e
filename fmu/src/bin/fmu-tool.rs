//! Helper of the FMU pipeline (used by `scripts/package-fmus.sh` and the tests).
//!
//! * `fmu-tool list [--json]`: the models this binary builds FMUs of, one name
//!   a line (`--json`: an array of `{name, description, default_step,
//!   default_stop}`), straight from `rotorsim_model::cosim::MODELS`. This is
//!   the only list of models: packaging, the Python tests and the docs read it.
//! * `fmu-tool index <Model> <fmi2|fmi3> <out.html>`: the archive's
//!   `documentation/index.html`, from the model's variable table.
//! * `fmu-tool inputs <scenario> <out.csv>`: the `Quadrotor` FMU's input signals
//!   (reference with derivatives, disturbances, parameter-change scale factors)
//!   for a built-in scenario, one row per control period, exactly as
//!   `rotorsim simulate` samples them (shortest round-trip floats).
//! * `fmu-tool systems`: the SSP systems (`rotorsim_model::cosim::SYSTEMS`), one
//!   name a line; `fmu-tool ssp <System> <dir>`: its `SystemStructure.ssd` and
//!   parameter sets (`resources/*.ssv`), and on stdout `<model> <path>` for
//!   each FMU the packaging script puts into the package.
//! * `fmu-tool reference <Model> <out.csv>`: the reference result shipped in
//!   each archive: the model's default experiment with its start values, run
//!   through the co-simulation interface.

use std::fmt::Write as _;
use std::process::ExitCode;

use rotorsim_model::cosim::{self, Causality};
use rotorsim_model::scenario;
use rotorsim_model::stepper::setpoint_signals;

fn inputs(name: &str, out: &str) -> Result<(), String> {
    let s = scenario::preset(name).ok_or_else(|| {
        rotorsim_model::params::unknown_name_message("scenario", name, scenario::preset_names())
    })?;
    let mut events = s.events.param_change.clone();
    events.sort_by(|a, b| a.t.total_cmp(&b.t));
    let mut text = String::from(
        "time,x_ref,y_ref,z_ref,yaw_ref,x_ref_dot,y_ref_dot,z_ref_dot,yaw_ref_dot,x_ref_ddot,y_ref_ddot,z_ref_ddot,yaw_ref_ddot,d_x,d_y,d_z,d_phi,d_theta,d_psi,mass_scale,inertia_scale,drag_scale\n",
    );
    let dt = s.sim.control_dt;
    let mut scale = [1.0, 1.0, 1.0];
    let mut next = 0;
    for k in 0..=s.sim.total_steps() {
        // the same expression as ClosedLoop::time() (t0 = 0)
        let t = 0.0 + k as f64 * dt;
        while let Some(ev) = events.get(next) {
            if ev.t > t + 1e-12 {
                break;
            }
            scale = [ev.mass, ev.inertia, ev.drag];
            next += 1;
        }
        let sp = s.reference.sample(t);
        let d = s.disturbance.at(t);
        let row = std::iter::once(t)
            .chain(setpoint_signals(&sp))
            .chain(d)
            .chain(scale);
        let cells: Vec<String> = row.map(|v| v.to_string()).collect();
        let _ = writeln!(text, "{}", cells.join(","));
    }
    std::fs::write(out, text).map_err(|e| format!("{out}: {e}"))
}

fn reference(model: &str, out: &str) -> Result<(), String> {
    let entry = cosim::model(model).ok_or_else(|| format!("unknown model `{model}`"))?;
    let mut m = (entry.create)();
    let info = m.info().clone();
    let outputs: Vec<usize> = (0..info.vars.len())
        .filter(|&i| info.vars[i].causality == Causality::Output)
        .collect();
    let mut text = String::from("\"time\"");
    for &i in &outputs {
        let _ = write!(text, ",\"{}\"", info.vars[i].name);
    }
    text.push('\n');
    m.initialize(0.0)?;
    let n = (info.default_stop / info.default_step).round() as u64;
    let row = |m: &dyn cosim::CosimModel, t: f64, text: &mut String| {
        let _ = write!(text, "{t}");
        for &i in &outputs {
            let _ = write!(text, ",{}", m.get(i));
        }
        text.push('\n');
    };
    row(m.as_ref(), 0.0, &mut text);
    // Steps on the grid a host such as fmpy uses: t_k = k * default_step, each
    // step t_k - t_(k-1) (not always default_step to the last bit; a model that
    // integrates any h, like the TRMS, sees the difference). One row every 10
    // steps keeps the archives small.
    let grid = |k: u64| k as f64 * info.default_step;
    for k in 1..=n {
        if let cosim::StepResult::Terminated { reason, .. } = m.step(grid(k) - grid(k - 1))? {
            return Err(format!("{model}: default experiment terminated: {reason}"));
        }
        if k % 10 == 0 {
            row(m.as_ref(), grid(k), &mut text);
        }
    }
    std::fs::write(out, text).map_err(|e| format!("{out}: {e}"))
}

/// A JSON string literal.
fn json_str(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn list(json: bool) -> Result<(), String> {
    if !json {
        for m in cosim::MODELS {
            println!("{}", m.name);
        }
        return Ok(());
    }
    let rows: Vec<String> = cosim::MODELS
        .iter()
        .map(|m| {
            let info = (m.info)();
            format!(
                "  {{\"name\": {}, \"description\": {}, \"default_step\": {}, \"default_stop\": {}}}",
                json_str(m.name),
                json_str(info.description),
                info.default_step,
                info.default_stop
            )
        })
        .collect();
    println!("[\n{}\n]", rows.join(",\n"));
    Ok(())
}

/// HTML-escape a text.
fn html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The names of the variables of one causality, as an HTML list of codes.
fn names(info: &cosim::ModelInfo, causality: Causality) -> String {
    let v: Vec<String> = info
        .vars
        .iter()
        .filter(|v| v.causality == causality)
        .map(|v| format!("<code>{}</code>", html(&v.name)))
        .collect();
    format!("{} ({})", v.len(), v.join(", "))
}

fn index(model: &str, version: &str, out: &str) -> Result<(), String> {
    let entry = cosim::model(model).ok_or_else(|| format!("unknown model `{model}`"))?;
    let fv = match version {
        "fmi2" => "2.0",
        "fmi3" => "3.0",
        _ => return Err(format!("unknown FMI version `{version}` (fmi2 or fmi3)")),
    };
    let info = (entry.info)();
    let start = |name: &str| info.index_of(name).map(|i| info.vars[i].start);
    // The step rule follows the model's step parameters.
    let step = if let Some(dt) = start("control_dt") {
        format!(
            "Communication step: any positive h. The controller updates at the instants start + k·<code>control_dt</code> \
             (default {dt} s), whatever the communication points, and its outputs are held between updates; the plant \
             integrates to the communication point. Inputs are held over each step (zero-order hold). After a step \
             ending at t the state outputs are the state at t; control outputs are those of the last update."
        )
    } else if let Some(dt) = start("integration_dt") {
        format!(
            "Communication step: any positive h, integrated as ceil(h / <code>integration_dt</code>) equal RK4 \
             steps (default integration_dt {dt} s). Inputs are held over each step (zero-order hold); after a \
             step ending at t the outputs are the state at t."
        )
    } else {
        "Communication step: any positive h. Inputs are held over each step (zero-order hold)."
            .to_string()
    };
    let text = format!(
        "<!DOCTYPE html>
<html><head><meta charset=\"utf-8\"><title>{model} (FMI {fv} {kinds})</title></head>
<body>
<h1>{model}</h1>
<p>rotorsim FMI {fv} {kinds} FMU. {desc}.</p>
<p>Inputs: {inputs}.</p>
<p>Outputs: {outputs}.</p>
<p>Parameters: {params} (names, units, ranges and descriptions in <code>modelDescription.xml</code>).</p>
<p>{step}
A non-finite state, or a crash the model detects (in the quadrotor models a ground impact), ends the run (FMI 2.0: fmi2Discard, fmi2Terminated, fmi2LastSuccessfulTime;
FMI 3.0: terminateSimulation). FMU state get/set/serialize is supported.</p>
<p><code>reference.csv</code>: outputs of the default experiment ({stop} s) with the start values (every 10 default steps: {every} s).
More: docs/fmu.md in the rotorsim repository.</p>
</body></html>
",
        kinds = if info.me.is_some() {
            "co-simulation and Model Exchange"
        } else {
            "co-simulation"
        },
        desc = html(info.description),
        inputs = names(&info, Causality::Input),
        outputs = names(&info, Causality::Output),
        params = info
            .vars
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .count(),
        stop = info.default_stop,
        every = 10.0 * info.default_step,
    );
    std::fs::write(out, text).map_err(|e| format!("{out}: {e}"))
}

const USAGE: &str =
    "usage: fmu-tool list [--json] | fmu-tool index <Model> <fmi2|fmi3> <out.html> \
    | fmu-tool inputs <scenario> <out.csv> | fmu-tool reference <Model> <out.csv> \
    | fmu-tool systems | fmu-tool ssp <System> <dir>";

fn ssp(name: &str, dir: &str) -> Result<(), String> {
    let sys = cosim::system(name).ok_or_else(|| format!("unknown system `{name}`"))?;
    rotorsim_fmu::ssp::write(sys, std::path::Path::new(dir))?;
    for (_, model) in sys.components {
        println!("{model} {}", rotorsim_fmu::ssp::fmu_path(model));
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let r = match args.get(1..).unwrap_or_default() {
        [cmd] if cmd == "list" => list(false),
        [cmd, flag] if cmd == "list" && flag == "--json" => list(true),
        [cmd, m, v, out] if cmd == "index" => index(m, v, out),
        [cmd, a, b] if cmd == "inputs" => inputs(a, b),
        [cmd, a, b] if cmd == "reference" => reference(a, b),
        [cmd] if cmd == "systems" => {
            cosim::SYSTEMS.iter().for_each(|s| println!("{}", s.name));
            Ok(())
        }
        [cmd, a, b] if cmd == "ssp" => ssp(a, b),
        _ => Err(USAGE.into()),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-tool: {e}");
            ExitCode::FAILURE
        }
    }
}
