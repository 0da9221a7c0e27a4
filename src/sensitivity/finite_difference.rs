//! Central finite differences of the production f64 analysis, the third, formula-free check.

use crate::analysis::{analyze_mesh, AnalysisError, Options};
use crate::sensitivity::Parameter;
use crate::tube::Tube;

/// Relative step of the central differences: about the cube root of the rounding error of
/// `omega` and `z` (1e-15 relative), balancing truncation `h^2` against rounding `eps / h`.
pub const RELATIVE_STEP: f64 = 1e-5;

/// The step used for a parameter: relative to its value for diameters, lengths and radii, to
/// the tube's size for node positions, and `RELATIVE_STEP` rad for angles and rotations.
pub fn step(parameter: &Parameter, tube: &Tube<f64>) -> f64 {
    match parameter {
        Parameter::NodePosition { .. } => {
            let nodes = tube.path.mesh().nodes;
            let size = nodes.iter().map(|n| (n.position - nodes[0].position).norm()).fold(0.0, f64::max);
            RELATIVE_STEP * size
        }
        _ if parameter.unit() == "rad" => RELATIVE_STEP,
        _ => RELATIVE_STEP * parameter.nominal(tube).abs(),
    }
}

/// `(d omega/dp, d z/dp)` by central differences with step `h`: `(f(p + h) - f(p - h)) / 2h`.
pub fn central_difference(tube: &Tube<f64>, parameter: &Parameter, h: f64) -> Result<(f64, f64), AnalysisError> {
    let options = Options { mode_count: tube.drive_mode };
    let mut values = [(0.0, 0.0); 2];
    for (slot, delta) in values.iter_mut().zip([h, -h]) {
        let (analysis, _) = analyze_mesh(tube, parameter.shaped_mesh(tube, delta), &options)?;
        *slot = (analysis.omega, analysis.sensitivity);
    }
    Ok(((values[0].0 - values[1].0) / (2.0 * h), (values[0].1 - values[1].1) / (2.0 * h)))
}
