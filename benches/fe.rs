//! issue #21 timing goals: the Kimball 48 in table meshed 102 × 102 (63,654 DOF), assembly of
//! K and M ≤ 1 s, the lowest 50 modes ≤ 10 s on one core (faer without rayon: sequential).
//! Peak memory is printed by `examples/fe_export.rs kimball-64k DIR 50`; the scipy eigsh
//! comparison is `tests/data/make_fe_goldens.py --time`.
//!
//! `cargo bench --bench fe -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

use slipsim::fe::assemble::assemble;
use slipsim::fe::eigen::{EigenOptions, lowest_modes};
use slipsim::fe::mesh::{Mesh, TableGeometry};
use slipsim::fe::section::Layer;
use slipsim::fe::shell::ShellOptions;
use slipsim::units::{INCH, LB, PSI};

fn kimball_64k() -> TableGeometry {
    let lbin3 = LB / INCH.powi(3);
    TableGeometry {
        length: 48.0 * INCH,
        width: 48.0 * INCH,
        mesh_size: 48.0 * INCH / 102.0,
        layers: vec![
            Layer {
                thickness: 2.0 * INCH,
                youngs: 6.5e6 * PSI,
                nu: 0.35,
                density: 0.065 * lbin3,
            },
            Layer {
                thickness: 0.625 * INCH,
                youngs: 2.5e6 * PSI,
                nu: 0.27,
                density: 0.07 * lbin3,
            },
        ],
        points: vec![],
        cutouts: vec![],
        masses: vec![],
    }
}

fn bench(c: &mut Criterion) {
    let g = kimball_64k();
    let mesh = Mesh::generate(&g).unwrap();
    let opt = ShellOptions::default();
    let mut group = c.benchmark_group("fe_kimball_63654_dof");
    group.sample_size(10);
    group.bench_function("mesh_and_assemble", |b| {
        b.iter(|| {
            let mesh = Mesh::generate(black_box(&g)).unwrap();
            assemble(&g, &mesh, &[], &opt)
        })
    });
    let a = assemble(&g, &mesh, &[], &opt);
    assert_eq!(a.dofs.len(), 63_654);
    let eo = EigenOptions {
        count: 50,
        ..EigenOptions::default()
    };
    group.bench_function("lowest_50_modes", |b| {
        b.iter(|| lowest_modes(black_box(&a.k), &a.m, &eo).unwrap())
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // No HTML plots: criterion's plotters backend needs a system font this crate does not use.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
