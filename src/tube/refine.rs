//! Uniform mesh refinement of a tube, for the discretization error estimate
//! ([`crate::verification::accuracy`]).

use super::Tube;
use crate::geometry::path::NodeShape;
use nalgebra::Vector3;

impl Tube<f64> {
    /// The same tube on a mesh `factor` times finer: every segment's element count multiplied,
    /// so that node `j` becomes node `factor * j` (the sensors too). A `[[shape.node]]` entry
    /// moves to its node's new number, its rotation replaced by the swing that turns its triad
    /// ([`crate::geometry::Path::swung_node_shapes`]: the same node, without the roll that does
    /// not turn it); the
    /// nodes in between take offsets and rotation vectors interpolated linearly between their two
    /// old neighbours (zero at the clamps and at nodes without an entry), so the refined shape
    /// follows the coarse one, and a roll about a tangent, which changes nothing, stays so.
    pub fn refined(&self, factor: usize) -> Tube<f64> {
        let mut tube = self.clone();
        for segment in &mut tube.path.segments {
            segment.elements *= factor;
        }
        tube.sensors.nodes = self.sensors.nodes.map(|n| n * factor);
        let swung = self.path.swung_node_shapes();
        let coarse = |node: usize| {
            swung
                .iter()
                .find(|s| s.index == node)
                .map_or((Vector3::zeros(), Vector3::zeros()), |s| (s.offset, s.rotation))
        };
        let nodes: usize = self.path.segments.iter().map(|s| s.elements).sum();
        let mut shapes = Vec::new();
        if !self.path.node_shapes.is_empty() {
            for j in 0..nodes {
                let ((offset_a, rotation_a), (offset_b, rotation_b)) = (coarse(j), coarse(j + 1));
                for k in 0..factor {
                    let t = k as f64 / factor as f64;
                    let (offset, rotation) =
                        (offset_a * (1.0 - t) + offset_b * t, rotation_a * (1.0 - t) + rotation_b * t);
                    let index = factor * j + k;
                    if index > 0 && (offset != Vector3::zeros() || rotation != Vector3::zeros()) {
                        shapes.push(NodeShape { index, offset, rotation });
                    }
                }
            }
        }
        tube.path.node_shapes = shapes;
        tube
    }
}

#[cfg(test)]
mod tests {
    use crate::geometry::path::NodeShape;
    use nalgebra::Vector3;

    #[test]
    fn refined_nodes_keep_their_place_and_shapes_are_interpolated() {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml"))
            .expect("fixture");
        let mut tube = crate::input::parse_tube(&text, "fixture").expect("fixture");
        tube.path.node_shapes =
            vec![NodeShape { index: 5, offset: Vector3::new(0.0, 0.004, 0.0), rotation: Vector3::new(0.0, 0.0, 0.1) }];
        let fine = tube.refined(2);
        assert_eq!(fine.sensors.nodes, [4, 28]);
        let (coarse_mesh, fine_mesh) = (tube.path.mesh(), fine.path.mesh());
        for j in 0..coarse_mesh.nodes.len() {
            let (a, b) = (&coarse_mesh.nodes[j], &fine_mesh.nodes[2 * j]);
            assert!((a.position - b.position).norm() < 1e-15 && (a.euler - b.euler).norm() < 1e-15, "node {j}");
        }
        let half = |i: usize| fine.path.node_shapes.iter().find(|s| s.index == i).expect("interpolated").offset;
        assert_eq!(half(9), Vector3::new(0.0, 0.002, 0.0));
        assert_eq!(half(11), Vector3::new(0.0, 0.002, 0.0));
        assert_eq!(fine.path.node_shapes.len(), 3);
    }

    #[test]
    fn a_roll_about_the_tangent_refines_to_the_plain_tube() {
        let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml"))
            .expect("fixture");
        let plain = crate::input::parse_tube(&text, "fixture").expect("fixture");
        let tangent = crate::geometry::euler::tangent(&plain.path.mesh().nodes[5].euler);
        let mut rolled = plain.clone();
        rolled.path.node_shapes = vec![NodeShape { index: 5, offset: Vector3::zeros(), rotation: tangent * 1.2 }];
        // Interpolated as it was given, the roll would turn the new nodes 9 and 11 across their
        // own tangents.
        let (a, b) = (plain.refined(2).path.mesh(), rolled.refined(2).path.mesh());
        for (j, (p, q)) in a.nodes.iter().zip(&b.nodes).enumerate() {
            assert!((p.position - q.position).norm() < 1e-15, "node {j}");
            assert!((p.euler - q.euler).norm() < 1e-14 || (p.euler + q.euler).norm() < 1e-14, "node {j}");
        }
    }
}
