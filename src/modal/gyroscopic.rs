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

/// `|z|` of the value part.
fn modulus<T: Real>(z: &Complex<T>) -> f64 {
    z.re.re().hypot(z.im.re())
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
    let Eigenpair {
        eigenvalue: mut s,
        vector: mut v,
    } = guess;
    let mut converged_at = None;
    for iteration in 0..MAX_ITERATIONS {
        let a = &m * (s * s) + &c * s + &k;
        let mv = &m * &v;
        let mut jac = DMatrix::<Complex<T>>::zeros(n + 1, n + 1);
        jac.view_mut((0, 0), (n, n)).copy_from(&a);
        let ds_column = &mv * (two * s) + &c * &v;
        jac.view_mut((0, n), (n, 1)).copy_from(&ds_column);
        jac.view_mut((n, 0), (1, n))
            .copy_from(&(mv.transpose() * two));
        let mut rhs = DVector::<Complex<T>>::zeros(n + 1);
        rhs.rows_mut(0, n).copy_from(&(-(&a * &v)));
        rhs[n] = Complex::new(T::one(), T::zero()) - v.dot(&mv);
        let step = jac
            .lu()
            .solve(&rhs)
            .ok_or(ModalError::SingularNewtonSystem)?;
        v += step.rows(0, n);
        s += step[n];
        if converged_at.is_some() {
            // One extra step after the values converged settles derivative (dual) parts.
            return Ok(Eigenpair {
                eigenvalue: s,
                vector: v,
            });
        }
        let largest = |x: &mut dyn Iterator<Item = &Complex<T>>| x.map(modulus).fold(0.0, f64::max);
        let vector_step =
            largest(&mut step.rows(0, n).iter()) / largest(&mut v.iter()).max(f64::MIN_POSITIVE);
        if modulus(&step[n]) <= STEP_TOLERANCE * modulus(&s) && vector_step <= STEP_TOLERANCE {
            converged_at = Some(iteration);
        }
    }
    Err(ModalError::NewtonDidNotConverge)
}
