//! The dual-number path: the generic element, assembly and transfer code run on num-dual's
//! numbers seeded on one parameter, and the drive eigenpair refined by full Newton iterations on
//! the bordered eigen equations in dual arithmetic from the converged f64 pair. The dual parts
//! are exact derivatives and share no formula with the hand-derived path (no Nelson step).

use crate::analysis::{reduced_system, AnalysisError, DriveState, ReducedSystem};
use crate::modal::gyroscopic::{refine, Eigenpair};
use crate::modal::measurement::{along, nodal_mode, phase_difference};
use crate::scalar::Real;
use crate::sensitivity::Parameter;
use crate::tube::Tube;
use nalgebra::Complex;
use num_dual::Dual64;

/// Drive frequency `omega` (rad/s) and measurement sensitivity `z` (rad s/kg, with the sign that
/// makes the nominal value positive) of a reduced system, by the generic pipeline from the f64
/// eigenpair.
pub fn drive_quantities<T: Real>(
    tube: &Tube<f64>,
    system: &ReducedSystem<T>,
    start: &Eigenpair<f64>,
    sign: f64,
) -> Result<(T, T), AnalysisError> {
    let m = &system.matrices;
    let damping = &m.coriolis_per_flow * T::c(tube.fluid.mass_flow);
    let guess = Eigenpair {
        eigenvalue: Complex::new(T::c(start.eigenvalue.re), T::c(start.eigenvalue.im)),
        vector: start.vector.map(|c| Complex::new(T::c(c.re), T::c(c.im))),
    };
    let pair = refine(&m.mass, &damping, &m.stiffness, guess)?;
    let shape = nodal_mode(&system.transfer, &pair.vector);
    let [a, b] = tube.sensors.nodes.map(|node| along(&shape[node], &tube.sensors.direction));
    let z = phase_difference(a, b) * T::c(sign / tube.fluid.mass_flow);
    Ok((pair.eigenvalue.im, z))
}

/// `(d omega/dp, d z/dp)` by dual numbers seeded on `parameter`.
pub fn dual_derivative(
    tube: &Tube<f64>,
    state: &DriveState,
    parameter: &Parameter,
    sign: f64,
) -> Result<(f64, f64), AnalysisError> {
    let mesh = parameter.shaped_mesh(tube, Dual64::new(0.0, 1.0));
    let system = reduced_system(&mesh, &tube.material, &tube.fluid)?;
    let (omega, z) = drive_quantities(tube, &system, &state.pair, sign)?;
    Ok((omega.eps, z.eps))
}
