//! One assembly: what a test file describes, read once, behind one type whichever model it is.
//!
//! A file is either the thesis's lumped model (every node an x translation, [`Model`]) or the
//! hybrid FE model (a `[table]` linked to the lumped shaker, fixture and driver bar,
//! [`Hybrid`]). [`Assembly`] holds either, with what every consumer needs of the file itself:
//! its `[test]`, its text (for errors that point into it) and the text's SHA-256, and the
//! warnings its unusual values raised, as a value (nothing to drain afterwards). The kind is
//! private: what differs between the two is answered here ([`Assembly::supports`],
//! [`Assembly::check_stable`], the channels and sites, the variants), so the layers above ask
//! the assembly rather than match on its kind.
//!
//! # Conventions
//!
//! - **Channels** are in file order, by label; on the hybrid a channel reads a lumped node or a
//!   table point along x, y or z.
//! - **Sites** are where a test mass hangs: the lumped nodes, or the table's named points.
//! - **The reduction** of the hybrid's table ([`Hybrid::reduce`], modes to 6 kHz plus residual
//!   vectors at the link lines) is computed at most once per file and shared by every variant
//!   made from it: a test mass or a pin-joint scale changes the lumped part and adds links,
//!   while the reduction depends on the table and the file's own link lines only.
//! - SI throughout.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use miette::NamedSource;
use sha2::{Digest, Sha256};

use super::build::{Unusual, build, parse_doc, take_unusual};
use super::file::TestDoc;
use super::hybrid::{ChannelAt, Hybrid, HybridSystem, hybrid_from_doc};
use super::lumped::{DEFAULT_TOML, Model};
use super::shaker::{DriveKind, Shaker};
use crate::fe::eigen::EigenError;
use crate::fe::reduce::{ReduceOptions, Reduced};

/// The name the embedded default goes by in messages.
pub const DEFAULT_NAME: &str = "<embedded default: los-alamos-t1000.toml>";

/// A capability the assembly lacks, and why ([`Assembly::supports`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Unsupported(pub String);

/// Why an assembly is not a stable structure ([`Assembly::check_stable`]).
#[derive(Debug, Clone, thiserror::Error)]
pub enum StabilityError {
    /// Its stiffness with the driven nodes held is not positive.
    #[error(
        "the {kind} is unstable (its stiffness is not positive with the driven nodes held: lowest eigenvalue {lowest:.4e} rad²/s²); the pin-joint springs no longer hold the driver bar's negative springs"
    )]
    Unstable {
        /// "lumped model" or "hybrid model".
        kind: &'static str,
        /// The lowest eigenvalue of M^-½ K M^-½ over the free DOFs, rad²/s².
        lowest: f64,
    },
    /// The table's reduction failed.
    #[error("reducing the table: {0}")]
    Reduction(#[from] EigenError),
    /// The eigenvalue problem failed.
    #[error("eigenvalues of the stiffness: {0}")]
    Eigen(String),
}

impl StabilityError {
    /// Whether it is a numerical failure (not a property of the input).
    pub fn is_numerical(&self) -> bool {
        match self {
            StabilityError::Unstable { .. } => false,
            StabilityError::Reduction(e) => e.is_numerical(),
            StabilityError::Eigen(_) => true,
        }
    }
}

/// Where a probe of [`Assembly::probe_system`] reads, in x.
#[derive(Debug, Clone, PartialEq)]
pub enum Probe {
    /// A lumped node, by index in [`Assembly::lumped`].
    Node(usize),
    /// A site ([`Assembly::sites`]) by name.
    Site(String),
}

impl std::fmt::Display for Probe {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Probe::Node(i) => write!(f, "lumped node #{i}"),
            Probe::Site(s) => write!(f, "site `{s}`"),
        }
    }
}

/// Why [`Assembly::probe_system`] failed.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    /// No such node or site.
    #[error("the assembly has no {0}")]
    Unknown(String),
    /// The table's reduction failed.
    #[error(transparent)]
    Eigen(#[from] EigenError),
}

/// What the hybrid FE model takes ([`Assembly::supports`]): either drive, the linear joint.
///
/// # Errors
/// The slide-and-bang joint.
pub fn hybrid_supports(slide_bang: bool) -> Result<(), Unsupported> {
    if slide_bang {
        return Err(Unsupported(
            "the slide-and-bang joint (--joint slide-bang) is not yet for the hybrid FE model (the linear joint only)".into(),
        ));
    }
    Ok(())
}

/// The FE table of a hybrid assembly, summarized ([`Assembly::table_summary`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TableSummary {
    /// Mesh nodes.
    pub nodes: usize,
    /// Shell elements.
    pub elements: usize,
    /// Degrees of freedom of the supported table.
    pub dof: usize,
    /// Mass, kg (its x translation's).
    pub mass_kg: f64,
    /// The named points, file order.
    pub points: Vec<String>,
    /// The links from lumped nodes to the table.
    pub links: Vec<LinkSummary>,
}

/// A link from a lumped node to the table.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinkSummary {
    /// The lumped node.
    pub node: String,
    /// Total stiffness, N/m.
    pub k_n_per_m: f64,
    /// Total damping, kg/s.
    pub c_kg_per_s: f64,
    /// Mesh nodes on its line.
    pub table_nodes: usize,
}

/// The hybrid's table reduction, summarized ([`Assembly::reduction_summary`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReductionSummary {
    /// Degrees of freedom of the supported table.
    pub table_dof: usize,
    /// Table modes kept.
    pub kept_modes: usize,
    /// The highest kept mode, Hz.
    pub highest_kept_hz: f64,
    /// Modes are kept up to this frequency, Hz.
    pub keep_hz: f64,
    /// Residual vectors added at the link lines.
    pub residual_vectors: usize,
    /// Reduced coordinates of the table.
    pub coordinates: usize,
    /// Total mass in x, kg (lumped nodes and the table).
    pub x_mass_kg: f64,
    /// Lumped DOF beside the table's coordinates (the prescribed-acceleration system's).
    #[serde(skip)]
    pub lumped_dof: usize,
}

/// The two model kinds (see the module doc). The lumped model is held inline: it is what the
/// fast paths read on every call.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
enum Form {
    Lumped(Model),
    Hybrid(Box<Hybrid>),
}

/// A test file's assembly, read once (see the module doc).
#[derive(Debug, Clone)]
pub struct Assembly {
    form: Form,
    test: Option<TestDoc>,
    source: NamedSource<String>,
    sha256: String,
    warnings: Vec<Unusual>,
    reduced: Arc<OnceLock<Reduced>>,
}

/// Lowercase hex SHA-256 of `text`.
fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl Assembly {
    /// Read the file at `path`, or the embedded default when `path` is `None`.
    ///
    /// # Errors
    /// A file that cannot be read (the report names it) or is not a valid model (the report
    /// carries the span).
    pub fn load(path: Option<&Path>) -> Result<Assembly, miette::Report> {
        match path {
            None => Assembly::from_text(DEFAULT_TOML, DEFAULT_NAME),
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .map_err(|e| miette::miette!("cannot read {}: {e}", p.display()))?;
                Assembly::from_text(&text, &p.display().to_string())
            }
        }
    }

    /// The embedded default (thesis Tables 5.2, 5.10, 5.11).
    pub fn embedded_default() -> Assembly {
        Assembly::from_text(DEFAULT_TOML, DEFAULT_NAME).expect("the embedded default is valid")
    }

    /// Read a model from TOML `text` (`name` in messages): the hybrid when it has a `[table]`
    /// with links, else the lumped model.
    ///
    /// # Errors
    /// The parser's and the builder's errors, as reports with the source attached.
    pub fn from_text(text: &str, name: &str) -> Result<Assembly, miette::Report> {
        let _ = take_unusual();
        let (doc, source) = parse_doc(text, name)?;
        let test = doc.test.clone();
        let hybrid = doc.table.as_ref().is_some_and(|t| !t.links.is_empty());
        let form = if hybrid {
            Form::Hybrid(Box::new(hybrid_from_doc(doc, source.clone())?))
        } else {
            Form::Lumped(
                build(doc).map_err(|e| miette::Report::new(e).with_source_code(source.clone()))?,
            )
        };
        Ok(Assembly {
            form,
            test,
            source,
            sha256: sha256_hex(text),
            warnings: take_unusual(),
            reduced: Arc::new(OnceLock::new()),
        })
    }

    /// A lumped model made in code (no file behind it: an empty source).
    pub fn from_model(model: Model) -> Assembly {
        Assembly {
            form: Form::Lumped(model),
            test: None,
            source: NamedSource::new("<in memory>", String::new()),
            sha256: sha256_hex(""),
            warnings: Vec::new(),
            reduced: Arc::new(OnceLock::new()),
        }
    }

    /// A hybrid model made in code, with its test and source as read.
    pub fn from_hybrid(hybrid: Hybrid) -> Assembly {
        Assembly {
            test: hybrid.test.clone(),
            sha256: sha256_hex(hybrid.source.inner()),
            source: hybrid.source.clone(),
            form: Form::Hybrid(Box::new(hybrid)),
            warnings: Vec::new(),
            reduced: Arc::new(OnceLock::new()),
        }
    }

    /// The assembly as its file describes it without the file's `[[test_mass]]`es (read again
    /// from the text it holds; warnings as on the first read are not repeated).
    ///
    /// # Errors
    /// As [`Assembly::from_text`] (none for a file that loaded).
    pub fn without_test_masses(&self) -> Result<Assembly, miette::Report> {
        let (mut doc, source) = parse_doc(self.source.inner(), self.source.name())?;
        doc.test_masses.clear();
        let form = if doc.table.as_ref().is_some_and(|t| !t.links.is_empty()) {
            Form::Hybrid(Box::new(hybrid_from_doc(doc, source.clone())?))
        } else {
            Form::Lumped(
                build(doc).map_err(|e| miette::Report::new(e).with_source_code(source.clone()))?,
            )
        };
        let _ = take_unusual();
        Ok(Assembly {
            form,
            ..self.clone()
        })
    }

    /// A hybrid model made in code with its table already reduced to `reduced` (shared as a
    /// reduction read from the file is).
    pub fn from_hybrid_reduced(hybrid: Hybrid, reduced: Reduced) -> Assembly {
        let a = Assembly::from_hybrid(hybrid);
        let _ = a.reduced.set(reduced);
        a
    }

    /// The title.
    pub fn title(&self) -> &str {
        match &self.form {
            Form::Lumped(m) => &m.title,
            Form::Hybrid(h) => &h.title,
        }
    }

    /// What kind of model it is, in words (for messages and reports).
    pub fn kind_name(&self) -> &'static str {
        match &self.form {
            Form::Lumped(_) => "lumped model",
            Form::Hybrid(_) => "hybrid FE model",
        }
    }

    /// The `[test]` part as written (validated by the control module).
    pub fn test_doc(&self) -> Option<&TestDoc> {
        self.test.as_ref()
    }

    /// The file's text with its name, for errors that point into it.
    pub fn source(&self) -> &NamedSource<String> {
        &self.source
    }

    /// The file text's SHA-256, lowercase hex.
    pub fn sha256(&self) -> &str {
        &self.sha256
    }

    /// The unusual values met while reading (warnings with their spans in [`Self::source`]).
    pub fn warnings(&self) -> &[Unusual] {
        &self.warnings
    }

    /// The lumped part: the whole model, or the hybrid's shaker, fixture, driver bar and test
    /// masses.
    pub fn lumped(&self) -> &Model {
        match &self.form {
            Form::Lumped(m) => m,
            Form::Hybrid(h) => &h.lumped,
        }
    }

    /// The lumped part, to change (an amplifier, a pin-joint scale).
    pub fn lumped_mut(&mut self) -> &mut Model {
        match &mut self.form {
            Form::Lumped(m) => m,
            Form::Hybrid(h) => &mut h.lumped,
        }
    }

    /// The shaker and its amplifier.
    pub fn shaker(&self) -> &Shaker {
        &self.lumped().shaker
    }

    /// The whole assembly as the lumped node model, when it is one.
    pub fn as_lumped(&self) -> Option<&Model> {
        match &self.form {
            Form::Lumped(m) => Some(m),
            Form::Hybrid(_) => None,
        }
    }

    /// The whole assembly as the lumped node model, for a capability `what` that only the
    /// lumped model has.
    ///
    /// # Errors
    /// On the hybrid, naming `what`.
    pub fn lumped_only(&self, what: &str) -> Result<&Model, Unsupported> {
        self.as_lumped().ok_or_else(|| {
            Unsupported(format!(
                "{what} is not yet for the hybrid FE model (the lumped model only)"
            ))
        })
    }

    /// The hybrid FE model, when it is one.
    pub fn as_hybrid(&self) -> Option<&Hybrid> {
        match &self.form {
            Form::Lumped(_) => None,
            Form::Hybrid(h) => Some(h),
        }
    }

    /// The channels' labels, in order.
    pub fn channel_names(&self) -> Vec<String> {
        match &self.form {
            Form::Lumped(m) => m.channels.iter().map(|c| c.name.clone()).collect(),
            Form::Hybrid(h) => h.channels.iter().map(|c| c.name.clone()).collect(),
        }
    }

    /// Index of channel `name` in [`Self::channel_names`].
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        match &self.form {
            Form::Lumped(m) => m.channel_index(name),
            Form::Hybrid(h) => h.channels.iter().position(|c| c.name == name),
        }
    }

    /// Where channel `i` reads: a lumped node's name, or `point:axis` on the table.
    pub fn channel_where(&self, i: usize) -> String {
        match &self.form {
            Form::Lumped(m) => m.nodes[m.channels[i].node].name.clone(),
            Form::Hybrid(h) => match &h.channels[i].at {
                ChannelAt::Node(n) => h.lumped.nodes[*n].name.clone(),
                ChannelAt::Table { point, axis, .. } => {
                    format!("{point}:{}", ["x", "y", "z"][*axis])
                }
            },
        }
    }

    /// Whether channel `i` reads a driven node (which follows the drive itself on the ideal
    /// shaker).
    pub fn channel_reads_driven(&self, i: usize) -> bool {
        let lumped = self.lumped();
        match &self.form {
            Form::Lumped(m) => m.driven.contains(&m.channels[i].node),
            Form::Hybrid(h) => {
                matches!(h.channels[i].at, ChannelAt::Node(n) if lumped.driven.contains(&n))
            }
        }
    }

    /// The sample rate of a time simulation without one given, Hz: the thesis's 8,192 Hz on the
    /// lumped model; 65,536 Hz on the hybrid, whose table modes reach 6 kHz: there the
    /// response to the first-order hold's images near fs − f, folded onto f, put the ratio A/8
    /// 1.2 % off the frequency response under a 600 Hz sine at 16,384 Hz and 4e-7 at 65,536 Hz
    /// (`tests/fe_coupling.rs`). The exact plant's cost per sample does not depend on fs.
    pub fn default_sim_fs(&self) -> f64 {
        match self.form {
            Form::Lumped(_) => 8192.0,
            Form::Hybrid(_) => 65536.0,
        }
    }

    /// The FE table, summarized; `None` on the lumped model (its table is lumped nodes).
    pub fn table_summary(&self) -> Option<TableSummary> {
        let h = self.as_hybrid()?;
        Some(TableSummary {
            nodes: h.mesh.nodes.len(),
            elements: h.mesh.elements.len(),
            dof: h.asm.k.n,
            mass_kg: h.table_mass(),
            points: h.mesh.points.iter().map(|p| p.name.clone()).collect(),
            links: h
                .links
                .iter()
                .map(|l| LinkSummary {
                    node: l.name.clone(),
                    k_n_per_m: l.k,
                    c_kg_per_s: l.c,
                    table_nodes: l.nodes.len(),
                })
                .collect(),
        })
    }

    /// The table's reduction, summarized; `None` on the lumped model.
    ///
    /// # Errors
    /// The reduction's.
    pub fn reduction_summary(&self) -> Result<Option<ReductionSummary>, EigenError> {
        let (Some(h), Some(hs)) = (
            self.as_hybrid(),
            self.hybrid_system(DriveKind::Acceleration)?,
        ) else {
            return Ok(None);
        };
        Ok(Some(ReductionSummary {
            table_dof: h.asm.k.n,
            kept_modes: hs.reduced.kept_modes,
            highest_kept_hz: hs.reduced.highest_kept_hz,
            keep_hz: ReduceOptions::default().keep_hz,
            residual_vectors: hs.reduced.residual_vectors,
            coordinates: hs.reduced.len(),
            x_mass_kg: hs.x_mass,
            lumped_dof: hs.table_offset,
        }))
    }

    /// Whether channel `i` reads a point of the FE table (not a lumped node).
    pub fn channel_on_table(&self, i: usize) -> bool {
        self.as_hybrid()
            .is_some_and(|h| matches!(h.channels[i].at, ChannelAt::Table { .. }))
    }

    /// Points per line at which the controller's pre-test reads the frequency response for its
    /// nominal gain (their mean over each line's band): 5 on the lumped model, whose response is
    /// cheap; 1 on the hybrid, where each point is a full solve of the reduced system.
    pub fn pretest_points_per_line(&self) -> usize {
        match self.form {
            Form::Lumped(_) => 5,
            Form::Hybrid(_) => 1,
        }
    }

    /// The sites a test mass can hang at (see the module doc).
    pub fn sites(&self) -> Vec<String> {
        match &self.form {
            Form::Lumped(m) => m.nodes.iter().map(|n| n.name.clone()).collect(),
            Form::Hybrid(h) => h.mesh.points.iter().map(|p| p.name.clone()).collect(),
        }
    }

    /// Total moving mass in x, kg (the hybrid's table counted by its x translation).
    pub fn total_mass(&self) -> f64 {
        match &self.form {
            Form::Lumped(m) => m.total_mass(),
            Form::Hybrid(h) => h.lumped.total_mass() + h.table_mass(),
        }
    }

    /// Hang a test mass `mass` (kg) named `name` between the sites `at` on the file's default
    /// test-mass springs and dampers. Returns the new node's index in [`Self::lumped`].
    ///
    /// # Errors
    /// An unknown site (the message lists the known ones), the same site twice, a mass that is
    /// not positive, a file without a default test-mass spring.
    pub fn add_test_mass(&mut self, name: &str, mass: f64, at: [&str; 2]) -> Result<usize, String> {
        if !(mass.is_finite() && mass > 0.0) {
            return Err(format!(
                "test mass `{name}`: the mass must be positive, found {mass} kg"
            ));
        }
        if self.lumped().test_mass_default.0 <= 0.0 {
            return Err(
                "the file gives no default test-mass spring (defaults.test_mass_k)".to_string(),
            );
        }
        match &mut self.form {
            Form::Lumped(m) => {
                let find = |n: &str| {
                    m.node_index(n).ok_or_else(|| {
                        format!(
                            "unknown node `{n}` (known: {})",
                            m.nodes
                                .iter()
                                .map(|x| x.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    })
                };
                let (a, b) = (find(at[0])?, find(at[1])?);
                if a == b {
                    return Err("the two nodes must differ".to_string());
                }
                Ok(m.add_test_mass(name, mass, [a, b], None, None))
            }
            Form::Hybrid(h) => h.add_test_mass(name, mass, at, None, None),
        }
    }

    /// Scale the pin-joint springs by `springs` and its dampers by `dampers` (§6.6).
    ///
    /// # Errors
    /// A factor that is not a positive number, a file without a `[pin_joint]` group.
    pub fn scale_pin_joint(
        &mut self,
        springs: Option<f64>,
        dampers: Option<f64>,
    ) -> Result<(), String> {
        for (what, scale) in [("springs", springs), ("dampers", dampers)] {
            let Some(s) = scale else { continue };
            if !(s.is_finite() && s > 0.0) {
                return Err(format!(
                    "pin-joint {what} scale {s}: must be a positive number"
                ));
            }
            if self.lumped().pin_joint.is_empty() {
                return Err("the file defines no [pin_joint] group".to_string());
            }
        }
        let m = self.lumped_mut();
        if let Some(s) = springs {
            m.scale_pin_joint(s);
        }
        if let Some(s) = dampers {
            m.scale_pin_joint_dampers(s);
        }
        Ok(())
    }

    /// Whether the assembly takes the drive `drive` with the pin joint linear or
    /// slide-and-bang (`slide_bang`); the reason when not. Both drives run on both kinds: on the
    /// hybrid the ideal shaker moves the frame along the rigid x translation, the table's in its
    /// reduced coordinates ([`crate::model::LinearSystem::influence`]).
    ///
    /// # Errors
    /// On the hybrid: the slide-and-bang joint (not modelled on the FE table's links).
    pub fn supports(&self, drive: DriveKind, slide_bang: bool) -> Result<(), Unsupported> {
        let _ = drive;
        match self.form {
            Form::Lumped(_) => Ok(()),
            Form::Hybrid(_) => hybrid_supports(slide_bang),
        }
    }

    /// Whether the assembly takes the pin joint slide-and-bang (`slide_bang`) or linear, on
    /// either drive path; the reason when not.
    ///
    /// # Errors
    /// The slide-and-bang joint on the hybrid.
    pub fn supports_joint(&self, slide_bang: bool) -> Result<(), Unsupported> {
        self.supports(DriveKind::Voltage, slide_bang)
    }

    /// The site channel `i` reads, for the table grid: a lumped node's name or a table point's
    /// (x); a y or z channel gives `point:axis`, which is no site.
    pub fn channel_site(&self, i: usize) -> String {
        match &self.form {
            Form::Hybrid(h) => match &h.channels[i].at {
                ChannelAt::Table { point, axis: 0, .. } => point.clone(),
                _ => self.channel_where(i),
            },
            Form::Lumped(_) => self.channel_where(i),
        }
    }

    /// [`Self::channel_system`] with the `probes` as further observables after the channels
    /// (each the absolute x acceleration there, named by the node or site).
    ///
    /// # Errors
    /// An unknown site or node; the reduction's.
    pub fn probe_system(
        &self,
        kind: DriveKind,
        probes: &[Probe],
    ) -> Result<
        (
            super::system::LinearSystem,
            Vec<(String, super::system::Observable)>,
        ),
        ProbeError,
    > {
        let unknown = |p: &Probe| ProbeError::Unknown(p.to_string());
        match &self.form {
            Form::Lumped(m) => {
                let (sys, mut obs) = self.channel_system(kind)?;
                for p in probes {
                    let (name, node) = match p {
                        Probe::Node(i) if *i < m.nodes.len() => (m.nodes[*i].name.clone(), *i),
                        Probe::Site(s) => (s.clone(), m.node_index(s).ok_or_else(|| unknown(p))?),
                        Probe::Node(_) => return Err(unknown(p)),
                    };
                    obs.push((
                        name.clone(),
                        super::system::Observable {
                            name,
                            unit: "m/s^2".into(),
                            accel: vec![(node, 1.0)],
                            ..Default::default()
                        },
                    ));
                }
                Ok((sys, obs))
            }
            Form::Hybrid(h) => {
                let mut h = (**h).clone();
                for p in probes {
                    let (name, at) = match p {
                        Probe::Node(i) if *i < h.lumped.nodes.len() => {
                            (h.lumped.nodes[*i].name.clone(), ChannelAt::Node(*i))
                        }
                        Probe::Site(s) => (
                            s.clone(),
                            ChannelAt::Table {
                                point: s.clone(),
                                axis: 0,
                                dofs: h.point_dofs(s, 0).ok_or_else(|| unknown(p))?,
                            },
                        ),
                        Probe::Node(_) => return Err(unknown(p)),
                    };
                    h.channels.push(super::hybrid::HybridChannel { name, at });
                }
                let r = self.reduced()?.expect("a hybrid has a reduction");
                let hs = h.system(kind, r.clone());
                Ok((hs.sys, hs.channels))
            }
        }
    }

    /// The hybrid's table reduced ([`Hybrid::reduce`], default options), computed once and
    /// shared by the variants; `None` on the lumped model.
    ///
    /// # Errors
    /// The eigensolver's.
    pub fn reduced(&self) -> Result<Option<&Reduced>, EigenError> {
        let Form::Hybrid(h) = &self.form else {
            return Ok(None);
        };
        if let Some(r) = self.reduced.get() {
            return Ok(Some(r));
        }
        let r = h.reduce(&ReduceOptions::default())?;
        Ok(Some(self.reduced.get_or_init(|| r)))
    }

    /// The hybrid's reduced system for the drive `kind`; `None` on the lumped model.
    ///
    /// # Errors
    /// The reduction's.
    pub fn hybrid_system(&self, kind: DriveKind) -> Result<Option<HybridSystem>, EigenError> {
        Ok(match (self.as_hybrid(), self.reduced()?) {
            (Some(h), Some(r)) => Some(h.system(kind, r.clone())),
            _ => None,
        })
    }

    /// The system for the drive `kind` with every channel as an observable (its absolute
    /// acceleration along its axis), in channel order: the lumped model's own system
    /// ([`Model::system`]) with each channel's node, or the hybrid's reduced system.
    ///
    /// # Errors
    /// The reduction's.
    pub fn channel_system(
        &self,
        kind: DriveKind,
    ) -> Result<
        (
            super::system::LinearSystem,
            Vec<(String, super::system::Observable)>,
        ),
        EigenError,
    > {
        if let Some(hs) = self.hybrid_system(kind)? {
            return Ok((hs.sys, hs.channels));
        }
        let m = self.lumped();
        let channels = m
            .channels
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    super::system::Observable {
                        name: c.name.clone(),
                        unit: "m/s^2".into(),
                        accel: vec![(c.node, 1.0)],
                        ..Default::default()
                    },
                )
            })
            .collect();
        Ok((m.system(kind), channels))
    }

    /// Refuse a structure whose stiffness is not positive with the driven nodes held (a mode
    /// with λ < 0 would grow without bound in `simulate` and `run`): softened pin springs no
    /// longer holding the driver bar's negative springs. Held, the mass matrix is diagonal and
    /// positive (the hybrid's reduced system, or the lumped nodes), so λ are those of
    /// M^-½ K M^-½; a negative one there makes the free system's K indefinite too
    /// (interlacing). A massless DOF is not a mode and is left out.
    ///
    /// # Errors
    /// [`StabilityError::Unstable`] with the lowest eigenvalue; the reduction's or the
    /// eigenvalue problem's failure.
    pub fn check_stable(&self) -> Result<(), StabilityError> {
        let sys = match self.hybrid_system(DriveKind::Acceleration)? {
            Some(hs) => hs.sys,
            None => self.lumped().system(DriveKind::Acceleration),
        };
        let dofs: Vec<usize> = sys
            .free()
            .into_iter()
            .filter(|&i| sys.masses[i] > 0.0)
            .collect();
        let (a, _) = sys.mass_scaled_stiffness(&dofs);
        let evd =
            crate::linalg::symmetric_eigen(&a).map_err(|e| StabilityError::Eigen(e.to_string()))?;
        let top = evd.values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        match evd.values.first() {
            Some(&low) if low < -1e-9 * top => Err(StabilityError::Unstable {
                kind: if self.as_hybrid().is_some() {
                    "hybrid model"
                } else {
                    "lumped model"
                },
                lowest: low,
            }),
            _ => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_the_lumped_model_with_its_digest() {
        let a = Assembly::embedded_default();
        assert!(a.as_lumped().is_some());
        assert_eq!(a.kind_name(), "lumped model");
        assert_eq!(a.sha256(), sha256_hex(DEFAULT_TOML));
        assert_eq!(a.sha256().len(), 64);
        assert!(a.warnings().is_empty());
        let m = Model::los_alamos();
        let names: Vec<String> = m.channels.iter().map(|c| c.name.clone()).collect();
        assert_eq!(a.channel_names(), names);
        assert_eq!(a.channel_where(m.channel_index("8").unwrap()), "8");
        assert!(a.reduced().unwrap().is_none());
        assert!(a.supports(DriveKind::Acceleration, true).is_ok());
        a.check_stable().unwrap();
    }

    #[test]
    fn warnings_are_returned_with_the_assembly() {
        // A stiffness above the warning bound (1e12 N/m), inside the error bound (1e14).
        let text = DEFAULT_TOML.replacen(
            r#"k = "8.1234e8 N/m", c = "2409.0 kg/s""#,
            r#"k = "5e12 N/m", c = "2409.0 kg/s""#,
            1,
        );
        assert_ne!(text, DEFAULT_TOML);
        let a = Assembly::from_text(&text, "t").unwrap();
        assert_eq!(a.warnings().len(), 1, "{:?}", a.warnings());
        assert!(
            a.warnings()[0].what.contains("connection 4-1"),
            "{:?}",
            a.warnings()
        );
        assert_eq!(a.warnings()[0].value, 5e12);
        // Nothing is left behind for the next reader, and the next file starts clean.
        assert!(take_unusual().is_empty());
        assert!(Assembly::embedded_default().warnings().is_empty());
    }

    #[test]
    fn a_test_mass_and_its_refusals() {
        let mut a = Assembly::embedded_default();
        let n0 = a.lumped().n();
        let node = a.add_test_mass("spec", 25.0, ["5", "8"]).unwrap();
        assert_eq!(node, n0);
        assert_eq!(a.lumped().nodes[node].mass, 25.0);
        let e = a.add_test_mass("x", 1.0, ["5", "Q"]).unwrap_err();
        assert!(
            e.contains("unknown node `Q`") && e.contains("known: "),
            "{e}"
        );
        let e = a.add_test_mass("x", 1.0, ["5", "5"]).unwrap_err();
        assert!(e.contains("differ"), "{e}");
        let e = a.add_test_mass("x", -1.0, ["5", "8"]).unwrap_err();
        assert!(e.contains("positive"), "{e}");
    }

    #[test]
    fn the_pin_scale_and_its_refusals() {
        let base = Assembly::embedded_default();
        let mut a = base.clone();
        a.scale_pin_joint(Some(0.5), None).unwrap();
        let (k0, k1) = (
            base.lumped().pin_joint_springs(),
            a.lumped().pin_joint_springs(),
        );
        assert_eq!(k0.len(), k1.len());
        for (x, y) in k0.iter().zip(&k1) {
            assert_eq!(y.2, 0.5 * x.2);
        }
        assert!(a.scale_pin_joint(Some(0.0), None).is_err());
        assert!(a.scale_pin_joint(None, Some(f64::NAN)).is_err());
    }
}
