//! The hybrid model (issue #21, item 4): the finite-element table of [`crate::fe`] coupled to
//! the lumped shaker, fixture and driver bar at the driver-bar attachment line.
//!
//! A hybrid file is a lumped file whose table nodes, table–table connections and
//! driver-bar-to-table springs are left out, with a `[table]` that carries `[[table.link]]`s.
//! The FE table *replaces* the lumped table: its mass, stiffness and supports come from the
//! plate alone, so nothing is counted twice (the lumped nodes kept are A–H, K, L in the Kimball
//! example; `tests/fe_coupling.rs` sums the mass).
//!
//! # Conventions
//!
//! - **Lumped DOFs** keep x only (metres, model order), then the drive path's DOFs
//!   ([`super::system`]); the table's coordinates come last.
//! - **Links.** A `[[table.link]]` from lumped node i to the line x = x_l, y₀ ≤ y ≤ y₁ of the
//!   table is one spring k (and damper c) in x between x_i and the line's mean displacement
//!   ū = Σⱼ wⱼ (uⱼ + e·θyⱼ) over the mesh nodes j on the line (the mesh column nearest x_l). The
//!   weights wⱼ are the nodes' tributary lengths along the line over its length (Σ wⱼ = 1; a node
//!   at an end of the line gets half a spacing). So a rigid table edge meets exactly k, the sum of
//!   the lumped springs it replaces (k_1E + k_2E for E). The lever e = z − z₀ is the link's height
//!   above the neutral plane (`z` measured from the underside; default the neutral plane, e = 0):
//!   u at height z is u₀ + (z − z₀)·θy. A link touches u and θy only.
//! - **Drilling rotation** θz: no link, support or channel acts on it; it keeps the shell's
//!   stabilizing stiffness and inertia ([`crate::fe::shell::ShellOptions`]), so it is neither
//!   singular nor coupled to the lumped model.
//! - **Channels** name a lumped node (`"A"`) or a table point with an axis (`"8:x"`, `"7:z"`;
//!   a bare point name means x). A table channel reads the point's bilinear interpolation of
//!   the nodal translations; it is an [`Observable`] of the coupled system.
//! - **Reduced coordinates** q: the table's displacement is T q with T from
//!   [`crate::fe::reduce`] (TᵀMT = I): unit masses, so the hybrid's M stays diagonal and the
//!   result is an ordinary [`LinearSystem`]. Its K and C are full: the links couple q with the
//!   driver bar, and TᵀCT (film and bearings) is kept whole.

use miette::NamedSource;

use super::build::{ModelError, q, sp};
use super::file::FileDoc;
use super::lumped::{Dense, Model};
use super::shaker::DriveKind;
use super::system::{ForceDef, LinearSystem, Observable};
use super::table::{Table, build_table};
use crate::fe::assemble::{Assembled, FIXED, assemble, translational};
use crate::fe::mesh::Mesh;
use crate::fe::reduce::{ReduceOptions, Reduced, reduce};
use crate::units::Dimension;

/// A link from a lumped node to a line of the table (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// The lumped node's name.
    pub name: String,
    /// Its index in [`Hybrid::lumped`].
    pub node: usize,
    /// Stiffness, N/m.
    pub k: f64,
    /// Damping, kg/s.
    pub c: f64,
    /// ū = Σ w x_d over the table's free DOFs d (u and θy of the line's nodes).
    pub dofs: Vec<(usize, f64)>,
    /// The mesh nodes on the line.
    pub nodes: Vec<usize>,
}

/// Where a channel reads.
#[derive(Debug, Clone, PartialEq)]
pub enum ChannelAt {
    /// A lumped node (index in [`Hybrid::lumped`]).
    Node(usize),
    /// A table point along an axis (0 = x, 1 = y, 2 = z): Σ w x_d over the table's free DOFs.
    Table {
        /// The point's name.
        point: String,
        /// Axis.
        axis: usize,
        /// Interpolation weights on free DOFs.
        dofs: Vec<(usize, f64)>,
    },
}

/// A channel of the hybrid model.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridChannel {
    /// Label.
    pub name: String,
    /// What it reads.
    pub at: ChannelAt,
}

/// The validated hybrid model.
#[derive(Debug, Clone)]
pub struct Hybrid {
    /// Title.
    pub title: String,
    /// The lumped part (shaker, fixture, driver bar), with its lumped channels only.
    pub lumped: Model,
    /// The table.
    pub table: Table,
    /// Its mesh.
    pub mesh: Mesh,
    /// K, M, C of the supported table (no constraints).
    pub asm: Assembled,
    /// The links.
    pub links: Vec<Link>,
    /// All channels, file order.
    pub channels: Vec<HybridChannel>,
    /// The `[test]` part as written (validated by the control module).
    pub test: Option<super::file::TestDoc>,
    /// The file, for rendering errors.
    pub source: NamedSource<String>,
}

/// The coupled system with a general (possibly full) mass matrix: what both the reduced model
/// and its slow twin, the full FE table, assemble into.
#[derive(Debug, Clone, PartialEq)]
pub struct Coupled {
    /// DOF labels.
    pub names: Vec<String>,
    /// Mass, full.
    pub m: Dense,
    /// Stiffness, full.
    pub k: Dense,
    /// Damping, full.
    pub c: Dense,
    /// Driven DOFs (follow β·u).
    pub driven: Vec<usize>,
    /// β.
    pub base_gain: f64,
    /// Force per unit input on each DOF.
    pub force_in: Vec<f64>,
    /// The force output: the net external x force (prescribed acceleration) or the coil force.
    pub force: Observable,
    /// The drive path's observables (indices as in [`Model::system`]).
    pub observables: Vec<Observable>,
    /// The channels as observables (absolute acceleration along their axis).
    pub channels: Vec<(String, Observable)>,
    /// Unit of the input.
    pub input_unit: &'static str,
    /// Number of the lumped model's own nodes (the first DOFs).
    pub n_nodes: usize,
    /// First DOF of the table's coordinates.
    pub table_offset: usize,
    /// Total mass in x, kg: lumped nodes plus the table (rᵀMr of the coordinates' x translation).
    pub x_mass: f64,
}

/// Maps physical (DOF, weight) pairs of the table to the weights of its coordinates.
type RowMap<'a> = dyn Fn(&[(usize, f64)]) -> Vec<f64> + 'a;

/// The table in its own coordinates, for [`Hybrid::couple`].
#[derive(Clone, Copy)]
struct TableBlocks<'a> {
    /// Mass (dense, r × r).
    m: &'a Dense,
    /// Stiffness.
    k: &'a Dense,
    /// Damping.
    c: &'a Dense,
    /// Physical weights → coordinates' weights.
    row: &'a RowMap<'a>,
    /// The coordinates' x-translation row of the mass (Σ_b m_ab r_b).
    xm: &'a [f64],
    /// The table's x mass, kg.
    x_mass: f64,
}

/// The reduced hybrid: a [`LinearSystem`] and its channels.
#[derive(Debug, Clone)]
pub struct HybridSystem {
    /// The system over lumped DOFs + the table's reduced coordinates (diagonal M).
    pub sys: LinearSystem,
    /// Channels: label and observable (absolute acceleration).
    pub channels: Vec<(String, Observable)>,
    /// The reduction.
    pub reduced: Reduced,
    /// First DOF of the table's coordinates in `sys`.
    pub table_offset: usize,
    /// Total x mass, kg.
    pub x_mass: f64,
}

fn invalid(message: String, span: std::ops::Range<usize>, label: &str) -> ModelError {
    ModelError::Invalid {
        message,
        span: sp(span),
        label: label.into(),
    }
}

/// Read a hybrid model from TOML text.
///
/// # Errors
/// The lumped part's and the table's errors, and: a link to an unknown lumped node, a link line
/// outside the table or with no mesh node, a channel on an unknown point or axis, a test mass
/// (place added masses in `[table]` instead).
pub fn load_hybrid_str(text: &str, name: &str) -> Result<Hybrid, miette::Report> {
    let _ = super::build::take_unusual();
    let (doc, source) = super::build::parse_doc(text, name)?;
    hybrid_from_doc(doc, source)
}

/// Stage 2 of [`load_hybrid_str`]: the parsed file into the hybrid model (its unusual values
/// recorded as the lumped loader's are, [`super::build::take_unusual`]).
pub(crate) fn hybrid_from_doc(
    mut doc: FileDoc,
    source: NamedSource<String>,
) -> Result<Hybrid, miette::Report> {
    let attach = |e: ModelError| miette::Report::new(e).with_source_code(source.clone());
    let tdoc = doc.table.take().ok_or_else(|| {
        attach(invalid(
            "a hybrid model needs a [table]".into(),
            0..0,
            "no [table]",
        ))
    })?;
    let table = build_table(&tdoc).map_err(attach)?;
    if let Some(t) = doc.test_masses.first() {
        return Err(attach(invalid(
            "test masses hang between lumped table nodes; on the FE table give them as [table] masses".into(),
            t.between.span(),
            "test mass",
        )));
    }
    let mesh = Mesh::generate(&table.geometry)
        .map_err(|e| attach(invalid(e.to_string(), tdoc.mesh.span(), "mesh")))?;
    let mut asm = assemble(&table.geometry, &mesh, &[], &table.shell);
    crate::fe::support::apply(&mut asm, &mesh, &table.supports)
        .map_err(|e| attach(invalid(e.to_string(), tdoc.layers.span(), "supports")))?;
    // Channels: split table channels off before the lumped stage.
    let lumped_names: Vec<String> = doc.nodes.iter().map(|n| n.name.get_ref().clone()).collect();
    let mut channel_docs = std::mem::take(&mut doc.channels);
    let mut table_ch: Vec<(usize, String, String, usize, std::ops::Range<usize>)> = Vec::new();
    let mut kept = Vec::new();
    for (i, c) in channel_docs.drain(..).enumerate() {
        let node = c.node.get_ref();
        let (point, axis) = match node.split_once(':') {
            Some((p, a)) => (p.to_string(), Some(a.to_string())),
            None if lumped_names.iter().any(|n| n == node) => {
                kept.push((i, c));
                continue;
            }
            None => (node.clone(), None),
        };
        let axis = match axis.as_deref() {
            None | Some("x") => 0,
            Some("y") => 1,
            Some("z") => 2,
            Some(other) => {
                return Err(attach(invalid(
                    format!("channel `{}`: unknown axis `{other}`", c.name.get_ref()),
                    c.node.span(),
                    "expected x, y or z",
                )));
            }
        };
        if !table.geometry.points.iter().any(|p| p.name == point) {
            let known: Vec<&str> = table
                .geometry
                .points
                .iter()
                .map(|p| p.name.as_str())
                .collect();
            return Err(attach(invalid(
                format!(
                    "channel `{}`: `{point}` is neither a lumped node nor a table point (points: {})",
                    c.name.get_ref(),
                    known.join(", ")
                ),
                c.node.span(),
                "unknown point",
            )));
        }
        table_ch.push((i, c.name.get_ref().clone(), point, axis, c.name.span()));
    }
    doc.channels = kept.iter().map(|(_, c)| c.clone()).collect();
    let test = doc.test.clone();
    let lumped = super::build::build(doc).map_err(attach)?;
    // Links.
    let z0 = table.geometry.section().z0;
    let mut links = Vec::new();
    for l in &tdoc.links {
        let lname = l.node.get_ref().clone();
        let node = lumped.node_index(&lname).ok_or_else(|| {
            attach(ModelError::UnknownNode {
                name: lname.clone(),
                context: "a table link".into(),
                known: lumped_names.join(", "),
                span: sp(l.node.span()),
            })
        })?;
        let what = |f: &str| format!("{f} of the table link from `{lname}`");
        let g = &table.geometry;
        let x = q(&l.x, Dimension::Length, &what("x")).map_err(attach)?;
        if !(0.0..=g.length).contains(&x) {
            return Err(attach(invalid(
                format!("{}: {x:.4} m lies outside the table", what("x")),
                l.x.span(),
                "outside the table",
            )));
        }
        if l.y.get_ref().len() != 2 {
            return Err(attach(invalid(
                format!("{} needs two values [from, to]", what("y")),
                l.y.span(),
                "two values",
            )));
        }
        let ya = q(&l.y.get_ref()[0], Dimension::Length, &what("y")).map_err(attach)?;
        let yb = q(&l.y.get_ref()[1], Dimension::Length, &what("y")).map_err(attach)?;
        if !(0.0 <= ya && ya < yb && yb <= g.width) {
            return Err(attach(invalid(
                format!(
                    "{}: [{ya:.4}, {yb:.4}] m must be increasing and within the table (0 to {:.4} m)",
                    what("y"),
                    g.width
                ),
                l.y.span(),
                "bad range",
            )));
        }
        let z = match &l.z {
            None => z0,
            Some(v) => {
                let z = q(v, Dimension::Length, &what("z")).map_err(attach)?;
                let t = g.section().thickness;
                if !(0.0..=t).contains(&z) {
                    return Err(attach(invalid(
                        format!(
                            "{}: {z:.4} m is outside the table's thickness (0 to {t:.4} m)",
                            what("z")
                        ),
                        v.span(),
                        "outside the thickness",
                    )));
                }
                z
            }
        };
        let k = q(&l.k, Dimension::Stiffness, &what("k")).map_err(attach)?;
        if k.is_nan() || k <= 0.0 {
            return Err(attach(ModelError::OutOfRange {
                what: what("k"),
                rule: "positive".into(),
                value: k,
                span: sp(l.k.span()),
            }));
        }
        let c = match &l.c {
            None => 0.0,
            Some(v) => {
                let c = q(v, Dimension::Damping, &what("c")).map_err(attach)?;
                if c.is_nan() || c < 0.0 {
                    return Err(attach(ModelError::OutOfRange {
                        what: what("c"),
                        rule: "zero or positive".into(),
                        value: c,
                        span: sp(v.span()),
                    }));
                }
                c
            }
        };
        let (near, _) = mesh.nearest(x, 0.5 * (ya + yb));
        let xc = mesh.nodes[near][0];
        let tol = 1e-9 * (g.length + g.width);
        let mut on: Vec<usize> = (0..mesh.nodes.len())
            .filter(|&i| {
                let [nx, ny] = mesh.nodes[i];
                (nx - xc).abs() <= tol && ny >= ya - tol && ny <= yb + tol
            })
            .collect();
        on.sort_by(|&a, &b| mesh.nodes[a][1].total_cmp(&mesh.nodes[b][1]));
        if on.is_empty() {
            return Err(attach(invalid(
                format!("{}: no mesh node on the line", what("y")),
                l.y.span(),
                "no node here",
            )));
        }
        let ys: Vec<f64> = on.iter().map(|&i| mesh.nodes[i][1]).collect();
        let nn = ys.len();
        let mut w: Vec<f64> = (0..nn)
            .map(|j| {
                let lo = if j == 0 {
                    ya
                } else {
                    0.5 * (ys[j - 1] + ys[j])
                };
                let hi = if j + 1 == nn {
                    yb
                } else {
                    0.5 * (ys[j] + ys[j + 1])
                };
                (hi - lo).max(0.0)
            })
            .collect();
        let sum: f64 = w.iter().sum();
        if sum > 0.0 {
            w.iter_mut().for_each(|v| *v /= sum);
        } else {
            w.iter_mut().for_each(|v| *v = 1.0 / nn as f64);
        }
        let e = z - z0;
        let mut dofs = Vec::new();
        for (&n, &wj) in on.iter().zip(&w) {
            let f = asm.dofs.free[n];
            if f[0] != FIXED {
                dofs.push((f[0], wj));
            }
            if e != 0.0 && f[4] != FIXED {
                dofs.push((f[4], wj * e));
            }
        }
        links.push(Link {
            name: lname,
            node,
            k,
            c,
            dofs,
            nodes: on,
        });
    }
    // Channels in file order.
    let mut channels: Vec<(usize, HybridChannel)> = kept
        .iter()
        .map(|(i, c)| {
            let name = c.name.get_ref().clone();
            let node = lumped.channels[lumped.channel_index(&name).expect("kept")].node;
            (
                *i,
                HybridChannel {
                    name,
                    at: ChannelAt::Node(node),
                },
            )
        })
        .collect();
    for (i, name, point, axis, _) in table_ch {
        let mp = mesh
            .points
            .iter()
            .find(|p| p.name == point)
            .expect("checked above");
        let dofs = mp
            .weights
            .iter()
            .filter(|(_, w)| *w != 0.0)
            .filter_map(|&(n, w)| {
                let d = asm.dofs.free[n][axis];
                (d != FIXED).then_some((d, w))
            })
            .collect();
        channels.push((
            i,
            HybridChannel {
                name,
                at: ChannelAt::Table { point, axis, dofs },
            },
        ));
    }
    channels.sort_by_key(|(i, _)| *i);
    Ok(Hybrid {
        title: lumped.title.clone(),
        lumped,
        table,
        mesh,
        asm,
        links,
        channels: channels.into_iter().map(|(_, c)| c).collect(),
        test,
        source,
    })
}

impl HybridSystem {
    /// The system with the channels appended to its observables (after the drive path's), so
    /// that a time simulation ([`crate::sim::system_plant`]) outputs every channel's absolute
    /// acceleration in its `extra` series, channel order.
    pub fn with_channel_observables(&self) -> LinearSystem {
        let mut s = self.sys.clone();
        s.observables
            .extend(self.channels.iter().map(|(_, o)| o.clone()));
        s
    }
}

impl Hybrid {
    /// The table's translational mass in x, kg (rᵀ M r).
    pub fn table_mass(&self) -> f64 {
        translational(&self.asm.m, &self.asm.dofs, 0)
    }

    /// The residual load patterns: a unit x force at the link height on each node of every link
    /// line (one per node; a node shared by two lines once).
    pub fn attachment_loads(&self) -> Vec<Vec<f64>> {
        let n = self.asm.k.n;
        let mut seen = Vec::new();
        let mut out = Vec::new();
        for l in &self.links {
            for &node in &l.nodes {
                if seen.contains(&node) {
                    continue;
                }
                seen.push(node);
                let mut v = vec![0.0; n];
                let f = self.asm.dofs.free[node];
                // The link's weights on this node's u and θy, scaled to a unit u.
                let wu = l.dofs.iter().find(|(d, _)| *d == f[0]).map_or(0.0, |x| x.1);
                for &(d, w) in &l.dofs {
                    if d == f[0] || d == f[4] {
                        v[d] = if wu != 0.0 { w / wu } else { 0.0 };
                    }
                }
                out.push(v);
            }
        }
        out
    }

    /// Reduce the table ([`crate::fe::reduce`]) with residual vectors at the attachment line.
    ///
    /// # Errors
    /// From the eigensolver.
    pub fn reduce(&self, opt: &ReduceOptions) -> Result<Reduced, crate::fe::eigen::EigenError> {
        reduce(&self.asm, &self.attachment_loads(), opt)
    }

    /// Couple the lumped system for `kind` with a table described in its own coordinates.
    fn couple(&self, kind: DriveKind, t: &TableBlocks<'_>) -> Coupled {
        let TableBlocks {
            m: tm,
            k: tk,
            c: tc,
            row,
            xm,
            x_mass: x_table,
        } = *t;
        let base = self.lumped.system(kind);
        let o = base.n();
        let r = tm.len();
        let n = o + r;
        let mut names = base.names.clone();
        names.extend((1..=r).map(|j| format!("table q{j}")));
        let grow = |a: &Dense, t: &Dense| -> Dense {
            let mut out = vec![vec![0.0; n]; n];
            for (i, rw) in a.iter().enumerate() {
                out[i][..rw.len()].copy_from_slice(rw);
            }
            for a in 0..r {
                out[o + a][o..].copy_from_slice(&t[a]);
            }
            out
        };
        let mut md = vec![vec![0.0; o]; o];
        for i in 0..o {
            md[i][i] = base.masses[i];
        }
        let m = grow(&md, tm);
        let mut k = grow(&base.k, tk);
        let mut c = grow(&base.c, tc);
        for l in &self.links {
            let g = row(&l.dofs);
            for (mat, v) in [(&mut k, l.k), (&mut c, l.c)] {
                let i = l.node;
                mat[i][i] += v;
                for a in 0..r {
                    mat[i][o + a] -= v * g[a];
                    mat[o + a][i] -= v * g[a];
                    for b in 0..r {
                        mat[o + a][o + b] += v * g[a] * g[b];
                    }
                }
            }
        }
        let mut force_in = base.force_in.clone();
        force_in.resize(n, 0.0);
        let force = match &base.force {
            ForceDef::Net => {
                let mut accel: Vec<(usize, f64)> =
                    (0..base.n_nodes).map(|i| (i, base.masses[i])).collect();
                accel.extend(xm.iter().enumerate().map(|(a, &w)| (o + a, w)));
                Observable {
                    name: "net force".into(),
                    unit: "N".into(),
                    accel,
                    ..Observable::default()
                }
            }
            ForceDef::Observable(ob) => ob.clone(),
        };
        let channels = self
            .channels
            .iter()
            .map(|ch| {
                let accel = match &ch.at {
                    ChannelAt::Node(i) => vec![(*i, 1.0)],
                    ChannelAt::Table { dofs, .. } => row(dofs)
                        .into_iter()
                        .enumerate()
                        .filter(|(_, w)| *w != 0.0)
                        .map(|(a, w)| (o + a, w))
                        .collect(),
                };
                (
                    ch.name.clone(),
                    Observable {
                        name: ch.name.clone(),
                        unit: "m/s^2".into(),
                        accel,
                        ..Observable::default()
                    },
                )
            })
            .collect();
        let x_mass = (0..base.n_nodes).map(|i| base.masses[i]).sum::<f64>() + x_table;
        Coupled {
            names,
            m,
            k,
            c,
            driven: base.driven.clone(),
            base_gain: base.base_gain,
            force_in,
            force,
            observables: base.observables.clone(),
            channels,
            input_unit: base.input_unit,
            n_nodes: base.n_nodes,
            table_offset: o,
            x_mass,
        }
    }

    /// The reduced hybrid system for `kind` (see the module doc).
    pub fn system(&self, kind: DriveKind, red: Reduced) -> HybridSystem {
        let r = red.len();
        let eye: Dense = (0..r)
            .map(|a| (0..r).map(|b| f64::from(u8::from(a == b))).collect())
            .collect();
        let tk: Dense = (0..r)
            .map(|a| {
                (0..r)
                    .map(|b| if a == b { red.lambda[a] } else { 0.0 })
                    .collect()
            })
            .collect();
        let rx = self.x_translation();
        let mut mrx = vec![0.0; rx.len()];
        self.asm.m.mul_vec(&rx, &mut mrx);
        let xm = red.project(&mrx);
        let x_table = xm.iter().map(|v| v * v).sum::<f64>();
        let row = |w: &[(usize, f64)]| red.row(w);
        let cp = self.couple(
            kind,
            &TableBlocks {
                m: &eye,
                k: &tk,
                c: &red.damping,
                row: &row,
                xm: &xm,
                x_mass: x_table,
            },
        );
        // Under a prescribed base motion the frame moves with the rigid x translation: 1 on
        // the lumped DOFs, the table's rigid x translation in its reduced coordinates (its
        // mass-weighted projection Φᵀ M r, exact as the basis holds that translation).
        let influence = (kind == DriveKind::Acceleration).then(|| {
            let mut v = vec![1.0; cp.table_offset];
            v.extend_from_slice(&xm);
            v
        });
        let sys = LinearSystem {
            names: cp.names,
            masses: (0..cp.m.len()).map(|i| cp.m[i][i]).collect(),
            k: cp.k,
            c: cp.c,
            driven: cp.driven,
            base_gain: cp.base_gain,
            force_in: cp.force_in,
            force: ForceDef::Observable(cp.force),
            observables: cp.observables,
            input_unit: cp.input_unit,
            n_nodes: cp.n_nodes,
            influence,
        };
        HybridSystem {
            sys,
            channels: cp.channels,
            reduced: red,
            table_offset: cp.table_offset,
            x_mass: cp.x_mass,
        }
    }

    /// The slow twin: the coupled system with every DOF of the table (dense, full M). For
    /// small meshes (O(n²) memory, the solves O(n³)).
    pub fn full(&self, kind: DriveKind) -> Coupled {
        let tm = self.asm.m.to_dense();
        let tk = self.asm.k.to_dense();
        let tc = self.asm.c.to_dense();
        let n = tm.len();
        let row = |w: &[(usize, f64)]| {
            let mut v = vec![0.0; n];
            for &(d, x) in w {
                v[d] += x;
            }
            v
        };
        let rx = self.x_translation();
        let mut xm = vec![0.0; n];
        self.asm.m.mul_vec(&rx, &mut xm);
        self.couple(
            kind,
            &TableBlocks {
                m: &tm,
                k: &tk,
                c: &tc,
                row: &row,
                xm: &xm,
                x_mass: self.table_mass(),
            },
        )
    }

    /// The interpolation weights on the table's free DOFs of the named point along `axis`
    /// (0 = x, 1 = y, 2 = z): what a channel `"P:x"` reads. `None` for an unknown point.
    pub fn point_dofs(&self, point: &str, axis: usize) -> Option<Vec<(usize, f64)>> {
        let mp = self.mesh.points.iter().find(|p| p.name == point)?;
        Some(
            mp.weights
                .iter()
                .filter(|(_, w)| *w != 0.0)
                .filter_map(|&(n, w)| {
                    let d = self.asm.dofs.free[n][axis];
                    (d != FIXED).then_some((d, w))
                })
                .collect(),
        )
    }

    /// Hang a test mass (Fig. 5-8) between two table points: a new lumped node `name` of mass
    /// `mass`, joined to each point by a spring and damper in x, by default the file's k_85 and
    /// c_85 ([`Model::test_mass_default`]), as `--mass` hangs one between two lumped table
    /// nodes. Each spring acts on the point's x as a channel `"P:x"` reads it (the bilinear
    /// interpolation of u in the element holding the point, no lever). The springs add no
    /// residual vectors to the reduction ([`Hybrid::attachment_loads`]), so one reduction of the
    /// table serves every placement; they act through the table's modes to 6 kHz. Returns the
    /// new node's index in [`Hybrid::lumped`].
    ///
    /// # Errors
    /// An unknown point, the same point twice, a mass that is not positive.
    pub fn add_test_mass(
        &mut self,
        name: &str,
        mass: f64,
        points: [&str; 2],
        k: Option<f64>,
        c: Option<f64>,
    ) -> Result<usize, String> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(format!(
                "test mass `{name}`: the mass must be positive, found {mass} kg"
            ));
        }
        if points[0] == points[1] {
            return Err(format!("test mass `{name}`: the two points must differ"));
        }
        let mut dofs = Vec::new();
        for p in points {
            dofs.push(self.point_dofs(p, 0).ok_or_else(|| {
                let known: Vec<&str> = self.mesh.points.iter().map(|q| q.name.as_str()).collect();
                format!(
                    "test mass `{name}`: `{p}` is not a table point (points: {})",
                    known.join(", ")
                )
            })?);
        }
        let (kd, cd) = self.lumped.test_mass_default;
        let node = self.lumped.nodes.len();
        self.lumped.nodes.push(super::lumped::Node {
            name: name.to_string(),
            mass,
        });
        for d in dofs {
            self.links.push(Link {
                name: name.to_string(),
                node,
                k: k.unwrap_or(kd),
                c: c.unwrap_or(cd),
                dofs: d,
                nodes: Vec::new(),
            });
        }
        Ok(node)
    }

    /// The unit x translation of the table over its free DOFs.
    pub fn x_translation(&self) -> Vec<f64> {
        self.asm
            .dofs
            .global
            .iter()
            .map(|&(_, c)| if c == 0 { 1.0 } else { 0.0 })
            .collect()
    }
}
