//! Diagnostics against exact values: coordination of a simple cubic lattice, kinetic energies,
//! overlaps, wall forces; and the stability check with its named bound.

#![allow(clippy::needless_range_loop)] // component loops mirror the formulas

use dem::arrangement::{Amount, Region, lattice};
use dem::{DemError, DemParams, DemSolver, Particles};

const R: f64 = 0.27e-6;

/// 8^3 simple cubic lattice in a periodic 5 um box with spacing 0.625 um: gap 85 nm. With a
/// coordination gap of 100 nm every particle has exactly 6 contacts (histogram all at z = 6);
/// with 15 nm (default) none. Exact integers.
#[test]
fn coordination_of_simple_cubic_lattice() {
    let region = Region::new([5e-6; 3], false);
    let p = lattice(&region, R, 2500.0, Amount::Count(512)).unwrap();
    for (gap, z) in [(100e-9, 6usize), (15e-9, 0)] {
        let params = DemParams {
            y_walls: false,
            coordination_gap: gap,
            ..DemParams::default()
        };
        let s = DemSolver::new(params, p.clone()).unwrap();
        let d = s.diagnostics();
        assert_eq!(d.contact_count, 512 * z / 2);
        assert_eq!(d.mean_coordination_number, z as f64);
        let mut hist = vec![0; z + 1];
        hist[z] = 512;
        assert_eq!(d.coordination_histogram, hist);
        assert_eq!(d.max_overlap, 0.0);
    }
}

/// Kinetic energies, max overlap and the wall force of a particle pressed into the wall:
/// closed forms (tolerance 1e-12 relative).
#[test]
fn energies_overlap_wall_force() {
    let mut p = Particles::default();
    let v = [0.3, -0.2, 0.1];
    let w = [1e5, 2e5, -3e5];
    p.push_moving(R, 2500.0, [2e-6, R - 1e-9, 2e-6], v, w);
    let params = DemParams {
        dlvo: None,
        ..DemParams::default()
    };
    let s = DemSolver::new(params, p).unwrap();
    let d = s.diagnostics();
    let m = s.particles().mass(0);
    let i = s.particles().inertia(0);
    let et = 0.5 * m * (0.09 + 0.04 + 0.01);
    let er = 0.5 * i * (1e10 + 4e10 + 9e10);
    assert!((d.kinetic_energy_translational / et - 1.0).abs() < 1e-12);
    assert!((d.kinetic_energy_rotational / er - 1.0).abs() < 1e-12);
    assert!((d.max_overlap - 1e-9).abs() < 1e-18);
    assert_eq!(d.wall_contact_count, 1);
    // Normal force on wall 0 points into the wall (-y): spring kn * 1e-9 (e_n = 1, no dashpot).
    assert!((d.wall_force[0][1] + 2000.0 * 1e-9).abs() < 1e-9 * 2e-6);
}

/// Stability: the contact period of 0.54 um silica pairs is 2 pi sqrt(m/2 / kn) = 1.43e-9 s
/// (notes/time-scales.md: 1.4e-9 s); the paper's dt = 1e-10 s is accepted; 3e-10 s is refused
/// with the normal contact spring named as the bound.
#[test]
fn stability_bound_named() {
    let region = Region::new([5e-6; 3], true);
    let p = lattice(&region, R, 2500.0, Amount::Count(27)).unwrap();
    let s = DemSolver::new(DemParams::default(), p.clone()).unwrap();
    let rep = s.stability();
    let m = p.mass(0);
    let tc = 2.0 * std::f64::consts::PI * (0.5 * m / 2000.0).sqrt();
    assert!((rep.contact_period / tc - 1.0).abs() < 1e-12);
    assert!((rep.contact_period - 1.43e-9).abs() < 0.01e-9);
    assert!(rep.dlvo_stiffness > 0.0 && rep.dlvo_stiffness < 1.0);
    assert!(rep.recommended_max_dt > 1e-10);
    println!("{rep:?}");
    let e = DemSolver::new(
        DemParams {
            dt: 3e-10,
            ..DemParams::default()
        },
        p,
    )
    .unwrap_err();
    assert!(matches!(e, DemError::UnsafeTimeStep { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("normal contact spring") && msg.contains("contact period"),
        "{msg}"
    );
}

/// With a very weak contact spring the DLVO stiffness becomes the bound, and is named.
#[test]
fn stability_dlvo_bound() {
    let mut p = Particles::default();
    p.push(R, 2500.0, [1e-6, 2e-6, 2e-6]);
    p.push(R, 2500.0, [2e-6, 2e-6, 2e-6]);
    let params = DemParams {
        contact: dem::ContactParams {
            normal_stiffness: 1e-4,
            tangential_stiffness: 0.0,
            ..Default::default()
        },
        dlvo: Some(dem::DlvoParams {
            hamaker: 1.42e-20,
            ..Default::default()
        }),
        dt: 1e-6,
        ..DemParams::default()
    };
    let e = DemSolver::new(params, p).unwrap_err().to_string();
    assert!(e.contains("DLVO stiffness"), "{e}");
}

/// Parameter errors name the field and the allowed range.
#[test]
fn invalid_parameter_message() {
    let e = DemSolver::new(
        DemParams {
            contact: dem::ContactParams {
                normal_restitution: 1.5,
                ..Default::default()
            },
            ..DemParams::default()
        },
        Particles::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("contact.normal_restitution") && e.contains("0 < e_n <= 1"),
        "{e}"
    );
}
