//! Equations of motion in relative coordinates (see the module conventions in [`super`]).
//!
//! State z = [y; ẏ] of the n free nodes, y = x_f − 1·x_d. With M⁻¹K and M⁻¹C stored sparse
//! (one row per free node):
//! ÿ = −M⁻¹(K_ff y + C_ff ẏ + Δ_joint) − a(t).
//!
//! The state vector is `[y (n), ẏ (n), zeros]` of length [`Eom::state_len`], a multiple of
//! every SIMD width so that the steppers work in whole vectors; for the dense SIMD right-hand
//! side (models up to [`DENSE_MAX`] padded DOFs) it is long enough that ż's velocity half can be
//! stored as whole vectors of `np` rows at offset n. The padding stays zero in every state and
//! derivative. With a slide-and-bang joint the dense matrix also holds the
//! joint's frozen law (see [`Eom::set_regions`]): within a region the correction is linear in
//! y (slipping) or constant (bearing), so it is a change of four matrix entries or a constant
//! per spring.
//!
//! For dp54 with a linear joint the state can instead be modal ([`Eom::use_modal`], [`Modal`]):
//! then [`Eom::state_len`] and [`Eom::rhs`] are the modal ones, and [`Eom::physical1`] maps a
//! modal state back to the physical layout above ([`Eom::physical_len`] long).

use super::plant::{SimError, SimOptions};
use super::spring::JointSpring;
use crate::model::system::{ForceDef, LinearSystem, Observable};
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
    /// −M⁻¹[K C] column-major, each column padded with zeros to `np` rows (see [`Eom::rhs`]),
    /// with the joint's frozen law folded in (see [`Eom::set_regions`]).
    a_cols: Aligned,
    /// The displacement columns of `a_cols` without the joint (K_ff alone); empty for a linear
    /// joint.
    a_cols_linear: Vec<f64>,
    /// The joint's constant force per mass for the frozen regions, m/s² (`np` rows).
    bias: Vec<f64>,
    /// g on the `n` real rows, 0 on the padding (`np` rows): the drive's term in ÿ (−1 for the
    /// prescribed acceleration).
    g: Vec<f64>,
    /// g on the free DOFs (unpadded).
    pub g_real: Vec<f64>,
    /// f/m per free DOF: the input's direct term in the absolute acceleration.
    pub fm: Vec<f64>,
    /// Whether any f is nonzero.
    pub force_input: bool,
    /// β: the driven DOFs' acceleration per unit input.
    pub beta: f64,
    /// −M⁻¹(C ι) per free DOF, 1/s: ÿ's term per unit base velocity under a prescribed base
    /// motion whose influence vector ι has C·ι ≠ 0 (the hybrid's table, damped to ground by its
    /// oil film: the film drags on the absolute velocity). Empty where the term is not formed:
    /// every DOF an x translation (ι = 1, C·1 = 0 by construction), or no base motion (β = 0).
    /// Only the exact integrator takes it ([`super::exact::ModalForm`]'s extra state).
    pub base_velocity_in: Vec<f64>,
    /// The force output when it is not Σ m ẍ (the physical drive path's coil force).
    pub force_obs: Option<ObsRow>,
    /// Further outputs ([`SimOutput::extra`](super::plant::SimOutput)).
    pub observables: Vec<ObsRow>,
    /// Padded row count of `a_cols` (a multiple of [`SIMD_PAD`], ≤ [`DENSE_MAX`]; 0 = use the
    /// CSR rows).
    np: usize,
    /// State length: 2n, or n + np on the dense path, rounded up to [`SIMD_PAD`].
    len: usize,
    /// dp54's modal coordinates, if in use (see [`Eom::use_modal`]).
    modal: Option<Modal>,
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

/// −M⁻¹(C ι) over the free DOFs `free` (masses `m`) of `sys` under a prescribed base motion
/// with its own influence vector ι; empty when there is no such term to form (see
/// [`Eom::base_velocity_in`]). With y = x_f − ι_f x_b the free rows of M ẍ + C ẋ + K x = f u
/// become M ÿ + C_ff ẏ + K_ff y = f u − M ι a_b − (C ι)_f v_b − (K ι)_f x_b, and K·ι = 0.
fn base_velocity_input(sys: &LinearSystem, free: &[usize], m: &[f64]) -> Vec<f64> {
    let Some(iota) = &sys.influence else {
        return Vec::new();
    };
    if sys.base_gain == 0.0 {
        return Vec::new();
    }
    let ci: Vec<f64> = free
        .iter()
        .map(|&i| (0..sys.n()).map(|j| sys.c[i][j] * iota[j]).sum::<f64>())
        .collect();
    if ci.iter().all(|&v| v == 0.0) {
        return Vec::new();
    }
    ci.iter().zip(m).map(|(c, mi)| -c / mi).collect()
}

impl Eom {
    /// Assemble from a model for the drive of `opts` (options already validated).
    pub fn new(model: &Model, opts: &SimOptions, gap: Option<f64>) -> Result<Eom, SimError> {
        Eom::from_system(
            &model.system(opts.drive),
            &model.pin_joint_springs(),
            opts,
            gap,
        )
    }

    /// Assemble from a linear system and its pin-joint springs ((DOF a, DOF b, k) each).
    pub fn from_system(
        sys: &LinearSystem,
        joint: &[(usize, usize, f64)],
        opts: &SimOptions,
        gap: Option<f64>,
    ) -> Result<Eom, SimError> {
        let free = sys.free();
        let n = free.len();
        let mut dof_of = vec![None; sys.n()];
        for (d, &i) in free.iter().enumerate() {
            dof_of[i] = Some(d);
        }
        let masses = &sys.masses;
        let m: Vec<f64> = free.iter().map(|&i| masses[i]).collect();
        if let Some(d) = m.iter().position(|&v| !(v.is_finite() && v > 0.0)) {
            return Err(SimError::BadModel(format!(
                "{} has mass {} kg; every free degree of freedom needs a positive mass",
                sys.names[free[d]], m[d]
            )));
        }
        let m_driven = sys.driven.iter().map(|&i| masses[i]).sum();
        let (k, c) = (&sys.k, &sys.c);
        let k_ff: Dense = free
            .iter()
            .map(|&i| free.iter().map(|&j| k[i][j]).collect())
            .collect();
        let c_ff: Dense = free
            .iter()
            .map(|&i| free.iter().map(|&j| c[i][j]).collect())
            .collect();
        let beta = sys.base_gain;
        // ÿ = −M⁻¹(K y + C ẏ) + g u: g = −β + f/m (−1 for the prescribed acceleration).
        let fm: Vec<f64> = free
            .iter()
            .zip(&m)
            .map(|(&i, &mi)| sys.force_in[i] / mi)
            .collect();
        let force_input = fm.iter().any(|&v| v != 0.0);
        // The frame follows the base along ι (1 on every x translation).
        let iota = |i: usize| sys.influence.as_ref().map_or(1.0, |r| r[i]);
        let g_real: Vec<f64> = free
            .iter()
            .zip(&fm)
            .map(|(&i, &f)| -beta * iota(i) + f)
            .collect();
        let base_velocity_in = base_velocity_input(sys, &free, &m);
        // An absolute velocity or displacement is the relative one plus the base's only on an
        // x translation (ι = 1), whatever damps the frame.
        if beta != 0.0 && sys.influence.is_some() && (opts.want_velocity || opts.want_displacement)
        {
            let moved = opts.outputs.iter().find(|&&i| iota(i) != 1.0);
            if let Some(&i) = moved {
                return Err(SimError::BadModel(format!(
                    "`{}` is not an x translation (its influence is {}), so its absolute velocity and displacement are not its relative ones plus the base's",
                    sys.names[i],
                    iota(i)
                )));
            }
        }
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
        let len = if np > 0 { n + np } else { 2 * n }.div_ceil(SIMD_PAD) * SIMD_PAD;
        let g = (0..np)
            .map(|i| if i < n { g_real[i] } else { 0.0 })
            .collect();
        let springs = joint
            .iter()
            .map(|&(a, b, k)| JointSpring {
                a: dof_of[a],
                b: dof_of[b],
                k,
            })
            .collect();
        let lin = |o: &Observable| -> Result<ObsRow, SimError> {
            let mut r = ObsRow {
                input: o.input,
                ..ObsRow::default()
            };
            for &(i, w) in &o.accel {
                match dof_of[i] {
                    Some(d) => {
                        r.accel.push((d, w));
                        r.direct += w * fm[d];
                    }
                    None => r.input += w * beta,
                }
            }
            for (src, dst) in [(&o.vel, &mut r.vel), (&o.disp, &mut r.disp)] {
                for &(i, w) in src {
                    match dof_of[i] {
                        Some(d) => dst.push((d, w)),
                        None if beta == 0.0 => {}
                        None => {
                            return Err(SimError::BadModel(format!(
                                "the output `{}` reads the velocity or displacement of a driven degree of freedom that moves",
                                o.name
                            )));
                        }
                    }
                }
            }
            if beta != 0.0 && !(r.vel.is_empty() && r.disp.is_empty()) {
                return Err(SimError::BadModel(format!(
                    "the output `{}` reads relative motion under a prescribed base drive",
                    o.name
                )));
            }
            Ok(r)
        };
        let force_obs = match &sys.force {
            ForceDef::Net => None,
            ForceDef::Observable(o) => Some(lin(o)?),
        };
        let observables = sys.observables.iter().map(lin).collect::<Result<_, _>>()?;
        let outputs = opts
            .outputs
            .iter()
            .map(|&i| dof_of[i].map_or(OutNode::Driven, OutNode::Free))
            .collect();
        let mut eom = Eom {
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
            // Only a joint's folding needs them back.
            a_cols_linear: if gap.is_some() {
                a_cols[..np * n].to_vec()
            } else {
                Vec::new()
            },
            a_cols: Aligned::from_slice(&a_cols),
            bias: vec![0.0; np],
            g,
            g_real,
            fm,
            force_input,
            beta,
            base_velocity_in,
            force_obs,
            observables,
            np,
            len,
            modal: None,
            springs,
            gap,
            outputs,
            want_velocity: opts.want_velocity,
            want_displacement: opts.want_displacement,
            fs: opts.fs,
        };
        if eom.gap.is_some() {
            // Every spring starts at rest, in its slip region.
            eom.set_regions(&vec![0; eom.springs.len()]);
        }
        Ok(eom)
    }

    /// Length of a state vector (see the module doc): the modal state's in modal coordinates.
    pub fn state_len(&self) -> usize {
        self.modal.as_ref().map_or(self.len, |m| m.len)
    }

    /// Length of a physical state vector [y (n), ẏ (n), zeros].
    pub fn physical_len(&self) -> usize {
        self.len
    }

    /// Whether the state is in modal coordinates.
    pub fn is_modal(&self) -> bool {
        self.modal.is_some()
    }

    /// Switch the state to the modal coordinates of `mf` (see [`Modal`]); only for a linear
    /// joint on the dense path (returns false, and changes nothing, otherwise).
    pub(crate) fn use_modal(&mut self, mf: &super::exact::ModalForm) -> bool {
        if self.gap.is_some() || self.np == 0 {
            return false;
        }
        let n = self.n;
        let m = mf.keep.len();
        let len = (2 * m).div_ceil(SIMD_PAD) * SIMD_PAD;
        let rows = (2 * n).div_ceil(SIMD_PAD) * SIMD_PAD;
        let (mut l1, mut l2, mut b) = (
            Aligned::zeros(len),
            Aligned::zeros(len),
            Aligned::zeros(len),
        );
        let mut t = Aligned::zeros(rows * 2 * m);
        for (c, &(j, w)) in mf.keep.iter().enumerate() {
            let (lam, bj) = (mf.lam[j], mf.input(j));
            (l1[2 * c], l1[2 * c + 1]) = (lam.re, lam.re);
            (l2[2 * c], l2[2 * c + 1]) = (-lam.im, lam.im);
            (b[2 * c], b[2 * c + 1]) = (bj.re, bj.im);
            for i in 0..2 * n {
                // z̃ = [s r y; r ẏ]: physical row i from scaled row i.
                let scale = if i < n { mf.s * mf.r[i] } else { mf.r[i - n] };
                let e = mf.v[(i, j)] * (w / scale);
                t[2 * c * rows + i] = e.re;
                t[(2 * c + 1) * rows + i] = -e.im;
            }
        }
        self.modal = Some(Modal {
            m,
            len,
            l1,
            l2,
            b,
            t,
            rows,
        });
        true
    }

    /// The modal right-hand side's coefficients [l1, l2, b] per state component (see
    /// [`modal_rhs_vector`]), in modal coordinates.
    #[inline(always)]
    pub(crate) fn modal_coefficients(&self) -> Option<[&[f64]; 3]> {
        self.modal
            .as_ref()
            .map(|md| [&md.l1[..], &md.l2[..], &md.b[..]])
    }

    /// The physical state [y; ẏ] of the modal state `z` into `p` (whole vectors: the first 2n
    /// rounded up to [`SIMD_PAD`] components are written). Only in modal coordinates.
    #[inline(always)]
    pub(crate) fn physical1<S: pulp::Simd>(&self, simd: S, z: &[f64], p: &mut [f64]) {
        let md = self.modal.as_ref().expect("modal coordinates");
        let (rows, k) = (md.rows, 2 * md.m);
        let (out, _) = S::as_mut_simd_f64s(&mut p[..rows]);
        dense_matvec(simd, &md.t, rows, &z[..k], out);
    }

    /// Fold the joint's law for frozen `regions` (one per spring) into the dense matrix: the
    /// correction Δ = −0.9 k s (s = δ in the slip region, ±g beyond) acts −Δ/m_a on ÿ_a and
    /// +Δ/m_b on ÿ_b, so a slipping spring adds ±0.9 k/m to four entries of the displacement
    /// columns and a bearing one adds ∓0.9 k g/m to two rows of the bias. Does nothing on the
    /// CSR path (which applies the springs in [`Eom::rhs`]) or for a linear joint.
    pub fn set_regions(&mut self, regions: &[i8]) {
        let (Some(g), np) = (self.gap, self.np) else {
            return;
        };
        if np == 0 {
            return;
        }
        self.a_cols[..np * self.n].copy_from_slice(&self.a_cols_linear);
        self.bias.fill(0.0);
        let f = 1.0 - super::spring::SLIP_STIFFNESS_FRACTION;
        for (s, &r) in self.springs.iter().zip(regions) {
            // (row, sign of Δ's action on it): −Δ on a, +Δ on b.
            let ends = [(s.a, -1.0), (s.b, 1.0)];
            for (row, act) in ends {
                let Some(i) = row else { continue };
                // Δ/m_i = −f k s/m_i, acting with sign `act`.
                let w = -act * f * s.k / self.m[i];
                if r == 0 {
                    // s = y_a − y_b.
                    for (col, sign) in ends.map(|(c, act)| (c, -act)) {
                        if let Some(j) = col {
                            self.a_cols[j * np + i] += w * sign;
                        }
                    }
                } else {
                    self.bias[i] += w * if r > 0 { g } else { -g };
                }
            }
        }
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

    /// ż = f(z) for base acceleration `u`, with the joint regions frozen (the CSR path reads
    /// `regions`; the dense path has them folded in by [`Eom::set_regions`]). `z` and `dz` have
    /// [`Eom::state_len`] components.
    #[inline(always)]
    pub fn rhs<S: pulp::Simd>(&self, simd: S, z: &[f64], u: f64, regions: &[i8], dz: &mut [f64]) {
        if let Some(md) = &self.modal {
            return md.rhs(simd, z, u, dz);
        }
        let (n, np) = (self.n, self.np);
        if np > 0 {
            let lanes = std::mem::size_of::<S::f64s>() / std::mem::size_of::<f64>();
            macro_rules! fixed {
                ($($nv:literal)*) => {
                    match np / lanes {
                        $($nv => return self.rhs_dense::<S, $nv>(simd, z, u, dz),)*
                        _ => return self.rhs_dense::<S, 0>(simd, z, u, dz),
                    }
                };
            }
            fixed!(1 2 3 4 5 6 7 8);
        }
        let (y, v) = z[..2 * n].split_at(n);
        let (dy, dv) = dz[..2 * n].split_at_mut(n);
        dy.copy_from_slice(v);
        for (i, d) in dv.iter_mut().enumerate() {
            *d = self.row(i, y, v) + self.g[i] * u;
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

    /// The dense path of [`Eom::rhs`] for `NV` SIMD vectors of rows (0: any count, loops): ẏ
    /// is np values copied from offset n (the padding beyond 2n is zero), then ÿ is stored over
    /// them from offset n as whole vectors: −M⁻¹[K C]·z by column axpys, plus the bias, minus u
    /// on the real rows.
    #[inline(always)]
    fn rhs_dense<S: pulp::Simd, const NV: usize>(
        &self,
        simd: S,
        z: &[f64],
        u: f64,
        dz: &mut [f64],
    ) {
        let (n, np) = (self.n, self.np);
        let (src, _) = S::as_simd_f64s(&z[n..n + np]);
        let (dy, _) = S::as_mut_simd_f64s(&mut dz[..np]);
        if NV > 0 {
            // A fixed-length copy (a slice copy of run-time length is a memmove call).
            dy[..NV].copy_from_slice(&src[..NV]);
        } else {
            dy.copy_from_slice(src);
        }
        let (dv, _) = S::as_mut_simd_f64s(&mut dz[n..n + np]);
        if NV > 0 {
            matvec_fixed::<S, NV>(simd, &self.a_cols, np, &z[..2 * n], &mut dv[..NV]);
        } else {
            dense_matvec(simd, &self.a_cols, np, &z[..2 * n], dv);
        }
        let (bias, _) = S::as_simd_f64s(&self.bias);
        let (neg, _) = S::as_simd_f64s(&self.g);
        let us = simd.splat_f64s(u);
        for ((d, &b), &m) in dv.iter_mut().zip(bias).zip(neg) {
            *d = simd.mul_add_f64s(m, us, simd.add_f64s(*d, b));
        }
    }

    /// Append the outputs at one sample: state `z`, drive `u`, driven velocity and displacement.
    /// Uses the joint's true law (continuous, so equal to the frozen one at a region boundary).
    /// Largest |−M⁻¹(K y + C ẏ)| over the free output nodes for the physical state
    /// `z` = [y; ẏ; …]: their accelerations less the drive's exact part (the drive and the
    /// joint's correction are left out). Linear in `z`, so on an error estimate it bounds the
    /// outputs' acceleration error (dp54's error norm, issue 22 item 10).
    pub(crate) fn output_accel_max(&self, z: &[f64]) -> f64 {
        let (y, v) = z.split_at(self.n);
        self.outputs
            .iter()
            .filter_map(|o| match *o {
                OutNode::Free(i) => Some(self.row(i, y, v).abs()),
                OutNode::Driven => None,
            })
            .fold(0.0, f64::max)
    }

    /// The sample's outputs into `out`.
    pub fn write_outputs(
        &self,
        z: &[f64],
        u: f64,
        vd: f64,
        xd: f64,
        out: &mut super::plant::SimOutput,
    ) {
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
        let accel = |i: usize| -> f64 {
            let a = self.row(i, y, v) + corr(i);
            if self.force_input {
                a + self.fm[i] * u
            } else {
                a
            }
        };
        let beta = self.beta;
        for (o, node) in self.outputs.iter().enumerate() {
            let (a, vel, x) = match *node {
                OutNode::Free(i) => (accel(i), v[i] + beta * vd, y[i] + beta * xd),
                OutNode::Driven => (beta * u, beta * vd, beta * xd),
            };
            out.accel[o].push(a);
            if self.want_velocity {
                out.velocity[o].push(vel);
            }
            if self.want_displacement {
                out.displacement[o].push(x);
            }
        }
        for (row, dest) in self.observables.iter().zip(out.extra.iter_mut()) {
            dest.push(row.eval(u, y, v, &accel));
        }
        if let Some(row) = &self.force_obs {
            out.force.push(row.eval(u, y, v, &accel));
            return;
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

/// An observable on the free DOFs (see [`crate::model::system::Observable`]): weights on the
/// absolute accelerations, the relative velocities and displacements (absolute too when the
/// driven DOFs do not move, the only case with velocity or displacement weights), and the input
/// (with the driven DOFs' accelerations and the free DOFs' direct terms f/m folded in).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObsRow {
    /// (free DOF, weight) on absolute accelerations.
    pub accel: Vec<(usize, f64)>,
    /// (free DOF, weight) on velocities.
    pub vel: Vec<(usize, f64)>,
    /// (free DOF, weight) on displacements.
    pub disp: Vec<(usize, f64)>,
    /// Weight on the input (with the driven DOFs' accelerations folded in).
    pub input: f64,
    /// Σ w·f/m over `accel`: the accelerations' direct input terms (for a plant whose
    /// acceleration coefficients leave them out).
    pub direct: f64,
}

impl ObsRow {
    /// Its value for input `u`, state (y, v), and `accel(i)` the absolute acceleration of free
    /// DOF i (with its direct input term).
    fn eval(&self, u: f64, y: &[f64], v: &[f64], accel: &dyn Fn(usize) -> f64) -> f64 {
        let mut s = self.input * u;
        for &(i, w) in &self.accel {
            s += w * accel(i);
        }
        for &(i, w) in &self.vel {
            s += w * v[i];
        }
        for &(i, w) in &self.disp {
            s += w * y[i];
        }
        s
    }
}

/// dp54's modal coordinates for a linear joint: the state is q = V⁻¹z̃ of the kept modes
/// (see [`super::exact`]), interleaved `[Re q₀, Im q₀, Re q₁, Im q₁, …, zeros]` so that the
/// state fills whole SIMD vectors with the least padding, and each mode obeys
/// q̇ = λq + b·a(t): per SIMD vector a swap of each (Re, Im) pair and three fused operations,
/// instead of a dense matrix-vector product. The physical state is
/// z = Re(Σ_j w_j T_j q_j) (w the weights of the kept modes), one matrix-vector product, which
/// dp54 takes once per try for its error (so the norm is the physical one). A Runge–Kutta
/// method commutes with a linear change of coordinates, so the steps are those of the
/// physical coordinates.
#[derive(Debug, Clone)]
struct Modal {
    /// Modes kept.
    m: usize,
    /// State length: 2m rounded up to [`SIMD_PAD`].
    len: usize,
    /// Per component: Re λ on both of a mode's pair (multiplies the component itself).
    l1: Aligned,
    /// Per component: −Im λ on Re, +Im λ on Im (multiplies the other of the pair).
    l2: Aligned,
    /// Per component: Re b, Im b (multiplies the drive).
    b: Aligned,
    /// [Re(wT_j), −Im(wT_j)] column pairs, column-major, `rows` rows (the 2n physical rows,
    /// padded) by 2m columns, the state's order.
    t: Aligned,
    rows: usize,
}

impl Modal {
    /// q̇ = λq + b·u: Re q̇ = Re λ Re q − Im λ Im q + Re b u, Im q̇ = Re λ Im q + Im λ Re q +
    /// Im b u, per SIMD vector of components (the pairs never straddle a vector: every width
    /// but the scalar one holds whole pairs, and the scalar one takes the pairs in a loop).
    #[inline(always)]
    fn rhs<S: pulp::Simd>(&self, simd: S, z: &[f64], u: f64, dz: &mut [f64]) {
        let len = self.len;
        if std::mem::size_of::<S::f64s>() != std::mem::size_of::<S::c64s>() {
            for (k, d) in dz[..len].iter_mut().enumerate() {
                let other = z[k ^ 1];
                // The vector path's fused multiply-adds, in its order (same bits).
                *d = self.l1[k].mul_add(z[k], self.l2[k].mul_add(other, self.b[k] * u));
            }
            return;
        }
        let (q, _) = S::as_simd_f64s(&z[..len]);
        let (l1, _) = S::as_simd_f64s(&self.l1);
        let (l2, _) = S::as_simd_f64s(&self.l2);
        let (b, _) = S::as_simd_f64s(&self.b);
        let (d, _) = S::as_mut_simd_f64s(&mut dz[..len]);
        let us = simd.splat_f64s(u);
        for k in 0..d.len() {
            d[k] = modal_rhs_vector(simd, [l1[k], l2[k], b[k]], q[k], us);
        }
    }
}

/// One SIMD vector of [`Modal::rhs`] (an instruction set whose vectors hold whole (Re, Im)
/// pairs): q̇ = l1·q + (l2·q_swapped + b·u), `c` = [l1, l2, b] of those components and `us`
/// the drive in every lane. [`super::dp54`]'s fused modal stages call it too, so they give the
/// bits of the staged path.
#[inline(always)]
pub(crate) fn modal_rhs_vector<S: pulp::Simd>(
    simd: S,
    c: [S::f64s; 3],
    q: S::f64s,
    us: S::f64s,
) -> S::f64s {
    let pair: S::c64s = pulp::bytemuck::cast(q);
    let swapped: S::f64s = pulp::bytemuck::cast(simd.swap_re_im_c64s(pair));
    let t = simd.mul_add_f64s(c[1], swapped, simd.mul_f64s(c[2], us));
    simd.mul_add_f64s(c[0], q, t)
}

/// out = A·z for up to eight SIMD vectors of rows: the accumulators are a fixed-size array
/// that stays in registers (one set per chain of columns, added at the end).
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
    // np = NV vectors of rows: each column is NV whole vectors, and every index below is a
    // constant after unrolling (a chain picked at run time would put the accumulators in memory).
    debug_assert_eq!(
        np * std::mem::size_of::<f64>(),
        NV * std::mem::size_of::<S::f64s>()
    );
    let zero = simd.splat_f64s(0.0);
    let mut acc = [[[zero; NV]; CHAINS]; NS];
    let (cols, _) = S::as_simd_f64s(&a[..zlen * np]);
    let z: [&[f64]; NS] = std::array::from_fn(|s| &zs[s * zlen..(s + 1) * zlen]);
    let full = zlen / CHAINS;
    let zq: [&[[f64; CHAINS]]; NS] = std::array::from_fn(|s| z[s].as_chunks::<CHAINS>().0);
    for (q, quad) in cols[..full * CHAINS * NV]
        .chunks_exact(CHAINS * NV)
        .enumerate()
    {
        for s in 0..NS {
            let zq = &zq[s][q];
            for c in 0..CHAINS {
                let zc = simd.splat_f64s(zq[c]);
                for r in 0..NV {
                    acc[s][c][r] = simd.mul_add_f64s(quad[c * NV + r], zc, acc[s][c][r]);
                }
            }
        }
    }
    // The last zlen mod CHAINS columns, each to its chain.
    let rest = &cols[full * CHAINS * NV..];
    for c in 0..CHAINS {
        let j = full * CHAINS + c;
        if j < zlen {
            let col = &rest[c * NV..(c + 1) * NV];
            for s in 0..NS {
                let zc = simd.splat_f64s(z[s][j]);
                for r in 0..NV {
                    acc[s][c][r] = simd.mul_add_f64s(col[r], zc, acc[s][c][r]);
                }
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
                    *e = simd.mul_add_f64s(x, zc, *e);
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

/// [`Eom::rhs`] as a [`pulp::WithSimd`] operation.
pub(crate) struct Rhs<'a> {
    pub(crate) eom: &'a Eom,
    pub(crate) z: &'a [f64],
    pub(crate) u: f64,
    pub(crate) regions: &'a [i8],
    pub(crate) dz: &'a mut [f64],
}

impl pulp::WithSimd for Rhs<'_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        self.eom.rhs(simd, self.z, self.u, self.regions, self.dz)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimOptions;

    /// `eom.rhs` on the best instruction set this CPU has.
    fn rhs(eom: &Eom, z: &[f64], u: f64, regions: &[i8], dz: &mut [f64]) {
        crate::simd::dispatch(Rhs {
            eom,
            z,
            u,
            regions,
            dz,
        })
    }

    /// The modal right-hand side (the best instruction set's vector path and the scalar one)
    /// against the physical one: for random modal states q (padding zero) and drives u, the physical image of q̇ must be ż = f(z) at z = physical(q), within
    /// 1e-12 of the largest |ż| component (measured 7.5e-15: the eigendecomposition's own
    /// residual, and 34-term sums of roundings; a wrong eigenvalue, input or column of the
    /// back-transformation is off by the order of |ż|). The modal derivative's padding stays
    /// zero.
    #[test]
    fn modal_rhs_is_the_physical_rhs() {
        use rand::{RngExt, SeedableRng};
        let m = Model::los_alamos();
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(11);
        let phys = Eom::new(&m, &SimOptions::default(), None).unwrap();
        let mut modal = phys.clone();
        let mf = super::super::exact::ModalForm::new(&phys).unwrap();
        assert!(modal.use_modal(&mf));
        let md = modal.modal.clone().unwrap();
        let (n, len, plen) = (phys.n, modal.state_len(), phys.physical_len());
        let conv = |q: &[f64], p: &mut [f64]| {
            crate::simd::dispatch(|| modal.physical1(pulp::Scalar::new(), q, p))
        };
        let mut worst = 0.0f64;
        for _ in 0..100 {
            let mut q = vec![0.0; len];
            for x in &mut q[..2 * md.m] {
                *x = (rng.random::<f64>() - 0.5) * 1e-4;
            }
            let u = (rng.random::<f64>() - 0.5) * 20.0;
            let mut z = vec![0.0; plen];
            conv(&q, &mut z);
            let (mut dq, mut dz, mut dzq) = (vec![0.0; len], vec![0.0; plen], vec![0.0; plen]);
            rhs(&phys, &z, u, &[], &mut dz);
            let scale = dz[..2 * n].iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // The best instruction set's vector path, and the scalar path's loop over pairs.
            for scalar in [false, true] {
                if scalar {
                    use pulp::Simd;
                    pulp::Scalar::new().vectorize(Rhs {
                        eom: &modal,
                        z: &q,
                        u,
                        regions: &[],
                        dz: &mut dq,
                    });
                } else {
                    rhs(&modal, &q, u, &[], &mut dq);
                }
                conv(&dq, &mut dzq);
                for i in 0..2 * n {
                    worst = worst.max((dzq[i] - dz[i]).abs() / scale);
                }
                assert!(dq[2 * md.m..].iter().all(|&v| v == 0.0), "padding {dq:?}");
            }
        }
        assert!(worst <= 1e-12, "worst {worst:e} of the largest |ż|");
        assert!(worst > 0.0, "the two paths are independent computations");
    }

    /// The dense SIMD right-hand side against its slow twin, the CSR rows with the joint's
    /// springs applied one by one (np = 0), on random states of the default model, for the
    /// linear joint and for a slide-and-bang joint in random regions folded into the matrix:
    /// within 1e-13 of the largest |ż| component (the two sum the same products in different
    /// orders; 34 terms of rounding 1.1e-16 each, the folded entries one rounding more). The
    /// dense state's padding stays zero.
    #[test]
    fn dense_rhs_equals_csr_rows() {
        use rand::{RngExt, SeedableRng};
        let m = Model::los_alamos();
        let mut rng = rand_chacha::ChaCha20Rng::seed_from_u64(7);
        for gap in [None, Some(3e-7)] {
            let mut fast = Eom::new(&m, &SimOptions::default(), gap).unwrap();
            assert!(fast.np > 0, "the default model takes the dense path");
            assert!(!fast.springs.is_empty());
            let n = fast.n;
            assert!(fast.state_len() >= n + fast.np && fast.state_len().is_multiple_of(SIMD_PAD));
            let mut slow = fast.clone();
            slow.np = 0;
            slow.len = 2 * n;
            let (mut a, mut b) = (vec![0.0; fast.state_len()], vec![0.0; 2 * n]);
            for _ in 0..100 {
                let regions: Vec<i8> = (0..fast.springs.len())
                    .map(|_| rng.random_range(-1..=1))
                    .collect();
                fast.set_regions(&regions);
                let z: Vec<f64> = (0..2 * n)
                    .map(|i| (rng.random::<f64>() - 0.5) * if i < n { 1e-6 } else { 1e-2 })
                    .collect();
                let mut zp = z.clone();
                zp.resize(fast.state_len(), 0.0);
                let u = rng.random::<f64>() * 10.0;
                rhs(&fast, &zp, u, &[], &mut a);
                rhs(&slow, &z, u, &regions, &mut b);
                let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (x, y) in a.iter().zip(&b) {
                    assert!(
                        (x - y).abs() <= 1e-13 * scale,
                        "{gap:?}: {x} vs {y} (scale {scale:e})"
                    );
                }
                assert!(
                    a[2 * n..].iter().all(|&v| v == 0.0),
                    "padding {:?}",
                    &a[2 * n..]
                );
            }
        }
    }

    /// Folding is undone exactly: back in the slip region everywhere, then linear-joint
    /// matrix entries plus the slip terms; every region set twice gives the same matrix.
    #[test]
    fn set_regions_is_a_function_of_the_regions() {
        let m = Model::los_alamos();
        let mut e = Eom::new(&m, &SimOptions::default(), Some(1e-7)).unwrap();
        let ns = e.springs.len();
        let start = (e.a_cols.to_vec(), e.bias.clone());
        assert!(
            start.1.iter().all(|&b| b == 0.0),
            "at rest all slip: no bias"
        );
        assert_ne!(
            start.0[..e.np * e.n],
            e.a_cols_linear[..],
            "slip terms folded in"
        );
        e.set_regions(&vec![1; ns]);
        assert_eq!(
            e.a_cols[..e.np * e.n],
            e.a_cols_linear[..],
            "all bearing: linear K"
        );
        assert!(e.bias.iter().any(|&b| b != 0.0));
        e.set_regions(&vec![0; ns]);
        assert_eq!((e.a_cols.to_vec(), e.bias.clone()), start);
    }
}

/// f64 storage whose first element sits on a 64-byte boundary (a cache line, one AVX-512
/// vector), so that no whole-vector load or store splits across two lines.
#[derive(Debug)]
pub(crate) struct Aligned {
    buf: Vec<f64>,
    off: usize,
    len: usize,
}

impl Aligned {
    /// `len` zeros.
    pub(crate) fn zeros(len: usize) -> Aligned {
        let buf = vec![0.0; len + 7];
        // Where the address cannot be aligned (never on the targets we build), stay correct.
        let off = buf.as_ptr().align_offset(64);
        let off = if off < 8 { off } else { 0 };
        Aligned { buf, off, len }
    }

    /// A copy of `s`.
    pub(crate) fn from_slice(s: &[f64]) -> Aligned {
        let mut a = Aligned::zeros(s.len());
        a.copy_from_slice(s);
        a
    }
}

impl Clone for Aligned {
    fn clone(&self) -> Aligned {
        Aligned::from_slice(self)
    }
}

impl std::ops::Deref for Aligned {
    type Target = [f64];
    fn deref(&self) -> &[f64] {
        &self.buf[self.off..self.off + self.len]
    }
}

impl std::ops::DerefMut for Aligned {
    fn deref_mut(&mut self) -> &mut [f64] {
        &mut self.buf[self.off..self.off + self.len]
    }
}
