//! Equations of motion in relative coordinates (see the module conventions in [`super`]).
//!
//! State z = [y; ẏ] of the n free nodes, y = x_f − 1·x_d. With M⁻¹K and M⁻¹C stored sparse
//! (one row per free node):
//! ÿ = −M⁻¹(K_ff y + C_ff ẏ + Δ_joint) − a(t).

use super::joint::JointSpring;
use super::{SimError, SimOptions};
use crate::model::{Dense, Model};

/// Where an output node lives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OutNode {
    /// A free node: its DOF index.
    Free(usize),
    /// A driven node.
    Driven,
}

/// Padding of every SIMD array (rows of the dense right-hand side, modes of the exact plant):
/// a multiple of every width pulp dispatches to (1 lane scalar, 4 lanes AVX2, 8 lanes AVX-512),
/// so no loop has a tail.
pub(crate) const SIMD_PAD: usize = 8;

/// Largest padded DOF count for the dense SIMD right-hand side (larger models use the CSR rows).
const DENSE_MAX: usize = 64;

/// One nonzero of M⁻¹K and M⁻¹C.
#[derive(Debug, Clone, Copy)]
struct Entry {
    j: usize,
    k: f64,
    c: f64,
}

/// The assembled equations of motion of the free nodes.
#[derive(Debug, Clone)]
pub struct Eom {
    /// Number of free DOFs.
    pub n: usize,
    /// Model node index of each free DOF.
    pub free: Vec<usize>,
    /// Free-node masses, kg.
    pub m: Vec<f64>,
    /// Total mass of the driven nodes, kg.
    pub m_driven: f64,
    /// K_ff, N/m (dense; for the exact integrator).
    pub k_ff: Dense,
    /// C_ff, kg/s (dense).
    pub c_ff: Dense,
    /// Column sums of K_ff (1ᵀK_ff), N/m: the force needs −1ᵀ(K y + C ẏ).
    pub k_colsum: Vec<f64>,
    /// Column sums of C_ff, kg/s.
    pub c_colsum: Vec<f64>,
    /// CSR row starts of M⁻¹K / M⁻¹C.
    row_start: Vec<usize>,
    /// CSR entries: column, M⁻¹K (1/s²), M⁻¹C (1/s).
    ents: Vec<Entry>,
    /// −M⁻¹[K C] column-major, each column padded with zeros to `np` rows (see [`Eom::rhs`]).
    a_cols: Vec<f64>,
    /// Padded row count of `a_cols` (a multiple of 4, ≤ [`DENSE_MAX`]; 0 = use the CSR rows).
    np: usize,
    /// Pin-joint springs (used only when `gap` is set).
    pub springs: Vec<JointSpring>,
    /// Slide-and-bang half-width, m; `None` for a linear joint.
    pub gap: Option<f64>,
    /// Output nodes in order.
    pub outputs: Vec<OutNode>,
    /// Output velocity too.
    pub want_velocity: bool,
    /// Output displacement too.
    pub want_displacement: bool,
    /// Sample rate, Hz.
    pub fs: f64,
}

impl Eom {
    /// Assemble from a model (options already validated).
    pub fn new(model: &Model, opts: &SimOptions, gap: Option<f64>) -> Result<Eom, SimError> {
        let free = model.free_nodes();
        let n = free.len();
        let mut dof_of = vec![None; model.n()];
        for (d, &i) in free.iter().enumerate() {
            dof_of[i] = Some(d);
        }
        let masses = model.masses();
        let m: Vec<f64> = free.iter().map(|&i| masses[i]).collect();
        if let Some(d) = m.iter().position(|&v| !(v.is_finite() && v > 0.0)) {
            return Err(SimError::BadModel(format!(
                "node {} has mass {} kg; every free node needs a positive mass",
                model.nodes[free[d]].name, m[d]
            )));
        }
        let m_driven = model.driven.iter().map(|&i| masses[i]).sum();
        let k = model.stiffness();
        let c = model.damping();
        let k_ff: Dense = free
            .iter()
            .map(|&i| free.iter().map(|&j| k[i][j]).collect())
            .collect();
        let c_ff: Dense = free
            .iter()
            .map(|&i| free.iter().map(|&j| c[i][j]).collect())
            .collect();
        let k_colsum = (0..n).map(|j| (0..n).map(|i| k_ff[i][j]).sum()).collect();
        let c_colsum = (0..n).map(|j| (0..n).map(|i| c_ff[i][j]).sum()).collect();
        let mut row_start = vec![0];
        let mut ents = Vec::new();
        for i in 0..n {
            for j in 0..n {
                if k_ff[i][j] != 0.0 || c_ff[i][j] != 0.0 {
                    ents.push(Entry {
                        j,
                        k: k_ff[i][j] / m[i],
                        c: c_ff[i][j] / m[i],
                    });
                }
            }
            row_start.push(ents.len());
        }
        let np = n.div_ceil(SIMD_PAD) * SIMD_PAD;
        let np = if np <= DENSE_MAX { np } else { 0 };
        let mut a_cols = vec![0.0; np * 2 * n];
        if np > 0 {
            for j in 0..n {
                for i in 0..n {
                    a_cols[j * np + i] = -k_ff[i][j] / m[i];
                    a_cols[(n + j) * np + i] = -c_ff[i][j] / m[i];
                }
            }
        }
        let springs = model
            .pin_joint
            .iter()
            .map(|&ci| {
                let cn = &model.connections[ci];
                JointSpring {
                    a: dof_of[cn.a],
                    b: dof_of[cn.b],
                    k: cn.k,
                }
            })
            .collect();
        let outputs = opts
            .outputs
            .iter()
            .map(|&i| dof_of[i].map_or(OutNode::Driven, OutNode::Free))
            .collect();
        Ok(Eom {
            n,
            free,
            m,
            m_driven,
            k_ff,
            c_ff,
            k_colsum,
            c_colsum,
            row_start,
            ents,
            a_cols,
            np,
            springs,
            gap,
            outputs,
            want_velocity: opts.want_velocity,
            want_displacement: opts.want_displacement,
            fs: opts.fs,
        })
    }

    /// Row i of −M⁻¹(K y + C ẏ).
    #[inline]
    fn row(&self, i: usize, y: &[f64], v: &[f64]) -> f64 {
        let (s, e) = (self.row_start[i], self.row_start[i + 1]);
        // Two accumulators: halves the dependency chain of the sum.
        let (mut ak, mut ac) = (0.0, 0.0);
        for en in &self.ents[s..e] {
            ak += en.k * y[en.j];
            ac += en.c * v[en.j];
        }
        -(ak + ac)
    }

    /// ż = f(z) for base acceleration `u`, with the joint regions frozen (`regions` is ignored
    /// for a linear joint).
    #[inline(always)]
    pub fn rhs(&self, z: &[f64], u: f64, regions: &[i8], dz: &mut [f64]) {
        let n = self.n;
        let (y, v) = z[..2 * n].split_at(n);
        let (dy, dv) = dz[..2 * n].split_at_mut(n);
        if self.np > 0 {
            // Dense −M⁻¹[K C]·z as column axpys in SIMD (AVX2 where the CPU has it): about
            // ten times faster than the CSR rows for the default 17 DOFs (measured).
            let mut b = [0.0f64; DENSE_MAX];
            pulp::Arch::new().dispatch(DenseMatVec {
                a: &self.a_cols,
                np: self.np,
                z: &z[..2 * n],
                out: &mut b[..self.np],
            });
            // One loop for both halves (a lone copy becomes a memmove call, ~5 % of a dp54
            // step for 17 DOFs).
            for i in 0..n {
                dy[i] = v[i];
                dv[i] = b[i] - u;
            }
        } else {
            dy.copy_from_slice(v);
            for (i, d) in dv.iter_mut().enumerate() {
                *d = self.row(i, y, v) - u;
            }
        }
        if let Some(g) = self.gap {
            for (s, &r) in self.springs.iter().zip(regions) {
                let d = s.correction_in(r, s.deflection(y), g);
                if let Some(a) = s.a {
                    dv[a] -= d / self.m[a];
                }
                if let Some(b) = s.b {
                    dv[b] += d / self.m[b];
                }
            }
        }
    }

    /// Append the outputs at one sample: state `z`, drive `u`, driven velocity and displacement.
    /// Uses the joint's true law (continuous, so equal to the frozen one at a region boundary).
    pub fn write_outputs(&self, z: &[f64], u: f64, vd: f64, xd: f64, out: &mut super::SimOutput) {
        let n = self.n;
        let (y, v) = z.split_at(n);
        let corr = |dof: usize| -> f64 {
            let Some(g) = self.gap else { return 0.0 };
            let mut f = 0.0;
            for s in &self.springs {
                if s.a == Some(dof) {
                    f -= s.correction(s.deflection(y), g);
                }
                if s.b == Some(dof) {
                    f += s.correction(s.deflection(y), g);
                }
            }
            f / self.m[dof]
        };
        for (o, node) in self.outputs.iter().enumerate() {
            let (a, vel, x) = match *node {
                OutNode::Free(i) => (self.row(i, y, v) + corr(i), v[i] + vd, y[i] + xd),
                OutNode::Driven => (u, vd, xd),
            };
            out.accel[o].push(a);
            if self.want_velocity {
                out.velocity[o].push(vel);
            }
            if self.want_displacement {
                out.displacement[o].push(x);
            }
        }
        // F = −1ᵀ(K_ff y + C_ff ẏ + Δ) + M_d a.
        let mut f = self.m_driven * u;
        for j in 0..n {
            f -= self.k_colsum[j] * y[j] + self.c_colsum[j] * v[j];
        }
        if let Some(g) = self.gap {
            for s in &self.springs {
                let d = s.correction(s.deflection(y), g);
                // −Δ on a, +Δ on b; only the free ends count here (driven ends are in M_d a).
                if s.a.is_some() {
                    f -= d;
                }
                if s.b.is_some() {
                    f += d;
                }
            }
        }
        out.force.push(f);
    }
}

/// out = A·z for column-major A (`np` rows per column), through [`dense_matvec`]. For up to
/// eight SIMD vectors of rows the accumulators are a fixed-size array that stays in registers
/// (one set per chain of columns, added at the end).
struct DenseMatVec<'a> {
    a: &'a [f64],
    np: usize,
    z: &'a [f64],
    out: &'a mut [f64],
}

#[inline(always)]
fn matvec_fixed<S: pulp::Simd, const NV: usize>(
    simd: S,
    a: &[f64],
    np: usize,
    z: &[f64],
    out: &mut [S::f64s],
) {
    matvec_multi::<S, NV, 1>(simd, a, np, z, z.len(), out);
}

impl pulp::WithSimd for DenseMatVec<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let (out, _) = S::as_mut_simd_f64s(self.out);
        dense_matvec(simd, self.a, self.np, self.z, out);
    }
}

/// `out[s] = A·z[s]` for a block of vectors `z[s] = zs[s·zlen..(s+1)·zlen]` (`out` holds
/// np/lanes vectors per sample), each element summed exactly as [`dense_matvec`] sums it, so
/// the block's results equal one call per sample to the bit. Several samples share each column
/// load and give the CPU independent chains.
#[inline(always)]
pub(crate) fn dense_matvec_block<S: pulp::Simd>(
    simd: S,
    a: &[f64],
    np: usize,
    zs: &[f64],
    zlen: usize,
    out: &mut [S::f64s],
) {
    let nv = np / (std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>());
    let samples = zs.len() / zlen;
    debug_assert_eq!(out.len(), nv * samples);
    // Accumulators: 4·NV·NS vectors; samples at a time as many as fit the 32 AVX-512 (or 16
    // AVX2) registers with room for the column loads (three or more row vectors: one sample
    // at a time, the four chains give the independent work).
    let wide = std::mem::size_of::<S::f64s>() >= 64;
    let mut s0 = 0;
    macro_rules! run {
        ($nv:literal, $ns:literal) => {{
            while s0 + $ns <= samples {
                matvec_multi::<S, $nv, $ns>(
                    simd,
                    a,
                    np,
                    &zs[s0 * zlen..(s0 + $ns) * zlen],
                    zlen,
                    &mut out[s0 * nv..(s0 + $ns) * nv],
                );
                s0 += $ns;
            }
        }};
    }
    match (nv, wide) {
        (1, true) => run!(1, 4),
        (1, false) => run!(1, 2),
        (2, true) => run!(2, 2),
        _ => {}
    }
    while s0 < samples {
        dense_matvec(
            simd,
            a,
            np,
            &zs[s0 * zlen..(s0 + 1) * zlen],
            &mut out[s0 * nv..(s0 + 1) * nv],
        );
        s0 += 1;
    }
}

/// Columns summed apart per element: column j goes to chain j mod [`CHAINS`], and the chains
/// are added as (c0 + c1) + (c2 + c3) at the end. Four independent chains hide the
/// multiply-add latency (the 17-DOF right-hand side has 34 columns).
const CHAINS: usize = 4;

/// A·z for `NS` vectors z at once, accumulators in registers: the one kernel behind
/// [`dense_matvec`] and [`dense_matvec_block`], so both give the same bits.
#[inline(always)]
fn matvec_multi<S: pulp::Simd, const NV: usize, const NS: usize>(
    simd: S,
    a: &[f64],
    np: usize,
    zs: &[f64],
    zlen: usize,
    out: &mut [S::f64s],
) {
    let zero = simd.splat_f64s(0.0);
    let mut acc = [[[zero; NV]; CHAINS]; NS];
    let z: [&[f64]; NS] = std::array::from_fn(|s| &zs[s * zlen..(s + 1) * zlen]);
    let full = zlen / CHAINS;
    for (q, quad) in a[..full * CHAINS * np]
        .chunks_exact(CHAINS * np)
        .enumerate()
    {
        let cols: [&[S::f64s]; CHAINS] =
            std::array::from_fn(|c| S::as_simd_f64s(&quad[c * np..(c + 1) * np]).0);
        for s in 0..NS {
            for c in 0..CHAINS {
                let zc = simd.splat_f64s(z[s][CHAINS * q + c]);
                for r in 0..NV {
                    acc[s][c][r] = simd.mul_add_e_f64s(cols[c][r], zc, acc[s][c][r]);
                }
            }
        }
    }
    for j in full * CHAINS..zlen {
        let (col, _) = S::as_simd_f64s(&a[j * np..(j + 1) * np]);
        let c = j % CHAINS;
        for s in 0..NS {
            let zc = simd.splat_f64s(z[s][j]);
            for r in 0..NV {
                acc[s][c][r] = simd.mul_add_e_f64s(col[r], zc, acc[s][c][r]);
            }
        }
    }
    for s in 0..NS {
        for r in 0..NV {
            let a = &acc[s];
            out[s * NV + r] = simd.add_f64s(
                simd.add_f64s(a[0][r], a[1][r]),
                simd.add_f64s(a[2][r], a[3][r]),
            );
        }
    }
}

/// out = A·z for column-major A with `np` rows per column (np a multiple of the SIMD width;
/// `out` holds np/lanes vectors). Each element sums its columns in [`CHAINS`] chains by column
/// index in column order and then adds the chains in a fixed order, whatever the instruction
/// set or the caller's blocking, so a given CPU always gives the same bits.
#[inline(always)]
pub(crate) fn dense_matvec<S: pulp::Simd>(
    simd: S,
    a: &[f64],
    np: usize,
    z: &[f64],
    out: &mut [S::f64s],
) {
    match out.len() {
        1 => matvec_fixed::<S, 1>(simd, a, np, z, out),
        2 => matvec_fixed::<S, 2>(simd, a, np, z, out),
        3 => matvec_fixed::<S, 3>(simd, a, np, z, out),
        4 => matvec_fixed::<S, 4>(simd, a, np, z, out),
        5 => matvec_fixed::<S, 5>(simd, a, np, z, out),
        6 => matvec_fixed::<S, 6>(simd, a, np, z, out),
        7 => matvec_fixed::<S, 7>(simd, a, np, z, out),
        8 => matvec_fixed::<S, 8>(simd, a, np, z, out),
        _ => {
            // Any row count: the same chains as `matvec_multi`, accumulators in memory.
            let zero = simd.splat_f64s(0.0);
            let nv = out.len();
            let mut acc = vec![zero; CHAINS * nv];
            for (j, col) in a[..z.len() * np].chunks_exact(np).enumerate() {
                let (col, _) = S::as_simd_f64s(col);
                let zc = simd.splat_f64s(z[j]);
                let c = j % CHAINS;
                for (e, &x) in acc[c * nv..(c + 1) * nv].iter_mut().zip(col) {
                    *e = simd.mul_add_e_f64s(x, zc, *e);
                }
            }
            for (r, o) in out.iter_mut().enumerate() {
                *o = simd.add_f64s(
                    simd.add_f64s(acc[r], acc[nv + r]),
                    simd.add_f64s(acc[2 * nv + r], acc[3 * nv + r]),
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimOptions;

    /// The dense SIMD right-hand side against its slow twin, the CSR rows (np = 0), on random
    /// states of the default model: within 1e-13 of the largest |ż| component (the two sum the
    /// same products in different orders; 34 terms of rounding 1.1e-16 each).
    #[test]
    fn dense_rhs_equals_csr_rows() {
        use rand::{RngExt, SeedableRng};
        let m = Model::los_alamos();
        let fast = Eom::new(&m, &SimOptions::default(), None).unwrap();
        assert!(fast.np > 0, "the default model takes the dense path");
        let mut slow = fast.clone();
        slow.np = 0;
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(7);
        let n = fast.n;
        let (mut a, mut b) = (vec![0.0; 2 * n], vec![0.0; 2 * n]);
        for _ in 0..100 {
            let z: Vec<f64> = (0..2 * n)
                .map(|i| (rng.random::<f64>() - 0.5) * if i < n { 1e-6 } else { 1e-2 })
                .collect();
            let u = rng.random::<f64>() * 10.0;
            fast.rhs(&z, u, &[], &mut a);
            slow.rhs(&z, u, &[], &mut b);
            let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x - y).abs() <= 1e-13 * scale,
                    "{x} vs {y} (scale {scale:e})"
                );
            }
        }
    }
}
