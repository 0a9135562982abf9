//! Plane-stress plate elements (thesis §2.2.3) and the x-only reduction of §5.2.2.
//!
//! Degrees of freedom are ordered per corner, x then y: `[u1x, u1y, u2x, u2y, …]`. The rectangle
//! is the bilinear element of Eq. 2.69 with its corners in the thesis order of Fig. 2-5 (1 at
//! (0,0), 3 at (0,b), 5 at (a,b), 7 at (a,0), i.e. counter-clockwise starting at the lower left
//! and going up first); the triangle is the constant-strain element of Eqs 2.54–2.55. Both are
//! given as `E t / (1 − ν²)` times a geometric matrix that depends on ν. A layered plate follows
//! Eq. 5.4 exactly as the thesis applies it: the constants `E_i t_i / (1 − ν_i²)` of the layers are
//! summed, and the geometric matrix uses the Poisson's ratio of the first (base) layer (the thesis
//! takes α = 1 − ν = 0.65 of the magnesium for the magnesium + G-10 stack). Using each layer's own
//! ν instead would change the small "shear" spring k_82 by 2.3 %.
//!
//! The x-only reduction sets all y displacements to zero and keeps the x–x block; the thesis's
//! "springs" are the negatives of that block's off-diagonal entries (THESIS-NOTES.md).

/// One layer of a plate: thickness t (m), Young's modulus E (Pa), Poisson's ratio ν.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    /// Thickness, m.
    pub thickness: f64,
    /// Young's modulus, Pa.
    pub youngs: f64,
    /// Poisson's ratio.
    pub poisson: f64,
}

/// The full 8×8 plane-stress stiffness of a rectangle a × b (Eq. 2.69), summed over layers.
/// Corner order: (0,0), (0,b), (a,b), (a,0).
pub fn rectangle_stiffness(a: f64, b: f64, layers: &[Layer]) -> [[f64; 8]; 8] {
    let (c, nu) = stack_constant(layers);
    let m = rectangle_matrix(b / a, nu);
    m.map(|row| row.map(|v| c / 12.0 * v))
}

/// Eq. 5.4: Σ E_i t_i / (1 − ν_i²), and the base layer's ν.
fn stack_constant(layers: &[Layer]) -> (f64, f64) {
    let c = layers
        .iter()
        .map(|l| l.youngs * l.thickness / (1.0 - l.poisson * l.poisson))
        .sum();
    (c, layers.first().map_or(0.0, |l| l.poisson))
}

/// The bracketed matrix of Eq. 2.69 for aspect ratio β = b/a and Poisson's ratio ν.
fn rectangle_matrix(beta: f64, nu: f64) -> [[f64; 8]; 8] {
    let al = 1.0 - nu; // Eq. 2.70
    let ga = 1.5 * (1.0 + nu); // (3/2)γ, Eq. 2.71
    let ka = 1.5 * (1.0 - 3.0 * nu); // (3/2)κ, Eq. 2.72
    let b = beta;
    // Diagonal-block values, x–x and y–y.
    let xa = 4.0 * b + 2.0 * al / b; // self
    let xb = 2.0 * b - 2.0 * al / b; // 1–3 (along y)
    let xc = -2.0 * b - al / b; // 1–5 (diagonal)
    let xd = -4.0 * b + al / b; // 1–7 (along x)
    let ya = 4.0 / b + 2.0 * al * b;
    let yb = -4.0 / b + al * b; // 2–4
    let yc = -2.0 / b - al * b; // 2–6
    let yd = 2.0 / b - 2.0 * al * b; // 2–8
    [
        [xa, ga, xb, ka, xc, -ga, xd, -ka],
        [ga, ya, -ka, yb, -ga, yc, ka, yd],
        [xb, -ka, xa, -ga, xd, ka, xc, ga],
        [ka, yb, -ga, ya, -ka, yd, ga, yc],
        [xc, -ga, xd, -ka, xa, ga, xb, ka],
        [-ga, yc, ka, yd, ga, ya, -ka, yb],
        [xd, ka, xc, ga, xb, -ka, xa, -ga],
        [-ka, yd, ga, yc, ka, yb, -ga, ya],
    ]
}

/// The full 6×6 plane-stress stiffness of a constant-strain triangle (Eqs 2.53–2.55), summed
/// over layers. `p` are the corner coordinates (m), in either winding.
pub fn triangle_stiffness(p: [[f64; 2]; 3], layers: &[Layer]) -> [[f64; 6]; 6] {
    let [x1, y1] = p[0];
    let [x2, y2] = p[1];
    let [x3, y3] = p[2];
    let (x21, x31, x32) = (x2 - x1, x3 - x1, x3 - x2);
    let (y21, y31, y32) = (y2 - y1, y3 - y1, y3 - y2);
    let area = 0.5 * (x32 * y21 - x21 * y32).abs(); // Eq. 2.46
    // Rows of b (Eq. 2.51) without the 1/2A factor.
    let bx = [y32, 0.0, -y31, 0.0, y21, 0.0];
    let by = [0.0, -x32, 0.0, x31, 0.0, -x21];
    let bs = [-x32, y32, x31, -y31, -x21, y21];
    // k = t A bᵀ D b with b = b̃ / 2A and D = E/(1−ν²) [[1, ν, 0], [ν, 1, 0], [0, 0, (1−ν)/2]].
    let (c, nu) = stack_constant(layers);
    let s = c / (4.0 * area);
    let mut k = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..6 {
            let v = bx[i] * bx[j]
                + by[i] * by[j]
                + nu * (bx[i] * by[j] + by[i] * bx[j])
                + 0.5 * (1.0 - nu) * bs[i] * bs[j];
            k[i][j] = s * v;
        }
    }
    k
}

/// Area of a triangle (m²).
pub fn triangle_area(p: [[f64; 2]; 3]) -> f64 {
    let [x1, y1] = p[0];
    let [x2, y2] = p[1];
    let [x3, y3] = p[2];
    0.5 * ((x3 - x2) * (y2 - y1) - (x2 - x1) * (y3 - y2)).abs()
}

/// The x-only reduction: the x–x block (every second row and column starting at 0), or the
/// y–y block when `along_y`. Returns an `n × n` matrix for `n` corners.
pub fn x_only<const N: usize>(k: &[[f64; N]; N], along_y: bool) -> Vec<Vec<f64>> {
    let off = usize::from(along_y);
    let n = N / 2;
    (0..n)
        .map(|i| (0..n).map(|j| k[2 * i + off][2 * j + off]).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::units::{INCH, LBF, PSI};

    const MG: Layer = Layer {
        thickness: 2.0 * INCH,
        youngs: 6.5e6 * PSI,
        poisson: 0.35,
    };

    fn max_abs<const N: usize>(k: &[[f64; N]; N]) -> f64 {
        k.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// Null-space dimension by Gaussian elimination with a tolerance scaled by max|k|.
    fn nullity<const N: usize>(k: &[[f64; N]; N]) -> usize {
        let mut a = *k;
        let tol = 1e-10 * max_abs(k);
        let mut rank = 0;
        for col in 0..N {
            let piv = (rank..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()));
            let Some(p) = piv else { break };
            if a[p][col].abs() <= tol {
                continue;
            }
            a.swap(rank, p);
            for r in 0..N {
                if r != rank {
                    let f = a[r][col] / a[rank][col];
                    for c in 0..N {
                        a[r][c] -= f * a[rank][c];
                    }
                }
            }
            rank += 1;
        }
        N - rank
    }

    fn rect_coords(a: f64, b: f64) -> [[f64; 2]; 4] {
        [[0.0, 0.0], [0.0, b], [a, b], [a, 0.0]]
    }

    /// Slow twin: the bilinear rectangle by 2×2 Gauss quadrature of Bᵀ D B (exact here).
    fn rectangle_by_quadrature(a: f64, b: f64, l: Layer) -> [[f64; 8]; 8] {
        let nu = l.poisson;
        let d = l.youngs / (1.0 - nu * nu);
        let g = 1.0 / 3f64.sqrt();
        let mut k = [[0.0; 8]; 8];
        for &xi in &[0.5 - 0.5 * g, 0.5 + 0.5 * g] {
            for &eta in &[0.5 - 0.5 * g, 0.5 + 0.5 * g] {
                // Shape functions of Eq. 2.60 (corners 1, 3, 5, 7) and their derivatives.
                let dndx = [-(1.0 - eta) / a, -eta / a, eta / a, (1.0 - eta) / a];
                let dndy = [-(1.0 - xi) / b, (1.0 - xi) / b, xi / b, -xi / b];
                let mut bm = [[0.0; 8]; 3];
                for c in 0..4 {
                    bm[0][2 * c] = dndx[c];
                    bm[1][2 * c + 1] = dndy[c];
                    bm[2][2 * c] = dndy[c];
                    bm[2][2 * c + 1] = dndx[c];
                }
                let dm = [
                    [d, nu * d, 0.0],
                    [nu * d, d, 0.0],
                    [0.0, 0.0, 0.5 * (1.0 - nu) * d],
                ];
                let w = 0.25 * a * b * l.thickness;
                for i in 0..8 {
                    for j in 0..8 {
                        let mut s = 0.0;
                        for p in 0..3 {
                            for q in 0..3 {
                                s += bm[p][i] * dm[p][q] * bm[q][j];
                            }
                        }
                        k[i][j] += w * s;
                    }
                }
            }
        }
        k
    }

    #[test]
    fn rectangle_equals_its_quadrature_twin_symmetric_with_rigid_null_space() {
        for (a, b) in [(0.6096, 0.6096), (0.3, 0.7), (1.1, 0.2)] {
            let k = rectangle_stiffness(a, b, &[MG]);
            let q = rectangle_by_quadrature(a, b, MG);
            let tol = 1e-12 * max_abs(&k);
            for i in 0..8 {
                for j in 0..8 {
                    assert!((k[i][j] - k[j][i]).abs() <= tol, "symmetry ({i},{j})");
                    assert!(
                        (k[i][j] - q[i][j]).abs() <= tol,
                        "a={a} b={b} ({i},{j}): Eq 2.69 {} vs quadrature {}",
                        k[i][j],
                        q[i][j]
                    );
                }
            }
            assert_eq!(nullity(&k), 3, "rectangle a={a} b={b}");
        }
    }

    #[test]
    fn triangle_symmetric_with_rigid_null_space() {
        let p = [[0.0, 0.0], [0.37, 0.17], [0.58, 0.0]];
        let k = triangle_stiffness(p, &[MG]);
        let tol = 1e-12 * max_abs(&k);
        for i in 0..6 {
            for j in 0..6 {
                assert!((k[i][j] - k[j][i]).abs() <= tol);
            }
        }
        assert_eq!(nullity(&k), 3);
        // Rigid rotation u = (−y, x) gives no force.
        let rot: Vec<f64> = p.iter().flat_map(|c| [-c[1], c[0]]).collect();
        for row in &k {
            let f: f64 = row.iter().zip(&rot).map(|(a, b)| a * b).sum();
            assert!(f.abs() <= 1e-12 * max_abs(&k));
        }
    }

    /// Patch test: a displacement field of constant strain gives nodal forces that equal the
    /// consistent boundary tractions; for a single element that means f = k u equals t·A·bᵀσ,
    /// and for two triangles sharing an edge the forces at the shared corners cancel.
    #[test]
    fn constant_strain_patch_test() {
        let (exx, eyy, gxy) = (1e-4, -3e-5, 2e-5);
        let field = |x: f64, y: f64| [exx * x + 0.5 * gxy * y, eyy * y + 0.5 * gxy * x];
        // Square split into two triangles along the diagonal; the shared corners are 0 and 2.
        let sq = [[0.0, 0.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]];
        let tris = [[0usize, 1, 2], [0, 2, 3]];
        let mut f = [0.0f64; 8];
        let mut kmax = 0.0f64;
        for t in tris {
            let p = [sq[t[0]], sq[t[1]], sq[t[2]]];
            let k = triangle_stiffness(p, &[MG]);
            kmax = kmax.max(max_abs(&k));
            let u: Vec<f64> = p.iter().flat_map(|c| field(c[0], c[1])).collect();
            for (li, &gi) in t.iter().enumerate() {
                for d in 0..2 {
                    let fi: f64 = (0..6).map(|j| k[2 * li + d][j] * u[j]).sum();
                    f[2 * gi + d] += fi;
                }
            }
        }
        // Expected: boundary tractions σ·n integrated along the outer edges, lumped to corners.
        let nu = MG.poisson;
        let d = MG.youngs / (1.0 - nu * nu);
        let sxx = d * (exx + nu * eyy);
        let syy = d * (eyy + nu * exx);
        let sxy = d * 0.5 * (1.0 - nu) * gxy;
        let t = MG.thickness;
        let h = 0.5;
        // Each outer edge of length h carries traction σ·n; half goes to each end corner.
        let mut want = [0.0f64; 8];
        let edges = [
            (0usize, 1usize, [0.0, -1.0]),
            (1, 2, [1.0, 0.0]),
            (2, 3, [0.0, 1.0]),
            (3, 0, [-1.0, 0.0]),
        ];
        for (a, b, n) in edges {
            let tx = sxx * n[0] + sxy * n[1];
            let ty = sxy * n[0] + syy * n[1];
            for c in [a, b] {
                want[2 * c] += 0.5 * h * t * tx;
                want[2 * c + 1] += 0.5 * h * t * ty;
            }
        }
        let scale = kmax * 1e-4;
        for i in 0..8 {
            assert!(
                (f[i] - want[i]).abs() <= 1e-10 * scale,
                "dof {i}: k·u = {} vs tractions {}",
                f[i],
                want[i]
            );
        }
        // And the same for one rectangle.
        let k = rectangle_stiffness(h, h, &[MG]);
        let rc = rect_coords(h, h);
        let u: Vec<f64> = rc.iter().flat_map(|c| field(c[0], c[1])).collect();
        // rect corner order (0,0),(0,b),(a,b),(a,0) maps to square corners 0,3,2,1.
        let map = [0usize, 3, 2, 1];
        for (li, &gi) in map.iter().enumerate() {
            for dd in 0..2 {
                let fi: f64 = (0..8).map(|j| k[2 * li + dd][j] * u[j]).sum();
                assert!(
                    (fi - want[2 * gi + dd]).abs() <= 1e-10 * scale,
                    "rect corner {li}"
                );
            }
        }
    }

    /// Table 5.4, triangle A of the driver bar, from the constants the thesis gives:
    /// Et/(4A(1−ν²)) = 4.8345e4 lbf/in³ and Et/(8A(1+ν)) = 1.5712e4 lbf/in³ with A = 76.61 in².
    /// The figure with the coordinates is lost; the corner layout (table nodes 1 and 2 on the
    /// table edge 22.72 in apart, E 14.46 in from 1 along the edge and 6.76 in off it) is the one
    /// that Eqs 5.6–5.8 need to give the three entries, and its area (76.79 in²) agrees with the
    /// stated 76.61 in² within 0.3 %: that agreement is what this test checks independently, plus
    /// the element's x-only entries against the table within 0.5 %.
    #[test]
    fn driver_bar_triangle_a_matches_table_5_4() {
        let p_in = [[0.0, 0.0], [14.464, 6.760], [22.72, 0.0]]; // local 1 = node 1, 2 = E, 3 = node 2
        let area = triangle_area(p_in);
        assert!((area - 76.61).abs() / 76.61 < 3e-3, "area {area} in²");
        // Excitation is along the thesis triangle's y axis (the 2, 4, 6 dofs of Eqs 5.6–5.8).
        let p = p_in.map(|c| c.map(|v| v * INCH));
        let k = triangle_stiffness(p, &[MG]);
        let kx = x_only(&k, true);
        let n_per_m = LBF / INCH;
        let spring = |i: usize, j: usize| -kx[i][j];
        let table = [((1, 0), 1.5878e9), ((2, 0), -8.8521e8), ((2, 1), 2.7811e9)];
        for ((i, j), want) in table {
            let got = spring(i, j);
            assert!(
                (got - want).abs() / want.abs() < 5e-3,
                "k{}{}: {got:.5e} N/m vs Table 5.4 {want:.5e} N/m",
                2 * i + 2,
                2 * j + 2
            );
        }
        // The constants themselves, from E, t and the stated area.
        let a = 76.61;
        let cn = 6.5e6 * 2.0 / (4.0 * a * (1.0 - 0.35f64.powi(2)));
        let cs = 6.5e6 * 2.0 / (8.0 * a * 1.35);
        assert!((cn - 4.8345e4).abs() / 4.8345e4 < 1e-4, "{cn}");
        assert!((cs - 1.5712e4).abs() / 1.5712e4 < 1e-4, "{cs}");
        let _ = n_per_m;
    }

    /// Eq. 5.11: for the pin-joint triangle of Fig. 5-7 with y_ij ≈ 0 the stiffness ratio
    /// k42/k64 = x32 x31 / (x31 x21) = 6.33.
    #[test]
    fn pin_joint_triangle_ratio_eq_5_11() {
        let p = [[0.0, 0.0], [2.25 * INCH, 1.0 * INCH], [16.5 * INCH, 0.0]];
        let kx = x_only(&triangle_stiffness(p, &[MG]), true);
        let r = kx[1][0] / kx[2][1];
        assert!((r - 14.25 / 2.25).abs() / 6.333 < 1e-3, "ratio {r}");
    }

    /// The slip-table square of §5.2.2 with Eq. 5.4's layered constant: the x-only springs are
    /// 0.7 × C, 2.65 × C and 3.35 × C (Eqs 5.1–5.3 with α = 0.65, β = 1).
    #[test]
    fn slip_table_square_springs_eqs_5_1_to_5_3() {
        let g10 = Layer {
            thickness: 0.625 * INCH,
            youngs: 2.5e6 * PSI,
            poisson: 0.27,
        };
        let h = 24.0 * INCH;
        let k = rectangle_stiffness(h, h, &[MG, g10]);
        let kx = x_only(&k, false);
        let c_lbf_in = 6.5e6 * 2.0 / (12.0 * (1.0 - 0.35f64.powi(2)))
            + 2.5e6 * 0.625 / (12.0 * (1.0 - 0.27f64.powi(2)));
        assert!(
            (c_lbf_in - 1.3750e6).abs() / 1.375e6 < 1e-4,
            "Eq 5.5: {c_lbf_in}"
        );
        let c = c_lbf_in * LBF / INCH;
        let close = |v: f64, w: f64| (v - w).abs() <= 1e-12 * w.abs();
        // corners: 0 (0,0), 1 (0,b), 2 (a,b), 3 (a,0); x is the excitation direction.
        assert!(close(-kx[0][1], -0.7 * c)); // along y: k82 of Eq. 5.1
        assert!(close(-kx[0][2], 2.65 * c)); // diagonal: k84 of Eq. 5.2
        assert!(close(-kx[0][3], 3.35 * c)); // along x: k86 of Eq. 5.3
    }
}
