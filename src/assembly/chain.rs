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
//! - `H_k = S_k + B_k^T P B_k` (5 x 5), `G_k = B_k^T (P T_k + N_{k+1,k})`, `F_k = H_k^-1 G_k`,
//! - `P <- N_kk + N_{k,k+1} T_k + T_k^T N_{k+1,k} + T_k^T P T_k - G_k^T F_k`,
//! - `h_k = b_k + B_k^T p`, `p <- T_k^T p - F_k^T h_k`,
//!
//! starting from `P = N_{n-1,n-1}`, `p = 0` at the last free node, where `S_k` is the element's
//! stiffness on deformations 2..6 and `N` are the node blocks of `-sigma M^(x)` plus, at node
//! `n - 1`, the last element's stiffness `D_p^T K D_p`. The forward sweep
//! `dq_k = H_k^-1 h_k - F_k du^k`, `du^{k+1} = T_k du^k + B_k dq_k` then gives the solution. This
//! is a block `L D L^T` factorization of `A` with pivots `H_k`, so by Sylvester's law of inertia
//! the number of negative eigenvalues of all `H_k` is the number of eigenvalues of
//! `K phi = omega^2 M phi` below `sigma` (a Sturm count).

use super::transfer::{Transfer, ELEMENT_DOFS};
use crate::element::{Element, ELEMENT_COORDINATES};
use crate::scalar::Real;
use nalgebra::{DVector, SMatrix, SVector};

type Matrix5<T> = SMatrix<T, 5, 5>;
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

/// `(K^(q) - sigma M^(q))^-1` by the sweeps of the module documentation.
#[derive(Clone, Debug)]
pub struct ShiftedSolver<'a, T> {
    transfer: &'a Transfer<T>,
    /// `H_k^-1` per element but the last.
    pivots_inverse: Vec<Matrix5<T>>,
    /// `F_k = H_k^-1 G_k` (zero for the first element, whose upstream node is clamped).
    feedback: Vec<SMatrix<T, 5, 7>>,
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
        for (k, element) in self.elements[..n - 1].iter().enumerate() {
            let own = element.stiffness.fixed_view::<5, 5>(1, 1) * q.fixed_rows::<ELEMENT_DOFS>(ELEMENT_DOFS * k);
            let mut rows = out.fixed_rows_mut::<ELEMENT_DOFS>(ELEMENT_DOFS * k);
            rows += own;
        }
        out
    }

    /// Factor `K^(q) - sigma M^(q)` by the backward sweep; `None` if a pivot `H_k` is singular
    /// (`sigma` at an eigenvalue of a part of the chain).
    pub fn shifted(&self, sigma: T) -> Option<ShiftedSolver<'a, T>> {
        let n = self.elements.len();
        let props = &self.transfer.propagators;
        // The node blocks of -sigma M^(x) (none at sigma = 0, the stiffness alone).
        let inertia = sigma != T::zero();
        let mass_block = |e: usize, r: usize, c: usize| -> Matrix7<T> {
            self.elements[e].mass.fixed_view::<7, 7>(7 * r, 7 * c) * (-sigma)
        };
        let node_mass =
            |k: usize| if inertia { mass_block(k - 1, 1, 1) + mass_block(k, 0, 0) } else { Matrix7::zeros() };
        let outlet = self.elements[n - 1].jacobian.fixed_columns::<7>(0);
        // P at node n - 1: its mass from both elements and the last element's stiffness.
        let mut p = node_mass(n - 1) + outlet.transpose() * self.elements[n - 1].stiffness * outlet;
        let mut pivots_inverse = vec![Matrix5::<T>::zeros(); n - 1];
        let mut feedback = vec![SMatrix::<T, 5, 7>::zeros(); n - 1];
        let mut negative = 0;
        for k in (0..n - 1).rev() {
            let (t, b) = (&props[k].upstream, &props[k].dofs);
            let pb = p * b;
            let h = self.elements[k].stiffness.fixed_view::<5, 5>(1, 1) + b.transpose() * pb;
            let h = (h + h.transpose()) * T::c(0.5);
            negative += negative_eigenvalues(&h);
            let h_inverse = h.try_inverse()?;
            if k > 0 {
                // Node k is free: couple it to node k + 1 (N_{k+1,k} = N_{k,k+1}^T, M^(x) being
                // symmetric) and pass the value upstream.
                let mut g = pb.transpose() * t;
                let mut next = t.transpose() * (p * t);
                if inertia {
                    let up = mass_block(k, 0, 1);
                    g += (up * b).transpose();
                    let coupling = up * t;
                    next += node_mass(k) + coupling + coupling.transpose();
                }
                let f = h_inverse * g;
                next -= g.transpose() * f;
                p = (next + next.transpose()) * T::c(0.5);
                feedback[k] = f;
            }
            pivots_inverse[k] = h_inverse;
        }
        Some(ShiftedSolver { transfer: self.transfer, pivots_inverse, feedback, negative })
    }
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

/// Number of negative eigenvalues of a symmetric 5 x 5 matrix (by its value parts).
fn negative_eigenvalues<T: Real>(h: &Matrix5<T>) -> usize {
    let h = h.map(|x| x.re());
    if h.cholesky().is_some() {
        return 0;
    }
    h.symmetric_eigenvalues().iter().filter(|&&x| x < 0.0).count()
}

impl<T: Real> ShiftedSolver<'_, T> {
    /// The solution `q` of `(K^(q) - sigma M^(q)) q = b`.
    pub fn solve(&self, b: &DVector<T>) -> DVector<T> {
        let props = &self.transfer.propagators;
        // Backward sweep: h_k, kept in the DOF slots of q until the forward sweep replaces it.
        let mut q = b.clone();
        let mut p = SVector::<T, 7>::zeros();
        for k in (0..props.len()).rev() {
            let mut h = q.fixed_rows_mut::<ELEMENT_DOFS>(ELEMENT_DOFS * k);
            h += props[k].dofs.transpose() * p;
            if k > 0 {
                p = props[k].upstream.transpose() * p - self.feedback[k].transpose() * h;
            }
        }
        let mut u = SVector::<T, 7>::zeros();
        for (k, prop) in props.iter().enumerate() {
            let mut slot = q.fixed_rows_mut::<ELEMENT_DOFS>(ELEMENT_DOFS * k);
            let dq = self.pivots_inverse[k] * &slot - self.feedback[k] * u;
            u = prop.upstream * u + prop.dofs * dq;
            slot.copy_from(&dq);
        }
        q
    }

    /// Number of eigenvalues `omega^2` of `K phi = omega^2 M phi` below `sigma` (Sylvester).
    pub fn eigenvalues_below(&self) -> usize {
        self.negative
    }
}
