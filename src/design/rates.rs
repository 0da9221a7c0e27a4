//! Rates of the [`Measures`] along one shape parameter, two independent ways, each as measures
//! on dual numbers (value and rate) so that every criterion's rate follows from the same
//! [`super::criterion`] code:
//!
//! - [`hand_measures`]: the hand-derived rates: the shape rates of the nodes and sections,
//!   `dl^0` (section 3.1.2), `d omega` and `d z` ([`HandSensitivity`]), the listed frequencies'
//!   `d omega_j = phi_j^T (dK - omega_j^2 dM) phi_j / (2 omega_j)` (`phi_j^T M phi_j = 1`) and
//!   the centreline, the tangents and the pressure drop (through its generic formula on the
//!   moving mesh) then carry them by the chain rule.
//! - [`dual_measures`]: the generic element and transfer code on dual numbers seeded on the
//!   parameter, with the chain operators in dual arithmetic ([`dual_drive`]).

use super::criterion::Criterion;
use super::measures::{Measures, Selection};
use super::pressure::pressure_drop_pascal;
use crate::analysis::{Analysis, AnalysisError, DriveState};
use crate::element::deformation::initial_length_derivative;
use crate::geometry::path::{Mesh, Node};
use crate::geometry::section::Section;
use crate::sensitivity::dual::{dual_drive, DualDrive};
use crate::sensitivity::hand::HandSensitivity;
use crate::sensitivity::shape_rates::ShapeRate;
use crate::sensitivity::system_rates::SystemRate;
use crate::sensitivity::Parameter;
use crate::tube::Tube;
use nalgebra::DVector;
use num_dual::Dual64;

/// The hand-derived rates of the measures of an analysed tube along `parameter`, the pressure
/// drop at `mass_flow` (kg/s).
pub fn hand_measures(
    tube: &Tube<f64>,
    analysis: &Analysis,
    state: &DriveState,
    hand: &HandSensitivity,
    parameter: &Parameter,
    mass_flow: f64,
) -> Measures<Dual64> {
    let mesh = &analysis.mesh;
    let shape = ShapeRate::new(tube, mesh, parameter);
    let lift = |x: f64, dx: f64| Dual64::new(x, dx);
    let nodes = &mesh.nodes;
    let d_lengths: Vec<f64> = (0..analysis.element_lengths.len())
        .map(|e| initial_length_derivative(&nodes[e], &nodes[e + 1], &shape.node(e), &shape.node(e + 1)))
        .collect();
    let d_diameters: Vec<(f64, f64)> = (0..mesh.element_count()).map(|e| shape.diameter(e)).collect();
    let moving = Mesh {
        origin: mesh.origin.map(Dual64::from),
        nodes: nodes
            .iter()
            .enumerate()
            .map(|(j, n)| (n, shape.node(j)))
            .map(|(n, r)| Node {
                position: n.position.zip_map(&r.position, lift),
                euler: n.euler.zip_map(&r.euler, lift),
            })
            .collect(),
        sections: mesh
            .sections
            .iter()
            .zip(&d_diameters)
            .map(|(s, &(d_outer, d_inner))| Section {
                outer_diameter: lift(s.outer_diameter, d_outer),
                inner_diameter: lift(s.inner_diameter, d_inner),
            })
            .collect(),
        segment_of_element: mesh.segment_of_element.clone(),
    };
    let lengths: Vec<Dual64> = analysis.element_lengths.iter().zip(&d_lengths).map(|(&l, &dl)| lift(l, dl)).collect();
    let rate = SystemRate::new(tube, mesh, state.chain(), &shape);
    let (d_omega, d_z) = hand.derivative_along(&rate);
    let modes = (0..analysis.modes.len())
        .map(|j| {
            let phi: DVector<f64> = state.undamped.shapes.column(j).into_owned();
            let (u, du) = rate.forward(&phi);
            let [dm, _, dk] = rate.products(&phi, &u, &du);
            let omega = state.undamped.omegas[j];
            lift(omega, (phi.dot(&dk) - omega * omega * phi.dot(&dm)) / (2.0 * omega))
        })
        .collect();
    // The pressure drop's rate: its generic formula on the moving mesh (the hand-derived node,
    // section and length rates), as for the geometric measures.
    let pressure = pressure_drop_pascal(&moving, &lengths, &tube.fluid, mass_flow);
    let (omega, z) = (lift(analysis.omega, d_omega), lift(analysis.sensitivity, d_z));
    Measures::new(&moving, lengths, omega, z, modes, pressure, tube.fluid.design_pressure)
}

/// The hand-derived rates of the measures along each of `parameters` (the eigen factorizations
/// shared), the pressure drop at `mass_flow` (kg/s).
pub fn hand_rates(
    tube: &Tube<f64>,
    analysis: &Analysis,
    state: &DriveState,
    parameters: &[Parameter],
    mass_flow: f64,
) -> Result<Vec<Measures<Dual64>>, AnalysisError> {
    let hand = HandSensitivity::new(tube, analysis, state, analysis.phase_difference.signum())?;
    Ok(parameters.iter().map(|p| hand_measures(tube, analysis, state, &hand, p, mass_flow)).collect())
}

/// The hand-derived gradient of each of `criteria` over `parameters` (`[parameter][criterion]`,
/// SI units of the criterion per SI unit of the parameter), the pressure drop at `mass_flow`;
/// `progress` is told after each parameter.
///
/// ```
/// use coriolis::analysis::{analyze_with_state, Options};
/// use coriolis::design::{rates::criteria_gradients, Criterion};
/// use coriolis::sensitivity::Parameter;
/// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
/// let tube = coriolis::load_tube(std::path::Path::new(file)).expect("fixture");
/// let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
/// let outer = Parameter::parse("outer_diameter", &tube).expect("parameter");
/// let criteria = [Criterion::Omega, Criterion::Sensitivity];
/// let table = criteria_gradients(&tube, &analysis, &state, &[outer], &criteria, 1e-3, &mut |_| ()).expect("rates");
/// // A thicker wall stiffens the tube (section 4.2): omega rises, z falls.
/// assert!(table[0][0] > 0.0 && table[0][1] < 0.0);
/// ```
pub fn criteria_gradients(
    tube: &Tube<f64>,
    analysis: &Analysis,
    state: &DriveState,
    parameters: &[Parameter],
    criteria: &[Criterion],
    mass_flow: f64,
    progress: crate::Progress<'_>,
) -> Result<Vec<Vec<f64>>, AnalysisError> {
    let values = Measures::of(analysis, &tube.fluid, mass_flow);
    let selection = Selection::of(analysis);
    let hand = HandSensitivity::new(tube, analysis, state, analysis.phase_difference.signum())?;
    // One parameter's measures at a time: each holds the whole moving mesh, O(n).
    Ok(parameters
        .iter()
        .enumerate()
        .map(|(done, p)| {
            let rates = hand_measures(tube, analysis, state, &hand, p, mass_flow);
            progress(done + 1);
            criteria.iter().map(|c| c.rate(&values, &rates, &selection)).collect()
        })
        .collect())
}

/// The rates of the measures of an analysed tube by dual numbers seeded on `parameter`, from
/// the converged `f64` drive pair and listed modes of `state` ([`dual_drive`]), the pressure
/// drop at `mass_flow`.
pub fn dual_measures(
    tube: &Tube<f64>,
    analysis: &Analysis,
    state: &DriveState,
    parameter: &Parameter,
    mass_flow: f64,
) -> Result<Measures<Dual64>, AnalysisError> {
    let DualDrive { mesh, elements, omega, z, mut modes } =
        dual_drive(tube, state, parameter, analysis.phase_difference.signum())?;
    modes.truncate(analysis.modes.len());
    let lengths: Vec<Dual64> = elements.iter().map(|e| e.initial_length).collect();
    let pressure = pressure_drop_pascal(&mesh, &lengths, &tube.fluid, mass_flow);
    Ok(Measures::new(&mesh, lengths, omega, z, modes, pressure, tube.fluid.design_pressure))
}
