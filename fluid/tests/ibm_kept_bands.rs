//! Kept bands (`IbmParams::band_refresh_cells`, `fluid/src/kajishima2001_ibm.rs`, "Kept
//! bands"): a sphere's band is computed again only once the sphere has moved that far from
//! where it was computed; meanwhile the forcing sees the sphere where the band was computed.

use fluid::{FluidParams, FluidSolver, Grid, IbmParams, Kajishima2001Ibm, SolidFraction};
use fluid::{HydroLoad, ViscousScheme};
use std::collections::HashMap;

mod common;

const CELLS: usize = 16;
const H: f64 = 1.0 / CELLS as f64;
const RADIUS: f64 = 0.16;
/// Steps of the drifting sphere, and those left out at the start (t = 0.1 = 4 a²/ν: the flow
/// around it has set up).
const STEPS: usize = 200;
const SKIP: usize = 100;

fn bits(f: &SolidFraction) -> Vec<(usize, usize, u64, [u64; 3])> {
    (0..3)
        .flat_map(|c| {
            f.component_points(0, c)
                .iter()
                .map(move |q| (c, q.index, q.alpha.to_bits(), q.r.map(f64::to_bits)))
        })
        .collect()
}

/// A band is kept while its sphere is within the distance of where it was computed (also
/// across the periodic boundary, where the wrapped centre jumps by the box); beyond it, it
/// is the band computed afresh.
#[test]
fn a_band_is_kept_within_the_refresh_distance_and_computed_beyond_it() {
    let grid = Grid::new([1.0; 3], [CELLS; 3]);
    let fresh = |c: [f64; 3]| {
        let mut f = SolidFraction::new(&grid, true, 1, RADIUS, 8).unwrap();
        f.update([(c, RADIUS)].into_iter()).unwrap();
        f
    };
    let mut kept = SolidFraction::new(&grid, true, 1, RADIUS, 8).unwrap();
    kept.set_refresh_distance(0.01 * H);
    let c0 = [1.0 - 0.002 * H, 0.43, 0.51];
    kept.update([(c0, RADIUS)].into_iter()).unwrap();
    assert_eq!(bits(&kept), bits(&fresh(c0)));
    // 0.006 h on, across x = 1: wrapped to 0.004 h.
    let c1 = [0.004 * H, 0.43, 0.51];
    kept.update([(c1, RADIUS)].into_iter()).unwrap();
    assert_eq!(bits(&kept), bits(&fresh(c0)), "kept");
    assert_eq!(kept.computed_for()[0], [c0[0], c0[1], c0[2], RADIUS]);
    assert_ne!(
        bits(&fresh(c1)),
        bits(&fresh(c0)),
        "the move changes the band"
    );
    // 0.011 h from where it was computed: computed again.
    let c2 = [0.009 * H, 0.43, 0.51];
    kept.update([(c2, RADIUS)].into_iter()).unwrap();
    assert_eq!(bits(&kept), bits(&fresh(c2)), "computed again");
    assert_eq!(kept.computed_for()[0], [c2[0], c2[1], c2[2], RADIUS]);
}

/// Each band's shared points ([`SolidFraction::shared_points`]) are its points that the
/// coverage counts in more than one band, and their slots ([`SolidFraction::shared_slots`])
/// number the shared points one to one.
fn assert_shared_points_are_the_coverage(f: &SolidFraction, what: &str) {
    for c in 0..3 {
        let cover = f.coverage(c).unwrap();
        for p in 0..f.count() {
            let want: Vec<u32> = (0u32..)
                .zip(f.component_points(p, c))
                .filter(|(_, q)| cover[q.index] > 1)
                .map(|(k, _)| k)
                .collect();
            assert_eq!(
                f.shared_points(p, c).unwrap(),
                &want[..],
                "{what}: shared points of sphere {p}, component {c}"
            );
        }
        // Each shared point has one slot, the same in every band that holds it, and no two
        // points the same one.
        let (mut slot_of, mut point_of) = (HashMap::new(), HashMap::new());
        for p in 0..f.count() {
            let points = f.component_points(p, c);
            let (list, slots) = (
                f.shared_points(p, c).unwrap(),
                f.shared_slots(p, c).unwrap(),
            );
            assert_eq!(list.len(), slots.len(), "{what}: sphere {p}, component {c}");
            for (&k, &slot) in list.iter().zip(slots) {
                let index = points[k as usize].index;
                assert!((slot as usize) < f.slot_count(c), "{what}: slot {slot}");
                assert_eq!(
                    *slot_of.entry(index).or_insert(slot),
                    slot,
                    "{what}: point {index}"
                );
                assert_eq!(
                    *point_of.entry(slot).or_insert(index),
                    index,
                    "{what}: slot {slot}"
                );
            }
        }
    }
}

/// The shared points of each band (those another band holds too), kept as bands change,
/// are those the coverage gives: also for a band that is kept while a neighbour comes
/// within a cell of it and goes away again (its points turn shared and back to alone
/// without its own band being computed again).
#[test]
fn shared_points_follow_the_neighbours_of_a_kept_band() {
    let grid = Grid::new([1.0; 3], [CELLS; 3]);
    let mut f = SolidFraction::new(&grid, true, 3, RADIUS, 8).unwrap();
    f.set_refresh_distance(0.01 * H);
    let fixed = [0.5, 0.5, 0.5];
    let far = [0.1, 0.1, 0.1];
    let (mut turned_shared, mut turned_alone) = (false, false);
    let mut before = 0;
    for k in 0..80 {
        // Sphere 1 from a gap of 2 cells to 0.2 and back, along x; sphere 2 apart.
        let s = if k < 40 { k } else { 80 - k } as f64 / 40.0;
        let gap = (2.0 - 1.8 * s) * H;
        let mover = [0.5 + 2.0 * RADIUS + gap, 0.5 + 0.1 * H, 0.5];
        f.update([(fixed, RADIUS), (mover, RADIUS), (far, RADIUS)].into_iter())
            .unwrap();
        assert_shared_points_are_the_coverage(&f, &format!("step {k}"));
        assert_eq!(f.computed_for()[0][..3], fixed, "sphere 0's band is kept");
        let now = f.shared_points(0, 0).unwrap().len();
        turned_shared |= now > before;
        turned_alone |= now < before;
        before = now;
    }
    assert!(
        turned_shared && turned_alone,
        "the neighbour never reached the kept band"
    );
}

/// Unit periodic box, 16³, Stokes flow (ν = 1 m²/s, ρ = 1 kg/m³).
fn stokes_box() -> FluidParams {
    FluidParams {
        advection: false,
        ..common::periodic_box([CELLS; 3], 1.0, ViscousScheme::CrankNicolson)
    }
}

/// A sphere spinning at 40 rad/s about z while it drifts along x at 0.003 h per step
/// (d/h = 5.1), over [`STEPS`] steps of ν dt/h² = 0.25; its loads at each step.
fn spinning_drifter(refresh_cells: f64) -> Vec<HydroLoad> {
    spinning_drifter_led(refresh_cells, false)
}

/// [`spinning_drifter`], with the bands computed ahead of the sphere (`lead`) or not.
fn spinning_drifter_led(refresh_cells: f64, lead: bool) -> Vec<HydroLoad> {
    let params = IbmParams {
        band_refresh_cells: refresh_cells,
        band_lead: lead,
        ..IbmParams::default()
    };
    let fluid = stokes_box();
    let mut solver = FluidSolver::new(&fluid).unwrap();
    let mut ibm = Kajishima2001Ibm::new(&fluid, 1, RADIUS, params).unwrap();
    let dt = 0.25 * H * H;
    let speed = 0.003 * H / dt;
    let mut loads = Vec::new();
    for k in 0..STEPS {
        let s = &mut ibm.spheres_mut()[0];
        s.position = [0.47 + k as f64 * speed * dt, 0.52, 0.49];
        s.velocity = [speed, 0.0, 0.0];
        s.angular_velocity = [0.0, 0.0, 40.0];
        s.radius = RADIUS;
        ibm.step(&mut solver, dt).unwrap();
        loads.push(ibm.loads()[0]);
    }
    loads
}

/// Kept for 3 or 4 steps at a time (0.01 cells), the band lags the sphere by at most
/// 0.01 h, and each refresh moves the body the fluid sees by 0.01 h at once. Step by step the
/// loads then differ by a sawtooth; over the steps, what the particle integrates, they differ
/// by no more than the loads of the band computed at every step change over a lag of
/// 0.01 h (their largest change from one step to the next, 0.003 h, times 0.01 / 0.003).
#[test]
fn kept_bands_give_the_loads_of_bands_computed_at_every_step() {
    let every = spinning_drifter(0.0);
    let kept = spinning_drifter(0.01);
    let t_scale = every.last().unwrap().torque[2].abs();
    let f_scale = every.last().unwrap().force[0].abs();
    let mean = |l: &[HydroLoad], f: fn(&HydroLoad) -> [f64; 3]| {
        let n = l.len() as f64;
        l.iter().fold([0.0; 3], |s, x| {
            let v = f(x);
            [s[0] + v[0] / n, s[1] + v[1] / n, s[2] + v[2] / n]
        })
    };
    let (mut step_f, mut step_t) = (0.0f64, 0.0f64);
    for (a, b) in every.iter().zip(&kept).skip(SKIP) {
        for k in 0..3 {
            step_f = step_f.max((a.force[k] - b.force[k]).abs() / f_scale);
            step_t = step_t.max((a.torque[k] - b.torque[k]).abs() / t_scale);
        }
    }
    let (fa, fb) = (
        mean(&every[SKIP..], |l| l.force),
        mean(&kept[SKIP..], |l| l.force),
    );
    let (ta, tb) = (
        mean(&every[SKIP..], |l| l.torque),
        mean(&kept[SKIP..], |l| l.torque),
    );
    let (mut mean_f, mut mean_t) = (0.0f64, 0.0f64);
    for k in 0..3 {
        mean_f = mean_f.max((fa[k] - fb[k]).abs() / f_scale);
        mean_t = mean_t.max((ta[k] - tb[k]).abs() / t_scale);
    }
    let (mut lag_f, mut lag_t) = (0.0f64, 0.0f64);
    for w in every[SKIP..].windows(2) {
        for k in 0..3 {
            lag_f = lag_f.max((w[1].force[k] - w[0].force[k]).abs() / f_scale / 0.3);
            lag_t = lag_t.max((w[1].torque[k] - w[0].torque[k]).abs() / t_scale / 0.3);
        }
    }
    println!(
        "drag {f_scale:e} N, torque {t_scale:e} N m; differences step by step up to force \
         {step_f:e}, torque {step_t:e}; of the means force {mean_f:e}, torque {mean_t:e}; \
         the loads' change over 0.01 h: force {lag_f:e}, torque {lag_t:e}"
    );
    assert!(
        mean_f <= lag_f && mean_t <= lag_t,
        "force {mean_f:e}, torque {mean_t:e}"
    );
}

/// The mean load over the steps after the start, and the largest of the components'
/// differences of two such means against `scale` (force, torque).
fn mean_difference(a: &[HydroLoad], b: &[HydroLoad]) -> (f64, f64) {
    let mean = |l: &[HydroLoad], f: fn(&HydroLoad) -> [f64; 3]| {
        let n = (l.len() - SKIP) as f64;
        l[SKIP..].iter().fold([0.0; 3], |s, x| {
            let v = f(x);
            [s[0] + v[0] / n, s[1] + v[1] / n, s[2] + v[2] / n]
        })
    };
    let f_scale = a.last().unwrap().force[0].abs();
    let t_scale = a.last().unwrap().torque[2].abs();
    let (fa, fb) = (mean(a, |l| l.force), mean(b, |l| l.force));
    let (ta, tb) = (mean(a, |l| l.torque), mean(b, |l| l.torque));
    (0..3).fold((0.0f64, 0.0f64), |(f, t), k| {
        (
            f.max((fa[k] - fb[k]).abs() / f_scale),
            t.max((ta[k] - tb[k]).abs() / t_scale),
        )
    })
}

/// Computed half the refresh distance ahead of the sphere along its velocity
/// (`IbmParams::band_lead`), a kept band is passed through by its sphere instead of trailed:
/// the body the fluid sees lags by -b/2 ... b/2 around it rather than 0 ... b behind it, so
/// the mean load loses the error of the mean lag. At b = 0.02 cells (a band every 7 steps,
/// 15 of them over the window) the mean drag and torque differ from those of the bands
/// computed at every step by a quarter or less of the kept bands' difference without the
/// lead (0.06 % against 0.35 % of the drag; 1.6e-5 against 1.5e-4 of the torque). Over
/// fewer band lifetimes (b = 0.1: three) the jumps of the body at each refresh, the same
/// with or without the lead, dominate a single sphere's mean.
#[test]
fn bands_computed_ahead_of_the_sphere_lose_the_mean_lag() {
    let every = spinning_drifter(0.0);
    let behind = mean_difference(&every, &spinning_drifter_led(0.02, false));
    let ahead = mean_difference(&every, &spinning_drifter_led(0.02, true));
    println!("mean differences (force, torque): behind {behind:?}, ahead {ahead:?}");
    assert!(
        ahead.0 <= 0.25 * behind.0 && ahead.1 <= 0.25 * behind.1,
        "behind {behind:?}, ahead {ahead:?}"
    );
}

/// Eight spheres with gaps from 0.2 to 1.5 cells (points in one band, in two, fully
/// covered next to partly covered ones), drifting and spinning over 30 steps with kept
/// bands: the velocity field and the loads, bit for bit, whether the points in one band
/// alone are forced directly or gathered through the per-point scratch with all the others,
/// and on one thread or three (the forcing's second pass runs over the spheres in parallel).
#[test]
fn points_in_one_band_alone_are_forced_as_when_gathered() {
    let run_on = |gather_all: bool| {
        let fluid = stokes_box();
        let mut solver = FluidSolver::new(&fluid).unwrap();
        let mut ibm = Kajishima2001Ibm::new(&fluid, 8, RADIUS, IbmParams::default()).unwrap();
        ibm.set_gather_all(gather_all);
        let dt = 0.25 * H * H;
        let mut shared = 0;
        for k in 0..30 {
            let t = k as f64 * dt;
            for (p, s) in ibm.spheres_mut().iter_mut().enumerate() {
                let (i, j, l) = ((p & 1) as f64, ((p >> 1) & 1) as f64, (p >> 2) as f64);
                // Lattice spacing: diameter plus 0.2 .. 1.5 cells.
                let gap = (0.2 + 0.43 * (p % 4) as f64) * H;
                let pitch = 2.0 * RADIUS + gap;
                let v = [0.3 * (p as f64 - 3.5), 0.1 * j, -0.2 * i];
                s.position = [
                    0.2 + i * pitch + v[0] * t,
                    0.2 + j * pitch + v[1] * t,
                    0.2 + l * pitch + v[2] * t,
                ];
                s.velocity = v;
                s.angular_velocity = [5.0 * i, -3.0 * l, 2.0 * (p as f64)];
                s.radius = RADIUS;
            }
            ibm.step(&mut solver, dt).unwrap();
            if let Some(c) = ibm.fraction().coverage(0) {
                shared = shared.max(c.iter().filter(|&&n| n > 1).count());
            }
            // Each band's shared points, kept as the bands change, are those other bands
            // hold too now.
            assert_shared_points_are_the_coverage(ibm.fraction(), &format!("step {k}"));
        }
        // The counts kept as bands changed are those of the bands now.
        let f = ibm.fraction();
        for c in 0..3 {
            let mut count = vec![0u16; f.coverage(c).unwrap().len()];
            for p in 0..8 {
                for q in f.component_points(p, c) {
                    count[q.index] += 1;
                }
            }
            assert!(count == f.coverage(c).unwrap(), "coverage of component {c}");
        }
        let loads: Vec<_> = ibm
            .loads()
            .iter()
            .map(|l| (l.force.map(f64::to_bits), l.torque.map(f64::to_bits)))
            .collect();
        let field: Vec<u64> = [solver.u(), solver.v(), solver.w()]
            .iter()
            .flat_map(|f| f.iter().map(|x| x.to_bits()))
            .collect();
        (loads, field, shared)
    };
    let run = |gather_all: bool, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run_on(gather_all))
    };
    let (direct, gathered) = (run(false, 1), run(true, 1));
    assert!(
        direct.2 > 0,
        "no point in two bands: the scene misses the overlap"
    );
    assert_eq!(direct.0, gathered.0, "loads");
    assert!(direct.1 == gathered.1, "velocity fields differ");
    for (what, one, three) in [
        ("direct", &direct, &run(false, 3)),
        ("gathered", &gathered, &run(true, 3)),
    ] {
        assert_eq!(one.0, three.0, "{what}: loads on three threads");
        assert!(
            one.1 == three.1,
            "{what}: velocity fields on three threads differ"
        );
    }
}
