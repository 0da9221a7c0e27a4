//! Property test over random tubes: random chains of 2-6 straight and rolled arc segments (3D
//! shapes), free-form offsets and rotations of up to 3 nodes (`[[shape.node]]`), diameters,
//! materials and sensor pairs, each in both axial models; for random shape parameters the hand-derived
//! and dual derivatives of omega and z agree to 1e-7 and both agree with central differences to
//! 1e-4 (relative, with the near-zero floor of `verification::check`); the adjoint and the
//! forward form of the hand-derived path agree on every parameter; and the chain and dense
//! solvers agree.

mod common;

use coriolis::analysis::{analyze, Options};
use coriolis::design::Criterion;
use coriolis::geometry::{NodeShape, Path, Section, Segment, SegmentShape};
use coriolis::sensitivity::Parameter;
use coriolis::verification::check::{gradient_check, listed_modes, rounding_level};
use coriolis::{Axial, Fluid, Material, Sensors, Tube};
use nalgebra::Vector3;
use proptest::prelude::*;

fn segment() -> impl Strategy<Value = SegmentShape<f64>> {
    prop_oneof![
        (0.05f64..0.5).prop_map(|length| SegmentShape::Straight { length }),
        (0.05f64..0.3, 20.0f64..200.0, -180.0f64..180.0).prop_map(|(radius, angle, roll): (f64, f64, f64)| {
            SegmentShape::Arc { radius, angle: angle.to_radians(), roll: roll.to_radians() }
        }),
    ]
}

prop_compose! {
    fn random_tube()(
        shapes in prop::collection::vec((segment(), 2usize..5), 2..=6),
        outer in 0.005f64..0.05,
        wall in 0.6f64..0.95,
        youngs in 50e9f64..300e9,
        density in 2000.0f64..9000.0,
        fluid in 500.0f64..1500.0,
        sensor_fractions in (0.05f64..0.45, 0.55f64..0.95),
        direction in prop::array::uniform3(-1.0f64..1.0).prop_filter("non-zero", |d| d.iter().map(|x| x * x).sum::<f64>() > 0.1),
        shaped in prop::collection::vec((any::<prop::sample::Index>(), prop::array::uniform3(-2e-3f64..2e-3), prop::array::uniform3(-0.2f64..0.2)), 0..=3),
    ) -> Tube<f64> {
        let section = Section { outer_diameter: outer, inner_diameter: outer * wall };
        let segments: Vec<Segment<f64>> = shapes.iter().map(|&(shape, elements)| Segment { shape, elements, section }).collect();
        let n: usize = segments.iter().map(|s| s.elements).sum();
        let node = |f: f64| ((f * n as f64) as usize).clamp(1, n - 1);
        let mut nodes = [node(sensor_fractions.0), node(sensor_fractions.1)];
        if nodes[0] == nodes[1] { nodes[1] = (nodes[0] + 1).min(n - 1); nodes[0] = nodes[1] - 1; }
        Tube {
            material: Material { youngs_modulus: youngs, shear_modulus: youngs / 2.6, density },
            fluid: Fluid { density: fluid, profile_factor: 1.0, mass_flow: 1e-3, viscosity: 1e-3, design_pressure: 0.0, bend_losses: true },
            path: Path { start: Vector3::zeros(), direction: Vector3::y(), normal: Vector3::x(), segments, node_shapes: node_shapes(&shaped, n) },
            sensors: Sensors { nodes, direction: Vector3::from(direction).normalize() },
            drive_mode: 1,
            axial: Axial::Rigid,
        }
    }
}

/// The drawn node shapes on distinct free nodes of a tube of `n` elements (offsets of up to
/// 2 mm, rotations of up to 0.2 rad per axis).
fn node_shapes(drawn: &[(prop::sample::Index, [f64; 3], [f64; 3])], n: usize) -> Vec<NodeShape<f64>> {
    let mut shapes: Vec<NodeShape<f64>> = Vec::new();
    for (index, offset, rotation) in drawn {
        let node = 1 + index.index(n - 1);
        if shapes.iter().all(|s| s.index != node) {
            shapes.push(NodeShape { index: node, offset: Vector3::from(*offset), rotation: Vector3::from(*rotation) });
        }
    }
    shapes
}

/// The tube as drawn (axially rigid) and with `[model] axial = "flexible"`.
fn both_axial_models(rigid: &Tube<f64>) -> [Tube<f64>; 2] {
    [rigid.clone(), Tube { axial: Axial::Flexible, ..rigid.clone() }]
}

/// Tubes whose derivatives are well posed for a finite-difference check: the drive mode
/// separated from the next by 5 % (near a crossing the curvature of omega and z is large and
/// differences need far smaller steps than rounding allows), and both sensors moving along
/// their axis by at least 5 % of the largest motion (the phase of eq. (18) divides by it), ...
fn well_posed(tube: &Tube<f64>) -> bool {
    let Ok(a) = analyze(tube, &Options { mode_count: 2 }) else { return false };
    // ... and omega and z resolved: a tube whose z carries more than 1e-6 of rounding (a stiff,
    // tiny tube with a phase of 1e-9 rad) has no derivative worth checking.
    let Ok((d_omega, d_z)) = rounding_level(tube) else { return false };
    if d_omega > 1e-9 * a.omega || d_z > 1e-6 * a.sensitivity {
        return false;
    }
    let separated = a.modes.len() == 2 && a.modes[1].omega > 1.05 * a.modes[0].omega;
    let largest = a.drive_shape.iter().map(|u| u.map(|c| c.re).norm()).fold(0.0, f64::max);
    let moving = tube.sensors.nodes.iter().all(|&n| {
        let u = a.drive_shape[n].map(|c| c.re);
        u.dot(&tube.sensors.direction).abs() > 5e-2 * largest
    });
    separated && moving && !a.drive_repeated
}

proptest! {
    // A fixed seed keeps CI repeatable (change it, or the case count, to explore further).
    #![proptest_config(ProptestConfig { rng_seed: proptest::test_runner::RngSeed::Fixed(20261213), ..ProptestConfig::with_cases(32) })]
    #[test]
    fn hand_dual_and_differences_agree_on_random_tubes(rigid in random_tube(), picks in prop::array::uniform3(any::<prop::sample::Index>())) {
      // Each tube in both axial models (the paper's rigid reduction, and `eps_1` as a DOF).
      let posed: Vec<Tube<f64>> = both_axial_models(&rigid).into_iter().filter(well_posed).collect();
      prop_assume!(!posed.is_empty());
      for tube in posed {
        let all = Parameter::all(&tube);
        let mut parameters: Vec<Parameter> = picks.iter().map(|i| *i.get(&all)).collect();
        // A rotation component of a shaped node, where the rotation vector's Jacobian is not
        // the small-rotation one.
        if let Some(shape) = tube.path.node_shapes.first() {
            parameters.push(Parameter::NodeRotation { node: shape.index, axis: picks[0].index(3) });
        }
        let criteria = Criterion::all(listed_modes(&tube));
        let check = gradient_check(&tube, &parameters, &criteria, &mut |_| ()).expect("check runs on a well-posed tube");
        for row in &check.rows {
            prop_assert!(
                row.pass,
                "{} {}: hand {:e} dual {:e} fd {:e} (rel hand/dual {:e}, dual/fd {:e}; nominal {:?}) on {:?}",
                row.parameter, row.quantity, row.hand, row.dual, row.fd, row.rel_hand_dual, row.rel_dual_fd,
                check.nominal, tube
            );
        }
      }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: proptest::test_runner::RngSeed::Fixed(20261216), ..ProptestConfig::with_cases(32) })]
    /// The adjoint form (`analyze --gradients`, `gradcheck`, `optimize`) and the forward form
    /// (`sweep`) of the hand-derived sensitivities agree on every parameter of random tubes.
    #[test]
    fn adjoint_and_forward_agree_on_random_tubes(rigid in random_tube()) {
      let posed: Vec<Tube<f64>> = both_axial_models(&rigid).into_iter().filter(well_posed).collect();
      prop_assume!(!posed.is_empty());
      for tube in posed {
        common::adjoint_matches_forward(&tube);
      }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { rng_seed: proptest::test_runner::RngSeed::Fixed(20261215), ..ProptestConfig::with_cases(64) })]
    /// The chain solver of `analyze` (or its dense fallback) and the dense solver of the stateful
    /// analysis give the same drive frequency, sensitivity and mode list on random 3D tubes.
    #[test]
    fn chain_and_dense_solvers_agree_on_random_tubes(rigid in random_tube()) {
      for tube in both_axial_models(&rigid) {
        use coriolis::analysis::{analyze_dense, Solver};
        let options = Options::default();
        let (Ok(fast), Ok((dense, _))) = (analyze(&tube, &options), analyze_dense(&tube, tube.path.mesh(), &options).map(|a| (a, ()))) else {
            continue;
        };
        if fast.solver != Solver::Chain {
            continue;
        }
        // Each solver carries its own rounding, measured the same way on both (the outer
        // diameter moved by a few units of its last digit): the chain's from `rounding_level`,
        // the dense one's here. For omega it is about 1e-15 relative on the chain, and on the
        // dense EVD up to 1e-11 on the flexible model, whose axial DOFs (E A / l^0) widen the
        // spectrum; z carries the rounding of the small flow-induced phase (up to 1e-6 on slender
        // tubes).
        let outer = Parameter::parse("outer_diameter", &tube).expect("parameter");
        let (mut dense_omega_rounding, mut dense_z_rounding) = (0.0_f64, 0.0_f64);
        for k in 1..=8 {
            let mesh = outer.shaped_mesh(&tube, k as f64 * 2.0 * f64::EPSILON * outer.nominal(&tube));
            if let Ok(a) = analyze_dense(&tube, mesh, &options) {
                dense_omega_rounding = dense_omega_rounding.max((a.omega - dense.omega).abs());
                dense_z_rounding = dense_z_rounding.max((a.sensitivity - dense.sensitivity).abs());
            }
        }
        let (omega_rounding, z_rounding) = rounding_level(&tube).expect("rounding");
        let allowed = 1e-11_f64.max(10.0 * omega_rounding.max(dense_omega_rounding) / dense.omega);
        let relative = |a: f64, b: f64| (a - b).abs() / b.abs();
        prop_assert!(relative(fast.omega, dense.omega) < allowed, "omega {} vs {}", fast.omega, dense.omega);
        for (a, b) in fast.modes.iter().zip(&dense.modes) {
            prop_assert!(relative(a.omega, b.omega) < allowed, "mode {} vs {} on {:?} modes {:?}", a.omega, b.omega, tube, dense.modes);
        }
        let tolerance = 1e-10 * dense.sensitivity + 10.0 * z_rounding.max(dense_z_rounding);
        prop_assert!((fast.sensitivity - dense.sensitivity).abs() <= tolerance, "z {} vs {}", fast.sensitivity, dense.sensitivity);
      }
    }
}
