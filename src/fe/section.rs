//! The layered section: from a stack of isotropic layers to the shell's stress resultants.
//!
//! Each layer i (bottom first, stacked upward from z = 0) has thickness tᵢ, modulus Eᵢ, Poisson's
//! ratio νᵢ and density ρᵢ; its plane-stress matrix is Qᵢ·[[1, ν, 0], [ν, 1, 0], [0, 0, (1−ν)/2]]
//! with Qᵢ = Eᵢ/(1 − νᵢ²). The reference plane is the neutral plane
//! z₀ = Σ Qᵢ tᵢ z̄ᵢ / Σ Qᵢ tᵢ (z̄ᵢ the mid-height of layer i). About it
//!
//! - membrane  A = Σ Cᵢ (z_top − z_bot),
//! - coupling  B = Σ Cᵢ ((z_top − z₀)² − (z_bot − z₀)²)/2,
//! - bending   D = Σ Cᵢ ((z_top − z₀)³ − (z_bot − z₀)³)/3,
//!
//! with N = A ε + B κ and M = B ε + D κ. The neutral plane makes the diagonal of B vanish; when
//! the layers' Poisson ratios differ the ν terms of B do not, and they are kept. Transverse
//! shear: Qs = k Σ Gᵢ tᵢ with Gᵢ = Eᵢ/(2(1 + νᵢ)) and the shear correction factor k = 5/6.
//! Inertia per unit area: ρA = Σ ρᵢ tᵢ, first moment S = Σ ρᵢ ((z_top − z₀)² − (z_bot − z₀)²)/2
//! (it couples u with θy and v with θx), rotary inertia I = Σ ρᵢ ((z_top − z₀)³ − (z_bot − z₀)³)/3.

/// One isotropic layer of the stack. SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    /// Thickness, m.
    pub thickness: f64,
    /// Young's modulus, Pa.
    pub youngs: f64,
    /// Poisson's ratio.
    pub nu: f64,
    /// Density, kg/m³.
    pub density: f64,
}

/// Stress resultants and inertia of a layered section about its neutral plane. SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Membrane stiffness A, N/m (3×3, order xx, yy, xy with engineering shear strain).
    pub a: [[f64; 3]; 3],
    /// Membrane–bending coupling B, N.
    pub b: [[f64; 3]; 3],
    /// Bending stiffness D, N·m.
    pub d: [[f64; 3]; 3],
    /// Transverse shear stiffness k Σ Gᵢ tᵢ, N/m (k = [`SHEAR_FACTOR`]).
    pub shear: f64,
    /// Mass per unit area, kg/m².
    pub rho_a: f64,
    /// First moment of mass about the neutral plane, kg/m.
    pub s: f64,
    /// Rotary inertia per unit area about the neutral plane, kg.
    pub rot: f64,
    /// Total thickness, m.
    pub thickness: f64,
    /// Height of the neutral plane above the bottom face, m.
    pub z0: f64,
}

/// Shear correction factor of the Mindlin–Reissner section (5/6, Reissner's value).
pub const SHEAR_FACTOR: f64 = 5.0 / 6.0;

fn plane_stress(e: f64, nu: f64) -> [[f64; 3]; 3] {
    let q = e / (1.0 - nu * nu);
    [
        [q, q * nu, 0.0],
        [q * nu, q, 0.0],
        [0.0, 0.0, q * (1.0 - nu) / 2.0],
    ]
}

impl Section {
    /// Build the section of a stack (bottom layer first). The caller validates the layers
    /// (positive thickness, modulus and density, −1 < ν < 0.5).
    ///
    /// # Panics
    /// If `layers` is empty.
    pub fn from_layers(layers: &[Layer]) -> Section {
        assert!(!layers.is_empty(), "a section needs at least one layer");
        let mut z = 0.0;
        let (mut qt, mut qtz) = (0.0, 0.0);
        for l in layers {
            let q = l.youngs / (1.0 - l.nu * l.nu);
            qt += q * l.thickness;
            qtz += q * l.thickness * (z + l.thickness / 2.0);
            z += l.thickness;
        }
        let thickness = z;
        let z0 = qtz / qt;
        let mut s = Section {
            a: [[0.0; 3]; 3],
            b: [[0.0; 3]; 3],
            d: [[0.0; 3]; 3],
            shear: 0.0,
            rho_a: 0.0,
            s: 0.0,
            rot: 0.0,
            thickness,
            z0,
        };
        let mut zb = -z0;
        for l in layers {
            let zt = zb + l.thickness;
            let c = plane_stress(l.youngs, l.nu);
            let (f1, f2, f3) = (
                zt - zb,
                (zt * zt - zb * zb) / 2.0,
                (zt.powi(3) - zb.powi(3)) / 3.0,
            );
            for i in 0..3 {
                for j in 0..3 {
                    s.a[i][j] += c[i][j] * f1;
                    s.b[i][j] += c[i][j] * f2;
                    s.d[i][j] += c[i][j] * f3;
                }
            }
            s.shear += SHEAR_FACTOR * l.youngs / (2.0 * (1.0 + l.nu)) * l.thickness;
            s.rho_a += l.density * f1;
            s.s += l.density * f2;
            s.rot += l.density * f3;
            zb = zt;
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_layer_is_the_classical_plate() {
        let (e, nu, t, rho) = (70e9, 0.3, 0.01, 2700.0);
        let s = Section::from_layers(&[Layer {
            thickness: t,
            youngs: e,
            nu,
            density: rho,
        }]);
        let d = e * t.powi(3) / (12.0 * (1.0 - nu * nu));
        assert!((s.d[0][0] - d).abs() < 1e-12 * d);
        assert!((s.z0 - t / 2.0).abs() < 1e-15);
        assert!(s.b.iter().flatten().all(|v| v.abs() < 1e-9 * d / t));
        assert!((s.rot - rho * t.powi(3) / 12.0).abs() < 1e-12 * s.rot);
        assert!(s.s.abs() < 1e-12 * rho * t * t);
    }

    #[test]
    fn two_layers_neutral_plane_kills_the_diagonal_coupling() {
        let s = Section::from_layers(&[
            Layer {
                thickness: 0.0508,
                youngs: 4.48e10,
                nu: 0.35,
                density: 1800.0,
            },
            Layer {
                thickness: 0.015875,
                youngs: 1.72e10,
                nu: 0.27,
                density: 1940.0,
            },
        ]);
        let scale = s.a[0][0] * s.thickness;
        assert!(s.b[0][0].abs() < 1e-12 * scale && s.b[1][1].abs() < 1e-12 * scale);
        assert!(
            s.b[0][1].abs() > 1e-6 * scale,
            "different ν leave a coupling"
        );
    }
}
