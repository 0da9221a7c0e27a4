//! Pressure drop of the flow along the tube (section 2 of the paper): Hagen-Poiseuille for
//! laminar flow, and a turbulent friction factor where the Reynolds number leaves the laminar
//! range, with the regime reported. Straight-pipe friction along the centreline; the extra loss
//! of the bends is not included.

use crate::geometry::path::Mesh;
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

/// Darcy friction factor of a smooth pipe: `64 / Re` (laminar); Haaland's
/// `1/sqrt(f) = -1.8 log10(6.9 / Re)` (turbulent, within 2 % of Colebrook); linear in `Re` between.
pub fn friction_factor<T: Real>(reynolds: T) -> T {
    let turbulent = |re: T| {
        let g = (T::c(6.9) / re).log10() * T::c(-1.8);
        T::one() / (g * g)
    };
    let re = reynolds.re();
    if re <= LAMINAR_LIMIT {
        T::c(64.0) / reynolds
    } else if re >= TURBULENT_LIMIT {
        turbulent(reynolds)
    } else {
        let t = (reynolds - T::c(LAMINAR_LIMIT)) / T::c(TURBULENT_LIMIT - LAMINAR_LIMIT);
        (T::one() - t) * T::c(64.0 / LAMINAR_LIMIT) + t * turbulent(T::c(TURBULENT_LIMIT))
    }
}

/// The pressure drop (Pa) of `mass_flow` (kg/s) through a mesh with element lengths `lengths`:
/// `sum_e f(Re_e) (l_e / d_e) rho v_e^2 / 2`, `v_e = Q / (rho pi d_e^2 / 4)`,
/// `Re_e = 4 Q / (pi d_e mu)`. For laminar flow this is Hagen-Poiseuille,
/// `128 mu l Q / (pi rho d^4)`. Generic, so that dual numbers give its rates.
pub fn pressure_drop_pascal<T: Real>(mesh: &Mesh<T>, lengths: &[T], fluid: &Fluid, mass_flow: f64) -> T {
    let (rho, q) = (T::c(fluid.density), T::c(mass_flow));
    mesh.sections.iter().zip(lengths).fold(T::zero(), |total, (section, &length)| {
        let d = section.inner_diameter;
        let area = T::pi() * d * d / T::c(4.0);
        let velocity = q / (rho * area);
        let re = rho * velocity * d / T::c(fluid.viscosity);
        total + friction_factor(re) * length / d * rho * velocity * velocity / T::c(2.0)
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

/// `df/dRe` of [`friction_factor`]: `-64 / Re^2` (laminar); `-3.6 / (g^3 Re ln 10)` with
/// `g = -1.8 log10(6.9 / Re)` (turbulent); the interpolation's slope in between.
pub fn friction_factor_derivative(reynolds: f64) -> f64 {
    if reynolds <= LAMINAR_LIMIT {
        -64.0 / (reynolds * reynolds)
    } else if reynolds >= TURBULENT_LIMIT {
        let g = -1.8 * (6.9 / reynolds).log10();
        -3.6 / (g.powi(3) * reynolds * std::f64::consts::LN_10)
    } else {
        (friction_factor(TURBULENT_LIMIT) - 64.0 / LAMINAR_LIMIT) / (TURBULENT_LIMIT - LAMINAR_LIMIT)
    }
}

/// Rate of [`pressure_drop`] for element length rates `d_lengths` and inner-diameter rates
/// `d_diameters`: with `dp_e = f(Re) l 8 Q^2 / (rho pi^2 d^5)` and `Re = 4 Q / (pi d mu)`,
/// `d dp_e = dp_e dl / l - (5 dp_e + f'(Re) Re l 8 Q^2 / (rho pi^2 d^5)) dd / d`.
pub fn pressure_drop_derivative(
    mesh: &Mesh<f64>,
    lengths: &[f64],
    d_lengths: &[f64],
    d_diameters: &[f64],
    fluid: &Fluid,
    mass_flow: f64,
) -> f64 {
    let pi = std::f64::consts::PI;
    mesh.sections
        .iter()
        .zip(lengths.iter().zip(d_lengths.iter().zip(d_diameters)))
        .map(|(section, (&l, (&dl, &dd)))| {
            let d = section.inner_diameter;
            let re = 4.0 * mass_flow / (pi * d * fluid.viscosity);
            let scale = l * 8.0 * mass_flow * mass_flow / (fluid.density * pi * pi * d.powi(5));
            let drop = friction_factor(re) * scale;
            drop * dl / l - (5.0 * drop + friction_factor_derivative(re) * re * scale) * dd / d
        })
        .sum()
}
