//! Derivatives of the complex drive eigenpair (section 3.4.2): Nelson's method as adapted by
//! Friswell and Adhikari to non-proportionally damped systems, for the plain normalization
//! `v^T M v = 1` of eq. (16) and a skew-symmetric `C`.
//!
//! With `A(s) = s^2 M + s C + K` and `A(s) v = 0`: the left eigenvector `u` solves
//! `u^T A(s) = 0`; since `A(s)^T = A(-s)` and `-s = conj(s)`, `u = conj(v)`. Differentiating,
//! `ds = -u^T dA v / u^T (2 s M + C) v`, `dA = s^2 dM + s dC + dK`, and
//! `A(s) dv = -(dA + ds (2 s M + C)) v`. Nelson's particular solution `x` has `x_k = 0` at the
//! largest component `k` of `v` (the system with row and column `k` removed is regular), and
//! `dv = x + c v` with `c = -(v^T dM v / 2 + v^T M x)` from `d(v^T M v) = 0`. The factorization
//! of the reduced `A(s)` is computed once and reused for every parameter.

use crate::modal::gyroscopic::Eigenpair;
use faer::linalg::solvers::{PartialPivLu, Solve};
use faer::Mat;
use nalgebra::{Complex, DMatrix, DVector};

type C64 = Complex<f64>;

/// The factorized data of one eigenpair, ready for any number of parameter derivatives.
pub struct EigenDerivative {
    mass: DMatrix<f64>,
    pair: Eigenpair<f64>,
    /// `(2 s M + C) v`.
    tangent: DVector<C64>,
    /// `u^T (2 s M + C) v` with `u = conj(v)`.
    denominator: C64,
    /// Index of the largest component of `v`.
    pivot: usize,
    /// LU of `A(s)` without row and column `pivot`.
    reduced: PartialPivLu<C64>,
}

fn complex_product(m: &DMatrix<f64>, v: &DVector<C64>) -> DVector<C64> {
    let (re, im) = (m * v.map(|c| c.re), m * v.map(|c| c.im));
    DVector::from_fn(v.len(), |i, _| Complex::new(re[i], im[i]))
}

impl EigenDerivative {
    /// Prepare the derivatives of `pair`, an eigenpair of `(s^2 M + s C + K) v = 0`.
    pub fn new(mass: &DMatrix<f64>, damping: &DMatrix<f64>, stiffness: &DMatrix<f64>, pair: &Eigenpair<f64>) -> Self {
        let (s, v) = (pair.eigenvalue, &pair.vector);
        let n = v.len();
        let tangent = complex_product(mass, v) * (s * 2.0) + complex_product(damping, v);
        let denominator = v.iter().zip(tangent.iter()).map(|(a, b)| a.conj() * b).sum();
        let pivot = v.iter().enumerate().fold(0, |best, (i, c)| if c.norm() > v[best].norm() { i } else { best });
        let skip = |i: usize| if i < pivot { i } else { i + 1 };
        let a = Mat::<C64>::from_fn(n - 1, n - 1, |i, j| {
            let (i, j) = (skip(i), skip(j));
            s * s * mass[(i, j)] + s * damping[(i, j)] + stiffness[(i, j)]
        });
        EigenDerivative {
            mass: mass.clone(),
            pair: pair.clone(),
            tangent,
            denominator,
            pivot,
            reduced: a.partial_piv_lu(),
        }
    }

    /// `ds` and the right-hand side `f = -(dA + ds (2 s M + C)) v` of `A(s) dv = f`.
    fn eigenvalue_rate(&self, da_v: &DVector<C64>) -> (C64, DVector<C64>) {
        let v = &self.pair.vector;
        let ds = -v.iter().zip(da_v.iter()).map(|(a, b)| a.conj() * b).sum::<C64>() / self.denominator;
        (ds, -(da_v + &self.tangent * ds))
    }

    /// The index map of the system without row and column `pivot`.
    fn skip(&self, i: usize) -> usize {
        if i < self.pivot {
            i
        } else {
            i + 1
        }
    }

    /// `(ds, dv)` of one parameter from the products of the matrix rates with `v`:
    /// `dm_v = dM v` and `da_v = dA v = s^2 dM v + s dC v + dK v`.
    pub fn derivative(&self, dm_v: &DVector<C64>, da_v: &DVector<C64>) -> (C64, DVector<C64>) {
        let v = &self.pair.vector;
        let n = v.len();
        let (ds, f) = self.eigenvalue_rate(da_v);
        let rhs = Mat::<C64>::from_fn(n - 1, 1, |i, _| f[self.skip(i)]);
        let solution = self.reduced.solve(&rhs);
        let mut x = DVector::<C64>::zeros(n);
        for i in 0..n - 1 {
            x[self.skip(i)] = solution[(i, 0)];
        }
        let m_x = complex_product(&self.mass, &x);
        let c = -(v.dot(dm_v) * 0.5 + v.dot(&m_x));
        (ds, x + v * c)
    }

    /// Prepare the linear functionals `r_i^T dv` of the eigenvector rate for the rows `r_i`, so
    /// that each parameter needs no solve (the adjoint form of Nelson's method): with
    /// `dv = x + c v`, `x = A_r^-1 f_r` and `c = -(v^T dM v / 2 + (M v)^T x)`,
    /// `r^T dv = y_r^T f_r + c r^T v` where `A_r^T y_r = r_r`, and `(M v)^T x = y_Mv^T f_r`.
    pub fn functionals(&self, rows: &[DVector<C64>]) -> Functionals {
        let v = &self.pair.vector;
        let n = v.len();
        let m_v = complex_product(&self.mass, v);
        let all: Vec<&DVector<C64>> = rows.iter().chain(std::iter::once(&m_v)).collect();
        let mut rhs = Mat::<C64>::from_fn(n - 1, all.len(), |i, j| all[j][self.skip(i)]);
        self.reduced.solve_transpose_in_place(&mut rhs);
        let adjoint: Vec<DVector<C64>> = (0..all.len())
            .map(|j| {
                let mut y = DVector::<C64>::zeros(n);
                for i in 0..n - 1 {
                    y[self.skip(i)] = rhs[(i, j)];
                }
                y
            })
            .collect();
        Functionals { along_mode: rows.iter().map(|r| r.dot(v)).collect(), adjoint }
    }

    /// `(ds, [r_i^T dv])` of one parameter for prepared `functionals`.
    pub fn functional_rates(
        &self,
        functionals: &Functionals,
        dm_v: &DVector<C64>,
        da_v: &DVector<C64>,
    ) -> (C64, Vec<C64>) {
        let v = &self.pair.vector;
        let (ds, f) = self.eigenvalue_rate(da_v);
        let (rows, m_v) = functionals.adjoint.split_at(functionals.adjoint.len() - 1);
        let c = -(v.dot(dm_v) * 0.5 + m_v[0].dot(&f));
        let rates = rows.iter().zip(&functionals.along_mode).map(|(y, r_v)| y.dot(&f) + r_v * c).collect();
        (ds, rates)
    }
}

/// Linear functionals of the eigenvector rate prepared by [`EigenDerivative::functionals`].
pub struct Functionals {
    /// `r_i^T v`.
    along_mode: Vec<C64>,
    /// `y_i` with `A_r^T y_i = r_i` (zero at the pivot), then `y_Mv` last.
    adjoint: Vec<DVector<C64>>,
}
