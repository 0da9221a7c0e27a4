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
/// mode, the iteration ends on another eigenpair of the flowing tube (above the first at
/// 2000 kg/s); the drive mode is then found by counting (the gyroscopic Sturm count brackets the
/// lowest frequency, inverse iteration and full Newton give its pair): at 1000 kg/s, where the
/// iteration still finds it, and at 2000 kg/s, where it used to be refused, omega is the lowest
/// frequency of the dense Hermitian solve.
#[test]
fn a_flow_that_loses_the_drive_mode_is_counted_to_it() {
    let mut tube = common::fixture();
    for flow in [1000.0, 2000.0] {
        tube.fluid.mass_flow = flow;
        let found = coriolis::analysis::analyze(&tube, &coriolis::analysis::Options { mode_count: 1 })
            .unwrap_or_else(|e| panic!("{flow} kg/s: {e}"));
        let s = reduced_system(&tube.path.mesh(), &tube.material, &tube.fluid, tube.axial).expect("reduction");
        let m = s.matrices;
        let lowest = hermitian_frequencies(&m.mass, &(&m.coriolis_per_flow * flow), &m.stiffness)[0];
        assert!(common::relative(found.omega, lowest) < 1e-10, "{flow} kg/s: {} vs {lowest}", found.omega);
    }
}

/// A nearly straight planar tube (0.4 m straights about a 0.02-degree arc) whose out-of-plane and
/// in-plane modes are 4.4e-6 apart and exactly decoupled: at 40 kg/s the iteration from rest
/// ended on the in-plane mode, and the tube was refused, while its mirror image gave the drive
/// mode. Counted to it, both give the same pair.
#[test]
fn a_planar_tube_and_its_mirror_image_give_the_same_drive_mode_at_a_large_flow() {
    let text = |normal: &str| {
        format!(
            "[material]\nyoungs_modulus = 2.08e11\nshear_modulus = 8.0e10\ndensity = 8027.0\n\
             [fluid]\ndensity = 1000.0\nmass_flow = 40.0\n\
             [section]\nouter_diameter = 0.02\ninner_diameter = 0.018\n\
             [path]\nstart = [0, 0, 0]\ndirection = [0, 1, 0]\nnormal = {normal}\n\
             [[path.segment]]\nkind = \"straight\"\nlength = 0.4\nelements = 6\n\
             [[path.segment]]\nkind = \"arc\"\nradius = 10.0\nangle = 0.02\nelements = 4\n\
             [[path.segment]]\nkind = \"straight\"\nlength = 0.4\nelements = 6\n\
             [sensors]\nnodes = [3, 13]\ndirection = [0, 0, 1]\n[model]\naxial = \"flexible\"\n"
        )
    };
    let drive = |normal: &str| {
        let tube = coriolis::parse_tube(&text(normal), "nearly_straight.toml").expect("valid tube");
        let a = coriolis::analysis::analyze(&tube, &coriolis::analysis::Options::default())
            .unwrap_or_else(|e| panic!("normal {normal}: {e}"));
        let apart = common::relative(a.modes[1].omega, a.modes[0].omega);
        assert!(apart < 1e-5, "the test needs two close modes: {apart:e}");
        (a.omega, a.sensitivity)
    };
    let ((omega, z), (mirrored_omega, mirrored_z)) = (drive("[1, 0, 0]"), drive("[-1, 0, 0]"));
    assert!(common::relative(omega, mirrored_omega) < 1e-12, "{omega} against the mirror's {mirrored_omega}");
    assert!(common::relative(z, mirrored_z) < 1e-9, "{z} against the mirror's {mirrored_z}");
}

/// A straight tube's repeated drive frequency at a flow far beyond any meter's: with drive mode
/// 1 at 398 kg/s through 18 mm the iteration from rest ended at 53955 rad/s, on a mode with 29
/// frequencies below it, and with drive mode 2 at 293 kg/s at 1495 rad/s (the second bending
/// pair), and both were printed as the drive mode, because the count that confirms the drive
/// mode was skipped for a repeated frequency (and then allowed the partner above the pair as
/// well as below). It is counted now, the modes below the pair and at most its partner below the
/// pair found, and such a pair refused; at 100 kg/s, where omega has fallen 13 %, both members
/// are still accepted.
#[test]
fn a_repeated_drive_frequency_lost_by_the_flow_is_refused() {
    let text = |mode: usize, flow: f64| {
        format!(
            "[material]\nyoungs_modulus = 2.08e11\nshear_modulus = 8.0e10\ndensity = 8027.0\n\
             [fluid]\ndensity = 1000.0\nmass_flow = {flow:e}\n\
             [section]\nouter_diameter = 0.02\ninner_diameter = 0.018\n\
             [path]\nstart = [0, 0, 0]\ndirection = [0, 1, 0]\nnormal = [1, 0, 0]\n\
             [[path.segment]]\nkind = \"straight\"\nlength = 1.0\nelements = 16\n\
             [sensors]\nnodes = [4, 12]\ndirection = [1, 0, 0]\n[drive]\nmode = {mode}\n"
        )
    };
    for (mode, lost) in [(1, 398.1072), (2, 292.86)] {
        let mut tube = coriolis::parse_tube(&text(mode, lost), "straight.toml").expect("valid tube");
        match coriolis::analysis::analyze(&tube, &coriolis::analysis::Options::default()) {
            Err(coriolis::analysis::AnalysisError::DriveModeLost { below, omega, .. }) => {
                assert!(below > 1, "mode {mode}: {below} frequencies below {omega}");
            }
            other => panic!("mode {mode}: expected the lost drive mode to be refused, got {other:?}"),
        }
        tube.fluid.mass_flow = 100.0;
        let a = coriolis::analysis::analyze(&tube, &coriolis::analysis::Options::default()).expect("100 kg/s");
        assert!(a.drive_repeated, "the test needs a repeated drive frequency");
        assert!(common::relative(a.omega, a.modes[0].omega) > 0.1, "the flow must move omega: {}", a.omega);
    }
}

/// An imperfect straight tube (its middle node 0.1 mm off the line, its quarter node 0.03 mm
/// across it) has its two bending planes 5e-6 to 9e-6 of the frequency apart. At 0.3 kg/s the
/// simplified iteration stops contracting, and full Newton's steps stay at 1e-8 after it has
/// converged: the rounding of the matrices, amplified by the eigenvector's condition, with a
/// backward error of 1e-16. That iterate is taken (it used to be refused as "did not converge"),
/// on the chain operators, also beyond the 400 elements up to which the dense matrices could be
/// formed: omega is the lowest frequency of the dense Hermitian solve (at 32 elements), and z
/// continues the small-flow values as `z0 + a Q^2` (at 32 and 512 elements).
#[test]
fn a_close_partner_mode_leaves_full_newton_at_its_rounding_floor() {
    let text = |elements: usize, flow: f64| {
        let (quarter, middle) = (elements / 4, elements / 2);
        format!(
            "[material]\nyoungs_modulus = 2.08e11\nshear_modulus = 8.0e10\ndensity = 8027.0\n\
             [fluid]\ndensity = 1000.0\nmass_flow = {flow:e}\n\
             [section]\nouter_diameter = 0.02\ninner_diameter = 0.018\n\
             [path]\nstart = [0, 0, 0]\ndirection = [0, 0, 1]\nnormal = [1, 0, 0]\n\
             [[path.segment]]\nkind = \"straight\"\nlength = 1.0\nelements = {elements}\n\
             [sensors]\nnodes = [{quarter}, {}]\ndirection = [1, 0.2, 0]\n\
             [[shape.node]]\nindex = {middle}\noffset = [1e-4, 0, 0]\n\
             [[shape.node]]\nindex = {quarter}\noffset = [0, 3.125e-5, 0]\n",
            3 * quarter
        )
    };
    let solve = |elements: usize, flow: f64| {
        let tube = coriolis::parse_tube(&text(elements, flow), "imperfect_straight.toml").expect("valid tube");
        let result = coriolis::analysis::analyze(&tube, &coriolis::analysis::Options { mode_count: 2 })
            .unwrap_or_else(|e| panic!("{elements} elements, {flow} kg/s: {e}"));
        (tube, result)
    };
    for elements in [32, 512] {
        let (tube, large) = solve(elements, 0.3);
        let apart = common::relative(large.modes[1].omega, large.modes[0].omega);
        assert!(apart < 1e-5, "{elements} elements: the test needs a close partner mode: {apart:e} apart");
        if elements <= 32 {
            let s = reduced_system(&tube.path.mesh(), &tube.material, &tube.fluid, tube.axial).expect("reduction");
            let m = s.matrices;
            let lowest = hermitian_frequencies(&m.mass, &(&m.coriolis_per_flow * 0.3), &m.stiffness)[0];
            assert!(common::relative(large.omega, lowest) < 1e-11, "{} vs {lowest}", large.omega);
        }
        let [z0, z1, z3] = [0.001, 0.1, 0.3].map(|flow| solve(elements, flow).1.sensitivity);
        // z - z0 grows as Q^2 (to 1e-4 at these flows): 9 times from 0.1 to 0.3 kg/s.
        let (rise, predicted) = (z3 - z0, 9.0 * (z1 - z0));
        assert!(predicted.abs() > 1e-7 * z0, "{elements} elements: the flow must move z: {predicted:e}");
        let off = (rise - predicted).abs() / predicted.abs();
        assert!(off < 1e-2, "{elements} elements: z rises {rise:e}, Q^2 predicts {predicted:e}");
    }
}

/// A nearly straight spatial tube (two 0.01-degree arcs of 1 km radius, the second rolled by 90
/// degrees) has its two lowest modes 1.4e-6 apart, and at 50 kg/s the flow mixes them: full
/// Newton's steps halve from order 1 for a dozen iterations. On 640 elements the backward error
/// was already below its tolerance there (the norm of `K` grows as the elements shorten), and
/// an iterate far from any eigenpair was printed: z = 0.23 rad s/kg against 8.05e-3. The
/// rounding floor is now taken only at steps below 1e-4; 80 and 640 elements agree.
#[test]
fn a_fine_mesh_does_not_pass_off_a_mixture_of_two_close_modes_as_the_drive_mode() {
    let drive = |per_segment: usize| {
        let tube = common::nearly_straight_spatial(per_segment, 50.0, "flexible");
        coriolis::analysis::analyze(&tube, &coriolis::analysis::Options { mode_count: 2 })
            .unwrap_or_else(|e| panic!("{per_segment} elements a segment: {e}"))
    };
    let (coarse, fine) = (drive(16), drive(128));
    let apart = common::relative(coarse.modes[1].omega, coarse.modes[0].omega);
    assert!(apart < 1e-5, "the test needs two close modes: {apart:e}");
    assert!(common::relative(fine.omega, coarse.omega) < 1e-7, "omega {} against {}", fine.omega, coarse.omega);
    let z = common::relative(fine.sensitivity, coarse.sensitivity);
    assert!(z < 1e-6, "z {} against {}: {z:e} apart", fine.sensitivity, coarse.sensitivity);
}
