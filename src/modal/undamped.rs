//! Undamped modes `K phi = omega^2 M phi` (eq. 15 without flow), the start of the gyroscopic
//! solve and the source of the mode list. f64 only: dense LLT and self-adjoint EVD from faer.

use super::ModalError;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, Par, Side};
use nalgebra::DMatrix;

/// Undamped eigenpairs, ascending.
#[derive(Clone, Debug)]
pub struct UndampedModes {
    /// Circular frequencies `omega_j` (rad/s), ascending.
    pub omegas: Vec<f64>,
    /// Mode shapes in DOF coordinates, one column each, normalized `phi^T M phi = 1` (eq. 16).
    pub shapes: DMatrix<f64>,
}

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// Solve `K phi = omega^2 M phi` through `M = L L^T` and the symmetric `L^-1 K L^-T`.
pub fn undamped_modes(
    mass: &DMatrix<f64>,
    stiffness: &DMatrix<f64>,
) -> Result<UndampedModes, ModalError> {
    let n = mass.nrows();
    let llt = to_faer(mass)
        .llt(Side::Lower)
        .map_err(|_| ModalError::MassNotPositiveDefinite)?;
    let l = llt.L();
    // X = L^-1 K, then S = L^-1 X^T = L^-1 K L^-T (K symmetric).
    let mut x = to_faer(stiffness);
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut s = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, s.as_mut(), Par::Seq);
    let evd = s
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ModalError::EigenSolverFailed)?;
    let mut y = evd.U().to_owned();
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let eigenvalues = evd.S();
    let mut omegas = Vec::with_capacity(n);
    for j in 0..n {
        let lambda = eigenvalues[j];
        if lambda <= 0.0 || !lambda.is_finite() {
            return Err(ModalError::StiffnessNotPositiveDefinite);
        }
        omegas.push(lambda.sqrt());
    }
    Ok(UndampedModes {
        omegas,
        shapes: DMatrix::from_fn(n, n, |i, j| y[(i, j)]),
    })
}
