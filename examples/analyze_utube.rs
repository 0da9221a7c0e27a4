//! Analyse the bundled Sultan-Hemp U-tube from Rust: the drive frequency, the sensitivity,
//! the discretization error of the mesh, and the exact gradient of omega and z to a few shape
//! parameters.
//!
//! ```sh
//! cargo run --release --example analyze_utube
//! ```

use coriolis::analysis::{analyze_with_state, Options};
use coriolis::design::rates::criteria_gradients;
use coriolis::design::Criterion;
use coriolis::sensitivity::Parameter;
use coriolis::verification::accuracy::accuracy;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
    let tube = coriolis::load_tube(std::path::Path::new(file))?;
    let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default())?;
    println!("omega = {:.3} rad/s, z = {:.4e} rad s/kg", analysis.omega, analysis.sensitivity);
    let error = accuracy(&tube)?;
    println!(
        "mesh error: omega {:.1e}, z {:.1e} (relative; Richardson, observed order {:.2})",
        error.omega_relative_error, error.z_relative_error, error.observed_order
    );
    let parameters: Vec<Parameter> = ["outer_diameter", "segment.1.radius", "node.8.y"]
        .iter()
        .map(|n| Parameter::parse(n, &tube))
        .collect::<Result<_, _>>()?;
    let criteria = [Criterion::Omega, Criterion::Sensitivity];
    let table =
        criteria_gradients(&tube, &analysis, &state, &parameters, &criteria, tube.fluid.mass_flow, &mut |_| ())?;
    for (p, row) in parameters.iter().zip(&table) {
        println!(
            "d/d {:<18} omega {:>12.5e} rad/s/{unit}, z {:>12.5e} rad s/kg/{unit}",
            p.name(),
            row[0],
            row[1],
            unit = p.unit()
        );
    }
    Ok(())
}
