//! First-order geometric transfer functions `dF^(u)/dq`, `dF^(eps)/dq` of eq. (11).
//!
//! Degrees of freedom `q`: deformations 2..6 of every element but the last (5 per element,
//! element `k` owns `q_k = q[5k..5k+5]`), with `eps_1 = 0` for those elements and both end nodes
//! clamped. Linearizing `eps_k = D(u^k, u^{k+1})` and `lambda . d lambda = 0` gives, node by node
//! along the flow,
//! `[D_q; 0 0 0 lambda^T] du^{k+1} = [0; I_5; 0] dq_k - [D_p; 0] du^k`, that is
//! `du^{k+1} = T_k du^k + B_k dq_k` (the propagators of this module), and the last element's six
//! deformations follow from the loop: `d eps_last = D_p du^{n-1}` (node `n` is clamped).

use crate::element::Element;
use crate::geometry::path::Node;
use crate::scalar::Real;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

/// Coordinates per node: position (3) and Euler parameters (4).
pub const NODE_COORDINATES: usize = 7;
/// Degrees of freedom per element (deformations 2..6).
pub const ELEMENT_DOFS: usize = 5;

/// `du^{k+1} = T_k du^k + B_k dq_k` for element `k < n - 1`.
#[derive(Clone, Debug)]
pub struct Propagator<T> {
    /// `T_k = -A_k^-1 [D_p; 0]` (7 x 7): how the upstream node's motion carries over.
    pub upstream: SMatrix<T, 7, 7>,
    /// `B_k = A_k^-1 [0; I_5; 0]` (7 x 5): how the element's own DOFs move its end node.
    pub dofs: SMatrix<T, 7, 5>,
    /// `A_k^-1`, with `A_k = [D_q; 0 0 0 lambda^T]` (7 x 7).
    pub inverse: SMatrix<T, 7, 7>,
}

/// The linearized kinematics of the reduced system.
#[derive(Clone, Debug)]
pub struct Transfer<T> {
    /// One propagator per element but the last, in flow order.
    pub propagators: Vec<Propagator<T>>,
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
    let mut propagators = Vec::with_capacity(n - 1);
    for (k, element) in elements[..n - 1].iter().enumerate() {
        let mut local = SMatrix::<T, 7, 7>::zeros();
        local.fixed_view_mut::<6, 7>(0, 0).copy_from(&element.jacobian.fixed_columns::<7>(7));
        local.fixed_view_mut::<1, 4>(6, 3).copy_from(&nodes[k + 1].euler.transpose());
        let inverse = local.try_inverse().ok_or(TransferError::SingularElement { element: k })?;
        let upstream = -inverse.fixed_columns::<6>(0) * element.jacobian.fixed_columns::<7>(0);
        let dofs = inverse.fixed_columns::<5>(1).into_owned();
        propagators.push(Propagator { upstream, dofs, inverse });
    }
    // d eps_last = D_p du^{n-1}, du^{n-1} = sum_k T_{n-2} ... T_{k+1} B_k dq_k: sweep upstream.
    let dofs = dof_count(n);
    let mut last_element = DMatrix::<T>::zeros(6, dofs);
    let mut carry: SMatrix<T, 6, 7> = elements[n - 1].jacobian.fixed_columns::<7>(0).into_owned();
    for (k, p) in propagators.iter().enumerate().rev() {
        last_element.view_mut((0, ELEMENT_DOFS * k), (6, ELEMENT_DOFS)).copy_from(&(carry * p.dofs));
        carry *= p.upstream;
    }
    Ok(Transfer { propagators, last_element })
}

impl<T: Real> Transfer<T> {
    /// Number of degrees of freedom.
    pub fn dofs(&self) -> usize {
        ELEMENT_DOFS * self.propagators.len()
    }

    /// Nodal coordinate rates `du = dF^(u)/dq dq` of all `n + 1` nodes (eq. 17 for a mode),
    /// by the forward sweep `du^{k+1} = T_k du^k + B_k dq_k`; the clamped end nodes are zero.
    pub fn nodal_motion(&self, q: &DVector<T>) -> Vec<SVector<T, 7>> {
        let mut motion = Vec::with_capacity(self.propagators.len() + 2);
        let mut node = SVector::<T, 7>::zeros();
        motion.push(node);
        for (k, p) in self.propagators.iter().enumerate() {
            node = p.upstream * node + p.dofs * q.fixed_rows::<ELEMENT_DOFS>(ELEMENT_DOFS * k);
            motion.push(node);
        }
        motion.push(SVector::zeros());
        motion
    }

    /// The adjoint sweep `dF^(u)T y` for nodal vectors `y` (7 per node, `n + 1` nodes):
    /// `w_{n-1} = y_{n-1}`, `w_j = y_j + T_j^T w_{j+1}`, and block `k` of the result is `B_k^T w_{k+1}`.
    pub fn adjoint(&self, y: &[SVector<T, 7>]) -> DVector<T> {
        let free = self.propagators.len();
        let mut out = DVector::<T>::zeros(self.dofs());
        let mut w = y[free];
        for k in (0..free).rev() {
            out.fixed_rows_mut::<ELEMENT_DOFS>(ELEMENT_DOFS * k).copy_from(&(self.propagators[k].dofs.transpose() * w));
            if k > 0 {
                w = y[k] + self.propagators[k].upstream.transpose() * w;
            }
        }
        out
    }

    /// The dense `dF^(u)/dq` (7 (n + 1) x 5 (n - 1)), column by column (for inspection and tests).
    pub fn nodal_matrix(&self) -> DMatrix<T> {
        let dofs = self.dofs();
        let mut matrix = DMatrix::<T>::zeros(NODE_COORDINATES * (self.propagators.len() + 2), dofs);
        for j in 0..dofs {
            let unit = DVector::from_fn(dofs, |i, _| if i == j { T::one() } else { T::zero() });
            for (node, u) in self.nodal_motion(&unit).iter().enumerate() {
                matrix.view_mut((NODE_COORDINATES * node, j), (NODE_COORDINATES, 1)).copy_from(u);
            }
        }
        matrix
    }
}
