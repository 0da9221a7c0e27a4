//! `coriolis`: command-line front end. Parsing, reporting and drawing live here; the numerics
//! live in the library.

mod report;
mod svg;

use anyhow::Context;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Model the vibrating tube of a Coriolis mass-flow meter: drive frequency, measurement
/// sensitivity and mode list, after Hakvoort et al., "Modeling a Coriolis Mass Flow Meter for
/// Shape Optimization". All quantities in SI units.
#[derive(Parser)]
#[command(name = "coriolis", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Analyse a tube file: drive frequency omega (rad/s, Hz), measurement sensitivity z
    /// (rad s/kg), time lag z/omega (s^2/kg), the lowest modes and the node table.
    Analyze {
        /// Tube definition file (TOML; lengths in m, angles in degrees, SI units).
        tube: PathBuf,
        /// Print the result as JSON on standard output instead of the readable report.
        #[arg(long)]
        json: bool,
        /// Also draw the tube (plan and side views, clamps, sensors, drive mode shape) to this SVG file.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Number of lowest modes to list (at zero flow).
        #[arg(long, value_name = "N", default_value_t = 6, value_parser = clap::value_parser!(u32).range(1..))]
        modes: u32,
        /// Mass flow (kg/s) at which to report the pressure drop [default: the tube file's
        /// `fluid.mass_flow`].
        #[arg(long, value_name = "KG_PER_S")]
        pressure_flow: Option<f64>,
        /// Also report the hand-derived gradient of every criterion to every shape parameter
        /// (per SI unit of the parameter: m, or rad); the readable report shows omega, z, time
        /// lag, pressure drop and length, `--json` all criteria under `gradients`.
        #[arg(long)]
        gradients: bool,
    },
    /// Check the derivatives of omega, z and the design criteria to shape parameters three ways:
    /// hand-derived (Nelson's method), dual numbers, and central finite differences of the
    /// analysis. Exits
    /// with status 1 when any check fails. Derivatives are in SI units of the quantity per SI
    /// unit of the parameter (m, or rad for angles and rotations).
    Gradcheck {
        /// Tube definition file (TOML).
        tube: PathBuf,
        /// Comma-separated parameter names, or `all`: outer_diameter, inner_diameter,
        /// segment.K.{outer_diameter, inner_diameter, length, radius, angle, roll},
        /// node.N.{x, y, z, rot_x, rot_y, rot_z}.
        #[arg(long, value_name = "LIST", default_value = "all")]
        params: String,
        /// Comma-separated criteria, or `all`: omega (rad/s), z (rad s/kg), time_lag (s^2/kg),
        /// length (m), pressure_drop (Pa, at the tube's mass flow), mode.J.omega (rad/s, J = 1..6),
        /// frequency_ratio, mode_separation, envelope.{min,max}.{x,y,z} (m), extent.{x,y,z} (m),
        /// bend_radius (m), bend_radius_per_diameter, clearance (m), clearance_per_diameter,
        /// outlet.{x,y,z} (m), outlet_direction.{x,y,z}.
        #[arg(long, value_name = "LIST", default_value = "all")]
        criteria: String,
        /// Print the rows as JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Sweep one shape parameter (the paper's Figure 2): omega and z with their hand-derived
    /// derivatives at each value, and the central-difference slopes between neighbouring values.
    Sweep {
        /// Tube definition file (TOML).
        tube: PathBuf,
        /// Parameter name, e.g. outer_diameter, node.8.y, segment.1.radius (see `gradcheck --help`).
        #[arg(long, value_name = "NAME")]
        param: String,
        /// First value, as a factor of the nominal value.
        #[arg(long, value_name = "FACTOR", default_value_t = 0.9, allow_negative_numbers = true)]
        from: f64,
        /// Last value, as a factor of the nominal value.
        #[arg(long, value_name = "FACTOR", default_value_t = 1.1, allow_negative_numbers = true)]
        to: f64,
        /// Number of values (at least 3).
        #[arg(long, value_name = "N", default_value_t = 9)]
        steps: usize,
        /// Write the table as CSV to this file.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Draw the four panels (omega, d omega/dp, z, dz/dp) to this SVG file.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Print the points as JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Optimize a tube's shape (SLSQP with the hand-derived gradients) as a problem file states:
    /// the starting tube, design variables (path dimensions and diameters, SI bounds), the
    /// objective ("maximize CRITERION" or "minimize CRITERION") and constraints ("CRITERION <=
    /// BOUND", ">=", "=="; BOUND a number in SI units, `start` or `N * start`); criteria names as
    /// in `gradcheck --help`.
    Optimize {
        /// Problem file (TOML); its `tube` is found relative to it.
        problem: PathBuf,
        /// Write the optimized tube to this tube file (which `analyze` reads).
        #[arg(long, value_name = "FILE")]
        output: Option<PathBuf>,
        /// No progress lines on standard error.
        #[arg(long)]
        quiet: bool,
        /// Print the report as JSON instead of text.
        #[arg(long)]
        json: bool,
        /// The method: slsqp (gradient-based, hand-derived gradients) or cobyla (derivative-free).
        #[arg(long, value_enum, default_value_t = MethodArg::Slsqp)]
        method: MethodArg,
        /// Run both methods from the same start and print them side by side.
        #[arg(long)]
        compare: bool,
        /// Draw the initial and the optimized tube side by side to this SVG file.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
}

/// Optimization method on the command line.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum MethodArg {
    /// SLSQP with the hand-derived gradients.
    Slsqp,
    /// COBYLA, derivative-free.
    Cobyla,
}

impl MethodArg {
    fn method(self) -> coriolis::design::optimize::Method {
        match self {
            MethodArg::Slsqp => coriolis::design::optimize::Method::Slsqp,
            MethodArg::Cobyla => coriolis::design::optimize::Method::Cobyla,
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Analyze { tube: file, json, svg: svg_file, modes, pressure_flow, gradients } => {
            let tube = coriolis::load_tube(&file)?;
            let flow = pressure_flow.unwrap_or(tube.fluid.mass_flow);
            if !(flow.is_finite() && flow > 0.0) {
                anyhow::bail!("--pressure-flow: the mass flow must be a positive number of kg/s, got {flow}");
            }
            let options = coriolis::Options { mode_count: modes as usize };
            let failed = || format!("{}: analysis failed", file.display());
            // The gradients need the dense solver's state; the report alone takes the chain solver.
            let (analysis, state) = if gradients {
                let (analysis, state) =
                    coriolis::analysis::analyze_with_state(&tube, tube.path.mesh(), &options).with_context(failed)?;
                (analysis, Some(state))
            } else {
                (coriolis::analysis::analyze_mesh(&tube, tube.path.mesh(), &options).with_context(failed)?, None)
            };
            let criteria = coriolis::design::criteria(&tube, &analysis, flow);
            let gradient = state.map(|state| {
                let parameters = coriolis::sensitivity::Parameter::all(&tube);
                let names: Vec<_> = criteria.named.iter().map(|(c, _)| *c).collect();
                let table =
                    coriolis::design::rates::criteria_gradients(&tube, &analysis, &state, &parameters, &names, flow);
                report::Gradients { parameters, criteria: names, table }
            });
            if json {
                let mut value = report::json(&file, &tube, &analysis, &criteria);
                if let Some(g) = &gradient {
                    value["gradients"] = report::gradients_json(g);
                }
                println!("{}", serde_json::to_string_pretty(&value)?);
            } else {
                print!("{}", report::text(&file, &tube, &analysis, &criteria));
                if let Some(g) = &gradient {
                    print!("{}", report::gradients_text(g));
                }
            }
            if let Some(path) = svg_file {
                svg::draw(&path, &tube, &analysis)
                    .with_context(|| format!("{}: cannot write the drawing", path.display()))?;
                if !json {
                    println!("Drawing written to {}", path.display());
                }
            }
            Ok(())
        }
        Command::Gradcheck { tube: file, params, criteria, json } => {
            let tube = coriolis::load_tube(&file)?;
            let parameters = if params.trim() == "all" {
                coriolis::sensitivity::Parameter::all(&tube)
            } else {
                params
                    .split(',')
                    .map(|name| coriolis::sensitivity::Parameter::parse(name.trim(), &tube))
                    .collect::<Result<Vec<_>, _>>()
                    .with_context(|| format!("{}: --params", file.display()))?
            };
            let modes = coriolis::sensitivity::check::listed_modes(&tube);
            let criteria = if criteria.trim() == "all" {
                coriolis::design::Criterion::all(modes)
            } else {
                criteria
                    .split(',')
                    .map(|name| coriolis::design::Criterion::parse(name.trim(), modes))
                    .collect::<Result<Vec<_>, _>>()
                    .map_err(|message| anyhow::anyhow!("{}: --criteria: {message}", file.display()))?
            };
            let check = coriolis::sensitivity::check::gradient_check(&tube, &parameters, &criteria)
                .with_context(|| format!("{}: gradient check", file.display()))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report::gradcheck_json(&check))?);
            } else {
                print!("{}", report::gradcheck_text(&file, &check));
            }
            if check.rows.iter().all(|r| r.pass) {
                Ok(())
            } else {
                Err(anyhow::anyhow!("{}: some derivative checks failed", file.display()))
            }
        }
        Command::Sweep { tube: file, param, from, to, steps, csv, svg: svg_file, json } => {
            let tube = coriolis::load_tube(&file)?;
            let parameter = coriolis::sensitivity::Parameter::parse(param.trim(), &tube)
                .with_context(|| format!("{}: --param", file.display()))?;
            let points = coriolis::sensitivity::sweep::sweep(&tube, &parameter, from, to, steps)
                .with_context(|| format!("{}: sweep of {}", file.display(), parameter.name()))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report::sweep_json(&parameter, &points))?);
            } else {
                print!("{}", report::sweep_text(&file, &parameter, &points));
            }
            if let Some(path) = csv {
                std::fs::write(&path, report::sweep_csv(&parameter, &points))
                    .with_context(|| format!("{}: cannot write the table", path.display()))?;
            }
            if let Some(path) = svg_file {
                svg::draw_sweep(&path, &parameter, &points)
                    .with_context(|| format!("{}: cannot write the drawing", path.display()))?;
            }
            Ok(())
        }
        Command::Optimize { problem: file, output, quiet, json, method, compare, svg: svg_file } => {
            let problem = coriolis::design::problem::load_problem(&file)?;
            let observe = |k: usize, e: &coriolis::design::optimize::Evaluation| {
                if !quiet {
                    eprintln!(
                        "evaluation {k:>4}  objective {:>14.8}  worst constraint {:>10.2e}  z {:.6e} rad s/kg  omega {:.3} rad/s",
                        e.objective,
                        e.worst_violation(),
                        e.z,
                        e.omega
                    );
                }
            };
            let methods = if compare { vec![MethodArg::Slsqp, MethodArg::Cobyla] } else { vec![method] };
            let mut runs = Vec::new();
            for m in methods {
                let started = std::time::Instant::now();
                let result = coriolis::design::optimize::optimize(&problem, m.method(), &observe)
                    .with_context(|| format!("{}: optimization", file.display()))?;
                runs.push((m, result, started.elapsed().as_secs_f64()));
            }
            let label = |m: MethodArg| if m == MethodArg::Slsqp { "slsqp" } else { "cobyla" };
            if json && !compare {
                let (_, r, t) = &runs[0];
                println!("{}", serde_json::to_string_pretty(&report::optimize_json(&problem, r, *t))?);
            } else if json {
                let reports: serde_json::Map<String, serde_json::Value> = runs
                    .iter()
                    .map(|(m, r, t)| (label(*m).to_string(), report::optimize_json(&problem, r, *t)))
                    .collect();
                println!("{}", serde_json::to_string_pretty(&reports)?);
            } else {
                for (_, r, t) in &runs {
                    print!("{}", report::optimize_text(&file, &problem, r, *t));
                }
                if compare {
                    print!(
                        "{}",
                        report::comparison_text(&runs.iter().map(|(m, r, t)| (label(*m), r, *t)).collect::<Vec<_>>())
                    );
                }
            }
            if let Some(path) = svg_file {
                let (m, r, _) = &runs[0];
                let after = format!(
                    "optimized ({}): z = {:.4e} rad s/kg, {:.2} x",
                    label(*m),
                    r.last.z,
                    r.last.z / r.initial.z
                );
                let before = format!("initial: z = {:.4e} rad s/kg", r.initial.z);
                svg::draw_shapes(&path, [&before, &after], [&problem.tube, &r.tube])
                    .with_context(|| format!("{}: cannot write the drawing", path.display()))?;
            }
            if let Some(path) = output {
                std::fs::write(&path, coriolis::input::tube_file_text(&runs[0].1.tube))
                    .with_context(|| format!("{}: cannot write the tube file", path.display()))?;
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::FAILURE
        }
    }
}
