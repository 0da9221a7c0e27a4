//! The mesh gradients of the two measures that sum over every element: the centreline length
//! `sum_e l^0_e` and the pressure drop `sum_e Delta p_e` ([`element_pressure_drop`]), so that a
//! parameter's rates of them cost the nodes and sections it changes ([`MeshGradient::along`]),
//! as those of the modal outputs do. Element by element, `l^0` (eq. 2) is differentiated along
//! the 14 coordinates of the two nodes ([`initial_length_gradient`]), the turn between the node
//! tangents along their Euler parameters and the element's pressure drop along `l^0`, the turn
//! and the inner diameter on dual numbers, and the chain rule joins them.

use super::pressure::element_pressure_drop;
use crate::element::deformation::initial_length_gradient;
use crate::geometry::euler::tangent;
use crate::geometry::path::{tangent_angle, Mesh};
use crate::sensitivity::adjoint::MeshGradient;
use crate::tube::Fluid;
use nalgebra::{Const, SVector, Vector4, U1};
use num_dual::{Derivative, DualSVec64};

/// The mesh gradients of the sums over the elements.
#[derive(Clone, Debug, PartialEq)]
pub struct SumGradients {
    /// Of the centreline length (m).
    pub length: MeshGradient,
    /// Of the pressure drop (Pa).
    pub pressure_drop: MeshGradient,
}

/// `value` seeded on direction `i` of `N`.
fn seeded<const N: usize>(value: f64, i: usize) -> DualSVec64<N> {
    DualSVec64::new(value, Derivative::derivative_generic(Const::<N>, U1, i))
}

/// The rates of `x`.
fn rates<const N: usize>(x: &DualSVec64<N>) -> SVector<f64, N> {
    x.eps.0.unwrap_or_else(SVector::zeros)
}

/// The mesh gradients of the length and of the pressure drop of `mass_flow` (kg/s) of `mesh`,
/// with element lengths `lengths`.
pub fn sum_gradients(mesh: &Mesh<f64>, lengths: &[f64], fluid: &Fluid, mass_flow: f64) -> SumGradients {
    let n = lengths.len();
    let (mut length, mut pressure_drop) = (MeshGradient::zeros(n), MeshGradient::zeros(n));
    // The Euler parameters of the two nodes, seeded on directions 0..4 and 4..8.
    let seed = |euler: &Vector4<f64>, first: usize| Vector4::from_fn(|c, _| seeded::<8>(euler[c], first + c));
    for (e, &l0) in lengths.iter().enumerate() {
        let (p, q) = (&mesh.nodes[e], &mesh.nodes[e + 1]);
        let by_nodes = initial_length_gradient(p, q);
        let turn = tangent_angle(&tangent(&seed(&p.euler, 0)), &tangent(&seed(&q.euler, 4)));
        let d = mesh.sections[e].inner_diameter;
        let drop = element_pressure_drop(seeded::<3>(l0, 0), seeded(d, 1), seeded(turn.re, 2), fluid, mass_flow);
        let [by_length, by_diameter, by_turn] = rates(&drop).into();
        let turn_by_nodes = rates(&turn);
        for (side, node) in [e, e + 1].into_iter().enumerate() {
            let (l, p, first) = (&mut length.nodes[node], &mut pressure_drop.nodes[node], 7 * side);
            for c in 0..3 {
                l.position[c] += by_nodes[first + c];
                p.position[c] += by_length * by_nodes[first + c];
            }
            for c in 0..4 {
                let i = first + 3 + c;
                l.euler[c] += by_nodes[i];
                p.euler[c] += by_length * by_nodes[i] + by_turn * turn_by_nodes[4 * side + c];
            }
        }
        pressure_drop.diameters[e].1 = by_diameter;
    }
    SumGradients { length, pressure_drop }
}
