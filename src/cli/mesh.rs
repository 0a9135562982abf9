//! `slipsim mesh`: the FE mesh of a file's `[table]` (issue #21) — nodes, elements, DOF, the
//! section, a mass check against the geometry, where the named points sit — and optionally a
//! plan-view plot (SVG or PNG).

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::common::{mesh_of, to_json};
use super::error::{CliError, CliResult, bad_msg, failed};
use slipsim::fe::assemble::{assemble, translational, translational_mass};
use slipsim::model::table::{Table, TableFile, load_table_str};
use slipsim::units::{INCH, LB};

/// Arguments of `slipsim mesh`.
#[derive(Debug, Clone, clap::Args)]
pub struct MeshArgs {
    /// Test description (TOML) with a `[table]`.
    pub file: PathBuf,
    /// Write a plan view of the mesh and the named points (`.svg` or `.png`).
    #[arg(long, value_name = "PATH")]
    pub plot: Option<PathBuf>,
    /// Overwrite existing outputs. Without it an existing non-empty output file or directory
    /// is refused (exit 2) before any work starts.
    #[arg(long)]
    pub force: bool,
    /// JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Read a file for its `[table]`; bad input (exit 2) when it has none.
pub fn load_table(path: &Path) -> Result<(TableFile, Table), CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| bad_msg(format!("cannot read {}: {e}", path.display())))?;
    let tf = load_table_str(&text, &path.display().to_string()).map_err(CliError::BadInput)?;
    let table = tf
        .table
        .clone()
        .ok_or_else(|| bad_msg(format!("{} has no [table]", path.display())))?;
    Ok((tf, table))
}

#[derive(Serialize)]
struct PointJson {
    name: String,
    element: usize,
    node: usize,
    x_in: f64,
    y_in: f64,
    offset_in: f64,
}

#[derive(Serialize)]
struct MeshJson {
    elements_x: usize,
    elements_y: usize,
    element_size_in: [f64; 2],
    nodes: usize,
    elements: usize,
    dof: usize,
    thickness_in: f64,
    neutral_plane_in: f64,
    mass_geometry_kg: f64,
    mass_assembled_kg: f64,
    /// Support stiffness resultants rᵀKr along x, y, z (N/m): 0 for the free plate.
    support_stiffness_n_per_m: [f64; 3],
    /// Support damping resultants rᵀCr along x, y, z (kg/s).
    support_damping_kg_per_s: [f64; 3],
    bearings: usize,
    points: Vec<PointJson>,
}

/// Run `slipsim mesh`.
pub fn run(args: &MeshArgs) -> CliResult {
    // Outputs are checked before any work starts (issue #22, item 2).
    if let Some(p) = &args.plot {
        super::common::check_output_file(p, "--plot", args.force)?;
    }
    if let Some(p) = &args.plot {
        let ext = p
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        if !matches!(ext.as_deref(), Some("svg") | Some("png")) {
            return Err(bad_msg(format!(
                "--plot {}: the file name must end in .svg or .png",
                p.display()
            )));
        }
    }
    let (tf, table) = load_table(&args.file)?;
    let g = &table.geometry;
    let mesh = mesh_of(&table)?;
    let mut asm = assemble(g, &mesh, &[], &table.shell);
    slipsim::fe::support::apply(&mut asm, &mesh, &table.supports)
        .map_err(|e| bad_msg(e.to_string()))?;
    let sec = g.section();
    let out = MeshJson {
        elements_x: mesh.grid[0],
        elements_y: mesh.grid[1],
        element_size_in: [mesh.spacing[0] / INCH, mesh.spacing[1] / INCH],
        nodes: mesh.nodes.len(),
        elements: mesh.elements.len(),
        dof: asm.dofs.len(),
        thickness_in: sec.thickness / INCH,
        neutral_plane_in: sec.z0 / INCH,
        mass_geometry_kg: g.mass_from_geometry(),
        mass_assembled_kg: translational_mass(&asm, 0),
        support_stiffness_n_per_m: std::array::from_fn(|c| translational(&asm.k, &asm.dofs, c)),
        support_damping_kg_per_s: std::array::from_fn(|c| translational(&asm.c, &asm.dofs, c)),
        bearings: table.supports.bearings.len(),
        points: mesh
            .points
            .iter()
            .map(|p| PointJson {
                name: p.name.clone(),
                element: p.element,
                node: p.node,
                x_in: mesh.nodes[p.node][0] / INCH,
                y_in: mesh.nodes[p.node][1] / INCH,
                offset_in: p.offset / INCH,
            })
            .collect(),
    };
    if let Some(path) = &args.plot {
        let pts: Vec<(String, usize)> = mesh
            .points
            .iter()
            .map(|p| (p.name.clone(), p.node))
            .collect();
        let title = tf.title.clone().unwrap_or_else(|| "slip table mesh".into());
        slipsim::report::mesh_plot::plan_view(
            path,
            &slipsim::report::mesh_plot::PlanView {
                title: &title,
                mesh: &mesh,
                length: g.length,
                width: g.width,
                points: &pts,
            },
        )
        .map_err(|e| failed(miette::miette!("{e}")))?;
    }
    if args.json {
        crate::outln!("{}", to_json(&out)?);
        return Ok(());
    }
    crate::outln!(
        "{} — FE mesh of the table",
        tf.title.as_deref().unwrap_or("slip table")
    );
    crate::outln!(
        "  {:.3} in × {:.3} in, {} × {} elements of {:.4} in × {:.4} in (MITC4 flat shell)",
        g.length / INCH,
        g.width / INCH,
        out.elements_x,
        out.elements_y,
        out.element_size_in[0],
        out.element_size_in[1]
    );
    crate::outln!(
        "  {} nodes, {} elements, {} DOF (u, v, w, θx, θy, θz per node)",
        out.nodes,
        out.elements,
        out.dof
    );
    crate::outln!(
        "  {} layers, {:.4} in thick, neutral plane {:.4} in above the bottom face",
        g.layers.len(),
        out.thickness_in,
        out.neutral_plane_in
    );
    let rel = (out.mass_assembled_kg - out.mass_geometry_kg) / out.mass_geometry_kg;
    crate::outln!(
        "  mass: {:.3} kg ({:.2} lb) from the geometry, {:.3} kg assembled (rᵀMr in x), difference {:.1e}",
        out.mass_geometry_kg,
        out.mass_geometry_kg / LB,
        out.mass_assembled_kg,
        rel
    );
    if table.supports.is_empty() {
        crate::outln!("  supports: none (the free plate)");
    } else {
        let [kx, ky, kz] = out.support_stiffness_n_per_m;
        let [cx, cy, cz] = out.support_damping_kg_per_s;
        crate::outln!(
            "  supports: {} ({} bearings); stiffness x {kx:.3e}, y {ky:.3e}, z {kz:.3e} N/m; damping x {cx:.3e}, y {cy:.3e}, z {cz:.3e} kg/s",
            if table.supports.oil_film.is_some() {
                "oil film"
            } else {
                "no oil film"
            },
            out.bearings
        );
    }
    if !out.points.is_empty() {
        crate::outln!(
            "  points (read by the shape functions of the element holding them; nearest node):"
        );
        for p in &out.points {
            crate::outln!(
                "    {:>6}  element {:>6}  nearest node {:>6} at x {:8.3} in, y {:8.3} in ({:.3} in away)",
                p.name,
                p.element,
                p.node,
                p.x_in,
                p.y_in,
                p.offset_in
            );
        }
    }
    if let Some(p) = &args.plot {
        crate::outln!("  wrote {}", p.display());
    }
    Ok(())
}
