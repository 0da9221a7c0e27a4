//! Deformations of the two-node tube element, eq. (1), their Jacobian to the nodal coordinates,
//! and the initial length `l^0` (section 3.1).
//!
//! Element coordinates are ordered `u = [x^p, lambda^p, x^q, lambda^q]` (3 + 4 + 3 + 4 = 14).

use crate::geometry::euler::{rotated_vector_jacobian, rotation_matrix};
use crate::geometry::path::Node;
use crate::scalar::Real;
use nalgebra::{Matrix3, Matrix3x4, RowVector4, SMatrix, SVector, Vector3, Vector6};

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

    /// The triad axes `[e_2^p, e_3^p, e_2^q, e_3^q]`.
    fn axes(&self) -> [Vector3<T>; 4] {
        let (p, q) = (&self.triad_p, &self.triad_q);
        [p.column(1), p.column(2), q.column(1), q.column(2)].map(|c| c.into_owned())
    }

    /// The bending ratios `c_k = ebar_k / l^0`, k = 3..6 ([`BENDING_ROWS`]), which do not
    /// depend on `l^0`.
    fn bending_ratios(&self) -> [T; 4] {
        let axes = self.axes();
        BENDING_ROWS.map(|(axis, sign)| self.unit.dot(&axes[axis]) * T::c(sign))
    }

    /// The first-order deformations `ebar_1..ebar_6` of eq. (1).
    fn first_order(&self, l0: T) -> Vector6<T> {
        let (p, q) = (&self.triad_p, &self.triad_q);
        let torsion = torsion_ratio(p, q) * l0;
        let c = self.bending_ratios();
        Vector6::new(self.length - l0, torsion, c[0] * l0, c[1] * l0, c[2] * l0, c[3] * l0)
    }
}

/// `ebar_2 / l^0 = (e_3^p . e_2^q - e_2^p . e_3^q) / 2` of eq. (1) for the triads `p`, `q`
/// (columns `e_1, e_2, e_3`): the sine of their relative roll about `e_1^p`, zero for a pure bend.
pub fn torsion_ratio<T: Real>(p: &Matrix3<T>, q: &Matrix3<T>) -> T {
    (p.column(2).dot(&q.column(1)) - p.column(1).dot(&q.column(2))) * T::c(0.5)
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
/// `d eps/du = (d eps/d ebar) (d ebar/du)` ([`Kinematics::jacobian`]).
pub fn deformation_jacobian<T: Real>(p: &Node<T>, q: &Node<T>, l0: T) -> SMatrix<T, 6, ELEMENT_COORDINATES> {
    Kinematics::new(p, q, l0).jacobian()
}

/// `d(R e_2)/d lambda`, `d(R e_3)/d lambda` at node `p`, then at `q` ([`rotated_vector_jacobian`]).
fn turn_jacobians<T: Real>(p: &Node<T>, q: &Node<T>) -> [Matrix3x4<T>; 4] {
    let (y, z) = (Vector3::y(), Vector3::z());
    [
        rotated_vector_jacobian(&p.euler, &y),
        rotated_vector_jacobian(&p.euler, &z),
        rotated_vector_jacobian(&q.euler, &y),
        rotated_vector_jacobian(&q.euler, &z),
    ]
}

/// Directional derivative of [`initial_length`] along the rates `dp`, `dq` of the initial
/// coordinates of the two nodes (eq. 2 of section 3.1.2, from `eps_1 = 0`):
/// `dl^0 = dl / (1 - S/30) + l dS / (30 (1 - S/30)^2)`, `dS = sum_k (dS/dc_k) dc_k`,
/// `dc_k = +-(de . e_j + e . de_j)`, `de = (I - e e^T) d(x^q - x^p) / l`, `de_j = d(R a)/d lambda dlambda`.
pub fn initial_length_derivative<T: Real>(p: &Node<T>, q: &Node<T>, dp: &Node<T>, dq: &Node<T>) -> T {
    let chord = Chord::new(p, q);
    length_rate(&chord, &ChordRate::new(&chord, &turn_jacobians(p, q), dp, dq))
}

/// The gradient of [`initial_length`] (eq. 2) to the 14 coordinates of the two nodes
/// (`x^p`, `lambda^p`, `x^q`, `lambda^q`): [`initial_length_derivative`] along each unit
/// direction, the chord and the turns' Jacobians formed once (`l^0` reads the positions
/// through `x^q - x^p`: the rates along `x^p` are those along `x^q` negated).
pub fn initial_length_gradient(p: &Node<f64>, q: &Node<f64>) -> [f64; ELEMENT_COORDINATES] {
    let (chord, turns) = (Chord::new(p, q), turn_jacobians(p, q));
    let still = Node { position: Vector3::zeros(), euler: nalgebra::Vector4::zeros() };
    let mut gradient = [0.0; ELEMENT_COORDINATES];
    for (i, slot) in gradient.iter_mut().enumerate().skip(3) {
        let (mut dp, mut dq) = (still, still);
        let (node, c) = if i < 7 { (&mut dp, i) } else { (&mut dq, i - 7) };
        if c < 3 {
            node.position[c] = 1.0;
        } else {
            node.euler[c - 3] = 1.0;
        }
        *slot = length_rate(&chord, &ChordRate::new(&chord, &turns, &dp, &dq));
    }
    for c in 0..3 {
        gradient[c] = -gradient[7 + c];
    }
    gradient
}

/// The formula of [`initial_length_derivative`] from the chord and its rates.
fn length_rate<T: Real>(chord: &Chord<T>, rate: &ChordRate<T>) -> T {
    let [c3, c4, c5, c6] = chord.bending_ratios();
    let [d3, d4, d5, d6] = rate.bending_ratios(chord);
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
    /// From the chord, its nodes' [`turn_jacobians`] and the rates of the nodal coordinates.
    fn new(chord: &Chord<T>, turns: &[Matrix3x4<T>; 4], dp: &Node<T>, dq: &Node<T>) -> Self {
        let dd = dq.position - dp.position;
        let e = chord.unit;
        let length = e.dot(&dd);
        let unit = (dd - e * length) / chord.length;
        let [jp2, jp3, jq2, jq3] = turns;
        ChordRate { length, unit, axes: [jp2 * dp.euler, jp3 * dp.euler, jq2 * dq.euler, jq3 * dq.euler] }
    }

    /// Rates of the bending ratios `c_3..c_6`.
    fn bending_ratios(&self, chord: &Chord<T>) -> [T; 4] {
        let axes = chord.axes();
        BENDING_ROWS.map(|(axis, sign)| (self.unit.dot(&axes[axis]) + chord.unit.dot(&self.axes[axis])) * T::c(sign))
    }
}

/// The nonzero blocks of rows 1..6 of the first-order Jacobian `Dbar = d ebar / du` of eq. (1),
/// or of their rates, without their factor `l^0`: `bending`, the coefficients of `x^q - x^p` in
/// rows 2..6 (`sign (I - e e^T) e_j / l`, [`BENDING_ROWS`]), and `turn`, those of the Euler
/// parameters: the torsion row 1 on `lambda^p` and on `lambda^q`
/// (`(e_2^q . de_3^p - e_3^q . de_2^p) / 2` and its mirror), then rows 2..6 on their node's
/// (`sign e^l . de_j`). Row 0, `e^l` on `x^q - x^p`, has no `l^0` and is given apart.
struct FirstOrderBlocks<T> {
    bending: [Vector3<T>; 4],
    turn: [RowVector4<T>; 6],
}

/// The bending ratios `c_3..c_6 = sign e^l . e_j` of eq. (1) (rows 2..6 of `ebar`): the triad
/// axis `e_j` (an index into [`Chord::axes`] and into [`turn_jacobians`]) and the sign. The
/// axes of rows 2 and 4 are node p's, those of rows 3 and 5 node q's.
const BENDING_ROWS: [(usize, f64); 4] = [(1, -1.0), (3, 1.0), (0, 1.0), (2, -1.0)];

/// The Euler-parameter blocks of [`FirstOrderBlocks`]: the two torsion rows, then the bending
/// rows `sign bending(j)` of [`BENDING_ROWS`].
fn turn_rows<T: Real>(torsion: [RowVector4<T>; 2], bending: impl Fn(usize) -> RowVector4<T>) -> [RowVector4<T>; 6] {
    std::array::from_fn(|k| match k.checked_sub(2) {
        None => torsion[k],
        Some(b) => bending(BENDING_ROWS[b].0) * T::c(BENDING_ROWS[b].1),
    })
}

impl<T: Real> FirstOrderBlocks<T> {
    /// `a self + b other`, block by block (the product rule over `l^0`).
    fn combine(&self, a: T, other: &Self, b: T) -> Self {
        FirstOrderBlocks {
            bending: std::array::from_fn(|k| self.bending[k] * a + other.bending[k] * b),
            turn: std::array::from_fn(|k| self.turn[k] * a + other.turn[k] * b),
        }
    }

    /// The 6 x 14 matrix of these blocks scaled by `scale`, with row 0 `unit` on `x^q - x^p`.
    fn assemble(&self, unit: &Vector3<T>, scale: T) -> SMatrix<T, 6, ELEMENT_COORDINATES> {
        let mut d = SMatrix::<T, 6, ELEMENT_COORDINATES>::zeros();
        let mut set_chord = |row: usize, value: Vector3<T>| {
            d.fixed_view_mut::<1, 3>(row, 7).copy_from(&value.transpose());
            d.fixed_view_mut::<1, 3>(row, 0).copy_from(&(-value.transpose()));
        };
        set_chord(0, *unit);
        for (k, value) in self.bending.iter().enumerate() {
            set_chord(k + 2, value * scale);
        }
        for (k, (row, col)) in [(1, 3), (1, 10), (2, 3), (3, 10), (4, 3), (5, 10)].into_iter().enumerate() {
            d.fixed_view_mut::<1, 4>(row, col).copy_from(&(self.turn[k] * scale));
        }
        d
    }
}

/// The kinematics of eq. (1) at one configuration of an element, with the parts that every
/// direction of their rates shares (section 3.3.2): the chord, the turn Jacobians
/// `d(R e_j)/d lambda` of both nodes, the first-order Jacobian `Dbar = d ebar / du`, `ebar`
/// and `G = d eps / d ebar`, so that `D = G Dbar` and its rates along many directions cost one
/// setup ([`Kinematics::jacobian_rate`]).
pub struct Kinematics<T> {
    chord: Chord<T>,
    l0: T,
    turns: [Matrix3x4<T>; 4],
    /// `(I - e e^T) / l`.
    projector: Matrix3<T>,
    /// [`FirstOrderBlocks`] of `Dbar` (without `l^0`).
    blocks: FirstOrderBlocks<T>,
    /// `Dbar`.
    bar: SMatrix<T, 6, ELEMENT_COORDINATES>,
    ebar: Vector6<T>,
    /// `G = d eps / d ebar`.
    g: SMatrix<T, 6, 6>,
}

impl<T: Real> Kinematics<T> {
    /// At nodes `p`, `q` and initial length `l0`.
    pub fn new(p: &Node<T>, q: &Node<T>, l0: T) -> Self {
        let chord = Chord::new(p, q);
        let turns = turn_jacobians(p, q);
        let e = chord.unit;
        let projector = (Matrix3::identity() - e * e.transpose()) / chord.length;
        let axes = chord.axes();
        let [jp2, jp3, jq2, jq3] = &turns;
        let [e2p, e3p, e2q, e3q] = &axes;
        let half = T::c(0.5);
        let torsion = [
            (e2q.transpose() * jp3 - e3q.transpose() * jp2) * half,
            (e3p.transpose() * jq2 - e2p.transpose() * jq3) * half,
        ];
        let blocks = FirstOrderBlocks {
            bending: BENDING_ROWS.map(|(axis, sign)| projector * axes[axis] * T::c(sign)),
            turn: turn_rows(torsion, |axis| e.transpose() * turns[axis]),
        };
        let bar = blocks.assemble(&e, l0);
        let ebar = chord.first_order(l0);
        let g = second_order_jacobian(&ebar, l0);
        Kinematics { chord, l0, turns, projector, blocks, bar, ebar, g }
    }

    /// `D = dD_i/du_j` of eq. (1), 6 x 14.
    pub fn jacobian(&self) -> SMatrix<T, 6, ELEMENT_COORDINATES> {
        self.g * self.bar
    }

    /// The rate of `l^0` along `dp`, `dq` ([`initial_length_derivative`]; independent of `l0`).
    pub fn initial_length_rate(&self, dp: &Node<T>, dq: &Node<T>) -> T {
        length_rate(&self.chord, &ChordRate::new(&self.chord, &self.turns, dp, dq))
    }

    /// Directional derivative of [`Kinematics::jacobian`] along the coordinate rates `dp`, `dq`
    /// and the initial-length rate `dl0` (the second derivatives of eq. (1) used in section
    /// 3.3.2): with `J = G(ebar, l^0) Dbar(u, l^0)`, `dJ = dG Dbar + G dDbar`, where `G - I` is
    /// linear in `ebar` over `l^0` (so `dG = (G(d ebar) - I) - (G - I) dl^0 / l^0`),
    /// `d ebar = Dbar du + (d ebar/d l^0) dl^0`, and `dDbar` follows block by block from
    /// `d(I - e e^T)/l = -(de e^T + e de^T)/l - (I - e e^T) dl / l^2` and
    /// `dJ(lambda, a) = J(dlambda, a)` (`d(R a)/d lambda` is linear in `lambda`).
    pub fn jacobian_rate(&self, dp: &Node<T>, dq: &Node<T>, dl0: T) -> SMatrix<T, 6, ELEMENT_COORDINATES> {
        let (chord, l0) = (&self.chord, self.l0);
        let rate = ChordRate::new(chord, &self.turns, dp, dq);
        let (e, de, l) = (chord.unit, rate.unit, chord.length);
        let projector = &self.projector;
        let d_projector = -(de * e.transpose() + e * de.transpose()) / l - projector * (rate.length / l);
        let axes = chord.axes();
        let [jp2, jp3, jq2, jq3] = &self.turns;
        let [e2p, e3p, e2q, e3q] = &axes;
        let [de2p, de3p, de2q, de3q] = &rate.axes;
        // d(R a)/d lambda is linear in lambda: its rate is the same Jacobian at d lambda.
        let d_turns = turn_jacobians(dp, dq);
        let [djp2, djp3, djq2, djq3] = &d_turns;
        let half = T::c(0.5);
        let torsion = [
            (de2q.transpose() * jp3 + e2q.transpose() * djp3 - de3q.transpose() * jp2 - e3q.transpose() * djp2) * half,
            (de3p.transpose() * jq2 + e3p.transpose() * djq2 - de2p.transpose() * jq3 - e2p.transpose() * djq3) * half,
        ];
        let rates = FirstOrderBlocks {
            bending: BENDING_ROWS
                .map(|(axis, sign)| (d_projector * axes[axis] + projector * rate.axes[axis]) * T::c(sign)),
            turn: turn_rows(torsion, |axis| de.transpose() * self.turns[axis] + e.transpose() * d_turns[axis]),
        };
        let d_bar = self.blocks.combine(dl0, &rates, l0).assemble(&de, T::one());

        let mut coordinate_rates = SVector::<T, ELEMENT_COORDINATES>::zeros();
        coordinate_rates.fixed_rows_mut::<3>(0).copy_from(&dp.position);
        coordinate_rates.fixed_rows_mut::<4>(3).copy_from(&dp.euler);
        coordinate_rates.fixed_rows_mut::<3>(7).copy_from(&dq.position);
        coordinate_rates.fixed_rows_mut::<4>(10).copy_from(&dq.euler);
        // d ebar/d l^0 = [-1, ebar_2..6 / l^0].
        let mut d_ebar = self.bar * coordinate_rates;
        d_ebar[0] -= dl0;
        for k in 1..6 {
            d_ebar[k] += self.ebar[k] / l0 * dl0;
        }
        let identity = SMatrix::<T, 6, 6>::identity();
        let d_g = (second_order_jacobian(&d_ebar, l0) - identity) - (self.g - identity) * (dl0 / l0);
        d_g * self.bar + self.g * d_bar
    }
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
        // The gradient to the 14 coordinates along the same rates.
        let gradient: f64 = initial_length_gradient(&p, &q).iter().zip(&t).map(|(g, r)| g * r).sum();
        assert_relative_eq!(gradient, l0.eps, max_relative = 1e-12);
        // The Jacobian's rate with l^0 following the coordinates (section 3.3.2) ...
        let dual = deformation_jacobian(&pd, &qd, l0);
        let kinematics = Kinematics::new(&p, &q, l0.re);
        assert_relative_eq!(kinematics.initial_length_rate(&dp, &dq), hand_dl0, max_relative = 1e-14);
        let hand = kinematics.jacobian_rate(&dp, &dq, hand_dl0);
        for (h, d) in hand.iter().zip(dual.iter()) {
            assert_relative_eq!(*h, d.eps, epsilon = 1e-12, max_relative = 1e-10);
        }
        // ... and with l^0 changed alone.
        let (p0, q0) = dual_nodes_along(&u, &[0.0; 14]);
        let dual = deformation_jacobian(&p0, &q0, Dual64::new(0.4, 1.0));
        let (zero_p, zero_q) = rates(&[0.0; 14]);
        let hand = Kinematics::new(&p, &q, 0.4).jacobian_rate(&zero_p, &zero_q, 1.0);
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
