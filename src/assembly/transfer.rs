//! First-order geometric transfer functions `dF^(u)/dq`, `dF^(eps)/dq` of eq. (11).
//!
//! Degrees of freedom `q`: the deformations of every element but the last that the model keeps
//! free ([`Axial`]): 2..6 in the paper's reduction (`eps_1 = 0`, axially rigid, 5 per element),
//! 1..6 with axial flexibility (6 per element); element `k` owns `q_k = q[d k..d k + d]`, and
//! both end nodes are clamped. Linearizing `eps_k = D(u^k, u^{k+1})` and
//! `lambda . d lambda = 0` gives, node by node along the flow,
//! `[D_q; 0 0 0 lambda^T] du^{k+1} = [S; 0] dq_k - [D_p; 0] du^k` (`S` selects the free
//! deformations), that is `du^{k+1} = T_k du^k + B_k dq_k` (the propagators of this module), and
//! the last element's six deformations follow from the loop: `d eps_last = D_p du^{n-1}` (node
//! `n` is clamped).

use crate::element::Element;
use crate::geometry::path::Node;
use crate::scalar::Real;
use nalgebra::{DMatrix, DVector, SMatrix, SMatrixView, SVector};

/// Coordinates per node: position (3) and Euler parameters (4).
pub const NODE_COORDINATES: usize = 7;

/// Which deformations of the elements but the last are degrees of freedom.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Axial {
    /// The paper's reduction: `eps_1 = 0` (axially rigid), deformations 2..6 free.
    #[default]
    Rigid,
    /// `eps_1` kept with its stiffness `E A / l^0` (eq. 5): deformations 1..6 free, so the
    /// model converges to the classical (axially flexible) beam under refinement.
    Flexible,
}

impl Axial {
    /// Degrees of freedom per element: 5 (rigid) or 6 (flexible).
    pub fn dofs_per_element(self) -> usize {
        match self {
            Axial::Rigid => 5,
            Axial::Flexible => 6,
        }
    }

    /// The tube-file spelling (`[model] axial`).
    pub fn name(self) -> &'static str {
        match self {
            Axial::Rigid => "rigid",
            Axial::Flexible => "flexible",
        }
    }
}

/// Run `$body` with the const `$d` bound to the DOFs per element of `$axial` (5 or 6), so that
/// the element blocks keep fixed sizes in either model.
macro_rules! per_element_dofs {
    ($axial:expr, $d:ident => $body:expr) => {
        match $axial {
            $crate::assembly::transfer::Axial::Rigid => {
                const $d: usize = 5;
                $body
            }
            $crate::assembly::transfer::Axial::Flexible => {
                const $d: usize = 6;
                $body
            }
        }
    };
}
pub(crate) use per_element_dofs;

/// `du^{k+1} = T_k du^k + B_k dq_k` for element `k < n - 1`.
#[derive(Clone, Debug)]
pub struct Propagator<T> {
    /// `T_k = -A_k^-1 [D_p; 0]` (7 x 7): how the upstream node's motion carries over.
    pub upstream: SMatrix<T, 7, 7>,
    /// `A_k^-1`, with `A_k = [D_q; 0 0 0 lambda^T]` (7 x 7); its columns `6 - d..6` are
    /// `B_k = A_k^-1 [S; 0]` ([`dof_columns`]).
    pub inverse: SMatrix<T, 7, 7>,
}

/// `B_k` from `A_k^-1` (or its rate from `d(A_k^-1)`): the last `D` of its first six columns,
/// those of the free deformations, as a view (no copy in the sweeps).
pub fn dof_columns<N: nalgebra::Scalar, const D: usize>(inverse: &SMatrix<N, 7, 7>) -> SMatrixView<'_, N, 7, D> {
    inverse.fixed_columns::<D>(6 - D)
}

/// The linearized kinematics of the reduced system.
#[derive(Clone, Debug)]
pub struct Transfer<T> {
    /// Which deformations are DOFs.
    pub axial: Axial,
    /// One propagator per element but the last, in flow order.
    pub propagators: Vec<Propagator<T>>,
    /// `dF^(eps)/dq` of the last element (6 x d (n - 1)); every other element's is a selection.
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
pub fn dof_count(elements: usize, axial: Axial) -> usize {
    axial.dofs_per_element() * elements.saturating_sub(1)
}

/// Compute the transfer functions of eq. (11) for `nodes` and their `elements`.
pub fn transfer<T: Real>(
    nodes: &[Node<T>],
    elements: &[Element<T>],
    axial: Axial,
) -> Result<Transfer<T>, TransferError> {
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
        propagators.push(Propagator { upstream, inverse });
    }
    // d eps_last = D_p du^{n-1}, du^{n-1} = sum_k T_{n-2} ... T_{k+1} B_k dq_k: sweep upstream.
    let d = axial.dofs_per_element();
    let mut last_element = DMatrix::<T>::zeros(6, dof_count(n, axial));
    let mut carry: SMatrix<T, 6, 7> = elements[n - 1].jacobian.fixed_columns::<7>(0).into_owned();
    for (k, p) in propagators.iter().enumerate().rev() {
        let b = p.inverse.columns(6 - d, d);
        last_element.view_mut((0, d * k), (6, d)).copy_from(&(carry * b));
        carry *= p.upstream;
    }
    Ok(Transfer { axial, propagators, last_element })
}

impl<T: nalgebra::Scalar + Copy> Transfer<T> {
    /// The transfer functions with `f` applied to every number (for example the value parts of
    /// dual numbers).
    pub fn map<U: nalgebra::Scalar>(&self, f: impl Fn(T) -> U) -> Transfer<U> {
        Transfer {
            axial: self.axial,
            propagators: self
                .propagators
                .iter()
                .map(|p| Propagator { upstream: p.upstream.map(&f), inverse: p.inverse.map(&f) })
                .collect(),
            last_element: self.last_element.map(&f),
        }
    }
}

impl<T: Real> Transfer<T> {
    /// Number of degrees of freedom.
    pub fn dofs(&self) -> usize {
        self.axial.dofs_per_element() * self.propagators.len()
    }

    /// Nodal coordinate rates `du = dF^(u)/dq dq` of all `n + 1` nodes (eq. 17 for a mode),
    /// by the forward sweep `du^{k+1} = T_k du^k + B_k dq_k`; the clamped end nodes are zero.
    pub fn nodal_motion(&self, q: &DVector<T>) -> Vec<SVector<T, 7>> {
        per_element_dofs!(self.axial, D => self.nodal_motion_blocks::<D>(q))
    }

    fn nodal_motion_blocks<const D: usize>(&self, q: &DVector<T>) -> Vec<SVector<T, 7>> {
        let mut motion = Vec::with_capacity(self.propagators.len() + 2);
        let mut node = SVector::<T, 7>::zeros();
        motion.push(node);
        for (k, p) in self.propagators.iter().enumerate() {
            node = p.upstream * node + dof_columns::<T, D>(&p.inverse) * q.fixed_rows::<D>(D * k);
            motion.push(node);
        }
        motion.push(SVector::zeros());
        motion
    }

    /// The adjoint sweep `dF^(u)T y` for nodal vectors `y` (7 per node, `n + 1` nodes):
    /// `w_{n-1} = y_{n-1}`, `w_j = y_j + T_j^T w_{j+1}`, and block `k` of the result is `B_k^T w_{k+1}`.
    pub fn adjoint(&self, y: &[SVector<T, 7>]) -> DVector<T> {
        per_element_dofs!(self.axial, D => self.adjoint_blocks::<D>(y))
    }

    fn adjoint_blocks<const D: usize>(&self, y: &[SVector<T, 7>]) -> DVector<T> {
        let free = self.propagators.len();
        let mut out = DVector::<T>::zeros(self.dofs());
        let mut w = y[free];
        for k in (0..free).rev() {
            let p = &self.propagators[k];
            out.fixed_rows_mut::<D>(D * k).copy_from(&(dof_columns::<T, D>(&p.inverse).transpose() * w));
            if k > 0 {
                w = y[k] + p.upstream.transpose() * w;
            }
        }
        out
    }

    /// The dense `dF^(u)/dq` (7 (n + 1) x d (n - 1)), column by column (for inspection and tests).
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
