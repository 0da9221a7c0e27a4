//! What the paper's axially rigid reduction costs on the bundled U-tube, per mode family: each
//! mode's frequency in both axial models (`[model] axial`) on the fixture's mesh and refined 8
//! times, and the difference on the refined mesh (a model error, which refinement does not
//! remove; the mesh error is what `analyze --accuracy` estimates). Prints a Markdown table.
//!
//! `cargo run --release --example axial_cost`

use coriolis::analysis::{analyze, Analysis, ModeKind, Options};
use coriolis::{Axial, Tube};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
    let fixture = coriolis::load_tube(std::path::Path::new(file))?;
    let run = |factor: usize, axial: Axial| -> Result<Analysis, coriolis::AnalysisError> {
        analyze(&Tube { axial, ..fixture.refined(factor) }, &Options { mode_count: 8 })
    };
    let [coarse_rigid, coarse_flexible, fine_rigid, fine_flexible] =
        [run(1, Axial::Rigid)?, run(1, Axial::Flexible)?, run(8, Axial::Rigid)?, run(8, Axial::Flexible)?];
    let family = |a: &Analysis, kind: ModeKind| -> Vec<f64> {
        a.modes.iter().filter(|m| m.kind == kind).map(|m| m.omega).collect()
    };
    let elements = |a: &Analysis| a.element_lengths.len();
    println!(
        "| mode | rigid, {} el. (rad/s) | flexible, {} el. | rigid, {} el. | flexible, {} el. | rigid over flexible, {} el. |",
        elements(&coarse_rigid),
        elements(&coarse_flexible),
        elements(&fine_rigid),
        elements(&fine_flexible),
        elements(&fine_flexible)
    );
    println!("|---|---|---|---|---|---|");
    for kind in [ModeKind::OutOfPlane, ModeKind::InPlane] {
        let [a, b, c, d] = [&coarse_rigid, &coarse_flexible, &fine_rigid, &fine_flexible].map(|a| family(a, kind));
        for (j, (((a, b), c), d)) in a.iter().zip(&b).zip(&c).zip(&d).enumerate() {
            println!(
                "| {} {} | {a:.2} | {b:.2} | {c:.2} | {d:.2} | {:+.3} % |",
                kind.label(),
                j + 1,
                100.0 * (c / d - 1.0)
            );
        }
    }
    let z = |a: &Analysis| a.sensitivity;
    println!(
        "\nDrive (out-of-plane 1): z {:.6e} (rigid) and {:.6e} (flexible) rad s/kg on {} elements, relative difference {:.1e}.",
        z(&fine_rigid),
        z(&fine_flexible),
        elements(&fine_rigid),
        (z(&fine_rigid) / z(&fine_flexible) - 1.0).abs()
    );
    Ok(())
}
