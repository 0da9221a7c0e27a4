//! The drive eigenpair is exact at any flow the model is valid for: at a flow large enough to
//! shift the frequency visibly, the fast simplified-Newton solver, full Newton and an
//! independent dense solve of the Hermitian form (`B = diag(M, K) = L L^T`,
//! `H = i L^-1 [[-C, -K], [K, 0]] L^-T`, eigenvalues `+-omega`) all agree.

mod common;
use coriolis::analysis::{reduced_system, ReducedSystem};
use coriolis::assembly::ChainSystem;
use coriolis::modal::gyroscopic::{drive_eigenpair, drive_shift, refine, ChainOperators, DenseOperators, Eigenpair};
use coriolis::modal::undamped::undamped_modes;
use faer::{c64, Mat, Side};
use nalgebra::{Complex, DMatrix};

/// All |omega| of the gyroscopic problem, ascending, by a dense Hermitian eigen solve.
fn hermitian_frequencies(m: &DMatrix<f64>, c: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    let b = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => m[(i, j)],
        (false, false) => k[(i - n, j - n)],
        _ => 0.0,
    });
    let a = Mat::<f64>::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => -c[(i, j)],
        (true, false) => -k[(i, j - n)],
        (false, true) => k[(i - n, j)],
        (false, false) => 0.0,
    });
    let l = b.llt(Side::Lower).expect("B positive definite").L().to_owned();
    let mut l_inv = Mat::<f64>::identity(2 * n, 2 * n);
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l.as_ref(), l_inv.as_mut(), faer::Par::Seq);
    let skew = &l_inv * &a * l_inv.transpose();
    let h = Mat::<c64>::from_fn(2 * n, 2 * n, |i, j| c64::new(0.0, skew[(i, j)]));
    let mut omegas: Vec<f64> = h.self_adjoint_eigenvalues(Side::Lower).expect("evd").iter().map(|x| x.abs()).collect();
    omegas.sort_by(f64::total_cmp);
    omegas
}

#[test]
fn all_three_solvers_agree_at_a_large_flow() {
    let tube = common::fixture();
    let ReducedSystem { elements, transfer, matrices: s } =
        reduced_system(&tube.path.mesh(), &tube.material, &tube.fluid, tube.axial).expect("reduction");
    let flow = 400.0; // kg/s: far beyond a meter's range, enough to shift omega visibly
    let c = &s.coriolis_per_flow * flow;
    let modes = undamped_modes(&s.mass, &s.stiffness, 2).expect("modes");
    let omega0 = modes.omegas[0];
    let start = Eigenpair {
        eigenvalue: Complex::new(0.0, omega0),
        vector: modes.shapes.column(0).map(|x| Complex::new(x, 0.0)),
    };
    let sigma = drive_shift(omega0);
    // Simplified Newton twice: on the dense matrices with a dense LU, and on the chain operators
    // with the O(n) shifted solve.
    let dense_lu = (&s.stiffness - &s.mass * sigma).lu();
    let dense_operators = DenseOperators { mass: &s.mass, damping: &c, stiffness: &s.stiffness };
    let fast = drive_eigenpair(&dense_operators, |f| dense_lu.solve(f).expect("regular"), omega0, &start)
        .expect("simplified Newton");
    let chain = ChainSystem { elements: &elements, transfer: &transfer };
    let solver = chain.shifted(sigma).expect("regular");
    let on_chain = drive_eigenpair(
        &ChainOperators { chain, mass_flow: flow, moved: &[], shift: 0.0 },
        |f| solver.solve(f),
        omega0,
        &start,
    )
    .expect("simplified Newton on the chain");
    let guess = Eigenpair {
        eigenvalue: Complex::new(0.0, modes.omegas[0]),
        vector: modes.shapes.column(0).map(|x| Complex::new(x, 0.0)),
    };
    let full = refine(&s.mass, &c, &s.stiffness, guess).expect("full Newton");
    let dense = hermitian_frequencies(&s.mass, &c, &s.stiffness)[0];
    let shift = common::relative(dense, modes.omegas[0]);
    assert!(shift > 1e-5, "the flow must matter for this test: shift {shift:e}");
    assert!(common::relative(fast.eigenvalue.im, dense) < 1e-10, "fast {} vs dense {dense}", fast.eigenvalue.im);
    assert!(common::relative(full.eigenvalue.im, dense) < 1e-10, "full {} vs dense {dense}", full.eigenvalue.im);
    assert!(fast.eigenvalue.re.abs() < 1e-9 * dense, "a conservative system has s = i omega");
    assert!(
        common::relative(on_chain.eigenvalue.im, dense) < 1e-10,
        "chain {} vs dense {dense}",
        on_chain.eigenvalue.im
    );
    for (name, pair) in [("dense", &fast), ("chain", &on_chain)] {
        let gap = (&pair.vector - &full.vector).camax();
        assert!(gap < 1e-8 * pair.vector.camax(), "{name}: eigenvectors differ by {gap:e}");
    }
}

/// The gyroscopic Sturm count of the chain (the negative pivots of `K - w^2 M + i w Q C1`)
/// numbers the frequencies of the flowing tube that the dense Hermitian solve finds, at flows
/// that lower the drive frequency by 4 % and by 27 %, where the real part alone would count
/// the undamped frequencies instead.
#[test]
fn the_gyroscopic_sturm_count_numbers_the_frequencies_of_the_flowing_tube() {
    let tube = common::fixture();
    let ReducedSystem { elements, transfer, matrices: s } =
        reduced_system(&tube.path.mesh(), &tube.material, &tube.fluid, tube.axial).expect("reduction");
    let chain = ChainSystem { elements: &elements, transfer: &transfer };
    let undamped = undamped_modes(&s.mass, &s.stiffness, 1).expect("modes").omegas[0];
    for flow in [300.0, 1000.0] {
        let dense = hermitian_frequencies(&s.mass, &(&s.coriolis_per_flow * flow), &s.stiffness);
        // Each frequency appears as +-omega: take every other one.
        let omegas: Vec<f64> = dense.iter().step_by(2).copied().take(6).collect();
        assert!(omegas[0] < 0.97 * undamped, "{flow} kg/s must lower the drive frequency: {}", omegas[0]);
        for (k, pair) in omegas.windows(2).enumerate() {
            let between = 0.5 * (pair[0] + pair[1]);
            let count = chain.gyroscopic_frequencies_below(between, flow).expect("regular");
            assert_eq!(count, k + 1, "{flow} kg/s: frequencies below {between} rad/s (dense: {omegas:?})");
        }
        let first = chain.gyroscopic_frequencies_below(0.99 * omegas[0], flow).expect("regular");
        assert_eq!(first, 0, "{flow} kg/s: none below the lowest, {}", omegas[0]);
    }
}

/// Past the flow at which the drive iteration from the undamped mode still finds the drive
/// mode, `analyze` refuses the pair it found (another mode of the flowing tube, above the
/// first) instead of reporting it as the drive mode; below it, the drive frequency is the
/// lowest of the dense Hermitian solve.
#[test]
fn a_flow_that_loses_the_drive_mode_is_refused() {
    let mut tube = common::fixture();
    tube.fluid.mass_flow = 1000.0;
    let found = coriolis::analysis::analyze(&tube, &coriolis::analysis::Options { mode_count: 1 }).expect("1000 kg/s");
    let s = reduced_system(&tube.path.mesh(), &tube.material, &tube.fluid, tube.axial).expect("reduction").matrices;
    let lowest = hermitian_frequencies(&s.mass, &(&s.coriolis_per_flow * 1000.0), &s.stiffness)[0];
    assert!(common::relative(found.omega, lowest) < 1e-10, "{} vs {lowest}", found.omega);
    tube.fluid.mass_flow = 2000.0;
    match coriolis::analysis::analyze(&tube, &coriolis::analysis::Options { mode_count: 1 }) {
        Err(coriolis::analysis::AnalysisError::DriveModeLost { mode: 1, below, omega, .. }) => {
            assert!(below > 0, "{below} frequencies below {omega}");
        }
        other => panic!("2000 kg/s: expected the drive mode to be refused, got {other:?}"),
    }
}
