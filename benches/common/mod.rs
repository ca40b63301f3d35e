//! Shared by the closed-loop benches.

use std::time::{Duration, Instant};

/// Time `iters` calls of `step`, on a fresh state from `fresh` every `chunk`
/// calls (its making outside the timed region), so that every timed call lies
/// in the same window of the run.
pub fn time_in_chunks<S>(
    iters: u64,
    chunk: u64,
    mut fresh: impl FnMut() -> S,
    mut step: impl FnMut(&mut S),
) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        let n = left.min(chunk);
        let mut s = fresh();
        let t = Instant::now();
        for _ in 0..n {
            step(&mut s);
        }
        total += t.elapsed();
        left -= n;
    }
    total
}
