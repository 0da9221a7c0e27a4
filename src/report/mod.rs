//! Readable and JSON reports of the commands, one file per command, and the computations
//! behind them ([`run`]): the edge of the library that the command line and the Python module
//! share, so that both print the same keys.

mod analysis;
mod gradients;
mod optimization;
pub mod run;
mod sweep;

/// The JSON pointer of the first `null` in `value` (serde_json writes a non-finite number as
/// `null`, so a report with one is refused by its callers rather than printed).
pub fn first_null(value: &serde_json::Value) -> Option<String> {
    fn walk(value: &serde_json::Value, at: &str) -> Option<String> {
        match value {
            serde_json::Value::Null => Some(if at.is_empty() { "/".to_string() } else { at.to_string() }),
            serde_json::Value::Array(items) => {
                items.iter().enumerate().find_map(|(i, v)| walk(v, &format!("{at}/{i}")))
            }
            serde_json::Value::Object(map) => map.iter().find_map(|(k, v)| walk(v, &format!("{at}/{k}"))),
            _ => None,
        }
    }
    walk(value, "")
}

pub use analysis::{accuracy_json, accuracy_text, csv_files, json, text, tidy};
pub use gradients::{gradcheck_csv, gradcheck_json, gradcheck_text, gradients_json, gradients_text, Gradients};
pub use optimization::{comparison_text, optimize_json, optimize_runs_json, optimize_text, optimized_tube_file};
pub use sweep::{sweep_csv, sweep_json, sweep_text};
