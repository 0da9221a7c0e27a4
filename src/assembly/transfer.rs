//! First-order geometric transfer functions `dF^(u)/dq`, `dF^(eps)/dq` of eq. (11).
//!
//! Degrees of freedom `q`: deformations 2..6 of every element but the last (5 per element,
//! element `k` owns `q[5k..5k+5]`), with `eps_1 = 0` for those elements and both end nodes
//! clamped. Linearizing `eps_k = D(u^k, u^{k+1})` and `lambda . d lambda = 0` gives, node by node
//! along the flow,
//! `[D_q; 0 0 0 lambda^T] du^{k+1} = [0; I_5; 0] dq_k - [D_p; 0] du^k`,
//! and the last element's six deformations follow from the loop: `d eps_last = D_p du^{n-1}`.

use crate::element::Element;
use crate::geometry::path::Node;
use crate::scalar::Real;
use nalgebra::{DMatrix, SMatrix};

/// Coordinates per node: position (3) and Euler parameters (4).
pub const NODE_COORDINATES: usize = 7;
/// Degrees of freedom per element (deformations 2..6).
pub const ELEMENT_DOFS: usize = 5;

/// The linearized kinematics of the reduced system.
#[derive(Clone, Debug)]
pub struct Transfer<T> {
    /// `dF^(u)/dq` (7 (n + 1) x 5 (n - 1)): nodal coordinates per DOF; clamped rows are zero.
    pub nodal: DMatrix<T>,
    /// `dF^(eps)/dq` of the last element (6 x 5 (n - 1)); every other element's is a selection.
    pub last_element: DMatrix<T>,
}

/// Error of the kinematic reduction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransferError {
    /// The local 7 x 7 kinematic system of an element is singular (degenerate geometry).
    #[error("element {element}: its deformations do not determine its end node (degenerate element)")]
    SingularElement {
        /// Element index.
        element: usize,
    },
    /// Fewer than two elements: no loop to close.
    #[error("the tube needs at least 2 elements, it has {0}")]
    TooFewElements(usize),
}

/// Number of degrees of freedom of a tube of `elements` elements.
pub fn dof_count(elements: usize) -> usize {
    ELEMENT_DOFS * elements.saturating_sub(1)
}

/// Compute the transfer functions of eq. (11) for `nodes` and their `elements`.
pub fn transfer<T: Real>(nodes: &[Node<T>], elements: &[Element<T>]) -> Result<Transfer<T>, TransferError> {
    let n = elements.len();
    if n < 2 {
        return Err(TransferError::TooFewElements(n));
    }
    let dofs = dof_count(n);
    let mut nodal = DMatrix::<T>::zeros(NODE_COORDINATES * (n + 1), dofs);
    for (k, element) in elements[..n - 1].iter().enumerate() {
        let mut local = SMatrix::<T, 7, 7>::zeros();
        local.fixed_view_mut::<6, 7>(0, 0).copy_from(&element.jacobian.fixed_columns::<7>(7));
        local.fixed_view_mut::<1, 4>(6, 3).copy_from(&nodes[k + 1].euler.transpose());
        let inverse = local.try_inverse().ok_or(TransferError::SingularElement { element: k })?;
        // Node k+1 depends on the DOFs of elements 0..=k only.
        let cols = ELEMENT_DOFS * (k + 1);
        let mut rhs = DMatrix::<T>::zeros(7, cols);
        let upstream = nodal.view((NODE_COORDINATES * k, 0), (NODE_COORDINATES, cols));
        rhs.view_mut((0, 0), (6, cols)).gemm(-T::one(), &element.jacobian.fixed_columns::<7>(0), &upstream, T::zero());
        for i in 0..ELEMENT_DOFS {
            rhs[(1 + i, ELEMENT_DOFS * k + i)] += T::one();
        }
        let mut downstream = nodal.view_mut((NODE_COORDINATES * (k + 1), 0), (NODE_COORDINATES, cols));
        downstream.gemm(T::one(), &inverse, &rhs, T::zero());
    }
    let last = &elements[n - 1];
    let mut last_element = DMatrix::<T>::zeros(6, dofs);
    let upstream = nodal.view((NODE_COORDINATES * (n - 1), 0), (NODE_COORDINATES, dofs));
    last_element.gemm(T::one(), &last.jacobian.fixed_columns::<7>(0), &upstream, T::zero());
    Ok(Transfer { nodal, last_element })
}
