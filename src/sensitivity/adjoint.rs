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
//! element through the loop, `eps_last = P X_{n-1}` (`P = D_p`), by the product rule over
//! `(P A)^T K (P B)`. Each element's weights `W` then meet the element's partial derivatives
//! along its 17 inputs (two nodes, `l^0`, two diameters), from the same directional rates as
//! the forward path ([`super::system_rates`]), and `l^0` is carried to the nodes by eq. (2).

use super::shape_rates::ShapeRate;
use super::system_rates::Operator;
use crate::assembly::ChainSystem;
use crate::element::{deformation, inertia, stiffness};
use crate::geometry::path::{Mesh, Node};
use crate::geometry::section::SectionProperties;
use crate::tube::Tube;
use nalgebra::{Complex, DMatrix, DVector, Matrix2, Matrix6, RowVector2, SMatrix, SVector, Vector3, Vector4};

type C64 = Complex<f64>;
type Pair7 = SMatrix<f64, 7, 2>;
type Pair14 = SMatrix<f64, 14, 2>;
type Matrix14 = SMatrix<f64, 14, 14>;
type Matrix6x14 = SMatrix<f64, 6, 14>;

/// The inputs of one element: nodes `p` (position 0..3, Euler parameters 3..7), `q` (7..14),
/// then `l^0`, the outer and the inner diameter.
const INPUTS: usize = 17;
/// Weights per element met by partial derivatives: `K_e` (36), `D_e` = `dD/du` (84), column-major
/// (`M_e` and `G_e` go through their own pull-back, [`inertia::InertiaPullback`]).
const ENTRIES: usize = 36 + 84;

/// The gradient of one output over the mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshGradient {
    /// `d f / d x^0` (in `position`) and `d f / d lambda^0` (in `euler`) of every node.
    pub nodes: Vec<Node<f64>>,
    /// `d f / d(outer, inner diameter)` of every element.
    pub diameters: Vec<(f64, f64)>,
}

impl MeshGradient {
    fn zeros(elements: usize) -> Self {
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
        let (u_re, u_im) = (self.system.transfer.nodal_motion(&re), self.system.transfer.nodal_motion(&im));
        let nodal = u_re.iter().zip(&u_im).map(|(a, b)| Pair7::from_columns(&[*a, *b])).collect();
        self.fields.push(Field { dofs: DMatrix::from_columns(&[re, im]), nodal });
        self.fields.len() - 1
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
            let (a, b) = (&self.fields[t.left].nodal, &self.fields[t.right].nodal);
            match t.operator {
                Operator::Stiffness => {
                    add(t.left, last, p.transpose() * k * p * b[last] * q.transpose());
                    add(t.right, last, p.transpose() * k.transpose() * p * a[last] * q);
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

    /// The weights of element `e` in `prepared`'s output: those of `K_e` and `D_e` flattened as
    /// in [`ENTRIES`] into `row`; returned, those of `M_e`, `G_e` (if the output has a Coriolis
    /// term) and of `d lambda` of node `e + 1` (the normalization row of `A_e`).
    fn element_weights(
        &self,
        prepared: &Prepared,
        e: usize,
        row: &mut [f64],
    ) -> (Matrix14, Option<Matrix14>, Vector4<f64>) {
        let n = self.system.elements.len();
        let d = self.system.transfer.axial.dofs_per_element();
        let (mut mass, mut coriolis) = (Matrix14::zeros(), None);
        let (mut stiff, mut jacobian) = (Matrix6::<f64>::zeros(), Matrix6x14::zeros());
        let mut turn = Vector4::zeros();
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
                    stiff += own(a) * q * own(b).transpose();
                }
                Operator::Stiffness => {
                    let (an, bn) = (a.nodal[e], b.nodal[e]);
                    let (pa, pb) = (p * an, p * bn);
                    stiff += pa * q * pb.transpose();
                    let mut closure = jacobian.fixed_columns_mut::<7>(0);
                    closure += k * pb * (an * q).transpose() + k.transpose() * pa * q * bn.transpose();
                }
                op => {
                    let (ae, be) = (stack(&a.nodal[e], &a.nodal[e + 1]), stack(&b.nodal[e], &b.nodal[e + 1]));
                    let w = ae * q * be.transpose();
                    if op == Operator::Mass {
                        mass += w;
                    } else {
                        *coriolis.get_or_insert_with(Matrix14::zeros) += w;
                    }
                }
            }
        }
        if e + 1 < n {
            for (f, g) in &prepared.propagators {
                let x = &self.fields[*f].nodal;
                jacobian += g[e].fixed_rows::<6>(0) * stack(&x[e], &x[e + 1]).transpose();
                turn += x[e + 1].fixed_rows::<4>(3) * g[e].fixed_rows::<1>(6).transpose();
            }
        }
        row[..36].copy_from_slice(stiff.as_slice());
        row[36..].copy_from_slice(jacobian.as_slice());
        (mass, coriolis, turn)
    }

    /// The partial derivatives of element `e`'s `K_e` and `D_e` along its [`INPUTS`] (columns
    /// of `out`, rows as in [`ENTRIES`]), each with the others held fixed (`l^0` too), from the
    /// directional rates of the element module (`K_e` depends only on `l^0` and the section,
    /// eq. 5); returns `d l^0 / d(p, q)` (eq. 2), the inertia's pull-back, and the rates of the
    /// mass and the polar inertia per length, `(dm, dj)`, along the outer and the inner diameter.
    fn partials(&self, e: usize, out: &mut DMatrix<f64>) -> ([f64; 14], inertia::InertiaPullback, [(f64, f64); 2]) {
        let (tube, mesh) = (self.tube, self.mesh);
        let (p, q) = (&mesh.nodes[e], &mesh.nodes[e + 1]);
        let l0 = self.system.elements[e].initial_length;
        let section = &mesh.sections[e];
        let props = section.properties();
        let (rho, rho_f) = (tube.material.density, tube.fluid.density);
        let (youngs, shear) = (tube.material.youngs_modulus, tube.material.shear_modulus);
        let line_mass = |s: &SectionProperties<f64>| s.area * rho + s.fluid_area * rho_f;
        out.fill(0.0);
        let put = |out: &mut DMatrix<f64>, first: usize, column: usize, values: &[f64]| {
            out.view_mut((first, column), (values.len(), 1)).copy_from_slice(values);
        };
        let still = Node { position: Vector3::zeros(), euler: Vector4::zeros() };
        let mut length = [0.0; 14];
        let kinematics = deformation::Kinematics::new(p, q, l0);
        // D_e and l^0 depend on the positions through x^q - x^p (eq. 1): the columns of x^p are
        // those of x^q negated (filled after the loop).
        for (i, slot) in length.iter_mut().enumerate().skip(3) {
            let (mut dp, mut dq) = (still, still);
            let (node, c) = if i < 7 { (&mut dp, i) } else { (&mut dq, i - 7) };
            if c < 3 {
                node.position[c] = 1.0;
            } else {
                node.euler[c - 3] = 1.0;
            }
            *slot = kinematics.initial_length_rate(&dp, &dq);
            put(out, 36, i, kinematics.jacobian_rate(&dp, &dq, 0.0).as_slice());
        }
        for c in 0..3 {
            length[c] = -length[7 + c];
            let moved = -out.view((36, 7 + c), (84, 1));
            out.view_mut((36, c), (84, 1)).copy_from(&moved);
        }
        let zero = SectionProperties::zero();
        put(out, 0, 14, stiffness::stiffness_derivative(&props, &zero, youngs, shear, l0, 1.0).as_slice());
        put(out, 36, 14, kinematics.jacobian_rate(&still, &still, 1.0).as_slice());
        let per_length = |s: &SectionProperties<f64>| (line_mass(s), s.polar_inertia * rho);
        let mut section_rates = [(0.0, 0.0); 2];
        for ((column, (outer, inner)), slot) in [(15, (1.0, 0.0)), (16, (0.0, 1.0))].into_iter().zip(&mut section_rates)
        {
            let ds = section.diameter_rate(outer, inner);
            put(out, 0, column, stiffness::stiffness_derivative(&props, &ds, youngs, shear, l0, 0.0).as_slice());
            *slot = per_length(&ds);
        }
        let (m, j) = per_length(&props);
        (length, inertia::InertiaPullback::new(p, q, l0, m, j), section_rates)
    }

    /// The mesh gradient of each output whose first variation is in `variations`.
    pub fn gradients(&self, variations: &[Variation]) -> Vec<MeshGradient> {
        let n = self.system.elements.len();
        let mut cache = vec![None; 4 * self.fields.len()];
        let prepared: Vec<Prepared> = variations.iter().map(|v| self.prepare(v, &mut cache)).collect();
        drop(cache);
        let mut gradients = vec![MeshGradient::zeros(n); variations.len()];
        let (mut partials, mut weights) = (DMatrix::zeros(ENTRIES, INPUTS), DMatrix::zeros(ENTRIES, variations.len()));
        let mut by_input = DMatrix::zeros(INPUTS, variations.len());
        let mut others = Vec::with_capacity(variations.len());
        for e in 0..n {
            let (length, pullback, section_rates) = self.partials(e, &mut partials);
            others.clear();
            for (o, p) in prepared.iter().enumerate() {
                let (mass, coriolis, turn) = self.element_weights(p, e, weights.column_mut(o).as_mut_slice());
                others.push((pullback.gradient(&mass, coriolis.as_ref()), turn));
            }
            // by_input[(i, o)] = <weights of output o, partial along input i>.
            partials.tr_mul_to(&weights, &mut by_input);
            for ((gradient, (inertia, turn)), g) in gradients.iter_mut().zip(&others).zip(by_input.column_iter()) {
                let mut g = SVector::<f64, INPUTS>::from_iterator(g.iter().copied());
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
