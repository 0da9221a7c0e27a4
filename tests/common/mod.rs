//! Helpers shared by the integration tests.
#![allow(dead_code)]

use coriolis::analysis::{analyze_with_state, Options};
use coriolis::geometry::{Path, Section, Segment, SegmentShape};
use coriolis::sensitivity::hand::HandSensitivity;
use coriolis::sensitivity::shape_rates::ShapeRate;
use coriolis::sensitivity::system_rates::SystemRate;
use coriolis::sensitivity::Parameter;
use coriolis::{Axial, Fluid, Material, Sensors, Tube};
use nalgebra::{DVector, Vector3};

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

/// The adjoint form of the hand-derived sensitivities (mesh gradients of omega, z and the listed
/// frequencies, then a dot product per parameter) equals the forward form (one sweep per
/// parameter) on every parameter of `tube`: to 1e-9 relative, or 1e-11 of the largest rate of
/// that output over the parameters (a rate of rounding size, a rigid turn).
pub fn adjoint_matches_forward(tube: &Tube<f64>) {
    let (a, state) = analyze_with_state(tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let hand = HandSensitivity::new(tube, &a, &state, a.phase_difference.signum()).expect("derivatives");
    let modes: Vec<(f64, DVector<f64>)> =
        (0..a.modes.len()).map(|j| (state.undamped.omegas[j], state.undamped.shapes.column(j).into_owned())).collect();
    let gradients = hand.mesh_gradients(&modes, false);
    let parameters = Parameter::all(tube);
    let mut rows = Vec::new();
    for parameter in &parameters {
        let shape = ShapeRate::new(tube, &a.mesh, parameter);
        let rate = SystemRate::new(tube, &a.mesh, state.chain(), &shape);
        let (omega, z) = hand.derivative_along(&rate);
        let mut forward = vec![omega, z];
        let mut adjoint = vec![gradients.omega.along(&shape), gradients.z.along(&shape)];
        for ((omega_j, phi), g) in modes.iter().zip(&gradients.modes) {
            let (u, du) = rate.forward(phi);
            let [dm, _, dk] = rate.products(phi, &u, &du);
            forward.push((phi.dot(&dk) - omega_j * omega_j * phi.dot(&dm)) / (2.0 * omega_j));
            adjoint.push(g.along(&shape));
        }
        rows.push((parameter.name(), forward, adjoint));
    }
    let outputs = rows[0].1.len();
    for k in 0..outputs {
        let scale = rows.iter().fold(0.0_f64, |m, r| m.max(r.1[k].abs()));
        for (name, forward, adjoint) in &rows {
            let (f, b) = (forward[k], adjoint[k]);
            assert!(
                (f - b).abs() <= 1e-9 * f.abs() + 1e-11 * scale,
                "{} output {k} along {name}: forward {f:e}, adjoint {b:e}",
                tube.axial.name()
            );
        }
    }
}

/// A nearly straight spatial steel tube (20 / 18 mm, water): three 0.2 m straights joined by two
/// 0.01-degree arcs of 1 km radius, the second rolled by 90 degrees, `per_segment` elements in
/// each of the five segments, sensors where the first and last straights meet the arcs measuring
/// along x, at `mass_flow` (kg/s) and `[model] axial` = `axial`. Its two lowest modes are 1.4e-6
/// of the frequency apart.
pub fn nearly_straight_spatial(per_segment: usize, mass_flow: f64, axial: &str) -> Tube<f64> {
    let straight = format!("[[path.segment]]\nkind = \"straight\"\nlength = 0.2\nelements = {per_segment}\n");
    let arc = |roll: f64| {
        format!("[[path.segment]]\nkind = \"arc\"\nradius = 1000.0\nangle = 0.01\nroll = {roll}\nelements = {per_segment}\n")
    };
    let text = format!(
        "[material]\nyoungs_modulus = 2.08e11\nshear_modulus = 8.0e10\ndensity = 8027.0\n\
         [fluid]\ndensity = 1000.0\nmass_flow = {mass_flow:e}\n\
         [section]\nouter_diameter = 0.02\ninner_diameter = 0.018\n\
         [path]\nstart = [0, 0, 0]\ndirection = [0, 1, 0]\nnormal = [1, 0, 0]\n\
         {straight}{}{straight}{}{straight}\
         [sensors]\nnodes = [{per_segment}, {}]\ndirection = [1, 0, 0]\n[model]\naxial = \"{axial}\"\n",
        arc(0.0),
        arc(90.0),
        4 * per_segment
    );
    coriolis::parse_tube(&text, "nearly_straight_spatial.toml").expect("valid tube")
}
