//! Sparse assembly of the global stiffness K and mass M over the free DOFs.
//!
//! K and M share one compressed-column pattern (both triangles stored, rows sorted within each
//! column), built once from the node adjacency of the mesh, so K − σM is an element-wise
//! combination of their values. DOFs are numbered node by node, components in the order of
//! [`super::dof::COMPONENTS`], constrained DOFs skipped ([`DofMap`]).

use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};

use super::dof::DOF_PER_NODE;
use super::mesh::{Mesh, TableGeometry};
use super::shell::{self, ShellOptions};

/// Marks a constrained (removed) DOF in [`DofMap::free`].
pub const FIXED: usize = usize::MAX;

/// Global DOF numbering.
#[derive(Debug, Clone, PartialEq)]
pub struct DofMap {
    /// Per node and component: the free DOF index, or [`FIXED`].
    pub free: Vec<[usize; DOF_PER_NODE]>,
    /// Per free DOF: (node, component).
    pub global: Vec<(usize, usize)>,
}

impl DofMap {
    /// Number the DOFs of `n_nodes` nodes, skipping `(node, component)` pairs in `fixed`.
    pub fn new(n_nodes: usize, fixed: &[(usize, usize)]) -> DofMap {
        let mut mask = vec![[false; DOF_PER_NODE]; n_nodes];
        for &(n, c) in fixed {
            mask[n][c] = true;
        }
        let mut free = vec![[FIXED; DOF_PER_NODE]; n_nodes];
        let mut global = Vec::with_capacity(n_nodes * DOF_PER_NODE);
        for n in 0..n_nodes {
            for c in 0..DOF_PER_NODE {
                if !mask[n][c] {
                    free[n][c] = global.len();
                    global.push((n, c));
                }
            }
        }
        DofMap { free, global }
    }
    /// Number of free DOFs.
    pub fn len(&self) -> usize {
        self.global.len()
    }
    /// True when no DOF is free.
    pub fn is_empty(&self) -> bool {
        self.global.is_empty()
    }
}

/// A symmetric sparse matrix in compressed-column form (both triangles).
#[derive(Debug, Clone, PartialEq)]
pub struct Csc {
    /// Order.
    pub n: usize,
    /// Column starts (length n + 1).
    pub col_ptr: Vec<usize>,
    /// Row indices, sorted within each column.
    pub row_idx: Vec<usize>,
    /// Values.
    pub val: Vec<f64>,
}

impl Csc {
    /// The 0 × 0 matrix (a placeholder).
    pub fn empty() -> Csc {
        Csc {
            n: 0,
            col_ptr: vec![0],
            row_idx: Vec::new(),
            val: Vec::new(),
        }
    }
    /// Add `v` at (i, j).
    ///
    /// # Panics
    /// If (i, j) is not in the pattern (a programmer error: supports only couple nodes of one
    /// element).
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let r = &self.row_idx[self.col_ptr[j]..self.col_ptr[j + 1]];
        let p = r.binary_search(&i).expect("entry in the pattern");
        self.val[self.col_ptr[j] + p] += v;
    }
    /// faer view of the matrix.
    pub fn as_faer(&self) -> SparseColMatRef<'_, usize, f64> {
        let sym = SymbolicSparseColMatRef::new_checked(
            self.n,
            self.n,
            &self.col_ptr,
            None,
            &self.row_idx,
        );
        SparseColMatRef::new(sym, &self.val)
    }
    /// y = A x.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        // Symmetric: column j of A is row j, so y_j = Σ_i A_ij x_i runs down column j.
        for j in 0..self.n {
            let mut s = 0.0;
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                s += self.val[p] * x[self.row_idx[p]];
            }
            y[j] = s;
        }
    }
    /// Dense copy (row-major `Vec` of rows), for the slow twins and small tests.
    pub fn to_dense(&self) -> Vec<Vec<f64>> {
        let mut d = vec![vec![0.0; self.n]; self.n];
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                d[self.row_idx[p]][j] += self.val[p];
            }
        }
        d
    }
    /// Largest absolute value.
    pub fn max_abs(&self) -> f64 {
        self.val.iter().fold(0.0, |m, v| m.max(v.abs()))
    }
    /// The Matrix Market text (coordinate real symmetric, lower triangle, 1-based).
    pub fn to_matrix_market(&self) -> String {
        let mut entries = Vec::new();
        for j in 0..self.n {
            for p in self.col_ptr[j]..self.col_ptr[j + 1] {
                let i = self.row_idx[p];
                if i >= j && self.val[p] != 0.0 {
                    entries.push(format!("{} {} {:.17e}", i + 1, j + 1, self.val[p]));
                }
            }
        }
        let mut s = String::from("%%MatrixMarket matrix coordinate real symmetric\n");
        s.push_str(&format!("{} {} {}\n", self.n, self.n, entries.len()));
        for e in entries {
            s.push_str(&e);
            s.push('\n');
        }
        s
    }
}

/// The assembled table: K, M and C on the free DOFs.
#[derive(Debug, Clone, PartialEq)]
pub struct Assembled {
    /// Stiffness, N/m (N·m/rad for rotations).
    pub k: Csc,
    /// Mass, kg (kg·m²/rad² for rotations).
    pub m: Csc,
    /// Damping, kg/s: zero from [`assemble`]; the supports ([`super::support`]) fill it.
    pub c: Csc,
    /// DOF numbering.
    pub dofs: DofMap,
}

/// An element shape (corners relative to its first node) with its K and M.
type CachedElement = ([[f64; 2]; 4], Box<shell::ElemMat>, Box<shell::ElemMat>);

/// Build the shared pattern: for each free DOF, the free DOFs of the adjacent nodes.
/// Returns the pattern and, per node, its sorted neighbours and the offset of each neighbour's
/// block within a column of that node.
fn pattern(mesh: &Mesh, dofs: &DofMap) -> (Csc, Vec<Vec<usize>>, Vec<Vec<usize>>) {
    let nn = mesh.nodes.len();
    let mut nbr: Vec<Vec<usize>> = vec![Vec::new(); nn];
    for e in &mesh.elements {
        for &a in e {
            for &b in e {
                nbr[a].push(b);
            }
        }
    }
    for l in &mut nbr {
        l.sort_unstable();
        l.dedup();
    }
    let nfree = |n: usize| dofs.free[n].iter().filter(|&&d| d != FIXED).count();
    let mut offs: Vec<Vec<usize>> = Vec::with_capacity(nn);
    for l in &nbr {
        let mut o = Vec::with_capacity(l.len());
        let mut acc = 0;
        for &b in l {
            o.push(acc);
            acc += nfree(b);
        }
        offs.push(o);
    }
    let n = dofs.len();
    let mut col_ptr = Vec::with_capacity(n + 1);
    col_ptr.push(0);
    let mut row_idx = Vec::new();
    for &(node, _) in &dofs.global {
        for &b in &nbr[node] {
            for &d in &dofs.free[b] {
                if d != FIXED {
                    row_idx.push(d);
                }
            }
        }
        col_ptr.push(row_idx.len());
    }
    let nnz = row_idx.len();
    (
        Csc {
            n,
            col_ptr,
            row_idx,
            val: vec![0.0; nnz],
        },
        nbr,
        offs,
    )
}

/// Assemble K and M of a meshed table with `fixed` DOFs removed. Added point masses go on the
/// translations (u, v, w) of their nodes.
pub fn assemble(
    geometry: &TableGeometry,
    mesh: &Mesh,
    fixed: &[(usize, usize)],
    opt: &ShellOptions,
) -> Assembled {
    let dofs = DofMap::new(mesh.nodes.len(), fixed);
    let (mut k, nbr, offs) = pattern(mesh, &dofs);
    let mut m = k.clone();
    let c = k.clone();
    let sec = geometry.section();
    // Structured meshes repeat one element shape; compute it once per distinct shape.
    let mut cache: Option<CachedElement> = None;
    // Rank of each component among the free components of its node.
    let rank: Vec<[usize; DOF_PER_NODE]> = dofs
        .free
        .iter()
        .map(|f| {
            let mut r = [FIXED; DOF_PER_NODE];
            let mut c = 0;
            for i in 0..DOF_PER_NODE {
                if f[i] != FIXED {
                    r[i] = c;
                    c += 1;
                }
            }
            r
        })
        .collect();
    for e in &mesh.elements {
        let xy: [[f64; 2]; 4] = std::array::from_fn(|a| mesh.nodes[e[a]]);
        let rel: [[f64; 2]; 4] =
            std::array::from_fn(|a| [xy[a][0] - xy[0][0], xy[a][1] - xy[0][1]]);
        let tol = 1e-12 * (mesh.spacing[0] + mesh.spacing[1]);
        let hit = matches!(&cache, Some((r, _, _))
            if r.iter().flatten().zip(rel.iter().flatten()).all(|(a, b)| (a - b).abs() <= tol));
        if !hit {
            cache = Some((
                rel,
                Box::new(shell::stiffness(&rel, &sec, opt)),
                Box::new(shell::mass(&rel, &sec, opt)),
            ));
        }
        let (_, ke, me) = cache.as_ref().expect("filled above");
        for (bl, &nb) in e.iter().enumerate() {
            for (al, &na) in e.iter().enumerate() {
                let pos = nbr[nb]
                    .binary_search(&na)
                    .expect("adjacent by construction");
                let base_off = offs[nb][pos];
                for cj in 0..DOF_PER_NODE {
                    let col = dofs.free[nb][cj];
                    if col == FIXED {
                        continue;
                    }
                    let start = k.col_ptr[col] + base_off;
                    for ci in 0..DOF_PER_NODE {
                        let r = rank[na][ci];
                        if r == FIXED {
                            continue;
                        }
                        let (p, q) = (6 * al + ci, 6 * bl + cj);
                        k.val[start + r] += ke[p][q];
                        m.val[start + r] += me[p][q];
                    }
                }
            }
        }
    }
    for &(node, mass) in &mesh.masses {
        for c in 0..3 {
            let d = dofs.free[node][c];
            if d == FIXED {
                continue;
            }
            let p = (m.col_ptr[d]..m.col_ptr[d + 1])
                .find(|&p| m.row_idx[p] == d)
                .expect("diagonal in pattern");
            m.val[p] += mass;
        }
    }
    Assembled { k, m, c, dofs }
}

/// rᵀ A r for r the unit translation along `component` (0 = x, 1 = y, 2 = z) of every free
/// node: with A = M the translational mass (kg), with K or C the total support stiffness or
/// damping in that direction.
pub fn translational(a: &Csc, dofs: &DofMap, component: usize) -> f64 {
    let n = dofs.len();
    let r: Vec<f64> = (0..n)
        .map(|d| {
            if dofs.global[d].1 == component {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let mut ar = vec![0.0; n];
    a.mul_vec(&r, &mut ar);
    r.iter().zip(&ar).map(|(a, b)| a * b).sum()
}

/// Total translational mass along `component` of an assembly: rᵀ M r, kg. (Constrained DOFs
/// contribute nothing.)
pub fn translational_mass(a: &Assembled, component: usize) -> f64 {
    translational(&a.m, &a.dofs, component)
}
