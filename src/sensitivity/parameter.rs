//! Shape parameters (section 3: cross-section parameters `r_i` and initial nodal coordinates
//! `u^0_i`, plus the path dimensions of the tube file), their stable names, and the mesh they
//! shape, generic over the scalar so that a dual number can seed one of them.
//!
//! Names: `outer_diameter`, `inner_diameter` (whole tube), `segment.K.outer_diameter`,
//! `segment.K.inner_diameter`, `segment.K.length` (straight), `segment.K.radius`,
//! `segment.K.angle`, `segment.K.roll` (arc), `node.N.x|y|z` (the components of free node N's
//! offset, [`NodeShape::offset`]) and `node.N.rot_x|rot_y|rot_z` (the components of its rotation
//! vector, [`NodeShape::rotation`]; zero for a node without a `[[shape.node]]` entry). Values are
//! SI: m, and rad for angles and rotations.

use crate::geometry::path::{Mesh, NodeShape, Path, SegmentShape};
use crate::scalar::Real;
use crate::tube::Tube;
use nalgebra::Vector3;

/// Which diameter a cross-section parameter changes (the other one is held fixed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Diameter {
    /// The outer diameter `D` (the fluid is unchanged, as in section 4.2).
    Outer,
    /// The inner diameter `d` (wall and fluid change).
    Inner,
}

/// A dimension of a path segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    /// A straight segment's length.
    Length,
    /// An arc's radius.
    Radius,
    /// An arc's angle.
    Angle,
    /// An arc's roll.
    Roll,
}

/// One shape parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Parameter {
    /// A diameter of every segment (`None`) or of one segment.
    Section {
        /// Which diameter.
        diameter: Diameter,
        /// The segment, or all of them.
        segment: Option<usize>,
    },
    /// A component of a free node's offset along a world axis (0 = x, 1 = y, 2 = z).
    NodePosition {
        /// Node number.
        node: usize,
        /// World axis.
        axis: usize,
    },
    /// A component of a free node's rotation vector along a world axis.
    NodeRotation {
        /// Node number.
        node: usize,
        /// World axis.
        axis: usize,
    },
    /// A path dimension; it moves every node downstream of the segment's start.
    Segment {
        /// Segment index.
        segment: usize,
        /// Which dimension.
        dimension: Dimension,
    },
}

/// A parameter name that does not fit the tube.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}`: {message}")]
pub struct ParameterError {
    /// The name as given.
    pub name: String,
    /// What is wrong.
    pub message: String,
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl Parameter {
    /// The stable name, e.g. `node.8.y` or `segment.1.radius`.
    pub fn name(&self) -> String {
        let diameter = |d: Diameter| if d == Diameter::Outer { "outer_diameter" } else { "inner_diameter" };
        match *self {
            Parameter::Section { diameter: d, segment: None } => diameter(d).to_string(),
            Parameter::Section { diameter: d, segment: Some(k) } => format!("segment.{k}.{}", diameter(d)),
            Parameter::NodePosition { node, axis } => format!("node.{node}.{}", AXES[axis]),
            Parameter::NodeRotation { node, axis } => format!("node.{node}.rot_{}", AXES[axis]),
            Parameter::Segment { segment, dimension } => {
                let what = match dimension {
                    Dimension::Length => "length",
                    Dimension::Radius => "radius",
                    Dimension::Angle => "angle",
                    Dimension::Roll => "roll",
                };
                format!("segment.{segment}.{what}")
            }
        }
    }

    /// The SI unit of the parameter.
    pub fn unit(&self) -> &'static str {
        match self {
            Parameter::NodeRotation { .. } => "rad",
            Parameter::Segment { dimension: Dimension::Angle | Dimension::Roll, .. } => "rad",
            _ => "m",
        }
    }

    /// Parse a name against a tube (node and segment numbers must exist and fit).
    pub fn parse(name: &str, tube: &Tube<f64>) -> Result<Parameter, ParameterError> {
        let fail = |message: String| ParameterError { name: name.to_string(), message };
        let parts: Vec<&str> = name.split('.').collect();
        let diameter = |word: &str| match word {
            "outer_diameter" => Some(Diameter::Outer),
            "inner_diameter" => Some(Diameter::Inner),
            _ => None,
        };
        let number = |word: &str, what: &str| {
            word.parse::<usize>().map_err(|_| fail(format!("`{word}` is not a {what} number")))
        };
        let parameter = match parts.as_slice() {
            [word] => diameter(word).map(|d| Parameter::Section { diameter: d, segment: None }),
            ["segment", k, word] => {
                let segment = number(k, "segment")?;
                let shape = tube.path.segments.get(segment).map(|s| s.shape).ok_or_else(|| {
                    fail(format!("segment {segment} does not exist (the path has {})", tube.path.segments.len()))
                })?;
                let dimension = match *word {
                    "length" => Some(Dimension::Length),
                    "radius" => Some(Dimension::Radius),
                    "angle" => Some(Dimension::Angle),
                    "roll" => Some(Dimension::Roll),
                    _ => None,
                };
                match (diameter(word), dimension, shape) {
                    (Some(d), _, _) => Some(Parameter::Section { diameter: d, segment: Some(segment) }),
                    (None, Some(Dimension::Length), SegmentShape::Straight { .. }) => {
                        Some(Parameter::Segment { segment, dimension: Dimension::Length })
                    }
                    (None, Some(Dimension::Length), SegmentShape::Arc { .. }) => {
                        return Err(fail(format!("segment {segment} is an arc: it has radius, angle and roll")))
                    }
                    (None, Some(dimension), SegmentShape::Arc { .. }) => {
                        Some(Parameter::Segment { segment, dimension })
                    }
                    (None, Some(_), SegmentShape::Straight { .. }) => {
                        return Err(fail(format!("segment {segment} is straight: it has a length only")))
                    }
                    _ => None,
                }
            }
            ["node", n, word] => {
                let node = number(n, "node")?;
                let last = tube.path.segments.iter().map(|s| s.elements).sum::<usize>();
                if node == 0 || node >= last {
                    return Err(fail(format!("node {node} is not a free node (free nodes are 1..={})", last - 1)));
                }
                let axis = |w: &str| AXES.iter().position(|a| *a == w);
                match word.strip_prefix("rot_") {
                    Some(a) => axis(a).map(|axis| Parameter::NodeRotation { node, axis }),
                    None => axis(word).map(|axis| Parameter::NodePosition { node, axis }),
                }
            }
            _ => None,
        };
        parameter.ok_or_else(|| {
            fail("unknown parameter; names are outer_diameter, inner_diameter, segment.K.{outer_diameter, inner_diameter, length, radius, angle, roll}, node.N.{x, y, z, rot_x, rot_y, rot_z}".to_string())
        })
    }

    /// Every parameter of a tube: both diameters (whole tube, and per segment if there are
    /// several), each segment's dimensions, and position and rotation of every free node.
    pub fn all(tube: &Tube<f64>) -> Vec<Parameter> {
        let mut list = vec![
            Parameter::Section { diameter: Diameter::Outer, segment: None },
            Parameter::Section { diameter: Diameter::Inner, segment: None },
        ];
        for (segment, s) in tube.path.segments.iter().enumerate() {
            if tube.path.segments.len() > 1 {
                for diameter in [Diameter::Outer, Diameter::Inner] {
                    list.push(Parameter::Section { diameter, segment: Some(segment) });
                }
            }
            let dimensions: &[Dimension] = match s.shape {
                SegmentShape::Straight { .. } => &[Dimension::Length],
                SegmentShape::Arc { .. } => &[Dimension::Radius, Dimension::Angle, Dimension::Roll],
            };
            list.extend(dimensions.iter().map(|&dimension| Parameter::Segment { segment, dimension }));
        }
        let nodes: usize = tube.path.segments.iter().map(|s| s.elements).sum();
        for node in 1..nodes {
            list.extend((0..3).map(|axis| Parameter::NodePosition { node, axis }));
            list.extend((0..3).map(|axis| Parameter::NodeRotation { node, axis }));
        }
        list
    }

    /// The parameter's value in the tube (SI; a node's offset or rotation component, 0 without
    /// a `[[shape.node]]` entry; a whole-tube diameter, which changes every segment's by the same
    /// amount, reports the first segment's).
    pub fn nominal(&self, tube: &Tube<f64>) -> f64 {
        let segment_section = |k: Option<usize>| tube.path.segments[k.unwrap_or(0)].section;
        let node_shape = |node: usize| tube.path.node_shapes.iter().find(|n| n.index == node);
        match *self {
            Parameter::Section { diameter: Diameter::Outer, segment } => segment_section(segment).outer_diameter,
            Parameter::Section { diameter: Diameter::Inner, segment } => segment_section(segment).inner_diameter,
            Parameter::NodePosition { node, axis } => node_shape(node).map_or(0.0, |n| n.offset[axis]),
            Parameter::NodeRotation { node, axis } => node_shape(node).map_or(0.0, |n| n.rotation[axis]),
            Parameter::Segment { segment, dimension } => match (tube.path.segments[segment].shape, dimension) {
                (SegmentShape::Straight { length }, _) => length,
                (SegmentShape::Arc { radius, .. }, Dimension::Radius) => radius,
                (SegmentShape::Arc { angle, .. }, Dimension::Angle) => angle,
                (SegmentShape::Arc { roll, .. }, _) => roll,
            },
        }
    }

    /// The parameter's one value, to sweep or to bound ([`Parameter::nominal`]): a whole-tube
    /// diameter shifts every segment's by the same amount and has one value only where the
    /// segments share it (an error names two that differ: bound or sweep `segment.K.*` then).
    pub fn single_value(&self, tube: &Tube<f64>) -> Result<f64, ParameterError> {
        if let Parameter::Section { diameter, segment: None } = *self {
            let of = |k: usize| Parameter::Section { diameter, segment: Some(k) }.nominal(tube);
            if let Some(k) = (1..tube.path.segments.len()).find(|&k| of(k) != of(0)) {
                let name = self.name();
                return Err(ParameterError {
                    name: name.clone(),
                    message: format!(
                        "the segments' {name}s differ (segment 0: {} m, segment {k}: {} m): `{name}` shifts every segment's by the same amount and has no one value to sweep or bound; use `segment.K.{name}`",
                        crate::tube::shown(of(0)),
                        crate::tube::shown(of(k))
                    ),
                });
            }
        }
        Ok(self.nominal(tube))
    }

    /// The tube with this parameter changed by `delta` (SI); a node parameter adds the node's
    /// `[[shape.node]]` entry if it has none.
    pub fn shaped_tube(&self, tube: &Tube<f64>, delta: f64) -> Tube<f64> {
        Tube { path: self.shaped_path(tube, delta), ..tube.clone() }
    }

    /// The tube with this parameter set to `value` (SI; a node's offset or rotation component),
    /// exactly: `nominal + (value - nominal)` may miss it by a rounding (a length of 1e-6 m read
    /// 9.99999999973e-7 from 0.45 m).
    pub fn valued_tube(&self, tube: &Tube<f64>, value: f64) -> Tube<f64> {
        let mut path = tube.path.clone();
        for x in self.entries(&mut path) {
            *x = value;
        }
        Tube { path, ..tube.clone() }
    }

    /// The path of `tube` in scalar `T`, with this parameter changed by `delta`.
    fn shaped_path<T: Real>(&self, tube: &Tube<f64>, delta: T) -> Path<T> {
        let mut path = tube.path.map(T::c);
        for x in self.entries(&mut path) {
            *x += delta;
        }
        path
    }

    /// The numbers of `path` that this parameter is (every segment's diameter for a whole-tube
    /// one); a node parameter adds the node's `[[shape.node]]` entry if it has none.
    fn entries<'p, T: Real>(&self, path: &'p mut Path<T>) -> Vec<&'p mut T> {
        match *self {
            Parameter::NodePosition { node, axis } => vec![&mut node_shape(path, node).offset[axis]],
            Parameter::NodeRotation { node, axis } => vec![&mut node_shape(path, node).rotation[axis]],
            Parameter::Section { diameter, segment } => path
                .segments
                .iter_mut()
                .enumerate()
                .filter(|(k, _)| segment.is_none_or(|only| only == *k))
                .map(|(_, s)| match diameter {
                    Diameter::Outer => &mut s.section.outer_diameter,
                    Diameter::Inner => &mut s.section.inner_diameter,
                })
                .collect(),
            Parameter::Segment { segment, dimension } => vec![match (&mut path.segments[segment].shape, dimension) {
                (SegmentShape::Straight { length }, _) => length,
                (SegmentShape::Arc { radius, .. }, Dimension::Radius) => radius,
                (SegmentShape::Arc { angle, .. }, Dimension::Angle) => angle,
                (SegmentShape::Arc { roll, .. }, _) => roll,
            }],
        }
    }

    /// The mesh of `tube` with this parameter changed by `delta` from its nominal value.
    pub fn shaped_mesh<T: Real>(&self, tube: &Tube<f64>, delta: T) -> Mesh<T> {
        self.shaped_path(tube, delta).mesh()
    }
}

/// The `[[shape.node]]` entry of `node`, added (zero) if the path has none.
fn node_shape<T: Real>(path: &mut Path<T>, node: usize) -> &mut NodeShape<T> {
    let k = path.node_shapes.iter().position(|n| n.index == node).unwrap_or_else(|| {
        path.node_shapes.push(NodeShape { index: node, offset: Vector3::zeros(), rotation: Vector3::zeros() });
        path.node_shapes.len() - 1
    });
    &mut path.node_shapes[k]
}
