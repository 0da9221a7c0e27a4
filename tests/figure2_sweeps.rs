//! The paper's Figure 2 observation: the hand-derived derivatives match the central-difference
//! slopes between neighbouring sweep points, and the gap shrinks as the grid is refined.

mod common;
use coriolis::sensitivity::sweep::{sweep, SweepError};
use coriolis::sensitivity::Parameter;
use std::process::Command;

/// Largest gap between the hand-derived derivative and the neighbour slopes, relative to the
/// largest derivative of the sweep (the derivative itself may cross zero, as omega's does for
/// the apex height near its nominal value).
fn largest_gap(name: &str, from: f64, to: f64, steps: usize) -> (f64, f64) {
    let tube = common::fixture();
    let parameter = Parameter::parse(name, &tube).expect("name");
    let swept = sweep(&tube, &parameter, from, to, steps, &mut |_| ()).expect("sweep");
    assert!(swept.failures.is_empty(), "{:?}", swept.failures);
    let points = swept.points;
    assert_eq!(points.len(), steps);
    let scale_omega = points.iter().map(|p| p.d_omega.abs()).fold(0.0, f64::max);
    let scale_z = points.iter().map(|p| p.d_z.abs()).fold(0.0, f64::max);
    let gap = |exact: f64, slope: Option<f64>| slope.map_or(0.0, |s| (s - exact).abs());
    points.iter().fold((0.0, 0.0), |(w, z), p| {
        (
            f64::max(w, gap(p.d_omega, p.d_omega_difference) / scale_omega),
            f64::max(z, gap(p.d_z, p.d_z_difference) / scale_z),
        )
    })
}

#[test]
fn derivatives_match_the_slopes_and_refining_the_grid_closes_the_gap() {
    for (name, from, to) in [("outer_diameter", 1.0, 1.1), ("node.8.y", 0.9, 1.1)] {
        let coarse = largest_gap(name, from, to, 9);
        let fine = largest_gap(name, from, to, 33);
        // A central difference's O(h^2) gap falls by about 16 on a 4 times finer grid ...
        assert!(fine.0 < coarse.0 / 8.0 && fine.1 < coarse.1 / 8.0, "{name}: gaps {coarse:?} -> {fine:?}");
        // ... and is then within 1 %: the slopes converge to the hand-derived derivatives.
        assert!(fine.0 < 0.01 && fine.1 < 0.01, "{name}: fine gaps {fine:?}");
    }
}

#[test]
fn bad_sweeps_are_refused_with_a_reason() {
    let tube = common::fixture();
    let rotation = Parameter::parse("node.8.rot_z", &tube).expect("name");
    assert!(matches!(sweep(&tube, &rotation, 0.9, 1.1, 9, &mut |_| ()), Err(SweepError::ZeroNominal(..))));
    // A node coordinate is measured from the inlet clamp: the first leg's nodes are level with
    // it in x ...
    let leg_x = Parameter::parse("node.1.x", &tube).expect("name");
    assert!(matches!(sweep(&tube, &leg_x, 0.9, 1.1, 9, &mut |_| ()), Err(SweepError::ZeroNominal(..))));
    // ... and, on a U whose legs lean by 1e-12, 2e-13 m from it: zero all the same.
    let text = common::fixture_text().replace("direction = [0.0, 1.0, 0.0]", "direction = [1e-12, 1.0, 0.0]");
    let leaning = coriolis::parse_tube(&text, "leaning U").expect("valid");
    let x = coriolis::sensitivity::sweep::swept_value(&leaning, &leg_x);
    assert!(x != 0.0 && x.abs() < 1e-12, "the test wants a rounding-level coordinate: {x:e}");
    assert!(matches!(sweep(&leaning, &leg_x, 0.9, 1.1, 9, &mut |_| ()), Err(SweepError::ZeroNominal(..))));
    let diameter = Parameter::parse("outer_diameter", &tube).expect("name");
    assert!(matches!(sweep(&tube, &diameter, 1.1, 1.0, 9, &mut |_| ()), Err(SweepError::BadRange { .. })));
    assert!(matches!(sweep(&tube, &diameter, 1.0, 1.1, 2, &mut |_| ()), Err(SweepError::BadRange { .. })));
}

/// A node coordinate's factor moves the node by the same distance wherever the tube is placed:
/// the sweep of the apex height is the same for the U moved away from the origin (a factor of
/// the world coordinate moved it by 16 mm instead of 6 mm per 1 %).
#[test]
fn a_node_sweep_does_not_depend_on_where_the_tube_is_placed() {
    let tube = common::fixture();
    let text = common::fixture_text().replace("start = [-0.15, 0.0, 0.0]", "start = [0.35, 1.0, -2.0]");
    let moved = coriolis::parse_tube(&text, "moved U").expect("valid");
    let apex_y = Parameter::parse("node.8.y", &tube).expect("name");
    let here = sweep(&tube, &apex_y, 0.99, 1.01, 3, &mut |_| ()).expect("sweep");
    let there = sweep(&moved, &apex_y, 0.99, 1.01, 3, &mut |_| ()).expect("sweep");
    assert_eq!(here.points.len(), 3);
    for (a, b) in here.points.iter().zip(&there.points) {
        assert!((a.value - b.value).abs() <= 1e-12, "swept value {} here, {} there", a.value, b.value);
        assert!((a.omega - b.omega).abs() <= 1e-9 * a.omega, "omega {} here, {} there", a.omega, b.omega);
        assert!((a.z - b.z).abs() <= 1e-9 * a.z, "z {:e} here, {:e} there", a.z, b.z);
    }
}

#[test]
fn sweep_command_writes_csv_and_svg() {
    let dir = std::env::temp_dir().join(format!("coriolis-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let (csv, svg) = (dir.join("s.csv"), dir.join("s.svg"));
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args([
            "sweep",
            common::FIXTURE,
            "--param",
            "segment.1.radius",
            "--from",
            "0.95",
            "--to",
            "1.05",
            "--steps",
            "5",
        ])
        .arg("--csv")
        .arg(&csv)
        .arg("--svg")
        .arg(&svg)
        .output()
        .expect("runs");
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let table = std::fs::read_to_string(&csv).expect("csv written");
    assert_eq!(table.lines().count(), 6, "header and 5 rows");
    assert!(table.starts_with("factor,value_m,omega_rad_s"));
    assert!(std::fs::read_to_string(&svg).expect("svg written").contains("<svg"));
    std::fs::remove_dir_all(&dir).ok();
}

/// A point whose analysis fails (the apex at 0.7 of its height, where a sensor stops moving
/// along its direction) is reported with its cause, and the others are swept: the sweep printed
/// nothing. The slopes next to it are left out, the others kept.
#[test]
fn a_failed_point_leaves_the_rest_of_the_sweep() {
    let tube = common::fixture();
    let apex = Parameter::parse("node.8.y", &tube).expect("name");
    let swept = sweep(&tube, &apex, 0.7, 1.9, 7, &mut |_| ()).expect("sweep");
    assert_eq!(swept.failures.len(), 1, "{:?}", swept.failures);
    let failed = &swept.failures[0];
    assert_eq!(failed.factor, 0.7);
    assert!(failed.cause.to_string().contains("sensor node 2"), "{}", failed.cause);
    assert_eq!(swept.points.len(), 6);
    assert!(swept.points[0].d_omega_difference.is_none(), "no slope next to the failed point");
    assert!(swept.points[1..5].iter().all(|p| p.d_omega_difference.is_some() && p.d_z_difference.is_some()));
}

/// A sweep that passes through designs the model misstates says so at those points: the top of
/// the inlet leg lowered below its middle node turns the first element back on itself (walls
/// that overlap, a kinked centreline), which the sweep ran through without a word; the nominal
/// design's points are not warned of, and a small factor reads as itself (1e-7 printed 0.0000).
#[test]
fn a_sweep_through_an_inverted_element_warns_at_those_points() {
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["sweep", common::FIXTURE, "--param", "node.2.y", "--from", "0.3", "--to", "1.1", "--steps", "9"])
        .output()
        .expect("runs");
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(stderr.contains("at node.2.y = 0.135 (factor 0.3): the tube runs through itself"), "{stderr}");
    assert!(stderr.contains("(factor 0.4): the tube runs through itself"), "{stderr}");
    assert!(!stderr.contains("(factor 1)") && !stderr.contains("(factor 0.9)"), "{stderr}");
    let small = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["sweep", common::FIXTURE, "--param", "segment.1.angle", "--from", "1e-7", "--to", "1", "--steps", "3"])
        .output()
        .expect("runs");
    let table = String::from_utf8_lossy(&small.stdout);
    assert!(table.contains("1.0000e-7"), "{table}{}", String::from_utf8_lossy(&small.stderr));
    assert!(stdout.lines().count() > 9, "{stdout}");
}
