//! Fuzz tests of the `coriolis` command line. Seeded proptest strategies mutate the bundled tube
//! fixture and the two problem files (deleted, unknown and retyped keys, extreme numbers, short
//! and long arrays, bad sensor nodes, byte edits), and a table abuses the arguments (sweep steps
//! and ranges, mode counts, pressure flows, closed stdout, outputs onto inputs). Each mutant runs
//! through analyze (text, --json, --gradients --json), gradcheck and sweep, or optimize, in a
//! scratch directory, under `ulimit -v` and a wall-time limit. Every run must:
//!
//! 1. not panic (no exit 101, no "panicked" or "RUST_BACKTRACE" on stderr);
//! 2. with exit 0, print no `nan`, `inf` or `infinity` word and, with --json, no JSON null;
//! 3. on a non-zero exit, print a line starting with `error:` on stderr, name the input file (not required of
//!    clap's usage errors, exit 2) and, separately checked, name the mutated key or argument
//!    (its last component; for keys under `path` the sensor keys the path decides also count;
//!    gradcheck's "some derivative checks failed" is exempt from the key check);
//! 4. finish within the time limit and not die on a signal (an allocation failure under the
//!    memory limit is an "out of memory abort");
//! 5. leave every input file's bytes unchanged.
//!
//! `FUZZ_COLLECT=1` runs every case and writes all failures to `fuzz_failures.txt` instead of
//! failing; `FUZZ_SCALE=N` multiplies the number of cases.

mod fuzz_support;

use fuzz_support::mutate::{self, ByteEdit, Edit, KeyPath, Step};
use fuzz_support::{Log, Run, Scratch, LEGS_PROBLEM, SHAPED_FIXTURE, TUBE_FIXTURE, UTUBE_PROBLEM};
use proptest::prelude::*;
use proptest::sample::{select, Index};
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed, TestRunner};
use toml::{Table, Value};

/// The proptest seed; each test XORs in its own salt.
const SEED: u64 = 0x636f_7269_6f6c_6973;

/// Extreme values for every float leaf.
const FLOATS: &[f64] = &[
    0.0,
    -0.0,
    -1.0,
    1e308,
    -1e308,
    5e-324,
    1e-300,
    1e155,
    1e15,
    1e-15,
    f64::MAX,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];
/// Extreme values for every integer leaf (`elements`, `nodes`, `mode`, `max_evaluations`).
const INTEGERS: &[i64] = &[0, -1, -5, 1, 2, 2001, 1 << 31, 1 << 32, i64::MAX, i64::MIN];

fn cases(n: u32) -> u32 {
    n * std::env::var("FUZZ_SCALE").ok().and_then(|s| s.parse().ok()).unwrap_or(1)
}

/// `n` values of `strategy` from the fixed seed (no shrinking: every case is run and judged).
fn sample<S: Strategy>(strategy: S, n: u32, salt: u64) -> Vec<S::Value> {
    let config = Config {
        cases: n,
        rng_seed: RngSeed::Fixed(SEED ^ salt),
        failure_persistence: None,
        max_shrink_iters: 0,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config);
    (0..n).map(|_| strategy.new_tree(&mut runner).expect("strategy generates").current()).collect()
}

fn parse(file: &str) -> Table {
    std::fs::read_to_string(file).expect("fixture readable").parse().expect("fixture is TOML")
}

fn strings(args: &[&str]) -> Vec<String> {
    args.iter().map(|s| s.to_string()).collect()
}

/// `args` with the scratch paths replaced by their placeholders, for the report.
fn label(args: &[String], dir: &std::path::Path) -> String {
    let dir = format!("{}/", dir.display());
    args.iter().map(|a| a.replace(&dir, "")).collect::<Vec<_>>().join(" ")
}

fn dedup(mut keys: Vec<String>) -> Vec<String> {
    keys.retain(|k| !k.is_empty());
    keys.sort();
    keys.dedup();
    keys
}

/// The names an error about `edits` of a tube file may cite.
fn tube_keys(edits: &[Edit]) -> Vec<String> {
    let mut keys = Vec::new();
    for edit in edits {
        let path = edit.path();
        let name = mutate::key_name(path);
        if name == "nodes" {
            keys.push("sensor node".to_string());
        }
        keys.push(name);
        if let [Step::Key(a), Step::Key(b), Step::Index(i), ..] = path.as_slice() {
            if a == "path" && b == "segment" {
                keys.push(format!("segment[{i}]"));
            }
        }
        // The path decides the node count and the plane, which the sensor keys are checked against.
        if matches!(path.first(), Some(Step::Key(k)) if k == "path") {
            keys.extend(["sensors.nodes".to_string(), "sensors.direction".to_string()]);
        }
    }
    dedup(keys)
}

/// The names an error about `edits` of a problem file may cite: the key, its variable or
/// constraint, or the text put there (a bad name or tube file is cited by its value).
fn problem_keys(edits: &[Edit]) -> Vec<String> {
    let mut keys = Vec::new();
    for edit in edits {
        let path = edit.path();
        keys.push(mutate::key_name(path));
        if let [Step::Key(k), Step::Index(i), ..] = path.as_slice() {
            keys.push(format!("{k}[{i}]"));
        }
        if let Edit::Set(_, Value::String(s)) = edit {
            keys.push(s.trim().to_string());
        }
    }
    dedup(keys)
}

/// Run the tube commands on a tube file with these bytes.
fn tube_case(log: &Log, bytes: &[u8], mutation: &str, keys: &[String], json: bool) {
    let scratch = Scratch::new();
    let tube = scratch.write("mutant.toml", bytes);
    let t = tube.display().to_string();
    let json_flag: &[&str] = if json { &["--json"] } else { &[] };
    let commands: [Vec<&str>; 5] = [
        vec!["analyze", &t],
        vec!["analyze", &t, "--json"],
        vec!["analyze", &t, "--gradients", "--json"],
        [&["gradcheck", &t, "--params", "outer_diameter,node.8.y", "--criteria", "omega,z"], json_flag].concat(),
        [&["sweep", &t, "--param", "outer_diameter", "--steps", "3"], json_flag].concat(),
    ];
    for args in commands {
        let mut keys = keys.to_vec();
        // The node or parameter may not exist on the mutated tube.
        if !keys.is_empty() && matches!(args[0], "gradcheck" | "sweep") {
            keys.push("--param".to_string());
        }
        let args = strings(&args);
        let run = Run {
            command: label(&args, &scratch.dir),
            json: args.iter().any(|a| a == "--json"),
            args,
            dir: &scratch.dir,
            inputs: vec![tube.clone()],
            file: Some("mutant.toml".to_string()),
            keys,
            close_stdout: false,
        };
        log.check(&run, mutation);
    }
}

/// Run the tube commands on the fixture with `edits`.
fn tube_edit_case(log: &Log, base: &Table, edits: &[Edit], json: bool) {
    let mutation = edits.iter().map(Edit::describe).collect::<Vec<_>>().join("; ");
    match mutate::mutated_text(base, edits) {
        Some(text) => tube_case(log, text.as_bytes(), &mutation, &tube_keys(edits), json),
        None => println!("skipped (cannot be written as TOML): {mutation}"),
    }
}

/// `values` of the other TOML types than `value`'s.
fn other_types(value: &Value) -> Vec<Value> {
    let candidates = [
        Value::String("0.05".to_string()),
        Value::String(String::new()),
        Value::Boolean(true),
        Value::Array(Vec::new()),
        Value::Array(vec![Value::Float(1.0)]),
        Value::Table(Table::new()),
        Value::Float(2.5),
        Value::Integer(3),
        Value::String("spiral".to_string()),
    ];
    candidates.into_iter().filter(|c| c.type_str() != value.type_str()).collect()
}

/// Every path of `table` paired with the values it may be set to by `choose`; paths without any
/// are left out.
fn choices(table: &Table, choose: impl Fn(&KeyPath, &Value) -> Vec<Value>) -> Vec<(KeyPath, Vec<Value>)> {
    mutate::all_paths(table)
        .into_iter()
        .filter_map(|p| {
            let values = choose(&p, mutate::get(table, &p).expect("path exists"));
            (!values.is_empty()).then_some((p, values))
        })
        .collect()
}

/// Set one key to one of its choices.
fn set_one(choices: Vec<(KeyPath, Vec<Value>)>) -> impl Strategy<Value = Vec<Edit>> {
    select(choices).prop_flat_map(|(path, values)| select(values).prop_map(move |v| vec![Edit::Set(path.clone(), v)]))
}

/// Delete any key, table or entry; or add an unknown key to a table.
fn deletion(table: &Table) -> impl Strategy<Value = Vec<Edit>> {
    let paths = mutate::all_paths(table);
    let tables: Vec<KeyPath> =
        paths.iter().filter(|p| matches!(mutate::get(table, p), Some(Value::Table(_)))).cloned().collect();
    prop_oneof![
        4 => select(paths).prop_map(|p| vec![Edit::Delete(p)]),
        1 => (select(tables), select(vec!["densty", "unknown_key", "Density"])).prop_map(|(mut p, k)| {
            p.push(Step::Key(k.to_string()));
            vec![Edit::Set(p, Value::Integer(1))]
        }),
    ]
}

/// Change a leaf's (or array's) type.
fn retype(table: &Table) -> impl Strategy<Value = Vec<Edit>> {
    set_one(choices(table, |_, v| if matches!(v, Value::Table(_)) { Vec::new() } else { other_types(v) }))
}

/// An extreme number for a numeric leaf.
fn extreme(table: &Table) -> impl Strategy<Value = Vec<Edit>> {
    set_one(choices(table, |_, v| match v {
        Value::Float(_) => FLOATS.iter().map(|&x| Value::Float(x)).collect(),
        Value::Integer(_) => INTEGERS.iter().map(|&n| Value::Integer(n)).collect(),
        _ => Vec::new(),
    }))
}

/// Arrays with extra entries, too few, entries of the wrong type; vectors of extreme size.
fn arrays(table: &Table) -> impl Strategy<Value = Vec<Edit>> {
    set_one(choices(table, |_, v| {
        let Value::Array(a) = v else { return Vec::new() };
        let junk = Value::String("junk".to_string());
        let with = |extra: Vec<Value>| Value::Array(a.iter().cloned().chain(extra).collect());
        let mut out = vec![
            Value::Array(Vec::new()),
            Value::Array(a[..1].to_vec()),
            with(vec![Value::Integer(5)]),
            with(vec![junk.clone()]),
            Value::Array(a.iter().chain(a).cloned().collect()),
            Value::Array(vec![v.clone()]),
        ];
        if a.iter().all(|x| !matches!(x, Value::Table(_))) {
            let ints = [0, 1, 0, 5].map(Value::Integer);
            out.push(Value::Array(ints.into_iter().chain([junk]).collect()));
            out.push(Value::Array(a.iter().map(|x| Value::String(x.to_string())).collect()));
        }
        if a.len() == 3 {
            for vector in [
                [1e308, 1e308, 0.0],
                [1e200, 1e200, 1e200],
                [1e-300, 0.0, 0.0],
                [5e-324, 5e-324, 0.0],
                [0.0, 0.0, 0.0],
                [f64::NAN, 0.0, 0.0],
                [-1.0, -1.0, -1.0],
            ] {
                out.push(Value::Array(vector.map(Value::Float).to_vec()));
            }
        }
        out
    }))
}

/// Sensor nodes (duplicate, clamped, out of range), a sensor direction, a drive mode.
fn sensors() -> impl Strategy<Value = Vec<Edit>> {
    let nodes = vec![-5i64, -1, 0, 1, 2, 7, 8, 9, 14, 15, 16, 17, 1 << 31, i64::MAX, i64::MIN];
    let directions: Vec<[f64; 3]> = vec![
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1e-300],
        [1e308, 1e308, 1e308],
        [0.0, 0.0, 0.0],
        [f64::INFINITY, 0.0, 1.0],
        [0.3, 0.2, 1e-15],
    ];
    prop_oneof![
        3 => (select(nodes.clone()), select(nodes)).prop_map(|(i, j)| vec![Edit::set("sensors.nodes", vec![i, j])]),
        2 => select(directions).prop_map(|d| vec![Edit::set("sensors.direction", d.to_vec())]),
        1 => select(vec![2i64, 3, 6, 7, 20, 74, 75, 76]).prop_map(|m| vec![Edit::set("drive.mode", m)]),
    ]
}

/// Extra bytes to append.
const GARBAGE: &[&[u8]] = &[
    b"\n[[path.segment]]\nkind = \"straight\"\n",
    b"\n[[path.segment]]\nkind = \"arc\"\nradius = 0.15\nangle = 180.0\nelements = 12\n",
    b"\n[material]\ndensity = 1\n",
    b"\nelements = 5\n",
    b"\x00\x01\x02\x03",
    b"=",
    b"\n[[path.segment]]\nkind = \"straight\"\nlength = 1e-300\nelements = 1\n",
];

fn byte_edit() -> impl Strategy<Value = ByteEdit> {
    let special = select(vec![b'"', b'[', b']', b'=', b'\n', b'#', b'.', b'-', b'e', b'9', b'0', b',', b'{', 0, b'\\']);
    prop_oneof![
        3 => (any::<Index>(), 0u8..8).prop_map(|(at, bit)| ByteEdit::Flip { at, bit }),
        3 => (any::<Index>(), prop_oneof![special, any::<u8>()]).prop_map(|(at, byte)| ByteEdit::Insert { at, byte }),
        2 => (any::<Index>(), 1usize..20).prop_map(|(at, len)| ByteEdit::Delete { at, len }),
        1 => any::<Index>().prop_map(|at| ByteEdit::Truncate { at }),
        1 => select(GARBAGE.to_vec()).prop_map(|g| ByteEdit::Append(g.to_vec())),
        1 => any::<Index>().prop_map(|at| ByteEdit::NonUtf8 { at }),
    ]
}

#[test]
fn unmutated_inputs_pass() {
    let log = Log::new("unmutated_inputs_pass");
    let text = std::fs::read(TUBE_FIXTURE).expect("fixture");
    for json in [false, true] {
        tube_case(&log, &text, "none", &[], json);
    }
    for (base, file) in [(0, UTUBE_PROBLEM), (1, LEGS_PROBLEM)] {
        for method in ["slsqp", "cobyla", "compare"] {
            problem_case(&log, base, &parse(file), &[], method);
        }
    }
    log.finish();
}

#[test]
fn deleted_unknown_and_retyped_keys() {
    let log = Log::new("deleted_unknown_and_retyped_keys");
    let base = parse(TUBE_FIXTURE);
    for (edits, json) in sample((deletion(&base), any::<bool>()), cases(24), 1) {
        tube_edit_case(&log, &base, &edits, json);
    }
    for (edits, json) in sample((retype(&base), any::<bool>()), cases(24), 2) {
        tube_edit_case(&log, &base, &edits, json);
    }
    log.finish();
}

#[test]
fn extreme_numbers() {
    let log = Log::new("extreme_numbers");
    let base = parse(TUBE_FIXTURE);
    for (edits, json) in sample((extreme(&base), any::<bool>()), cases(48), 3) {
        tube_edit_case(&log, &base, &edits, json);
    }
    log.finish();
}

#[test]
fn arrays_and_sensors() {
    let log = Log::new("arrays_and_sensors");
    let base = parse(TUBE_FIXTURE);
    for (edits, json) in sample((arrays(&base), any::<bool>()), cases(20), 4) {
        tube_edit_case(&log, &base, &edits, json);
    }
    for (edits, json) in sample((sensors(), any::<bool>()), cases(20), 5) {
        tube_edit_case(&log, &base, &edits, json);
    }
    log.finish();
}

/// The free-form entries (`[[shape.node]]`) and the new fluid keys of the shaped U fixture,
/// deleted, retyped, pushed to extremes and resized.
#[test]
fn free_form_nodes_and_fluid_keys() {
    let log = Log::new("free_form_nodes_and_fluid_keys");
    let base = parse(SHAPED_FIXTURE);
    for (edits, json) in sample((extreme(&base), any::<bool>()), cases(24), 11) {
        tube_edit_case(&log, &base, &edits, json);
    }
    for (edits, json) in sample((retype(&base), any::<bool>()), cases(12), 12) {
        tube_edit_case(&log, &base, &edits, json);
    }
    for (edits, json) in sample((deletion(&base), any::<bool>()), cases(12), 13) {
        tube_edit_case(&log, &base, &edits, json);
    }
    for (edits, json) in sample((arrays(&base), any::<bool>()), cases(12), 14) {
        tube_edit_case(&log, &base, &edits, json);
    }
    log.finish();
}

#[test]
fn byte_edits() {
    let log = Log::new("byte_edits");
    let original = std::fs::read(TUBE_FIXTURE).expect("fixture");
    for (edits, json) in sample((proptest::collection::vec(byte_edit(), 1..4), any::<bool>()), cases(32), 6) {
        let mut bytes = original.clone();
        let done: Vec<String> = edits.iter().map(|e| e.apply(&mut bytes)).collect();
        let mutation = format!("{} => {}", done.join("; "), mutate::first_changed_line(&original, &bytes));
        tube_case(&log, &bytes, &mutation, &[], json);
    }
    log.finish();
}

/// Run optimize (text and --json) on a problem with `edits`, its tube beside it; at most 3
/// evaluations unless `max_evaluations` is what is mutated.
fn problem_case(log: &Log, base: usize, problem: &Table, edits: &[Edit], method: &str) {
    let mut all = edits.to_vec();
    if !edits.iter().any(|e| mutate::key_name(e.path()) == "max_evaluations") {
        all.push(Edit::set("max_evaluations", 3));
    }
    let name = ["optimize_utube", "optimize_legs"][base];
    let mutation = format!("{name}: {}", edits.iter().map(Edit::describe).collect::<Vec<_>>().join("; "));
    let Some(text) = mutate::mutated_text(problem, &all) else {
        println!("skipped (cannot be written as TOML): {mutation}");
        return;
    };
    let scratch = Scratch::new();
    let tube = scratch.write("sultan_hemp_utube.toml", &std::fs::read(TUBE_FIXTURE).expect("fixture"));
    let file = scratch.write("problem.toml", text.as_bytes());
    let p = file.display().to_string();
    let method_flags: &[&str] = match method {
        "cobyla" => &["--method", "cobyla"],
        "compare" => &["--compare"],
        _ => &[],
    };
    for json_flag in [&[][..], &["--json"][..]] {
        let args = strings(&[&["optimize", &p, "--quiet"], method_flags, json_flag].concat());
        let run = Run {
            command: label(&args, &scratch.dir),
            json: !json_flag.is_empty(),
            args,
            dir: &scratch.dir,
            inputs: vec![file.clone(), tube.clone()],
            file: Some("problem.toml".to_string()),
            keys: problem_keys(edits),
            close_stdout: false,
        };
        log.check(&run, &mutation);
    }
}

/// Problem-specific edits: the tube file, bounds, names, objective, constraints.
fn problem_edits(table: &Table) -> impl Strategy<Value = Vec<Edit>> {
    let variables = match table.get("variable") {
        Some(Value::Array(a)) => a.len(),
        _ => 0,
    };
    let constraints = match table.get("constraints") {
        Some(Value::Array(a)) => a.len(),
        _ => 0,
    };
    let bound =
        |i: usize, side: &str| mutate::get(table, &mutate::parse_path(&format!("variable[{i}].{side}"))).cloned();
    let swaps: Vec<Vec<Edit>> = (0..variables)
        .map(|i| {
            let (lower, upper) = (bound(i, "lower").expect("lower"), bound(i, "upper").expect("upper"));
            vec![Edit::set(&format!("variable[{i}].lower"), upper), Edit::set(&format!("variable[{i}].upper"), lower)]
        })
        .collect();
    let tubes = vec!["", "missing.toml", "sub/missing.toml", "problem.toml", ".", "/"];
    let names = vec![
        "bogus",
        "",
        "node.8.y",
        "segment.9.length",
        "segment.1.length",
        "segment.0.radius",
        "outer_diameter",
        "inner_diameter",
        "segment.1.roll",
        "segment.18446744073709551616.length",
    ];
    let objectives = vec![
        "maximize",
        "",
        "maximize bogus",
        "minimize omega",
        "maximize mode.7.omega",
        "maximise z",
        "maximize outlet",
        "minimize clearance",
    ];
    let lines = vec![
        "omega >= nan",
        "omega >= inf",
        "omega >= 1e400",
        "omega <= 0",
        "z <= -1 * start",
        "bogus >= 1",
        "omega >=",
        "omega => 5",
        "omega >= 1e308",
        "clearance >= 1e-300",
        "outlet == 2 * start",
        "mode_separation >= 1e308",
        "omega >= 150 >= 3",
        "pressure_drop <= 0 * start",
        "z == 1e-300",
    ];
    let bounds: Vec<Value> = FLOATS.iter().map(|&x| Value::Float(x)).collect();
    prop_oneof![
        2 => select(tubes).prop_map(|t| vec![Edit::set("tube", t)]),
        1 => select(swaps),
        2 => (0..variables, select(vec!["lower", "upper"]), select(bounds))
            .prop_map(|(i, side, v)| vec![Edit::set(&format!("variable[{i}].{side}"), v)]),
        2 => (0..variables, select(names)).prop_map(|(i, n)| vec![Edit::set(&format!("variable[{i}].name"), n)]),
        1 => select(objectives).prop_map(|o| vec![Edit::set("objective", o)]),
        2 => (0..=constraints, select(lines)).prop_map(|(i, l)| vec![Edit::set(&format!("constraints[{i}]"), l)]),
        2 => deletion(table),
        2 => retype(table),
        2 => extreme(table),
    ]
}

#[test]
fn problem_files() {
    let log = Log::new("problem_files");
    let bases = [parse(UTUBE_PROBLEM), parse(LEGS_PROBLEM)];
    let strategy = prop_oneof![
        problem_edits(&bases[0]).prop_map(|e| (0usize, e)),
        problem_edits(&bases[1]).prop_map(|e| (1usize, e)),
    ];
    let methods = select(vec!["slsqp", "slsqp", "cobyla", "compare"]);
    for ((base, edits), method) in sample((strategy, methods), cases(40), 7) {
        problem_case(&log, base, &bases[base], &edits, method);
    }
    log.finish();
}

/// One argument case: `TUBE` and `PROBLEM` stand for the fixture and the U-tube problem (at
/// most 3 evaluations) in the scratch directory.
struct ArgCase {
    args: Vec<String>,
    keys: Vec<&'static str>,
    close_stdout: bool,
}

fn arg(args: &str, keys: &[&'static str]) -> ArgCase {
    ArgCase { args: args.split(' ').map(str::to_string).collect(), keys: keys.to_vec(), close_stdout: false }
}

fn argument_cases() -> Vec<ArgCase> {
    let mut out = Vec::new();
    for m in ["0", "100", "101", "1000000", "4294967295", "4294967296"] {
        out.push(arg(&format!("analyze TUBE --modes {m}"), &["modes"]));
    }
    for q in ["0", "-1", "1e300", "5e-324", "1e-300", "NaN", "inf"] {
        out.push(arg(&format!("analyze TUBE --pressure-flow {q}"), &["pressure-flow"]));
    }
    let sweep = "sweep TUBE --param outer_diameter";
    for s in ["0", "1", "2", "100000000", "18446744073709551615", "18446744073709551616"] {
        out.push(arg(&format!("{sweep} --steps {s}"), &["steps"]));
    }
    for v in ["NaN", "inf", "-inf", "-5", "0", "1e300"] {
        out.push(arg(&format!("{sweep} --steps 3 --from {v}"), &["from"]));
    }
    for v in ["NaN", "inf", "-5", "1e300"] {
        out.push(arg(&format!("{sweep} --steps 3 --to {v}"), &["--to", " to "]));
    }
    out.push(arg(&format!("{sweep} --steps 3 --from 1.1 --to 0.9"), &["from"]));
    out.push(arg(&format!("{sweep} --steps 3 --from 0.5 --to 1.5"), &["outer_diameter", "from"]));
    out.push(arg("sweep TUBE --param node.8.y --steps 3 --from -5 --to 5", &["node.8.y", "from"]));
    out.push(arg("sweep TUBE --param segment.1.angle --steps 3 --from 0.1 --to 3", &["angle", "from"]));
    for p in ["node.0.x", "segment.1.roll", "bogus", "", "node.99.y"] {
        out.push(arg(&format!("sweep TUBE --param {p} --steps 3"), &["param"]));
    }
    for p in ["bogus", "node.99.x", "node.0.x", "", "segment.7.length"] {
        out.push(arg(&format!("gradcheck TUBE --params {p} --criteria omega"), &["params"]));
    }
    for c in ["bogus", "mode.7.omega", ""] {
        out.push(arg(&format!("gradcheck TUBE --params outer_diameter --criteria {c}"), &["criteria"]));
    }
    out.push(arg("optimize PROBLEM --quiet --method bogus", &["method"]));
    for closed in [
        "analyze TUBE",
        "analyze TUBE --json",
        "analyze TUBE --svg out.svg",
        "gradcheck TUBE --params outer_diameter --criteria omega --json",
        "sweep TUBE --param outer_diameter --steps 3 --json",
        "optimize PROBLEM --quiet --json",
    ] {
        out.push(ArgCase { close_stdout: true, ..arg(closed, &[]) });
    }
    // Outputs onto inputs: refusing is fine, overwriting is not.
    out.push(arg("analyze TUBE --svg TUBE", &["svg", "tube.toml"]));
    out.push(arg(&format!("{sweep} --steps 3 --csv TUBE"), &["csv", "tube.toml"]));
    out.push(arg(&format!("{sweep} --steps 3 --svg TUBE"), &["svg", "tube.toml"]));
    out.push(arg("optimize PROBLEM --quiet --output PROBLEM", &["output", "problem.toml"]));
    out.push(arg("optimize PROBLEM --quiet --output PROBLEM_TUBE", &["output", "sultan_hemp_utube.toml"]));
    out.push(arg("optimize PROBLEM --quiet --svg PROBLEM", &["svg", "problem.toml"]));
    out.push(arg("analyze TUBE --svg .", &["svg", "drawing"]));
    out.push(arg("analyze TUBE --svg /nonexistent-coriolis-dir/out.svg", &["svg", "drawing", "out.svg"]));
    out
}

#[test]
fn argument_abuse() {
    let log = Log::new("argument_abuse");
    let fixture = std::fs::read(TUBE_FIXTURE).expect("fixture");
    let mut problem = parse(UTUBE_PROBLEM);
    problem.insert("max_evaluations".to_string(), Value::Integer(3));
    let problem = toml::to_string(&problem).expect("problem as TOML");
    for case in argument_cases() {
        let scratch = Scratch::new();
        let tube = scratch.write("tube.toml", &fixture);
        let problem_tube = scratch.write("sultan_hemp_utube.toml", &fixture);
        let problem_file = scratch.write("problem.toml", problem.as_bytes());
        let uses_problem = case.args[0] == "optimize";
        let path = |p: &std::path::Path| p.display().to_string();
        let args: Vec<String> = case
            .args
            .iter()
            .map(|a| match a.as_str() {
                "TUBE" => path(&tube),
                "PROBLEM" => path(&problem_file),
                "PROBLEM_TUBE" => path(&problem_tube),
                other => other.to_string(),
            })
            .collect();
        let run = Run {
            command: label(&args, &scratch.dir),
            json: args.iter().any(|a| a == "--json"),
            args,
            dir: &scratch.dir,
            inputs: if uses_problem { vec![problem_file.clone(), problem_tube.clone()] } else { vec![tube.clone()] },
            file: Some(if uses_problem { "problem.toml" } else { "tube.toml" }.to_string()),
            keys: case.keys.iter().map(|k| k.to_string()).collect(),
            close_stdout: case.close_stdout,
        };
        log.check(&run, if case.close_stdout { "stdout closed" } else { "arguments" });
    }
    log.finish();
}
