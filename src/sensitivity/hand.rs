//! The hand-derived sensitivities, the production path (f64): rates of the initial shape
//! ([`super::shape_rates`]), of the element matrices and kinematics (sections 3.1.2, 3.2.2), of
//! the reduced matrices applied to the eigenvector (section 3.3.2, [`super::system_rates`]), of
//! the eigenpair by Nelson's method (section 3.4.2, [`super::nelson`]), of the nodal mode
//! (eq. 17: `dv^(x) = dDF v + DF dv`), of the phase difference (eq. 20) and of `z` (eq. 19).

use super::nelson::{EigenDerivative, Functionals};
use super::parameter::Parameter;
use super::shape_rates::ShapeRate;
use super::system_rates::SystemRate;
use crate::analysis::{Analysis, AnalysisError, DriveState};
use crate::tube::Tube;
use nalgebra::{Complex, DVector, SVector};

/// Hand-derived `(d omega/dp, d z/dp)` for one analysed tube, factorizations shared by all parameters.
pub struct HandSensitivity<'a> {
    tube: &'a Tube<f64>,
    analysis: &'a Analysis,
    state: &'a DriveState,
    eigen: EigenDerivative<'a>,
    /// The sensors' motions `d . (DF dv)_node` as functionals of the eigenvector rate.
    sensors: Functionals,
    sign: f64,
}

fn combine(re: DVector<f64>, im: DVector<f64>) -> DVector<Complex<f64>> {
    DVector::from_fn(re.len(), |i, _| Complex::new(re[i], im[i]))
}

impl<'a> HandSensitivity<'a> {
    /// Prepare the derivatives of an analysed tube; `sign` makes the nominal `z` positive.
    pub fn new(
        tube: &'a Tube<f64>,
        analysis: &'a Analysis,
        state: &'a DriveState,
        sign: f64,
    ) -> Result<Self, AnalysisError> {
        let eigen = EigenDerivative::new(state.chain(), tube.fluid.mass_flow, &state.pair)
            .map_err(|_| AnalysisError::SingularDerivativeSystem)?;
        // Row of the sensor motion d . (DF q)_node: the adjoint sweep of d at the node.
        let transfer = &state.transfer;
        let rows: Vec<DVector<Complex<f64>>> = tube
            .sensors
            .nodes
            .iter()
            .map(|&node| {
                let mut y = vec![SVector::<f64, 7>::zeros(); analysis.mesh.nodes.len()];
                y[node].fixed_rows_mut::<3>(0).copy_from(&tube.sensors.direction);
                transfer.adjoint(&y).map(|x| Complex::new(x, 0.0))
            })
            .collect();
        let sensors = eigen.functionals(&rows);
        Ok(HandSensitivity { tube, analysis, state, eigen, sensors, sign })
    }

    /// `(d omega/dp, d z/dp)` in SI units (per m, or per rad).
    pub fn derivative(&self, parameter: &Parameter) -> (f64, f64) {
        let (tube, mesh) = (self.tube, &self.analysis.mesh);
        let shape = ShapeRate::new(tube, mesh, parameter);
        self.derivative_along(&SystemRate::new(tube, mesh, self.state.chain(), &shape))
    }

    /// `(d omega/dp, d z/dp)` from the rates of the reduced system along the parameter.
    pub fn derivative_along(&self, rate: &SystemRate) -> (f64, f64) {
        let tube = self.tube;
        let (s, v) = (self.state.pair.eigenvalue, &self.state.pair.vector);
        let (a, b) = (v.map(|c| c.re), v.map(|c| c.im));
        let ((u_re, du_re), (u_im, du_im)) = (rate.forward(&a), rate.forward(&b));
        let [dm_a, dc_a, dk_a] = rate.products(&a, &u_re, &du_re);
        let [dm_b, dc_b, dk_b] = rate.products(&b, &u_im, &du_im);
        let dm_v = combine(dm_a, dm_b);
        let da_v = &dm_v * (s * s) + combine(dc_a, dc_b) * (s * tube.fluid.mass_flow) + combine(dk_a, dk_b);
        let (ds, sensor_rates) = self.eigen.functional_rates(&self.sensors, &dm_v, &da_v);
        // Eq. (17) differentiated: the sensors' motion changes with the mode (DF dv, through the
        // functionals) and with DF itself (dDF v); then eq. (20).
        let d = &tube.sensors.direction;
        let along = |x: &SVector<f64, 7>| x[0] * d[0] + x[1] * d[1] + x[2] * d[2];
        let d_theta: f64 = tube
            .sensors
            .nodes
            .iter()
            .zip(&sensor_rates)
            .zip([1.0, -1.0])
            .map(|((&node, mode_rate), sign)| {
                let motion = Complex::new(along(&u_re[node]), along(&u_im[node]));
                let d_motion = Complex::new(along(&du_re[node]), along(&du_im[node])) + mode_rate;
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
