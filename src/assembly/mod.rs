//! Assembly and reduction to the degrees of freedom (section 3.3): transfer functions (eq. 11)
//! and the reduced matrices `M^(q)`, `C^(q)`, `K^(q)` (eqs. 13-14), dense or as chain operators.

pub mod chain;
pub mod matrices;
pub mod transfer;

pub use chain::{ChainFactor, ChainSystem, ShiftedSolver};
pub use matrices::{system_matrices, SystemMatrices};
pub use transfer::{dof_count, transfer, Axial, Transfer, TransferError};
