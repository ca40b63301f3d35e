//! `rotorsim bridge`: the MAVLink bridge (a PX4-compatible simulated quadrotor).
//! See `docs/bridge.md`.

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use rotorsim_bridge::frames::Home;
use rotorsim_bridge::vehicle::GcsLoss;
use rotorsim_bridge::{BridgeConfig, PlantSetup, PlantSource};
use rotorsim_model::disturbance::Disturbance;
use rotorsim_model::scenario::SimSettings;
use rotorsim_model::Plant;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum GcsLossArg {
    Off,
    Hold,
    Land,
}

#[derive(Args, Debug)]
#[command(allow_negative_numbers = true)]
pub struct BridgeArgs {
    /// Controller from the registry (`rotorsim controllers`).
    #[arg(long, default_value = "dual-nn-smc")]
    pub controller: String,
    /// Control rate [Hz] (the plant is sub-stepped at --integration-dt).
    #[arg(long, default_value_t = 500.0)]
    pub rate: f64,
    /// Longest RK4 integration step [s].
    #[arg(long, default_value_t = rotorsim_model::scenario::INTEGRATION_DT.start)]
    pub integration_dt: f64,
    /// Simulation speed as a multiple of real time.
    #[arg(long, default_value_t = 1.0)]
    pub speed: f64,
    /// API link (MAVSDK) remote endpoint, PX4 SITL default. Not with
    /// --instance or --count, which give each vehicle PX4's ports.
    #[arg(long, default_value = "127.0.0.1:14540", conflicts_with_all = ["instance", "count"])]
    pub api: SocketAddr,
    /// GCS link (QGroundControl, MAVProxy, pymavlink) remote endpoint. Not
    /// with --instance or --count.
    #[arg(long, default_value = "127.0.0.1:14550", conflicts_with_all = ["instance", "count"])]
    pub gcs: SocketAddr,
    /// Further UDP links (repeatable), host:port.
    #[arg(long = "udp")]
    pub extra_udp: Vec<SocketAddr>,
    /// Local address the link sockets bind to (each on an ephemeral port).
    #[arg(long, default_value = "127.0.0.1")]
    pub bind_ip: IpAddr,
    /// Home: latitude,longitude,altitude AMSL (deg, deg, m).
    #[arg(long, default_value = "47.397742,8.545594,488.0")]
    pub home: String,
    /// Without a signing key: (system:component) ids allowed to change state.
    #[arg(long, default_value = "255:0,255:190,255:230,245:190")]
    pub allow: String,
    /// MAVLink 2 signing key: a file holding 64 hex digits (32 bytes). The
    /// environment variable ROTORSIM_SIGNING_KEY (hex) is used when unset.
    #[arg(long)]
    pub signing_key_file: Option<PathBuf>,
    /// File keeping the last signing timestamp (replay protection across restarts).
    #[arg(long)]
    pub signing_state: Option<PathBuf>,
    /// Action on GCS heartbeat loss (parameter NAV_DLL_ACT at run time).
    #[arg(long, value_enum, default_value = "off")]
    pub gcs_loss: GcsLossArg,
    /// Write counters and loop-timing statistics as JSON (every second and at exit).
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Stop after this many seconds of real time.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Do not ask for real-time (SCHED_FIFO) priority for the control loop.
    #[arg(long)]
    pub no_realtime: bool,
    /// Seed of the controller's random initialisation.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// PX4 SITL instance N (`px4 -i N`): system id N + 1, the API link to
    /// 14540 + N from local port 14580 + N, the GCS link to 14550 from local port
    /// 18570 + N, its own AUTOPILOT_VERSION uid. Replaces --api and --gcs.
    #[arg(long)]
    pub instance: Option<u8>,
    /// Run this many vehicles in one process: instances --instance (default 0)
    /// to --instance + N - 1, each with its own plant, controller and links
    /// (--stats FILE becomes FILE.<instance>).
    #[arg(long, default_value_t = 1)]
    pub count: u8,
    /// Fly a co-simulation plant FMU (FMI 2.0) instead of the native plant,
    /// through the map given by --map (docs/plant-fmu.md). Each vehicle of
    /// --count loads its own instance.
    #[arg(long, value_name = "FILE.fmu", requires = "map")]
    pub plant_fmu: Option<PathBuf>,
    /// Map TOML of --plant-fmu: its variables for our commands and the 12
    /// states, their conversions, and the parameters to set.
    #[arg(long, value_name = "FILE.toml", requires = "plant_fmu")]
    pub map: Option<PathBuf>,
}

/// `--plant-fmu`: each vehicle loads the FMU on its own control thread, with a
/// scenario holding the bridge's vehicle (nominal parameters, control period,
/// integration step, at rest at the origin, no disturbance and no events)
/// for the map's scenario quantities.
fn plant_source(args: &BridgeArgs) -> anyhow::Result<PlantSource> {
    let (Some(fmu), Some(map)) = (args.plant_fmu.clone(), args.map.clone()) else {
        return Ok(PlantSource::Native);
    };
    let base = rotorsim_model::scenario::preset("hover").context("the hover preset")?;
    let build = move |setup: &PlantSetup| -> anyhow::Result<Box<dyn Plant>> {
        let mut s = base.clone();
        s.name = "bridge".into();
        s.plant = setup.nominal.clone();
        s.sim = SimSettings {
            control_dt: setup.control_dt,
            integration_dt: setup.integration_dt,
            ..SimSettings::default()
        };
        s.disturbance = Disturbance::None {};
        s.events = Default::default();
        let p = crate::plant_fmu::FmuPlant::load(&fmu, &map, &s)
            .with_context(|| format!("--plant-fmu {}", fmu.display()))?;
        Ok(Box::new(p))
    };
    // a bad FMU or map fails in `rotorsim_bridge::run` before any socket is bound
    Ok(PlantSource::Imported {
        name: args.plant_fmu.as_ref().unwrap().display().to_string(),
        build: Arc::new(build),
    })
}

/// PX4's port and id scheme for instance `n` (px4-rc.mavlink, px4-rc.simulator).
pub fn px4_instance(cfg: &mut BridgeConfig, n: u8) {
    let ip = cfg.bind_ip;
    cfg.system_id = n + 1;
    cfg.remotes[0] = SocketAddr::new(ip, 14540 + n as u16);
    cfg.remotes[1] = SocketAddr::new(ip, 14550);
    cfg.local_ports = vec![14580 + n as u16, 18570 + n as u16];
    cfg.seed = cfg.seed.wrapping_add(n as u64);
}

fn parse_key(hex: &str) -> anyhow::Result<[u8; 32]> {
    let h = hex.trim();
    if h.len() != 64 || !h.chars().all(|c| c.is_ascii_hexdigit()) {
        bail!("a signing key is 64 hex digits (32 bytes)");
    }
    let mut k = [0u8; 32];
    for (i, b) in k.iter_mut().enumerate() {
        *b = u8::from_str_radix(&h[2 * i..2 * i + 2], 16)?;
    }
    Ok(k)
}

fn parse_allow(s: &str) -> anyhow::Result<Vec<(u8, u8)>> {
    s.split(',')
        .filter(|x| !x.trim().is_empty())
        .map(|p| {
            let (a, b) = p.trim().split_once(':').with_context(|| {
                format!("--allow: `{}`: entries are system:component", p.trim())
            })?;
            let id = |x: &str| {
                x.trim().parse::<u8>().with_context(|| {
                    format!(
                        "--allow: `{}`: ids are whole numbers from 0 to 255",
                        p.trim()
                    )
                })
            };
            Ok((id(a)?, id(b)?))
        })
        .collect()
}

pub fn config(args: &BridgeArgs) -> anyhow::Result<BridgeConfig> {
    let h: Vec<f64> = args
        .home
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .context("--home is lat,lon,alt (deg, deg, m AMSL)")?;
    let [lat, lon, alt] = h[..] else {
        bail!(
            "--home is lat,lon,alt (deg, deg, m AMSL): three numbers, got {}",
            h.len()
        );
    };
    let home = Home::new(lat, lon, alt).map_err(|e| anyhow::anyhow!("--home: {e}"))?;
    let signing_key = match &args.signing_key_file {
        Some(p) => Some(
            parse_key(
                &std::fs::read_to_string(p)
                    .with_context(|| format!("reading the signing key file {}", p.display()))?,
            )
            .context("signing key file")?,
        ),
        None => match std::env::var("ROTORSIM_SIGNING_KEY") {
            Ok(v) if !v.is_empty() => Some(parse_key(&v).context("ROTORSIM_SIGNING_KEY")?),
            _ => None,
        },
    };
    let mut remotes = vec![args.api, args.gcs];
    remotes.extend(args.extra_udp.iter().copied());
    Ok(BridgeConfig {
        controller: args.controller.clone(),
        rate_hz: args.rate,
        integration_dt: args.integration_dt,
        speed: args.speed,
        remotes,
        bind_ip: args.bind_ip,
        home,
        allow: parse_allow(&args.allow)?,
        signing_key,
        signing_state: args.signing_state.clone(),
        gcs_loss: match args.gcs_loss {
            GcsLossArg::Off => GcsLoss::Off,
            GcsLossArg::Hold => GcsLoss::Hold,
            GcsLossArg::Land => GcsLoss::Land,
        },
        stats: args.stats.clone(),
        duration: args.duration,
        seed: args.seed,
        realtime: !args.no_realtime,
        plant: plant_source(args)?,
        ..Default::default()
    })
}

pub fn run(args: &BridgeArgs) -> anyhow::Result<i32> {
    if args.count == 0 {
        bail!("--count must be at least 1");
    }
    let first = args.instance.unwrap_or(0);
    if args.instance.is_none() && args.count == 1 {
        return run_one(config(args)?, Arc::new(AtomicBool::new(false)));
    }
    if first as usize + args.count as usize > 255 {
        bail!("--instance + --count must be at most 255 (system ids up to 255)");
    }
    // a flag per vehicle: each run's signal action tests and sets its own
    // (see rotorsim_bridge::run); a vehicle failing sets them all
    let stops: Vec<_> = (0..args.count)
        .map(|_| Arc::new(AtomicBool::new(false)))
        .collect();
    let mut threads = Vec::new();
    let base = config(args)?;
    base.validate()?;
    for (n, stop) in (first..first + args.count).zip(&stops) {
        let mut cfg = base.clone();
        px4_instance(&mut cfg, n);
        if args.count > 1 {
            cfg.stats = cfg
                .stats
                .map(|p| PathBuf::from(format!("{}.{n}", p.display())));
        }
        let stop = Arc::clone(stop);
        threads.push(
            std::thread::Builder::new()
                .name(format!("vehicle-{n}"))
                .spawn(move || run_one(cfg, stop))?,
        );
    }
    let mut code = 0;
    for t in threads {
        match t.join() {
            Ok(Ok(c)) => code = code.max(c),
            Ok(Err(e)) => {
                // one vehicle failing stops the fleet
                for stop in &stops {
                    stop.store(true, std::sync::atomic::Ordering::SeqCst);
                }
                return Err(e);
            }
            Err(_) => bail!("a vehicle thread panicked"),
        }
    }
    Ok(code)
}

fn run_one(cfg: BridgeConfig, stop: Arc<AtomicBool>) -> anyhow::Result<i32> {
    cfg.validate()?;
    eprintln!(
        "rotorsim-bridge: system {}: controller {} at {} Hz, plant {}, speed {}x, signing {}",
        cfg.system_id,
        cfg.controller,
        cfg.rate_hz,
        match &cfg.plant {
            PlantSource::Native => "native".to_string(),
            PlantSource::Imported { name, .. } => format!("FMU {name}"),
        },
        cfg.speed,
        if cfg.signing_key.is_some() {
            "on (key not shown)"
        } else {
            "off (allow-list)"
        }
    );
    let report = rotorsim_bridge::run(cfg, stop)?;
    let t = &report.timing;
    eprintln!(
        "rotorsim-bridge: stopped after {:.1} s, {} ticks; jitter p50 {:.0} us, p99 {:.0} us, max {:.0} us",
        report.wall_s, t.ticks, t.jitter_p50_us, t.jitter_p99_us, t.jitter_max_us
    );
    Ok(0)
}
