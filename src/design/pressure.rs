//! Pressure drop of the flow along the tube (section 2 of the paper): Hagen-Poiseuille for
//! laminar flow, and a turbulent friction factor where the Reynolds number leaves the laminar
//! range, with the regime reported; friction along the centreline, each curved element's raised
//! by the curved-pipe correlations (on by default, `[fluid] bend_losses = false` for the
//! paper's straight-pipe friction):
//!
//! - turbulent flow, Ito (1959), "Friction factors for turbulent flow in curved pipes", J.
//!   Basic Eng. 81: `f_c = f_s (Re (r/R)^2)^(1/20)` for `Re (r/R)^2 > 6` (else `f_s`);
//! - laminar flow, Mishra and Gupta (1979), "Momentum transfer in curved pipes. 1. Newtonian
//!   fluids", Ind. Eng. Chem. Process Des. Dev. 18: `f_c = f_s (1 + 0.033 (log10 De)^4)` with the
//!   Dean number `De = Re sqrt(r/R)` (for `De > 1`, else `f_s`);
//!
//! `r` the inner radius, `R` the element's bend radius `l^0 / angle(e_1^p, e_1^q)`, and between
//! the regimes the same linear blend in `Re` as for a straight pipe.

use crate::geometry::euler::tangent;
use crate::geometry::path::{tangent_angle, Mesh};
use crate::scalar::Real;
use crate::tube::Fluid;

/// Upper Reynolds number of laminar pipe flow.
pub const LAMINAR_LIMIT: f64 = 2300.0;
/// Lower Reynolds number of fully turbulent pipe flow.
pub const TURBULENT_LIMIT: f64 = 4000.0;

/// The flow regime of the pressure drop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FlowRegime {
    /// `Re <= 2300` everywhere: Hagen-Poiseuille.
    Laminar,
    /// Some element between 2300 and 4000 (friction interpolated), none above.
    Transitional,
    /// Some element above `Re = 4000`: Haaland's smooth-pipe friction factor.
    Turbulent,
}

impl FlowRegime {
    /// Label used in reports and JSON.
    pub fn label(&self) -> &'static str {
        match self {
            FlowRegime::Laminar => "laminar",
            FlowRegime::Transitional => "transitional",
            FlowRegime::Turbulent => "turbulent",
        }
    }
}

/// The pressure drop at one mass flow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureDrop {
    /// Pressure drop from inlet to outlet (Pa).
    pub pascal: f64,
    /// Largest Reynolds number along the tube, `Re = 4 Q / (pi d mu)`.
    pub reynolds: f64,
    /// The regime (the most turbulent along the tube).
    pub regime: FlowRegime,
    /// The mass flow it was computed at (kg/s).
    pub mass_flow: f64,
}

/// Darcy friction factor of a smooth straight pipe: `64 / Re` (laminar); Haaland's
/// `1/sqrt(f) = -1.8 log10(6.9 / Re)` (turbulent, within 2 % of Colebrook); linear in `Re` between.
pub fn friction_factor<T: Real>(reynolds: T) -> T {
    curved_friction_factor(reynolds, T::zero())
}

/// Ito's turbulent curved-pipe factor `f_c / f_s = (Re (r/R)^2)^(1/20)` for `Re (r/R)^2 > 6`.
fn ito<T: Real>(reynolds: T, ratio: T) -> T {
    let x = reynolds * ratio * ratio;
    if x.re() > 6.0 {
        (x.ln() / T::c(20.0)).exp()
    } else {
        T::one()
    }
}

/// Mishra and Gupta's laminar curved-pipe factor `f_c / f_s = 1 + 0.033 (log10 De)^4`,
/// `De = Re sqrt(r/R)`, for `De > 1`.
fn mishra_gupta<T: Real>(reynolds: T, ratio: T) -> T {
    if ratio.re() <= 0.0 {
        return T::one();
    }
    let dean = reynolds * ratio.sqrt();
    if dean.re() > 1.0 {
        let l = dean.log10();
        T::one() + T::c(0.033) * l * l * l * l
    } else {
        T::one()
    }
}

/// Darcy friction factor of a smooth pipe curved to `ratio = r/R` (inner radius over bend
/// radius; 0 for a straight pipe): the straight-pipe factor of [`friction_factor`] times Mishra
/// and Gupta's laminar or Ito's turbulent factor, blended linearly in `Re` between 2300 and 4000.
pub fn curved_friction_factor<T: Real>(reynolds: T, ratio: T) -> T {
    let laminar = |re: T| T::c(64.0) / re * mishra_gupta(re, ratio);
    let turbulent = |re: T| {
        let g = (T::c(6.9) / re).log10() * T::c(-1.8);
        T::one() / (g * g) * ito(re, ratio)
    };
    let re = reynolds.re();
    if re <= LAMINAR_LIMIT {
        laminar(reynolds)
    } else if re >= TURBULENT_LIMIT {
        turbulent(reynolds)
    } else {
        let t = (reynolds - T::c(LAMINAR_LIMIT)) / T::c(TURBULENT_LIMIT - LAMINAR_LIMIT);
        (T::one() - t) * laminar(T::c(LAMINAR_LIMIT)) + t * turbulent(T::c(TURBULENT_LIMIT))
    }
}

/// The turn of element `e` of `mesh`: the angle between its node tangents `e_1^p`, `e_1^q`.
pub fn element_turn<T: Real>(mesh: &Mesh<T>, e: usize) -> T {
    tangent_angle(&tangent(&mesh.nodes[e].euler), &tangent(&mesh.nodes[e + 1].euler))
}

/// The pressure drop (Pa) of `mass_flow` (kg/s) through one element of initial length `length`,
/// inner diameter `d` and turn `angle` (rad, [`element_turn`]; unread with `fluid.bend_losses`
/// off): `f(Re, r/R) (l / d) rho v^2 / 2`, `v = Q / (rho pi d^2 / 4)`, `Re = 4 Q / (pi d mu)`,
/// the friction factor of [`curved_friction_factor`] at the curvature ratio
/// `r / R = (d / 2) angle / l` (0 for a straight element, or with bend losses off).
pub fn element_pressure_drop<T: Real>(length: T, d: T, angle: T, fluid: &Fluid, mass_flow: f64) -> T {
    let (rho, q) = (T::c(fluid.density), T::c(mass_flow));
    let area = T::pi() * d * d / T::c(4.0);
    let velocity = q / (rho * area);
    let re = rho * velocity * d / T::c(fluid.viscosity);
    let ratio = if fluid.bend_losses { d * T::c(0.5) * angle / length } else { T::zero() };
    curved_friction_factor(re, ratio) * length / d * rho * velocity * velocity / T::c(2.0)
}

/// The pressure drop (Pa) of `mass_flow` (kg/s) through a mesh with element lengths `lengths`:
/// the sum of [`element_pressure_drop`] over its elements. For straight laminar flow this is
/// Hagen-Poiseuille, `128 mu l Q / (pi rho d^4)`. Generic, so that dual numbers give its rates.
pub fn pressure_drop_pascal<T: Real>(mesh: &Mesh<T>, lengths: &[T], fluid: &Fluid, mass_flow: f64) -> T {
    let each = mesh.sections.iter().zip(lengths).enumerate();
    each.fold(T::zero(), |total, (e, (section, &length))| {
        let angle = if fluid.bend_losses { element_turn(mesh, e) } else { T::zero() };
        total + element_pressure_drop(length, section.inner_diameter, angle, fluid, mass_flow)
    })
}

/// The pressure drop with its Reynolds number and regime, see [`pressure_drop_pascal`].
pub fn pressure_drop(mesh: &Mesh<f64>, lengths: &[f64], fluid: &Fluid, mass_flow: f64) -> PressureDrop {
    let reynolds = mesh
        .sections
        .iter()
        .map(|s| 4.0 * mass_flow / (std::f64::consts::PI * s.inner_diameter * fluid.viscosity))
        .fold(0.0, f64::max);
    let regime = if reynolds <= LAMINAR_LIMIT {
        FlowRegime::Laminar
    } else if reynolds < TURBULENT_LIMIT {
        FlowRegime::Transitional
    } else {
        FlowRegime::Turbulent
    };
    PressureDrop { pascal: pressure_drop_pascal(mesh, lengths, fluid, mass_flow), reynolds, regime, mass_flow }
}
