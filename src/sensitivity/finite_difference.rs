//! Central finite differences of the production f64 analysis, the third, formula-free check.

use crate::analysis::{analyze_mesh_converged, Analysis, AnalysisError, Options};
use crate::sensitivity::{Dimension, Parameter};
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
/// of the wall, not of the diameter), the value for lengths and radii, 1 rad for rolls and
/// rotations, and the smaller of the angle and 1 rad for an arc's angle (a step of 1e-3 rad
/// on an arc of 1e-4 rad would take it through zero).
pub fn step(parameter: &Parameter, tube: &Tube<f64>) -> f64 {
    match *parameter {
        Parameter::Segment { dimension: Dimension::Angle, .. } => {
            RELATIVE_STEP * parameter.nominal(tube).abs().min(1.0)
        }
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

/// A Richardson-extrapolated central difference and the samples it was formed from.
#[derive(Clone, Debug, PartialEq)]
pub struct Difference {
    /// The derivatives `(4 D(h/2) - D(h)) / 3`, `D(s) = (f(p + s) - f(p - s)) / 2s`.
    pub rates: Vec<f64>,
    /// The values at `p - h`, `p - h/2`, `p + h/2` and `p + h`.
    pub samples: [Vec<f64>; 4],
}

impl Difference {
    /// The rounding of the samples, measured two ways, the smaller taken: the fourth difference
    /// with the values `base` at `p`, `|f(p-h) - 4 f(p-h/2) + 6 f(p) - 4 f(p+h/2) + f(p+h)| /
    /// sqrt(70)`, and the odd part's third difference, `|f(p+h) - f(p-h) - 2 (f(p+h/2) -
    /// f(p-h/2))| / sqrt(10)`. Each is about the rounding of one sample where that is
    /// independent from sample to sample (a re-meshed arc); a smooth `f` adds only `(h/2)^4` times
    /// its fourth derivative to the first (1e-13 of `f` at the relative step 1e-3) and `h^3 / 4`
    /// times its third to the second (nothing where `f` is even about `p`, as a rate that is 0
    /// by symmetry has it); near a kink or a mode crossing within the step both are large, and
    /// the differences resolve nothing there.
    pub fn noise(&self, base: &[f64]) -> Vec<f64> {
        let [a, b, c, d] = &self.samples;
        (0..base.len())
            .map(|i| {
                let even = (a[i] - 4.0 * b[i] + 6.0 * base[i] - 4.0 * c[i] + d[i]).abs() / 70f64.sqrt();
                let odd = (d[i] - a[i] - 2.0 * (c[i] - b[i])).abs() / 10f64.sqrt();
                even.min(odd)
            })
            .collect()
    }
}

/// Derivatives of the quantities `values` of the analysis (with `options`, its modes converged
/// to their shapes: [`analyze_mesh_converged`]) by central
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
) -> Result<Difference, AnalysisError> {
    let at = |delta: f64| analyze_mesh_converged(tube, parameter.shaped_mesh(tube, delta), options).map(|a| values(&a));
    let samples = [at(-h)?, at(-0.5 * h)?, at(0.5 * h)?, at(h)?];
    let [a, b, c, d] = &samples;
    let rates = (0..a.len())
        .map(|i| {
            let (coarse, fine) = ((d[i] - a[i]) / (2.0 * h), (c[i] - b[i]) / h);
            (4.0 * fine - coarse) / 3.0
        })
        .collect();
    Ok(Difference { rates, samples })
}

#[cfg(test)]
mod tests {
    use super::Difference;

    /// The samples' rounding as measured: on a smooth function only a little of its curvature
    /// (5e-15 for sin at h = 1e-3), their alternating error where they carry one, a kink within
    /// the step (which the differences cannot resolve) as large, and on a function even about
    /// the point (strongly curved on the step's scale) its rounding alone.
    #[test]
    fn the_noise_is_the_rounding_of_the_samples() {
        let (x, h) = (0.7_f64, 1e-3);
        let at = |f: &dyn Fn(f64) -> f64| Difference {
            rates: Vec::new(),
            samples: [-h, -0.5 * h, 0.5 * h, h].map(|s| vec![f(x + s)]),
        };
        let smooth = at(&|t: f64| t.sin()).noise(&[x.sin()])[0];
        assert!(smooth < 1e-14, "smooth {smooth:e}");
        let k = std::cell::Cell::new(0);
        let noisy = at(&|t: f64| {
            k.set(k.get() + 1);
            t.sin() + 1e-12 * [1.0, -1.0][k.get() % 2]
        })
        .noise(&[x.sin() + 1e-12])[0];
        assert!((5e-13..5e-12).contains(&noisy), "noisy {noisy:e}");
        let kink = at(&|t: f64| (t - x - 0.2 * h).abs()).noise(&[0.2 * h])[0];
        assert!(kink > 1e-5, "kink {kink:e}");
        // Even about the point (a rate that is 0 by symmetry): curved on the step's scale, yet
        // only its rounding counts, through the odd part.
        let even = at(&|t: f64| 1.0 / (1e-6 + (t - x).powi(2))).noise(&[1e6])[0];
        assert!(even < 1e-9 * 1e6, "even {even:e}");
    }
}
