//! The free-form benchmark (`fixtures/optimize_freeform.toml`): every free node's in-plane
//! position and turn as variables, from the Sultan-Hemp U and a hand-drawn loop. The written
//! tube, re-read by `analyze` in a fresh process, meets every constraint and has at least 6x the
//! U's z; the dense solver (the oracle) agrees with it.

use coriolis::analysis::{analyze_dense, Options};
use coriolis::design::optimize::{evaluate, FEASIBILITY_TOLERANCE};
use coriolis::design::problem::{load_problem, Start};
use std::path::Path;
use std::process::Command;

const PROBLEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_freeform.toml");

fn json_of(args: &[&str]) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis")).args(args).output().expect("coriolis runs");
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON")
}

#[test]
fn freeform_optimum_has_six_times_the_u_z_and_meets_every_constraint_when_reread() {
    let dir = tempfile::tempdir().expect("temp dir");
    let written = dir.path().join("freeform_optimum.toml");
    let written_str = written.to_str().expect("utf-8 path");
    let report = json_of(&["optimize", PROBLEM, "--quiet", "--json", "--output", written_str]);
    assert_eq!(report["feasible"], true, "{report}");
    assert_eq!(report["starts"].as_array().map(Vec::len), Some(2), "one row per start");
    let text = std::fs::read_to_string(&written).expect("written tube");
    assert!(text.starts_with("# Optimized by `coriolis optimize"), "header: {}", &text[..200]);
    assert!(text.contains("[[shape.node]]"), "the optimized nodes are written");

    let u = json_of(&["analyze", concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/freeform_utube.toml"), "--json"]);
    let reread = json_of(&["analyze", written_str, "--json"]);
    let z = reread["sensitivity_rad_s_per_kg"].as_f64().expect("z");
    let z_u = u["sensitivity_rad_s_per_kg"].as_f64().expect("z");
    assert!(z >= 6.0 * z_u, "z = {z:e} is {:.2} x the U's", z / z_u);
    // Smooth: no S-curve kink inside an element (the optimum without the skew bound had one).
    let warnings = reread["criteria"]["warnings"].as_array().expect("warnings");
    assert!(!warnings.iter().any(|w| w.as_str().is_some_and(|w| w.contains("cubic centreline"))), "{warnings:?}");
    let reported = report["final"]["sensitivity_rad_s_per_kg"].as_f64().expect("reported z");
    assert!((z - reported).abs() <= 1e-9 * z, "re-read {z:e} vs reported {reported:e}");

    // Every constraint of the problem on the re-read tube, within 1e-6 of its scale.
    let problem = load_problem(Path::new(PROBLEM)).expect("problem");
    let tube = coriolis::load_tube(&written).expect("re-read");
    let start = Start { tube: tube.clone(), tube_file: written.clone(), variables: Vec::new() };
    let e = evaluate(&problem, &start, &[], false).expect("evaluation");
    assert!(e.worst_violation() <= FEASIBILITY_TOLERANCE, "worst constraint {:e}", e.worst_violation());
    let turn = e.criteria.iter().find(|(c, _)| c.name() == "element_turn").expect("constrained").1;
    assert!(turn <= 15f64.to_radians() * (1.0 + 1e-6), "element turn {} deg", turn.to_degrees());

    // The dense solver on the file's mesh gives the same omega and z.
    let dense = analyze_dense(&tube, tube.path.mesh(), &Options::default()).expect("dense analysis");
    let omega = reread["omega_rad_s"].as_f64().expect("omega");
    assert!((dense.omega - omega).abs() <= 1e-9 * omega, "dense {} vs {omega}", dense.omega);
    assert!((dense.sensitivity - z).abs() <= 1e-7 * z, "dense {:e} vs {z:e}", dense.sensitivity);
}

/// The 256-element free-form problem on the same U meshed 4x finer (1024 elements, some 3000
/// node variables, some 36000 constraint rows) would need about 7 GB of SLSQP's dense
/// subproblem: `optimize` refuses it after the first analysis, naming the counts and the limit,
/// instead of running out of memory.
#[test]
fn a_problem_beyond_either_methods_memory_is_refused_up_front() {
    let dir = tempfile::tempdir().expect("temp dir");
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures");
    let tube = std::fs::read_to_string(fixtures.join("freeform_utube_256.toml")).expect("tube");
    let fine = tube.replace("elements = 32", "elements = 128").replace("elements = 192", "elements = 768");
    std::fs::write(dir.path().join("freeform_utube_256.toml"), fine).expect("fine tube");
    let problem = dir.path().join("problem.toml");
    std::fs::copy(fixtures.join("optimize_freeform_256.toml"), &problem).expect("problem");
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["optimize", problem.to_str().expect("utf-8 path"), "--quiet"])
        .output()
        .expect("coriolis runs");
    let message = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{message}");
    assert!(message.contains("3069 variables") && message.contains("above the limit of 2 GB"), "{message}");
    // COBYLA's simplex and its constraint values at every vertex: 2.6 GB (it ran to 7.3 GB on
    // a finer mesh, unguarded).
    let out = Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["optimize", problem.to_str().expect("utf-8 path"), "--quiet", "--method", "cobyla"])
        .output()
        .expect("coriolis runs");
    let message = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{message}");
    assert!(message.contains("COBYLA's dense working arrays for 3069 variables"), "{message}");
    assert!(message.contains("2.6 GB, above the limit of 2 GB"), "{message}");
}

/// `max_evaluations` bounds the analyses, the start's included: on the loop, whose scaled start
/// variables do not map back to the start's values exactly, the method's first request used to
/// analyse the start a second time, one over the limit.
#[test]
fn no_method_analyses_more_designs_than_max_evaluations() {
    use coriolis::design::optimize::{optimize, Method};
    let mut problem = load_problem(Path::new(PROBLEM)).expect("problem");
    for limit in [1, 2, 3] {
        problem.max_evaluations = limit;
        for method in [Method::Slsqp, Method::Cobyla] {
            for start in 0..problem.starts.len() {
                let result = optimize(&problem, start, method, &|_, _, _| ()).expect("optimization");
                assert!(
                    result.evaluations <= limit,
                    "{} from start {start}: {} analyses for max_evaluations = {limit}",
                    method.name(),
                    result.evaluations
                );
            }
        }
    }
}

/// `bounds = "position"` bounds a node's coordinate, and the report gives the variable in that
/// quantity: the node's coordinate at the start and at the end, between the bounds as written
/// (it printed the offsets, with the bounds moved to offsets, so that `0..0.9` read `-0.45..0.45`).
#[test]
fn position_bounded_variables_are_reported_as_positions() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("problem.toml");
    let tube = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/freeform_utube.toml");
    let body = "objective = \"maximize z\"\nmax_evaluations = 4\n\
        [[variable]]\nname = \"node.2.y\"\nbounds = \"position\"\nlower = 0.0\nupper = 0.9\n\
        [[variable]]\nname = \"node.2.x\"\nlower = -0.01\nupper = 0.01\n";
    std::fs::write(&file, format!("tube = {tube:?}\n{body}")).expect("write");
    let start = coriolis::load_tube(Path::new(tube)).expect("tube").path.mesh().position(2);
    let problem = file.to_str().expect("utf-8");
    let report = json_of(&["optimize", problem, "--quiet", "--json"]);
    let variables = report["variables"].as_array().expect("variables");
    let value = |i: usize, key: &str| variables[i][key].as_f64().unwrap_or(f64::NAN);
    assert_eq!(variables[0]["bounds"], "position");
    assert_eq!((value(0, "lower"), value(0, "upper")), (0.0, 0.9));
    assert!((value(0, "initial") - start[1]).abs() <= 1e-15, "{} vs {}", value(0, "initial"), start[1]);
    assert!((0.0..=0.9).contains(&value(0, "final")), "{}", value(0, "final"));
    // An offset-bounded variable is its offset, 0 at the start.
    assert_eq!(variables[1]["bounds"], "offset");
    assert_eq!((value(1, "initial"), value(1, "lower")), (0.0, -0.01));

    let out = Command::new(env!("CARGO_BIN_EXE_coriolis")).args(["optimize", problem, "--quiet"]).output();
    let text = String::from_utf8_lossy(&out.expect("coriolis runs").stdout).to_string();
    let row = text.lines().find(|l| l.contains("node.2.y position (m)")).unwrap_or_else(|| panic!("{text}"));
    assert!(row.contains(&format!("{:.6e}", start[1])) && row.ends_with("bounds 0..0.9"), "{row}");
}
