//! `rotorsim linearize`: the plant's A and B at a hover trim point, from the
//! exact Jacobians of its right-hand side (docs/fmu.md, "Model Exchange and
//! Jacobians"; the same matrices the LQR baseline is designed on), and for a
//! plant whose actuator lags, the model with the actuator's four states too.

use anyhow::Result;
use clap::Args;
use rotorsim_model::params::Num;
use rotorsim_model::quadrotor::{self, Actuator, STATE_VARS};
use rotorsim_model::scenario::Scenario;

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

/// The hover linearisation of a scenario's plant: the rigid-body pair, the
/// model with a lagging actuator's states, the trim and its feasibility.
pub struct Linearized {
    pub scenario: String,
    pub position: [f64; 3],
    pub yaw: f64,
    pub u1: f64,
    pub rotor_speed: f64,
    pub omega_max: f64,
    /// The rotors cannot hold this trim (the matrices are of the model without
    /// the rotor limit).
    pub cannot_hover: Option<String>,
    pub states: Vec<&'static str>,
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
    /// The model with a lagging actuator's states.
    pub actuated: Option<Actuated>,
}

/// The hover model with a lagging actuator's four states after the rigid body's.
pub struct Actuated {
    /// The lag, e.g. "motor lag, tau = 0.072 s".
    pub lag: String,
    pub states: Vec<&'static str>,
    pub a: Vec<Vec<f64>>,
    pub b: Vec<Vec<f64>>,
}

/// The linearisation of `s`'s plant at the hover trim of its reference at t = 0.
pub fn linearize(s: &Scenario) -> Linearized {
    let r = s.reference.sample(0.0);
    let (a, b) = quadrotor::hover_jacobians(&s.plant, r.yaw);
    let states: Vec<&'static str> = STATE_VARS.iter().map(|v| v.name).collect();
    // a lagging actuator: the same trim with its four states (the model the
    // controller really flies; the rigid-body pair has the ideal actuator)
    let lag = match s.plant.actuator() {
        Actuator::MotorLag { tau } => format!("motor lag, tau = {} s", Num(tau)),
        Actuator::ThrustLag { omega_a } => format!("thrust lag, omega_a = {} rad/s", Num(omega_a)),
        Actuator::Ideal => String::new(),
    };
    let actuated = quadrotor::hover_jacobians_with_actuator(&s.plant, r.yaw).map(|(a, b)| {
        let names = quadrotor::actuator_state_names(&s.plant).expect("a lagging actuator");
        Actuated {
            lag,
            states: states.iter().copied().chain(names).collect(),
            a,
            b,
        }
    });
    Linearized {
        scenario: s.name.clone(),
        position: r.pos,
        yaw: r.yaw,
        u1: s.plant.mass * s.plant.g,
        rotor_speed: s.plant.hover_omega(),
        omega_max: s.plant.omega_max,
        cannot_hover: rotorsim_model::health::hover_warning(&s.plant, []).map(|w| w.message),
        states,
        a,
        b,
        actuated,
    }
}

impl Linearized {
    /// The JSON of `rotorsim linearize --json` (and of the Python module's
    /// `linearize`): `trim`, `states`, `inputs`, `A`, `B`, `warnings`, and
    /// `with_actuator` for a lagging actuator.
    pub fn to_json(&self) -> serde_json::Value {
        let mut j = serde_json::json!({
            "scenario": self.scenario,
            "trim": { "position": self.position, "yaw": self.yaw, "U1": self.u1,
                      "rotor_speed": self.rotor_speed, "omega_max": self.omega_max,
                      "feasible": self.cannot_hover.is_none() },
            "states": self.states, "inputs": INPUTS, "A": self.a, "B": self.b,
            "warnings": self.warnings(),
        });
        if let Some(m) = &self.actuated {
            j["with_actuator"] = serde_json::json!({
                "actuator": m.lag, "states": m.states, "inputs": INPUTS, "A": m.a, "B": m.b,
            });
        }
        j
    }

    /// The warnings: a trim the rotors cannot hold.
    pub fn warnings(&self) -> Vec<String> {
        self.cannot_hover
            .iter()
            .map(|m| format!("{m} (the matrices are of the model without the rotor limit)"))
            .collect()
    }
}

pub fn run(args: &LinearizeArgs) -> Result<i32> {
    let s = args.source.load(None, None)?;
    let l = linearize(&s);
    for w in l.warnings() {
        eprintln!("warning: {w}");
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&l.to_json())?);
        return Ok(0);
    }
    println!(
        "{}: hover trim at position {:?} m, yaw {} rad, U1 = m g = {} N, rotor speed {:.3} rad/s",
        l.scenario, l.position, l.yaw, l.u1, l.rotor_speed
    );
    if l.actuated.is_some() {
        println!("rigid body, ideal actuator (the rotor speeds are the commands):");
    }
    print!("{}", table("A", &l.a, &l.states, &l.states));
    print!("{}", table("B", &l.b, &l.states, &INPUTS));
    if let Some(m) = &l.actuated {
        println!(
            "with the actuator ({}), its four states after the rigid body's; inputs the commanded wrench:",
            m.lag
        );
        print!("{}", table("A", &m.a, &m.states, &m.states));
        print!("{}", table("B", &m.b, &m.states, &INPUTS));
    }
    Ok(0)
}
