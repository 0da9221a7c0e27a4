//! Bad tube files get a clear error that names the file and the key or node, never a panic.

mod common;
use coriolis::{analyze, parse_tube, AnalysisError, Options};
use std::process::Command;

/// The error message for the fixture with `from` replaced by `to`.
fn error_of(from: &str, to: &str) -> String {
    let text = common::fixture_text();
    assert!(text.contains(from), "test setup: fixture lacks {from:?}");
    match parse_tube(&text.replacen(from, to, 1), "bad.toml") {
        Ok(_) => panic!("{from:?} -> {to:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

fn assert_mentions(message: &str, parts: &[&str]) {
    for part in parts {
        assert!(message.contains(part), "message {message:?} lacks {part:?}");
    }
}

#[test]
fn missing_key() {
    // Named by its key, without the parser's caret at line 1, column 1.
    let message = error_of("density = 8027.0", "");
    assert_mentions(&message, &["bad.toml", "material.density: required, but missing"]);
    assert!(!message.contains("column 1"), "{message}");
}

#[test]
fn a_value_of_the_wrong_type_is_named_by_its_dotted_key() {
    assert_mentions(
        &error_of("radius = 0.15", "radius = \"x\""),
        &["path.segment[1].radius: ", "line 30", "expected f64"],
    );
    assert_mentions(&error_of("elements = 12", "elements = 1.5"), &["path.segment[1].elements: ", "expected i64"]);
    assert_mentions(&error_of("nodes = [2, 14]", "nodes = [2, \"b\"]"), &["sensors.nodes[1]: "]);
}

#[test]
fn misspelled_key() {
    assert_mentions(&error_of("youngs_modulus", "youngs_modulos"), &["bad.toml", "youngs_modulos"]);
}

#[test]
fn negative_length() {
    assert_mentions(&error_of("length = 0.45", "length = -0.45"), &["path.segment[0].length", "positive"]);
}

#[test]
fn zero_radius() {
    assert_mentions(&error_of("radius = 0.15", "radius = 0.0"), &["path.segment[1].radius", "positive"]);
}

#[test]
fn zero_elements() {
    assert_mentions(&error_of("elements = 12", "elements = 0"), &["path.segment[1].elements", "positive"]);
}

#[test]
fn too_many_elements() {
    assert_mentions(&error_of("elements = 12", "elements = 1999"), &["path.segment", "at most 2000"]);
    assert_mentions(
        &error_of("elements = 12", "elements = 9223372036854775807"),
        &["path.segment[1].elements", "at most"],
    );
}

#[test]
fn negative_modulus() {
    assert_mentions(
        &error_of("shear_modulus = 80e9", "shear_modulus = -80e9"),
        &["material.shear_modulus", "positive"],
    );
}

#[test]
fn negative_viscosity() {
    assert_mentions(&error_of("viscosity = 1.0e-3", "viscosity = -1.0e-3"), &["fluid.viscosity", "positive"]);
}

#[test]
fn inner_not_smaller_than_outer() {
    assert_mentions(
        &error_of("inner_diameter = 0.0472", "inner_diameter = 0.0508"),
        &["section.inner_diameter", "smaller"],
    );
}

#[test]
fn non_finite_number() {
    assert_mentions(&error_of("density = 1000.0", "density = nan"), &["fluid.density", "finite"]);
    assert_mentions(
        &error_of("youngs_modulus = 208e9", "youngs_modulus = inf"),
        &["material.youngs_modulus", "finite"],
    );
}

#[test]
fn normal_parallel_to_direction() {
    assert_mentions(&error_of("normal = [1.0, 0.0, 0.0]", "normal = [0.0, -2.0, 0.0]"), &["path.normal", "parallel"]);
}

#[test]
fn key_of_the_wrong_segment_kind() {
    assert_mentions(&error_of("length = 0.45", "radius = 0.45"), &["path.segment[0].radius", "straight"]);
}

#[test]
fn sensor_node_out_of_range() {
    assert_mentions(&error_of("nodes = [2, 14]", "nodes = [2, 17]"), &["sensors.nodes", "node 17", "0..=16"]);
}

#[test]
fn sensor_nodes_equal() {
    assert_mentions(&error_of("nodes = [2, 14]", "nodes = [5, 5]"), &["sensors.nodes", "different"]);
}

#[test]
fn sensor_at_a_clamp() {
    assert_mentions(&error_of("nodes = [2, 14]", "nodes = [0, 14]"), &["sensors.nodes", "node 0", "clamped"]);
    assert_mentions(&error_of("nodes = [2, 14]", "nodes = [2, 16]"), &["node 16", "clamped"]);
}

#[test]
fn sensor_direction_needed_off_the_plane() {
    // Rolling the second half of the bend out of the plane makes the tube spatial: the sensor axis must be given.
    let split =
        "angle = 90.0\nelements = 6\n\n[[path.segment]]\nkind = \"arc\"\nradius = 0.15\nangle = 90.0\nroll = 30.0";
    assert_mentions(&error_of("angle = 180.0", split), &["sensors.direction", "not planar"]);
}

#[test]
fn invalid_drive_mode() {
    assert_mentions(&error_of("mode = 1 ", "mode = 0 "), &["drive.mode"]);
    assert_mentions(&error_of("mode = 1 ", "mode = 900 "), &["drive.mode", "100"]);
    let tube = parse_tube(&common::fixture_text().replacen("mode = 1 ", "mode = 80 ", 1), "bad.toml").expect("parses");
    let error = analyze(&tube, &Options::default()).expect_err("no mode 80");
    assert!(matches!(error, AnalysisError::NoSuchMode { requested: 80, available: 75 }), "{error}");
    let error = analyze(&common::fixture(), &Options { mode_count: 101 }).expect_err("too many modes");
    assert!(matches!(error, AnalysisError::TooManyModes { requested: 101, limit: 100 }), "{error}");
}

#[test]
fn sensor_that_does_not_move_in_the_drive_mode() {
    // The drive mode swings out of the plane: along x (in the plane) the sensors stand still.
    let text = common::fixture_text().replacen("nodes = [2, 14]", "nodes = [2, 14]\ndirection = [1.0, 0.0, 0.0]", 1);
    let tube = parse_tube(&text, "bad.toml").expect("parses");
    let error = analyze(&tube, &Options::default()).expect_err("phase undefined");
    assert!(matches!(error, AnalysisError::SensorAtRest { node: 2, mode: 1 }), "{error}");
    assert_mentions(&error.to_string(), &["sensor node 2", "does not move"]);
}

#[test]
fn not_toml() {
    assert_mentions(&error_of("[material]", "[material"), &["bad.toml", "line"]);
}

#[test]
fn command_line_reports_errors_without_panicking() {
    let dir = std::env::temp_dir().join(format!("coriolis-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let bad = dir.join("negative.toml");
    std::fs::write(&bad, common::fixture_text().replacen("radius = 0.15", "radius = -1", 1)).expect("write");
    for (file, expected) in [(bad.clone(), "path.segment[1].radius"), (dir.join("missing.toml"), "cannot read")] {
        let out = Command::new(env!("CARGO_BIN_EXE_coriolis")).arg("analyze").arg(&file).output().expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
        assert!(stderr.contains(expected) && stderr.contains(&*file.display().to_string()), "stderr: {stderr}");
        assert!(!stderr.contains("panicked"), "stderr: {stderr}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Exit status 2 is for arguments: clap's own checks, argument values out of range, and names of
/// parameters or criteria the tube lacks (with the file named); 1 stays for the tube file.
#[test]
fn bad_argument_values_exit_with_status_2_and_name_the_option() {
    for (args, expected) in [
        (&["analyze", common::FIXTURE, "--pressure-flow", "0"][..], &["--pressure-flow", "positive"][..]),
        (&["analyze", common::FIXTURE, "--pressure-flow", "1e300"], &["--pressure-flow", "range"]),
        (&["sweep", common::FIXTURE, "--param", "outer_diameter", "--from", "NaN"], &["--from", "finite"]),
        (&["sweep", common::FIXTURE, "--param", "node.99.y"], &["--param", "node.99.y", "sultan_hemp_utube.toml"]),
        (&["gradcheck", common::FIXTURE, "--params", "bogus"], &["--params", "bogus", "sultan_hemp_utube.toml"]),
        (
            &["gradcheck", common::FIXTURE, "--criteria", "mode.7.omega"],
            &["--criteria", "mode.7", "sultan_hemp_utube.toml"],
        ),
        (&["analyze", common::FIXTURE, "--modes", "0"], &["--modes"]),
        (
            &["sweep", common::FIXTURE, "--param", "outer_diameter", "--from", "1.1", "--to", "0.9"],
            &["--from 1.1", "from < to"],
        ),
        (&["sweep", common::FIXTURE, "--param", "segment.1.roll"], &["segment.1.roll", "nominal value is 0"]),
        (
            &["gradcheck", common::FIXTURE, "--params", "outer_diameter", "--criteria", "wall_stress"],
            &["--criteria", "this tube has no wall_stress", "design pressure is 0 Pa"],
        ),
        (
            &["gradcheck", common::FIXTURE, "--params", "outer_diameter, outer_diameter"],
            &["--params", "`outer_diameter`", "named twice"],
        ),
        (
            &["gradcheck", common::FIXTURE, "--params", "outer_diameter", "--criteria", "z,z"],
            &["--criteria", "`z` is named twice"],
        ),
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_coriolis")).args(args).output().expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.starts_with("error:"), "{args:?}: {stderr}");
        assert_mentions(&stderr, expected);
    }
    // A tube file that cannot be read stays status 1, whatever the arguments.
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis")).args(["analyze", "missing.toml", "--modes", "3"]).output();
    assert_eq!(out.expect("runs").status.code(), Some(1));
}

#[test]
fn written_tube_files_read_back_to_the_same_tube() {
    // Segments with their own outer, or inner, diameter.
    let mut own = common::fixture();
    own.path.segments[1].section.outer_diameter = 0.052;
    own.path.segments[2].section.inner_diameter = 0.046;
    for tube in [common::fixture(), common::spatial_tube(), own] {
        let text = coriolis::input::tube_file_text(&tube);
        let back = parse_tube(&text, "written.toml").expect("reads back");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
        assert_eq!(back.path.segments.len(), tube.path.segments.len());
        for (a, b) in back.path.segments.iter().zip(&tube.path.segments) {
            assert_eq!(a.elements, b.elements);
            assert_eq!(a.section, b.section);
        }
        // A segment states a diameter only where it differs from [section], so that an edit of
        // [section] changes the whole tube (written in every segment, it changed nothing).
        let stated = text.matches("outer_diameter = ").count() + text.matches("inner_diameter = ").count();
        let first = tube.path.segments[0].section;
        let differing: usize = tube
            .path
            .segments
            .iter()
            .map(|s| {
                usize::from(s.section.outer_diameter != first.outer_diameter)
                    + usize::from(s.section.inner_diameter != first.inner_diameter)
            })
            .sum();
        assert_eq!(stated, 2 + differing, "{text}");
        let (a, b) =
            (analyze(&back, &Options::default()).expect("back"), analyze(&tube, &Options::default()).expect("tube"));
        assert!(close(a.omega, b.omega) && close(a.sensitivity, b.sensitivity));
    }
}

#[test]
fn unphysical_poisson_ratio() {
    // E = 208e9 with G = 1e3 is a Poisson's ratio of 1e8.
    assert_mentions(
        &error_of("shear_modulus = 80e9", "shear_modulus = 1e3"),
        &["bad.toml", "material.shear_modulus", "Poisson"],
    );
    // nu = 0.6 is past incompressible.
    assert_mentions(&error_of("shear_modulus = 80e9", "shear_modulus = 65e9"), &["material.shear_modulus", "0.5"]);
    // nu = -0.2 is auxetic: accepted, with a warning.
    let text = common::fixture_text().replacen("shear_modulus = 80e9", "shear_modulus = 130e9", 1);
    let tube = parse_tube(&text, "auxetic.toml").expect("nu = -0.2 is accepted");
    assert!(tube.warnings().iter().any(|w| w.contains("Poisson") && w.contains("auxetic")), "{:?}", tube.warnings());
    assert!(common::fixture().warnings().is_empty());
    // An angle that reads as radians is warned of (3.14159 degrees made a nearly straight U).
    let text = common::fixture_text().replacen("angle = 180.0", "angle = 3.14159", 1);
    let warnings = parse_tube(&text, "radians.toml").expect("accepted").warnings().join("; ");
    assert!(
        warnings.contains("path.segment[1].angle = 3.14159 degrees: is that 180 degrees written in radians"),
        "{warnings}"
    );
    // nu = 0 is no auxetic wall: said as what it is.
    let text = common::fixture_text().replacen("youngs_modulus = 208e9", "youngs_modulus = 160e9", 1);
    let warnings = parse_tube(&text, "cork.toml").expect("nu = 0 is accepted").warnings().join("; ");
    assert!(warnings.contains("Poisson's ratio E / (2 G) - 1 = 0 is 0") && !warnings.contains("auxetic"), "{warnings}");
    // nu a hair above -1 is accepted with a warning that does not round it to the excluded -1.
    let text = common::fixture_text().replacen("youngs_modulus = 208e9", "youngs_modulus = 1e3", 1);
    let tube = parse_tube(&text, "nearly -1.toml").expect("nu = -1 + 6e-9 is accepted");
    let warning = tube.warnings().join("; ");
    assert!(warning.contains("-0.99999999") && !warning.contains("-1.0000"), "{warning}");
}

#[test]
fn a_list_table_written_with_single_brackets_gets_the_double_ones_named() {
    for (from, to) in
        [("[[path.segment]]           # outlet leg", "[path.segment]"), ("[[path.segment]]", "[path.segment]")]
    {
        let message = error_of(from, to);
        assert_mentions(&message, &["bad.toml", "write each entry as `[[path.segment]]`"]);
    }
}

#[test]
fn a_range_without_a_unit_reads_without_stray_spaces() {
    let message = error_of("density = 1000.0", "density = 1000.0\nprofile_factor = 3.0");
    assert_mentions(&message, &["fluid.profile_factor", "3 is outside the accepted range 1 ..= 2"]);
    assert!(!message.contains("  ") && !message.ends_with(' '), "{message:?}");
}

#[test]
fn extra_array_entries() {
    assert_mentions(
        &error_of("direction = [0.0, 1.0, 0.0]", "direction = [0.0, 1.0, 0.0, 5.0]"),
        &["bad.toml", "path.direction", "3"],
    );
    assert_mentions(&error_of("nodes = [2, 14]", "nodes = [2, 14, 99]"), &["sensors.nodes", "2"]);
    assert_mentions(&error_of("start = [-0.15, 0.0, 0.0]", "start = [-0.15, 0.0]"), &["path.start", "3"]);
}

/// A number below the smallest double reads as 0: the refusal says so (`got 0` alone read as
/// if the file said 0).
#[test]
fn a_number_too_small_to_represent_is_named_as_read_as_zero() {
    assert_mentions(
        &error_of("outer_diameter = 0.0508", "outer_diameter = 1e-400"),
        &["outer_diameter", "must be positive, got 0", "below about 5e-324 reads as"],
    );
}

#[test]
fn arcs_past_a_full_turn() {
    assert_mentions(&error_of("angle = 180.0", "angle = 361.0"), &["path.segment[1].angle", "360"]);
}

/// An element's turn is read from its end triads modulo a full turn: one element of 300 degrees
/// was analysed as a 60-degree turn (its length and z wrong, exit 0), one of 360 as straight.
#[test]
fn arc_elements_of_a_half_turn_or_more() {
    // The bend in `elements` elements, the sensors where it meets the legs.
    let coarse = |angle: &str, elements: usize| {
        common::fixture_text()
            .replacen("angle = 180.0\nelements = 12", &format!("angle = {angle}\nelements = {elements}"), 1)
            .replacen("nodes = [2, 14]", &format!("nodes = [2, {}]", 2 + elements), 1)
    };
    for (angle, elements, per) in [("300.0", 1, "300"), ("360.0", 1, "360"), ("360.0", 2, "180")] {
        let error = parse_tube(&coarse(angle, elements), "bad.toml").expect_err("refused").to_string();
        assert_mentions(
            &error,
            &["path.segment[1].elements", &format!("turns {per} degrees per element"), "less than 180"],
        );
    }
    // Just below a half turn per element is accepted (and warned of by the analysis).
    assert!(parse_tube(&coarse("359.0", 2), "coarse.toml").is_ok());
}

#[test]
fn magnitudes_outside_the_representable_range() {
    assert_mentions(&error_of("density = 1000.0", "density = 1e308"), &["fluid.density", "range"]);
    assert_mentions(&error_of("length = 0.45", "length = 1e15"), &["path.segment[0].length", "range"]);
    assert_mentions(&error_of("mass_flow = 1e-3", "mass_flow = 5e-324"), &["fluid.mass_flow", "range"]);
    assert_mentions(&error_of("outer_diameter = 0.0508", "outer_diameter = 1e6"), &["section.outer_diameter"]);
}

/// The analysis of the fixture after `from` -> `to`, and of the fixture itself.
fn analyses_of(from: &str, to: &str) -> (coriolis::Analysis, coriolis::Analysis) {
    let text = common::fixture_text().replacen(from, to, 1);
    let tube = parse_tube(&text, "moved.toml").expect("accepted");
    (
        analyze(&tube, &Options::default()).expect("moved"),
        analyze(&common::fixture(), &Options::default()).expect("fixture"),
    )
}

#[test]
fn huge_direction_vectors_are_normalized_without_overflow() {
    // |[0, 1e155, 0]| overflows when squared; the direction is still +y.
    let (moved, fixture) = analyses_of("direction = [0.0, 1.0, 0.0]", "direction = [0.0, 1e155, 0.0]");
    assert_eq!(moved.omega, fixture.omega);
    let (moved, fixture) = analyses_of("normal = [1.0, 0.0, 0.0]", "normal = [1e155, 0.0, 0.0]");
    assert_eq!(moved.sensitivity, fixture.sensitivity);
}

#[test]
fn translation_invariance_far_from_the_origin() {
    // The numerics work relative to the inlet: a tube a million km away vibrates the same.
    let (moved, fixture) = analyses_of("start = [-0.15, 0.0, 0.0]", "start = [1e12, -3e11, 7e10]");
    assert!((moved.omega - fixture.omega).abs() <= 1e-13 * fixture.omega, "{} vs {}", moved.omega, fixture.omega);
    let dz = (moved.sensitivity - fixture.sensitivity).abs();
    assert!(dz <= 1e-12 * fixture.sensitivity, "{} vs {}", moved.sensitivity, fixture.sensitivity);
    // Printed positions keep the offset.
    assert_eq!(moved.mesh.position(0).x, 1e12);
}

#[test]
fn geometric_criteria_keep_their_digits_far_from_the_origin() {
    // The clearance and the extents are differences of centreline samples taken relative to
    // the inlet (absolute samples 1e12 m out gave a clearance of 0.300049 m for 0.3); the
    // envelope and the outlet carry the offset.
    use coriolis::design::criteria::criteria;
    use coriolis::design::Criterion;
    let text = common::fixture_text().replacen("start = [-0.15, 0.0, 0.0]", "start = [1e12, -3e11, 7e10]", 1);
    let moved_tube = parse_tube(&text, "moved.toml").expect("accepted");
    let fixture_tube = common::fixture();
    let (moved, fixture) = analyses_of("start = [-0.15, 0.0, 0.0]", "start = [1e12, -3e11, 7e10]");
    let (moved, fixture) = (
        criteria(&moved_tube, &moved, moved_tube.fluid.mass_flow),
        criteria(&fixture_tube, &fixture, fixture_tube.fluid.mass_flow),
    );
    for criterion in [Criterion::Clearance, Criterion::Extent(0), Criterion::Extent(1), Criterion::Length] {
        let (a, b) = (moved.value(criterion), fixture.value(criterion));
        assert!((a - b).abs() <= 1e-13 * b.abs().max(1.0), "{criterion:?}: {a} far out, {b} at the fixture's place");
    }
    let shift = 1e12 + 0.15;
    assert_eq!(moved.value(Criterion::EnvelopeMin(0)), shift + fixture.value(Criterion::EnvelopeMin(0)));
    assert_eq!(moved.value(Criterion::Outlet(1)), -3e11 + fixture.value(Criterion::Outlet(1)));
}

#[test]
fn problem_file_with_an_empty_tube_names_the_file_and_key() {
    let dir = std::env::temp_dir().join(format!("coriolis-empty-tube-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let problem = dir.join("problem.toml");
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_utube.toml"))
        .expect("problem fixture");
    let tube_line = text.lines().find(|l| l.starts_with("tube")).expect("tube key").to_string();
    std::fs::write(&problem, text.replacen(&tube_line, "tube = \"\"", 1)).expect("write");
    let error = coriolis::design::problem::load_problem(&problem).expect_err("empty tube refused").to_string();
    assert_mentions(&error, &["problem.toml", "tube", "empty"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sweep_that_leaves_the_valid_range_is_refused_before_any_analysis() {
    use coriolis::sensitivity::sweep::{sweep, valid_edge, Span, SweepError};
    let tube = common::fixture();
    let outer = coriolis::sensitivity::Parameter::parse("outer_diameter", &tube).expect("parameter");
    // 0.9 x 50.8 mm is below the 47.2 mm inner diameter.
    let error = sweep(&tube, &outer, Span::Factors(0.9, 1.1), 5, &mut |_| ()).expect_err("crosses the inner diameter");
    let SweepError::Invalid { factor, cause, edge_factor: Some(edge), .. } = &error else { panic!("{error}") };
    assert_eq!(*factor, Some(0.9));
    assert!(cause.key.ends_with("inner_diameter"), "{error}");
    let touching = 0.0472 / 0.0508;
    assert!(*edge > touching && *edge < touching * 1.001, "{error}");
    // The bisected edge to 6 digits, on the valid side.
    let exact = valid_edge(&tube, &outer, 0.9);
    assert!(*edge >= exact && *edge - exact < 1e-6, "{edge} against {exact}");
    assert!(sweep(&tube, &outer, Span::Factors(*edge, 1.1), 3, &mut |_| ()).is_ok(), "the edge itself is valid");
    // An angle past a full turn, a negative length.
    let angle = coriolis::sensitivity::Parameter::parse("segment.1.angle", &tube).expect("parameter");
    let error = sweep(&tube, &angle, Span::Factors(1.0, 2.5), 3, &mut |_| ()).expect_err("450 degrees").to_string();
    assert_mentions(&error, &["segment[1].angle", "360"]);
    let length = coriolis::sensitivity::Parameter::parse("segment.0.length", &tube).expect("parameter");
    assert_mentions(
        &sweep(&tube, &length, Span::Factors(-1.0, 1.0), 3, &mut |_| ()).expect_err("negative").to_string(),
        &["length", "positive"],
    );
    // Too many points are refused up front, not allocated.
    let error = sweep(&tube, &length, Span::Factors(0.9, 1.1), usize::MAX, &mut |_| ()).expect_err("too many");
    assert!(matches!(error, SweepError::BadRange { .. }), "{error}");
}

#[test]
fn the_sweep_command_clips_its_default_range_and_says_so() {
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["sweep", common::FIXTURE, "--param", "outer_diameter", "--steps", "3", "--json"])
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.starts_with("note: the default --from 0.9") && stderr.contains("valid range"), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let first = json["points"][0]["factor"].as_f64().expect("factor");
    // 90 % of the way to the edge, where the wall is a tenth of its own (the edge is no wall).
    assert_eq!(first, 0.93631, "{stderr}");
    // A range the user gives is kept, and refused when it leaves the valid range.
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["sweep", common::FIXTURE, "--param", "outer_diameter", "--from", "0.5", "--to", "1.1"])
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "a range the arguments give: {stderr}");
    assert_mentions(&stderr, &["sultan_hemp_utube.toml", "--from 0.5", "inner_diameter", "valid down to"]);
    // The edge, named to 6 digits on the valid side: where the wall reaches 1e-4 of the outer
    // diameter, 0.0472 / (1 - 1e-4) = 0.04720472 m, factor 0.92922677... (rounded up, into the
    // valid range).
    assert_mentions(&stderr, &["the tube stays valid down to 0.0472048 m (factor 0.929227)"]);
}

/// The error message for the fixture with `entries` (`[[shape.node]]` tables) appended.
fn node_shape_error(entries: &str) -> String {
    let text = common::fixture_text() + "\n" + entries;
    match parse_tube(&text, "bad.toml") {
        Ok(_) => panic!("{entries:?} was accepted"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn node_shapes_on_clamps_twice_beyond_the_mesh_or_not_finite_are_refused() {
    let shape = |index: &str, rest: &str| format!("[[shape.node]]\nindex = {index}\n{rest}\n");
    for (entries, parts) in [
        (shape("0", "offset = [0.0, 0.01, 0.0]"), &["bad.toml", "shape.node[0].index", "node 0 is a clamped end"][..]),
        (shape("16", "offset = [0.0, 0.01, 0.0]"), &["shape.node[0].index", "node 16 is a clamped end"]),
        (shape("17", ""), &["shape.node[0].index", "node 17 does not exist"]),
        (shape("-3", ""), &["shape.node[0].index", "must be a node number"]),
        (
            shape("4", "") + &shape("4", "rotation = [0.0, 0.0, 0.1]"),
            &["shape.node[1].index", "already shaped by shape.node[0]"],
        ),
        (shape("4", "offset = [0.0, nan, 0.0]"), &["shape.node[0].offset", "finite"]),
        (shape("4", "offset = [0.0, 0.01]"), &["shape.node[0].offset", "exactly 3 entries"]),
        (shape("4", "rotation = [inf, 0.0, 0.0]"), &["shape.node[0].rotation", "finite"]),
        (shape("4", "rotation = [0.0, 0.0, 4.0]"), &["shape.node[0].rotation", "outside the accepted range"]),
        (shape("4", "offset = [0.0, 2e3, 0.0]"), &["shape.node[0].offset.y", "outside the accepted range"]),
        (shape("4", "spin = 1.0"), &["bad.toml", "unknown field `spin`"]),
        // Offsets that bring an element's nodes together (the first leg is 0.225 m along y):
        // it was a "mechanism" error naming nothing, or, at 1e-8 m, analysed without a word.
        (
            shape("1", "offset = [0.0, -0.225, 0.0]"),
            &["bad.toml", "shape.node[0].offset", "element 0 (nodes 0 and 1) is 0.000e0 m long", "1e-6 m"],
        ),
        (shape("3", "") + &shape("1", "offset = [0.0, -0.22499999, 0.0]"), &["shape.node[1].offset", "1.000e-8 m"]),
    ] {
        assert_mentions(&node_shape_error(&entries), parts);
    }
}

#[test]
fn an_element_collapsed_in_code_is_refused_by_the_analysis_once() {
    let mut tube = common::fixture();
    let node_1 = tube.path.centreline_mesh().nodes[1].position;
    let node_0 = tube.path.centreline_mesh().nodes[0].position;
    tube.path.node_shapes.push(coriolis::geometry::NodeShape {
        index: 1,
        offset: node_0 - node_1,
        rotation: nalgebra::Vector3::zeros(),
    });
    let error = analyze(&tube, &Options::default()).expect_err("collapsed element");
    let message = format!("{:#}", anyhow::Error::new(error));
    assert_eq!(message.matches("element 0 (nodes 0 and 1)").count(), 1, "{message}");
}

#[test]
fn node_shapes_move_and_turn_the_node_and_read_back() {
    // A spatial tube needs its sensor direction.
    let plain_text = common::fixture_text().replacen("[sensors]", "[sensors]\ndirection = [0.0, 0.0, 1.0]", 1);
    let text = plain_text.clone()
        + "\n[[shape.node]]\nindex = 5\noffset = [0.01, -0.02, 0.005]\nrotation = [0.05, -0.1, 0.2]\n";
    let plain = parse_tube(&plain_text, "plain.toml").expect("fixture");
    let shaped = parse_tube(&text, "shaped.toml").expect("shaped");
    let (before, after) = (plain.path.mesh(), shaped.path.mesh());
    let moved = after.nodes[5].position - before.nodes[5].position;
    assert!((moved - nalgebra::Vector3::new(0.01, -0.02, 0.005)).norm() < 1e-15, "{moved}");
    // The tangent turns as the rotation turns it, and the triad by the swing alone: by the angle
    // between the two tangents, with no roll about them.
    use coriolis::geometry::euler;
    let q = euler::from_rotation_vector(&nalgebra::Vector3::new(0.05, -0.1, 0.2));
    let tangent = euler::tangent(&before.nodes[5].euler);
    let turned = euler::rotation_matrix(&q) * tangent;
    assert!((euler::tangent(&after.nodes[5].euler) - turned).norm() < 1e-15);
    let turn: f64 = euler::turn_angle(&before.nodes[5].euler, &after.nodes[5].euler);
    let angle = tangent.cross(&turned).norm().atan2(tangent.dot(&turned));
    assert!((turn - angle).abs() < 1e-14, "{turn} vs {angle}");
    assert!(after.nodes.iter().enumerate().filter(|(i, _)| *i != 5).all(|(i, n)| *n == before.nodes[i]));
    let back = parse_tube(&coriolis::input::tube_file_text(&shaped), "back.toml").expect("written file");
    assert_eq!(back, shaped);
}

#[test]
fn negative_or_non_finite_design_pressure_is_refused_with_the_key() {
    for (value, part) in [("-1.0", "must be 0 or positive"), ("nan", "finite"), ("inf", "finite"), ("1e12", "outside")]
    {
        let message = error_of("viscosity = 1.0e-3", &format!("viscosity = 1.0e-3\ndesign_pressure = {value}"));
        assert_mentions(&message, &["bad.toml", "fluid.design_pressure", part]);
    }
}

#[test]
fn an_unknown_axial_model_is_refused_with_the_key() {
    let text = common::fixture_text() + "\n[model]\naxial = \"elastic\"\n";
    let message = parse_tube(&text, "bad.toml").expect_err("unknown model").to_string();
    assert_mentions(&message, &["bad.toml", "model.axial", "\"rigid\" or \"flexible\"", "elastic"]);
    let text = common::fixture_text() + "\n[model]\nstretch = true\n";
    let message = parse_tube(&text, "bad.toml").expect_err("unknown key").to_string();
    assert_mentions(&message, &["bad.toml", "stretch"]);
}

#[test]
fn the_axial_model_reads_back() {
    let text = common::fixture_text() + "\n[model]\naxial = \"flexible\"\n";
    let tube = parse_tube(&text, "flexible.toml").expect("flexible");
    assert_eq!(tube.axial, coriolis::Axial::Flexible);
    let back = parse_tube(&coriolis::input::tube_file_text(&tube), "back.toml").expect("written file");
    assert_eq!(back, tube);
    assert_eq!(parse_tube(&common::fixture_text(), "plain.toml").expect("fixture").axial, coriolis::Axial::Rigid);
}

/// A problem whose box holds invalid tubes (the inner diameter's range reaches past the outer's
/// lower bound): the trial designs the model refuses are infeasible and say why; they were
/// reported with the start's omega and z and a worst constraint of 0, which reads as feasible.
#[test]
fn refused_trial_designs_are_infeasible_and_say_why() {
    use coriolis::design::optimize::{optimize, Method};
    let dir = std::env::temp_dir().join(format!("coriolis-refused-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let problem = dir.join("overlap.toml");
    let text = format!(
        "tube = {:?}\nobjective = \"maximize z\"\nmax_evaluations = 12\n\
         [[variable]]\nname = \"outer_diameter\"\nlower = 0.048\nupper = 0.06\n\
         [[variable]]\nname = \"inner_diameter\"\nlower = 0.04\nupper = 0.05\n",
        std::path::Path::new(common::FIXTURE).canonicalize().expect("fixture")
    );
    std::fs::write(&problem, text).expect("problem file");
    let problem = coriolis::design::problem::load_problem(&problem).expect("problem");
    // Said when the problem is read (each variable alone keeps the tube valid).
    let warning = problem.starts[0].box_warning().expect("a warning");
    assert!(warning.contains("box holds invalid tubes") && warning.contains("inner_diameter"), "{warning}");
    let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_utube.toml");
    let sound = coriolis::design::problem::load_problem(std::path::Path::new(fixture)).expect("fixture");
    assert_eq!(sound.starts[0].box_warning(), None);
    let refused = std::sync::Mutex::new(Vec::new());
    let result = optimize(&problem, 0, Method::Slsqp, &|_, _, e| {
        if let Some(why) = &e.refused {
            refused.lock().expect("lock").push((why.clone(), e.worst_violation()));
        }
    })
    .expect("runs");
    let refused = refused.into_inner().expect("lock");
    assert!(!refused.is_empty(), "the run never left the valid tubes");
    for (why, worst) in &refused {
        assert!(why.contains("inner_diameter"), "{why}");
        assert_eq!(*worst, f64::INFINITY);
    }
    assert!(result.tube.validate().is_ok(), "the best design is a valid tube");
    std::fs::remove_dir_all(&dir).ok();
}

/// More modes asked for than the mesh has degrees of freedom: all of them are listed, and a
/// note says so (the list was silently shorter).
#[test]
fn more_modes_than_degrees_of_freedom_are_noted() {
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["analyze", common::FIXTURE, "--modes", "100", "--json"])
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert_mentions(&stderr, &["--modes 100", "75 degrees of freedom", "75 modes are listed"]);
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["modes"].as_array().expect("modes").len(), 75);
}

/// A nearly straight tube (node 16 moved 0.1 mm across, node 8 0.03 mm) at 0.5 kg/s: its two
/// bending planes are 5e-6 to 9e-6 apart. It was refused ("the drive eigenpair did not
/// converge"): full Newton had converged, but its steps stayed at the eigenvector's rounding floor
/// (`gyroscopic_exactness::a_close_partner_mode_leaves_full_newton_at_its_rounding_floor`). It is
/// analysed now, and the report warns of the close mode with its distance, in both outputs.
#[test]
fn a_drive_mode_with_a_close_partner_is_analysed_with_the_distance_warned_of() {
    let text = "[material]\nyoungs_modulus = 208e9\nshear_modulus = 80e9\ndensity = 8027.0\n\
                [fluid]\ndensity = 1000.0\nmass_flow = 0.5\nviscosity = 0.001\n\
                [section]\nouter_diameter = 0.02\ninner_diameter = 0.018\n\
                [path]\nstart = [0, 0, 0]\ndirection = [0, 0, 1]\nnormal = [1, 0, 0]\n\
                [[path.segment]]\nkind = \"straight\"\nlength = 1.0\nelements = 32\n\
                [sensors]\nnodes = [8, 24]\ndirection = [1, 0.2, 0]\n\
                [[shape.node]]\nindex = 16\noffset = [0.0001, 0, 0]\n\
                [[shape.node]]\nindex = 8\noffset = [0.0, 3.125e-5, 0.0]\n";
    let dir = std::env::temp_dir().join(format!("coriolis-close-partner-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let file = dir.join("imperfect.toml");
    std::fs::write(&file, text).expect("write");
    for json in [false, true] {
        let mut command = Command::new(env!("CARGO_BIN_EXE_coriolis"));
        command.arg("analyze").arg(&file);
        if json {
            command.arg("--json");
        }
        let out = command.output().expect("runs");
        let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
        assert!(out.status.success(), "json {json}: {stderr}");
        let warned = format!("{stdout}{stderr}");
        assert_mentions(&warned, &["the nearest other mode is", "of the drive frequency away"]);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A segment that sets its own outer diameter below [section]'s inner one is named by the key it
/// gave, with the diameter it took from [section] (it was blamed on
/// `path.segment[0].inner_diameter`, a key the file does not have).
#[test]
fn a_segment_diameter_against_the_sections_other_is_named_by_both() {
    let message = error_of("length = 0.45\nelements = 2", "length = 0.45\nelements = 2\nouter_diameter = 0.04");
    assert_mentions(
        &message,
        &["bad.toml", "path.segment[0].outer_diameter", "must be smaller", "[section]'s inner_diameter"],
    );
}
