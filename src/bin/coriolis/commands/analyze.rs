//! `coriolis analyze`: the analysis report, with its gradients, error estimate, drawing and CSV files.

use super::{about, load_tube};
use crate::output::{self, check_outputs, finite_json, note, print, Output};
use crate::svg;
use anyhow::Context;
use coriolis::report::{self, run};
use std::path::Path;
use std::process::ExitCode;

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
    let absolute = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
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
        if svg_file.is_some_and(|svg| absolute(svg) == absolute(dir)) {
            anyhow::bail!("{}: --svg and --csv name the same path {}", file.display(), dir.display());
        }
    }
    let csv_paths: Vec<std::path::PathBuf> = csv
        .filter(|dir| dir.is_dir())
        .map(|dir| ["nodes.csv", "modes.csv", "mode_shapes.csv", "drive_mode_shape.csv"].map(|f| dir.join(f)).to_vec())
        .unwrap_or_default();
    // A drawing inside the CSV folder that the run will make: its folder is checked as that one.
    let in_new_csv_folder =
        |svg: &Path| csv.is_some_and(|dir| !dir.exists() && absolute(svg).parent().is_some_and(|p| p == absolute(dir)));
    let outputs: Vec<Output> = svg_out
        .into_iter()
        .filter(|out| !in_new_csv_folder(out.path))
        .chain(csv_paths.iter().map(|path| Output { flag: "--csv", path }))
        .collect();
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
    // The text report lists the design's warnings; JSON holds them in `criteria.warnings`,
    // and standard error says them too, for a script that reads only the numbers.
    if json {
        for warning in result.criteria.warnings() {
            note(&format!("warning: {}: {warning}", file.display()));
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
    // The CSV folder first: the drawing may go into it.
    if let Some(dir) = csv {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: --csv {}: cannot create the folder", file.display(), dir.display()))?;
    }
    if let (Some(out), Some(drawing)) = (&svg_out, drawing) {
        output::write(out, &drawing).with_context(about(file))?;
        if !json {
            print(&format!("Drawing written to {}\n", out.path.display()))?;
        }
    }
    if let Some(dir) = csv {
        for (name, contents) in report::csv_files(&tube, analysis) {
            let path = dir.join(name);
            output::write(&Output { flag: "--csv", path: &path }, &contents).with_context(about(file))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
