//! The exact skips of the scene analysis (`slurry_scene::analysis`), as the particle solver obeys
//! them: skipping the torque integration of a frictionless slurry and the pair search of a
//! lone particle changes no bit of the trajectory; and the DLVO decision (an
//! approximation) switches at the stated threshold.

use dem_program::process::build;
use slurry_scene::analysis::dlvo as dlvo_decision;
use slurry_scene::config::{Arrangement, Config};

/// Positions, velocities and angular velocities after `steps` steps of a `dem run` scene,
/// and whether the solver integrated rotation and searched pairs.
fn trajectory(c: &Config, steps: usize) -> (Vec<u64>, bool, bool) {
    let u = c.shear.rate * c.domain.size[1];
    let dt = slurry_scene::plan::Plan::new(c).unwrap().dt_particle;
    let mut s = build(c, [-0.5 * u, 0.5 * u], dt, true).unwrap();
    s.advance(steps);
    let p = s.particles();
    let bits = p
        .position
        .iter()
        .chain(&p.velocity)
        .chain(&p.angular_velocity)
        .flatten()
        .map(|x| x.to_bits())
        .collect();
    (bits, s.params().rotation, s.params().contact_search)
}

#[test]
fn frictionless_slurry_without_torque_integration_is_bitwise_the_same() {
    let mut c = Config::default();
    c.particles.volume_fraction = Some(0.3);
    c.contact.friction = 0.0;
    let (skipped, rot_skipped, _) = trajectory(&c, 4000);
    c.analysis.skip_unneeded = false;
    let (full, rot_full, _) = trajectory(&c, 4000);
    assert!(!rot_skipped && rot_full, "the skip did not switch");
    assert_eq!(skipped, full);
}

#[test]
fn friction_keeps_the_torque_integration() {
    let c = Config::default();
    let (_, rotation, search) = trajectory(&c, 1);
    assert!(rotation && search);
}

#[test]
fn lone_particle_without_pair_search_is_bitwise_the_same() {
    let mut c = Config::default();
    c.particles.volume_fraction = None;
    c.particles.arrangement = Arrangement::List;
    c.particles.positions = vec![[1e-6, 0.3e-6, 2e-6]];
    c.particles.velocities = vec![[0.1, -0.5, 0.2]];
    c.particles.angular_velocities = vec![[1e5, 0.0, -2e5]];
    // It hits the wall at y = 0 and bounces (wall contact, DLVO with the wall).
    let (skipped, _, search_skipped) = trajectory(&c, 20_000);
    c.analysis.skip_unneeded = false;
    let (full, _, search_full) = trajectory(&c, 20_000);
    assert!(!search_skipped && search_full, "the skip did not switch");
    assert_eq!(skipped, full);
}

#[test]
fn dlvo_is_skipped_exactly_below_the_threshold() {
    // At zeta = 5 mV the double layer is weak and the default Hamaker constant small: the
    // force at the clamp gap is ~1.6e-4 of the shear drag at 1e5 1/s.
    let mut c = Config::default();
    c.dlvo.zeta_potential = -0.005;
    let d = dlvo_decision(&c, false);
    assert!(d.skipped && d.approximation, "{d:?}");
    // The ratio scales as 1 / shear rate: 10x slower shear brings it above 1e-3.
    c.shear.rate = 1e4;
    assert!(!dlvo_decision(&c, false).skipped);
    // The Table 1 default (zeta = -0.1 V) is far from negligible.
    let c = Config::default();
    let d = dlvo_decision(&c, false);
    assert!(!d.skipped, "{d:?}");
    let mut c = Config::default();
    c.dlvo.zeta_potential = -0.005;
    c.analysis.skip_unneeded = false;
    assert!(!dlvo_decision(&c, false).skipped);
    // Particles alone without the drag closure: no force to compare with, DLVO kept; with
    // the closure the shear drag is the yardstick again.
    let mut c = Config::default();
    c.dlvo.zeta_potential = -0.005;
    assert!(!dlvo_decision(&c, true).skipped);
    c.particles.drag_closure = slurry_scene::config::DragClosure::Stokes;
    assert!(dlvo_decision(&c, true).skipped);
}
