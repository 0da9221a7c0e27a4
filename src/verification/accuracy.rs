//! The discretization error of omega and z, estimated by Richardson extrapolation from the
//! tube's mesh refined 2 and 4 times ([`Tube::refined`]).
//!
//! With `f_1, f_2, f_4` on the meshes of `n`, `2n` and `4n` elements, the observed order is
//! `p = log2((f_1 - f_2) / (f_2 - f_4))` (of omega, the smoother of the two), the extrapolated
//! value `f* = f_4 + (f_4 - f_2) / (2^p - 1)` and the relative error of the unrefined result
//! `|f_1 - f*| / |f*|`; z's differences are checked to shrink likewise ([`Accuracy::z_settled`]).
//! This is the mesh error only: the model's own assumptions (in the
//! default `[model] axial = "rigid"`, axially rigid elements, section 3.3) are not refined away.
//! For a rigid tube the estimate also reports what that assumption costs on the tube's mesh: the
//! relative difference of omega and z from the axially flexible model's on the same physical
//! mode ([`Accuracy::rigid_over_flexible`], [`ModelError`]: two more analyses, the flexible
//! mode matched by its shape), which converges to the classical beam.

use crate::analysis::{analyze, Analysis, AnalysisError, Options, MAX_MODES};
use crate::assembly::Axial;
use crate::input::MAX_ELEMENTS;
use crate::tube::Tube;

/// The estimate, SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Accuracy {
    /// Omega extrapolated to an infinitely fine mesh (rad/s).
    pub omega_extrapolated: f64,
    /// z extrapolated (rad s/kg).
    pub z_extrapolated: f64,
    /// `|omega - omega*| / |omega*|` of the unrefined mesh.
    pub omega_relative_error: f64,
    /// `|z - z*| / |z*|` of the unrefined mesh.
    pub z_relative_error: f64,
    /// The observed order of convergence of omega, used for both extrapolations (2, the
    /// element's order, when the differences are at rounding level or not monotone).
    pub observed_order: f64,
    /// Whether z's own differences `z_1 - z_2`, `z_2 - z_4` shrink with one sign, as the
    /// extrapolation assumes (or stand at rounding level). Where they do not, z has not reached
    /// its asymptotic range on these meshes (its sensors' phase converges unevenly), and
    /// `z_relative_error` is a rough guide: two tubes read 0.62 of the real error so.
    pub z_settled: bool,
    /// For `[model] axial = "rigid"`: the model error of that reduction on this mesh against
    /// the axially flexible model on the same mesh (which refining the rigid model does not
    /// remove; none for a flexible tube), or why it could not be had.
    pub rigid_over_flexible: Option<Result<ModelError, String>>,
}

/// The axially rigid reduction's error against the flexible model on the same mesh, on the
/// same physical mode: the flexible mode whose shape matches the rigid drive mode's (the
/// stretching modes the rigid reduction stiffens can reorder the modes, so the same mode number
/// may be another mode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelError {
    /// `omega_rigid / omega_flexible - 1`.
    pub omega_relative: f64,
    /// `z_rigid / z_flexible - 1`.
    pub z_relative: f64,
    /// The flexible model's mode (1-based) that matches the drive mode.
    pub flexible_mode: usize,
    /// The modal assurance criterion of the two shapes, `(u . v)^2 / (|u|^2 |v|^2)` over the
    /// nodal displacements (1: the same shape).
    pub shape_match: f64,
}

/// Flexible modes beyond the drive mode's number searched for its shape.
const MODE_SEARCH: usize = 3;

/// The shape match below which no flexible mode counts as the rigid drive mode.
const MIN_SHAPE_MATCH: f64 = 0.9;

/// The modal assurance criterion `(u . v)^2 / (|u|^2 |v|^2)` of two nodal shapes.
fn shape_match(u: &[nalgebra::Vector3<f64>], v: &[nalgebra::Vector3<f64>]) -> f64 {
    let dot = |a: &[nalgebra::Vector3<f64>], b: &[nalgebra::Vector3<f64>]| {
        a.iter().zip(b).map(|(x, y)| x.dot(y)).sum::<f64>()
    };
    dot(u, v).powi(2) / (dot(u, u) * dot(v, v))
}

/// The model error of `tube` (axially rigid) whose drive mode on this mesh is `rigid`: the
/// flexible model's modes up to [`MODE_SEARCH`] past the drive mode's number, the one whose
/// shape matches best, analysed as the drive mode.
fn model_error(tube: &Tube<f64>, rigid: &Analysis) -> Result<ModelError, String> {
    let drive = tube.drive_mode;
    let flexible = Tube { axial: Axial::Flexible, ..tube.clone() };
    let search = Options { mode_count: (drive + MODE_SEARCH).min(MAX_MODES) };
    // The modes listed, driven in the lowest mode that moves the sensors (the listed undamped
    // modes are the same whichever is driven): the flexible drive mode of the same number may
    // be another mode, one that leaves a sensor at rest, and so may mode 1 (the in-plane drive
    // mode of a U whose out-of-plane mode 1 its sensors do not see).
    let driven = |lowest: usize| analyze(&Tube { drive_mode: lowest, ..flexible.clone() }, &search);
    let mut listed = driven(1);
    for lowest in 2..=search.mode_count {
        if !matches!(listed, Err(AnalysisError::SensorAtRest { .. })) {
            break;
        }
        listed = driven(lowest);
    }
    let listed = listed.map_err(|e| format!("the flexible model's analysis failed: {e}"))?;
    let shape = &rigid.modes[drive - 1].shape;
    let (index, best) = listed
        .modes
        .iter()
        .map(|m| shape_match(shape, &m.shape))
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |(i, b), (j, m)| if m > b { (j, m) } else { (i, b) });
    if best < MIN_SHAPE_MATCH {
        return Err(format!(
            "no flexible mode up to {} matches the drive mode's shape (best {best:.2}, mode {})",
            listed.modes.len(),
            index + 1
        ));
    }
    let matched = Tube { drive_mode: index + 1, ..flexible };
    let flexible = analyze(&matched, &Options { mode_count: index + 1 })
        .map_err(|e| format!("the flexible model's mode {} (the drive mode's shape) failed: {e}", index + 1))?;
    Ok(ModelError {
        omega_relative: rigid.omega / flexible.omega - 1.0,
        z_relative: rigid.sensitivity / flexible.sensitivity - 1.0,
        flexible_mode: index + 1,
        shape_match: best,
    })
}

/// The order assumed when the observed one is undetermined: the element converges at order 2.
pub const DEFAULT_ORDER: f64 = 2.0;

/// The most elements of the finest mesh the estimate analyses: 4 times the input's limit
/// ([`MAX_ELEMENTS`]), so that every tube a file may describe has its estimate. The estimate
/// takes analyses only (omega and z, O(n) on the chain: some 0.2 s at 8000 elements), not the
/// derivatives whose memory the input's limit bounds.
pub const MAX_REFINED_ELEMENTS: usize = 4 * MAX_ELEMENTS;

/// Why no estimate can be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AccuracyError {
    /// The 4x finer mesh would exceed [`MAX_REFINED_ELEMENTS`].
    #[error(
        "the error estimate analyses the mesh refined 4 times, {0} elements, above the limit of {MAX_REFINED_ELEMENTS}"
    )]
    TooFine(usize),
    /// An analysis failed.
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
}

/// The observed order of a sequence `f_1, f_2, f_4`, if the differences shrink (by a ratio
/// giving an order in `[0.5, 8]`) and stand clear of rounding (`1e-12` relative).
fn order(f: [f64; 3]) -> Option<f64> {
    let (d1, d2) = (f[0] - f[1], f[1] - f[2]);
    let noise = 1e-12 * f[2].abs();
    if d1.abs() <= noise || d2.abs() <= noise || d1.signum() != d2.signum() {
        return None;
    }
    let p = (d1 / d2).log2();
    (0.5..=8.0).contains(&p).then_some(p)
}

/// Whether the differences of `f_1, f_2, f_4` shrink with one sign (or are at rounding level,
/// `1e-12` relative): the premise of [`extrapolate`].
fn settled(f: [f64; 3]) -> bool {
    let (d1, d2) = (f[0] - f[1], f[1] - f[2]);
    let noise = 1e-12 * f[2].abs();
    (d1.abs() <= noise && d2.abs() <= noise) || (d1.signum() == d2.signum() && d2.abs() < d1.abs())
}

/// Richardson's extrapolation of `f_1, f_2, f_4` at order `p`, and the relative error of `f_1`.
fn extrapolate(f: [f64; 3], p: f64) -> (f64, f64) {
    let limit = f[2] + (f[2] - f[1]) / (2f64.powf(p) - 1.0);
    (limit, (f[0] - limit).abs() / limit.abs())
}

/// Estimate the discretization error of `tube`'s omega and z (three analyses: 1x, 2x, 4x), and
/// for a rigid tube the axial model's cost (two more, flexible, on the tube's mesh).
pub fn accuracy(tube: &Tube<f64>) -> Result<Accuracy, AccuracyError> {
    let elements: usize = tube.path.segments.iter().map(|s| s.elements).sum();
    if 4 * elements > MAX_REFINED_ELEMENTS {
        return Err(AccuracyError::TooFine(4 * elements));
    }
    let options = Options { mode_count: tube.drive_mode };
    let analyses =
        [1, 2, 4].into_iter().map(|factor| analyze(&tube.refined(factor), &options)).collect::<Result<Vec<_>, _>>()?;
    let omega = [0, 1, 2].map(|k| analyses[k].omega);
    let z = [0, 1, 2].map(|k| analyses[k].sensitivity);
    let rigid_over_flexible = (tube.axial == Axial::Rigid).then(|| model_error(tube, &analyses[0]));
    let p = order(omega).unwrap_or(DEFAULT_ORDER);
    let (omega_extrapolated, omega_relative_error) = extrapolate(omega, p);
    let (z_extrapolated, z_relative_error) = extrapolate(z, p);
    Ok(Accuracy {
        omega_extrapolated,
        z_extrapolated,
        omega_relative_error,
        z_relative_error,
        observed_order: p,
        z_settled: settled(z),
        rigid_over_flexible,
    })
}
