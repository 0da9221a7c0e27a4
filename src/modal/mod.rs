//! Modal analysis (section 3.4): undamped modes, the gyroscopic drive eigenpair, and the
//! measurement sensitivity (section 3.5).

pub mod centrifugal;
pub mod gyroscopic;
pub mod lanczos;
pub mod measurement;
pub mod undamped;

/// Failure of the eigen analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModalError {
    /// `M^(q)` has no Cholesky factor.
    #[error("the reduced mass matrix is not positive definite (check densities and diameters, and elements far shorter than their neighbours or nodes nearly on top of each other, which make the reduction ill-conditioned)")]
    MassNotPositiveDefinite,
    /// A non-positive eigenvalue of `K phi = omega^2 M phi`.
    #[error("the reduced stiffness matrix is not positive definite (the tube is a mechanism, or its elements are far shorter than their neighbours or nodes nearly on top of each other)")]
    StiffnessNotPositiveDefinite,
    /// faer's eigen solver reported failure.
    #[error("the eigenvalue solver did not converge")]
    EigenSolverFailed,
    /// The bordered Newton system is singular (a repeated eigenvalue coupled by the flow).
    #[error("the drive eigenvalue is repeated and coupled by the flow: the drive mode is not unique")]
    SingularNewtonSystem,
    /// The drive eigenpair iteration did not converge.
    #[error(
        "the drive eigenpair did not converge: {iteration} stopped after {iterations} iterations at a relative \
         step of {step:.1e}; likely a frequency repeated or very close to the drive frequency, which the flow \
         couples to it, or the rounding floor of a very fine mesh{}",
        nearest.map_or(String::new(), |d| format!(" (the nearest other mode found is {d:.1e} of the drive frequency away)"))
    )]
    NewtonDidNotConverge {
        /// Which iteration: the simplified Newton iteration on the chain, or full Newton.
        iteration: &'static str,
        /// Iterations done.
        iterations: usize,
        /// The last relative step of the eigenvector.
        step: f64,
        /// `min |omega_j / omega - 1|` over the other modes found, if the caller knows them.
        nearest: Option<f64>,
    },
}

impl ModalError {
    /// The error with the distance of the nearest other mode found, `min |omega_j / omega - 1|`
    /// over `others` (rad/s) from the drive frequency `omega`, where it says the iteration did not
    /// converge.
    pub fn with_nearest(self, omega: f64, others: impl Iterator<Item = f64>) -> Self {
        match self {
            ModalError::NewtonDidNotConverge { iteration, iterations, step, .. } => {
                let nearest = others.map(|w| (w / omega - 1.0).abs()).reduce(f64::min);
                ModalError::NewtonDidNotConverge { iteration, iterations, step, nearest }
            }
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::ModalError;

    /// A drive iteration that fails says which iteration, how far it got, and how close the
    /// nearest other mode is: the closest of those given, relative to the drive frequency.
    #[test]
    fn a_failed_drive_iteration_names_its_step_and_the_nearest_mode() {
        let error =
            ModalError::NewtonDidNotConverge { iteration: "full Newton", iterations: 30, step: 2.5e-7, nearest: None };
        let message = error.with_nearest(100.0, [150.0, 100.0005, 99.0].into_iter()).to_string();
        for part in
            ["full Newton stopped after 30 iterations", "relative step of 2.5e-7", "nearest other mode found is 5.0e-6"]
        {
            assert!(message.contains(part), "{part:?} missing from: {message}");
        }
    }
}
