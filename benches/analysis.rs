//! Full analysis (parsed tube -> omega and z) of the U-tube fixture and of finer meshes of it.

use coriolis::{analyze, load_tube, Options, Tube};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;

fn utube(elements_per_leg: usize) -> Tube<f64> {
    let mut tube =
        load_tube(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/sultan_hemp_utube.toml")))
            .expect("fixture loads");
    let scale = elements_per_leg as f64 / 2.0;
    for segment in &mut tube.path.segments {
        segment.elements = (segment.elements as f64 * scale) as usize;
    }
    let n: usize = tube.path.segments.iter().map(|s| s.elements).sum();
    tube.sensors.nodes = [elements_per_leg, n - elements_per_leg];
    tube
}

fn full_analysis(c: &mut Criterion) {
    let mut group = c.benchmark_group("analyze");
    group.sample_size(10);
    for per_leg in [2, 8, 32] {
        let tube = utube(per_leg);
        let elements: usize = tube.path.segments.iter().map(|s| s.elements).sum();
        group.bench_with_input(BenchmarkId::new("elements", elements), &tube, |b, tube| {
            b.iter(|| analyze(black_box(tube), &Options::default()).expect("analysis"))
        });
    }
    group.finish();
}

criterion_group!(benches, full_analysis);
criterion_main!(benches);
