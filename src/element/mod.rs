//! The two-node flexible tube element (sections 3.1-3.2): deformations (eq. 1), stiffness
//! (eqs. 4-5) and inertia of tube plus fluid (eqs. 6-10), evaluated at the initial,
//! stress-free configuration. A pre-curved element is stress-free at its initial deformations
//! `eps^0 = D(u^0)` (eq. 4, `sigma = K (eps - eps^0)`), so the linearization there has no
//! geometric stiffness and needs only `dD/du`, not `eps^0` itself.

pub mod deformation;
pub mod inertia;
pub mod stiffness;

use crate::geometry::path::Node;
use crate::geometry::section::Section;
use crate::scalar::Real;
use crate::tube::{Fluid, Material};
use nalgebra::{Matrix6, SMatrix};

pub use deformation::ELEMENT_COORDINATES;

/// Everything the assembly needs of one element at the initial configuration.
#[derive(Clone, Debug)]
pub struct Element<T> {
    /// Initial length `l^0` (m), from `eps_1 = 0` (section 3.1.1).
    pub initial_length: T,
    /// `dD/du` at the initial coordinates (6 x 14).
    pub jacobian: SMatrix<T, 6, ELEMENT_COORDINATES>,
    /// Stiffness `K` of eq. (5) (6 x 6).
    pub stiffness: Matrix6<T>,
    /// Mass matrix of eq. (6) (14 x 14).
    pub mass: SMatrix<T, ELEMENT_COORDINATES, ELEMENT_COORDINATES>,
    /// Coriolis matrix of eq. (8) per unit mass flow (14 x 14).
    pub coriolis_per_flow: SMatrix<T, ELEMENT_COORDINATES, ELEMENT_COORDINATES>,
}

impl<T: nalgebra::Scalar + Copy> Element<T> {
    /// The element with `f` applied to every number (for example the value parts of dual
    /// numbers).
    pub fn map<U: nalgebra::Scalar>(&self, f: impl Fn(T) -> U) -> Element<U> {
        Element {
            initial_length: f(self.initial_length),
            jacobian: self.jacobian.map(&f),
            stiffness: self.stiffness.map(&f),
            mass: self.mass.map(&f),
            coriolis_per_flow: self.coriolis_per_flow.map(&f),
        }
    }
}

impl<T: Real> Element<T> {
    /// Build the element between initial nodes `p` and `q`.
    pub fn new(p: &Node<T>, q: &Node<T>, section: &Section<T>, material: &Material, fluid: &Fluid) -> Self {
        let props = section.properties();
        let l0 = deformation::initial_length(p, q);
        let mass_per_length = props.area * T::c(material.density) + props.fluid_area * T::c(fluid.density);
        let polar_per_length = props.polar_inertia * T::c(material.density);
        let interpolation = inertia::interpolation_jacobian(p, q, l0);
        let (mass, coriolis_per_flow) = inertia::inertia_matrices(
            &interpolation,
            &inertia::polar_selector(p, q),
            l0,
            mass_per_length,
            polar_per_length,
        );
        Element {
            initial_length: l0,
            jacobian: deformation::deformation_jacobian(p, q, l0),
            stiffness: stiffness::stiffness(&props, material.youngs_modulus, material.shear_modulus, l0),
            mass,
            coriolis_per_flow,
        }
    }
}
