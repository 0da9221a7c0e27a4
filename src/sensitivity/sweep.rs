//! The paper's Figure 2: omega and z and their hand-derived derivatives over a range of one
//! parameter, with the central-difference slopes between neighbouring points (the crosses).

use super::hand::HandSensitivity;
use super::parameter::{Parameter, ParameterError};
use super::shape_rates::ShapeRate;
use crate::analysis::{analyze_mesh, analyze_with_state, AnalysisError, Options};
use crate::tube::{shown, significant, Invalid, Tube};

/// The least distance of neighbouring points relative to the size of the values (the largest
/// magnitude of the range and the nominal value): closer, their difference slopes would be
/// rounding (a relative step `h` carries a relative rounding of about `1e-16 / h`).
pub const RESOLUTION: f64 = 1e-10;

/// Most points of one sweep (each is a full analysis with derivatives).
pub const MAX_STEPS: usize = 10_000;

/// The range of a sweep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Span {
    /// From the first to the second factor of the parameter's [`swept_value`].
    Factors(f64, f64),
    /// From the first to the second value of the parameter (SI: m, or rad for angles and
    /// rotations; a node coordinate measured from the inlet clamp, as [`swept_value`]): also for
    /// a parameter whose nominal value is 0 (an arc's roll, a node's rotation).
    Values(f64, f64),
}

impl Span {
    fn ends(&self) -> (f64, f64) {
        match *self {
            Span::Factors(from, to) | Span::Values(from, to) => (from, to),
        }
    }
}

/// One point of a sweep (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepPoint {
    /// The parameter value as a factor of its swept value (none where that is 0).
    pub factor: Option<f64>,
    /// The parameter value (m or rad).
    pub value: f64,
    /// Drive frequency (rad/s).
    pub omega: f64,
    /// Hand-derived `d omega / dp` (none where the drive frequency is repeated: the drive mode,
    /// a combination of the repeated set, has no rates there).
    pub d_omega: Option<f64>,
    /// Central-difference slope of omega between the neighbouring points (none at the ends).
    pub d_omega_difference: Option<f64>,
    /// Measurement sensitivity (rad s/kg).
    pub z: f64,
    /// Hand-derived `dz/dp` (none where the drive frequency is repeated).
    pub d_z: Option<f64>,
    /// Central-difference slope of z between the neighbouring points.
    pub d_z_difference: Option<f64>,
}

/// A point of a sweep whose analysis failed (the others are still swept).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepFailure {
    /// The parameter value as a factor of its swept value (none where that is 0).
    pub factor: Option<f64>,
    /// The parameter value (m or rad).
    pub value: f64,
    /// Why the analysis failed there.
    pub cause: AnalysisError,
}

/// A sweep: the points analysed, and those whose analysis failed.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The analysed points, in the order of the values.
    pub points: Vec<SweepPoint>,
    /// The points whose analysis failed.
    pub failures: Vec<SweepFailure>,
}

/// ` (factor F)` for a message, or nothing.
fn factor_note(factor: Option<f64>) -> String {
    // Nine digits: a factor found by bisection has seventeen.
    factor.map_or_else(String::new, |f| format!(" (factor {})", shown(significant(f, 9))))
}

/// Why a sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The analysis failed at every point (the first failure, and how many of the others
    /// failed otherwise).
    #[error(
        "at {parameter} = {}{}, {}: {cause}",
        shown(*.value),
        factor_note(*.factor),
        match *.otherwise {
            0 => "as at every other point".to_string(),
            n => format!("and at every other point ({n} of them for other reasons)"),
        }
    )]
    Analysis {
        /// Parameter name.
        parameter: String,
        /// Its value there.
        value: f64,
        /// The factor.
        factor: Option<f64>,
        /// The failure.
        cause: AnalysisError,
        /// The other points whose failure differs from it.
        otherwise: usize,
    },
    /// The parameter's nominal value is zero (a node coordinate: level with the inlet clamp,
    /// within 1e-9 of the tube's size), so factors of it are meaningless ([`Span::Values`]
    /// sweeps it).
    #[error("{0}: its nominal value is 0{1}, so it cannot be swept by factors of it")]
    ZeroNominal(String, &'static str),
    /// The parameter has no one value to sweep.
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    /// A point of the range makes the tube invalid (checked for every point before any analysis).
    #[error(
        "at {parameter} = {} {unit}{} {cause}; from its nominal value the tube stays valid {} {} {unit}{}",
        shown(significant(*.value, 6)), factor_note(*.factor), if *.edge < *.nominal { "down to" } else { "up to" },
        shown(*.edge), factor_note(*.edge_factor)
    )]
    Invalid {
        /// Parameter name.
        parameter: String,
        /// Its unit (m or rad).
        unit: &'static str,
        /// The first invalid value.
        value: f64,
        /// Its factor (a sweep by factors).
        factor: Option<f64>,
        /// What the validation said.
        cause: Box<Invalid>,
        /// The swept value at the nominal tube.
        nominal: f64,
        /// The value between the nominal one and `value` nearest `value` at which the tube is
        /// still valid, to 6 significant digits rounded toward the nominal (valid itself).
        edge: f64,
        /// Its factor (a sweep by factors).
        edge_factor: Option<f64>,
    },
    /// Fewer than 3 or more than [`MAX_STEPS`] points, or an empty or non-finite range.
    #[error(
        "a sweep needs 3 ..= {MAX_STEPS} steps and finite ends with from < to (got {steps} steps from {} to {})",
        shown(*.from), shown(*.to)
    )]
    BadRange {
        /// Requested first end.
        from: f64,
        /// Requested last end.
        to: f64,
        /// Requested number of points.
        steps: usize,
    },
    /// Neighbouring points closer than [`RESOLUTION`] of the values' size.
    #[error(
        "{steps} steps from {} to {} put neighbouring points of {parameter} closer than 1e-10 of its size (at {} {unit}): their differences would be rounding",
        shown(*.from), shown(*.to), shown(*.value)
    )]
    Unresolved {
        /// Parameter name.
        parameter: String,
        /// Its unit.
        unit: &'static str,
        /// Requested first end.
        from: f64,
        /// Requested last end.
        to: f64,
        /// Requested number of points.
        steps: usize,
        /// The value two neighbours share.
        value: f64,
    },
}

/// `edge` to 6 significant digits, rounded toward `inside` (the valid side), so that the value
/// a message names is valid itself.
fn toward(edge: f64, inside: f64) -> f64 {
    if edge == 0.0 || !edge.is_finite() {
        return edge;
    }
    let scale = 10f64.powi(5 - edge.abs().log10().floor() as i32);
    let round = if edge < inside { f64::ceil } else { f64::floor };
    let rounded = round(edge * scale) / scale;
    // Rounding may not cross the valid side's value itself.
    if (rounded - inside) * (edge - inside) < 0.0 {
        inside
    } else {
        rounded
    }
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

/// A point of a sweep: its parameter changed by an amount, or set to a value.
#[derive(Clone, Copy, Debug)]
enum Change {
    /// By this much (SI) from the nominal value.
    By(f64),
    /// To this value (SI), exactly ([`Parameter::valued_tube`]).
    To(f64),
}

/// The tube with `parameter` changed as `change` says, its values validated.
fn shaped_values(tube: &Tube<f64>, parameter: &Parameter, change: Change) -> Result<Tube<f64>, Invalid> {
    let shaped = match change {
        Change::By(delta) => parameter.shaped_tube(tube, delta),
        Change::To(value) => parameter.valued_tube(tube, value),
    };
    shaped.validate()?;
    Ok(shaped)
}

/// [`shaped_at`] for a [`Change`].
fn shaped_end(tube: &Tube<f64>, parameter: &Parameter, change: Change) -> Result<Tube<f64>, Invalid> {
    let shaped = shaped_values(tube, parameter, change)?;
    shaped.validate_mesh(&shaped.path.mesh())?;
    Ok(shaped)
}

/// The tube with `parameter` changed by `change` (SI) from its nominal value, validated with
/// its mesh (no element collapsed by a node offset): a sweep's end. (A point inside the range
/// where a node passes its neighbour is left to the analysis, which refuses it: one failed
/// point.)
pub fn shaped_at(tube: &Tube<f64>, parameter: &Parameter, change: f64) -> Result<Tube<f64>, Invalid> {
    shaped_end(tube, parameter, Change::By(change))
}

/// The point between `inside` (valid) and `target` nearest `target` at which `valid` holds
/// (bisection to rounding; `target` itself if it is valid).
fn edge_between(valid: impl Fn(f64) -> bool, inside: f64, target: f64) -> f64 {
    if valid(target) {
        return target;
    }
    let (mut good, mut bad) = (inside, target);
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

/// The factor between 1 (the nominal tube, assumed valid) and `factor` nearest `factor` at which
/// the shaped tube is still valid (bisection to rounding; `factor` itself if it is valid). The
/// validity of one dimension is an interval around its nominal value (sizes positive, walls
/// thinner than the tube, arcs up to 360 degrees), so this is the edge of the valid range.
pub fn valid_edge(tube: &Tube<f64>, parameter: &Parameter, factor: f64) -> f64 {
    let nominal = swept_value(tube, parameter);
    edge_between(|f| shaped_at(tube, parameter, nominal * (f - 1.0)).is_ok(), 1.0, factor)
}

/// The value of `parameter` ([`swept_value`]) between its nominal one and `value` nearest
/// `value` at which the tube is still valid, as [`valid_edge`] for factors.
pub fn valid_value_edge(tube: &Tube<f64>, parameter: &Parameter, value: f64) -> f64 {
    let nominal = swept_value(tube, parameter);
    edge_between(|v| shaped_at(tube, parameter, v - nominal).is_ok(), nominal, value)
}

/// The default range of a sweep by factors.
pub const DEFAULT_FACTORS: (f64, f64) = (0.9, 1.1);

/// How far toward the edge of the valid range a default end that would leave it goes: the edge
/// itself is a degenerate tube (a wall of no thickness, an element turned by 180 degrees).
pub const DEFAULT_EDGE_SHARE: f64 = 0.9;

/// A default end of a sweep by factors taken in short of the edge of the valid range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClippedEnd {
    /// The first end (`--from`) or the last.
    pub first: bool,
    /// The default factor, which would make the tube invalid.
    pub default: f64,
    /// The factor where the valid range ends.
    pub edge: f64,
    /// The factor the sweep ends at: [`DEFAULT_EDGE_SHARE`] of the way to the edge, the way to
    /// 4 significant digits toward 1.
    pub end: f64,
}

impl ClippedEnd {
    /// What was done, for a note; `flag` names the end (`--from`, `from_`).
    pub fn describe(&self, flag: &str, parameter: &Parameter) -> String {
        format!(
            "the default {flag} {} would make the tube invalid (the valid range ends at factor {:.6}); the sweep of \
             {} ends at factor {}, {:.0} % of the way there",
            self.default,
            self.edge,
            parameter.name(),
            self.end,
            100.0 * DEFAULT_EDGE_SHARE
        )
    }
}

/// A sweep by factors from `from` to `to`, an end not given at its [`DEFAULT_FACTORS`] value or,
/// where that would make the tube invalid, in short of the edge ([`ClippedEnd`]); a given end
/// is kept (and refused by [`sweep`] if it makes the tube invalid).
pub fn factors_or_default(
    tube: &Tube<f64>,
    parameter: &Parameter,
    from: Option<f64>,
    to: Option<f64>,
) -> (Span, Vec<ClippedEnd>) {
    let mut clipped = Vec::new();
    let mut end = |given: Option<f64>, default: f64, first: bool| {
        given.unwrap_or_else(|| {
            let edge = valid_edge(tube, parameter, default);
            if edge == default {
                return default;
            }
            // The way from 1 to 4 significant digits, rounded toward 1 (the valid side), so that
            // a range ending close to 1 keeps its end off the nominal value.
            let way = DEFAULT_EDGE_SHARE * (edge - 1.0);
            let scale = 10f64.powi(3 - way.abs().log10().floor() as i32);
            let end = 1.0 + (way * scale).trunc() / scale;
            clipped.push(ClippedEnd { first, default, edge, end });
            end
        })
    };
    let span = Span::Factors(end(from, DEFAULT_FACTORS.0, true), end(to, DEFAULT_FACTORS.1, false));
    (span, clipped)
}

/// Sweep `parameter` over `steps` points of `span`, `progress` told after each point. Every
/// point is validated before the first analysis; an invalid one is refused with the valid edge
/// named. A point whose analysis fails is reported among the failures and the others are swept
/// (an error only if every point fails); the difference slopes are taken where both neighbours
/// were analysed.
pub fn sweep(
    tube: &Tube<f64>,
    parameter: &Parameter,
    span: Span,
    steps: usize,
    progress: crate::Progress<'_>,
) -> Result<Sweep, SweepError> {
    let (from, to) = span.ends();
    if !(3..=MAX_STEPS).contains(&steps) || !from.is_finite() || !to.is_finite() || from >= to {
        return Err(SweepError::BadRange { from, to, steps });
    }
    parameter.single_value(tube)?;
    let nominal = swept_value(tube, parameter);
    // A node coordinate the path puts level with the inlet may come out as rounding: as zero as
    // an exact 0 for a sweep by factors.
    let rounding = match parameter {
        Parameter::NodePosition { .. } => 1e-9 * tube.path.mesh().size(),
        _ => 0.0,
    };
    let zero = nominal.abs() <= rounding;
    if zero && matches!(span, Span::Factors(..)) {
        let why = match parameter {
            Parameter::NodePosition { .. } => " (to rounding; a node coordinate is measured from the inlet clamp)",
            _ => "",
        };
        return Err(SweepError::ZeroNominal(parameter.name(), why));
    }
    // Each point: its factor (if any), its value and its change from the nominal value (a
    // value is set exactly, but a node coordinate is measured from the inlet, its offset not).
    let grid: Vec<(Option<f64>, f64, Change)> = (0..steps)
        .map(|k| {
            let t = from + (to - from) * k as f64 / (steps - 1) as f64;
            match (span, parameter) {
                (Span::Factors(..), _) => (Some(t), nominal * t, Change::By(nominal * (t - 1.0))),
                (Span::Values(..), Parameter::NodePosition { .. }) => {
                    ((!zero).then(|| t / nominal), t, Change::By(t - nominal))
                }
                (Span::Values(..), _) => ((!zero).then(|| t / nominal), t, Change::To(t)),
            }
        })
        .collect();
    // Neighbours closer than RESOLUTION of the values' size give slopes of rounding.
    let size = grid.iter().map(|p| p.1.abs()).fold(nominal.abs(), f64::max);
    if let Some(pair) = grid.windows(2).find(|pair| (pair[1].1 - pair[0].1).abs() <= RESOLUTION * size) {
        let (parameter, unit, value) = (parameter.name(), parameter.unit(), pair[0].1);
        return Err(SweepError::Unresolved { parameter, unit, from, to, steps, value });
    }
    let shaped = grid
        .iter()
        .enumerate()
        .map(|(k, &(factor, value, change))| {
            let end = k == 0 || k + 1 == steps;
            let shaped = if end { shaped_end(tube, parameter, change) } else { shaped_values(tube, parameter, change) };
            shaped.map_err(|cause| {
                let (edge, edge_factor) = match factor {
                    Some(f) if matches!(span, Span::Factors(..)) => {
                        let edge = valid_edge(tube, parameter, f);
                        (toward(nominal * edge, nominal), Some(toward(edge, 1.0)))
                    }
                    _ => {
                        let edge = toward(valid_value_edge(tube, parameter, value), nominal);
                        (edge, (!zero).then(|| edge / nominal))
                    }
                };
                SweepError::Invalid {
                    parameter: parameter.name(),
                    unit: parameter.unit(),
                    value,
                    factor,
                    cause: Box::new(cause),
                    nominal,
                    edge,
                    edge_factor,
                }
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let options = Options { mode_count: tube.drive_mode };
    let mut points: Vec<Result<SweepPoint, SweepFailure>> = Vec::with_capacity(steps);
    for (done, (&(factor, value, _), shaped)) in grid.iter().zip(shaped).enumerate() {
        let rated = analyze_with_state(&shaped, shaped.path.mesh(), &options).and_then(|(analysis, state)| {
            let hand = HandSensitivity::new(&shaped, &analysis, &state, analysis.phase_difference.signum())?;
            // The production (adjoint) form, whose sensors' fields take the closure from the
            // balance on long chains (the forward form's z rates lose 1e-4 at 1024 elements).
            let gradients = hand.mesh_gradients(&[], false);
            let shape = ShapeRate::new(&shaped, &analysis.mesh, parameter);
            let rates = (Some(gradients.omega.along(&shape)), Some(gradients.z.along(&shape)));
            Ok((analysis, rates))
        });
        // A repeated drive frequency (a straight tube) has omega and z, but no rates.
        let rated = match rated {
            Err(AnalysisError::RepeatedDriveFrequency) => {
                analyze_mesh(&shaped, shaped.path.mesh(), &options).map(|analysis| (analysis, (None, None)))
            }
            other => other,
        };
        let point = rated.map(|(analysis, (d_omega, d_z))| SweepPoint {
            factor,
            value,
            omega: analysis.omega,
            d_omega,
            d_omega_difference: None,
            z: analysis.sensitivity,
            d_z,
            d_z_difference: None,
        });
        points.push(point.map_err(|cause| SweepFailure { factor, value, cause }));
        progress(done + 1);
    }
    for k in 1..steps - 1 {
        if let (Ok(before), Ok(after)) = (&points[k - 1], &points[k + 1]) {
            let span = after.value - before.value;
            let slopes = ((after.omega - before.omega) / span, (after.z - before.z) / span);
            if let Ok(point) = &mut points[k] {
                (point.d_omega_difference, point.d_z_difference) = (Some(slopes.0), Some(slopes.1));
            }
        }
    }
    let (points, failures): (Vec<_>, Vec<_>) = points.into_iter().partition(Result::is_ok);
    let points: Vec<SweepPoint> = points.into_iter().flatten().collect();
    let mut failures = failures.into_iter().filter_map(Result::err);
    if points.is_empty() {
        let SweepFailure { factor, value, cause } = failures.next().ok_or(SweepError::BadRange { from, to, steps })?;
        let otherwise = failures.filter(|f| f.cause != cause).count();
        return Err(SweepError::Analysis { parameter: parameter.name(), value, factor, cause, otherwise });
    }
    Ok(Sweep { points, failures: failures.collect() })
}
