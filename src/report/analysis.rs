//! The `analyze` report: tube summary, node table, drive mode, mode list and design criteria.

use crate::design::criteria::ELEMENT_ROLL_WARNING;
use crate::design::{Criteria, Criterion};
use crate::geometry::path::Planarity;
use crate::geometry::SegmentShape;
use crate::verification::accuracy::Accuracy;
use crate::{Analysis, Axial, Tube};
use serde_json::{json, Value};
use std::fmt::Write;
use std::path::Path;

/// Round rounding noise of unit vectors to zero for printing (avoids `-0.0000`).
pub fn tidy(x: f64) -> f64 {
    if x.abs() < 1e-12 {
        0.0
    } else {
        x
    }
}

/// `x` with `decimals` decimals where that shows it (0, and magnitudes from 1e-2 to 1e8), else
/// in scientific notation with as many significant digits after the first (a tube of 1000 m
/// legs has omega = 1.44e-7 rad/s, which six decimals print as 0).
pub fn decimal(x: f64, decimals: usize) -> String {
    if x == 0.0 || (1e-2..1e8).contains(&x.abs()) {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.decimals$e}")
    }
}

/// Role of a node for the node table.
fn node_note(tube: &Tube<f64>, analysis: &Analysis, node: usize) -> &'static str {
    let last = analysis.mesh.nodes.len() - 1;
    if node == 0 {
        "inlet clamp"
    } else if node == last {
        "outlet clamp"
    } else if tube.sensors.nodes.contains(&node) {
        "sensor"
    } else {
        ""
    }
}

fn segment_label(tube: &Tube<f64>, index: usize) -> String {
    match tube.path.segments[index].shape {
        SegmentShape::Straight { length } => format!("straight, length {length} m"),
        SegmentShape::Arc { radius, angle, roll } => {
            format!("arc, radius {radius} m, angle {:.4} deg, roll {:.4} deg", angle.to_degrees(), roll.to_degrees())
        }
    }
}

/// Centreline length: the sum of the element initial lengths (m).
fn centreline_length(analysis: &Analysis) -> f64 {
    analysis.element_lengths.iter().sum()
}

/// The readable report.
pub fn text(file: &Path, tube: &Tube<f64>, a: &Analysis, criteria: &Criteria) -> String {
    let mut out = String::new();
    let m = &tube.material;
    let _ = writeln!(out, "Tube {}", file.display());
    let _ = writeln!(
        out,
        "  material: E = {:.4e} Pa, G = {:.4e} Pa, rho = {} kg/m^3",
        m.youngs_modulus, m.shear_modulus, m.density
    );
    let _ = writeln!(
        out,
        "  fluid: rho = {} kg/m^3, mass flow for the phase computation Q = {:e} kg/s",
        tube.fluid.density, tube.fluid.mass_flow
    );
    let plane = if a.planar {
        format!(
            "planar, normal [{:.4}, {:.4}, {:.4}]",
            tidy(a.reference_axis[0]),
            tidy(a.reference_axis[1]),
            tidy(a.reference_axis[2])
        )
    } else if a.mesh.planarity() == Planarity::Straight {
        "straight (in every plane through it: the modes are labelled along / across the sensor axis)".to_string()
    } else {
        "not planar".to_string()
    };
    let _ = writeln!(
        out,
        "  {} segment{}, {} elements, {} nodes, {} DOFs, centreline length {} m, {plane}",
        tube.path.segments.len(),
        if tube.path.segments.len() == 1 { "" } else { "s" },
        a.element_lengths.len(),
        a.mesh.nodes.len(),
        a.dofs,
        decimal(centreline_length(a), 6)
    );
    let _ = writeln!(out, "  model: axial = \"{}\" ({})", tube.axial.name(), axial_meaning(tube.axial));
    for (i, s) in tube.path.segments.iter().enumerate() {
        let _ = writeln!(
            out,
            "  segment {i}: {}, {} elements, D = {:.6} mm, d = {:.6} mm",
            segment_label(tube, i),
            s.elements,
            s.section.outer_diameter * 1e3,
            s.section.inner_diameter * 1e3
        );
    }
    for n in &tube.path.node_shapes {
        let v = |x: &nalgebra::Vector3<f64>| format!("[{:.6}, {:.6}, {:.6}]", x[0], x[1], x[2]);
        let _ = writeln!(out, "  shape.node {}: offset {} m, rotation {} rad", n.index, v(&n.offset), v(&n.rotation));
    }
    let _ = writeln!(out, "\nNodes (positions in m)");
    let _ = writeln!(out, "  {:>5} {:>11} {:>11} {:>11}  note", "node", "x", "y", "z");
    for i in 0..a.mesh.nodes.len() {
        let p = a.mesh.position(i);
        let _ = writeln!(out, "  {i:>5} {:>11.6} {:>11.6} {:>11.6}  {}", p[0], p[1], p[2], node_note(tube, a, i));
    }
    let d = tube.sensors.direction;
    let _ = writeln!(
        out,
        "\nDrive mode {} ({}){}",
        a.drive_mode,
        a.modes.get(a.drive_mode - 1).map_or("", |s| s.kind.label()),
        if a.drive_repeated { ", a repeated frequency: the mode moving the sensors along their axis" } else { "" }
    );
    let _ = writeln!(out, "  omega             {} rad/s  ({} Hz)", decimal(a.omega, 6), decimal(a.frequency_hz(), 6));
    let _ = writeln!(out, "  sensitivity z     {:.6e} rad s/kg  (phase difference per unit mass flow)", a.sensitivity);
    let _ = writeln!(out, "  time lag z/omega  {:.6e} s^2/kg  (sensor time lag per kg/s of flow)", a.time_lag());
    let _ = writeln!(
        out,
        "  sensors: nodes {} and {} along [{:.4}, {:.4}, {:.4}]; node {} leads; theta = {:.6e} rad at Q = {:e} kg/s",
        tube.sensors.nodes[0],
        tube.sensors.nodes[1],
        tidy(d[0]),
        d[1] + 0.0,
        d[2] + 0.0,
        a.leading_sensor,
        a.phase_difference,
        tube.fluid.mass_flow
    );
    let view = &criteria.sensors;
    let _ = writeln!(
        out,
        "  sensor amplitude  {:.4e}, {:.4e} m/sqrt(kg) along the sensor direction at unit modal mass; the weaker, node \
         {}, moves {:.4} of node {}'s amplitude and {:.4} of the mode's largest translation (node {})",
        a.sensor_amplitudes[0],
        a.sensor_amplitudes[1],
        view.weaker_first[0],
        view.balance,
        view.weaker_first[1],
        view.relative_amplitude,
        view.largest_at
    );
    let _ = writeln!(
        out,
        "  v^2 term dropped  omega {:+.1e} relative at Q = {:e} kg/s (the small-flow model's cost: the straight-pipe \
         estimate of the centripetal term of eq. 8, profile factor {}; grows as Q^2)",
        a.centrifugal_shift, tube.fluid.mass_flow, tube.fluid.profile_factor
    );
    let _ = writeln!(out, "\nLowest modes (zero flow)");
    let _ = writeln!(out, "  {:>3} {:>14} {:>12}  kind", "#", "omega (rad/s)", "f (Hz)");
    for (i, mode) in a.modes.iter().enumerate() {
        let marker = if i + 1 == a.drive_mode { "  <- drive" } else { "" };
        let f = mode.omega / (2.0 * std::f64::consts::PI);
        let (omega, f) = (decimal(mode.omega, 4), decimal(f, 4));
        let _ = writeln!(out, "  {:>3} {omega:>14} {f:>12}  {}{marker}", i + 1, mode.kind.label());
    }
    let c = criteria;
    let (lo, hi, extent) = (c.envelope_min, c.envelope_max, c.envelope_extent());
    let _ = writeln!(out, "\nDesign criteria");
    let _ = writeln!(out, "  centreline length        {} m", decimal(c.centreline_length, 6));
    let l = |x: f64| decimal(tidy(x), 4);
    let _ = writeln!(
        out,
        "  envelope                 x {}..{}, y {}..{}, z {}..{} m (extent {} x {} x {} m)",
        l(lo[0]),
        l(hi[0]),
        l(lo[1]),
        l(hi[1]),
        l(lo[2]),
        l(hi[2]),
        l(extent[0]),
        l(extent[1]),
        l(extent[2])
    );
    let _ = match c.smallest_bend_radius {
        r if r.is_finite() => writeln!(out, "  smallest bend radius     {} m", decimal(r, 6)),
        _ => writeln!(out, "  smallest bend radius     none ({})", Criterion::BendRadius.why_absent()),
    };
    let (centreline, element, per_diameter) = c.smallest_centreline_radius;
    if centreline.is_finite() {
        let _ = writeln!(
            out,
            "  centreline radius        {} m ({per_diameter:.3} D, element {element}: the cubic centreline's \
             radius at an element end, which also sees the S-curve of a node moved without turning)",
            decimal(centreline, 6)
        );
    }
    // Shown where a node's rotations leave one (zero to rounding on a path's own mesh).
    let (roll, element) = c.largest_element_roll;
    if roll > 1e-9 {
        let _ = writeln!(
            out,
            "  largest element roll     {:.3} deg (element {element}: its end triads rolled against each other about \
             its axis, which eq. (1) reads as torsion; warned above {:.0} deg)",
            roll.to_degrees(),
            ELEMENT_ROLL_WARNING.to_degrees()
        );
    }
    let _ = match c.smallest_clearance {
        d if d.is_finite() => {
            writeln!(
                out,
                "  smallest clearance       {} m (between parts of the tube far apart along it)",
                decimal(d, 6)
            )
        }
        _ => writeln!(out, "  smallest clearance       none ({})", Criterion::Clearance.why_absent()),
    };
    let stress = c.value(Criterion::WallStress);
    if stress.is_finite() {
        let _ = writeln!(
            out,
            "  largest wall stress      {stress:.6e} Pa (hoop stress at the bore under the design pressure {:e} Pa)",
            tube.fluid.design_pressure
        );
    }
    for warning in c.warnings() {
        let _ = writeln!(out, "  WARNING: {warning}");
    }
    match (c.coriolis_mode, c.frequency_ratio) {
        (Some((mode, omega)), Some(ratio)) => {
            let _ = writeln!(
                out,
                "  Coriolis mode            {mode} at {} rad/s, {ratio:.4} x the drive frequency",
                decimal(omega, 4)
            );
        }
        _ => {
            let _ = writeln!(out, "  Coriolis mode            none: {}", Criterion::FrequencyRatio.why_absent());
        }
    }
    let dp = &c.pressure_drop;
    let _ = writeln!(
        out,
        "  pressure drop            {:.6e} Pa at Q = {:e} kg/s, viscosity {:e} Pa s ({}, Re = {:.1})",
        dp.pascal,
        dp.mass_flow,
        tube.fluid.viscosity,
        dp.regime.label(),
        dp.reynolds
    );
    if let Some(distance) = c.nearest_mode_distance {
        let _ = writeln!(out, "  nearest other mode       {:.2} % from the drive frequency", 100.0 * distance);
    }
    out
}

/// The criteria as JSON. A quantity the tube does not have (no bend, no clearance, no other
/// listed mode) is left out, never written as `null`: a `null` in a report is a non-finite
/// number, which the callers refuse ([`super::first_null`]).
fn criteria_json(c: &Criteria) -> Value {
    let v = |x: nalgebra::Vector3<f64>| json!([x[0], x[1], x[2]]);
    let mut out = json!({
        "centreline_length_m": c.centreline_length,
        "envelope_min_m": v(c.envelope_min),
        "envelope_max_m": v(c.envelope_max),
        "envelope_extent_m": v(c.envelope_extent()),
        "pressure_drop_pa": c.pressure_drop.pascal,
        "pressure_drop_mass_flow_kg_s": c.pressure_drop.mass_flow,
        "reynolds_number": c.pressure_drop.reynolds,
        "flow_regime": c.pressure_drop.regime.label(),
        "warnings": c.warnings(),
        "by_name": c
            .named
            .iter()
            .filter(|(_, v)| v.is_finite() || v.is_nan())
            .map(|(k, v)| (k.name(), json!(v)))
            .collect::<serde_json::Map<_, _>>(),
        "units": c
            .named
            .iter()
            .filter(|(_, v)| v.is_finite() || v.is_nan())
            .map(|(k, _)| (k.name(), json!(k.unit())))
            .collect::<serde_json::Map<_, _>>(),
    });
    let optional = [
        ("smallest_bend_radius_m", Some(c.smallest_bend_radius).filter(|r| *r != f64::INFINITY).map(|r| json!(r))),
        ("smallest_clearance_m", Some(c.smallest_clearance).filter(|r| *r != f64::INFINITY).map(|r| json!(r))),
        (
            "smallest_centreline_radius_m",
            Some(c.smallest_centreline_radius.0).filter(|r| *r != f64::INFINITY).map(|r| json!(r)),
        ),
        ("largest_element_roll_rad", Some(json!(c.largest_element_roll.0))),
        ("largest_element_roll_element", Some(json!(c.largest_element_roll.1))),
        ("coriolis_mode", c.coriolis_mode.map(|(mode, _)| json!(mode))),
        ("coriolis_mode_omega_rad_s", c.coriolis_mode.map(|(_, omega)| json!(omega))),
        ("frequency_ratio", c.frequency_ratio.map(|r| json!(r))),
        ("nearest_mode_relative_distance", c.nearest_mode_distance.map(|d| json!(d))),
    ];
    for (key, value) in optional {
        if let Some(x) = value {
            out[key] = x;
        }
    }
    out
}

/// The JSON report (SI units; key suffixes name them).
pub fn json(file: &Path, tube: &Tube<f64>, a: &Analysis, criteria: &Criteria) -> Value {
    let nodes: Vec<Value> = (0..a.mesh.nodes.len())
        .map(|i| {
            let p = a.mesh.position(i);
            json!({
                "index": i,
                "position_m": [p[0], p[1], p[2]],
                "role": node_note(tube, a, i),
            })
        })
        .collect();
    let elements: Vec<Value> = a
        .element_lengths
        .iter()
        .enumerate()
        .map(|(i, l0)| {
            let section = a.mesh.sections[i];
            json!({
                "index": i,
                "nodes": [i, i + 1],
                "segment": a.mesh.segment_of_element[i],
                "initial_length_m": l0,
                "outer_diameter_m": section.outer_diameter,
                "inner_diameter_m": section.inner_diameter,
            })
        })
        .collect();
    let modes: Vec<Value> = a
        .modes
        .iter()
        .map(|m| {
            json!({
                "omega_rad_s": m.omega,
                "frequency_hz": m.omega / (2.0 * std::f64::consts::PI),
                "kind": m.kind.label(),
                "axis_share": m.axis_share,
                "shape_m_per_sqrt_kg": m.shape.iter().map(|u| [u[0], u[1], u[2]]).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "file": file.display().to_string(),
        "omega_rad_s": a.omega,
        "frequency_hz": a.frequency_hz(),
        "sensitivity_rad_s_per_kg": a.sensitivity,
        "time_lag_s2_per_kg": a.time_lag(),
        "phase_difference_rad": a.phase_difference,
        "mass_flow_kg_s": tube.fluid.mass_flow,
        "centrifugal_shift_relative": a.centrifugal_shift,
        "leading_sensor": a.leading_sensor,
        "sensor_amplitudes_m_per_sqrt_kg": a.sensor_amplitudes,
        "sensors": { "nodes": tube.sensors.nodes, "direction": tube.sensors.direction.map(|x| x + 0.0).as_slice() },
        "drive_mode": a.drive_mode,
        "drive_repeated": a.drive_repeated,
        "planar": a.planar,
        "node_shapes": tube.path.node_shapes.iter().map(|n| json!({
            "index": n.index,
            "offset_m": [n.offset[0], n.offset[1], n.offset[2]],
            "rotation_rad": [n.rotation[0], n.rotation[1], n.rotation[2]],
        })).collect::<Vec<_>>(),
        "eigen_solver": match a.solver {
            crate::analysis::Solver::Chain => "chain",
            crate::analysis::Solver::Dense => "dense",
        },
        "centreline_length_m": centreline_length(a),
        "modes": modes,
        "criteria": criteria_json(criteria),
        "nodes": nodes,
        "drive_mode_shape": a.drive_shape.iter().enumerate().map(|(i, u)| json!({
            "index": i,
            "real_m_per_sqrt_kg": [u[0].re, u[1].re, u[2].re],
            "imaginary_m_per_sqrt_kg": [u[0].im, u[1].im, u[2].im],
        })).collect::<Vec<_>>(),
        "elements": elements,
        "dofs": a.dofs,
        "model": { "axial": tube.axial.name() },
    })
}

/// What an axial model means, for the report.
fn axial_meaning(axial: Axial) -> &'static str {
    match axial {
        Axial::Rigid => {
            "the paper's reduction: eps_1 = 0 in all elements but the last; modes that stretch the tube come out stiff"
        }
        Axial::Flexible => "eps_1 of every element a DOF with stiffness E A / l0: converges to the classical beam",
    }
}

/// The discretization error estimate as JSON (the `accuracy` key; `rigid_over_flexible` only for
/// axially rigid elements).
pub fn accuracy_json(e: &Accuracy) -> Value {
    let mut out = json!({
        "omega_rad_s_extrapolated": e.omega_extrapolated,
        "sensitivity_rad_s_per_kg_extrapolated": e.z_extrapolated,
        "omega_relative_error": e.omega_relative_error,
        "z_relative_error": e.z_relative_error,
        "observed_order": e.observed_order,
        "z_settled": e.z_settled,
    });
    match &e.rigid_over_flexible {
        Some(Ok(m)) => {
            out["rigid_over_flexible"] = json!({
                "omega_relative": m.omega_relative,
                "z_relative": m.z_relative,
                "flexible_mode": m.flexible_mode,
                "shape_match": m.shape_match,
            });
        }
        Some(Err(why)) => out["rigid_over_flexible_error"] = json!(why),
        None => {}
    }
    out
}

/// The readable discretization error estimate of a mesh of `elements` elements driven in mode
/// `drive_mode` (with the axial model's error for axially rigid elements).
pub fn accuracy_text(e: &Accuracy, elements: usize, drive_mode: usize) -> String {
    let mut out = format!(
        "\nDiscretization error (Richardson extrapolation from {elements}, {} and {} elements, observed order {:.2})\n",
        2 * elements,
        4 * elements,
        e.observed_order
    );
    // Six decimals for a meter's frequencies; a tiny one (a kilometre-long tube) in exponent
    // form, whose digits the relative error needs.
    let omega = match e.omega_extrapolated {
        w if w.abs() >= 1.0 => format!("{w:.6}"),
        w => format!("{w:.6e}"),
    };
    let _ = writeln!(
        out,
        "  omega  extrapolated {omega} rad/s, relative error of this mesh {:.2e}",
        e.omega_relative_error
    );
    let _ = writeln!(
        out,
        "  z      extrapolated {:.6e} rad s/kg, relative error of this mesh {:.2e}",
        e.z_extrapolated, e.z_relative_error
    );
    if !e.z_settled {
        let _ = writeln!(
            out,
            "  WARNING: z's differences from mesh to mesh do not shrink with one sign (z has not reached its \
             asymptotic range on these meshes): its error estimate is a rough guide; refine the mesh and rerun"
        );
    }
    match &e.rigid_over_flexible {
        Some(Ok(m)) => {
            let renumbered = match m.flexible_mode {
                j if j == drive_mode => String::new(),
                j => format!(", whose mode {j} has the drive mode's shape"),
            };
            let _ = writeln!(
                out,
                "  (the mesh error only; the model error of the axially rigid elements, rigid / flexible - 1 on \
                 this mesh against [model] axial = \"flexible\"{renumbered}, which refining does not remove: \
                 omega {:+.2e}, z {:+.2e})",
                m.omega_relative, m.z_relative
            );
        }
        Some(Err(why)) => {
            let _ =
                writeln!(out, "  (the mesh error only; the axially rigid elements' model error is not known: {why})");
        }
        None => {
            let _ = writeln!(out, "  (the mesh error only; its limit is the classical, axially flexible beam)");
        }
    }
    out
}

impl super::run::AnalyzeReport {
    /// The report as JSON (`analyze --json`): [`fn@json`], with `gradients` and `accuracy` when
    /// computed (`accuracy_error`, the reason, where the estimate failed).
    pub fn json(&self, file: &Path, tube: &Tube<f64>) -> Value {
        let mut value = json(file, tube, &self.analysis, &self.criteria);
        if let Some(g) = &self.gradients {
            value["gradients"] = super::gradients_json(g);
            value["gradient_ties"] = super::gradients::ties_json(&g.ties);
        }
        match &self.accuracy {
            Some(Ok(e)) => value["accuracy"] = accuracy_json(e),
            Some(Err(why)) => value["accuracy_error"] = Value::from(why.to_string()),
            None => {}
        }
        value
    }

    /// The readable report (`analyze`): [`text`], then the gradients and the error estimate.
    pub fn text(&self, file: &Path, tube: &Tube<f64>) -> String {
        let mut out = text(file, tube, &self.analysis, &self.criteria);
        if let Some(g) = &self.gradients {
            out += &super::gradients_text(g);
        }
        match &self.accuracy {
            Some(Ok(e)) => out += &accuracy_text(e, self.analysis.element_lengths.len(), self.analysis.drive_mode),
            Some(Err(why)) => out += &format!("\nDiscretization error: not estimated: {why}\n"),
            None => {}
        }
        out
    }
}

/// The CSV exports of `analyze --csv DIR`, as (file name, contents): the nodes, the listed modes
/// with their nodal shapes, and the drive mode's complex shape per node (SI units, eq. (16)
/// normalization: unit modal mass).
pub fn csv_files(tube: &Tube<f64>, a: &Analysis) -> Vec<(&'static str, String)> {
    let mut nodes = String::from("node,x_m,y_m,z_m,role\n");
    for i in 0..a.mesh.nodes.len() {
        let p = a.mesh.position(i);
        let _ = writeln!(nodes, "{i},{:e},{:e},{:e},{}", p[0], p[1], p[2], node_note(tube, a, i));
    }
    let mut modes = String::from("mode,omega_rad_s,frequency_hz,kind,axis_share\n");
    let mut shapes = String::from("mode,node,ux_m_per_sqrt_kg,uy_m_per_sqrt_kg,uz_m_per_sqrt_kg\n");
    for (j, m) in a.modes.iter().enumerate() {
        let hz = m.omega / (2.0 * std::f64::consts::PI);
        let _ = writeln!(modes, "{},{:e},{:e},{},{:e}", j + 1, m.omega, hz, m.kind.label(), m.axis_share);
        for (i, u) in m.shape.iter().enumerate() {
            let _ = writeln!(shapes, "{},{i},{:e},{:e},{:e}", j + 1, u[0], u[1], u[2]);
        }
    }
    let mut drive = String::from("node,re_ux_m_per_sqrt_kg,re_uy_m_per_sqrt_kg,re_uz_m_per_sqrt_kg,im_ux_m_per_sqrt_kg,im_uy_m_per_sqrt_kg,im_uz_m_per_sqrt_kg\n");
    for (i, u) in a.drive_shape.iter().enumerate() {
        let _ =
            writeln!(drive, "{i},{:e},{:e},{:e},{:e},{:e},{:e}", u[0].re, u[1].re, u[2].re, u[0].im, u[1].im, u[2].im);
    }
    vec![("nodes.csv", nodes), ("modes.csv", modes), ("mode_shapes.csv", shapes), ("drive_mode_shape.csv", drive)]
}

#[cfg(test)]
mod tests {
    use super::decimal;

    /// Fixed decimals where they show the number, scientific notation where they would print
    /// 0 or a string of digits (omega of 1.44e-7 rad/s printed as 0.000000).
    #[test]
    fn numbers_keep_their_digits_at_any_magnitude() {
        let cases = [
            (520.284342, 6, "520.284342"),
            (0.0, 4, "0.0000"),
            (1.443568e-7, 6, "1.443568e-7"),
            (-0.05, 2, "-0.05"),
            (1.661152e12, 4, "1.6612e12"),
        ];
        for (x, decimals, text) in cases {
            assert_eq!(decimal(x, decimals), text);
        }
    }
}
