//! Hand-derived rates of the reduced system along one parameter (sections 3.2.2 and 3.3.2),
//! applied to vectors rather than formed as matrices: for a DOF vector `x`,
//! `d(X^(q) x) = d(DF^T X^(x) DF x)` by the product rule over the forward sweep
//! `U_{k+1} = T_k U_k + B_k x_k` (rate `dU_{k+1} = dT_k U_k + T_k dU_k + dB_k x_k`), the nodal
//! matrices (`dY = dX^(x) U + X^(x) dU`) and the adjoint sweep `w_j = y_j + T_j^T w_{j+1}`,
//! `out_k = B_k^T w_{k+1}` (rate `dw_j = dy_j + dT_j^T w_{j+1} + T_j^T dw_{j+1}`,
//! `d out_k = dB_k^T w_{k+1} + B_k^T dw_{k+1}`). With `A_k = [D_q; 0 0 0 lambda^T]`,
//! `dT_k = -A_k^-1 (dA_k T_k + [dD_p; 0])` and `dB_k = -A_k^-1 dA_k B_k`, the last `d` columns
//! of `d(A_k^-1) = -A_k^-1 dA_k A_k^-1`.
//! Each product costs O(n), so a parameter costs O(n) plus one solve in Nelson's method.

use super::shape_rates::ShapeRate;
use crate::assembly::transfer::{dof_columns, per_element_dofs};
use crate::assembly::ChainSystem;
use crate::element::{deformation, inertia, stiffness};
use crate::geometry::path::{Mesh, Node};
use crate::geometry::section::SectionProperties;
use crate::tube::Tube;
use nalgebra::{DVector, Matrix6, SMatrix, SVector};

type Vector7 = SVector<f64, 7>;
type Matrix7 = SMatrix<f64, 7, 7>;
type Matrix14 = SMatrix<f64, 14, 14>;

/// The rates of one element's matrices.
struct ElementRate {
    /// `dM_e`.
    mass: Matrix14,
    /// `dG_e` (Coriolis per unit flow).
    coriolis: Matrix14,
    /// `dK_e`.
    stiffness: Matrix6<f64>,
    /// `d(dD/du)`.
    jacobian: SMatrix<f64, 6, 14>,
}

/// The element and transfer-function rates of one parameter.
pub struct SystemRate<'a> {
    system: ChainSystem<'a, f64>,
    /// Per element, its rates (`None`: unchanged; most elements, for a node parameter).
    elements: Vec<Option<Box<ElementRate>>>,
    /// `dT_k`, `d(A_k^-1)` per propagator (`None`: unchanged).
    propagators: Vec<Option<(Matrix7, Matrix7)>>,
    /// `d D_p` of the last element (its rate of `d eps_last / d u^{n-1}`).
    last_closure: SMatrix<f64, 6, 7>,
}

/// Which reduced matrix a product is about.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum Operator {
    /// `M^(q)`.
    Mass,
    /// `C^(q) / Q`.
    Coriolis,
    /// `K^(q)`.
    Stiffness,
}

impl<'a> SystemRate<'a> {
    /// The rates of `system` (built from `mesh`) along the shape rate `rate`.
    pub fn new(tube: &Tube<f64>, mesh: &Mesh<f64>, system: ChainSystem<'a, f64>, rate: &ShapeRate) -> Self {
        let n = system.elements.len();
        let mut elements: Vec<Option<Box<ElementRate>>> = Vec::with_capacity(n);
        let still = |node: &Node<f64>| node.position.norm() == 0.0 && node.euler.norm() == 0.0;
        for e in 0..n {
            let (p, q, dp, dq) = (&mesh.nodes[e], &mesh.nodes[e + 1], &rate.node(e), &rate.node(e + 1));
            let d_section = rate.section(mesh, e);
            if still(dp) && still(dq) && d_section.is_none() {
                elements.push(None);
                continue;
            }
            let element = &system.elements[e];
            let l0 = element.initial_length;
            let shared = deformation::Kinematics::new(p, q, l0);
            let dl0 = shared.initial_length_rate(dp, dq);
            let props = mesh.sections[e].properties();
            let d_props = d_section.unwrap_or_else(SectionProperties::zero);
            let (rho, rho_f) = (tube.material.density, tube.fluid.density);
            let kinematics = inertia::InertiaKinematics::new(p, q, l0, dp, dq, dl0);
            let mass = inertia::mass_matrix_derivative(
                &kinematics,
                props.area * rho + props.fluid_area * rho_f,
                props.polar_inertia * rho,
                d_props.area * rho + d_props.fluid_area * rho_f,
                d_props.polar_inertia * rho,
            );
            let coriolis = inertia::coriolis_matrix_per_flow_derivative(&kinematics);
            let stiff = stiffness::stiffness_derivative(
                &props,
                &d_props,
                tube.material.youngs_modulus,
                tube.material.shear_modulus,
                l0,
                dl0,
            );
            let jacobian = shared.jacobian_rate(dp, dq, dl0);
            elements.push(Some(Box::new(ElementRate { mass, coriolis, stiffness: stiff, jacobian })));
        }
        let props = &system.transfer.propagators;
        let propagators = props
            .iter()
            .enumerate()
            .map(|(k, prop)| {
                let turn = rate.node(k + 1).euler;
                let turned = turn.norm() != 0.0;
                if elements[k].is_none() && !turned {
                    return None;
                }
                let jacobian = elements[k].as_ref().map_or(SMatrix::<f64, 6, 14>::zeros(), |r| r.jacobian);
                let mut da = Matrix7::zeros();
                da.fixed_view_mut::<6, 7>(0, 0).copy_from(&jacobian.fixed_columns::<7>(7));
                da.fixed_view_mut::<1, 4>(6, 3).copy_from(&turn.transpose());
                let mut dp = Matrix7::zeros();
                dp.fixed_view_mut::<6, 7>(0, 0).copy_from(&jacobian.fixed_columns::<7>(0));
                let inverse_da = -prop.inverse * da;
                Some((inverse_da * prop.upstream - prop.inverse * dp, inverse_da * prop.inverse))
            })
            .collect();
        let last_closure =
            elements[n - 1].as_ref().map_or(SMatrix::zeros(), |r| r.jacobian.fixed_columns::<7>(0).into_owned());
        SystemRate { system, elements, propagators, last_closure }
    }

    /// Forward sweep `U = DF x` and its rate `dU = dDF x` (nodes `0..=n`).
    pub fn forward(&self, x: &DVector<f64>) -> (Vec<Vector7>, Vec<Vector7>) {
        per_element_dofs!(self.system.transfer.axial, D => self.forward_blocks::<D>(x))
    }

    /// [`SystemRate::forward`] with `D` DOFs per element.
    fn forward_blocks<const D: usize>(&self, x: &DVector<f64>) -> (Vec<Vector7>, Vec<Vector7>) {
        let props = &self.system.transfer.propagators;
        let (mut u, mut du) = (vec![Vector7::zeros()], vec![Vector7::zeros()]);
        for (k, (p, rates)) in props.iter().zip(&self.propagators).enumerate() {
            let xk = x.fixed_rows::<D>(D * k);
            let mut next = p.upstream * du[k];
            if let Some((dt, d_inverse)) = rates {
                next += dt * u[k] + dof_columns::<f64, D>(d_inverse) * xk;
            }
            du.push(next);
            u.push(p.upstream * u[k] + dof_columns::<f64, D>(&p.inverse) * xk);
        }
        u.push(Vector7::zeros());
        du.push(Vector7::zeros());
        (u, du)
    }

    /// Rate of the adjoint sweep `DF^T y` for nodal `y` with rate `dy`.
    fn adjoint_rate(&self, y: &[Vector7], dy: &[Vector7]) -> DVector<f64> {
        per_element_dofs!(self.system.transfer.axial, D => self.adjoint_rate_blocks::<D>(y, dy))
    }

    /// [`SystemRate::adjoint_rate`] with `D` DOFs per element.
    fn adjoint_rate_blocks<const D: usize>(&self, y: &[Vector7], dy: &[Vector7]) -> DVector<f64> {
        let props = &self.system.transfer.propagators;
        let free = props.len();
        let mut out = DVector::<f64>::zeros(D * free);
        let (mut w, mut dw) = (y[free], dy[free]);
        for k in (0..free).rev() {
            let rates = &self.propagators[k];
            let mut block = dof_columns::<f64, D>(&props[k].inverse).transpose() * dw;
            if let Some((_, d_inverse)) = rates {
                block += dof_columns::<f64, D>(d_inverse).transpose() * w;
            }
            out.fixed_rows_mut::<D>(D * k).copy_from(&block);
            if k > 0 {
                let mut next = dy[k] + props[k].upstream.transpose() * dw;
                if let Some((dt, _)) = rates {
                    next += dt.transpose() * w;
                }
                dw = next;
                w = y[k] + props[k].upstream.transpose() * w;
            }
        }
        out
    }

    /// `d(X^(q) x)` for the real DOF vector `x` (`X = M`, `C/Q` or `K`).
    pub fn product(&self, operator: Operator, x: &DVector<f64>) -> DVector<f64> {
        let (u, du) = self.forward(x);
        let [mass, coriolis, stiffness] = self.products(x, &u, &du);
        match operator {
            Operator::Mass => mass,
            Operator::Coriolis => coriolis,
            Operator::Stiffness => stiffness,
        }
    }

    /// `[dM^(q) x, d(C^(q)/Q) x, dK^(q) x]` for the real DOF vector `x` and its forward sweep
    /// `(u, du)` from [`SystemRate::forward`] (shared by the three products and by the caller).
    pub fn products(&self, x: &DVector<f64>, u: &[Vector7], du: &[Vector7]) -> [DVector<f64>; 3] {
        let n = self.system.elements.len();
        let zeros = || vec![Vector7::zeros(); n + 1];
        let (mut y_m, mut dy_m, mut y_c, mut dy_c) = (zeros(), zeros(), zeros(), zeros());
        for (e, element) in self.system.elements.iter().enumerate() {
            let mut ue = SVector::<f64, 14>::zeros();
            let mut due = SVector::<f64, 14>::zeros();
            ue.fixed_rows_mut::<7>(0).copy_from(&u[e]);
            ue.fixed_rows_mut::<7>(7).copy_from(&u[e + 1]);
            due.fixed_rows_mut::<7>(0).copy_from(&du[e]);
            due.fixed_rows_mut::<7>(7).copy_from(&du[e + 1]);
            let (mut dye_m, mut dye_c) = (element.mass * due, element.coriolis_per_flow * due);
            if let Some(r) = &self.elements[e] {
                dye_m += r.mass * ue;
                dye_c += r.coriolis * ue;
            }
            let (ye_m, ye_c) = (element.mass * ue, element.coriolis_per_flow * ue);
            for (nodal, local) in [(&mut y_m, ye_m), (&mut dy_m, dye_m), (&mut y_c, ye_c), (&mut dy_c, dye_c)] {
                nodal[e] += local.fixed_rows::<7>(0);
                nodal[e + 1] += local.fixed_rows::<7>(7);
            }
        }
        // K: block-diagonal part dK_e x_e on the free deformations, and the last element
        // through the loop.
        let mut stiffness = DVector::<f64>::zeros(x.len());
        let d = self.system.transfer.axial.dofs_per_element();
        for (e, rates) in self.elements[..n - 1].iter().enumerate() {
            if let Some(r) = rates {
                let block = r.stiffness.view((6 - d, 6 - d), (d, d)) * x.rows(d * e, d);
                stiffness.rows_mut(d * e, d).copy_from(&block);
            }
        }
        let last = &self.system.elements[n - 1];
        let p = last.jacobian.fixed_columns::<7>(0).into_owned();
        let dk = self.elements[n - 1].as_ref().map_or(Matrix6::zeros(), |r| r.stiffness);
        let (dp, k) = (&self.last_closure, &last.stiffness);
        let (mut y_k, mut dy_k) = (zeros(), zeros());
        y_k[n - 1] = p.transpose() * k * p * u[n - 1];
        dy_k[n - 1] = (dp.transpose() * k * p + p.transpose() * dk * p + p.transpose() * k * dp) * u[n - 1]
            + p.transpose() * k * p * du[n - 1];
        stiffness += self.adjoint_rate(&y_k, &dy_k);
        [self.adjoint_rate(&y_m, &dy_m), self.adjoint_rate(&y_c, &dy_c), stiffness]
    }
}
