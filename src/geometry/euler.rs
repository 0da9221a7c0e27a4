//! Euler parameters (unit quaternions) `lambda = [lambda_0, lambda_1, lambda_2, lambda_3]` that
//! orient a node's triad `e_1, e_2, e_3` (section 3.1.1).

use crate::scalar::Real;
use nalgebra::{Matrix3, Matrix3x4, Vector3, Vector4};

/// Rotation matrix `R(lambda) = (l0^2 - lv.lv) I + 2 lv lv^T + 2 l0 [lv]x`, whose columns are the
/// node triad `e_1, e_2, e_3`.
pub fn rotation_matrix<T: Real>(l: &Vector4<T>) -> Matrix3<T> {
    let (l0, lv) = (l[0], Vector3::new(l[1], l[2], l[3]));
    let two = T::c(2.0);
    Matrix3::identity() * (l0 * l0 - lv.dot(&lv)) + lv * lv.transpose() * two + lv.cross_matrix() * (two * l0)
}

/// The tangent `e_1 = R(lambda) [1, 0, 0]^T`, the first column of [`rotation_matrix`]:
/// `(l0^2 + l1^2 - l2^2 - l3^2, 2 (l1 l2 + l0 l3), 2 (l1 l3 - l0 l2))`.
pub fn tangent<T: Real>(l: &Vector4<T>) -> Vector3<T> {
    let two = T::c(2.0);
    Vector3::new(
        l[0] * l[0] + l[1] * l[1] - l[2] * l[2] - l[3] * l[3],
        (l[1] * l[2] + l[0] * l[3]) * two,
        (l[1] * l[3] - l[0] * l[2]) * two,
    )
}

/// Derivative of a rotated body vector to the Euler parameters: `d(R(lambda) a)/d lambda`
/// (3 x 4), with `d/d l0 = 2 (l0 a + lv x a)` and
/// `d/d lv = 2 ((lv.a) I + lv a^T - a lv^T - l0 [a]x)`.
pub fn rotated_vector_jacobian<T: Real>(l: &Vector4<T>, a: &Vector3<T>) -> Matrix3x4<T> {
    let (l0, lv) = (l[0], Vector3::new(l[1], l[2], l[3]));
    let two = T::c(2.0);
    let d0 = (a * l0 + lv.cross(a)) * two;
    let dv = (Matrix3::identity() * lv.dot(a) + lv * a.transpose() - a * lv.transpose() - a.cross_matrix() * l0) * two;
    let mut j = Matrix3x4::zeros();
    j.set_column(0, &d0);
    j.fixed_view_mut::<3, 3>(0, 1).copy_from(&dv);
    j
}

/// Hamilton product `p * q` of two quaternions (rotation `q` applied first, in the body frame of `p`).
pub fn multiply<T: Real>(p: &Vector4<T>, q: &Vector4<T>) -> Vector4<T> {
    let (p0, pv) = (p[0], Vector3::new(p[1], p[2], p[3]));
    let (q0, qv) = (q[0], Vector3::new(q[1], q[2], q[3]));
    let v = qv * p0 + pv * q0 + pv.cross(&qv);
    Vector4::new(p0 * q0 - pv.dot(&qv), v[0], v[1], v[2])
}

/// The conjugate `(l0, -lv)`: the inverse rotation of unit Euler parameters.
pub fn conjugate<T: Real>(l: &Vector4<T>) -> Vector4<T> {
    Vector4::new(l[0], -l[1], -l[2], -l[3])
}

/// The swing of the rotation `q` about the unit `axis`: `q = swing * twist`, `twist` a rotation
/// about `axis` and `swing` one about an axis across it (the swing-twist decomposition, with
/// `twist = (q_0, (q_v . axis) axis) / |(q_0, q_v . axis)|`). Both `q` and its swing turn `axis`
/// alike; a half turn about an axis across `axis` is all swing.
pub fn swing<T: Real>(q: &Vector4<T>, axis: &Vector3<T>) -> Vector4<T> {
    let along = q[1] * axis[0] + q[2] * axis[1] + q[3] * axis[2];
    let norm = (q[0] * q[0] + along * along).sqrt();
    if norm.re() == 0.0 {
        return *q;
    }
    let twist = Vector4::new(q[0], axis[0] * along, axis[1] * along, axis[2] * along) / norm;
    multiply(q, &conjugate(&twist))
}

/// Euler parameters of a rotation by `angle` (rad) about the unit `axis`.
pub fn from_axis_angle<T: Real>(axis: &Vector3<T>, angle: T) -> Vector4<T> {
    let half = angle * T::c(0.5);
    let s = half.sin();
    Vector4::new(half.cos(), axis[0] * s, axis[1] * s, axis[2] * s)
}

/// Below this squared angle (rad^2) the rotation-vector formulas use their Taylor series in
/// `theta^2`, which stay smooth (and dual numbers finite) through `r = 0`; the first dropped
/// term is below `theta^6 / 6e5`, under rounding there.
const SERIES_BELOW: f64 = 1e-4;

/// `(cos(theta/2), sin(theta/2) / theta)` of `theta^2 = r.r`, by series near 0.
fn half_angle_factors<T: Real>(theta2: T) -> (T, T) {
    if theta2.re() < SERIES_BELOW {
        let c = T::one() - theta2 / T::c(8.0) + theta2 * theta2 / T::c(384.0);
        let s = T::c(0.5) - theta2 / T::c(48.0) + theta2 * theta2 / T::c(3840.0);
        (c, s)
    } else {
        let theta = theta2.sqrt();
        let half = theta * T::c(0.5);
        (half.cos(), half.sin() / theta)
    }
}

/// Euler parameters of the rotation `exp([r]x)` by the rotation vector `r` (angle `|r|` about
/// `r / |r|`): `q = (cos(|r|/2), sin(|r|/2) r / |r|)`.
pub fn from_rotation_vector<T: Real>(r: &Vector3<T>) -> Vector4<T> {
    let (c, s) = half_angle_factors(r.dot(r));
    Vector4::new(c, r[0] * s, r[1] * s, r[2] * s)
}

/// The angle (rad, in `[0, pi]`) of the rotation between two triads, `R(q) = R(p) R_rel`:
/// with `w = conj(p) * q`, `2 atan2(|w_v|, |w_0|)`. Zero for equal triads (where the angle,
/// like a norm, has no derivative; its rate is taken as 0 there).
pub fn turn_angle<T: Real>(p: &Vector4<T>, q: &Vector4<T>) -> T {
    let w = multiply(&conjugate(p), q);
    let v2 = w[1] * w[1] + w[2] * w[2] + w[3] * w[3];
    if v2.re() <= f64::MIN_POSITIVE {
        return T::zero();
    }
    v2.sqrt().atan2(w[0].abs()) * T::c(2.0)
}

/// Euler parameters of a proper rotation matrix (Shepperd's method: the branch on the largest
/// of `trace, R_11, R_22, R_33` keeps it well conditioned and smooth in `R`).
pub fn from_rotation_matrix<T: Real>(r: &Matrix3<T>) -> Vector4<T> {
    let (one, quarter) = (T::one(), T::c(0.25));
    let trace = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    let diag = [r[(0, 0)].re(), r[(1, 1)].re(), r[(2, 2)].re()];
    let (imax, dmax) = diag.iter().enumerate().fold((0, f64::MIN), |acc, (i, &d)| if d > acc.1 { (i, d) } else { acc });
    if trace.re() >= dmax {
        let l0 = (one + trace).sqrt() * T::c(0.5);
        let f = quarter / l0;
        Vector4::new(l0, (r[(2, 1)] - r[(1, 2)]) * f, (r[(0, 2)] - r[(2, 0)]) * f, (r[(1, 0)] - r[(0, 1)]) * f)
    } else {
        let (i, j, k) = (imax, (imax + 1) % 3, (imax + 2) % 3);
        let li = (one + r[(i, i)] * T::c(2.0) - trace).sqrt() * T::c(0.5);
        let f = quarter / li;
        let mut l = Vector4::zeros();
        l[0] = (r[(k, j)] - r[(j, k)]) * f;
        l[1 + i] = li;
        l[1 + j] = (r[(j, i)] + r[(i, j)]) * f;
        l[1 + k] = (r[(k, i)] + r[(i, k)]) * f;
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use num_dual::Dual64;

    fn sample() -> Vector4<f64> {
        Vector4::new(0.3, -0.5, 0.7, 0.2).normalize()
    }

    #[test]
    fn rotation_matrix_is_orthonormal_and_proper() {
        let r = rotation_matrix(&sample());
        assert_relative_eq!(r.transpose() * r, Matrix3::identity(), epsilon = 1e-14);
        assert_relative_eq!(r.determinant(), 1.0, epsilon = 1e-14);
    }

    #[test]
    fn matrix_round_trip_covers_every_shepperd_branch() {
        for l in [
            sample(),
            Vector4::new(0.05, 0.9, 0.1, -0.2),
            Vector4::new(0.05, 0.1, -0.9, 0.2),
            Vector4::new(0.05, 0.2, 0.1, 0.95),
        ] {
            let l = l.normalize();
            let back = from_rotation_matrix(&rotation_matrix(&l));
            let sign = back.dot(&l).signum();
            assert_relative_eq!(back * sign, l, epsilon = 1e-13);
        }
    }

    #[test]
    fn product_composes_rotations() {
        let (p, q) = (sample(), from_axis_angle(&Vector3::new(0.0, 0.6, 0.8), 0.7));
        assert_relative_eq!(
            rotation_matrix(&multiply(&p, &q)),
            rotation_matrix(&p) * rotation_matrix(&q),
            epsilon = 1e-14
        );
    }

    #[test]
    fn turn_angle_is_the_relative_rotation_angle_either_sign_of_the_parameters() {
        let p = sample();
        for angle in [0.0, 0.2, 3.0] {
            let q = multiply(&p, &from_axis_angle(&Vector3::new(0.6, 0.0, 0.8), angle));
            assert_relative_eq!(turn_angle(&p, &q), angle, epsilon = 1e-14);
            assert_relative_eq!(turn_angle(&p, &(-q)), angle, epsilon = 1e-14);
        }
    }

    #[test]
    fn rotation_vector_turns_by_its_length_about_itself() {
        let axis = Vector3::new(0.2, -0.6, 0.4).normalize();
        for angle in [0.0, 1e-5, 0.3, 2.5] {
            let q = from_rotation_vector(&(axis * angle));
            assert_relative_eq!(q, from_axis_angle(&axis, angle), epsilon = 1e-15);
        }
    }

    #[test]
    fn rotated_vector_jacobian_matches_dual_numbers() {
        let (l, a) = (sample(), Vector3::new(0.4, -1.2, 0.9));
        let j = rotated_vector_jacobian(&l, &a);
        for c in 0..4 {
            let ld: Vector4<Dual64> =
                Vector4::from_fn(|i, _| if i == c { Dual64::new(l[i], 1.0) } else { Dual64::from(l[i]) });
            let ad = a.map(Dual64::from);
            let rd = rotation_matrix(&ld) * ad;
            for r in 0..3 {
                assert_relative_eq!(j[(r, c)], rd[r].eps, epsilon = 1e-13);
                assert_relative_eq!(rd[r].re(), (rotation_matrix(&l) * a)[r], epsilon = 1e-14);
            }
        }
    }
}
