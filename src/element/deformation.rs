//! Deformations of the two-node tube element, eq. (1), their Jacobian to the nodal coordinates,
//! and the initial length `l^0` (section 3.1).
//!
//! Element coordinates are ordered `u = [x^p, lambda^p, x^q, lambda^q]` (3 + 4 + 3 + 4 = 14).

use crate::geometry::euler::{rotated_vector_jacobian, rotation_matrix};
use crate::geometry::path::Node;
use crate::scalar::Real;
use nalgebra::{Matrix3, RowVector4, SMatrix, SVector, Vector3, Vector6};

/// Number of nodal coordinates of one element.
pub const ELEMENT_COORDINATES: usize = 14;

/// The geometric quantities of eq. (1) at one configuration, before `l^0` enters.
struct Chord<T> {
    /// Current distance `l = |x^q - x^p|`.
    length: T,
    /// Unit vector `e^l = (x^q - x^p) / l`.
    unit: Vector3<T>,
    /// Triad of node p (columns `e_1, e_2, e_3`).
    triad_p: Matrix3<T>,
    /// Triad of node q.
    triad_q: Matrix3<T>,
}

impl<T: Real> Chord<T> {
    fn new(p: &Node<T>, q: &Node<T>) -> Self {
        let d = q.position - p.position;
        let length = d.norm();
        Chord { length, unit: d / length, triad_p: rotation_matrix(&p.euler), triad_q: rotation_matrix(&q.euler) }
    }

    /// The bending ratios `c_k = ebar_k / l^0`, k = 3..6, which do not depend on `l^0`.
    fn bending_ratios(&self) -> [T; 4] {
        let (e, p, q) = (&self.unit, &self.triad_p, &self.triad_q);
        [-e.dot(&p.column(2)), e.dot(&q.column(2)), e.dot(&p.column(1)), -e.dot(&q.column(1))]
    }

    /// The first-order deformations `ebar_1..ebar_6` of eq. (1).
    fn first_order(&self, l0: T) -> Vector6<T> {
        let (p, q) = (&self.triad_p, &self.triad_q);
        let torsion = (p.column(2).dot(&q.column(1)) - p.column(1).dot(&q.column(2))) * l0 * T::c(0.5);
        let c = self.bending_ratios();
        Vector6::new(self.length - l0, torsion, c[0] * l0, c[1] * l0, c[2] * l0, c[3] * l0)
    }
}

/// `S = 2 c3^2 + c3 c4 + 2 c4^2 + 2 c5^2 + c5 c6 + 2 c6^2`, the quadratic form of `eps_1` in eq. (1).
fn elongation_form<T: Real>(c3: T, c4: T, c5: T, c6: T) -> T {
    let two = T::c(2.0);
    two * c3 * c3 + c3 * c4 + two * c4 * c4 + two * c5 * c5 + c5 * c6 + two * c6 * c6
}

/// Initial length `l^0` from `eps_1 = 0` at the initial coordinates (section 3.1.1):
/// `eps_1 = l - l^0 + l^0 S / 30`, linear in `l^0`, so `l^0 = l / (1 - S / 30)`.
pub fn initial_length<T: Real>(p: &Node<T>, q: &Node<T>) -> T {
    let chord = Chord::new(p, q);
    let [c3, c4, c5, c6] = chord.bending_ratios();
    chord.length / (T::one() - elongation_form(c3, c4, c5, c6) / T::c(30.0))
}

/// Second-order deformations `eps = D(u)` of eq. (1) from the first-order ones `ebar`.
fn second_order<T: Real>(b: &Vector6<T>, l0: T) -> Vector6<T> {
    let six_l0 = l0 * T::c(6.0);
    Vector6::new(
        b[0] + l0 * elongation_form(b[2] / l0, b[3] / l0, b[4] / l0, b[5] / l0) / T::c(30.0),
        b[1] + (b[3] * b[4] - b[2] * b[5]) / l0,
        b[2] + b[1] * (b[4] + b[5]) / six_l0,
        b[3] - b[1] * (b[4] + b[5]) / six_l0,
        b[4] - b[1] * (b[2] + b[3]) / six_l0,
        b[5] + b[1] * (b[2] + b[3]) / six_l0,
    )
}

/// Jacobian `d eps / d ebar` of [`second_order`] (6 x 6).
fn second_order_jacobian<T: Real>(b: &Vector6<T>, l0: T) -> SMatrix<T, 6, 6> {
    let (thirty_l0, six_l0) = (l0 * T::c(30.0), l0 * T::c(6.0));
    let four = T::c(4.0);
    let mut g = SMatrix::<T, 6, 6>::identity();
    g[(0, 2)] = (four * b[2] + b[3]) / thirty_l0;
    g[(0, 3)] = (b[2] + four * b[3]) / thirty_l0;
    g[(0, 4)] = (four * b[4] + b[5]) / thirty_l0;
    g[(0, 5)] = (b[4] + four * b[5]) / thirty_l0;
    g[(1, 2)] = -b[5] / l0;
    g[(1, 3)] = b[4] / l0;
    g[(1, 4)] = b[3] / l0;
    g[(1, 5)] = -b[2] / l0;
    let bend_y = (b[4] + b[5]) / six_l0;
    let bend_z = (b[2] + b[3]) / six_l0;
    let twist = b[1] / six_l0;
    g[(2, 1)] = bend_y;
    g[(2, 4)] = twist;
    g[(2, 5)] = twist;
    g[(3, 1)] = -bend_y;
    g[(3, 4)] = -twist;
    g[(3, 5)] = -twist;
    g[(4, 1)] = -bend_z;
    g[(4, 2)] = -twist;
    g[(4, 3)] = -twist;
    g[(5, 1)] = bend_z;
    g[(5, 2)] = twist;
    g[(5, 3)] = twist;
    g
}

/// The deformations `eps_1..eps_6` of eq. (1) for nodes `p`, `q` and initial length `l0`.
pub fn deformations<T: Real>(p: &Node<T>, q: &Node<T>, l0: T) -> Vector6<T> {
    second_order(&Chord::new(p, q).first_order(l0), l0)
}

/// Hand-derived Jacobian `dD_i/du_j` of eq. (1) to the 14 element coordinates (6 x 14):
/// `d eps/du = (d eps/d ebar) (d ebar/du)` with `de^l/dx^q = (I - e^l e^lT)/l = -de^l/dx^p`
/// and `d(R(lambda) a)/d lambda` from [`rotated_vector_jacobian`].
pub fn deformation_jacobian<T: Real>(p: &Node<T>, q: &Node<T>, l0: T) -> SMatrix<T, 6, ELEMENT_COORDINATES> {
    let chord = Chord::new(p, q);
    let e = chord.unit;
    let projector = (Matrix3::identity() - e * e.transpose()) / chord.length;
    let (y, z) = (Vector3::y(), Vector3::z());
    let (e2p, e3p) = (chord.triad_p.column(1).into_owned(), chord.triad_p.column(2).into_owned());
    let (e2q, e3q) = (chord.triad_q.column(1).into_owned(), chord.triad_q.column(2).into_owned());
    let (jp2, jp3) = (rotated_vector_jacobian(&p.euler, &y), rotated_vector_jacobian(&p.euler, &z));
    let (jq2, jq3) = (rotated_vector_jacobian(&q.euler, &y), rotated_vector_jacobian(&q.euler, &z));

    let mut d = SMatrix::<T, 6, ELEMENT_COORDINATES>::zeros();
    d.fixed_view_mut::<1, 3>(0, 7).copy_from(&e.transpose());
    d.fixed_view_mut::<1, 3>(0, 0).copy_from(&(-e.transpose()));
    let mut set_chord_row = |row: usize, axis: &Vector3<T>, sign: T| {
        let dx = (projector * axis).transpose() * (l0 * sign);
        d.fixed_view_mut::<1, 3>(row, 7).copy_from(&dx);
        d.fixed_view_mut::<1, 3>(row, 0).copy_from(&(-dx));
    };
    set_chord_row(2, &e3p, -T::one());
    set_chord_row(3, &e3q, T::one());
    set_chord_row(4, &e2p, T::one());
    set_chord_row(5, &e2q, -T::one());

    let half_l0 = l0 * T::c(0.5);
    let et = e.transpose();
    let rows: [(usize, usize, RowVector4<T>); 6] = [
        (1, 3, (e2q.transpose() * jp3 - e3q.transpose() * jp2) * half_l0),
        (1, 10, (e3p.transpose() * jq2 - e2p.transpose() * jq3) * half_l0),
        (2, 3, et * jp3 * (-l0)),
        (3, 10, et * jq3 * l0),
        (4, 3, et * jp2 * l0),
        (5, 10, et * jq2 * (-l0)),
    ];
    for (row, col, value) in rows {
        d.fixed_view_mut::<1, 4>(row, col).copy_from(&value);
    }
    second_order_jacobian(&chord.first_order(l0), l0) * d
}

/// Directional derivative of [`initial_length`] along the rates `dp`, `dq` of the initial
/// coordinates of the two nodes (eq. 2 of section 3.1.2, from `eps_1 = 0`):
/// `dl^0 = dl / (1 - S/30) + l dS / (30 (1 - S/30)^2)`, `dS = sum_k (dS/dc_k) dc_k`,
/// `dc_k = +-(de . e_j + e . de_j)`, `de = (I - e e^T) d(x^q - x^p) / l`, `de_j = d(R a)/d lambda dlambda`.
pub fn initial_length_derivative<T: Real>(p: &Node<T>, q: &Node<T>, dp: &Node<T>, dq: &Node<T>) -> T {
    let chord = Chord::new(p, q);
    let rate = ChordRate::new(&chord, p, q, dp, dq);
    let [c3, c4, c5, c6] = chord.bending_ratios();
    let [d3, d4, d5, d6] = rate.bending_ratios(&chord);
    let four = T::c(4.0);
    let ds = (four * c3 + c4) * d3 + (c3 + four * c4) * d4 + (four * c5 + c6) * d5 + (c5 + four * c6) * d6;
    let shrink = T::one() - elongation_form(c3, c4, c5, c6) / T::c(30.0);
    rate.length / shrink + chord.length * ds / (T::c(30.0) * shrink * shrink)
}

/// First-order rates of the chord quantities along `(dp, dq)`.
struct ChordRate<T> {
    /// `dl = e . d(x^q - x^p)`.
    length: T,
    /// `de = (I - e e^T) d(x^q - x^p) / l`.
    unit: Vector3<T>,
    /// `d e_2^p, d e_3^p, d e_2^q, d e_3^q`.
    axes: [Vector3<T>; 4],
}

impl<T: Real> ChordRate<T> {
    fn new(chord: &Chord<T>, p: &Node<T>, q: &Node<T>, dp: &Node<T>, dq: &Node<T>) -> Self {
        let dd = dq.position - dp.position;
        let e = chord.unit;
        let length = e.dot(&dd);
        let unit = (dd - e * length) / chord.length;
        let turn =
            |node: &Node<T>, rate: &Node<T>, axis: Vector3<T>| rotated_vector_jacobian(&node.euler, &axis) * rate.euler;
        let (y, z) = (Vector3::y(), Vector3::z());
        ChordRate { length, unit, axes: [turn(p, dp, y), turn(p, dp, z), turn(q, dq, y), turn(q, dq, z)] }
    }

    /// Rates of the bending ratios `c_3..c_6`.
    fn bending_ratios(&self, chord: &Chord<T>) -> [T; 4] {
        let (e, de) = (&chord.unit, &self.unit);
        let (p, q) = (&chord.triad_p, &chord.triad_q);
        let [de2p, de3p, de2q, de3q] = &self.axes;
        [
            -(de.dot(&p.column(2)) + e.dot(de3p)),
            de.dot(&q.column(2)) + e.dot(de3q),
            de.dot(&p.column(1)) + e.dot(de2p),
            -(de.dot(&q.column(1)) + e.dot(de2q)),
        ]
    }
}

/// Directional derivative of [`deformation_jacobian`] along the coordinate rates `dp`, `dq` and
/// the initial-length rate `dl0` (the second derivatives of eq. (1) used in section 3.3.2):
/// with `J = G(ebar, l^0) Dbar(u, l^0)`, `dJ = dG Dbar + G dDbar`, where `G - I` is linear in
/// `ebar` over `l^0` (so `dG = (G(d ebar) - I) - (G - I) dl^0 / l^0`),
/// `d ebar = Dbar du + (d ebar/d l^0) dl^0`, and `dDbar` follows term by term from
/// `d(I - e e^T)/l = -(de e^T + e de^T)/l - (I - e e^T) dl / l^2` and `dJ(lambda, a) = J(dlambda, a)`
/// (`d(R a)/d lambda` is linear in `lambda`).
pub fn deformation_jacobian_derivative<T: Real>(
    p: &Node<T>,
    q: &Node<T>,
    l0: T,
    dp: &Node<T>,
    dq: &Node<T>,
    dl0: T,
) -> SMatrix<T, 6, ELEMENT_COORDINATES> {
    let chord = Chord::new(p, q);
    let rate = ChordRate::new(&chord, p, q, dp, dq);
    let (e, de, l) = (chord.unit, rate.unit, chord.length);
    let projector = (Matrix3::identity() - e * e.transpose()) / l;
    let d_projector = -(de * e.transpose() + e * de.transpose()) / l - projector * (rate.length / l);
    let (y, z) = (Vector3::y(), Vector3::z());
    let axes = [chord.triad_p.column(1), chord.triad_p.column(2), chord.triad_q.column(1), chord.triad_q.column(2)]
        .map(|c| c.into_owned());
    let [e2p, e3p, e2q, e3q] = axes;
    let [de2p, de3p, de2q, de3q] = rate.axes;
    let (jp2, jp3) = (rotated_vector_jacobian(&p.euler, &y), rotated_vector_jacobian(&p.euler, &z));
    let (jq2, jq3) = (rotated_vector_jacobian(&q.euler, &y), rotated_vector_jacobian(&q.euler, &z));
    let (djp2, djp3) = (rotated_vector_jacobian(&dp.euler, &y), rotated_vector_jacobian(&dp.euler, &z));
    let (djq2, djq3) = (rotated_vector_jacobian(&dq.euler, &y), rotated_vector_jacobian(&dq.euler, &z));

    // Dbar (as in deformation_jacobian) and its rate dDbar.
    let mut bar = SMatrix::<T, 6, ELEMENT_COORDINATES>::zeros();
    let mut d_bar = SMatrix::<T, 6, ELEMENT_COORDINATES>::zeros();
    let put = |m: &mut SMatrix<T, 6, ELEMENT_COORDINATES>, row: usize, col: usize, v: &[T]| {
        for (i, x) in v.iter().enumerate() {
            m[(row, col + i)] = *x;
        }
    };
    put(&mut bar, 0, 7, e.as_slice());
    put(&mut bar, 0, 0, (-e).as_slice());
    put(&mut d_bar, 0, 7, de.as_slice());
    put(&mut d_bar, 0, 0, (-de).as_slice());
    for (row, axis, d_axis, sign) in
        [(2, e3p, de3p, -T::one()), (3, e3q, de3q, T::one()), (4, e2p, de2p, T::one()), (5, e2q, de2q, -T::one())]
    {
        let value = projector * axis * (l0 * sign);
        let d_value = (projector * axis * dl0 + (d_projector * axis + projector * d_axis) * l0) * sign;
        put(&mut bar, row, 7, value.as_slice());
        put(&mut bar, row, 0, (-value).as_slice());
        put(&mut d_bar, row, 7, d_value.as_slice());
        put(&mut d_bar, row, 0, (-d_value).as_slice());
    }
    let half = T::c(0.5);
    let torsion_p = e2q.transpose() * jp3 - e3q.transpose() * jp2;
    let d_torsion_p = de2q.transpose() * jp3 + e2q.transpose() * djp3 - de3q.transpose() * jp2 - e3q.transpose() * djp2;
    let torsion_q = e3p.transpose() * jq2 - e2p.transpose() * jq3;
    let d_torsion_q = de3p.transpose() * jq2 + e3p.transpose() * djq2 - de2p.transpose() * jq3 - e2p.transpose() * djq3;
    let rows = [
        (1, 3, torsion_p * (l0 * half), (torsion_p * dl0 + d_torsion_p * l0) * half),
        (1, 10, torsion_q * (l0 * half), (torsion_q * dl0 + d_torsion_q * l0) * half),
        (
            2,
            3,
            e.transpose() * jp3 * (-l0),
            -((e.transpose() * jp3) * dl0 + (de.transpose() * jp3 + e.transpose() * djp3) * l0),
        ),
        (
            3,
            10,
            e.transpose() * jq3 * l0,
            (e.transpose() * jq3) * dl0 + (de.transpose() * jq3 + e.transpose() * djq3) * l0,
        ),
        (
            4,
            3,
            e.transpose() * jp2 * l0,
            (e.transpose() * jp2) * dl0 + (de.transpose() * jp2 + e.transpose() * djp2) * l0,
        ),
        (
            5,
            10,
            e.transpose() * jq2 * (-l0),
            -((e.transpose() * jq2) * dl0 + (de.transpose() * jq2 + e.transpose() * djq2) * l0),
        ),
    ];
    for (row, col, value, d_value) in rows {
        put(&mut bar, row, col, value.as_slice());
        put(&mut d_bar, row, col, d_value.as_slice());
    }

    let ebar = chord.first_order(l0);
    let mut coordinate_rates = SVector::<T, ELEMENT_COORDINATES>::zeros();
    coordinate_rates.fixed_rows_mut::<3>(0).copy_from(&dp.position);
    coordinate_rates.fixed_rows_mut::<4>(3).copy_from(&dp.euler);
    coordinate_rates.fixed_rows_mut::<3>(7).copy_from(&dq.position);
    coordinate_rates.fixed_rows_mut::<4>(10).copy_from(&dq.euler);
    // d ebar/d l^0 = [-1, ebar_2..6 / l^0].
    let mut d_ebar = bar * coordinate_rates;
    d_ebar[0] -= dl0;
    for k in 1..6 {
        d_ebar[k] += ebar[k] / l0 * dl0;
    }
    let identity = SMatrix::<T, 6, 6>::identity();
    let g = second_order_jacobian(&ebar, l0);
    let d_g = (second_order_jacobian(&d_ebar, l0) - identity) - (g - identity) * (dl0 / l0);
    d_g * bar + g * d_bar
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::euler::from_axis_angle;
    use approx::assert_relative_eq;
    use nalgebra::Vector4;
    use num_dual::Dual64;

    /// A deformed, pre-curved element in a general 3D pose.
    fn nodes() -> (Node<f64>, Node<f64>) {
        let p = Node { position: Vector3::new(0.1, -0.2, 0.3), euler: Vector4::new(0.9, 0.1, -0.3, 0.2).normalize() };
        let q = Node { position: Vector3::new(0.35, 0.05, 0.2), euler: Vector4::new(0.8, 0.3, -0.1, 0.35).normalize() };
        (p, q)
    }

    fn coordinates(p: &Node<f64>, q: &Node<f64>) -> [f64; 14] {
        let mut u = [0.0; 14];
        u[0..3].copy_from_slice(p.position.as_slice());
        u[3..7].copy_from_slice(p.euler.as_slice());
        u[7..10].copy_from_slice(q.position.as_slice());
        u[10..14].copy_from_slice(q.euler.as_slice());
        u
    }

    fn dual_nodes(u: &[f64; 14], seed: usize) -> (Node<Dual64>, Node<Dual64>) {
        let v = |i: usize| {
            if i == seed {
                Dual64::new(u[i], 1.0)
            } else {
                Dual64::from(u[i])
            }
        };
        let p = Node { position: Vector3::from_fn(|i, _| v(i)), euler: Vector4::from_fn(|i, _| v(3 + i)) };
        let q = Node { position: Vector3::from_fn(|i, _| v(7 + i)), euler: Vector4::from_fn(|i, _| v(10 + i)) };
        (p, q)
    }

    #[test]
    fn jacobian_matches_dual_numbers() {
        let (p, q) = nodes();
        let l0 = 0.9 * (q.position - p.position).norm();
        let jac = deformation_jacobian(&p, &q, l0);
        let u = coordinates(&p, &q);
        for seed in 0..14 {
            let (pd, qd) = dual_nodes(&u, seed);
            let eps = deformations(&pd, &qd, Dual64::from(l0));
            for row in 0..6 {
                assert_relative_eq!(jac[(row, seed)], eps[row].eps, epsilon = 1e-12, max_relative = 1e-10);
            }
        }
    }

    /// Nodes seeded along a direction `t` of all 14 coordinates.
    fn dual_nodes_along(u: &[f64; 14], t: &[f64; 14]) -> (Node<Dual64>, Node<Dual64>) {
        let v = |i: usize| Dual64::new(u[i], t[i]);
        let p = Node { position: Vector3::from_fn(|i, _| v(i)), euler: Vector4::from_fn(|i, _| v(3 + i)) };
        let q = Node { position: Vector3::from_fn(|i, _| v(7 + i)), euler: Vector4::from_fn(|i, _| v(10 + i)) };
        (p, q)
    }

    fn rates(t: &[f64; 14]) -> (Node<f64>, Node<f64>) {
        let dp = Node { position: Vector3::new(t[0], t[1], t[2]), euler: Vector4::new(t[3], t[4], t[5], t[6]) };
        let dq = Node { position: Vector3::new(t[7], t[8], t[9]), euler: Vector4::new(t[10], t[11], t[12], t[13]) };
        (dp, dq)
    }

    #[test]
    fn initial_length_and_jacobian_rates_match_dual_numbers() {
        let (p, q) = nodes();
        let u = coordinates(&p, &q);
        let t = [0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.3, -0.1, 0.6, 0.2, 0.25, -0.3, 0.1, 0.4];
        let (dp, dq) = rates(&t);
        let (pd, qd) = dual_nodes_along(&u, &t);
        let l0 = initial_length(&pd, &qd);
        let hand_dl0 = initial_length_derivative(&p, &q, &dp, &dq);
        assert_relative_eq!(hand_dl0, l0.eps, max_relative = 1e-12);
        // The Jacobian's rate with l^0 following the coordinates (section 3.3.2) ...
        let dual = deformation_jacobian(&pd, &qd, l0);
        let hand = deformation_jacobian_derivative(&p, &q, l0.re, &dp, &dq, hand_dl0);
        for (h, d) in hand.iter().zip(dual.iter()) {
            assert_relative_eq!(*h, d.eps, epsilon = 1e-12, max_relative = 1e-10);
        }
        // ... and with l^0 changed alone.
        let (p0, q0) = dual_nodes_along(&u, &[0.0; 14]);
        let dual = deformation_jacobian(&p0, &q0, Dual64::new(0.4, 1.0));
        let (zero_p, zero_q) = rates(&[0.0; 14]);
        let hand = deformation_jacobian_derivative(&p, &q, 0.4, &zero_p, &zero_q, 1.0);
        for (h, d) in hand.iter().zip(dual.iter()) {
            assert_relative_eq!(*h, d.eps, epsilon = 1e-12, max_relative = 1e-10);
        }
    }

    #[test]
    fn deformations_are_invariant_to_rigid_motion() {
        let (p, q) = nodes();
        let l0 = 0.95 * (q.position - p.position).norm();
        let turn = from_axis_angle(&Vector3::new(0.3, -0.4, 0.866).normalize(), 1.1);
        let r = rotation_matrix(&turn);
        let shift = Vector3::new(3.0, -1.0, 2.0);
        let moved = |n: &Node<f64>| Node {
            position: r * n.position + shift,
            euler: crate::geometry::euler::multiply(&turn, &n.euler),
        };
        assert_relative_eq!(deformations(&moved(&p), &moved(&q), l0), deformations(&p, &q, l0), epsilon = 1e-14);
    }

    #[test]
    fn initial_length_zeroes_the_elongation_and_matches_an_arc() {
        let (p, q) = nodes();
        let l0 = initial_length(&p, &q);
        assert_relative_eq!(deformations(&p, &q, l0)[0], 0.0, epsilon = 1e-15);
        // A circular arc element of radius R and angle beta: l^0 is the arc length R beta to third order.
        let (radius, beta) = (1.0_f64, 0.2_f64);
        let a = Node { position: Vector3::zeros(), euler: Vector4::new(1.0, 0.0, 0.0, 0.0) };
        let b = Node {
            position: Vector3::new(beta.sin(), 1.0 - beta.cos(), 0.0) * radius,
            euler: from_axis_angle(&Vector3::z(), beta),
        };
        let arc = initial_length(&a, &b);
        assert!(
            (arc - radius * beta).abs() < 0.01 * radius * beta.powi(5),
            "l0 = {arc}, arc length = {}",
            radius * beta
        );
    }

    #[test]
    fn bending_signs_match_the_stiffness_convention() {
        // Equal end rotations of opposite sense about e_2 (constant curvature) give eps_3 = eps_4.
        let phi = 1e-4;
        let a = Node { position: Vector3::zeros(), euler: from_axis_angle(&Vector3::y(), phi) };
        let b = Node { position: Vector3::x(), euler: from_axis_angle(&Vector3::y(), -phi) };
        let eps = deformations(&a, &b, 1.0);
        assert_relative_eq!(eps[2], eps[3], max_relative = 1e-6);
        assert_relative_eq!(eps[2], -phi, max_relative = 1e-6);
    }
}
