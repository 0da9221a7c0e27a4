//! The gyroscopic eigenpair of eqs. (15)-(16): `(s^2 M + s C + K) v = 0`, `v^T M v = 1`
//! (plain, unconjugated product), with `s = i omega`.
//!
//! Newton's method on the bordered equations, started from an undamped mode:
//! `[A(s), (2 s M + C) v; 2 (M v)^T, 0] [dv; ds] = -[A(s) v; v^T M v - 1]`, `A(s) = s^2 M + s C + K`.
//! It converges quadratically to the exact eigenpair for any flow that leaves the mode separated,
//! and it is generic over [`Real`]: run on dual numbers from a converged f64 pair, the dual parts
//! of the result are the exact derivatives of the eigenpair.

use super::ModalError;
use crate::assembly::ChainSystem;
use crate::scalar::Real;
use nalgebra::{Complex, ComplexField, DMatrix, DVector};

type C64 = Complex<f64>;

/// A solver of a complex system `A x = f`, `f` to `x`.
pub type ComplexSolver<'a> = Box<dyn Fn(&DVector<C64>) -> DVector<C64> + 'a>;

/// A complex eigenpair of the gyroscopic problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Eigenpair<T: Real> {
    /// Eigenvalue `s` (1/s); `s = i omega` for this conservative system.
    pub eigenvalue: Complex<T>,
    /// Eigenvector `v^(q)` in DOF coordinates, `v^T M v = 1`.
    pub vector: DVector<Complex<T>>,
}

/// Largest number of Newton iterations before giving up (near a nearly double root full Newton
/// can wander for 25 before it converges).
const MAX_ITERATIONS: usize = 50;
/// Relative step size below which the iteration has converged.
const STEP_TOLERANCE: f64 = 1e-13;
/// Relative step below which a step that no longer shrinks counts as converged (rounding noise).
const STALL_LEVEL: f64 = 1e-9;
/// Normwise backward error `||A(s) v|| / ((||K|| + |s| ||C|| + |s|^2 ||M||) ||v||)` (largest
/// moduli of the vectors; the matrices' infinity norms in [`refine`], their 2-norm estimates of
/// [`ReducedOperators::norms`] in [`full_newton`]) at which an iterate is an exact eigenpair of
/// matrices perturbed by about this
/// relative amount: when its steps stop shrinking there, they are rounding noise amplified by
/// the eigenvector's condition (a mode a few 1e-6 of the frequency away moves it by 1e-8 per
/// ulp of the matrices), and no iteration in f64 would do better.
const BACKWARD_TOLERANCE: f64 = 1e-13;

/// Largest relative step of the eigenvector that [`at_rounding_floor`] accepts: above the floors
/// seen (1e-8 on a 1 m tube of 32 elements whose two bending planes are 5e-6 apart, 1e-6 on a
/// nearly straight tube of 2000 elements whose planes are 1.4e-6 apart), and far below the steps
/// of an iteration still on its way (near a nearly double root, where the flow mixes two close
/// modes, full Newton's steps halve from order 1, or wander at 1e-2 and more, at a backward
/// error that on a fine mesh is already below [`BACKWARD_TOLERANCE`]: the norms of `K` grow as
/// the elements shorten).
const FLOOR_STEP: f64 = 1e-4;

/// Whether a Newton iteration has reached its rounding floor: a step below [`FLOOR_STEP`] that
/// no longer shrinks, from an iterate whose backward error is at most [`BACKWARD_TOLERANCE`].
fn at_rounding_floor(backward: f64, vector_step: f64, previous_step: f64) -> bool {
    backward <= BACKWARD_TOLERANCE && vector_step <= FLOOR_STEP && vector_step > 0.5 * previous_step
}

/// Convergence test of both full-Newton iterations: [`settled`] or [`at_rounding_floor`].
fn newton_settled(value_step: f64, vector_step: f64, previous_step: f64, backward: f64) -> bool {
    settled(value_step, vector_step, previous_step) || at_rounding_floor(backward, vector_step, previous_step)
}

/// The error of a full-Newton iteration that did not settle, at its last relative step.
fn full_newton_stopped(step: f64) -> ModalError {
    ModalError::NewtonDidNotConverge { iteration: "full Newton", iterations: MAX_ITERATIONS, step, nearest: None }
}

/// `|z|` of the value part.
fn modulus<T: Real>(z: &Complex<T>) -> f64 {
    z.re.re().hypot(z.im.re())
}

/// Convergence test of both iterations: relative steps at rounding level, or a small step that
/// no longer shrinks (the rounding floor of an ill-conditioned fine mesh).
fn settled(value_step: f64, vector_step: f64, previous_step: f64) -> bool {
    (value_step <= STEP_TOLERANCE && vector_step <= STEP_TOLERANCE)
        || (vector_step <= STALL_LEVEL && vector_step > 0.5 * previous_step)
}

fn complexify<T: Real>(m: &DMatrix<T>) -> DMatrix<Complex<T>> {
    m.map(|x| Complex::new(x, T::zero()))
}

/// The infinity norm (largest row sum of moduli) of the value part.
fn infinity_norm<T: Real>(m: &DMatrix<Complex<T>>) -> f64 {
    m.row_iter().map(|row| row.iter().map(modulus).sum::<f64>()).fold(0.0, f64::max)
}

/// The largest modulus of the value part.
pub(crate) fn largest<'a, T: Real>(x: impl Iterator<Item = &'a Complex<T>>) -> f64 {
    x.map(modulus).fold(0.0, f64::max)
}

/// Refine `guess` to the eigenpair of `(s^2 M + s C + K) v = 0` nearest to it.
///
/// Converged: relative steps at rounding level, or steps that stop shrinking, either below
/// `STALL_LEVEL` or at the rounding floor of an ill-conditioned eigenvector (a close partner
/// mode: steps below 1e-4 at a backward error of at most 1e-13).
pub fn refine<T: Real>(
    mass: &DMatrix<T>,
    damping: &DMatrix<T>,
    stiffness: &DMatrix<T>,
    guess: Eigenpair<T>,
) -> Result<Eigenpair<T>, ModalError> {
    let n = mass.nrows();
    let (m, c, k) = (complexify(mass), complexify(damping), complexify(stiffness));
    let two = Complex::new(T::c(2.0), T::zero());
    let [norm_m, norm_c, norm_k] = [&m, &c, &k].map(infinity_norm);
    let Eigenpair { eigenvalue: mut s, vector: mut v } = guess;
    let mut converged = false;
    let mut previous_step = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        let a = &m * (s * s) + &c * s + &k;
        let mv = &m * &v;
        let mut jac = DMatrix::<Complex<T>>::zeros(n + 1, n + 1);
        jac.view_mut((0, 0), (n, n)).copy_from(&a);
        let ds_column = &mv * (two * s) + &c * &v;
        jac.view_mut((0, n), (n, 1)).copy_from(&ds_column);
        jac.view_mut((n, 0), (1, n)).copy_from(&(mv.transpose() * two));
        let mut rhs = DVector::<Complex<T>>::zeros(n + 1);
        rhs.rows_mut(0, n).copy_from(&(-(&a * &v)));
        rhs[n] = Complex::new(T::one(), T::zero()) - v.dot(&mv);
        let scale = (norm_k + modulus(&s) * norm_c + modulus(&s).powi(2) * norm_m) * largest(v.iter());
        let backward = largest(rhs.rows(0, n).iter()) / scale.max(f64::MIN_POSITIVE);
        let step = jac.lu().solve(&rhs).ok_or(ModalError::SingularNewtonSystem)?;
        v += step.rows(0, n);
        s += step[n];
        if converged {
            // One extra step after the values converged settles derivative (dual) parts.
            return Ok(Eigenpair { eigenvalue: s, vector: v });
        }
        let vector_step = largest(step.rows(0, n).iter()) / largest(v.iter()).max(f64::MIN_POSITIVE);
        let value_step = modulus(&step[n]) / modulus(&s).max(f64::MIN_POSITIVE);
        converged = newton_settled(value_step, vector_step, previous_step, backward);
        previous_step = vector_step;
    }
    Err(full_newton_stopped(previous_step))
}

/// Largest number of simplified-Newton iterations of [`drive_eigenpair`].
const SIMPLIFIED_ITERATIONS: usize = 60;

/// Relative offset `delta` of the frozen Jacobian's shift `sigma = omega0^2 (1 + delta)` from the
/// undamped eigenvalue: it keeps `K - sigma M` regular, and the simplified Newton iteration
/// still contracts by about `delta omega0^2 / (omega_2^2 - omega0^2)` per step.
pub const DRIVE_SHIFT: f64 = 1e-6;

/// The shift `sigma = omega0^2 (1 + DRIVE_SHIFT)` at which [`drive_eigenpair`] wants
/// `K - sigma M` solved, for the undamped drive frequency `omega0`.
pub fn drive_shift(omega0: f64) -> f64 {
    omega0 * omega0 * (1.0 + DRIVE_SHIFT)
}

/// The products with the reduced matrices that the drive iteration needs (at the tube's flow).
pub trait ReducedOperators {
    /// `M^(q) x`.
    fn mass(&self, x: &DVector<f64>) -> DVector<f64>;
    /// `C^(q) x` at the mass flow.
    fn damping(&self, x: &DVector<f64>) -> DVector<f64>;
    /// `K^(q) x`.
    fn stiffness(&self, x: &DVector<f64>) -> DVector<f64>;
    /// A solver of `A(i w) x = f`, `A(i w) = K^(q) - w^2 M^(q) + i w C^(q)` (complex Hermitian),
    /// for the full-Newton fallback of [`drive_eigenpair`]; `None` if it is singular.
    fn gyroscopic_solver(&self, w: f64) -> Option<ComplexSolver<'_>>;

    /// Estimates of `||M^(q)||_2`, `||C^(q)||_2`, `||K^(q)||_2` of `dofs` DOFs, by
    /// [`NORM_ITERATIONS`] power iterations each (from below, within a factor of a few), for the
    /// backward error of [`full_newton`].
    fn norms(&self, dofs: usize) -> [f64; 3] {
        let start = DVector::from_fn(dofs, |i, _| 1.0 + (i as f64 * 0.618_034).fract());
        let power = |product: &dyn Fn(&DVector<f64>) -> DVector<f64>| {
            let mut x = start.normalize();
            let mut norm = 0.0;
            for _ in 0..NORM_ITERATIONS {
                let y = product(&x);
                norm = y.norm();
                if norm == 0.0 {
                    break;
                }
                x = y / norm;
            }
            norm
        };
        [power(&|x| self.mass(x)), power(&|x| self.damping(x)), power(&|x| self.stiffness(x))]
    }

    /// The residual `F = (-w^2 M + i w C + K)(a + i b)` of eq. (15) at `s = i w`, `w` real, as its
    /// real and imaginary parts, and the products `a^T M a`, `b^T M b`, `a^T M b` of eq. (16).
    fn residual(&self, a: &DVector<f64>, b: &DVector<f64>, w: f64) -> ([DVector<f64>; 2], [f64; 3]) {
        let (ma, mb, ca, cb) = (self.mass(a), self.mass(b), self.damping(a), self.damping(b));
        let f_re = self.stiffness(a) - ma.scale(w * w) - cb.scale(w);
        let f_im = self.stiffness(b) - mb.scale(w * w) + ca.scale(w);
        ([f_re, f_im], [a.dot(&ma), b.dot(&mb), a.dot(&mb)])
    }
}

/// Dense reduced matrices as [`ReducedOperators`].
#[derive(Clone, Copy, Debug)]
pub struct DenseOperators<'a> {
    /// `M^(q)`.
    pub mass: &'a DMatrix<f64>,
    /// `C^(q)` at the mass flow.
    pub damping: &'a DMatrix<f64>,
    /// `K^(q)`.
    pub stiffness: &'a DMatrix<f64>,
}

impl ReducedOperators for DenseOperators<'_> {
    fn mass(&self, x: &DVector<f64>) -> DVector<f64> {
        self.mass * x
    }
    fn damping(&self, x: &DVector<f64>) -> DVector<f64> {
        self.damping * x
    }
    fn stiffness(&self, x: &DVector<f64>) -> DVector<f64> {
        self.stiffness * x
    }
    fn gyroscopic_solver(&self, w: f64) -> Option<ComplexSolver<'_>> {
        let a = DMatrix::from_fn(self.mass.nrows(), self.mass.ncols(), |i, j| {
            Complex::new(self.stiffness[(i, j)] - w * w * self.mass[(i, j)], w * self.damping[(i, j)])
        });
        let lu = a.lu();
        // An invertible factor always solves; NaN (never reached) would fail the iteration.
        let nan = Complex::new(f64::NAN, f64::NAN);
        lu.is_invertible()
            .then(|| Box::new(move |f: &DVector<C64>| lu.solve(f).unwrap_or_else(|| f.map(|_| nan))) as Box<_>)
    }
}

/// The f64 production path: the drive eigenpair from `start` (the undamped mode `(i omega0, phi)`,
/// or any pair near the drive eigenpair) by simplified Newton iterations on the same bordered equations as
/// [`refine`], with the Jacobian frozen at the undamped start, shifted by [`DRIVE_SHIFT`] ([`drive_shift`]) and
/// with `C` left out of it: `J0 = [K - sigma M, -2 omega0 M phi; 2 (M phi)^T, 0]`,
/// `sigma = omega0^2 (1 + delta)`, `phi = Re(v_start)`, is real, and `shifted_solve`, the
/// solution of `(K - sigma M) y = f`, serves every iteration, the border taken by projection.
/// From a real start, a first step on the imaginary column alone gives the flow-induced part.
/// The residual keeps the full complex `(s^2 M + s C + K) v` with `s = i w`, so the fixed point is
/// the exact eigenpair of `operators`; the convergence rate is of the order of the flow coupling
/// and `delta`, so small flows converge in a few steps. Should it stall (a large flow, or a
/// mode close to the drive mode), full Newton on the same operators ([`full_newton`]) takes
/// over from the last iterate.
pub fn drive_eigenpair(
    operators: &impl ReducedOperators,
    shifted_solve: impl Fn(&DVector<f64>) -> DVector<f64>,
    omega0: f64,
    start: &Eigenpair<f64>,
) -> Result<Eigenpair<f64>, ModalError> {
    let (mut a, mut b) = (start.vector.map(|c| c.re), start.vector.map(|c| c.im));
    let shape = &a.clone();
    let m_phi = operators.mass(shape);
    let (c, phi_m_phi) = (&m_phi * (-2.0 * omega0), shape.dot(&m_phi));
    let phi_c = shape.dot(&c);
    // J0 [x; dw] = [f; g]: phi^T A0 = 0 gives dw = phi^T f / phi^T c; then A0 x = f - c dw on
    // the complement of phi, solved with A = K - sigma M and the phi part set by the border
    // row 2 (M phi)^T x = g. Projecting phi out (rather than eliminating the border through
    // A^-1 c, which is of size 1 / delta along phi) keeps the step free of cancellation.
    let bordered = |f: DVector<f64>, g: f64| {
        let dw = shape.dot(&f) / phi_c;
        let y = shifted_solve(&(f - &c * dw));
        let x = &y - shape * ((m_phi.dot(&y) - 0.5 * g) / phi_m_phi);
        (x, dw)
    };
    let mut w = start.eigenvalue.im;
    if b.iter().all(|&x| x == 0.0) {
        // From the undamped mode the real residual is the mode's own (rounding level), and
        // the imaginary one is F_im = w C a: a first step on the imaginary column alone gives the
        // flow-induced part of v to first order at the cost of one product and one solve.
        b = bordered(-operators.damping(&a) * w, 0.0).0;
    }
    let mut previous_step = f64::INFINITY;
    for _ in 0..SIMPLIFIED_ITERATIONS {
        let ([f_re, f_im], [ama, bmb, amb]) = operators.residual(&a, &b, w);
        let (da, dw) = bordered(-f_re, -(ama - bmb - 1.0));
        // The system is conservative (M, K symmetric positive definite, C skew), so s = i w
        // with w real: the imaginary column's eigenvalue step is dropped, which stops rounding
        // in Im(w) from leaking into the small, flow-induced imaginary part of v, which
        // carries the phase of eq. (18).
        let (db, _) = bordered(-f_im, -2.0 * amb);
        a += &da;
        b += &db;
        w += dw;
        let size = a.amax().max(b.amax());
        let vector_step = da.zip_map(&db, |x, y| (x * x + y * y).sqrt()).amax() / size;
        if settled(dw.abs() / w.abs(), vector_step, previous_step) {
            let vector = a.zip_map(&b, Complex::new);
            return Ok(Eigenpair { eigenvalue: Complex::new(0.0, w), vector });
        }
        if vector_step > 0.5 * previous_step {
            break;
        }
        previous_step = vector_step;
    }
    full_newton(operators, a.zip_map(&b, Complex::new), w)
}

/// Power iterations of [`ReducedOperators::norms`].
pub const NORM_ITERATIONS: usize = 12;

/// Relative offset of the frequency at which [`full_newton`] factors `A(i w)` from its iterate:
/// at the eigenvalue `A` is singular; this far from it the factor is regular and the iteration
/// still contracts by about this offset over the relative gap to the nearest other mode.
const FACTOR_OFFSET: f64 = 1e-9;

/// Newton's method on the bordered equations of [`refine`] with the chain operators: each step
/// factors the complex `A(i w)` (at `w (1 + FACTOR_OFFSET)`) and eliminates the border,
/// `A y = -F`, `A u = t`, `t = (2 i w M + C) v`, `ds = (2 (M v)^T y + g) / (2 (M v)^T u)`,
/// `dv = y - u ds` (`g = v^T M v - 1`); `w` takes `Im(ds)` (the system is conservative). O(n)
/// per step; converged as [`refine`], its backward error with the norms of
/// [`ReducedOperators::norms`]. The fallback of [`drive_eigenpair`] where the simplified
/// iteration stops contracting: a large flow, or a mode close to the drive mode.
pub fn full_newton(
    operators: &impl ReducedOperators,
    start: DVector<C64>,
    w: f64,
) -> Result<Eigenpair<f64>, ModalError> {
    let (mut v, mut w) = (start, w);
    let [norm_m, norm_c, norm_k] = operators.norms(v.len());
    let mut previous_step = f64::INFINITY;
    for _ in 0..MAX_ITERATIONS {
        let (a, b) = (v.map(|c| c.re), v.map(|c| c.im));
        let ([f_re, f_im], [ama, bmb, amb]) = operators.residual(&a, &b, w);
        let residual = f_re.zip_map(&f_im, Complex::new);
        let scale = (norm_k + w.abs() * norm_c + w * w * norm_m) * largest(v.iter());
        let backward = largest(residual.iter()) / scale.max(f64::MIN_POSITIVE);
        let solve = operators.gyroscopic_solver(w * (1.0 + FACTOR_OFFSET)).ok_or(ModalError::SingularNewtonSystem)?;
        let (ma, mb) = (operators.mass(&a), operators.mass(&b));
        let (ca, cb) = (operators.damping(&a), operators.damping(&b));
        // t = (2 i w M + C) v and M v, with v = a + i b.
        let t = (&ca - &mb * (2.0 * w)).zip_map(&(&cb + &ma * (2.0 * w)), Complex::new);
        let mv = ma.zip_map(&mb, Complex::new);
        let g = Complex::new(ama - bmb - 1.0, 2.0 * amb);
        let (y, u) = (solve(&-residual), solve(&t));
        let ds = (mv.dot(&y) * 2.0 + g) / (mv.dot(&u) * 2.0);
        let dv = y - u * ds;
        v += &dv;
        w += ds.im;
        let vector_step = largest(dv.iter()) / largest(v.iter()).max(f64::MIN_POSITIVE);
        let value_step = ds.im.abs() / w.abs();
        if newton_settled(value_step, vector_step, previous_step, backward) {
            return Ok(Eigenpair { eigenvalue: Complex::new(0.0, w), vector: v });
        }
        previous_step = vector_step;
    }
    Err(full_newton_stopped(previous_step))
}

/// `(A + shift sum_i u_i u_i^T)^-1 f` from a solver of `A`, by the Woodbury identity
/// `y - Z (I / shift + U^T Z)^-1 U^T y`, `y = A^-1 f`, `Z = A^-1 U` (real `u_i`, plain
/// products): the operators with the repeated partners of the drive mode moved away.
pub struct Moved<N: ComplexField, S> {
    solve: S,
    moved: Vec<DVector<N>>,
    z: Vec<DVector<N>>,
    capacitance: DMatrix<N>,
}

impl<N: ComplexField<RealField = f64> + Copy, S: Fn(&DVector<N>) -> DVector<N>> Moved<N, S> {
    /// The corrected solver for `A = solve^-1` and the `u_i` (`moved`); `None` if the
    /// capacitance matrix `I / shift + U^T Z` is singular.
    pub fn new(solve: S, moved: &[DVector<f64>], shift: f64) -> Option<Self> {
        let moved: Vec<DVector<N>> = moved.iter().map(|u| u.map(N::from_real)).collect();
        let z: Vec<DVector<N>> = moved.iter().map(&solve).collect();
        let p = moved.len();
        let capacitance = DMatrix::from_fn(p, p, |i, j| {
            moved[i].dot(&z[j]) + if i == j { N::from_real(shift.recip()) } else { N::zero() }
        })
        .try_inverse()?;
        Some(Moved { solve, moved, z, capacitance })
    }

    /// `(A + shift U U^T)^-1 f`.
    pub fn solve(&self, f: &DVector<N>) -> DVector<N> {
        let y = (self.solve)(f);
        let c = &self.capacitance * DVector::from_fn(self.moved.len(), |i, _| self.moved[i].dot(&y));
        self.z.iter().zip(c.iter()).fold(y, |y, (z, &c)| y - z * c)
    }
}

/// The chain operators of [`crate::assembly::chain`] at a mass flow, as [`ReducedOperators`],
/// with the stiffness `K + shift sum_i u_i u_i^T` when `moved` holds the `u_i = M w_i` of the
/// repeated partners `w_i` of the drive mode (moved away from the drive frequency).
#[derive(Clone, Copy, Debug)]
pub struct ChainOperators<'a> {
    /// Elements and transfer functions.
    pub chain: ChainSystem<'a, f64>,
    /// The mass flow `Q` (kg/s).
    pub mass_flow: f64,
    /// `M w_i` of the partners moved away (empty: none).
    pub moved: &'a [DVector<f64>],
    /// How far they are moved (rad^2/s^2).
    pub shift: f64,
}

impl ChainOperators<'_> {
    /// `shift sum_i u_i (u_i^T x)`.
    fn moved_times(&self, x: &DVector<f64>) -> DVector<f64> {
        self.moved.iter().fold(DVector::zeros(x.len()), |acc, u| acc + u * (self.shift * u.dot(x)))
    }
}

impl ReducedOperators for ChainOperators<'_> {
    fn mass(&self, x: &DVector<f64>) -> DVector<f64> {
        self.chain.mass_times(x)
    }
    fn damping(&self, x: &DVector<f64>) -> DVector<f64> {
        self.chain.coriolis_per_flow_times(x) * self.mass_flow
    }
    fn stiffness(&self, x: &DVector<f64>) -> DVector<f64> {
        self.chain.stiffness_times(x) + self.moved_times(x)
    }
    fn gyroscopic_solver(&self, w: f64) -> Option<ComplexSolver<'_>> {
        let factor = self.chain.gyroscopic(w, self.mass_flow, None)?;
        let moved = Moved::new(move |f: &DVector<C64>| factor.solve(f), self.moved, self.shift)?;
        Some(Box::new(move |f: &DVector<C64>| moved.solve(f)))
    }
    fn residual(&self, a: &DVector<f64>, b: &DVector<f64>, w: f64) -> ([DVector<f64>; 2], [f64; 3]) {
        let ([re, im], forms) = self.chain.gyroscopic_residual(a, b, w, self.mass_flow);
        ([re + self.moved_times(a), im + self.moved_times(b)], forms)
    }
}
