//! Modal analysis (section 3.4): undamped modes, the gyroscopic drive eigenpair, and the
//! measurement sensitivity (section 3.5).

pub mod centrifugal;
pub mod counted;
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
         step of {step:.1e} (and, unless the drive frequency is repeated, counting to the drive mode's frequency did \
         not find it either); {}",
        likely_cause(*nearest)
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

/// Below this distance of the nearest other mode (relative), a failed drive iteration is put
/// down to that mode.
const CLOSE_MODE: f64 = 1e-3;

/// Below this distance the nearest mode is the drive frequency's repeated partner (the
/// analysis's `REPEATED_FREQUENCY_TOLERANCE`).
const REPEATED: f64 = 1e-6;

/// The likely cause of a failed drive iteration, from the distance of the nearest other mode.
fn likely_cause(nearest: Option<f64>) -> String {
    match nearest {
        Some(d) if d < REPEATED => format!(
            "the drive frequency is repeated (its partner {d:.1e} of it away, as in a straight tube's two planes), \
             and a repeated drive frequency is not counted to: the flow is likely far beyond the small-flow model \
             (see its `v^2 term dropped` estimate)"
        ),
        Some(d) if d < CLOSE_MODE => format!(
            "likely the mode {d:.1e} of the drive frequency away, which the flow couples to it (a gyroscopic pair), \
             or the rounding floor of a very fine mesh"
        ),
        Some(d) => format!(
            "the nearest other mode found is {d:.1e} of the drive frequency away, so likely a flow that couples the \
             modes far more than the small-flow model allows (see its `v^2 term dropped` estimate), or the \
             rounding floor of a very fine mesh"
        ),
        None => "likely a frequency very close to the drive frequency, which the flow couples to it, a flow far \
                 beyond the small-flow model, or the rounding floor of a very fine mesh"
            .into(),
    }
}

/// `min |omega_j / omega - 1|` over `others` (rad/s): how close the nearest of them is to
/// `omega`, relative; `None` without others.
pub fn nearest_distance(omega: f64, others: impl Iterator<Item = f64>) -> Option<f64> {
    others.map(|w| (w / omega - 1.0).abs()).reduce(f64::min)
}

impl ModalError {
    /// The error with the distance of the nearest other mode found, `min |omega_j / omega - 1|`
    /// over `others` (rad/s) from the drive frequency `omega`, where it says the iteration did not
    /// converge.
    pub fn with_nearest(self, omega: f64, others: impl Iterator<Item = f64>) -> Self {
        match self {
            ModalError::NewtonDidNotConverge { iteration, iterations, step, .. } => {
                let nearest = nearest_distance(omega, others);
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
        let message = error.clone().with_nearest(100.0, [150.0, 100.0005, 99.0].into_iter()).to_string();
        for part in
            ["full Newton stopped after 30 iterations", "relative step of 2.5e-7", "the mode 5.0e-6 of the drive"]
        {
            assert!(message.contains(part), "{part:?} missing from: {message}");
        }
        // A mode 77 % away is no close partner: the flow is named instead.
        let message = error.with_nearest(100.0, [177.0].into_iter()).to_string();
        for part in ["nearest other mode found is 7.7e-1", "small-flow model"] {
            assert!(message.contains(part), "{part:?} missing from: {message}");
        }
        assert!(!message.contains("gyroscopic pair"), "{message}");
    }
}
