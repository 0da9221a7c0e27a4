//! The four commands: read the inputs, refuse outputs that would replace them, run the
//! numerics, check that every number is finite, then print and write. Exit statuses beyond 0 and
//! 1 are the documented results of `gradcheck` and `optimize`.

mod analyze;
mod gradcheck;
mod optimize;
mod sweep;

pub use analyze::{analyze, AnalyzeFlags};
pub use gradcheck::gradcheck;
pub use optimize::optimize;
pub use sweep::{sweep, SweepRange};

use crate::output::note;
use std::path::Path;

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
