//! Properties of the reduced equations of motion (eq. 14) on the U-tube and on a 3D tube:
//! M and K symmetric positive definite, C skew-symmetric (the per-element matrices are not: the
//! interior boundary terms cancel in assembly and the clamped ends drop out). Each property is
//! checked in both axial models (`eps_1` fixed, the paper's, or a DOF).

mod common;
use coriolis::analysis::{reduced_system, ReducedSystem};
use coriolis::Axial;
use nalgebra::DMatrix;

const MODELS: [Axial; 2] = [Axial::Rigid, Axial::Flexible];

fn spatial_tube_mesh() -> coriolis::geometry::Mesh<f64> {
    common::spatial_tube().path.mesh()
}

fn check(m: &DMatrix<f64>, c: &DMatrix<f64>, k: &DMatrix<f64>) {
    let norm = |a: &DMatrix<f64>| a.abs().max();
    assert!(norm(&(m - m.transpose())) <= 1e-12 * norm(m), "M symmetric");
    assert!(norm(&(k - k.transpose())) <= 1e-12 * norm(k), "K symmetric");
    assert!(norm(&(c + c.transpose())) <= 1e-12 * norm(c), "C skew: {}", norm(&(c + c.transpose())) / norm(c));
    assert!(m.clone().cholesky().is_some(), "M positive definite");
    assert!(k.clone().cholesky().is_some(), "K positive definite");
}

#[test]
fn utube_matrices_have_the_structure_of_a_gyroscopic_system() {
    let tube = common::fixture();
    for axial in MODELS {
        let ReducedSystem { matrices: s, .. } =
            reduced_system(&tube.path.mesh(), &tube.material, &tube.fluid, axial).expect("reduction");
        check(&s.mass, &s.coriolis_per_flow, &s.stiffness);
    }
}

#[test]
fn spatial_tube_matrices_have_the_structure_of_a_gyroscopic_system() {
    let (material, fluid, _) = common::steel_and_water();
    for axial in MODELS {
        let ReducedSystem { elements, matrices: s, .. } =
            reduced_system(&spatial_tube_mesh(), &material, &fluid, axial).expect("reduction");
        check(&s.mass, &s.coriolis_per_flow, &s.stiffness);
        // Each element's own Coriolis matrix is not skew (only the assembly is).
        let g = &elements[3].coriolis_per_flow;
        assert!((g + g.transpose()).abs().max() > 1e-3 * g.abs().max());
    }
}

#[test]
fn kinetic_energy_of_the_reduced_mass_matches_the_nodal_one() {
    // M^(q) = DF^T M^(x) DF: the kinetic energy of any DOF velocity is the same both ways.
    let tube = common::fixture();
    for axial in MODELS {
        let ReducedSystem { elements, transfer, matrices: s } =
            reduced_system(&tube.path.mesh(), &tube.material, &tube.fluid, axial).expect("reduction");
        let qdot = nalgebra::DVector::from_fn(s.mass.nrows(), |i, _| ((i * 7 % 11) as f64 - 5.0) * 0.1);
        let udot = &transfer.nodal_matrix() * &qdot;
        let nodal: f64 = elements
            .iter()
            .enumerate()
            .map(|(e, el)| {
                let ue = udot.rows(7 * e, 14);
                (ue.transpose() * el.mass * ue)[0]
            })
            .sum();
        let reduced = (qdot.transpose() * &s.mass * &qdot)[0];
        assert!(common::relative(reduced, nodal) < 1e-12, "{axial:?}");
    }
}

#[test]
fn transfer_functions_satisfy_the_linearized_kinematics() {
    // For any DOF rate q: element e < n-1 has deformation rates [0, q_e] (rigid) or q_e
    // (flexible), every free node keeps |lambda| = 1 to first order, and the clamped end nodes
    // stay put.
    let tube = common::fixture();
    let mesh = tube.path.mesh();
    for axial in MODELS {
        let ReducedSystem { elements, transfer, .. } =
            reduced_system(&mesh, &tube.material, &tube.fluid, axial).expect("reduction");
        let d = axial.dofs_per_element();
        assert_eq!(transfer.dofs(), d * (elements.len() - 1));
        let q = nalgebra::DVector::from_fn(transfer.dofs(), |i, _| ((i * 5 % 13) as f64 - 6.0) * 0.01);
        let u = &transfer.nodal_matrix() * &q;
        let n = elements.len();
        for (e, element) in elements[..n - 1].iter().enumerate() {
            let rates = element.jacobian * u.rows(7 * e, 14);
            for i in 0..6 {
                let expected = if i + d < 6 { 0.0 } else { q[d * e + i + d - 6] };
                assert!((rates[i] - expected).abs() < 1e-13, "{axial:?}, element {e}: eps_{} rate", i + 1);
            }
        }
        for (node, nd) in mesh.nodes.iter().enumerate().skip(1).take(n - 1) {
            assert!(nd.euler.dot(&u.rows(7 * node + 3, 4)).abs() < 1e-13, "node {node}: Euler norm rate");
        }
        assert_eq!(u.rows(0, 7).amax(), 0.0);
        assert_eq!(u.rows(7 * n, 7).amax(), 0.0);
        let last = elements[n - 1].jacobian * u.rows(7 * (n - 1), 14);
        assert!((last - &transfer.last_element * &q).amax() < 1e-12);
    }
}

#[test]
fn composite_sweep_equals_the_dense_triple_products() {
    // M^(q) and C^(q) from the O(n^2) sweep against DF^T X^(x) DF with the dense DF and the
    // assembled nodal matrices, on a 3D tube (C^(x) is not symmetric, so both halves count).
    let (material, fluid, _) = common::steel_and_water();
    for axial in MODELS {
        let ReducedSystem { elements, transfer, matrices } =
            reduced_system(&spatial_tube_mesh(), &material, &fluid, axial).expect("reduction");
        let df = transfer.nodal_matrix();
        let size = df.nrows();
        for (reduced, pick) in [(&matrices.mass, 0), (&matrices.coriolis_per_flow, 1)] {
            let mut nodal = DMatrix::<f64>::zeros(size, size);
            for (e, el) in elements.iter().enumerate() {
                let x = if pick == 0 { el.mass } else { el.coriolis_per_flow };
                let mut view = nodal.view_mut((7 * e, 7 * e), (14, 14));
                view += x;
            }
            let dense = df.transpose() * nodal * &df;
            assert!((reduced - &dense).abs().max() <= 1e-12 * dense.abs().max(), "{axial:?}, matrix {pick}");
        }
    }
}

#[test]
fn adjoint_sweep_is_the_transpose_of_the_forward_sweep() {
    let (material, fluid, _) = common::steel_and_water();
    for axial in MODELS {
        let ReducedSystem { transfer, .. } =
            reduced_system(&spatial_tube_mesh(), &material, &fluid, axial).expect("reduction");
        let df = transfer.nodal_matrix();
        let y: Vec<nalgebra::SVector<f64, 7>> =
            (0..df.nrows() / 7).map(|j| nalgebra::SVector::from_fn(|i, _| ((7 * j + i) % 5) as f64 - 2.0)).collect();
        let stacked = nalgebra::DVector::from_fn(df.nrows(), |i, _| y[i / 7][i % 7]);
        let reference = df.transpose() * stacked;
        assert!((transfer.adjoint(&y) - &reference).amax() <= 1e-12 * reference.amax(), "{axial:?}");
    }
}

/// The chain operators (products by sweeps, the O(n) shifted solve and its Sturm count) against
/// the dense matrices of eq. (14), on the U-tube and on a 3D tube.
#[test]
fn chain_operators_match_the_dense_matrices() {
    use coriolis::assembly::ChainSystem;
    let (material, fluid, _) = common::steel_and_water();
    let utube = common::fixture();
    for (mesh, axial) in
        [utube.path.mesh(), spatial_tube_mesh()].into_iter().flat_map(|m| MODELS.map(|a| (m.clone(), a)))
    {
        let ReducedSystem { elements, transfer, matrices: s } =
            reduced_system(&mesh, &material, &fluid, axial).expect("reduction");
        let chain = ChainSystem { elements: &elements, transfer: &transfer };
        let n = s.mass.nrows();
        let q = nalgebra::DVector::from_fn(n, |i, _| ((i * 13 % 17) as f64 - 8.0) * 0.1);
        let close = |a: &nalgebra::DVector<f64>, b: &nalgebra::DVector<f64>| (a - b).amax() <= 1e-12 * b.amax();
        assert!(close(&chain.mass_times(&q), &(&s.mass * &q)), "M q");
        assert!(close(&chain.coriolis_per_flow_times(&q), &(&s.coriolis_per_flow * &q)), "C q");
        assert!(close(&chain.stiffness_times(&q), &(&s.stiffness * &q)), "K q");
        // Independent reference for the spectrum: nalgebra on L^-1 K L^-T with M = L L^T.
        let l_inv = s.mass.clone().cholesky().expect("M positive definite").l().try_inverse().expect("invertible");
        let mut lambdas: Vec<f64> =
            (&l_inv * &s.stiffness * l_inv.transpose()).symmetric_eigenvalues().iter().copied().collect();
        lambdas.sort_by(f64::total_cmp);
        for (below, sigma) in [
            (0, 0.0),
            (0, 0.5 * lambdas[0]),
            (1, 0.5 * (lambdas[0] + lambdas[1])),
            (5, 0.5 * (lambdas[4] + lambdas[5])),
        ] {
            let solver = chain.shifted(sigma).expect("sigma is not an eigenvalue");
            assert_eq!(solver.eigenvalues_below(), below, "Sturm count at sigma = {sigma}");
            let x = solver.solve(&q);
            let a = &s.stiffness - &s.mass * sigma;
            let residual = &a * &x - &q;
            assert!(residual.amax() <= 1e-9 * q.amax(), "solve at sigma = {sigma}: residual {:e}", residual.amax());
        }
    }
}
