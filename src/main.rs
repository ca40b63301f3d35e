//! `rotorsim`: the command-line program.

use rotorsim::{autopilot_cmd, bridge_cmd, claims, compare, identify, linearize, simulate, sweep};

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

#[derive(Parser, Debug)]
#[command(
    name = "rotorsim",
    version,
    about = "Rotorcraft simulator: quadrotor and TRMS, NN adaptive sliding-mode controllers and baselines"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one scenario; write CSV, metrics JSON and an HTML report.
    Simulate(simulate::SimulateArgs),
    /// Identify the TRMS paths (ARX and NN-NARX), or a column pair of a CSV log.
    Identify(identify::IdentifyArgs),
    /// Run controllers × scenarios in parallel; write the comparison table (Markdown, CSV),
    /// overlay plots (HTML) and optionally docs/results.md with a verdict per seed claim.
    Compare(compare::CompareArgs),
    /// List the built-in scenario presets, or print one as a complete TOML file.
    Scenarios {
        /// Print this preset as TOML (a starting point for `--config`).
        #[arg(long)]
        show: Option<String>,
    },
    /// List the controller registry.
    Controllers,
    /// Monte Carlo campaign: samples × controllers on every core (see docs/sweep.md).
    Sweep(sweep::SweepArgs),
    /// The claim campaigns too long for `compare`: seed 000's claim against every
    /// controller, seed 002's quantizer compensation and seed 003's NN-vs-ARX claim,
    /// written as sections of a results file.
    Claims(claims::ClaimsArgs),
    /// Run the MAVLink bridge: a PX4-compatible simulated quadrotor (see docs/bridge.md).
    Bridge(bridge_cmd::BridgeArgs),
    /// PX4's simulator MAVLink API in lockstep on the plant (see docs/autopilot-sim.md).
    Px4Sim(autopilot_cmd::Px4SimArgs),
    /// ArduPilot's JSON SITL backend on the plant (see docs/autopilot-sim.md).
    ArdupilotSim(autopilot_cmd::ArduSimArgs),
    /// Print the plant's A and B at a hover trim point (exact Jacobians).
    Linearize(linearize::LinearizeArgs),
}

/// Exit code for bad input of any kind: a usage error, a bad value, an unreadable
/// file. (clap's own default for usage errors is 2, which rotorsim keeps for a
/// crashed or diverged run.)
const EXIT_BAD_INPUT: i32 = 1;

fn main() {
    // `--version` also names the math library path the results depend on
    // (src/platform.rs); built once, at start-up
    let long_version: &'static str = Box::leak(
        format!(
            "{}\nplatform: {}",
            env!("CARGO_PKG_VERSION"),
            rotorsim::platform::math_platform()
        )
        .into_boxed_str(),
    );
    let parsed = Cli::command()
        .long_version(long_version)
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(cli) => cli,
        Err(e) => {
            // --help and --version are not errors: they print to stdout and exit 0
            let code = if e.use_stderr() { EXIT_BAD_INPUT } else { 0 };
            let _ = e.print();
            std::process::exit(code);
        }
    };
    // A command whose reader goes away (`rotorsim controllers | head -1`) ends
    // quietly, as other Unix tools do, instead of panicking on the write. The
    // vehicle front ends keep the error return: a TCP link's peer that hangs up
    // must not end the vehicle.
    if !matches!(
        cli.command,
        Command::Bridge(_) | Command::Px4Sim(_) | Command::ArdupilotSim(_)
    ) {
        // SAFETY: set once at start-up, before any thread is started.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_DFL);
        }
    }
    // Standard output that cannot take what is printed (`> /dev/full`, a full
    // disk) ends the command with one line on stderr and exit 1, as any other
    // error; `println!` would panic with a backtrace (exit 101). The files a
    // command writes are written before it prints its table.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let msg = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| info.payload().downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") {
            eprintln!("error: {msg}");
            std::process::exit(EXIT_BAD_INPUT);
        }
        default_hook(info)
    }));
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Compare(args) => compare::run(&args),
        Command::Identify(args) => identify::run(&args).map(|_| 0),
        Command::Bridge(args) => bridge_cmd::run(&args),
        Command::Px4Sim(args) => autopilot_cmd::run_px4(&args),
        Command::ArdupilotSim(args) => autopilot_cmd::run_ardupilot(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Claims(args) => claims::run(&args),
        Command::Linearize(args) => linearize::run(&args),
        Command::Scenarios { show: Some(name) } => match rotorsim_model::scenario::preset(&name) {
            Some(s) => {
                println!("preset = \"{name}\"\n{}", s.to_toml());
                Ok(0)
            }
            None => Err(anyhow::anyhow!(
                rotorsim_model::params::unknown_name_message(
                    "scenario",
                    &name,
                    rotorsim_model::scenario::preset_names()
                )
            )),
        },
        Command::Scenarios { show: None } => {
            for p in rotorsim_model::scenario::PRESETS {
                println!("{:<14} {}", p.name, p.summary);
            }
            Ok(0)
        }
        Command::Controllers => {
            for (i, e) in rotorsim_model::REGISTRY.iter().enumerate() {
                println!("{i:>2}  {:<18} {}  [{}]", e.name, e.summary, e.source);
            }
            Ok(0)
        }
    };
    match result {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(EXIT_BAD_INPUT);
        }
    }
}
