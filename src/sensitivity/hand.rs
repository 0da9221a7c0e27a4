//! The hand-derived sensitivities, the production path (f64): derivatives of the element
//! matrices (section 3.2.2), of the reduced matrices (section 3.3.2), of the eigenpair by
//! Nelson's method (section 3.4.2, [`super::nelson`]), of the nodal mode (eq. 17), of the phase
//! difference (eq. 20) and of `z` (eq. 19).
//!
//! Implemented for the cross-section parameters, which leave the kinematics and hence the
//! transfer functions and `C^(q)` unchanged (section 3.3.2): `dM_e` and `dK_e` are the element
//! matrices of eqs. (5)-(6) evaluated with the derivatives of the section constants, which enter
//! linearly. Node and path parameters need the second derivatives of the deformations and are
//! not hand-derived yet ([`HandSensitivity::derivative`] returns `None` for them).

use super::nelson::EigenDerivative;
use super::parameter::{Diameter, Parameter};
use crate::analysis::{Analysis, DriveState};
use crate::assembly::matrices::{reduce_deformation_matrix, reduce_nodal_matrix};
use crate::element::{inertia, stiffness};
use crate::modal::measurement::{along, nodal_mode};
use crate::tube::Tube;
use nalgebra::{Complex, DMatrix, Matrix6, SMatrix};

/// Hand-derived `(d omega/dp, d z/dp)` for one analysed tube, factorizations shared by all parameters.
pub struct HandSensitivity<'a> {
    tube: &'a Tube<f64>,
    analysis: &'a Analysis,
    state: &'a DriveState,
    eigen: EigenDerivative,
    sign: f64,
}

impl<'a> HandSensitivity<'a> {
    /// Prepare the derivatives of an analysed tube; `sign` makes the nominal `z` positive.
    pub fn new(tube: &'a Tube<f64>, analysis: &'a Analysis, state: &'a DriveState, sign: f64) -> Self {
        let m = &state.system.matrices;
        let eigen = EigenDerivative::new(&m.mass, &state.damping, &state.stiffness, &state.pair);
        HandSensitivity { tube, analysis, state, eigen, sign }
    }

    /// `(d omega/dp, d z/dp)` in SI units, or `None` where the hand path is not implemented.
    pub fn derivative(&self, parameter: &Parameter) -> Option<(f64, f64)> {
        let Parameter::Section { diameter, segment } = *parameter else {
            return None;
        };
        let (tube, mesh) = (self.tube, &self.analysis.mesh);
        let system = &self.state.system;
        let n = system.elements.len();
        let mut dm_e = vec![SMatrix::<f64, 14, 14>::zeros(); n];
        let mut dk_e = vec![Matrix6::<f64>::zeros(); n];
        for e in 0..n {
            if segment.is_some_and(|k| mesh.segment_of_element[e] != k) {
                continue;
            }
            let section = &mesh.sections[e];
            let d = match diameter {
                Diameter::Outer => section.outer_diameter_derivative(),
                Diameter::Inner => section.inner_diameter_derivative(),
            };
            let l0 = system.elements[e].initial_length;
            let (p, q) = (&mesh.nodes[e], &mesh.nodes[e + 1]);
            let d_mass = d.area * tube.material.density + d.fluid_area * tube.fluid.density;
            dm_e[e] = inertia::mass_matrix(p, q, l0, d_mass, d.polar_inertia * tube.material.density);
            dk_e[e] = stiffness::stiffness(&d, tube.material.youngs_modulus, tube.material.shear_modulus, l0);
        }
        let dm = reduce_nodal_matrix(&system.transfer, n, |e| &dm_e[e]);
        let dk = reduce_deformation_matrix(&system.transfer, n, |e| &dk_e[e]);
        let dc = DMatrix::zeros(dm.nrows(), dm.ncols());
        let (ds, dv) = self.eigen.derivative(&dm, &dc, &dk);
        // Eq. (17) with an unchanged DF, then eq. (20).
        let shape = nodal_mode(&system.transfer, &self.state.pair.vector);
        let d_shape = nodal_mode(&system.transfer, &dv);
        let d_theta: f64 = tube
            .sensors
            .nodes
            .iter()
            .zip([1.0, -1.0])
            .map(|(&node, sign)| {
                let v = along(&shape[node], &tube.sensors.direction);
                let dv = along(&d_shape[node], &tube.sensors.direction);
                sign * phase_derivative(v, dv)
            })
            .sum();
        Some((ds.im, self.sign * d_theta / tube.fluid.mass_flow))
    }
}

/// One sensor's term of eq. (20): `d(Im v / Re v) = Im(dv)/Re(v) - Im(v)/Re(v)^2 Re(dv)`.
fn phase_derivative(v: Complex<f64>, dv: Complex<f64>) -> f64 {
    dv.im / v.re - v.im / (v.re * v.re) * dv.re
}
