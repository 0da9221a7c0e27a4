//! The tube definition file (TOML): schema, defaults and validation, with errors that name the
//! file, key, segment or node. All lengths in metres, angles in degrees, SI units otherwise.

use crate::assembly::Axial;
use crate::geometry::path::{NodeShape, Path, Planarity, Segment, SegmentShape};
use crate::geometry::section::Section;
use crate::tube::{with_short_numbers, Fluid, Invalid, Material, Sensors, Tube};
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::Path as FsPath;

/// Default mass flow for the phase computation (kg/s): small enough that z does not depend on it.
pub const DEFAULT_MASS_FLOW: f64 = 1e-3;
/// Default dynamic viscosity (Pa s): water at 20 degC.
pub const DEFAULT_VISCOSITY: f64 = 1.0e-3;
/// Largest number of elements of a tube.
pub const MAX_ELEMENTS: usize = 2000;

/// A problem with a tube file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// The file could not be read.
    #[error("{file}: cannot read: {message}")]
    Read {
        /// File name.
        file: String,
        /// OS error.
        message: String,
    },
    /// The file is not valid TOML or does not match the schema (unknown or missing keys, types).
    #[error("{file}: {message}")]
    Syntax {
        /// File name.
        file: String,
        /// Parser message with line, column and key.
        message: String,
    },
    /// A value is out of its valid range.
    #[error("{file}: {key}: {message}")]
    Invalid {
        /// File name.
        file: String,
        /// The offending key, e.g. `path.segment[2].radius` or `sensors.nodes`.
        key: String,
        /// What is wrong.
        message: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TubeFile {
    material: MaterialFile,
    fluid: FluidFile,
    section: SectionFile,
    path: PathFile,
    sensors: SensorsFile,
    #[serde(default)]
    drive: DriveFile,
    #[serde(default)]
    shape: ShapeFile,
    #[serde(default)]
    model: ModelFile,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    axial: Option<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ShapeFile {
    #[serde(default)]
    node: Vec<NodeShapeFile>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NodeShapeFile {
    index: i64,
    offset: Option<Vec<f64>>,
    rotation: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialFile {
    youngs_modulus: f64,
    shear_modulus: f64,
    density: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FluidFile {
    density: f64,
    profile_factor: Option<f64>,
    mass_flow: Option<f64>,
    viscosity: Option<f64>,
    design_pressure: Option<f64>,
    bend_losses: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SectionFile {
    outer_diameter: f64,
    inner_diameter: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PathFile {
    start: Vec<f64>,
    direction: Vec<f64>,
    normal: Vec<f64>,
    segment: Vec<SegmentFile>,
}

#[derive(Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "lowercase")]
enum SegmentKind {
    Straight,
    Arc,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentFile {
    kind: SegmentKind,
    elements: i64,
    length: Option<f64>,
    radius: Option<f64>,
    angle: Option<f64>,
    roll: Option<f64>,
    outer_diameter: Option<f64>,
    inner_diameter: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsFile {
    nodes: Vec<i64>,
    direction: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DriveFile {
    mode: i64,
}

impl Default for DriveFile {
    fn default() -> Self {
        DriveFile { mode: 1 }
    }
}

/// Validation context: the file name for messages.
struct Check<'a> {
    file: &'a str,
}

impl Check<'_> {
    fn fail<T>(&self, key: &str, message: impl Into<String>) -> Result<T, InputError> {
        Err(InputError::Invalid { file: self.file.to_string(), key: key.to_string(), message: message.into() })
    }

    /// A value range error of the validation layer, with this file's name.
    fn invalid(&self, e: Invalid) -> InputError {
        InputError::Invalid { file: self.file.to_string(), key: e.key, message: e.message }
    }

    /// An array of exactly `N` entries (TOML would otherwise drop extra ones silently).
    fn array<X: Copy, const N: usize>(&self, key: &str, v: &[X]) -> Result<[X; N], InputError> {
        <[X; N]>::try_from(v).or_else(|_| self.fail(key, format!("must have exactly {N} entries, got {}", v.len())))
    }

    fn vector(&self, key: &str, v: &[f64]) -> Result<Vector3<f64>, InputError> {
        let v = Vector3::from(self.array::<f64, 3>(key, v)?);
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return self.fail(key, format!("must have finite entries, got {x}"));
        }
        Ok(v)
    }

    /// A direction: any finite non-zero vector, normalized without overflow or underflow (it is
    /// first divided by its largest entry).
    fn unit(&self, key: &str, v: &[f64]) -> Result<Vector3<f64>, InputError> {
        let v = self.vector(key, v)?;
        let largest = v.amax();
        if largest == 0.0 {
            return self.fail(key, "must be a non-zero vector");
        }
        Ok((v / largest).normalize())
    }

    fn count(&self, key: &str, value: i64, what: &str) -> Result<usize, InputError> {
        if value <= 0 {
            return self.fail(key, format!("must be a positive number of {what}, got {value}"));
        }
        if value > MAX_ELEMENTS as i64 {
            return self.fail(key, format!("at most {MAX_ELEMENTS} {what}, got {value}"));
        }
        Ok(value as usize)
    }

    /// One `[[shape.node]]` entry; its ranges are checked with the whole tube
    /// ([`Tube::validate`]).
    fn node_shape(&self, k: usize, n: &NodeShapeFile) -> Result<NodeShape<f64>, InputError> {
        let key = format!("shape.node[{k}]");
        let index = usize::try_from(n.index)
            .or_else(|_| self.fail(&format!("{key}.index"), format!("must be a node number >= 1, got {}", n.index)))?;
        let vector = |field: &str, v: &Option<Vec<f64>>| {
            v.as_deref().map_or(Ok(Vector3::zeros()), |v| self.vector(&format!("{key}.{field}"), v))
        };
        Ok(NodeShape { index, offset: vector("offset", &n.offset)?, rotation: vector("rotation", &n.rotation)? })
    }

    fn segment(&self, index: usize, s: &SegmentFile, default: &Section<f64>) -> Result<Segment<f64>, InputError> {
        let key = format!("path.segment[{index}]");
        let field = |name: &str| format!("{key}.{name}");
        let elements = self.count(&field("elements"), s.elements, "elements")?;
        let section = Section {
            outer_diameter: s.outer_diameter.unwrap_or(default.outer_diameter),
            inner_diameter: s.inner_diameter.unwrap_or(default.inner_diameter),
        };
        // A segment that sets one diameter takes the other from [section]: a wall that fails
        // then names both.
        if s.outer_diameter.is_some() != s.inner_diameter.is_some() {
            if let Err(e) = section.validate(&key) {
                let (given, inherited) =
                    if s.outer_diameter.is_some() { ("outer", "inner") } else { ("inner", "outer") };
                return self.fail(
                    &field(&format!("{given}_diameter")),
                    format!(
                        "{}: with [section]'s {inherited}_diameter, which this segment takes (give its own \
                         {inherited}_diameter too)",
                        e.message
                    ),
                );
            }
        }
        let shape = match s.kind {
            SegmentKind::Straight => {
                for (name, value) in [("radius", s.radius), ("angle", s.angle), ("roll", s.roll)] {
                    if value.is_some() {
                        return self.fail(
                            &field(name),
                            "is not a key of a straight segment (it takes `length`, `elements`, and `outer_diameter`, `inner_diameter` to override the section)",
                        );
                    }
                }
                let length = s.length.map_or_else(
                    || self.fail(&field("length"), "missing: a straight segment needs its length (m)"),
                    Ok,
                )?;
                SegmentShape::Straight { length }
            }
            SegmentKind::Arc => {
                if s.length.is_some() {
                    return self.fail(&field("length"), "is not a key of an arc (it takes `radius`, `angle` in degrees, optional `roll` in degrees, `elements`)");
                }
                let radius =
                    s.radius.map_or_else(|| self.fail(&field("radius"), "missing: an arc needs its radius (m)"), Ok)?;
                let angle = s
                    .angle
                    .map_or_else(|| self.fail(&field("angle"), "missing: an arc needs its angle (degrees)"), Ok)?;
                SegmentShape::Arc { radius, angle: angle.to_radians(), roll: s.roll.unwrap_or(0.0).to_radians() }
            }
        };
        Ok(Segment { shape, elements, section })
    }
}

/// `text` as TOML into `T`. An error gives the dotted key it is at (`path.segment[1].radius`; none
/// for a syntax error) and the parser's message with line, column and source line, its huge or
/// tiny numbers in exponent form.
pub(crate) fn from_toml<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, (Option<String>, String)> {
    // The tables that hold a list, `[[name]]` per entry: written `[name]`, the parser reports a
    // duplicate key at the second entry, or a map where a list belongs.
    let single: Vec<&str> = ["path.segment", "shape.node", "variable"]
        .into_iter()
        .filter(|name| text.lines().any(|line| line.split('#').next().unwrap_or("").trim() == format!("[{name}]")))
        .collect();
    let message = |e: toml::de::Error| {
        let hints: String = single
            .iter()
            .map(|name| format!("\n(`[{name}]` is one table: write each entry as `[[{name}]]`)"))
            .collect();
        with_short_numbers(e.to_string().trim_end()) + &hints
    };
    let document = toml::Deserializer::parse(text).map_err(|e| (None, message(e)))?;
    serde_path_to_error::deserialize(document).map_err(|e| {
        let key = e.path().to_string();
        let inner = e.into_inner();
        // A required key that is absent: named as the key, without the parser's caret at 1:1.
        if let Some(field) = inner.message().strip_prefix("missing field `").and_then(|m| m.strip_suffix('`')) {
            let full = if key == "." { field.to_string() } else { format!("{key}.{field}") };
            return (Some(full), "required, but missing".to_string());
        }
        ((key != ".").then_some(key), message(inner))
    })
}

/// Parse and validate a tube file's text; `file` names it in error messages. Every value is
/// checked against the ranges of [`crate::tube::LIMITS`].
pub fn parse_tube(text: &str, file: &str) -> Result<Tube<f64>, InputError> {
    let raw: TubeFile = from_toml(text).map_err(|(key, message)| InputError::Syntax {
        file: file.to_string(),
        message: match key {
            Some(key) => format!("{key}: {message}"),
            None => message,
        },
    })?;
    let check = Check { file };
    let material = Material {
        youngs_modulus: raw.material.youngs_modulus,
        shear_modulus: raw.material.shear_modulus,
        density: raw.material.density,
    };
    let fluid = Fluid {
        density: raw.fluid.density,
        profile_factor: raw.fluid.profile_factor.unwrap_or(1.0),
        mass_flow: raw.fluid.mass_flow.unwrap_or(DEFAULT_MASS_FLOW),
        viscosity: raw.fluid.viscosity.unwrap_or(DEFAULT_VISCOSITY),
        design_pressure: raw.fluid.design_pressure.unwrap_or(0.0),
        bend_losses: raw.fluid.bend_losses.unwrap_or(true),
    };
    let section = Section { outer_diameter: raw.section.outer_diameter, inner_diameter: raw.section.inner_diameter };
    section.validate("section").map_err(|e| check.invalid(e))?;
    let direction = check.unit("path.direction", &raw.path.direction)?;
    let normal = check.unit("path.normal", &raw.path.normal)?;
    if (normal - direction * direction.dot(&normal)).norm() < 1e-9 {
        return check.fail("path.normal", "must not be parallel to path.direction");
    }
    if raw.path.segment.is_empty() {
        return check.fail("path.segment", "the path needs at least one [[path.segment]]");
    }
    let segments = raw
        .path
        .segment
        .iter()
        .enumerate()
        .map(|(i, s)| check.segment(i, s, &section))
        .collect::<Result<Vec<_>, _>>()?;
    let node_shapes =
        raw.shape.node.iter().enumerate().map(|(k, n)| check.node_shape(k, n)).collect::<Result<Vec<_>, _>>()?;
    let path = Path { start: check.vector("path.start", &raw.path.start)?, direction, normal, segments, node_shapes };
    let element_count: usize = path.segments.iter().map(|s| s.elements).sum();
    if element_count < 2 {
        return check.fail("path.segment", "the tube needs at least 2 elements in all");
    }
    if element_count > MAX_ELEMENTS {
        return check.fail("path.segment", format!("{element_count} elements in all: at most {MAX_ELEMENTS}"));
    }
    let nodes = check.array::<i64, 2>("sensors.nodes", &raw.sensors.nodes)?;
    let last_node = element_count as i64;
    for node in nodes {
        if node < 0 || node > last_node {
            return check
                .fail("sensors.nodes", format!("node {node} does not exist: nodes are numbered 0..={last_node}"));
        }
        if node == 0 || node == last_node {
            return check.fail(
                "sensors.nodes",
                format!("node {node} is a clamped end and does not move: choose nodes 1..={}", last_node - 1),
            );
        }
    }
    if nodes[0] == nodes[1] {
        return check.fail("sensors.nodes", format!("the two sensors must be different nodes, both are {}", nodes[0]));
    }
    if raw.drive.mode < 1 || raw.drive.mode > crate::analysis::MAX_MODES as i64 {
        return check.fail(
            "drive.mode",
            format!("must be 1 (the lowest mode) to {}, got {}", crate::analysis::MAX_MODES, raw.drive.mode),
        );
    }
    let axial = match raw.model.axial.as_deref() {
        None | Some("rigid") => Axial::Rigid,
        Some("flexible") => Axial::Flexible,
        Some(other) => return check.fail("model.axial", format!("must be \"rigid\" or \"flexible\", got {other:?}")),
    };
    let nodes = nodes.map(|n| n as usize);
    let mut tube = Tube {
        axial,
        material,
        fluid,
        path,
        sensors: Sensors { nodes, direction: Vector3::zeros() },
        drive_mode: raw.drive.mode as usize,
    };
    tube.validate().map_err(|e| check.invalid(e))?;
    tube.validate_mesh(&tube.path.mesh()).map_err(|e| check.invalid(e))?;
    tube.sensors.direction = match &raw.sensors.direction {
        Some(d) => check.unit("sensors.direction", d)?,
        None => match tube.path.mesh().planarity() {
            Planarity::Planar(normal) => normal,
            Planarity::Straight => {
                return check
                    .fail("sensors.direction", "missing: a straight tube has no plane, give the sensor direction")
            }
            Planarity::Spatial => {
                return check.fail("sensors.direction", "missing: the tube is not planar, give the sensor direction")
            }
        },
    };
    Ok(tube)
}

/// Read, parse and validate a tube file.
///
/// ```
/// let file = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml");
/// let tube = coriolis::load_tube(std::path::Path::new(file)).expect("the fixture is valid");
/// assert_eq!(tube.path.segments.len(), 3);
/// assert_eq!(tube.sensors.nodes, [2, 14]);
/// // A bad file names itself and the key:
/// let error = coriolis::parse_tube("[material]\n", "bad.toml").unwrap_err().to_string();
/// assert!(error.starts_with("bad.toml: "));
/// ```
pub fn load_tube(path: &FsPath) -> Result<Tube<f64>, InputError> {
    let file = path.display().to_string();
    let text =
        std::fs::read_to_string(path).map_err(|e| InputError::Read { file: file.clone(), message: e.to_string() })?;
    parse_tube(&text, &file)
}

/// A tube file that [`parse_tube`] reads back to the same tube (full precision, SI units,
/// angles in degrees; `[section]` holds the first segment's diameters, and a segment states its own where
/// they differ).
pub fn tube_file_text(tube: &Tube<f64>) -> String {
    // `+ 0.0`: a component of -0 is written 0.
    let v = |x: &Vector3<f64>| format!("[{:?}, {:?}, {:?}]", x[0] + 0.0, x[1] + 0.0, x[2] + 0.0);
    let (m, f, first) = (&tube.material, &tube.fluid, tube.path.segments[0].section);
    let mut out = format!(
        "[material]\nyoungs_modulus = {:?}\nshear_modulus = {:?}\ndensity = {:?}\n\n\
         [fluid]\ndensity = {:?}\nprofile_factor = {:?}\nmass_flow = {:?}\nviscosity = {:?}\ndesign_pressure = {:?}\nbend_losses = {}\n\n\
         [section]\nouter_diameter = {:?}\ninner_diameter = {:?}\n\n\
         [path]\nstart = {}\ndirection = {}\nnormal = {}\n",
        m.youngs_modulus,
        m.shear_modulus,
        m.density,
        f.density,
        f.profile_factor,
        f.mass_flow,
        f.viscosity,
        f.design_pressure,
        f.bend_losses,
        first.outer_diameter,
        first.inner_diameter,
        v(&tube.path.start),
        v(&tube.path.direction),
        v(&tube.path.normal)
    );
    for s in &tube.path.segments {
        out += "\n[[path.segment]]\n";
        match s.shape {
            SegmentShape::Straight { length } => out += &format!("kind = \"straight\"\nlength = {length:?}\n"),
            SegmentShape::Arc { radius, angle, roll } => {
                out += &format!(
                    "kind = \"arc\"\nradius = {radius:?}\nangle = {:?}\nroll = {:?}\n",
                    angle.to_degrees(),
                    roll.to_degrees()
                )
            }
        }
        out += &format!("elements = {}\n", s.elements);
        // A segment's own diameter only where it differs from [section] (the first segment's):
        // an edit of [section] then changes every segment that shares it.
        if s.section.outer_diameter != first.outer_diameter {
            out += &format!("outer_diameter = {:?}\n", s.section.outer_diameter);
        }
        if s.section.inner_diameter != first.inner_diameter {
            out += &format!("inner_diameter = {:?}\n", s.section.inner_diameter);
        }
    }
    for n in &tube.path.node_shapes {
        out += &format!(
            "\n[[shape.node]]\nindex = {}\noffset = {}\nrotation = {}\n",
            n.index,
            v(&n.offset),
            v(&n.rotation)
        );
    }
    out + &format!(
        "\n[sensors]\nnodes = [{}, {}]\ndirection = {}\n\n[drive]\nmode = {}\n\n[model]\naxial = \"{}\"\n",
        tube.sensors.nodes[0],
        tube.sensors.nodes[1],
        v(&tube.sensors.direction),
        tube.drive_mode,
        tube.axial.name()
    )
}
