//! `coriolis`: the vibrating tube of a Coriolis mass-flow meter after Hakvoort et al.,
//! "Modeling a Coriolis Mass Flow Meter for Shape Optimization".
//!
//! The modules follow the paper's pipeline:
//! [`geometry`] (path, nodes, sections) -> [`element`] (eqs. 1-10) -> [`assembly`] (eqs. 11-14)
//! -> [`modal`] (eqs. 15-19) -> [`analysis`] (the whole chain) -> [`sensitivity`] (sections
//! 3.1.2-3.5.2: hand-derived, dual-number and finite-difference derivatives) -> [`design`]
//! (criteria of section 2, optimization) -> [`verification`] (the three-way gradient check).
//! [`input`] reads tube files, [`tube`] holds and validates them; [`report`] is the edge the
//! command line and the Python module share (the commands' computations, text and JSON).
//! The numerics are generic over [`scalar::Real`], so they run on `f64` and on dual numbers.
#![warn(missing_docs)]

pub mod analysis;
pub mod assembly;
pub mod design;
pub mod element;
pub mod geometry;
pub mod input;
pub mod modal;
pub mod report;
pub mod scalar;
pub mod sensitivity;
pub mod tube;
pub mod verification;

pub use analysis::{analyze, Analysis, AnalysisError, Options};

/// An observer of a long computation, called with the number of steps done after each one (the
/// parameters of a gradient or a check, the points of a sweep): the command line draws its
/// progress bar with it, and the numerics stay free of output.
pub type Progress<'a> = &'a mut dyn FnMut(usize);
pub use assembly::Axial;
pub use input::{load_tube, parse_tube, InputError};
pub use tube::{Fluid, Material, Sensors, Tube};
