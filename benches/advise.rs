//! The advisor's default candidate set (12 locations × 81 control sets) on the default model;
//! issue 8 asks for ≤ 5 s.

use criterion::{Criterion, criterion_group, criterion_main};
use slipsim::model::Model;
use slipsim::study::advise::{AdviseParams, advise};

fn bench(c: &mut Criterion) {
    let model = Model::los_alamos();
    let params = AdviseParams::default();
    let mut g = c.benchmark_group("advise");
    g.sample_size(10);
    g.bench_function("default_candidates", |b| {
        b.iter(|| advise(&model, &Default::default(), &params).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
