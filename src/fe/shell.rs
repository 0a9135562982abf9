//! The flat shell element: a 4-node bilinear quadrilateral combining a plane-stress membrane
//! (u, v), a Mindlin–Reissner plate (w, θx, θy) with the MITC4 transverse-shear interpolation
//! of Bathe and Dvorkin (1985), which is free of shear locking, and a drilling rotation θz.
//!
//! - **Membrane and bending**: full 2×2 Gauss integration of the bilinear interpolation with
//!   the layered constitutive law [[A, B], [B, D]] of [`super::section`].
//! - **Transverse shear (MITC4)**: the covariant shear strains are sampled at the mid-sides —
//!   γ_ξ at (0, ±1), γ_η at (±1, 0) — interpolated linearly across the element and mapped to
//!   Cartesian components with the Jacobian at each Gauss point.
//! - **Drilling**: a penalty in the manner of Hughes and Brezzi (1989),
//!   γ_d ∫ (θz − ω)² dA with ω = ½(∂v/∂x − ∂u/∂y) the in-plane rotation, integrated 2×2, with
//!   γ_d = [`ShellOptions::drilling`] × A₃₃ (the section's in-plane shear stiffness, N/m).
//!   Because θz follows the material rotation, the six rigid-body modes stay exact.
//! - **Mass**: consistent (∫ Nᵀ m N dA with the section's ρA, S and I), or lumped by the row
//!   sums ∫ N_a dA of the bilinear shape functions (node-by-node 6×6 blocks, exact total mass
//!   and first moments). θz carries the rotary inertia [`ShellOptions::drilling_inertia`] × I.
//!
//! Element DOFs: node a (0..4) × component c (u, v, w, θx, θy, θz) at index 6a + c.

use super::section::Section;

/// Element options. Defaults as documented per field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShellOptions {
    /// Drilling stiffness as a fraction of the in-plane shear stiffness A₃₃. Default 1e-3.
    pub drilling: f64,
    /// θz rotary inertia as a fraction of the section's rotary inertia I. Default 1e-3.
    pub drilling_inertia: f64,
    /// Lumped (row-sum) mass instead of consistent. Default false.
    pub lumped_mass: bool,
}

impl Default for ShellOptions {
    fn default() -> Self {
        ShellOptions {
            drilling: 1e-3,
            drilling_inertia: 1e-3,
            lumped_mass: false,
        }
    }
}

/// Element matrix, 24 × 24.
pub type ElemMat = [[f64; 24]; 24];

const XI: [f64; 4] = [-1.0, 1.0, 1.0, -1.0];
const ETA: [f64; 4] = [-1.0, -1.0, 1.0, 1.0];
const GP: f64 = 0.577_350_269_189_625_8; // 1/√3

fn shape(xi: f64, eta: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let mut n = [0.0; 4];
    let mut dxi = [0.0; 4];
    let mut deta = [0.0; 4];
    for a in 0..4 {
        n[a] = 0.25 * (1.0 + XI[a] * xi) * (1.0 + ETA[a] * eta);
        dxi[a] = 0.25 * XI[a] * (1.0 + ETA[a] * eta);
        deta[a] = 0.25 * ETA[a] * (1.0 + XI[a] * xi);
    }
    (n, dxi, deta)
}

/// Jacobian [[x_ξ, y_ξ], [x_η, y_η]] at (ξ, η).
fn jacobian(xy: &[[f64; 2]; 4], dxi: &[f64; 4], deta: &[f64; 4]) -> [[f64; 2]; 2] {
    let mut j = [[0.0; 2]; 2];
    for a in 0..4 {
        j[0][0] += dxi[a] * xy[a][0];
        j[0][1] += dxi[a] * xy[a][1];
        j[1][0] += deta[a] * xy[a][0];
        j[1][1] += deta[a] * xy[a][1];
    }
    j
}

/// Covariant transverse shear row (γ_ξ if `along_xi`, else γ_η) at (ξ, η).
fn covariant_shear(xy: &[[f64; 2]; 4], xi: f64, eta: f64, along_xi: bool) -> [f64; 24] {
    let (n, dxi, deta) = shape(xi, eta);
    let j = jacobian(xy, &dxi, &deta);
    let (dn, gx, gy) = if along_xi {
        (dxi, j[0][0], j[0][1])
    } else {
        (deta, j[1][0], j[1][1])
    };
    let mut row = [0.0; 24];
    for a in 0..4 {
        // γ = ∂w/∂s + βx x_s + βy y_s with β = (θy, −θx).
        row[6 * a + 2] = dn[a];
        row[6 * a + 4] = n[a] * gx;
        row[6 * a + 3] = -n[a] * gy;
    }
    row
}

/// Stiffness of one element with corner coordinates `xy` (m, counter-clockwise).
///
/// # Panics
/// If the element is degenerate or clockwise (non-positive Jacobian at a Gauss point).
pub fn stiffness(xy: &[[f64; 2]; 4], sec: &Section, opt: &ShellOptions) -> ElemMat {
    let mut k = [[0.0; 24]; 24];
    // Tying points of MITC4: γ_ξ at A (0, 1) and C (0, −1); γ_η at B (−1, 0) and D (1, 0).
    let g_a = covariant_shear(xy, 0.0, 1.0, true);
    let g_c = covariant_shear(xy, 0.0, -1.0, true);
    let g_b = covariant_shear(xy, -1.0, 0.0, false);
    let g_d = covariant_shear(xy, 1.0, 0.0, false);
    let gamma_d = opt.drilling * sec.a[2][2];
    // Generalized constitutive 6×6: [N; M] = [[A, B], [B, D]] [ε; κ].
    let mut c = [[0.0; 6]; 6];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = sec.a[i][j];
            c[i][j + 3] = sec.b[i][j];
            c[i + 3][j] = sec.b[i][j];
            c[i + 3][j + 3] = sec.d[i][j];
        }
    }
    for &xi in &[-GP, GP] {
        for &eta in &[-GP, GP] {
            let (n, dxi, deta) = shape(xi, eta);
            let j = jacobian(xy, &dxi, &deta);
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            assert!(det > 0.0, "degenerate or clockwise element");
            let inv = [
                [j[1][1] / det, -j[0][1] / det],
                [-j[1][0] / det, j[0][0] / det],
            ];
            let mut dx = [0.0; 4];
            let mut dy = [0.0; 4];
            for a in 0..4 {
                dx[a] = inv[0][0] * dxi[a] + inv[0][1] * deta[a];
                dy[a] = inv[1][0] * dxi[a] + inv[1][1] * deta[a];
            }
            // Rows: εxx, εyy, γxy, κxx, κyy, κxy.
            let mut b = [[0.0; 24]; 6];
            for a in 0..4 {
                let (u, v, tx, ty) = (6 * a, 6 * a + 1, 6 * a + 3, 6 * a + 4);
                b[0][u] = dx[a];
                b[1][v] = dy[a];
                b[2][u] = dy[a];
                b[2][v] = dx[a];
                b[3][ty] = dx[a];
                b[4][tx] = -dy[a];
                b[5][ty] = dy[a];
                b[5][tx] = -dx[a];
            }
            // MITC4 shear: covariant components interpolated from the tying points.
            let mut gcov = [[0.0; 24]; 2];
            for q in 0..24 {
                gcov[0][q] = 0.5 * (1.0 + eta) * g_a[q] + 0.5 * (1.0 - eta) * g_c[q];
                gcov[1][q] = 0.5 * (1.0 - xi) * g_b[q] + 0.5 * (1.0 + xi) * g_d[q];
            }
            // [γx; γy] = J⁻¹ [γ_ξ; γ_η].
            let mut bs = [[0.0; 24]; 2];
            for q in 0..24 {
                bs[0][q] = inv[0][0] * gcov[0][q] + inv[0][1] * gcov[1][q];
                bs[1][q] = inv[1][0] * gcov[0][q] + inv[1][1] * gcov[1][q];
            }
            // Drilling: θz − ½(∂v/∂x − ∂u/∂y).
            let mut bd = [0.0; 24];
            for a in 0..4 {
                bd[6 * a + 5] = n[a];
                bd[6 * a + 1] = -0.5 * dx[a];
                bd[6 * a] = 0.5 * dy[a];
            }
            let w = det; // Gauss weights are 1.
            let mut cb = [[0.0; 24]; 6];
            for i in 0..6 {
                for q in 0..24 {
                    let mut s = 0.0;
                    for l in 0..6 {
                        s += c[i][l] * b[l][q];
                    }
                    cb[i][q] = s;
                }
            }
            for p in 0..24 {
                for q in 0..24 {
                    let mut s = 0.0;
                    for i in 0..6 {
                        s += b[i][p] * cb[i][q];
                    }
                    s += sec.shear * (bs[0][p] * bs[0][q] + bs[1][p] * bs[1][q]);
                    s += gamma_d * bd[p] * bd[q];
                    k[p][q] += w * s;
                }
            }
        }
    }
    k
}

/// The 6×6 inertia block per unit area of a section (DOF order u, v, w, θx, θy, θz).
pub fn inertia_block(sec: &Section, opt: &ShellOptions) -> [[f64; 6]; 6] {
    let mut m = [[0.0; 6]; 6];
    m[0][0] = sec.rho_a;
    m[1][1] = sec.rho_a;
    m[2][2] = sec.rho_a;
    m[3][3] = sec.rot;
    m[4][4] = sec.rot;
    m[5][5] = opt.drilling_inertia * sec.rot;
    // u = u₀ + z θy, v = v₀ − z θx.
    m[0][4] = sec.s;
    m[4][0] = sec.s;
    m[1][3] = -sec.s;
    m[3][1] = -sec.s;
    m
}

/// ∫ Nₐ N_b dA of the bilinear shape functions over one element (2×2 Gauss, exact), m².
///
/// # Panics
/// If the element is degenerate or clockwise.
pub fn shape_products(xy: &[[f64; 2]; 4]) -> [[f64; 4]; 4] {
    let mut nn = [[0.0; 4]; 4];
    for &xi in &[-GP, GP] {
        for &eta in &[-GP, GP] {
            let (n, dxi, deta) = shape(xi, eta);
            let j = jacobian(xy, &dxi, &deta);
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            assert!(det > 0.0, "degenerate or clockwise element");
            for a in 0..4 {
                for b in 0..4 {
                    nn[a][b] += det * n[a] * n[b];
                }
            }
        }
    }
    nn
}

/// Mass of one element (consistent, or lumped per [`ShellOptions::lumped_mass`]).
///
/// # Panics
/// If the element is degenerate or clockwise.
pub fn mass(xy: &[[f64; 2]; 4], sec: &Section, opt: &ShellOptions) -> ElemMat {
    let blk = inertia_block(sec, opt);
    let mut nn = shape_products(xy);
    if opt.lumped_mass {
        for a in 0..4 {
            let s: f64 = nn[a].iter().sum();
            nn[a] = [0.0; 4];
            nn[a][a] = s;
        }
    }
    let mut m = [[0.0; 24]; 24];
    for a in 0..4 {
        for b in 0..4 {
            for i in 0..6 {
                for j in 0..6 {
                    m[6 * a + i][6 * b + j] = nn[a][b] * blk[i][j];
                }
            }
        }
    }
    m
}
