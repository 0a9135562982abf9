//! Simulated seconds per wall second for the default model at fs 8192, per integrator
//! (issue 5). Criterion reports throughput in drive samples per second; divide by 8192 for the
//! real-time factor (also printed once per integrator before measuring, setup included).

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use slipsim::model::Model;
use slipsim::sim::{IntegratorKind, JointKind, SimOptions, SimOutput, default_gap, drive, plant};
use slipsim::units::G;

const FS: f64 = 8192.0;
const SEED: u64 = 5;

fn bench(c: &mut Criterion) {
    let m = Model::los_alamos();
    let control = m.channels[m.channel_index("8").unwrap()].node;
    // 1 g rms, 10–2000 Hz (about the thesis's 1.4 Grms at the control point once resonances add).
    let secs = 0.25;
    let drive = drive::white_noise((secs * FS) as usize, FS, 10.0, 2000.0, G, SEED);
    let gap = default_gap(&m, FS, &drive).unwrap();
    let cases = [
        ("exact", IntegratorKind::Exact, JointKind::Linear, 1e-6),
        (
            "dp54 rtol 1e-6",
            IntegratorKind::Dp54,
            JointKind::Linear,
            1e-6,
        ),
        ("rk4 eps 1e-6", IntegratorKind::Rk4, JointKind::Linear, 1e-6),
        // The thesis's own accuracy (its driver calls odeint with eps = 1.0e-2, Appendix A).
        (
            "rk4 eps 1e-2 (thesis)",
            IntegratorKind::Rk4,
            JointKind::Linear,
            1e-2,
        ),
        (
            "dp54 slide-bang",
            IntegratorKind::Dp54,
            JointKind::SlideBang { gap_m: Some(gap) },
            1e-6,
        ),
        (
            "exact slide-bang",
            IntegratorKind::Exact,
            JointKind::SlideBang { gap_m: Some(gap) },
            1e-6,
        ),
    ];
    let mut g = c.benchmark_group("sim");
    g.throughput(Throughput::Elements(drive.len() as u64));
    g.sample_size(10);
    for (name, integrator, joint, rtol) in cases {
        let opts = SimOptions {
            integrator,
            joint,
            outputs: vec![control],
            rtol,
            ..SimOptions::default()
        };
        let run = || {
            let mut p = plant(&m, &opts).unwrap();
            let mut out = SimOutput::for_options(&opts);
            for b in drive.chunks(1024) {
                p.advance(b, &mut out).unwrap();
            }
            (out, p.stats())
        };
        let t = std::time::Instant::now();
        let (_, stats) = run();
        let wall = t.elapsed().as_secs_f64();
        eprintln!(
            "{name}: {:.0}x real time (one run, incl. setup), {stats:?}",
            secs / wall
        );
        // Streaming throughput: the plant is built outside the timed part.
        g.bench_function(name, |b| {
            b.iter_batched(
                || (plant(&m, &opts).unwrap(), SimOutput::for_options(&opts)),
                |(mut p, mut out)| {
                    for blk in drive.chunks(1024) {
                        p.advance(blk, &mut out).unwrap();
                    }
                    out
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend finds no system font on this machine.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
