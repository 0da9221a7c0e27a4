//! A straight clamped-clamped tube: the Euler-Bernoulli frequency, and a measurement sensitivity
//! that is the same for every sensor direction across the tube (its two bending planes are
//! equivalent, so the drive frequency is repeated), from 32 to 2000 elements: the chain solver
//! (block Lanczos with the repeated partner moved away) handles the repeated frequency in O(n).

mod common;
use coriolis::analysis::Solver;
use coriolis::{analyze, Options};
use nalgebra::Vector3;

const MESHES: [usize; 4] = [32, 128, 400, 2000];

#[test]
fn first_frequency_is_euler_bernoulli() {
    let length: f64 = 1.2;
    let (material, fluid, section) = common::steel_and_water();
    let p = section.properties();
    let mass_per_length = material.density * p.area + fluid.density * p.fluid_area;
    let expected =
        4.7300_f64.powi(2) * (material.youngs_modulus * p.bending_inertia / (mass_per_length * length.powi(4))).sqrt();
    for elements in MESHES {
        let tube = common::straight_tube(length, elements, Vector3::z());
        let a = analyze(&tube, &Options::default()).expect("analysis");
        assert!(
            common::relative(a.omega, expected) < 1e-3,
            "{elements}: omega {} vs Euler-Bernoulli {expected}",
            a.omega
        );
        assert!(a.drive_repeated, "{elements}: the two bending planes share the frequency");
        assert_eq!(a.solver, Solver::Chain, "{elements}: no dense fallback");
    }
}

#[test]
fn sensitivity_is_the_same_for_every_direction_across_the_tube() {
    for elements in MESHES {
        let reference =
            analyze(&common::straight_tube(1.2, elements, Vector3::z()), &Options::default()).expect("analysis");
        assert!(reference.sensitivity.is_finite() && reference.sensitivity > 0.0, "z = {}", reference.sensitivity);
        for angle in [0.3_f64, 1.0, std::f64::consts::FRAC_PI_2, 2.2, 3.0] {
            let direction = Vector3::new(0.0, angle.cos(), angle.sin());
            let a = analyze(&common::straight_tube(1.2, elements, direction), &Options::default()).expect("analysis");
            assert!(
                common::relative(a.sensitivity, reference.sensitivity) < 1e-8,
                "{elements} elements, direction {angle} rad: z {} vs {}",
                a.sensitivity,
                reference.sensitivity
            );
            assert!(common::relative(a.omega, reference.omega) < 1e-9);
        }
    }
}

/// The torsion mode of a straight tube moves no mass sideways: it is labelled `torsion` in both
/// models (the share of its rounding-size translations along the sensor axis once labelled it
/// `across-sensor` in one and `along-sensor` in the other), at the rod's `pi / L sqrt(G / rho)`
/// (the fluid does not turn with the tube), and no bending mode is.
#[test]
fn the_torsion_mode_is_labelled_torsion_in_both_models() {
    let length = 1.0;
    let (material, _, _) = common::steel_and_water();
    let expected = std::f64::consts::PI / length * (material.shear_modulus / material.density).sqrt();
    for axial in [coriolis::Axial::Rigid, coriolis::Axial::Flexible] {
        let mut tube = common::straight_tube(length, 64, Vector3::z());
        tube.axial = axial;
        let a = analyze(&tube, &Options { mode_count: 12 }).expect("analysis");
        let torsion: Vec<f64> =
            a.modes.iter().filter(|m| m.kind == coriolis::analysis::ModeKind::Torsion).map(|m| m.omega).collect();
        assert_eq!(torsion.len(), 1, "{axial:?}: {:?}", a.modes.iter().map(|m| (m.omega, m.kind)).collect::<Vec<_>>());
        assert!(common::relative(torsion[0], expected) < 1e-3, "{axial:?}: {} against {expected}", torsion[0]);
    }
}
