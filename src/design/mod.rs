//! Design criteria of a meter tube beyond omega and z (section 2 of the paper): size, shape
//! limits for manufacture, and the separation of the eigenfrequencies.

pub mod criteria;

pub use criteria::{criteria, Criteria};
