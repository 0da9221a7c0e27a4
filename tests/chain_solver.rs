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
fn a_repeated_frequency_is_solved_on_the_chain() {
    // Two equal bending frequencies: one Lanczos start vector finds one of them and the Sturm
    // count sees both; block Lanczos from two starts then finds the pair, which is resolved
    // along the sensor axis, as the dense solver does. The dense EVD splits each repeated pair
    // by its rounding (up to 1e-13 relative here, against 1e-16 on the chain) and carries it
    // into the drive frequency (2e-12 at 16 elements): the two agree to 1e-11.
    use coriolis::analysis::ModeKind;
    for elements in [16, 17, 40] {
        let tube = common::straight_tube(1.0, elements, nalgebra::Vector3::z());
        let fast = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("chain analysis");
        let dense = analyze_dense(&tube, tube.path.mesh(), &Options::default()).expect("dense analysis");
        assert_eq!(fast.solver, Solver::Chain, "{elements}: no dense fallback");
        assert!(fast.drive_repeated && dense.drive_repeated, "{elements}: repeated");
        assert!(
            common::relative(fast.omega, dense.omega) < 1e-11,
            "{elements}: omega {} vs {}",
            fast.omega,
            dense.omega
        );
        assert!(common::relative(fast.sensitivity, dense.sensitivity) < 1e-9, "{elements}: z");
        for (a, b) in fast.modes.iter().zip(&dense.modes) {
            assert!(common::relative(a.omega, b.omega) < 1e-11, "{elements}: mode {} vs {}", a.omega, b.omega);
        }
        // The drive pair is labelled the same way: the drive along the sensor axis, its partner across.
        for a in [&fast, &dense] {
            assert_eq!([a.modes[0].kind, a.modes[1].kind], [ModeKind::AlongSensor, ModeKind::AcrossSensor]);
        }
    }
}

/// The stateful analysis (the start of the sensitivities) keeps Lanczos's listed shapes where
/// it took them to its shape tolerance instead of sharpening them by inverse iteration: they must
/// be as sharp. Two steps of inverse iteration at each mode's own shift change none of them by
/// more than rounding (measured 1e-14..4e-13; the highest listed mode kept as Lanczos has it at
/// the frequencies' tolerance would change by 2e-10 on the spatial tube, 5e-9 on the U-tube and
/// 3e-8 on the U-tube x16).
#[test]
fn listed_shapes_are_as_sharp_as_inverse_iteration_makes_them() {
    use coriolis::analysis::analyze_with_state;
    use coriolis::assembly::ChainSystem;
    use coriolis::modal::lanczos::sharpened;
    for (name, tube) in [
        ("U-tube", common::fixture()),
        ("U-tube x16", common::refined_utube(16)),
        ("spatial tube", common::spatial_tube()),
    ] {
        let (_, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
        let chain = ChainSystem { elements: &state.elements, transfer: &state.transfer };
        let sharp = sharpened(&chain, &state.undamped, &[]);
        for j in 0..sharp.omegas.len() {
            let (kept, sharpened) = (state.undamped.shapes.column(j), sharp.shapes.column(j));
            let change = (kept - sharpened).amax() / sharpened.amax();
            assert!(change < 1e-11, "{name}: mode {} shape changes by {change:e} when sharpened", j + 1);
        }
    }
}
