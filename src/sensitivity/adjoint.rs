//! The adjoint (reverse) form of the hand-derived sensitivities (sections 3.2.2, 3.3.2,
//! 3.4.2): the first variation of a modal output (`omega`, `z`, a listed frequency) is written
//! once as bilinear forms in the rates of the reduced matrices of eq. (14) and pulled back
//! through the sweeps of eq. (11) and the element matrices to its gradient over the mesh (per
//! node `d/d x^0`, `d/d lambda^0`; per element `d/d(D, d)`). A parameter's rate is then that
//! gradient along its shape rate ([`MeshGradient::along`]): O(1) for a node parameter, so the
//! gradient of every output to all parameters costs O(n) in all, not O(n) per parameter.
//!
//! Complex DOF and nodal vectors are stored as real `(re, im)` column pairs; a term
//! `Re(c a^T dX b)` is the Frobenius product `<a Q, dX b>` with `Q(c) = [c_r, -c_i; -c_i, -c_r]`.
//! For `X = DF^T X^(x) DF` (`M^(q)`, `C^(q)/Q`) and the nodal motions `A = DF a`, `B = DF b`:
//!
//! `<a Q, dX b> = sum_e <A_e Q, dX_e B_e> + <X^(x)T A Q, dDF b> + <X^(x) B Q^T, dDF a>`,
//!
//! and a functional `<H, dDF x>` of a motion's rate becomes, by the adjoint sweep
//! `L_{n-1} = H_{n-1}`, `L_j = H_j + T_j^T L_{j+1}` and `G_k = -A_k^-T L_{k+1}`,
//! `sum_k <G_k, [dD_k X_e; d lambda_{k+1}^T X_{k+1}]>` (eq. 11 differentiated: the propagator
//! rates act on the motion through the element's Jacobian rate and the normalization row). For
//! `K^(q)`: the own blocks `<a_e Q, dK_e b_e>` of the elements but the last, and the last
//! element through the loop, `eps_last = P X_{n-1}` (`P = D_p`; or a field's closure from the
//! balance where that is more precise, [`Adjoint::set_closure`]), by the product rule over
//! `(P A)^T K (P B)`. Each element's weights `W` then meet the element's partial derivatives
//! along its 17 inputs (two nodes, `l^0`, two diameters), from the same directional rates as
//! the forward path ([`super::system_rates`]), and `l^0` is carried to the nodes by eq. (2).

use super::nelson::Closure;
use super::shape_rates::ShapeRate;
use super::system_rates::Operator;
use crate::assembly::ChainSystem;
use crate::element::inertia::{Pair14, RightField};
use crate::element::{deformation, inertia, stiffness};
use crate::geometry::path::{Mesh, Node};
use crate::geometry::section::SectionProperties;
use crate::tube::Tube;
use nalgebra::{Complex, DMatrix, DVector, Matrix2, Matrix6, RowVector2, SMatrix, SVector, Vector3, Vector4};

type C64 = Complex<f64>;
type Pair7 = SMatrix<f64, 7, 2>;
type Matrix14 = SMatrix<f64, 14, 14>;
type Matrix6x14 = SMatrix<f64, 6, 14>;

/// The inputs of one element: nodes `p` (position 0..3, Euler parameters 3..7), `q` (7..14),
/// then `l^0`, the outer and the inner diameter.
const INPUTS: usize = 17;
/// The directions along which `D_e` moves: `lambda^p` and the coordinates of `q` (inputs
/// 3..14), then `l^0` (input 14); `x^p` moves it as `x^q` negated (eq. 1 reads `x^q - x^p`).
const JACOBIAN_DIRECTIONS: usize = 12;

/// One output's weights on the matrices of one element: `Re` of its first variation is
/// `<stiffness, dK_e> + <jacobian, dD_e> + sum <A, dX_e B> + turn . d lambda` (of node `e + 1`,
/// the normalization row of `A_e`), the last sum over the `inertia` pairs `(X, B, A)`: `X` the
/// mass or the Coriolis matrix, `B` a right field's index, `A` the sum of its left fields'
/// element motions times `Q` (of rank 2: [`inertia::InertiaPullback`]).
struct Weights {
    stiffness: Matrix6<f64>,
    jacobian: Matrix6x14,
    inertia: Vec<(Operator, usize, Pair14)>,
    turn: Vector4<f64>,
}

/// The partial derivatives of one element's matrices along its [`INPUTS`] ([`Adjoint::partials`]).
struct Partials {
    /// `dD_e` along [`JACOBIAN_DIRECTIONS`].
    jacobian: [Matrix6x14; JACOBIAN_DIRECTIONS],
    /// `dK_e` along `l^0`, the outer and the inner diameter.
    stiffness: [Matrix6<f64>; 3],
    /// `d l^0 / d(p, q)` (eq. 2).
    length: [f64; 14],
    /// `(dm, dj)` of the mass and polar inertia per length along the outer and inner diameter.
    section_rates: [(f64, f64); 2],
    /// The pull-back of the inertia weights (eq. 9-10).
    pullback: inertia::InertiaPullback,
}

impl Partials {
    /// `<w, d(K_e, D_e)/d input>` along each input: `<W_D, dD_e>` over the nodes and `l^0`,
    /// `<W_K, dK_e>` over `l^0` and the diameters.
    fn contract(&self, w: &Weights) -> SVector<f64, INPUTS> {
        let mut g = SVector::<f64, INPUTS>::zeros();
        for (i, rate) in self.jacobian.iter().enumerate() {
            g[3 + i] = frobenius(w.jacobian.as_slice(), rate.as_slice());
        }
        for (i, rate) in self.stiffness.iter().enumerate() {
            g[14 + i] += frobenius(w.stiffness.as_slice(), rate.as_slice());
        }
        for c in 0..3 {
            g[c] = -g[7 + c];
        }
        g
    }
}

/// `<a, b>` of two matrices stored alike, in four interleaved sums that the compiler can keep
/// in vector registers (the contraction of every output with every partial derivative).
fn frobenius(a: &[f64], b: &[f64]) -> f64 {
    let mut sums = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4.remainder().iter().zip(b4.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in a4.zip(b4) {
        for k in 0..4 {
            sums[k] += x[k] * y[k];
        }
    }
    sums.iter().sum::<f64>() + tail
}

/// The gradient of one output over the mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshGradient {
    /// `d f / d x^0` (in `position`) and `d f / d lambda^0` (in `euler`) of every node.
    pub nodes: Vec<Node<f64>>,
    /// `d f / d(outer, inner diameter)` of every element.
    pub diameters: Vec<(f64, f64)>,
}

impl MeshGradient {
    /// The zero gradient over a mesh of `elements` elements.
    pub fn zeros(elements: usize) -> Self {
        let still = Node { position: Vector3::zeros(), euler: Vector4::zeros() };
        MeshGradient { nodes: vec![still; elements + 1], diameters: vec![(0.0, 0.0); elements] }
    }

    /// The output's rate along `shape`: the gradient over the nodes and sections it changes.
    pub fn along(&self, shape: &ShapeRate) -> f64 {
        let nodes: f64 = (shape.first_node..)
            .zip(&shape.moving)
            .map(|(j, r)| self.nodes[j].position.dot(&r.position) + self.nodes[j].euler.dot(&r.euler))
            .sum();
        let sections: f64 = (shape.first_element..)
            .zip(&shape.diameters)
            .map(|(e, (outer, inner))| self.diameters[e].0 * outer + self.diameters[e].1 * inner)
            .sum();
        nodes + sections
    }
}

/// `Re(c a^T dX b)`: one term of an output's first variation, `a`, `b` fields of [`Adjoint`].
pub struct Term {
    /// The field `a`.
    pub left: usize,
    /// `X`.
    pub operator: Operator,
    /// The field `b`.
    pub right: usize,
    /// `c`.
    pub coefficient: C64,
}

/// `Re(c h^T (dDF x)_node)`: the rate of a nodal motion through the transfer functions alone.
pub struct Motion {
    /// The field `x`.
    pub field: usize,
    /// The node.
    pub node: usize,
    /// `h` (7 nodal coordinates).
    pub weight: SVector<f64, 7>,
    /// `c`.
    pub coefficient: C64,
}

/// The first variation of one real output: `sum Re(c a^T dX b) + sum Re(c h^T dDF x)`.
#[derive(Default)]
pub struct Variation {
    /// The matrix terms.
    pub terms: Vec<Term>,
    /// The motion terms.
    pub motions: Vec<Motion>,
}

/// A DOF vector (as `(re, im)` columns) and its nodal motion `DF x` (eq. 17).
struct Field {
    dofs: DMatrix<f64>,
    nodal: Vec<Pair7>,
    /// The last element's deformation where known more precisely than `P x_{n-1}` from the
    /// nodal motion ([`Adjoint::set_closure`]).
    closure: Option<Closure>,
}

/// The fields of the outputs on one analysed tube, and the pull-back of their variations.
pub struct Adjoint<'a> {
    tube: &'a Tube<f64>,
    mesh: &'a Mesh<f64>,
    system: ChainSystem<'a, f64>,
    fields: Vec<Field>,
}

fn weight(c: C64) -> Matrix2<f64> {
    Matrix2::new(c.re, -c.im, -c.im, -c.re)
}

fn stack(a: &Pair7, b: &Pair7) -> Pair14 {
    let mut out = Pair14::zeros();
    out.fixed_rows_mut::<7>(0).copy_from(a);
    out.fixed_rows_mut::<7>(7).copy_from(b);
    out
}

/// Per output, the sweeps done: the motion weights `G_k` of every seeded field.
struct Prepared<'v> {
    variation: &'v Variation,
    propagators: Vec<(usize, Vec<Pair7>)>,
}

impl<'a> Adjoint<'a> {
    /// The adjoint of `system`, built from `mesh` of `tube`, without fields yet.
    pub fn new(tube: &'a Tube<f64>, mesh: &'a Mesh<f64>, system: ChainSystem<'a, f64>) -> Self {
        Adjoint { tube, mesh, system, fields: Vec::new() }
    }

    /// Add the DOF vector `x` as a field; returns its index.
    pub fn field(&mut self, x: &DVector<C64>) -> usize {
        let (re, im) = (x.map(|c| c.re), x.map(|c| c.im));
        let motion = |y: &DVector<f64>| match y.iter().all(|&c| c == 0.0) {
            // A real field (an undamped mode): its imaginary part moves nothing.
            true => vec![SVector::<f64, 7>::zeros(); self.mesh.nodes.len()],
            false => self.system.transfer.nodal_motion(y),
        };
        let (u_re, u_im) = (motion(&re), motion(&im));
        let nodal = u_re.iter().zip(&u_im).map(|(a, b)| Pair7::from_columns(&[*a, *b])).collect();
        self.fields.push(Field { dofs: DMatrix::from_columns(&[re, im]), nodal, closure: None });
        self.fields.len() - 1
    }

    /// Take `closure` as the last element's deformation of `field` in the stiffness terms, in
    /// place of `P x_{n-1}` from its nodal motion (a sum along the whole chain that cancels to
    /// the small deformation of the stiff closure: [`crate::sensitivity::nelson::EigenDerivative::left_closure`]).
    pub fn set_closure(&mut self, field: usize, closure: Closure) {
        self.fields[field].closure = Some(closure);
    }

    /// The last element's deformation of `field`: its [`Adjoint::set_closure`], else
    /// `P x_{n-1}`.
    fn closure_of(&self, field: &Field, p: &SMatrix<f64, 6, 7>) -> Closure {
        field.closure.unwrap_or_else(|| p * field.nodal[self.system.elements.len() - 1])
    }

    /// The nodal motion of `field` at `node`: `(re, im)` columns.
    pub fn motion(&self, field: usize, node: usize) -> Pair7 {
        self.fields[field].nodal[node]
    }

    fn element_matrix(&self, operator: Operator, e: usize) -> &Matrix14 {
        let element = &self.system.elements[e];
        match operator {
            Operator::Mass => &element.mass,
            Operator::Coriolis => &element.coriolis_per_flow,
            Operator::Stiffness => unreachable!("the stiffness acts on the deformations"),
        }
    }

    /// `X^(x) B` (or `X^(x)T B`) for the nodal field `B` of `field`, from `cache` if an
    /// output asked before (`M` is symmetric: one product serves both).
    fn cached_product<'c>(
        &self,
        cache: &'c mut [Option<Vec<Pair7>>],
        operator: Operator,
        field: usize,
        transposed: bool,
    ) -> &'c [Pair7] {
        let transposed = transposed && operator == Operator::Coriolis;
        let slot = 4 * field + 2 * usize::from(operator == Operator::Coriolis) + usize::from(transposed);
        cache[slot].get_or_insert_with(|| self.nodal_product(operator, field, transposed))
    }

    /// `X^(x) B` (or `X^(x)T B`) for the nodal field `B` of `field`.
    fn nodal_product(&self, operator: Operator, field: usize, transposed: bool) -> Vec<Pair7> {
        let nodal = &self.fields[field].nodal;
        let mut out = vec![Pair7::zeros(); nodal.len()];
        for e in 0..self.system.elements.len() {
            let (x, b) = (self.element_matrix(operator, e), stack(&nodal[e], &nodal[e + 1]));
            let y = if transposed { x.tr_mul(&b) } else { x * b };
            out[e] += y.fixed_rows::<7>(0);
            out[e + 1] += y.fixed_rows::<7>(7);
        }
        out
    }

    /// `P = D_p` and `K` of the last element.
    fn closure(&self) -> (SMatrix<f64, 6, 7>, Matrix6<f64>) {
        let last = &self.system.elements[self.system.elements.len() - 1];
        (last.jacobian.fixed_columns::<7>(0).into_owned(), last.stiffness)
    }

    /// The motion weights `G_k = -A_k^-T L_{k+1}` of the adjoint sweep of the nodal seeds `h`.
    fn propagator_weights(&self, h: &[Pair7]) -> Vec<Pair7> {
        let props = &self.system.transfer.propagators;
        let free = props.len();
        let mut g = vec![Pair7::zeros(); free];
        let mut l = h[free];
        for k in (0..free).rev() {
            g[k] = -(props[k].inverse.tr_mul(&l));
            if k > 0 {
                l = h[k] + props[k].upstream.tr_mul(&l);
            }
        }
        g
    }

    /// Gather every seed of the motions' rates of `variation`, and sweep.
    fn prepare<'v>(&self, variation: &'v Variation, cache: &mut [Option<Vec<Pair7>>]) -> Prepared<'v> {
        let nodes = self.system.elements.len() + 1;
        let mut seeds: Vec<Option<Vec<Pair7>>> = (0..self.fields.len()).map(|_| None).collect();
        let mut add = |field: usize, node: usize, value: Pair7| {
            seeds[field].get_or_insert_with(|| vec![Pair7::zeros(); nodes])[node] += value;
        };
        let (p, k) = self.closure();
        let last = nodes - 2;
        for t in &variation.terms {
            let q = weight(t.coefficient);
            let (a, b) = (&self.fields[t.left], &self.fields[t.right]);
            match t.operator {
                Operator::Stiffness => {
                    let (pa, pb) = (self.closure_of(a, &p), self.closure_of(b, &p));
                    add(t.left, last, p.transpose() * k * pb * q.transpose());
                    add(t.right, last, p.transpose() * k.transpose() * pa * q);
                }
                op => {
                    for (j, y) in self.cached_product(cache, op, t.left, true).iter().enumerate() {
                        add(t.right, j, y * q);
                    }
                    for (j, y) in self.cached_product(cache, op, t.right, false).iter().enumerate() {
                        add(t.left, j, y * q.transpose());
                    }
                }
            }
        }
        for m in &variation.motions {
            add(m.field, m.node, m.weight * RowVector2::new(m.coefficient.re, -m.coefficient.im));
        }
        let propagators =
            seeds.iter().enumerate().filter_map(|(f, s)| s.as_ref().map(|h| (f, self.propagator_weights(h)))).collect();
        Prepared { variation, propagators }
    }

    /// The weights of element `e` in `prepared`'s output.
    fn element_weights(&self, prepared: &Prepared, e: usize) -> Weights {
        let n = self.system.elements.len();
        let d = self.system.transfer.axial.dofs_per_element();
        let mut w = Weights {
            stiffness: Matrix6::zeros(),
            jacobian: Matrix6x14::zeros(),
            inertia: Vec::with_capacity(4),
            turn: Vector4::zeros(),
        };
        let (p, k) = self.closure();
        for t in &prepared.variation.terms {
            let q = weight(t.coefficient);
            let (a, b) = (&self.fields[t.left], &self.fields[t.right]);
            match t.operator {
                Operator::Stiffness if e + 1 < n => {
                    // The element's deformations 7 - d..6 (its DOFs), as 6-rows with zeros above.
                    let own = |x: &Field| {
                        SMatrix::<f64, 6, 2>::from_fn(|r, c| match r.checked_sub(6 - d) {
                            Some(i) => x.dofs[(d * e + i, c)],
                            None => 0.0,
                        })
                    };
                    w.stiffness += own(a) * q * own(b).transpose();
                }
                Operator::Stiffness => {
                    let (an, bn) = (a.nodal[e], b.nodal[e]);
                    let (pa, pb) = (self.closure_of(a, &p), self.closure_of(b, &p));
                    w.stiffness += pa * q * pb.transpose();
                    let mut closure = w.jacobian.fixed_columns_mut::<7>(0);
                    closure += k * pb * (an * q).transpose() + k.transpose() * pa * q * bn.transpose();
                }
                // Terms on the same operator and right field share one pair.
                op => {
                    let left = stack(&a.nodal[e], &a.nodal[e + 1]) * q;
                    match w.inertia.iter_mut().find(|(o, right, _)| *o == op && *right == t.right) {
                        Some((_, _, sum)) => *sum += left,
                        None => w.inertia.push((op, t.right, left)),
                    }
                }
            }
        }
        if e + 1 < n {
            for (f, g) in &prepared.propagators {
                let x = &self.fields[*f].nodal;
                w.jacobian += g[e].fixed_rows::<6>(0) * stack(&x[e], &x[e + 1]).transpose();
                w.turn += x[e + 1].fixed_rows::<4>(3) * g[e].fixed_rows::<1>(6).transpose();
            }
        }
        w
    }

    /// The [`Partials`] of element `e`: its `K_e` and `D_e` along its [`INPUTS`], each with the
    /// others held fixed (`l^0` too), from the directional rates of the element module (`K_e`
    /// depends only on `l^0` and the section, eq. 5; `D_e` only on the nodes and `l^0`, eq. 1).
    fn partials(&self, e: usize) -> Partials {
        let (tube, mesh) = (self.tube, self.mesh);
        let (p, q) = (&mesh.nodes[e], &mesh.nodes[e + 1]);
        let l0 = self.system.elements[e].initial_length;
        let section = &mesh.sections[e];
        let props = section.properties();
        let (rho, rho_f) = (tube.material.density, tube.fluid.density);
        let (youngs, shear) = (tube.material.youngs_modulus, tube.material.shear_modulus);
        let per_length = |s: &SectionProperties<f64>| (s.area * rho + s.fluid_area * rho_f, s.polar_inertia * rho);
        let still = Node { position: Vector3::zeros(), euler: Vector4::zeros() };
        let kinematics = deformation::Kinematics::new(p, q, l0);
        let (mut jacobian, mut stiffness_rates) = ([Matrix6x14::zeros(); JACOBIAN_DIRECTIONS], [Matrix6::zeros(); 3]);
        let length = deformation::initial_length_gradient(p, q);
        // D_e depends on the positions through x^q - x^p (eq. 1): the rates along x^p are those
        // along x^q negated ([`Partials::contract`]).
        for (i, slot) in jacobian[..JACOBIAN_DIRECTIONS - 1].iter_mut().enumerate() {
            let (mut dp, mut dq) = (still, still);
            let (node, c) = if i < 4 { (&mut dp, i + 3) } else { (&mut dq, i - 4) };
            if c < 3 {
                node.position[c] = 1.0;
            } else {
                node.euler[c - 3] = 1.0;
            }
            *slot = kinematics.jacobian_rate(&dp, &dq, 0.0);
        }
        jacobian[JACOBIAN_DIRECTIONS - 1] = kinematics.jacobian_rate(&still, &still, 1.0);
        let zero = SectionProperties::zero();
        stiffness_rates[0] = stiffness::stiffness_derivative(&props, &zero, youngs, shear, l0, 1.0);
        let mut section_rates = [(0.0, 0.0); 2];
        for (i, (outer, inner)) in [(1.0, 0.0), (0.0, 1.0)].into_iter().enumerate() {
            let ds = section.diameter_rate(outer, inner);
            stiffness_rates[1 + i] = stiffness::stiffness_derivative(&props, &ds, youngs, shear, l0, 0.0);
            section_rates[i] = per_length(&ds);
        }
        let (m, j) = per_length(&props);
        let pullback = inertia::InertiaPullback::new(p, q, l0, m, j);
        Partials { jacobian, stiffness: stiffness_rates, length, section_rates, pullback }
    }

    /// The mesh gradient of each output whose first variation is in `variations`.
    pub fn gradients(&self, variations: &[Variation]) -> Vec<MeshGradient> {
        let n = self.system.elements.len();
        let mut cache = vec![None; 4 * self.fields.len()];
        let prepared: Vec<Prepared> = variations.iter().map(|v| self.prepare(v, &mut cache)).collect();
        drop(cache);
        // The right fields of the inertia terms, whose products each element forms once.
        let mut right_fields: Vec<usize> = variations
            .iter()
            .flat_map(|v| v.terms.iter().filter(|t| t.operator != Operator::Stiffness).map(|t| t.right))
            .collect();
        right_fields.sort_unstable();
        right_fields.dedup();
        let mut gradients = vec![MeshGradient::zeros(n); variations.len()];
        for e in 0..n {
            let partials = self.partials(e);
            let (length, section_rates) = (partials.length, partials.section_rates);
            let rights: Vec<(usize, RightField)> = right_fields
                .iter()
                .map(|&f| (f, partials.pullback.right(&stack(&self.fields[f].nodal[e], &self.fields[f].nodal[e + 1]))))
                .collect();
            let right = |f: usize| rights.iter().find(|(g, _)| *g == f).map(|(_, r)| r);
            for (gradient, p) in gradients.iter_mut().zip(&prepared) {
                let weights = self.element_weights(p, e);
                let (mut mass, mut coriolis) = (Vec::with_capacity(2), Vec::with_capacity(2));
                for (op, f, left) in &weights.inertia {
                    let Some(r) = right(*f) else { unreachable!("every right field of an inertia term is formed") };
                    match op {
                        Operator::Mass => mass.push((left, r)),
                        _ => coriolis.push((left, r)),
                    }
                }
                let inertia = partials.pullback.gradient(&mass, &coriolis);
                let turn = weights.turn;
                let mut g = partials.contract(&weights);
                for (b, euler) in inertia.euler.iter().enumerate() {
                    let mut rows = g.fixed_rows_mut::<4>(7 * b + 3);
                    rows += euler;
                }
                g[14] += inertia.initial_length;
                for (row, (dm, dj)) in [15, 16].into_iter().zip(section_rates) {
                    g[row] += inertia.mass_per_length * dm + inertia.polar_inertia_per_length * dj;
                }
                for (side, node) in [(0, e), (7, e + 1)] {
                    let target = &mut gradient.nodes[node];
                    for c in 0..3 {
                        target.position[c] += g[side + c] + g[14] * length[side + c];
                    }
                    for c in 0..4 {
                        target.euler[c] += g[side + 3 + c] + g[14] * length[side + 3 + c];
                    }
                }
                gradient.nodes[e + 1].euler += turn;
                gradient.diameters[e] = (g[15], g[16]);
            }
        }
        gradients
    }
}
