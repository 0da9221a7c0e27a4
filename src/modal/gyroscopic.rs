//! The gyroscopic eigenpair of eqs. (15)-(16): `(s^2 M + s C + K) v = 0`, `v^T M v = 1`
//! (plain, unconjugated product), with `s = i omega`.
//!
//! Newton's method on the bordered equations, started from an undamped mode:
//! `[A(s), (2 s M + C) v; 2 (M v)^T, 0] [dv; ds] = -[A(s) v; v^T M v - 1]`, `A(s) = s^2 M + s C + K`.
//! It converges quadratically to the exact eigenpair for any flow that leaves the mode separated,
//! and it is generic over [`Real`]: run on dual numbers from a converged f64 pair, the dual parts
//! of the result are the exact derivatives of the eigenpair.

use super::ModalError;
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
    Err(ModalError::NewtonDidNotConverge)
}

/// Largest number of simplified-Newton iterations of [`drive_eigenpair`].
const SIMPLIFIED_ITERATIONS: usize = 60;

/// The f64 production path: the drive eigenpair near the undamped mode `(omega0, shape)` by
/// simplified Newton iterations on the same bordered equations, with the Jacobian frozen at the
/// undamped start and `C` left out of it: `J0 = [K - omega0^2 M, -2 omega0 M phi; 2 (M phi)^T, 0]`
/// is real, so one real LU (faer) serves every iteration, while the residual keeps the full
/// complex `(s^2 M + s C + K) v` with `s = i w`. The fixed point is the exact eigenpair; the
/// convergence rate is of the order of the flow coupling, so small flows converge in a few steps.
/// Should it stall (a large flow), full Newton ([`refine`]) takes over from the last iterate.
pub fn drive_eigenpair(
    mass: &DMatrix<f64>,
    damping: &DMatrix<f64>,
    stiffness: &DMatrix<f64>,
    omega0: f64,
    shape: &DVector<f64>,
) -> Result<Eigenpair<f64>, ModalError> {
    use faer::linalg::solvers::Solve;
    let n = mass.nrows();
    let m_phi = mass * shape;
    let jacobian = faer::Mat::<f64>::from_fn(n + 1, n + 1, |i, j| match (i < n, j < n) {
        (true, true) => stiffness[(i, j)] - omega0 * omega0 * mass[(i, j)],
        (true, false) => -2.0 * omega0 * m_phi[i],
        (false, true) => 2.0 * m_phi[j],
        (false, false) => 0.0,
    });
    let lu = jacobian.partial_piv_lu();
    let (mut a, mut b) = (shape.clone(), DVector::<f64>::zeros(n));
    let mut w = Complex::new(omega0, 0.0_f64);
    let mut previous_step = f64::INFINITY;
    for _ in 0..SIMPLIFIED_ITERATIONS {
        let (ma, mb, ca, cb) = (mass * &a, mass * &b, damping * &a, damping * &b);
        let (ka, kb) = (stiffness * &a, stiffness * &b);
        let w2 = w * w;
        // F = (-w^2 M + i w C + K)(a + i b), i w = -w.im + i w.re.
        let f_re = -(&ma * w2.re - &mb * w2.im) - (&ca * w.im + &cb * w.re) + ka;
        let f_im = -(&mb * w2.re + &ma * w2.im) + (&ca * w.re - &cb * w.im) + kb;
        let rhs = faer::Mat::<f64>::from_fn(n + 1, 2, |i, j| match (i < n, j) {
            (true, 0) => -f_re[i],
            (true, _) => -f_im[i],
            (false, 0) => -(a.dot(&ma) - b.dot(&mb) - 1.0),
            (false, _) => -2.0 * a.dot(&mb),
        });
        let step = lu.solve(&rhs);
        for i in 0..n {
            a[i] += step[(i, 0)];
            b[i] += step[(i, 1)];
        }
        // The system is conservative (M, K symmetric positive definite, C skew), so s = i w
        // with w real: keeping w real stops rounding in Im(w) from leaking into the small,
        // flow-induced imaginary part of v, which carries the phase of eq. (18).
        let dw = Complex::new(step[(n, 0)], 0.0);
        w += dw;
        let size = a.amax().max(b.amax());
        let vector_step = (0..n).map(|i| step[(i, 0)].hypot(step[(i, 1)])).fold(0.0, f64::max) / size;
        if settled(dw.norm() / w.norm(), vector_step, previous_step) {
            let vector = DVector::from_fn(n, |i, _| Complex::new(a[i], b[i]));
            return Ok(Eigenpair { eigenvalue: Complex::new(-w.im, w.re), vector });
        }
        if vector_step > 0.5 * previous_step {
            break;
        }
        previous_step = vector_step;
    }
    let vector = DVector::from_fn(n, |i, _| Complex::new(a[i], b[i]));
    refine(mass, damping, stiffness, Eigenpair { eigenvalue: Complex::new(-w.im, w.re), vector })
}
