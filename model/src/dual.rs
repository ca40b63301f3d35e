//! Forward-mode automatic differentiation (docs/fmu.md, "Model Exchange and
//! Jacobians"): the plant right-hand sides are written once over [`Scalar`].
//! With `f64` they are the functions RK4 integrates (the same operations in the
//! same order, so the same bits); with [`Dual`] they also carry the exact
//! directional derivative, and [`jacobian`] assembles the full Jacobian column
//! by column.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The arithmetic a plant right-hand side needs.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// A constant (zero derivative).
    fn c(v: f64) -> Self;
    /// The value part.
    fn re(self) -> f64;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn sin_cos(self) -> (Self, Self) {
        (self.sin(), self.cos())
    }
    fn tanh(self) -> Self;
    fn sqrt(self) -> Self;
    /// `max(self, 0)` (`f64::max` semantics: NaN gives 0).
    fn max0(self) -> Self;
    /// `clamp(self, lo, hi)`; the derivative is zero where the bound holds.
    fn clamp(self, lo: f64, hi: f64) -> Self;
}

impl Scalar for f64 {
    #[inline(always)]
    fn c(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max0(self) -> Self {
        self.max(0.0)
    }
    #[inline(always)]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        f64::clamp(self, lo, hi)
    }
}

/// A dual number `re + du·ε` with ε² = 0: `f(Dual(x, v))` is
/// `Dual(f(x), f'(x)·v)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    pub re: f64,
    pub du: f64,
}

impl Dual {
    pub const fn new(re: f64, du: f64) -> Self {
        Dual { re, du }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.re + o.re, self.du + o.du)
    }
}

impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.re - o.re, self.du - o.du)
    }
}

impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.re * o.re, self.du * o.re + self.re * o.du)
    }
}

impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self.re / o.re;
        Dual::new(q, (self.du - q * o.du) / o.re)
    }
}

impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual::new(-self.re, -self.du)
    }
}

impl Scalar for Dual {
    fn c(v: f64) -> Self {
        Dual::new(v, 0.0)
    }
    fn re(self) -> f64 {
        self.re
    }
    fn sin(self) -> Self {
        Dual::new(self.re.sin(), self.du * self.re.cos())
    }
    fn cos(self) -> Self {
        Dual::new(self.re.cos(), -self.du * self.re.sin())
    }
    fn tanh(self) -> Self {
        let t = self.re.tanh();
        Dual::new(t, self.du * (1.0 - t * t))
    }
    fn sqrt(self) -> Self {
        let s = self.re.sqrt();
        Dual::new(s, if s > 0.0 { self.du / (2.0 * s) } else { 0.0 })
    }
    fn max0(self) -> Self {
        if self.re > 0.0 {
            self
        } else {
            Dual::c(0.0)
        }
    }
    fn clamp(self, lo: f64, hi: f64) -> Self {
        if self.re < lo {
            Dual::c(lo)
        } else if self.re > hi {
            Dual::c(hi)
        } else {
            self
        }
    }
}

/// Jacobian of `f: R^n -> R^m` at `x` by forward mode: `n` evaluations with
/// the seed `e_j`. Row-major, `m` rows of `n`.
pub fn jacobian(x: &[f64], m: usize, f: impl Fn(&[Dual]) -> Vec<Dual>) -> Vec<Vec<f64>> {
    let n = x.len();
    let mut jac = vec![vec![0.0; n]; m];
    let mut xd: Vec<Dual> = x.iter().map(|&v| Dual::c(v)).collect();
    for j in 0..n {
        xd[j].du = 1.0;
        let y = f(&xd);
        for (i, row) in jac.iter_mut().enumerate() {
            row[j] = y[i].du;
        }
        xd[j].du = 0.0;
    }
    jac
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each rule against the analytic derivative.
    #[test]
    fn rules() {
        let x = Dual::new(0.7, 1.0);
        let y = (x * x + x.sin() * x.cos()) / (x.tanh() + Dual::c(2.0)) - x.sqrt();
        let f = |v: f64| (v * v + v.sin() * v.cos()) / (v.tanh() + 2.0) - v.sqrt();
        let h = 1e-6;
        let fd = (f(0.7 + h) - f(0.7 - h)) / (2.0 * h);
        assert_eq!(y.re, f(0.7));
        assert!((y.du - fd).abs() < 1e-8, "{} vs {fd}", y.du);
        assert_eq!(Dual::new(3.0, 1.0).clamp(0.0, 2.0), Dual::c(2.0));
        assert_eq!(Dual::new(-1.0, 1.0).max0(), Dual::c(0.0));
        let j = jacobian(&[1.0, 2.0], 2, |v| vec![v[0] * v[1], -v[1]]);
        assert_eq!(j, vec![vec![2.0, 1.0], vec![0.0, -1.0]]);
    }
}
