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
    },
    /// Check the derivatives of omega and z to shape parameters three ways: hand-derived
    /// (Nelson's method), dual numbers, and central finite differences of the analysis. Exits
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
        /// Print the rows as JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Analyze { tube: file, json, svg: svg_file, modes } => {
            let tube = coriolis::load_tube(&file)?;
            let options = coriolis::Options { mode_count: modes as usize };
            let analysis =
                coriolis::analyze(&tube, &options).with_context(|| format!("{}: analysis failed", file.display()))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report::json(&file, &tube, &analysis))?);
            } else {
                print!("{}", report::text(&file, &tube, &analysis));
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
        Command::Gradcheck { tube: file, params, json } => {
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
            let check = coriolis::sensitivity::check::gradient_check(&tube, &parameters)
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
