//! What the small-flow linearization costs: the centripetal `v^2` term of eq. (8) (with its
//! profile factor `k~`), which section 3.3.1 drops with the geometric stiffening it causes, as
//! an estimate of the drive frequency's shift.
//!
//! In a straight pipe the term is the force of an axial compression `P = k~ rho~ A~ v^2 =
//! k~ Q^2 / (rho~ A~)` (the fluid's momentum flux), whose geometric stiffness is
//! `-P int |u'_perp|^2 ds`; to first order (Rayleigh), a mode `phi` at unit modal mass then moves
//! by `d(omega^2) = -sum_e P_e int_e |u'_perp|^2 ds`. Applied element by element along any tube,
//! this straight-pipe form is exact to first order for straight tubes; in bends the dropped
//! terms also hold the stiffening by the steady stresses that the flow's centripetal forces
//! cause there, which it does not estimate: there it gives the order of magnitude.

use crate::geometry::{euler, Mesh, Node};
use crate::scalar::Real;
use nalgebra::{SVector, Vector3};

/// `int_0^l |u'|^2 ds` of the cubic (Hermite) interpolation of the end displacements `a`, `b`
/// and end slopes `alpha`, `beta` over a length `l`: the quadratic form of the beam element's
/// geometric stiffness, `(36 |b - a|^2 - 6 l (b - a).(alpha + beta) + 4 l^2 (|alpha|^2 +
/// |beta|^2) - 2 l^2 alpha.beta) / (30 l)`.
pub fn slope_energy<T: Real>(a: &Vector3<T>, b: &Vector3<T>, alpha: &Vector3<T>, beta: &Vector3<T>, l: T) -> T {
    let jump = b - a;
    let sum = alpha + beta;
    (T::c(36.0) * jump.dot(&jump) - T::c(6.0) * l * jump.dot(&sum)
        + T::c(4.0) * l * l * (alpha.dot(alpha) + beta.dot(beta))
        - T::c(2.0) * l * l * alpha.dot(beta))
        / (T::c(30.0) * l)
}

/// The estimated relative shift `d omega / omega = -sum_e P_e G_e / (2 omega^2)` of a mode of
/// circular frequency `omega` with nodal coordinate motion `motion` (positions and Euler
/// parameters per node, at unit modal mass `phi^T M phi = 1`, eq. 16) by the dropped `v^2` term,
/// `P_e` the axial compression `k~ Q^2 / (rho~ A~_e)` of element `e` (N) and `G_e` the
/// [`slope_energy`] of the motion across the element's chord (end slopes the rates of the node
/// tangents).
pub fn centrifugal_shift<T: Real>(mesh: &Mesh<T>, motion: &[SVector<T, 7>], compression: &[T], omega: T) -> T {
    let mut shift = T::zero();
    for (e, pair) in mesh.nodes.windows(2).enumerate() {
        let chord = pair[1].position - pair[0].position;
        let l = chord.norm();
        let axis = chord / l;
        let across = |v: Vector3<T>| v - axis * axis.dot(&v);
        let displacement = |k: usize| across(motion[k].fixed_rows::<3>(0).into_owned());
        let slope = |k: usize, node: &Node<T>| {
            let rate = motion[k].fixed_rows::<4>(3).into_owned();
            across(euler::rotated_vector_jacobian(&node.euler, &Vector3::x()) * rate)
        };
        let energy =
            slope_energy(&displacement(e), &displacement(e + 1), &slope(e, &pair[0]), &slope(e + 1, &pair[1]), l);
        shift -= compression[e] * energy;
    }
    shift / (T::c(2.0) * omega * omega)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rigid turn `w = theta s` has `int w'^2 = theta^2 l`, and a rigid translation none.
    #[test]
    fn the_slope_energy_of_rigid_motions() {
        let (theta, l) = (0.3f64, 2.0f64);
        let turn = Vector3::new(0.0, theta, 0.0);
        let energy = slope_energy(&Vector3::zeros(), &(turn * l), &turn, &turn, l);
        assert!((energy - theta * theta * l).abs() < 1e-15, "{energy}");
        let shift = Vector3::new(0.1, -0.2, 0.4);
        assert_eq!(slope_energy(&shift, &shift, &Vector3::zeros(), &Vector3::zeros(), l), 0.0);
    }
}
