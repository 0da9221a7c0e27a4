//! The exports for other tools: `analyze --csv DIR` (nodes, modes, mode shapes, the drive mode's
//! complex shape), `analyze --json`'s `drive_mode_shape` and mode shapes, `gradcheck --csv`.

mod common;
use std::process::Command;

fn coriolis(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_coriolis")).args(args).output().expect("coriolis runs")
}

#[test]
fn analyze_csv_files_hold_what_the_json_holds() {
    let dir = tempfile::tempdir().expect("temp dir");
    let folder = dir.path().join("exports");
    let folder_str = folder.to_str().expect("utf-8");
    let out = coriolis(&["analyze", common::FIXTURE, "--csv", folder_str, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let read = |name: &str| std::fs::read_to_string(folder.join(name)).expect("written");
    let rows = |text: &str| {
        text.lines().skip(1).map(|l| l.split(',').map(str::to_string).collect::<Vec<_>>()).collect::<Vec<_>>()
    };
    let nodes = rows(&read("nodes.csv"));
    assert_eq!(nodes.len(), 17);
    let drive = rows(&read("drive_mode_shape.csv"));
    let json_drive = value["drive_mode_shape"].as_array().expect("drive_mode_shape");
    assert_eq!(drive.len(), json_drive.len());
    for (row, entry) in drive.iter().zip(json_drive) {
        for k in 0..3 {
            let (re, im): (f64, f64) = (row[1 + k].parse().expect("number"), row[4 + k].parse().expect("number"));
            // (serde_json's parser may miss the last digit; the files and the JSON agree to it.)
            let same = |a: f64, b: f64| (a - b).abs() <= 1e-15 * a.abs().max(b.abs());
            assert!(same(re, entry["real_m_per_sqrt_kg"][k].as_f64().expect("re")), "node {}", row[0]);
            assert!(same(im, entry["imaginary_m_per_sqrt_kg"][k].as_f64().expect("im")), "node {}", row[0]);
        }
    }
    // The sensor's flow-induced (imaginary) motion is what the phase of eq. (18) divides.
    let sensor = &json_drive[2];
    let phase = sensor["imaginary_m_per_sqrt_kg"][2].as_f64().expect("im")
        / sensor["real_m_per_sqrt_kg"][2].as_f64().expect("re");
    assert!(phase.abs() > 0.0 && phase.abs() < 1e-3, "{phase}");
    let modes = rows(&read("modes.csv"));
    assert_eq!(modes.len(), 6);
    let shapes = rows(&read("mode_shapes.csv"));
    assert_eq!(shapes.len(), 6 * 17);
    let first = value["modes"][0]["shape_m_per_sqrt_kg"][8][2].as_f64().expect("apex motion of mode 1");
    let csv_value = shapes[8][4].parse::<f64>().expect("number");
    assert!((csv_value - first).abs() <= 1e-15 * first.abs(), "{csv_value} vs {first}");
    assert!(first.abs() > 0.0, "mode 1 moves the apex out of the plane");
}

#[test]
fn gradcheck_csv_has_a_row_per_json_row_and_outputs_never_replace_the_tube() {
    let dir = tempfile::tempdir().expect("temp dir");
    let file = dir.path().join("rows.csv");
    let file_str = file.to_str().expect("utf-8");
    let out =
        coriolis(&["gradcheck", common::FIXTURE, "--params", "outer_diameter,node.5.y", "--csv", file_str, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let text = std::fs::read_to_string(&file).expect("written");
    assert_eq!(text.lines().count() - 1, value["rows"].as_array().expect("rows").len());
    let header: Vec<&str> = text.lines().next().expect("header").split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (pass, imprecise) = (column("pass"), column("imprecise"));
    for line in text.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{line}");
        assert_eq!((cells[pass], cells[imprecise]), ("true", "false"), "{line}");
    }
    let refused = coriolis(&["gradcheck", common::FIXTURE, "--params", "outer_diameter", "--csv", common::FIXTURE]);
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--csv"), "{}", String::from_utf8_lossy(&refused.stderr));
}

/// A criterion the tube does not have (the bend radius of a straight tube, the clearance of a
/// tube that never comes back towards itself) is reported as none, not as an infinite number.
#[test]
fn a_criterion_the_tube_lacks_reads_none_not_inf() {
    let fixture = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/stainless_spatial.toml");
    let out = coriolis(&["analyze", fixture]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("smallest clearance       none"), "{text}");
    assert!(text.contains("smallest bend radius     0.0499"), "{text}");
    let numbers = text.split(|c: char| c.is_whitespace() || c == ',' || c == '(' || c == ')');
    assert!(!numbers.into_iter().any(|w| ["inf", "-inf", "NaN"].contains(&w)), "{text}");
}

/// `optimize --svg` draws the start and each method's optimum, captioned with the objective:
/// it captioned z whatever the objective, and with `--compare` drew SLSQP's optimum alone.
#[test]
fn optimize_svg_shows_the_objective_and_every_compared_method() {
    let dir = tempfile::tempdir().expect("temp dir");
    let problem = dir.path().join("problem.toml");
    let body = "objective = \"minimize pressure_drop\"\npressure_mass_flow = 1.0\nmax_evaluations = 12\n\
        constraints = [\"omega >= 150\"]\n[[variable]]\nname = \"segment.0.length\"\nlower = 0.2\nupper = 0.9\n";
    std::fs::write(&problem, format!("tube = {:?}\n{body}", common::FIXTURE)).expect("write");
    let drawing = dir.path().join("shapes.svg");
    let args = ["optimize", problem.to_str().expect("utf-8"), "--quiet", "--compare", "--svg"];
    let out = coriolis(&[&args[..], &[drawing.to_str().expect("utf-8")]].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let svg = std::fs::read_to_string(&drawing).expect("drawn");
    for title in
        ["initial: pressure_drop = ", "optimized (slsqp): pressure_drop = ", "optimized (cobyla): pressure_drop = "]
    {
        assert!(svg.contains(title), "no `{title}` in the drawing");
    }
    assert!(!svg.contains("z = "), "the objective is the pressure drop");
    // The JSON names the objective, and the bound the shortest leg sits on.
    let out = coriolis(&[&args[..4], &["--json"]].concat());
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(report["slsqp"]["objective"], "minimize pressure_drop", "{report}");
    assert_eq!(report["slsqp"]["objective_unit"], "Pa");
    assert_eq!(report["slsqp"]["active_bounds"][0], serde_json::json!({"name": "segment.0.length", "side": "lower"}));
    assert!(report["slsqp"]["reference_start"].as_str().is_some_and(|s| s.ends_with("sultan_hemp_utube.toml")));
}

#[test]
fn analyze_json_says_the_designs_warnings_on_standard_error_too() {
    // A flow far from small for the tube: the report warns that omega and z are the small-flow
    // model's. A script reading the JSON must see it on standard error as the text report's
    // reader sees it on standard output.
    let dir = tempfile::tempdir().expect("temp dir");
    let fixture = std::fs::read_to_string(common::FIXTURE).expect("fixture");
    let tube = dir.path().join("large_flow.toml");
    std::fs::write(&tube, fixture.replace("mass_flow = 1e-3 ", "mass_flow = 300.0 ")).expect("written");
    let tube = tube.to_str().expect("utf-8");
    let out = coriolis(&["analyze", tube, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let warnings = value["criteria"]["warnings"].as_array().expect("criteria.warnings");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(warnings.iter().any(|w| w.as_str().is_some_and(|w| w.contains("the flow is not small"))));
    for warning in warnings {
        let warning = warning.as_str().expect("text");
        assert!(stderr.contains(&format!("warning: {tube}: {warning}")), "{warning}\nnot in\n{stderr}");
    }
    // The text report lists them once, on standard output.
    let text = coriolis(&["analyze", tube]);
    assert!(!String::from_utf8_lossy(&text.stderr).contains("the flow is not small"));
    assert!(String::from_utf8_lossy(&text.stdout).contains("WARNING: at Q = 3e2 kg/s"));
}

#[test]
fn every_json_criterion_value_has_its_unit() {
    let out = coriolis(&["analyze", common::FIXTURE, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let keys = |v: &serde_json::Value| v.as_object().expect("a map").keys().cloned().collect::<Vec<_>>();
    let criteria = &value["criteria"];
    assert_eq!(keys(&criteria["by_name"]), keys(&criteria["units"]));
    let units = &criteria["units"];
    for (name, unit) in [("z", "rad s/kg"), ("omega", "rad/s"), ("element_turn", "rad"), ("frequency_ratio", "1")] {
        assert_eq!(units[name], unit, "{name}");
    }
    let problem = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/optimize_legs.toml");
    let out = coriolis(&["optimize", problem, "--json", "--quiet"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let value: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for design in ["initial", "final"] {
        let summary = &value[design];
        assert_eq!(keys(&summary["criteria"]), keys(&summary["criteria_units"]), "{design}");
        assert!(!keys(&summary["criteria"]).is_empty(), "{design}");
        for (name, unit) in summary["criteria_units"].as_object().expect("a map") {
            assert_eq!(units[name], *unit, "{design}: {name}");
        }
    }
}
