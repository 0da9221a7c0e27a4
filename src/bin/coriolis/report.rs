//! Readable and JSON reports of an analysis.

use coriolis::design::optimize::{Evaluation, OptimizationResult, FEASIBILITY_TOLERANCE};
use coriolis::design::problem::Problem;
use coriolis::design::{Criteria, Criterion};
use coriolis::geometry::SegmentShape;
use coriolis::sensitivity::check::{
    GradientCheck, DIFFERENCE_NOISE_MARGIN, DIFFERENCE_TOLERANCE, EXACT_NOISE_MARGIN, EXACT_TOLERANCE,
};
use coriolis::sensitivity::sweep::SweepPoint;
use coriolis::sensitivity::Parameter;
use coriolis::{Analysis, Tube};
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::Path;

/// Round rounding noise of unit vectors to zero for printing (avoids `-0.0000`).
pub fn tidy(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        0.0
    } else {
        x
    }
}

/// Role of a node for the node table.
fn node_note(tube: &Tube<f64>, analysis: &Analysis, node: usize) -> &'static str {
    let last = analysis.mesh.nodes.len() - 1;
    if node == 0 {
        "inlet clamp"
    } else if node == last {
        "outlet clamp"
    } else if tube.sensors.nodes.contains(&node) {
        "sensor"
    } else {
        ""
    }
}

fn segment_label(tube: &Tube<f64>, index: usize) -> String {
    match tube.path.segments[index].shape {
        SegmentShape::Straight { length } => format!("straight, length {length} m"),
        SegmentShape::Arc { radius, angle, roll } => {
            format!("arc, radius {radius} m, angle {:.4} deg, roll {:.4} deg", angle.to_degrees(), roll.to_degrees())
        }
    }
}

/// Centreline length: the sum of the element initial lengths (m).
fn centreline_length(analysis: &Analysis) -> f64 {
    analysis.element_lengths.iter().sum()
}

/// The readable report.
pub fn text(file: &Path, tube: &Tube<f64>, a: &Analysis, criteria: &Criteria) -> String {
    let mut out = String::new();
    let m = &tube.material;
    let _ = writeln!(out, "Tube {}", file.display());
    let _ = writeln!(
        out,
        "  material: E = {:.4e} Pa, G = {:.4e} Pa, rho = {} kg/m^3",
        m.youngs_modulus, m.shear_modulus, m.density
    );
    let _ = writeln!(
        out,
        "  fluid: rho = {} kg/m^3, mass flow for the phase computation Q = {:e} kg/s",
        tube.fluid.density, tube.fluid.mass_flow
    );
    let plane = if a.planar {
        format!(
            "planar, normal [{:.4}, {:.4}, {:.4}]",
            tidy(a.reference_axis[0]),
            tidy(a.reference_axis[1]),
            tidy(a.reference_axis[2])
        )
    } else {
        "not planar".to_string()
    };
    let _ = writeln!(
        out,
        "  {} segments, {} elements, {} nodes, {} DOFs, centreline length {:.6} m, {plane}",
        tube.path.segments.len(),
        a.element_lengths.len(),
        a.mesh.nodes.len(),
        a.dofs,
        centreline_length(a)
    );
    for (i, s) in tube.path.segments.iter().enumerate() {
        let _ = writeln!(
            out,
            "  segment {i}: {}, {} elements, D = {:.6} mm, d = {:.6} mm",
            segment_label(tube, i),
            s.elements,
            s.section.outer_diameter * 1e3,
            s.section.inner_diameter * 1e3
        );
    }
    let _ = writeln!(out, "\nNodes (positions in m)");
    let _ = writeln!(out, "  {:>5} {:>11} {:>11} {:>11}  note", "node", "x", "y", "z");
    for (i, node) in a.mesh.nodes.iter().enumerate() {
        let p = node.position;
        let _ = writeln!(out, "  {i:>5} {:>11.6} {:>11.6} {:>11.6}  {}", p[0], p[1], p[2], node_note(tube, a, i));
    }
    let d = tube.sensors.direction;
    let _ = writeln!(
        out,
        "\nDrive mode {} ({}){}",
        a.drive_mode,
        a.modes.get(a.drive_mode - 1).map_or("", |s| s.kind.label()),
        if a.drive_repeated { ", a repeated frequency: the mode moving the sensors along their axis" } else { "" }
    );
    let _ = writeln!(out, "  omega             {:.6} rad/s  ({:.6} Hz)", a.omega, a.frequency_hz());
    let _ = writeln!(out, "  sensitivity z     {:.6e} rad s/kg  (phase difference per unit mass flow)", a.sensitivity);
    let _ = writeln!(out, "  time lag z/omega  {:.6e} s^2/kg  (sensor time lag per kg/s of flow)", a.time_lag());
    let _ = writeln!(
        out,
        "  sensors: nodes {} and {} along [{:.4}, {:.4}, {:.4}]; node {} leads; theta = {:.6e} rad at Q = {:e} kg/s",
        tube.sensors.nodes[0],
        tube.sensors.nodes[1],
        tidy(d[0]),
        d[1] + 0.0,
        d[2] + 0.0,
        a.leading_sensor,
        a.phase_difference,
        tube.fluid.mass_flow
    );
    let _ = writeln!(out, "\nLowest modes (zero flow)");
    let _ = writeln!(out, "  {:>3} {:>14} {:>12}  kind", "#", "omega (rad/s)", "f (Hz)");
    for (i, mode) in a.modes.iter().enumerate() {
        let marker = if i + 1 == a.drive_mode { "  <- drive" } else { "" };
        let f = mode.omega / (2.0 * std::f64::consts::PI);
        let _ = writeln!(out, "  {:>3} {:>14.4} {:>12.4}  {}{marker}", i + 1, mode.omega, f, mode.kind.label());
    }
    let c = criteria;
    let (lo, hi, extent) = (c.envelope_min, c.envelope_max, c.envelope_extent());
    let _ = writeln!(out, "\nDesign criteria");
    let _ = writeln!(out, "  centreline length        {:.6} m", c.centreline_length);
    let _ = writeln!(
        out,
        "  envelope                 x {:.4}..{:.4}, y {:.4}..{:.4}, z {:.4}..{:.4} m (extent {:.4} x {:.4} x {:.4} m)",
        lo[0], hi[0], lo[1], hi[1], lo[2], hi[2], extent[0], extent[1], extent[2]
    );
    let _ = writeln!(out, "  smallest bend radius     {:.6} m", c.smallest_bend_radius);
    let _ = writeln!(
        out,
        "  smallest clearance       {:.6} m (between parts of the tube far apart along it)",
        c.smallest_clearance
    );
    if let (Some((mode, omega)), Some(ratio)) = (c.coriolis_mode, c.frequency_ratio) {
        let _ =
            writeln!(out, "  Coriolis mode            {mode} at {omega:.4} rad/s, {ratio:.4} x the drive frequency");
    }
    let dp = &c.pressure_drop;
    let _ = writeln!(
        out,
        "  pressure drop            {:.6e} Pa at Q = {:e} kg/s, viscosity {:e} Pa s ({}, Re = {:.1})",
        dp.pascal,
        dp.mass_flow,
        tube.fluid.viscosity,
        dp.regime.label(),
        dp.reynolds
    );
    if let Some(distance) = c.nearest_mode_distance {
        let _ = writeln!(out, "  nearest other mode       {:.2} % from the drive frequency", 100.0 * distance);
    }
    out
}

/// Infinite values (no bend, no clearance) as JSON null.
fn finite(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn criteria_json(c: &Criteria) -> Value {
    let v = |x: nalgebra::Vector3<f64>| json!([x[0], x[1], x[2]]);
    json!({
        "centreline_length_m": c.centreline_length,
        "envelope_min_m": v(c.envelope_min),
        "envelope_max_m": v(c.envelope_max),
        "envelope_extent_m": v(c.envelope_extent()),
        "smallest_bend_radius_m": finite(c.smallest_bend_radius),
        "smallest_clearance_m": finite(c.smallest_clearance),
        "coriolis_mode": c.coriolis_mode.map(|(mode, _)| mode),
        "coriolis_mode_omega_rad_s": c.coriolis_mode.map(|(_, omega)| omega),
        "frequency_ratio": c.frequency_ratio,
        "nearest_mode_relative_distance": c.nearest_mode_distance,
        "pressure_drop_pa": c.pressure_drop.pascal,
        "pressure_drop_mass_flow_kg_s": c.pressure_drop.mass_flow,
        "reynolds_number": c.pressure_drop.reynolds,
        "flow_regime": c.pressure_drop.regime.label(),
        "by_name": c.named.iter().map(|(k, v)| (k.name(), finite(*v))).collect::<serde_json::Map<_, _>>(),
    })
}

/// The JSON report (SI units; key suffixes name them).
pub fn json(file: &Path, tube: &Tube<f64>, a: &Analysis, criteria: &Criteria) -> Value {
    let nodes: Vec<Value> = a
        .mesh
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| {
            json!({
                "index": i,
                "position_m": [n.position[0], n.position[1], n.position[2]],
                "role": node_note(tube, a, i),
            })
        })
        .collect();
    let elements: Vec<Value> = a
        .element_lengths
        .iter()
        .enumerate()
        .map(|(i, l0)| {
            let section = a.mesh.sections[i];
            json!({
                "index": i,
                "nodes": [i, i + 1],
                "segment": a.mesh.segment_of_element[i],
                "initial_length_m": l0,
                "outer_diameter_m": section.outer_diameter,
                "inner_diameter_m": section.inner_diameter,
            })
        })
        .collect();
    let modes: Vec<Value> = a
        .modes
        .iter()
        .map(|m| {
            json!({
                "omega_rad_s": m.omega,
                "frequency_hz": m.omega / (2.0 * std::f64::consts::PI),
                "kind": m.kind.label(),
                "axis_share": m.axis_share,
            })
        })
        .collect();
    json!({
        "file": file.display().to_string(),
        "omega_rad_s": a.omega,
        "frequency_hz": a.frequency_hz(),
        "sensitivity_rad_s_per_kg": a.sensitivity,
        "time_lag_s2_per_kg": a.time_lag(),
        "phase_difference_rad": a.phase_difference,
        "mass_flow_kg_s": tube.fluid.mass_flow,
        "leading_sensor": a.leading_sensor,
        "sensors": { "nodes": tube.sensors.nodes, "direction": [tube.sensors.direction[0], tube.sensors.direction[1], tube.sensors.direction[2]] },
        "drive_mode": a.drive_mode,
        "drive_repeated": a.drive_repeated,
        "planar": a.planar,
        "centreline_length_m": centreline_length(a),
        "modes": modes,
        "criteria": criteria_json(criteria),
        "nodes": nodes,
        "elements": elements,
        "dofs": a.dofs,
    })
}

/// The readable gradient-check table.
pub fn gradcheck_text(file: &Path, check: &GradientCheck) -> String {
    let mut out = format!("Gradient check of {}\n", file.display());
    let _ = writeln!(out, "{:<26} {:>14} {:>10}  unit", "criterion", "value", "rounding");
    for n in &check.nominal {
        let _ = writeln!(out, "{:<26} {:>14.6e} {:>10.1e}  {}", n.quantity, n.value, n.rounding, n.unit);
    }
    if !check.skipped.is_empty() {
        let _ = writeln!(out, "not checked (this tube has none): {}", check.skipped.join(", "));
    }
    let _ = writeln!(
        out,
        "tolerances: |hand - dual| <= {EXACT_TOLERANCE:e} relative (or {EXACT_NOISE_MARGIN} x the rounding of an exact \
         derivative), |hand or dual - fd| <= {DIFFERENCE_TOLERANCE:e} relative (or {DIFFERENCE_NOISE_MARGIN} x the rounding \
         of the difference); derivatives in the criterion's unit per SI unit of the parameter; a least or largest \
         value is differentiated through its active member"
    );
    let _ = writeln!(
        out,
        "{:<32} {:<26} {:>14} {:>14} {:>14} {:>10} {:>9} {:>9} {:>9}  verdict",
        "parameter", "criterion", "hand", "dual", "fd", "fd step", "hand/dual", "hand/fd", "dual/fd"
    );
    for r in &check.rows {
        let _ = writeln!(
            out,
            "{:<32} {:<26} {:>14.6e} {:>14.6e} {:>14.6e} {:>10.2e} {:>9.1e} {:>9.1e} {:>9.1e}  {}",
            format!("{} ({})", r.parameter, r.unit),
            r.quantity,
            r.hand,
            r.dual,
            r.fd,
            r.fd_step,
            r.rel_hand_dual,
            r.rel_hand_fd,
            r.rel_dual_fd,
            if r.pass { "PASS" } else { "FAIL" }
        );
    }
    let failed = check.rows.iter().filter(|r| !r.pass).count();
    // The last line in the form "word: N passed, N failed" that test reports close with.
    let _ = writeln!(out, "gradcheck: {} passed, {failed} failed", check.rows.len() - failed);
    out
}

/// Hand-derived gradients of the criteria over the shape parameters.
pub struct Gradients {
    /// The parameters (rows).
    pub parameters: Vec<Parameter>,
    /// The criteria (columns).
    pub criteria: Vec<Criterion>,
    /// `table[parameter][criterion]`, SI per SI unit of the parameter.
    pub table: Vec<Vec<f64>>,
}

/// The criteria the readable gradient table shows.
const GRADIENT_COLUMNS: [Criterion; 5] =
    [Criterion::Omega, Criterion::Sensitivity, Criterion::TimeLag, Criterion::PressureDrop, Criterion::Length];

/// The readable gradient table: one row per parameter, the columns of [`GRADIENT_COLUMNS`].
pub fn gradients_text(g: &Gradients) -> String {
    let columns: Vec<usize> = GRADIENT_COLUMNS.iter().filter_map(|c| g.criteria.iter().position(|k| k == c)).collect();
    let mut out = String::from(
        "\nGradients (hand-derived; per m, or per rad for angles and rotations; --json has every criterion)\n",
    );
    let _ = write!(out, "{:<32}", "parameter");
    for &j in &columns {
        let c = g.criteria[j];
        let _ = write!(out, " {:>22}", format!("d {} ({})", c.name(), c.unit()));
    }
    out.push('\n');
    for (p, row) in g.parameters.iter().zip(&g.table) {
        let _ = write!(out, "{:<32}", format!("{} ({})", p.name(), p.unit()));
        for &j in &columns {
            let _ = write!(out, " {:>22.6e}", row[j]);
        }
        out.push('\n');
    }
    out
}

/// The gradients as JSON: a list of `{parameter, unit, derivatives: {criterion: value}}`.
pub fn gradients_json(g: &Gradients) -> Value {
    let rows: Vec<Value> = g
        .parameters
        .iter()
        .zip(&g.table)
        .map(|(p, row)| {
            let derivatives: serde_json::Map<String, Value> =
                g.criteria.iter().zip(row).map(|(c, d)| (c.name(), json!(d))).collect();
            json!({ "parameter": p.name(), "unit": p.unit(), "derivatives": derivatives })
        })
        .collect();
    json!(rows)
}

/// The gradient check as JSON: `{"criteria": [...], "skipped", "rows": [...], "all_pass"}`.
pub fn gradcheck_json(check: &GradientCheck) -> Value {
    let rows: Vec<Value> = check
        .rows
        .iter()
        .map(|r| {
            json!({
                "parameter": r.parameter,
                "unit": r.unit,
                "quantity": r.quantity,
                "quantity_unit": r.quantity_unit,
                "hand": r.hand,
                "dual": r.dual,
                "fd": r.fd,
                "fd_step": r.fd_step,
                "rel_hand_dual": r.rel_hand_dual,
                "rel_hand_fd": r.rel_hand_fd,
                "rel_dual_fd": r.rel_dual_fd,
                "pass": r.pass,
            })
        })
        .collect();
    let criteria: Vec<Value> = check
        .nominal
        .iter()
        .map(|n| json!({ "quantity": n.quantity, "unit": n.unit, "value": n.value, "rounding": n.rounding }))
        .collect();
    json!({
        "criteria": criteria,
        "skipped": check.skipped,
        "rows": rows,
        "all_pass": check.rows.iter().all(|r| r.pass),
    })
}

fn slope(x: Option<f64>) -> String {
    x.map_or_else(String::new, |v| format!("{v:e}"))
}

/// The sweep as CSV (SI units; the slopes are empty at the ends).
pub fn sweep_csv(parameter: &Parameter, points: &[SweepPoint]) -> String {
    let unit = parameter.unit();
    let mut out = format!(
        "factor,value_{unit},omega_rad_s,d_omega_per_{unit},d_omega_difference_per_{unit},z_rad_s_per_kg,dz_per_{unit},dz_difference_per_{unit}\n"
    );
    for p in points {
        let _ = writeln!(
            out,
            "{},{:e},{:e},{:e},{},{:e},{:e},{}",
            p.factor,
            p.value,
            p.omega,
            p.d_omega,
            slope(p.d_omega_difference),
            p.z,
            p.d_z,
            slope(p.d_z_difference)
        );
    }
    out
}

/// The readable sweep table.
pub fn sweep_text(file: &Path, parameter: &Parameter, points: &[SweepPoint]) -> String {
    let unit = parameter.unit();
    let mut out = format!("Sweep of {} ({unit}) on {}\n", parameter.name(), file.display());
    let _ = writeln!(
        out,
        "{:>7} {:>13} {:>12} {:>14} {:>14} {:>13} {:>14} {:>14}",
        "factor", "value", "omega", "domega/dp", "difference", "z", "dz/dp", "difference"
    );
    let _ = writeln!(
        out,
        "{:>7} {:>13} {:>12} {:>14} {:>14} {:>13} {:>14} {:>14}",
        "",
        unit,
        "rad/s",
        format!("rad/s/{unit}"),
        format!("rad/s/{unit}"),
        "rad s/kg",
        format!("rad s/kg/{unit}"),
        format!("rad s/kg/{unit}")
    );
    for p in points {
        let _ = writeln!(
            out,
            "{:>7.4} {:>13.6e} {:>12.4} {:>14.6e} {:>14} {:>13.6e} {:>14.6e} {:>14}",
            p.factor,
            p.value,
            p.omega,
            p.d_omega,
            p.d_omega_difference.map_or("-".to_string(), |v| format!("{v:.6e}")),
            p.z,
            p.d_z,
            p.d_z_difference.map_or("-".to_string(), |v| format!("{v:.6e}"))
        );
    }
    out
}

/// The sweep as JSON.
pub fn sweep_json(parameter: &Parameter, points: &[SweepPoint]) -> Value {
    let rows: Vec<Value> = points
        .iter()
        .map(|p| {
            json!({
                "factor": p.factor,
                "value": p.value,
                "omega_rad_s": p.omega,
                "d_omega": p.d_omega,
                "d_omega_difference": p.d_omega_difference,
                "sensitivity_rad_s_per_kg": p.z,
                "d_sensitivity": p.d_z,
                "d_sensitivity_difference": p.d_z_difference,
            })
        })
        .collect();
    json!({ "parameter": parameter.name(), "unit": parameter.unit(), "points": rows })
}

fn summary(e: &Evaluation) -> Value {
    json!({
        "omega_rad_s": e.omega,
        "sensitivity_rad_s_per_kg": e.z,
        "time_lag_s2_per_kg": e.z / e.omega,
        "pressure_drop_pa": e.pressure_drop,
        "worst_constraint": e.worst_violation(),
        "criteria": e.criteria.iter().map(|(c, value)| (c.name(), json!(value))).collect::<serde_json::Map<_, _>>(),
    })
}

/// Constraints within the feasibility tolerance of their bound at the final design (an
/// equality, two inequalities inside the optimizer, once).
fn active(e: &Evaluation) -> Vec<String> {
    let mut names: Vec<String> = e
        .constraints
        .iter()
        .filter(|c| c.value > -1e3 * FEASIBILITY_TOLERANCE)
        .map(|c| c.name.trim_end_matches(" (upper)").trim_end_matches(" (lower)").to_string())
        .collect();
    names.dedup();
    names
}

/// The optimization report as JSON.
pub fn optimize_json(problem: &Problem, r: &OptimizationResult, seconds: f64) -> Value {
    let variables: Vec<Value> = problem
        .variables
        .iter()
        .enumerate()
        .map(|(i, v)| {
            json!({
                "name": v.parameter.name(),
                "unit": v.parameter.unit(),
                "lower": v.lower,
                "upper": v.upper,
                "initial": r.initial.x[i],
                "final": r.last.x[i],
            })
        })
        .collect();
    json!({
        "method": r.method.name(),
        "status": r.status,
        "evaluations": r.evaluations,
        "failed_evaluations": r.failed,
        "wall_time_s": seconds,
        "initial": summary(&r.initial),
        "final": summary(&r.last),
        "variables": variables,
        "active_constraints": active(&r.last),
        "initially_violated": r.initial.constraints.iter().filter(|c| c.value > FEASIBILITY_TOLERANCE).map(|c| c.name.clone()).collect::<Vec<_>>(),
        "feasible": r.last.worst_violation() <= FEASIBILITY_TOLERANCE,
        "kkt_residual": coriolis::design::optimize::kkt_residual(problem, &r.last),
    })
}

/// The readable optimization report.
pub fn optimize_text(file: &Path, problem: &Problem, r: &OptimizationResult, seconds: f64) -> String {
    let mut out = format!(
        "Optimization of {}: {} status {}, {} analyses ({} not analysable), {seconds:.2} s\n",
        file.display(),
        r.method.name(),
        r.status,
        r.evaluations,
        r.failed
    );
    let _ = writeln!(out, "{:>28} {:>16} {:>16}", "", "initial", "final");
    for (name, pick) in [
        ("omega (rad/s)", (|e: &Evaluation| e.omega) as fn(&Evaluation) -> f64),
        ("z (rad s/kg)", |e| e.z),
        ("time lag (s^2/kg)", |e| e.z / e.omega),
        ("pressure drop (Pa)", |e| e.pressure_drop),
        ("worst constraint (scaled)", |e| e.worst_violation()),
    ] {
        let _ = writeln!(out, "{name:>28} {:>16.6e} {:>16.6e}", pick(&r.initial), pick(&r.last));
    }
    let shown_above = [Criterion::Omega, Criterion::Sensitivity, Criterion::TimeLag, Criterion::PressureDrop];
    for ((criterion, initial), (_, last)) in
        r.initial.criteria.iter().zip(&r.last.criteria).filter(|((c, _), _)| !shown_above.contains(c))
    {
        let label = format!("{} ({})", criterion.name(), criterion.unit());
        let _ = writeln!(out, "{label:>28} {initial:>16.6e} {last:>16.6e}");
    }
    for (i, v) in problem.variables.iter().enumerate() {
        let label = format!("{} ({})", v.parameter.name(), v.parameter.unit());
        let _ = writeln!(
            out,
            "{label:>28} {:>16.6e} {:>16.6e}   bounds {}..{}",
            r.initial.x[i], r.last.x[i], v.lower, v.upper
        );
    }
    let violated = |e: &Evaluation| -> Vec<String> {
        e.constraints.iter().filter(|c| c.value > FEASIBILITY_TOLERANCE).map(|c| c.name.clone()).collect()
    };
    if !violated(&r.initial).is_empty() {
        let _ = writeln!(out, "the start is infeasible: {}", violated(&r.initial).join(", "));
    }
    if !violated(&r.last).is_empty() {
        let _ = writeln!(out, "NO FEASIBLE DESIGN FOUND; still violated: {}", violated(&r.last).join(", "));
    }
    let _ = writeln!(out, "active constraints: {}", active(&r.last).join(", "));
    let _ = writeln!(
        out,
        "KKT residual (projected gradient with the active constraints): {:.2e}",
        coriolis::design::optimize::kkt_residual(problem, &r.last)
    );
    out
}

/// The side-by-side comparison of methods on one problem.
pub fn comparison_text(runs: &[(&str, &OptimizationResult, f64)]) -> String {
    let mut out = format!(
        "\n{:<8} {:>14} {:>18} {:>10} {:>10}\n",
        "method", "final z / z0", "worst constraint", "analyses", "time (s)"
    );
    for (name, r, seconds) in runs {
        let _ = writeln!(
            out,
            "{name:<8} {:>14.4} {:>18.2e} {:>10} {:>10.3}",
            r.last.z / r.initial.z,
            r.last.worst_violation(),
            r.evaluations,
            seconds
        );
    }
    out
}
