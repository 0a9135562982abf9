//! issue #21 (priority B): the table on its oil film and hydrostatic bearings — the film's
//! normal stiffness and Couette shear damping (viscosity × area ÷ thickness), bearing springs
//! in y and z, read from `[table]`, and what they do to the rigid-body modes.

mod common;

use common::{assert_close, close};
use slipsim::fe::assemble::{assemble, translational};
use slipsim::fe::eigen::{EigenOptions, lowest_modes};
use slipsim::fe::mesh::Mesh;
use slipsim::fe::support::{ISO_VG32_VISCOSITY, apply};
use slipsim::model::table::{Table, load_table_str};
use slipsim::units::INCH;

const KIMBALL: &str = include_str!("../examples/kimball-table.toml");

/// Film stiffness per area used in these tests, N/m³ (the thesis gives no number).
const K_FILM: f64 = 2.0e10;
/// Film thickness, m.
const H_FILM: f64 = 0.001 * INCH;
/// Bearing stiffness, N/m.
const K_BEARING: f64 = 5.0e8;

fn supported(film: bool, bearings: bool) -> Table {
    let mut text = KIMBALL.to_string();
    if bearings {
        text = text.replace(
            "points = [",
            r#"bearings = [{ name = "b1", x = "6 in", y = "24 in", ky = "5e8 N/m", kz = "5e8 N/m", cy = "100 kg/s" },
            { name = "b2", x = "24 in", y = "24 in", ky = "5e8 N/m", kz = "5e8 N/m" },
            { name = "b3", x = "42.75 in", y = "24.75 in", ky = "5e8 N/m", kz = "5e8 N/m" }]
points = ["#,
        );
    }
    if film {
        text.push_str("\n[table.oil_film]\nstiffness = \"2e10 N/m^3\"\nthickness = \"0.001 in\"\n");
    }
    load_table_str(&text, "supported.toml")
        .unwrap()
        .table
        .unwrap()
}

fn assembled(t: &Table) -> (Mesh, slipsim::fe::assemble::Assembled) {
    let mesh = Mesh::generate(&t.geometry).unwrap();
    let mut a = assemble(&t.geometry, &mesh, &[], &t.shell);
    apply(&mut a, &mesh, &t.supports).unwrap();
    (mesh, a)
}

#[test]
fn film_and_bearing_resultants_are_the_inputs() {
    let t = supported(true, true);
    let f = t.supports.oil_film.unwrap();
    assert_close(
        "default viscosity",
        f.viscosity,
        ISO_VG32_VISCOSITY,
        0.0,
        1e-15,
    );
    let (_, a) = assembled(&t);
    let area = t.geometry.length * t.geometry.width;
    // Couette shear: a rigid in-plane translation meets μ A / h.
    let cx = translational(&a.c, &a.dofs, 0);
    assert_close(
        "shear damping x",
        cx,
        ISO_VG32_VISCOSITY * area / H_FILM,
        0.0,
        1e-12,
    );
    let cy = translational(&a.c, &a.dofs, 1);
    assert_close(
        "shear damping y + bearing",
        cy,
        ISO_VG32_VISCOSITY * area / H_FILM + 100.0,
        0.0,
        1e-12,
    );
    // Stiffness: nothing in x, the bearings in y, film + bearings in z.
    let kx = translational(&a.k, &a.dofs, 0);
    let kmax = a.k.max_abs();
    assert!(
        kx.abs() <= 1e-9 * kmax,
        "x translation is free: rᵀKr = {kx:e}"
    );
    assert_close(
        "ky",
        translational(&a.k, &a.dofs, 1),
        3.0 * K_BEARING,
        1e-9 * kmax,
        1e-12,
    );
    assert_close(
        "kz",
        translational(&a.k, &a.dofs, 2),
        K_FILM * area + 3.0 * K_BEARING,
        1e-9 * kmax,
        1e-12,
    );
}

/// On a uniform film the rigid bounce is an exact mode: K_f r = k_f ∫NN r and M r = ρA ∫NN r
/// on w, so λ = k_f / ρA. The in-plane rigid modes (x, y, rotation about z) stay at zero.
#[test]
fn on_the_film_alone_the_bounce_is_k_over_rho_a() {
    let t = supported(true, false);
    let (_, a) = assembled(&t);
    // The in-plane modes of the plate (≈ 1.4–1.9 kHz) lie below the bounce (≈ 2 kHz).
    let modes = lowest_modes(
        &a.k,
        &a.m,
        &EigenOptions {
            count: 30,
            ..EigenOptions::default()
        },
    )
    .unwrap();
    let scale = modes.lambda[29];
    let zero = modes
        .lambda
        .iter()
        .filter(|l| l.abs() <= 1e-9 * scale)
        .count();
    assert_eq!(zero, 3, "in-plane rigid modes: {:?}", modes.lambda);
    let want = K_FILM / t.geometry.section().rho_a;
    assert!(
        modes.lambda.iter().any(|&l| close(l, want, 0.0, 1e-9)),
        "bounce λ = k/ρA = {want} not among {:?}",
        modes.lambda
    );
}

/// On film and bearings only the x translation the shaker drives is left free, and it is a
/// pure x motion.
#[test]
fn on_film_and_bearings_one_rigid_mode_remains_along_x() {
    let t = supported(true, true);
    let (_, a) = assembled(&t);
    let modes = lowest_modes(
        &a.k,
        &a.m,
        &EigenOptions {
            count: 4,
            ..EigenOptions::default()
        },
    )
    .unwrap();
    let scale = modes.lambda[3];
    let zero: Vec<usize> = (0..4)
        .filter(|&i| modes.lambda[i].abs() <= 1e-9 * scale)
        .collect();
    assert_eq!(zero, vec![0], "λ = {:?}", modes.lambda);
    let phi = modes.vectors.col_as_slice(0);
    let mut mphi = vec![0.0; a.dofs.len()];
    a.m.mul_vec(phi, &mut mphi);
    let x_share: f64 = (0..a.dofs.len())
        .filter(|&d| a.dofs.global[d].1 == 0)
        .map(|d| phi[d] * mphi[d])
        .sum();
    assert_close("x share of the rigid mode", x_share, 1.0, 1e-9, 0.0);
}

#[test]
fn bad_supports_are_rejected_by_name() {
    let base = KIMBALL.replace(
        "points = [",
        "bearings = [{ name = \"b1\", x = \"BX\", y = \"24 in\", ky = \"5e8 N/m\", kz = \"KZ\" }]\npoints = [",
    ) + "\n[table.oil_film]\nstiffness = \"KF\"\nthickness = \"0.001 in\"\n";
    for (case, bx, kz, kf, says) in [
        (
            "bearing outside",
            "50 in",
            "5e8 N/m",
            "2e10 N/m^3",
            "x of bearing `b1`",
        ),
        (
            "negative bearing",
            "6 in",
            "-5e8 N/m",
            "2e10 N/m^3",
            "kz of bearing `b1`",
        ),
        (
            "zero film",
            "6 in",
            "5e8 N/m",
            "0 N/m^3",
            "oil film stiffness",
        ),
        (
            "film in the wrong unit",
            "6 in",
            "5e8 N/m",
            "2e10 N/m",
            "oil film stiffness",
        ),
    ] {
        let text = base.replace("BX", bx).replace("KZ", kz).replace("KF", kf);
        let err = load_table_str(&text, "bad").expect_err(case);
        assert!(
            format!("{err}").contains(says),
            "{case}: `{err}` lacks `{says}`"
        );
    }
}
