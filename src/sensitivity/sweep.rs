//! The paper's Figure 2: omega and z and their hand-derived derivatives over a range of one
//! parameter, with the central-difference slopes between neighbouring points (the crosses).

use super::hand::HandSensitivity;
use super::parameter::Parameter;
use crate::analysis::{analyze_with_state, AnalysisError, Options};
use crate::tube::Tube;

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

/// Why a sweep could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The analysis failed at one point.
    #[error("at {parameter} = {value} (factor {factor}): {cause}")]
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
    /// The parameter's nominal value is zero, so factors of it are meaningless.
    #[error("{0}: its nominal value is 0, so it cannot be swept by factors of it")]
    ZeroNominal(String),
    /// Fewer than 3 points, or an empty or non-finite range.
    #[error(
        "a sweep needs at least 3 steps and finite factors with from < to (got {steps} steps from {from} to {to})"
    )]
    BadRange {
        /// Requested first factor.
        from: f64,
        /// Requested last factor.
        to: f64,
        /// Requested number of points.
        steps: usize,
    },
    /// The drive frequency is repeated at a point: derivatives are undefined.
    #[error("at {parameter} = {value}: the drive frequency is repeated, its derivatives are undefined")]
    Repeated {
        /// Parameter name.
        parameter: String,
        /// Its value there.
        value: f64,
    },
}

/// Sweep `parameter` over `steps` values from `from` to `to` times its nominal value.
pub fn sweep(
    tube: &Tube<f64>,
    parameter: &Parameter,
    from: f64,
    to: f64,
    steps: usize,
) -> Result<Vec<SweepPoint>, SweepError> {
    if steps < 3 || !from.is_finite() || !to.is_finite() || from >= to {
        return Err(SweepError::BadRange { from, to, steps });
    }
    let nominal = parameter.nominal(tube);
    if nominal == 0.0 {
        return Err(SweepError::ZeroNominal(parameter.name()));
    }
    let options = Options { mode_count: tube.drive_mode };
    let mut points = Vec::with_capacity(steps);
    for k in 0..steps {
        let factor = from + (to - from) * k as f64 / (steps - 1) as f64;
        let (value, delta) = (nominal * factor, nominal * (factor - 1.0));
        let fail = |cause| SweepError::Analysis { parameter: parameter.name(), value, factor, cause };
        let shaped = parameter.shaped_tube(tube, delta);
        let (analysis, state) =
            analyze_with_state(&shaped, parameter.shaped_mesh(tube, delta), &options).map_err(fail)?;
        if analysis.drive_repeated {
            return Err(SweepError::Repeated { parameter: parameter.name(), value });
        }
        let hand = HandSensitivity::new(&shaped, &analysis, &state, analysis.phase_difference.signum());
        let (d_omega, d_z) = hand.derivative(parameter);
        points.push(SweepPoint {
            factor,
            value,
            omega: analysis.omega,
            d_omega,
            d_omega_difference: None,
            z: analysis.sensitivity,
            d_z,
            d_z_difference: None,
        });
    }
    for k in 1..steps - 1 {
        let (before, after) = (points[k - 1], points[k + 1]);
        let span = after.value - before.value;
        points[k].d_omega_difference = Some((after.omega - before.omega) / span);
        points[k].d_z_difference = Some((after.z - before.z) / span);
    }
    Ok(points)
}
