//! The placement clearance the particle program builds a random start with: the plan's
//! (`slurry_scene::plan::Plan::clearance`), so that a strongly repulsive scene starts no
//! closer than the gap its start-up drift allows, and every other scene at 1 nm, placed as
//! before.

use dem_program::process::build;
use slurry_scene::config::Config;
use slurry_scene::plan::Plan;

/// The smallest surface gap between any two particles (minimum image in x and z), m, and
/// from the walls.
fn smallest_gaps(c: &Config) -> (f64, f64) {
    let plan = Plan::new(c).unwrap();
    let s = build(c, plan.wall_velocity, plan.dt_particle, false).unwrap();
    let p = s.particles();
    let l = c.domain.size;
    let (mut pair, mut wall) = (f64::INFINITY, f64::INFINITY);
    for i in 0..p.len() {
        let (x, r) = (p.position[i], p.radius[i]);
        wall = wall.min(x[1] - r).min(l[1] - x[1] - r);
        for j in 0..i {
            let y = p.position[j];
            let d2: f64 = (0..3)
                .map(|k| {
                    let mut d = x[k] - y[k];
                    if k != 1 {
                        d -= l[k] * (d / l[k]).round();
                    }
                    d * d
                })
                .sum();
            pair = pair.min(d2.sqrt() - r - p.radius[j]);
        }
    }
    (pair, wall)
}

/// The dispersed water slurry of `configs/fig6_dispersed.toml` (1 mM, zeta = -100 mV) at
/// 12 1/s with similarity x 1000, in a 3 um box: its double layer, scaled x 1000, asks for
/// a clearance of tens of nanometres, which the placement keeps; at x 10 the plan keeps
/// 1 nm and so does the placement.
#[test]
fn a_random_start_keeps_the_plan_s_clearance() {
    let text = "[fluid]\ndensity = 997.0\nviscosity = 0.89e-3\n\
                [dlvo]\nhamaker = 1.42e-20\nzeta_potential = -0.1\nionic_strength = 1e-3\n\
                relative_permittivity = 78.4\n[domain]\nsize = [3e-6, 3e-6, 3e-6]\n\
                cells = [24, 24, 24]\n[particles]\nvolume_fraction = 0.25\n";
    let scene = |factor: &str| {
        let sets = [
            "shear.rate=12".to_string(),
            format!("shear.similarity_factor={factor}"),
        ];
        Config::parse(text, &sets).unwrap().simulated()
    };
    let c = scene("1000");
    let clearance = Plan::new(&c).unwrap().clearance;
    assert!((3e-8..6e-8).contains(&clearance), "{clearance:e} m");
    let (pair, wall) = smallest_gaps(&c);
    assert!(
        pair >= clearance * (1.0 - 1e-9) && wall >= clearance * (1.0 - 1e-9),
        "gaps {pair:e} / {wall:e} m against {clearance:e} m"
    );
    // Random sequential addition leaves some pair near the clearance.
    assert!(pair < 1.5 * clearance, "closest pair {pair:e} m");
    let c = scene("10");
    assert_eq!(Plan::new(&c).unwrap().clearance, 1e-9);
    let (pair, _) = smallest_gaps(&c);
    assert!((1e-9 * (1.0 - 1e-9)..1e-8).contains(&pair), "{pair:e} m");
}
