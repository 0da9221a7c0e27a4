//! Undamped modes `K phi = omega^2 M phi` (eq. 15 without flow) from the dense reduced matrices:
//! the dense solver, taken wherever the chain solver ([`super::lanczos`]) cannot confirm its
//! modes, and by the dense oracle of the tests. f64 only: dense LLT, QR and EVD from faer.
//!
//! The problem is solved in its inverted form `S y = omega^-2 y`, `S = L^-1 M L^-T`, `K = L L^T`:
//! the lowest modes are then the largest eigenvalues and keep full relative accuracy, whereas
//! `M^-1 K` loses them to the stiff, light torsion and tangent coordinates of fine meshes.
//! Only the lowest few modes are wanted, so they come from subspace iteration with
//! Rayleigh-Ritz on a block of `max(2p, p + 8)` vectors (each step one application of `S`:
//! two triangular solves and a product with `M`); small problems (under 8 blocks), or a block
//! that does not converge, use the full dense EVD of `S`.

use super::ModalError;
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::{Mat, MatRef, Par, Side};
use nalgebra::DMatrix;

/// Undamped eigenpairs, ascending in frequency.
#[derive(Clone, Debug)]
pub struct UndampedModes {
    /// Circular frequencies `omega_j` (rad/s), ascending.
    pub omegas: Vec<f64>,
    /// Mode shapes in DOF coordinates, one column each, normalized `phi^T M phi = 1` (eq. 16).
    pub shapes: DMatrix<f64>,
}

/// Largest number of subspace iterations before the dense EVD takes over.
const MAX_SUBSPACE_ITERATIONS: usize = 300;
/// Relative Ritz residual `|S x_j - mu_j x_j| / max(mu_j, 1e-3 mu_1)` at which a wanted mode has
/// converged. Relative to the mode's own `mu_j`, not to the largest: a higher mode's shape error
/// (residual over gap) enters its frequency's derivative `phi^T (dK - omega^2 dM) phi / (2 omega)`
/// to first order, and measured against `mu_1` the sixth mode of a spatial tube kept 1e-10 of it.
/// Below `1e-3 mu_1` the residual's rounding floor, a few `eps mu_1`, takes over.
const RESIDUAL_TOLERANCE: f64 = 1e-12;

fn to_faer(m: &DMatrix<f64>) -> Mat<f64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

/// `S X = L^-1 M L^-T X`.
fn apply(l: MatRef<'_, f64>, mass: &Mat<f64>, x: &Mat<f64>) -> Mat<f64> {
    let mut y = x.clone();
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let mut z = mass * &y;
    solve_lower_triangular_in_place(l, z.as_mut(), Par::Seq);
    z
}

/// Eigenvalues, largest first, and their eigenvectors as columns.
type Eigenpairs = (Vec<f64>, Mat<f64>);

/// Eigenpairs of the symmetric `h`, largest first.
fn descending_eigen(h: &Mat<f64>) -> Result<Eigenpairs, ModalError> {
    let evd = h.self_adjoint_eigen(Side::Lower).map_err(|_| ModalError::EigenSolverFailed)?;
    let n = h.nrows();
    let values = (0..n).map(|j| evd.S()[n - 1 - j]).collect();
    Ok((values, Mat::from_fn(n, n, |i, j| evd.U()[(i, n - 1 - j)])))
}

/// The `count` largest eigenpairs of `S` by subspace iteration, or `None` if it does not converge.
fn subspace_iteration(
    l: MatRef<'_, f64>,
    mass: &Mat<f64>,
    count: usize,
    block: usize,
) -> Result<Option<Eigenpairs>, ModalError> {
    let n = mass.nrows();
    // A fixed, well-spread start (a linear congruential sequence), so that results repeat.
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let start = Mat::<f64>::from_fn(n, block, |_, _| {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    });
    let mut q = apply(l, mass, &start).qr().compute_thin_Q();
    for _ in 0..MAX_SUBSPACE_ITERATIONS {
        let w = apply(l, mass, &q);
        let mut h = q.transpose() * &w;
        h = Mat::from_fn(block, block, |i, j| 0.5 * (h[(i, j)] + h[(j, i)]));
        let (mu, z) = descending_eigen(&h)?;
        let (x, sx) = (&q * &z, &w * &z);
        let converged = (0..count).all(|j| {
            let residual = (0..n).map(|i| (sx[(i, j)] - mu[j] * x[(i, j)]).powi(2)).sum::<f64>().sqrt();
            residual <= RESIDUAL_TOLERANCE * mu[j].max(1e-3 * mu[0])
        });
        if converged {
            return Ok(Some((mu, x)));
        }
        q = sx.qr().compute_thin_Q();
    }
    Ok(None)
}

/// The `count` lowest modes of `K phi = omega^2 M phi` (all of them if `count` is larger).
pub fn undamped_modes(
    mass: &DMatrix<f64>,
    stiffness: &DMatrix<f64>,
    count: usize,
) -> Result<UndampedModes, ModalError> {
    let n = mass.nrows();
    let count = count.min(n);
    let llt = to_faer(stiffness).llt(Side::Lower).map_err(|_| ModalError::StiffnessNotPositiveDefinite)?;
    let l = llt.L();
    let mass = to_faer(mass);
    let block = (2 * count).max(count + 8);
    // Below about 8 blocks the dense EVD is as fast (measured on the U-tube meshes).
    let iterated = if 8 * block <= n { subspace_iteration(l, &mass, count, block)? } else { None };
    let (mu, mut y) = match iterated {
        Some(pair) => pair,
        None => {
            // S = L^-1 (L^-1 M)^T = L^-1 M L^-T, dense.
            let mut x = mass.clone();
            solve_lower_triangular_in_place(l, x.as_mut(), Par::Seq);
            let mut s = x.transpose().to_owned();
            solve_lower_triangular_in_place(l, s.as_mut(), Par::Seq);
            descending_eigen(&s)?
        }
    };
    solve_upper_triangular_in_place(l.transpose(), y.as_mut(), Par::Seq);
    let mut omegas = Vec::with_capacity(count);
    let mut shapes = DMatrix::zeros(n, count);
    for j in 0..count {
        if mu[j] <= 0.0 || !mu[j].is_finite() {
            return Err(ModalError::MassNotPositiveDefinite);
        }
        // y^T y = 1 gave phi^T K phi = 1, so phi^T M phi = omega^-2: rescale to eq. (16).
        let omega = mu[j].sqrt().recip();
        omegas.push(omega);
        for i in 0..n {
            shapes[(i, j)] = y[(i, j)] * omega;
        }
    }
    Ok(UndampedModes { omegas, shapes })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A well-spread SPD matrix `A^T A + n I` from a deterministic sequence.
    fn spd(n: usize, salt: usize) -> DMatrix<f64> {
        let a = DMatrix::from_fn(n, n, |i, j| (((i * 31 + j * 17 + salt) % 23) as f64 - 11.0) / 11.0);
        a.transpose() * &a + DMatrix::identity(n, n) * (n as f64)
    }

    #[test]
    fn subspace_iteration_finds_the_lowest_modes_of_the_dense_problem() {
        let n = 160; // above 8 blocks of 16: the subspace path
        let (m, k) = (spd(n, 3), spd(n, 7) * 1e4);
        let modes = undamped_modes(&m, &k, 7).expect("modes");
        // Independent reference: nalgebra, K^-1/2-free form M^-1/2 K M^-1/2.
        let l = m.clone().cholesky().expect("spd").l();
        let l_inv = l.clone().try_inverse().expect("invertible");
        let mut reference: Vec<f64> =
            (&l_inv * &k * l_inv.transpose()).symmetric_eigen().eigenvalues.iter().map(|x| x.sqrt()).collect();
        reference.sort_by(f64::total_cmp);
        for (j, expected) in reference.iter().enumerate().take(7) {
            assert!((modes.omegas[j] - expected).abs() < 1e-10 * expected, "mode {j}");
            let phi = modes.shapes.column(j);
            assert!(((phi.transpose() * &m * phi)[0] - 1.0).abs() < 1e-10, "eq. (16) normalization");
            let residual = &k * phi - &m * phi * modes.omegas[j].powi(2);
            assert!(residual.norm() < 1e-8 * (&k * phi).norm(), "mode {j} residual");
        }
    }
}
