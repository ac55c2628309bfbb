//! The particle solver on several threads gives the bits of one thread: a random slurry in
//! water between sheared walls, with the double layer and without it (the two forms of the
//! DLVO pass), fast enough that the pair list is rebuilt several times, on 1, 2, 3 and 5
//! threads (5 leaves segments of unequal length and one thread more than the blocks of the
//! smallest scene would give); with the DLVO forces at every step and every 4 steps.

mod common;

use common::{collision_params, random_slurry, state_bits};
use dem::{ContactParams, DemSolver, DlvoParams};

/// Everything the steps leave, as bits: positions, velocities, spins, forces, torques, the
/// wall impulses and the interparticle stress sum, and the list builds.
fn run(threads: usize, zeta: f64, ionic_strength: f64, every: u32) -> (Vec<u64>, u64) {
    let domain = [3e-6, 3e-6, 3e-6];
    let p = random_slurry(domain, 0.3, 5, 6, 0.3);
    let mut params = collision_params(ContactParams::default(), 1e-10, true);
    params.domain = domain;
    params.wall_velocity = params.couette_wall_velocity(1e5);
    params.dlvo = Some(DlvoParams {
        hamaker: 1.42e-20,
        zeta_potential: zeta,
        ionic_strength,
        relative_permittivity: 78.4,
        ..DlvoParams::default()
    });
    params.dlvo_every = dem::DlvoInterval::Steps(every);
    let mut s = DemSolver::new(params, p).unwrap();
    s.set_threads(threads).unwrap();
    assert_eq!(s.threads(), threads);
    let mut virial = Vec::new();
    for _ in 0..4 {
        s.advance(600);
        virial.push(s.take_mean_pair_virial_xy());
    }
    let bits = state_bits(&s, &virial);
    (bits, s.neighbour_list().builds())
}

#[test]
fn any_number_of_threads_gives_the_bits_of_one() {
    // Agglomerating (pH 1.1: the double layer is screened and skipped) and dispersed (1 mM,
    // -100 mV: the double layer on); the DLVO forces every step and every 4 (the impulse form).
    for (zeta, ionic_strength, every) in [
        (-0.010, 0.079, 1),
        (-0.100, 1e-3, 1),
        (-0.010, 0.079, 4),
        (-0.100, 1e-3, 4),
    ] {
        let (one, builds) = run(1, zeta, ionic_strength, every);
        assert!(builds >= 3, "the list was rebuilt {builds} times");
        for threads in [2, 3, 5] {
            let (many, _) = run(threads, zeta, ionic_strength, every);
            let first = one.iter().zip(&many).position(|(a, b)| a != b);
            assert_eq!(
                first, None,
                "{threads} threads differ from one (zeta {zeta} V, DLVO every {every}) at value {first:?}"
            );
            assert_eq!(one.len(), many.len());
        }
    }
}
