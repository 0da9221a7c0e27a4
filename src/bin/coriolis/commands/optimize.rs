//! `coriolis optimize`: a problem file's optimization, from each start with each method.

use super::{about, warn};
use crate::output::{self, check_outputs, finite_json, note, print, Output};
use crate::{svg, MethodArg};
use anyhow::Context;
use coriolis::design::optimize;
use coriolis::report::{self, run};
use std::path::Path;
use std::process::ExitCode;

/// Exit status of `optimize` when no feasible design was found.
const INFEASIBLE: u8 = 4;

/// `coriolis optimize`: the problem file's optimization; exit status 4 without a feasible design.
pub fn optimize(
    file: &Path,
    output_file: Option<&Path>,
    write_infeasible: bool,
    quiet: bool,
    json: bool,
    methods: &[MethodArg],
    svg_file: Option<&Path>,
) -> anyhow::Result<ExitCode> {
    let tube_out = output_file.map(|path| Output { flag: "--output", path });
    let svg_out = svg_file.map(|path| Output { flag: "--svg", path });
    let outputs: Vec<Output> = tube_out.into_iter().chain(svg_out).collect();
    let problem = coriolis::design::problem::load_problem(file)?;
    for warning in problem.warnings() {
        note(&format!("warning: {}: {warning}", file.display()));
    }
    for start in &problem.starts {
        warn(&start.tube_file, &start.tube);
        for warning in start.box_warning().into_iter().chain(start.collapse_warning()) {
            note(&format!("warning: {}: {warning}", file.display()));
        }
    }
    let inputs: Vec<&Path> =
        std::iter::once(file).chain(problem.starts.iter().map(|s| s.tube_file.as_path())).collect();
    check_outputs(&inputs, &outputs).with_context(about(file))?;
    let several = problem.starts.len() > 1;
    let failed = || format!("{}: optimization", file.display());
    let observe = |start: usize, k: usize, e: &optimize::Evaluation| {
        if !quiet {
            let which = if several { format!("start {start}  ") } else { String::new() };
            if let Some(why) = &e.refused {
                note(&format!("{which}evaluation {k:>4}  not analysable (counted infeasible): {why}"));
                return;
            }
            // A violated constraint is named, so that a run that keeps failing one says which.
            let violated = e
                .worst_constraint()
                .filter(|c| c.value > optimize::FEASIBILITY_TOLERANCE)
                .map_or(String::new(), |c| format!("  ({})", c.name));
            note(&format!(
                "{which}evaluation {k:>4}  objective {:>14.8}  worst constraint {:>10.2e}  z {:.6e} rad s/kg  omega {:.3} rad/s{violated}",
                e.objective,
                e.worst_violation(),
                e.z,
                e.omega
            ));
        }
    };
    let chosen: Vec<optimize::Method> = methods.iter().map(|m| m.method()).collect();
    // SLSQP needs z's derivatives, which a repeated drive frequency lacks; COBYLA does not.
    let hint = |cause: &optimize::OptimizationError| match cause {
        optimize::OptimizationError::Start(coriolis::AnalysisError::RepeatedDriveFrequency)
            if !chosen.contains(&optimize::Method::Cobyla) =>
        {
            " (or optimize it with --method cobyla, which needs no derivatives)"
        }
        _ => "",
    };
    let runs = run::optimize_report(&problem, &chosen, &observe).map_err(|e| match &e {
        run::RunError::Optimization { cause, .. } => anyhow::anyhow!("{e}{}", hint(cause)).context(failed()),
        _ => anyhow::Error::new(e).context(failed()),
    })?;
    let label = |m: optimize::Method| m.name().to_lowercase();
    let bests: Vec<(optimize::Method, &optimize::OptimizationResult)> = runs
        .iter()
        .map(|r| optimize::best(&problem, &r.results).map(|b| (r.method, b)).with_context(failed))
        .collect::<anyhow::Result<_>>()?;
    for r in &runs {
        for (k, cause) in &r.failed {
            let start = problem.starts[*k].tube_file.display();
            let why = format!("{cause}{}", hint(cause));
            note(&format!("warning: {}: {} could not run from {start}: {why}", file.display(), r.method.name()));
        }
    }
    // Bounds written as `start` are the first start's values, whichever starts run.
    let relative: Vec<&str> =
        problem.constraints.iter().filter(|c| c.label.contains("start")).map(|c| c.label.as_str()).collect();
    if !relative.is_empty() && runs.iter().any(|r| r.failed.iter().any(|(k, _)| *k == 0)) {
        note(&format!(
            "warning: {}: {} take the first start's values ({}), which could not run: check them against the other starts",
            file.display(),
            relative.join(", "),
            problem.starts[0].tube_file.display()
        ));
    }
    let value = report::optimize_runs_json(&problem, &runs);
    let json_text = finite_json(&value).with_context(failed)?;
    let (_, best) = bests[0];
    let drawing = svg_out
        .as_ref()
        .map(|_| {
            // The objective, as the problem names it, on the first method's best start and on
            // each method's optimum.
            let goal = problem.objective.criterion;
            let unit = match goal.unit() {
                "1" => String::new(),
                unit => format!(" {unit}"),
            };
            let shown = |v: f64| format!("{} = {v:.4e}{unit}", goal.name());
            // With several starts each panel names its start, and the ratios are to the first's.
            let several = problem.starts.len() > 1;
            let from = |k: usize| {
                if several {
                    format!(" from {}", problem.starts[k].tube_file.display())
                } else {
                    String::new()
                }
            };
            let before = format!("initial{}: {}", from(best.start), shown(best.initial.objective_value()));
            let mut panels = vec![(before, &problem.starts[best.start].tube)];
            for (m, b) in &bests {
                let end = b.last.objective_value();
                let start = if several { problem.reference_objective } else { b.initial.objective_value() };
                let infeasible =
                    if b.last.worst_violation() > optimize::FEASIBILITY_TOLERANCE { ", INFEASIBLE" } else { "" };
                let of = if several { " the first start's" } else { "" };
                // What `analyze` warns of on the optimum (a sensor near a node of the mode, a
                // kink): the figure alone would hide it.
                let warned = match b.warnings.len() {
                    0 => String::new(),
                    n => format!(", {n} warning(s): see the report"),
                };
                panels.push((
                    format!(
                        "optimized ({}){}: {}, {:.2} x{of}{infeasible}{warned}",
                        label(*m),
                        from(b.start),
                        shown(end),
                        end / start
                    ),
                    &b.tube,
                ));
            }
            svg::draw_shapes(&panels)
        })
        .transpose()
        .with_context(failed)?;
    if json {
        print(&format!("{json_text}\n"))?;
    } else {
        let mut text: String =
            runs.iter().zip(&bests).map(|(r, (_, b))| report::optimize_text(file, &problem, r, b)).collect();
        if runs.len() > 1 {
            let labels: Vec<String> = bests.iter().map(|(m, _)| label(*m)).collect();
            let pairs: Vec<_> = labels.iter().zip(&bests).map(|(l, (_, r))| (l.as_str(), *r)).collect();
            text += &report::comparison_text(&problem, &pairs);
        }
        print(&text)?;
    }
    let feasible = best.last.worst_violation() <= coriolis::design::optimize::FEASIBILITY_TOLERANCE;
    if let (Some(out), Some(drawing)) = (&svg_out, drawing) {
        output::write(out, &drawing).with_context(about(file))?;
    }
    if let Some(out) = &tube_out {
        if feasible || write_infeasible {
            let text = report::optimized_tube_file(file, &problem, best);
            output::write(out, &text).with_context(about(file))?;
        }
    }
    if feasible {
        return Ok(ExitCode::SUCCESS);
    }
    let kept = match (&tube_out, write_infeasible) {
        (Some(out), false) => {
            format!("; {} {} not written (--write-infeasible writes it)", out.flag, out.path.display())
        }
        _ => String::new(),
    };
    note(&format!("error: {}: no feasible design found{kept}", file.display()));
    Ok(ExitCode::from(INFEASIBLE))
}
