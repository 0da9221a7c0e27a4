//! Verification above the whole pipeline: the three-way gradient check of every criterion
//! ([`check`]), hand-derived against dual numbers against central differences, on the measures
//! of [`crate::design`]; and the discretization error estimate of omega and z ([`accuracy`]).

pub mod accuracy;
pub mod check;
