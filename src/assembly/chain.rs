//! The reduced system of eq. (14) as operators on the chain, without forming its dense matrices.
//!
//! The DOFs of element `k` move node `k + 1` through the propagators of eq. (11),
//! `du^{k+1} = T_k du^k + B_k dq_k`, so every product with `M^(q)`, `C^(q)` or `K^(q)` is a forward
//! sweep, element blocks and an adjoint sweep: O(n) instead of the O(n^2) of a dense product.
//!
//! The same chain structure solves the shifted stiffness `A = K^(q) - sigma M^(q)` in O(n)
//! ([`ChainSystem::shifted`]): the quadratic form `q^T A q / 2 - b^T q` is made stationary from the
//! outlet back to the inlet, one element's DOFs at a time. With the value of everything downstream
//! of node `k + 1` written as `u^T P u / 2 - p^T u` in that node's motion `u`, element `k` gives
//!
//! - `H_k = S_k + B_k^T P B_k` (d x d), `G_k = B_k^T (P T_k + N_{k+1,k})`, `F_k = H_k^-1 G_k`,
//! - `P <- N_kk + N_{k,k+1} T_k + T_k^T N_{k+1,k} + T_k^T P T_k - G_k^T F_k`,
//! - `h_k = b_k + B_k^T p`, `p <- T_k^T p - F_k^T h_k`,
//!
//! starting from `P = N_{n-1,n-1}`, `p = 0` at the last free node, where `S_k` is the element's
//! stiffness on its free deformations (2..6, or 1..6 when axially flexible) and `N` are the node blocks of `-sigma M^(x)` plus, at node
//! `n - 1`, the last element's stiffness `D_p^T K D_p`. The forward sweep
//! `dq_k = H_k^-1 h_k - F_k du^k`, `du^{k+1} = T_k du^k + B_k dq_k` then gives the solution. This
//! is a block `L D L^T` factorization of `A` with pivots `H_k`, so by Sylvester's law of inertia
//! the number of negative eigenvalues of all `H_k` is the number of eigenvalues of
//! `K phi = omega^2 M phi` below `sigma` (a Sturm count).

use super::transfer::{dof_columns, per_element_dofs, Axial, Transfer};
use crate::element::{Element, ELEMENT_COORDINATES};
use crate::scalar::Real;
use nalgebra::{Complex, ComplexField, DMatrix, DVector, Matrix6, SMatrix, SVector};

type Matrix7<T> = SMatrix<T, 7, 7>;
type Matrix14<T> = SMatrix<T, ELEMENT_COORDINATES, ELEMENT_COORDINATES>;

/// Elements and transfer functions of a mesh, seen as the operators `M^(q)`, `C^(q)/Q`, `K^(q)`.
#[derive(Clone, Copy, Debug)]
pub struct ChainSystem<'a, T> {
    /// The elements, in flow order.
    pub elements: &'a [Element<T>],
    /// Their transfer functions (eq. 11).
    pub transfer: &'a Transfer<T>,
}

/// `A^-1` for a Hermitian chain operator `A = K^(q) + DF^(x)H X DF^(x)` by the sweeps of the
/// module documentation, over the scalar `N` of `A`: `T` for `K^(q) - sigma M^(q)`
/// ([`ChainSystem::shifted`]), `Complex<f64>` for the gyroscopic `A(i omega)`
/// ([`ChainSystem::gyroscopic`]). Transposes are conjugate transposes, and the real
/// propagators are lifted into `N` as the sweeps go.
#[derive(Clone, Debug)]
pub struct ChainFactor<N> {
    /// The DOFs per element (`d`; the blocks below use their leading `d` rows and columns).
    axial: Axial,
    /// `(T_k, A_k^-1)` of eq. (11) lifted into `N`, once, for the sweeps of every solve
    /// (`B_k` is the last `d` columns of `A_k^-1`).
    propagators: Vec<(Matrix7<N>, Matrix7<N>)>,
    /// `H_k^-1` per element but the last (for the first element, with the pivot DOF removed
    /// if one was asked for).
    pivots_inverse: Vec<Matrix6<N>>,
    /// `F_k = H_k^-1 G_k` (zero for the first element, whose upstream node is clamped).
    feedback: Vec<SMatrix<N, 6, 7>>,
}

/// `(K^(q) - sigma M^(q))^-1` with its Sturm count.
#[derive(Clone, Debug)]
pub struct ShiftedSolver<T> {
    factor: ChainFactor<T>,
    /// Number of negative eigenvalues of the pivots `H_k`.
    negative: usize,
}

impl<'a, T: Real> ChainSystem<'a, T> {
    /// Number of degrees of freedom.
    pub fn dofs(&self) -> usize {
        self.transfer.dofs()
    }

    /// `DF^(x)T X^(x) DF^(x) q` for element matrices `x(e)` over the nodal coordinates.
    fn nodal_product(&self, q: &DVector<T>, x: impl Fn(&Element<T>) -> &Matrix14<T>) -> DVector<T> {
        let motion = self.transfer.nodal_motion(q);
        let mut load = vec![SVector::<T, 7>::zeros(); motion.len()];
        for (e, element) in self.elements.iter().enumerate() {
            add_element_load(&mut load, e, &(x(element) * element_motion(&motion, e)));
        }
        self.transfer.adjoint(&load)
    }

    /// `M^(q) q` (eq. 14).
    pub fn mass_times(&self, q: &DVector<T>) -> DVector<T> {
        self.nodal_product(q, |e| &e.mass)
    }

    /// `C^(q) q / Q` (eq. 14, per unit mass flow).
    pub fn coriolis_per_flow_times(&self, q: &DVector<T>) -> DVector<T> {
        self.nodal_product(q, |e| &e.coriolis_per_flow)
    }

    /// The residual `(-w^2 M^(q) + i w Q C1 + K^(q))(a + i b)` of eq. (15) at `s = i w` (real and
    /// imaginary parts) and `a^T M^(q) a`, `b^T M^(q) b`, `a^T M^(q) b`, in one sweep: the nodal
    /// loads of both parts go through one adjoint each, and the quadratic forms are summed over
    /// the elements in nodal coordinates (`q^T M^(q) q = u^T M^(x) u`).
    pub fn gyroscopic_residual(&self, a: &DVector<T>, b: &DVector<T>, w: T, mass_flow: T) -> ([DVector<T>; 2], [T; 3]) {
        let (ua, ub) = (self.transfer.nodal_motion(a), self.transfer.nodal_motion(b));
        let mut loads = [vec![SVector::<T, 7>::zeros(); ua.len()], vec![SVector::<T, 7>::zeros(); ua.len()]];
        let mut forms = [T::zero(); 3];
        let (w2, wq) = (w * w, w * mass_flow);
        for (e, element) in self.elements.iter().enumerate() {
            let (pa, pb) = (element_motion(&ua, e), element_motion(&ub, e));
            let (ma, mb) = (element.mass * pa, element.mass * pb);
            let (ca, cb) = (element.coriolis_per_flow * pa, element.coriolis_per_flow * pb);
            forms[0] += pa.dot(&ma);
            forms[1] += pb.dot(&mb);
            forms[2] += pa.dot(&mb);
            let re = -(ma * w2 + cb * wq);
            let im = ca * wq - mb * w2;
            for (load, f) in loads.iter_mut().zip([re, im]) {
                add_element_load(load, e, &f);
            }
        }
        let [re, im] = loads.map(|load| self.transfer.adjoint(&load));
        ([re + self.stiffness_times(a), im + self.stiffness_times(b)], forms)
    }

    /// `K^(q) q` (eq. 14): each element's own stiffness on its DOFs, plus the last element's
    /// `dF^(eps)T K dF^(eps) q`.
    pub fn stiffness_times(&self, q: &DVector<T>) -> DVector<T> {
        let (n, last) = (self.elements.len(), &self.transfer.last_element);
        let mut out = last.transpose() * (self.elements[n - 1].stiffness * (last * q));
        per_element_dofs!(self.transfer.axial, D => {
            for (k, element) in self.elements[..n - 1].iter().enumerate() {
                let own = element.stiffness.fixed_view::<D, D>(6 - D, 6 - D) * q.fixed_rows::<D>(D * k);
                let mut rows = out.fixed_rows_mut::<D>(D * k);
                rows += own;
            }
        });
        out
    }

    /// Factor `K^(q) - sigma M^(q)` by the backward sweep; `None` if a pivot `H_k` is singular
    /// (`sigma` at an eigenvalue of a part of the chain).
    pub fn shifted(&self, sigma: T) -> Option<ShiftedSolver<T>> {
        let (factor, negative) = self.shifted_elimination(sigma, None, true)?;
        Some(ShiftedSolver { factor, negative })
    }

    /// [`ChainSystem::eliminate`] of `K^(q) - sigma M^(q)`: the one instance that the shifted
    /// solves and Nelson's reduced undamped system share.
    fn shifted_elimination(
        &self,
        sigma: T,
        pivot: Option<usize>,
        count_inertia: bool,
    ) -> Option<(ChainFactor<T>, usize)> {
        // The nodal matrix of -sigma M^(x) (none at sigma = 0, the stiffness alone).
        let inertia = sigma != T::zero();
        self.eliminate(|e: &Element<T>| inertia.then(|| e.mass * (-sigma)), pivot, count_inertia)
    }

    /// Factor the gyroscopic operator `A(i omega) = K^(q) - omega^2 M^(q) + i omega Q C1^(q)` of
    /// eq. (15) (Hermitian: `C1` is skew), whole (`pivot` `None`, for full Newton near the
    /// eigenvalue), or for Nelson's method at its eigenvalue: the DOF `pivot` of the first
    /// element is removed, so that the factor solves the regular system of `A` without row and
    /// column `pivot`, and its solution is zero there. At an eigenvalue only the last pivot of
    /// the elimination, the first element's `H_0`, is singular (it is the Schur complement of
    /// all the others), so this is the same system as Nelson's with its pivot in `H_0`. `None`
    /// if a pivot is singular all the same.
    pub fn gyroscopic(&self, omega: T, mass_flow: T, pivot: Option<usize>) -> Option<ChainFactor<Complex<T>>> {
        let (w2, wq) = (omega * omega, omega * mass_flow);
        self.eliminate(
            |e: &Element<T>| {
                Some(Matrix14::<Complex<T>>::from_fn(|i, j| {
                    Complex::new(-w2 * e.mass[(i, j)], wq * e.coriolis_per_flow[(i, j)])
                }))
            },
            pivot,
            false,
        )
        .map(|(factor, _)| factor)
    }

    /// The number of eigenfrequencies of the flowing tube (eq. 15, `s = i w`) below `omega`
    /// (rad/s) at the mass flow `mass_flow` (kg/s): the negative eigenvalues of the pivots of
    /// the Hermitian `H(omega) = K^(q) - omega^2 M^(q) + i omega Q C1^(q)`. Along any eigenpair,
    /// `dH/d omega = -2 omega M + i Q C1` has the quadratic form `-sqrt(g^2 + 4 m k) < 0`
    /// (`m`, `k`, `i g` those of `M`, `K`, `Q C1` on the mode), so every eigenvalue of `H`
    /// crosses zero downwards once per eigenfrequency and the count grows by one at each
    /// (the gyroscopic Sturm count). `None` if a pivot is singular (`omega` at an eigenvalue of
    /// a part of the chain).
    pub fn gyroscopic_frequencies_below(&self, omega: T, mass_flow: T) -> Option<usize> {
        let (w2, wq) = (omega * omega, omega * mass_flow);
        self.eliminate(
            |e: &Element<T>| {
                Some(Matrix14::<Complex<T>>::from_fn(|i, j| {
                    Complex::new(-w2 * e.mass[(i, j)], wq * e.coriolis_per_flow[(i, j)])
                }))
            },
            None,
            true,
        )
        .map(|(_, negative)| negative)
    }

    /// Factor the real part `K^(q) - omega^2 M^(q)` of [`ChainSystem::gyroscopic`]'s operator,
    /// without row and column `pivot` alike (Nelson's reduced undamped system); `None` if a
    /// pivot is singular.
    pub fn undamped_reduced(&self, omega: T, pivot: usize) -> Option<ChainFactor<T>> {
        self.shifted_elimination(omega * omega, Some(pivot), false).map(|(factor, _)| factor)
    }

    /// The backward sweep of the module documentation for `A = K^(q) + DF^(x)H X DF^(x)`, with
    /// the element matrices `X_e = nodal(e)` (Hermitian; `None`: zero). `pivot` removes one DOF
    /// of the first element. With `count_inertia`, also the number of negative eigenvalues of
    /// the pivots `H_k` (by their value parts; else 0).
    fn eliminate<N: ComplexField + Copy + From<T>>(
        &self,
        nodal: impl Fn(&Element<T>) -> Option<Matrix14<N>>,
        pivot: Option<usize>,
        count_inertia: bool,
    ) -> Option<(ChainFactor<N>, usize)> {
        per_element_dofs!(self.transfer.axial, D => self.eliminate_blocks::<N, D>(nodal, pivot, count_inertia))
    }

    /// [`ChainSystem::eliminate`] with `D` DOFs per element.
    fn eliminate_blocks<N: ComplexField + Copy + From<T>, const D: usize>(
        &self,
        nodal: impl Fn(&Element<T>) -> Option<Matrix14<N>>,
        pivot: Option<usize>,
        count_inertia: bool,
    ) -> Option<(ChainFactor<N>, usize)> {
        let n = self.elements.len();
        let props = &self.transfer.propagators;
        let lift = |x: &T| N::from(*x);
        let zero = Matrix7::<N>::zeros;
        let block = |x: &Option<Matrix14<N>>, r: usize, c: usize| -> Matrix7<N> {
            x.as_ref().map_or_else(zero, |x| x.fixed_view::<7, 7>(7 * r, 7 * c).into_owned())
        };
        // The nodal matrices of the element downstream (k) and upstream (k - 1) of node k.
        let mut down = nodal(&self.elements[n - 1]);
        let mut up = if n > 1 { nodal(&self.elements[n - 2]) } else { None };
        let outlet = self.elements[n - 1].jacobian.fixed_columns::<7>(0);
        // P at node n - 1: its share of both elements' X and the last element's stiffness.
        let outlet_stiffness = (outlet.transpose() * self.elements[n - 1].stiffness * outlet).map(|x| lift(&x));
        let mut p = block(&up, 1, 1) + block(&down, 0, 0) + outlet_stiffness;
        let mut negative = 0;
        let mut pivots_inverse = vec![Matrix6::<N>::zeros(); n - 1];
        let mut feedback = vec![SMatrix::<N, 6, 7>::zeros(); n - 1];
        let propagators: Vec<_> =
            props.iter().map(|p| (p.upstream.map(|x| lift(&x)), p.inverse.map(|x| lift(&x)))).collect();
        for k in (0..n - 1).rev() {
            down = up;
            up = if k > 0 { nodal(&self.elements[k - 1]) } else { None };
            let (t, inverse) = &propagators[k];
            let (t, b) = (*t, dof_columns::<N, D>(inverse));
            let pb = p * b;
            let own = self.elements[k].stiffness.fixed_view::<D, D>(6 - D, 6 - D).map(|x| lift(&x));
            let h = own + b.transpose() * pb;
            let h = (h + h.adjoint()) * N::from(T::c(0.5));
            if count_inertia {
                negative += negative_eigenvalues(&h);
            }
            let h_inverse = match pivot.filter(|_| k == 0) {
                Some(removed) => inverse_without(&h, removed)?,
                None => h.try_inverse()?,
            };
            pivots_inverse[k].fixed_view_mut::<D, D>(0, 0).copy_from(&h_inverse);
            if k > 0 {
                // Node k is free: couple it to node k + 1 (N_{k+1,k} = N_{k,k+1}^H, X being
                // Hermitian) and pass the value upstream.
                let coupling = block(&down, 0, 1);
                let g = pb.adjoint() * t + (coupling * b).adjoint();
                let carried = coupling * t;
                let mut next = t.transpose() * (p * t) + block(&up, 1, 1) + block(&down, 0, 0);
                next += carried + carried.adjoint();
                let f = h_inverse * g;
                next -= g.adjoint() * f;
                p = (next + next.adjoint()) * N::from(T::c(0.5));
                feedback[k].fixed_rows_mut::<D>(0).copy_from(&f);
            }
        }
        Some((ChainFactor { axial: self.transfer.axial, propagators, pivots_inverse, feedback }, negative))
    }
}

/// The inverse of the square `h` without row and column `removed`, with zeros there: the
/// inverse of `h` with that row and column replaced by the identity's, its unit pivot zeroed.
fn inverse_without<N: ComplexField + Copy, const D: usize>(
    h: &SMatrix<N, D, D>,
    removed: usize,
) -> Option<SMatrix<N, D, D>> {
    let mut reduced = *h;
    reduced.row_mut(removed).fill(N::zero());
    reduced.column_mut(removed).fill(N::zero());
    reduced[(removed, removed)] = N::one();
    let mut inverse = reduced.try_inverse()?;
    inverse[(removed, removed)] = N::zero();
    Some(inverse)
}

/// The coordinates of element `e` (its two nodes) from the nodal motion.
fn element_motion<T: Real>(motion: &[SVector<T, 7>], e: usize) -> SVector<T, ELEMENT_COORDINATES> {
    let mut pair = SVector::<T, ELEMENT_COORDINATES>::zeros();
    pair.fixed_rows_mut::<7>(0).copy_from(&motion[e]);
    pair.fixed_rows_mut::<7>(7).copy_from(&motion[e + 1]);
    pair
}

/// Add the load `f` on the coordinates of element `e` to its two nodes.
fn add_element_load<T: Real>(load: &mut [SVector<T, 7>], e: usize, f: &SVector<T, ELEMENT_COORDINATES>) {
    load[e] += f.fixed_rows::<7>(0);
    load[e + 1] += f.fixed_rows::<7>(7);
}

/// Number of negative eigenvalues of a Hermitian matrix `A + i B` (by their value parts):
/// those of `A` when `B = 0`, else half those of the real form `[A, -B; B, A]`, which has each
/// eigenvalue of `A + i B` twice.
fn negative_eigenvalues<N: ComplexField + Copy, const D: usize>(h: &SMatrix<N, D, D>) -> usize {
    let (a, b) = (h.map(|x| x.real()), h.map(|x| x.imaginary()));
    let zero = nalgebra::zero::<N::RealField>();
    let real = b.iter().all(|x| *x == zero);
    if real && a.clone().cholesky().is_some() {
        return 0;
    }
    let (size, copies) = if real { (D, 1) } else { (2 * D, 2) };
    let form = DMatrix::from_fn(size, size, |i, j| match (i / D, j / D) {
        (0, 1) => -b[(i % D, j % D)].clone(),
        (1, 0) => b[(i % D, j % D)].clone(),
        _ => a[(i % D, j % D)].clone(),
    });
    form.symmetric_eigenvalues().iter().filter(|x| **x < zero).count() / copies
}

impl<N: ComplexField + Copy> ChainFactor<N> {
    /// The solution `q` of `A q = b` (with `q = 0` at a removed pivot, whose equation is dropped).
    pub fn solve(&self, b: &DVector<N>) -> DVector<N> {
        per_element_dofs!(self.axial, D => self.solve_blocks::<D>(b))
    }

    /// [`ChainFactor::solve`] with `D` DOFs per element.
    fn solve_blocks<const D: usize>(&self, b: &DVector<N>) -> DVector<N> {
        let props = &self.propagators;
        // Backward sweep: h_k, kept in the DOF slots of q until the forward sweep replaces it.
        let mut q = b.clone();
        let mut p = SVector::<N, 7>::zeros();
        for k in (0..props.len()).rev() {
            let (upstream, inverse) = &props[k];
            let mut h = q.fixed_rows_mut::<D>(D * k);
            h += dof_columns::<N, D>(inverse).transpose() * p;
            if k > 0 {
                p = upstream.transpose() * p - self.feedback[k].fixed_rows::<D>(0).adjoint() * h;
            }
        }
        let mut u = SVector::<N, 7>::zeros();
        for (k, (upstream, inverse)) in props.iter().enumerate() {
            let mut slot = q.fixed_rows_mut::<D>(D * k);
            let dq = self.pivots_inverse[k].fixed_view::<D, D>(0, 0) * &slot - self.feedback[k].fixed_rows::<D>(0) * u;
            u = upstream * u + dof_columns::<N, D>(inverse) * dq;
            slot.copy_from(&dq);
        }
        q
    }
}

impl<T: Real> ShiftedSolver<T> {
    /// The solution `q` of `(K^(q) - sigma M^(q)) q = b`.
    pub fn solve(&self, b: &DVector<T>) -> DVector<T> {
        self.factor.solve(b)
    }

    /// Number of eigenvalues `omega^2` of `K phi = omega^2 M phi` below `sigma` (Sylvester).
    pub fn eigenvalues_below(&self) -> usize {
        self.negative
    }
}
