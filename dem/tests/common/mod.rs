//! Shared helpers of the dem integration tests.
#![allow(dead_code)]

use dem::{ContactParams, DemParams, DemSolver, Particles};

/// Silica sphere of the paper: 0.54 um diameter.
pub const R: f64 = 0.27e-6;
/// Silica density, kg/m^3 (Table 1).
pub const RHO: f64 = 2500.0;

/// Parameters for collision tests: periodic box (no walls unless asked), DLVO off, given contact law and dt.
pub fn collision_params(contact: ContactParams, dt: f64, y_walls: bool) -> DemParams {
    DemParams {
        domain: [4e-6, 4e-6, 4e-6],
        y_walls,
        dt,
        contact,
        dlvo: None,
        ..DemParams::default()
    }
}

/// Contact duration pi / (w sqrt(1 - beta^2)) of a linear contact with effective mass m_eff.
pub fn contact_duration(kn: f64, m_eff: f64, e: f64) -> f64 {
    let b = dem::contact::damping_ratio(e);
    std::f64::consts::PI / ((kn / m_eff).sqrt() * (1.0 - b * b).sqrt())
}

/// Steps until a contact has started and ended (max_overlap back to zero); returns the number of
/// steps with an active overlap. Panics if it does not finish within `max_steps`.
pub fn run_through_contact(s: &mut DemSolver, max_steps: usize) -> usize {
    let mut in_contact = 0;
    let mut started = false;
    for _ in 0..max_steps {
        s.step();
        let ov = s.diagnostics().max_overlap;
        if ov > 0.0 {
            started = true;
            in_contact += 1;
        } else if started {
            // A few more steps so nothing is pending, then done.
            return in_contact;
        }
    }
    panic!("contact did not finish within {max_steps} steps");
}

/// Mass of a silica sphere of radius R.
pub fn mass(r: f64) -> f64 {
    4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * RHO
}

/// Two-particle set.
pub fn pair(x0: [f64; 3], v0: [f64; 3], x1: [f64; 3], v1: [f64; 3]) -> Particles {
    let mut p = Particles::default();
    p.push_moving(R, RHO, x0, v0, [0.0; 3]);
    p.push_moving(R, RHO, x1, v1, [0.0; 3]);
    p
}

/// A random slurry of silica spheres of radius R at volume fraction `phi` in a walled box
/// `domain` (seed `seed`), each velocity component uniform in ±`speed` m/s (seed
/// `velocity_seed`).
pub fn random_slurry(
    domain: [f64; 3],
    phi: f64,
    seed: u64,
    velocity_seed: u64,
    speed: f64,
) -> Particles {
    use dem::arrangement::{Amount, Region, random};
    let mut p = random(
        &Region::new(domain, true),
        R,
        RHO,
        Amount::VolumeFraction(phi),
        seed,
    )
    .unwrap();
    let mut rng = dem::rng::Rng::new(velocity_seed);
    for v in p.velocity.iter_mut() {
        *v = [
            rng.uniform(-speed, speed),
            rng.uniform(-speed, speed),
            rng.uniform(-speed, speed),
        ];
    }
    p
}

/// Everything a solver's steps leave, as bits: positions, velocities, spins, forces,
/// torques, the wall impulses, and `extra` (say, the interparticle stress sums taken).
pub fn state_bits(s: &DemSolver, extra: &[f64]) -> Vec<u64> {
    let p = s.particles();
    p.position
        .iter()
        .chain(&p.velocity)
        .chain(&p.angular_velocity)
        .chain(s.forces())
        .chain(s.torques())
        .chain(&s.wall_impulse())
        .flatten()
        .chain(extra)
        .map(|x| x.to_bits())
        .collect()
}
