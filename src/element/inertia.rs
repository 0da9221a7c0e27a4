//! Inertia of tube and fluid, eqs. (6)-(10): the element mass matrix with the lumped polar
//! inertia and the Coriolis (gyroscopic) matrix of the flow.

use crate::geometry::euler::rotated_vector_jacobian;
use crate::geometry::path::Node;
use crate::scalar::Real;
use nalgebra::{Matrix4, RowVector4, SMatrix, Vector3, Vector4};

type Matrix14<T> = SMatrix<T, 14, 14>;
type Matrix12x14<T> = SMatrix<T, 12, 14>;

/// `Phi = int_0^1 N^T N dxi` of eq. (9) per 3 x 3 block, for the cubic Hermite shape functions
/// `N1 = 1 - 3xi^2 + 2xi^3`, `N2 = xi - 2xi^2 + xi^3`, `N3 = 3xi^2 - 2xi^3`, `N4 = xi^3 - xi^2`.
pub const PHI: [[f64; 4]; 4] = [
    [156.0 / 420.0, 22.0 / 420.0, 54.0 / 420.0, -13.0 / 420.0],
    [22.0 / 420.0, 4.0 / 420.0, 13.0 / 420.0, -3.0 / 420.0],
    [54.0 / 420.0, 13.0 / 420.0, 156.0 / 420.0, -22.0 / 420.0],
    [-13.0 / 420.0, -3.0 / 420.0, -22.0 / 420.0, 4.0 / 420.0],
];

/// `Phi' = int_0^1 N^T N' dxi` of eq. (9) per 3 x 3 block (row `i`, column `j`: `int N_i N_j'`).
pub const PHI_PRIME: [[f64; 4]; 4] = [
    [-30.0 / 60.0, 6.0 / 60.0, 30.0 / 60.0, -6.0 / 60.0],
    [-6.0 / 60.0, 0.0, 6.0 / 60.0, -1.0 / 60.0],
    [-30.0 / 60.0, -6.0 / 60.0, 30.0 / 60.0, 6.0 / 60.0],
    [6.0 / 60.0, 1.0 / 60.0, -6.0 / 60.0, 0.0],
];

/// `d mu / d u` (12 x 14) for `mu = [x^p, l^0 e_1^p, x^q, l^0 e_1^q]` of eq. (9).
pub fn interpolation_jacobian<T: Real>(p: &Node<T>, q: &Node<T>, l0: T) -> Matrix12x14<T> {
    let mut d = Matrix12x14::zeros();
    for (block, node) in [p, q].into_iter().enumerate() {
        let (row, col) = (6 * block, 7 * block);
        d.fixed_view_mut::<3, 3>(row, col).fill_with_identity();
        let tangent = rotated_vector_jacobian(&node.euler, &Vector3::x()) * l0;
        d.fixed_view_mut::<3, 4>(row + 3, col + 3).copy_from(&tangent);
    }
    d
}

/// The coordinate columns `(first, count)` that each 3-row block of `d mu/d u` depends on:
/// `x^p`, `lambda^p`, `x^q`, `lambda^q`.
const BLOCK_COLUMNS: [(usize, usize); 4] = [(0, 3), (3, 4), (7, 3), (10, 4)];

/// `D1^T (Phi_k (x) I_3) D2` for `N` block patterns `Phi_k` (4 x 4) at once, `D1`, `D2` shaped
/// like `d mu/d u` (or its rate), using that block `a` is non-zero only in the columns
/// `BLOCK_COLUMNS[a]`: each block product `D1_a^T D2_b` is formed once for all patterns.
fn block_bilinear_forms<T: Real, const N: usize>(
    d1: &Matrix12x14<T>,
    d2: &Matrix12x14<T>,
    phis: [&[[f64; 4]; 4]; N],
) -> [Matrix14<T>; N] {
    let mut outs = [Matrix14::zeros(); N];
    for a in 0..4 {
        for b in 0..4 {
            let values = phis.map(|phi| phi[a][b]);
            if values.iter().any(|&v| v != 0.0) {
                // Position blocks (even a) have 3 columns, Euler-parameter blocks 4.
                match (a % 2, b % 2) {
                    (0, 0) => add_block::<T, 3, 3, N>(&mut outs, d1, d2, a, b, values),
                    (0, _) => add_block::<T, 3, 4, N>(&mut outs, d1, d2, a, b, values),
                    (_, 0) => add_block::<T, 4, 3, N>(&mut outs, d1, d2, a, b, values),
                    _ => add_block::<T, 4, 4, N>(&mut outs, d1, d2, a, b, values),
                }
            }
        }
    }
    outs
}

/// `outs[k][a, b] += values[k] D1_a^T D2_b` for the blocks `a` (`WA` columns) and `b` (`WB`).
fn add_block<T: Real, const WA: usize, const WB: usize, const N: usize>(
    outs: &mut [Matrix14<T>; N],
    d1: &Matrix12x14<T>,
    d2: &Matrix12x14<T>,
    a: usize,
    b: usize,
    values: [f64; N],
) {
    let (ca, cb) = (BLOCK_COLUMNS[a].0, BLOCK_COLUMNS[b].0);
    let product = d1.fixed_view::<3, WA>(3 * a, ca).tr_mul(&d2.fixed_view::<3, WB>(3 * b, cb));
    for (out, value) in outs.iter_mut().zip(values) {
        if value != 0.0 {
            let mut block = out.fixed_view_mut::<WA, WB>(ca, cb);
            block += product * T::c(value);
        }
    }
}

/// `D1^T (Phi (x) I_3) D2` for one block pattern.
fn block_bilinear_form<T: Real>(d1: &Matrix12x14<T>, d2: &Matrix12x14<T>, phi: &[[f64; 4]; 4]) -> Matrix14<T> {
    let [out] = block_bilinear_forms(d1, d2, [phi]);
    out
}

/// `D^T (Phi (x) I_3) D`.
fn block_quadratic_form<T: Real>(d: &Matrix12x14<T>, phi: &[[f64; 4]; 4]) -> Matrix14<T> {
    block_bilinear_form(d, d, phi)
}

/// Rate of `d mu/d u` along the Euler-parameter rates of `dp`, `dq` and `dl0`: the tangent blocks
/// `l^0 d(R x)/d lambda` are linear in `lambda`, so their rate is
/// `dl^0 d(R x)/d lambda + l^0 d(R x)/d lambda |_(d lambda)`; the identity blocks are constant.
pub fn interpolation_jacobian_derivative<T: Real>(
    p: &Node<T>,
    q: &Node<T>,
    l0: T,
    dp: &Node<T>,
    dq: &Node<T>,
    dl0: T,
) -> Matrix12x14<T> {
    let mut d = Matrix12x14::zeros();
    for (block, (node, rate)) in [(p, dp), (q, dq)].into_iter().enumerate() {
        let x = Vector3::x();
        let tangent = rotated_vector_jacobian(&node.euler, &x) * dl0 + rotated_vector_jacobian(&rate.euler, &x) * l0;
        d.fixed_view_mut::<3, 4>(6 * block + 3, 7 * block + 3).copy_from(&tangent);
    }
    d
}

/// `L` of eq. (10) (2 x 14): `omega_1 = 2 L lambda_dot` picks the angular velocity about `e_1`
/// at each node, row `{-l1, l0, l3, -l2}` in the node's Euler-parameter columns.
pub fn polar_selector<T: Real>(p: &Node<T>, q: &Node<T>) -> SMatrix<T, 2, 14> {
    let mut l = SMatrix::<T, 2, 14>::zeros();
    for (row, node) in [p, q].into_iter().enumerate() {
        let e = &node.euler;
        let values = [-e[1], e[0], e[3], -e[2]];
        for (i, v) in values.into_iter().enumerate() {
            l[(row, 7 * row + 3 + i)] = v;
        }
    }
    l
}

/// The element mass matrix of eq. (6), `(rho A + rho~ A~) l^0 D^T Phi D + 2 rho I_p l^0 L^T L`,
/// and the Coriolis matrix of the flow per unit mass flow from the third term of eqs. (7)-(8),
/// `G = 2 D^T Phi' D` (so that `f = -Q G u_dot` with the mass flow `Q = rho~ A~ v`, kg/s), from
/// `D = d mu/d u` ([`interpolation_jacobian`]) and `L` ([`polar_selector`]), sharing the block
/// products of `D`; `mass_per_length = rho A + rho~ A~` (kg/m), `polar_inertia_per_length = rho I_p`
/// (kg m). Returns `(M, G)`.
pub fn inertia_matrices<T: Real>(
    interpolation: &Matrix12x14<T>,
    polar: &SMatrix<T, 2, 14>,
    l0: T,
    mass_per_length: T,
    polar_inertia_per_length: T,
) -> (Matrix14<T>, Matrix14<T>) {
    let [translational, coriolis] = block_bilinear_forms(interpolation, interpolation, [&PHI, &PHI_PRIME]);
    let mass = translational * (mass_per_length * l0)
        + polar.transpose() * polar * (polar_inertia_per_length * l0 * T::c(2.0));
    (mass, coriolis * T::c(2.0))
}

/// The kinematic inputs of the inertia rates along one direction: `l^0`, `d mu/d u` and `L`
/// (eqs. 9-10), and their rates; shared by [`mass_matrix_derivative`] and
/// [`coriolis_matrix_per_flow_derivative`].
pub struct InertiaKinematics<T> {
    l0: T,
    dl0: T,
    interpolation: Matrix12x14<T>,
    d_interpolation: Matrix12x14<T>,
    polar: SMatrix<T, 2, 14>,
    d_polar: SMatrix<T, 2, 14>,
}

impl<T: Real> InertiaKinematics<T> {
    /// At nodes `p`, `q` with coordinate rates `dp`, `dq`, initial length `l0` with rate `dl0`;
    /// `dL = L(d lambda)` since `L` is linear in `lambda`.
    pub fn new(p: &Node<T>, q: &Node<T>, l0: T, dp: &Node<T>, dq: &Node<T>, dl0: T) -> Self {
        InertiaKinematics {
            l0,
            dl0,
            interpolation: interpolation_jacobian(p, q, l0),
            d_interpolation: interpolation_jacobian_derivative(p, q, l0, dp, dq, dl0),
            polar: polar_selector(p, q),
            d_polar: polar_selector(dp, dq),
        }
    }
}

/// Rate of the mass matrix of eq. (6) (section 3.2.2) along `k` and the rates
/// `d_mass_per_length`, `d_polar_inertia_per_length` of the section: the product rule over
/// `m l^0 D^T Phi D + 2 rho I_p l^0 L^T L`.
pub fn mass_matrix_derivative<T: Real>(
    k: &InertiaKinematics<T>,
    mass_per_length: T,
    polar_inertia_per_length: T,
    d_mass_per_length: T,
    d_polar_inertia_per_length: T,
) -> Matrix14<T> {
    let (d, dd, l, dl) = (&k.interpolation, &k.d_interpolation, &k.polar, &k.d_polar);
    let translational = block_quadratic_form(d, &PHI);
    let d_translational = block_bilinear_form(dd, d, &PHI) + block_bilinear_form(d, dd, &PHI);
    let polar = l.transpose() * l;
    let d_polar = dl.transpose() * l + l.transpose() * dl;
    let two = T::c(2.0);
    translational * (d_mass_per_length * k.l0 + mass_per_length * k.dl0)
        + d_translational * (mass_per_length * k.l0)
        + polar * ((d_polar_inertia_per_length * k.l0 + polar_inertia_per_length * k.dl0) * two)
        + d_polar * (polar_inertia_per_length * k.l0 * two)
}

/// Rate of the Coriolis matrix of [`inertia_matrices`] along `k`: `2 (dD^T Phi' D + D^T Phi' dD)`.
pub fn coriolis_matrix_per_flow_derivative<T: Real>(k: &InertiaKinematics<T>) -> Matrix14<T> {
    let (d, dd) = (&k.interpolation, &k.d_interpolation);
    (block_bilinear_form(dd, d, &PHI_PRIME) + block_bilinear_form(d, dd, &PHI_PRIME)) * T::c(2.0)
}

/// The gradient of `<W_M, M> + <W_G, G>` ([`inertia_matrices`]) for fixed weights: to the Euler
/// parameters of both nodes, `l^0`, `m = rho A + rho~ A~` and `j = rho I_p` ([`InertiaPullback`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InertiaGradient {
    /// To `lambda^p` and `lambda^q`.
    pub euler: [Vector4<f64>; 2],
    /// To `l^0`.
    pub initial_length: f64,
    /// To the mass per length `m`.
    pub mass_per_length: f64,
    /// To the polar inertia per length `j`.
    pub polar_inertia_per_length: f64,
}

/// The reverse form of [`mass_matrix_derivative`] and [`coriolis_matrix_per_flow_derivative`]
/// for weights of low rank: the gradient of `f = sum <A, M B> + sum <A', G B'>` over pairs of
/// `(re, im)` column pairs (`<W, X>` with `W = A B^T`), with
/// `M = m l^0 D^T P D + 2 j l^0 L^T L`, `G = 2 D^T P' D`, `P = Phi (x) I_3`, `P' = Phi' (x) I_3`.
/// Only the tangent blocks `l^0 d(R e_1)/d lambda` of `D` depend on `lambda` and `l^0` (eq. 9,
/// linear in `lambda`), and `L` is linear in `lambda` (eq. 10), so along node `b`'s tangent block
/// `df/dD_b = m l^0 ((P D A)_b B_b^T + (P D B)_b A_b^T) + 2 ((P' D B)_b A_b^T + (P'^T D A)_b B_b^T)`
/// (rows of the block, Euler-parameter columns of node `b`), `df/dL_b = 2 j l^0 L_b (A_b B_b^T +
/// B_b A_b^T)` and `df/dm = l^0 <D A, P D B>`: no 14 x 14 weight is formed. The products of `D`
/// are formed once per element, those of a right field `B` once per element ([`RightField`]),
/// and serve every output's pairs.
pub struct InertiaPullback {
    l0: f64,
    mass_per_length: f64,
    polar_inertia_per_length: f64,
    /// `P D`, `P' D`, `P'^T D`.
    products: [Matrix12x14<f64>; 3],
    /// `L`.
    polar: SMatrix<f64, 2, 14>,
    /// `d(R e_1)/d lambda` at each node.
    tangents: [SMatrix<f64, 3, 4>; 2],
    /// `d(R e_1)/d lambda` at the unit `lambda = e_c`, `c = 0..4`: its rate along `d lambda_c`.
    units: [SMatrix<f64, 3, 4>; 4],
}

/// An element's nodal field `B` as `(re, im)` columns (both nodes' 7 coordinates).
pub type Pair14 = SMatrix<f64, 14, 2>;

/// A right field `B` of [`InertiaPullback`] with the products every output's pairs on it share:
/// `P D B` and, at each node's tangent rows, `P' D B`.
pub struct RightField {
    field: Pair14,
    /// `P D B`.
    pattern: SMatrix<f64, 12, 2>,
    /// `(P' D B)` at the rows of each node's tangent block.
    coriolis: [SMatrix<f64, 3, 2>; 2],
}

/// `(Phi (x) I_3) D` for a block pattern `phi` and `D` shaped like `d mu/d u`: block `a` of
/// the product is `sum_b Phi[a][b] D_b`, each block `D_b` non-zero only in the columns
/// `BLOCK_COLUMNS[b]`.
fn pattern_times(phi: &[[f64; 4]; 4], d: &Matrix12x14<f64>) -> Matrix12x14<f64> {
    // Column-major slices (12 rows per column).
    let (mut out, d_values) = (Matrix12x14::zeros(), d.as_slice());
    let out_values = out.as_mut_slice();
    for (a, row) in phi.iter().enumerate() {
        for (b, &(first, count)) in BLOCK_COLUMNS.iter().enumerate() {
            if row[b] == 0.0 {
                continue;
            }
            for c in first..first + count {
                for r in 0..3 {
                    out_values[12 * c + 3 * a + r] += row[b] * d_values[12 * c + 3 * b + r];
                }
            }
        }
    }
    out
}

/// The rows of node `b`'s tangent block in `d mu/d u` and the columns of its Euler parameters.
fn tangent_block(b: usize) -> (usize, usize) {
    (6 * b + 3, 7 * b + 3)
}

impl InertiaPullback {
    /// At nodes `p`, `q`, initial length `l0`, mass and polar inertia per length `m`, `j`.
    pub fn new(p: &Node<f64>, q: &Node<f64>, l0: f64, mass_per_length: f64, polar_inertia_per_length: f64) -> Self {
        let d = interpolation_jacobian(p, q, l0);
        let phi_prime_t: [[f64; 4]; 4] = std::array::from_fn(|a| std::array::from_fn(|b| PHI_PRIME[b][a]));
        let x = Vector3::x();
        InertiaPullback {
            l0,
            mass_per_length,
            polar_inertia_per_length,
            products: [pattern_times(&PHI, &d), pattern_times(&PHI_PRIME, &d), pattern_times(&phi_prime_t, &d)],
            polar: polar_selector(p, q),
            tangents: [rotated_vector_jacobian(&p.euler, &x), rotated_vector_jacobian(&q.euler, &x)],
            units: std::array::from_fn(|c| rotated_vector_jacobian(&Vector4::from_fn(|i, _| f64::from(i == c)), &x)),
        }
    }

    /// The products of the right field `field` that its pairs share.
    pub fn right(&self, field: &Pair14) -> RightField {
        let [pd, ppd, _] = &self.products;
        RightField {
            field: *field,
            pattern: pd * field,
            coriolis: [0, 1].map(|b| ppd.fixed_rows::<3>(tangent_block(b).0) * field),
        }
    }

    /// `D A`, from the identity and tangent blocks of `D` (eq. 9).
    fn interpolated(&self, a: &Pair14) -> SMatrix<f64, 12, 2> {
        let mut out = SMatrix::<f64, 12, 2>::zeros();
        for (b, tangent) in self.tangents.iter().enumerate() {
            let (row, col) = tangent_block(b);
            out.fixed_rows_mut::<3>(row - 3).copy_from(&a.fixed_rows::<3>(col - 3));
            out.fixed_rows_mut::<3>(row).copy_from(&(tangent * a.fixed_rows::<4>(col) * self.l0));
        }
        out
    }

    /// The gradient of `sum <A, M B>` over `mass` and `sum <A, G B>` over `coriolis`, each a
    /// list of pairs `(A, B)`.
    pub fn gradient(&self, mass: &[(&Pair14, &RightField)], coriolis: &[(&Pair14, &RightField)]) -> InertiaGradient {
        let (l0, m, j) = (self.l0, self.mass_per_length, self.polar_inertia_per_length);
        let [pd, _, pptd] = &self.products;
        let mut euler = [Vector4::zeros(); 2];
        let (mut initial_length, mut rotary, mut translational) = (0.0, 0.0, 0.0);
        for &(a, right) in mass {
            translational += self.interpolated(a).dot(&right.pattern);
        }
        for (b, slot) in euler.iter_mut().enumerate() {
            let (row, col) = tangent_block(b);
            let mut block = SMatrix::<f64, 3, 4>::zeros();
            let mut l_s = RowVector4::zeros();
            let l_b = self.polar.fixed_view::<1, 4>(b, col);
            for &(a, right) in mass {
                let (a_b, b_b) = (a.fixed_rows::<4>(col), right.field.fixed_rows::<4>(col));
                block += ((pd.fixed_rows::<3>(row) * a) * b_b.transpose()
                    + right.pattern.fixed_rows::<3>(row) * a_b.transpose())
                    * (m * l0);
                // Row b of L is zero but for L[b, col..col + 4] = (-l1, l0, l3, -l2) of the
                // node's Euler parameters: l_b (A_b B_b^T + B_b A_b^T).
                l_s += (l_b * a_b) * b_b.transpose() + (l_b * b_b) * a_b.transpose();
            }
            for &(a, right) in coriolis {
                let (a_b, b_b) = (a.fixed_rows::<4>(col), right.field.fixed_rows::<4>(col));
                block +=
                    (right.coriolis[b] * a_b.transpose() + (pptd.fixed_rows::<3>(row) * a) * b_b.transpose()) * 2.0;
            }
            for (value, unit) in slot.iter_mut().zip(&self.units) {
                *value = l0 * block.dot(unit);
            }
            initial_length += block.dot(&self.tangents[b]);
            // <W_M, L^T L> is the sum over b of l_b W_M[col.., col..] l_b^T.
            rotary += 0.5 * l_s.dot(&l_b);
            let g = l_s * (2.0 * j * l0);
            *slot += Vector4::new(g[1], -g[0], -g[3], g[2]);
        }
        InertiaGradient {
            euler,
            initial_length: initial_length + m * translational + 2.0 * j * rotary,
            mass_per_length: l0 * translational,
            polar_inertia_per_length: 2.0 * l0 * rotary,
        }
    }
}

/// The Hermite shape functions `N1..N4` and their derivatives at `xi` (used to check Phi, Phi').
pub fn hermite(xi: f64) -> ([f64; 4], [f64; 4]) {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    (
        [1.0 - 3.0 * x2 + 2.0 * x3, xi - 2.0 * x2 + x3, 3.0 * x2 - 2.0 * x3, x3 - x2],
        [-6.0 * xi + 6.0 * x2, 1.0 - 4.0 * xi + 3.0 * x2, 6.0 * xi - 6.0 * x2, 3.0 * x2 - 2.0 * xi],
    )
}

/// The 4 x 4 patterns `int N^T N` and `int N^T N'` by 4-point Gauss quadrature (exact for degree 7).
pub fn integrated_patterns() -> (Matrix4<f64>, Matrix4<f64>) {
    let (a, b) = (
        (3.0 / 7.0 - 2.0 / 7.0 * (6.0_f64 / 5.0).sqrt()).sqrt(),
        (3.0 / 7.0 + 2.0 / 7.0 * (6.0_f64 / 5.0).sqrt()).sqrt(),
    );
    let (wa, wb) = ((18.0 + 30.0_f64.sqrt()) / 36.0, (18.0 - 30.0_f64.sqrt()) / 36.0);
    let mut phi = Matrix4::zeros();
    let mut phi_prime = Matrix4::zeros();
    for (t, w) in [(-b, wb), (-a, wa), (a, wa), (b, wb)] {
        let (n, dn) = hermite(0.5 * (t + 1.0));
        for i in 0..4 {
            for j in 0..4 {
                phi[(i, j)] += 0.5 * w * n[i] * n[j];
                phi_prime[(i, j)] += 0.5 * w * n[i] * dn[j];
            }
        }
    }
    (phi, phi_prime)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn printed_patterns_are_the_hermite_integrals() {
        let (phi, phi_prime) = integrated_patterns();
        assert_relative_eq!(phi, Matrix4::from_fn(|i, j| PHI[i][j]), epsilon = 1e-15);
        assert_relative_eq!(phi_prime, Matrix4::from_fn(|i, j| PHI_PRIME[i][j]), epsilon = 1e-15);
    }

    #[test]
    fn block_sparse_forms_equal_the_dense_kronecker_products() {
        let p = Node { position: Vector3::new(0.1, 0.2, -0.1), euler: Vector4::new(0.9, 0.2, -0.3, 0.1).normalize() };
        let q = Node { position: Vector3::new(0.3, 0.1, 0.0), euler: Vector4::new(0.7, 0.4, -0.2, 0.3).normalize() };
        let d = interpolation_jacobian(&p, &q, 0.25);
        for pattern in [&PHI, &PHI_PRIME] {
            let kron = SMatrix::<f64, 12, 12>::from_fn(|i, j| if i % 3 == j % 3 { pattern[i / 3][j / 3] } else { 0.0 });
            assert_relative_eq!(block_quadratic_form(&d, pattern), d.transpose() * kron * d, epsilon = 1e-15);
        }
    }

    #[test]
    fn mass_and_coriolis_rates_match_dual_numbers() {
        use num_dual::Dual64;
        let p = Node { position: Vector3::new(0.1, 0.2, -0.1), euler: Vector4::new(0.9, 0.2, -0.3, 0.1).normalize() };
        let q = Node { position: Vector3::new(0.3, 0.1, 0.0), euler: Vector4::new(0.7, 0.4, -0.2, 0.3).normalize() };
        let dp = Node { position: Vector3::new(0.2, -0.1, 0.3), euler: Vector4::new(0.1, -0.3, 0.2, 0.05) };
        let dq = Node { position: Vector3::new(-0.1, 0.4, 0.2), euler: Vector4::new(-0.2, 0.1, 0.3, -0.1) };
        let (l0, dl0, m, dm, j, dj) = (0.25, 0.03, 3.0, 0.2, 0.01, -0.002);
        let lift = |n: &Node<f64>, r: &Node<f64>| Node {
            position: Vector3::from_fn(|i, _| Dual64::new(n.position[i], r.position[i])),
            euler: Vector4::from_fn(|i, _| Dual64::new(n.euler[i], r.euler[i])),
        };
        let (pd, qd) = (lift(&p, &dp), lift(&q, &dq));
        let l0d = Dual64::new(l0, dl0);
        let dual_d = interpolation_jacobian(&pd, &qd, l0d);
        let (dual_mass, dual_coriolis) =
            inertia_matrices(&dual_d, &polar_selector(&pd, &qd), l0d, Dual64::new(m, dm), Dual64::new(j, dj));
        let kinematics = InertiaKinematics::new(&p, &q, l0, &dp, &dq, dl0);
        let hand_mass = mass_matrix_derivative(&kinematics, m, j, dm, dj);
        let hand_coriolis = coriolis_matrix_per_flow_derivative(&kinematics);
        for (h, d) in hand_mass.iter().zip(dual_mass.iter()).chain(hand_coriolis.iter().zip(dual_coriolis.iter())) {
            assert_relative_eq!(*h, d.eps, epsilon = 1e-14, max_relative = 1e-12);
        }
    }

    #[test]
    fn the_pullback_is_the_gradient_of_the_directional_rates() {
        let p = Node { position: Vector3::new(0.1, 0.2, -0.1), euler: Vector4::new(0.9, 0.2, -0.3, 0.1).normalize() };
        let q = Node { position: Vector3::new(0.3, 0.1, 0.0), euler: Vector4::new(0.7, 0.4, -0.2, 0.3).normalize() };
        let dp = Node { position: Vector3::zeros(), euler: Vector4::new(0.1, -0.3, 0.2, 0.05) };
        let dq = Node { position: Vector3::zeros(), euler: Vector4::new(-0.2, 0.1, 0.3, -0.1) };
        let (l0, dl0, m, dm, j, dj) = (0.25, 0.03, 3.0, 0.2, 0.01, -0.002);
        // Two mass pairs on two right fields and one Coriolis pair: W = sum A B^T.
        let field = |seed: usize| Pair14::from_fn(|r, c| (((r + 3) * (seed + 7) + c * 13) % 11) as f64 - 5.0);
        let (a1, a2, a3, b1, b2) = (field(0), field(1), field(2), field(3), field(4));
        let w_mass = a1 * b1.transpose() + a2 * b2.transpose();
        let w_coriolis = a3 * b1.transpose();
        let k = InertiaKinematics::new(&p, &q, l0, &dp, &dq, dl0);
        let directional = w_mass.dot(&mass_matrix_derivative(&k, m, j, dm, dj))
            + w_coriolis.dot(&coriolis_matrix_per_flow_derivative(&k));
        let pullback = InertiaPullback::new(&p, &q, l0, m, j);
        let (r1, r2) = (pullback.right(&b1), pullback.right(&b2));
        let g = pullback.gradient(&[(&a1, &r1), (&a2, &r2)], &[(&a3, &r1)]);
        let reverse = g.euler[0].dot(&dp.euler)
            + g.euler[1].dot(&dq.euler)
            + g.initial_length * dl0
            + g.mass_per_length * dm
            + g.polar_inertia_per_length * dj;
        assert_relative_eq!(reverse, directional, max_relative = 1e-13);
    }

    #[test]
    fn straight_element_mass_moves_rigidly_with_total_mass() {
        let p = Node { position: Vector3::zeros(), euler: Vector4::new(1.0, 0.0, 0.0, 0.0) };
        let q = Node { position: Vector3::new(0.5, 0.0, 0.0), euler: p.euler };
        let (m, _) = inertia_matrices(&interpolation_jacobian(&p, &q, 0.5), &polar_selector(&p, &q), 0.5, 3.0, 0.0);
        // A rigid translation along y: kinetic energy 1/2 (m l) v^2.
        let mut u = SMatrix::<f64, 14, 1>::zeros();
        u[1] = 1.0;
        u[8] = 1.0;
        assert_relative_eq!((u.transpose() * m * u)[0], 1.5, epsilon = 1e-14);
        assert_relative_eq!(m, m.transpose(), epsilon = 1e-15);
    }
}
