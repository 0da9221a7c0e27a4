//! Hand-derived rates of the initial shape with a parameter: `d u^0 / dp` of every node
//! (position and Euler parameters) and `d(section)/dp` of every element.
//!
//! A node parameter moves one node: an offset component translates it, a rotation component
//! `r_a` turns its Euler parameters `lambda = S(r, t) * lambda_path`, `S` the swing of `q(r)`
//! about the path's tangent `t` ([`NodeShape::apply`]), at the rate of that small map along
//! `r_a`, taken on dual numbers. A path parameter moves every node downstream of its
//! segment's start: a straight's length or an arc's radius translates them, an arc's angle
//! turns them rigidly about the bend axis through the arc's end, and an arc's roll turns them
//! about the tangent through the arc's start, each triad then untwisted about its own `e_1`
//! (`d lambda = (0, t)/2 * lambda - lambda * (0, x)/2`), as the mesh builds them; a node's
//! offset rides along and its rotation turns the rate, the swing with the path's tangent:
//! `d lambda = d(S(r, t(lambda_path)) * lambda_path)`, on dual numbers too.

use super::parameter::{Diameter, Dimension, Parameter};
use crate::geometry::euler;
use crate::geometry::path::{bend_normal, Mesh, Node, NodeShape, SegmentShape};
use crate::geometry::section::SectionProperties;
use crate::tube::Tube;
use nalgebra::{Vector3, Vector4};
use num_dual::Dual64;
use std::borrow::Cow;

/// Rate of the initial shape along one parameter, stored over the window it changes (one node
/// for a node parameter, the nodes downstream for a path parameter, a segment's elements for a
/// section parameter), so that a node parameter costs O(1) however fine the mesh.
pub struct ShapeRate {
    /// The first node that moves.
    pub first_node: usize,
    /// `d x^0/dp` and `d lambda^0/dp` of nodes `first_node..` (every other node is still).
    pub moving: Vec<Node<f64>>,
    /// The first element whose section changes.
    pub first_element: usize,
    /// `d(outer, inner diameter)/dp` of elements `first_element..` (every other is unchanged).
    pub diameters: Vec<(f64, f64)>,
}

/// `(0, w)/2 * lambda`: the rate of Euler parameters under a world angular velocity `w`.
fn spun(w: &Vector3<f64>, lambda: &Vector4<f64>) -> Vector4<f64> {
    euler::multiply(&Vector4::new(0.0, w[0], w[1], w[2]), lambda) * 0.5
}

/// The rate of a shaped node's Euler parameters `S(r, t(lambda_path)) * lambda_path`
/// ([`NodeShape::apply`]) along `d_rotation` of its rotation vector and `d_path` of its triad on
/// the path, forward on dual numbers.
fn turned_rate(
    shape: &NodeShape<f64>,
    path: &Vector4<f64>,
    d_rotation: &Vector3<f64>,
    d_path: &Vector4<f64>,
) -> Vector4<f64> {
    let shape = NodeShape {
        index: shape.index,
        offset: Vector3::zeros(),
        rotation: Vector3::from_fn(|i, _| Dual64::new(shape.rotation[i], d_rotation[i])),
    };
    let node = Node { position: Vector3::zeros(), euler: Vector4::from_fn(|i, _| Dual64::new(path[i], d_path[i])) };
    shape.apply(&node).euler.map(|x| x.eps)
}

fn still() -> Node<f64> {
    Node { position: Vector3::zeros(), euler: Vector4::zeros() }
}

impl ShapeRate {
    /// The rate of node `j`.
    pub fn node(&self, j: usize) -> Node<f64> {
        j.checked_sub(self.first_node).and_then(|i| self.moving.get(i)).copied().unwrap_or_else(still)
    }

    /// `d(outer, inner diameter)/dp` of element `e`.
    pub fn diameter(&self, e: usize) -> (f64, f64) {
        e.checked_sub(self.first_element).and_then(|i| self.diameters.get(i)).copied().unwrap_or((0.0, 0.0))
    }

    /// `d(section constants)/dp` of element `e` of `mesh`, where its section changes.
    pub fn section(&self, mesh: &Mesh<f64>, e: usize) -> Option<SectionProperties<f64>> {
        let (outer, inner) = self.diameter(e);
        (outer != 0.0 || inner != 0.0).then(|| mesh.sections[e].diameter_rate(outer, inner))
    }

    /// The elements whose nodes or section change: those that touch a moving node, and those
    /// of the changed sections (a range of element indices).
    pub fn elements(&self, element_count: usize) -> std::ops::Range<usize> {
        let nodes = if self.moving.is_empty() {
            element_count..0
        } else {
            self.first_node.saturating_sub(1)..(self.first_node + self.moving.len()).min(element_count)
        };
        let sections = self.first_element..self.first_element + self.diameters.len();
        match (nodes.is_empty(), sections.is_empty()) {
            (true, _) => sections,
            (_, true) => nodes,
            _ => nodes.start.min(sections.start)..nodes.end.max(sections.end),
        }
    }

    /// The rates of `mesh` (the tube's nominal mesh) along `parameter`.
    pub fn new(tube: &Tube<f64>, mesh: &Mesh<f64>, parameter: &Parameter) -> ShapeRate {
        let n = mesh.element_count();
        let shapes = &tube.path.node_shapes;
        let shape_of = |node: usize| shapes.iter().find(|s| s.index == node);
        let one = |first_node: usize, node: Node<f64>| ShapeRate {
            first_node,
            moving: vec![node],
            first_element: 0,
            diameters: Vec::new(),
        };
        match *parameter {
            Parameter::Section { diameter, segment } => {
                let rate = match diameter {
                    Diameter::Outer => (1.0, 0.0),
                    Diameter::Inner => (0.0, 1.0),
                };
                let inside = |e: &usize| segment.is_none_or(|k| k == mesh.segment_of_element[*e]);
                let first = (0..n).find(inside).unwrap_or(n);
                let count = (first..n).take_while(inside).count();
                ShapeRate { first_node: 0, moving: Vec::new(), first_element: first, diameters: vec![rate; count] }
            }
            Parameter::NodePosition { node, axis } => {
                let mut rate = still();
                rate.position[axis] = 1.0;
                one(node, rate)
            }
            Parameter::NodeRotation { node, axis } => {
                let rotation = shape_of(node).map_or(Vector3::zeros(), |s| s.rotation);
                // The node's triad on the path, lambda_path = conj(S) * lambda: S turns the
                // path's tangent t as q(r) does, so t = q(r)^-1 e_1(lambda).
                let q = euler::from_rotation_vector(&rotation);
                let lambda = mesh.nodes[node].euler;
                let tangent = euler::rotation_matrix(&q).transpose() * euler::tangent(&lambda);
                let on_path = euler::multiply(&euler::conjugate(&euler::swing(&q, &tangent)), &lambda);
                let mut d_rotation = Vector3::zeros();
                d_rotation[axis] = 1.0;
                let shape = NodeShape { index: node, offset: Vector3::zeros(), rotation };
                let euler = turned_rate(&shape, &on_path, &d_rotation, &Vector4::zeros());
                one(node, Node { position: Vector3::zeros(), euler })
            }
            Parameter::Segment { segment, dimension } => {
                // The path's own nodes, before the node shapes: the ones the path parameters move.
                let centreline =
                    if shapes.is_empty() { Cow::Borrowed(mesh) } else { Cow::Owned(tube.path.centreline_mesh()) };
                let first = tube.path.segments[..segment].iter().map(|s| s.elements).sum::<usize>();
                let m = tube.path.segments[segment].elements;
                let (tangent, normal) = tube.path.segment_frames()[segment];
                let start = centreline.nodes[first].position;
                let end = centreline.nodes[first + m].position;
                let mut moving = vec![still(); n - first];
                for (j, rate) in (first + 1..).zip(moving.iter_mut()) {
                    let node = &centreline.nodes[j];
                    let k = (j - first).min(m) as f64;
                    let fraction = k / m as f64;
                    *rate = match (tube.path.segments[segment].shape, dimension) {
                        (SegmentShape::Straight { .. }, _) => {
                            Node { position: tangent * fraction, euler: Vector4::zeros() }
                        }
                        (SegmentShape::Arc { radius, angle, roll }, Dimension::Radius | Dimension::Angle) => {
                            let bend = bend_normal(&tangent, &normal, roll);
                            let phi = angle * fraction;
                            if dimension == Dimension::Radius {
                                let offset = tangent * phi.sin() + bend * (1.0 - phi.cos());
                                Node { position: offset, euler: Vector4::zeros() }
                            } else {
                                let axis = tangent.cross(&bend);
                                // Along the arc, phi grows with the angle; beyond it, a rigid turn about the end.
                                let local = (tangent * phi.cos() + bend * phi.sin()) * (radius * fraction);
                                let beyond = axis.cross(&(node.position - end));
                                let end_rate = (tangent * angle.cos() + bend * angle.sin()) * radius;
                                if j <= first + m {
                                    Node { position: local, euler: spun(&(axis * fraction), &node.euler) }
                                } else {
                                    Node { position: beyond + end_rate, euler: spun(&axis, &node.euler) }
                                }
                            }
                        }
                        (SegmentShape::Arc { .. }, _) => Node {
                            position: tangent.cross(&(node.position - start)),
                            euler: spun(&tangent, &node.euler)
                                - euler::multiply(&node.euler, &Vector4::new(0.0, 0.5, 0.0, 0.0)),
                        },
                    };
                    if let Some(shape) = shape_of(j) {
                        rate.euler = turned_rate(shape, &node.euler, &Vector3::zeros(), &rate.euler);
                    }
                }
                ShapeRate { first_node: first + 1, moving, first_element: 0, diameters: Vec::new() }
            }
        }
    }
}
