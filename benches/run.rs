//! The 5-minute default test (Table 4.4, control at 8, the embedded default model) through
//! `run_test`, on one thread (issue 6: goal ≤ 0.3 s wall, ≥ 1000× real time). The setup (model,
//! spec) is outside the timed part; the run itself — pre-test, level schedule, 5 minutes at full
//! level and the transfer-function measurement — is inside. Criterion's throughput is in
//! simulated seconds of test (elements = simulated seconds, printed once before measuring).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use slipsim::control::{RunOptions, TestSpec, run_test};
use slipsim::model::Model;

fn bench(c: &mut Criterion) {
    let model = Model::los_alamos();
    let spec = TestSpec::table_4_4(&model);
    let opts = RunOptions::default();
    let once = run_test(&model, &spec, &opts, |_| {}).expect("default run");
    eprintln!(
        "default run: {:?}, {} loops, {:.1} s simulated in {:.3} s wall ({:.0}x real time)",
        once.status,
        once.loops.len(),
        once.simulated_s,
        once.wall_s,
        once.simulated_s / once.wall_s
    );
    let mut g = c.benchmark_group("run");
    g.throughput(Throughput::Elements(once.simulated_s.round() as u64));
    g.sample_size(10);
    g.bench_function("table 4.4, control 8", |b| {
        b.iter(|| run_test(&model, &spec, &opts, |_| {}).expect("default run"))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend finds no system font on this machine.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
