//! Constitutive relation of the tube element, eqs. (4)-(5): `sigma = K (eps - eps^0)`.

use crate::geometry::section::SectionProperties;
use crate::scalar::Real;
use nalgebra::Matrix6;

/// Element stiffness of eq. (5), with the printed `K_11 = l^0/E/A` read as `E A / l^0`:
/// `K_11 = E A / l^0`, `K_22 = G k_x I_t / l^0^3`, `K_33 = K_44 = 4 E I_y / l^0^3`,
/// `K_34 = -2 E I_y / l^0^3`, likewise `K_55, K_66, K_56` with `I_z` (`k_x = 1`).
/// The deformations carry a factor `l^0`, hence the `l^0^3`.
pub fn stiffness<T: Real>(
    section: &SectionProperties<T>,
    youngs_modulus: f64,
    shear_modulus: f64,
    l0: T,
) -> Matrix6<T> {
    let (e, g) = (T::c(youngs_modulus), T::c(shear_modulus));
    let l03 = l0 * l0 * l0;
    let bend = e * section.bending_inertia / l03;
    let mut k = Matrix6::zeros();
    k[(0, 0)] = e * section.area / l0;
    k[(1, 1)] = g * section.torsion_constant / l03;
    for first in [2, 4] {
        k[(first, first)] = bend * T::c(4.0);
        k[(first + 1, first + 1)] = bend * T::c(4.0);
        k[(first, first + 1)] = bend * T::c(-2.0);
        k[(first + 1, first)] = bend * T::c(-2.0);
    }
    k
}

/// Rate of eq. (5) along the section-constant rates `d_section` and `dl0`: each entry is
/// linear in the section constants and goes as `1/l^0` (`K_11`) or `1/l^0^3` (the others).
pub fn stiffness_derivative<T: Real>(
    section: &SectionProperties<T>,
    d_section: &SectionProperties<T>,
    youngs_modulus: f64,
    shear_modulus: f64,
    l0: T,
    dl0: T,
) -> Matrix6<T> {
    let mut k = stiffness(section, youngs_modulus, shear_modulus, l0) * (-T::c(3.0) * dl0 / l0);
    k[(0, 0)] /= T::c(3.0);
    k + stiffness(d_section, youngs_modulus, shear_modulus, l0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::section::Section;

    #[test]
    fn stiffness_rate_matches_dual_numbers() {
        use num_dual::Dual64;
        let section = Section { outer_diameter: 0.02_f64, inner_diameter: 0.016 };
        let (l0, dl0) = (0.1, 0.01);
        let seeded = Section { outer_diameter: Dual64::new(0.02, 1.0), inner_diameter: Dual64::from(0.016) };
        let dual = stiffness(&seeded.properties(), 2e11, 8e10, Dual64::new(l0, dl0));
        let hand =
            stiffness_derivative(&section.properties(), &section.outer_diameter_derivative(), 2e11, 8e10, l0, dl0);
        for (h, d) in hand.iter().zip(dual.iter()) {
            assert!((h - d.eps).abs() <= 1e-12 * d.eps.abs().max(1.0), "{h} vs {}", d.eps);
        }
    }

    #[test]
    fn stiffness_is_positive_definite_and_scales_with_length() {
        let section = Section { outer_diameter: 0.02_f64, inner_diameter: 0.016 }.properties();
        let k1 = stiffness(&section, 2e11, 8e10, 0.1);
        let k2 = stiffness(&section, 2e11, 8e10, 0.2);
        assert!(k1.cholesky().is_some());
        assert!((k1[(0, 0)] / k2[(0, 0)] - 2.0).abs() < 1e-14);
        assert!((k1[(2, 2)] / k2[(2, 2)] - 8.0).abs() < 1e-12);
    }
}
