//! `slipsim model`: the assembled model as a table or JSON.

use serde::Serialize;

use super::common::{ModelArgs, to_json};
use super::error::CliResult;
use slipsim::math;
use slipsim::model::assembly::{LinkSummary, TableSummary};
use slipsim::model::{Assembly, ConnectionKind, Model};

/// Arguments of `slipsim model`.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelCmdArgs {
    #[command(flatten)]
    /// File and variants.
    pub model: ModelArgs,
    /// JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

#[derive(Serialize)]
struct NodeJson<'a> {
    name: &'a str,
    mass_kg: f64,
}

#[derive(Serialize)]
struct ConnJson<'a> {
    nodes: [&'a str; 2],
    k_n_per_m: f64,
    c_kg_per_s: f64,
    kind: ConnectionKind,
    #[serde(skip_serializing_if = "Option::is_none")]
    plate: Option<&'a str>,
    pin_joint: bool,
}

#[derive(Serialize)]
struct ModelJson<'a> {
    title: &'a str,
    total_mass_kg: f64,
    nodes: Vec<NodeJson<'a>>,
    connections: Vec<ConnJson<'a>>,
    driven: Vec<&'a str>,
    channels: Vec<[&'a str; 2]>,
    test_masses: Vec<&'a str>,
    shaker: &'a slipsim::model::Shaker,
    /// Back-EMF damping Bl²/R, kg/s.
    back_emf_damping_kg_per_s: f64,
    /// The bare armature's electrically damped poles (voltage mode), Hz (|λ|/2π).
    bare_armature_poles_hz: [f64; 2],
    /// The assembly's damped modes on the physical drive path.
    drive_path_modes: Vec<slipsim::modal::drive_path::DrivePathMode>,
}

fn to_view(m: &Model) -> ModelJson<'_> {
    let poles = m.shaker.bare_armature_poles();
    let nm = |i: usize| m.nodes[i].name.as_str();
    ModelJson {
        title: &m.title,
        total_mass_kg: m.total_mass(),
        nodes: m
            .nodes
            .iter()
            .map(|n| NodeJson {
                name: &n.name,
                mass_kg: n.mass,
            })
            .collect(),
        connections: m
            .connections
            .iter()
            .enumerate()
            .map(|(i, c)| ConnJson {
                nodes: [nm(c.a), nm(c.b)],
                k_n_per_m: c.k,
                c_kg_per_s: c.c,
                kind: c.kind,
                plate: c.source.as_deref(),
                pin_joint: m.pin_joint.contains(&i),
            })
            .collect(),
        driven: m.driven.iter().map(|&i| nm(i)).collect(),
        channels: m
            .channels
            .iter()
            .map(|c| [c.name.as_str(), nm(c.node)])
            .collect(),
        test_masses: m.test_masses.iter().map(|t| nm(t.node)).collect(),
        shaker: &m.shaker,
        back_emf_damping_kg_per_s: m.shaker.back_emf_damping(),
        bare_armature_poles_hz: poles.map(|p| math::norm(p) / (2.0 * std::f64::consts::PI)),
        drive_path_modes: slipsim::modal::drive_path::drive_path_modes(m).unwrap_or_default(),
    }
}

/// The model's JSON view (what `model --json` prints for a lumped file).
///
/// # Errors
/// Serialization.
fn view_json(m: &Model) -> Result<serde_json::Value, super::error::CliError> {
    serde_json::to_value(to_view(m)).map_err(super::error::failed_msg)
}

/// Run `slipsim model`.
pub fn run(args: &ModelCmdArgs) -> CliResult {
    let asm = args.model.assembly()?;
    if let Some(table) = asm.table_summary() {
        return with_table(args, &asm, table);
    }
    let m = asm.lumped();
    if args.json {
        crate::outln!("{}", to_json(&to_view(m))?);
        return Ok(());
    }
    print_model(m, false);
    Ok(())
}

/// The model as text. `lumped_only`: `m` is a hybrid's lumped part, which prints its own
/// channels and whose drive-path modes without the table would not be the assembly's.
pub fn print_model(m: &Model, lumped_only: bool) {
    let nm = |i: usize| m.nodes[i].name.as_str();
    crate::outln!("{}", m.title);
    crate::outln!(
        "{} nodes, {} connections, total mass {:.1} kg ({:.1} lb)\n",
        m.n(),
        m.connections.len(),
        m.total_mass(),
        m.total_mass() / slipsim::units::LB
    );
    crate::outln!("{:<10} {:>10}", "node", "mass kg");
    for n in &m.nodes {
        crate::outln!("{:<10} {:>10.3}", n.name, n.mass);
    }
    crate::outln!(
        "\n{:<12} {:>14} {:>10}  note",
        "connection",
        "k N/m",
        "c kg/s"
    );
    for (i, c) in m.connections.iter().enumerate() {
        let note = match (c.kind, m.pin_joint.contains(&i)) {
            (_, true) => "pin joint".to_string(),
            (ConnectionKind::Plate, _) => format!("plate {}", c.source.as_deref().unwrap_or("")),
            (ConnectionKind::TestMass, _) => "test mass".to_string(),
            _ => String::new(),
        };
        crate::outln!(
            "{:<12} {:>14.5e} {:>10.1}  {}",
            format!("{}-{}", nm(c.a), nm(c.b)),
            c.k,
            c.c,
            note
        );
    }
    crate::outln!(
        "\ndriven: {}",
        m.driven
            .iter()
            .map(|&i| nm(i))
            .collect::<Vec<_>>()
            .join(", ")
    );
    if !lumped_only {
        crate::outln!(
            "channels: {}",
            m.channels
                .iter()
                .map(|c| if c.name == nm(c.node) {
                    c.name.clone()
                } else {
                    format!("{}@{}", c.name, nm(c.node))
                })
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    print_shaker(m, !lumped_only);
}

/// The shaker, its amplifier, what was derived, and the drive path's modes.
fn print_shaker(m: &Model, assembly_modes: bool) {
    use slipsim::units::{INCH, LB, LBF};
    let s = &m.shaker;
    let a = &s.amplifier;
    crate::outln!("\nshaker: {} (drive: {:?})", s.name, s.drive);
    crate::outln!(
        "  ratings: random {:.0} lbf rms, sine {:.0} lbf peak, stroke {:.2} in pk-pk, velocity {:.0} in/s peak, armature {:.1} lb",
        s.random_force_rms / LBF,
        s.sine_force_peak / LBF,
        s.stroke_pp / INCH,
        s.velocity_peak / INCH,
        s.armature_mass / LB
    );
    crate::outln!(
        "  coil: Bl {:.2} N/A, R {:.4} Ω, L {:.2} µH; back-EMF damping Bl²/R {:.0} kg/s",
        s.force_constant,
        s.coil_resistance,
        s.coil_inductance * 1e6,
        s.back_emf_damping()
    );
    crate::outln!(
        "  suspension: k_s {:.4e} N/m, c_s {:.0} kg/s; body {}",
        s.suspension_stiffness,
        s.suspension_damping,
        match &s.body {
            None => "grounded".to_string(),
            Some(b) => format!(
                "{:.0} kg on {:.3e} N/m, {:.0} kg/s",
                b.mass, b.isolation_stiffness, b.isolation_damping
            ),
        }
    );
    crate::outln!(
        "  amplifier {} ({:?} mode, gain {:.3} {}): {:.1} V rms / {:.1} V peak, {:.1} A rms / {:.1} A peak, {:.0} VA",
        a.name,
        a.mode,
        a.gain,
        match a.mode {
            slipsim::model::shaker::AmplifierMode::Voltage => "V/V",
            slipsim::model::shaker::AmplifierMode::Current => "A/V",
        },
        a.voltage_rms,
        a.voltage_peak,
        a.current_rms,
        a.current_peak,
        a.power
    );
    if !s.derived.is_empty() {
        crate::outln!("  derived (not given in the file):");
        for d in &s.derived {
            crate::outln!("    - {d}");
        }
    }
    let poles = s.bare_armature_poles();
    crate::outln!(
        "  bare armature ({:.1} kg) on k_s with c_s + Bl²/R, voltage mode: poles at {:.1} and {:.1} Hz{}",
        s.armature_mass,
        math::norm(poles[0]) / (2.0 * std::f64::consts::PI),
        math::norm(poles[1]) / (2.0 * std::f64::consts::PI),
        if poles[0].im == 0.0 {
            " (real: overdamped)"
        } else {
            ""
        }
    );
    if !assembly_modes {
        return;
    }
    if let Ok(modes) = slipsim::modal::drive_path::drive_path_modes(m) {
        crate::outln!(
            "  drive-path modes of the assembly (voltage mode), with the armature's and coil's energy shares:"
        );
        for md in modes.iter().filter(|md| md.frequency_hz < 25_000.0) {
            crate::outln!(
                "    {:>9.1} Hz  ζ {:>6.3}{}  armature {:>5.1} %  coil {:>5.1} %",
                md.frequency_hz,
                md.damping_ratio,
                if md.real { " (real)" } else { "       " },
                100.0 * md.armature_share,
                100.0 * md.coil_share
            );
        }
    }
}

#[derive(Serialize)]
struct WithTableJson<'a> {
    /// The lumped part (shaker, fixture, driver bar, test masses).
    lumped: serde_json::Value,
    table: TableJson<'a>,
    links: &'a [LinkSummary],
    channels: Vec<[String; 2]>,
    total_x_mass_kg: f64,
}

#[derive(Serialize)]
struct TableJson<'a> {
    nodes: usize,
    elements: usize,
    dof: usize,
    mass_kg: f64,
    points: &'a [String],
}

/// `slipsim model` on an assembly with an FE table: the lumped part as on a lumped file, then
/// the table (nodes, elements, DOF, mass; `slipsim mesh` gives the rest), the links from lumped
/// nodes to the table and where each channel reads.
fn with_table(args: &ModelCmdArgs, asm: &Assembly, t: TableSummary) -> CliResult {
    let lumped = asm.lumped();
    let channels: Vec<[String; 2]> = asm
        .channel_names()
        .into_iter()
        .enumerate()
        .map(|(i, n)| [n, asm.channel_where(i)])
        .collect();
    let total = asm.total_mass();
    if args.json {
        let j = WithTableJson {
            lumped: {
                // The lumped part's drive-path modes without the table are not the assembly's.
                let mut v = view_json(lumped)?;
                if let Some(o) = v.as_object_mut() {
                    o.remove("drive_path_modes");
                }
                v
            },
            table: TableJson {
                nodes: t.nodes,
                elements: t.elements,
                dof: t.dof,
                mass_kg: t.mass_kg,
                points: &t.points,
            },
            links: &t.links,
            channels,
            total_x_mass_kg: total,
        };
        crate::outln!("{}", to_json(&j)?);
        return Ok(());
    }
    crate::outln!("lumped part (shaker, fixture, driver bar; the table below):");
    print_model(lumped, true);
    crate::outln!(
        "\nFE table: {} nodes, {} elements, {} DOF, {:.1} kg ({:.1} lb); total in x {:.1} kg (`slipsim mesh` for the mesh, `slipsim modes` for its modes)",
        t.nodes,
        t.elements,
        t.dof,
        t.mass_kg,
        t.mass_kg / slipsim::units::LB,
        total
    );
    crate::outln!(
        "{:<10} {:>14} {:>10}  table nodes",
        "link",
        "k N/m",
        "c kg/s"
    );
    for l in &t.links {
        crate::outln!(
            "{:<10} {:>14.5e} {:>10.1}  {}",
            l.node,
            l.k_n_per_m,
            l.c_kg_per_s,
            l.table_nodes
        );
    }
    crate::outln!(
        "channels: {}",
        channels
            .iter()
            .map(|[n, w]| if n == w {
                n.clone()
            } else {
                format!("{n}@{w}")
            })
            .collect::<Vec<_>>()
            .join(", ")
    );
    crate::outln!("table points: {}", t.points.join(", "));
    Ok(())
}
