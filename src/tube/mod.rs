//! The physical description of a meter tube: material, fluid, centreline path, sensors, drive.

use crate::assembly::Axial;
use crate::geometry::path::Path;
use nalgebra::Vector3;

/// Tube wall material (SI units).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Young's modulus `E` (Pa).
    pub youngs_modulus: f64,
    /// Shear modulus `G` (Pa).
    pub shear_modulus: f64,
    /// Density `rho` (kg/m^3).
    pub density: f64,
}

/// The fluid in the tube.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluid {
    /// Density `rho~` (kg/m^3).
    pub density: f64,
    /// Velocity profile factor `k~` of eq. (8) (1 uniform, 4/3 laminar). It only multiplies the
    /// centripetal `v^2` term, which the linearization at small flow drops (section 3.3.1): it
    /// enters the estimate of what that costs ([`crate::modal::centrifugal`]) alone.
    pub profile_factor: f64,
    /// Mass flow `Q = rho~ A~ v` (kg/s) used for the phase computation (eq. 19) and for the
    /// pressure drop.
    pub mass_flow: f64,
    /// Dynamic viscosity (Pa s), for the pressure drop.
    pub viscosity: f64,
    /// Design (line) pressure (Pa gauge), for the wall stress; 0 for none.
    pub design_pressure: f64,
    /// Whether the pressure drop includes the extra friction of curved pipe
    /// ([`crate::design::pressure`]); off, the paper's straight-pipe friction.
    pub bend_losses: bool,
}

/// The two sensors whose phase difference measures the flow (eq. 18).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors {
    /// 0-based node numbers (node 0 is the inlet clamp).
    pub nodes: [usize; 2],
    /// Unit axis along which both sensors measure the motion.
    pub direction: Vector3<f64>,
}

/// A complete tube definition, generic over the scalar of its shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Tube<T> {
    /// Wall material.
    pub material: Material,
    /// Fluid and flow.
    pub fluid: Fluid,
    /// Centreline, mesh density and cross-sections.
    pub path: Path<T>,
    /// Sensor nodes and direction.
    pub sensors: Sensors,
    /// Driven mode, 1-based (1 = the lowest).
    pub drive_mode: usize,
    /// Which deformations the reduction keeps (`[model] axial`; the paper's: axially rigid).
    pub axial: Axial,
}

mod limits;
mod refine;
pub use limits::{shown, significant, with_short_numbers, Invalid, Range, LIMITS};
