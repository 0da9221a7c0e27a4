//! Readable and JSON reports of the commands, one file per command, and the computations
//! behind them ([`run`]): the edge of the library that the command line and the Python module
//! share, so that both print the same keys.

mod analysis;
mod gradients;
mod optimization;
pub mod run;
mod sweep;

pub use analysis::{accuracy_json, accuracy_text, csv_files, json, text, tidy};
pub use gradients::{gradcheck_csv, gradcheck_json, gradcheck_text, gradients_json, gradients_text, Gradients};
pub use optimization::{comparison_text, optimize_json, optimize_runs_json, optimize_text};
pub use sweep::{sweep_csv, sweep_json, sweep_text};
