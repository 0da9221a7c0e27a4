//! A round tube has no roll: a free-form node's rotation turns its triad only by the swing that
//! turns its tangent, so that the triad never rolls against its neighbours inside an element
//! (where eq. (1) would read the roll into the bending of the element's two ends: 0.1 rad at the
//! U's first leg node moved z by 2.2e-3 before).

mod common;
use coriolis::design::criteria::{criteria, ELEMENT_ROLL_WARNING};
use coriolis::geometry::euler;
use coriolis::geometry::path::{rotation_between, NodeShape};
use coriolis::{analyze, Options, Tube};
use nalgebra::Vector3;
use proptest::prelude::*;

/// The bundled spatial tube (its sensor direction given).
const SPATIAL: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/stainless_spatial.toml");

/// `tube` with node `index` turned by the rotation vector `rotation`.
fn turned(tube: &Tube<f64>, index: usize, rotation: Vector3<f64>) -> Tube<f64> {
    let mut out = tube.clone();
    out.path.node_shapes.push(NodeShape { index, offset: Vector3::zeros(), rotation });
    out
}

/// The unit tangent of node `index` as the path places it.
fn path_tangent(tube: &Tube<f64>, index: usize) -> Vector3<f64> {
    euler::tangent(&tube.path.mesh().nodes[index].euler)
}

fn omega_and_z(tube: &Tube<f64>) -> (f64, f64) {
    let a = analyze(tube, &Options::default()).expect("the tube is analysed");
    (a.omega, a.sensitivity)
}

#[test]
fn a_node_rolled_about_its_own_tangent_changes_nothing() {
    let base = common::fixture();
    let (omega, z) = omega_and_z(&base);
    // A leg node between the two long elements, and a node in the bend.
    for index in [1, 5] {
        let tangent = path_tangent(&base, index);
        for angle in [0.1, 0.5, -1.0] {
            let (w, s) = omega_and_z(&turned(&base, index, tangent * angle));
            assert!(common::relative(w, omega) < 1e-12, "node {index}, roll {angle}: omega {w} vs {omega}");
            assert!(common::relative(s, z) < 1e-12, "node {index}, roll {angle}: z {s} vs {z}");
        }
    }
}

#[test]
fn the_roll_left_by_nodes_turned_about_crossed_axes_is_warned_of() {
    let base = coriolis::load_tube(std::path::Path::new(SPATIAL)).expect("fixture is valid");
    let rolls = |tube: &Tube<f64>| {
        let a = analyze(tube, &Options::default()).expect("the tube is analysed");
        let c = criteria(tube, &a, tube.fluid.mass_flow);
        let warned = c.warnings().iter().any(|w| w.contains("rolled against each other"));
        (c.largest_element_roll.0, warned)
    };
    // The path's own mesh: no roll to rounding, and no warning.
    let (roll, warned) = rolls(&base);
    assert!(roll < 1e-12 && !warned, "{roll}");
    // Two neighbours turned about crossed axes: the second-order roll their swings leave in the
    // element between them and its neighbours (about 2.8 degrees here).
    let crossed = turned(&turned(&base, 4, Vector3::new(0.4, 0.0, 0.0)), 5, Vector3::new(0.0, 0.0, 0.4));
    let (roll, warned) = rolls(&crossed);
    assert!(roll > ELEMENT_ROLL_WARNING && warned, "{roll}");
    // The text report shows the roll where there is one.
    let dir = tempfile::tempdir().expect("a temporary folder");
    let report = |tube: &Tube<f64>| {
        let file = dir.path().join("tube.toml");
        std::fs::write(&file, coriolis::input::tube_file_text(tube)).expect("written");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
            .arg("analyze")
            .arg(&file)
            .output()
            .expect("runs");
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    assert!(report(&crossed).contains("largest element roll     2.786 deg (element 3"), "{}", report(&crossed));
    assert!(!report(&base).contains("largest element roll"));
}

#[test]
fn a_half_turn_about_the_tangent_is_not_warned_of_as_a_turn() {
    let base = common::fixture();
    let half_turn = |tube: &Tube<f64>| tube.warnings().iter().any(|w| w.contains("past the half turn"));
    let tangent = path_tangent(&base, 8);
    // 3.1 rad about the tangent turns nothing; about an axis across it, the triad turns by 3.1.
    assert!(!half_turn(&turned(&base, 8, tangent * 3.1)));
    let across = tangent.cross(&Vector3::z()).normalize();
    assert!(half_turn(&turned(&base, 8, across * 3.1)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    #[test]
    fn only_the_tangent_a_rotation_gives_its_node_matters(
        rotation in prop::array::uniform3(-0.15f64..0.15),
        node in 1usize..10,
    ) {
        let base = coriolis::load_tube(std::path::Path::new(SPATIAL)).expect("fixture is valid");
        let rotation = Vector3::from(rotation);
        let tangent = path_tangent(&base, node);
        // The smallest rotation onto the same tangent: no roll about it at all.
        let turned_tangent = euler::rotation_matrix(&euler::from_rotation_vector(&rotation)) * tangent;
        let swing = rotation_between(&tangent, &turned_tangent);
        let (w1, z1) = omega_and_z(&turned(&base, node, rotation));
        let (w2, z2) = omega_and_z(&turned(&base, node, swing));
        prop_assert!(common::relative(w1, w2) < 1e-11, "omega {} vs {}", w1, w2);
        prop_assert!(common::relative(z1, z2) < 1e-10, "z {} vs {}", z1, z2);
    }
}
