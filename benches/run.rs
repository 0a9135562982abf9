//! The 5-minute default test (Table 4.4, control at 8, the embedded default model) through
//! `run_test`, on one thread, on the physical drive path (volts into the TA130 and the coil: the
//! default; issue 20: ≤ 0.27 s wall, ≤ 30 % over the ideal shaker's 0.21 s) and on the ideal
//! shaker (the thesis's prescribed armature acceleration; issue 6: ≤ 0.3 s, ≥ 1000× real time).
//! The setup (model, spec) is outside the timed part; the run itself — pre-test, level schedule,
//! 5 minutes at full level and the transfer-function measurement — is inside. Criterion's
//! throughput is in simulated seconds of test (elements = simulated seconds, printed once
//! before measuring). Beside them: building the run's `report.html` (issue 23: ≤ 50 ms).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use slipsim::control::{RunOptions, TestSpec, run_test};
use slipsim::model::{DriveKind, Model};

fn bench(c: &mut Criterion) {
    let model = Model::los_alamos();
    let spec = TestSpec::table_4_4(&model);
    let mut g = c.benchmark_group("run");
    g.sample_size(10);
    for (name, drive) in [
        ("table 4.4, control 8, physical shaker", DriveKind::Voltage),
        (
            "table 4.4, control 8, ideal shaker",
            DriveKind::Acceleration,
        ),
    ] {
        let opts = RunOptions {
            drive: Some(drive),
            ..RunOptions::default()
        };
        let once = run_test(&model, &spec, &opts, |_| {}).expect("default run");
        eprintln!(
            "{name}: {:?}, {} loops, {:.1} s simulated in {:.3} s wall ({:.0}x real time)",
            once.status,
            once.loops.len(),
            once.simulated_s,
            once.wall_s,
            once.simulated_s / once.wall_s
        );
        g.throughput(Throughput::Elements(once.simulated_s.round() as u64));
        g.bench_function(name, |b| {
            b.iter(|| run_test(&model, &spec, &opts, |_| {}).expect("default run"))
        });
        if drive == DriveKind::Voltage {
            // Issue 23: writing the report adds ≤ 50 ms to the default run (the page in memory;
            // the file write is one atomic write of ~150 kB).
            let meta = slipsim::report::run_report::ReportMeta::default();
            g.throughput(Throughput::Elements(1));
            g.bench_function("report.html of the default run", |b| {
                b.iter(|| {
                    slipsim::report::run_report::run_report_html(&meta, &once, &spec, &model)
                        .expect("report")
                })
            });
        }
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
