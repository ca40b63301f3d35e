//! `rotorsim px4-sim` and `rotorsim ardupilot-sim`: the plant under a real
//! autopilot's SITL (docs/autopilot-sim.md).

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{anyhow, Context};
use clap::Args;
use rotorsim_autopilot::airframe::AirframeMap;
use rotorsim_autopilot::sensors::SensorParams;
use rotorsim_autopilot::{ardupilot, px4};
use rotorsim_model::params::{out_of_range, unknown_name_message, Num, ParamTable};
use rotorsim_model::quadrotor::{self, QuadParams};

/// Options both front ends share.
#[derive(Args, Debug)]
pub struct CommonArgs {
    /// Vehicle instance N (PX4 `-i N` / ArduPilot `-I N`): selects the port.
    #[arg(long, default_value_t = 0)]
    pub instance: u16,
    /// Port to listen on instead of the instance's.
    #[arg(long)]
    pub port: Option<u16>,
    /// Local address to listen on.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind_ip: IpAddr,
    /// Airframe of the plant: seed000 or iris.
    #[arg(long, default_value = "iris")]
    pub airframe: String,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Sensors without noise or random walk (exact functions of the true state).
    #[arg(long)]
    pub no_sensor_noise: bool,
    /// Set a sensor parameter, NAME=VALUE (repeatable; see docs/autopilot-sim.md).
    #[arg(long = "sensor")]
    pub sensor: Vec<String>,
    /// Stop after this much simulated time [s] (default: px4-sim when PX4 leaves, ardupilot-sim never).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Report a peer silent this long [s] (and keep waiting).
    #[arg(long, default_value_t = 1.0)]
    pub lost_after: f64,
}

impl CommonArgs {
    fn plant(&self) -> anyhow::Result<QuadParams> {
        quadrotor::airframe(&self.airframe).ok_or_else(|| {
            anyhow!(unknown_name_message(
                "airframe",
                &self.airframe,
                quadrotor::AIRFRAMES
            ))
        })
    }

    fn sensors(&self) -> anyhow::Result<SensorParams> {
        let mut p = SensorParams::default();
        for kv in &self.sensor {
            let (k, v) = kv
                .split_once('=')
                .ok_or_else(|| anyhow!("--sensor `{kv}`: expected NAME=VALUE"))?;
            let i = SensorParams::index_of(k).ok_or_else(|| {
                anyhow!(unknown_name_message(
                    "sensor parameter",
                    k,
                    SensorParams::VARS.iter().map(|v| v.name)
                ))
            })?;
            let v: f64 = v
                .parse()
                .with_context(|| format!("--sensor {k}: `{v}` is not a number"))?;
            // a command-line option, not a config file: named as given
            p.set_checked(i, v, "sensor")
                .map_err(|e| anyhow!("--sensor {kv}: {}", e.message))?;
        }
        Ok(if self.no_sensor_noise {
            p.noiseless()
        } else {
            p
        })
    }

    /// The address to listen on: `--port`, else the port of `--instance`
    /// (`port_of`, None past 65535, which `--instance` is then refused for).
    fn bind(&self, port_of: fn(u16) -> Option<u16>) -> anyhow::Result<SocketAddr> {
        let port = match self.port {
            Some(p) => p,
            None => port_of(self.instance).ok_or_else(|| {
                anyhow!(
                    "--instance {}: its port would be past 65535 (PX4: 4560 + N; ArduPilot: 9002 + 10 N); give a smaller instance or --port",
                    self.instance
                )
            })?,
        };
        Ok(SocketAddr::new(self.bind_ip, port))
    }
}

/// `--lost-after` [s], from a millisecond to a day. (A socket timeout of
/// 1e300 s does not fit a `Duration`, and one that rounds to 0 ns is refused by
/// the socket.)
const LOST_AFTER_RANGE: (f64, f64) = (1e-3, 86_400.0);

/// `--lost-after` as a duration, in [`LOST_AFTER_RANGE`].
fn lost_after(s: f64) -> anyhow::Result<Duration> {
    if let Some(e) = out_of_range(s, LOST_AFTER_RANGE, "s") {
        anyhow::bail!("--lost-after: {e}");
    }
    Ok(Duration::from_secs_f64(s))
}

/// `--duration`: a positive, finite number of simulated seconds.
fn sim_duration(d: Option<f64>) -> anyhow::Result<Option<f64>> {
    match d {
        Some(d) if !(d > 0.0 && d.is_finite()) => {
            anyhow::bail!("--duration: {} is not a positive number of seconds", Num(d))
        }
        _ => Ok(d),
    }
}

#[derive(Args, Debug)]
pub struct Px4SimArgs {
    #[command(flatten)]
    pub common: CommonArgs,
    /// Write the exchange as a .tlog, stamped with simulated time: what the simulator sends and what it takes from PX4.
    #[arg(long)]
    pub tlog: Option<PathBuf>,
}

pub fn run_px4(a: &Px4SimArgs) -> anyhow::Result<i32> {
    let c = &a.common;
    let plant = c.plant()?;
    let map = AirframeMap::for_plant(&c.airframe, &plant);
    let mut sim = px4::Px4Sim::new(plant, map, c.sensors()?, c.seed);
    let (stop, which) = stop_on_signals()?;
    let cfg = px4::ServeConfig {
        bind: c.bind(px4::port)?,
        lost_after: lost_after(c.lost_after)?,
        duration: sim_duration(c.duration)?,
        tlog: a.tlog.clone(),
        stop,
    };
    let summary = px4::serve(&mut sim, &cfg, &mut std::io::stderr())?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(exit_code(&which))
}

/// SIGINT and SIGTERM end a run with its summary printed (a second one exits at
/// once): the flag `serve` watches, and the signal's number.
fn stop_on_signals() -> anyhow::Result<(Arc<AtomicBool>, Arc<AtomicUsize>)> {
    let stop = Arc::new(AtomicBool::new(false));
    let which = Arc::new(AtomicUsize::new(0));
    crate::simulate::install_signal_flags(&stop, &which)?;
    Ok((stop, which))
}

/// 0, or 128 + the signal that stopped the run (130 for SIGINT, 143 for SIGTERM).
fn exit_code(which: &AtomicUsize) -> i32 {
    match which.load(Ordering::Relaxed) {
        0 => 0,
        sig => 128 + sig as i32,
    }
}

#[derive(Args, Debug)]
pub struct ArduSimArgs {
    #[command(flatten)]
    pub common: CommonArgs,
}

pub fn run_ardupilot(a: &ArduSimArgs) -> anyhow::Result<i32> {
    let c = &a.common;
    let plant = c.plant()?;
    let map = AirframeMap::for_plant(&c.airframe, &plant);
    let mut sim = ardupilot::ArduSim::new(plant, map, c.sensors()?, c.seed);
    let (stop, which) = stop_on_signals()?;
    let cfg = ardupilot::ServeConfig {
        bind: c.bind(ardupilot::port)?,
        lost_after: lost_after(c.lost_after)?,
        duration: sim_duration(c.duration)?,
        stop,
    };
    let summary = ardupilot::serve(&mut sim, &cfg, &mut std::io::stderr())?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(exit_code(&which))
}
