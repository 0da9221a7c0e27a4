//! `coriolis sweep`: one parameter over a range (the paper's Figure 2).

use super::{about, load_tube, warn_design};
use crate::output::{self, check_outputs, finite_json, note, print, BadArgument, Output};
use crate::svg;
use anyhow::Context;
use coriolis::report;
use coriolis::tube::{shown, significant};
use std::path::Path;
use std::process::ExitCode;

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
    // The notes of default ends taken in short of the valid range, said once the sweep ran (a
    // parameter the sweep refuses needs none).
    let mut notes = Vec::new();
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
        notes = clipped.iter().map(|end| end.describe(if end.first { "--from" } else { "--to" }, &parameter)).collect();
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
    for text in &notes {
        note(&format!("note: {text}"));
    }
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
    let json_text = finite_json(&report::sweep_json(&parameter, &swept, &notes)).with_context(failed)?;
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
    shown(significant(value, 12))
}

/// A sweep's factor to 12 digits (`from + (to - from) k / (steps - 1)` makes 0.4 read
/// 0.39999999999999997).
fn factor_shown(factor: f64) -> f64 {
    (factor * 1e12).round() / 1e12
}
