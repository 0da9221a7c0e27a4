//! Gradient-based optimization on a problem whose optimum is known in closed form: the U-tube's
//! legs lengthened for the time lag z/omega, outlet fixed, apex held below y = 0.9 m: both legs
//! end at 0.75 m.

use coriolis::design::optimize::{optimize, Method};
use coriolis::design::problem::load_problem;
use coriolis::geometry::SegmentShape;

const PROBLEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_legs.toml");

/// Run `coriolis ARGS` in a fresh process; it must succeed and print JSON.
fn coriolis_json(args: &[&std::ffi::OsStr]) -> serde_json::Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis")).args(args).output().expect("runs");
    assert!(out.status.success(), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// `coriolis optimize PROBLEM --quiet --json --output DIR/optimized.toml` in a fresh temporary
/// directory named after `tag`: the report, the directory and the optimized tube file.
fn optimize_to_file(problem: &str, tag: &str) -> (serde_json::Value, std::path::PathBuf, std::path::PathBuf) {
    let dir = std::env::temp_dir().join(format!("coriolis-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let output = dir.join("optimized.toml");
    let report = coriolis_json(&[
        "optimize".as_ref(),
        problem.as_ref(),
        "--quiet".as_ref(),
        "--json".as_ref(),
        "--output".as_ref(),
        output.as_os_str(),
    ]);
    (report, dir, output)
}

#[test]
fn legs_grow_until_the_apex_meets_the_box() {
    let problem = load_problem(std::path::Path::new(PROBLEM)).expect("problem");
    let result = optimize(&problem, 0, Method::Slsqp, &|_, _, _| {}).expect("optimization runs");
    let lengths: Vec<f64> = result
        .tube
        .path
        .segments
        .iter()
        .filter_map(|s| if let SegmentShape::Straight { length } = s.shape { Some(length) } else { None })
        .collect();
    assert_eq!(lengths.len(), 2);
    for length in &lengths {
        assert!((length - 0.75).abs() < 1e-5, "legs {lengths:?}, status {}", result.status);
    }
    assert!(result.last.worst_violation() <= 1e-6, "violation {}", result.last.worst_violation());
    // A verified local optimum: the objective's gradient lies in the span of the active ones.
    let kkt = coriolis::design::optimize::kkt_residual(&problem.starts[0], &result.last).expect("gradients");
    assert!(kkt < 1e-4, "KKT residual {kkt:e}");
    // ... which it does not at the start, where only the outlet is held and z/omega still grows
    // with both legs.
    let start = coriolis::design::optimize::kkt_residual(&problem.starts[0], &result.initial).expect("gradients");
    assert!(start > 0.1, "KKT residual at the start {start:e}");
    let lag = |e: &coriolis::design::optimize::Evaluation| e.z / e.omega;
    assert!(
        lag(&result.last) > 1.2 * lag(&result.initial),
        "time lag {} -> {}",
        lag(&result.initial),
        lag(&result.last)
    );
}

/// At an interior optimum the objective's gradient itself vanishes: z peaks at legs of about
/// 0.35 m, inside the bounds and below the box, and the KKT residual reads near 0 there (it
/// once read 1.0: the residual over a vanishing gradient is the ratio of two roundings).
#[test]
fn an_interior_optimum_reads_a_small_kkt_residual() {
    let dir = std::env::temp_dir().join(format!("coriolis-interior-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let text = std::fs::read_to_string(PROBLEM).expect("problem").replace(
        "tube = \"sultan_hemp_utube.toml\"\nobjective = \"maximize time_lag\"",
        &format!(
            "tube = {:?}\nobjective = \"maximize z\"",
            concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml")
        ),
    );
    assert!(text.contains("maximize z"), "the fixture's objective line moved");
    let file = dir.join("interior.toml");
    std::fs::write(&file, text).expect("write");
    let problem = load_problem(&file).expect("problem");
    let result = optimize(&problem, 0, Method::Slsqp, &|_, _, _| {}).expect("optimization runs");
    for length in &result.last.x {
        assert!((0.31..0.45).contains(length), "legs {:?}, status {}", result.last.x, result.status);
    }
    let gradient = result.last.gradient.iter().map(|g| g.abs()).fold(0.0, f64::max);
    assert!(gradient < 1e-6, "z is stationary there: gradient {gradient:e}");
    let kkt = coriolis::design::optimize::kkt_residual(&problem.starts[0], &result.last).expect("gradients");
    assert!(kkt < 1e-6, "KKT residual {kkt:e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The derivative-free comparison method reaches the same closed-form optimum, and its final
/// design (re-evaluated with gradients for the check) is a verified KKT point too.
#[test]
fn cobyla_reaches_the_same_legs_without_gradients() {
    let problem = load_problem(std::path::Path::new(PROBLEM)).expect("problem");
    let result = optimize(&problem, 0, Method::Cobyla, &|_, _, _| {}).expect("optimization runs");
    assert_eq!(result.method, Method::Cobyla);
    for (name, length) in problem.starts[0].variables.iter().zip(&result.last.x) {
        assert!((length - 0.75).abs() < 1e-5, "{}: {length}, status {}", name.parameter.name(), result.status);
    }
    assert!(result.last.worst_violation() <= coriolis::design::optimize::FEASIBILITY_TOLERANCE);
    assert!(result.initial.gradient.iter().all(|g| *g == 0.0), "COBYLA runs without gradients");
    assert!(
        result.last.gradient.iter().all(|g| g.abs() > 0.1),
        "the final design has them: {:?}",
        result.last.gradient
    );
    let kkt = coriolis::design::optimize::kkt_residual(&problem.starts[0], &result.last).expect("gradients");
    assert!(kkt < 1e-4, "KKT residual {kkt:e}");
}

/// A run that analysed other designs but ends at its start says so: COBYLA with two analyses
/// on the legs (its first trial step shortens them, which lowers the time lag) keeps the start,
/// and the report's warnings name the stall; with its full budget it moves and does not.
#[test]
fn a_run_that_ends_at_its_start_is_warned_about() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = std::fs::read_to_string(PROBLEM).expect("problem");
    assert!(text.contains("max_evaluations = 100") && text.contains("tube = \""), "the fixture changed");
    let text = text.replace("max_evaluations = 100", "max_evaluations = 2");
    let short = dir.path().join("legs_two_analyses.toml");
    std::fs::write(&short, text.replace("tube = \"", &format!("tube = \"{}/fixtures/", env!("CARGO_MANIFEST_DIR"))))
        .expect("written");
    let warnings = |problem: &std::path::Path| {
        let report = coriolis_json(&[
            "optimize".as_ref(),
            problem.as_os_str(),
            "--method=cobyla".as_ref(),
            "--quiet".as_ref(),
            "--json".as_ref(),
        ]);
        report["warnings"]
            .as_array()
            .expect("warnings")
            .iter()
            .map(|w| w.as_str().expect("text").to_string())
            .collect::<Vec<_>>()
    };
    let stalled = warnings(&short);
    assert!(stalled.iter().any(|w| w.contains("COBYLA ended at its start")), "{stalled:?}");
    let full = warnings(std::path::Path::new(PROBLEM));
    assert!(!full.iter().any(|w| w.contains("ended at its start")), "{full:?}");
}

#[test]
fn optimized_tube_file_reanalysed_in_a_fresh_process_matches_the_report() {
    let (report, dir, output) = optimize_to_file(PROBLEM, "optimize");
    let analysis = coriolis_json(&["analyze".as_ref(), output.as_os_str(), "--json".as_ref()]);
    for (key, reported) in [
        ("omega_rad_s", &report["final"]["omega_rad_s"]),
        ("sensitivity_rad_s_per_kg", &report["final"]["sensitivity_rad_s_per_kg"]),
    ] {
        let (a, b) = (analysis[key].as_f64().expect("value"), reported.as_f64().expect("reported"));
        assert!((a - b).abs() <= 1e-9 * b.abs(), "{key}: analyze {a} vs report {b}");
    }
    let active = report["active_constraints"].as_array().expect("list");
    assert!(active.iter().any(|c| c.as_str().is_some_and(|c| c.starts_with("envelope.max.y <= 0.9"))), "{active:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_problem_files_are_refused_with_the_key() {
    let dir = std::env::temp_dir().join(format!("coriolis-problems-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let tube = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
    let body = |variable: &str| format!("tube = \"{tube}\"\nobjective = \"maximize z\"\n[[variable]]\n{variable}\n");
    for (variable, expected) in [
        ("name = \"segment.9.length\"\nlower = 0.3\nupper = 1.0", "segment 9 does not exist"),
        ("name = \"segment.0.length\"\nlower = 1.0\nupper = 0.3", "lower < upper"),
        ("name = \"segment.0.length\"\nlower = 0.6\nupper = 1.0", "infeasible start"),
        ("name = \"node.8.y\"\nlower = 0.5\nupper = 0.7", "infeasible start: `node.8.y` = 0"),
        ("name = \"node.8.y\"\nbounds = \"position\"\nlower = 0.7\nupper = 0.9", "`node.8.y` = 0.6 m is outside 0.7..0.9 m"),
        (
            "name = \"segment.1.angle\"\nlower = 150\nupper = 200",
            "`segment.1.angle` = 3.141592653589793 rad (180.000000 deg; bounds are in rad, tube files in degrees) is outside 150..200 rad",
        ),
        ("name = \"node.*.w\"\nlower = -0.1\nupper = 0.1", "variable[0].name: `node.*.w` matches no parameter"),
        ("name = \"segment.0.length\"\nbounds = \"position\"\nlower = 0.3\nupper = 1.0", "variable[0].bounds"),
        ("name = \"node.3.x\"\nbounds = \"world\"\nlower = -0.1\nupper = 0.1", "`world`: write \"offset\""),
        ("name = \"node.*.x\"\nlower = -0.1\nupper = 0.1\n[[variable]]\nname = \"node.3.x\"\nlower = -0.1\nupper = 0.1", "variable[1]: `node.3.x` is already a variable (variable[0])"),
        ("name = \"node.0.x\"\nlower = -0.1\nupper = 0.1", "node 0 is not a free node"),
        ("name = \"node.3.rot_z\"\nlower = -4.0\nupper = 0.1", "variable[0].lower"),
        ("name = \"segment.0.length\"\nlower = 0.3\nupper = 1.0\nstep = 1", "step"),
        (
            "name = \"segment.0.length\"\nlower = 1e-300\nupper = 1.0",
            "`segment.0.length` = 1e-300 m (in the tube it is 0, the nominal value plus the change, rounded)",
        ),
    ] {
        let file = dir.join("problem.toml");
        std::fs::write(&file, body(variable)).expect("write");
        let error = load_problem(&file).expect_err(expected).to_string();
        assert!(error.contains(expected) && error.contains("problem.toml"), "{expected}: {error}");
    }
    // A tube file where the problem file belongs is said to be one (its first key was all).
    let error = load_problem(std::path::Path::new(&tube)).expect_err("a tube file").to_string();
    assert!(error.contains("unknown field") && error.contains("this is a tube file"), "{error}");
    let problem = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_legs.toml");
    std::fs::write(
        dir.join("misspelt.toml"),
        std::fs::read_to_string(problem).expect("fixture").replace("objective", "objectiv"),
    )
    .expect("write");
    let error = load_problem(&dir.join("misspelt.toml")).expect_err("misspelt").to_string();
    assert!(error.contains("objectiv") && !error.contains("tube file"), "{error}");
    let file = dir.join("no_variables.toml");
    std::fs::write(&file, format!("tube = \"{tube}\"\nobjective = \"maximize z\"\n")).expect("write");
    let error = load_problem(&file).expect_err("no variables").to_string();
    assert!(error.contains("no_variables.toml") && error.contains("variable: required, but missing"), "{error}");
    let variable = "[[variable]]\nname = \"segment.0.length\"\nlower = 0.3\nupper = 1.0\n";
    let goal = "objective = \"maximize z\"\n";
    // `starts` and `tube` together, and neither; a start that cannot be read is named by its key;
    // a variable that one of several starts lacks is named with that start.
    for (head, expected) in [
        (format!("tube = \"{tube}\"\nstarts = [\"{tube}\"]\n"), &["give either `tube` or `starts`"][..]),
        (String::new(), &["tube: missing"]),
        ("starts = []\n".to_string(), &["starts: must list 1 ..= 64 tube files"]),
        (format!("starts = [\"{tube}\", \"missing.toml\"]\n"), &["starts[1]: ", "missing.toml: cannot read"]),
        ("tube = \"missing.toml\"\n".to_string(), &["tube: ", "missing.toml: cannot read"]),
    ] {
        let file = dir.join("problem.toml");
        std::fs::write(&file, format!("{head}{goal}{variable}")).expect("write");
        let error = load_problem(&file).expect_err(expected[0]).to_string();
        assert!(expected.iter().all(|e| error.contains(e)) && error.contains("problem.toml"), "{expected:?}: {error}");
    }
    let spatial = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/stainless_spatial.toml");
    let file = dir.join("problem.toml");
    let leg = variable.replace("segment.0", "segment.2");
    std::fs::write(&file, format!("starts = [\"{tube}\", \"{spatial}\"]\n{goal}{leg}")).expect("write");
    let error = load_problem(&file).expect_err("segment 2 of the spatial tube is an arc").to_string();
    assert!(error.contains("starts[1]: variable[0].name: parameter `segment.2.length`"), "{error}");
    for (head, expected) in [
        ("constraints = [\"omega >= 150\", \"omega <= 100\"]", "contradicts `omega >= 150`"),
        ("constraints = [\"mode.9.omega >= 150\"]", "mode number must be 1..=6"),
        ("constraints = [\"stiffness >= 1\"]", "unknown criterion `stiffness`"),
        ("constraints = [\"omega > 150\"]", "write \"CRITERION <= BOUND\""),
        ("constraints = [\"omega >= twice start\"]", "not a finite number"),
        ("constraints = [\"outlet == start\", \"outlet.x <= 0.1\"]", "contradicts `outlet.x == start`"),
        ("objective = \"maximize stiffness\"", "unknown criterion"),
        ("objective = \"z\"", "maximize CRITERION"),
        ("objective = \"minimize wall_stress\"", "has no wall_stress to optimize"),
        ("", "objective: missing: write e.g. objective = \"maximize z\""),
        ("pressure_mass_flow = -1.0", "pressure_mass_flow"),
        ("design_pressure = -4e6", "design_pressure: must be 0 or positive"),
        ("design_pressure = nan", "design_pressure: must be a finite number"),
        ("max_evaluations = \"many\"", "max_evaluations: TOML parse error"),
        (
            "constraints = [\"wall_stress <= 1e8\"]",
            "no wall_stress to constrain: the design pressure is 0 Pa (`design_pressure` of a problem file",
        ),
    ] {
        let file = dir.join("problem.toml");
        let goal = if head.is_empty() || head.starts_with("objective") { "" } else { goal };
        std::fs::write(&file, format!("tube = \"{tube}\"\n{goal}{head}\n{variable}")).expect("write");
        let error = load_problem(&file).expect_err(expected).to_string();
        assert!(error.contains(expected) && error.contains("problem.toml"), "{expected}: {error}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn benchmark_problem_improves_z_within_its_constraints() {
    // fixtures/optimize_utube.toml: the issue's benchmark constraints (clamp positions fixed).
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_utube.toml");
    let problem = load_problem(std::path::Path::new(path)).expect("problem");
    let result = optimize(&problem, 0, Method::Slsqp, &|_, _, _| {}).expect("optimization runs");
    assert!(
        result.last.worst_violation() <= coriolis::design::optimize::FEASIBILITY_TOLERANCE,
        "{:?}",
        result.last.constraints
    );
    assert!(result.last.z > 1.5 * result.initial.z, "z {} -> {}", result.initial.z, result.last.z);
    assert!(result.last.omega >= 150.0 * (1.0 - 1e-6));
    assert_eq!(result.failed, 0);
    // The wall thins until Lame's hoop stress at the bore reaches its bound:
    // sigma (r_o^2 - r_i^2) = p (r_o^2 + r_i^2), so D = d sqrt((sigma + p) / (sigma - p)).
    let (sigma, p, d): (f64, f64, f64) = (1.0e8, 4e6, 0.0472);
    let outer = problem.starts[0]
        .variables
        .iter()
        .position(|v| v.parameter.name() == "outer_diameter")
        .expect("outer diameter variable");
    let expected = d * ((sigma + p) / (sigma - p)).sqrt();
    assert!((result.last.x[outer] - expected).abs() < 1e-6 * expected, "D = {} vs {expected}", result.last.x[outer]);
}

#[test]
fn an_infeasible_start_is_reported_and_left() {
    let dir = std::env::temp_dir().join(format!("coriolis-infeasible-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let benchmark =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_utube.toml")).expect("read");
    let tube = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
    let text = benchmark
        .replace("\"omega >= 150\"", "\"omega >= 600\"") // the U has 520 rad/s
        .replace("tube = \"sultan_hemp_utube.toml\"", &format!("tube = \"{tube}\""));
    let file = dir.join("infeasible.toml");
    std::fs::write(&file, text).expect("write");
    let report = coriolis_json(&["optimize".as_ref(), file.as_os_str(), "--quiet".as_ref(), "--json".as_ref()]);
    assert_eq!(report["initially_violated"], serde_json::json!(["omega >= 600"]));
    assert_eq!(report["feasible"], true);
    assert!(report["final"]["omega_rad_s"].as_f64().expect("omega") >= 600.0 * (1.0 - 1e-6));
    // The progress names the violated constraint of each infeasible trial design (it gave only
    // its value, so a run that kept failing one could not say which).
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["optimize".as_ref(), file.as_os_str(), "--json".as_ref()])
        .output()
        .expect("runs");
    let progress = String::from_utf8_lossy(&out.stderr);
    let first = progress.lines().find(|l| l.starts_with("evaluation    1")).expect("the start's line");
    assert!(first.ends_with("(omega >= 600)"), "{first}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn benchmark_optimum_reanalysed_in_a_fresh_process_meets_every_constraint() {
    use coriolis::design::problem::Relation;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_utube.toml");
    let (report, dir, output) = optimize_to_file(path, "benchmark");
    let problem = load_problem(std::path::Path::new(path)).expect("problem");
    let flow = problem.pressure_mass_flow.to_string();
    let analysis = coriolis_json(&[
        "analyze".as_ref(),
        output.as_os_str(),
        "--json".as_ref(),
        "--pressure-flow".as_ref(),
        flow.as_ref(),
    ]);
    let named = &analysis["criteria"]["by_name"];
    for c in &problem.constraints {
        let value = named[c.criterion.name()].as_f64().expect("criterion reported");
        let slack = 1e-6 * c.scale;
        let holds = match c.relation {
            Relation::AtMost => value <= c.bound + slack,
            Relation::AtLeast => value >= c.bound - slack,
            Relation::Equal => (value - c.bound).abs() <= slack,
        };
        assert!(holds, "{}: {value} vs bound {}", c.label, c.bound);
    }
    let (z, reported) = (
        analysis["sensitivity_rad_s_per_kg"].as_f64().expect("z"),
        report["final"]["sensitivity_rad_s_per_kg"].as_f64().expect("reported z"),
    );
    assert!((z - reported).abs() <= 1e-9 * reported, "z: analyze {z} vs report {reported}");
    assert!(z > 1.5 * report["initial"]["sensitivity_rad_s_per_kg"].as_f64().expect("initial z"));
    assert!(named["wall_stress"].as_f64().is_some(), "the written tube carries the design pressure");
    std::fs::remove_dir_all(&dir).ok();
}

/// A straight tube's drive frequency is repeated (its two bending planes), so its mode has no
/// derivatives: SLSQP refuses the start, naming the reason, while COBYLA, which needs none,
/// optimizes it and reports no KKT residual.
#[test]
fn a_repeated_drive_frequency_leaves_cobyla_without_a_kkt_residual() {
    let dir = tempfile::tempdir().expect("temp dir");
    let tube = concat!(
        "[material]\nyoungs_modulus = 2e11\nshear_modulus = 8e10\ndensity = 7800.0\n",
        "[fluid]\ndensity = 1000.0\n[section]\nouter_diameter = 0.02\ninner_diameter = 0.018\n",
        "[path]\nstart = [0.0, 0.0, 0.0]\ndirection = [1.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\n",
        "[[path.segment]]\nkind = \"straight\"\nlength = 1.0\nelements = 8\n",
        "[sensors]\nnodes = [2, 6]\ndirection = [0.0, 0.0, 1.0]\n"
    );
    std::fs::write(dir.path().join("straight.toml"), tube).expect("tube written");
    let problem = concat!(
        "tube = \"straight.toml\"\nobjective = \"maximize omega\"\nmax_evaluations = 8\n",
        "constraints = [\"length >= 0.9\"]\n[[variable]]\nname = \"segment.0.length\"\nlower = 0.8\nupper = 1.2\n"
    );
    let file = dir.path().join("problem.toml");
    std::fs::write(&file, problem).expect("problem written");
    let problem = load_problem(&file).expect("the start is analysed without derivatives");
    let error = optimize(&problem, 0, Method::Slsqp, &|_, _, _| {}).expect_err("no derivatives").to_string();
    assert!(error.contains("repeated"), "{error}");
    let result = optimize(&problem, 0, Method::Cobyla, &|_, _, _| {}).expect("COBYLA runs");
    assert!(result.last.x[0] < 1.0, "a shorter tube is stiffer: {:?}", result.last.x);
    assert_eq!(coriolis::design::optimize::kkt_residual(&problem.starts[0], &result.last), None);
}

/// A problem that no design meets (element 6 of this spatial tube turns by 0.369 rad whatever
/// the variables do, against `element_turn <= 0.35`): the run reports the least infeasible
/// design it saw, never one farther from feasibility than its start (SLSQP's last iterate, worst
/// constraint 0.76 against the start's 0.052, was reported, and `--write-infeasible` wrote it).
#[test]
fn an_unreachable_problem_reports_its_least_infeasible_design() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(dir.path().join("a1.toml"), UNREACHABLE_TUBE).expect("tube written");
    let file = dir.path().join("unreachable.toml");
    std::fs::write(&file, UNREACHABLE_PROBLEM).expect("problem written");
    let problem = load_problem(&file).expect("problem");
    for method in [Method::Slsqp, Method::Cobyla] {
        let result = optimize(&problem, 0, method, &|_, _, _| {}).expect("runs");
        let (start, last) = (result.initial.worst_violation(), result.last.worst_violation());
        assert!(last > coriolis::design::optimize::FEASIBILITY_TOLERANCE, "{}: nothing is feasible", method.name());
        assert!(last <= start, "{}: reported {last:e} against the start's {start:e}", method.name());
    }
}

/// The tube of [`an_unreachable_problem_reports_its_least_infeasible_design`].
const UNREACHABLE_TUBE: &str = r#"# spatial tube A1: straight, arc, rolled arc, straight
[material]
youngs_modulus = 193e9
shear_modulus = 74e9
density = 8000.0

[fluid]
density = 1000.0
mass_flow = 0.05
viscosity = 1e-3

[section]
outer_diameter = 0.0127
inner_diameter = 0.0109

[path]
start = [0.0, 0.0, 0.0]
direction = [0.0, 0.0, 1.0]
normal = [1.0, 0.0, 0.0]

[[path.segment]]
kind = "straight"
length = 0.15
elements = 3

[[path.segment]]
kind = "arc"
radius = 0.06
angle = 120.0
elements = 6

[[path.segment]]
kind = "arc"
radius = 0.06
angle = 120.0
roll = 60.0
elements = 6

[[path.segment]]
kind = "straight"
length = 0.15
elements = 3

[sensors]
nodes = [5, 13]
direction = [0.0, 1.0, 0.0]

[[shape.node]]
index = 7
offset = [0.001, 0.0, -0.001]
rotation = [0.0, 0.02, 0.0]
"#;

/// Its problem.
const UNREACHABLE_PROBLEM: &str = r#"tube = "a1.toml"
objective = "maximize z"
max_evaluations = 60
constraints = [
  "omega >= 700",
  "sensor_amplitude >= 0.8 * start",
  "element_turn <= 0.35",
  "bend_radius_per_diameter >= 3",
  "pressure_drop <= 1.5 * start",
  "length == start",
  "outlet.z <= 0.5",
  "mode_separation >= 0.1",
]

[[variable]]
name = "segment.0.length"
lower = 0.1
upper = 0.25

[[variable]]
name = "segment.3.length"
lower = 0.1
upper = 0.25

[[variable]]
name = "segment.1.radius"
lower = 0.04
upper = 0.09

[[variable]]
name = "node.7.x"
bounds = "position"
lower = 0.0
upper = 0.12

[[variable]]
name = "node.7.z"
bounds = "position"
lower = 0.15
upper = 0.3

[[variable]]
name = "node.8.rot_*"
lower = -0.2
upper = 0.2

[[variable]]
name = "outer_diameter"
lower = 0.0115
upper = 0.014
"#;

/// The optimized design carries what `analyze` would warn of, not the sensors' warnings alone:
/// a U whose bend turns each of its 4 elements by 45 degrees is warned of as an optimum would
/// be (optimize printed no warning for a final design whose elements turned by 40 degrees).
#[test]
fn the_final_design_has_the_warnings_of_its_analysis() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
    let nominal = coriolis::load_tube(std::path::Path::new(file)).expect("fixture");
    let mut coarse = nominal.clone();
    coarse.path.segments[1].elements = 4;
    coarse.sensors.nodes = [2, 6];
    let warnings = coriolis::design::criteria::design_warnings(&coarse, 1e-3);
    assert!(warnings.iter().any(|w| w.contains("turn by 45.0 deg")), "{warnings:?}");
    let fine = coriolis::design::criteria::design_warnings(&nominal, 1e-3);
    assert!(fine.is_empty(), "{fine:?}");
}

/// A criterion that the optimized design no longer has is reported as absent, not refused:
/// shortening the U's legs until nothing comes back towards another part leaves no clearance,
/// and the run, feasible under `clearance_per_diameter >= 2`, ended in exit 1 ("the result
/// holds a non-finite number at /final/criteria/clearance_per_diameter") with nothing written.
#[test]
fn a_criterion_the_optimum_lacks_is_reported_absent() {
    let dir = std::env::temp_dir().join(format!("coriolis-absent-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let problem = dir.join("shorter.toml");
    let tube = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
    let text = format!(
        "tube = {tube:?}\nobjective = \"minimize length\"\nmax_evaluations = 30\n\
         constraints = [\"clearance_per_diameter >= 2\", \"outlet == start\"]\n\
         [[variable]]\nname = \"segment.0.length\"\nlower = 0.02\nupper = 0.6\n\
         [[variable]]\nname = \"segment.2.length\"\nlower = 0.02\nupper = 0.6\n"
    );
    std::fs::write(&problem, text).expect("problem");
    let (report, _, output) = optimize_to_file(problem.to_str().expect("path"), "absent-run");
    assert!(report["initial"]["criteria"]["clearance_per_diameter"].is_number(), "{}", report["initial"]);
    assert!(report["final"]["criteria"].get("clearance_per_diameter").is_none(), "{}", report["final"]);
    assert!(output.exists(), "the optimized tube was written");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["optimize".as_ref(), problem.as_os_str(), "--quiet".as_ref()])
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && text.contains("the optimized design has none"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `--compare` sets the methods side by side by the objective's final value over the start's
/// (it showed z for every problem: a pressure-drop minimization read 1.07 on the worse method).
#[test]
fn compare_ranks_the_methods_by_the_objective() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coriolis"))
        .args(["optimize", PROBLEM, "--compare", "--quiet"])
        .output()
        .expect("runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("final time_lag / start"), "{text}");
    let report = coriolis_json(&["optimize".as_ref(), PROBLEM.as_ref(), "--compare".as_ref(), "--json".as_ref()]);
    for method in ["slsqp", "cobyla"] {
        let lag = |at: &str| report[method][at]["time_lag_s2_per_kg"].as_f64().expect("time lag");
        let row = text.lines().find(|l| l.starts_with(method) && l.split_whitespace().count() == 5).expect("row");
        let shown: f64 = row.split_whitespace().nth(1).expect("ratio").parse().expect("number");
        assert!((shown - lag("final") / lag("initial")).abs() < 1e-4, "{method}: {row}");
    }
}
