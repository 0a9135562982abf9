//! Universal File Format dataset 55 ("data at nodes"), ASCII, for identified complex mode
//! shapes: one dataset per mode, analysis type 3 (complex eigenvalue), data characteristic 2
//! (3-DOF translation: the x-only shapes are written as (x, 0, 0)), specific data type 12
//! (acceleration: the shapes are residues of acceleration responses), data type 5 (complex
//! single precision, 6E13.5 as the format gives it).
//!
//! # Conventions
//!
//! * Record 8 holds the eigenvalue λ (rad/s) and modal A = 1, modal B = 0 (the shapes are
//!   residue vectors, not mass-normalized).
//! * Node numbers are integers in UFF. A response label that is an integer keeps its number;
//!   the other labels get the numbers after the largest integer label, in data order
//!   ([`node_numbers`]). The caller reports the mapping next to the file (slipsim writes it to
//!   `modes.json`), since dataset 55 has no field for a label.

use super::uff58::fmt_e;
use faer::c64;

/// UFF node numbers for `labels` (see the module doc).
pub fn node_numbers(labels: &[String]) -> Vec<i64> {
    let mut next = labels
        .iter()
        .filter_map(|l| l.trim().parse::<i64>().ok())
        .max()
        .unwrap_or(0)
        .max(0)
        + 1;
    labels
        .iter()
        .map(|l| match l.trim().parse::<i64>() {
            Ok(v) => v,
            Err(_) => {
                next += 1;
                next - 1
            }
        })
        .collect()
}

/// Dataset 55 text for `modes` (pole λ in rad/s, shape at `nodes`), ID line 1 = `title`.
///
/// # Panics
/// If a shape's length differs from `nodes` (a programmer error).
pub fn shapes_to_string(title: &str, nodes: &[i64], modes: &[(c64, Vec<c64>)]) -> String {
    let mut out = String::new();
    let line80 = |s: &str| format!("{:<80.80}\n", s);
    for (r, (lambda, shape)) in modes.iter().enumerate() {
        assert_eq!(shape.len(), nodes.len(), "shape length");
        out.push_str("    -1\n    55\n");
        out.push_str(&line80(title));
        out.push_str(&line80(&format!("mode {}", r + 1)));
        out.push_str(&line80(
            "slipsim modalfit: residues of drive-referenced FRFs",
        ));
        out.push_str(&line80("NONE"));
        out.push_str(&line80("NONE"));
        // Record 6: model type, analysis type, data characteristic, specific data type, data
        // type, values per node.
        out.push_str(&format!(
            "{:>10}{:>10}{:>10}{:>10}{:>10}{:>10}\n",
            1, 3, 2, 12, 5, 3
        ));
        // Record 7: integer and real value counts, load case, mode number.
        out.push_str(&format!("{:>10}{:>10}{:>10}{:>10}\n", 2, 6, 1, r + 1));
        // Record 8: eigenvalue, modal A, modal B.
        for v in [lambda.re, lambda.im, 1.0, 0.0, 0.0, 0.0] {
            out.push_str(&fmt_e(v, 5, 13));
        }
        out.push('\n');
        for (n, v) in nodes.iter().zip(shape) {
            out.push_str(&format!("{n:>10}\n"));
            for x in [v.re, v.im, 0.0, 0.0, 0.0, 0.0] {
                out.push_str(&fmt_e(x, 5, 13));
            }
            out.push('\n');
        }
        out.push_str("    -1\n");
    }
    out
}
