//! The three-way derivative check (hand-derived, dual numbers, finite differences) on the
//! paper's U-tube: every parameter passes, in both axial models, through the library and through
//! `coriolis gradcheck`.

mod common;
use coriolis::design::Criterion;
use coriolis::sensitivity::Parameter;
use coriolis::verification::check::{gradient_check, listed_modes};
use coriolis::{Axial, Tube};
use nalgebra::Vector3;
use std::process::Command;

#[test]
fn every_parameter_of_the_utube_passes() {
    for axial in [Axial::Rigid, Axial::Flexible] {
        let tube = Tube { axial, ..common::fixture() };
        let parameters = Parameter::all(&tube);
        assert_eq!(parameters.len(), 2 + 3 * 2 + 1 + 3 + 1 + 15 * 6, "the fixture's parameter list");
        let criteria = Criterion::all(listed_modes(&tube));
        let check = gradient_check(&tube, &parameters, &criteria, &mut |_| ()).expect("check runs");
        // The U has every criterion (it is curved and its legs come back towards each other) but
        // the wall stress: its file states no design pressure.
        assert_eq!(check.skipped, ["wall_stress"], "skipped");
        assert_eq!(check.rows.len(), (criteria.len() - 1) * parameters.len());
        for row in &check.rows {
            let (p, q) = (&row.parameter, &row.quantity);
            assert!(row.pass, "{axial:?} {p} {q}: hand {} dual {} fd {}", row.hand, row.dual, row.fd);
            assert!(!row.imprecise, "{axial:?} {p} {q}: hand-derived rounding {:e} of {}", row.hand_rounding, row.dual);
        }
    }
}

/// Free-form nodes ([[shape.node]]) at nonzero offsets and rotations: node parameters mean
/// their components, and a rotation component's rate goes through the rotation vector's
/// Jacobian (the dual numbers differentiate the rotation vector's formula itself, and the
/// differences the analysis).
#[test]
fn every_parameter_of_a_tube_with_moved_and_turned_nodes_passes() {
    let shaped =
        coriolis::load_tube(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/shaped_utube.toml")))
            .expect("fixture loads");
    assert!(
        shaped.path.node_shapes.iter().any(|n| n.rotation.iter().all(|r| *r != 0.0)),
        "a node turned about all axes"
    );
    for axial in [Axial::Rigid, Axial::Flexible] {
        let tube = Tube { axial, ..shaped.clone() };
        let parameters = Parameter::all(&tube);
        let criteria = Criterion::all(listed_modes(&tube));
        let check = gradient_check(&tube, &parameters, &criteria, &mut |_| ()).expect("check runs");
        // Its file states a design pressure: the wall stress is checked too.
        assert!(check.skipped.is_empty(), "skipped {:?}", check.skipped);
        assert!(check.rows.iter().any(|r| r.quantity == "wall_stress" && r.hand != 0.0));
        for row in &check.rows {
            let (p, q) = (&row.parameter, &row.quantity);
            assert!(row.pass, "{axial:?} {p} {q}: hand {} dual {} fd {}", row.hand, row.dual, row.fd);
        }
    }
}

/// A plain spatial tube whose first arc's roll turns the rest of the tube rigidly about the
/// inlet leg: every exact derivative along it is zero, and the hand-derived rate of the sixth
/// mode once carried the shape error of a subspace iteration converged only relative to the
/// lowest mode (a false FAIL, hand -4.7e-7 rad/s against dual -2.2e-10). Each mode's shape now
/// converges relative to its own eigenvalue.
#[test]
fn every_segment_parameter_of_a_spatial_tube_passes() {
    let tube = coriolis::load_tube(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/fixtures/stainless_spatial.toml"
    )))
    .expect("fixture loads");
    let parameters: Vec<Parameter> =
        Parameter::all(&tube).into_iter().filter(|p| !p.name().starts_with("node.")).collect();
    assert!(parameters.iter().any(|p| p.name() == "segment.1.roll"));
    let criteria = Criterion::all(listed_modes(&tube));
    let check = gradient_check(&tube, &parameters, &criteria, &mut |_| ()).expect("check runs");
    assert_eq!(check.rows.len() + check.skipped.len() * parameters.len(), criteria.len() * parameters.len());
    for row in &check.rows {
        assert!(row.pass, "{} {}: hand {} dual {} fd {}", row.parameter, row.quantity, row.hand, row.dual, row.fd);
    }
    let rigid = check.rows.iter().find(|r| r.parameter == "segment.1.roll" && r.quantity == "mode.6.omega");
    assert!(rigid.is_some_and(|r| r.hand.abs() < 1e-7), "{rigid:?}");
}

#[test]
fn section_4_2_derivatives_have_the_expected_signs() {
    // A thicker wall (outer diameter up, inner fixed) stiffens more than it adds mass; the apex
    // moved up (node 8 along y) lengthens the U and lowers omega.
    let tube = common::fixture();
    let names = ["outer_diameter", "node.8.y"].map(|n| Parameter::parse(n, &tube).expect("name"));
    let check = gradient_check(&tube, &names, &[Criterion::Omega, Criterion::Sensitivity], &mut |_| ()).expect("check");
    let value = |p: &str, q: &str| check.rows.iter().find(|r| r.parameter == p && r.quantity == q).map(|r| r.dual);
    assert!(value("outer_diameter", "omega").is_some_and(|d| d > 0.0));
    assert!(value("outer_diameter", "z").is_some_and(|d| d < 0.0));
    assert!(value("node.8.y", "omega").is_some_and(|d| d < 0.0));
}

#[test]
fn repeated_drive_frequency_is_reported_not_differentiated() {
    let tube = common::straight_tube(1.2, 16, Vector3::z());
    let parameters = [Parameter::parse("outer_diameter", &tube).expect("name")];
    assert!(matches!(
        gradient_check(&tube, &parameters, &[Criterion::Omega], &mut |_| ()),
        Err(coriolis::AnalysisError::RepeatedDriveFrequency)
    ));
}

/// `analyze --gradients` on a straight tube names the gradients as what cannot be had, not the
/// analysis, which holds without them.
#[test]
fn a_straight_tube_refuses_its_gradients_but_not_its_analysis() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    let file = dir.path().join("straight.toml");
    let text = coriolis::input::tube_file_text(&common::straight_tube(1.2, 16, Vector3::z()));
    std::fs::write(&file, text).expect("written");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_coriolis")).arg("analyze").arg(&file).args(extra).output().expect("runs")
    };
    assert!(run(&[]).status.success());
    let with_gradients = run(&["--gradients"]);
    let stderr = String::from_utf8_lossy(&with_gradients.stderr);
    assert_eq!(with_gradients.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--gradients: the drive frequency is repeated"), "{stderr}");
    assert!(stderr.contains("without --gradients") && !stderr.contains("analysis failed"), "{stderr}");
}

#[test]
fn unknown_parameters_are_named_in_the_error() {
    let tube = common::fixture();
    for (name, expected) in [
        ("node.0.x", "not a free node"),
        ("node.16.y", "not a free node"),
        ("node.5.w", "unknown parameter"),
        ("segment.1.length", "is an arc"),
        ("segment.0.radius", "is straight"),
        ("segment.9.radius", "does not exist"),
        ("diameter", "unknown parameter"),
    ] {
        let error = Parameter::parse(name, &tube).expect_err(name).to_string();
        assert!(error.contains(name) && error.contains(expected), "{name}: {error}");
    }
}

#[test]
fn gradcheck_command_reports_json_and_exit_status() {
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args([
            "gradcheck",
            common::FIXTURE,
            "--params",
            "outer_diameter,node.8.y,segment.1.angle",
            "--criteria",
            "omega,z,pressure_drop",
            "--json",
        ])
        .output()
        .expect("runs");
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(json["all_pass"], true);
    let rows = json["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 9);
    for key in ["parameter", "quantity", "hand", "dual", "fd", "fd_step", "rel_hand_dual", "rel_hand_fd", "pass"] {
        assert!(rows.iter().all(|r| r.get(key).is_some()), "key {key}");
    }
    let bad = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["gradcheck", common::FIXTURE, "--params", "node.99.x"])
        .output()
        .expect("runs");
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("node.99.x"));
}

/// `analyze --gradients --json` reports, for every parameter, the hand-derived derivative of
/// every criterion; each must agree with the independent dual-number value of `gradcheck`
/// (this checks that the table is wired to the right parameter and criterion).
#[test]
fn analyze_gradients_match_the_dual_numbers_of_gradcheck() {
    let params = "outer_diameter,node.8.y,segment.1.angle,node.14.x";
    let analyze = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["analyze", common::FIXTURE, "--gradients", "--json"])
        .output()
        .expect("runs");
    assert!(analyze.status.success(), "stderr: {}", String::from_utf8_lossy(&analyze.stderr));
    let report: serde_json::Value = serde_json::from_slice(&analyze.stdout).expect("JSON");
    let gradients = report["gradients"].as_array().expect("gradients");
    let parameter_count = coriolis::sensitivity::Parameter::all(&common::fixture()).len();
    assert_eq!(gradients.len(), parameter_count);
    // The rates of exactly the criteria the tube has: none of `wall_stress` (no design
    // pressure), which once came as 0.0, indistinguishable from a true zero.
    let names = |object: &serde_json::Value| -> Vec<String> {
        object.as_object().expect("an object").keys().cloned().collect()
    };
    let listed = names(&report["criteria"]["by_name"]);
    assert!(!listed.iter().any(|name| name == "wall_stress"), "the U has no design pressure");
    for entry in gradients {
        assert_eq!(names(&entry["derivatives"]), listed, "{}", entry["parameter"]);
    }
    let check = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["gradcheck", common::FIXTURE, "--params", params, "--json"])
        .output()
        .expect("runs");
    let check: serde_json::Value = serde_json::from_slice(&check.stdout).expect("JSON");
    let rows = check["rows"].as_array().expect("rows");
    assert!(rows.len() > 4 * 20, "every criterion of four parameters, got {}", rows.len());
    let dual = |row: &serde_json::Value| row["dual"].as_f64().expect("dual");
    for row in rows {
        let (parameter, quantity) = (row["parameter"].as_str().expect("name"), row["quantity"].as_str().expect("name"));
        let entry = gradients.iter().find(|g| g["parameter"] == parameter).expect("parameter listed");
        let hand = entry["derivatives"][quantity].as_f64().unwrap_or_else(|| panic!("{parameter}: {quantity} missing"));
        // Each derivative's unit: the criterion's per the parameter's, as gradcheck names them.
        let unit = format!("{}/{}", row["quantity_unit"].as_str().expect("unit"), row["unit"].as_str().expect("unit"));
        assert_eq!(entry["derivative_units"][quantity], unit, "{parameter} {quantity}");
        // Relative 1e-5, or 1e-12 of the criterion's largest rate over the four parameters: a
        // rate that vanishes by symmetry is the rounding of its terms (~1e-34 for most; 1e-12
        // for sensor_balance, the difference of the two sensors' equal relative rates of ~80 /m
        // on this symmetric U), and 1e-20 for a criterion without any rate here; an angle that
        // is 0 by geometry (the chord skew of the U's elements) carries the rounding of positions,
        // 1e-16 rad, and its rates 1e-14 per unit (1e-12 of a radian here).
        // The balance's rate is the difference of the two sensors' relative amplitude rates,
        // whose rounding (each sensor's adjoint field has its own closure, in least squares:
        // 1.5e-14 of 80 /m along the diameter) it keeps: 1e-13 of one sensor's relative rate.
        let largest = rows.iter().filter(|r| r["quantity"] == quantity).map(|r| dual(r).abs()).fold(0.0, f64::max);
        let angle = if row["quantity_unit"] == "rad" { 1e-12 } else { 0.0 };
        let balance = if quantity == "sensor_balance" {
            let amplitude = report["criteria"]["by_name"]["sensor_amplitude"].as_f64().expect("amplitude");
            1e-13 * (entry["derivatives"]["sensor_amplitude"].as_f64().expect("rate") / amplitude).abs()
        } else {
            0.0
        };
        let dual = dual(row);
        assert!(
            (hand - dual).abs() <= 1e-5 * dual.abs() + 1e-12 * largest + 1e-20 + angle + balance,
            "{parameter} {quantity}: analyze {hand}, dual {dual}"
        );
    }
}

/// Fine meshes on the chain: the hand-derived gradient of a 1024- and a 2000-element U agrees
/// with central differences of the fast analysis and with the dual numbers, for a node, a
/// segment and a section parameter (the dense path ran out of memory at 800 elements). The dual
/// numbers once gave a false FAIL for the segment parameter here: a segment parameter moves
/// every node downstream, and its rate of `K v` has entries 1e7 times those of `K v` itself
/// (5e14 against 6e7 at 512 elements), so the ulp by which num-dual's value parts differ from
/// the f64 analysis reached `v^H dA v` (3e-7 relative). The dual path now refines the pair on
/// its own value parts (`sensitivity::dual`).
#[test]
fn fine_meshes_pass_on_the_chain() {
    for (factor, node) in [(64, 300), (125, 1000)] {
        let tube = common::refined_utube(factor);
        let elements: usize = tube.path.segments.iter().map(|s| s.elements).sum();
        let names = [format!("node.{node}.y"), "segment.1.radius".to_string(), "outer_diameter".to_string()];
        let parameters: Vec<Parameter> = names.iter().map(|n| Parameter::parse(n, &tube).expect("name")).collect();
        let criteria = [Criterion::Omega, Criterion::Sensitivity, Criterion::ModeOmega(1)];
        let check = gradient_check(&tube, &parameters, &criteria, &mut |_| ()).expect("check runs");
        assert_eq!(check.rows.len(), 9, "{elements} elements");
        for row in &check.rows {
            let what = format!(
                "{elements}: {} {}: hand {} dual {} fd {}",
                row.parameter, row.quantity, row.hand, row.dual, row.fd
            );
            assert!(row.pass, "{what}");
        }
    }
}

/// The differences' step follows the scale on which the shape changes, so that neither rounding
/// nor truncation fails a right derivative: on a 256-element U (rounding of 1e-12 relative) a
/// node position's differences were 1e-4 off at a step of 1e-4 of an element, and the roll of
/// an arc of the planar tube has rates of pure rounding; on a 9 m tube with a 5 mm wall, a step
/// relative to the diameter crossed the wall.
#[test]
fn differences_follow_the_scale_of_the_shape() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/freeform_utube_256.toml");
    let fine = coriolis::load_tube(std::path::Path::new(file)).expect("fixture loads");
    let mut thin = common::fixture();
    for segment in &mut thin.path.segments {
        segment.section = coriolis::geometry::Section { outer_diameter: 9.0, inner_diameter: 8.99 };
    }
    for (tube, names) in [
        (&fine, &["node.174.y", "node.100.x", "segment.1.roll"][..]),
        (&thin, &["outer_diameter", "inner_diameter"][..]),
    ] {
        let parameters: Vec<Parameter> = names.iter().map(|n| Parameter::parse(n, tube).expect("name")).collect();
        let check = gradient_check(tube, &parameters, &Criterion::all(listed_modes(tube)), &mut |_| ()).expect("check");
        for row in &check.rows {
            let (p, q) = (&row.parameter, &row.quantity);
            assert!(row.pass, "{p} {q}: hand {} dual {} fd {} (step {})", row.hand, row.dual, row.fd, row.fd_step);
        }
    }
}

/// A listed mode 0.02 % below one beyond the list (modes 6 and 7 of this random tube, 3039.98
/// and 3040.56 rad/s) changes over a far shorter scale than a node's difference step: the check
/// differences the row again at smaller steps and passes (hand and dual agree to 5e-9; at the
/// step of 1e-4 m the differences were 11 % off).
#[test]
fn a_mode_close_to_one_beyond_the_list_is_differenced_at_a_smaller_step() {
    let tube = coriolis::parse_tube(NEAR_CROSSING, "near crossing").expect("valid");
    let parameter = coriolis::sensitivity::Parameter::parse("node.1.z", &tube).expect("name");
    let criterion = coriolis::design::Criterion::parse("mode.6.omega", 6).expect("name");
    let check =
        coriolis::verification::check::gradient_check(&tube, &[parameter], &[criterion], &mut |_| ()).expect("check");
    let row = &check.rows[0];
    assert!(row.pass, "{row:?}");
    let default = coriolis::sensitivity::finite_difference::step(&parameter, &tube);
    assert!(row.fd_step < 0.1 * default, "step {:e} against {default:e}", row.fd_step);
}

/// The tube of [`a_mode_close_to_one_beyond_the_list_is_differenced_at_a_smaller_step`].
const NEAR_CROSSING: &str = r#"# random tube seed 2014, 10 elements, titanium, mercury
[material]
youngs_modulus = 110000000000.0
shear_modulus = 41000000000.0
density = 4500.0

[fluid]
density = 13500.0
viscosity = 0.0015
mass_flow = 0.002597

[section]
outer_diameter = 0.0143323
inner_diameter = 0.0124168

[path]
start = [0.275905729875, 0.891901820567, 0.023746326844]
direction = [-0.518411770425, -0.664514308446, -0.538209968465]
normal = [-0.833264337954, 0.533973063703, 0.143329377075]

[[path.segment]]
kind = "straight"
length = 0.292087
elements = 3
outer_diameter = 0.0140386

[[path.segment]]
kind = "arc"
radius = 0.1913
angle = 77.4659
roll = 53.5338
elements = 6

[[path.segment]]
kind = "straight"
length = 0.12197
elements = 1
inner_diameter = 0.012325

[sensors]
nodes = [3, 6]
direction = [-0.708705638199, 0.315253659453, 0.631150892091]

[model]
axial = "flexible"

[[shape.node]]
index = 8
offset = [-0.002368313724, -0.002601058299, -0.004160995242]
rotation = [-0.063198558447, 0.009173294161, 0.070407719704]
"#;

/// A steel tube (20/18 mm, water at 0.01 kg/s) of 1 m bent into one arc of `degrees` in 16
/// elements, sensors at nodes 4 and 12 measuring across the arc's plane, in the `axial` model.
fn metre_arc(degrees: f64, axial: &str) -> Tube<f64> {
    let text = format!(
        "[material]\nyoungs_modulus = 200e9\nshear_modulus = 76.923076923e9\ndensity = 7850.0\n\
         [fluid]\ndensity = 1000.0\nmass_flow = 0.01\n\
         [section]\nouter_diameter = 0.02\ninner_diameter = 0.018\n\
         [path]\nstart = [1.0, 2.0, 3.0]\ndirection = [0.0, 0.0, 1.0]\nnormal = [1.0, 0.0, 0.0]\n\
         [[path.segment]]\nkind = \"arc\"\nradius = {}\nangle = {degrees}\nelements = 16\n\
         [sensors]\nnodes = [4, 12]\ndirection = [0.0, 1.0, 0.0]\n[model]\naxial = \"{axial}\"\n",
        1.0 / degrees.to_radians()
    );
    coriolis::parse_tube(&text, "metre arc").expect("valid")
}

/// A 1 m tube bent by 2 degrees (radius 28.6 m): the arc's nodes are rebuilt from its radius,
/// so a roll or a node turn moves the bend radius `l^0 / angle` by 1e-12 m of rounding, which
/// at the difference step of 1e-3 rad reads as rates of 1e-9 m/rad where the exact rate is 0;
/// the rounding of the differences' own samples (their fourth difference) is now the measure,
/// and every row passes (7 failed).
#[test]
fn a_gently_curved_tube_passes() {
    let tube = metre_arc(2.0, "rigid");
    let parameters = Parameter::all(&tube);
    let check = gradient_check(&tube, &parameters, &Criterion::all(listed_modes(&tube)), &mut |_| ()).expect("check");
    for row in &check.rows {
        let (p, q) = (&row.parameter, &row.quantity);
        assert!(row.pass, "{p} {q}: hand {} dual {} fd {} (step {})", row.hand, row.dual, row.fd, row.fd_step);
    }
}

/// The check keeps its teeth where the differences resolve nothing: on a 1 m tube bent by
/// 0.06 degrees (radius 955 m, the axial model), the two bending modes 3 and 4 change places
/// within the difference step of a node's axial offset, so each difference is the other mode's
/// rate. The hand-derived and dual rates agree, yet the row stays a FAIL: the samples' rounding
/// is not rounding there (their fourth difference is the swap itself).
#[test]
fn modes_that_change_places_within_the_step_stay_unconfirmed() {
    let tube = metre_arc(0.06, "flexible");
    let parameter = Parameter::parse("node.1.x", &tube).expect("name");
    let criteria = [3, 4].map(|j| Criterion::parse(&format!("mode.{j}.omega"), 6).expect("name"));
    let check = gradient_check(&tube, &[parameter], &criteria, &mut |_| ()).expect("check");
    let [three, four] = [&check.rows[0], &check.rows[1]];
    for row in [three, four] {
        assert!(row.rel_hand_dual <= 1e-7 && !row.pass, "{row:?}");
    }
    // Each difference is the other mode's exact rate.
    assert!((three.fd - four.hand).abs() < 1e-6 * four.hand.abs(), "{three:?} {four:?}");
    // The report says what such rows mean.
    let text = coriolis::report::gradcheck_text(std::path::Path::new("arc.toml"), &check);
    assert!(
        text.contains(
            "note: 2 failed row(s) (first: node.1.x mode.3.omega) have hand-derived and dual rates that agree"
        ),
        "{text}"
    );
}

/// A rate that is 0 by symmetry passes on a high mode: on this optimized planar U, moving node 6
/// out of the plane cannot change the sixth mode's frequency (45195 rad/s) to first order, yet
/// the differences read 1.2e-5 rad/s per m and the row failed, because the analysis stopped
/// Lanczos at a residual relative to the lowest mode, leaving that frequency off by the square of
/// its shape's error (1.1e-9 rad/s between the design's two mirror images). The differences now
/// take the modes converged to their shapes (`analyze_mesh_converged`).
#[test]
fn a_rate_zero_by_symmetry_passes_on_a_high_mode() {
    use coriolis::analysis::{analyze_mesh, analyze_mesh_converged, Analysis, AnalysisError, Options};
    use coriolis::geometry::path::Mesh;
    let tube = coriolis::parse_tube(OPTIMIZED_PLANAR_U, "optimized_u.toml").expect("valid");
    let parameter = Parameter::parse("node.6.z", &tube).expect("name");
    let options = Options::default();
    type Analyze = fn(&Tube<f64>, Mesh<f64>, &Options) -> Result<Analysis, AnalysisError>;
    let sixth = |analyze: Analyze, delta: f64| -> f64 {
        analyze(&tube, parameter.shaped_mesh(&tube, delta), &options).expect("analysis").modes[5].omega
    };
    let h = 5.1435e-5;
    let apart = |analyze: Analyze| (sixth(analyze, h) - sixth(analyze, -h)).abs() / sixth(analyze, 0.0);
    assert!(apart(analyze_mesh) > 1e-14, "the mirror images part as the cause says: {:e}", apart(analyze_mesh));
    assert!(apart(analyze_mesh_converged) < 2e-15, "converged: {:e}", apart(analyze_mesh_converged));
    let check = gradient_check(&tube, &[parameter], &[Criterion::ModeOmega(5)], &mut |_| ()).expect("check runs");
    let row = &check.rows[0];
    assert!(row.pass, "{row:?}");
}

/// [`a_rate_zero_by_symmetry_passes_on_a_high_mode`]'s tube: the output of an optimization of a
/// planar U's node offsets for the pressure drop.
const OPTIMIZED_PLANAR_U: &str = r#"
[material]
youngs_modulus = 208000000000.0
shear_modulus = 80000000000.0
density = 8027.0

[fluid]
density = 1000.0
profile_factor = 1.0
mass_flow = 0.05
viscosity = 0.001
design_pressure = 0.0
bend_losses = true

[section]
outer_diameter = 0.0254
inner_diameter = 0.02349999999999447

[path]
start = [0.0, 0.0, 0.0]
direction = [0.0, 1.0, 0.0]
normal = [1.0, 0.0, 0.0]

[[path.segment]]
kind = "straight"
length = 0.3
elements = 2
outer_diameter = 0.0254
inner_diameter = 0.02349999999999447

[[path.segment]]
kind = "arc"
radius = 0.10000001658895659
angle = 180.0
roll = 0.0
elements = 6
outer_diameter = 0.0254
inner_diameter = 0.02349999999999447

[[path.segment]]
kind = "straight"
length = 0.3
elements = 2
outer_diameter = 0.0254
inner_diameter = 0.02349999999999447

[[shape.node]]
index = 1
offset = [0.0, -0.13958357652005848, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 2
offset = [0.0, -0.2889185279311212, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 3
offset = [0.0, -0.2834027487279854, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 4
offset = [0.0, -0.2838052246297128, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 5
offset = [0.0, -0.28513633141301525, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 6
offset = [0.0, -0.28380522462807084, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 7
offset = [0.0, -0.28343380747678054, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 8
offset = [0.0, -0.2889495866162349, 0.0]
rotation = [0.0, 0.0, 0.0]

[[shape.node]]
index = 9
offset = [0.0, -0.13896724173045344, 0.0]
rotation = [0.0, 0.0, 0.0]

[sensors]
nodes = [2, 8]
direction = [-0.0, -0.0, 1.0]

[drive]
mode = 1

[model]
axial = "rigid"
"#;

/// `gradcheck` says of the nominal design what `analyze` says (a kink in an element's cubic
/// centreline here, the U's arc node 5 moved 15 mm across its 39 mm elements); it named only the
/// sensors' warnings.
#[test]
fn gradcheck_warns_of_the_design_as_analyze_does() {
    let text = std::fs::read_to_string(common::FIXTURE).expect("fixture")
        + "\n[[shape.node]]\nindex = 5\noffset = [0.015, 0.0, 0.0]\n";
    let file = std::env::temp_dir().join(format!("coriolis-kinked-{}.toml", std::process::id()));
    std::fs::write(&file, text).expect("tube file");
    let run = |command: &str, more: &[&str]| {
        let out =
            Command::new(env!("CARGO_BIN_EXE_coriolis")).arg(command).arg(&file).args(more).output().expect("runs");
        String::from_utf8_lossy(&out.stderr).into_owned() + &String::from_utf8_lossy(&out.stdout)
    };
    let analyze = run("analyze", &[]);
    let check = run("gradcheck", &["--params", "outer_diameter", "--criteria", "omega", "--quiet"]);
    std::fs::remove_file(&file).expect("clean up");
    let kink = "cubic centreline (eq. 9) of element";
    assert!(analyze.contains(kink), "{analyze}");
    assert!(check.contains(&format!("warning: {}: the {kink}", file.display())), "{check}");
}

/// A chord skew of rounding passes on a fine planar U: the skew of a circular arc is 0, its
/// chords carry the rounding of its nodes' positions over the element length (1.3e-13 rad at 512
/// elements of a 1.3 m U, where the floor of 4 machine epsilons of a radian is 9e-16), and the
/// differences by the bend radius read that rounding as a rate of 1.1e-10 rad/m: the row failed
/// with both exact rates at 2e-13. The skew's rounding scale is now the tube's size over its
/// shortest element.
#[test]
fn a_chord_skew_of_rounding_passes_on_a_fine_planar_tube() {
    let text = common::fixture_text()
        .replacen("elements = 2\n", "elements = 76\n", 1)
        .replacen("radius = 0.15", "radius = 0.3", 1)
        .replacen("elements = 12", "elements = 360", 1)
        .replacen("length = 0.45", "length = 0.2", 2)
        .replacen("elements = 2\n", "elements = 76\n", 1)
        .replacen("nodes = [2, 14]", "nodes = [76, 436]", 1);
    let tube = coriolis::parse_tube(&text, "wide_u_512.toml").expect("valid");
    assert_eq!(tube.path.mesh().nodes.len(), 513, "the tube of the audit");
    let parameter = Parameter::parse("segment.1.radius", &tube).expect("name");
    let check = gradient_check(&tube, &[parameter], &[Criterion::ElementSkew], &mut |_| ()).expect("check runs");
    let row = &check.rows[0];
    assert!(check.nominal[0].value.abs() < 1e-11, "the skew is rounding: {:?}", check.nominal[0]);
    assert!(row.pass, "{row:?}");
}

/// The differences by an arc's angle step a thousandth of the angle where it is below 1 rad: a
/// nearly straight tube's arc of 0.01 degrees (1.7e-4 rad) was stepped by 1e-3 rad, through
/// zero, and its bend radius and chord skew failed against the exact rates (by 6 times).
#[test]
fn a_tiny_arc_angle_is_differenced_on_its_own_scale() {
    let tube = common::nearly_straight_spatial(4, 0.1, "rigid");
    let parameter = Parameter::parse("segment.1.angle", &tube).expect("name");
    let criteria = [Criterion::BendRadius, Criterion::ElementSkew, Criterion::Omega];
    let check = gradient_check(&tube, &[parameter], &criteria, &mut |_| ()).expect("check runs");
    assert!(check.rows[0].fd_step < 1e-6, "the step is the angle's: {}", check.rows[0].fd_step);
    for row in &check.rows {
        assert!(row.pass, "{row:?}");
    }
}

/// The hand-derived rates take the closures from the balance on a short chain too when a mode
/// lies close to the drive mode: on a nearly straight spatial tube of 20 elements whose two planes
/// are 1.4e-6 apart, the chain's sum put z's rate by the first leg's length 1.5e-5 off the dual
/// numbers and the differences (which agree to 2e-10), and the row passed only within the floor
/// of the rate's scatter; with the balance the three agree to 1e-8.
#[test]
fn a_close_partner_mode_takes_the_closures_from_the_balance_on_a_short_chain() {
    let tube = common::nearly_straight_spatial(4, 1e-3, "flexible");
    let parameter = Parameter::parse("segment.0.length", &tube).expect("name");
    let check = gradient_check(&tube, &[parameter], &[Criterion::Sensitivity], &mut |_| ()).expect("check runs");
    let row = &check.rows[0];
    let relative = |a: f64, b: f64| (a - b).abs() / b.abs();
    assert!(relative(row.dual, row.fd) < 1e-8, "the dual numbers and the differences agree: {row:?}");
    assert!(relative(row.hand, row.fd) < 1e-7, "hand {} against the differences {}", row.hand, row.fd);
    assert!(row.pass, "{row:?}");
}
