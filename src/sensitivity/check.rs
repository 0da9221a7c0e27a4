//! The gradient check: for each parameter and each of omega and z, the hand-derived, the dual
//! and the central-difference derivative, their relative disagreements and a verdict.

use super::dual::dual_derivative;
use super::finite_difference::{central_difference, step};
use super::hand::HandSensitivity;
use super::parameter::Parameter;
use crate::analysis::{analyze_mesh, AnalysisError, Options};
use crate::tube::Tube;

/// Largest relative disagreement of the two exact derivatives (hand and dual): both are exact,
/// so they differ only by rounding through the eigen solves.
pub const EXACT_TOLERANCE: f64 = 1e-7;
/// Largest relative disagreement of an exact derivative with the central difference, whose
/// truncation error is `O(h^2)` (about `1e-8` relative at the chosen steps).
pub const DIFFERENCE_TOLERANCE: f64 = 1e-4;
/// Allowance for the rounding of exact derivatives, in units of the value's rounding over the
/// parameter's scale: parameters that move much of the tube rigidly (an arc's roll or angle;
/// the first segment's roll turns the whole tube and leaves omega exactly unchanged) sum large
/// cancelling rates of the stiff element matrices, and their hand-derived rates were seen to
/// carry up to about 400 times `delta / scale` on random tubes.
pub const EXACT_NOISE_MARGIN: f64 = 1000.0;
/// Allowance for the rounding of central differences, in units of `delta / (2 h)`: the
/// Richardson combination carries about `3 delta / (2 h)`, and `delta` sampled at a few points
/// ([`rounding_level`]) was seen to fall short of the worst case by up to 4 times.
pub const DIFFERENCE_NOISE_MARGIN: f64 = 30.0;

/// Near-zero floors, from the rounding level `delta` of the quantity itself.
///
/// Derivatives are compared relative to `max(|reference|, floor)`, so that the test reads
/// `|a - b| <= tolerance |b| + tolerance floor`: relative agreement, or agreement to a few
/// times the rounding the derivative carries. The rounding of `omega` and `z` depends on the
/// tube: about `1e-15` relative on the U-tube, up to `1e-10` for `z` on slender tubes whose
/// sensors see a tiny flow-induced phase (`theta ~ z Q` is the imaginary part of the mode
/// relative to its real part). It is measured on the tube being checked ([`rounding_level`]);
/// an exact derivative then carries about `delta / scale` (the scale being the parameter's
/// value, the shorter element next to a node for node positions, or 1 rad) and a central
/// difference of step `h` about `delta / (2 h)`:
/// `exact floor = EXACT_NOISE_MARGIN delta / scale / EXACT_TOLERANCE`,
/// `difference floor = DIFFERENCE_NOISE_MARGIN delta / (2 h) / DIFFERENCE_TOLERANCE`.
fn floors(delta: f64, scale: f64, h: f64) -> (f64, f64) {
    (
        EXACT_NOISE_MARGIN * delta / scale / EXACT_TOLERANCE,
        DIFFERENCE_NOISE_MARGIN * delta / (2.0 * h) / DIFFERENCE_TOLERANCE,
    )
}

/// Rounding level `(delta_omega, delta_z)` of the analysis of `tube`: the largest change of
/// omega and z when the outer diameter moves by a few units of its last digit (far below any
/// physical effect), at least 4 machine epsilons of the value.
pub fn rounding_level(tube: &Tube<f64>) -> Result<(f64, f64), AnalysisError> {
    let options = Options { mode_count: tube.drive_mode };
    let parameter = Parameter::Section { diameter: super::parameter::Diameter::Outer, segment: None };
    let diameter = parameter.nominal(tube);
    let (base, _) = analyze_mesh(tube, tube.path.mesh(), &options)?;
    let (mut d_omega, mut d_z) = (4.0 * f64::EPSILON * base.omega, 4.0 * f64::EPSILON * base.sensitivity);
    for k in 1..=8 {
        let (a, _) =
            analyze_mesh(tube, parameter.shaped_mesh(tube, k as f64 * 2.0 * f64::EPSILON * diameter), &options)?;
        d_omega = d_omega.max((a.omega - base.omega).abs());
        d_z = d_z.max((a.sensitivity - base.sensitivity).abs());
    }
    Ok((d_omega, d_z))
}

/// Which of the two results a row is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Drive frequency (rad/s).
    Omega,
    /// Measurement sensitivity (rad s/kg).
    Z,
}

impl Quantity {
    /// `omega` or `z`.
    pub fn label(&self) -> &'static str {
        match self {
            Quantity::Omega => "omega",
            Quantity::Z => "z",
        }
    }
}

/// One line of the gradient check.
#[derive(Clone, Debug, PartialEq)]
pub struct CheckRow {
    /// Parameter name.
    pub parameter: String,
    /// Parameter unit (m or rad).
    pub unit: &'static str,
    /// omega or z.
    pub quantity: Quantity,
    /// Hand-derived derivative.
    pub hand: f64,
    /// Dual-number derivative.
    pub dual: f64,
    /// Central difference.
    pub fd: f64,
    /// Its step (parameter units).
    pub fd_step: f64,
    /// `|hand - dual| / max(|dual|, floor)`.
    pub rel_hand_dual: f64,
    /// `|hand - fd| / max(|fd|, floor)`.
    pub rel_hand_fd: f64,
    /// `|dual - fd| / max(|fd|, floor)`.
    pub rel_dual_fd: f64,
    /// All available comparisons within tolerance.
    pub pass: bool,
}

/// The whole check.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientCheck {
    /// Nominal omega (rad/s) and z (rad s/kg).
    pub nominal: (f64, f64),
    /// Their measured rounding levels (same units), see [`rounding_level`].
    pub rounding: (f64, f64),
    /// One row per parameter and quantity.
    pub rows: Vec<CheckRow>,
}

/// Why a gradient check could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CheckError {
    /// The analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    /// The drive frequency is repeated: the eigenvector derivative is undefined.
    #[error("the drive frequency is repeated (e.g. a straight tube): the eigenvector and hence z have no derivative; choose a tube whose drive mode is separated")]
    RepeatedDriveFrequency,
}

/// The characteristic scale of a parameter used for the near-zero floors.
fn scale(parameter: &Parameter, tube: &Tube<f64>) -> f64 {
    match parameter {
        Parameter::NodePosition { .. } => step(parameter, tube) / super::finite_difference::RELATIVE_STEP,
        _ if parameter.unit() == "rad" => 1.0,
        _ => parameter.nominal(tube).abs(),
    }
}

/// Run the three-way check for `parameters`.
pub fn gradient_check(tube: &Tube<f64>, parameters: &[Parameter]) -> Result<GradientCheck, CheckError> {
    let (analysis, state) = analyze_mesh(tube, tube.path.mesh(), &Options { mode_count: tube.drive_mode })?;
    if analysis.drive_repeated {
        return Err(CheckError::RepeatedDriveFrequency);
    }
    let sign = analysis.phase_difference.signum();
    let hand = HandSensitivity::new(tube, &analysis, &state, sign);
    let nominal = (analysis.omega, analysis.sensitivity);
    let rounding = rounding_level(tube)?;
    let mut rows = Vec::new();
    for parameter in parameters {
        let h = step(parameter, tube);
        let fd = central_difference(tube, parameter, h)?;
        let dual = dual_derivative(tube, &state, parameter, sign)?;
        let exact = hand.derivative(parameter);
        for quantity in [Quantity::Omega, Quantity::Z] {
            let pick = |pair: (f64, f64)| if quantity == Quantity::Omega { pair.0 } else { pair.1 };
            let (d, f, hd) = (pick(dual), pick(fd), pick(exact));
            let delta = if quantity == Quantity::Omega { rounding.0 } else { rounding.1 };
            let (exact_floor, difference_floor) = floors(delta, scale(parameter, tube), h);
            let rel = |a: f64, b: f64, floor: f64| (a - b).abs() / b.abs().max(floor);
            let rel_hand_dual = rel(hd, d, exact_floor);
            let rel_hand_fd = rel(hd, f, difference_floor);
            let rel_dual_fd = rel(d, f, difference_floor);
            let pass = rel_hand_dual <= EXACT_TOLERANCE
                && rel_hand_fd <= DIFFERENCE_TOLERANCE
                && rel_dual_fd <= DIFFERENCE_TOLERANCE;
            rows.push(CheckRow {
                parameter: parameter.name(),
                unit: parameter.unit(),
                quantity,
                hand: hd,
                dual: d,
                fd: f,
                fd_step: h,
                rel_hand_dual,
                rel_hand_fd,
                rel_dual_fd,
                pass,
            });
        }
    }
    Ok(GradientCheck { nominal, rounding, rows })
}
