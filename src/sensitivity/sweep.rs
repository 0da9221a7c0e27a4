//! The paper's Figure 2: omega and z and their hand-derived derivatives over a range of one
//! parameter, with the central-difference slopes between neighbouring points (the crosses).

use super::hand::HandSensitivity;
use super::parameter::Parameter;
use super::shape_rates::ShapeRate;
use crate::analysis::{analyze_with_state, AnalysisError, Options};
use crate::tube::{shown, Invalid, Tube};

/// Most points of one sweep (each is a full analysis with derivatives).
pub const MAX_STEPS: usize = 10_000;

/// One point of a sweep (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepPoint {
    /// The parameter value as a factor of its nominal value.
    pub factor: f64,
    /// The parameter value (m or rad).
    pub value: f64,
    /// Drive frequency (rad/s).
    pub omega: f64,
    /// Hand-derived `d omega / dp`.
    pub d_omega: f64,
    /// Central-difference slope of omega between the neighbouring points (none at the ends).
    pub d_omega_difference: Option<f64>,
    /// Measurement sensitivity (rad s/kg).
    pub z: f64,
    /// Hand-derived `dz/dp`.
    pub d_z: f64,
    /// Central-difference slope of z between the neighbouring points.
    pub d_z_difference: Option<f64>,
}

/// A point of a sweep whose analysis failed (the others are still swept).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepFailure {
    /// The parameter value as a factor of its nominal value.
    pub factor: f64,
    /// The parameter value (m or rad).
    pub value: f64,
    /// Why the analysis failed there.
    pub cause: AnalysisError,
}

/// A sweep: the points analysed, and those whose analysis failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The analysed points, in the order of the factors.
    pub points: Vec<SweepPoint>,
    /// The points whose analysis failed.
    pub failures: Vec<SweepFailure>,
}

/// Why a sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The analysis failed at every point (the first failure).
    #[error("at {parameter} = {} (factor {}), as at every other point: {cause}", shown(*.value), shown(*.factor))]
    Analysis {
        /// Parameter name.
        parameter: String,
        /// Its value there.
        value: f64,
        /// The factor.
        factor: f64,
        /// The failure.
        cause: AnalysisError,
    },
    /// The parameter's nominal value is zero (a node coordinate: level with the inlet clamp,
    /// within 1e-9 of the tube's size), so factors of it are meaningless.
    #[error("{0}: its nominal value is 0{1}, so it cannot be swept by factors of it")]
    ZeroNominal(String, &'static str),
    /// A point of the range makes the tube invalid (checked for every point before any analysis).
    #[error(
        "at factor {} ({parameter} = {} {unit}) {cause}; from factor 1 the tube stays valid {} factor {}",
        shown(*.factor), shown(significant(*.value)), if *.edge < 1.0 { "down to" } else { "up to" }, shown(toward_one(*.edge))
    )]
    Invalid {
        /// Parameter name.
        parameter: String,
        /// Its unit (m or rad).
        unit: &'static str,
        /// The first invalid factor.
        factor: f64,
        /// The parameter value there.
        value: f64,
        /// What the validation said.
        cause: Invalid,
        /// The factor between 1 and `factor` nearest `factor` at which the tube is still valid.
        edge: f64,
    },
    /// Fewer than 3 or more than [`MAX_STEPS`] points, or an empty or non-finite range.
    #[error(
        "a sweep needs 3 ..= {MAX_STEPS} steps and finite factors with from < to (got {steps} steps from {} to {})",
        shown(*.from), shown(*.to)
    )]
    BadRange {
        /// Requested first factor.
        from: f64,
        /// Requested last factor.
        to: f64,
        /// Requested number of points.
        steps: usize,
    },
}

/// `x` to 6 significant digits, for messages.
fn significant(x: f64) -> f64 {
    format!("{x:.5e}").parse().unwrap_or(x)
}

/// A factor at the edge of the valid range to 6 significant digits, rounded toward 1 (the
/// valid side), so that the factor a message names is valid itself.
fn toward_one(edge: f64) -> f64 {
    let scale = 10f64.powi(5 - edge.abs().log10().floor() as i32);
    let round = if edge < 1.0 { f64::ceil } else { f64::floor };
    round(edge * scale) / scale
}

/// The value a sweep scales: the parameter's nominal value, except for a node's offset
/// component, where it is the node's coordinate measured from the inlet clamp (Figure 2 sweeps
/// the apex's height above the clamps), the offset then moving by the coordinate's change; from
/// the inlet, so that a factor moves a node by the same distance wherever the tube is placed.
pub fn swept_value(tube: &Tube<f64>, parameter: &Parameter) -> f64 {
    match *parameter {
        Parameter::NodePosition { node, axis } => {
            let mesh = tube.path.mesh();
            mesh.position(node)[axis] - mesh.position(0)[axis]
        }
        _ => parameter.nominal(tube),
    }
}

/// The tube with `parameter` at `factor` times its swept value, its values validated.
fn shaped_values(tube: &Tube<f64>, parameter: &Parameter, factor: f64) -> Result<Tube<f64>, Invalid> {
    let shaped = parameter.shaped_tube(tube, swept_value(tube, parameter) * (factor - 1.0));
    shaped.validate()?;
    Ok(shaped)
}

/// The tube with `parameter` at `factor` times its swept value, validated with its mesh (no
/// element collapsed by a node offset): a sweep's end. (A point inside the range where a node
/// passes its neighbour is left to the analysis, which refuses it: one failed point.)
pub fn shaped_at(tube: &Tube<f64>, parameter: &Parameter, factor: f64) -> Result<Tube<f64>, Invalid> {
    let shaped = shaped_values(tube, parameter, factor)?;
    shaped.validate_mesh(&shaped.path.mesh())?;
    Ok(shaped)
}

/// The factor between 1 (the nominal tube, assumed valid) and `factor` nearest `factor` at which
/// the shaped tube is still valid (bisection to rounding; `factor` itself if it is valid). The
/// validity of one dimension is an interval around its nominal value (sizes positive, walls
/// thinner than the tube, arcs up to 360 degrees), so this is the edge of the valid range.
pub fn valid_edge(tube: &Tube<f64>, parameter: &Parameter, factor: f64) -> f64 {
    let valid = |f: f64| shaped_at(tube, parameter, f).is_ok();
    if valid(factor) {
        return factor;
    }
    let (mut good, mut bad) = (1.0, factor);
    for _ in 0..200 {
        let mid = 0.5 * (good + bad);
        if mid == good || mid == bad {
            break;
        }
        if valid(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    good
}

/// Sweep `parameter` over `steps` values from `from` to `to` times its [`swept_value`], `progress`
/// told after each point. Every point is validated before the first analysis; an invalid one is
/// refused with the valid edge named. A point whose analysis fails is reported among the
/// failures and the others are swept (an error only if every point fails); the difference
/// slopes are taken where both neighbours were analysed.
pub fn sweep(
    tube: &Tube<f64>,
    parameter: &Parameter,
    from: f64,
    to: f64,
    steps: usize,
    progress: crate::Progress<'_>,
) -> Result<Sweep, SweepError> {
    if !(3..=MAX_STEPS).contains(&steps) || !from.is_finite() || !to.is_finite() || from >= to {
        return Err(SweepError::BadRange { from, to, steps });
    }
    let nominal = swept_value(tube, parameter);
    // A node coordinate the path puts level with the inlet may come out as rounding: as zero as
    // an exact 0 for a sweep by factors.
    let rounding = match parameter {
        Parameter::NodePosition { .. } => 1e-9 * tube.path.mesh().size(),
        _ => 0.0,
    };
    if nominal.abs() <= rounding {
        let why = match parameter {
            Parameter::NodePosition { .. } => " (to rounding; a node coordinate is measured from the inlet clamp)",
            _ => "",
        };
        return Err(SweepError::ZeroNominal(parameter.name(), why));
    }
    let factors: Vec<f64> = (0..steps).map(|k| from + (to - from) * k as f64 / (steps - 1) as f64).collect();
    let shaped = factors
        .iter()
        .enumerate()
        .map(|(k, &factor)| {
            let end = k == 0 || k + 1 == steps;
            let shaped = if end { shaped_at(tube, parameter, factor) } else { shaped_values(tube, parameter, factor) };
            shaped.map_err(|cause| SweepError::Invalid {
                parameter: parameter.name(),
                unit: parameter.unit(),
                factor,
                value: nominal * factor,
                cause,
                edge: valid_edge(tube, parameter, factor),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let options = Options { mode_count: tube.drive_mode };
    let mut grid: Vec<Result<SweepPoint, SweepFailure>> = Vec::with_capacity(steps);
    for (done, (&factor, shaped)) in factors.iter().zip(shaped).enumerate() {
        let (value, delta) = (nominal * factor, nominal * (factor - 1.0));
        let point =
            analyze_with_state(&shaped, parameter.shaped_mesh(tube, delta), &options).and_then(|(analysis, state)| {
                let hand = HandSensitivity::new(&shaped, &analysis, &state, analysis.phase_difference.signum())?;
                // The production (adjoint) form, whose sensors' fields take the closure from the
                // balance on long chains (the forward form's z rates lose 1e-4 at 1024 elements).
                let gradients = hand.mesh_gradients(&[], false);
                let shape = ShapeRate::new(&shaped, &analysis.mesh, parameter);
                let (d_omega, d_z) = (gradients.omega.along(&shape), gradients.z.along(&shape));
                Ok(SweepPoint {
                    factor,
                    value,
                    omega: analysis.omega,
                    d_omega,
                    d_omega_difference: None,
                    z: analysis.sensitivity,
                    d_z,
                    d_z_difference: None,
                })
            });
        grid.push(point.map_err(|cause| SweepFailure { factor, value, cause }));
        progress(done + 1);
    }
    for k in 1..steps - 1 {
        if let (Ok(before), Ok(after)) = (&grid[k - 1], &grid[k + 1]) {
            let span = after.value - before.value;
            let slopes = ((after.omega - before.omega) / span, (after.z - before.z) / span);
            if let Ok(point) = &mut grid[k] {
                (point.d_omega_difference, point.d_z_difference) = (Some(slopes.0), Some(slopes.1));
            }
        }
    }
    let (points, failures): (Vec<_>, Vec<_>) = grid.into_iter().partition(Result::is_ok);
    let points: Vec<SweepPoint> = points.into_iter().flatten().collect();
    let mut failures = failures.into_iter().filter_map(Result::err);
    if points.is_empty() {
        let SweepFailure { factor, value, cause } = failures.next().ok_or(SweepError::BadRange { from, to, steps })?;
        return Err(SweepError::Analysis { parameter: parameter.name(), value, factor, cause });
    }
    Ok(Sweep { points, failures: failures.collect() })
}
