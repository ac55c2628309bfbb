//! The batched contact passes (AVX2 and AVX-512, `dem/src/contact_lanes.rs`) give the bits of
//! the plain one-contact-at-a-time passes, pairs and walls: blocks of 8 in water, pulled into contact by a strong
//! van der Waals attraction and stirred by random velocities between sheared walls, so that
//! contacts form, slide, stick and end and the pair list is rebuilt; with equal particles
//! (one pair's dashpots for all) and with unequal radii (each pair's own), with friction,
//! without it (the cap at zero) and with no tangential spring.

mod common;

use common::{R, RHO, collision_params, state_bits};
use dem::arrangement::{AggregateShape, Amount, Region, aggregates};
use dem::{ContactLevel, ContactParams, DemSolver, DlvoParams};

/// Everything the steps leave, as bits, the level the contact pass ran with, the list
/// builds, and the overlapping pairs and the particles touching a wall summed over the
/// steps.
fn run(level: ContactLevel, case: &Case) -> (Vec<u64>, ContactLevel, u64, [usize; 2]) {
    let domain = [3e-6, 3e-6, 3e-6];
    let region = Region::new(domain, true);
    let amount = Amount::VolumeFraction(0.15);
    let mut p = aggregates(&region, R, RHO, amount, AggregateShape::Block, 8, 11).unwrap();
    // Each block drifts at its own velocity (so that blocks meet, and the list is rebuilt),
    // towards its nearer wall (so that some land on it), each member a little apart from
    // it (so that contacts slide).
    let mut rng = dem::rng::Rng::new(12);
    let mut drift = [0.0; 3];
    for k in 0..p.len() {
        if k % 8 == 0 {
            drift = [(); 3].map(|_| rng.uniform(-0.2, 0.2));
            drift[1] = if p.position[k][1] < 0.5 * domain[1] {
                -0.5
            } else {
                0.5
            };
        }
        p.velocity[k] = drift.map(|d| d + rng.uniform(-0.01, 0.01));
    }
    if case.unequal {
        // Radii 85-100 % of the placed ones: no new overlaps.
        let mut rng = dem::rng::Rng::new(13);
        for r in p.radius.iter_mut() {
            *r *= rng.uniform(0.85, 1.0);
        }
    }
    let contact = ContactParams {
        friction: case.friction,
        tangential_stiffness: case.tangential_stiffness,
        // Damped, so that the attraction keeps the pairs it pulls together.
        normal_restitution: 0.3,
        ..ContactParams::default()
    };
    let mut params = collision_params(contact, 1e-10, true);
    params.domain = domain;
    params.wall_velocity = params.couette_wall_velocity(1e5);
    params.dlvo = Some(DlvoParams {
        // A hundred times water's, so that the blocks close within the first steps.
        hamaker: 1.42e-18,
        zeta_potential: -0.010,
        ionic_strength: 0.079,
        relative_permittivity: 78.4,
        ..DlvoParams::default()
    });
    let mut s = DemSolver::new(params, p).unwrap();
    let used = s.set_contact_level(level);
    let (mut virial, mut touching) = (Vec::new(), [0; 2]);
    for _ in 0..6 {
        for _ in 0..1000 {
            s.advance(1);
            let d = s.diagnostics();
            touching[0] += d.overlap_count;
            touching[1] += d.wall_contact_count;
        }
        virial.push(s.take_mean_pair_virial_xy());
    }
    let bits = state_bits(&s, &virial);
    (bits, used, s.neighbour_list().builds(), touching)
}

struct Case {
    unequal: bool,
    friction: f64,
    tangential_stiffness: f64,
}

#[test]
fn the_batched_contact_passes_give_the_bits_of_the_plain_ones() {
    let kt = ContactParams::default().tangential_stiffness;
    let cases = [
        Case {
            unequal: false,
            friction: 0.1,
            tangential_stiffness: kt,
        },
        Case {
            unequal: true,
            friction: 0.5,
            tangential_stiffness: kt,
        },
        Case {
            unequal: false,
            friction: 0.0,
            tangential_stiffness: kt,
        },
        Case {
            unequal: true,
            friction: 0.3,
            tangential_stiffness: 0.0,
        },
    ];
    let mut batched_levels = Vec::new();
    for case in &cases {
        let (plain, used, builds, touching) = run(ContactLevel::Baseline, case);
        assert_eq!(used, ContactLevel::Baseline);
        assert!(builds >= 2, "the list was built {builds} times");
        assert!(
            touching[0] >= 2000,
            "{touching:?} pair- and wall-steps of contact"
        );
        assert!(
            touching[1] >= 500,
            "{touching:?} pair- and wall-steps of contact"
        );
        eprintln!("{builds} list builds, {touching:?} pair- and wall-steps of contact");
        for level in [ContactLevel::Avx2, ContactLevel::Avx512] {
            let (batched, used, _, _) = run(level, case);
            if used != level {
                // This CPU lacks the level; `used` is the widest below it, tested too.
                continue;
            }
            batched_levels.push(used);
            let first = plain.iter().zip(&batched).position(|(a, b)| a != b);
            assert_eq!(
                first, None,
                "{level:?} differs from the plain pass (unequal radii {}, friction {}, kt {}) at value {first:?}",
                case.unequal, case.friction, case.tangential_stiffness
            );
        }
    }
    // Where the CPU has neither level, the solver ran the plain pass throughout.
    eprintln!("batched levels compared: {batched_levels:?}");
}
