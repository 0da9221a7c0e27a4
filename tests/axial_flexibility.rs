//! `[model] axial = "flexible"` against the paper's axially rigid reduction: with `eps_1` a
//! DOF (stiffness `E A / l^0`, eq. 5) the model converges to the classical beam under
//! refinement. Checked on a straight tube against the closed-form rod frequency, and on the
//! U-tube, whose in-plane modes stretch the tube (the rigid reduction's model error) while its
//! out-of-plane drive mode does not.

mod common;
use coriolis::analysis::{analyze, Analysis, ModeKind, Options};
use coriolis::{Axial, Tube};
use nalgebra::Vector3;

fn with_axial(tube: &Tube<f64>, axial: Axial) -> Tube<f64> {
    Tube { axial, ..tube.clone() }
}

fn analysis(tube: &Tube<f64>, modes: usize) -> Analysis {
    analyze(tube, &Options { mode_count: modes }).expect("analysis")
}

/// The observed order `log2((a1 - a2) / (a2 - a4))` and the Richardson limit of values on
/// meshes refined 1, 2 and 4 times.
fn order_and_limit([a1, a2, a4]: [f64; 3]) -> (f64, f64) {
    let order = ((a1 - a2) / (a2 - a4)).log2();
    (order, a4 + (a4 - a2) / (2f64.powf(order) - 1.0))
}

/// The frequency of the lowest listed mode whose nodal motion is along `axis` (more than 99 %
/// of the squared nodal displacements).
fn lowest_mode_along(analysis: &Analysis, axis: &Vector3<f64>) -> Option<f64> {
    let share = |shape: &[Vector3<f64>]| {
        let total: f64 = shape.iter().map(|u| u.norm_squared()).sum();
        shape.iter().map(|u| u.dot(axis).powi(2)).sum::<f64>() / total
    };
    analysis.modes.iter().find(|m| share(&m.shape) > 0.99).map(|m| m.omega)
}

/// A clamped-clamped straight tube: the first axial mode of the flexible model converges at
/// order 2 to the rod's `omega = pi / L sqrt(E A / m)` (`m` tube and fluid mass per length),
/// while the rigid reduction has no axial motion at all.
#[test]
fn a_straight_tube_converges_to_the_rod_frequency() {
    let length = 0.2;
    let base = common::straight_tube(length, 8, Vector3::z());
    let section = base.path.segments[0].section.properties();
    let mass = base.material.density * section.area + base.fluid.density * section.fluid_area;
    let rod = std::f64::consts::PI / length * (base.material.youngs_modulus * section.area / mass).sqrt();
    let axial_mode =
        |tube: &Tube<f64>| lowest_mode_along(&analysis(tube, 12), &Vector3::x()).expect("an axial mode listed");
    let flexible = [1, 2, 4].map(|f| axial_mode(&with_axial(&base.refined(f), Axial::Flexible)));
    let (order, limit) = order_and_limit(flexible);
    eprintln!("straight flexible: {flexible:?}, order {order:.3}, limit {limit:.4}, rod {rod:.4}");
    assert!((order - 2.0).abs() < 0.1, "order {order}");
    assert!(common::relative(limit, rod) < 1e-5, "limit {limit} against the rod's {rod}");
    assert!(common::relative(flexible[2], rod) < 1e-3, "32 elements: {} against {rod}", flexible[2]);
    // The mode list calls the rod's first two modes axial (it called them across-sensor), and
    // no bending or torsion mode.
    let listed = analysis(&with_axial(&base.refined(4), Axial::Flexible), 12);
    let axial: Vec<f64> = listed.modes.iter().filter(|m| m.kind == ModeKind::Axial).map(|m| m.omega).collect();
    let kinds: Vec<_> = listed.modes.iter().map(|m| (m.omega, m.kind)).collect();
    assert_eq!(axial.len(), 2, "{kinds:?}");
    assert_eq!(axial[0], flexible[2], "{kinds:?}");
    assert!(common::relative(axial[1], 2.0 * rod) < 4e-3, "the rod's second mode: {} against {}", axial[1], 2.0 * rod);
    // Rigid: eps_1 = 0 in all elements but the last, clamped at the inlet, and the last closes
    // the loop at the outlet clamp: no node can move along the tube at all.
    let rigid = analysis(&with_axial(&base, Axial::Rigid), 40);
    let largest_share = rigid
        .modes
        .iter()
        .map(|m| m.shape.iter().map(|u| u.x * u.x).sum::<f64>() / m.shape.iter().map(|u| u.norm_squared()).sum::<f64>())
        .fold(0.0, f64::max);
    assert!(largest_share < 1e-12, "rigid: axial share {largest_share}");
}

/// The U-tube's in-plane mode stretches the bend: refined, the flexible model converges at
/// order 2 to a limit below the rigid reduction's, and the out-of-plane drive mode (no
/// stretching in a planar tube) stays the same within 1e-4, as does z.
#[test]
fn the_u_tube_in_plane_mode_converges_below_the_rigid_limit() {
    let fixture = common::fixture();
    let in_plane =
        |a: &Analysis| a.modes.iter().find(|m| m.kind == ModeKind::InPlane).map(|m| m.omega).expect("an in-plane mode");
    let mut limits = Vec::new();
    for axial in [Axial::Rigid, Axial::Flexible] {
        let runs = [1, 2, 4, 8].map(|f| analysis(&with_axial(&fixture.refined(f), axial), 3));
        let omegas = runs.each_ref().map(in_plane);
        let (coarse_order, _) = order_and_limit([omegas[0], omegas[1], omegas[2]]);
        let (order, limit) = order_and_limit([omegas[1], omegas[2], omegas[3]]);
        eprintln!("U {axial:?}: in-plane {omegas:?}, order {coarse_order:.3} then {order:.3}, limit {limit:.4}");
        if axial == Axial::Flexible {
            assert!((order - 2.0).abs() < 0.15, "flexible in-plane order {order}");
        }
        limits.push(limit);
    }
    let (rigid, flexible) = (limits[0], limits[1]);
    assert!(flexible < rigid * (1.0 - 5e-3), "flexible limit {flexible} not below the rigid {rigid}");
    for f in [1, 4] {
        let tube = fixture.refined(f);
        let (r, x) = (analysis(&tube, 1), analysis(&with_axial(&tube, Axial::Flexible), 1));
        assert!(common::relative(x.omega, r.omega) < 1e-4, "refined {f}: drive {} against {}", x.omega, r.omega);
        assert!(common::relative(x.sensitivity, r.sensitivity) < 1e-4, "refined {f}: z");
        assert_eq!(x.dofs, 6 * (tube.path.segments.iter().map(|s| s.elements).sum::<usize>() - 1));
    }
}

/// A spatial tube described from either end (the same centreline and sections, the segments in
/// reverse order, rolls and the inlet frame recomputed): the flexible model, the classical beam's
/// discretization, does not depend on which clamp is the inlet; the rigid reduction does a
/// little (only the last element stretches, and the last is a different element), by less than
/// its own model error, the distance to the flexible model.
#[test]
fn only_the_rigid_reduction_depends_on_which_end_is_the_inlet() {
    let forward = coriolis::parse_tube(Z_TUBE, "z tube").expect("valid");
    let reversed = coriolis::parse_tube(Z_TUBE_REVERSED, "z tube, reversed").expect("valid");
    let (a, b) = (forward.path.mesh(), reversed.path.mesh());
    let nodes = a.nodes.len();
    assert_eq!(nodes, b.nodes.len());
    for k in 0..nodes {
        let gap = (a.position(k) - b.position(nodes - 1 - k)).norm();
        assert!(gap < 1e-12, "node {k}: the reversed description is {gap:e} m off");
    }
    let [rigid, flexible] = [Axial::Rigid, Axial::Flexible].map(|axial| {
        [&forward, &reversed].map(|tube| {
            let a = analysis(&with_axial(tube, axial), 1);
            (a.omega, a.sensitivity)
        })
    });
    assert!(common::relative(flexible[0].0, flexible[1].0) < 1e-12, "flexible omega {:?}", flexible);
    assert!(common::relative(flexible[0].1, flexible[1].1) < 1e-10, "flexible z {:?}", flexible);
    let reversal = common::relative(rigid[0].0, rigid[1].0);
    assert!(reversal > 1e-7, "the rigid reduction is not symmetric in its ends: {reversal:e}");
    for end in 0..2 {
        let model_error = common::relative(rigid[end].0, flexible[end].0);
        assert!(reversal < model_error, "reversal {reversal:e} against the model error {model_error:e}");
    }
}

/// The tube of [`only_the_rigid_reduction_depends_on_which_end_is_the_inlet`]: straights and
/// rolled arcs, two sections overridden.
const Z_TUBE: &str = r#"[material]
youngs_modulus = 193000000000.0
shear_modulus = 74000000000.0
density = 8000.0
[fluid]
density = 800.0
mass_flow = 0.05
viscosity = 0.002
[section]
outer_diameter = 0.02
inner_diameter = 0.017
[path]
start = [0.1, -0.2, 0.3]
direction = [0.0, 1.0, 0.0]
normal = [1.0, 0.0, 0.0]
[[path.segment]]
kind = "straight"
length = 0.12
elements = 3
[[path.segment]]
kind = "arc"
radius = 0.08
angle = 90.0
roll = 20.0
elements = 6
[[path.segment]]
kind = "straight"
length = 0.25
elements = 5
outer_diameter = 0.022
[[path.segment]]
kind = "arc"
radius = 0.06
angle = 110.0
roll = 160.0
elements = 7
[[path.segment]]
kind = "straight"
length = 0.18
elements = 4
[[path.segment]]
kind = "arc"
radius = 0.1
angle = 45.0
roll = -75.0
elements = 4
inner_diameter = 0.016
[[path.segment]]
kind = "straight"
length = 0.1
elements = 3
[sensors]
nodes = [5, 25]
direction = [0.0, 0.0, 1.0]
"#;

/// [`Z_TUBE`] described from its outlet.
const Z_TUBE_REVERSED: &str = r#"[material]
youngs_modulus = 193000000000.0
shear_modulus = 74000000000.0
density = 8000.0
[fluid]
density = 800.0
mass_flow = 0.05
viscosity = 0.002
[section]
outer_diameter = 0.02
inner_diameter = 0.017
[path]
start = [0.2621631721364484, 0.3181324928570083, 0.008366860942636653]
direction = [0.6787853702655429, -0.33196775001290807, 0.6550174303519237]
normal = [-0.06881107569579875, -0.9168142515933413, -0.39334039194688436]
[[path.segment]]
kind = "straight"
length = 0.1
elements = 3
[[path.segment]]
kind = "arc"
radius = 0.1
angle = 45.0
roll = 0.0
elements = 4
inner_diameter = 0.016
[[path.segment]]
kind = "straight"
length = 0.18
elements = 4
[[path.segment]]
kind = "arc"
radius = 0.06
angle = 110.0
roll = -75.0
elements = 7
[[path.segment]]
kind = "straight"
length = 0.25
elements = 5
outer_diameter = 0.022
[[path.segment]]
kind = "arc"
radius = 0.08
angle = 90.0
roll = 160.0
elements = 6
[[path.segment]]
kind = "straight"
length = 0.12
elements = 3
[sensors]
nodes = [27, 7]
direction = [0.0, 0.0, 1.0]
"#;
