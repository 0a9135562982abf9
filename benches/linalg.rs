//! The dense decompositions of `slipsim::linalg` (the same bits on every CPU) against faer's
//! SIMD-dispatched ones they replace, on the matrices the call sites factor: the default
//! model's scaled state matrix (exact plant, modal sum, driven modes) and the reduced hybrid's
//! (`examples/kimball-fe.toml` on its physical drive path: `simulate` and `run` on the hybrid),
//! and the symmetric M^-½ K M^-½ of each (`modes`).

use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use faer::linalg::solvers::DenseSolveCore;
use slipsim::fe::reduce::ReduceOptions;
use slipsim::linalg;
use slipsim::model::hybrid::load_hybrid_str;
use slipsim::model::{DriveKind, LinearSystem, Model};

const KIMBALL_FE: &str = include_str!("../examples/kimball-fe.toml");

/// The scaled state matrix of the free DOFs (as `sim::exact` builds it) and M^-½ K M^-½.
fn matrices(m: &[f64], k: &[Vec<f64>], c: &[Vec<f64>], free: &[usize]) -> (Mat<f64>, Mat<f64>) {
    let sq: Vec<f64> = free.iter().map(|&i| m[i].sqrt()).collect();
    let kt = |a: usize, b: usize| k[free[a]][free[b]] / (sq[a] * sq[b]);
    let ct = |a: usize, b: usize| c[free[a]][free[b]] / (sq[a] * sq[b]);
    let nf = free.len();
    let s = (0..nf).map(|i| kt(i, i)).fold(0.0f64, f64::max).sqrt();
    let state = slipsim::modal::scaled_state_matrix(nf, s, kt, ct);
    let sym = Mat::<f64>::from_fn(nf, nf, |i, j| 0.5 * (kt(i, j) + kt(j, i)));
    (state, sym)
}

fn bench(c: &mut Criterion) {
    let model = Model::los_alamos();
    let (dstate, dsym) = matrices(
        &model.masses(),
        &model.stiffness(),
        &model.damping(),
        &model.free_nodes(),
    );
    let h = load_hybrid_str(KIMBALL_FE, "kimball-fe.toml").unwrap();
    let red = h.reduce(&ReduceOptions::default()).unwrap();
    let sys: LinearSystem = h.system(DriveKind::Voltage, red).sys;
    let (hstate, hsym) = matrices(&sys.masses, &sys.k, &sys.c, &sys.free());
    eprintln!(
        "default state {0}×{0}, hybrid state {1}×{1}, hybrid symmetric {2}×{2}",
        dstate.nrows(),
        hstate.nrows(),
        hsym.nrows()
    );
    let mut g = c.benchmark_group("linalg");
    g.sample_size(10);
    for (name, a) in [("default", &dstate), ("hybrid", &hstate)] {
        g.bench_function(format!("eigen {name} (linalg)"), |b| {
            b.iter(|| linalg::eigen(a).unwrap())
        });
        g.bench_function(format!("eigen {name} (faer)"), |b| {
            b.iter(|| a.eigen().unwrap())
        });
        let v = linalg::eigen(a).unwrap().vectors;
        g.bench_function(format!("V inverse {name} (linalg)"), |b| {
            b.iter(|| linalg::ComplexLu::factor(&v).unwrap().inverse())
        });
        g.bench_function(format!("V inverse {name} (faer)"), |b| {
            b.iter(|| v.partial_piv_lu().inverse())
        });
    }
    for (name, a) in [("default", &dsym), ("hybrid", &hsym)] {
        g.bench_function(format!("symmetric {name} (linalg)"), |b| {
            b.iter(|| linalg::symmetric_eigen(a).unwrap())
        });
        g.bench_function(format!("symmetric {name} (faer)"), |b| {
            b.iter(|| a.self_adjoint_eigen(faer::Side::Lower).unwrap())
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
