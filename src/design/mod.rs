//! Design criteria of a meter tube beyond omega and z (section 2 of the paper): size, shape
//! limits for manufacture, the separation of the eigenfrequencies, and the pressure drop.

pub mod clearance;
pub mod criteria;
pub mod criterion;
pub mod measures;
pub mod optimize;
pub mod pressure;
pub mod problem;
pub mod rates;
pub mod sums;
pub mod ties;

pub use criteria::{criteria, Criteria};
pub use criterion::Criterion;
pub use measures::{Measures, Selection};
