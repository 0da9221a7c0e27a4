//! Hand-derived rates of the initial shape with a parameter: `d u^0 / dp` of every node
//! (position and Euler parameters) and `d(section)/dp` of every element.
//!
//! A node parameter moves one node: an offset component translates it, a rotation component
//! `r_a` turns its Euler parameters `lambda = q(r) * lambda_path` at
//! `d lambda = (dq/dr_a) * lambda_path` (the rotation vector's Jacobian,
//! [`euler::rotation_vector_jacobian`]). A path parameter moves every node downstream of its
//! segment's start: a straight's length or an arc's radius translates them, an arc's angle
//! turns them rigidly about the bend axis through the arc's end, and an arc's roll turns them
//! about the tangent through the arc's start, each triad then untwisted about its own `e_1`
//! (`d lambda = (0, t)/2 * lambda - lambda * (0, x)/2`), as the mesh builds them; a node's
//! offset rides along and its rotation turns the rate: `d lambda = q(r) * d lambda_path`.

use super::parameter::{Diameter, Dimension, Parameter};
use crate::geometry::euler;
use crate::geometry::path::{bend_normal, Mesh, Node, SegmentShape};
use crate::geometry::section::SectionProperties;
use crate::tube::Tube;
use nalgebra::{Vector3, Vector4};
use std::borrow::Cow;

/// Rate of the initial shape along one parameter.
pub struct ShapeRate {
    /// `d x^0/dp` and `d lambda^0/dp` of each node (zero where the node does not move).
    pub nodes: Vec<Node<f64>>,
    /// `d(section constants)/dp` of each element, where the section changes.
    pub sections: Vec<Option<SectionProperties<f64>>>,
}

/// `(0, w)/2 * lambda`: the rate of Euler parameters under a world angular velocity `w`.
fn spun(w: &Vector3<f64>, lambda: &Vector4<f64>) -> Vector4<f64> {
    euler::multiply(&Vector4::new(0.0, w[0], w[1], w[2]), lambda) * 0.5
}

fn still() -> Node<f64> {
    Node { position: Vector3::zeros(), euler: Vector4::zeros() }
}

impl ShapeRate {
    /// The rates of `mesh` (the tube's nominal mesh) along `parameter`.
    pub fn new(tube: &Tube<f64>, mesh: &Mesh<f64>, parameter: &Parameter) -> ShapeRate {
        let n = mesh.element_count();
        let shapes = &tube.path.node_shapes;
        let shape_of = |node: usize| shapes.iter().find(|s| s.index == node);
        let mut nodes = vec![still(); n + 1];
        let mut sections = vec![None; n];
        match *parameter {
            Parameter::Section { diameter, segment } => {
                for (e, slot) in sections.iter_mut().enumerate() {
                    if segment.is_none_or(|k| k == mesh.segment_of_element[e]) {
                        let s = &mesh.sections[e];
                        *slot = Some(match diameter {
                            Diameter::Outer => s.outer_diameter_derivative(),
                            Diameter::Inner => s.inner_diameter_derivative(),
                        });
                    }
                }
            }
            Parameter::NodePosition { node, axis } => nodes[node].position[axis] = 1.0,
            Parameter::NodeRotation { node, axis } => {
                let rotation = shape_of(node).map_or(Vector3::zeros(), |s| s.rotation);
                let dq = euler::rotation_vector_jacobian(&rotation).column(axis).into_owned();
                // The node's triad on the path: lambda_path = conj(q(r)) * lambda.
                let turn = euler::conjugate(&euler::from_rotation_vector(&rotation));
                let on_path = euler::multiply(&turn, &mesh.nodes[node].euler);
                nodes[node].euler = euler::multiply(&dq, &on_path);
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
                for (j, rate) in nodes.iter_mut().enumerate().skip(first + 1) {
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
                        rate.euler = euler::multiply(&euler::from_rotation_vector(&shape.rotation), &rate.euler);
                    }
                }
            }
        }
        ShapeRate { nodes, sections }
    }
}
