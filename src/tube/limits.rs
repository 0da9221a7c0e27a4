//! The one validation layer: the ranges every value of a tube must lie in before it reaches the
//! numerics, whether it comes from a tube file, a `sweep` or an `optimize` step.
//!
//! Two kinds of range are enforced. Physical ones: positive, finite sizes, Poisson's ratio
//! `nu = E / (2 G) - 1` in (-1, 0.5], arcs of at most 360 degrees, walls thinner than the tube.
//! Representable ones: every magnitude is kept to a band, many decades wide around any real
//! meter, inside which the analysis stays finite and exact to rounding (`tests/fuzz_inputs.rs`
//! and `tests/bad_input.rs` probe its edges); a value outside it is refused with the limit named.

use super::Tube;
use crate::geometry::path::{Mesh, SegmentShape};
use crate::geometry::section::Section;

/// A value outside its valid range: the tube-file key it comes from and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct Invalid {
    /// The tube-file key, e.g. `path.segment[2].radius` or `material.shear_modulus`.
    pub key: String,
    /// What is wrong, with the value and the limit.
    pub message: String,
}

/// `x` for a message: as Rust prints it for magnitudes from 1e-5 to 1e16 (`0.05`, `1`, `200000`),
/// in exponent form outside them (`1e300`, `5e-324`) instead of hundreds of digits.
pub fn shown(x: f64) -> String {
    let magnitude = x.abs();
    if magnitude == 0.0 || !x.is_finite() || (1e-5..1e16).contains(&magnitude) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `x` to `digits` significant digits, for messages (`0.5700000000000001` as `0.57`).
pub fn significant(x: f64, digits: usize) -> f64 {
    format!("{x:.*e}", digits.saturating_sub(1)).parse().unwrap_or(x)
}

/// `text` (a parser's message) with every number of more than 24 digits in exponent form: serde
/// writes a float it did not expect in full, `1e-300` as 300 digits.
pub fn with_short_numbers(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find(|c: char| c.is_ascii_digit()) {
        out.push_str(&rest[..start]);
        let run = &rest[start..];
        let end = run.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(run.len());
        let number = &run[..end];
        match number.parse::<f64>() {
            Ok(x) if number.len() > 24 => out.push_str(&shown(x)),
            _ => out.push_str(number),
        }
        rest = &run[end..];
    }
    out.push_str(rest);
    out
}

/// A closed range of valid magnitudes, with its unit for messages.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// SI unit, for messages.
    pub unit: &'static str,
}

impl Range {
    /// `value` if it is finite and inside the range, else why not.
    pub fn check(&self, key: &str, value: f64) -> Result<f64, Invalid> {
        let fail = |message: String| Err(Invalid { key: key.to_string(), message });
        if !value.is_finite() {
            return fail(format!("must be a finite number, got {value}"));
        }
        if self.min > 0.0 && value <= 0.0 {
            // A number written below the smallest double (1e-400) is read as 0.
            let read = if value == 0.0 {
                " (0 is also what a number written below about 5e-324 reads as, or a change lost to the rounding of \
                 the value it changes)"
            } else {
                ""
            };
            return fail(format!("must be positive, got {}{read}", shown(value)));
        }
        if value < self.min || value > self.max {
            let unit = if self.unit.is_empty() { String::new() } else { format!(" {}", self.unit) };
            return fail(format!(
                "{}{unit} is outside the accepted range {} ..= {}{unit}",
                shown(value),
                shown(self.min),
                shown(self.max),
            ));
        }
        Ok(value)
    }
}

/// The accepted ranges, one per kind of value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Segment lengths and bend radii (m).
    pub length: Range,
    /// Outer and inner diameters (m).
    pub diameter: Range,
    /// Young's and shear moduli (Pa).
    pub modulus: Range,
    /// Wall density (kg/m^3).
    pub wall_density: Range,
    /// Fluid density (kg/m^3): gases at low pressure to the heaviest liquids.
    pub fluid_density: Range,
    /// Dynamic viscosity (Pa s).
    pub viscosity: Range,
    /// Design pressure (Pa gauge): none to 1e10 (far above any tube's burst pressure).
    pub design_pressure: Range,
    /// Mass flow (kg/s): z is exact to rounding down to the smallest (the phase is linear in
    /// the flow), while subnormal flows lose it.
    pub mass_flow: Range,
    /// The velocity profile factor `k~` of eq. (8): 1 (uniform) to 2 (laminar, on the
    /// momentum-flux definition).
    pub profile_factor: Range,
    /// Each coordinate of the inlet point (m); the numerics, the clearance and the extents work
    /// relative to it, so only the printed positions, the envelope and the outlet carry the offset.
    pub coordinate: Range,
    /// Bend angle of an arc (degrees).
    pub angle: Range,
    /// Roll of an arc (degrees, either sign).
    pub roll: Range,
    /// Each component of a node's offset (m, either sign).
    pub node_offset: Range,
    /// The angle of a node's rotation vector, its length (rad): at most a half turn, beyond
    /// which another, shorter vector gives the same rotation.
    pub node_rotation: Range,
    /// Smallest wall thickness relative to the outer diameter: `(D - d) / D`.
    pub relative_wall: f64,
}

/// The largest turn of one arc element (degrees, exclusive): its end triads meet again at a
/// half turn, and eq. (1) and every turn measure read a larger turn as a smaller one.
pub const MAX_ELEMENT_TURN: f64 = 180.0;

/// The ranges in force.
pub const LIMITS: Limits = Limits {
    length: Range { min: 1e-6, max: 1e3, unit: "m" },
    diameter: Range { min: 1e-7, max: 10.0, unit: "m" },
    modulus: Range { min: 1e3, max: 1e13, unit: "Pa" },
    wall_density: Range { min: 1e-1, max: 1e5, unit: "kg/m^3" },
    fluid_density: Range { min: 1e-4, max: 1e5, unit: "kg/m^3" },
    viscosity: Range { min: 1e-7, max: 1e9, unit: "Pa s" },
    design_pressure: Range { min: 0.0, max: 1e10, unit: "Pa" },
    mass_flow: Range { min: 1e-30, max: 1e6, unit: "kg/s" },
    profile_factor: Range { min: 1.0, max: 2.0, unit: "" },
    coordinate: Range { min: -1e12, max: 1e12, unit: "m" },
    angle: Range { min: 1e-6, max: 360.0, unit: "degrees" },
    roll: Range { min: -360.0, max: 360.0, unit: "degrees" },
    node_offset: Range { min: -1e3, max: 1e3, unit: "m" },
    node_rotation: Range { min: 0.0, max: std::f64::consts::PI, unit: "rad" },
    relative_wall: 1e-4,
};

impl Section<f64> {
    /// Check both diameters (keys `{key}.outer_diameter`, `{key}.inner_diameter`).
    pub fn validate(&self, key: &str) -> Result<(), Invalid> {
        let outer = LIMITS.diameter.check(&format!("{key}.outer_diameter"), self.outer_diameter)?;
        let inner = LIMITS.diameter.check(&format!("{key}.inner_diameter"), self.inner_diameter)?;
        let fail = |message: String| Err(Invalid { key: format!("{key}.inner_diameter"), message });
        if inner >= outer {
            return fail(format!("must be smaller than outer_diameter ({inner} >= {outer} m)"));
        }
        if (outer - inner) < LIMITS.relative_wall * outer {
            return fail(format!(
                "the wall ({:e} m) is thinner than {} of the outer diameter {outer} m",
                outer - inner,
                LIMITS.relative_wall
            ));
        }
        Ok(())
    }
}

impl Tube<f64> {
    /// Check every value against [`LIMITS`] and the physical ranges; the error names the
    /// tube-file key. One section shared by every segment is named `section` (the tube file's
    /// table); segments that differ, `path.segment[K]`.
    pub fn validate(&self) -> Result<(), Invalid> {
        let (m, f) = (&self.material, &self.fluid);
        LIMITS.modulus.check("material.youngs_modulus", m.youngs_modulus)?;
        LIMITS.modulus.check("material.shear_modulus", m.shear_modulus)?;
        let poisson = self.poisson_ratio();
        if !(poisson > -1.0 && poisson <= 0.5) {
            return Err(Invalid {
                key: "material.shear_modulus".to_string(),
                message: format!(
                    "Poisson's ratio E / (2 G) - 1 = {poisson} is outside (-1, 0.5]: no isotropic material has \
                     E = {} Pa with G = {} Pa",
                    m.youngs_modulus, m.shear_modulus
                ),
            });
        }
        LIMITS.wall_density.check("material.density", m.density)?;
        LIMITS.fluid_density.check("fluid.density", f.density)?;
        LIMITS.profile_factor.check("fluid.profile_factor", f.profile_factor)?;
        LIMITS.mass_flow.check("fluid.mass_flow", f.mass_flow)?;
        LIMITS.viscosity.check("fluid.viscosity", f.viscosity)?;
        if f.design_pressure < 0.0 {
            return Err(Invalid {
                key: "fluid.design_pressure".to_string(),
                message: format!("must be 0 or positive (Pa gauge), got {}", shown(f.design_pressure)),
            });
        }
        LIMITS.design_pressure.check("fluid.design_pressure", f.design_pressure)?;
        for (axis, x) in ["x", "y", "z"].iter().zip(self.path.start.iter()) {
            LIMITS.coordinate.check(&format!("path.start.{axis}"), *x)?;
        }
        let first = self.path.segments.first().map(|s| s.section);
        if let Some(shared) = first.filter(|f| self.path.segments.iter().all(|s| s.section == *f)) {
            shared.validate("section")?;
        }
        for (i, s) in self.path.segments.iter().enumerate() {
            let key = format!("path.segment[{i}]");
            s.section.validate(&key)?;
            match s.shape {
                SegmentShape::Straight { length } => {
                    LIMITS.length.check(&format!("{key}.length"), length)?;
                }
                SegmentShape::Arc { radius, angle, roll } => {
                    LIMITS.length.check(&format!("{key}.radius"), radius)?;
                    LIMITS.angle.check(&format!("{key}.angle"), degrees(angle))?;
                    LIMITS.roll.check(&format!("{key}.roll"), degrees(roll))?;
                    // Eq. (1) reads an element's turn from its end triads, modulo a full turn:
                    // 300 degrees in one element would pass for 60.
                    let per_element = degrees(angle) / s.elements as f64;
                    if per_element >= MAX_ELEMENT_TURN {
                        return Err(Invalid {
                            key: format!("{key}.elements"),
                            message: format!(
                                "an arc of {} degrees in {} element(s) turns {} degrees per element; an element \
                                 must turn less than {MAX_ELEMENT_TURN} degrees (use at least {} elements, 30 \
                                 degrees each, for the accuracy of eq. (1))",
                                shown(degrees(angle)),
                                s.elements,
                                shown(per_element),
                                (degrees(angle) / 30.0).ceil()
                            ),
                        });
                    }
                }
            }
        }
        self.validate_node_shapes()
    }

    /// Check the `[[shape.node]]` entries (keys `shape.node[K]`): a free node each, at most one
    /// entry per node, offsets and rotation angles in range.
    fn validate_node_shapes(&self) -> Result<(), Invalid> {
        let last = self.path.segments.iter().map(|s| s.elements).sum::<usize>();
        let mut seen = std::collections::HashMap::new();
        for (k, shape) in self.path.node_shapes.iter().enumerate() {
            let key = format!("shape.node[{k}]");
            let fail = |field: &str, message: String| Err(Invalid { key: format!("{key}.{field}"), message });
            let node = shape.index;
            if node == 0 || node == last {
                return fail(
                    "index",
                    format!("node {node} is a clamped end and cannot move: free nodes are 1..={}", last - 1),
                );
            }
            if node > last {
                return fail("index", format!("node {node} does not exist: nodes are numbered 0..={last}"));
            }
            if let Some(first) = seen.insert(node, k) {
                return fail(
                    "index",
                    format!("node {node} is already shaped by shape.node[{first}]: one entry per node"),
                );
            }
            for (axis, x) in ["x", "y", "z"].iter().zip(shape.offset.iter()) {
                LIMITS.node_offset.check(&format!("{key}.offset.{axis}"), *x)?;
            }
            if let Some(x) = shape.rotation.iter().find(|x| !x.is_finite()) {
                return fail("rotation", format!("must have finite entries, got {x}"));
            }
            LIMITS.node_rotation.check(&format!("{key}.rotation (its length)"), shape.rotation.norm())?;
        }
        Ok(())
    }

    /// Check the shaped mesh (`self.path.mesh()`): every element with a node moved by a
    /// `[[shape.node]]` entry at least the smallest length (1e-6 m) long. Node offsets can bring
    /// two nodes together, which no value's own range rules out (the valid offsets of a node are
    /// not an interval, so this is not part of [`Tube::validate`], which bounds each variable of
    /// a problem alone); the error names the element and the entry. (The path's own elements,
    /// however short its accepted values make them, are left to the analysis, which resolves
    /// elements of nanometres.)
    pub fn validate_mesh(&self, mesh: &Mesh<f64>) -> Result<(), Invalid> {
        for (k, shape) in self.path.node_shapes.iter().enumerate() {
            for e in [shape.index.checked_sub(1), Some(shape.index)].into_iter().flatten() {
                let Some(pair) = mesh.nodes.get(e..=e + 1) else { continue };
                let chord = (pair[1].position - pair[0].position).norm();
                if chord < LIMITS.length.min {
                    return Err(Invalid {
                        key: format!("shape.node[{k}].offset"),
                        message: format!(
                            "with node {}'s offset, element {e} (nodes {e} and {}) is {chord:.3e} m long, below the \
                             smallest length of {} m: the offsets bring its two nodes together",
                            shape.index,
                            e + 1,
                            shown(LIMITS.length.min)
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// Poisson's ratio `E / (2 G) - 1` of the wall material (isotropic).
    pub fn poisson_ratio(&self) -> f64 {
        self.material.youngs_modulus / (2.0 * self.material.shear_modulus) - 1.0
    }

    /// Warnings about values that are valid but unusual: a Poisson's ratio outside (0, 0.5), and
    /// an element whose arc and node rotations may turn its end triads by a half turn or more,
    /// which eq. (1) and the element turn read modulo a full turn.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let poisson = self.poisson_ratio();
        if !(poisson > 0.0 && poisson < 0.5) {
            // (0.5 and above are refused.)
            let what =
                if poisson < 0.0 { "negative: an auxetic wall" } else { "0: a wall that does not contract sideways" };
            out.push(format!(
                "material: Poisson's ratio E / (2 G) - 1 = {} is {what}, which tube walls rarely are; check shear_modulus",
                shown(poisson)
            ));
        }
        // An arc's angle or roll that reads as a round angle in radians (3.14159 for 180).
        for (k, segment) in self.path.segments.iter().enumerate() {
            let SegmentShape::Arc { angle, roll, .. } = segment.shape else { continue };
            for (key, value) in [("angle", angle), ("roll", roll)] {
                let written = degrees(value);
                let mut round = (1..=12)
                    .map(|n| n as f64 * std::f64::consts::FRAC_PI_6)
                    .chain([std::f64::consts::FRAC_PI_4 * 3.0, std::f64::consts::FRAC_PI_4]);
                if let Some(radians) = round.find(|r| ((written.abs() - r) / r).abs() < 1e-3) {
                    out.push(format!(
                        "path.segment[{k}].{key} = {} degrees: is that {:.0} degrees written in radians? Tube \
                         files give angles in degrees",
                        shown(significant(written, 10)),
                        radians.to_degrees().copysign(written)
                    ));
                }
            }
        }
        // Per node, the angle by which its rotation turns its triad (degrees: its swing's,
        // Path::swung_node_shapes); per element, its arc's turn.
        let swung = self.path.swung_node_shapes();
        let rotation =
            |node: usize| swung.iter().find(|s| s.index == node).map_or(0.0, |s| s.rotation.norm().to_degrees());
        let arcs = self.path.segments.iter().flat_map(|s| {
            let turn = match s.shape {
                SegmentShape::Arc { angle, .. } => degrees(angle) / s.elements as f64,
                SegmentShape::Straight { .. } => 0.0,
            };
            std::iter::repeat_n(turn, s.elements)
        });
        for (e, arc) in arcs.enumerate() {
            let (p, q) = (rotation(e), rotation(e + 1));
            if p + q > 0.0 && arc + p + q >= MAX_ELEMENT_TURN {
                out.push(format!(
                    "element {e}: its arc's {arc:.1} degrees and its nodes' rotations ({p:.1} and {q:.1} degrees) may \
                     turn its end triads by up to {:.1} degrees, past the half turn that eq. (1) tells apart (a larger \
                     turn reads as a smaller one): check the rotations of nodes {e} and {}",
                    arc + p + q,
                    e + 1
                ));
            }
        }
        out
    }
}

/// An angle in degrees, with the rounding of a full turn's round trip through radians removed
/// (`360_f64.to_radians().to_degrees()` is not exactly 360).
fn degrees(radians: f64) -> f64 {
    let d = radians.to_degrees();
    if (d.abs() - 360.0).abs() < 1e-9 {
        360.0 * d.signum()
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short() {
        let cases = [(0.05, "0.05"), (1.0, "1"), (-2e5, "-200000"), (0.0, "0"), (1e300, "1e300"), (-5e-324, "-5e-324")];
        for (x, text) in cases {
            assert_eq!(shown(x), text);
        }
        let long = format!("floating point `{}`, expected 0.9292267809458111 at line 12", 1e-300);
        assert_eq!(with_short_numbers(&long), "floating point `1e-300`, expected 0.9292267809458111 at line 12");
    }

    /// A shared section is the tube file's `[section]` (a swept or optimized `inner_diameter`
    /// was blamed on `path.segment[0]`, a key the file does not have); a segment's own, by its
    /// segment.
    #[test]
    fn a_shared_section_is_named_section_and_a_segments_own_by_its_segment() {
        let text = include_str!("../../fixtures/sultan_hemp_utube.toml");
        let mut tube = crate::parse_tube(text, "u.toml").expect("the fixture");
        for s in &mut tube.path.segments {
            s.section.inner_diameter = s.section.outer_diameter * 1.01;
        }
        assert_eq!(tube.validate().map_err(|e| e.key), Err("section.inner_diameter".to_string()));
        tube.path.segments[2].section.outer_diameter *= 1.5;
        assert_eq!(tube.validate().map_err(|e| e.key), Err("path.segment[0].inner_diameter".to_string()));
    }
}
