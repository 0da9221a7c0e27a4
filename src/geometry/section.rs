//! Circular tube cross-section (section 3.2.1: `A`, `I_y = I_z`, `I_p`, `I_t`, `A~`, `k_x = 1`).

use crate::scalar::Real;

/// A circular tube wall given by its diameters (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section<T> {
    /// Outer diameter `D` (m).
    pub outer_diameter: T,
    /// Inner diameter `d` (m); the fluid fills it.
    pub inner_diameter: T,
}

/// Cross-section constants of a circular tube, SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionProperties<T> {
    /// Wall area `A = pi (D^2 - d^2) / 4` (m^2).
    pub area: T,
    /// Fluid area `A~ = pi d^2 / 4` (m^2).
    pub fluid_area: T,
    /// Bending moment of area `I_y = I_z = pi (D^4 - d^4) / 64` (m^4).
    pub bending_inertia: T,
    /// Polar moment of area `I_p = I_y + I_z` (m^4), used for the lumped rotary inertia of eq. (6).
    pub polar_inertia: T,
    /// Torsion constant `I_t = I_p` for a circular tube (m^4); shape factor `k_x = 1`.
    pub torsion_constant: T,
}

impl<T: Real> SectionProperties<T> {
    /// All constants zero (the rate of a section that does not change).
    pub fn zero() -> Self {
        SectionProperties {
            area: T::zero(),
            fluid_area: T::zero(),
            bending_inertia: T::zero(),
            polar_inertia: T::zero(),
            torsion_constant: T::zero(),
        }
    }
}

impl<T: Real> Section<T> {
    /// The section constants of this circular tube.
    pub fn properties(&self) -> SectionProperties<T> {
        let pi = T::pi();
        let (d_out, d_in) = (self.outer_diameter, self.inner_diameter);
        let (d_out2, d_in2) = (d_out * d_out, d_in * d_in);
        let bending_inertia = pi * (d_out2 * d_out2 - d_in2 * d_in2) / T::c(64.0);
        SectionProperties {
            area: pi * (d_out2 - d_in2) / T::c(4.0),
            fluid_area: pi * d_in2 / T::c(4.0),
            bending_inertia,
            polar_inertia: bending_inertia * T::c(2.0),
            torsion_constant: bending_inertia * T::c(2.0),
        }
    }

    /// Hand-derived `d(properties)/dD` with `d` held fixed:
    /// `dA = pi D / 2`, `dA~ = 0`, `dI = pi D^3 / 16`, `dI_p = dI_t = 2 dI`.
    pub fn outer_diameter_derivative(&self) -> SectionProperties<T> {
        let (pi, d) = (T::pi(), self.outer_diameter);
        let bending = pi * d * d * d / T::c(16.0);
        SectionProperties {
            area: pi * d / T::c(2.0),
            fluid_area: T::zero(),
            bending_inertia: bending,
            polar_inertia: bending * T::c(2.0),
            torsion_constant: bending * T::c(2.0),
        }
    }

    /// Hand-derived `d(properties)/dd` with `D` held fixed:
    /// `dA = -pi d / 2`, `dA~ = pi d / 2`, `dI = -pi d^3 / 16`, `dI_p = dI_t = 2 dI`.
    pub fn inner_diameter_derivative(&self) -> SectionProperties<T> {
        let (pi, d) = (T::pi(), self.inner_diameter);
        let bending = -pi * d * d * d / T::c(16.0);
        SectionProperties {
            area: -pi * d / T::c(2.0),
            fluid_area: pi * d / T::c(2.0),
            bending_inertia: bending,
            polar_inertia: bending * T::c(2.0),
            torsion_constant: bending * T::c(2.0),
        }
    }

    /// `d(properties)` for the diameter rates `d_outer`, `d_inner`: the linear combination of
    /// [`Section::outer_diameter_derivative`] and [`Section::inner_diameter_derivative`].
    pub fn diameter_rate(&self, d_outer: T, d_inner: T) -> SectionProperties<T> {
        let (a, b) = (self.outer_diameter_derivative(), self.inner_diameter_derivative());
        let mix = |x: T, y: T| x * d_outer + y * d_inner;
        SectionProperties {
            area: mix(a.area, b.area),
            fluid_area: mix(a.fluid_area, b.fluid_area),
            bending_inertia: mix(a.bending_inertia, b.bending_inertia),
            polar_inertia: mix(a.polar_inertia, b.polar_inertia),
            torsion_constant: mix(a.torsion_constant, b.torsion_constant),
        }
    }

    /// The same section in another scalar type.
    pub fn map<U>(&self, f: impl Fn(T) -> U) -> Section<U> {
        Section { outer_diameter: f(self.outer_diameter), inner_diameter: f(self.inner_diameter) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn hand_derivatives_match_dual_numbers() {
        use num_dual::Dual64;
        let section = Section { outer_diameter: 0.0508, inner_diameter: 0.0472 };
        let seeded = |outer: bool| {
            let lift = |x: f64, seed: bool| if seed { Dual64::new(x, 1.0) } else { Dual64::from(x) };
            Section {
                outer_diameter: lift(section.outer_diameter, outer),
                inner_diameter: lift(section.inner_diameter, !outer),
            }
            .properties()
        };
        for (outer, hand) in [(true, section.outer_diameter_derivative()), (false, section.inner_diameter_derivative())]
        {
            let dual = seeded(outer);
            for (h, d) in [
                (hand.area, dual.area),
                (hand.fluid_area, dual.fluid_area),
                (hand.bending_inertia, dual.bending_inertia),
                (hand.polar_inertia, dual.polar_inertia),
                (hand.torsion_constant, dual.torsion_constant),
            ] {
                assert_relative_eq!(h, d.eps, max_relative = 1e-14, epsilon = 1e-300);
            }
        }
    }

    #[test]
    fn thin_wall_limits_hold() {
        // A thin wall of mean radius r and thickness t: A = 2 pi r t, I = pi r^3 t.
        let (r, t) = (0.1_f64, 1e-5);
        let p = Section { outer_diameter: 2.0 * r + t, inner_diameter: 2.0 * r - t }.properties();
        assert_relative_eq!(p.area, 2.0 * std::f64::consts::PI * r * t, max_relative = 1e-9);
        assert_relative_eq!(p.bending_inertia, std::f64::consts::PI * r.powi(3) * t, max_relative = 1e-8);
        assert_relative_eq!(p.fluid_area + p.area, std::f64::consts::PI * (r + t / 2.0).powi(2), max_relative = 1e-12);
    }
}
