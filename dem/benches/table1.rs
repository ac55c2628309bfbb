//! The particle system of Table 1's agglomerated scene, timed per step as LAMMPS times
//! its runs, and written out for LAMMPS (`lammps/run_table1.sh` runs the peer).
//!
//! The scene: 758 silica spheres (d = 0.54 µm, 2500 kg/m³) at φ = 0.25 in the
//! 5 × 5 × 10 µm box (walls at y = 0 and Ly, periodic x and z), placed at random (seed 1),
//! each velocity component uniform in ±0.03 m/s (the wall speed of a 1.2e4 1/s shear,
//! seeded), Table 1's contact law, and the water DLVO force of `configs/fig6_agglomerated.toml`
//! (A = 1.42e-20 J, ζ = −10 mV, 0.079 mol/L: cut-off gap 0.474 µm), dt = 1e-10 s, one thread.
//! After 200 warm-up steps it runs REPS blocks of STEPS steps and prints the wall and CPU
//! time (this thread's, from /proc/thread-self/schedstat, so that time-slicing on a busy
//! machine is factored out) per step, and the stage timers of one more block.
//!
//! ```sh
//! cargo bench -p dem --bench table1 -- [REPS=5] [STEPS=5000] [rolling|lubrication|lubrication-plain]
//! cargo bench -p dem --bench table1 -- --lammps DIR   # writes DIR/table1.data, DIR/dlvo.table
//! cargo bench -p dem --bench table1 -- --snapshot FILE SCALE [...]   # from a coupled run's state
//! cargo bench -p dem --bench table1 -- --threads 2 [...]   # the parallel stages on 2 threads
//! cargo bench -p dem --bench table1 -- --dlvo-every K [...]   # the DLVO forces every K steps
//! cargo bench -p dem --bench table1 -- --plain-contacts [...]   # the one-pair-at-a-time contact pass
//! cargo bench -p dem --bench table1 -- --lagged [...]   # the coupled run's lag correction
//! cargo bench -p dem --bench table1 -- --avx2-contacts [...]   # the batched one, 4 pairs at a time
//! ```
//!
//! `--snapshot FILE SCALE` starts instead from a snapshot of a coupled run of that scene
//! (`slurry export`'s `particles_<step>.csv`: positions, velocities and spins) with the
//! DLVO forces × SCALE (the run's `shear.similarity_factor`): an aggregated state, where
//! contacts weigh more than in the random start. The contact histories start at zero.
//!
//! `rolling` adds rolling and twisting resistance (k = 1 N/m, μ = 0.1), `lubrication` the
//! lubrication correction (water, Table 1's grid, the default gaps and gap tolerance),
//! `lubrication-plain` the same evaluated every step, for the cost each adds. With `--lammps DIR` it writes the scene after the warm-up (positions, velocities, spins)
//! as a LAMMPS data file (atom_style sphere) and the pair force and energy of the DLVO model
//! as a LAMMPS `pair_style table` file (keyword DLVO, centre distance 0.5 µm to the cut-off,
//! from `dem::Dlvo`, the clamp included), so that both codes run the same scene.

// A bench binary: its main needs no docs.
#![allow(missing_docs)]

use dem::arrangement::{Amount, Region, random};
use dem::{DemParams, DemSolver, DlvoParams, Particles};
use std::fmt::Write as _;
use std::time::Instant;

/// Box of Table 1's agglomerated case, m.
const DOMAIN: [f64; 3] = [5e-6, 5e-6, 10e-6];
/// Particle radius, m.
const RADIUS: f64 = 0.27e-6;
/// Particle density, kg/m³.
const DENSITY: f64 = 2500.0;
/// Particle count of φ = 0.25 in the box.
const COUNT: usize = 758;
/// Bound of each velocity component, m/s.
const SPEED: f64 = 0.03;
/// Warm-up steps before timing (and before the LAMMPS scene is written).
const WARM_UP: usize = 200;
/// Inner end of the LAMMPS table: centre distance, m (overlaps stay far smaller).
const TABLE_INNER: f64 = 0.5e-6;
/// Points of the LAMMPS table.
const TABLE_POINTS: usize = 20_000;

/// What the scene has on beyond contacts and DLVO.
#[derive(Clone, Copy, PartialEq)]
enum Extra {
    None,
    Rolling,
    /// The correction with its kept pair coefficients (gap tolerance 1e-3), or evaluated
    /// every step (the plain reference).
    Lubrication {
        plain: bool,
    },
}

fn params(extra: Extra) -> DemParams {
    let mut p = DemParams {
        domain: DOMAIN,
        dlvo: Some(DlvoParams {
            hamaker: 1.42e-20,
            zeta_potential: -0.010,
            ionic_strength: 0.079,
            relative_permittivity: 78.4,
            ..DlvoParams::default()
        }),
        ..DemParams::default()
    };
    match extra {
        Extra::None => {}
        Extra::Rolling => {
            let c = &mut p.contact;
            (c.rolling_stiffness, c.rolling_friction) = (1.0, 0.1);
            (c.twisting_stiffness, c.twisting_friction) = (1.0, 0.1);
        }
        Extra::Lubrication { plain } => {
            p.lubrication = Some(dem::LubricationParams {
                viscosity: 0.89e-3,
                normal_activation_gap: 0.125e-6 * 2.0,
                normal_offset: 0.125e-6 * 0.45,
                pair_normal_offset: 0.125e-6 * 0.25,
                tangential_activation_gap: 0.125e-6 * 0.5,
                min_gap: 15e-9,
                gap_tolerance: if plain { 0.0 } else { 1e-3 },
            })
        }
    }
    p
}

/// Where the scene starts: Table 1's random placement, or a snapshot of a coupled run.
#[derive(Clone, Copy)]
enum Start<'a> {
    Random,
    /// `slurry export`'s `particles_<step>.csv` (positions, velocities, spins), with the
    /// run's DLVO force scale (its dynamic similarity factor).
    Snapshot(&'a std::path::Path, f64),
}

/// The particles of a snapshot file (`id, time, radius, x, y, z, vx, vy, vz, wx, wy, wz,
/// ...`).
fn snapshot(path: &std::path::Path) -> Particles {
    let text = std::fs::read_to_string(path).expect("read the snapshot");
    let mut p = Particles::default();
    for line in text.lines().skip(1) {
        let v: Vec<f64> = line
            .split(',')
            .map(|c| c.parse().expect("a number"))
            .collect();
        p.push_moving(
            v[2],
            DENSITY,
            [v[3], v[4], v[5]],
            [v[6], v[7], v[8]],
            [v[9], v[10], v[11]],
        );
    }
    p
}

fn scene(extra: Extra, start: Start, dlvo_every: u32) -> DemSolver {
    let mut params = params(extra);
    params.dlvo_every = dem::DlvoInterval::Steps(dlvo_every);
    let p = match start {
        Start::Random => {
            let mut p = random(
                &Region::new(DOMAIN, true),
                RADIUS,
                DENSITY,
                Amount::Count(COUNT),
                1,
            )
            .expect("the scene fits its box");
            let mut rng = dem::rng::Rng::new(9);
            for v in p.velocity.iter_mut() {
                *v = [
                    rng.uniform(-SPEED, SPEED),
                    rng.uniform(-SPEED, SPEED),
                    rng.uniform(-SPEED, SPEED),
                ];
            }
            p
        }
        Start::Snapshot(path, force_scale) => {
            if let Some(d) = &mut params.dlvo {
                d.force_scale = force_scale;
            }
            snapshot(path)
        }
    };
    let mut s = DemSolver::new(params, p).expect("valid parameters");
    s.set_timing(false);
    s.advance(WARM_UP);
    s
}

/// CPU time of this thread, s.
fn cpu_seconds() -> f64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap_or_default();
    s.split_whitespace()
        .next()
        .and_then(|v| v.parse::<u64>().ok())
        .map_or(f64::NAN, |ns| ns as f64 * 1e-9)
}

/// The LAMMPS data file (atom_style sphere) of the solver's present state.
fn lammps_data(s: &DemSolver) -> String {
    let p = s.particles();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "dem/benches/table1.rs: Table 1 agglomerated particle scene after {WARM_UP} steps\n"
    );
    let _ = writeln!(out, "{} atoms\n1 atom types\n", p.len());
    let _ = writeln!(out, "0 {:e} xlo xhi", DOMAIN[0]);
    let _ = writeln!(out, "0 {:e} ylo yhi", DOMAIN[1]);
    let _ = writeln!(out, "0 {:e} zlo zhi\n", DOMAIN[2]);
    let _ = writeln!(out, "Atoms # sphere\n");
    for i in 0..p.len() {
        let x = p.position[i];
        let _ = writeln!(
            out,
            "{} 1 {:e} {:e} {:e} {:e} {:e}",
            i + 1,
            2.0 * p.radius[i],
            DENSITY,
            x[0],
            x[1],
            x[2]
        );
    }
    let _ = writeln!(out, "\nVelocities\n");
    for i in 0..p.len() {
        let (v, w) = (p.velocity[i], p.angular_velocity[i]);
        let _ = writeln!(
            out,
            "{} {:e} {:e} {:e} {:e} {:e} {:e}",
            i + 1,
            v[0],
            v[1],
            v[2],
            w[0],
            w[1],
            w[2]
        );
    }
    out
}

/// The DLVO pair force (N, positive repulsive) and energy (J) against the centre distance,
/// as a LAMMPS `pair_style table` section, and the cut-off distance, m.
fn lammps_table(s: &DemSolver) -> (String, f64) {
    let m = s.dlvo().expect("the scene has DLVO forces");
    let r_red = dem::dlvo::reduced_radius(RADIUS, RADIUS);
    let cut = 2.0 * RADIUS + m.cutoff_gap;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# DLVO force of dem::Dlvo (water, pH 1.1; clamp 15 nm), equal spheres r = {RADIUS:e} m\n"
    );
    let _ = writeln!(out, "DLVO\nN {TABLE_POINTS}\n");
    for k in 0..TABLE_POINTS {
        let r = TABLE_INNER + (cut - TABLE_INNER) * k as f64 / (TABLE_POINTS - 1) as f64;
        let h = r - 2.0 * RADIUS;
        let _ = writeln!(
            out,
            "{} {:.12e} {:.12e} {:.12e}",
            k + 1,
            r,
            m.energy(h, r_red),
            m.force(h, r_red)
        );
    }
    (out, cut)
}

/// DLVO energy of all particle pairs (periodic in x and z), J: the pairs' part of
/// `DemDiagnostics::dlvo_energy`, which also holds the walls'.
fn pair_energy(s: &DemSolver) -> f64 {
    let m = s.dlvo().expect("the scene has DLVO forces");
    let p = s.particles();
    let mut e = 0.0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let mut d2 = 0.0;
            for (k, l) in DOMAIN.iter().enumerate() {
                let mut d = p.position[j][k] - p.position[i][k];
                if k != 1 {
                    d -= l * (d / l).round();
                }
                d2 += d * d;
            }
            let (ri, rj) = (p.radius[i], p.radius[j]);
            e += m.energy(d2.sqrt() - ri - rj, dem::dlvo::reduced_radius(ri, rj));
        }
    }
    e
}

fn main() {
    let mut args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    // `--snapshot FILE SCALE`: start from a coupled run's snapshot instead.
    let snap = args.iter().position(|a| a == "--snapshot").map(|k| {
        let file = std::path::PathBuf::from(args.get(k + 1).expect("--snapshot FILE SCALE"));
        let scale: f64 = args
            .get(k + 2)
            .and_then(|a| a.parse().ok())
            .expect("--snapshot FILE SCALE");
        args.drain(k..k + 3);
        (file, scale)
    });
    let start = snap
        .as_ref()
        .map_or(Start::Random, |(f, scale)| Start::Snapshot(f, *scale));
    // `--threads N`: the particle stages on N threads (the times are then the wall's).
    let threads = args.iter().position(|a| a == "--threads").map_or(1, |k| {
        let n = args
            .get(k + 1)
            .and_then(|a| a.parse().ok())
            .expect("--threads N");
        args.drain(k..k + 2);
        n
    });
    // `--dlvo-every K`: the DLVO forces every K steps, as the impulse of the interval.
    let dlvo_every = args
        .iter()
        .position(|a| a == "--dlvo-every")
        .map_or(1, |k| {
            let n = args
                .get(k + 1)
                .and_then(|a| a.parse().ok())
                .expect("--dlvo-every K");
            args.drain(k..k + 2);
            n
        });
    // `--plain-contacts`: the one-pair-at-a-time contact pass instead of the batched one;
    // `--avx2-contacts`: the batched one four pairs at a time.
    // `--lagged`: the parallel coupling scheme's lag correction (coupling.lag_drag_factor = 5
    // in water), its load set every 227 steps as a coupled run's fluid step does.
    let lagged = args
        .iter()
        .position(|a| a == "--lagged")
        .map(|k| args.remove(k))
        .is_some();
    let contact_level = ["--plain-contacts", "--avx2-contacts"]
        .into_iter()
        .zip([dem::ContactLevel::Baseline, dem::ContactLevel::Avx2])
        .find_map(|(flag, level)| {
            let k = args.iter().position(|a| a == flag)?;
            args.remove(k);
            Some(level)
        })
        .unwrap_or(dem::ContactLevel::Avx512);
    if let Some(k) = args.iter().position(|a| a == "--lammps") {
        let dir = std::path::PathBuf::from(args.get(k + 1).expect("--lammps DIR"));
        std::fs::create_dir_all(&dir).expect("create the folder");
        let s = scene(Extra::None, start, 1);
        std::fs::write(dir.join("table1.data"), lammps_data(&s)).expect("write the data");
        let (table, cut) = lammps_table(&s);
        std::fs::write(dir.join("dlvo.table"), table).expect("write the table");
        let d = s.diagnostics();
        let pairs = pair_energy(&s);
        println!(
            "wrote {}/table1.data ({} particles) and dlvo.table (cut-off {cut:e} m); \
             translational kinetic energy {:.7e} J (LAMMPS: ke), DLVO energy of the pairs \
             {pairs:.7e} J (LAMMPS: evdwl), with the walls' {:.7e} J",
            dir.display(),
            s.particles().len(),
            d.kinetic_energy_translational,
            d.dlvo_energy
        );
        return;
    }
    let num = |k: usize, d: usize| args.get(k).and_then(|a| a.parse().ok()).unwrap_or(d);
    let (reps, steps) = (num(0, 5), num(1, 5000));
    let extra = match args.get(2).map(String::as_str) {
        None => Extra::None,
        Some("rolling") => Extra::Rolling,
        Some("lubrication") => Extra::Lubrication { plain: false },
        Some("lubrication-plain") => Extra::Lubrication { plain: true },
        Some(other) => panic!("{other}: expected rolling, lubrication or lubrication-plain"),
    };
    let mut s = scene(extra, start, dlvo_every);
    s.set_threads(threads).expect("a thread count");
    let contact_level = s.set_contact_level(contact_level);
    let zero = vec![[0.0; 3]; s.particles().len()];
    if lagged {
        s.enable_lag_correction(5.0, 0.89e-3);
    }
    // `steps` steps, in fluid steps of 227 when lagged.
    let advance = |s: &mut DemSolver, steps: usize| {
        if !lagged {
            return s.advance(steps);
        }
        let mut left = steps;
        while left > 0 {
            s.set_lagged_load(&zero, &zero);
            s.advance(left.min(227));
            left -= left.min(227);
        }
    };
    let (mut wall, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        let (t0, c0) = (Instant::now(), cpu_seconds());
        advance(&mut s, steps);
        wall.push(t0.elapsed().as_secs_f64() * 1e6 / steps as f64);
        cpu.push((cpu_seconds() - c0) * 1e6 / steps as f64);
    }
    s.set_timing(true);
    s.reset_timers();
    advance(&mut s, steps);
    let t = s.timers();
    let per = |d: std::time::Duration| d.as_secs_f64() * 1e6 / t.steps as f64;
    let fmt = |v: &[f64]| {
        let min = v.iter().copied().fold(f64::INFINITY, f64::min);
        let list: Vec<String> = v.iter().map(|x| format!("{x:.1}")).collect();
        format!("[{}] min {min:.1}", list.join(" "))
    };
    let d = s.diagnostics();
    println!(
        "table1 scene{}{}, {} particles, {} listed pairs, {} touching, {} list builds, {} thread(s), DLVO every {} step(s), {} contact pass",
        match extra {
            Extra::None => "",
            Extra::Rolling => " with rolling resistance",
            Extra::Lubrication { plain: false } => " with lubrication",
            Extra::Lubrication { plain: true } => " with lubrication evaluated every step",
        },
        if lagged { ", lag correction" } else { "" },
        s.particles().len(),
        s.neighbour_list().pair_count(),
        d.overlap_count,
        d.neighbour_builds,
        s.threads(),
        s.dlvo_every(),
        match contact_level {
            dem::ContactLevel::Baseline => "plain",
            dem::ContactLevel::Avx2 => "AVX2",
            dem::ContactLevel::Avx512 => "AVX-512",
        }
    );
    println!("us per step, {reps} x {steps} steps: wall {}", fmt(&wall));
    println!("us per step, {reps} x {steps} steps: cpu  {}", fmt(&cpu));
    println!(
        "stages, us per step: neighbour {:.1}, contacts {:.1}, dlvo {:.1}, lubrication {:.1}, integration {:.1}, total {:.1}",
        per(t.neighbour),
        per(t.contacts),
        per(t.dlvo),
        per(t.lubrication),
        per(t.integration),
        per(t.total())
    );
}
