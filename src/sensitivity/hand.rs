//! The hand-derived sensitivities, the production path (f64): rates of the initial shape
//! ([`super::shape_rates`]), of the element matrices and kinematics (sections 3.1.2, 3.2.2), of
//! the reduced matrices applied to the eigenvector (section 3.3.2, [`super::system_rates`]), of
//! the eigenpair by Nelson's method (section 3.4.2, [`super::nelson`]), of the nodal mode
//! (eq. 17: `dv^(x) = dDF v + DF dv`), of the phase difference (eq. 20) and of `z` (eq. 19).

use super::nelson::EigenDerivative;
use super::parameter::Parameter;
use super::shape_rates::ShapeRate;
use super::system_rates::{Operator, SystemRate};
use crate::analysis::{Analysis, DriveState};
use crate::tube::Tube;
use nalgebra::{Complex, DVector, SVector};

/// Hand-derived `(d omega/dp, d z/dp)` for one analysed tube, factorizations shared by all parameters.
pub struct HandSensitivity<'a> {
    tube: &'a Tube<f64>,
    analysis: &'a Analysis,
    state: &'a DriveState,
    eigen: EigenDerivative,
    sign: f64,
}

fn combine(re: DVector<f64>, im: DVector<f64>) -> DVector<Complex<f64>> {
    DVector::from_fn(re.len(), |i, _| Complex::new(re[i], im[i]))
}

impl<'a> HandSensitivity<'a> {
    /// Prepare the derivatives of an analysed tube; `sign` makes the nominal `z` positive.
    pub fn new(tube: &'a Tube<f64>, analysis: &'a Analysis, state: &'a DriveState, sign: f64) -> Self {
        let m = &state.system.matrices;
        let eigen = EigenDerivative::new(&m.mass, &state.damping, &state.stiffness, &state.pair);
        HandSensitivity { tube, analysis, state, eigen, sign }
    }

    /// `(d omega/dp, d z/dp)` in SI units (per m, or per rad).
    pub fn derivative(&self, parameter: &Parameter) -> (f64, f64) {
        let (tube, mesh) = (self.tube, &self.analysis.mesh);
        let shape = ShapeRate::new(tube, mesh, parameter);
        let rate = SystemRate::new(tube, mesh, &self.state.system, &shape);
        let (s, v) = (self.state.pair.eigenvalue, &self.state.pair.vector);
        let (a, b) = (v.map(|c| c.re), v.map(|c| c.im));
        let product = |op: Operator| combine(rate.product(op, &a), rate.product(op, &b));
        let dm_v = product(Operator::Mass);
        let da_v =
            &dm_v * (s * s) + product(Operator::Coriolis) * (s * tube.fluid.mass_flow) + product(Operator::Stiffness);
        let (ds, dv) = self.eigen.derivative(&dm_v, &da_v);
        // Eq. (17) differentiated: the sensors' motion changes with the mode and with DF.
        let ((u_re, du_re), (u_im, du_im)) = (rate.forward(&a), rate.forward(&b));
        let (dv_re, dv_im) = (rate.forward(&dv.map(|c| c.re)).0, rate.forward(&dv.map(|c| c.im)).0);
        let d = &tube.sensors.direction;
        let along = |x: &SVector<f64, 7>| x[0] * d[0] + x[1] * d[1] + x[2] * d[2];
        let d_theta: f64 = tube
            .sensors
            .nodes
            .iter()
            .zip([1.0, -1.0])
            .map(|(&node, sign)| {
                let motion = Complex::new(along(&u_re[node]), along(&u_im[node]));
                let d_motion =
                    Complex::new(along(&du_re[node]) + along(&dv_re[node]), along(&du_im[node]) + along(&dv_im[node]));
                sign * phase_derivative(motion, d_motion)
            })
            .sum();
        (ds.im, self.sign * d_theta / tube.fluid.mass_flow)
    }
}

/// One sensor's term of eq. (20): `d(Im v / Re v) = Im(dv)/Re(v) - Im(v)/Re(v)^2 Re(dv)`.
fn phase_derivative(v: Complex<f64>, dv: Complex<f64>) -> f64 {
    dv.im / v.re - v.im / (v.re * v.re) * dv.re
}
