//! Welch PSD of 10⁷ samples, nperseg 4096, 50 % overlap, Hann (issue 4's performance goal:
//! at least as fast as `scipy.signal.welch`; see `tests/data/time_scipy_welch.py`).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use slipsim::dsp::{DEFAULT_SEED, PsdSynth, Welch, WelchParams};

const FS: f64 = 8192.0;
const LEN: usize = 10_000_000;
const NPERSEG: usize = 4096;

fn bench_welch(c: &mut Criterion) {
    let x = PsdSynth::new(FS, &vec![1e-3; 2049], DEFAULT_SEED)
        .unwrap()
        .next_samples(LEN);
    let params = WelchParams {
        nperseg: NPERSEG,
        noverlap: Some(NPERSEG / 2),
        ..Default::default()
    };
    let mut group = c.benchmark_group("welch");
    group.sample_size(10);
    // Planned once, reused: the controller's way.
    let mut w = Welch::new(FS, &params).unwrap();
    let mut out = vec![0.0; w.n_lines()];
    group.bench_function("psd_1e7_nperseg4096_planned", |b| {
        b.iter(|| w.psd_into(black_box(&x), &mut out).unwrap())
    });
    // Planning included: scipy's way.
    group.bench_function("psd_1e7_nperseg4096_with_plan", |b| {
        b.iter(|| slipsim::dsp::welch(black_box(&x), FS, &params).unwrap())
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend finds no system font on this machine.
    config = Criterion::default().without_plots();
    targets = bench_welch
}
criterion_main!(benches);
