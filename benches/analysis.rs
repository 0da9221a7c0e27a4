//! Full analysis (parsed tube -> omega and z) of the U-tube fixture and of finer meshes of it,
//! with a baseline measured in the same run: one dense symmetric EVD (faer) of the fixture's
//! size (75 x 75), so that figures can be read as ratios independent of the machine. Run the
//! analysis groups alone with `cargo bench --bench analysis -- "baseline|analyze"`.

use coriolis::{analyze, load_tube, Options, Tube};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;

fn utube(factor: usize) -> Tube<f64> {
    let path = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml"));
    let mut tube = load_tube(path).expect("fixture loads");
    for segment in &mut tube.path.segments {
        segment.elements *= factor;
    }
    let n: usize = tube.path.segments.iter().map(|s| s.elements).sum();
    tube.sensors.nodes = [2 * factor, n - 2 * factor];
    tube
}

fn baseline(c: &mut Criterion) {
    let n = 75;
    let a = faer::Mat::<f64>::from_fn(n, n, |i, j| {
        1.0 / (1.0 + (i as f64 - j as f64).abs()) + if i == j { 4.0 } else { 0.0 }
    });
    c.bench_function("baseline/dense_evd_75", |b| {
        b.iter(|| black_box(&a).self_adjoint_eigen(faer::Side::Lower).expect("evd"))
    });
}

/// `analyze` (the chain solver) to omega and z alone (`mode_count = 1`, the drive mode) and with
/// the default list of 6 modes, and the stateful analysis that the sensitivities start from.
fn full_analysis(c: &mut Criterion) {
    use coriolis::analysis::analyze_with_state;
    let mut group = c.benchmark_group("analyze");
    group.sample_size(20);
    for factor in [1, 4, 16] {
        let tube = utube(factor);
        let elements: usize = tube.path.segments.iter().map(|s| s.elements).sum();
        for (name, modes) in [("omega_and_z", 1), ("with_6_modes", 6)] {
            let options = Options { mode_count: modes };
            group.bench_with_input(BenchmarkId::new(name, elements), &tube, |b, tube| {
                b.iter(|| analyze(black_box(tube), &options).expect("analysis"))
            });
        }
        group.bench_with_input(BenchmarkId::new("with_state", elements), &tube, |b, tube| {
            b.iter(|| analyze_with_state(black_box(tube), tube.path.mesh(), &Options::default()).expect("analysis"))
        });
    }
    group.finish();
}

/// The derivatives of omega and z to every shape parameter of the fixture (103 parameters),
/// three ways (the hand-derived one in its adjoint form, the production path, and in its forward
/// form, one sweep per parameter), against one analysis measured in the same group.
fn gradient(c: &mut Criterion) {
    use coriolis::analysis::analyze_with_state;
    use coriolis::sensitivity::dual::dual_derivative;
    use coriolis::sensitivity::finite_difference::central_difference;
    use coriolis::sensitivity::hand::HandSensitivity;
    use coriolis::sensitivity::shape_rates::ShapeRate;
    use coriolis::sensitivity::Parameter;
    let tube = utube(1);
    let parameters = Parameter::all(&tube);
    let options = Options { mode_count: 1 };
    let mut group = c.benchmark_group("gradient_103_parameters");
    group.sample_size(10);
    group.bench_function("one_analysis", |b| {
        b.iter(|| analyze_with_state(&tube, tube.path.mesh(), &options).expect("analysis"))
    });
    // The adjoint form: one mesh gradient each of omega and z, then a dot product per parameter.
    let adjoint = |tube: &Tube<f64>, analysis: &coriolis::Analysis, state: &coriolis::analysis::DriveState| {
        let hand =
            HandSensitivity::new(tube, analysis, state, analysis.phase_difference.signum()).expect("derivatives");
        let g = hand.mesh_gradients(&[], false);
        parameters
            .iter()
            .map(|p| {
                let shape = ShapeRate::new(tube, &analysis.mesh, p);
                (g.omega.along(&shape), g.z.along(&shape))
            })
            .collect::<Vec<_>>()
    };
    group.bench_function("hand", |b| {
        b.iter(|| {
            let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &options).expect("analysis");
            adjoint(&tube, &analysis, &state)
        })
    });
    group.bench_function("hand_given_the_analysis", |b| {
        let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &options).expect("analysis");
        b.iter(|| adjoint(&tube, &analysis, &state))
    });
    group.bench_function("hand_forward_one_sweep_per_parameter", |b| {
        let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &options).expect("analysis");
        b.iter(|| {
            let hand = HandSensitivity::new(&tube, &analysis, &state, analysis.phase_difference.signum())
                .expect("derivatives");
            parameters.iter().map(|p| hand.derivative(p)).collect::<Vec<_>>()
        })
    });
    group.bench_function("dual", |b| {
        b.iter(|| {
            let (analysis, state) = analyze_with_state(&tube, tube.path.mesh(), &options).expect("analysis");
            let sign = analysis.phase_difference.signum();
            parameters.iter().map(|p| dual_derivative(&tube, &state, p, sign).expect("dual")).collect::<Vec<_>>()
        })
    });
    group.bench_function("central_differences", |b| {
        let values = |a: &coriolis::Analysis| vec![a.omega, a.sensitivity];
        b.iter(|| {
            parameters
                .iter()
                .map(|p| central_difference(&tube, p, 1e-6, &options, &values).expect("fd"))
                .collect::<Vec<_>>()
        })
    });
    group.finish();
}

/// The gradient of every criterion to every parameter (`analyze --gradients`), analysis included,
/// against the fast analysis to omega and z of the same mesh and the stateful analysis (6 modes,
/// shapes to rounding) that it starts from, at 1x, 16x and 64x the fixture's mesh.
fn all_criteria(c: &mut Criterion) {
    use coriolis::analysis::analyze_with_state;
    use coriolis::report::run::{analyze_report, AnalyzeRequest};
    let mut group = c.benchmark_group("gradient_all_criteria");
    group.sample_size(10);
    for factor in [1, 16, 64] {
        let tube = utube(factor);
        let elements: usize = tube.path.segments.iter().map(|s| s.elements).sum();
        group.bench_with_input(BenchmarkId::new("analysis_omega_and_z", elements), &tube, |b, tube| {
            b.iter(|| analyze(black_box(tube), &Options { mode_count: 1 }).expect("analysis"))
        });
        group.bench_with_input(BenchmarkId::new("stateful_analysis", elements), &tube, |b, tube| {
            b.iter(|| analyze_with_state(tube, tube.path.mesh(), &Options::default()).expect("analysis"))
        });
        let request = AnalyzeRequest { gradients: true, ..AnalyzeRequest::default() };
        group.bench_with_input(BenchmarkId::new("all_parameters", elements), &tube, |b, tube| {
            b.iter(|| analyze_report(tube, &request, &mut |_| ()).expect("gradient"))
        });
    }
    group.finish();
}

criterion_group!(benches, baseline, full_analysis, gradient, all_criteria);
criterion_main!(benches);
