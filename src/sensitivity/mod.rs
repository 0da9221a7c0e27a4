//! Sensitivities of the drive frequency and the measurement sensitivity to the shape
//! (sections 3.1.2, 3.2.2, 3.3.2, 3.4.2, 3.5.2).

pub mod parameter;

pub use parameter::{Diameter, Dimension, Parameter, ParameterError};
