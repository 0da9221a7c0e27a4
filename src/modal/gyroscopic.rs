//! The gyroscopic eigenpair of eqs. (15)-(16): `(s^2 M + s C + K) v = 0`, `v^T M v = 1`
//! (plain, unconjugated product), with `s = i omega`.
//!
//! Newton's method on the bordered equations, started from an undamped mode:
//! `[A(s), (2 s M + C) v; 2 (M v)^T, 0] [dv; ds] = -[A(s) v; v^T M v - 1]`, `A(s) = s^2 M + s C + K`.
//! It converges quadratically to the exact eigenpair for any flow that leaves the mode separated,
//! and it is generic over [`Real`]: run on dual numbers from a converged f64 pair, the dual parts
//! of the result are the exact derivatives of the eigenpair.

use super::ModalError;
use crate::assembly::{system_matrices, ChainSystem};
use crate::scalar::Real;
use nalgebra::{Complex, DMatrix, DVector};

/// A complex eigenpair of the gyroscopic problem.
#[derive(Clone, Debug, PartialEq)]
pub struct Eigenpair<T: Real> {
    /// Eigenvalue `s` (1/s); `s = i omega` for this conservative system.
    pub eigenvalue: Complex<T>,
    /// Eigenvector `v^(q)` in DOF coordinates, `v^T M v = 1`.
    pub vector: DVector<Complex<T>>,
}

/// Largest number of Newton iterations before giving up.
const MAX_ITERATIONS: usize = 30;
/// Relative step size below which the iteration has converged.
const STEP_TOLERANCE: f64 = 1e-13;
/// Relative step below which a step that no longer shrinks counts as converged (rounding noise).
const STALL_LEVEL: f64 = 1e-9;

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

/// Refine `guess` to the eigenpair of `(s^2 M + s C + K) v = 0` nearest to it.
pub fn refine<T: Real>(
    mass: &DMatrix<T>,
    damping: &DMatrix<T>,
    stiffness: &DMatrix<T>,
    guess: Eigenpair<T>,
) -> Result<Eigenpair<T>, ModalError> {
    let n = mass.nrows();
    let (m, c, k) = (complexify(mass), complexify(damping), complexify(stiffness));
    let two = Complex::new(T::c(2.0), T::zero());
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
        let step = jac.lu().solve(&rhs).ok_or(ModalError::SingularNewtonSystem)?;
        v += step.rows(0, n);
        s += step[n];
        if converged {
            // One extra step after the values converged settles derivative (dual) parts.
            return Ok(Eigenpair { eigenvalue: s, vector: v });
        }
        let largest = |x: &mut dyn Iterator<Item = &Complex<T>>| x.map(modulus).fold(0.0, f64::max);
        let vector_step = largest(&mut step.rows(0, n).iter()) / largest(&mut v.iter()).max(f64::MIN_POSITIVE);
        let value_step = modulus(&step[n]) / modulus(&s).max(f64::MIN_POSITIVE);
        converged = settled(value_step, vector_step, previous_step);
        previous_step = vector_step;
    }
    Err(ModalError::NewtonDidNotConverge {
        iteration: "full Newton",
        iterations: MAX_ITERATIONS,
        step: previous_step,
        nearest: None,
    })
}

/// Most DOFs for which the full-Newton fallback of [`drive_eigenpair`] forms the dense matrices
/// (400 elements; its memory grows as n^2).
pub const DENSE_NEWTON_DOFS: usize = 2000;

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
    /// The dense `M^(q)`, `C^(q)`, `K^(q)`, for the full-Newton fallback of [`drive_eigenpair`];
    /// `None` above [`DENSE_NEWTON_DOFS`], where they would not fit.
    fn dense(&self) -> Option<[DMatrix<f64>; 3]>;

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
    fn dense(&self) -> Option<[DMatrix<f64>; 3]> {
        Some([self.mass.clone(), self.damping.clone(), self.stiffness.clone()])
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
/// and `delta`, so small flows converge in a few steps. Should it stall (a large flow), full
/// Newton ([`refine`]) takes over from the last iterate.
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
    let (mut previous_step, mut iterations) = (f64::INFINITY, 0);
    for _ in 0..SIMPLIFIED_ITERATIONS {
        iterations += 1;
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
    let Some([mass, damping, stiffness]) = operators.dense() else {
        return Err(ModalError::NewtonDidNotConverge {
            iteration: "the simplified Newton iteration",
            iterations,
            step: previous_step,
            nearest: None,
        });
    };
    let vector = a.zip_map(&b, Complex::new);
    refine(&mass, &damping, &stiffness, Eigenpair { eigenvalue: Complex::new(0.0, w), vector })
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
    fn dense(&self) -> Option<[DMatrix<f64>; 3]> {
        if self.chain.dofs() > DENSE_NEWTON_DOFS {
            return None;
        }
        let m = system_matrices(self.chain.elements, self.chain.transfer);
        let moved = self.moved.iter().fold(m.stiffness, |k, u| k + u * u.transpose() * self.shift);
        Some([m.mass, m.coriolis_per_flow * self.mass_flow, moved])
    }
    fn residual(&self, a: &DVector<f64>, b: &DVector<f64>, w: f64) -> ([DVector<f64>; 2], [f64; 3]) {
        let ([re, im], forms) = self.chain.gyroscopic_residual(a, b, w, self.mass_flow);
        ([re + self.moved_times(a), im + self.moved_times(b)], forms)
    }
}
