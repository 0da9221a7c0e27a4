//! Verification above the whole pipeline: the three-way gradient check of every criterion
//! ([`check`]), hand-derived against dual numbers against central differences, on the measures
//! of [`crate::design`].

pub mod check;
