//! From the drive eigenvector to the measurement: nodal mode `v^(x) = DF^(x) v^(q)` (eq. 17),
//! phase difference of two sensors (eq. 18) and sensitivity `z = theta / Q` (eq. 19).

use crate::assembly::transfer::NODE_COORDINATES;
use crate::scalar::Real;
use nalgebra::{Complex, DMatrix, DVector, Vector3};

/// The complex motion of `node` along `direction` in the mode `v^(q)`: the position rows of
/// eq. (17), `d . v^(x)_node`.
pub fn sensor_motion<T: Real>(
    nodal_transfer: &DMatrix<T>,
    mode: &DVector<Complex<T>>,
    node: usize,
    direction: &Vector3<f64>,
) -> Complex<T> {
    let mut total = Complex::new(T::zero(), T::zero());
    for axis in 0..3 {
        let row = nodal_transfer.row(NODE_COORDINATES * node + axis);
        let mut component = Complex::new(T::zero(), T::zero());
        for (df, v) in row.iter().zip(mode.iter()) {
            component += v * *df;
        }
        total += component * T::c(direction[axis]);
    }
    total
}

/// Small-angle phase difference of eq. (18): `theta_nm = Im(v_n)/Re(v_n) - Im(v_m)/Re(v_m)` (rad).
pub fn phase_difference<T: Real>(motion_n: Complex<T>, motion_m: Complex<T>) -> T {
    motion_n.im / motion_n.re - motion_m.im / motion_m.re
}

/// Measurement sensitivity of eq. (19): `z = theta / (A~ rho~ v) = theta / Q` (rad s/kg).
pub fn sensitivity<T: Real>(theta: T, mass_flow: f64) -> T {
    theta / T::c(mass_flow)
}
