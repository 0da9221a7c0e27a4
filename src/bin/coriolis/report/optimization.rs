//! The `optimize` report: initial vs final criteria, active constraints, KKT residual, and the
//! side-by-side comparison of methods.

use coriolis::design::optimize::{Evaluation, OptimizationResult, FEASIBILITY_TOLERANCE};
use coriolis::design::problem::Problem;
use coriolis::design::Criterion;
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::Path;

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
        .map(|c| match c.name.rsplit_once(" (") {
            // An equality's two sides, `NAME (upper)` and `NAME (lower)`, are one constraint.
            Some((name, _)) if c.equality => name.to_string(),
            _ => c.name.clone(),
        })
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
