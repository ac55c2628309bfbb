//! The immersed boundary's cost on Table 1's agglomerated scene, side by side with the
//! particle-free step of the same grid and step, and with the floor of one pass over the
//! same band points.
//!
//! The scene: 758 spheres of r = 0.27 µm (d/Δ = 4.3) at φ = 0.25 placed at random in the
//! 5 × 5 × 10 µm box, 40 × 40 × 80 cells, walls at y = 0 and Ly, water, the Couette flow of
//! a 1.2e4 1/s shear, the fluid step of the coupled run (n = 227 particle steps of 1e-10 s),
//! Crank–Nicolson. Each sphere moves with the undisturbed flow (u = γ̇ (y − Ly/2), ω_z =
//! −γ̇/2), so the kept bands are computed again as often as in a run. It prints, as medians of
//! REPS blocks of STEPS steps each, the three kinds alternated: the particle-free step; the step with the spheres, its
//! forcing stage (the bands, both passes of the summed forcing) and the momentum sums at
//! the end; and the floor: one pass over every band point that reads the point, the field's
//! velocity and increment there and writes the increment (what any forcing of these points
//! must stream at least once).
//!
//! ```sh
//! cargo bench -p fluid --bench forcing -- [REPS=5] [STEPS=40] [--threads N]
//! cargo bench -p fluid --bench forcing -- --snapshot FILE [...]   # a coupled run's spheres
//! cargo bench -p fluid --bench forcing -- --refresh CELLS [--trailing] [...]   # other kept bands
//! ```
//!
//! `--snapshot FILE` takes the spheres from a snapshot of a coupled run of that scene
//! (`slurry export`'s `particles_<step>.csv`: positions, velocities and spins) instead:
//! flocs or a network, whose bands overlap more than a random placement's. They keep their
//! velocities and spins over the timed steps. `--refresh CELLS` sets
//! `band_refresh_cells` (default the IBM's), `--trailing` turns `band_lead` off.

#![allow(missing_docs)] // a bench binary

use fluid::{
    FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, Sphere, StageTimers, ViscousScheme,
};
use std::hint::black_box;
use std::time::Instant;

/// Table 1's agglomerated box, m.
const SIZE: [f64; 3] = [5e-6, 5e-6, 10e-6];
/// Its cells.
const CELLS: [usize; 3] = [40, 40, 80];
/// Sphere radius, m.
const RADIUS: f64 = 0.27e-6;
/// Spheres of φ = 0.25 in the box.
const COUNT: usize = 758;
/// Shear rate, 1/s (the Ma = 1 point at dynamic similarity × 10).
const RATE: f64 = 1.2e4;
/// The coupled run's fluid step, s: 227 particle steps of 1e-10 s.
const DT: f64 = 227.0 * 1e-10;

/// xorshift64*: a reproducible placement.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Random sequential addition of `COUNT` non-overlapping spheres between the walls.
fn place() -> Vec<[f64; 3]> {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut x: Vec<[f64; 3]> = Vec::with_capacity(COUNT);
    while x.len() < COUNT {
        let c = [
            rng.uniform() * SIZE[0],
            RADIUS + rng.uniform() * (SIZE[1] - 2.0 * RADIUS),
            rng.uniform() * SIZE[2],
        ];
        let free = x.iter().all(|o| {
            let mut d2 = 0.0;
            for k in 0..3 {
                let mut d = c[k] - o[k];
                if k != 1 {
                    d -= SIZE[k] * (d / SIZE[k]).round();
                }
                d2 += d * d;
            }
            d2 >= (2.0 * RADIUS) * (2.0 * RADIUS)
        });
        if free {
            x.push(c);
        }
    }
    x
}

fn fluid() -> FluidParams {
    let mut p = FluidParams {
        size: SIZE,
        cells: CELLS,
        density: 997.0,
        viscosity: 0.89e-3,
        viscous: ViscousScheme::CrankNicolson,
        advection: false,
        ..FluidParams::default()
    };
    let u = RATE * SIZE[1];
    p.wall_velocity = [-0.5 * u, 0.5 * u];
    p
}

fn solver() -> FluidSolver {
    let mut s = FluidSolver::new(&fluid()).unwrap();
    s.set_linear_shear_profile();
    s
}

/// The spheres of the scene: at `x` with `motion`'s velocities and spins, or moving with
/// the undisturbed Couette flow.
fn spheres(x: &[[f64; 3]], motion: Option<&[[[f64; 3]; 2]]>) -> Vec<Sphere> {
    x.iter()
        .enumerate()
        .map(|(i, &position)| {
            let [velocity, angular_velocity] = motion.map_or(
                [
                    [RATE * (position[1] - 0.5 * SIZE[1]), 0.0, 0.0],
                    [0.0, 0.0, -0.5 * RATE],
                ],
                |m| m[i],
            );
            Sphere {
                position,
                velocity,
                angular_velocity,
                radius: RADIUS,
            }
        })
        .collect()
}

/// The positions, and the velocities and spins, of a `slurry export` snapshot (`id, time,
/// radius, x, y, z, vx, vy, vz, wx, wy, wz, ...`, one header line), m, m/s, rad/s.
fn snapshot(path: &str) -> (Vec<[f64; 3]>, Vec<[[f64; 3]; 2]>) {
    let text = std::fs::read_to_string(path).expect("read the snapshot");
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().expect("a number")).collect())
        .collect();
    assert_eq!(rows.len(), COUNT, "a snapshot of Table 1's {COUNT} spheres");
    assert!(
        rows.iter().all(|v| v[2] == RADIUS),
        "spheres of radius {RADIUS} m"
    );
    let x = rows.iter().map(|v| [v[3], v[4], v[5]]).collect();
    let m = rows
        .iter()
        .map(|v| [[v[6], v[7], v[8]], [v[9], v[10], v[11]]])
        .collect();
    (x, m)
}

/// Median of `v`.
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn ms(d: std::time::Duration, steps: u64) -> f64 {
    d.as_secs_f64() * 1e3 / steps as f64
}

fn run(reps: usize, steps: usize, start: Option<&str>, refresh: Option<f64>, trailing: bool) {
    let threads = rayon::current_num_threads();
    let (mut x, motion) = match start {
        Some(path) => {
            let (x, m) = snapshot(path);
            (x, Some(m))
        }
        None => (place(), None),
    };
    let mut plain = solver();
    let mut s = solver();
    let mut params = IbmParams::default();
    if let Some(b) = refresh {
        params.band_refresh_cells = b;
    }
    params.band_lead &= !trailing;
    let mut ibm = Kajishima2001Ibm::new(&fluid(), COUNT, RADIUS, params).unwrap();
    let advance = |ibm: &mut Kajishima2001Ibm, s: &mut FluidSolver, x: &mut Vec<[f64; 3]>| {
        let now = spheres(x, motion.as_deref());
        ibm.spheres_mut().copy_from_slice(&now);
        black_box(ibm.step(s, DT).unwrap());
        for (c, sphere) in x.iter_mut().zip(&now) {
            for k in [0, 2] {
                c[k] = (c[k] + sphere.velocity[k] * DT).rem_euclid(SIZE[k]);
            }
        }
    };
    // Warm-up: every band computed once.
    for _ in 0..3 {
        advance(&mut ibm, &mut s, &mut x);
    }
    let mut velocity = [Vec::new(), Vec::new(), Vec::new()];
    let mut fields = velocity.clone();
    let (mut free, mut with, mut forcing, mut end, mut floor) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut stages = StageTimers::default();
    // Bands computed again over the timed steps (a kept band's centre stays).
    let mut recomputed = 0;
    // The three blocks alternate, so that the machine's drift between them cancels in
    // their ratios.
    for _ in 0..reps {
        // The particle-free step.
        let t0 = Instant::now();
        for _ in 0..steps {
            black_box(plain.step(DT).unwrap());
        }
        free.push(t0.elapsed().as_secs_f64() * 1e3 / steps as f64);
        // With the spheres.
        s.reset_timers();
        let mut wall = 0.0;
        for _ in 0..steps {
            let before = ibm.band_state();
            let t0 = Instant::now();
            advance(&mut ibm, &mut s, &mut x);
            wall += t0.elapsed().as_secs_f64() * 1e3 / steps as f64;
            recomputed += before
                .iter()
                .zip(ibm.band_state())
                .filter(|(a, b)| a.map(f64::to_bits) != b.map(f64::to_bits))
                .count();
        }
        let t = *s.timers();
        with.push(wall);
        forcing.push(ms(t.forcing, t.steps));
        end.push(wall - ms(t.total(), t.steps));
        stages = t;
        // The floor: one read-modify-write pass over the same band points.
        let f = ibm.fraction();
        velocity = [s.u().to_vec(), s.v().to_vec(), s.w().to_vec()];
        fields.clone_from(&velocity);
        let t0 = Instant::now();
        for _ in 0..steps {
            for (comp, (inc, vel)) in fields.iter_mut().zip(&velocity).enumerate() {
                for p in 0..COUNT {
                    for q in f.component_points(p, comp) {
                        inc[q.index] += q.alpha * (q.r[0] - vel[q.index]);
                    }
                }
            }
            black_box(&mut fields);
        }
        floor.push(t0.elapsed().as_secs_f64() * 1e3 / steps as f64);
    }
    let f = ibm.fraction();
    let points: usize = (0..COUNT).map(|p| f.points(p).len()).sum();
    let shared: usize = (0..COUNT)
        .flat_map(|p| (0..3).map(move |c| (p, c)))
        .map(|(p, c)| f.shared_points(p, c).map_or(0, <[u32]>::len))
        .sum();
    let slots: Vec<usize> = (0..3).map(|c| f.slot_count(c)).collect();
    // Each block's ratio to the particle-free block beside it.
    let ratio = |v: &[f64]| median(v.iter().zip(&free).map(|(a, b)| a / b).collect());
    let (with_ratio, forcing_ratio) = (ratio(&with), ratio(&forcing));
    let (free, with, forcing, end, floor) = (
        median(free),
        median(with),
        median(forcing),
        median(end),
        median(floor),
    );
    println!(
        "forcing bench: {COUNT} spheres (d/dx = {:.1}) in {}x{}x{}, dt = {DT:.3e} s, {threads} thread(s), medians of {reps} x {steps} steps",
        2.0 * RADIUS / (SIZE[0] / CELLS[0] as f64),
        CELLS[0],
        CELLS[1],
        CELLS[2]
    );
    println!(
        "  {}; band points: {points} ({:.0} per sphere over its three components), {:.1} % of them in two bands or more (slots of the shared points: {slots:?}); bands computed again: {:.0} a step",
        start.map_or("random placement".to_owned(), |p| format!("snapshot {p}")),
        points as f64 / COUNT as f64,
        100.0 * shared as f64 / points as f64,
        recomputed as f64 / (reps * steps) as f64
    );
    println!("  particle-free step: {free:.3} ms");
    println!(
        "  with the spheres: {with:.3} ms = {with_ratio:.2}x the particle-free step; forcing stage {forcing:.3} ms = {forcing_ratio:.2}x it; momentum sums at the end {end:.3} ms (ratios: medians of each block's to the particle-free block beside it)"
    );
    println!(
        "  its other stages (ms/step, last block): viscous {:.3}, poisson {:.3}, correct {:.3}, diagnostics {:.3}",
        ms(stages.viscous, stages.steps),
        ms(stages.poisson, stages.steps),
        ms(stages.correct, stages.steps),
        ms(stages.diagnostics, stages.steps)
    );
    println!(
        "  floor, one pass over the band points: {floor:.3} ms ({:.1} ns a point); forcing stage + end sums = {:.2}x it",
        floor * 1e6 / points as f64,
        (forcing + end) / floor
    );
}

fn main() {
    let mut args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let mut threads = 1;
    let mut start = None;
    if let Some(i) = args.iter().position(|a| a == "--snapshot") {
        start = Some(args.get(i + 1).expect("--snapshot FILE").clone());
        args.drain(i..i + 2);
    }
    if let Some(i) = args.iter().position(|a| a == "--threads") {
        threads = args
            .get(i + 1)
            .and_then(|n| n.parse().ok())
            .expect("--threads N");
        args.drain(i..i + 2);
    }
    let mut refresh = None;
    if let Some(i) = args.iter().position(|a| a == "--refresh") {
        refresh = Some(
            args.get(i + 1)
                .and_then(|b| b.parse().ok())
                .expect("--refresh CELLS"),
        );
        args.drain(i..i + 2);
    }
    let trailing = args.iter().any(|a| a == "--trailing");
    args.retain(|a| a != "--trailing");
    let reps = args.first().and_then(|a| a.parse().ok()).unwrap_or(5);
    let steps = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(40);
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run(reps, steps, start.as_deref(), refresh, trailing));
}
