//! `slipsim modes`: natural frequencies and mode shapes.

use serde::Serialize;
use std::collections::BTreeMap;

pub mod args;
pub mod plate;

pub use args::ModesArgs;

use super::common::to_json;
use super::error::CliResult;
use slipsim::modal::table::{TableMode, table_modes};
use slipsim::modal::{Boundary, modes};
use slipsim::model::Assembly;
use slipsim::model::assembly::ReductionSummary;

#[derive(Serialize)]
struct ModeJson {
    index: usize,
    frequency_hz: f64,
    shape: BTreeMap<String, f64>,
}

#[derive(Serialize)]
struct ModesJson {
    boundary: Boundary,
    modes: Vec<ModeJson>,
}

/// Run `slipsim modes`.
pub fn run(args: &ModesArgs) -> CliResult {
    let (text, name) = super::common::file_text(args.model.file.as_deref())?;
    if args.model.file.is_some() {
        // A file whose only model is a `[table]` is the FE plate (issue #21).
        let tf = slipsim::model::table::load_table_str(&text, &name)
            .map_err(super::error::CliError::BadInput)?;
        if tf.table.is_some() && !tf.has_lumped_model {
            return plate::run(args, &tf);
        }
    }
    let asm = args.model.assembly_from_text(&text, &name)?;
    if args.count == Some(0) {
        return Err(super::error::bad_msg("--count must be at least 1"));
    }
    if let Some(red) = asm.reduction_summary().map_err(|e| {
        let numerical = e.is_numerical();
        super::error::computed(format!("reducing the table: {e}"), numerical)
    })? {
        return with_table(args, &asm, red);
    }
    let m = asm.lumped();
    let res = modes(m, args.boundary.into()).map_err(|e| {
        let numerical = e.is_numerical();
        super::error::computed(e, numerical)
    })?;
    // Rigid-body modes get index 0; elastic modes are numbered from 1.
    let mut next = 1;
    let indexed: Vec<(usize, &slipsim::modal::Mode)> = res
        .modes
        .iter()
        .take(args.count.unwrap_or(usize::MAX))
        .map(|md| {
            if md.rigid {
                (0, md)
            } else {
                next += 1;
                (next - 1, md)
            }
        })
        .collect();
    if args.json {
        let out = ModesJson {
            boundary: args.boundary.into(),
            modes: indexed
                .iter()
                .map(|(i, md)| ModeJson {
                    index: *i,
                    frequency_hz: md.frequency_hz,
                    shape: res
                        .nodes
                        .iter()
                        .zip(&md.shape)
                        .map(|(&n, &v)| (m.nodes[n].name.clone(), v))
                        .collect(),
                })
                .collect(),
        };
        crate::outln!("{}", to_json(&out)?);
        return Ok(());
    }
    crate::outln!(
        "{} — undamped modes, boundary {:?} ({} DOF)",
        m.title,
        args.boundary,
        res.nodes.len()
    );
    crate::outln!("shapes are mass-normalized (kg^-1/2); largest participants listed\n");
    crate::outln!("{:>4} {:>11}  largest participants", "mode", "freq Hz");
    for (i, md) in &indexed {
        let mut parts: Vec<(usize, f64)> = md.shape.iter().copied().enumerate().collect();
        parts.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        let top: Vec<String> = parts
            .iter()
            .take(4)
            .map(|(j, v)| format!("{} {:+.3}", m.nodes[res.nodes[*j]].name, v))
            .collect();
        let label = if md.rigid {
            "rigid".to_string()
        } else {
            format!("{:.1}", md.frequency_hz)
        };
        crate::outln!("{:>4} {:>11}  {}", i, label, top.join(", "));
    }
    Ok(())
}

#[derive(Serialize)]
struct TableModesJson<'a> {
    model: &'a str,
    boundary: Boundary,
    reduction: ReductionSummary,
    modes: Vec<TableMode>,
}

/// `slipsim modes` on an assembly with an FE table: the undamped modes of its reduced system
/// (shaker free, or the driven nodes held with `--boundary fixed`), where each lives
/// ([`slipsim::modal::table`]).
fn with_table(args: &ModesArgs, asm: &Assembly, red: ReductionSummary) -> CliResult {
    let out = table_modes(asm, args.boundary.into(), args.count.unwrap_or(30)).map_err(|e| {
        let numerical = e.is_numerical();
        super::error::computed(e, numerical)
    })?;
    if args.json {
        let j = TableModesJson {
            model: asm.title(),
            boundary: args.boundary.into(),
            reduction: red,
            modes: out,
        };
        crate::outln!("{}", to_json(&j)?);
        return Ok(());
    }
    crate::outln!(
        "{} — hybrid FE model, boundary {:?}: lowest {} modes ({} lumped DOF + {} table coordinates from {} table DOF)",
        asm.title(),
        args.boundary,
        out.len(),
        red.lumped_dof,
        red.coordinates,
        red.table_dof
    );
    let ch8 = asm
        .channel_index("8")
        .is_some_and(|i| asm.channel_on_table(i));
    crate::outln!(
        "{:>4}  {:>9}  {:>7}  {:>17}  {:>9}{}",
        "mode",
        "Hz",
        "lumped",
        "table x / y / z",
        "symmetry",
        if ch8 { "  shape at 8:x" } else { "" }
    );
    for m in &out {
        crate::outln!(
            "{:>4}  {:>9.1}  {:>6.0}%  {:>4.0}% {:>4.0}% {:>4.0}%  {:>9}{}",
            m.index,
            m.frequency_hz,
            100.0 * m.lumped_share,
            100.0 * m.table_uvw[0],
            100.0 * m.table_uvw[1],
            100.0 * m.table_uvw[2],
            if m.symmetry > 0.9 {
                "sym".to_string()
            } else if m.symmetry < -0.9 {
                "antisym".to_string()
            } else {
                format!("{:+.2}", m.symmetry)
            },
            if ch8 {
                format!("  {:+.3e}", m.shape.get("8").copied().unwrap_or(0.0))
            } else {
                String::new()
            }
        );
    }
    Ok(())
}
