//! `rotorsim linearize`: the plant's A and B at a hover trim point, from the
//! exact Jacobians of its right-hand side (docs/fmu.md, "Model Exchange and
//! Jacobians"; the same matrices the LQR baseline is designed on).

use anyhow::Result;
use clap::Args;
use rotorsim_model::quadrotor::{self, STATE_VARS};

#[derive(Args, Debug)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub source: crate::simulate::ScenarioSource,
    /// Print JSON (`trim`, `states`, `inputs`, `A`, `B`) instead of tables.
    #[arg(long)]
    pub json: bool,
}

const INPUTS: [&str; 4] = ["U1-mg", "U2", "U3", "U4"];

fn table(name: &str, m: &[Vec<f64>], cols: &[&str]) -> String {
    let mut s = format!("{name} (rows: d/dt of the states)\n{:>10}", "");
    for c in cols {
        s += &format!(" {c:>11}");
    }
    s.push('\n');
    for (row, v) in m.iter().zip(STATE_VARS.iter()) {
        s += &format!("{:>10}", v.name);
        for x in row {
            s += &format!(" {x:>11.4e}");
        }
        s.push('\n');
    }
    s
}

pub fn run(args: &LinearizeArgs) -> Result<i32> {
    let s = args.source.load(None, None)?;
    let r = s.reference.sample(0.0);
    let (a, b) = quadrotor::hover_jacobians(&s.plant, r.yaw);
    let states: Vec<&str> = STATE_VARS.iter().map(|v| v.name).collect();
    // The Jacobians are of the unsaturated model; a trim beyond the rotor limit
    // is a hover this plant cannot hold.
    let (omega, omega_max) = (s.plant.hover_omega(), s.plant.omega_max);
    let cannot_hover = rotorsim_model::health::hover_warning(&s.plant, []);
    let feasible = cannot_hover.is_none();
    if let Some(w) = cannot_hover {
        eprintln!(
            "warning: {} (the matrices are of the model without the rotor limit)",
            w.message
        );
    }
    if args.json {
        let j = serde_json::json!({
            "scenario": s.name,
            "trim": { "position": r.pos, "yaw": r.yaw, "U1": s.plant.mass * s.plant.g,
                      "rotor_speed": omega, "omega_max": omega_max, "feasible": feasible },
            "states": states, "inputs": INPUTS, "A": a, "B": b,
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!(
            "{}: hover trim at position {:?} m, yaw {} rad, U1 = m g = {} N, rotor speed {:.3} rad/s",
            s.name,
            r.pos,
            r.yaw,
            s.plant.mass * s.plant.g,
            s.plant.hover_omega()
        );
        print!("{}", table("A", &a, &states));
        print!("{}", table("B", &b, &INPUTS));
    }
    Ok(0)
}
