//! Helpers shared by the integration tests.
#![allow(dead_code)]

use coriolis::geometry::{Path, Section, Segment, SegmentShape};
use coriolis::{Axial, Fluid, Material, Sensors, Tube};
use nalgebra::Vector3;

/// Path of the bundled U-tube fixture.
pub const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");

/// The fixture's text.
pub fn fixture_text() -> String {
    std::fs::read_to_string(FIXTURE).expect("fixture is readable")
}

/// The parsed fixture.
pub fn fixture() -> Tube<f64> {
    coriolis::load_tube(std::path::Path::new(FIXTURE)).expect("fixture is valid")
}

/// The fixture with every segment divided `factor` times finer; sensors kept at the leg tops.
pub fn refined_utube(factor: usize) -> Tube<f64> {
    let mut tube = fixture();
    for segment in &mut tube.path.segments {
        segment.elements *= factor;
    }
    let n: usize = tube.path.segments.iter().map(|s| s.elements).sum();
    let leg = tube.path.segments[0].elements;
    tube.sensors.nodes = [leg, n - leg];
    tube
}

/// Steel tube with water, diameters 20 / 18 mm.
pub fn steel_and_water() -> (Material, Fluid, Section<f64>) {
    (
        Material { youngs_modulus: 2.0e11, shear_modulus: 8.0e10, density: 7800.0 },
        Fluid {
            density: 1000.0,
            profile_factor: 1.0,
            mass_flow: 1e-3,
            viscosity: 1e-3,
            design_pressure: 0.0,
            bend_losses: true,
        },
        Section { outer_diameter: 0.02, inner_diameter: 0.018 },
    )
}

/// A straight clamped-clamped tube along x of `length` m in `elements` elements, sensors at the
/// quarter points measuring along `direction`.
pub fn straight_tube(length: f64, elements: usize, direction: Vector3<f64>) -> Tube<f64> {
    let (material, fluid, section) = steel_and_water();
    Tube {
        material,
        fluid,
        path: Path {
            start: Vector3::zeros(),
            direction: Vector3::x(),
            normal: Vector3::y(),
            segments: vec![Segment { shape: SegmentShape::Straight { length }, elements, section }],
            node_shapes: Vec::new(),
        },
        sensors: Sensors { nodes: [elements / 4, 3 * elements / 4], direction },
        drive_mode: 1,
        axial: Axial::Rigid,
    }
}

/// Relative difference `|a - b| / |b|`.
pub fn relative(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// A spatial tube: a straight, two rolled arcs and a straight, sensors measuring along z.
pub fn spatial_tube() -> Tube<f64> {
    let (material, fluid, section) = steel_and_water();
    let arc = |radius: f64, angle: f64, roll: f64| Segment {
        shape: SegmentShape::Arc { radius, angle: angle.to_radians(), roll: roll.to_radians() },
        elements: 5,
        section,
    };
    Tube {
        material,
        fluid,
        path: Path {
            start: Vector3::new(0.1, -0.2, 0.3),
            direction: Vector3::new(0.0, 1.0, 0.2),
            normal: Vector3::new(1.0, 0.0, 0.0),
            segments: vec![
                Segment { shape: SegmentShape::Straight { length: 0.2 }, elements: 3, section },
                arc(0.1, 120.0, 30.0),
                arc(0.15, 90.0, -60.0),
                Segment { shape: SegmentShape::Straight { length: 0.1 }, elements: 2, section },
            ],
            node_shapes: Vec::new(),
        },
        sensors: Sensors { nodes: [3, 12], direction: Vector3::new(0.3, -0.2, 1.0).normalize() },
        drive_mode: 1,
        axial: Axial::Rigid,
    }
}
