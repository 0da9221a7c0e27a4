//! Central finite differences of the production f64 analysis, the third, formula-free check.

use crate::analysis::{analyze_mesh, Analysis, AnalysisError, Options};
use crate::sensitivity::Parameter;
use crate::tube::Tube;

/// Relative step of the central differences, near the optimum `(3 delta / |f'''|)^(1/3)` for
/// the rounding `delta` of the analysis: `omega` and `z` carry up to about `1e-11` relative
/// rounding on stiff, slender tubes (measured on random tubes), so a step of `1e-4` keeps the
/// rounding part of a difference near `5e-8 |q| / scale` and the truncation part (`h^2`) near
/// `1e-8` relative.
pub const RELATIVE_STEP: f64 = 1e-4;

/// The step used for a parameter: relative to its value for diameters, lengths and radii, to
/// the shorter of its two elements for a node position (the scale on which the shape around the
/// node changes), and `RELATIVE_STEP` rad for angles and rotations.
pub fn step(parameter: &Parameter, tube: &Tube<f64>) -> f64 {
    match *parameter {
        Parameter::NodePosition { node, .. } => RELATIVE_STEP * tube.path.mesh().shorter_chord_at(node),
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
