//! The `optimize` report: initial vs final criteria, active constraints, KKT residual, and the
//! side-by-side comparison of methods.

use crate::design::optimize::{
    bounds_reached, kkt_residual, SecondOrder, Side, FIRST_ORDER_TOLERANCE, SADDLE_CURVATURE,
};
use crate::design::optimize::{Evaluation, MethodRuns, OptimizationResult, FEASIBILITY_TOLERANCE};
use crate::design::problem::{Problem, Start};
use crate::design::Criterion;
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::Path;

fn summary(e: &Evaluation) -> Value {
    json!({
        "omega_rad_s": e.omega,
        "sensitivity_rad_s_per_kg": e.z,
        "time_lag_s2_per_kg": e.z / e.omega,
        "pressure_drop_pa": e.pressure_drop,
        "sensor_balance": e.sensors.balance,
        "sensor_relative_amplitude": e.sensors.relative_amplitude,
        // `+ 0.0` makes a feasible design's -0.0 (the largest of negative margins and 0) a 0.
        "worst_constraint": e.worst_violation() + 0.0,
        // A criterion the design does not have (no clearance once nothing comes back towards
        // another part) is left out, as `analyze --json` leaves it out: its value is not finite.
        "criteria": e
            .criteria
            .iter()
            .filter(|(_, value)| value.is_finite())
            .map(|(c, value)| (c.name(), json!(value)))
            .collect::<serde_json::Map<_, _>>(),
        "criteria_units": e
            .criteria
            .iter()
            .filter(|(_, value)| value.is_finite())
            .map(|(c, _)| (c.name(), json!(c.unit())))
            .collect::<serde_json::Map<_, _>>(),
    })
}

/// A criterion's value for the text report: `none` where the design does not have it.
fn shown(value: f64) -> String {
    if value.is_finite() {
        format!("{value:>16.6e}")
    } else {
        format!("{:>16}", "none")
    }
}

/// Constraints at their bound at the final design, within the feasibility tolerance (an
/// equality, two inequalities inside the optimizer, once); a violated one is not active, it is
/// reported as violated.
fn active(e: &Evaluation) -> Vec<String> {
    let mut names: Vec<String> = e
        .constraints
        .iter()
        .filter(|c| c.value > -1e3 * FEASIBILITY_TOLERANCE && c.value <= FEASIBILITY_TOLERANCE)
        .map(|c| match c.name.rsplit_once(" (") {
            // An equality's two sides, `NAME (upper)` and `NAME (lower)`, are one constraint.
            Some((name, _)) if c.equality => name.to_string(),
            _ => c.name.clone(),
        })
        .collect();
    names.dedup();
    names
}

/// The variables the final design holds at a bound: `segment.0.length (lower)`.
fn at_bounds(start: &Start, e: &Evaluation) -> Vec<String> {
    bounds_reached(start, e)
        .into_iter()
        .map(|(i, side)| format!("{} ({})", start.variables[i].parameter.name(), side_name(side)))
        .collect()
}

/// `lower` or `upper`.
fn side_name(side: Side) -> &'static str {
    if side == Side::Lower {
        "lower"
    } else {
        "upper"
    }
}

/// Constraint names for the text report, the members of one constraint (`NAME [member]`) given
/// as their count where more than [`LISTED_MEMBERS`] of them are named (every element's wall
/// stress at its bound is one entry, not 512); the JSON keeps every name.
fn grouped(names: &[String]) -> Vec<String> {
    let base = |name: &str| name.split_once(" [").map_or(name.to_string(), |(b, _)| b.to_string());
    let mut out: Vec<String> = Vec::new();
    let mut k = 0;
    while k < names.len() {
        let b = base(&names[k]);
        let run = names[k..].iter().take_while(|n| base(n) == b).count();
        if run > LISTED_MEMBERS {
            out.push(format!("{b} ({run} members)"));
        } else {
            out.extend(names[k..k + run].iter().cloned());
        }
        k += run;
    }
    out
}

/// The most members of one constraint that the text report names one by one.
const LISTED_MEMBERS: usize = 4;

/// One row per start, in the order of the starts: its file, final objective and z,
/// feasibility, analyses, wall time; or, for a start that could not run, why (`error`).
fn starts_json(problem: &Problem, runs: &MethodRuns) -> Vec<Value> {
    let tube = |k: usize| problem.starts[k].tube_file.display().to_string();
    let mut rows: Vec<(usize, Value)> = runs
        .results
        .iter()
        .map(|r| {
            let row = json!({
                "tube": tube(r.start),
                "final_objective": r.last.objective_value(),
                "final_sensitivity_rad_s_per_kg": r.last.z,
                "feasible": r.last.worst_violation() <= FEASIBILITY_TOLERANCE,
                "evaluations": r.evaluations,
                "wall_time_s": r.seconds,
                "status": r.status,
                "second_order": second_order_json(r),
            });
            (r.start, row)
        })
        .chain(runs.failed.iter().map(|(k, cause)| (*k, json!({"tube": tube(*k), "error": cause.to_string()}))))
        .collect();
    rows.sort_by_key(|(k, _)| *k);
    rows.into_iter().map(|(_, row)| row).collect()
}

/// The optimization report as JSON: the best start's run in full, and a row per start.
pub fn optimize_json(problem: &Problem, runs: &MethodRuns, r: &OptimizationResult) -> Value {
    let start = &problem.starts[r.start];
    let variables: Vec<Value> = start
        .variables
        .iter()
        .enumerate()
        .map(|(i, v)| {
            json!({
                "name": v.parameter.name(),
                "unit": v.parameter.unit(),
                "bounds": v.bounds_kind(),
                "lower": v.as_written(v.lower),
                "upper": v.as_written(v.upper),
                "initial": v.as_written(r.initial.x[i]),
                "final": v.as_written(r.last.x[i]),
            })
        })
        .collect();
    let mut report = json!({
        "method": r.method.name(),
        "status": r.status,
        "evaluations": r.evaluations,
        "failed_evaluations": r.failed,
        "wall_time_s": r.seconds,
        "start": start.tube_file.display().to_string(),
        "starts": starts_json(problem, runs),
        "initial": summary(&r.initial),
        "final": summary(&r.last),
        "variables": variables,
        "objective": format!("{} {}", if problem.objective.maximize { "maximize" } else { "minimize" }, problem.objective.criterion.name()),
        "objective_unit": problem.objective.criterion.unit(),
        "active_constraints": active(&r.last),
        "active_bounds": bounds_reached(start, &r.last)
            .into_iter()
            .map(|(i, side)| json!({"name": start.variables[i].parameter.name(), "side": side_name(side)}))
            .collect::<Vec<_>>(),
        "reference_start": problem.starts[0].tube_file.display().to_string(),
        "initially_violated": r.initial.constraints.iter().filter(|c| c.value > FEASIBILITY_TOLERANCE).map(|c| c.name.clone()).collect::<Vec<_>>(),
        "feasible": r.last.worst_violation() <= FEASIBILITY_TOLERANCE,
        "warnings": r.warnings.iter().cloned().chain(stalled(r)).chain(unverified(start, r)).chain(saddle(start, r)).collect::<Vec<_>>(),
        "second_order": second_order_json(r),
    });
    // Left out where the final design has no derivatives (a repeated drive frequency).
    if let Some(kkt) = kkt_residual(start, &r.last) {
        report["kkt_residual"] = json!(kkt);
    }
    report
}

/// The readable optimization report: with several starts, a table of them (a start that could
/// not run with why), then the best start's run in full.
pub fn optimize_text(file: &Path, problem: &Problem, runs: &MethodRuns, r: &OptimizationResult) -> String {
    let start = &problem.starts[r.start];
    let mut out = String::new();
    if problem.starts.len() > 1 {
        // z relative to the first start's, whether or not it ran.
        let reference = problem.reference_z;
        let _ = writeln!(
            out,
            "{} starts ({}), z relative to the first start's:\n{:<40} {:>14} {:>10} {:>9} {:>10} {:>9}",
            problem.starts.len(),
            r.method.name(),
            "start",
            problem.objective.criterion.name(),
            "z / z0",
            "feasible",
            "analyses",
            "time (s)"
        );
        for (k, start) in problem.starts.iter().enumerate() {
            let name = start.tube_file.display().to_string();
            if let Some((_, cause)) = runs.failed.iter().find(|(j, _)| *j == k) {
                let _ = writeln!(out, "{name:<40} could not run: {cause}");
                continue;
            }
            let Some(s) = runs.results.iter().find(|s| s.start == k) else { continue };
            let feasible = s.last.worst_violation() <= FEASIBILITY_TOLERANCE;
            let _ = writeln!(
                out,
                "{name:<40} {:>14.6e} {:>10.4} {:>9} {:>10} {:>9.2}{}",
                s.last.objective_value(),
                s.last.z / reference,
                if feasible { "yes" } else { "no" },
                s.evaluations,
                s.seconds,
                if std::ptr::eq(s, r) { "  <- best" } else { "" }
            );
        }
        out.push('\n');
    }
    let _ = writeln!(
        out,
        "Optimization of {} from {}: {} status {}, {} analyses ({} not analysable), {:.2} s",
        file.display(),
        start.tube_file.display(),
        r.method.name(),
        r.status,
        r.evaluations,
        r.failed,
        r.seconds
    );
    let _ = writeln!(out, "{:>28} {:>16} {:>16}", "", "initial", "final");
    for (name, pick) in [
        ("omega (rad/s)", (|e: &Evaluation| e.omega) as fn(&Evaluation) -> f64),
        ("z (rad s/kg)", |e| e.z),
        ("time lag (s^2/kg)", |e| e.z / e.omega),
        ("pressure drop (Pa)", |e| e.pressure_drop),
        ("sensor balance (1)", |e| e.sensors.balance),
        // Not the criterion `sensor_amplitude` (m/sqrt(kg)): the weaker sensor over the mode's
        // largest translation, JSON `sensor_relative_amplitude`.
        ("sensor rel. amplitude (1)", |e| e.sensors.relative_amplitude),
        ("worst constraint (<= 1e-6 ok)", |e| e.worst_violation()),
    ] {
        // `+ 0.0`: a worst constraint of -0 prints as 0.
        let _ = writeln!(out, "{name:>28} {:>16.6e} {:>16.6e}", pick(&r.initial) + 0.0, pick(&r.last) + 0.0);
    }
    let shown_above = [Criterion::Omega, Criterion::Sensitivity, Criterion::TimeLag, Criterion::PressureDrop];
    for ((criterion, initial), (_, last)) in
        r.initial.criteria.iter().zip(&r.last.criteria).filter(|((c, _), _)| !shown_above.contains(c))
    {
        let label = format!("{} ({})", criterion.name(), criterion.unit());
        let _ = writeln!(out, "{label:>28} {} {}", shown(*initial), shown(*last));
        if !last.is_finite() {
            let _ = writeln!(out, "{:>28} (the optimized design has none: {})", "", criterion.why_absent());
        }
    }
    for (i, v) in start.variables.iter().enumerate() {
        let quantity = if v.position_origin.is_some() { " position" } else { "" };
        let label = format!("{}{quantity} ({})", v.parameter.name(), v.parameter.unit());
        let _ = writeln!(
            out,
            "{label:>28} {:>16.6e} {:>16.6e}   bounds {}..{}",
            v.as_written(r.initial.x[i]),
            v.as_written(r.last.x[i]),
            v.as_written(v.lower),
            v.as_written(v.upper)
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
    for warning in &r.warnings {
        let _ = writeln!(out, "WARNING: the optimized design: {warning}");
    }
    if let Some(warning) = stalled(r) {
        let _ = writeln!(out, "WARNING: {warning}");
    }
    let active = grouped(&active(&r.last));
    let _ =
        writeln!(out, "active constraints: {}", if active.is_empty() { "none".to_string() } else { active.join(", ") });
    let bounds = at_bounds(start, &r.last);
    let _ = writeln!(
        out,
        "variables at a bound: {}",
        if bounds.is_empty() { "none".to_string() } else { bounds.join(", ") }
    );
    let feasible = violated(&r.last).is_empty();
    let _ = match kkt_residual(start, &r.last) {
        // Stationarity says nothing of a design that violates a constraint.
        Some(kkt) if !feasible => {
            writeln!(
                out,
                "KKT residual (projected gradient with the active constraints): {kkt:.2e} (of an infeasible design)"
            )
        }
        Some(kkt) => {
            let _ = writeln!(out, "KKT residual (projected gradient with the active constraints): {kkt:.2e}");
            match unverified(start, r) {
                Some(warning) => writeln!(out, "WARNING: {warning}"),
                None => Ok(()),
            }
        }
        None => writeln!(
            out,
            "KKT residual: none (the final design's drive frequency is repeated, so its mode has no derivatives)"
        ),
    };
    let _ = writeln!(out, "second-order check: {}", second_order_text(r));
    if let Some(warning) = saddle(start, r) {
        let _ = writeln!(out, "WARNING: {warning}");
    }
    out
}

/// A feasible design a method says it converged to whose KKT residual is far from 0: its steps
/// stalled (a converged status says the steps stopped, not that the design is optimal).
fn unverified(start: &Start, r: &OptimizationResult) -> Option<String> {
    let converged = ["FtolReached", "XtolReached", "Success"].iter().any(|s| r.status.starts_with(s));
    let feasible = r.last.worst_violation() <= FEASIBILITY_TOLERANCE;
    let kkt = kkt_residual(start, &r.last).filter(|&kkt| converged && feasible && kkt > FIRST_ORDER_TOLERANCE)?;
    Some(format!(
        "{} stopped with status {}, but the KKT residual {kkt:.1e} is far from 0: its steps stalled, and the final \
         design is not a verified local optimum",
        r.method.name(),
        r.status
    ))
}

/// The second-order check of a run's final design as JSON (no `null`s: a key without a value
/// is left out): `checked`, then `why` where it was not made, else `free_directions`, `saddle`
/// and (where there are free directions) `least_curvature`, `room` and `promised_gain`; and
/// `saddles_left`.
fn second_order_json(r: &OptimizationResult) -> Value {
    let mut out = match &r.second_order {
        SecondOrder::Unchecked(why) => json!({"checked": false, "why": why}),
        SecondOrder::Vertex => json!({"checked": true, "free_directions": 0, "saddle": false}),
        SecondOrder::Curvature { least, free, room, .. } => json!({
            "checked": true,
            "free_directions": free,
            "least_curvature": least,
            "room": room,
            "promised_gain": r.second_order.promised_gain(),
            "saddle": r.second_order.is_saddle(),
        }),
    };
    out["saddles_left"] = json!(r.saddles_left);
    out
}

/// The second-order check of a run's final design, in words.
fn second_order_text(r: &OptimizationResult) -> String {
    let left = match r.saddles_left {
        0 => String::new(),
        n => format!("; the run left {n} saddle point(s) before it"),
    };
    let what = match &r.second_order {
        SecondOrder::Unchecked(why) => format!("not made ({why})"),
        SecondOrder::Vertex => "no free direction (the active constraints and bounds fix the design)".to_string(),
        SecondOrder::Curvature { least, free, room, .. } => format!(
            "least curvature of the Lagrangian (of the minimized objective over its start's size) along the {free} \
             free direction(s) {least:+.2e} ({})",
            if r.second_order.is_saddle() {
                "a saddle point".to_string()
            } else if *least < SADDLE_CURVATURE {
                format!(
                    "negative, but its direction meets a bound within {room:.1e} of the spans, for a gain of at \
                     most {:.1e}: a local optimum in practice",
                    r.second_order.promised_gain()
                )
            } else {
                "a local optimum".to_string()
            }
        ),
    };
    what + &left
}

/// A final design that is a saddle point (the run could not leave it): the variables that move
/// most along the direction in which the objective improves.
fn saddle(start: &Start, r: &OptimizationResult) -> Option<String> {
    let SecondOrder::Curvature { least, direction, .. } = &r.second_order else { return None };
    if !r.second_order.is_saddle() {
        return None;
    }
    let spans: Vec<f64> = start.variables.iter().map(|v| v.upper - v.lower).collect();
    let mut moves: Vec<(usize, f64)> = direction.iter().zip(&spans).map(|(d, s)| d / s).enumerate().collect();
    moves.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let named: Vec<String> = moves
        .iter()
        .take(3)
        .filter(|(_, m)| m.abs() > 1e-3)
        .map(|(i, m)| format!("{} {}", start.variables[*i].parameter.name(), if *m > 0.0 { "up" } else { "down" }))
        .collect();
    Some(format!(
        "the final design is a saddle point, not a local optimum: the Lagrangian curves down ({least:+.2e}) along \
         {} (or the opposite way), which promises about {:.1e} of the objective within the bounds; start from a \
         design moved that way, or compare with --method cobyla",
        named.join(", "),
        r.second_order.promised_gain()
    ))
}

/// A run that ended where it started although it analysed other designs: none of them was a
/// feasible improvement (for instance COBYLA's trial steps across an equality band).
fn stalled(r: &OptimizationResult) -> Option<String> {
    (r.evaluations > 1 && r.last.x == r.initial.x).then(|| {
        format!(
            "{} ended at its start: none of its {} other designs was a feasible improvement (status {})",
            r.method.name(),
            r.evaluations - 1,
            r.status
        )
    })
}

/// The side-by-side comparison of methods on one problem: each method's best design, its
/// objective relative to the first start's ([`Problem::reference_objective`]), and with several starts the
/// start it came from.
pub fn comparison_text(problem: &Problem, runs: &[(&str, &OptimizationResult)]) -> String {
    let several = problem.starts.len() > 1;
    let of = if several { "first start" } else { "start" };
    let ratio = format!("final {} / {of}", problem.objective.criterion.name());
    let width = ratio.len().max(14);
    let mut out =
        format!("\n{:<8} {ratio:>width$} {:>18} {:>10} {:>10}", "method", "worst constraint", "analyses", "time (s)");
    out += if several { "   from start\n" } else { "\n" };
    for (name, r) in runs {
        let _ = write!(
            out,
            "{name:<8} {:>width$.4} {:>18.2e} {:>10} {:>10.3}",
            r.last.objective_value() / problem.reference_objective,
            r.last.worst_violation() + 0.0,
            r.evaluations,
            r.seconds
        );
        if several {
            let _ = write!(out, "   {}", problem.starts[r.start].tube_file.display());
        }
        out.push('\n');
    }
    for warning in runs.iter().filter_map(|(_, r)| stalled(r)) {
        let _ = writeln!(out, "WARNING: {warning}");
    }
    out
}

/// The JSON of `optimize --json` for the runs of each method: the report of [`optimize_json`]
/// for the best start, or, with several methods, an object of them keyed by the method's name in
/// lower case (`slsqp`, `cobyla`).
pub fn optimize_runs_json(problem: &Problem, runs: &[MethodRuns]) -> Value {
    let reports: serde_json::Map<String, Value> = runs
        .iter()
        .filter_map(|runs| {
            let best = crate::design::optimize::best(problem, &runs.results)?;
            Some((runs.method.name().to_lowercase(), optimize_json(problem, runs, best)))
        })
        .collect();
    match &reports.values().collect::<Vec<_>>()[..] {
        [single] => (*single).clone(),
        _ => Value::Object(reports.clone()),
    }
}

/// The optimized tube's file, as `optimize --output` writes it: a comment saying which problem
/// (`file`) and method made it from which start, the objective reached, z, whether it is
/// infeasible (`--write-infeasible`), and the flow of the problem's pressure drop where the tube's
/// differs; then the tube file.
pub fn optimized_tube_file(file: &Path, problem: &Problem, best: &OptimizationResult) -> String {
    let feasible = best.last.worst_violation() <= FEASIBILITY_TOLERANCE;
    let origin = &problem.starts[best.start].tube_file;
    let goal = problem.objective.criterion;
    // With several starts the ratio is to the first start's, as in the reports.
    let several = problem.starts.len() > 1;
    let start = if several { problem.reference_objective } else { best.initial.objective_value() };
    let end = best.last.objective_value();
    let of = if several { "the first start's" } else { "the start's" };
    let header = format!(
        "# Optimized by `coriolis optimize {}` ({}) from {}: {} {} = {:e}{} ({:.4} x {of}){}.{}{}\n\n",
        file.display(),
        best.method.name(),
        origin.display(),
        if problem.objective.maximize { "maximize" } else { "minimize" },
        goal.name(),
        end,
        // A ratio has unit "1": no unit printed.
        if goal.unit() == "1" { String::new() } else { format!(" {}", goal.unit()) },
        end / start,
        if goal == Criterion::Sensitivity { String::new() } else { format!("; z = {:e} rad s/kg", best.last.z) },
        if feasible {
            String::new()
        } else {
            format!(
                "\n# INFEASIBLE: worst scaled constraint {:e} (feasible at most {FEASIBILITY_TOLERANCE:e}).",
                best.last.worst_violation()
            )
        },
        if problem.pressure_mass_flow == best.tube.fluid.mass_flow {
            String::new()
        } else {
            format!(
                "\n# The problem's pressure drop is at pressure_mass_flow = {:e} kg/s: `coriolis analyze \
                 --pressure-flow {:e}` reproduces it (this file's mass_flow sets the phase).",
                problem.pressure_mass_flow, problem.pressure_mass_flow
            )
        }
    );
    header + &crate::input::tube_file_text(&best.tube)
}

#[cfg(test)]
mod tests {
    use super::grouped;

    /// Many members of one constraint are counted, a few are named, and the order is kept.
    #[test]
    fn many_members_of_one_constraint_are_counted() {
        let mut names = vec!["z >= start".to_string()];
        names.extend((0..6).map(|e| format!("wall_stress <= 6e7 [element {e}]")));
        names.extend((0..2).map(|s| format!("envelope.max.y <= 0.9 [sample {s}]")));
        let shown = grouped(&names);
        assert_eq!(
            shown,
            [
                "z >= start",
                "wall_stress <= 6e7 (6 members)",
                "envelope.max.y <= 0.9 [sample 0]",
                "envelope.max.y <= 0.9 [sample 1]"
            ]
        );
    }
}
