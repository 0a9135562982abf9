//! The slow, obviously correct twin: build the free-DOF dynamic stiffness straight from the
//! model, invert it by Gauss–Jordan elimination, multiply. Allocates everything at every call;
//! for tests and spot checks only.

use std::f64::consts::PI;

use super::error::FrfError;
use crate::math;
use crate::model::Model;
use faer::c64;

/// Node accelerations (model order) per unit base acceleration at `f_hz`, by an explicit
/// inverse: Ẍ_f = −(K_ff + iωC_ff − ω²M_ff)⁻¹ (K_fd + iωC_fd)·1, Ẍ_d = 1.
///
/// # Errors
/// [`FrfError::Singular`] when a Gauss–Jordan pivot vanishes.
pub fn node_response(model: &Model, f_hz: f64) -> Result<Vec<c64>, FrfError> {
    let w = 2.0 * PI * f_hz;
    let k = model.stiffness();
    let c = model.damping();
    let m = model.masses();
    let free = model.free_nodes();
    let n = free.len();
    let z = |i: usize, j: usize| {
        let (a, b) = (free[i], free[j]);
        let mass = if a == b { m[a] } else { 0.0 };
        c64::new(k[a][b] - w * w * mass, w * c[a][b])
    };
    // [Z | I] → [I | Z⁻¹]
    let mut aug: Vec<Vec<c64>> = (0..n)
        .map(|i| {
            (0..2 * n)
                .map(|j| {
                    if j < n {
                        z(i, j)
                    } else if j - n == i {
                        c64::new(1.0, 0.0)
                    } else {
                        c64::new(0.0, 0.0)
                    }
                })
                .collect()
        })
        .collect();
    for col in 0..n {
        let p = (col..n)
            .max_by(|&a, &b| math::norm(aug[a][col]).total_cmp(&math::norm(aug[b][col])))
            .expect("non-empty range");
        if math::norm(aug[p][col]) == 0.0 {
            return Err(FrfError::Singular {
                frequency_hz: f_hz,
                node: model.nodes[free[col]].name.clone(),
                pivot: 0.0,
            });
        }
        aug.swap(p, col);
        let piv = aug[col][col];
        for v in aug[col].iter_mut() {
            *v /= piv;
        }
        for r in 0..n {
            if r != col {
                let f = aug[r][col];
                for j in 0..2 * n {
                    let v = aug[col][j];
                    aug[r][j] -= f * v;
                }
            }
        }
    }
    let mut out = vec![c64::new(0.0, 0.0); model.n()];
    for &d in &model.driven {
        out[d] = c64::new(1.0, 0.0);
    }
    for i in 0..n {
        let mut s = c64::new(0.0, 0.0);
        for (j, &fj) in free.iter().enumerate() {
            let b: c64 = model
                .driven
                .iter()
                .map(|&d| c64::new(k[fj][d], w * c[fj][d]))
                .sum();
            s += aug[i][n + j] * b;
        }
        out[free[i]] = -s;
    }
    Ok(out)
}
