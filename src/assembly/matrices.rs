//! Reduced linear equations of motion, eqs. (13)-(14):
//! `M^(q) = DF^(x)T M^(x) DF^(x)`, `C^(q) = DF^(x)T G DF^(x)` (here per unit mass flow, so
//! `C^(q) = Q C1`), `K^(q) = DF^(eps)T K^(eps) DF^(eps)`, at the stress-free initial
//! configuration (no geometric stiffness, and the `v^2` terms dropped at small flow).

use super::transfer::{Transfer, ELEMENT_DOFS, NODE_COORDINATES};
use crate::element::{Element, ELEMENT_COORDINATES};
use crate::scalar::Real;
use nalgebra::DMatrix;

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

/// Assemble eq. (14) element by element: each element adds `DF_e^T M_e DF_e` on the DOFs its
/// nodes depend on (those of the elements upstream of it).
pub fn system_matrices<T: Real>(elements: &[Element<T>], transfer: &Transfer<T>) -> SystemMatrices<T> {
    let n = elements.len();
    let dofs = transfer.nodal.ncols();
    let mut mass = DMatrix::<T>::zeros(dofs, dofs);
    let mut coriolis = DMatrix::<T>::zeros(dofs, dofs);
    let mut work = DMatrix::<T>::zeros(ELEMENT_COORDINATES, dofs);
    for (e, element) in elements.iter().enumerate() {
        let cols = (ELEMENT_DOFS * (e + 1)).min(dofs);
        let df = transfer.nodal.view((NODE_COORDINATES * e, 0), (ELEMENT_COORDINATES, cols));
        let df_t = df.transpose();
        for (global, local) in [(&mut mass, &element.mass), (&mut coriolis, &element.coriolis_per_flow)] {
            let mut w = work.view_mut((0, 0), (ELEMENT_COORDINATES, cols));
            w.gemm(T::one(), local, &df, T::zero());
            global.view_mut((0, 0), (cols, cols)).gemm(T::one(), &df_t, &w, T::one());
        }
    }
    let mut stiffness = DMatrix::<T>::zeros(dofs, dofs);
    for (e, element) in elements[..n - 1].iter().enumerate() {
        let block = element.stiffness.fixed_view::<5, 5>(1, 1);
        stiffness.view_mut((ELEMENT_DOFS * e, ELEMENT_DOFS * e), (5, 5)).copy_from(&block);
    }
    let last = &transfer.last_element;
    let k_last = elements[n - 1].stiffness * last;
    stiffness.gemm(T::one(), &last.transpose(), &k_last, T::one());
    SystemMatrices { mass, coriolis_per_flow: coriolis, stiffness }
}
