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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::section::Section;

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
