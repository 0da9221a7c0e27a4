//! The validation case of section 4.1: the Sultan-Hemp U-tube gives the published
//! omega = 520 rad/s and z = 9.48e-4 rad s/kg (both rounded to three digits).

mod common;
use coriolis::analysis::ModeKind;
use coriolis::{analyze, Options};

#[test]
fn drive_frequency_and_sensitivity_match_the_paper() {
    let a = analyze(&common::fixture(), &Options::default()).expect("analysis");
    assert!((519.5..=520.5).contains(&a.omega), "omega = {} rad/s", a.omega);
    assert!((9.475e-4..=9.485e-4).contains(&a.sensitivity), "z = {} rad s/kg", a.sensitivity);
    // The paper's z = 1.82e-6 omega s^2/kg, i.e. the time lag per unit flow.
    assert!((1.815e-6..=1.825e-6).contains(&a.time_lag()), "z / omega = {} s^2/kg", a.time_lag());
}

#[test]
fn the_lowest_modes_are_swing_in_plane_and_twist() {
    let a = analyze(&common::fixture(), &Options::default()).expect("analysis");
    let kinds: Vec<ModeKind> = a.modes.iter().take(3).map(|m| m.kind).collect();
    assert_eq!(kinds, [ModeKind::OutOfPlane, ModeKind::InPlane, ModeKind::OutOfPlane]);
    assert!(!a.drive_repeated);
    assert_eq!(a.dofs, 75);
    assert_eq!(a.mesh.nodes.len(), 17);
}

#[test]
fn sensitivity_does_not_depend_on_the_small_flow_used() {
    let mut tube = common::fixture();
    let mut values = Vec::new();
    for flow in [1e-6, 1e-3, 1e-1] {
        tube.fluid.mass_flow = flow;
        let a = analyze(&tube, &Options::default()).expect("analysis");
        // theta itself scales with the flow ...
        assert!((a.phase_difference.abs() / flow - a.sensitivity).abs() <= 1e-12 * a.sensitivity);
        values.push(a.sensitivity);
    }
    // ... so that z = theta / Q is the same (to O(Q^2)).
    for z in &values {
        assert!(common::relative(*z, values[0]) < 1e-6, "z over flows: {values:?}");
    }
}

#[test]
fn the_upstream_and_downstream_sensors_swap_roles_with_their_order() {
    let mut tube = common::fixture();
    let a = analyze(&tube, &Options::default()).expect("analysis");
    tube.sensors.nodes.reverse();
    let b = analyze(&tube, &Options::default()).expect("analysis");
    assert_eq!(a.leading_sensor, b.leading_sensor);
    assert!((a.phase_difference + b.phase_difference).abs() <= 1e-12 * a.phase_difference.abs());
    assert!(common::relative(a.sensitivity, b.sensitivity) < 1e-12);
}
