//! Standard robust-adaptive-control modifications used by the dual-NN SMC's
//! default laws (docs/model.md#robust-default-laws).
//!
//! Each helper is one named modification:
//! - [`project_interval`]: parameter projection of a scalar estimate onto a
//!   closed interval (Ioannou & Sun, *Robust Adaptive Control*, 1996, §4.6 and
//!   §8.4.1 "projection"); for an interval the projection of an explicit-Euler
//!   update is the clamp.
//! - [`sigma_leak`]: σ-modification (fixed leakage), θ̇ = Γ(φ ε − σ θ)
//!   (Ioannou & Sun §8.4.1 "σ-modification"); [`switching_sigma`], its
//!   switching form, leaks only above a threshold.
//! - [`project_ball`]: projection of a weight matrix onto a Frobenius-norm ball
//!   ‖Ŵ‖ ≤ W_max, the discrete form of the projection operator for neural-network
//!   weights (Lavretsky & Wise, *Robust and Adaptive Control*, 2013, §11.4).
//! - [`tilt_limited_vector`]: keep the vertical force and limit the horizontal
//!   part of the virtual control to Uz·tan θ_max (thrust-vector tilt limit, as
//!   PX4's multicopter position controller does), instead of clamping φ_d and θ_d
//!   after eq. 4, which keeps |U| and loses the vertical component.

/// Parameter projection onto [lo, hi] (Ioannou & Sun §4.6).
///
/// A NaN estimate stays NaN: the projection bounds an adaptation that runs
/// away, it does not repair one that has diverged. (`f64::max` would return
/// `lo` for NaN, and the run would fly on as if nothing had happened, unseen by
/// the run-health check of adapted estimates.) [`project_ball`] does the same.
#[inline]
pub fn project_interval(x: f64, lo: f64, hi: f64) -> f64 {
    if x.is_nan() {
        x
    } else {
        x.max(lo).min(hi)
    }
}

/// σ-modification: the adaptation signal `drive` with the leakage −σ θ
/// (Ioannou & Sun §8.4.1). σ = 0 gives back the pure gradient law.
#[inline]
pub fn sigma_leak(drive: f64, sigma: f64, theta: f64) -> f64 {
    drive - sigma * theta
}

/// Switching σ (Ioannou & Sun §8.4.1): the leakage of a non-negative estimate
/// θ is 0 below the threshold `m0`, rises linearly to `sigma0` at 2·`m0` and
/// stays there, so an estimate that nothing excites keeps the value it learned
/// below `m0` instead of leaking to 0. `m0` = 0 is the fixed σ-modification.
#[inline]
pub fn switching_sigma(sigma0: f64, theta: f64, m0: f64) -> f64 {
    if m0 <= 0.0 || theta >= 2.0 * m0 {
        sigma0
    } else if theta <= m0 {
        0.0
    } else {
        sigma0 * (theta / m0 - 1.0)
    }
}

/// ‖w‖₂. The plain sum of squares overflows once an entry passes about 1e154,
/// although the norm itself is finite: the norm is then taken on `w` scaled by
/// its largest entry. (The plain sum keeps every result below that bit for bit.)
pub fn euclidean_norm(w: &[f64]) -> f64 {
    let n = w.iter().map(|x| x * x).sum::<f64>().sqrt();
    if !n.is_infinite() {
        return n;
    }
    let m = w.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    m * w.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

/// Scale `w` back onto the ball ‖w‖₂ ≤ `max` if it left it (Lavretsky & Wise §11.4).
/// Returns the norm before the projection.
pub fn project_ball(w: &mut [f64], max: f64) -> f64 {
    let n = euclidean_norm(w);
    if n > max && n > 0.0 {
        let k = max / n;
        w.iter_mut().for_each(|x| *x *= k);
    }
    n
}

/// Thrust-vector tilt limit: Uz is clamped to ≥ 0 (docs/model.md#virtual-control) and kept;
/// the horizontal part (Ux, Uy) is scaled down to at most Uz·tan θ_max, so the
/// thrust vector leans at most θ_max from the vertical. Returns the limited
/// vector and whether a limit acted.
pub fn tilt_limited_vector(u: [f64; 3], tilt_max: f64) -> ([f64; 3], bool) {
    let [ux, uy, uz_req] = u;
    let uz = uz_req.max(0.0);
    let mut limited = uz != uz_req;
    let h = (ux * ux + uy * uy).sqrt();
    let h_max = uz * tilt_max.tan();
    let k = if h > h_max {
        limited = true;
        if h > 0.0 {
            h_max / h
        } else {
            0.0
        }
    } else {
        1.0
    };
    ([k * ux, k * uy, uz], limited)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projections() {
        assert_eq!(project_interval(-1.0, 0.0, 2.0), 0.0);
        assert_eq!(project_interval(3.0, 0.0, 2.0), 2.0);
        assert_eq!(project_interval(1.5, 0.0, 2.0), 1.5);
        assert_eq!(project_interval(f64::INFINITY, 0.0, 2.0), 2.0);
        assert!(project_interval(f64::NAN, 0.0, 2.0).is_nan());
        let mut w = [f64::NAN, 1.0];
        project_ball(&mut w, 1.0);
        assert!(
            w[0].is_nan(),
            "the ball projection leaves a diverged weight NaN too"
        );
        let mut w = [3.0, 4.0];
        assert_eq!(project_ball(&mut w, 1.0), 5.0);
        assert!((w[0] - 0.6).abs() < 1e-12 && (w[1] - 0.8).abs() < 1e-12);
        let mut w = [0.3, 0.4];
        project_ball(&mut w, 1.0);
        assert_eq!(w, [0.3, 0.4]);
        assert_eq!(sigma_leak(1.0, 0.5, 2.0), 0.0);
    }

    #[test]
    fn switching_sigma_leaks_only_above_its_threshold() {
        // no threshold: the fixed σ, whatever θ
        assert_eq!(switching_sigma(0.5, 0.0, 0.0), 0.5);
        // none at or below m0, σ0 from 2 m0, continuous in between
        assert_eq!(switching_sigma(0.5, 0.9, 1.0), 0.0);
        assert_eq!(switching_sigma(0.5, 1.0, 1.0), 0.0);
        assert_eq!(switching_sigma(0.5, 1.5, 1.0), 0.25);
        assert_eq!(switching_sigma(0.5, 2.0, 1.0), 0.5);
        assert_eq!(switching_sigma(0.5, 7.0, 1.0), 0.5);
        // a diverged estimate stays diverged, as under the projections
        assert!(switching_sigma(0.5, f64::NAN, 1.0).is_nan());
    }

    #[test]
    fn tilt_limit_keeps_vertical_force() {
        let (u, lim) = tilt_limited_vector([10.0, 0.0, 4.0], 0.5);
        assert!(lim);
        assert_eq!(u[2], 4.0);
        assert!((u[0] - 4.0 * 0.5f64.tan()).abs() < 1e-12);
        let (u, lim) = tilt_limited_vector([0.1, 0.2, 4.0], 0.5);
        assert!(!lim);
        assert_eq!(u, [0.1, 0.2, 4.0]);
        let (u, lim) = tilt_limited_vector([1.0, 1.0, -2.0], 0.5);
        assert!(lim);
        assert_eq!(u, [0.0, 0.0, 0.0]);
    }
}
