//! The discretization error estimate of `analyze --accuracy` (Richardson extrapolation from the
//! mesh refined 2 and 4 times) against the error measured on a much finer mesh (16 times), on
//! the fixture, a rolled 3D tube, a tube with free-form nodes and a planar S: within a factor
//! of 3, or both below 1e-6; and the axial model's cost it reports beside the mesh error.

mod common;
use coriolis::analysis::{analyze, Options};
use coriolis::verification::accuracy::accuracy;
use coriolis::{Axial, Tube};

fn check(name: &str, tube: &Tube<f64>) {
    let estimate = accuracy(tube).expect("estimate");
    let options = Options { mode_count: 1 };
    let (coarse, fine) =
        (analyze(tube, &options).expect("coarse"), analyze(&tube.refined(16), &options).expect("fine"));
    assert!(estimate.z_settled, "{name}: z's differences shrink with one sign");
    for (quantity, estimated, actual) in [
        ("omega", estimate.omega_relative_error, common::relative(coarse.omega, fine.omega)),
        ("z", estimate.z_relative_error, common::relative(coarse.sensitivity, fine.sensitivity)),
    ] {
        let agree = (estimated < 1e-6 && actual < 1e-6) || (estimated / actual < 3.0 && actual / estimated < 3.0);
        assert!(
            agree,
            "{name} {quantity}: estimated {estimated:e}, against 16x {actual:e} (order {})",
            estimate.observed_order
        );
        eprintln!(
            "{name} {quantity}: estimated {estimated:.3e}, against 16x {actual:.3e}, order {:.2}",
            estimate.observed_order
        );
    }
}

#[test]
fn the_fixture_u_tube() {
    check("U-tube", &common::fixture());
}

#[test]
fn a_rolled_spatial_tube() {
    check("spatial", &common::spatial_tube());
}

#[test]
fn a_tube_with_moved_and_turned_nodes() {
    let tube =
        coriolis::load_tube(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/shaped_utube.toml")))
            .expect("fixture");
    check("shaped U", &tube);
}

#[test]
fn a_planar_s_tube() {
    use coriolis::geometry::{Segment, SegmentShape};
    let mut tube = common::spatial_tube();
    let section = tube.path.segments[0].section;
    let arc = |angle: f64, roll: f64| Segment {
        shape: SegmentShape::Arc { radius: 0.12, angle: angle.to_radians(), roll: roll.to_radians() },
        elements: 6,
        section,
    };
    tube.path.direction = nalgebra::Vector3::y();
    tube.path.segments = vec![
        Segment { shape: SegmentShape::Straight { length: 0.2 }, elements: 2, section },
        arc(150.0, 0.0),
        arc(150.0, 180.0),
        Segment { shape: SegmentShape::Straight { length: 0.2 }, elements: 2, section },
    ];
    tube.sensors.nodes = [2, 14];
    tube.sensors.direction = nalgebra::Vector3::z();
    check("planar S", &tube);
}

#[test]
fn a_mesh_at_the_input_limit_has_its_estimate() {
    // The fixture's legs and bend refined to 1000 and to 2000 elements (the input's limit): the
    // finest meshes analysed are 4000 and 8000 elements. At order 2 the two estimates of the
    // error differ by 2^2, and both extrapolate to the same limit.
    let estimate_at = |factor: usize| {
        let mut tube = common::fixture();
        for (segment, elements) in tube.path.segments.iter_mut().zip([125, 750, 125]) {
            segment.elements = elements * factor;
        }
        tube.sensors.nodes = [125 * factor, 875 * factor];
        accuracy(&tube).expect("estimate")
    };
    let (coarse, fine) = (estimate_at(1), estimate_at(2));
    for estimate in [&coarse, &fine] {
        assert!((estimate.observed_order - 2.0).abs() < 0.1, "order {}", estimate.observed_order);
    }
    let ratio = coarse.omega_relative_error / fine.omega_relative_error;
    assert!((ratio - 4.0).abs() < 0.4, "omega's error from 1000 to 2000 elements shrinks by {ratio}");
    assert!(common::relative(coarse.omega_extrapolated, fine.omega_extrapolated) < 1e-11);
    assert!(common::relative(coarse.z_extrapolated, fine.z_extrapolated) < 1e-9);
}

#[test]
fn an_estimate_that_cannot_be_made_leaves_the_analysis_and_says_why() {
    // Beyond the input's limit (a tube built in code): the 4x mesh would exceed 8000 elements.
    // The report keeps the analysis and gives the reason (the whole run failed before).
    use coriolis::report::run::{analyze_report, AnalyzeRequest};
    let tube = common::straight_tube(1.0, 2100, nalgebra::Vector3::z());
    let request = AnalyzeRequest { accuracy: true, ..AnalyzeRequest::default() };
    let report = analyze_report(&tube, &request, &mut |_| ()).expect("the analysis holds");
    let error = match &report.accuracy {
        Some(Err(e)) => e.to_string(),
        other => panic!("no estimate expected: {other:?}"),
    };
    assert!(error.contains("8400 elements") && error.contains("8000"), "{error}");
    assert!(report.analysis.omega > 0.0);
    let file = std::path::Path::new("straight.toml");
    let json = report.json(file, &tube);
    assert!(json.get("accuracy").is_none() && json["accuracy_error"] == error.as_str(), "{json}");
    assert!(report.text(file, &tube).contains(&format!("not estimated: {error}")));
}

#[test]
fn analyze_reports_the_estimate_and_warns_about_a_coarse_mesh() {
    let dir = tempfile::tempdir().expect("temp dir");
    // The fixture with 4 elements in its bend: a relative error of omega far above 1e-3.
    let coarse = dir.path().join("coarse.toml");
    let text = common::fixture_text().replacen("elements = 12", "elements = 4", 1).replacen(
        "nodes = [2, 14]",
        "nodes = [2, 6]",
        1,
    );
    std::fs::write(&coarse, text).expect("write");
    let run = |file: &std::path::Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
            .args(["analyze", "--accuracy", "--json"])
            .arg(file)
            .output()
            .expect("runs")
    };
    let out = run(&coarse);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let accuracy = &value["accuracy"];
    for key in [
        "omega_rad_s_extrapolated",
        "sensitivity_rad_s_per_kg_extrapolated",
        "omega_relative_error",
        "z_relative_error",
        "observed_order",
    ] {
        assert!(accuracy[key].is_f64(), "{key} in {accuracy}");
    }
    let error = |key: &str| accuracy[key].as_f64().expect("error");
    let worst = error("omega_relative_error").max(error("z_relative_error"));
    assert!(worst > 1e-3, "a 4-element bend: {accuracy}");
    assert!(String::from_utf8_lossy(&out.stderr).contains("warning"), "{}", String::from_utf8_lossy(&out.stderr));
    // The fixture's mesh is fine enough: no warning.
    let fine = run(std::path::Path::new(common::FIXTURE));
    assert!(!String::from_utf8_lossy(&fine.stderr).contains("warning"), "{}", String::from_utf8_lossy(&fine.stderr));
}

/// A planar Omega on a coarse mesh whose z does not converge monotonically (1x, 2x, 4x:
/// 3.51249e-2, 3.51218e-2, 3.51251e-2; its estimate read 0.63 of the error against the mesh
/// refined 32 times): the estimate says z is not settled, in the report and as a warning.
#[test]
fn a_z_that_converges_unevenly_is_said_to_be_unsettled() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("omega.toml");
    std::fs::write(&file, UNEVEN_OMEGA).expect("write");
    let tube = coriolis::load_tube(&file).expect("valid");
    let estimate = accuracy(&tube).expect("estimate");
    assert!(!estimate.z_settled, "{estimate:?}");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["analyze", "--accuracy"])
        .arg(&file)
        .output()
        .expect("runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("do not shrink with one sign"), "{stdout}");
    assert!(stderr.contains("z's differences between the meshes"), "{stderr}");
}

/// [`a_z_that_converges_unevenly_is_said_to_be_unsettled`]'s tube.
const UNEVEN_OMEGA: &str = r#"
[material]
youngs_modulus = 200e9
shear_modulus = 77e9
density = 7900

[fluid]
density = 998
mass_flow = 0.1

[section]
outer_diameter = 0.012
inner_diameter = 0.010

[path]
start = [0, 0, 0]
direction = [0, 1, 0]
normal = [-1, 0, 0]

[[path.segment]]
kind = "straight"
length = 0.1
elements = 1

[[path.segment]]
kind = "arc"
radius = 0.05
angle = 60
elements = 2

[[path.segment]]
kind = "arc"
radius = 0.07
angle = 300
roll = 180
elements = 10

[[path.segment]]
kind = "arc"
radius = 0.05
angle = 60
roll = 180
elements = 2

[[path.segment]]
kind = "straight"
length = 0.1
elements = 1

[sensors]
nodes = [3, 13]
"#;

/// The estimate tells the model error of the axially rigid reduction apart from the mesh error:
/// nothing on the planar U, whose out-of-plane drive mode does not stretch it, but -2.9e-3 of z
/// on a spatial tube whose drive mode does (which `analyze` warns of); a flexible tube has no
/// such cost.
#[test]
fn the_estimate_reports_the_axial_models_cost_apart_from_the_mesh_error() {
    let u = accuracy(&common::fixture()).expect("estimate");
    let model = u.rigid_over_flexible.expect("a rigid tube").expect("the model error");
    let (omega, z) = (model.omega_relative, model.z_relative);
    assert!(omega.abs() < 1e-12 && z.abs() < 1e-12, "{omega} {z}");
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/two_rolled_arcs.toml");
    let spatial = coriolis::load_tube(std::path::Path::new(file)).expect("fixture");
    let model =
        accuracy(&spatial).expect("estimate").rigid_over_flexible.expect("a rigid tube").expect("the model error");
    let (omega, z) = (model.omega_relative, model.z_relative);
    let flexible = Tube { axial: Axial::Flexible, ..spatial.clone() };
    let (rigid, classical) = (analyze(&spatial, &Options::default()), analyze(&flexible, &Options::default()));
    let (rigid, classical) = (rigid.expect("rigid"), classical.expect("flexible"));
    assert!((omega - (rigid.omega / classical.omega - 1.0)).abs() < 1e-12, "{omega}");
    assert!((z - (rigid.sensitivity / classical.sensitivity - 1.0)).abs() < 1e-12, "{z}");
    assert!(z < -1e-3 && omega.abs() < 1e-4, "{omega} {z}");
    assert_eq!(accuracy(&flexible).expect("estimate").rigid_over_flexible, None);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["analyze", "--accuracy", file])
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("a model error, which refining does not remove"), "{stderr}");
    // A flexible tube has no such cost: the key is absent, and the run succeeds.
    let dir = tempfile::tempdir().expect("temp dir");
    let flexible_file = dir.path().join("flexible.toml");
    let text = std::fs::read_to_string(file).expect("fixture") + "\n[model]\naxial = \"flexible\"\n";
    std::fs::write(&flexible_file, text).expect("write");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["analyze", "--accuracy", "--json"])
        .arg(&flexible_file)
        .output()
        .expect("runs");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert!(value["accuracy"]["z_relative_error"].is_f64() && value["accuracy"].get("rigid_over_flexible").is_none());
}

/// The model error compares the same physical mode: on the U driven in mode 7 (in-plane), the
/// flexible model's mode 7 is out of plane (the in-plane modes, which stretch the tube, come
/// down), and comparing the two by number gave a "model error" of 3.6e-3 in omega and -0.92 in
/// z. The flexible mode matched by its shape is in plane too, and the error is that of its own
/// analysis.
#[test]
fn the_model_error_compares_the_drive_mode_with_the_flexible_mode_of_its_shape() {
    let mut tube = common::fixture();
    tube.drive_mode = 7;
    tube.sensors.nodes = [4, 12];
    tube.sensors.direction = nalgebra::Vector3::new(1.0, 0.0, 1.0).normalize();
    let model = accuracy(&tube).expect("estimate").rigid_over_flexible.expect("a rigid tube").expect("model error");
    assert_ne!(model.flexible_mode, 7);
    assert!(model.shape_match > 0.95, "{}", model.shape_match);
    let listed = Options { mode_count: 10 };
    let rigid = analyze(&tube, &listed).expect("rigid");
    let flexible = Tube { axial: Axial::Flexible, drive_mode: model.flexible_mode, ..tube.clone() };
    let flexible = analyze(&flexible, &listed).expect("flexible");
    assert_eq!(rigid.modes[6].kind, flexible.modes[model.flexible_mode - 1].kind);
    assert!((model.omega_relative - (rigid.omega / flexible.omega - 1.0)).abs() < 1e-12);
    assert!((model.z_relative - (rigid.sensitivity / flexible.sensitivity - 1.0)).abs() < 1e-12);
}

/// The in-plane drive mode of a U whose sensors see only in-plane motion (mode 2, sensors along
/// the legs' x): the flexible model's modes were listed driven in mode 1, which leaves the
/// sensors at rest, and the model error was "not known" for every such tube. The listing now
/// drives the lowest mode that moves the sensors.
#[test]
fn the_model_error_of_a_drive_mode_whose_sensors_mode_1_leaves_at_rest() {
    let mut tube = common::fixture();
    tube.drive_mode = 2;
    tube.sensors.direction = nalgebra::Vector3::x();
    let model = accuracy(&tube).expect("estimate").rigid_over_flexible.expect("a rigid tube").expect("model error");
    let flexible = Tube { axial: Axial::Flexible, drive_mode: model.flexible_mode, ..tube.clone() };
    let (rigid, flexible) = (analyze(&tube, &Options::default()), analyze(&flexible, &Options::default()));
    let (rigid, flexible) = (rigid.expect("rigid"), flexible.expect("flexible"));
    assert!((model.omega_relative - (rigid.omega / flexible.omega - 1.0)).abs() < 1e-12);
    // The in-plane mode, stiffened by the rigid elements (README: about 1 %).
    assert!(model.omega_relative > 5e-3, "{}", model.omega_relative);
}
