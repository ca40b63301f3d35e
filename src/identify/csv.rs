//! `rotorsim identify --csv`: a user's CSV as a SISO record (its columns, its
//! sampling time, the estimation/validation split), the search settings of
//! `--nk-min`/`--nk-max` and the input-delay hint.

use anyhow::{anyhow, bail, Context, Result};
use rotorsim_model::ident::arx::delay_losses;
use rotorsim_model::ident::siso::{SisoConfig, SisoData, SisoRecords};
use rotorsim_model::ident::validate::Detrend;
use rotorsim_model::params::Num;
use std::path::Path;

use super::IdentifyArgs;

/// The identification settings of CSV mode: the defaults, with the delay range
/// of `--nk-min` and `--nk-max`.
pub(super) fn csv_config(args: &IdentifyArgs) -> Result<SisoConfig> {
    if args.nk_min > args.nk_max {
        bail!("--nk-min {} is above --nk-max {}", args.nk_min, args.nk_max);
    }
    if args.nk_max > MAX_NK {
        bail!("--nk-max {} is above {MAX_NK} samples", args.nk_max);
    }
    let mut cfg = SisoConfig::default();
    cfg.order_search.nk_min = args.nk_min;
    cfg.order_search.nk_max = args.nk_max;
    Ok(cfg)
}

/// The delays a CSV's delay scan looks at beyond the search's range: 0 to this
/// or `--nk-max`, the larger.
const DELAY_SCAN: usize = 20;

/// A residual variance at the favoured delay below this share of the best in the
/// search's range makes the hint (noise alone moves it by a few per cent).
const DELAY_HINT_RATIO: f64 = 0.5;

/// The input delay the estimation record favours (an ARX(2, 2) at each delay from
/// 0 to 20; on the increments of an integrating output), when it lies outside
/// `--nk-min`..`--nk-max`, below the scan's last delay, and explains the output
/// clearly better than any delay inside: then the order search cannot find the
/// model, and the hint names the flag.
pub(super) fn delay_hint(data: &SisoData, args: &IdentifyArgs) -> Result<Option<String>> {
    let r = &data.records;
    let scan = DELAY_SCAN.max(args.nk_max);
    // an integrating output is fitted on its increments, and scanned on them too
    let y: Vec<f64> = if data.integrating {
        std::iter::once(0.0)
            .chain(r.y_est.windows(2).map(|w| w[1] - w[0]))
            .collect()
    } else {
        r.y_est.clone()
    };
    let losses = match delay_losses(&r.u_est, &y, data.ts, scan) {
        Ok(l) => l,
        // too short a record for the scan: the order search says its own
        Err(_) => return Ok(None),
    };
    let in_range = |nk: usize| (args.nk_min..=args.nk_max).contains(&nk);
    let best = |inside: bool| {
        losses
            .iter()
            .filter(|(nk, _)| in_range(*nk) == inside)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .copied()
    };
    let (Some((nk_out, loss_out)), Some((_, loss_in))) = (best(false), best(true)) else {
        return Ok(None);
    };
    // the scan's last delay best: no delay stands out within it (a slow drift, or
    // closed-loop data), and there is nothing to name
    if nk_out == scan {
        return Ok(None);
    }
    // a NaN loss gives no hint either
    let clearly_better = loss_out.partial_cmp(&(DELAY_HINT_RATIO * loss_in));
    if clearly_better != Some(std::cmp::Ordering::Less) {
        return Ok(None);
    }
    let flag = if nk_out < args.nk_min {
        "--nk-min"
    } else {
        "--nk-max"
    };
    let pct = 100.0 * loss_out / loss_in;
    let share = if pct < 1.0 {
        "under 1 %".to_string()
    } else {
        format!("{pct:.0} %")
    };
    Ok(Some(format!(
        "the output follows the input best at a delay of {nk_out} samples, outside the order \
         search's nk = {}..{}: an ARX(2, 2) there leaves {share} of the residual variance of \
         the best delay inside; pass {flag} {nk_out}",
        args.nk_min, args.nk_max,
    )))
}

/// The longest input delay the CSV order search takes (the search fits every
/// na, nb up to 10 at each delay).
pub const MAX_NK: usize = 50;

pub(super) fn read_csv_data(path: &Path, args: &IdentifyArgs) -> Result<SisoData> {
    let input = args
        .input
        .as_deref()
        .ok_or_else(|| anyhow!("--csv needs --input COLUMN"))?;
    let output = args
        .output
        .as_deref()
        .ok_or_else(|| anyhow!("--csv needs --output COLUMN"))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .with_context(|| format!("opening {}", path.display()))?;
    let headers = rdr
        .headers()
        .with_context(|| format!("reading the header of {}", path.display()))?
        .clone();
    let col = |name: &str| -> Result<usize> {
        headers.iter().position(|h| h == name).ok_or_else(|| {
            anyhow!(
                "column '{name}' not found in {} (columns: {})",
                path.display(),
                headers.iter().collect::<Vec<_>>().join(", ")
            )
        })
    };
    let ci = col(input)?;
    let co = col(output)?;
    let ct = headers.iter().position(|h| h == "t" || h == "time");
    let (mut u, mut y, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for (i, rec) in rdr.records().enumerate() {
        let row = i + 2; // 1-based, after the header line
        let rec = rec.with_context(|| format!("{}: row {row} is malformed", path.display()))?;
        let get = |c: usize, name: &str| -> Result<f64> {
            let s = rec
                .get(c)
                .ok_or_else(|| anyhow!("{}: row {row} has no column '{name}'", path.display()))?;
            let v: f64 = s.parse().map_err(|_| {
                anyhow!(
                    "{}: row {row}, column '{name}': '{s}' is not a number",
                    path.display()
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{}: row {row}, column '{name}' is not finite",
                    path.display()
                );
            }
            Ok(v)
        };
        u.push(get(ci, input)?);
        y.push(get(co, output)?);
        if let Some(c) = ct {
            t.push(get(c, headers.get(c).unwrap_or("t"))?);
        }
    }
    let n = u.len();
    if n < 40 {
        bail!(
            "{}: {n} data rows are too few (need at least 40)",
            path.display()
        );
    }
    let ts = match args.ts {
        Some(ts) if ts > 0.0 && ts.is_finite() => {
            // --ts may stand in for an uneven time column, but one that is off its
            // mean step scales every fitted time constant and frequency
            let mean_step = (t.len() > 1).then(|| (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64);
            if let Some(m) = mean_step.filter(|m| (ts - m).abs() > 0.01 * m.abs()) {
                eprintln!(
                    "warning: --ts {} s is not the time column's mean step, {} s; the fitted \
                     time constants and frequencies follow --ts",
                    Num(ts),
                    Num(m)
                );
            }
            ts
        }
        Some(ts) => bail!("--ts must be > 0, got {}", Num(ts)),
        None if ct.is_none() => {
            bail!("no --ts given and no 't'/'time' column to infer the sampling time from")
        }
        None => sampling_time(&t).map_err(|e| anyhow!("{}: {e}", path.display()))?,
    };
    if !(0.05..=0.9).contains(&args.val_fraction) {
        bail!("--val-fraction must be within [0.05, 0.9]");
    }
    let n_val = ((n as f64) * args.val_fraction).round() as usize;
    let n_est = n - n_val;
    let std_of = |x: &[f64]| {
        let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / x.len().max(1) as f64).sqrt()
    };
    // A constant column carries no information (e.g. U2 of a hover log: no roll
    // command at all); say so instead of reporting NaN fits.
    for (name, x) in [(input, &u), (output, &y)] {
        for (part, seg) in [("estimation", &x[..n_est]), ("validation", &x[n_est..])] {
            if std_of(seg) == 0.0 {
                bail!(
                    "{}: column '{name}' is constant over the {part} part (rows {}), nothing to identify; choose an excited column",
                    path.display(),
                    if part == "estimation" {
                        format!("2..{}", n_est + 1)
                    } else {
                        format!("{}..{}", n_est + 2, n + 1)
                    }
                );
            }
        }
    }
    let std_u = std_of(&u);
    Ok(SisoData {
        name: format!("{input}->{output}"),
        input_name: input.to_string(),
        output_name: output.to_string(),
        ts,
        records: SisoRecords {
            u_est: u[..n_est].to_vec(),
            y_est: y[..n_est].to_vec(),
            y_est_true: None,
            u_val: u[n_est..].to_vec(),
            y_val: y[n_est..].to_vec(),
            y_val_true: None,
        },
        detrend_u: Detrend::Mean,
        detrend_y: if args.integrating {
            Detrend::Initial
        } else {
            Detrend::Mean
        },
        true_step: None,
        step_amplitude: if std_u > 0.0 { std_u } else { 1.0 },
        integrating: args.integrating,
    })
}

/// The sampling time of a time column: its mean step, when the steps differ by
/// at most 1 % of it. Identification assumes one sampling time (the regressors
/// of every model here are lagged samples), so an uneven or decreasing column is
/// refused rather than averaged; `--ts` overrides the column. Rows are counted
/// as in the file (the header is row 1).
fn sampling_time(t: &[f64]) -> Result<f64, String> {
    // six significant digits: the step between two printed times is not exact
    let short = |x: f64| {
        let scale = 10f64.powi(5 - x.abs().log10().floor() as i32);
        Num((x * scale).round() / scale)
    };
    let steps = t.windows(2).map(|w| w[1] - w[0]);
    let (mut lo, mut hi) = ((f64::INFINITY, 0), (f64::NEG_INFINITY, 0));
    for (k, step) in steps.enumerate() {
        let row = k + 3;
        // the times are finite: a row with another value is refused when read
        if step <= 0.0 {
            return Err(format!(
                "the time column is not increasing at row {row} ({} after {}); give --ts",
                Num(t[k + 1]),
                Num(t[k])
            ));
        }
        lo = if step < lo.0 { (step, row) } else { lo };
        hi = if step > hi.0 { (step, row) } else { hi };
    }
    let ts = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if hi.0 - lo.0 > 0.01 * ts {
        return Err(format!(
            "the time column is not evenly sampled: its steps range from {} s (to row {}) \
             to {} s (to row {}); resample the file, or give --ts to take its rows as \
             evenly spaced",
            short(lo.0),
            lo.1,
            short(hi.0),
            hi.1
        ));
    }
    Ok(ts)
}
