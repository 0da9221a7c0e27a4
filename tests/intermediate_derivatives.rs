//! Each intermediate hand-derived rate against dual numbers through the same generic code, on a
//! spatial tube: the transfer functions (eq. 11), the products of M^(q), C^(q), K^(q) (eq. 14)
//! with a vector, and the eigenvalue and eigenvector by Nelson's method (section 3.4.2).

mod common;
use coriolis::analysis::{analyze_with_state, reduced_system, Options, ReducedSystem};
use coriolis::modal::gyroscopic::{refine, Eigenpair};
use coriolis::sensitivity::nelson::EigenDerivative;
use coriolis::sensitivity::shape_rates::ShapeRate;
use coriolis::sensitivity::system_rates::{Operator, SystemRate};
use coriolis::sensitivity::Parameter;
use nalgebra::{Complex, DMatrix, DVector};
use num_dual::Dual64;

const PARAMETERS: [&str; 6] =
    ["node.5.y", "node.7.rot_x", "segment.1.roll", "segment.2.angle", "segment.0.length", "outer_diameter"];

/// The reduced system on dual numbers seeded on `parameter`.
fn dual_system(tube: &coriolis::Tube<f64>, parameter: &Parameter) -> ReducedSystem<Dual64> {
    let mesh = parameter.shaped_mesh(tube, Dual64::new(0.0, 1.0));
    reduced_system(&mesh, &tube.material, &tube.fluid, tube.axial).expect("dual reduction")
}

fn close(hand: &DVector<f64>, dual: &DVector<f64>, what: &str) {
    let scale = dual.amax().max(1e-300);
    assert!((hand - dual).amax() <= 1e-9 * scale, "{what}: |hand - dual| = {:e} of {scale:e}", (hand - dual).amax());
}

#[test]
fn transfer_and_matrix_rates_match_dual_numbers() {
    let tube = common::spatial_tube();
    let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let x = DVector::from_fn(state.transfer.dofs(), |i, _| ((i * 7 % 11) as f64 - 5.0) / 5.0);
    for name in PARAMETERS {
        let parameter = Parameter::parse(name, &tube).expect("name");
        let shape = ShapeRate::new(&tube, &analysis.mesh, &parameter);
        let rate = SystemRate::new(&tube, &analysis.mesh, state.chain(), &shape);
        let dual = dual_system(&tube, &parameter);
        let eps = |m: &DMatrix<Dual64>| m.map(|d| d.eps);
        // dF^(u)/dq applied to x: the rates of the nodal motion.
        let nodal = dual.transfer.nodal_motion(&x.map(Dual64::from));
        let hand_nodal = rate.forward(&x).1;
        let flatten = |v: Vec<DVector<f64>>| {
            DVector::from_iterator(v.len() * 7, v.into_iter().flat_map(|u| u.data.as_vec().clone()))
        };
        close(
            &flatten(hand_nodal.iter().map(|u| DVector::from_column_slice(u.as_slice())).collect()),
            &flatten(nodal.iter().map(|u| DVector::from_fn(7, |i, _| u[i].eps)).collect()),
            &format!("{name}: dDF x"),
        );
        let m = &dual.matrices;
        for (operator, matrix, what) in [
            (Operator::Mass, &m.mass, "dM x"),
            (Operator::Coriolis, &m.coriolis_per_flow, "dC x"),
            (Operator::Stiffness, &m.stiffness, "dK x"),
        ] {
            close(&rate.product(operator, &x), &(eps(matrix) * &x), &format!("{name}: {what}"));
        }
    }
}

#[test]
fn nelson_eigenpair_rates_match_dual_newton() {
    let tube = common::spatial_tube();
    let (_, state) = analyze_with_state(&tube, tube.path.mesh(), &Options::default()).expect("analysis");
    let flow = tube.fluid.mass_flow;
    // Nelson's method on the chain operators; the dual numbers run on the dense matrices.
    let nelson = EigenDerivative::new(state.chain(), flow, &state.pair, false).expect("regular");
    for name in PARAMETERS {
        let parameter = Parameter::parse(name, &tube).expect("name");
        let dual = dual_system(&tube, &parameter);
        let m = &dual.matrices;
        let damping = &m.coriolis_per_flow * Dual64::from(flow);
        let lift = |c: &Complex<f64>| Complex::new(Dual64::from(c.re), Dual64::from(c.im));
        let guess = Eigenpair { eigenvalue: lift(&state.pair.eigenvalue), vector: state.pair.vector.map(|c| lift(&c)) };
        let exact = refine(&m.mass, &damping, &m.stiffness, guess).expect("dual Newton");
        // Hand: Nelson's method fed with the matrix rates.
        let (s, v) = (state.pair.eigenvalue, &state.pair.vector);
        let rate = |a: &DMatrix<Dual64>| a.map(|d| d.eps);
        let apply = |a: &DMatrix<f64>| {
            let (re, im) = (a * v.map(|c| c.re), a * v.map(|c| c.im));
            DVector::from_fn(v.len(), |i, _| Complex::new(re[i], im[i]))
        };
        let dm_v = apply(&rate(&m.mass));
        let da_v = &dm_v * (s * s) + apply(&rate(&damping)) * s + apply(&rate(&m.stiffness));
        let (ds, dv) = nelson.derivative(&dm_v, &da_v);
        let dual_ds = Complex::new(exact.eigenvalue.re.eps, exact.eigenvalue.im.eps);
        // 1e-9 relative, plus an absolute 1e-11 |s| per unit parameter: about a thousand times the
        // rounding of s itself, for rates that cancel (a roll that turns the tube about the axis of
        // its straight inlet leg leaves omega unchanged: both paths then return rounding noise).
        let tolerance = 1e-9 * dual_ds.norm() + 1e-11 * s.norm();
        assert!((ds - dual_ds).norm() <= tolerance, "{name}: ds {ds} vs {dual_ds}");
        let dual_dv = exact.vector.map(|c| Complex::new(c.re.eps, c.im.eps));
        let gap = (&dv - &dual_dv).map(|c| c.norm()).max();
        let size = dual_dv.map(|c| c.norm()).max();
        let v_size = v.map(|c| c.norm()).max();
        assert!(gap <= 1e-8 * size + 1e-11 * v_size, "{name}: |dv - dual| = {gap:e} of {size:e}");
        assert!(exact.eigenvalue.re.re.abs() < 1e-9 * s.norm());
    }
}
