//! The adjoint form of the hand-derived sensitivities (one mesh gradient per output, then every
//! parameter by a dot product) against the forward (tangent) form (one sweep per parameter) on
//! every parameter of the fixtures, in both axial models: the same first variations, pulled
//! back instead of pushed forward, so they agree to rounding (`tests/random_tube_derivatives.rs`
//! checks the same on random tubes).

mod common;
use common::adjoint_matches_forward;
use coriolis::{Axial, Tube};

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
