//! Central finite differences of the production f64 analysis, the third, formula-free check.

use crate::analysis::{analyze_mesh, Analysis, AnalysisError, Options};
use crate::sensitivity::Parameter;
use crate::tube::Tube;

/// Relative step of the central differences. With the Richardson extrapolation of
/// [`central_difference`] the truncation error is `O(h^4)`: about `1e-12` relative at this
/// step on the scale over which the quantity changes, so that the rounding part, about
/// `3 delta / (2 h)` for the rounding `delta` of the analysis, sets the accuracy. `omega` and
/// `z` carry `1e-13` to `1e-12` relative rounding on fine meshes (a 256-element U), which at a
/// step of `1e-4` (the value before) put differences along node positions `1e-4` off, a false
/// FAIL; at `1e-3` they are within `1e-5` there, and the fixtures' checks pass as before.
pub const RELATIVE_STEP: f64 = 1e-3;

/// The step used for a parameter: `RELATIVE_STEP` times the scale over which the shape changes
/// with it: the shorter of its two elements for a node position, the wall `d_o - d_i` (or the
/// diameter, if smaller) for a diameter (a thin wall's area and stiffness change on the scale
/// of the wall, not of the diameter), the value for lengths and radii, and 1 rad for angles
/// and rotations.
pub fn step(parameter: &Parameter, tube: &Tube<f64>) -> f64 {
    match *parameter {
        Parameter::NodePosition { node, .. } => RELATIVE_STEP * tube.path.mesh().shorter_chord_at(node),
        Parameter::Section { segment, .. } => {
            let segments = &tube.path.segments;
            let changed = segment.map_or(0..segments.len(), |k| k..k + 1);
            let wall = segments[changed].iter().map(|s| s.section.outer_diameter - s.section.inner_diameter);
            RELATIVE_STEP * wall.fold(parameter.nominal(tube).abs(), f64::min)
        }
        _ if parameter.unit() == "rad" => RELATIVE_STEP,
        _ => RELATIVE_STEP * parameter.nominal(tube).abs(),
    }
}

/// Central difference `(f(p + h) - f(p - h)) / 2h` of the quantities `values` of the analysis.
fn central(
    tube: &Tube<f64>,
    parameter: &Parameter,
    h: f64,
    options: &Options,
    values: &dyn Fn(&Analysis) -> Vec<f64>,
) -> Result<Vec<f64>, AnalysisError> {
    let side = |delta: f64| analyze_mesh(tube, parameter.shaped_mesh(tube, delta), options).map(|a| values(&a));
    let (plus, minus) = (side(h)?, side(-h)?);
    Ok(plus.iter().zip(&minus).map(|(p, m)| (p - m) / (2.0 * h)).collect())
}

/// Derivatives of the quantities `values` of the analysis (with `options`) by central
/// differences with steps `h` and `h/2`, Richardson-extrapolated (`(4 D(h/2) - D(h)) / 3`): the
/// truncation error drops from `O(h^2)` to `O(h^4)`, which matters near mode crossings, where
/// the curvature is large; the rounding grows to about three times that of one difference,
/// `3 delta / (2 h)`.
pub fn central_difference(
    tube: &Tube<f64>,
    parameter: &Parameter,
    h: f64,
    options: &Options,
    values: &dyn Fn(&Analysis) -> Vec<f64>,
) -> Result<Vec<f64>, AnalysisError> {
    let (coarse, fine) =
        (central(tube, parameter, h, options, values)?, central(tube, parameter, 0.5 * h, options, values)?);
    Ok(coarse.iter().zip(&fine).map(|(c, f)| (4.0 * f - c) / 3.0).collect())
}
