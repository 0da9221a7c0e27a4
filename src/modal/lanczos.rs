//! The lowest undamped modes `K phi = omega^2 M phi` (eq. 15 without flow) from the chain
//! operators, without dense matrices: Lanczos on `K^-1 M`, self-adjoint in the
//! `M`-inner product, with full reorthogonalization and Rayleigh-Ritz.
//!
//! Each step applies `K^-1 M` to one basis vector (an O(n) sweep product with `M` and the O(n)
//! solve of [`crate::assembly::chain`]) and orthogonalizes the image against the whole basis
//! (classical Gram-Schmidt, twice) in the `M`-inner product; the coefficients are the projected
//! matrix `X^T M K^-1 M X`, whose eigenvalues `theta = omega^-2` converge from the largest, the
//! lowest modes, first. The frequencies are then taken from the Rayleigh quotients
//! `phi^T K phi / phi^T M phi` of the Ritz vectors.
//!
//! From one start vector Lanczos finds one member of a repeated frequency (a straight tube bends
//! alike in two planes), and in general nothing proves that no mode was missed, so the caller
//! confirms the modes by Sturm counts ([`lowest_confirmed`], and the count of the drive shift in
//! [`crate::analysis`]): exactly as many eigenvalues must lie below a shift as modes were found.
//! If a count disagrees, or the iteration does not converge, the caller falls back to the dense
//! solver of [`super::undamped`].

use super::undamped::UndampedModes;
use super::ModalError;
use crate::assembly::ChainSystem;
use nalgebra::{DMatrix, DVector};

/// Relative residual `|K^-1 M phi - theta phi|_M / theta_1` at which a Ritz pair has converged:
/// the Rayleigh quotients, quadratic in it, are then exact to rounding; the shapes, linear in it,
/// are good to about 1e-10, enough for the mode labels and as the start of the drive iteration,
/// which refines its own shape to full accuracy.
const RESIDUAL_TOLERANCE: f64 = 1e-10;
/// The error estimate of a Ritz shape, `|r_j| / gap_j` (its residual over the distance of its
/// `theta` to the nearest other Ritz value, `M`-norm), at which it is good for the rate of its
/// frequency, `phi^T (dK - omega^2 dM) phi / (2 omega)`, which carries a shape's error to first
/// order, amplified by the size of `dK - omega^2 dM` over the rate (at an estimate of 1e-12 a
/// random tube's highest listed rate was 2.4e-7 off). The estimate is that of exact arithmetic,
/// so this is below rounding: the shapes then agree with [`sharpened`]'s to 1e-13..2e-12 (the
/// U-tube at 16 and 1024 elements, the spatial tube), where the highest listed shape at the
/// frequencies' tolerance is 2e-10..3e-8 off. The low modes get there with the frequencies; the
/// highest listed takes a few more steps.
const SHAPE_TOLERANCE: f64 = 1e-15;
/// At most this many steps are taken beyond [`RESIDUAL_TOLERANCE`] for [`Accuracy::Shapes`].
const SHAPE_STEPS: usize = 12;

/// Lanczos steps between two Rayleigh-Ritz checks of the shapes after `m` steps on `n` DOFs.
/// A check (the eigen decomposition of the `m x m` projected matrix, about `m^3`) costs about
/// `c = m^2 / n` steps (a step orthogonalizes against the basis, about `n m`), and checking
/// every `k` steps over the about `SHAPE_STEPS / 2` steps the shapes take wastes `(k - 1) / 2`
/// steps on average while it saves `c` per skipped check: `k = sqrt(SHAPE_STEPS c)` balances
/// the two (one step on long chains, where the steps cost more; several on short ones, where
/// the checks do).
fn shape_check_interval(m: usize, n: usize) -> usize {
    let checks_per_step = (m * m) as f64 / n as f64;
    ((SHAPE_STEPS as f64 * checks_per_step).sqrt().round() as usize).clamp(1, SHAPE_STEPS)
}
/// Relative size below which an orthogonalized image is dropped (the Krylov space is exhausted).
const DEFLATION_TOLERANCE: f64 = 1e-10;
/// The first Rayleigh-Ritz check of convergence comes after `(1 + starts) count + FIRST_CHECK`
/// steps, then one after every step until the frequencies converge (then every
/// [`shape_check_interval`] steps while the shapes do): about where the lowest `count` modes of
/// the U-tube converge (7 steps for 1 mode, 17 for 6), since a Rayleigh-Ritz step costs about
/// three Lanczos steps.
const FIRST_CHECK: usize = 5;

/// The `M`-orthonormal Krylov basis, `y_i = M x_i`, and the columns of the projected matrix.
struct Krylov<'a> {
    system: &'a ChainSystem<'a, f64>,
    x: Vec<DVector<f64>>,
    y: Vec<DVector<f64>>,
    /// Column `j`: the coefficients of `K^-1 M x_j` on the basis (the projected matrix).
    columns: Vec<Vec<f64>>,
}

impl Krylov<'_> {
    /// Orthogonalize `w` against the basis (twice) and append it unless it vanishes; the
    /// coefficients and, if appended, its norm.
    fn extend(&mut self, mut w: DVector<f64>) -> Vec<f64> {
        let size = w.norm();
        let mut coefficients = vec![0.0; self.x.len()];
        for _ in 0..2 {
            for (i, (x, y)) in self.x.iter().zip(&self.y).enumerate() {
                let c = y.dot(&w);
                w.axpy(-c, x, 1.0);
                coefficients[i] += c;
            }
        }
        if w.norm() > DEFLATION_TOLERANCE * size {
            let mw = self.system.mass_times(&w);
            let norm = w.dot(&mw).sqrt();
            self.x.push(w / norm);
            self.y.push(mw / norm);
            coefficients.push(norm);
        }
        coefficients
    }

    /// Eigenpairs of the projected matrix of the first `m` basis vectors, largest first, with
    /// the `M`-norm of each Ritz pair's residual.
    fn rayleigh_ritz(&self, m: usize) -> (Vec<f64>, DMatrix<f64>, Vec<f64>) {
        let entry = |r: usize, c: usize| self.columns[c].get(r).copied().unwrap_or(0.0);
        let t = DMatrix::from_fn(m, m, |r, c| 0.5 * (entry(r, c) + entry(c, r)));
        let eigen = t.symmetric_eigen();
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let theta = order.iter().map(|&i| eigen.eigenvalues[i]).collect();
        let s = DMatrix::from_fn(m, m, |r, c| eigen.eigenvectors[(r, order[c])]);
        // K^-1 M X_m s - theta X_m s lies on the basis vectors beyond m.
        let residuals = (0..m)
            .map(|c| {
                (m..self.x.len())
                    .map(|r| (0..m).map(|j| entry(r, j) * s[(j, c)]).sum::<f64>().powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        (theta, s, residuals)
    }
}

/// How far [`lanczos_modes`] iterates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Accuracy {
    /// To a residual of 1e-10 of the lowest mode's (`RESIDUAL_TOLERANCE`): the frequencies
    /// exact to rounding, the shapes to about 1e-10.
    Frequencies,
    /// On, for at most 12 more steps (`SHAPE_STEPS`), until every shape's error estimate is
    /// below 1e-15 (`SHAPE_TOLERANCE`): shapes for the rates of the frequencies (a few more
    /// steps on the same factor, where [`sharpened`] takes a factor per mode).
    Shapes,
}

/// The result of [`lanczos_modes`].
pub struct RitzModes {
    /// The modes, `phi^T M phi = 1` (eq. 16).
    pub modes: UndampedModes,
    /// The next Ritz eigenvalue `omega^2` (infinite when the Krylov space is the whole space).
    pub next: f64,
    /// Per mode, whether its shape is within the shape tolerance (so that [`sharpened`] has
    /// nothing to add).
    pub shapes_converged: Vec<bool>,
}

/// Converged Ritz modes for the `count` lowest frequencies to `accuracy`, or `None` if the
/// iteration does not converge. The modes are not yet confirmed to be the lowest: see
/// [`lowest_confirmed`].
///
/// `starts` start vectors make it a block Lanczos iteration: one start vector sees only one
/// member of each repeated frequency (the two bending planes of a straight tube), `starts` of
/// them see up to `starts` members; the projected matrix is then banded instead of tridiagonal,
/// which the Rayleigh-Ritz step takes as it is.
pub fn lanczos_modes(
    system: &ChainSystem<'_, f64>,
    count: usize,
    starts: usize,
    accuracy: Accuracy,
) -> Result<Option<RitzModes>, ModalError> {
    let n = system.dofs();
    let count = count.min(n);
    let stiffness = system.shifted(0.0).ok_or(ModalError::StiffnessNotPositiveDefinite)?;
    if stiffness.eigenvalues_below() > 0 {
        return Err(ModalError::StiffnessNotPositiveDefinite);
    }
    let mut krylov = Krylov { system, x: Vec::new(), y: Vec::new(), columns: Vec::new() };
    // Fixed, well-spread starts (a linear congruential sequence), so that results repeat.
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    for _ in 0..starts.clamp(1, n) {
        krylov.extend(DVector::from_fn(n, |_, _| {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        }));
    }
    let mut m = 0;
    // The step at which the frequencies converged, while the shapes go on, and the step of
    // the next check of the shapes.
    let (mut frequencies_at, mut next_check) = (None, 0);
    while m < krylov.x.len() {
        let image = stiffness.solve(&krylov.y[m]);
        let column = krylov.extend(image);
        krylov.columns.push(column);
        m += 1;
        let exhausted = m == krylov.x.len();
        if !exhausted && m < ((1 + starts) * count + FIRST_CHECK).max(next_check) {
            continue;
        }
        let (theta, s, residuals) = krylov.rayleigh_ritz(m);
        if theta.len() < count {
            // The Krylov space closed before it held `count` modes (the start vector lies in a
            // smaller invariant subspace, or the operators lost all precision): not converged.
            return Ok(None);
        }
        if theta[..count].iter().any(|&t| t <= 0.0 || !t.is_finite()) {
            return Err(ModalError::MassNotPositiveDefinite);
        }
        if frequencies_at.is_none() && residuals[..count].iter().any(|&r| r > RESIDUAL_TOLERANCE * theta[0]) {
            continue;
        }
        let first = *frequencies_at.get_or_insert(m);
        // The distance of theta_j to its neighbours among the Ritz values (sorted).
        let gap = |j: usize| {
            (j.saturating_sub(1)..(j + 2).min(theta.len()))
                .filter(|&k| k != j)
                .map(|k| (theta[j] - theta[k]).abs())
                .fold(f64::INFINITY, f64::min)
        };
        let shapes_converged: Vec<bool> =
            (0..count).map(|j| exhausted || residuals[j] <= SHAPE_TOLERANCE * gap(j)).collect();
        if accuracy == Accuracy::Shapes && shapes_converged.contains(&false) && m < first + SHAPE_STEPS {
            next_check = (m + shape_check_interval(m, n)).min(first + SHAPE_STEPS);
            continue;
        }
        // The Ritz vectors X_m s and their images M X_m s = Y_m s, column by column.
        let combine = |basis: &[DVector<f64>], c: usize| {
            let mut out = DVector::zeros(n);
            for (j, b) in basis[..m].iter().enumerate() {
                out.axpy(s[(j, c)], b, 1.0);
            }
            out
        };
        // The basis is M-orthonormal and s orthonormal, so phi^T M phi = 1 (eq. 16).
        let shapes = DMatrix::from_columns(&(0..count).map(|c| combine(&krylov.x, c)).collect::<Vec<_>>());
        // The frequencies from the Rayleigh quotients phi^T K phi / phi^T M phi, exact to
        // rounding: theta itself carries the rounding of the K^-1 solves, up to 1e-10 on small
        // stiff tubes.
        let omegas = (0..count)
            .map(|c| {
                let phi = shapes.column(c).into_owned();
                (phi.dot(&system.stiffness_times(&phi)) / phi.dot(&combine(&krylov.y, c))).sqrt()
            })
            .collect();
        let next = match theta.get(count) {
            _ if m == n => f64::INFINITY,
            Some(&t) if t > 0.0 => t.recip(),
            _ => return Ok(None),
        };
        return Ok(Some(RitzModes { modes: UndampedModes { omegas, shapes }, next, shapes_converged }));
    }
    Ok(None)
}

/// Whether the modes are the lowest ones: a Sturm count finds exactly as many eigenvalues below
/// a shift between the last mode and `next`, the next Ritz eigenvalue `omega^2`.
pub fn lowest_confirmed(system: &ChainSystem<'_, f64>, modes: &UndampedModes, next: f64) -> bool {
    let count = modes.omegas.len();
    let last = modes.omegas[count - 1].powi(2);
    if next == f64::INFINITY {
        return true;
    }
    if next - last <= 1e-8 * last {
        return false;
    }
    let shift = last + 0.25 * (next - last);
    system.shifted(shift).is_some_and(|solver| solver.eigenvalues_below() == count)
}

/// The modes with their shapes sharpened to full precision by two steps of inverse iteration
/// (all but those marked in `exact`, which are kept as they are),
/// `x <- (K - sigma M)^-1 M x` at `sigma = omega_j^2 (1 - 1e-9)` (O(n) each, on the chain),
/// and their frequencies from the Rayleigh quotients. At [`Accuracy::Frequencies`] Lanczos
/// stops at a residual relative to the lowest mode, which leaves a higher mode's shape wrong by
/// about `1e-10 (omega_j / omega_1)^2` over its gap; the rate of `omega_j`,
/// `phi^T (dK - omega^2 dM) phi / (2 omega)`, carries that error to first order. Two steps
/// reduce it by `(1e-9 / gap)^2`. A mode whose shift meets a singular pivot keeps its Lanczos
/// shape.
pub fn sharpened(system: &ChainSystem<'_, f64>, modes: &UndampedModes, exact: &[bool]) -> UndampedModes {
    let mut out = modes.clone();
    for (j, omega) in modes.omegas.iter().enumerate().filter(|(j, _)| !exact.get(*j).copied().unwrap_or(false)) {
        let Some(solver) = system.shifted(omega * omega * (1.0 - 1e-9)) else {
            continue;
        };
        let phi = modes.shapes.column(j).into_owned();
        let mut x = phi.clone();
        for _ in 0..2 {
            x = solver.solve(&system.mass_times(&x));
            x /= x.amax();
        }
        let m_x = system.mass_times(&x);
        let x_m_x = x.dot(&m_x);
        out.omegas[j] = (x.dot(&system.stiffness_times(&x)) / x_m_x).sqrt();
        x /= x_m_x.sqrt() * m_x.dot(&phi).signum();
        out.shapes.set_column(j, &x);
    }
    out
}
