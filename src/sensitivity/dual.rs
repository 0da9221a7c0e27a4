//! The dual-number path: the generic element and transfer code run on num-dual's numbers seeded
//! on one parameter, and the chain operators of eq. (14) applied in dual arithmetic. The dual
//! parts of the operators are exact rates and share no formula with the hand-derived ones
//! ([`super::system_rates`]); from them the drive eigenpair's rate follows by one bordered solve
//! (the first-order Newton step from the converged pair, Nelson's system, [`super::nelson`]),
//! and each undamped mode's frequency rate by the stationary Rayleigh quotient
//! `omega_j^2 = phi^T K phi / phi^T M phi`. Everything is O(n). On long chains, where the loop's
//! closure comes from its balance, the sensors' motions take the adjoint form instead
//! (`balanced_sensor_motions`; the bordered solve carries the closure's rounding into the
//! eigenvector's rate), and the closures' shares of the eigenvalue's and the modes' rates are
//! taken at the balances' closures.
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

use super::hand::sensor_rows;
use super::nelson::{closes_by_balance, complex_closure, EigenDerivative};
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
    // The chain's length alone decides (the bordered solve of short chains stays independent of
    // the balance that the hand-derived rates take for a close partner).
    let by_balance = closes_by_balance(elements.len(), None);
    let eigen =
        EigenDerivative::new(real, flow, &pair, by_balance).map_err(|_| AnalysisError::SingularDerivativeSystem)?;
    // The closure's share of `dA v` at the balance's closure of `v` where that takes over, as the
    // hand-derived rates take it (`EigenDerivative::eigenvalue_rate_closed`).
    let last = elements.len() - 1;
    let (eps_re, eps_im) = (&transfer.last_element * &a, &transfer.last_element * &b);
    let eps: [Complex<f64>; 6] = std::array::from_fn(|k| Complex::new(eps_re[k].re, eps_im[k].re));
    let d_eps: [Complex<f64>; 6] = std::array::from_fn(|k| Complex::new(eps_re[k].eps, eps_im[k].eps));
    let dk = elements[last].stiffness.map(|x| x.eps);
    let ds = eigen.eigenvalue_rate_closed(&da_v, &eps, &d_eps, &dk);
    let rates = OperatorRates { mode: v, transfer: &transfer, real_transfer: &real_transfer, da_v: &da_v, dm_v: &dm_v };
    let closure = ClosureRates { stiffness: real_elements[last].stiffness, stiffness_rate: dk, eps, d_eps };
    let [p, q] = match balanced_sensor_motions(tube, &eigen, &rates, &closure) {
        Some(motions) => motions,
        None => {
            // The eigenvector's rate by the bordered solve.
            let (_, dv) = eigen.derivative(&dm_v, &da_v);
            let moving = DVector::from_fn(v.len(), |i, _| {
                Complex::new(Dual64::new(v[i].re, dv[i].re), Dual64::new(v[i].im, dv[i].im))
            });
            let shape = nodal_mode(&transfer, &moving);
            tube.sensors.nodes.map(|node| along(&shape[node], &tube.sensors.direction))
        }
    };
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

/// The dual numbers' rates of the operators at the drive mode `v`: `dA v`, `dM v`, and the
/// transfer functions (value and rate).
struct OperatorRates<'a> {
    mode: &'a DVector<Complex<f64>>,
    transfer: &'a Transfer<Dual64>,
    real_transfer: &'a Transfer<f64>,
    da_v: &'a DVector<Complex<f64>>,
    dm_v: &'a DVector<Complex<f64>>,
}

/// The last element's stiffness `K` and its rate, and the drive mode's closure `eps = Z v` (the
/// chain's sum) with its rate at fixed `v`, `d_eps = dZ v`.
struct ClosureRates {
    stiffness: nalgebra::Matrix6<f64>,
    stiffness_rate: nalgebra::Matrix6<f64>,
    eps: [Complex<f64>; 6],
    d_eps: [Complex<f64>; 6],
}

/// The sensors' motions along the sensor direction with their rates, on long chains where the
/// drive mode's closure comes from its balance ([`EigenDerivative::mode_closure`]; `None`
/// elsewhere): by the adjoint form of Nelson's method ([`EigenDerivative::functional_lefts`],
/// the left fields' closures from their balances), `d(m) = d . (dDF v) + l^T dA v - (r^T v)/2
/// v^T dM v` on the dual numbers' operator rates, with the closure's share of `l^T dA v`,
/// `(Z l) . (dK eps + K d_eps) + (dZ l) . K eps`, taken at the balances' closures of `l` and `v`.
/// The forward bordered solve carries the rounding of the closure's sum into the eigenvector's
/// rate: on a rolled spatial tube of 2000 elements z's rate by the inlet leg was 2.6e-3 off the
/// differences with it, 2.5e-4 with this (the hand-derived one 4e-8). The left fields are those
/// of the hand-derived rates; the operator rates, the bulk of what is checked, stay the dual
/// numbers' own.
fn balanced_sensor_motions(
    tube: &Tube<f64>,
    eigen: &EigenDerivative<'_>,
    rates: &OperatorRates<'_>,
    closure: &ClosureRates,
) -> Option<[Complex<Dual64>; 2]> {
    use nalgebra::Vector6;
    let v_hat = eigen.mode_closure()?;
    let (v, d) = (rates.mode, &tube.sensors.direction);
    let lifted = v.map(|c| Complex::new(Dual64::from(c.re), Dual64::from(c.im)));
    let fixed = nodal_mode(rates.transfer, &lifted);
    let functionals = eigen.functionals(&sensor_rows(tube, rates.real_transfer, fixed.len()));
    let lefts = eigen.functional_lefts(&functionals);
    let closures = eigen.left_closures(&functionals, &lefts);
    let (k, dk) = (closure.stiffness.cast::<Complex<f64>>(), closure.stiffness_rate.cast::<Complex<f64>>());
    let (e, de) = (Vector6::from(closure.eps), Vector6::from(closure.d_eps));
    let z = rates.real_transfer.last_element.map(|x| Complex::new(x, 0.0));
    let dz = rates.transfer.last_element.map(|x| Complex::new(x.eps, 0.0));
    let six = |x: DVector<Complex<f64>>| Vector6::from_iterator(x.iter().copied());
    let e_hat = complex_closure(&v_hat);
    let mut motions = tube.sensors.nodes.iter().zip(&lefts).zip(&closures).map(|((&node, (l, r_v)), l_hat)| {
        let (zl, dzl) = (six(&z * l), six(&dz * l));
        let zl_hat = l_hat.as_ref().map_or(zl, complex_closure);
        let share = zl_hat.dot(&(dk * e_hat + k * de)) - zl.dot(&(dk * e + k * de)) + dzl.dot(&(k * (e_hat - e)));
        let rate = l.dot(rates.da_v) - *r_v * 0.5 * v.dot(rates.dm_v) + share;
        let at = along(&fixed[node], d);
        Complex::new(Dual64::new(at.re.re, at.re.eps + rate.re), Dual64::new(at.im.re, at.im.eps + rate.im))
    });
    Some([motions.next()?, motions.next()?])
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
