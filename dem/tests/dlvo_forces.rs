//! DLVO forces as the solver applies them (pairs with unequal radii, walls, clamp, cutoff)
//! against the closed forms of paper eqs. (1), (2) and the reference file.

#![allow(clippy::needless_range_loop)] // component loops mirror the formulas

use dem::dlvo::reduced_radius;
use dem::{DemParams, DemSolver, DlvoParams, Particles};
use std::f64::consts::PI;

/// Literal closed form for two spheres of radii r1, r2 (Derjaguin) at gap h with the clamp.
fn closed_form(p: &DlvoParams, r1: f64, r2: f64, h: f64) -> f64 {
    let kt = 1.380649e-23 * p.temperature;
    let e = 1.602176634e-19;
    let n = 1000.0 * 6.02214076e23 * p.ionic_strength;
    let kappa = (2.0 * n * e * e / (8.8541878128e-12 * p.relative_permittivity * kt)).sqrt();
    let g = (e * p.zeta_potential / (4.0 * kt)).tanh();
    let h = h.max(p.min_gap);
    let rr = r1 * r2 / (r1 + r2);
    -p.hamaker * rr / (6.0 * h * h) + 128.0 * PI * kt * rr * n * g * g * (-kappa * h).exp() / kappa
}

fn scene(p: DlvoParams, r: [f64; 2], gap: f64) -> DemSolver {
    let mut parts = Particles::default();
    let c = 2.5e-6;
    parts.push(r[0], 2500.0, [c - 0.5 * (r[0] + r[1] + gap), c, c]);
    parts.push(r[1], 2500.0, [c + 0.5 * (r[0] + r[1] + gap), c, c]);
    let params = DemParams {
        domain: [5e-6, 5e-6, 5e-6],
        y_walls: false,
        dlvo: Some(p),
        ..DemParams::default()
    };
    DemSolver::new(params, parts).unwrap()
}

/// Pair force on particle 1 (along +x) at gaps below, at and above the 15 nm clamp, in overlap,
/// and beyond the cutoff; default EG parameters and water/agglomerating ones; equal and unequal
/// radii (0.27 and 0.5 um). Tolerance 1e-9 relative: same formula, but the gap is recovered
/// from positions (~1e-16 m roundoff on gaps of 1e-8 m, amplified by kappa h and 2/h).
#[test]
fn pair_forces_against_closed_form() {
    let water = DlvoParams {
        hamaker: 1.42e-20,
        zeta_potential: -0.01,
        relative_permittivity: 78.4,
        ..DlvoParams::default()
    };
    for p in [DlvoParams::default(), water] {
        for r in [[0.27e-6, 0.27e-6], [0.27e-6, 0.5e-6]] {
            let cutoff = dem::Dlvo::new(&p).cutoff_gap;
            for gap in [
                -1e-10,
                5e-9,
                15e-9,
                20e-9,
                30e-9,
                45e-9,
                0.9 * cutoff,
                1.1 * cutoff,
            ] {
                let s = scene(p, r, gap);
                let f = s.forces()[1][0];
                let want = if gap < cutoff {
                    closed_form(&p, r[0], r[1], gap)
                } else {
                    0.0
                };
                // In overlap the contact spring adds kn * overlap.
                let want = want + if gap < 0.0 { 2000.0 * -gap } else { 0.0 };
                assert!(
                    (f - want).abs() <= 1e-9 * want.abs().max(1e-30) + 1e-25,
                    "gap {gap:e}, r {r:?}: {f:e} vs {want:e}"
                );
                assert_eq!(s.forces()[0][0], -f, "Newton's third law");
                assert!(s.forces()[1][1].abs() < 1e-30 && s.torques()[1] == [0.0; 3]);
            }
        }
    }
}

/// A screened double layer (pH 1.1: 0.079 mol/L, Debye length 1.1 nm; at most 1e-4 of the
/// attraction from the clamp gap on) is left out: the solver's pair force is then the van der
/// Waals closed form (1e-9 relative), within the cutoff tolerance (1e-3) of the full one;
/// with the skip off it is the full closed form. An unscreened one (1 mM) is kept.
#[test]
fn negligible_double_layer_is_left_out() {
    let acid = DlvoParams {
        hamaker: 1.42e-20,
        zeta_potential: -0.01,
        ionic_strength: 0.079,
        relative_permittivity: 78.4,
        ..DlvoParams::default()
    };
    let m = dem::Dlvo::new(&acid);
    let share = m.double_layer_share();
    assert!(
        !m.double_layer && share > 1e-5 && share < 1e-3,
        "share {share:e}"
    );
    let full = DlvoParams {
        skip_negligible_double_layer: false,
        ..acid
    };
    assert!(dem::Dlvo::new(&full).double_layer);
    let unscreened = DlvoParams {
        ionic_strength: 1e-3,
        ..acid
    };
    assert!(dem::Dlvo::new(&unscreened).double_layer);
    let r = [0.27e-6, 0.5e-6];
    for gap in [5e-9, 15e-9, 30e-9, 100e-9] {
        let vdw_only = DlvoParams {
            zeta_potential: 0.0,
            ..acid
        };
        let want = closed_form(&vdw_only, r[0], r[1], gap);
        let f = scene(acid, r, gap).forces()[1][0];
        assert!(
            (f / want - 1.0).abs() < 1e-9,
            "gap {gap:e}: {f:e} vs {want:e}"
        );
        let exact = closed_form(&acid, r[0], r[1], gap);
        assert!((f - exact).abs() < 1e-3 * want.abs(), "gap {gap:e}");
        let f_full = scene(full, r, gap).forces()[1][0];
        assert!(
            (f_full / exact - 1.0).abs() < 1e-9,
            "gap {gap:e}: {f_full:e} vs {exact:e}"
        );
    }
}

/// The paper's 64 pi equal-sphere form for the EDL term at 20 nm, literally.
#[test]
fn paper_eq2_equal_spheres() {
    let p = DlvoParams {
        hamaker: 0.0,
        ..DlvoParams::default()
    };
    let r = 0.27e-6;
    let s = scene(p, [r, r], 20e-9);
    let m = s.dlvo().unwrap();
    let want =
        64.0 * PI * m.kt * r * m.n_inf * m.gamma * m.gamma * (-m.kappa * 20e-9).exp() / m.kappa;
    assert!((s.forces()[1][0] / want - 1.0).abs() < 1e-9);
    assert!((reduced_radius(r, r) - r / 2.0).abs() < 1e-22);
}

/// Sphere-plate forms at the walls: F = -A r/(6 h^2) + 128 pi kT r n gamma^2 exp(-kappa h)/kappa
/// (R = r), pushing the particle away from the wall when repulsive; equal and opposite force
/// on the wall. Tolerance 1e-9 relative.
#[test]
fn wall_forces_sphere_plate() {
    let p = DlvoParams::default();
    let r = 0.27e-6;
    for gap in [5e-9, 15e-9, 25e-9, 40e-9] {
        let mut parts = Particles::default();
        parts.push(r, 2500.0, [2.5e-6, r + gap, 2.5e-6]);
        let params = DemParams {
            dlvo: Some(p),
            ..DemParams::default()
        };
        let s = DemSolver::new(params, parts).unwrap();
        // Plate = sphere of infinite radius: reduced radius r.
        let want = closed_form(&p, r, 1e300, gap);
        let f = s.forces()[0][1];
        assert!(
            (f / want - 1.0).abs() < 1e-9,
            "gap {gap:e}: {f:e} vs {want:e}"
        );
        let d = s.diagnostics();
        assert!((d.wall_force[0][1] + f).abs() < 1e-9 * f.abs());
        assert_eq!(d.wall_force[1], [0.0; 3]);
    }
}
