//! `slipsim model`: the assembled model as a table or JSON.

use serde::Serialize;

use super::CliResult;
use super::common::{ModelArgs, to_json};
use crate::model::{ConnectionKind, Model};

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
    shaker: &'a crate::model::Shaker,
}

fn to_view(m: &Model) -> ModelJson<'_> {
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
    }
}

/// Run `slipsim model`.
pub fn run(args: &ModelCmdArgs) -> CliResult {
    let loaded = args.model.load()?;
    let m = &loaded.model;
    if args.json {
        println!("{}", to_json(&to_view(m))?);
        return Ok(());
    }
    let nm = |i: usize| m.nodes[i].name.as_str();
    println!("{}", m.title);
    println!(
        "{} nodes, {} connections, total mass {:.1} kg ({:.1} lb)\n",
        m.n(),
        m.connections.len(),
        m.total_mass(),
        m.total_mass() / crate::units::LB
    );
    println!("{:<10} {:>10}", "node", "mass kg");
    for n in &m.nodes {
        println!("{:<10} {:>10.3}", n.name, n.mass);
    }
    println!(
        "\n{:<12} {:>14} {:>10}  note",
        "connection", "k N/m", "c kg/s"
    );
    for (i, c) in m.connections.iter().enumerate() {
        let note = match (c.kind, m.pin_joint.contains(&i)) {
            (_, true) => "pin joint".to_string(),
            (ConnectionKind::Plate, _) => format!("plate {}", c.source.as_deref().unwrap_or("")),
            (ConnectionKind::TestMass, _) => "test mass".to_string(),
            _ => String::new(),
        };
        println!(
            "{:<12} {:>14.5e} {:>10.1}  {}",
            format!("{}-{}", nm(c.a), nm(c.b)),
            c.k,
            c.c,
            note
        );
    }
    println!(
        "\ndriven: {}",
        m.driven
            .iter()
            .map(|&i| nm(i))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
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
    Ok(())
}
