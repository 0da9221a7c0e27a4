//! Derivatives of the complex drive eigenpair (section 3.4.2): Nelson's method as adapted by
//! Friswell and Adhikari to non-proportionally damped systems, for the plain normalization
//! `v^T M v = 1` of eq. (16) and a skew-symmetric `C`.
//!
//! With `A(s) = s^2 M + s C + K` and `A(s) v = 0`: the left eigenvector `u` solves
//! `u^T A(s) = 0`; since `A(s)^T = A(-s)` and `-s = conj(s)`, `u = conj(v)`. Differentiating,
//! `ds = -u^T dA v / u^T (2 s M + C) v`, `dA = s^2 dM + s dC + dK`, and
//! `A(s) dv = -(dA + ds (2 s M + C)) v`. Nelson's particular solution `x` has `x_k = 0` at the
//! largest component `k` of `v` (the system with row and column `k` removed is regular), and
//! `dv = x + c v` with `c = -(v^T dM v / 2 + v^T M x)` from `d(v^T M v) = 0`. The reduced system
//! `A_r x = f` is prepared once and reused for every parameter, on the chain with the pivot among
//! the first element's DOFs, so that a parameter costs O(n) and the memory is O(n): its real
//! part `B_r = (K - omega^2 M)_r` is factored ([`ChainSystem::undamped_reduced`]) and the flow's
//! part iterated, `B_r x_{k+1} = f - i omega Q C1 x_k`, which contracts by about the size of the
//! flow-induced part of the mode; where it does not (large flows), the complex `A_r` is factored
//! ([`ChainSystem::gyroscopic`]), five times the work of the real factor.

use crate::assembly::{ChainFactor, ChainSystem};
use crate::modal::gyroscopic::Eigenpair;
use nalgebra::{Complex, DMatrix, DVector, SMatrix};
use std::cell::{Cell, OnceCell};

type C64 = Complex<f64>;

/// The last element's deformations of a complex field, as `(re, im)` columns.
pub type Closure = SMatrix<f64, 6, 2>;

/// A [`Closure`] as a complex 6-vector.
pub fn complex_closure(closure: &Closure) -> nalgebra::Vector6<C64> {
    nalgebra::Vector6::from_fn(|k, _| C64::new(closure[(k, 0)], closure[(k, 1)]))
}

/// Chains shorter than this keep the chain's sum for the closures: its rounding is small there,
/// and the balance's own can be the larger (a 7-element tube with 98-degree elements: the two
/// part by 2e-9, and the sum meets the dual numbers to 2e-11). From this length on the balance
/// serves (on the U the two part by 2e-12 at 64 elements, 3e-11 at 256, 5e-8 at 1024 and 2e-7 at
/// 2000, and 1e-6 on a chain of 0.5 mm elements next to 125 mm ones, 112 elements, where the sum
/// had lost z's rates to 1e-4, 2e-3 and 20 %). A parting as small as 9e-11 still costs digits:
/// on a planar omega of 1024 elements the drive mode's sum, kept while the two parted by less
/// than 1e-10, put omega's rate by the inlet leg 5.9e-7 off the differences and z's 2.2e-6
/// (1.2e-9 and 2.7e-10 with the balance).
pub const CLOSURE_MIN_ELEMENTS: usize = 64;

/// Relative distance of the nearest other mode below which the hand-derived rates take the
/// closures from the balance on a chain of any length: the sum's rounding reaches z's rate
/// through the eigenvector's rate, which grows as the inverse of that distance (a nearly
/// straight spatial tube of 20 elements whose two planes are 1.4e-6 apart: z's rate by a leg's
/// length 1.5e-5 off the differences with the sum, 3e-9 with the balance).
pub const CLOSE_PARTNER: f64 = 1e-4;

/// Whether the closures come from the balance ([`EigenDerivative::left_closure`]) on a chain of
/// `elements` elements: from [`CLOSURE_MIN_ELEMENTS`] on, or with a mode within
/// [`CLOSE_PARTNER`] of the drive frequency (`separation`, `min |omega_j / omega_d - 1|`).
pub fn closes_by_balance(elements: usize, separation: Option<f64>) -> bool {
    elements >= CLOSURE_MIN_ELEMENTS || separation.is_some_and(|d| d < CLOSE_PARTNER)
}

/// Why the eigenpair derivatives cannot be prepared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the eigenpair derivative system is singular beyond the drive mode (a repeated drive frequency, or a part of the chain resonating at it)")]
pub struct SingularNelsonSystem;

/// The factorized data of one eigenpair, ready for any number of parameter derivatives; every
/// product and solve is an O(n) sweep along the chain ([`crate::assembly::chain`]).
pub struct EigenDerivative<'a> {
    chain: ChainSystem<'a, f64>,
    pair: Eigenpair<f64>,
    /// `M v`.
    mass_v: DVector<C64>,
    /// `(2 s M + C) v`.
    tangent: DVector<C64>,
    /// `u^T (2 s M + C) v` with `u = conj(v)`.
    denominator: C64,
    /// `A(s)` without row and column `pivot`, the largest component of `v` among the first
    /// element's DOFs, ready to solve on the chain.
    reduced: Reduced<'a>,
    /// The least-squares solver of the closures' balances, formed at the first
    /// ([`EigenDerivative::left_closure`]; `None`: the rows do not determine a closure).
    closure_solver: OnceCell<Option<ClosureSolver>>,
    /// The drive eigenvector's closure from its balance, formed at the first
    /// [`EigenDerivative::mode_closure`].
    mode_closure: OnceCell<Option<Closure>>,
    /// Whether the closures come from the balance ([`closes_by_balance`]; else the chain's sum).
    by_balance: bool,
}

/// The closure's balance rows (every row but the pivot), the singular value decomposition of
/// `Z` on them and the last element's flexibility.
struct ClosureSolver {
    rows: Vec<usize>,
    svd: nalgebra::SVD<f64, nalgebra::Dyn, nalgebra::U6>,
    flexibility: nalgebra::Matrix6<f64>,
}

/// Most iterations of [`Reduced::split_iterate`].
const SPLIT_ITERATIONS: usize = 30;

/// The contraction per step of [`Reduced::split_iterate`] above which the complex factor takes
/// over: at 0.3 the splitting would need some 30 steps to reach rounding, each two real solves
/// and two products, more than the complex factor (five real factors) and its solves.
const SPLIT_CONTRACTION: f64 = 0.3;

/// Solves of Nelson's reduced system `A_r x = f`, `A_r = B_r + i omega Q C1_r`: by the splitting
/// of the module documentation on the real factor of `B_r`, or, once the splitting has failed to
/// contract, by the complex factor of `A_r` (formed then).
struct Reduced<'a> {
    chain: ChainSystem<'a, f64>,
    omega: f64,
    mass_flow: f64,
    pivot: usize,
    /// The factor of `B_r` (`None`: singular).
    real: Option<ChainFactor<f64>>,
    /// Whether the splitting failed to contract (then the complex factor serves).
    split_failed: Cell<bool>,
    /// The factor of `A_r` (`None`: singular), when needed.
    complex: OnceCell<Option<ChainFactor<C64>>>,
}

impl<'a> Reduced<'a> {
    /// Prepare the solves at `s = i omega`; `None` if neither `B_r` nor `A_r` is regular.
    fn new(chain: ChainSystem<'a, f64>, omega: f64, mass_flow: f64, pivot: usize) -> Option<Self> {
        let real = chain.undamped_reduced(omega, pivot);
        let reduced =
            Reduced { chain, omega, mass_flow, pivot, real, split_failed: Cell::new(false), complex: OnceCell::new() };
        if reduced.real.is_none() {
            reduced.complex_factor()?;
        }
        Some(reduced)
    }

    fn complex_factor(&self) -> Option<&ChainFactor<C64>> {
        self.complex.get_or_init(|| self.chain.gyroscopic(self.omega, self.mass_flow, Some(self.pivot))).as_ref()
    }

    /// `x` with `A_r x = f` (zero at the pivot).
    fn solve(&self, f: &DVector<C64>) -> DVector<C64> {
        let mut last = None;
        if !self.split_failed.get() {
            let (x, converged) = self.split_iterate(f);
            if converged {
                return x;
            }
            self.split_failed.set(true);
            last = Some(x);
        }
        match self.complex_factor() {
            Some(factor) => factor.solve(f),
            // Neither a contracting splitting nor a regular A_r (not met in practice: B_r and
            // A_r are regular together away from a repeated drive frequency): the last iterate.
            None => last.unwrap_or_else(|| self.split_iterate(f).0),
        }
    }

    /// Up to [`SPLIT_ITERATIONS`] steps of `B_r x_{k+1} = f - i omega Q C1 x_k` from
    /// `x_0 = B_r^-1 f`: the last iterate, and whether it converged (a step at rounding level,
    /// or a small step that no longer shrinks: the rounding floor); it gives up on a step that
    /// shrinks by less than [`SPLIT_CONTRACTION`]. The next step is not
    /// predicted from the contraction of the last two: the iteration is not normal, and such a
    /// prediction stopped early enough to put rates of z on a spatial tube at 0.2 kg/s 1e-9 off.
    fn split_iterate(&self, f: &DVector<C64>) -> (DVector<C64>, bool) {
        let Some(real) = &self.real else { return (DVector::zeros(f.len()), false) };
        let coupling = self.omega * self.mass_flow;
        let (f_re, f_im) = (f.map(|c| c.re), f.map(|c| c.im));
        let (mut x_re, mut x_im) = (real.solve(&f_re), real.solve(&f_im));
        let mut previous = f64::INFINITY;
        for _ in 0..SPLIT_ITERATIONS {
            let (c_re, c_im) = (self.chain.coriolis_per_flow_times(&x_re), self.chain.coriolis_per_flow_times(&x_im));
            let next_re = real.solve(&(&f_re + c_im * coupling));
            let next_im = real.solve(&(&f_im - c_re * coupling));
            let step = (&next_re - &x_re).amax().max((&next_im - &x_im).amax());
            let size = next_re.amax().max(next_im.amax()).max(f64::MIN_POSITIVE);
            (x_re, x_im) = (next_re, next_im);
            let contraction = step / previous;
            if step <= 1e-15 * size || (contraction > 0.5 && step <= 1e-10 * size) {
                return (x_re.zip_map(&x_im, Complex::new), true);
            }
            if contraction > SPLIT_CONTRACTION {
                break;
            }
            previous = step;
        }
        (x_re.zip_map(&x_im, Complex::new), false)
    }
}

/// `X v` for a real chain operator `X` (`M^(q)` or `C^(q)/Q`) and a complex `v` (one product
/// for a real `v`, an undamped mode's).
fn complex_product(x: impl Fn(&DVector<f64>) -> DVector<f64>, v: &DVector<C64>) -> DVector<C64> {
    let re = x(&v.map(|c| c.re));
    if v.iter().all(|c| c.im == 0.0) {
        return re.map(|r| Complex::new(r, 0.0));
    }
    let im = x(&v.map(|c| c.im));
    DVector::from_fn(v.len(), |i, _| Complex::new(re[i], im[i]))
}

impl<'a> EigenDerivative<'a> {
    /// Prepare the derivatives of `pair`, an eigenpair of `(s^2 M + s C + K) v = 0` with
    /// `C = Q C1`, `Q = mass_flow`, on the chain operators of `chain`, the closures from the
    /// balance where `by_balance` ([`closes_by_balance`]).
    pub fn new(
        chain: ChainSystem<'a, f64>,
        mass_flow: f64,
        pair: &Eigenpair<f64>,
        by_balance: bool,
    ) -> Result<Self, SingularNelsonSystem> {
        let (s, v) = (pair.eigenvalue, &pair.vector);
        let mass_v = complex_product(|x| chain.mass_times(x), v);
        let tangent = &mass_v * (s * 2.0)
            + complex_product(|x| chain.coriolis_per_flow_times(x), v) * Complex::new(mass_flow, 0.0);
        let denominator = v.iter().zip(tangent.iter()).map(|(a, b)| a.conj() * b).sum();
        let first = v.len().min(chain.transfer.axial.dofs_per_element());
        let pivot = (0..first).fold(0, |best, i| if v[i].norm() > v[best].norm() { i } else { best });
        let reduced = Reduced::new(chain, s.im, mass_flow, pivot).ok_or(SingularNelsonSystem)?;
        Ok(EigenDerivative {
            chain,
            pair: pair.clone(),
            mass_v,
            tangent,
            denominator,
            reduced,
            closure_solver: OnceCell::new(),
            mode_closure: OnceCell::new(),
            by_balance,
        })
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
        let adjoint = rows
            .iter()
            .chain(std::iter::once(&self.mass_v))
            .map(|r| self.reduced.solve(&r.conjugate()).conjugate())
            .collect();
        Functionals { along_mode: rows.iter().map(|r| r.dot(v)).collect(), adjoint, rows: rows.to_vec() }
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

impl EigenDerivative<'_> {
    /// The closures ([`EigenDerivative::left_closure`]) of the left fields `lefts` of
    /// [`EigenDerivative::functional_lefts`]: `A^T l = -r + (r^T v) M v` off the pivot row.
    pub fn left_closures(&self, functionals: &Functionals, lefts: &[(DVector<C64>, C64)]) -> Vec<Option<Closure>> {
        let m_v = &self.mass_v;
        functionals.rows.iter().zip(lefts).map(|(r, (l, r_v))| self.left_closure(l, &(m_v * *r_v - r))).collect()
    }

    /// The last element's deformation `eps = Z^T x` (`Z^T`: [`crate::assembly::Transfer::last_element`])
    /// of a left field `x` with `A(s)^T x = load` off the pivot row, from the equilibrium of
    /// every other row, `Z K_last eps = load - (K_own - omega^2 M - i omega Q C1) x`
    /// (`A^T = K - omega^2 M - i omega Q C1` at `s = i omega`, `C1` skew; `K_own` the free
    /// elements' own blocks), in least squares. `Z^T x` itself sums the whole chain's lever arms
    /// down to the small deformation that the stiff closure leaves, and its rounding, growing
    /// about as `n^4`, reaches z's rates through the closure's rate: on the U at 1024 elements
    /// z's rate along the inlet leg was 1.1e-4 off the differences with it, 2.4e-8 with this
    /// (`tests/fine_mesh_precision.rs`). `None` (the sum kept) where [`closes_by_balance`] says
    /// no, and where the rows do not determine it.
    pub fn left_closure(&self, x: &DVector<C64>, load: &DVector<C64>) -> Option<Closure> {
        self.closure_from_balance(x, None, load, 1.0)
    }

    /// The drive eigenvector's closure from its balance `A(s) v = 0` (`K v = omega^2 M v -
    /// i omega Q C1 v`), as [`EigenDerivative::left_closure`] takes a left field's.
    pub fn mode_closure(&self) -> Option<Closure> {
        let v = &self.pair.vector;
        *self
            .mode_closure
            .get_or_init(|| self.closure_from_balance(v, Some(&self.mass_v), &DVector::zeros(v.len()), -1.0))
    }

    /// The closure of the eigenvalue's left field `w = -conj(v) / u^T t`
    /// ([`EigenDerivative::eigenvalue_left`]) from the eigenvector's: the balance of `conj(v)` in
    /// the transposed system is that of `v` conjugated, and the closure is linear in it.
    pub fn eigenvalue_left_closure(&self, closure: &Closure) -> Closure {
        let scale = -1.0 / self.denominator;
        let mut out = Closure::zeros();
        for k in 0..6 {
            let c = C64::new(closure[(k, 0)], -closure[(k, 1)]) * scale;
            (out[(k, 0)], out[(k, 1)]) = (c.re, c.im);
        }
        out
    }

    /// The closure of an undamped mode `phi` of frequency `omega` (rad/s) from its balance
    /// `K phi = omega^2 M phi`, as [`EigenDerivative::left_closure`] takes a left field's: the
    /// rates of the listed frequencies, `phi^T (dK - omega^2 dM) phi / (2 omega)`, meet the
    /// closure's rate as z's do (a rolled spatial tube's `mode.1.omega` by a roll was 1.4e-3
    /// off the differences at 1024 elements with the chain's sum).
    pub fn undamped_closure(&self, omega: f64, phi: &DVector<C64>) -> Option<Closure> {
        self.balance_closure(phi, None, &DVector::zeros(phi.len()), omega, C64::new(0.0, 0.0))
    }

    /// The closure of `x` (`M x` if known) from the balance with the Coriolis term's sign
    /// `flow_sign` (`+1`: the transposed system of a left field, `-1`: the system of the
    /// eigenvector).
    fn closure_from_balance(
        &self,
        x: &DVector<C64>,
        m_x: Option<&DVector<C64>>,
        load: &DVector<C64>,
        flow_sign: f64,
    ) -> Option<Closure> {
        let omega = self.pair.eigenvalue.im;
        self.balance_closure(x, m_x, load, omega, C64::new(0.0, flow_sign * omega * self.reduced.mass_flow))
    }

    /// The closure of `x` from `Z K_last eps = load + omega^2 M x + coupling C1 x - K_own x` off
    /// the pivot row (`coupling`: `+/- i omega Q`, or 0 for an undamped mode; `M x` formed here
    /// unless given).
    fn balance_closure(
        &self,
        x: &DVector<C64>,
        m_x: Option<&DVector<C64>>,
        load: &DVector<C64>,
        omega: f64,
        coupling: C64,
    ) -> Option<Closure> {
        let chain = &self.chain;
        if !self.by_balance {
            return None;
        }
        let solver = self.closure_solver.get_or_init(|| self.closure_solver()).as_ref()?;
        let d = chain.transfer.axial.dofs_per_element();
        let formed;
        let m_x = match m_x {
            Some(m_x) => m_x,
            None => {
                formed = complex_product(|y| chain.mass_times(y), x);
                &formed
            }
        };
        let c_x = if coupling == C64::new(0.0, 0.0) {
            DVector::zeros(x.len())
        } else {
            complex_product(|y| chain.coriolis_per_flow_times(y), x)
        };
        let balance = |row: usize| {
            let (element, local) = (row / d, row % d);
            let stiffness = &chain.elements[element].stiffness;
            let own: C64 = (0..d).map(|j| x[d * element + j] * stiffness[(6 - d + local, 6 - d + j)]).sum();
            load[row] + m_x[row] * (omega * omega) + c_x[row] * coupling - own
        };
        let balance: Vec<C64> = solver.rows.iter().map(|&row| balance(row)).collect();
        let part = |f: fn(&C64) -> f64| -> Option<nalgebra::Vector6<f64>> {
            let force = solver.svd.solve(&DVector::from_iterator(balance.len(), balance.iter().map(f)), 0.0).ok()?;
            Some(solver.flexibility * nalgebra::Vector6::from_iterator(force.iter().copied()))
        };
        Some(Closure::from_columns(&[part(|c| c.re)?, part(|c| c.im)?]))
    }

    /// The [`ClosureSolver`] of this chain, `None` where `Z` on the rows is (nearly) singular.
    fn closure_solver(&self) -> Option<ClosureSolver> {
        let chain = &self.chain;
        let rows: Vec<usize> = (0..self.pair.vector.len()).filter(|&i| i != self.reduced.pivot).collect();
        let z = &chain.transfer.last_element;
        let svd =
            DMatrix::from_fn(rows.len(), 6, |i, j| z[(j, rows[i])]).fixed_columns::<6>(0).into_owned().svd(true, true);
        let (largest, smallest) = (svd.singular_values.max(), svd.singular_values.min());
        if smallest <= 1e-12 * largest {
            return None;
        }
        let flexibility = chain.elements[chain.elements.len() - 1].stiffness.try_inverse()?;
        Some(ClosureSolver { rows, svd, flexibility })
    }
}

impl EigenDerivative<'_> {
    /// `ds` with the drive eigenvector's closure from its balance ([`EigenDerivative::mode_closure`])
    /// where that takes over, for the dual numbers' `dA v` (whose closure term holds the chain's
    /// sum): with `eps = Z^T v` (the sum), `d_eps = dZ^T v` and `dK` the last element's stiffness
    /// rate, `u^T dA v` holds `conj(d_eps)^T K eps + conj(eps)^T dK eps + conj(eps)^T K d_eps`
    /// (`u = conj(v)`, whose closure is `conj(eps)`), which is taken again at the balance's `eps`.
    pub fn eigenvalue_rate_closed(
        &self,
        da_v: &DVector<C64>,
        eps: &[C64; 6],
        d_eps: &[C64; 6],
        dk: &nalgebra::Matrix6<f64>,
    ) -> C64 {
        let (ds, _) = self.eigenvalue_rate(da_v);
        let Some(balanced) = self.mode_closure() else { return ds };
        let hat: [C64; 6] = complex_closure(&balanced).into();
        let k = &self.chain.elements[self.chain.elements.len() - 1].stiffness;
        let form = |m: &nalgebra::Matrix6<f64>, a: &[C64; 6], b: &[C64; 6]| -> C64 {
            (0..6).map(|i| (0..6).map(|j| a[i].conj() * b[j] * m[(i, j)]).sum::<C64>()).sum()
        };
        let closure_term = |e: &[C64; 6]| form(k, d_eps, e) + form(dk, e, e) + form(k, e, d_eps);
        ds - (closure_term(&hat) - closure_term(eps)) / self.denominator
    }
}

/// Linear functionals of the eigenvector rate prepared by [`EigenDerivative::functionals`].
pub struct Functionals {
    /// The rows `r_i`.
    rows: Vec<DVector<C64>>,
    /// `r_i^T v`.
    along_mode: Vec<C64>,
    /// `y_i` with `A_r^T y_i = r_i` (zero at the pivot), then `y_Mv` last.
    adjoint: Vec<DVector<C64>>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{analyze_with_state, Options};

    /// The splitting solves Nelson's reduced system as the complex factor does: on the U-tube at
    /// its design flow, where it converges, and at flows where it stops contracting and hands
    /// over to the complex factor (which then serves every later solve).
    #[test]
    fn the_splitting_solves_what_the_complex_factor_solves() {
        let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
        let mut used_split = Vec::new();
        for flow in [1e-3, 30.0, 300.0] {
            let mut tube = crate::load_tube(std::path::Path::new(file)).expect("fixture");
            tube.fluid.mass_flow = flow;
            let (_, state) = analyze_with_state(&tube, tube.path.mesh(), &Options { mode_count: 1 }).expect("analysis");
            let chain = state.chain();
            let omega = state.pair.eigenvalue.im;
            let reduced = Reduced::new(chain, omega, flow, 0).expect("regular");
            let complex = chain.gyroscopic(omega, flow, Some(0)).expect("regular");
            let n = chain.dofs();
            let f = DVector::from_fn(n, |i, _| Complex::new((i as f64 * 0.7).sin(), (i as f64 * 1.3).cos()));
            // The residual of A_r x = f (the pivot row aside), relative to f: the two solutions
            // must be as good as each other (the system's condition puts their difference
            // itself at 2e-11 of the solution, both residuals near 1e-10).
            let largest = |v: &DVector<C64>| v.iter().map(|c| c.norm()).fold(0.0, f64::max);
            let residual = |x: &DVector<C64>| {
                let (re, im) = (x.map(|c| c.re), x.map(|c| c.im));
                let a = |y: &DVector<f64>| chain.stiffness_times(y) - chain.mass_times(y) * (omega * omega);
                let (c_re, c_im) = (chain.coriolis_per_flow_times(&re), chain.coriolis_per_flow_times(&im));
                let mut r =
                    (a(&re) - c_im * (omega * flow)).zip_map(&(a(&im) + c_re * (omega * flow)), Complex::new) - &f;
                r[0] = Complex::new(0.0, 0.0);
                largest(&r) / largest(&f)
            };
            let bound = 4.0 * residual(&complex.solve(&f)) + 1e-14;
            for _ in 0..2 {
                let x = reduced.solve(&f);
                assert!(residual(&x) <= bound, "flow {flow} kg/s: residual {:e} > {bound:e}", residual(&x));
                assert_eq!(x[0], Complex::new(0.0, 0.0), "zero at the pivot");
            }
            used_split.push(!reduced.split_failed.get());
        }
        assert_eq!(used_split, [true, false, false], "the splitting served the design flow alone");
    }
}
