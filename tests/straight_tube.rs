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
        // Warned of like a nearly repeated one (it was not: only the header said so).
        let warnings = coriolis::design::criteria::criteria(&tube, &a, tube.fluid.mass_flow).warnings();
        assert!(warnings.iter().any(|w| w.contains("drive frequency is repeated")), "{elements}: {warnings:?}");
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

/// A straight tube whose middle node is moved 3e-5 of its length across it: its two bending
/// frequencies split by 4.3e-7, below the repeated-frequency tolerance, so the drive mode is the
/// member of the set that moves the sensors along their axis. The mode list must give that
/// member at its own frequency, the drive's (it listed the drive combination at the lower
/// frequency, the other plane's, and the other plane's shape at the drive's), and the other
/// member at the other frequency, for sensors along either plane.
#[test]
fn a_nearly_repeated_drive_frequency_is_listed_with_its_own_shape() {
    let frequencies: Vec<f64> = [Vector3::y(), Vector3::z()]
        .into_iter()
        .map(|direction| {
            let mut tube = common::straight_tube(1.0, 32, direction);
            tube.path.node_shapes.push(coriolis::geometry::NodeShape {
                index: 16,
                offset: Vector3::new(0.0, 3e-5, 0.0),
                rotation: Vector3::zeros(),
            });
            let a = analyze(&tube, &Options::default()).expect("analysis");
            assert!(a.drive_repeated, "{direction:?}: split below the tolerance");
            let (drive, other) = (&a.modes[0], &a.modes[1]);
            assert!(
                common::relative(drive.omega, a.omega) < 1e-10,
                "{direction:?}: listed {} against {}",
                drive.omega,
                a.omega
            );
            assert!(
                common::relative(other.omega, a.omega) > 1e-7,
                "{direction:?}: the other member at the other frequency"
            );
            // The drive member moves along the sensor direction, the other across it.
            let along = |m: &coriolis::analysis::ModeSummary| {
                let motion: f64 = m.shape.iter().map(|u| u.dot(&direction).powi(2)).sum();
                motion / m.shape.iter().map(|u| u.norm_squared()).sum::<f64>()
            };
            assert!(along(drive) > 0.99 && along(other) < 0.01, "{direction:?}: {} {}", along(drive), along(other));
            a.omega
        })
        .collect();
    // The node moved in y stiffens bending in the x-y plane: sensors along y drive the higher.
    assert!(frequencies[0] > frequencies[1] * (1.0 + 1e-7), "{frequencies:?}");
}
