//! From the drive eigenvector to the measurement: nodal mode `v^(x) = DF^(x) v^(q)` (eq. 17),
//! phase difference of two sensors (eq. 18) and sensitivity `z = theta / Q` (eq. 19).

use crate::assembly::Transfer;
use crate::scalar::Real;
use nalgebra::{Complex, DVector, Vector3};

/// The position part of eq. (17), `v^(x) = DF^(x) v^(q)`, for every node (complex mode).
pub fn nodal_mode<T: Real>(transfer: &Transfer<T>, mode: &DVector<Complex<T>>) -> Vec<Vector3<Complex<T>>> {
    let re = transfer.nodal_motion(&mode.map(|c| c.re));
    let im = transfer.nodal_motion(&mode.map(|c| c.im));
    re.iter().zip(&im).map(|(r, i)| Vector3::from_fn(|k, _| Complex::new(r[k], i[k]))).collect()
}

/// The motion of a node along `direction`: `d . v^(x)_node`.
pub fn along<T: Real>(motion: &Vector3<Complex<T>>, direction: &Vector3<f64>) -> Complex<T> {
    (0..3).fold(Complex::new(T::zero(), T::zero()), |acc, k| acc + motion[k] * T::c(direction[k]))
}

/// The amplitude `|v|` of a sensor's motion `v` along its direction. The small-angle phase of
/// eq. (18) per unit flow grows without bound as a sensor approaches a node of the mode, where
/// its amplitude, and so its signal, vanishes: the amplitude tells such a design from a good one.
pub fn amplitude<T: Real>(motion: Complex<T>) -> T {
    (motion.re * motion.re + motion.im * motion.im).sqrt()
}

/// Small-angle phase difference of eq. (18): `theta_nm = Im(v_n)/Re(v_n) - Im(v_m)/Re(v_m)` (rad).
pub fn phase_difference<T: Real>(motion_n: Complex<T>, motion_m: Complex<T>) -> T {
    motion_n.im / motion_n.re - motion_m.im / motion_m.re
}

/// Measurement sensitivity of eq. (19): `z = theta / (A~ rho~ v) = theta / Q` (rad s/kg).
pub fn sensitivity<T: Real>(theta: T, mass_flow: f64) -> T {
    theta / T::c(mass_flow)
}
