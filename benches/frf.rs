//! Timing goal of issue 3: all channels at 2000 lines for the default model in ≤ 2 ms on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use slipsim::frf::{FrfSolver, c64};
use slipsim::model::Model;

fn bench(c: &mut Criterion) {
    let model = Model::los_alamos();
    let solver = FrfSolver::new(&model).expect("default model");
    let lines: Vec<f64> = (1..=2000).map(|k| k as f64).collect();
    c.bench_function("transfer_functions 2000 lines (plan reused)", |b| {
        b.iter(|| {
            solver
                .transfer_functions("8", std::hint::black_box(&lines))
                .unwrap()
        })
    });
    let mut x = vec![c64::new(0.0, 0.0); solver.n_nodes()];
    c.bench_function("node responses 2000 lines, fast path", |b| {
        b.iter(|| {
            for &f in &lines {
                solver
                    .try_node_response_into(std::hint::black_box(f), &mut x)
                    .unwrap();
            }
        })
    });
    c.bench_function("node responses 2000 lines, direct LU", |b| {
        b.iter(|| {
            for &f in &lines {
                solver
                    .direct_response_into(std::hint::black_box(f), &mut x)
                    .unwrap();
            }
        })
    });
    c.bench_function("plan (FrfSolver::new)", |b| {
        b.iter(|| FrfSolver::new(std::hint::black_box(&model)).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
