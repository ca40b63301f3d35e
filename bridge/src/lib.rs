//! rotorsim MAVLink bridge: the model crate's [`ClosedLoop`] in real time (or
//! `speed` × real time) as a PX4-compatible simulated quadrotor on UDP links.
//!
//! Threads: the caller's thread runs the control loop (it owns the [`Vehicle`]
//! and so the one `ClosedLoop`); a tokio thread owns the sockets, parses and
//! encodes frames. They talk through a bounded queue (inbound; overflow is
//! dropped and counted) and one unbounded channel per link (outbound).
//! No global mutable state: counters and the stop flag are passed in `Arc`s.

#![allow(deprecated)] // PX4 clients still use SET_MODE, MISSION_REQUEST, BODY_NED, ...

pub mod codec;
pub mod frames;
pub mod params;
pub mod prefilter;
pub mod stats;
pub mod vehicle;

use std::net::{IpAddr, SocketAddr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use mavlink::{SigningConfig, SigningData};
use rotorsim_model::controller::{self, ControllerConfig, ControllerContext};
use rotorsim_model::integrator::substeps;
use rotorsim_model::params::{out_of_range, Num};
use rotorsim_model::quadrotor::QuadParams;
use rotorsim_model::scenario::INTEGRATION_DT;
use rotorsim_model::{ClosedLoop, Plant, QuadPlant};
use tokio::sync::mpsc as tmpsc;

use codec::{Counters, Inbound, Parser};
use frames::Home;
use stats::{LoopStats, Report};
use vehicle::{GcsLoss, Out, OutMsg, Security, Vehicle, VehicleConfig, VehicleLoop};

/// Everything `rotorsim bridge` can be told.
#[derive(Clone, Debug)]
pub struct BridgeConfig {
    pub controller: String,
    pub rate_hz: f64,
    pub integration_dt: f64,
    pub speed: f64,
    /// Remote UDP endpoints, one link each (PX4 SITL: API 14540, GCS 14550).
    pub remotes: Vec<SocketAddr>,
    pub bind_ip: IpAddr,
    pub home: Home,
    pub allow: Vec<(u8, u8)>,
    pub signing_key: Option<[u8; 32]>,
    pub signing_state: Option<PathBuf>,
    pub gcs_loss: GcsLoss,
    pub stats: Option<PathBuf>,
    pub duration: Option<f64>,
    pub seed: u64,
    pub queue: usize,
    /// MAVLink system id (PX4 instance N: N + 1).
    pub system_id: u8,
    /// Local UDP port of each link (PX4 instance N: API 14580 + N, GCS 18570 + N);
    /// empty: ephemeral ports.
    pub local_ports: Vec<u16>,
    /// Ask for SCHED_FIFO real-time priority for the control thread (needs
    /// CAP_SYS_NICE; falls back to normal scheduling with a note).
    pub realtime: bool,
    /// The vehicle's plant: the native one, or one built by the front end.
    pub plant: PlantSource,
}

/// What a plant is built from: the vehicle's nominal parameters (also the
/// mixer's), its control period and longest integration step [s].
#[derive(Clone, Debug)]
pub struct PlantSetup {
    pub nominal: QuadParams,
    pub control_dt: f64,
    pub integration_dt: f64,
}

/// Builds one vehicle's plant, on the thread that will step it.
pub type PlantFactory = Arc<dyn Fn(&PlantSetup) -> anyhow::Result<Box<dyn Plant>> + Send + Sync>;

/// Which plant the vehicle flies.
#[derive(Clone, Default)]
pub enum PlantSource {
    /// The model crate's [`QuadPlant`] with the nominal parameters.
    #[default]
    Native,
    /// A plant built by the front end (`rotorsim bridge --plant-fmu`: a
    /// co-simulation FMU); `name` is what the start-up line calls it.
    Imported { name: String, build: PlantFactory },
}

impl std::fmt::Debug for PlantSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PlantSource::Native => f.write_str("Native"),
            PlantSource::Imported { name, .. } => write!(f, "Imported({name})"),
        }
    }
}

impl Default for BridgeConfig {
    fn default() -> Self {
        BridgeConfig {
            controller: "dual-nn-smc".into(),
            rate_hz: 500.0,
            integration_dt: INTEGRATION_DT.start,
            speed: 1.0,
            remotes: vec![
                "127.0.0.1:14540".parse().unwrap(),
                "127.0.0.1:14550".parse().unwrap(),
            ],
            bind_ip: "127.0.0.1".parse().unwrap(),
            home: Home {
                lat_deg: 47.397742,
                lon_deg: 8.545594,
                alt_m: 488.0,
            },
            allow: vec![(255, 0), (255, 190), (255, 230), (245, 190)],
            signing_key: None,
            signing_state: None,
            gcs_loss: GcsLoss::Off,
            stats: None,
            duration: None,
            seed: 1,
            queue: 4096,
            system_id: 1,
            local_ports: Vec::new(),
            realtime: true,
            plant: PlantSource::Native,
        }
    }
}

/// Build the one closed loop from the registry and the variable tables.
pub fn build_closed_loop(cfg: &BridgeConfig) -> anyhow::Result<VehicleLoop> {
    cfg.validate()?;
    let control_dt = 1.0 / cfg.rate_hz;
    let ccfg = ControllerConfig {
        name: cfg.controller.clone(),
        ..Default::default()
    };
    let nominal = QuadParams::default();
    let ctx = ControllerContext {
        nominal: nominal.clone(),
        control_dt,
        seed: cfg.seed,
    };
    let ctrl = controller::build(&ccfg, &ctx).map_err(|e| anyhow::anyhow!("{e}"))?;
    let plant: Box<dyn Plant> = match &cfg.plant {
        PlantSource::Native => Box::new(QuadPlant::new(nominal.clone(), &[0.0; 12])),
        PlantSource::Imported { build, .. } => build(&PlantSetup {
            nominal: nominal.clone(),
            control_dt,
            integration_dt: cfg.integration_dt,
        })?,
    };
    Ok(ClosedLoop::new(
        plant,
        nominal,
        ctrl,
        control_dt,
        substeps(control_dt, cfg.integration_dt),
    ))
}

fn load_timestamp(p: &Option<PathBuf>) -> u64 {
    p.as_ref()
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|s| s.trim().parse().ok())
        .unwrap_or(0)
}

impl BridgeConfig {
    /// Check the numbers; an error names its command-line option.
    pub fn validate(&self) -> anyhow::Result<()> {
        let dt = INTEGRATION_DT;
        for (option, v, range, unit) in [
            ("--rate", self.rate_hz, RATE_RANGE, "Hz"),
            (
                "--integration-dt",
                self.integration_dt,
                (dt.min, dt.max),
                dt.unit,
            ),
            (
                "--speed",
                self.speed,
                SPEED_RANGE,
                "(a multiple of real time)",
            ),
        ] {
            if let Some(e) = out_of_range(v, range, unit) {
                anyhow::bail!("{option}: {e}");
            }
        }
        if let Some(d) = self.duration {
            anyhow::ensure!(
                d > 0.0 && d.is_finite(),
                "--duration: {} is not a positive number of seconds",
                Num(d)
            );
        }
        Ok(())
    }

    /// The vehicle's part of the configuration.
    pub fn vehicle_config(&self) -> VehicleConfig {
        VehicleConfig {
            system_id: self.system_id,
            home: self.home,
            security: Security {
                signing: self.signing_key.is_some(),
                allow: self.allow.clone(),
            },
            gcs_loss: self.gcs_loss,
            links: self.remotes.len(),
        }
    }
}

/// Control rate [Hz].
pub const RATE_RANGE: (f64, f64) = (50.0, 10_000.0);

/// `speed` × real time, from a hundredth to a hundred. Streams and timeouts run
/// in simulated time, so at a hundredth the 1 Hz heartbeat already comes every
/// 100 s of wall time, past most clients' link timeouts; at 1e-300 the tick
/// period did not fit a `Duration`.
pub const SPEED_RANGE: (f64, f64) = (0.01, 100.0);

/// Run the bridge until `stop` is set, `duration` (real seconds) passes, or a signal.
pub fn run(cfg: BridgeConfig, stop: Arc<AtomicBool>) -> anyhow::Result<Report> {
    anyhow::ensure!(!cfg.remotes.is_empty(), "at least one link is needed");
    let cl = build_closed_loop(&cfg)?;
    let signals = SignalsStop::install(&stop)?;
    let counters = Arc::new(Counters::default());
    let vcfg = cfg.vehicle_config();
    let (log_tx, log_rx) = mpsc::channel::<String>();
    let logger = std::thread::Builder::new()
        .name("bridge-log".into())
        .spawn(move || {
            for line in log_rx {
                eprintln!("{line}");
            }
        })?;
    let mut vehicle = Vehicle::new(cl, vcfg, counters.clone());
    // SYSTEM_TIME: unix time = the wall clock at start + simulated time
    vehicle.epoch_us = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros() as u64);
    vehicle.log_tx = Some(log_tx);

    let (in_tx, in_rx) = mpsc::sync_channel::<Inbound>(cfg.queue);
    let mut link_tx = Vec::new();
    let mut link_rx = Vec::new();
    for _ in &cfg.remotes {
        let (tx, rx) = tmpsc::unbounded_channel::<Arc<OutMsg>>();
        link_tx.push(tx);
        link_rx.push(rx);
    }
    let min_ts = load_timestamp(&cfg.signing_state);
    let max_ts = Arc::new(std::sync::atomic::AtomicU64::new(min_ts));

    // sockets are bound here so that a bad address fails before the loop starts
    let mut std_sockets = Vec::new();
    for (i, r) in cfg.remotes.iter().enumerate() {
        let local = SocketAddr::new(cfg.bind_ip, cfg.local_ports.get(i).copied().unwrap_or(0));
        let s = std::net::UdpSocket::bind(local)
            .with_context(|| format!("binding a UDP socket on {local}"))?;
        s.set_nonblocking(true)?;
        set_rcvbuf(&s, 8 << 20);
        eprintln!(
            "rotorsim-bridge: link {} -> udp {} (local {})",
            std_sockets.len(),
            r,
            s.local_addr()?
        );
        std_sockets.push(s);
    }

    let net = {
        let stop = stop.clone();
        let counters = counters.clone();
        let remotes = cfg.remotes.clone();
        let key = cfg.signing_key;
        let max_ts = max_ts.clone();
        let realtime = cfg.realtime;
        let sysid = cfg.system_id;
        std::thread::Builder::new()
            .name("bridge-net".into())
            .spawn(move || -> anyhow::Result<()> {
                if realtime {
                    // below the control loop, above the rest: keeps up with floods
                    set_fifo(10);
                }
                let rt = tokio::runtime::Builder::new_current_thread()
                    .enable_all()
                    .build()?;
                rt.block_on(async move {
                    let mut tasks = Vec::new();
                    for (i, (sock, rx)) in std_sockets.into_iter().zip(link_rx).enumerate() {
                        let sock = tokio::net::UdpSocket::from_std(sock)?;
                        let parser = Parser::new(
                            key.map(|k| {
                                SigningData::from_config(SigningConfig::new(
                                    k, i as u8, false, true,
                                ))
                            }),
                            min_ts,
                        );
                        let out_sign = key.map(|k| {
                            SigningData::from_config(SigningConfig::new(k, i as u8, true, true))
                        });
                        tasks.push(tokio::spawn(link_task(
                            i,
                            sock,
                            remotes[i],
                            parser,
                            out_sign,
                            rx,
                            in_tx.clone(),
                            counters.clone(),
                            stop.clone(),
                            max_ts.clone(),
                            sysid,
                        )));
                    }
                    drop(in_tx);
                    while !stop.load(Ordering::SeqCst) {
                        tokio::time::sleep(Duration::from_millis(20)).await;
                    }
                    for t in tasks {
                        t.abort();
                    }
                    anyhow::Ok(())
                })
            })?
    };

    if cfg.realtime {
        let ok = set_fifo(20);
        // keep every page resident: a page fault (reclaim, compaction) can stall for tens of ms
        // SAFETY: plain libc call, no pointers.
        let locked = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) == 0 };
        if !locked {
            eprintln!("rotorsim-bridge: mlockall not permitted; page faults may add latency");
        }
        eprintln!(
            "rotorsim-bridge: control thread {}",
            if ok {
                "at SCHED_FIFO priority 20"
            } else {
                "at normal priority (SCHED_FIFO not permitted)"
            }
        );
    }
    let report = control_loop(
        &cfg,
        &mut vehicle,
        &in_rx,
        &link_tx,
        &stop,
        &counters,
        &max_ts,
    );
    stop.store(true, Ordering::SeqCst);
    let _ = net.join();
    vehicle.log_tx = None;
    drop(vehicle);
    let _ = logger.join();
    if let Some(p) = &cfg.signing_state {
        let _ = std::fs::write(p, max_ts.load(Ordering::SeqCst).to_string());
    }
    drop(signals);
    Ok(report)
}

/// SIGINT and SIGTERM stop the bridge; one while it is already stopping (`stop`
/// set by an earlier signal, the duration or the caller) exits the process at
/// once with 128 + the signal: a control step that does not return (a plant FMU
/// whose doStep hangs) keeps the loop from ever seeing `stop`, and Ctrl-C twice
/// must still end it.
///
/// The test and the set are one action, run in the signal handler itself, and
/// `stop` belongs to this run alone (a fleet gives each vehicle its own). A flag
/// set elsewhere in reaction to the same signal (an async signal task, another
/// vehicle's action) could be seen by a later action of the same delivery and
/// turn the first signal into an exit: a three-vehicle fleet exited with 143 on
/// one SIGTERM that way, under load. The actions are removed when `run`
/// returns, on every path.
struct SignalsStop(Vec<signal_hook::SigId>);

impl SignalsStop {
    fn install(stop: &Arc<AtomicBool>) -> anyhow::Result<SignalsStop> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let mut actions = SignalsStop(Vec::new());
        for sig in [SIGINT, SIGTERM] {
            let stop = Arc::clone(stop);
            let action = move || {
                if stop.swap(true, Ordering::SeqCst) {
                    signal_hook::low_level::exit(128 + sig);
                }
            };
            // SAFETY: the action only swaps an atomic and calls _exit, both
            // async-signal-safe.
            let id = unsafe { signal_hook::low_level::register(sig, action) }
                .context("installing the signal handler")?;
            actions.0.push(id);
        }
        Ok(actions)
    }
}

impl Drop for SignalsStop {
    fn drop(&mut self) {
        for id in self.0.drain(..) {
            signal_hook::low_level::unregister(id);
        }
    }
}

/// A large socket receive buffer, so that a burst is parsed (and counted) by us
/// instead of being dropped silently by the kernel. SO_RCVBUFFORCE needs
/// CAP_NET_ADMIN; otherwise SO_RCVBUF (capped by net.core.rmem_max).
fn set_rcvbuf(s: &std::net::UdpSocket, bytes: i32) {
    use std::os::fd::AsRawFd;
    let fd = s.as_raw_fd();
    let v = bytes;
    let len = std::mem::size_of::<i32>() as libc::socklen_t;
    // SAFETY: valid fd, pointer to a live i32 of the given length.
    unsafe {
        let p = &v as *const i32 as *const libc::c_void;
        if libc::setsockopt(fd, libc::SOL_SOCKET, libc::SO_RCVBUFFORCE, p, len) != 0 {
            libc::setsockopt(fd, libc::SOL_SOCKET, libc::SO_RCVBUF, p, len);
        }
    }
}

/// SCHED_FIFO at `prio` for the calling thread; false when not permitted.
fn set_fifo(prio: i32) -> bool {
    // SAFETY: plain libc call on the calling thread with a valid sched_param.
    unsafe {
        let p = libc::sched_param {
            sched_priority: prio,
        };
        libc::sched_setscheduler(0, libc::SCHED_FIFO, &p) == 0
    }
}

fn dispatch(vehicle: &mut Vehicle, links: &[tmpsc::UnboundedSender<Arc<OutMsg>>]) {
    for Out { link, msg } in vehicle.out.drain(..) {
        let msg = Arc::new(msg);
        match link {
            Some(l) => {
                if let Some(tx) = links.get(l) {
                    let _ = tx.send(msg);
                }
            }
            None => {
                for tx in links {
                    let _ = tx.send(msg.clone());
                }
            }
        }
    }
}

/// The shortest time a control step may take before the watchdog reports it.
const STALL_MIN: Duration = Duration::from_secs(2);

/// Reports a control step that has not returned after `limit` (100 periods,
/// at least [`STALL_MIN`]): once per stall, on the log and in
/// `control_stalls`. It cannot end the step; it tells why the vehicle stopped.
fn watchdog(
    heartbeat: &AtomicU64,
    done: &AtomicBool,
    counters: &Counters,
    limit: Duration,
    log: Option<mpsc::Sender<String>>,
) {
    let mut last = heartbeat.load(Ordering::Relaxed);
    let mut since = Instant::now();
    let mut reported = false;
    while !done.load(Ordering::Relaxed) {
        std::thread::sleep(Duration::from_millis(50));
        let k = heartbeat.load(Ordering::Relaxed);
        if k != last {
            (last, since, reported) = (k, Instant::now(), false);
        } else if !reported && since.elapsed() >= limit {
            reported = true;
            codec::inc(&counters.control_stalls);
            let line = format!(
                "rotorsim-bridge: control step {} has not returned after {:.1} s; the vehicle \
                 stands still (a plant FMU whose doStep does not return?); Ctrl-C twice ends the \
                 bridge at once",
                k + 1,
                since.elapsed().as_secs_f64()
            );
            match &log {
                Some(tx) => {
                    let _ = tx.send(line);
                }
                None => eprintln!("{line}"),
            }
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn control_loop(
    cfg: &BridgeConfig,
    vehicle: &mut Vehicle,
    in_rx: &mpsc::Receiver<Inbound>,
    links: &[tmpsc::UnboundedSender<Arc<OutMsg>>],
    stop: &AtomicBool,
    counters: &Counters,
    max_ts: &std::sync::atomic::AtomicU64,
) -> Report {
    let period = Duration::from_secs_f64(vehicle.cl.control_dt / cfg.speed);
    let start = Instant::now();
    let mut stats = LoopStats::new(period);
    let mut k: u64 = 0;
    let mut deadline = start;
    let mut next_report = start + Duration::from_secs(1);
    // file writes happen on a helper thread: the control loop only serialises
    let (wtx, wrx) = mpsc::channel::<(Vec<u8>, u64)>();
    let stats_path = cfg.stats.clone();
    let state_path = cfg.signing_state.clone();
    let writer = std::thread::Builder::new()
        .name("bridge-stats".into())
        .spawn(move || {
            for (json, ts) in wrx {
                if let Some(p) = &stats_path {
                    let tmp = p.with_extension("tmp");
                    if std::fs::write(&tmp, &json).is_ok() {
                        let _ = std::fs::rename(&tmp, p);
                    }
                }
                if let Some(p) = &state_path {
                    let _ = std::fs::write(p, ts.to_string());
                }
            }
        })
        .expect("stats writer thread");
    let write = |vehicle: &Vehicle, stats: &LoopStats| {
        if cfg.stats.is_some() || cfg.signing_state.is_some() {
            let r = Report::new(cfg, vehicle, stats, counters, start.elapsed().as_secs_f64());
            let _ = wtx.send((
                serde_json::to_vec_pretty(&r).unwrap_or_default(),
                max_ts.load(Ordering::SeqCst),
            ));
        }
    };
    // A step that does not return (a plant FMU whose doStep hangs) stops the
    // vehicle without a word: the watchdog says so, and counts it.
    let heartbeat = AtomicU64::new(0);
    let done = AtomicBool::new(false);
    let stall_limit = (period * 100).max(STALL_MIN);
    let log = vehicle.log_tx.clone();
    std::thread::scope(|scope| {
        scope.spawn(|| watchdog(&heartbeat, &done, counters, stall_limit, log));
        loop {
            // wait for the deadline, handling MAVLink as it arrives
            loop {
                let now = Instant::now();
                if now >= deadline {
                    break;
                }
                match in_rx.recv_timeout(deadline - now) {
                    Ok(m) => {
                        vehicle.handle(m);
                        dispatch(vehicle, links);
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => break,
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        std::thread::sleep(deadline.saturating_duration_since(Instant::now()));
                        break;
                    }
                }
            }
            let woke = Instant::now();
            stats.tick_start(woke);
            vehicle.tick();
            heartbeat.store(k + 1, Ordering::Relaxed);
            dispatch(vehicle, links);
            stats.tick_end(Instant::now() - woke);
            k += 1;
            deadline = start + period.mul_f64(k as f64);
            let now = Instant::now();
            if now > deadline + period * 20 {
                // far behind (machine suspended or overloaded): resynchronise, counted
                stats.resyncs += 1;
                let behind = ((now - start).as_secs_f64() / period.as_secs_f64()).ceil() as u64;
                k = behind;
                deadline = start + period.mul_f64(k as f64);
            }
            if now >= next_report {
                next_report += Duration::from_secs(1);
                write(vehicle, &stats);
            }
            if stop.load(Ordering::SeqCst) || vehicle.shutdown_requested() {
                break;
            }
            if let Some(d) = cfg.duration {
                if (now - start).as_secs_f64() >= d {
                    break;
                }
            }
        }
        done.store(true, Ordering::Relaxed);
    });
    write(vehicle, &stats);
    drop(wtx);
    let _ = writer.join();
    Report::new(
        cfg,
        vehicle,
        &stats,
        counters,
        start.elapsed().as_secs_f64(),
    )
}

#[allow(clippy::too_many_arguments)]
async fn link_task(
    link: usize,
    sock: tokio::net::UdpSocket,
    remote: SocketAddr,
    mut parser: Parser,
    out_sign: Option<SigningData>,
    mut rx: tmpsc::UnboundedReceiver<Arc<OutMsg>>,
    in_tx: mpsc::SyncSender<Inbound>,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
    max_ts: Arc<std::sync::atomic::AtomicU64>,
    sysid: u8,
) {
    // peers: the configured remote plus every address that sent us a valid frame
    // in the last 10 s (PX4 answers on the socket a client talks to)
    let mut peers: Vec<(SocketAddr, Instant)> = vec![(remote, Instant::now())];
    let mut buf = vec![0u8; 65536];
    let mut frames = Vec::new();
    let mut seq: u8 = 0;
    let mut enc = Vec::with_capacity(300);
    while !stop.load(Ordering::Relaxed) {
        tokio::select! {
            r = sock.recv_from(&mut buf) => {
                let Ok((n, from)) = r else { continue };
                frames.clear();
                if parser.parse_datagram(link, &buf[..n], &counters, &mut frames) > 0 {
                    let now = Instant::now();
                    if let Some(p) = peers.iter_mut().find(|p| p.0 == from) {
                        p.1 = now;
                    } else if peers.len() < 8 {
                        peers.push((from, now));
                    }
                    max_ts.fetch_max(parser.max_timestamp_seen, Ordering::Relaxed);
                }
                for f in frames.drain(..) {
                    if in_tx.try_send(f).is_err() {
                        codec::inc(&counters.drop_queue_full);
                    }
                }
            }
            m = rx.recv() => {
                let Some(m) = m else { break };
                enc.clear();
                match m.as_ref() {
                    OutMsg::Msg(msg) => codec::encode_as(sysid, msg, seq, out_sign.as_ref(), &mut enc),
                    OutMsg::RawAck { command, result, target } => codec::encode_raw_ack(
                        sysid, *command, *result, *target, seq, out_sign.as_ref(), &mut enc,
                    ),
                }
                seq = seq.wrapping_add(1);
                let now = Instant::now();
                peers.retain(|p| p.0 == remote || now.duration_since(p.1) < Duration::from_secs(10));
                for (addr, _) in &peers {
                    match sock.send_to(&enc, addr).await {
                        Ok(_) => codec::inc(&counters.tx_frames),
                        Err(_) => codec::inc(&counters.tx_errors),
                    }
                }
            }
        }
    }
}
