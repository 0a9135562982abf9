//! The lumped model (conventions in [`super`]): nodes, connections, channels, test masses and
//! the shaker, with its M, K and C; and the embedded default's text.

use super::shaker::Shaker;

/// The embedded default: the Los Alamos T-1000 shaker + Kimball 48"×48" magnesium slip table,
/// Tables 5.2, 5.10 and 5.11 of the thesis.
pub const DEFAULT_TOML: &str = include_str!("../../assets/los-alamos-t1000.toml");

/// What a connection is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ConnectionKind {
    /// Listed in the file.
    Listed,
    /// Derived from a plate element.
    Plate,
    /// Joins a test mass to the table.
    TestMass,
}

/// A lumped mass.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Label.
    pub name: String,
    /// Mass, kg (including plate shares).
    pub mass: f64,
}

/// A spring and damper between two nodes (thesis sign convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    /// First node index.
    pub a: usize,
    /// Second node index.
    pub b: usize,
    /// Stiffness, N/m.
    pub k: f64,
    /// Damping, kg/s.
    pub c: f64,
    /// Where it came from.
    pub kind: ConnectionKind,
    /// The plate it came from, if any.
    pub source: Option<String>,
}

/// An accelerometer channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Label.
    pub name: String,
    /// Node index.
    pub node: usize,
}

/// A test mass as placed: its node and the two nodes it hangs between.
#[derive(Debug, Clone, PartialEq)]
pub struct TestMass {
    /// Node index of the mass.
    pub node: usize,
    /// The two table nodes.
    pub between: [usize; 2],
}

/// The validated model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    /// Title.
    pub title: String,
    /// Nodes (DOF order).
    pub nodes: Vec<Node>,
    /// Connections.
    pub connections: Vec<Connection>,
    /// Driven node indices.
    pub driven: Vec<usize>,
    /// Channels.
    pub channels: Vec<Channel>,
    /// Indices into `connections` of the pin joint group.
    pub pin_joint: Vec<usize>,
    /// Test masses.
    pub test_masses: Vec<TestMass>,
    /// Default spring and damper for a test mass (k_85, c_85 in the default).
    pub test_mass_default: (f64, f64),
    /// The shaker: ratings and its electromechanical constants ([`shaker`]).
    pub shaker: Shaker,
}

/// Dense square matrix, row major, n × n.
pub type Dense = Vec<Vec<f64>>;

impl Model {
    /// Number of degrees of freedom.
    pub fn n(&self) -> usize {
        self.nodes.len()
    }

    /// Index of a node by label.
    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Index of a channel by label.
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.name == name)
    }

    /// Diagonal of the mass matrix, kg.
    pub fn masses(&self) -> Vec<f64> {
        self.nodes.iter().map(|n| n.mass).collect()
    }

    /// The pin-joint springs as (node a, node b, k), N/m.
    pub fn pin_joint_springs(&self) -> Vec<(usize, usize, f64)> {
        self.pin_joint
            .iter()
            .map(|&ci| {
                let c = &self.connections[ci];
                (c.a, c.b, c.k)
            })
            .collect()
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.nodes.iter().map(|n| n.mass).sum()
    }

    /// Assembled stiffness matrix, N/m.
    pub fn stiffness(&self) -> Dense {
        self.assemble(|c| c.k)
    }

    /// Assembled damping matrix, kg/s.
    pub fn damping(&self) -> Dense {
        self.assemble(|c| c.c)
    }

    fn assemble(&self, f: impl Fn(&Connection) -> f64) -> Dense {
        let n = self.n();
        let mut m = vec![vec![0.0; n]; n];
        for c in &self.connections {
            let v = f(c);
            m[c.a][c.a] += v;
            m[c.b][c.b] += v;
            m[c.a][c.b] -= v;
            m[c.b][c.a] -= v;
        }
        m
    }

    /// Indices of the free (not driven) nodes, in DOF order.
    pub fn free_nodes(&self) -> Vec<usize> {
        (0..self.n()).filter(|i| !self.driven.contains(i)).collect()
    }

    /// Scale the pin-joint springs (§6.6: "spring values … 80 and 120 % of the nominal"); the
    /// dampers stay ([`Model::scale_pin_joint_dampers`] scales them).
    pub fn scale_pin_joint(&mut self, factor: f64) {
        for &i in &self.pin_joint {
            self.connections[i].k *= factor;
        }
    }

    /// Scale the pin-joint dampers; the springs stay.
    pub fn scale_pin_joint_dampers(&mut self, factor: f64) {
        for &i in &self.pin_joint {
            self.connections[i].c *= factor;
        }
    }

    /// Attach a test mass between two nodes (Fig. 5-8): a new node joined to each by a spring
    /// and damper, by default k_85 and c_85. Returns the new node's index.
    pub fn add_test_mass(
        &mut self,
        name: &str,
        mass: f64,
        between: [usize; 2],
        k: Option<f64>,
        c: Option<f64>,
    ) -> usize {
        let node = self.nodes.len();
        self.nodes.push(Node {
            name: name.to_string(),
            mass,
        });
        let (kd, cd) = self.test_mass_default;
        for &b in &between {
            self.connections.push(Connection {
                a: node,
                b,
                k: k.unwrap_or(kd),
                c: c.unwrap_or(cd),
                kind: ConnectionKind::TestMass,
                source: None,
            });
        }
        self.test_masses.push(TestMass { node, between });
        node
    }

    /// A name for a test mass at a pair, unique in the model: `m@5-8`, `m@5-8#2`, ….
    pub fn test_mass_name(&self, a: &str, b: &str) -> String {
        let base = format!("m@{a}-{b}");
        let mut name = base.clone();
        let mut k = 2;
        while self.node_index(&name).is_some() {
            name = format!("{base}#{k}");
            k += 1;
        }
        name
    }
}

/// The thesis's load-path order of channels (A, B, K, G, H, L, C, D, E, F, 1–9) used for tables;
/// labels not in it follow in model order.
pub fn load_path_order(names: &[String]) -> Vec<String> {
    const ORDER: [&str; 19] = [
        "A", "B", "K", "G", "H", "L", "C", "D", "E", "F", "1", "2", "3", "4", "5", "6", "7", "8",
        "9",
    ];
    let mut out: Vec<String> = ORDER
        .iter()
        .filter(|o| names.iter().any(|n| n == *o))
        .map(|s| s.to_string())
        .collect();
    for n in names {
        if !out.contains(n) {
            out.push(n.clone());
        }
    }
    out
}
