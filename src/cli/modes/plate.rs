//! `slipsim modes` on a file whose only model is a `[table]`: the lowest modes of
//! the FE plate (free, or on the oil film and bearings the file gives) by the sparse
//! shift-invert solver, listed with the share of kinetic
//! energy per direction, or as JSON with the shapes at the named points (interpolated in the
//! element holding each point) or at every DOF.

use std::collections::BTreeMap;

use serde::Serialize;

use super::args::{ModesArgs, Shapes};
use crate::cli::common::{mesh_of, to_json};
use crate::cli::error::{CliResult, bad_msg};
use slipsim::fe::COMPONENTS;
use slipsim::fe::assemble::assemble;
use slipsim::fe::eigen::{EigenOptions, lowest_modes};
use slipsim::model::table::TableFile;

#[derive(Serialize)]
struct ModeJson {
    index: usize,
    frequency_hz: f64,
    rigid: bool,
    /// Share of φᵀMφ in u, v, w and the rotations.
    energy_share: BTreeMap<&'static str, f64>,
    /// Point → component → value (mass-normalized, SI).
    shape: BTreeMap<String, BTreeMap<&'static str, f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    dof: Option<Vec<[f64; 8]>>,
}

#[derive(Serialize)]
struct FeModesJson {
    model: &'static str,
    boundary: &'static str,
    dof: usize,
    shift: f64,
    /// For `--shapes all`: the columns of each `dof` row.
    #[serde(skip_serializing_if = "Option::is_none")]
    dof_columns: Option<[&'static str; 8]>,
    modes: Vec<ModeJson>,
}

/// Run the FE branch of `slipsim modes`.
pub fn run(args: &ModesArgs, tf: &TableFile) -> CliResult {
    if args.model.has_variant() {
        return Err(bad_msg(
            "--mass, --pin-scale and --pin-scale-dampers apply to the lumped model; this file has only a [table]",
        ));
    }
    if slipsim::modal::Boundary::from(args.boundary) != slipsim::modal::Boundary::Free {
        return Err(bad_msg(
            "--boundary fixed: a table-only file has no driven nodes; the FE plate is free",
        ));
    }
    let count = args.count.unwrap_or(20);
    if count == 0 {
        return Err(bad_msg("--count must be at least 1"));
    }
    let table = tf.table.as_ref().expect("checked by the caller");
    let mesh = mesh_of(table)?;
    let mut asm = assemble(&table.geometry, &mesh, &[], &table.shell);
    slipsim::fe::support::apply(&mut asm, &mesh, &table.supports)
        .map_err(|e| bad_msg(e.to_string()))?;
    let boundary = if table.supports.is_empty() {
        "free"
    } else {
        "oil film and bearings"
    };
    if count > asm.dofs.len() {
        return Err(bad_msg(format!(
            "--count {count}: the mesh has only {} DOF",
            asm.dofs.len()
        )));
    }
    let modes = lowest_modes(
        &asm.k,
        &asm.m,
        &EigenOptions {
            count,
            ..EigenOptions::default()
        },
    )
    .map_err(|e| {
        let numerical = e.is_numerical();
        crate::cli::error::computed(e, numerical)
    })?;
    let n = asm.dofs.len();
    let mut mphi = vec![0.0; n];
    let mut out = Vec::with_capacity(count);
    for i in 0..count {
        let phi = modes.vectors.col_as_slice(i);
        asm.m.mul_vec(phi, &mut mphi);
        let mut share = [0.0; 4];
        for d in 0..n {
            let c = asm.dofs.global[d].1;
            share[c.min(3)] += phi[d] * mphi[d];
        }
        let rigid = modes.lambda[i].abs() <= 1e-6 * modes.shift.abs();
        let value = |node: usize, c: usize| {
            let d = asm.dofs.free[node][c];
            if d == slipsim::fe::assemble::FIXED {
                0.0
            } else {
                phi[d]
            }
        };
        let shape = mesh
            .points
            .iter()
            .map(|p| {
                let comps = (0..6)
                    .map(|c| {
                        let v = p.weights.iter().map(|&(nd, w)| w * value(nd, c)).sum();
                        (COMPONENTS[c], v)
                    })
                    .collect();
                (p.name.clone(), comps)
            })
            .collect();
        let dof = (args.shapes == Shapes::All).then(|| {
            (0..mesh.nodes.len())
                .map(|nd| {
                    let [x, y] = mesh.nodes[nd];
                    let mut row = [x, y, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
                    for c in 0..6 {
                        row[2 + c] = value(nd, c);
                    }
                    row
                })
                .collect()
        });
        out.push(ModeJson {
            index: i + 1,
            frequency_hz: if rigid { 0.0 } else { modes.frequency_hz(i) },
            rigid,
            energy_share: [
                ("u", share[0]),
                ("v", share[1]),
                ("w", share[2]),
                ("rot", share[3]),
            ]
            .into_iter()
            .collect(),
            shape,
            dof,
        });
    }
    if args.json {
        let j = FeModesJson {
            model: "fe-table",
            boundary,
            dof: n,
            shift: modes.shift,
            dof_columns: (args.shapes == Shapes::All)
                .then_some(["x_m", "y_m", "u", "v", "w", "rx", "ry", "rz"]),
            modes: out,
        };
        crate::outln!("{}", to_json(&j)?);
        return Ok(());
    }
    crate::outln!(
        "{} — FE table, {boundary}: lowest {count} modes ({n} DOF, {} elements)",
        tf.title.as_deref().unwrap_or("slip table"),
        mesh.elements.len()
    );
    crate::outln!("shapes are mass-normalized; share of kinetic energy (φᵀMφ) per direction\n");
    crate::outln!(
        "{:>4} {:>11}  {:>5} {:>5} {:>5} {:>5}",
        "mode",
        "freq Hz",
        "x",
        "y",
        "z",
        "rot"
    );
    for m in &out {
        let label = if m.rigid {
            "rigid".to_string()
        } else {
            format!("{:.1}", m.frequency_hz)
        };
        // Off-diagonal mass terms can make a share a hair below zero; show it as 0.
        let s = |k: &str| m.energy_share[k].max(0.0);
        crate::outln!(
            "{:>4} {:>11}  {:5.2} {:5.2} {:5.2} {:5.2}",
            m.index,
            label,
            s("u"),
            s("v"),
            s("w"),
            s("rot")
        );
    }
    Ok(())
}
