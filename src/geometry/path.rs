//! The tube centreline as a chain of straight and circular-arc segments, and the mesh of nodes
//! (positions `x` and Euler parameters `lambda`, section 3.1.1) that it defines.

use super::euler;
use super::section::Section;
use crate::scalar::Real;
use nalgebra::{Matrix3, Vector3, Vector4};

/// The shape of one path segment; angles in radians, lengths in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SegmentShape<T> {
    /// A straight run of the given length along the current tangent.
    Straight {
        /// Length (m).
        length: T,
    },
    /// A circular arc that bends toward the current normal after rotating it by `roll`
    /// (right-handed about the tangent).
    Arc {
        /// Bend radius of the centreline (m).
        radius: T,
        /// Bend angle (rad).
        angle: T,
        /// Rotation of the bend plane about the tangent (rad).
        roll: T,
    },
}

/// One segment of the path, with its mesh density and cross-section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment<T> {
    /// Straight or arc, with its dimensions.
    pub shape: SegmentShape<T>,
    /// Number of elements the segment is divided into (each adds one node).
    pub elements: usize,
    /// Cross-section of the segment's elements.
    pub section: Section<T>,
}

/// A tube centreline: a start point and frame, then a chain of segments. Both ends are clamped.
#[derive(Clone, Debug, PartialEq)]
pub struct Path<T> {
    /// Inlet point (m).
    pub start: Vector3<T>,
    /// Unit tangent at the inlet (flow direction).
    pub direction: Vector3<T>,
    /// Unit vector perpendicular to `direction`: the initial bend normal and cross-section axis `e_2`.
    pub normal: Vector3<T>,
    /// The segments, in flow order.
    pub segments: Vec<Segment<T>>,
    /// Free-form changes of single nodes, applied after the segments are meshed (at most one
    /// per node, never a clamp).
    pub node_shapes: Vec<NodeShape<T>>,
}

/// A free-form change of one mesh node (the tube file's `[[shape.node]]`): its position moves
/// by `offset` and its triad turns by the swing of the rotation vector `rotation` (world axes)
/// about the node's tangent on the path, `R = S R_path` with `exp([rotation]x) = S T`, `T` a
/// twist about the path's tangent ([`euler::swing`]): the tangent turns as `exp([rotation]x)`
/// turns it, and the triad does not roll against its neighbours. A round tube has no roll, and
/// a triad rolled against its neighbour inside an element is a torsion of the stress-free shape
/// that eq. (1) reads into the bending of its two ends (z 2e-3 off for 0.1 rad on the U's legs).
/// The pre-curvature of the node's two elements follows from the moved node through eq. (1) and
/// `l^0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeShape<T> {
    /// The node (1 ..= elements - 1: a free node).
    pub index: usize,
    /// Added to the node's position on the path (m).
    pub offset: Vector3<T>,
    /// Rotation vector whose swing about the path's tangent turns the node's triad (rad, world
    /// axes).
    pub rotation: Vector3<T>,
}

impl<T: Real> NodeShape<T> {
    /// Apply the change to `node`, the node as the path places it.
    pub fn apply(&self, node: &Node<T>) -> Node<T> {
        let turn = euler::swing(&euler::from_rotation_vector(&self.rotation), &euler::tangent(&node.euler));
        Node { position: node.position + self.offset, euler: euler::multiply(&turn, &node.euler) }
    }
}

impl NodeShape<f64> {
    /// The rotation vector of the swing that turns the triad of `node` (the node as the path
    /// places it; [`NodeShape::apply`]): the smallest rotation from its tangent to the turned
    /// one, which turns the triad the same. Where the tangent turns by a half turn, and the
    /// smallest rotation is not unique, the rotation itself.
    fn swing_vector(&self, node: &Node<f64>) -> Vector3<f64> {
        let tangent = euler::tangent(&node.euler);
        let turned = euler::rotation_matrix(&euler::from_rotation_vector(&self.rotation)) * tangent;
        if tangent.dot(&turned) < -1.0 + 1e-12 {
            return self.rotation;
        }
        rotation_between(&tangent, &turned)
    }
}

impl Path<f64> {
    /// The node shapes with each rotation replaced by the swing that turns its node's triad (the
    /// smallest rotation from its tangent to the turned one): the same mesh, without the roll
    /// about a tangent that turns nothing, so that their rotation vectors measure the turn and
    /// can be interpolated.
    pub fn swung_node_shapes(&self) -> Vec<NodeShape<f64>> {
        if self.node_shapes.is_empty() {
            return Vec::new();
        }
        let path = self.centreline_mesh();
        let swung = |s: &NodeShape<f64>| NodeShape { rotation: s.swing_vector(&path.nodes[s.index]), ..*s };
        self.node_shapes.iter().map(swung).collect()
    }
}

/// A node of the mesh in its initial (stress-free) configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Node<T> {
    /// Position `x` (m).
    pub position: Vector3<T>,
    /// Euler parameters `lambda` of the triad `e_1` (tangent), `e_2`, `e_3`.
    pub euler: Vector4<T>,
}

/// The finite-element mesh of a path: nodes `0..=n` along the flow, element `k` joins nodes `k`
/// and `k + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh<T> {
    /// The inlet point (m): node positions are stored relative to it, so that the numerics,
    /// which only see differences of positions (eq. 1), keep their precision at any offset.
    pub origin: Vector3<T>,
    /// Nodes in flow order, positions relative to [`Mesh::origin`]; the first and the last are
    /// clamped.
    pub nodes: Vec<Node<T>>,
    /// Cross-section of each element.
    pub sections: Vec<Section<T>>,
    /// Index of the path segment each element belongs to.
    pub segment_of_element: Vec<usize>,
}

/// The bend normal of an arc: the path normal turned by `roll` right-handedly about the tangent.
pub fn bend_normal<T: Real>(tangent: &Vector3<T>, normal: &Vector3<T>, roll: T) -> Vector3<T> {
    normal * roll.cos() + tangent.cross(normal) * roll.sin()
}

/// The angle (rad) between two unit tangents, `atan2(|p x q|, p . q)`; 0 for parallel ones,
/// where the angle, like a norm at 0, has no derivative (its rate is taken as 0).
pub fn tangent_angle<T: Real>(p: &Vector3<T>, q: &Vector3<T>) -> T {
    let cross = p.cross(q);
    let sine2 = cross.dot(&cross);
    if sine2.re() <= 1e-30 {
        return T::zero();
    }
    sine2.sqrt().atan2(p.dot(q))
}

/// The rotation vector (rad) that turns the unit vector `p` onto the unit vector `q` about their
/// common normal: `(p x q) atan2(|p x q|, p . q) / |p x q|`, smooth through parallel vectors,
/// where it is 0 (the factor `atan2(s, c) / s` is even in `s`: `(1 - s^2 / (3 c^2)) / c` near 0).
pub fn rotation_between<T: Real>(p: &Vector3<T>, q: &Vector3<T>) -> Vector3<T> {
    let cross = p.cross(q);
    let (sine2, cosine) = (cross.dot(&cross), p.dot(q));
    let factor = if sine2.re() <= 1e-12 && cosine.re() > 0.0 {
        (T::one() - sine2 / (T::c(3.0) * cosine * cosine)) / cosine
    } else {
        let sine = sine2.sqrt();
        sine.atan2(cosine) / sine
    };
    cross * factor
}

impl<T: Real> Path<T> {
    /// The path frame (unit tangent, unit normal) at the start of every segment. After an arc of
    /// `angle` about the bend axis `t x n'` (`n'` the bend normal) the tangent is
    /// `t cos(angle) + n' sin(angle)` and the normal `n' cos(angle) - t sin(angle)`, pointing to
    /// the arc's centre; a straight leaves the frame as it is.
    pub fn segment_frames(&self) -> Vec<(Vector3<T>, Vector3<T>)> {
        let mut tangent = self.direction.normalize();
        let mut normal = (self.normal - tangent * tangent.dot(&self.normal)).normalize();
        let mut frames = Vec::with_capacity(self.segments.len());
        for segment in &self.segments {
            frames.push((tangent, normal));
            if let SegmentShape::Arc { angle, roll, .. } = segment.shape {
                let bend = bend_normal(&tangent, &normal, roll);
                (tangent, normal) =
                    (tangent * angle.cos() + bend * angle.sin(), bend * angle.cos() - tangent * angle.sin());
            }
        }
        frames
    }

    /// The mesh of the path with its [`NodeShape`]s applied: the tube's initial configuration.
    pub fn mesh(&self) -> Mesh<T> {
        let mut mesh = self.centreline_mesh();
        // An index beyond the mesh is refused by `Tube::validate`; here it is skipped.
        for shape in &self.node_shapes {
            if let Some(node) = mesh.nodes.get_mut(shape.index) {
                *node = shape.apply(node);
            }
        }
        mesh
    }

    /// Discretize the segments into nodes, without the node shapes. Along an arc the node
    /// triads turn about the bend axis (no twist), and at its end the path normal points to the
    /// arc's centre.
    pub fn centreline_mesh(&self) -> Mesh<T> {
        let frames = self.segment_frames();
        let (tangent, normal) = frames[0];
        let frame = Matrix3::from_columns(&[tangent, normal, tangent.cross(&normal)]);
        let mut node = Node { position: Vector3::zeros(), euler: euler::from_rotation_matrix(&frame) };
        let mut mesh =
            Mesh { origin: self.start, nodes: vec![node], sections: Vec::new(), segment_of_element: Vec::new() };
        for (index, (segment, (tangent, normal))) in self.segments.iter().zip(frames).enumerate() {
            let m = T::c(segment.elements as f64);
            let start = node;
            for k in 1..=segment.elements {
                let fraction = T::c(k as f64) / m;
                node = match segment.shape {
                    SegmentShape::Straight { length } => {
                        Node { position: start.position + tangent * (length * fraction), euler: start.euler }
                    }
                    SegmentShape::Arc { radius, angle, roll } => {
                        let bend = bend_normal(&tangent, &normal, roll);
                        let phi = angle * fraction;
                        let offset = (tangent * phi.sin() + bend * (T::one() - phi.cos())) * radius;
                        let turn = euler::from_axis_angle(&tangent.cross(&bend), phi);
                        Node { position: start.position + offset, euler: euler::multiply(&turn, &start.euler) }
                    }
                };
                mesh.nodes.push(node);
                mesh.sections.push(segment.section);
                mesh.segment_of_element.push(index);
            }
        }
        mesh
    }
}

impl<T: Real> Mesh<T> {
    /// Number of elements.
    pub fn element_count(&self) -> usize {
        self.sections.len()
    }

    /// The absolute position of node `i` (m): the origin plus its stored relative position.
    pub fn position(&self, i: usize) -> Vector3<T> {
        self.origin + self.nodes[i].position
    }

    /// The shorter chord of the two elements at free node `i` (m): the scale on which the
    /// shape around the node changes.
    pub fn shorter_chord_at(&self, i: usize) -> T {
        let chord = |a: usize, b: usize| (self.nodes[a].position - self.nodes[b].position).norm();
        let (before, after) = (chord(i - 1, i), chord(i, i + 1));
        if before < after {
            before
        } else {
            after
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn section() -> Section<f64> {
        Section { outer_diameter: 0.02, inner_diameter: 0.018 }
    }

    /// An Omega loop in the xy plane (arcs rolled by 180 degrees): its normal is the z axis
    /// exactly, without the rounding-size components of the eigenvector it comes from.
    #[test]
    fn an_axis_aligned_plane_has_the_axis_as_its_normal() {
        let arc = |radius: f64, degrees: f64, roll: f64| Segment {
            shape: SegmentShape::Arc { radius, angle: degrees.to_radians(), roll: roll.to_radians() },
            elements: 6,
            section: section(),
        };
        let straight = Segment { shape: SegmentShape::Straight { length: 0.2 }, elements: 4, section: section() };
        let path = Path {
            start: Vector3::zeros(),
            direction: Vector3::y(),
            normal: -Vector3::x(),
            segments: vec![straight, arc(0.1, 45.0, 0.0), arc(0.12, 270.0, 180.0), arc(0.1, 45.0, 180.0), straight],
            node_shapes: Vec::new(),
        };
        match path.mesh().planarity() {
            Planarity::Planar(normal) => assert_eq!(normal, Vector3::z(), "{normal:?}"),
            other => panic!("planar expected: {other:?}"),
        }
    }

    #[test]
    fn quarter_arc_ends_where_geometry_says_and_tangent_follows() {
        let path = Path {
            start: Vector3::zeros(),
            direction: Vector3::y(),
            normal: Vector3::x(),
            segments: vec![Segment {
                shape: SegmentShape::Arc { radius: 2.0, angle: std::f64::consts::FRAC_PI_2, roll: 0.0 },
                elements: 5,
                section: section(),
            }],
            node_shapes: Vec::new(),
        };
        let mesh = path.mesh();
        let end = mesh.nodes.last().unwrap();
        assert_relative_eq!(end.position, Vector3::new(2.0, 2.0, 0.0), epsilon = 1e-14);
        let triad = euler::rotation_matrix(&end.euler);
        assert_relative_eq!(triad.column(0).into_owned(), Vector3::x(), epsilon = 1e-14);
        // The triad turns about the bend axis: its e_2 points to the centre at the end.
        assert_relative_eq!(triad.column(1).into_owned(), -Vector3::y(), epsilon = 1e-14);
        for node in &mesh.nodes {
            assert_relative_eq!((node.position - Vector3::new(2.0, 0.0, 0.0)).norm(), 2.0, epsilon = 1e-14);
        }
    }

    #[test]
    fn roll_turns_the_bend_plane_right_handedly() {
        let arc = |roll: f64| Segment {
            shape: SegmentShape::Arc { radius: 1.0, angle: std::f64::consts::FRAC_PI_2, roll },
            elements: 3,
            section: section(),
        };
        let path = Path {
            start: Vector3::zeros(),
            direction: Vector3::x(),
            normal: Vector3::y(),
            segments: vec![arc(std::f64::consts::FRAC_PI_2)],
            node_shapes: Vec::new(),
        };
        // Normal y rolled by +90 deg about x is +z: the arc ends at (1, 0, 1).
        assert_relative_eq!(path.mesh().nodes[3].position, Vector3::new(1.0, 0.0, 1.0), epsilon = 1e-14);
    }
}

/// How the centreline fills space; decides the default sensor direction and the mode labels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Planarity {
    /// All nodes and tangents lie on one line: no unique plane.
    Straight,
    /// All nodes and tangents lie in one plane with this unit normal (its largest component positive).
    Planar(Vector3<f64>),
    /// A genuinely three-dimensional tube.
    Spatial,
}

impl Mesh<f64> {
    /// The tube's size: the largest distance of a node from the inlet node (m).
    pub fn size(&self) -> f64 {
        let inlet = self.nodes[0].position;
        self.nodes.iter().map(|n| (n.position - inlet).norm()).fold(0.0, f64::max)
    }

    /// Classify the centreline from the scatter of node offsets and tangents.
    pub fn planarity(&self) -> Planarity {
        let origin = self.nodes[0].position;
        let scale = self.size().max(f64::MIN_POSITIVE);
        let mut scatter = Matrix3::zeros();
        for node in &self.nodes {
            let offset = (node.position - origin) / scale;
            let tangent = euler::tangent(&node.euler);
            scatter += offset * offset.transpose() + tangent * tangent.transpose();
        }
        let eigen = scatter.symmetric_eigen();
        let mut order = [0, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
        let largest = eigen.eigenvalues[order[2]];
        if eigen.eigenvalues[order[1]] <= 1e-12 * largest {
            Planarity::Straight
        } else if eigen.eigenvalues[order[0]] <= 1e-12 * largest {
            // Sign convention: the largest component of the normal is positive. Components of
            // rounding size (1e-17 off an axis-aligned normal) are 0, so that the sensor
            // direction it defaults to prints and is written as the axis.
            let normal =
                eigen.eigenvectors.column(order[0]).map(|c| if c.abs() <= 1e-14 { 0.0 } else { c }).normalize();
            Planarity::Planar(if normal[normal.iamax()] < 0.0 { -normal } else { normal })
        } else {
            Planarity::Spatial
        }
    }
}

impl<T: Real> Path<T> {
    /// The same path in another scalar type (e.g. `f64` lifted to dual numbers).
    pub fn map<U: Real>(&self, f: impl Fn(T) -> U) -> Path<U> {
        let shape = |s: &SegmentShape<T>| match *s {
            SegmentShape::Straight { length } => SegmentShape::Straight { length: f(length) },
            SegmentShape::Arc { radius, angle, roll } => {
                SegmentShape::Arc { radius: f(radius), angle: f(angle), roll: f(roll) }
            }
        };
        Path {
            start: self.start.map(&f),
            direction: self.direction.map(&f),
            normal: self.normal.map(&f),
            segments: self
                .segments
                .iter()
                .map(|s| Segment { shape: shape(&s.shape), elements: s.elements, section: s.section.map(&f) })
                .collect(),
            node_shapes: self
                .node_shapes
                .iter()
                .map(|n| NodeShape { index: n.index, offset: n.offset.map(&f), rotation: n.rotation.map(&f) })
                .collect(),
        }
    }
}
