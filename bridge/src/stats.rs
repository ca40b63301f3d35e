//! Control-loop timing statistics and the `--stats` JSON report.

use std::time::{Duration, Instant};

use serde::Serialize;

use crate::codec::{Counters, CountersSnapshot};
use crate::vehicle::Vehicle;
use crate::BridgeConfig;

/// Histogram of |period - nominal| with 1 µs bins (last bin: overflow).
pub struct LoopStats {
    nominal: Duration,
    last: Option<Instant>,
    jitter_hist: Vec<u32>,
    step_hist: Vec<u32>,
    pub ticks: u64,
    pub max_jitter_us: f64,
    /// Tick at which the largest jitter happened.
    pub max_jitter_tick: u64,
    pub max_step_us: f64,
    /// Ticks that started more than one period late.
    pub late: u64,
    pub resyncs: u64,
    /// (tick, jitter us, UNIX time s) of the first periods more than 10 ms off.
    pub stalls: Vec<(u64, f64, f64)>,
}

const BINS: usize = 100_000;

fn percentile(h: &[u32], q: f64) -> f64 {
    let n: u64 = h.iter().map(|&c| c as u64).sum();
    if n == 0 {
        return 0.0;
    }
    let target = (q * n as f64).ceil().max(1.0) as u64;
    let mut acc = 0u64;
    for (i, &c) in h.iter().enumerate() {
        acc += c as u64;
        if acc >= target {
            return i as f64;
        }
    }
    (h.len() - 1) as f64
}

impl LoopStats {
    pub fn new(nominal: Duration) -> Self {
        LoopStats {
            nominal,
            last: None,
            jitter_hist: vec![0; BINS],
            step_hist: vec![0; BINS],
            ticks: 0,
            max_jitter_us: 0.0,
            max_jitter_tick: 0,
            max_step_us: 0.0,
            late: 0,
            resyncs: 0,
            stalls: Vec::new(),
        }
    }

    pub fn tick_start(&mut self, now: Instant) {
        if let Some(l) = self.last {
            let p = now - l;
            let j = p.abs_diff(self.nominal);
            let us = j.as_secs_f64() * 1e6;
            if us > 10_000.0 && self.stalls.len() < 32 {
                let unix = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .map(|d| d.as_secs_f64())
                    .unwrap_or(0.0);
                self.stalls.push((self.ticks, us, unix));
            }
            if us > self.max_jitter_us {
                self.max_jitter_us = us;
                self.max_jitter_tick = self.ticks;
            }
            self.jitter_hist[(us as usize).min(BINS - 1)] += 1;
            if p > self.nominal * 2 {
                self.late += 1;
            }
        }
        self.last = Some(now);
        self.ticks += 1;
    }

    pub fn tick_end(&mut self, took: Duration) {
        let us = took.as_secs_f64() * 1e6;
        self.max_step_us = self.max_step_us.max(us);
        self.step_hist[(us as usize).min(BINS - 1)] += 1;
    }
}

#[derive(Serialize)]
pub struct Timing {
    pub nominal_period_us: f64,
    pub ticks: u64,
    pub jitter_p50_us: f64,
    pub jitter_p99_us: f64,
    pub jitter_max_us: f64,
    pub jitter_max_at_tick: u64,
    pub step_p50_us: f64,
    pub step_p99_us: f64,
    pub step_max_us: f64,
    pub late_ticks: u64,
    pub resyncs: u64,
    pub stalls: Vec<(u64, f64, f64)>,
}

#[derive(Serialize)]
pub struct VehicleReport {
    pub t_sim: f64,
    pub armed: bool,
    pub flying: bool,
    pub crashed: bool,
    pub mode: &'static str,
    pub position_ned: [f64; 3],
    pub reference_error_m: f64,
    pub saturated_steps: u64,
}

#[derive(Serialize)]
pub struct Report {
    pub controller: String,
    pub rate_hz: f64,
    pub speed: f64,
    pub wall_s: f64,
    pub timing: Timing,
    pub counters: CountersSnapshot,
    pub vehicle: VehicleReport,
}

impl Report {
    pub fn new(
        cfg: &BridgeConfig,
        v: &Vehicle,
        s: &LoopStats,
        c: &Counters,
        wall_s: f64,
    ) -> Report {
        Report {
            controller: v.cl.controller.name().to_string(),
            rate_hz: cfg.rate_hz,
            speed: cfg.speed,
            wall_s,
            timing: Timing {
                nominal_period_us: s.nominal.as_secs_f64() * 1e6,
                ticks: s.ticks,
                jitter_p50_us: percentile(&s.jitter_hist, 0.50),
                jitter_p99_us: percentile(&s.jitter_hist, 0.99),
                jitter_max_us: s.max_jitter_us,
                jitter_max_at_tick: s.max_jitter_tick,
                step_p50_us: percentile(&s.step_hist, 0.50),
                step_p99_us: percentile(&s.step_hist, 0.99),
                step_max_us: s.max_step_us,
                late_ticks: s.late,
                resyncs: s.resyncs,
                stalls: s.stalls.clone(),
            },
            counters: c.snapshot(),
            vehicle: VehicleReport {
                t_sim: v.t(),
                armed: v.armed,
                flying: v.flying,
                crashed: v.crashed,
                mode: v.mode.name(),
                position_ned: v.ned_position(),
                reference_error_m: v.tracking_error(),
                saturated_steps: v.cl.saturated_steps,
            },
        }
    }
}
