//! Parsing a time-history CSV in `simulate`'s format (issue 22 item 11's goal: at least as fast
//! as pandas' C parser, `pd.read_csv`, on the same file). The file is `SLIPSIM_CSV` when that
//! names one (e.g. a `simulate --duration 20s` output's `time.csv`); otherwise the same format
//! is made in memory (and written to a temporary file for the bench that reads it): 20 s at
//! 8192 Hz, a time column and 21 value columns as `simulate` writes them (times in shortest
//! round-trip form, values `{:.6e}`). Throughput is in bytes.
//!
//! `parse_time_csv` times text already in memory; `read_and_parse` times `read_to_string` and
//! the parse, like `pd.read_csv(path)` (benches/csv_pandas.py times pandas on the same file).
//! Ours uses rayon's threads (all cores), pandas one; `RAYON_NUM_THREADS=1` gives ours on one.
//!
//! Measured 2026-12-21 on the 2-core machine, `simulate --duration 20s` time.csv (39.9 MB,
//! 163,840 rows, time + 19 channels), in page cache, ours and pandas 3.1.2 alternated over 10
//! rounds; other sessions' builds and tests were running in most of them (load 1.5-3.5). Best /
//! median ms, the median over the rounds (the quietest round, load 1.7, in brackets):
//! ours parse 46.8 / 57.0 (19.9 / 27.7); ours read+parse 70.1 / 88.7 (61.8 / 64.7); ours on
//! one thread parse 53.0 / 67.2 (44.1 / 48.4), read+parse 84.6 / 91.5 (71.5 / 74.7); pandas
//! `read_csv(path)` default 126.9 / 152.5 (113.5 / 117.2), round_trip 145.2 / 168.4 (108.3 /
//! 122.4). Pandas over ours read+parse (best): 0.90 to 3.6 by round, median ratio 1.85; over
//! ours read+parse on one thread: 0.96 to 1.95, median 1.59. Reading the file is
//! mostly first-touch page faults of its 40 MB buffer on this VM (about 30 ms per 40 MB).
//!
//! Re-measured 19:25-19:35 the same day on an otherwise idle machine, five rounds alternating
//! this bench (criterion's mean estimate) and `benches/csv_pandas.py` (15 reads each): ours
//! parse 28.7-32.0 ms, read+parse 51.4-69.8 ms; pandas `read_csv(path)` best 53.1-97.4 ms,
//! median 53.8-99.6 ms (the machine drifted by ~1.8x between rounds); pandas on the same
//! text from memory (`io.StringIO`/`io.BytesIO`) best 134.7-149.8 ms. On one thread ours parse
//! 66.3-75.0 ms, read+parse 103-111 ms: slower than pandas' best of a fast round, as fast as
//! pandas in a slow one.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use slipsim::dsp::{DEFAULT_SEED, PsdSynth};
use slipsim::io::timecsv::parse_time_csv;

const FS: f64 = 8192.0;
const SECS: f64 = 20.0;
const COLUMNS: usize = 21;

fn text() -> String {
    if let Ok(path) = std::env::var("SLIPSIM_CSV") {
        return std::fs::read_to_string(&path).expect("SLIPSIM_CSV names a readable file");
    }
    made()
}

/// The file `SLIPSIM_CSV`, or the made text written once to a temporary file.
fn path() -> std::path::PathBuf {
    if let Ok(path) = std::env::var("SLIPSIM_CSV") {
        return path.into();
    }
    let p = std::env::temp_dir().join(format!("slipsim-bench-csv-{}.csv", std::process::id()));
    std::fs::write(&p, made()).expect("a temporary file");
    p
}

/// `simulate`'s format, made in memory.
fn made() -> String {
    let n = (SECS * FS) as usize;
    let x = PsdSynth::new(FS, &vec![1e-3; 2049], DEFAULT_SEED)
        .unwrap()
        .next_samples(n);
    let mut s = String::from("t_s");
    for c in 0..COLUMNS {
        s.push_str(&format!(",c{c}_g"));
    }
    s.push('\n');
    for k in 0..n {
        s.push_str(&format!("{}", k as f64 / FS));
        for c in 0..COLUMNS {
            s.push_str(&format!(",{:.6e}", x[k] * (c + 1) as f64));
        }
        s.push('\n');
    }
    s
}

fn bench_csv(c: &mut Criterion) {
    let t = text();
    let mut group = c.benchmark_group("csv");
    group.sample_size(10);
    group.throughput(Throughput::Bytes(t.len() as u64));
    group.bench_function("parse_time_csv", |b| {
        b.iter(|| parse_time_csv(black_box(&t), "bench.csv", None).unwrap())
    });
    // Like for like with pandas reading the path: the file read (from the page cache) and
    // parsed, as `analyze` does.
    let p = path();
    group.bench_function("read_and_parse", |b| {
        b.iter(|| {
            let text = std::fs::read_to_string(black_box(&p)).unwrap();
            parse_time_csv(&text, "bench.csv", None).unwrap()
        })
    });
    group.finish();
    if std::env::var("SLIPSIM_CSV").is_err() {
        let _ = std::fs::remove_file(&p);
    }
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend finds no system font on this machine.
    config = Criterion::default().without_plots();
    targets = bench_csv
}
criterion_main!(benches);
