//! Keeping adapted states out of the subnormal range.
//!
//! Leakage terms (e-modification −κ‖S‖Ŵ, σ-modification −σϑ̂) make an adapted
//! weight whose driving input stays exactly zero decay geometrically. After a few
//! thousand simulated seconds it enters the subnormal range (|x| < 2.2e-308),
//! where x86 arithmetic is several times slower, and with explicit Euler it never
//! leaves it: once the decrement dt·κ‖S‖·x is below half an ulp, x stops changing.
//! A long hover of the dual-NN SMC then costs 2.5–4× more per step.
//!
//! [`flush_tiny`] sets such a value to exactly zero once it is below
//! [`FLUSH_BELOW`], at the place where the state is updated. The floating-point
//! environment of the process (FTZ/DAZ) is never touched: a host that loads the
//! FMU or the Python module keeps its own arithmetic.

/// Magnitude below which an adapted state is flushed to zero. √f64::MIN_POSITIVE
/// ≈ 1.5e-154 is the smallest value whose square is still normal; 1e-150 leaves
/// four more decades for the small factors (dt, learning rates, ‖S‖) a state is
/// multiplied by in its own update. A weight of 1e-150 contributes nothing
/// measurable next to any physical quantity (f64 carries 16 significant digits),
/// so the flush only changes states that have already decayed by some 150 orders
/// of magnitude.
pub const FLUSH_BELOW: f64 = 1e-150;

/// `x`, or 0 when `|x| < FLUSH_BELOW`. NaN and infinities pass unchanged.
#[inline(always)]
pub fn flush_tiny(x: f64) -> f64 {
    if x.abs() < FLUSH_BELOW {
        0.0
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flushes_only_below_the_threshold() {
        assert_eq!(flush_tiny(1e-151), 0.0);
        assert_eq!(flush_tiny(-1e-151), 0.0);
        assert_eq!(flush_tiny(f64::MIN_POSITIVE / 4.0), 0.0);
        assert_eq!(flush_tiny(1e-149), 1e-149);
        assert_eq!(flush_tiny(-0.3), -0.3);
        assert!(flush_tiny(f64::NAN).is_nan());
        assert_eq!(flush_tiny(f64::INFINITY), f64::INFINITY);
    }

    #[test]
    fn a_leaking_weight_with_zero_input_reaches_zero_not_a_subnormal() {
        // Euler step of w' = -k w (eq. 18 with a zero input): without the flush
        // it stops at a subnormal value and stays there.
        let (mut raw, mut flushed) = (0.1_f64, 0.1_f64);
        for _ in 0..2_000_000 {
            raw -= 1e-3 * raw;
            flushed = flush_tiny(flushed - 1e-3 * flushed);
        }
        assert!(raw != 0.0 && raw.abs() < f64::MIN_POSITIVE, "raw {raw:e}");
        assert_eq!(flushed, 0.0);
    }
}
