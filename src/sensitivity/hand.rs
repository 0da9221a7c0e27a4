//! The hand-derived sensitivities, the production path (f64): rates of the initial shape
//! ([`super::shape_rates`]), of the element matrices and kinematics (sections 3.1.2, 3.2.2), of
//! the reduced matrices applied to the eigenvector (section 3.3.2, [`super::system_rates`]), of
//! the eigenpair by Nelson's method (section 3.4.2, [`super::nelson`]), of the nodal mode
//! (eq. 17: `dv^(x) = dDF v + DF dv`), of the phase difference (eq. 20) and of `z` (eq. 19).
//! [`HandSensitivity::derivative`] pushes one parameter's rates forward (O(n) each; the
//! independent form the tests and the benchmark compare with);
//! [`HandSensitivity::mesh_gradients`] pulls the same first variations back to a gradient over
//! the mesh ([`super::adjoint`]), after which every parameter costs a dot product: the
//! production form, whose sensors' adjoint fields take the loop's closure from the balance on
//! long chains ([`EigenDerivative::left_closure`]; the forward form's z rates keep the chain's
//! sum, 1e-4 off at 1024 elements).

use super::adjoint::{Adjoint, MeshGradient, Motion, Term, Variation};
use super::nelson::{closes_by_balance, EigenDerivative, Functionals};
use super::parameter::Parameter;
use super::shape_rates::ShapeRate;
use super::system_rates::Operator;
use super::system_rates::SystemRate;
use crate::analysis::{Analysis, AnalysisError, DriveState};
use crate::assembly::Transfer;
use crate::modal::nearest_distance;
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
        let drive = analysis.modes[analysis.drive_mode - 1].omega;
        let others = analysis.modes.iter().enumerate().filter(|&(j, _)| j + 1 != analysis.drive_mode);
        let separation = nearest_distance(drive, others.map(|(_, m)| m.omega));
        let by_balance = closes_by_balance(analysis.element_lengths.len(), separation);
        let eigen = EigenDerivative::new(state.chain(), tube.fluid.mass_flow, &state.pair, by_balance)
            .map_err(|_| AnalysisError::SingularDerivativeSystem)?;
        let sensors = eigen.functionals(&sensor_rows(tube, &state.transfer, analysis.mesh.nodes.len()));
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

/// The mesh gradients of the modal outputs ([`HandSensitivity::mesh_gradients`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ModalGradients {
    /// Of the drive frequency `omega` (rad/s).
    pub omega: MeshGradient,
    /// Of the sensitivity `z` (rad s/kg).
    pub z: MeshGradient,
    /// Of each sensor's drive-mode amplitude (m/sqrt(kg)), if asked for (else empty).
    pub sensor_amplitudes: Vec<MeshGradient>,
    /// Of each listed undamped frequency (rad/s).
    pub modes: Vec<MeshGradient>,
}

impl HandSensitivity<'_> {
    /// The mesh gradients of `omega`, `z`, the undamped frequencies `modes` (`(omega_j,
    /// phi_j)` with `phi_j^T M phi_j = 1`) and, if `sensors`, of the sensors' amplitudes, by
    /// the adjoint form ([`super::adjoint`]), from the same first variations as
    /// [`HandSensitivity::derivative_along`]:
    /// `d omega = Im(w^T dA v)` ([`EigenDerivative::eigenvalue_left`]); each sensor's motion `m`
    /// moves by `d(m) = d . (dDF v)_node + l^T dA v - (r^T v)/2 v^T dM v`
    /// ([`EigenDerivative::functional_lefts`]), so that eq. (20) is `sum Re(kappa d(m))` with
    /// `kappa = -Im(m)/Re(m)^2 - i/Re(m)` per sensor, and its amplitude `|m|` moves by
    /// `Re(conj(m)/|m| d(m))`; and
    /// `d omega_j = phi_j^T (dK - omega_j^2 dM) phi_j / (2 omega_j)`.
    pub fn mesh_gradients(&self, modes: &[(f64, DVector<f64>)], sensors: bool) -> ModalGradients {
        let tube = self.tube;
        let (s, v) = (self.state.pair.eigenvalue, &self.state.pair.vector);
        let flow = tube.fluid.mass_flow;
        let mut adjoint = Adjoint::new(tube, &self.analysis.mesh, self.state.chain());
        let v_field = adjoint.field(v);
        let w_field = adjoint.field(&self.eigen.eigenvalue_left());
        // The drive mode's closure (and its left field's) from the balance too, where it takes over.
        if let Some(closure) = self.eigen.mode_closure() {
            adjoint.set_closure(v_field, closure);
            adjoint.set_closure(w_field, self.eigen.eigenvalue_left_closure(&closure));
        }
        // Re(c l^T dA v), dA = s^2 dM + s Q d(C/Q) + dK.
        let rate_of_a = |left: usize, c: Complex<f64>| {
            [(Operator::Mass, c * s * s), (Operator::Coriolis, c * s * flow), (Operator::Stiffness, c)]
                .map(|(operator, coefficient)| Term { left, operator, right: v_field, coefficient })
        };
        let omega = Variation { terms: rate_of_a(w_field, Complex::new(0.0, -1.0)).into(), motions: Vec::new() };
        let d = &tube.sensors.direction;
        let mut axis = SVector::<f64, 7>::zeros();
        axis.fixed_rows_mut::<3>(0).copy_from(d);
        // Per sensor: its node, the field l, r^T v and its motion m.
        let lefts = self.eigen.functional_lefts(&self.sensors);
        // Their closures from the equilibrium, not from the chain's sum of lever arms: the
        // rounding of that sum, amplified by the closure's rate, put z's rates on fine meshes
        // 1e-4 off (`EigenDerivative::left_closure`).
        let closures = self.eigen.left_closures(&self.sensors, &lefts);
        let seen: Vec<(usize, usize, Complex<f64>, Complex<f64>)> = tube
            .sensors
            .nodes
            .iter()
            .zip(lefts)
            .zip(closures)
            .map(|((&node, (left, r_v)), closure)| {
                let at = adjoint.motion(v_field, node);
                let motion = Complex::new(axis.dot(&at.column(0)), axis.dot(&at.column(1)));
                let field = adjoint.field(&left);
                if let Some(closure) = closure {
                    adjoint.set_closure(field, closure);
                }
                (node, field, r_v, motion)
            })
            .collect();
        // The variation of sum Re(gamma_i d(m_i)) over the sensors i that have a coefficient.
        let of_motions = |gamma: &dyn Fn(usize, Complex<f64>) -> Option<Complex<f64>>| {
            let mut variation = Variation::default();
            for (i, &(node, l_field, r_v, motion)) in seen.iter().enumerate() {
                let Some(gamma) = gamma(i, motion) else { continue };
                variation.terms.extend(rate_of_a(l_field, gamma));
                variation.terms.push(Term {
                    left: v_field,
                    operator: Operator::Mass,
                    right: v_field,
                    coefficient: -gamma * r_v * 0.5,
                });
                variation.motions.push(Motion { field: v_field, node, weight: axis, coefficient: gamma });
            }
            variation
        };
        let z = of_motions(&|i, m| {
            let kappa = Complex::new(-m.im / (m.re * m.re), -1.0 / m.re);
            Some(kappa * (self.sign * [1.0, -1.0][i] / flow))
        });
        let mut variations = vec![omega, z];
        let amplitudes = if sensors { seen.len() } else { 0 };
        for s in 0..amplitudes {
            variations.push(of_motions(&|i, m| (i == s).then(|| m.conj() / m.norm())));
        }
        for (omega_j, phi) in modes {
            let phi = phi.map(|x| Complex::new(x, 0.0));
            let f = adjoint.field(&phi);
            // The mode's closure from its balance too, where that takes over.
            if let Some(closure) = self.eigen.undamped_closure(*omega_j, &phi) {
                adjoint.set_closure(f, closure);
            }
            let term = |operator, c: f64| Term { left: f, operator, right: f, coefficient: Complex::new(c, 0.0) };
            variations.push(Variation {
                terms: vec![term(Operator::Stiffness, 0.5 / omega_j), term(Operator::Mass, -0.5 * omega_j)],
                motions: Vec::new(),
            });
        }
        // One gradient per variation: omega, z, the sensors' amplitudes, then the modes.
        let mut gradients = adjoint.gradients(&variations);
        let modes = gradients.split_off(2 + amplitudes);
        let sensor_amplitudes = gradients.split_off(2);
        let z = gradients.swap_remove(1);
        ModalGradients { omega: gradients.swap_remove(0), z, sensor_amplitudes, modes }
    }
}

/// Each sensor's row `r` of its motion along the sensor direction, `r^T q = d . (DF q)_node`
/// for the reduced coordinates `q` of a tube of `nodes` nodes: the adjoint sweep of `d` at the
/// node (eq. 17).
pub fn sensor_rows(tube: &Tube<f64>, transfer: &Transfer<f64>, nodes: usize) -> Vec<DVector<Complex<f64>>> {
    let rows = tube.sensors.nodes.iter().map(|&node| {
        let mut y = vec![SVector::<f64, 7>::zeros(); nodes];
        y[node].fixed_rows_mut::<3>(0).copy_from(&tube.sensors.direction);
        transfer.adjoint(&y).map(|x| Complex::new(x, 0.0))
    });
    rows.collect()
}

/// One sensor's term of eq. (20): `d(Im v / Re v) = Im(dv)/Re(v) - Im(v)/Re(v)^2 Re(dv)`.
fn phase_derivative(v: Complex<f64>, dv: Complex<f64>) -> f64 {
    dv.im / v.re - v.im / (v.re * v.re) * dv.re
}
