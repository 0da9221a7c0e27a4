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

#[test]
fn analyze_command_reports_json_and_draws_svg() {
    let svg = std::env::temp_dir().join(format!("coriolis-utube-{}.svg", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["analyze", common::FIXTURE, "--json", "--svg"])
        .arg(&svg)
        .output()
        .expect("runs");
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let omega = json["omega_rad_s"].as_f64().expect("omega_rad_s");
    assert!((519.5..=520.5).contains(&omega));
    let hz = json["frequency_hz"].as_f64().expect("frequency_hz");
    assert!(common::relative(hz * 2.0 * std::f64::consts::PI, omega) < 1e-12);
    let z = json["sensitivity_rad_s_per_kg"].as_f64().expect("z");
    assert!(common::relative(json["time_lag_s2_per_kg"].as_f64().expect("lag"), z / omega) < 1e-12);
    let modes = json["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), 6);
    assert_eq!(modes[0]["kind"], "out-of-plane");
    assert!(modes.iter().all(|m| m["omega_rad_s"].is_f64()));
    assert_eq!(json["nodes"].as_array().map(Vec::len), Some(17));
    assert_eq!(json["elements"].as_array().map(Vec::len), Some(16));
    assert_eq!(json["dofs"], 75);
    assert_eq!(json["criteria"]["coriolis_mode"], 3);
    let drawing = std::fs::read_to_string(&svg).expect("svg written");
    assert!(drawing.contains("<svg") && drawing.contains("node 14"));
    std::fs::remove_file(&svg).ok();
}
