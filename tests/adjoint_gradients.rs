//! The adjoint form of the hand-derived sensitivities (one mesh gradient per output, then every
//! parameter by a dot product) against the forward (tangent) form (one sweep per parameter) on
//! every parameter of the fixtures, in both axial models: the same first variations, pulled
//! back instead of pushed forward, so they agree to rounding.

mod common;
use coriolis::analysis::{analyze_with_state, Options};
use coriolis::sensitivity::hand::HandSensitivity;
use coriolis::sensitivity::shape_rates::ShapeRate;
use coriolis::sensitivity::system_rates::SystemRate;
use coriolis::sensitivity::Parameter;
use coriolis::{Axial, Tube};
use nalgebra::DVector;

fn adjoint_matches_forward(tube: &Tube<f64>) {
    let (a, state) = analyze_with_state(tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let hand = HandSensitivity::new(tube, &a, &state, a.phase_difference.signum()).expect("derivatives");
    let modes: Vec<(f64, DVector<f64>)> =
        (0..a.modes.len()).map(|j| (state.undamped.omegas[j], state.undamped.shapes.column(j).into_owned())).collect();
    let gradients = hand.mesh_gradients(&modes);
    let parameters = Parameter::all(tube);
    // The scale of each output's rates over all parameters: a rate of rounding size (a rigid
    // turn) is compared against it.
    let mut rows = Vec::new();
    for parameter in &parameters {
        let shape = ShapeRate::new(tube, &a.mesh, parameter);
        let rate = SystemRate::new(tube, &a.mesh, state.chain(), &shape);
        let (omega, z) = hand.derivative_along(&rate);
        let mut forward = vec![omega, z];
        let mut adjoint = vec![gradients.omega.along(&shape), gradients.z.along(&shape)];
        for ((omega_j, phi), g) in modes.iter().zip(&gradients.modes) {
            let (u, du) = rate.forward(phi);
            let [dm, _, dk] = rate.products(phi, &u, &du);
            forward.push((phi.dot(&dk) - omega_j * omega_j * phi.dot(&dm)) / (2.0 * omega_j));
            adjoint.push(g.along(&shape));
        }
        rows.push((parameter.name(), forward, adjoint));
    }
    let outputs = rows[0].1.len();
    for k in 0..outputs {
        let scale = rows.iter().fold(0.0_f64, |m, r| m.max(r.1[k].abs()));
        for (name, forward, adjoint) in &rows {
            let (f, b) = (forward[k], adjoint[k]);
            assert!(
                (f - b).abs() <= 1e-9 * f.abs() + 1e-11 * scale,
                "{} output {k} along {name}: forward {f:e}, adjoint {b:e}",
                tube.axial.name()
            );
        }
    }
}

fn both_models(mut tube: Tube<f64>) {
    adjoint_matches_forward(&tube);
    tube.axial = Axial::Flexible;
    adjoint_matches_forward(&tube);
}

#[test]
fn the_u_tube_fixture() {
    both_models(common::fixture());
}

#[test]
fn a_spatial_tube() {
    both_models(common::spatial_tube());
}

#[test]
fn the_shaped_u_tube() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/shaped_utube.toml");
    both_models(coriolis::load_tube(std::path::Path::new(file)).expect("fixture"));
}
