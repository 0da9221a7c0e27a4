//! Problems that a trial design, a scale or a constraint makes degenerate, on the bundled U:
//! a violated constraint that the variables do not move (SLSQP's subproblem breaks down and
//! asks for non-finite designs), an objective that is 0 at the start, an angle bounded by 0
//! on a tube that has none but rounding, and a start among several that cannot run.

mod common;

use coriolis::design::optimize::{optimize, Method, OptimizationResult, FEASIBILITY_TOLERANCE};
use coriolis::design::problem::load_problem;

const TUBE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");

/// Run `method` on the problem whose file reads `body` after its `tube = ...` line.
fn run(body: &str, method: Method) -> OptimizationResult {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("problem.toml");
    std::fs::write(&file, format!("tube = {TUBE:?}\n{body}")).expect("write");
    let problem = load_problem(&file).expect("problem");
    optimize(&problem, 0, method, &|_, _, _| ()).expect("optimization")
}

const LEG_AND_BEND: &str = "[[variable]]\nname = \"segment.0.length\"\nlower = 0.2\nupper = 0.9\n\
    [[variable]]\nname = \"segment.1.radius\"\nlower = 0.05\nupper = 0.3\n";

#[test]
fn a_violated_constraint_the_variables_do_not_move_ends_the_run_within_its_budget() {
    // No element of a planar U is skewed, whatever its legs and bend: SLSQP's subproblem has no
    // step and asked for NaN designs, each analysed (refused) once per constraint, 77 analyses
    // for a budget of 60.
    let body = format!(
        "objective = \"maximize z\"\nmax_evaluations = 60\nconstraints = [\"element_skew >= 0.01\"]\n{LEG_AND_BEND}"
    );
    let result = run(&body, Method::Slsqp);
    assert!(result.evaluations <= 60, "{} analyses", result.evaluations);
    assert_eq!(result.failed, 0, "no analysis of a non-finite design");
    assert!(result.status.contains("non-finite"), "{}", result.status);
    assert!(result.last.x.iter().all(|x| x.is_finite()), "{:?}", result.last.x);
}

#[test]
fn an_objective_at_zero_is_measured_on_its_natural_size() {
    // The outlet's y is 0 at the start: divided by the smallest float, the objective printed
    // with 430 digits and the run failed on a non-finite KKT residual.
    let body = "objective = \"maximize outlet.y\"\nmax_evaluations = 40\n[[variable]]\nname = \"segment.0.length\"\nlower = 0.2\nupper = 0.9\n";
    for method in [Method::Slsqp, Method::Cobyla] {
        let result = run(body, method);
        assert!(result.last.objective.is_finite() && result.last.objective.abs() < 1e3, "{method:?}");
        // Longer legs take the outlet up: the best design has the longest leg.
        let leg = result.last.x[0];
        assert!((leg - 0.9).abs() < 1e-3, "{method:?}: leg {leg}, status {}", result.status);
    }
}

#[test]
fn an_angle_bounded_by_zero_is_not_violated_by_rounding() {
    // The U's skew is rounding (4e-15 rad): measured on itself, the start violated
    // `element_skew <= 0` by 100 %, and no design was feasible.
    let body = format!(
        "objective = \"maximize z\"\nmax_evaluations = 20\nconstraints = [\"element_skew <= 0\"]\n{LEG_AND_BEND}"
    );
    let result = run(&body, Method::Slsqp);
    assert!(result.initial.worst_violation() <= FEASIBILITY_TOLERANCE, "{}", result.initial.worst_violation());
    assert!(result.last.worst_violation() <= FEASIBILITY_TOLERANCE, "{}", result.last.worst_violation());
}

#[test]
fn node_bounds_that_pass_a_neighbour_are_warned_of_and_a_sweep_onto_it_is_refused() {
    // The first leg is 0.225 m along y: node 1 offset by -0.225 m meets the inlet clamp. Each
    // bound alone makes a valid tube, and the problem was accepted without a word, 11 of its 31
    // analyses refused.
    let load = |lower: f64| {
        let dir = tempfile::tempdir().expect("temp dir");
        let file = dir.path().join("problem.toml");
        let body = format!(
            "tube = {TUBE:?}\nobjective = \"maximize omega\"\n[[variable]]\nname = \"node.1.y\"\nlower = {lower}\nupper = 0.2\n"
        );
        std::fs::write(&file, body).expect("write");
        load_problem(&file).expect("problem")
    };
    let warning = load(-0.3).starts[0].collapse_warning().expect("a warning");
    assert!(warning.contains("`node.1.y` offset -2.2500e-1 m (element 0)"), "{warning}");
    assert!(load(-0.2).starts[0].collapse_warning().is_none());
    // A sweep's end that collapses the element is refused before any analysis.
    let tube = coriolis::load_tube(std::path::Path::new(TUBE)).expect("tube");
    let parameter = coriolis::sensitivity::Parameter::parse("node.1.y", &tube).expect("parameter");
    // Node 1 at the inlet's height: its offset takes it down by its whole coordinate.
    let change = -coriolis::sensitivity::sweep::swept_value(&tube, &parameter);
    let error = coriolis::sensitivity::sweep::shaped_at(&tube, &parameter, change).expect_err("collapsed").to_string();
    assert!(error.contains("element 0 (nodes 0 and 1)"), "{error}");
}

#[test]
fn a_run_that_reports_convergence_far_from_an_optimum_is_warned_of() {
    // On the rolled Omega, SLSQP stops with FtolReached at a KKT residual of 1; on the legs
    // problem it stops at a verified optimum (1e-10), without the warning.
    let report = |problem: &str, json: bool| {
        let file = format!("{}/fixtures/{problem}", env!("CARGO_MANIFEST_DIR"));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
            .args(["optimize", &file, "--quiet"])
            .args(json.then_some("--json"))
            .output()
            .expect("runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).to_string()
    };
    let warning = "is far from 0: its steps stalled, and the final design is not a verified local optimum";
    let rolled = report("optimize_rolled_omega.toml", false);
    assert!(rolled.contains("status FtolReached") && rolled.contains(warning), "{rolled}");
    assert!(!report("optimize_legs.toml", false).contains(warning));
    // The JSON's warnings hold it too (they did not: a script never saw it).
    let json: serde_json::Value = serde_json::from_str(&report("optimize_rolled_omega.toml", true)).expect("JSON");
    let warnings = json["warnings"].as_array().expect("warnings");
    assert!(warnings.iter().any(|w| w.as_str().is_some_and(|w| w.contains(warning))), "{warnings:?}");
}

/// One start of several that cannot run (a straight tube: its drive frequency is repeated, and
/// SLSQP needs z's derivatives) is reported in its row, and the others run: it aborted the
/// whole run. With that start alone the run fails, naming it.
#[test]
fn a_start_that_cannot_run_does_not_stop_the_others() {
    let dir = tempfile::tempdir().expect("temp dir");
    let straight = dir.path().join("straight.toml");
    let tube = common::straight_tube(0.9, 12, nalgebra::Vector3::z());
    std::fs::write(&straight, coriolis::input::tube_file_text(&tube)).expect("write");
    let body = "objective = \"maximize z\"\nmax_evaluations = 10\n\
        [[variable]]\nname = \"segment.0.length\"\nlower = 0.2\nupper = 0.95\n";
    let problem = dir.path().join("problem.toml");
    let run = |starts: &str| {
        std::fs::write(&problem, format!("starts = [{starts}]\n{body}")).expect("write");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
            .args(["optimize", problem.to_str().expect("utf-8"), "--quiet", "--json"])
            .output()
            .expect("coriolis runs");
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).to_string(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (ok, stdout, stderr) = run(&format!("{TUBE:?}, {:?}", straight.display().to_string()));
    assert!(ok, "{stderr}");
    assert!(stderr.contains("SLSQP could not run from") && stderr.contains("straight.toml"), "{stderr}");
    assert!(stderr.contains("--method cobyla"), "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    let rows = report["starts"].as_array().expect("starts");
    assert_eq!(rows.len(), 2);
    assert!(rows[0]["final_objective"].as_f64().is_some_and(f64::is_finite), "{}", rows[0]);
    assert!(rows[1]["error"].as_str().is_some_and(|e| e.contains("repeated")), "{}", rows[1]);
    assert_eq!(report["start"].as_str(), Some(TUBE));

    // With the broken start first, the `start` bounds are its values, and the table's z is
    // relative to the best start's: both said.
    std::fs::write(
        &problem,
        format!(
            "starts = [{:?}, {TUBE:?}]\nconstraints = [\"length <= 2 * start\"]\n{body}",
            straight.display().to_string()
        ),
    )
    .expect("write");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["optimize", problem.to_str().expect("utf-8"), "--quiet"])
        .output()
        .expect("coriolis runs");
    let (stdout, stderr) = (String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(stderr.contains("length <= 2 * start take the first start's values"), "{stderr}");
    // The table's z is relative to the first start's, which was analysed when the problem was
    // read (it claimed so while dividing by the best start's).
    let ratio = |name: &str| {
        let row =
            stdout.lines().find(|l| l.starts_with(name) && l.contains("<- best")).unwrap_or_else(|| panic!("{stdout}"));
        row.split_whitespace().nth(2).and_then(|r| r.parse::<f64>().ok()).unwrap_or(f64::NAN)
    };
    let z_straight = coriolis::analyze(&tube, &coriolis::Options::default()).expect("analysed").sensitivity;
    let report: serde_json::Value = serde_json::from_slice(
        &std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
            .args(["optimize", problem.to_str().expect("utf-8"), "--quiet", "--json"])
            .output()
            .expect("coriolis runs")
            .stdout,
    )
    .expect("JSON");
    let z_best = report["final"]["sensitivity_rad_s_per_kg"].as_f64().expect("z");
    let shown = ratio(TUBE);
    assert!((shown - z_best / z_straight).abs() < 1e-3 * shown, "{shown} against {}: {stdout}", z_best / z_straight);

    // A first start that cannot be analysed has no values for `start` bounds: refused, named.
    let deaf = dir.path().join("deaf.toml");
    let text = std::fs::read_to_string(TUBE).expect("fixture");
    std::fs::write(&deaf, text.replacen("[sensors]", "[sensors]\ndirection = [1.0, 0.0, 0.0]", 1)).expect("write");
    let (ok, _, stderr) = run(&format!("{:?}, {TUBE:?}", deaf.display().to_string()));
    assert!(!ok && stderr.contains("starts[0]: the starting tube") && stderr.contains("deaf.toml"), "{stderr}");
    assert!(stderr.contains("the reference of `start` bounds"), "{stderr}");

    let (ok, _, stderr) = run(&format!("{:?}", straight.display().to_string()));
    assert!(!ok && stderr.contains("straight.toml") && stderr.contains("repeated"), "{stderr}");
    assert!(stderr.contains("--method cobyla"), "COBYLA needs no derivatives: {stderr}");
}

/// Constraints that are valid but can hardly be meant are warned of when the problem is read:
/// one given twice, an angle bound in degrees where problem files take rad, and a bound that
/// a criterion that is never negative meets on every tube or on none. A sensible problem has none.
#[test]
fn constraints_that_can_hardly_be_meant_are_warned_of() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("problem.toml");
    let write = |constraints: &str| {
        std::fs::write(
            &file,
            format!("tube = {TUBE:?}\nobjective = \"maximize z\"\nconstraints = [{constraints}]\n{LEG_AND_BEND}"),
        )
        .expect("write");
        load_problem(&file).expect("problem").warnings()
    };
    let warnings = write(
        "\"omega >= 150\", \"element_turn <= 15\", \"omega >= 150\", \"length >= -2 * start\", \"pressure_drop <= -1\"",
    );
    let all = warnings.join("\n");
    assert_eq!(warnings.len(), 4, "{all}");
    assert!(all.contains("`omega >= 150` is given twice"), "{all}");
    assert!(
        all.contains("`element_turn <= 15`: 15 rad is more than a half turn") && all.contains("0.261799 rad"),
        "{all}"
    );
    assert!(all.contains("`length >= -2 * start` (a bound of -2.74") && all.contains("holds for every tube"), "{all}");
    assert!(all.contains("`pressure_drop <= -1` (a bound of -1) holds for no tube"), "{all}");
    assert!(write("\"omega >= 150\", \"element_turn <= 0.26\", \"length <= 2 * start\"").is_empty());
    // An arc's roll bounded beyond a half turn (the tube stays valid to 360 degrees).
    let roll = |bound: f64| {
        std::fs::write(
            &file,
            format!(
                "tube = {TUBE:?}\nobjective = \"maximize z\"\n{LEG_AND_BEND}\
                 [[variable]]\nname = \"segment.1.roll\"\nlower = {}\nupper = {bound}\n",
                -bound
            ),
        )
        .expect("write");
        load_problem(&file).expect("problem").warnings()
    };
    let warnings = roll(5.0);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].starts_with("`segment.1.roll`: a bound of -5 rad is more than a half turn"), "{warnings:?}");
    assert!(warnings[0].contains("0.087266 rad"), "{warnings:?}");
    assert!(roll(0.5).is_empty());
}
