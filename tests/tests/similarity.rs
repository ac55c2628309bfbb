//! Dynamic similarity (`shear.similarity_factor`): an agglomerating water scene at
//! 1e3 1/s run directly and at ten times the rate with the DLVO forces ten times stronger
//! (same Mason number; Stokes number 4.6e-4) gives the same η_r and coordination number
//! within the spread of a three-seed ensemble, in a tenth of the fluid steps, and reports
//! at the requested rate.

use slurry_tests::*;

/// The water scene of the tests (φ = 0.25 of 0.54 µm silica, 2 µm box, 16³) at 1e3 1/s
/// with the van der Waals attraction of Table 1's water and no double layer (the
/// agglomerated case), to strain 0.1. The DLVO cutoff at 1 % of the clamp-gap force
/// (0.15 µm) lets the 2 µm box hold the pair reach.
const AGGREGATING: [&str; 5] = [
    "shear.rate=1e3",
    "dlvo.hamaker=1.42e-20",
    "dlvo.zeta_potential=0.0",
    "dlvo.relative_permittivity=78.4",
    "dlvo.cutoff_tolerance=1e-2",
];

fn mean_and_spread(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn an_accelerated_run_agrees_with_the_direct_one_within_the_seed_spread() {
    let dir = scratch("similarity");
    let config = water_config(&dir, 0.1, "");
    let (mut eta, mut z) = ([Vec::new(), Vec::new()], [Vec::new(), Vec::new()]);
    let mut steps = [0, 0];
    for seed in 1..=3 {
        for (k, factor) in [1, 10].into_iter().enumerate() {
            let out = dir.join(format!("seed{seed}_x{factor}"));
            let seed_set = format!("particles.seed={seed}");
            let factor_set = format!("shear.similarity_factor={factor}");
            let mut sets = AGGREGATING.to_vec();
            sets.extend([seed_set.as_str(), factor_set.as_str()]);
            let s = run_ok(&config, &out, "shm", &sets);
            assert_eq!(
                s["mean_shear_rate"].as_f64(),
                Some(1e3),
                "reported at the requested rate"
            );
            eta[k].push(s["relative_viscosity"].as_f64().unwrap());
            z[k].push(s["mean_coordination_number"].as_f64().unwrap());
            steps[k] = s["fluid_steps"].as_u64().unwrap();
            if factor > 1 {
                assert_eq!(s["similarity"]["factor"].as_f64(), Some(10.0), "{s}");
                assert_eq!(s["similarity"]["simulated_shear_rate"].as_f64(), Some(1e4));
                assert_eq!(
                    s["config"]["shear"]["rate"].as_f64(),
                    Some(1e3),
                    "the config as given"
                );
            } else {
                assert!(s["similarity"].is_null(), "no similarity block when off");
            }
        }
    }
    println!(
        "eta_r direct {:?}, x10 {:?}; Z direct {:?}, x10 {:?}",
        eta[0], eta[1], z[0], z[1]
    );
    // A tenth of the fluid steps (the fluid step is the particle response time's in both).
    assert!(
        (steps[0] as f64 / steps[1] as f64 - 10.0).abs() < 0.05,
        "{steps:?}"
    );
    let (e0, spread) = mean_and_spread(&eta[0]);
    let (e1, _) = mean_and_spread(&eta[1]);
    let (z0, z_spread) = mean_and_spread(&z[0]);
    let (z1, _) = mean_and_spread(&z[1]);
    assert!(
        (e1 - e0).abs() < spread,
        "eta_r {e1} against {e0}, seed spread {spread}"
    );
    assert!(
        (z1 - z0).abs() < z_spread,
        "Z {z1} against {z0}, seed spread {z_spread}"
    );
    // Paired by seed the runs differ by much less than the seeds do (measured 0.25 %).
    for (a, b) in eta[0].iter().zip(&eta[1]) {
        assert!((b / a - 1.0).abs() < 0.01, "seed pair {a} / {b}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A repulsive scene under strong similarity: the dispersed water slurry of
/// `configs/fig6_dispersed_3um.toml` (1 mM, ζ = −100 mV) at 12 1/s × 1000. Its double
/// layer, scaled × 1000, would push a random start's closest pairs (1 nm apart) apart at
/// metres per second; the default clearance places them tens of nanometres apart, the
/// response time decides the fluid step (n = 227, not 18), `summary.json` records the
/// gap, and the run goes without a CFL refusal. `fluid.log` counts the bands computed.
#[test]
fn a_repulsive_start_under_similarity_keeps_its_clearance() {
    let dir = scratch("similarity_clearance");
    let config =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/fig6_dispersed_3um.toml");
    let s = run_ok(
        &config,
        &dir.join("x1000"),
        "shm",
        &[
            "shear.rate=12",
            "shear.similarity_factor=1000",
            "time.duration_strain=0.01",
            "time.average_from_strain=0.005",
        ],
    );
    let gap = s["placement_clearance_m"].as_f64().unwrap();
    assert!((3e-8..6e-8).contains(&gap), "{gap:e} m");
    assert_eq!(s["subcycles"].as_u64(), Some(227), "{s}");
    let log = std::fs::read_to_string(dir.join("x1000").join("fluid.log")).unwrap();
    assert!(log.contains("bands computed a step"), "{log}");
}
