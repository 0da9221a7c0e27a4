//! `coriolis gradcheck`: the three-way derivative check.

use super::{about, load_tube, warn_design};
use crate::output::{self, check_outputs, finite_json, note, print, BadArgument, Output};
use anyhow::Context;
use coriolis::report::{self, run};
use std::path::Path;
use std::process::ExitCode;

/// Exit status of `gradcheck` when some derivative check failed.
const CHECKS_FAILED: u8 = 3;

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
