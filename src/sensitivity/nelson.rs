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
//! of the reduced `A(s)` is computed once and reused for every parameter: on the chain, with the
//! pivot among the first element's DOFs ([`ChainSystem::gyroscopic`]), so that a parameter costs
//! O(n) and the memory is O(n).

use crate::assembly::{ChainFactor, ChainSystem};
use crate::modal::gyroscopic::Eigenpair;
use nalgebra::{Complex, DVector};

type C64 = Complex<f64>;

/// Why the eigenpair derivatives cannot be prepared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the eigenpair derivative system is singular beyond the drive mode (a repeated drive frequency, or a part of the chain resonating at it)")]
pub struct SingularNelsonSystem;

/// The factorized data of one eigenpair, ready for any number of parameter derivatives; every
/// product and solve is an O(n) sweep along the chain ([`crate::assembly::chain`]).
pub struct EigenDerivative<'a> {
    chain: ChainSystem<'a, f64>,
    pair: Eigenpair<f64>,
    /// `(2 s M + C) v`.
    tangent: DVector<C64>,
    /// `u^T (2 s M + C) v` with `u = conj(v)`.
    denominator: C64,
    /// `A(s)` without row and column `pivot`, the largest component of `v` among the first
    /// element's DOFs, factored on the chain.
    reduced: ChainFactor<C64>,
}

/// `X v` for a real chain operator `X` (`M^(q)` or `C^(q)/Q`) and a complex `v`.
fn complex_product(x: impl Fn(&DVector<f64>) -> DVector<f64>, v: &DVector<C64>) -> DVector<C64> {
    let (re, im) = (x(&v.map(|c| c.re)), x(&v.map(|c| c.im)));
    DVector::from_fn(v.len(), |i, _| Complex::new(re[i], im[i]))
}

impl<'a> EigenDerivative<'a> {
    /// Prepare the derivatives of `pair`, an eigenpair of `(s^2 M + s C + K) v = 0` with
    /// `C = Q C1`, `Q = mass_flow`, on the chain operators of `chain`.
    pub fn new(
        chain: ChainSystem<'a, f64>,
        mass_flow: f64,
        pair: &Eigenpair<f64>,
    ) -> Result<Self, SingularNelsonSystem> {
        let (s, v) = (pair.eigenvalue, &pair.vector);
        let tangent = complex_product(|x| chain.mass_times(x), v) * (s * 2.0)
            + complex_product(|x| chain.coriolis_per_flow_times(x), v) * Complex::new(mass_flow, 0.0);
        let denominator = v.iter().zip(tangent.iter()).map(|(a, b)| a.conj() * b).sum();
        let first = v.len().min(chain.transfer.axial.dofs_per_element());
        let pivot = (0..first).fold(0, |best, i| if v[i].norm() > v[best].norm() { i } else { best });
        let reduced = chain.gyroscopic(s.im, mass_flow, pivot).ok_or(SingularNelsonSystem)?;
        Ok(EigenDerivative { chain, pair: pair.clone(), tangent, denominator, reduced })
    }

    /// `ds` and the right-hand side `f = -(dA + ds (2 s M + C)) v` of `A(s) dv = f`.
    fn eigenvalue_rate(&self, da_v: &DVector<C64>) -> (C64, DVector<C64>) {
        let v = &self.pair.vector;
        let ds = -v.iter().zip(da_v.iter()).map(|(a, b)| a.conj() * b).sum::<C64>() / self.denominator;
        (ds, -(da_v + &self.tangent * ds))
    }

    /// `(ds, dv)` of one parameter from the products of the matrix rates with `v`:
    /// `dm_v = dM v` and `da_v = dA v = s^2 dM v + s dC v + dK v`.
    pub fn derivative(&self, dm_v: &DVector<C64>, da_v: &DVector<C64>) -> (C64, DVector<C64>) {
        let v = &self.pair.vector;
        let (ds, f) = self.eigenvalue_rate(da_v);
        let x = self.reduced.solve(&f);
        let m_x = complex_product(|y| self.chain.mass_times(y), &x);
        let c = -(v.dot(dm_v) * 0.5 + v.dot(&m_x));
        (ds, x + v * c)
    }

    /// Prepare the linear functionals `r_i^T dv` of the eigenvector rate for the rows `r_i`, so
    /// that each parameter needs no solve (the adjoint form of Nelson's method): with
    /// `dv = x + c v`, `x = A_r^-1 f_r` and `c = -(v^T dM v / 2 + (M v)^T x)`,
    /// `r^T dv = y_r^T f_r + c r^T v` where `A_r^T y_r = r_r`, and `(M v)^T x = y_Mv^T f_r`.
    /// `A` is Hermitian at `s = i omega`, so `A_r^T = conj(A_r)` and `y = conj(A_r^-1 conj(r))`.
    pub fn functionals(&self, rows: &[DVector<C64>]) -> Functionals {
        let v = &self.pair.vector;
        let m_v = complex_product(|y| self.chain.mass_times(y), v);
        let adjoint =
            rows.iter().chain(std::iter::once(&m_v)).map(|r| self.reduced.solve(&r.conjugate()).conjugate()).collect();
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

impl EigenDerivative<'_> {
    /// The eigenvalue rate as one bilinear form in `dA`: `ds = w^T dA v` with `w = -conj(v) / u^T (2 s M + C) v`.
    pub fn eigenvalue_left(&self) -> DVector<C64> {
        self.pair.vector.map(|c| -c.conj() / self.denominator)
    }

    /// The adjoint form of the prepared functionals as bilinear forms in the matrix rates: for
    /// each row `r`, `(l, r^T v)` with `r^T dv = l^T dA v - (r^T v) / 2 v^T dM v`. Substituting
    /// `ds = w^T dA v` ([`EigenDerivative::eigenvalue_left`]) into
    /// `r^T dv = y^T f + c r^T v` gives `l = -y + (r^T v) y_Mv + ((r^T v) y_Mv^T t - y^T t) w`
    /// with the tangent `t = (2 s M + C) v`.
    pub fn functional_lefts(&self, functionals: &Functionals) -> Vec<(DVector<C64>, C64)> {
        let w = self.eigenvalue_left();
        let (rows, m_v) = functionals.adjoint.split_at(functionals.adjoint.len() - 1);
        let m_v_t = m_v[0].dot(&self.tangent);
        rows.iter()
            .zip(&functionals.along_mode)
            .map(|(y, &r_v)| {
                let beta = r_v * m_v_t - y.dot(&self.tangent);
                (&m_v[0] * r_v - y + &w * beta, r_v)
            })
            .collect()
    }
}

/// Linear functionals of the eigenvector rate prepared by [`EigenDerivative::functionals`].
pub struct Functionals {
    /// `r_i^T v`.
    along_mode: Vec<C64>,
    /// `y_i` with `A_r^T y_i = r_i` (zero at the pivot), then `y_Mv` last.
    adjoint: Vec<DVector<C64>>,
}
