//! Sensitivities of the drive frequency and the measurement sensitivity to the shape
//! (sections 3.1.2, 3.2.2, 3.3.2, 3.4.2, 3.5.2), three independent ways: hand-derived
//! ([`hand`], with [`nelson`]; in the adjoint form of [`adjoint`] for many parameters, O(n) for
//! all of them, and the forward form of [`system_rates`] for one), dual numbers ([`dual`]) and
//! finite differences ([`finite_difference`]); [`crate::verification::check`] compares them.

pub mod adjoint;
pub mod dual;
pub mod finite_difference;
pub mod hand;
pub mod nelson;
pub mod parameter;
pub mod shape_rates;
pub mod sweep;
pub mod system_rates;

pub use parameter::{Diameter, Dimension, Parameter, ParameterError};
