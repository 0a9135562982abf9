//! Stage 2 of reading a test description: check meaning and build the [`Model`] from the
//! spanned document that stage 1 ([`super::read`]) parsed.
//!
//! Every error names the item and carries the byte span of the value in the file; rendered by
//! miette with the file's text it shows the line and column. Every quantity goes through
//! `q`, which holds it to physical sense ([`SENSE`]).

use std::collections::HashMap;
use std::ops::Range;

use miette::NamedSource;
use serde_spanned::Spanned;

use super::element::{Layer, rectangle_stiffness, triangle_stiffness, x_only};
use super::file::{FileDoc, SName, SQ};
use super::lumped::{Channel, Connection, ConnectionKind, DEFAULT_TOML, Model, Node};
use super::shaker::Shaker;
use super::shaker::{AmplifierInput, AmplifierMode, Body, DriveKind, Preset, ShakerInput};
use crate::units::Dimension;

pub use super::read::{ModelError, SENSE, SenseBounds, Unusual, take_unusual};
pub(crate) use super::read::{parse_doc, q, sense, sp};

/// A file read into a model, with what later stages need of the file itself.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The model.
    pub model: Model,
    /// The `[test]` part as written (validated by the control module).
    pub test: Option<super::file::TestDoc>,
    /// The file, for rendering later errors.
    pub source: NamedSource<String>,
}

/// Read a model from TOML text. Errors come back as miette reports with the source attached.
pub fn load_str(text: &str, name: &str) -> Result<(Model, Loaded), miette::Report> {
    let _ = take_unusual();
    let (doc, source) = parse_doc(text, name)?;
    let attach = |e: ModelError| miette::Report::new(e).with_source_code(source.clone());
    let test = doc.test.clone();
    let model = build(doc).map_err(attach)?;
    Ok((
        model.clone(),
        Loaded {
            model,
            test,
            source,
        },
    ))
}

fn positive(v: f64, s: &SQ, what: &str) -> Result<f64, ModelError> {
    if v > 0.0 {
        Ok(v)
    } else {
        Err(ModelError::OutOfRange {
            what: what.into(),
            rule: "positive".into(),
            value: v,
            span: sp(s.span()),
        })
    }
}

struct Names {
    index: HashMap<String, (usize, Range<usize>)>,
    order: Vec<String>,
}

impl Names {
    fn find(&self, n: &SName, context: &str) -> Result<usize, ModelError> {
        self.index
            .get(n.get_ref())
            .map(|(i, _)| *i)
            .ok_or_else(|| ModelError::UnknownNode {
                name: n.get_ref().clone(),
                context: context.to_string(),
                known: self.order.join(", "),
                span: sp(n.span()),
            })
    }
    fn insert(&mut self, n: &SName, what: &str) -> Result<usize, ModelError> {
        if let Some((_, first)) = self.index.get(n.get_ref()) {
            return Err(ModelError::Duplicate {
                what: what.into(),
                name: n.get_ref().clone(),
                span: sp(n.span()),
                first: sp(first.clone()),
            });
        }
        let i = self.order.len();
        self.index.insert(n.get_ref().clone(), (i, n.span()));
        self.order.push(n.get_ref().clone());
        Ok(i)
    }
}

fn pair(v: &Spanned<Vec<SName>>, names: &Names, context: &str) -> Result<[usize; 2], ModelError> {
    if v.get_ref().len() != 2 {
        return Err(ModelError::Invalid {
            message: format!("{context} needs exactly two nodes"),
            span: sp(v.span()),
            label: format!("{} given", v.get_ref().len()),
        });
    }
    let a = names.find(&v.get_ref()[0], context)?;
    let b = names.find(&v.get_ref()[1], context)?;
    if a == b {
        return Err(ModelError::Invalid {
            message: format!(
                "{context} joins node `{}` to itself",
                v.get_ref()[0].get_ref()
            ),
            span: sp(v.span()),
            label: "same node twice".into(),
        });
    }
    Ok([a, b])
}

pub(crate) fn build(doc: FileDoc) -> Result<Model, ModelError> {
    // A `[table]` is checked here too, so a broken one is reported by every command; the
    // lumped model does not use it. A table linked to the lumped nodes is the hybrid model
    // ([`super::hybrid`]), which only some commands take.
    if let Some(t) = &doc.table {
        super::table::build_table(t)?;
        if let Some(l) = t.links.first() {
            return Err(ModelError::Invalid {
                message: "this file links its [table] to the lumped model (the hybrid FE model): read it as an assembly (`model::Assembly`, which every command uses); the lumped loader takes lumped models only".into(),
                span: sp(l.node.span()),
                label: "table link".into(),
            });
        }
    }
    let mut names = Names {
        index: HashMap::new(),
        order: Vec::new(),
    };
    let mut nodes = Vec::new();
    let mut node_spans = Vec::new();
    for n in &doc.nodes {
        names.insert(&n.name, "node")?;
        let m = q(
            &n.mass,
            Dimension::Mass,
            &format!("mass of node `{}`", n.name.get_ref()),
        )?;
        if m < 0.0 {
            return Err(ModelError::OutOfRange {
                what: format!("mass of node `{}`", n.name.get_ref()),
                rule: "positive".into(),
                value: m,
                span: sp(n.mass.span()),
            });
        }
        nodes.push(Node {
            name: n.name.get_ref().clone(),
            mass: m,
        });
        node_spans.push((n.name.span(), n.mass.span()));
    }

    let mut connections = Vec::new();
    let mut conn_spans = Vec::new();
    for c in &doc.connections {
        let [a, b] = pair(&c.nodes, &names, "a connection")?;
        let label = format!(
            "{}-{}",
            c.nodes.get_ref()[0].get_ref(),
            c.nodes.get_ref()[1].get_ref()
        );
        let k = match &c.k {
            Some(v) => q(
                v,
                Dimension::Stiffness,
                &format!("stiffness of connection {label}"),
            )?,
            None => 0.0,
        };
        let cc = match &c.c {
            Some(v) => {
                let x = q(
                    v,
                    Dimension::Damping,
                    &format!("damping of connection {label}"),
                )?;
                if x < 0.0 {
                    return Err(ModelError::OutOfRange {
                        what: format!("damping of connection {label}"),
                        rule: "zero or positive".into(),
                        value: x,
                        span: sp(v.span()),
                    });
                }
                x
            }
            None => 0.0,
        };
        if c.k.is_none() && c.c.is_none() {
            return Err(ModelError::Invalid {
                message: format!("connection {label} has neither k nor c"),
                span: sp(c.nodes.span()),
                label: "give k, c or both".into(),
            });
        }
        connections.push(Connection {
            a,
            b,
            k,
            c: cc,
            kind: ConnectionKind::Listed,
            source: None,
        });
        conn_spans.push(c.nodes.span());
    }

    for p in &doc.plates {
        plate(p, &names, &mut nodes, &mut connections)?;
    }

    for (i, n) in nodes.iter().enumerate() {
        if n.mass <= 0.0 {
            return Err(ModelError::OutOfRange {
                what: format!("mass of node `{}` (with plate shares)", n.name),
                rule: "positive".into(),
                value: n.mass,
                span: sp(node_spans[i].1.clone()),
            });
        }
        if n.mass < SENSE[0].error_below || n.mass > SENSE[0].error_above {
            sense(
                n.mass,
                Dimension::Mass,
                &format!("mass of node `{}` (with plate shares)", n.name),
                sp(node_spans[i].1.clone()),
            )?;
        }
    }

    let driven_doc = doc.driven.as_ref().ok_or_else(|| ModelError::Syntax {
        message: "the file has no [driven] table naming the shaker nodes".into(),
        span: None,
    })?;
    let mut driven = Vec::new();
    for n in driven_doc.nodes.get_ref() {
        let i = names.find(n, "[driven]")?;
        if !driven.contains(&i) {
            driven.push(i);
        }
    }
    if driven.is_empty() {
        return Err(ModelError::Invalid {
            message: "[driven] lists no nodes".into(),
            span: sp(driven_doc.nodes.span()),
            label: "empty".into(),
        });
    }

    let mut channels: Vec<Channel> = Vec::new();
    let mut chan_names = Names {
        index: HashMap::new(),
        order: Vec::new(),
    };
    for c in &doc.channels {
        chan_names.insert(&c.name, "channel")?;
        let node = names.find(&c.node, &format!("channel `{}`", c.name.get_ref()))?;
        channels.push(Channel {
            name: c.name.get_ref().clone(),
            node,
        });
    }

    let mut pin_joint = Vec::new();
    if let Some(pj) = &doc.pin_joint {
        for pr in pj.connections.get_ref() {
            let [a, b] = pair(pr, &names, "the pin joint")?;
            let found = connections.iter().position(|c| {
                c.kind == ConnectionKind::Listed
                    && ((c.a == a && c.b == b) || (c.a == b && c.b == a))
            });
            match found {
                Some(i) => pin_joint.push(i),
                None => {
                    return Err(ModelError::Invalid {
                        message: "the pin joint names a pair with no connection".into(),
                        span: sp(pr.span()),
                        label: "no connection between these nodes".into(),
                    });
                }
            }
        }
    }

    // Default test-mass spring: [defaults], else the 8–5 connection (k_85, c_85, §5.4.6).
    let conn_between = |x: &str, y: &str| {
        let (a, b) = (names.index.get(x)?.0, names.index.get(y)?.0);
        connections
            .iter()
            .find(|c| (c.a == a && c.b == b) || (c.a == b && c.b == a))
    };
    let k85 = conn_between("8", "5").map(|c| (c.k, c.c));
    let dk = match doc.defaults.as_ref().and_then(|d| d.test_mass_k.as_ref()) {
        Some(v) => Some(positive(
            q(v, Dimension::Stiffness, "defaults.test_mass_k")?,
            v,
            "defaults.test_mass_k",
        )?),
        None => k85.map(|x| x.0),
    };
    let dc = match doc.defaults.as_ref().and_then(|d| d.test_mass_c.as_ref()) {
        Some(v) => Some(q(v, Dimension::Damping, "defaults.test_mass_c")?),
        None => k85.map(|x| x.1),
    };

    let shaker = match &doc.shaker {
        None => Shaker::default(),
        Some(s) => shaker_from_doc(s)?,
    };

    let mut model = Model {
        title: doc
            .title
            .clone()
            .unwrap_or_else(|| "untitled assembly".into()),
        nodes,
        connections,
        driven,
        channels,
        pin_joint,
        test_masses: Vec::new(),
        test_mass_default: (dk.unwrap_or(0.0), dc.unwrap_or(0.0)),
        shaker,
    };

    for t in &doc.test_masses {
        let [a, b] = pair(&t.between, &names, "a test mass")?;
        let what = "test mass";
        let m = positive(q(&t.mass, Dimension::Mass, what)?, &t.mass, "test mass")?;
        let k = match &t.k {
            Some(v) => Some(positive(
                q(v, Dimension::Stiffness, "test mass k")?,
                v,
                "test mass k",
            )?),
            None if dk.is_none() => {
                return Err(ModelError::Invalid {
                    message: "test mass has no k, and the file has neither defaults.test_mass_k nor an 8–5 connection to default to".into(),
                    span: sp(t.between.span()),
                    label: "give k".into(),
                });
            }
            None => None,
        };
        let c = match &t.c {
            Some(v) => Some(q(v, Dimension::Damping, "test mass c")?),
            None => None,
        };
        let name = match &t.name {
            Some(n) => {
                names.insert(n, "node")?;
                n.get_ref().clone()
            }
            None => model.test_mass_name(&names.order[a], &names.order[b]),
        };
        model.add_test_mass(&name, m, [a, b], k, c);
    }

    // Every node must be reachable from the driven nodes through connections with k ≠ 0.
    let n = model.nodes.len();
    let mut adj = vec![Vec::new(); n];
    for c in &model.connections {
        if c.k != 0.0 {
            adj[c.a].push(c.b);
            adj[c.b].push(c.a);
        }
    }
    let mut seen = vec![false; n];
    let mut stack = model.driven.clone();
    for &d in &model.driven {
        seen[d] = true;
    }
    while let Some(i) = stack.pop() {
        for &j in &adj[i] {
            if !seen[j] {
                seen[j] = true;
                stack.push(j);
            }
        }
    }
    if let Some(i) = seen.iter().position(|s| !s) {
        let span = node_spans
            .get(i)
            .map(|s| sp(s.0.clone()))
            .unwrap_or_else(|| (0, 0).into());
        return Err(ModelError::Disconnected {
            name: model.nodes[i].name.clone(),
            driven: model
                .driven
                .iter()
                .map(|&d| model.nodes[d].name.clone())
                .collect::<Vec<_>>()
                .join(", "),
            span,
        });
    }
    Ok(model)
}

fn plate(
    p: &super::file::PlateDoc,
    names: &Names,
    nodes: &mut [Node],
    connections: &mut Vec<Connection>,
) -> Result<(), ModelError> {
    let pname = p.name.get_ref();
    let ctx = format!("plate `{pname}`");
    let shape = p.shape.get_ref().as_str();
    let ncorner = match shape {
        "rectangle" => 4,
        "triangle" => 3,
        _ => {
            return Err(ModelError::Invalid {
                message: format!("{ctx}: unknown shape `{shape}`"),
                span: sp(p.shape.span()),
                label: "expected \"rectangle\" or \"triangle\"".into(),
            });
        }
    };
    let pn = p.nodes.get_ref();
    if pn.len() != ncorner {
        return Err(ModelError::Invalid {
            message: format!("{ctx}: a {shape} has {ncorner} corner nodes"),
            span: sp(p.nodes.span()),
            label: format!("{} given", pn.len()),
        });
    }
    let idx: Vec<usize> = pn
        .iter()
        .map(|n| names.find(n, &ctx))
        .collect::<Result<_, _>>()?;
    let pc = p.corners.get_ref();
    if pc.len() != ncorner || pc.iter().any(|c| c.len() != 2) {
        return Err(ModelError::Invalid {
            message: format!("{ctx}: corners must be {ncorner} pairs [x, y]"),
            span: sp(p.corners.span()),
            label: "wrong shape".into(),
        });
    }
    let mut xy = Vec::new();
    for c in pc {
        xy.push([
            q(&c[0], Dimension::Length, &format!("{ctx} corner x"))?,
            q(&c[1], Dimension::Length, &format!("{ctx} corner y"))?,
        ]);
    }
    let mut layers = Vec::new();
    let layer = |t: &SQ, e: &SQ, nu: &SQ| -> Result<Layer, ModelError> {
        let thickness = positive(
            q(t, Dimension::Length, &format!("{ctx} thickness"))?,
            t,
            "thickness",
        )?;
        let youngs = positive(q(e, Dimension::Pressure, &format!("{ctx} E"))?, e, "E")?;
        let poisson = q(nu, Dimension::Ratio, &format!("{ctx} nu"))?;
        if !(-1.0 < poisson && poisson < 0.5) {
            return Err(ModelError::OutOfRange {
                what: format!("{ctx} Poisson's ratio"),
                rule: "between -1 and 0.5".into(),
                value: poisson,
                span: sp(nu.span()),
            });
        }
        Ok(Layer {
            thickness,
            youngs,
            poisson,
        })
    };
    match (&p.thickness, &p.youngs, &p.nu, &p.layers) {
        (Some(t), Some(e), Some(nu), None) => layers.push(layer(t, e, nu)?),
        (None, None, None, Some(ls)) if !ls.get_ref().is_empty() => {
            for l in ls.get_ref() {
                layers.push(layer(&l.thickness, &l.youngs, &l.nu)?);
            }
        }
        _ => {
            return Err(ModelError::Invalid {
                message: format!(
                    "{ctx}: give either thickness, E and nu, or a non-empty layers list"
                ),
                span: sp(p.name.span()),
                label: "material missing or given twice".into(),
            });
        }
    }
    let along_y = match p.excitation.as_ref().map(|s| s.get_ref().as_str()) {
        None | Some("x") => false,
        Some("y") => true,
        Some(other) => {
            return Err(ModelError::Invalid {
                message: format!("{ctx}: excitation axis `{other}`"),
                span: sp(p.excitation.as_ref().unwrap().span()),
                label: "expected \"x\" or \"y\"".into(),
            });
        }
    };
    // x-only stiffness block in the order of `idx`.
    let kx: Vec<Vec<f64>> = if ncorner == 4 {
        // Canonical order (0,0), (0,b), (a,b), (a,0) relative to the lower-left corner.
        let xmin = xy.iter().map(|c| c[0]).fold(f64::INFINITY, f64::min);
        let xmax = xy.iter().map(|c| c[0]).fold(f64::NEG_INFINITY, f64::max);
        let ymin = xy.iter().map(|c| c[1]).fold(f64::INFINITY, f64::min);
        let ymax = xy.iter().map(|c| c[1]).fold(f64::NEG_INFINITY, f64::max);
        let (a, b) = (xmax - xmin, ymax - ymin);
        let tol = 1e-9 * a.max(b);
        let canon = [[xmin, ymin], [xmin, ymax], [xmax, ymax], [xmax, ymin]];
        let mut map = [usize::MAX; 4]; // file corner -> canonical corner
        for (i, c) in xy.iter().enumerate() {
            match canon
                .iter()
                .position(|k| (k[0] - c[0]).abs() <= tol && (k[1] - c[1]).abs() <= tol)
            {
                Some(j) if !map.contains(&j) => map[i] = j,
                _ => {
                    return Err(ModelError::Invalid {
                        message: format!("{ctx}: corners do not form an axis-aligned rectangle"),
                        span: sp(p.corners.span()),
                        label: "not a rectangle".into(),
                    });
                }
            }
        }
        if a <= 0.0 || b <= 0.0 {
            return Err(ModelError::Invalid {
                message: format!("{ctx}: zero-size rectangle"),
                span: sp(p.corners.span()),
                label: "degenerate".into(),
            });
        }
        let full = x_only(&rectangle_stiffness(a, b, &layers), along_y);
        (0..4)
            .map(|i| (0..4).map(|j| full[map[i]][map[j]]).collect())
            .collect()
    } else {
        let pts = [xy[0], xy[1], xy[2]];
        let area = super::element::triangle_area(pts);
        let scale = xy
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()))
            .max(1e-30);
        if area <= 1e-12 * scale * scale {
            return Err(ModelError::Invalid {
                message: format!("{ctx}: the corners are collinear"),
                span: sp(p.corners.span()),
                label: "zero area".into(),
            });
        }
        x_only(&triangle_stiffness(pts, &layers), along_y)
    };
    for i in 0..ncorner {
        for j in (i + 1)..ncorner {
            if idx[i] == idx[j] {
                return Err(ModelError::Invalid {
                    message: format!("{ctx}: a node appears twice"),
                    span: sp(p.nodes.span()),
                    label: "repeated corner".into(),
                });
            }
            connections.push(Connection {
                a: idx[i],
                b: idx[j],
                k: -kx[i][j],
                c: 0.0,
                kind: ConnectionKind::Plate,
                source: Some(pname.clone()),
            });
        }
    }
    if let Some(m) = &p.mass {
        let m = q(m, Dimension::Mass, &format!("{ctx} mass"))?;
        for &i in &idx {
            nodes[i].mass += m / ncorner as f64;
        }
    }
    Ok(())
}

/// Stage 2 of `[shaker]`: every given value positive (L may be 0), the body's three values
/// together, known names; the rest derived by [`Shaker::resolve`].
fn shaker_from_doc(s: &super::file::ShakerDoc) -> Result<Shaker, ModelError> {
    let get = |v: &Option<SQ>, dim, what: &str| -> Result<Option<f64>, ModelError> {
        v.as_ref()
            .map(|x| positive(q(x, dim, what)?, x, what))
            .transpose()
    };
    let name_of = |v: &SName, what: &str, allowed: &[&str]| -> Result<usize, ModelError> {
        allowed
            .iter()
            .position(|a| a.eq_ignore_ascii_case(v.get_ref()))
            .ok_or_else(|| ModelError::Invalid {
                message: format!("unknown {what} `{}`", v.get_ref()),
                span: sp(v.span()),
                label: format!("expected {}", allowed.join(" or ")),
            })
    };
    let coil_inductance = match &s.coil_inductance {
        None => None,
        Some(x) => {
            let l = q(x, Dimension::Inductance, "shaker.coil_inductance")?;
            if l < 0.0 {
                return Err(ModelError::OutOfRange {
                    what: "shaker.coil_inductance".into(),
                    rule: "zero or positive".into(),
                    value: l,
                    span: sp(x.span()),
                });
            }
            Some(l)
        }
    };
    let body = match (&s.body_mass, &s.isolation_stiffness, &s.isolation_damping) {
        (None, None, None) => None,
        (Some(m), Some(k), Some(c)) => Some(Body {
            mass: positive(
                q(m, Dimension::Mass, "shaker.body_mass")?,
                m,
                "shaker.body_mass",
            )?,
            isolation_stiffness: positive(
                q(k, Dimension::Stiffness, "shaker.isolation_stiffness")?,
                k,
                "shaker.isolation_stiffness",
            )?,
            isolation_damping: positive(
                q(c, Dimension::Damping, "shaker.isolation_damping")?,
                c,
                "shaker.isolation_damping",
            )?,
        }),
        (m, k, c) => {
            let given = m
                .as_ref()
                .or(k.as_ref())
                .or(c.as_ref())
                .expect("one is given");
            return Err(ModelError::Invalid {
                message: "a shaker body needs all three of body_mass, isolation_stiffness and isolation_damping (without them the body is grounded)".into(),
                span: sp(given.span()),
                label: "the body's other values are missing".into(),
            });
        }
    };
    let drive = s
        .drive
        .as_ref()
        .map(|d| name_of(d, "drive", &["voltage", "acceleration"]))
        .transpose()?
        .map(|i| [DriveKind::Voltage, DriveKind::Acceleration][i]);
    let mut amplifier = AmplifierInput::default();
    if let Some(t) = &s.amplifier {
        if let Some(p) = &t.preset {
            amplifier.preset =
                Some(
                    Preset::by_name(p.get_ref()).ok_or_else(|| ModelError::Invalid {
                        message: format!("unknown amplifier preset `{}`", p.get_ref()),
                        span: sp(p.span()),
                        label: "expected TA130 or TA360".into(),
                    })?,
                );
        }
        amplifier.name = t.name.clone();
        amplifier.mode = t
            .mode
            .as_ref()
            .map(|m| name_of(m, "amplifier mode", &["voltage", "current"]))
            .transpose()?
            .map(|i| [AmplifierMode::Voltage, AmplifierMode::Current][i]);
        let gain_dim = match amplifier.mode {
            Some(AmplifierMode::Current) => Dimension::Transconductance,
            _ => Dimension::VoltageGain,
        };
        // The unit says which gain it is (V/V or A/V); a bare number is refused.
        amplifier.gain = get(&t.gain, gain_dim, "shaker.amplifier.gain")?;
        amplifier.voltage_rms = get(
            &t.voltage_rms,
            Dimension::Voltage,
            "shaker.amplifier.voltage_rms",
        )?;
        amplifier.voltage_peak = get(
            &t.voltage_peak,
            Dimension::Voltage,
            "shaker.amplifier.voltage_peak",
        )?;
        amplifier.current_rms = get(
            &t.current_rms,
            Dimension::Current,
            "shaker.amplifier.current_rms",
        )?;
        amplifier.current_peak = get(
            &t.current_peak,
            Dimension::Current,
            "shaker.amplifier.current_peak",
        )?;
        amplifier.power = get(&t.power, Dimension::Power, "shaker.amplifier.power")?;
    }
    let inp = ShakerInput {
        name: s.name.clone(),
        random_force_rms: get(
            &s.random_force_rms,
            Dimension::Force,
            "shaker.random_force_rms",
        )?,
        sine_force_peak: get(
            &s.sine_force_peak,
            Dimension::Force,
            "shaker.sine_force_peak",
        )?,
        stroke_pp: get(&s.stroke_pp, Dimension::Length, "shaker.stroke_pp")?,
        armature_mass: get(&s.armature_mass, Dimension::Mass, "shaker.armature_mass")?,
        velocity_peak: get(
            &s.velocity_peak,
            Dimension::Velocity,
            "shaker.velocity_peak",
        )?,
        force_constant: get(
            &s.force_constant,
            Dimension::ForceConstant,
            "shaker.force_constant",
        )?,
        coil_resistance: get(
            &s.coil_resistance,
            Dimension::Resistance,
            "shaker.coil_resistance",
        )?,
        coil_inductance,
        suspension_stiffness: get(
            &s.suspension_stiffness,
            Dimension::Stiffness,
            "shaker.suspension_stiffness",
        )?,
        suspension_damping: get(
            &s.suspension_damping,
            Dimension::Damping,
            "shaker.suspension_damping",
        )?,
        body,
        drive,
        amplifier,
    };
    Ok(Shaker::resolve(&inp))
}

impl Model {
    /// The embedded default model (read by [`load_str`] from [`DEFAULT_TOML`]).
    pub fn los_alamos() -> Model {
        load_str(DEFAULT_TOML, "los-alamos-t1000.toml")
            .expect("the embedded default is valid")
            .0
    }
}
