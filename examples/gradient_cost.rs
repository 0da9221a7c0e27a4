//! One job on the bundled U-tube refined `FACTOR` times, repeated `REPS` times, for counting its
//! instructions under valgrind (`scripts/instructions.sh` turns the counts into ratios, which
//! unlike wall times come out the same on every run):
//!
//! - `none`: load and refine the tube only (the fixed cost the script subtracts);
//! - `fast`: the analysis to omega and z (`mode_count = 1`);
//! - `stateful`: the analysis the sensitivities start from (6 listed modes and their shapes);
//! - `gradient`: `analyze --gradients`: the analysis, the criteria and the gradient of every
//!   criterion to every parameter (the bench's `gradient_all_criteria/all_parameters`);
//! - `gradient1`: the same with one mode listed (`--modes 1`, the fast analysis's options): no
//!   listed frequencies, frequency ratio or mode separation among the criteria.
//!
//! `cargo run --release --example gradient_cost -- FACTOR JOB REPS`

use coriolis::analysis::{analyze, analyze_with_state, Options};
use coriolis::report::run::{analyze_report, AnalyzeRequest};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [factor, job, reps] = args.as_slice() else {
        return Err("usage: gradient_cost FACTOR none|fast|stateful|gradient|gradient1 REPS".into());
    };
    let (factor, reps): (usize, usize) = (factor.parse()?, reps.parse()?);
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
    let tube = coriolis::load_tube(std::path::Path::new(file))?.refined(factor);
    let gradients = AnalyzeRequest { gradients: true, ..AnalyzeRequest::default() };
    for _ in 0..reps {
        match job.as_str() {
            "none" => {}
            "fast" => drop(analyze(&tube, &Options { mode_count: 1 })?),
            "stateful" => drop(analyze_with_state(&tube, tube.path.mesh(), &Options::default())?),
            "gradient" => drop(analyze_report(&tube, &gradients, &mut |_| ())?),
            "gradient1" => drop(analyze_report(&tube, &AnalyzeRequest { modes: 1, ..gradients }, &mut |_| ())?),
            other => return Err(format!("unknown job `{other}`: none, fast, stateful, gradient or gradient1").into()),
        }
    }
    Ok(())
}
