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

/// The roll is the criterion `element_roll`: the warning's value, with rates that pass the
/// three-way check, and a bound on it that an optimizer meets (it could only be warned of).
#[test]
fn the_element_roll_is_a_criterion_an_optimizer_can_bound() {
    use coriolis::design::optimize::{optimize, Method, FEASIBILITY_TOLERANCE};
    use coriolis::design::Criterion;
    use coriolis::sensitivity::Parameter;
    let base = coriolis::load_tube(std::path::Path::new(SPATIAL)).expect("fixture is valid");
    let crossed = turned(&turned(&base, 4, Vector3::new(0.4, 0.0, 0.0)), 5, Vector3::new(0.0, 0.0, 0.4));
    let a = analyze(&crossed, &Options::default()).expect("the tube is analysed");
    let c = criteria(&crossed, &a, crossed.fluid.mass_flow);
    assert_eq!(c.value(Criterion::ElementRoll), c.largest_element_roll.0);

    let names = ["node.4.rot_x", "node.5.rot_z", "node.5.rot_y", "node.4.y", "segment.1.roll"];
    let parameters: Vec<Parameter> = names.iter().map(|n| Parameter::parse(n, &crossed).expect("name")).collect();
    let modes = coriolis::verification::check::listed_modes(&crossed);
    let check =
        coriolis::verification::check::gradient_check(&crossed, &parameters, &[Criterion::ElementRoll], &mut |_| ())
            .expect("check");
    let rows: Vec<_> = check.rows.iter().filter(|r| r.quantity.contains("element_roll")).collect();
    assert_eq!(
        rows.len(),
        names.len(),
        "{modes} modes: {:?}",
        check.rows.iter().map(|r| &r.quantity).collect::<Vec<_>>()
    );
    for row in rows {
        assert!(
            row.pass,
            "{} {}: hand {:e} dual {:e} fd {:e}",
            row.parameter, row.quantity, row.hand, row.dual, row.fd
        );
    }
    assert!(check.rows.iter().any(|r| r.quantity.contains("element_roll") && r.hand.abs() > 1e-3), "a rate that moves");

    // Bounded at 1 degree from its 2.8 degrees, with the turns of the free nodes free.
    let dir = tempfile::tempdir().expect("a temporary folder");
    let tube_file = dir.path().join("crossed.toml");
    std::fs::write(&tube_file, coriolis::input::tube_file_text(&crossed)).expect("written");
    let problem_file = dir.path().join("problem.toml");
    let bound = 1f64.to_radians();
    std::fs::write(
        &problem_file,
        format!(
            "tube = \"crossed.toml\"\nobjective = \"maximize z\"\nmax_evaluations = 60\n\
             constraints = [\"element_roll <= {bound}\"]\n\
             [[variable]]\nname = \"node.*.rot_*\"\nlower = -1.0\nupper = 1.0\n"
        ),
    )
    .expect("written");
    let problem = coriolis::design::problem::load_problem(&problem_file).expect("problem");
    let result = optimize(&problem, 0, Method::Slsqp, &|_, _, _| ()).expect("optimization");
    assert!(result.initial.worst_violation() > 0.5, "the start violates it");
    let worst = result.last.worst_constraint().map(|c| (c.name.clone(), c.value));
    assert!(result.last.worst_violation() <= FEASIBILITY_TOLERANCE, "{}: {worst:?}", result.status);
    let roll = result.last.criteria.iter().find(|(c, _)| *c == Criterion::ElementRoll).expect("constrained").1;
    assert!(roll <= bound * (1.0 + 1e-5), "{} deg", roll.to_degrees());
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
