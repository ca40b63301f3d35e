//! Continuous Lyapunov equation AᵀP + PA = −Q (seed 001 eq. 35, docs/model.md#seed-001-controllers), solved
//! with nalgebra through the Kronecker form (I ⊗ Aᵀ + Aᵀ ⊗ I) vec P = −vec Q.
//! Meant for the small matrices of the controllers (n <= 16).

use nalgebra::{DMatrix, DVector};

/// Solve AᵀP + PA = −Q for P; `None` if the operator is singular (A has
/// eigenvalues λi + λj = 0). The result is symmetrised.
pub fn solve_lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    assert!(a.is_square() && q.shape() == (n, n));
    let at = a.transpose();
    let eye = DMatrix::<f64>::identity(n, n);
    // vec(AᵀP) = (I ⊗ Aᵀ) vec P, vec(PA) = (Aᵀ ⊗ I) vec P (column-major vec)
    let op = eye.kronecker(&at) + at.kronecker(&eye);
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let x = op.lu().solve(&rhs)?;
    let p = DMatrix::from_column_slice(n, n, x.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

/// Companion matrix of the error dynamics ë = −k1 e − k2 ė written for the state
/// [e, ė] (seed 001 eq. 24): A = [[0, 1], [−k1, −k2]].
pub fn companion2(k1: f64, k2: f64) -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k1, -k2])
}

/// Residual ‖AᵀP + PA + Q‖_F.
pub fn lyapunov_residual(a: &DMatrix<f64>, p: &DMatrix<f64>, q: &DMatrix<f64>) -> f64 {
    (a.transpose() * p + p * a + q).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solution_satisfies_the_equation() {
        let a = companion2(400.0, 40.0);
        let q = DMatrix::<f64>::identity(2, 2);
        let p = solve_lyapunov(&a, &q).unwrap();
        assert!(lyapunov_residual(&a, &p, &q) < 1e-10);
        // positive definite for a Hurwitz A
        let ev = p.clone().symmetric_eigen().eigenvalues;
        assert!(ev.iter().all(|&l| l > 0.0));
        // closed form for the companion matrix: P12 = q11/(2 k1)
        assert!((p[(0, 1)] - 1.0 / 800.0).abs() < 1e-12);
    }

    #[test]
    fn random_stable_4x4() {
        let a = DMatrix::from_row_slice(
            4,
            4,
            &[
                -2.0, 1.0, 0.0, 0.3, 0.0, -1.0, 0.5, 0.0, 0.2, 0.0, -3.0, 1.0, 0.0, -0.4, 0.0, -0.5,
            ],
        );
        let q = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 2.0, 3.0, 4.0]));
        let p = solve_lyapunov(&a, &q).unwrap();
        assert!(lyapunov_residual(&a, &p, &q) < 1e-10 * p.norm());
    }
}
