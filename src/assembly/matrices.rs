//! Reduced linear equations of motion, eqs. (13)-(14):
//! `M^(q) = DF^(x)T M^(x) DF^(x)`, `C^(q) = DF^(x)T G DF^(x)` (here per unit mass flow, so
//! `C^(q) = Q C1`), `K^(q) = DF^(eps)T K^(eps) DF^(eps)`, at the stress-free initial
//! configuration (no geometric stiffness, and the `v^2` terms dropped at small flow).
//!
//! The products are formed without the dense `DF^(x)`, by a composite-body sweep over the
//! chain (cost O(n^2) instead of O(n^3)). With the propagators `du^{j+1} = T_j du^j + B_j dq_j`,
//! the assembled node blocks `D_j` (diagonal), `U_j` (node j to j+1) and `L_j` (j+1 to j) of
//! `X^(x)`, and the composite `S_j = D_j + U_j T_j + T_j^T L_j + T_j^T S_{j+1} T_j` (`S_n = 0`,
//! the outlet clamp), the d x d blocks of `X^(q)` (d DOFs per element) are
//! `X_ll = B_l^T S_{l+1} B_l`,
//! `X_kl = B_k^T T_{k+1}^T ... T_{l-1}^T (T_l^T S_{l+1} + U_l) B_l` and
//! `X_lk = B_l^T (S_{l+1} T_l + L_l) T_{l-1} ... T_{k+1} B_k` for `k < l`.

use super::transfer::{dof_columns, per_element_dofs, Transfer};
use crate::element::{Element, ELEMENT_COORDINATES};
use crate::scalar::Real;
use nalgebra::{DMatrix, Matrix6, SMatrix};

type Matrix7<T> = SMatrix<T, 7, 7>;
type Matrix14<T> = SMatrix<T, ELEMENT_COORDINATES, ELEMENT_COORDINATES>;

/// `M^(q)`, `C^(q)/Q` and `K^(q)` of eq. (14).
#[derive(Clone, Debug)]
pub struct SystemMatrices<T> {
    /// Mass matrix `M^(q)`, symmetric positive definite.
    pub mass: DMatrix<T>,
    /// Velocity-sensitive matrix per unit mass flow `C^(q)/Q` (skew-symmetric).
    pub coriolis_per_flow: DMatrix<T>,
    /// Structural stiffness `K^(q)`, symmetric positive definite.
    pub stiffness: DMatrix<T>,
}

/// `DF^(x)T X^(x) DF^(x)` for element matrices `x(e)` over the nodal coordinates, by the
/// composite-body sweep described in the module documentation.
pub fn reduce_nodal_matrix<'a, T: Real>(
    transfer: &Transfer<T>,
    element_count: usize,
    x: impl Fn(usize) -> &'a Matrix14<T>,
) -> DMatrix<T> {
    per_element_dofs!(transfer.axial, D => reduce_nodal_blocks::<T, D>(transfer, element_count, x))
}

/// [`reduce_nodal_matrix`] with `D` DOFs per element.
fn reduce_nodal_blocks<'a, T: Real, const D: usize>(
    transfer: &Transfer<T>,
    element_count: usize,
    x: impl Fn(usize) -> &'a Matrix14<T>,
) -> DMatrix<T> {
    let props = &transfer.propagators;
    let free = props.len();
    let block = |e: usize, r: usize, c: usize| -> Matrix7<T> { x(e).fixed_view::<7, 7>(7 * r, 7 * c).into_owned() };
    let mut out = DMatrix::<T>::zeros(transfer.dofs(), transfer.dofs());
    // composite[j] = S_j for the free nodes j = 1..=n-1 (index j - 1); S_n = 0.
    let mut composite = vec![Matrix7::<T>::zeros(); free];
    for j in (1..element_count).rev() {
        let mut s = block(j - 1, 1, 1) + block(j, 0, 0);
        if j < free {
            let t = &props[j].upstream;
            s += block(j, 0, 1) * t + t.transpose() * block(j, 1, 0) + t.transpose() * composite[j] * t;
        }
        composite[j - 1] = s;
    }
    for l in 0..free {
        let b_l = dof_columns::<T, D>(&props[l].inverse);
        let s_next = &composite[l];
        let diagonal = b_l.transpose() * s_next * b_l;
        out.fixed_view_mut::<D, D>(D * l, D * l).copy_from(&diagonal);
        if l == 0 {
            continue;
        }
        // Node l carries the DOFs of elements k < l through T_{l-1} ... T_{k+1} B_k.
        let t_l = &props[l].upstream;
        let mut up = (t_l.transpose() * s_next + block(l, 0, 1)) * b_l;
        let mut down = b_l.transpose() * (s_next * t_l + block(l, 1, 0));
        for k in (0..l).rev() {
            let b_k = dof_columns::<T, D>(&props[k].inverse);
            let upper = b_k.transpose() * up;
            let lower = down * b_k;
            out.fixed_view_mut::<D, D>(D * k, D * l).copy_from(&upper);
            out.fixed_view_mut::<D, D>(D * l, D * k).copy_from(&lower);
            let t_k = &props[k].upstream;
            up = t_k.transpose() * up;
            down *= t_k;
        }
    }
    out
}

/// `DF^(eps)T X^(eps) DF^(eps)` for element matrices `x(e)` over the deformations: block
/// diagonal (element `k < n - 1` contributes `X` on its free deformations, `X[2..6, 2..6]` when
/// axially rigid, on its own DOFs) plus the last
/// element's `dF^(eps)T X dF^(eps)`.
pub fn reduce_deformation_matrix<'a, T: Real>(
    transfer: &Transfer<T>,
    element_count: usize,
    x: impl Fn(usize) -> &'a Matrix6<T>,
) -> DMatrix<T> {
    let (dofs, d) = (transfer.dofs(), transfer.axial.dofs_per_element());
    let mut out = DMatrix::<T>::zeros(dofs, dofs);
    for e in 0..element_count - 1 {
        out.view_mut((d * e, d * e), (d, d)).copy_from(&x(e).view((6 - d, 6 - d), (d, d)));
    }
    let last = &transfer.last_element;
    let x_last = x(element_count - 1) * last;
    out.gemm(T::one(), &last.transpose(), &x_last, T::one());
    out
}

/// Assemble eq. (14): `M^(q)` and `C^(q)/Q` by [`reduce_nodal_matrix`], `K^(q)` by
/// [`reduce_deformation_matrix`].
pub fn system_matrices<T: Real>(elements: &[Element<T>], transfer: &Transfer<T>) -> SystemMatrices<T> {
    let n = elements.len();
    SystemMatrices {
        mass: reduce_nodal_matrix(transfer, n, |e| &elements[e].mass),
        coriolis_per_flow: reduce_nodal_matrix(transfer, n, |e| &elements[e].coriolis_per_flow),
        stiffness: reduce_deformation_matrix(transfer, n, |e| &elements[e].stiffness),
    }
}
