//! Undamped modes `K phi = omega^2 M phi` (eq. 15 without flow), the start of the gyroscopic
//! solve and the source of the mode list. f64 only: dense LLT and self-adjoint EVD from faer.
//!
//! The problem is solved in its inverted form `L^-1 M L^-T y = omega^-2 y` with `K = L L^T`:
//! the lowest modes are then the largest eigenvalues and keep full relative accuracy, whereas
//! `M^-1 K` loses them to the stiff, light torsion and tangent coordinates of fine meshes.

use super::ModalError;
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::{Mat, Par, Side};
use nalgebra::DMatrix;

/// Undamped eigenpairs, ascending in frequency.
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

/// The `count` lowest modes of `K phi = omega^2 M phi` (all of them if `count` is larger).
pub fn undamped_modes(
    mass: &DMatrix<f64>,
    stiffness: &DMatrix<f64>,
    count: usize,
) -> Result<UndampedModes, ModalError> {
    let n = mass.nrows();
    let llt = to_faer(stiffness).llt(Side::Lower).map_err(|_| ModalError::StiffnessNotPositiveDefinite)?;
    let l = llt.L();
    // X = L^-1 M, then S = L^-1 X^T = L^-1 M L^-T (M symmetric).
    let mut x = to_faer(mass);
    solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
    let mut s = x.transpose().to_owned();
    solve_lower_triangular_in_place(l, s.as_mut(), Par::Seq);
    let evd = s.self_adjoint_eigen(Side::Lower).map_err(|_| ModalError::EigenSolverFailed)?;
    let (eigenvalues, vectors) = (evd.S(), evd.U());
    let count = count.min(n);
    // Ascending omega = descending omega^-2: the last columns first.
    let mut y = Mat::<f64>::from_fn(n, count, |i, j| vectors[(i, n - 1 - j)]);
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let mut omegas = Vec::with_capacity(count);
    let mut shapes = DMatrix::zeros(n, count);
    for j in 0..count {
        let inverse_square = eigenvalues[n - 1 - j];
        if inverse_square <= 0.0 || !inverse_square.is_finite() {
            return Err(ModalError::MassNotPositiveDefinite);
        }
        omegas.push(inverse_square.sqrt().recip());
        // y^T y = 1 gives phi^T K phi = 1, so phi^T M phi = omega^-2: rescale to eq. (16).
        let scale = inverse_square.sqrt().recip();
        for i in 0..n {
            shapes[(i, j)] = y[(i, j)] * scale;
        }
    }
    Ok(UndampedModes { omegas, shapes })
}
