//! The dual-number path: the generic element and transfer code run on num-dual's numbers seeded
//! on one parameter, and the chain operators of eq. (14) applied in dual arithmetic. The dual
//! parts of the operators are exact rates and share no formula with the hand-derived ones
//! ([`super::system_rates`]); from them the drive eigenpair's rate follows by one bordered solve
//! (the first-order Newton step from the converged pair, Nelson's system, [`super::nelson`]),
//! and each undamped mode's frequency rate by the stationary Rayleigh quotient
//! `omega_j^2 = phi^T K phi / phi^T M phi`. Everything is O(n).
//!
//! Both formulas are exact only at an exact eigenpair of the system whose rates they take. The
//! value parts of the dual system are not bit for bit the f64 system of the analysis (num-dual
//! rounds some operations differently, by an ulp), and on stiff chains (short end elements, or
//! the axial stiffness `E A / l^0` of every element in the flexible model) the propagators
//! amplify that to about `1e-12` in the nodal motion; with the analysis's pair the formulas then
//! carried errors of about `1e-7` relative where the hand-derived rates and the differences
//! agree to `1e-8`. So the pair and the modes are first refined on the dual system's own value
//! parts (a few O(n) solves), and every solve here uses that system.
//! (`tests/intermediate_derivatives.rs` checks the eigenpair step itself against full Newton
//! iterations on the dense dual matrices.)

use super::nelson::EigenDerivative;
use crate::analysis::{elements, AnalysisError, DriveState};
use crate::assembly::{transfer, ChainSystem, Transfer};
use crate::element::Element;
use crate::geometry::path::Mesh;
use crate::modal::gyroscopic::{drive_eigenpair, drive_shift, ChainOperators, Eigenpair};
use crate::modal::lanczos::sharpened;
use crate::modal::measurement::{along, amplitude, nodal_mode, phase_difference};
use crate::sensitivity::Parameter;
use crate::tube::Tube;
use nalgebra::{Complex, DVector};
use num_dual::Dual64;

/// The tube's elements and transfer functions on dual numbers seeded on one parameter, with the
/// drive frequency, `z` and the undamped frequencies as dual numbers.
pub struct DualDrive {
    /// The mesh, moving with the parameter.
    pub mesh: Mesh<Dual64>,
    /// Its elements.
    pub elements: Vec<Element<Dual64>>,
    /// Drive frequency `omega` (rad/s).
    pub omega: Dual64,
    /// Measurement sensitivity `z` (rad s/kg), with the sign that makes the nominal value positive.
    pub z: Dual64,
    /// Each sensor's drive-mode amplitude at unit modal mass ([`amplitude`], m/sqrt(kg)).
    pub sensor_amplitudes: [Dual64; 2],
    /// The undamped frequencies of the state's modes (rad/s).
    pub modes: Vec<Dual64>,
}

/// `X v` of a real-valued dual operator for a complex f64 vector, the dual parts only.
fn rate_of(x: impl Fn(&DVector<Dual64>) -> DVector<Dual64>, v: &DVector<Complex<f64>>) -> DVector<Complex<f64>> {
    let (re, im) = (x(&v.map(|c| Dual64::from(c.re))), x(&v.map(|c| Dual64::from(c.im))));
    DVector::from_fn(v.len(), |i, _| Complex::new(re[i].eps, im[i].eps))
}

/// The drive quantities and undamped frequencies of `tube` by dual numbers seeded on `parameter`,
/// from the solved f64 `state`; `sign` makes the nominal `z` positive.
pub fn dual_drive(
    tube: &Tube<f64>,
    state: &DriveState,
    parameter: &Parameter,
    sign: f64,
) -> Result<DualDrive, AnalysisError> {
    let mesh = parameter.shaped_mesh(tube, Dual64::new(0.0, 1.0));
    let elements = elements(&mesh, &tube.material, &tube.fluid);
    let transfer: Transfer<Dual64> = transfer(&mesh.nodes, &elements, tube.axial)?;
    let chain = ChainSystem { elements: &elements, transfer: &transfer };
    let flow = tube.fluid.mass_flow;
    let real_elements: Vec<Element<f64>> = elements.iter().map(|e| e.map(|x| x.re)).collect();
    let real_transfer = transfer.map(|x| x.re);
    let real = ChainSystem { elements: &real_elements, transfer: &real_transfer };
    let pair = refined_pair(&real, flow, &state.pair)?;
    let (s, v) = (pair.eigenvalue, &pair.vector);
    // dA v = d(K - omega^2 M + i omega Q C1) v at fixed (s, v): the dual part of the residual.
    let lift = |x: DVector<f64>| x.map(Dual64::from);
    let (a, b) = (lift(v.map(|c| c.re)), lift(v.map(|c| c.im)));
    let ([re, im], _) = chain.gyroscopic_residual(&a, &b, Dual64::from(s.im), Dual64::from(flow));
    let da_v = DVector::from_fn(v.len(), |i, _| Complex::new(re[i].eps, im[i].eps));
    let dm_v = rate_of(|x| chain.mass_times(x), v);
    let eigen = EigenDerivative::new(real, flow, &pair).map_err(|_| AnalysisError::SingularDerivativeSystem)?;
    let (_, dv) = eigen.derivative(&dm_v, &da_v);
    // The closure's share of `dA v` at the balance's closure of `v` where that takes over, as the
    // hand-derived rates take it (`EigenDerivative::eigenvalue_rate_closed`).
    let last = elements.len() - 1;
    let (eps_re, eps_im) = (&transfer.last_element * &a, &transfer.last_element * &b);
    let eps: [Complex<f64>; 6] = std::array::from_fn(|k| Complex::new(eps_re[k].re, eps_im[k].re));
    let d_eps: [Complex<f64>; 6] = std::array::from_fn(|k| Complex::new(eps_re[k].eps, eps_im[k].eps));
    let dk = elements[last].stiffness.map(|x| x.eps);
    let ds = eigen.eigenvalue_rate_closed(&da_v, &eps, &d_eps, &dk);
    let moving =
        DVector::from_fn(v.len(), |i, _| Complex::new(Dual64::new(v[i].re, dv[i].re), Dual64::new(v[i].im, dv[i].im)));
    let shape = nodal_mode(&transfer, &moving);
    let [p, q] = tube.sensors.nodes.map(|node| along(&shape[node], &tube.sensors.direction));
    let (z, sensor_amplitudes) = (phase_difference(p, q) * Dual64::from(sign / flow), [p, q].map(amplitude));
    let undamped = sharpened(&real, &state.undamped, &[]);
    let k_last = &real_elements[last].stiffness;
    let modes = (0..undamped.omegas.len())
        .map(|j| {
            let shape = undamped.shapes.column(j).into_owned();
            let phi = lift(shape.clone());
            let (k, m) = (phi.dot(&chain.stiffness_times(&phi)), phi.dot(&chain.mass_times(&phi)));
            let omega = nalgebra::ComplexField::sqrt(k / m);
            // The closure's share of `phi^T dK phi`, `2 d_eps^T K eps + eps^T dK eps`, taken again
            // at the balance's `eps` where that takes over (as the hand-derived rate takes it).
            let closed = eigen.undamped_closure(omega.re, &shape.map(|x| Complex::new(x, 0.0)));
            let Some(balanced) = closed else { return omega };
            let closure = &transfer.last_element * &phi;
            let (e, d_e) = (closure.map(|x| x.re), closure.map(|x| x.eps));
            let hat = nalgebra::Vector6::from_fn(|i, _| balanced[(i, 0)]);
            let e = nalgebra::Vector6::from_iterator(e.iter().copied());
            let d_e = nalgebra::Vector6::from_iterator(d_e.iter().copied());
            let share = |e: &nalgebra::Vector6<f64>| 2.0 * d_e.dot(&(k_last * e)) + e.dot(&(dk * e));
            omega + Dual64::new(0.0, (share(&hat) - share(&e)) / (2.0 * omega.re * m.re))
        })
        .collect();
    Ok(DualDrive { mesh, elements, omega: Dual64::new(s.im, ds.im), z, sensor_amplitudes, modes })
}

/// The drive eigenpair `start` refined on `system` by the production iteration (simplified
/// Newton with the frozen shifted factor, [`drive_eigenpair`]).
fn refined_pair(
    system: &ChainSystem<'_, f64>,
    flow: f64,
    start: &Eigenpair<f64>,
) -> Result<Eigenpair<f64>, AnalysisError> {
    let omega = start.eigenvalue.im;
    let solver = system.shifted(drive_shift(omega)).ok_or(AnalysisError::SingularDerivativeSystem)?;
    let operators = ChainOperators { chain: *system, mass_flow: flow, moved: &[], shift: 0.0 };
    Ok(drive_eigenpair(&operators, |f| solver.solve(f), omega, start)?)
}

/// `(d omega/dp, d z/dp)` by dual numbers seeded on `parameter`.
pub fn dual_derivative(
    tube: &Tube<f64>,
    state: &DriveState,
    parameter: &Parameter,
    sign: f64,
) -> Result<(f64, f64), AnalysisError> {
    let drive = dual_drive(tube, state, parameter, sign)?;
    Ok((drive.omega.eps, drive.z.eps))
}
