//! Modal analysis (section 3.4): undamped modes, the gyroscopic drive eigenpair, and the
//! measurement sensitivity (section 3.5).

pub mod gyroscopic;
pub mod lanczos;
pub mod measurement;
pub mod undamped;

/// Failure of the eigen analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalError {
    /// `M^(q)` has no Cholesky factor.
    #[error("the reduced mass matrix is not positive definite (check densities and diameters)")]
    MassNotPositiveDefinite,
    /// A non-positive eigenvalue of `K phi = omega^2 M phi`.
    #[error("the reduced stiffness matrix is not positive definite (the tube is a mechanism)")]
    StiffnessNotPositiveDefinite,
    /// faer's eigen solver reported failure.
    #[error("the eigenvalue solver did not converge")]
    EigenSolverFailed,
    /// The bordered Newton system is singular (a repeated eigenvalue coupled by the flow).
    #[error("the drive eigenvalue is repeated and coupled by the flow: the drive mode is not unique")]
    SingularNewtonSystem,
    /// Newton's method did not converge.
    #[error("the drive eigenpair did not converge (the flow is too large for the mode to stay separated)")]
    NewtonDidNotConverge,
}
