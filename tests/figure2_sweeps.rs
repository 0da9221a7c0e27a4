//! The paper's Figure 2 observation: the hand-derived derivatives match the central-difference
//! slopes between neighbouring sweep points, and the gap shrinks as the grid is refined.

mod common;
use coriolis::sensitivity::sweep::{sweep, Span, SweepError};
use coriolis::sensitivity::Parameter;
use std::process::Command;

/// Largest gap between the hand-derived derivative and the neighbour slopes, relative to the
/// largest derivative of the sweep (the derivative itself may cross zero, as omega's does for
/// the apex height near its nominal value).
fn largest_gap(name: &str, from: f64, to: f64, steps: usize) -> (f64, f64) {
    let tube = common::fixture();
    let parameter = Parameter::parse(name, &tube).expect("name");
    let swept = sweep(&tube, &parameter, Span::Factors(from, to), steps, &mut |_| ()).expect("sweep");
    assert!(swept.failures.is_empty(), "{:?}", swept.failures);
    let points = swept.points;
    assert_eq!(points.len(), steps);
    let rate = |x: Option<f64>| x.expect("a separated drive mode has rates");
    let scale_omega = points.iter().map(|p| rate(p.d_omega).abs()).fold(0.0, f64::max);
    let scale_z = points.iter().map(|p| rate(p.d_z).abs()).fold(0.0, f64::max);
    let gap = |exact: f64, slope: Option<f64>| slope.map_or(0.0, |s| (s - exact).abs());
    points.iter().fold((0.0, 0.0), |(w, z), p| {
        (
            f64::max(w, gap(rate(p.d_omega), p.d_omega_difference) / scale_omega),
            f64::max(z, gap(rate(p.d_z), p.d_z_difference) / scale_z),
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
    assert!(matches!(
        sweep(&tube, &rotation, Span::Factors(0.9, 1.1), 9, &mut |_| ()),
        Err(SweepError::ZeroNominal(..))
    ));
    // A node coordinate is measured from the inlet clamp: the first leg's nodes are level with
    // it in x ...
    let leg_x = Parameter::parse("node.1.x", &tube).expect("name");
    assert!(matches!(sweep(&tube, &leg_x, Span::Factors(0.9, 1.1), 9, &mut |_| ()), Err(SweepError::ZeroNominal(..))));
    // ... and, on a U whose legs lean by 1e-12, 2e-13 m from it: zero all the same.
    let text = common::fixture_text().replace("direction = [0.0, 1.0, 0.0]", "direction = [1e-12, 1.0, 0.0]");
    let leaning = coriolis::parse_tube(&text, "leaning U").expect("valid");
    let x = coriolis::sensitivity::sweep::swept_value(&leaning, &leg_x);
    assert!(x != 0.0 && x.abs() < 1e-12, "the test wants a rounding-level coordinate: {x:e}");
    assert!(matches!(
        sweep(&leaning, &leg_x, Span::Factors(0.9, 1.1), 9, &mut |_| ()),
        Err(SweepError::ZeroNominal(..))
    ));
    let diameter = Parameter::parse("outer_diameter", &tube).expect("name");
    assert!(matches!(
        sweep(&tube, &diameter, Span::Factors(1.1, 1.0), 9, &mut |_| ()),
        Err(SweepError::BadRange { .. })
    ));
    assert!(matches!(
        sweep(&tube, &diameter, Span::Factors(1.0, 1.1), 2, &mut |_| ()),
        Err(SweepError::BadRange { .. })
    ));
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
    let here = sweep(&tube, &apex_y, Span::Factors(0.99, 1.01), 3, &mut |_| ()).expect("sweep");
    let there = sweep(&moved, &apex_y, Span::Factors(0.99, 1.01), 3, &mut |_| ()).expect("sweep");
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
    let swept = sweep(&tube, &apex, Span::Factors(0.7, 1.9), 7, &mut |_| ()).expect("sweep");
    assert_eq!(swept.failures.len(), 1, "{:?}", swept.failures);
    let failed = &swept.failures[0];
    assert_eq!(failed.factor, Some(0.7));
    assert!(failed.cause.to_string().contains("sensor node 2"), "{}", failed.cause);
    assert_eq!(swept.points.len(), 6);
    assert!(swept.points[0].d_omega_difference.is_none(), "no slope next to the failed point");
    assert!(swept.points[1..5].iter().all(|p| p.d_omega_difference.is_some() && p.d_z_difference.is_some()));
}

/// `sweep --json` holds the notes of default ends taken in short of the valid range (they went
/// to standard error alone; Python's result had them), and an empty list where there are none.
#[test]
fn sweep_json_holds_its_notes() {
    let notes = |param: &str| {
        let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
            .args(["sweep", common::FIXTURE, "--param", param, "--steps", "3", "--json"])
            .output()
            .expect("runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        (value["notes"].as_array().expect("notes").clone(), stderr)
    };
    let (clipped, stderr) = notes("inner_diameter");
    assert_eq!(clipped.len(), 1, "{clipped:?}");
    let note = clipped[0].as_str().expect("text");
    assert!(note.contains("--to") && stderr.contains(note), "{note}\n{stderr}");
    assert!(notes("node.8.y").0.is_empty());
}

/// A sweep whose every point fails says whether they failed alike: the apex lowered to the bend's
/// centre (node.8.y = 0.45) makes element 8's chord stand across node 9's tangent, and the
/// other two points leave a sensor at rest; the message said "as at every other point".
#[test]
fn a_sweep_that_fails_everywhere_says_whether_the_points_failed_alike() {
    let tube = common::fixture();
    let apex = Parameter::parse("node.8.y", &tube).expect("name");
    let error = sweep(&tube, &apex, Span::Values(0.3, 0.45), 3, &mut |_| ()).expect_err("every point fails");
    let SweepError::Analysis { otherwise, .. } = &error else { panic!("{error}") };
    assert_eq!(*otherwise, 1, "{error}");
    assert!(error.to_string().contains("and at every other point (1 of them for other reasons)"), "{error}");
    let error = sweep(&tube, &apex, Span::Values(0.3, 0.35), 3, &mut |_| ()).expect_err("every point fails");
    assert!(error.to_string().contains("as at every other point"), "{error}");
    // The point at the centre itself: its element and node named, not "a mechanism".
    let centre = coriolis::sensitivity::sweep::shaped_at(&tube, &apex, 0.45 - 0.6).expect("valid");
    let why = coriolis::analyze(&centre, &coriolis::Options::default()).expect_err("singular").to_string();
    assert!(why.contains("element 8's chord stands at 90.0 degrees to node 9's tangent"), "{why}");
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

/// A parameter whose nominal value is 0 (the U's apex offset out of its plane) is swept by its
/// values: each point is the analysis of the tube at that value, the hand-derived rates match
/// the slopes, and the U's symmetry about its plane shows (omega even in the offset, its rate 0
/// at 0). By factors it is refused, pointing to values.
#[test]
fn a_parameter_at_zero_is_swept_by_its_values() {
    let tube = common::fixture();
    let apex_z = Parameter::parse("node.8.z", &tube).expect("name");
    assert!(matches!(sweep(&tube, &apex_z, Span::Factors(0.9, 1.1), 5, &mut |_| ()), Err(SweepError::ZeroNominal(..))));
    let swept = sweep(&tube, &apex_z, Span::Values(-0.02, 0.02), 5, &mut |_| ()).expect("sweep");
    assert!(swept.failures.is_empty() && swept.points.len() == 5, "{:?}", swept.failures);
    let options = coriolis::Options::default();
    for p in &swept.points {
        assert_eq!(p.factor, None);
        let a = coriolis::analyze(&apex_z.shaped_tube(&tube, p.value), &options).expect("analysis");
        assert!((a.omega - p.omega).abs() <= 1e-12 * a.omega, "{}: {} against {}", p.value, p.omega, a.omega);
        assert!(
            (a.sensitivity - p.z).abs() <= 1e-10 * a.sensitivity,
            "{}: {:e} against {:e}",
            p.value,
            p.z,
            a.sensitivity
        );
    }
    let [low, _, middle, _, high] = &swept.points[..] else { panic!("5 points") };
    assert!((low.omega - high.omega).abs() <= 1e-9 * middle.omega, "{} and {}", low.omega, high.omega);
    let rate = |p: &coriolis::sensitivity::sweep::SweepPoint| p.d_omega.expect("separated modes");
    assert!(rate(middle).abs() <= 1e-6, "{}", rate(middle));
    let scale = swept.points.iter().map(|p| rate(p).abs()).fold(0.0, f64::max);
    for p in &swept.points[1..4] {
        let slope = p.d_omega_difference.expect("inside");
        assert!((slope - rate(p)).abs() < 0.05 * scale, "{}: slope {slope} against {}", p.value, rate(p));
    }
    // Neighbours on one value (steps below the rounding) are refused, not divided by 0.
    let length = Parameter::parse("segment.0.length", &tube).expect("name");
    let tiny = sweep(&tube, &length, Span::Factors(1.0, 1.0 + f64::EPSILON), 5, &mut |_| ());
    assert!(matches!(tiny, Err(SweepError::Unresolved { .. })), "{tiny:?}");
}

/// A whole-tube diameter shifts every segment's; where a segment overrides it there is no one
/// value to sweep or bound, and both say so (they took the first segment's as the value).
#[test]
fn a_whole_tube_diameter_whose_segments_differ_is_not_swept_or_bounded() {
    let text = common::fixture_text().replacen(
        "elements = 2",
        "elements = 2\nouter_diameter = 0.06\ninner_diameter = 0.05",
        1,
    );
    let tube = coriolis::parse_tube(&text, "U with a thick inlet leg").expect("valid");
    let outer = Parameter::parse("outer_diameter", &tube).expect("name");
    let error = sweep(&tube, &outer, Span::Factors(0.99, 1.01), 3, &mut |_| ()).expect_err("no one value").to_string();
    assert!(
        error.contains("segment 0: 0.06 m, segment 1: 0.0508 m") && error.contains("segment.K.outer_diameter"),
        "{error}"
    );
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("thick.toml"), &text).expect("write");
    let problem = dir.path().join("problem.toml");
    let body = "tube = \"thick.toml\"\nobjective = \"maximize z\"\n[[variable]]\nname = \"outer_diameter\"\nlower = 0.0585\nupper = 0.07\n";
    std::fs::write(&problem, body).expect("write");
    let error = coriolis::design::problem::load_problem(&problem).expect_err("no one value").to_string();
    assert!(error.contains("variable[0].name") && error.contains("differ"), "{error}");
    // Its rates stay: the rate of the shift.
    let segment = Parameter::parse("segment.0.outer_diameter", &tube).expect("name");
    assert!(sweep(&tube, &segment, Span::Factors(0.99, 1.01), 3, &mut |_| ()).is_ok());
}

/// `sweep --absolute` takes values, the hint of a refused sweep by factors names it, and it
/// needs both ends.
#[test]
fn the_sweep_command_sweeps_values_with_absolute() {
    let run = |args: &[&str]| Command::new(env!("CARGO_BIN_EXE_coriolis")).args(args).output().expect("runs");
    let out = run(&["sweep", common::FIXTURE, "--param", "node.8.rot_z"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--absolute --from A --to B (in rad)"), "{stderr}");
    let out = run(&[
        "sweep",
        common::FIXTURE,
        "--param",
        "node.8.rot_z",
        "--absolute",
        "--from",
        "-0.1",
        "--to",
        "0.1",
        "--steps",
        "3",
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let values: Vec<f64> =
        json["points"].as_array().expect("points").iter().map(|p| p["value"].as_f64().unwrap_or(f64::NAN)).collect();
    assert_eq!(values, [-0.1, 0.0, 0.1]);
    assert!(json["points"][0].get("factor").is_none(), "no factor of 0");
    let out = run(&["sweep", common::FIXTURE, "--param", "node.8.rot_z", "--absolute", "--from", "-0.1"]);
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
}

/// A sweep through a straight tube, whose drive frequency is repeated: that point has omega and
/// z (as `analyze` gives them) and no rates; it was reported as a failed point.
#[test]
fn a_point_with_a_repeated_drive_frequency_has_values_and_no_rates() {
    let tube = common::straight_tube(1.0, 10, nalgebra::Vector3::z());
    let middle = Parameter::parse("node.5.y", &tube).expect("name");
    let swept = sweep(&tube, &middle, Span::Values(-0.01, 0.01), 3, &mut |_| ()).expect("sweep");
    assert!(swept.failures.is_empty(), "{:?}", swept.failures);
    let straight = &swept.points[1];
    assert_eq!(straight.value, 0.0);
    assert!(straight.d_omega.is_none() && straight.d_z.is_none(), "{straight:?}");
    let a = coriolis::analyze(&tube, &coriolis::Options::default()).expect("analysis");
    assert!(common::relative(straight.omega, a.omega) < 1e-12, "{} against {}", straight.omega, a.omega);
    assert!(common::relative(straight.z, a.sensitivity) < 1e-9, "{:e} against {:e}", straight.z, a.sensitivity);
    // Bent by 1 cm either way, the planes separate and the rates exist.
    assert!(swept.points[0].d_omega.is_some() && swept.points[2].d_z.is_some(), "{:?}", swept.points);
}
