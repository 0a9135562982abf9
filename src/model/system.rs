//! The assembled linear system the time simulation and the frequency response solve: the
//! model's M, K, C with its drive path.
//!
//! # Conventions
//!
//! Degrees of freedom: the model's nodes first (x displacement, m, in model order), then any DOF
//! the drive path adds: the shaker body (m), ground (when the body has its own mass) and the coil's
//! charge q (C; i = q̇, A). M is diagonal (kg; the charge's "mass" is L in H); K and C are full
//! (N/m, kg/s, with the gyrator's V·s/m = N/A entries between the charge and the armature: C is
//! not symmetric then).
//!
//! The equations are M ẍ + C ẋ + K x = f·u(t) over the free DOFs, where the driven DOFs follow the
//! prescribed acceleration β·u(t): u is the input (m/s² for the thesis's prescribed armature
//! acceleration, β = 1, f = 0; volts of controller drive for the physical drive path, β = 0
//! with ground as the only driven DOF, f the generalized force per volt).
//!
//! Outputs beyond the nodes' motion are *observables*, linear in the DOFs' absolute
//! accelerations, velocities and displacements and in u: the coil force Bl·i, the armature's
//! relative velocity and displacement.

use serde::Serialize;

use super::lumped::{Dense, Model};
use super::shaker::{AmplifierMode, DriveKind, Shaker};

/// A linear function of the motion and the input: Σ a_i ẍ_i + Σ v_i ẋ_i + Σ x_i x_i + κ u
/// (absolute quantities of DOFs `i`).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Observable {
    /// Name, e.g. `coil force`.
    pub name: String,
    /// Unit of the value, SI (`N`, `m/s`, `m`, `m/s^2`).
    pub unit: String,
    /// (DOF, weight) on accelerations.
    pub accel: Vec<(usize, f64)>,
    /// (DOF, weight) on velocities.
    pub vel: Vec<(usize, f64)>,
    /// (DOF, weight) on displacements.
    pub disp: Vec<(usize, f64)>,
    /// Weight on the input u.
    pub input: f64,
}

/// What `SimOutput::force` reports.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ForceDef {
    /// Σ m_i ẍ_i over the model's nodes: the net external force, what an ideal shaker applies.
    Net,
    /// An observable (the coil force Bl·i of the physical drive path).
    Observable(Observable),
}

/// The assembled system (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearSystem {
    /// DOF labels: node names, then `shaker body`, `ground`, `coil charge`.
    pub names: Vec<String>,
    /// Diagonal of M.
    pub masses: Vec<f64>,
    /// Stiffness, full.
    pub k: Dense,
    /// Damping, full (may be non-symmetric).
    pub c: Dense,
    /// DOFs that follow the prescribed acceleration β·u.
    pub driven: Vec<usize>,
    /// β.
    pub base_gain: f64,
    /// f: generalized force on each DOF per unit input.
    pub force_in: Vec<f64>,
    /// What the force output is.
    pub force: ForceDef,
    /// Further outputs, in order.
    pub observables: Vec<Observable>,
    /// Unit of the input u (`m/s^2` or `V`).
    pub input_unit: &'static str,
    /// Number of the model's own nodes (the first DOFs).
    pub n_nodes: usize,
    /// The influence vector ι of a prescribed base motion: each DOF's displacement when the
    /// whole assembly translates rigidly by 1 m in x with the driven DOFs (so K·ι = 0).
    /// `None`: every DOF is an x translation (ι = 1), the lumped model's case. The hybrid's
    /// table coordinates carry the reduced coordinates of the table's rigid x translation.
    pub influence: Option<Vec<f64>>,
}

/// Index of the observable of the armature's velocity relative to the body in the physical
/// drive path's [`LinearSystem::observables`].
pub const OBS_VELOCITY: usize = 0;
/// Index of the armature's displacement relative to the body.
pub const OBS_DISPLACEMENT: usize = 1;
/// Index of the armature's (absolute, mean of the driven nodes) acceleration.
pub const OBS_ARMATURE_ACCEL: usize = 2;

/// How many observables [`Model::system`] gives for `kind`.
pub fn observable_count(kind: DriveKind) -> usize {
    match kind {
        DriveKind::Acceleration => 0,
        DriveKind::Voltage => 3,
    }
}

impl LinearSystem {
    /// Number of DOFs.
    pub fn n(&self) -> usize {
        self.masses.len()
    }

    /// DOFs not driven, in order.
    pub fn free(&self) -> Vec<usize> {
        (0..self.n()).filter(|i| !self.driven.contains(i)).collect()
    }

    /// M^-½ K M^-½ over the DOFs `dofs` (K symmetrized, M diagonal and positive there) and
    /// their √m: the standard symmetric problem of the undamped modes, whose eigenvectors y
    /// give the mass-normalized shapes φ = y / √m.
    pub fn mass_scaled_stiffness(&self, dofs: &[usize]) -> (faer::Mat<f64>, Vec<f64>) {
        let n = dofs.len();
        let sq: Vec<f64> = dofs.iter().map(|&i| self.masses[i].sqrt()).collect();
        let a = faer::Mat::<f64>::from_fn(n, n, |i, j| {
            0.5 * (self.k[dofs[i]][dofs[j]] + self.k[dofs[j]][dofs[i]]) / (sq[i] * sq[j])
        });
        (a, sq)
    }
}

impl Model {
    /// The linear system for the drive `kind`: the thesis's prescribed armature acceleration, or
    /// the physical drive path of [`Model::shaker`] (see [`super::shaker`]).
    pub fn system(&self, kind: DriveKind) -> LinearSystem {
        match kind {
            DriveKind::Acceleration => LinearSystem {
                names: self.nodes.iter().map(|n| n.name.clone()).collect(),
                masses: self.masses(),
                k: self.stiffness(),
                c: self.damping(),
                driven: self.driven.clone(),
                base_gain: 1.0,
                force_in: vec![0.0; self.n()],
                force: ForceDef::Net,
                observables: Vec::new(),
                input_unit: "m/s^2",
                n_nodes: self.n(),
                influence: None,
            },
            DriveKind::Voltage => electromechanical(self, &self.shaker),
        }
    }
}

/// The physical drive path (see [`super::shaker`]).
fn electromechanical(model: &Model, sh: &Shaker) -> LinearSystem {
    let n0 = model.n();
    let mut names: Vec<String> = model.nodes.iter().map(|n| n.name.clone()).collect();
    let mut masses = model.masses();
    let body = n0;
    names.push("shaker body".into());
    masses.push(sh.body.as_ref().map_or(0.0, |b| b.mass));
    let ground = sh.body.as_ref().map(|_| {
        names.push("ground".into());
        masses.push(0.0);
        n0 + 1
    });
    let voltage = sh.amplifier.mode == AmplifierMode::Voltage;
    let charge = (voltage && sh.coil_inductance > 0.0).then(|| {
        names.push("coil charge".into());
        masses.push(sh.coil_inductance);
        names.len() - 1
    });
    let n = names.len();
    let grow = |a: Dense| -> Dense {
        let mut out = vec![vec![0.0; n]; n];
        for (i, row) in a.into_iter().enumerate() {
            out[i][..row.len()].copy_from_slice(&row);
        }
        out
    };
    let mut k = grow(model.stiffness());
    let mut c = grow(model.damping());
    let pair = |m: &mut Dense, i: usize, j: usize, v: f64| {
        m[i][i] += v;
        m[j][j] += v;
        m[i][j] -= v;
        m[j][i] -= v;
    };
    let nd = model.driven.len() as f64;
    for &d in &model.driven {
        pair(&mut k, d, body, sh.suspension_stiffness / nd);
        pair(&mut c, d, body, sh.suspension_damping / nd);
    }
    if let (Some(b), Some(g)) = (&sh.body, ground) {
        pair(&mut k, body, g, b.isolation_stiffness);
        pair(&mut c, body, g, b.isolation_damping);
    }
    // w: v̄ = Σ w_i ẋ_i, the mean armature velocity relative to the body.
    let mut w: Vec<(usize, f64)> = model.driven.iter().map(|&d| (d, 1.0 / nd)).collect();
    w.push((body, -1.0));
    let bl = sh.force_constant;
    let gain = sh.amplifier.gain;
    let mut force_in = vec![0.0; n];
    // The coil force Bl·i acts on DOF i with the same weights w: 1/n_d on each driven node, −1
    // (the reaction) on the body.
    let force = match (voltage, charge) {
        (true, Some(q)) => {
            // L q̈ + R q̇ + Bl v̄ = G d; the armature sees +Bl q̇ share.
            c[q][q] += sh.coil_resistance;
            for &(i, wi) in &w {
                c[q][i] += bl * wi;
                c[i][q] -= bl * wi;
            }
            force_in[q] = gain;
            Observable {
                name: "coil force".into(),
                unit: "N".into(),
                vel: vec![(q, bl)],
                ..Observable::default()
            }
        }
        (true, None) => {
            // i = (G d − Bl v̄)/R: a damper Bl²/R on v̄ and a force Bl G d/R.
            let ce = bl * bl / sh.coil_resistance;
            for &(i, wi) in &w {
                for &(j, wj) in &w {
                    c[i][j] += ce * wi * wj;
                }
                force_in[i] += bl * gain / sh.coil_resistance * wi;
            }
            Observable {
                name: "coil force".into(),
                unit: "N".into(),
                vel: w.iter().map(|&(i, wi)| (i, -ce * wi)).collect(),
                input: bl * gain / sh.coil_resistance,
                ..Observable::default()
            }
        }
        (false, _) => {
            // i = G_i d: the force is the input's alone.
            for &(i, wi) in &w {
                force_in[i] += bl * gain * wi;
            }
            Observable {
                name: "coil force".into(),
                unit: "N".into(),
                input: bl * gain,
                ..Observable::default()
            }
        }
    };
    let armature: Vec<(usize, f64)> = model.driven.iter().map(|&d| (d, 1.0 / nd)).collect();
    LinearSystem {
        names,
        masses,
        k,
        c,
        driven: vec![ground.unwrap_or(body)],
        base_gain: 0.0,
        force_in,
        force: ForceDef::Observable(force),
        observables: vec![
            Observable {
                name: "armature velocity re body".into(),
                unit: "m/s".into(),
                vel: w.clone(),
                ..Observable::default()
            },
            Observable {
                name: "armature displacement re body".into(),
                unit: "m".into(),
                disp: w,
                ..Observable::default()
            },
            Observable {
                name: "armature acceleration".into(),
                unit: "m/s^2".into(),
                accel: armature,
                ..Observable::default()
            },
        ],
        input_unit: "V",
        n_nodes: n0,
        influence: None,
    }
}
