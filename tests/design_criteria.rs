//! Design criteria on tubes whose geometry gives them in closed form: the U-tube (legs 0.45 m,
//! bend radius 0.15 m, 0.3 m apart) and a straight tube.

mod common;
use coriolis::analysis::{analyze_mesh, Options};
use coriolis::design::criteria;
use nalgebra::Vector3;

#[test]
fn utube_size_bend_clearance_and_mode_separation() {
    let tube = common::fixture();
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let c = criteria(&tube, &a, tube.fluid.mass_flow);
    let (a_radius, b_leg) = (0.15, 0.45);
    assert!(common::relative(c.centreline_length, 2.0 * b_leg + std::f64::consts::PI * a_radius) < 1e-4);
    // The Hermite centreline of the pre-curved elements stays on the circle to well below a mm.
    assert!((c.envelope_min - Vector3::new(-a_radius, 0.0, 0.0)).amax() < 1e-4, "{:?}", c.envelope_min);
    assert!((c.envelope_max - Vector3::new(a_radius, b_leg + a_radius, 0.0)).amax() < 1e-4, "{:?}", c.envelope_max);
    assert!(common::relative(c.smallest_bend_radius, a_radius) < 1e-3);
    // The two legs face each other 2a apart; nothing on the bend counts as a clearance.
    assert!(common::relative(c.smallest_clearance, 2.0 * a_radius) < 1e-6, "clearance {}", c.smallest_clearance);
    // The flow excites the out-of-plane twist mode, the third, near 1530 rad/s.
    let (mode, omega) = c.coriolis_mode.expect("a Coriolis mode");
    assert_eq!(mode, 3);
    assert!((1500.0..1560.0).contains(&omega));
    assert!(common::relative(c.frequency_ratio.expect("ratio"), omega / a.omega) < 1e-12);
    let nearest = c.nearest_mode_distance.expect("distance");
    assert!(common::relative(nearest, (a.modes[1].omega - a.modes[0].omega) / a.modes[0].omega) < 1e-12);
    // Each of the bend's 12 elements turns its triads by 180/12 = 15 degrees; the legs by none.
    let turn = c.value(coriolis::design::Criterion::ElementTurn);
    assert!((turn - 15f64.to_radians()).abs() < 1e-14, "element turn {turn}");
    assert!(c.warnings().is_empty(), "{:?}", c.warnings());
}

/// The Coriolis mode is the twist whether 3 or 6 modes are listed; with the drive and the
/// in-plane mode alone the twist is left out, and no listed mode is named in its place (the
/// in-plane mode's share of the flow-induced motion is rounding).
#[test]
fn the_coriolis_mode_is_never_one_the_flow_does_not_excite() {
    let tube = common::fixture();
    let coriolis = |modes: usize| {
        let a = analyze_mesh(&tube, tube.path.mesh(), &Options { mode_count: modes }).expect("analysis");
        criteria(&tube, &a, tube.fluid.mass_flow).coriolis_mode.map(|(mode, _)| mode)
    };
    assert_eq!(coriolis(6), Some(3));
    assert_eq!(coriolis(3), Some(3));
    assert_eq!(coriolis(2), None);
}

/// The mode separation compares the drive frequency with both its neighbours, whatever the
/// list's length: with the drive mode last in the list (mode 6 of 6), it left out mode 7, 0.4 %
/// away, and reported 36 %; with one mode asked for and mode 3 driven, 66 % for 40 %, and the
/// drive mode had no summary.
#[test]
fn the_mode_separation_sees_the_mode_above_the_drive_mode() {
    let separation = |drive: usize, modes: usize| {
        let mut tube = common::fixture();
        tube.drive_mode = drive;
        let a = analyze_mesh(&tube, tube.path.mesh(), &Options { mode_count: modes }).expect("analysis");
        assert!(a.modes.len() > drive, "drive mode {drive} of {modes}: {} listed", a.modes.len());
        criteria(&tube, &a, tube.fluid.mass_flow).nearest_mode_distance.expect("a separation")
    };
    for (drive, modes) in [(6, 6), (3, 1), (3, 3)] {
        let (short, long) = (separation(drive, modes), separation(drive, 10));
        assert!((short - long).abs() < 1e-12 * long, "drive {drive}, {modes} modes: {short} against {long}");
    }
    // The drive mode alone lists one mode and has no separation.
    let tube = common::fixture();
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options { mode_count: 1 }).expect("analysis");
    assert_eq!(a.modes.len(), 1);
    assert!(criteria(&tube, &a, tube.fluid.mass_flow).nearest_mode_distance.is_none());
}

/// The mode separation is the distance of the undamped modes, whatever the flow: at 300 kg/s
/// the U's drive frequency has fallen 4 % below its undamped one, and the separation from the
/// flowing frequency read 4 % too much (a nearly straight tube whose planes are 4e-6 apart
/// showed 1.7 % and no warning at such a flow).
#[test]
fn the_mode_separation_is_the_undamped_modes_distance_at_any_flow() {
    let mut tube = common::fixture();
    tube.fluid.mass_flow = 300.0;
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let rest = a.modes[0].omega;
    assert!(common::relative(a.omega, rest) > 1e-2, "the flow must move omega: {} against {rest}", a.omega);
    let nearest = criteria(&tube, &a, tube.fluid.mass_flow).nearest_mode_distance.expect("distance");
    assert!(common::relative(nearest, (a.modes[1].omega - rest) / rest) < 1e-12, "{nearest}");
}

#[test]
fn a_strongly_turned_element_is_measured_and_warned_about() {
    // Node 5 turned by 40 degrees in the plane: its elements turn by 15 +- 40 degrees.
    let mut tube = common::fixture();
    tube.path.node_shapes.push(coriolis::geometry::NodeShape {
        index: 5,
        offset: Vector3::zeros(),
        rotation: Vector3::new(0.0, 0.0, 40f64.to_radians()),
    });
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let c = criteria(&tube, &a, tube.fluid.mass_flow);
    let turn = c.value(coriolis::design::Criterion::ElementTurn);
    assert!((turn - 55f64.to_radians()).abs() < 1e-13, "element turn {}", turn.to_degrees());
    assert!(c.warnings().iter().any(|w| w.contains("turn by 55.0 deg")), "{:?}", c.warnings());
    // The U's bend in 6 elements of 30 degrees (and a few ulps) is at the limit, not above it.
    let mut six = common::fixture_text();
    six = six.replacen("elements = 12", "elements = 6", 1).replacen("nodes = [2, 14]", "nodes = [2, 8]", 1);
    let tube = coriolis::parse_tube(&six, "U, bend in 6").expect("valid");
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let c = criteria(&tube, &a, tube.fluid.mass_flow);
    let turn = c.value(coriolis::design::Criterion::ElementTurn);
    assert!((turn - 30f64.to_radians()).abs() < 1e-13, "element turn {}", turn.to_degrees());
    assert!(!c.warnings().iter().any(|w| w.contains("turn by")), "{:?}", c.warnings());
}

/// A nearly repeated drive frequency is warned of: a 1 m straight tube whose node 16 is moved
/// 0.1 mm across it has its two bending planes 5e-6 apart, where the drive mode, z and their
/// rates change on that scale; the exactly straight tube (a repeated frequency, reported as
/// such) and the U are not.
#[test]
fn a_nearly_repeated_drive_frequency_is_warned_of() {
    let near = |tube: &coriolis::Tube<f64>| {
        let a = analyze_mesh(tube, tube.path.mesh(), &Options::default()).expect("analysis");
        criteria(tube, &a, tube.fluid.mass_flow).warnings().iter().any(|w| w.contains("nearest other mode is"))
    };
    let mut tube = common::straight_tube(1.0, 32, Vector3::new(0.0, 1.0, 0.2));
    assert!(!near(&tube), "exactly repeated");
    tube.path.node_shapes.push(coriolis::geometry::NodeShape {
        index: 16,
        offset: Vector3::new(0.0, 1e-4, 0.0),
        rotation: Vector3::zeros(),
    });
    assert!(near(&tube), "5e-6 apart");
    assert!(!near(&common::fixture()));
    // Within 1e-6 the analysis takes the frequency as repeated (its mode has no rates): the
    // warning says so too (it said "nearly repeated" down to 1e-9).
    tube.path.node_shapes[0].offset = Vector3::new(0.0, 1e-5, 0.0);
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let warnings = criteria(&tube, &a, tube.fluid.mass_flow).warnings();
    let separation =
        a.modes.iter().map(|m| (m.omega / a.modes[0].omega - 1.0).abs()).filter(|d| *d > 0.0).fold(1.0, f64::min);
    assert!(separation > 1e-9 && separation < 1e-6, "{separation}");
    assert!(warnings.iter().any(|w| w.starts_with("the drive frequency is repeated")), "{warnings:?}");
    assert!(!warnings.iter().any(|w| w.contains("nearest other mode is")), "{warnings:?}");
}

/// A node rotation that, with its element's arc, may turn the element's triads by a half turn or
/// more is warned of when the tube is read: the element turn reads such a turn modulo a full
/// turn (90 degrees of arc and 172 of rotation read as 98, with no other word).
#[test]
fn a_node_rotation_past_a_half_turn_is_warned_of() {
    let mut tube = common::fixture();
    assert!(tube.warnings().is_empty(), "{:?}", tube.warnings());
    // The U's bend turns 15 degrees per element; node 5 rotated by 170 degrees about z.
    tube.path.node_shapes.push(coriolis::geometry::NodeShape {
        index: 5,
        offset: Vector3::zeros(),
        rotation: Vector3::new(0.0, 0.0, 170f64.to_radians()),
    });
    let warnings = tube.warnings();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].starts_with("element 4:") && warnings[0].contains("up to 185.0 degrees"), "{warnings:?}");
    assert!(warnings[1].starts_with("element 5:"), "{warnings:?}");
}

/// A node moved across the tube without turning its triad makes S-curves of its two elements:
/// their cubic centrelines (eq. 9) bend by `l^2 / (6 d)` at their ends for a small offset `d`,
/// which the bend radius (the angle between the end tangents, parallel here) reads as straight;
/// on the arc the centreline radius is the arc's. A larger offset kinks the tube, and is warned
/// about.
#[test]
fn an_offset_node_bends_its_elements_into_s_curves() {
    let shifted = |node: usize, offset: f64| {
        let mut tube = common::fixture();
        tube.path.node_shapes.push(coriolis::geometry::NodeShape {
            index: node,
            offset: Vector3::new(offset, 0.0, 0.0),
            rotation: Vector3::zeros(),
        });
        let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
        let m = coriolis::design::measures::Measures::of(&a, &tube.fluid, tube.fluid.mass_flow);
        (criteria(&tube, &a, tube.fluid.mass_flow), m)
    };
    let offset = 2e-3;
    let (c, m) = shifted(1, offset);
    let leg = 0.225f64.hypot(offset);
    let expected = leg * leg / (6.0 * offset);
    for e in 0..2 {
        for radius in coriolis::design::criteria::centreline_radius(&m, e) {
            assert!(common::relative(radius, expected) < 2e-3, "element {e}: {radius} against l^2/(6d) = {expected}");
        }
    }
    for e in 2..14 {
        for radius in coriolis::design::criteria::centreline_radius(&m, e) {
            assert!((radius - 0.15).abs() < 1e-4, "arc element {e}: {radius}");
        }
    }
    assert!((c.smallest_bend_radius - 0.15).abs() < 1e-4, "the bend radius sees the arc alone");
    // The chord skew `a_p + a_q` of the two S-curves, 2 d / l about the plane normal; 0 on the arc.
    let selection = coriolis::design::Selection::of(
        &analyze_mesh(&common::fixture(), common::fixture().path.mesh(), &Options::default()).expect("analysis"),
    );
    let skews = coriolis::design::Criterion::ElementSkew.members(&m, &selection);
    let expected = 2.0 * (offset / 0.225f64).atan();
    assert!(common::relative(c.value(coriolis::design::Criterion::ElementSkew), expected) < 1e-9, "{skews:?}");
    assert!(skews[12..].iter().all(|s| s.abs() < 1e-12), "the arc and the other leg are not skewed");
    assert!(!c.warnings().iter().any(|w| w.contains("cubic centreline")), "{:?}", c.warnings());
    // An arc node moved by 15 mm in the plane, across its 39 mm elements: a kink.
    let (c, _) = shifted(5, 0.015);
    assert!(c.smallest_centreline_radius.2 < 0.5, "{:?}", c.smallest_centreline_radius);
    assert!(c.warnings().iter().any(|w| w.contains("cubic centreline (eq. 9) of element")), "{:?}", c.warnings());
}

#[test]
fn straight_tube_has_no_bend_and_no_clearance() {
    let tube = common::straight_tube(1.0, 8, Vector3::z());
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let c = criteria(&tube, &a, tube.fluid.mass_flow);
    assert!(c.smallest_bend_radius.is_infinite());
    assert!(c.smallest_clearance.is_infinite());
    assert!(common::relative(c.envelope_extent()[0], 1.0) < 1e-12);
    assert!(common::relative(c.centreline_length, 1.0) < 1e-12);
}

#[test]
fn laminar_pressure_drop_is_hagen_poiseuille() {
    use coriolis::design::pressure::{pressure_drop, FlowRegime};
    let mut tube = common::fixture();
    tube.fluid.bend_losses = false;
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let (flow, mu, rho, d) = (1e-3, tube.fluid.viscosity, tube.fluid.density, 0.0472_f64);
    let length: f64 = a.element_lengths.iter().sum();
    let dp = pressure_drop(&a.mesh, &a.element_lengths, &tube.fluid, flow);
    let poiseuille = 128.0 * mu * length * flow / (std::f64::consts::PI * rho * d.powi(4));
    assert!(common::relative(dp.pascal, poiseuille) < 1e-12, "{} vs {poiseuille}", dp.pascal);
    assert_eq!(dp.regime, FlowRegime::Laminar);
    assert!(common::relative(dp.reynolds, 4.0 * flow / (std::f64::consts::PI * d * mu)) < 1e-12);
    // Water at 1 kg/s through the 47.2 mm bore: Re ~ 27000, turbulent.
    let turbulent = pressure_drop(&a.mesh, &a.element_lengths, &tube.fluid, 1.0);
    assert_eq!(turbulent.regime, FlowRegime::Turbulent);
    assert!(turbulent.pascal > 1000.0 * poiseuille);
}

/// The bends' extra friction on the U, computed by hand from the cited correlations: each of
/// the bend's 12 elements (bend radius `R = l^0 / (pi/12)`, the model's) has its straight-pipe
/// loss multiplied by Ito's `(Re (r/R)^2)^(1/20)` in turbulent flow and by Mishra and Gupta's
/// `1 + 0.033 (log10 De)^4`, `De = Re sqrt(r/R)`, in laminar flow; the legs are unchanged.
#[test]
fn bend_losses_follow_ito_and_mishra_gupta() {
    use coriolis::design::pressure::pressure_drop;
    let mut tube = common::fixture();
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let (mu, rho, d) = (tube.fluid.viscosity, tube.fluid.density, 0.0472_f64);
    let pi = std::f64::consts::PI;
    for flow in [1e-3, 1.0] {
        let re = 4.0 * flow / (pi * d * mu);
        let velocity = flow / (rho * pi * d * d / 4.0);
        let straight_friction = if re < 2300.0 { 64.0 / re } else { (-1.8 * (6.9 / re).log10()).powi(-2) };
        let extra: f64 = (2..14)
            .map(|e| {
                let l = a.element_lengths[e];
                let ratio = (d / 2.0) / (l / (pi / 12.0));
                let factor = if re < 2300.0 {
                    1.0 + 0.033 * (re * ratio.sqrt()).log10().powi(4)
                } else {
                    (re * ratio * ratio).powf(0.05)
                };
                straight_friction * (factor - 1.0) * l / d * rho * velocity * velocity / 2.0
            })
            .sum();
        tube.fluid.bend_losses = true;
        let with = pressure_drop(&a.mesh, &a.element_lengths, &tube.fluid, flow).pascal;
        tube.fluid.bend_losses = false;
        let without = pressure_drop(&a.mesh, &a.element_lengths, &tube.fluid, flow).pascal;
        assert!(common::relative(with - without, extra) < 1e-9, "Q = {flow}: {} vs by hand {extra}", with - without);
        assert!(extra > 1e-3 * without, "the bends add a visible loss at Q = {flow}");
    }
}

#[test]
fn turbulent_friction_agrees_with_colebrook_and_is_continuous() {
    use coriolis::design::pressure::{friction_factor, LAMINAR_LIMIT, TURBULENT_LIMIT};
    for re in [5e3, 2e4, 1e5, 1e6] {
        // Colebrook for a smooth pipe, 1/sqrt(f) = -2 log10(2.51 / (Re sqrt(f))), by iteration.
        let mut f: f64 = 0.02;
        for _ in 0..100 {
            f = (-2.0 * (2.51 / (re * f.sqrt())).log10()).powi(-2);
        }
        assert!(common::relative(friction_factor(re), f) < 0.02, "Re {re}: {} vs Colebrook {f}", friction_factor(re));
    }
    for limit in [LAMINAR_LIMIT, TURBULENT_LIMIT] {
        let (below, above) = (friction_factor(limit * (1.0 - 1e-9)), friction_factor(limit * (1.0 + 1e-9)));
        assert!(common::relative(below, above) < 1e-6, "jump at Re = {limit}");
    }
}

/// A U whose tube is thicker than its legs are apart (D = 0.32 m, legs 0.3 m apart, bend radius
/// 0.15 m < D/2) is analysed, but both impossibilities are named; the paper's U has none.
#[test]
fn overlapping_walls_and_too_tight_bends_are_warned_about() {
    let tube = common::fixture();
    let a = analyze_mesh(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    assert!(criteria(&tube, &a, tube.fluid.mass_flow).warnings().is_empty());
    let text = common::fixture_text()
        .replace("outer_diameter = 0.0508", "outer_diameter = 0.32")
        .replace("inner_diameter = 0.0472", "inner_diameter = 0.30");
    let fat = coriolis::input::parse_tube(&text, "fat.toml").expect("parses");
    let a = analyze_mesh(&fat, fat.path.mesh(), &Options::default()).expect("analysis");
    let warnings = criteria(&fat, &a, fat.fluid.mass_flow).warnings();
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    assert!(warnings[0].contains("runs through itself") && warnings[0].contains("0.938"), "{}", warnings[0]);
    assert!(warnings[1].contains("0.469 outer diameters"), "{}", warnings[1]);
}

/// The chord-based criteria read the nodes relative to the inlet, as the element matrices do:
/// the same U placed 1e9 m away keeps its arc's centreline radius and a skew of rounding (from
/// the absolute centreline samples they read 8e-6 rad of skew there, noise of the placement).
#[test]
fn chord_criteria_do_not_depend_on_where_the_tube_is_placed() {
    let here = common::fixture();
    let text = common::fixture_text().replace("start = [-0.15, 0.0, 0.0]", "start = [1e9, -2e9, 3e9]");
    let there = coriolis::parse_tube(&text, "far U").expect("valid");
    let view = |tube: &coriolis::Tube<f64>| {
        let a = analyze_mesh(tube, tube.path.mesh(), &Options::default()).expect("analysis");
        criteria(tube, &a, tube.fluid.mass_flow)
    };
    let (near, far) = (view(&here), view(&there));
    let skew = |c: &coriolis::design::Criteria| c.value(coriolis::design::Criterion::ElementSkew);
    assert!(skew(&near) < 1e-13 && skew(&far) < 1e-13, "skew {:e} here, {:e} there", skew(&near), skew(&far));
    let (a, b) = (near.smallest_centreline_radius.0, far.smallest_centreline_radius.0);
    assert!(common::relative(a, b) < 1e-12, "centreline radius {a} here, {b} there");
}
