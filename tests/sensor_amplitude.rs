//! A sensor near a node of the drive mode: its phase per unit flow (eq. 18), and with it `z`,
//! grows without bound while its signal vanishes. The sensors' amplitudes at unit modal mass
//! (`sensor_amplitude`, `sensor_balance`) against Euler-Bernoulli's mode shape, the warning of
//! `analyze`, and an optimization that runs a sensor into a node unless its amplitude is bounded.

mod common;
use coriolis::design::criteria::criteria;
use coriolis::design::Criterion;
use coriolis::{analyze, Options};
use nalgebra::Vector3;
use std::process::Command;

/// The first clamped-clamped Euler-Bernoulli mode, `cosh bx - cos bx - s (sinh bx - sin bx)`
/// with `b L = 4.7300407`, at `x / L`.
fn euler_bernoulli_mode(x: f64) -> f64 {
    let beta: f64 = 4.730_040_744_862_704;
    let sigma = (beta.cosh() - beta.cos()) / (beta.sinh() - beta.sin());
    let bx = beta * x;
    bx.cosh() - bx.cos() - sigma * (bx.sinh() - bx.sin())
}

/// The sensors' amplitudes at unit modal mass are the mode shape `phi(x) / sqrt(m int phi^2)`
/// of a straight clamped-clamped tube, near the clamp (node 2 of 64) and at the middle.
#[test]
fn amplitudes_at_unit_modal_mass_are_euler_bernoulli() {
    let (length, elements) = (1.2, 64);
    let mut tube = common::straight_tube(length, elements, Vector3::z());
    tube.sensors.nodes = [2, elements / 2];
    let (material, fluid, section) = common::steel_and_water();
    let p = section.properties();
    let mass_per_length = material.density * p.area + fluid.density * p.fluid_area;
    // int_0^L phi^2 dx by Simpson's rule on 2000 intervals.
    let steps = 2000;
    let weight = |i: usize| {
        if i == 0 || i == steps {
            1.0
        } else if i % 2 == 1 {
            4.0
        } else {
            2.0
        }
    };
    let integral: f64 =
        (0..=steps).map(|i| weight(i) * euler_bernoulli_mode(i as f64 / steps as f64).powi(2)).sum::<f64>() * length
            / (3.0 * steps as f64);
    let expected = tube
        .sensors
        .nodes
        .map(|node| euler_bernoulli_mode(node as f64 / elements as f64).abs() / (mass_per_length * integral).sqrt());
    let a = analyze(&tube, &Options::default()).expect("analysis");
    for (got, want) in a.sensor_amplitudes.iter().zip(expected) {
        assert!(common::relative(*got, want) < 1e-3, "amplitude {got} vs Euler-Bernoulli {want} m/sqrt(kg)");
    }
    let c = criteria(&tube, &a, tube.fluid.mass_flow);
    assert!(common::relative(c.value(Criterion::SensorAmplitude), expected[0]) < 1e-3);
    assert!(common::relative(c.value(Criterion::SensorBalance), expected[0] / expected[1]) < 1e-3);
}

/// `analyze` warns about a sensor next to a clamp (node 2 of 64, 1.3 % of the middle's motion),
/// naming it, and not about sensors at the quarter points.
#[test]
fn a_sensor_near_a_node_of_the_drive_mode_is_warned_about() {
    let mut tube = common::straight_tube(1.2, 64, Vector3::z());
    let warnings = |tube: &coriolis::Tube<f64>| {
        let a = analyze(tube, &Options::default()).expect("analysis");
        criteria(tube, &a, tube.fluid.mass_flow).warnings()
    };
    // The straight tube's repeated drive frequency is warned of; nothing about the sensors.
    let quarter = warnings(&tube);
    assert!(quarter.iter().all(|w| w.starts_with("the drive frequency is repeated")), "quarter points: {quarter:?}");
    tube.sensors.nodes = [2, 32];
    let near = warnings(&tube);
    assert!(
        near.iter().any(|w| w.contains("sensor node 2 moves") && w.contains("sensor_amplitude")),
        "sensor next to the clamp: {near:?}"
    );
    assert!(near.iter().all(|w| !w.contains("sensors.direction")), "{near:?}");
    // Sensors at the quarter points measuring nearly along the tube (x): the mode moves them
    // across their direction, not at a node, and z is finite (the direction's fault, said so).
    tube.sensors = common::straight_tube(1.2, 64, Vector3::new(1.0, 0.0, 0.01)).sensors;
    let along = warnings(&tube);
    assert!(
        along.iter().any(|w| w.contains("sensor node") && w.contains("check sensors.direction")),
        "direction along the tube: {along:?}"
    );
    assert!(along.iter().all(|w| !w.contains("near a node")), "{along:?}");
}

/// `optimize --json` on `fixtures/optimize_rolled_omega.toml` (maximize z on
/// `fixtures/rolled_omega.toml` by free node offsets along the sensor direction), with the
/// constraint `extra` added if given; returns the report.
fn maximize_z(dir: &std::path::Path, name: &str, extra: Option<&str>) -> serde_json::Value {
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures");
    let text = std::fs::read_to_string(format!("{fixtures}/optimize_rolled_omega.toml")).expect("problem fixture");
    let text = text.replace("tube = \"rolled_omega.toml\"", &format!("tube = \"{fixtures}/rolled_omega.toml\""));
    let text = match extra {
        Some(constraint) => text.replace("constraints = [", &format!("constraints = [\n  \"{constraint}\",")),
        None => text,
    };
    let problem = dir.join(name);
    std::fs::write(&problem, text).expect("problem written");
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["optimize", "--quiet", "--json"])
        .arg(&problem)
        .output()
        .expect("runs");
    assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON report")
}

/// Without a bound, maximizing z drives the weaker sensor into a node of the drive mode (z
/// grows tenfold and more while the sensor's relative amplitude drops tenfold, and the report
/// warns); with `sensor_amplitude >= 0.8 * start` the amplitude holds and z stays a tenth of that.
#[test]
fn maximizing_z_runs_a_sensor_into_a_node_unless_its_amplitude_is_bounded() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let z = |r: &serde_json::Value, at: &str| r[at]["sensitivity_rad_s_per_kg"].as_f64().expect("z");
    let relative = |r: &serde_json::Value, at: &str| r[at]["sensor_relative_amplitude"].as_f64().expect("amplitude");
    let free = maximize_z(dir.path(), "free.toml", None);
    assert!(z(&free, "final") > 10.0 * z(&free, "initial"), "{}", free["final"]);
    assert!(relative(&free, "final") < 0.1 * relative(&free, "initial"), "{}", free["final"]);
    let warnings = free["warnings"].as_array().expect("warnings");
    assert!(warnings.iter().any(|w| w.as_str().is_some_and(|w| w.contains("sensor node 58"))), "{warnings:?}");

    let bounded = maximize_z(dir.path(), "bounded.toml", Some("sensor_amplitude >= 0.8 * start"));
    assert_eq!(bounded["feasible"], true, "{}", bounded["final"]);
    let amplitude = |at: &str| bounded[at]["criteria"]["sensor_amplitude"].as_f64().expect("sensor_amplitude");
    assert!(amplitude("final") >= 0.8 * amplitude("initial") * (1.0 - 1e-6), "{}", bounded["final"]);
    assert!(z(&bounded, "final") < 0.1 * z(&free, "final"), "{} vs {}", bounded["final"], free["final"]);
}

/// Eq. (18) takes a sensor's complex angle for its tangent `Im/Re`. On the symmetric U the two
/// sensors' angles are opposite, `+-t`, so the small-angle phase `2 t` is off the exact `2 atan t`
/// by `t / atan t - 1 = t^2 / 3 - ...`: `analyze` warns at 300 kg/s (t about 0.14) and not at the
/// fixture's 1e-3 kg/s.
#[test]
fn the_small_angle_phase_is_flagged_at_large_flows() {
    let mut tube = common::fixture();
    let view = |tube: &coriolis::Tube<f64>| {
        let a = analyze(tube, &Options::default()).expect("analysis");
        criteria(tube, &a, tube.fluid.mass_flow)
    };
    let design = view(&tube);
    assert!(design.sensors.small_angle_error < 1e-9, "{:?}", design.sensors);
    assert!(design.warnings().is_empty(), "{:?}", design.warnings());
    tube.fluid.mass_flow = 300.0;
    let large = view(&tube);
    let t = large.sensors.largest_tangent;
    assert!(t > 0.1, "tangent {t}");
    let expected = t / t.atan() - 1.0;
    assert!(common::relative(large.sensors.small_angle_error, expected) < 1e-6, "{:?}", large.sensors);
    assert!((expected - t * t / 3.0).abs() < t.powi(4) / 5.0, "t^2/3 to fourth order");
    assert!(large.warnings().iter().any(|w| w.contains("small-angle phase")), "{:?}", large.warnings());
}

/// `gradcheck` and `sweep`, whose reports list no criteria, name a sensor near a node of the
/// drive mode on standard error (the rolled omega's node 58), and say nothing of the sort on the
/// U-tube.
#[test]
fn gradcheck_and_sweep_warn_about_a_sensor_near_a_node() {
    let omega = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/rolled_omega.toml");
    let stderr = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_coriolis")).args(args).output().expect("runs");
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    for tube in [omega, common::FIXTURE] {
        let runs = [
            stderr(&["gradcheck", tube, "--params", "outer_diameter", "--criteria", "z", "--quiet"]),
            stderr(&["sweep", tube, "--param", "outer_diameter", "--steps", "3", "--quiet"]),
        ];
        for text in runs {
            assert_eq!(text.contains("sensor node 58 moves"), tube == omega, "{tube}: {text}");
            assert_eq!(text.contains("warning:"), tube == omega, "{tube}: {text}");
        }
    }
}

/// On the run-away design z changes by itself over some 1e-8 m of a diameter (a sensor almost
/// at a node of the mode, z some 800 times the start's), far below the difference step of 1e-6 m:
/// `gradcheck` differences such rows again on the quantity's own scale and passes, where the
/// differences at the parameter's step were 1000 times off.
#[test]
fn the_difference_step_follows_a_quantity_that_changes_fast() {
    use coriolis::design::optimize::{optimize, Method};
    use coriolis::sensitivity::finite_difference::step;
    use coriolis::sensitivity::Parameter;
    let fixtures = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures");
    let problem = coriolis::design::problem::load_problem(std::path::Path::new(&format!(
        "{fixtures}/optimize_rolled_omega.toml"
    )))
    .expect("problem");
    let result = optimize(&problem, 0, Method::Slsqp, &|_, _, _| ()).expect("optimization");
    let tube = result.tube;
    assert!(result.last.z > 100.0 * result.initial.z, "the run-away design: z {}", result.last.z);
    let parameters: Vec<Parameter> = ["segment.0.outer_diameter", "segment.0.length", "node.20.z"]
        .iter()
        .map(|name| Parameter::parse(name, &tube).expect("name"))
        .collect();
    let check = coriolis::verification::check::gradient_check(
        &tube,
        &parameters,
        &[Criterion::Sensitivity, Criterion::TimeLag],
        &mut |_| (),
    )
    .expect("check");
    assert!(check.rows.iter().all(|r| r.pass), "{:?}", check.rows.iter().filter(|r| !r.pass).collect::<Vec<_>>());
    let diameter = check.rows.iter().find(|r| r.parameter == "segment.0.outer_diameter").expect("row");
    assert!(diameter.fd_step < 0.1 * step(&parameters[0], &tube), "refined: {:e}", diameter.fd_step);
}
