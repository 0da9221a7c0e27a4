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
/// truncation error is `O(h^2)` (about `1e-10` relative at the chosen steps) and whose rounding
/// error is about `1e-13 / 1e-5 = 1e-8` relative.
pub const DIFFERENCE_TOLERANCE: f64 = 1e-4;
/// Derivatives are compared relative to `max(|reference|, FLOOR |q| / scale)`: a derivative that
/// changes the quantity `q` by less than `FLOOR` relative over the parameter's scale (its value,
/// or the tube's size for node positions, or 1 rad) is compared as zero. Finite differences
/// resolve such derivatives only to their rounding error, about `1e-8 |q| / scale`.
pub const FLOOR: f64 = 1e-4;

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
    /// Hand-derived derivative, if the hand path covers the parameter.
    pub hand: Option<f64>,
    /// Dual-number derivative.
    pub dual: f64,
    /// Central difference.
    pub fd: f64,
    /// Its step (parameter units).
    pub fd_step: f64,
    /// `|hand - dual| / scale`.
    pub rel_hand_dual: Option<f64>,
    /// `|hand - fd| / scale`.
    pub rel_hand_fd: Option<f64>,
    /// `|dual - fd| / scale`.
    pub rel_dual_fd: f64,
    /// All available comparisons within tolerance.
    pub pass: bool,
}

/// The whole check.
#[derive(Clone, Debug, PartialEq)]
pub struct GradientCheck {
    /// Nominal omega (rad/s) and z (rad s/kg).
    pub nominal: (f64, f64),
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

/// The characteristic scale of a parameter used for the near-zero floor.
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
    let mut rows = Vec::new();
    for parameter in parameters {
        let h = step(parameter, tube);
        let fd = central_difference(tube, parameter, h)?;
        let dual = dual_derivative(tube, &state, parameter, sign)?;
        let exact = Some(hand.derivative(parameter));
        for (quantity, value) in [(Quantity::Omega, nominal.0), (Quantity::Z, nominal.1)] {
            let pick = |pair: (f64, f64)| if quantity == Quantity::Omega { pair.0 } else { pair.1 };
            let (d, f, hd) = (pick(dual), pick(fd), exact.map(pick));
            let floor = FLOOR * value.abs() / scale(parameter, tube);
            let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(floor);
            let rel_hand_dual = hd.map(|x| rel(x, d));
            let rel_hand_fd = hd.map(|x| rel(x, f));
            let rel_dual_fd = rel(d, f);
            let pass = rel_hand_dual.is_none_or(|r| r <= EXACT_TOLERANCE)
                && rel_hand_fd.is_none_or(|r| r <= DIFFERENCE_TOLERANCE)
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
    Ok(GradientCheck { nominal, rows })
}
