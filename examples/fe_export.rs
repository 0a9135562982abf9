//! Export the FE table's K and M as Matrix Market (for the scipy goldens and the side-by-side
//! timing, issue #21) and time slipsim's own solve of the same matrices.
//!
//! `cargo run --release --example fe_export -- CASE DIR [COUNT]` with CASE one of
//! `small-free` (Kimball stack, 1.2 m × 0.9 m, h = 0.15 m, free), `small-ss` (steel square,
//! 1 m, t = 0.01 m, 8 × 8, hard simple support), `kimball-64k` (the Kimball 48 in table meshed
//! 102 × 102, 63,654 DOF, free). Writes DIR/CASE-K.mtx, DIR/CASE-M.mtx (DIR `-`: no files, to
//! measure the solve's own memory) and prints the lowest COUNT (default 20) eigenvalues, the
//! time and the peak resident memory.

use std::time::Instant;

use slipsim::fe::assemble::assemble;
use slipsim::fe::eigen::{EigenOptions, lowest_modes};
use slipsim::fe::mesh::{Mesh, TableGeometry};
use slipsim::fe::section::Layer;
use slipsim::fe::shell::ShellOptions;

/// The constrained DOFs of a case.
type Supports = fn(&Mesh) -> Vec<(usize, usize)>;

fn kimball(h: f64) -> TableGeometry {
    let (psi, inch) = (6894.757293168361, 0.0254);
    let lbin3 = 0.45359237 / inch * 1.0 / (inch * inch);
    TableGeometry {
        length: 48.0 * inch,
        width: 48.0 * inch,
        mesh_size: h,
        layers: vec![
            Layer {
                thickness: 2.0 * inch,
                youngs: 6.5e6 * psi,
                nu: 0.35,
                density: 0.065 * lbin3,
            },
            Layer {
                thickness: 0.625 * inch,
                youngs: 2.5e6 * psi,
                nu: 0.27,
                density: 0.07 * lbin3,
            },
        ],
        points: vec![],
        cutouts: vec![],
        masses: vec![],
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (case, dir) = (args[1].as_str(), std::path::Path::new(&args[2]));
    let count: usize = args.get(3).map_or(20, |s| s.parse().expect("COUNT"));
    let (g, fixed_fn): (TableGeometry, Supports) = match case {
        "small-free" => {
            let mut g = kimball(0.15);
            g.length = 1.2;
            g.width = 0.9;
            (g, |_| vec![])
        }
        "small-ss" => (
            TableGeometry {
                length: 1.0,
                width: 1.0,
                mesh_size: 0.125,
                layers: vec![Layer {
                    thickness: 0.01,
                    youngs: 200e9,
                    nu: 0.3,
                    density: 7850.0,
                }],
                points: vec![],
                cutouts: vec![],
                masses: vec![],
            },
            |mesh| {
                let mut f = Vec::new();
                for (i, p) in mesh.nodes.iter().enumerate() {
                    let on_x = p[0].abs() < 1e-9 || (p[0] - 1.0).abs() < 1e-9;
                    let on_y = p[1].abs() < 1e-9 || (p[1] - 1.0).abs() < 1e-9;
                    if on_x || on_y {
                        f.extend([(i, 0), (i, 1), (i, 2)]);
                    }
                    if on_x {
                        f.push((i, 3));
                    }
                    if on_y {
                        f.push((i, 4));
                    }
                }
                f.sort_unstable();
                f.dedup();
                f
            },
        ),
        "kimball-64k" => (kimball(48.0 * 0.0254 / 102.0), |_| vec![]),
        other => panic!("unknown case {other}"),
    };
    let t0 = Instant::now();
    let mesh = Mesh::generate(&g).expect("mesh");
    let a = assemble(&g, &mesh, &fixed_fn(&mesh), &ShellOptions::default());
    let t_asm = t0.elapsed().as_secs_f64();
    if dir.as_os_str() != "-" {
        std::fs::create_dir_all(dir).expect("dir");
        std::fs::write(dir.join(format!("{case}-K.mtx")), a.k.to_matrix_market()).expect("write K");
        std::fs::write(dir.join(format!("{case}-M.mtx")), a.m.to_matrix_market()).expect("write M");
    }
    let t1 = Instant::now();
    let opt = EigenOptions {
        count,
        ..EigenOptions::default()
    };
    let modes = lowest_modes(&a.k, &a.m, &opt).expect("modes");
    let t_eig = t1.elapsed().as_secs_f64();
    let hwm = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(str::to_string)
        })
        .unwrap_or_default();
    println!(
        "{{\"case\": \"{case}\", \"dof\": {}, \"nnz\": {}, \"shift\": {:e}, \"basis\": {}, \"assembly_s\": {t_asm:.3}, \"eigen_s\": {t_eig:.3}, \"peak\": \"{}\", \"lambda\": {:?}}}",
        a.k.n,
        a.k.row_idx.len(),
        modes.shift,
        modes.basis,
        hwm.split_whitespace().skip(1).collect::<Vec<_>>().join(" "),
        modes.lambda
    );
}
