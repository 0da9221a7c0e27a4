//! The chain solver (Lanczos and the O(n) shifted solve, no dense matrix) against the dense one
//! (dense reduced matrices and their full EVD): the same drive frequency, sensitivity and mode
//! list, and the dense fallback where the chain solver cannot confirm its modes.

mod common;
use coriolis::analysis::{analyze_dense, analyze_mesh, Options, Solver};
use coriolis::Tube;

fn compare(name: &str, tube: &Tube<f64>, expected: Solver) {
    let options = Options::default();
    let fast = analyze_mesh(tube, tube.path.mesh(), &options).expect("chain analysis");
    let dense = analyze_dense(tube, tube.path.mesh(), &options).expect("dense analysis");
    assert_eq!(fast.solver, expected, "{name}: solver");
    assert_eq!(dense.solver, Solver::Dense, "{name}: the oracle is dense");
    assert!(common::relative(fast.omega, dense.omega) < 1e-12, "{name}: omega {} vs {}", fast.omega, dense.omega);
    let dz = common::relative(fast.sensitivity, dense.sensitivity);
    assert!(dz < 1e-9, "{name}: z {} vs {} ({dz:e})", fast.sensitivity, dense.sensitivity);
    assert_eq!(fast.modes.len(), dense.modes.len(), "{name}: mode count");
    for (j, (a, b)) in fast.modes.iter().zip(&dense.modes).enumerate() {
        assert!(common::relative(a.omega, b.omega) < 1e-12, "{name}: mode {} omega {} vs {}", j + 1, a.omega, b.omega);
        assert_eq!(a.kind, b.kind, "{name}: mode {} kind", j + 1);
    }
}

#[test]
fn chain_and_dense_solvers_agree_on_the_utube_and_its_refinements() {
    compare("U-tube", &common::fixture(), Solver::Chain);
    compare("U-tube x4", &common::refined_utube(4), Solver::Chain);
}

#[test]
fn chain_and_dense_solvers_agree_on_a_spatial_tube() {
    compare("spatial tube", &common::spatial_tube(), Solver::Chain);
}

#[test]
fn a_repeated_frequency_falls_back_to_the_dense_solver() {
    // Two equal bending frequencies: one Lanczos start vector finds one of them, the Sturm count
    // sees both, and the dense solver resolves the pair along the sensor axis.
    let tube = common::straight_tube(1.0, 16, nalgebra::Vector3::z());
    compare("straight tube", &tube, Solver::Dense);
    assert!(analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis").drive_repeated);
}
