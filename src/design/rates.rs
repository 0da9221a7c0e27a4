//! Hand-derived rates of the smooth design criteria along one shape parameter, for constraints
//! of an optimizer: the centreline length, the pressure drop, the listed undamped frequencies,
//! the outlet clamp's position and every centreline sample (an envelope is a set of
//! per-sample bounds, each smooth).

use super::criteria::SAMPLES_PER_ELEMENT;
use super::pressure::pressure_drop_derivative;
use crate::analysis::{Analysis, DriveState};
use crate::element::deformation::initial_length_derivative;
use crate::element::inertia::hermite;
use crate::geometry::euler::{rotated_vector_jacobian, rotation_matrix};
use crate::sensitivity::shape_rates::ShapeRate;
use crate::sensitivity::system_rates::SystemRate;
use crate::sensitivity::Parameter;
use crate::tube::Tube;
use nalgebra::{DVector, Vector3};

/// Rates of the criteria along one parameter (SI units per SI unit of the parameter).
#[derive(Clone, Debug, PartialEq)]
pub struct CriteriaRate {
    /// `d(centreline length)/dp`.
    pub centreline_length: f64,
    /// `d(pressure drop)/dp` at the requested mass flow.
    pub pressure_drop: f64,
    /// `d omega_j/dp` of the listed undamped modes:
    /// `phi_j^T (dK - omega_j^2 dM) phi_j / (2 omega_j)` with `phi_j^T M phi_j = 1`.
    pub mode_frequencies: Vec<f64>,
    /// Rate of the outlet clamp's position (zero unless a path parameter moves it).
    pub outlet: Vector3<f64>,
    /// Rate of the outlet clamp's tangent `e_1`.
    pub outlet_tangent: Vector3<f64>,
    /// Rates of the centreline samples of [`super::criteria`] (inlet first, then
    /// `SAMPLES_PER_ELEMENT` per element).
    pub samples: Vec<Vector3<f64>>,
}

/// The rates of the smooth criteria of an analysed tube along `parameter`, the pressure drop at
/// `pressure_mass_flow` (kg/s).
pub fn criteria_rate(
    tube: &Tube<f64>,
    analysis: &Analysis,
    state: &DriveState,
    parameter: &Parameter,
    pressure_mass_flow: f64,
) -> CriteriaRate {
    let mesh = &analysis.mesh;
    let shape = ShapeRate::new(tube, mesh, parameter);
    let nodes = &mesh.nodes;
    let d_lengths: Vec<f64> = (0..analysis.element_lengths.len())
        .map(|e| initial_length_derivative(&nodes[e], &nodes[e + 1], &shape.nodes[e], &shape.nodes[e + 1]))
        .collect();
    // Inner-diameter rates from the fluid-area rates, dA~ = pi d dd / 2.
    let d_diameters: Vec<f64> = mesh
        .sections
        .iter()
        .zip(&shape.sections)
        .map(|(s, rate)| rate.map_or(0.0, |r| 2.0 * r.fluid_area / (std::f64::consts::PI * s.inner_diameter)))
        .collect();
    let pressure_drop = pressure_drop_derivative(
        mesh,
        &analysis.element_lengths,
        &d_lengths,
        &d_diameters,
        &tube.fluid,
        pressure_mass_flow,
    );
    let rate = SystemRate::new(tube, mesh, &state.system, &shape);
    let mode_frequencies = (0..analysis.modes.len())
        .map(|j| {
            let phi: DVector<f64> = state.undamped.shapes.column(j).into_owned();
            let (u, du) = rate.forward(&phi);
            let [dm, _, dk] = rate.products(&phi, &u, &du);
            let omega = state.undamped.omegas[j];
            (phi.dot(&dk) - omega * omega * phi.dot(&dm)) / (2.0 * omega)
        })
        .collect();
    let mut samples = vec![shape.nodes[0].position];
    for (e, (l0, dl0)) in analysis.element_lengths.iter().zip(&d_lengths).enumerate() {
        let ends = [(&nodes[e], &shape.nodes[e]), (&nodes[e + 1], &shape.nodes[e + 1])];
        // d(l^0 e_1) = dl^0 e_1 + l^0 d(R x)/d lambda d lambda at each end.
        let tangent = ends.map(|(node, rate)| {
            rotation_matrix(&node.euler).column(0) * *dl0
                + rotated_vector_jacobian(&node.euler, &Vector3::x()) * rate.euler * *l0
        });
        for k in 1..=SAMPLES_PER_ELEMENT {
            let (n, _) = hermite(k as f64 / SAMPLES_PER_ELEMENT as f64);
            samples.push(ends[0].1.position * n[0] + tangent[0] * n[1] + ends[1].1.position * n[2] + tangent[1] * n[3]);
        }
    }
    CriteriaRate {
        centreline_length: d_lengths.iter().sum(),
        pressure_drop,
        mode_frequencies,
        outlet: shape.nodes[nodes.len() - 1].position,
        outlet_tangent: rotated_vector_jacobian(&nodes[nodes.len() - 1].euler, &Vector3::x())
            * shape.nodes[nodes.len() - 1].euler,
        samples,
    }
}
