//! The four commands: read the inputs, refuse outputs that would replace them, run the
//! numerics, check that every number is finite, then print and write. Exit statuses beyond 0 and
//! 1 are the documented results of `gradcheck` and `optimize`.

use crate::output::{self, check_outputs, finite_json, note, print, BadArgument, Output};
use crate::{svg, MethodArg};
use anyhow::Context;
use coriolis::design::optimize;
use coriolis::report::{self, run};
use coriolis::tube::shown;
use std::path::Path;
use std::process::ExitCode;

/// Exit status of `gradcheck` when some derivative check failed.
const CHECKS_FAILED: u8 = 3;
/// Exit status of `optimize` when no feasible design was found.
const INFEASIBLE: u8 = 4;

/// `file: ` before a message, so that every error names the input it is about.
fn about(file: &Path) -> impl Fn() -> String + '_ {
    move || file.display().to_string()
}

/// The tube of `file`, its warnings (e.g. an unusual Poisson's ratio) noted on standard error.
fn load_tube(file: &Path) -> anyhow::Result<coriolis::Tube<f64>> {
    let tube = coriolis::load_tube(file)?;
    warn(file, &tube);
    Ok(tube)
}

fn warn(file: &Path, tube: &coriolis::Tube<f64>) {
    for warning in tube.warnings() {
        note(&format!("warning: {}: {warning}", file.display()));
    }
}

/// The warnings `analyze` gives of the nominal design beyond its file's own (strongly turned
/// elements, a kink, overlapping walls, a nearly repeated frequency, a sensor near a node of the
/// drive mode: [`Criteria::warnings`](coriolis::design::criteria::Criteria::warnings) of an
/// analysis with the default mode list), noted on standard error for the commands whose reports
/// do not list them; an analysis that fails is left to the command to report.
fn warn_design(file: &Path, tube: &coriolis::Tube<f64>) {
    let options = coriolis::Options { mode_count: coriolis::Options::default().mode_count.max(tube.drive_mode) };
    if let Ok(analysis) = coriolis::analyze(tube, &options) {
        for warning in coriolis::design::criteria::criteria(tube, &analysis, tube.fluid.mass_flow).warnings() {
            note(&format!("warning: {}: {warning}", file.display()));
        }
    }
}

/// What `coriolis analyze` adds to the plain report.
pub struct AnalyzeFlags<'a> {
    /// JSON instead of the readable report.
    pub json: bool,
    /// The drawing's file.
    pub svg: Option<&'a Path>,
    /// The folder of the CSV exports.
    pub csv: Option<&'a Path>,
    /// Listed modes.
    pub modes: u32,
    /// Mass flow of the pressure drop (kg/s).
    pub pressure_flow: Option<f64>,
    /// Every criterion's gradient.
    pub gradients: bool,
    /// The discretization error estimate.
    pub accuracy: bool,
    /// No progress bar.
    pub quiet: bool,
}

/// Above this relative discretization error of omega or z, `analyze --accuracy` warns.
const ACCURACY_WARNING: f64 = 1e-3;

/// `coriolis analyze`: the report (text or JSON), optionally with every gradient, the
/// discretization error and a drawing.
pub fn analyze(file: &Path, flags: &AnalyzeFlags<'_>) -> anyhow::Result<ExitCode> {
    let AnalyzeFlags { json, svg: svg_file, csv, modes, pressure_flow, gradients, accuracy, quiet } = *flags;
    let svg_out = svg_file.map(|path| Output { flag: "--svg", path });
    // The CSV folder is made, if it is missing, once the analysis has succeeded (a failed run
    // leaves nothing behind); the files of an existing one are checked like every output.
    if let Some(dir) = csv {
        // The folder, or the nearest of its parents that exists, must be a folder.
        let existing = dir.ancestors().find(|a| a.as_os_str().is_empty() || a.exists()).unwrap_or(Path::new("."));
        if !existing.as_os_str().is_empty() && !existing.is_dir() {
            let what = if existing == dir { String::new() } else { format!("{} ", existing.display()) };
            anyhow::bail!(
                "{}: --csv {}: {what}exists and is not a folder (--csv names the folder for the CSV files)",
                file.display(),
                dir.display()
            );
        }
        let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        if svg_file.is_some_and(|svg| absolute(svg) == absolute(dir)) {
            anyhow::bail!("{}: --svg and --csv name the same path {}", file.display(), dir.display());
        }
    }
    let csv_paths: Vec<std::path::PathBuf> = csv
        .filter(|dir| dir.is_dir())
        .map(|dir| ["nodes.csv", "modes.csv", "mode_shapes.csv", "drive_mode_shape.csv"].map(|f| dir.join(f)).to_vec())
        .unwrap_or_default();
    let outputs: Vec<Output> =
        svg_out.into_iter().chain(csv_paths.iter().map(|path| Output { flag: "--csv", path })).collect();
    check_outputs(&[file], &outputs).with_context(about(file))?;
    let tube = load_tube(file)?;
    let failed = || format!("{}: analysis failed", file.display());
    let request = run::AnalyzeRequest { modes: modes as usize, pressure_flow, gradients, accuracy };
    let parameters = if gradients { coriolis::sensitivity::Parameter::all(&tube).len() } else { 0 };
    let bar = output::progress_bar(parameters, "gradients", quiet);
    let result = run::analyze_report(&tube, &request, &mut |done| bar.set_position(done as u64));
    bar.finish_and_clear();
    let result = result.map_err(|e| match e {
        // The analysis holds; only its derivatives do not exist.
        run::RunError::Analysis(coriolis::AnalysisError::RepeatedDriveFrequency) if gradients => anyhow::anyhow!(
            "{}: --gradients: {e} (without --gradients, analyze gives omega, z and the modes)",
            file.display()
        ),
        e => anyhow::Error::new(e).context(failed()),
    })?;
    if let Some(Err(why)) = &result.accuracy {
        note(&format!("warning: {}: --accuracy: no estimate: {why}", file.display()));
    }
    if let Some(Ok(e)) = &result.accuracy {
        let worst = e.omega_relative_error.max(e.z_relative_error);
        if worst > ACCURACY_WARNING {
            note(&format!(
                "warning: {}: the mesh's relative error is {worst:.1e} (omega {:.1e}, z {:.1e}), above {ACCURACY_WARNING:.0e}: refine the segments' elements",
                file.display(),
                e.omega_relative_error,
                e.z_relative_error
            ));
        }
        let model = e.rigid_over_flexible.as_ref().and_then(|m| m.as_ref().ok());
        if let Some((omega, z)) =
            model.map(|m| (m.omega_relative, m.z_relative)).filter(|(w, z)| w.abs().max(z.abs()) > ACCURACY_WARNING)
        {
            note(&format!(
                "warning: {}: the axially rigid elements (the paper's reduction) move omega by {omega:+.1e} and z by \
                 {z:+.1e} against [model] axial = \"flexible\" on this mesh: a model error, which refining does not \
                 remove",
                file.display()
            ));
        }
        if !e.z_settled {
            note(&format!(
                "warning: {}: z's differences between the meshes refined 1, 2 and 4 times do not shrink with one \
                 sign: its error estimate {:.1e} is a rough guide; refine the segments' elements and rerun",
                file.display(),
                e.z_relative_error
            ));
        }
    }
    let analysis = &result.analysis;
    if analysis.modes.len() < modes as usize {
        note(&format!(
            "note: {}: --modes {modes}: the mesh has {} degrees of freedom, so {} modes are listed",
            file.display(),
            analysis.dofs,
            analysis.modes.len()
        ));
    }
    let value = result.json(file, &tube);
    let json_text = finite_json(&value).with_context(failed)?;
    let drawing = svg_out.as_ref().map(|_| svg::draw(&tube, analysis)).transpose().with_context(failed)?;
    if json {
        print(&format!("{json_text}\n"))?;
    } else {
        print(&result.text(file, &tube))?;
    }
    if let (Some(out), Some(drawing)) = (&svg_out, drawing) {
        output::write(out, &drawing).with_context(about(file))?;
        if !json {
            print(&format!("Drawing written to {}\n", out.path.display()))?;
        }
    }
    if let Some(dir) = csv {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: --csv {}: cannot create the folder", file.display(), dir.display()))?;
        for (name, contents) in report::csv_files(&tube, analysis) {
            let path = dir.join(name);
            output::write(&Output { flag: "--csv", path: &path }, &contents).with_context(about(file))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `coriolis gradcheck`: the three-way derivative check; exit status 3 when a row fails.
pub fn gradcheck(
    file: &Path,
    params: &str,
    criteria_list: &str,
    csv: Option<&Path>,
    json: bool,
    quiet: bool,
) -> anyhow::Result<ExitCode> {
    let csv_out = csv.map(|path| Output { flag: "--csv", path });
    check_outputs(&[file], csv_out.as_slice()).with_context(about(file))?;
    let tube = load_tube(file)?;
    let parameters =
        run::parameters_named(&tube, params).with_context(|| BadArgument(format!("{}: --params", file.display())))?;
    let criteria = run::criteria_named(&tube, criteria_list)
        .map_err(anyhow::Error::msg)
        .with_context(|| BadArgument(format!("{}: --criteria", file.display())))?;
    warn_design(file, &tube);
    let failed = || format!("{}: gradient check", file.display());
    let bar = output::progress_bar(parameters.len(), "gradcheck", quiet);
    let check = coriolis::verification::check::gradient_check(&tube, &parameters, &criteria, &mut |done| {
        bar.set_position(done as u64)
    });
    bar.finish_and_clear();
    let check = check.with_context(failed)?;
    run::refuse_absent(&check, &criteria, criteria_list)
        .map_err(anyhow::Error::msg)
        .with_context(|| BadArgument(format!("{}: --criteria", file.display())))?;
    let json_text = finite_json(&report::gradcheck_json(&check)).with_context(failed)?;
    print(&if json { format!("{json_text}\n") } else { report::gradcheck_text(file, &check) })?;
    if let Some(out) = &csv_out {
        output::write(out, &report::gradcheck_csv(&check)).with_context(about(file))?;
    }
    if check.rows.iter().all(|r| r.pass) {
        Ok(ExitCode::SUCCESS)
    } else {
        note(&format!("error: {}: some derivative checks failed", file.display()));
        Ok(ExitCode::from(CHECKS_FAILED))
    }
}

/// The range of `coriolis sweep` on the command line.
pub struct SweepRange {
    /// `--from`.
    pub from: Option<f64>,
    /// `--to`.
    pub to: Option<f64>,
    /// `--absolute`: the ends are values, not factors.
    pub absolute: bool,
    /// `--steps`.
    pub steps: u32,
}

/// `coriolis sweep`: one parameter over a range (Figure 2), as a table, JSON, CSV or SVG.
pub fn sweep(
    file: &Path,
    param: &str,
    range: &SweepRange,
    csv: Option<&Path>,
    svg_file: Option<&Path>,
    json: bool,
    quiet: bool,
) -> anyhow::Result<ExitCode> {
    use coriolis::sensitivity::sweep::{self as sweeping, Span, SweepError};
    let csv_out = csv.map(|path| Output { flag: "--csv", path });
    let svg_out = svg_file.map(|path| Output { flag: "--svg", path });
    let outputs: Vec<Output> = csv_out.into_iter().chain(svg_out).collect();
    check_outputs(&[file], &outputs).with_context(about(file))?;
    let tube = load_tube(file)?;
    let parameter = coriolis::sensitivity::Parameter::parse(param.trim(), &tube)
        .with_context(|| BadArgument(format!("{}: --param", file.display())))?;
    warn_design(file, &tube);
    let span = if range.absolute {
        let (Some(from), Some(to)) = (range.from, range.to) else {
            let why = format!(
                "--absolute needs --from and --to, the values of {} ({}) at the ends",
                parameter.name(),
                parameter.unit()
            );
            return Err(anyhow::anyhow!(why).context(BadArgument(format!("{}: sweep", file.display()))));
        };
        Span::Values(from, to)
    } else {
        let (span, clipped) = sweeping::factors_or_default(&tube, &parameter, range.from, range.to);
        for end in clipped {
            note(&format!("note: {}", end.describe(if end.first { "--from" } else { "--to" }, &parameter)));
        }
        span
    };
    let default = |given: Option<f64>| if given.is_some() { "" } else { " (default)" };
    let (from_note, to_note) = (default(range.from), default(range.to));
    let absolute = if range.absolute { " --absolute" } else { "" };
    let failed = || {
        let (from, to) = match span {
            Span::Factors(from, to) | Span::Values(from, to) => (from, to),
        };
        format!(
            "{}: sweep --param {}{absolute} --from {}{from_note} --to {}{to_note}",
            file.display(),
            parameter.name(),
            shown(from),
            shown(to)
        )
    };
    let bar = output::progress_bar(range.steps as usize, "sweep", quiet);
    let swept =
        match sweeping::sweep(&tube, &parameter, span, range.steps as usize, &mut |done| bar.set_position(done as u64))
        {
            Ok(swept) => swept,
            // An analysis that fails is the tube's; a range, a factor or a parameter that cannot be
            // swept is the arguments' (exit status 2).
            Err(e @ SweepError::Analysis { .. }) => return Err(anyhow::Error::new(e).context(failed())),
            Err(e @ SweepError::ZeroNominal(..)) => {
                let hint = format!("; sweep its values with --absolute --from A --to B (in {})", parameter.unit());
                return Err(anyhow::anyhow!("{e}{hint}").context(BadArgument(failed())));
            }
            Err(e) => return Err(anyhow::Error::new(e).context(BadArgument(failed()))),
        };
    bar.finish_and_clear();
    let factor = |f: Option<f64>| f.map_or_else(String::new, |f| format!(" (factor {})", factor_shown(f)));
    for f in &swept.failures {
        note(&format!(
            "warning: {}: {} = {}{} could not be analysed, the sweep goes on without it: {}",
            file.display(),
            parameter.name(),
            value_shown(f.value),
            factor(f.factor),
            f.cause
        ));
    }
    // What `analyze` would warn of at a point and not at the nominal design (an element that
    // inverts, walls that overlap, a kink): the sweep's rates there belong to such a design. A
    // warning is the nominal's kind if its text agrees up to its first number.
    let kind = |w: &str| w.split(|c: char| c.is_ascii_digit()).next().unwrap_or("").to_string();
    let nominal: Vec<String> =
        coriolis::design::criteria::design_warnings(&tube, tube.fluid.mass_flow).iter().map(|w| kind(w)).collect();
    let swept_value = sweeping::swept_value(&tube, &parameter);
    for p in &swept.points {
        let Ok(shaped) = sweeping::shaped_at(&tube, &parameter, p.value - swept_value) else { continue };
        for warning in coriolis::design::criteria::design_warnings(&shaped, tube.fluid.mass_flow) {
            if !nominal.contains(&kind(&warning)) {
                note(&format!(
                    "warning: {}: at {} = {}{}: {warning}",
                    file.display(),
                    parameter.name(),
                    value_shown(p.value),
                    factor(p.factor)
                ));
            }
        }
    }
    let json_text = finite_json(&report::sweep_json(&parameter, &swept)).with_context(failed)?;
    let drawing = outputs
        .iter()
        .map(|out| match out.flag {
            "--csv" => Ok(report::sweep_csv(&parameter, &swept)),
            _ => svg::draw_sweep(&parameter, &swept),
        })
        .collect::<anyhow::Result<Vec<_>>>()
        .with_context(failed)?;
    print(&if json { format!("{json_text}\n") } else { report::sweep_text(file, &parameter, &swept) })?;
    for (out, contents) in outputs.iter().zip(drawing) {
        output::write(out, &contents).with_context(about(file))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A sweep's value to 12 significant digits (`nominal * factor` makes 0.57 read
/// 0.5700000000000001).
fn value_shown(value: f64) -> String {
    shown(format!("{value:.11e}").parse().unwrap_or(value))
}

/// A sweep's factor to 12 digits (`from + (to - from) k / (steps - 1)` makes 0.4 read
/// 0.39999999999999997).
fn factor_shown(factor: f64) -> f64 {
    (factor * 1e12).round() / 1e12
}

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
                let start = if several { problem.reference.0 } else { b.initial.objective_value() };
                let infeasible =
                    if b.last.worst_violation() > optimize::FEASIBILITY_TOLERANCE { ", INFEASIBLE" } else { "" };
                let of = if several { " the first start's" } else { "" };
                panels.push((
                    format!(
                        "optimized ({}){}: {}, {:.2} x{of}{infeasible}",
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
            let origin = &problem.starts[best.start].tube_file;
            let goal = problem.objective.criterion;
            let (start, end) = (best.initial.objective_value(), best.last.objective_value());
            let header = format!(
                "# Optimized by `coriolis optimize {}` ({}) from {}: {} {} = {:e}{} ({:.4} x the start's){}.{}{}\n\n",
                file.display(),
                best.method.name(),
                origin.display(),
                if problem.objective.maximize { "maximize" } else { "minimize" },
                goal.name(),
                end,
                // A ratio has unit "1": no unit printed.
                if goal.unit() == "1" { String::new() } else { format!(" {}", goal.unit()) },
                end / start,
                if goal == coriolis::design::Criterion::Sensitivity {
                    String::new()
                } else {
                    format!("; z = {:e} rad s/kg", best.last.z)
                },
                if feasible {
                    String::new()
                } else {
                    format!(
                        "\n# INFEASIBLE (written by --write-infeasible): worst scaled constraint {:e}.",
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
            let text = header + &coriolis::input::tube_file_text(&best.tube);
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
