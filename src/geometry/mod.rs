//! Tube geometry: Euler parameters, circular cross-sections and the centreline path with its mesh.

pub mod euler;
pub mod path;
pub mod section;

pub use path::{Mesh, Node, NodeShape, Path, Segment, SegmentShape};
pub use section::{Section, SectionProperties};
