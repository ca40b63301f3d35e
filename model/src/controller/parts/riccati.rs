//! Continuous algebraic Riccati equation AᵀP + PA − PBR⁻¹BᵀP + Q = 0 (for the LQR
//! baseline of seed 002), solved in code: the matrix sign function of the
//! Hamiltonian gives the stabilising solution, and Newton–Kleinman steps (each a
//! Lyapunov solve) polish it.

use nalgebra::DMatrix;

use super::lyapunov::solve_lyapunov;

/// Residual ‖AᵀP + PA − PBR⁻¹BᵀP + Q‖_F.
pub fn care_residual(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let rinv = r.clone().try_inverse().expect("R invertible");
    (a.transpose() * p + p * a - p * b * rinv * b.transpose() * p + q).norm()
}

/// Stabilising solution P of the CARE; `None` if an iteration fails.
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let rinv = r.clone().try_inverse()?;
    let g = b * &rinv * b.transpose();
    // Hamiltonian H = [[A, −G], [−Q, −Aᵀ]]
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    // sign(H) by the scaled Newton iteration Z <- (cZ + (cZ)⁻¹)/2
    let mut z = h;
    for _ in 0..100 {
        let det = z.determinant().abs();
        let c = if det.is_finite() && det > 0.0 {
            det.powf(-1.0 / (2 * n) as f64)
        } else {
            1.0
        };
        let zi = z.clone().try_inverse()?;
        let next = (&z * c + zi / c) * 0.5;
        let diff = (&next - &z).norm();
        z = next;
        if diff <= 1e-13 * z.norm() {
            break;
        }
    }
    // stable subspace [I; P]: [W12; W22 + I] P = −[W11 + I; W21]
    let eye = DMatrix::<f64>::identity(n, n);
    let mut m = DMatrix::<f64>::zeros(2 * n, n);
    m.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    m.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + &eye));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + &eye)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let mut p = m.svd(true, true).solve(&rhs, 1e-14).ok()?;
    p = (&p + p.transpose()) * 0.5;
    // Newton–Kleinman refinement: (A − BK)ᵀP + P(A − BK) = −(Q + KᵀRK), K = R⁻¹BᵀP
    for _ in 0..3 {
        let k = &rinv * b.transpose() * &p;
        let ac = a - b * &k;
        let qk = q + k.transpose() * r * &k;
        let next = solve_lyapunov(&ac, &qk)?;
        if care_residual(a, b, q, r, &next) > care_residual(a, b, q, r, &p) {
            break;
        }
        p = next;
    }
    if p.iter().all(|v| v.is_finite()) {
        Some(p)
    } else {
        None
    }
}

/// LQR gain K = R⁻¹BᵀP.
pub fn lqr_gain(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let p = solve_care(a, b, q, r)?;
    let k = r.clone().try_inverse()? * b.transpose() * &p;
    Some((k, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_integrator_closed_form() {
        // ẍ = u, Q = I, R = 1: P = [[√3, 1], [1, √3]], K = [1, √3]
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let q = DMatrix::<f64>::identity(2, 2);
        let r = DMatrix::from_element(1, 1, 1.0);
        let (k, p) = lqr_gain(&a, &b, &q, &r).unwrap();
        let s3 = 3f64.sqrt();
        assert!((p[(0, 0)] - s3).abs() < 1e-10 && (p[(0, 1)] - 1.0).abs() < 1e-10);
        assert!((k[(0, 0)] - 1.0).abs() < 1e-10 && (k[(0, 1)] - s3).abs() < 1e-10);
        assert!(care_residual(&a, &b, &q, &r, &p) < 1e-10);
    }
}
