//! `rotorsim linearize`: the plant's A and B at a hover trim point, from the
//! exact Jacobians of its right-hand side (docs/fmu.md, "Model Exchange and
//! Jacobians"; the same matrices the LQR baseline is designed on), and for a
//! plant whose actuator lags, the model with the actuator's four states too.

use anyhow::Result;
use clap::Args;
use rotorsim_model::params::Num;
use rotorsim_model::quadrotor::{self, Actuator, STATE_VARS};

#[derive(Args, Debug)]
pub struct LinearizeArgs {
    #[command(flatten)]
    pub source: crate::simulate::ScenarioSource,
    /// Print JSON (`trim`, `states`, `inputs`, `A`, `B`) instead of tables.
    #[arg(long)]
    pub json: bool,
}

const INPUTS: [&str; 4] = ["U1-mg", "U2", "U3", "U4"];

fn table(name: &str, m: &[Vec<f64>], rows: &[&str], cols: &[&str]) -> String {
    let mut s = format!("{name} (rows: d/dt of the states)\n{:>10}", "");
    for c in cols {
        s += &format!(" {c:>11}");
    }
    s.push('\n');
    for (row, v) in m.iter().zip(rows) {
        s += &format!("{v:>10}");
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
    // a lagging actuator: the same trim with its four states (the model the
    // controller really flies; the rigid-body pair has the ideal actuator)
    let actuated = quadrotor::hover_jacobians_with_actuator(&s.plant, r.yaw).map(|(a, b)| {
        let names = quadrotor::actuator_state_names(&s.plant).expect("a lagging actuator");
        let all: Vec<&str> = states.iter().copied().chain(names).collect();
        (all, a, b)
    });
    let lag = match s.plant.actuator() {
        Actuator::MotorLag { tau } => format!("motor lag, tau = {} s", Num(tau)),
        Actuator::ThrustLag { omega_a } => format!("thrust lag, omega_a = {} rad/s", Num(omega_a)),
        Actuator::Ideal => String::new(),
    };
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
        let mut j = j;
        if let Some((all, a16, b16)) = &actuated {
            j["with_actuator"] = serde_json::json!({
                "actuator": lag, "states": all, "inputs": INPUTS, "A": a16, "B": b16,
            });
        }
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
        if actuated.is_some() {
            println!("rigid body, ideal actuator (the rotor speeds are the commands):");
        }
        print!("{}", table("A", &a, &states, &states));
        print!("{}", table("B", &b, &states, &INPUTS));
        if let Some((all, a16, b16)) = &actuated {
            println!("with the actuator ({lag}), its four states after the rigid body's; inputs the commanded wrench:");
            print!("{}", table("A", a16, all, all));
            print!("{}", table("B", b16, all, &INPUTS));
        }
    }
    Ok(0)
}
