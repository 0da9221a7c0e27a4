//! `coriolis`: command-line front end. Parsing, reporting and drawing live here; the numerics
//! live in the library.

mod commands;
mod output;

mod svg;

use clap::{Parser, Subcommand};
use commands::{analyze, gradcheck, optimize, sweep, AnalyzeFlags};
use output::note;
use std::path::PathBuf;
use std::process::ExitCode;

/// Model the vibrating tube of a Coriolis mass-flow meter: drive frequency, measurement
/// sensitivity and mode list, after Hakvoort et al., "Modeling a Coriolis Mass Flow Meter for
/// Shape Optimization". All quantities in SI units.
#[derive(Parser)]
#[command(
    name = "coriolis",
    version,
    after_help = "Exit status: 0 done; 1 bad input or failed analysis (the message names the file and key); \
                  2 bad arguments (also a parameter or criterion the tube lacks); 3 gradcheck found a failed derivative check; \
                  4 optimize found no feasible design.\n\nOutput files (--svg, --csv, --output) replace existing \
                  files as the shell's `>` does (never an input of the run; a read-only file is refused)."
)]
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
        /// Also write CSV files into this folder (made if missing): nodes.csv (positions, m),
        /// modes.csv (listed modes), mode_shapes.csv (their nodal displacements at unit modal
        /// mass, m/sqrt(kg)) and drive_mode_shape.csv (the drive mode's complex one).
        #[arg(long, value_name = "DIR")]
        csv: Option<PathBuf>,
        /// Number of lowest modes to list (at zero flow), 1 to 100; the list reaches the drive mode
        /// and, when it then holds more than one mode (N > 1, or a drive mode above the first),
        /// the mode above it (for the mode separation).
        #[arg(long, value_name = "N", default_value_t = 6,
              value_parser = clap::value_parser!(u32).range(1..=coriolis::analysis::MAX_MODES as i64))]
        modes: u32,
        /// Mass flow (kg/s) at which to report the pressure drop [default: the tube file's
        /// `fluid.mass_flow`].
        #[arg(long, value_name = "KG_PER_S", allow_hyphen_values = true, value_parser = mass_flow)]
        pressure_flow: Option<f64>,
        /// No progress bar on standard error (it is drawn only on a terminal).
        #[arg(long)]
        quiet: bool,
        /// Also report the hand-derived gradient of every criterion to every shape parameter
        /// (per SI unit of the parameter: m, or rad); the readable report shows omega, z, time
        /// lag, pressure drop and length, `--json` all criteria under `gradients`.
        #[arg(long)]
        gradients: bool,
        /// Also estimate the mesh's discretization error of omega and z: Richardson
        /// extrapolation from the mesh refined 2 and 4 times (two more analyses of 2n and 4n
        /// elements; JSON key `accuracy`), and for axially rigid elements (the default) their
        /// model error against `[model] axial = "flexible"` on the same mesh, on the flexible
        /// mode of the drive mode's shape (two more analyses); warns of either above 1e-3
        /// relative.
        #[arg(long)]
        accuracy: bool,
    },
    /// Check the derivatives of omega, z and the design criteria to shape parameters three ways:
    /// hand-derived (Nelson's method), dual numbers, and central finite differences of the
    /// analysis. Exits
    /// with status 3 when any check fails. Derivatives are in SI units of the quantity per SI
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
        /// sensor_amplitude (m/sqrt(kg)), sensor_balance, length (m), pressure_drop (Pa, at the
        /// tube's mass flow), mode.J.omega (rad/s, J = 1..6), frequency_ratio, mode_separation,
        /// envelope.{min,max}.{x,y,z} (m), extent.{x,y,z} (m), bend_radius (m),
        /// bend_radius_per_diameter, clearance (m), clearance_per_diameter, element_turn (rad),
        /// element_skew (rad), element_roll (rad), wall_stress (Pa), outlet.{x,y,z} (m),
        /// outlet_direction.{x,y,z}.
        #[arg(long, value_name = "LIST", default_value = "all")]
        criteria: String,
        /// Also write the rows as CSV to this file.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Print the rows as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// No progress bar on standard error (it is drawn only on a terminal).
        #[arg(long)]
        quiet: bool,
    },
    /// Sweep one shape parameter (the paper's Figure 2): omega and z with their hand-derived
    /// derivatives at each value, and the central-difference slopes between neighbouring values.
    Sweep {
        /// Tube definition file (TOML).
        tube: PathBuf,
        /// Parameter name, e.g. outer_diameter, node.8.y, segment.1.radius (see `gradcheck --help`).
        #[arg(long, value_name = "NAME")]
        param: String,
        /// First value, as a factor of the nominal value (of a node coordinate: its distance
        /// from the inlet clamp along that axis), or with --absolute the value itself
        /// [default: 0.9; where that makes the tube invalid, 90 % of the way to the edge of the
        /// valid range, e.g. where an outer diameter meets the inner one]. A given end is never
        /// changed: one that makes the tube invalid is refused.
        #[arg(long, value_name = "END", allow_hyphen_values = true, value_parser = finite)]
        from: Option<f64>,
        /// Last value, as a factor of the nominal value or with --absolute the value itself
        /// [default: 1.1, or 90 % of the way to the edge of the valid range].
        #[arg(long, value_name = "END", allow_hyphen_values = true, value_parser = finite)]
        to: Option<f64>,
        /// --from and --to are values of the parameter, not factors: SI, m, or rad for angles
        /// and rotations (tube files give angles in degrees); a node coordinate is measured from
        /// the inlet clamp. Needed for a parameter whose nominal value is 0 (an arc's roll, a
        /// node's rotation, a node level with the inlet). Needs both --from and --to.
        #[arg(long, requires_all = ["from", "to"])]
        absolute: bool,
        /// Number of values (3 to 10000).
        #[arg(long, value_name = "N", default_value_t = 9,
              value_parser = clap::value_parser!(u32).range(3..=coriolis::sensitivity::sweep::MAX_STEPS as i64))]
        steps: u32,
        /// Write the table as CSV to this file.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Draw the four panels (omega, d omega/dp, z, dz/dp) to this SVG file.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
        /// Print the points as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// No progress bar on standard error (it is drawn only on a terminal).
        #[arg(long)]
        quiet: bool,
    },
    /// Optimize a tube's shape (SLSQP with the hand-derived gradients) as a problem file states:
    /// the starting tube (`tube`, or several `starts` solved in parallel, the best kept), design
    /// variables (path dimensions, diameters and free-form node offsets and rotations, SI
    /// bounds; `*` patterns such as `node.*.x`; `bounds = "position"` for node coordinates), the
    /// objective ("maximize CRITERION" or "minimize CRITERION") and constraints ("CRITERION <=
    /// BOUND", ">=", "=="; BOUND a number in SI units, `start` or `N * start`); criteria names as
    /// in `gradcheck --help`. The report checks the final design to first order (the KKT
    /// residual) and, with at most 32 variables, to second order; a saddle point is left by
    /// running the method again from a step off it, within `max_evaluations`.
    Optimize {
        /// Problem file (TOML); its `tube` (or `starts`) is found relative to it.
        problem: PathBuf,
        /// Write the optimized tube to this tube file (which `analyze` reads); not written when no
        /// feasible design was found, unless `--write-infeasible` is given.
        #[arg(long, value_name = "FILE")]
        output: Option<PathBuf>,
        /// Write `--output` even when no feasible design was found (the exit status is still 4).
        #[arg(long, requires = "output")]
        write_infeasible: bool,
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
        /// Draw the initial tube and the optimum of each method run side by side, captioned with
        /// the objective, to this SVG file.
        #[arg(long, value_name = "FILE")]
        svg: Option<PathBuf>,
    },
}

/// Optimization method on the command line.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum MethodArg {
    /// SLSQP with the hand-derived gradients.
    Slsqp,
    /// COBYLA, derivative-free.
    Cobyla,
}

impl MethodArg {
    /// The library's method.
    pub fn method(self) -> coriolis::design::optimize::Method {
        match self {
            MethodArg::Slsqp => coriolis::design::optimize::Method::Slsqp,
            MethodArg::Cobyla => coriolis::design::optimize::Method::Cobyla,
        }
    }
}

/// A finite number.
fn finite(text: &str) -> Result<f64, String> {
    let value: f64 = text.parse().map_err(|e| format!("{e}"))?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(format!("must be a finite number, got {value}"))
    }
}

/// A mass flow (kg/s) in the range a tube file accepts.
fn mass_flow(text: &str) -> Result<f64, String> {
    coriolis::tube::LIMITS.mass_flow.check("--pressure-flow", finite(text)?).map_err(|e| e.message)
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Analyze { tube, json, svg, csv, modes, pressure_flow, quiet, gradients, accuracy } => {
            let flags = AnalyzeFlags {
                json,
                svg: svg.as_deref(),
                csv: csv.as_deref(),
                modes,
                pressure_flow,
                gradients,
                accuracy,
                quiet,
            };
            analyze(&tube, &flags)
        }
        Command::Gradcheck { tube, params, criteria, csv, json, quiet } => {
            gradcheck(&tube, &params, &criteria, csv.as_deref(), json, quiet)
        }
        Command::Sweep { tube, param, from, to, absolute, steps, csv, svg, json, quiet } => {
            let range = commands::SweepRange { from, to, absolute, steps };
            sweep(&tube, &param, &range, csv.as_deref(), svg.as_deref(), json, quiet)
        }
        Command::Optimize { problem, output, write_infeasible, quiet, json, method, compare, svg } => {
            let methods = if compare { vec![MethodArg::Slsqp, MethodArg::Cobyla] } else { vec![method] };
            optimize(&problem, output.as_deref(), write_infeasible, quiet, json, &methods, svg.as_deref())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(error) => {
            note(&format!("error: {error:#}"));
            if error.downcast_ref::<output::BadArgument>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
