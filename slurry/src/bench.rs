//! `slurry bench [--out DIR] [--tolerance T] [--quick]`: run time against error for the
//! verification cases, over resolutions and time steps; writes `bench.csv`, `bench.png`
//! (error against wall time, the Pareto front of each case) and `bench.md` (per case the
//! fastest setting within the tolerance, and the issue's targets).
//!
//! Cases and their references:
//! - `couette_startup` (fluid alone): the start-up of plane Couette flow from rest against
//!   its series solution, max |u - u_exact| / U at t = 0.02 L²/ν;
//! - `taylor_green` (fluid alone, periodic): the kinetic energy decay exp(-4 ν k² t);
//! - `drag_array` (fluid + immersed boundary): simple cubic array, K against Zick & Homsy
//!   (1982) at φ = 0.125;
//! - `free_sphere_shear` (fluid + immersed boundary + the sphere's rotation): a torque-free
//!   sphere in plane Couette flow turns at -γ̇/2 (Jeffery 1922);
//! - `dilute_viscosity` (the coupled run, three processes): η_r of a dilute slurry (φ ≈ 0.05)
//!   against Einstein's 1 + 2.5 φ;
//! - `transport`: the same coupled run over `--transport local` (threads), for the cost of
//!   the process split;
//! - `scheme`: the Fig. 6 water scene (`configs/fig6_dispersed.toml`) with the serial and
//!   the parallel coupling scheme: wall time, and η_r against the serial scheme's;
//! - `skip_*`: each skip of the scene analysis (`slurry_scene::analysis`) against the same run
//!   computing everything: the time saved, and how far the answer moves (against its error
//!   bar for the approximations, bitwise for the exact skips).

use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use fluid::{FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, ViscousScheme, YBoundary};

/// One measured setting.
struct Row {
    case: &'static str,
    setting: String,
    wall_s: f64,
    /// Relative error against the reference (signed).
    error: f64,
    reference: &'static str,
}

fn couette_startup(ny: usize, diffusion: f64) -> Row {
    let (l, mu, rho, u) = (1e-6, 21e-3, 1113.0, 0.1);
    let nu = mu / rho;
    let dy = l / ny as f64;
    let p = FluidParams {
        size: [4.0 * dy, l, 4.0 * dy],
        cells: [4, ny, 4],
        y_boundary: YBoundary::Walls,
        wall_velocity: [-0.5 * u, 0.5 * u],
        density: rho,
        viscosity: mu,
        body_force: [0.0; 3],
        viscous: ViscousScheme::CrankNicolson,
        advection: true,
    };
    let t0 = Instant::now();
    let mut s = FluidSolver::new(&p).expect("valid parameters");
    let t_end = 0.02 * l * l / nu;
    let steps = (t_end / (diffusion * dy * dy / nu)).round().max(1.0) as usize;
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        s.step(dt).expect("stable");
    }
    let wall = t0.elapsed().as_secs_f64();
    // u = U (y/L - 1/2) + sum over even n of (2U / n pi) sin(n pi y / L) exp(-nu (n pi / L)^2 t)
    let exact = |y: f64| {
        let mut w = 0.0;
        for n in (2..400).step_by(2) {
            let k = n as f64 * PI / l;
            w += 2.0 * u / (n as f64 * PI) * (k * y).sin() * (-nu * k * k * t_end).exp();
        }
        u * (y / l - 0.5) + w
    };
    let mut err: f64 = 0.0;
    for j in 0..ny {
        let y = (j as f64 + 0.5) * dy;
        err = err.max((s.u()[s.grid().index(0, j, 0)] - exact(y)).abs() / u);
    }
    Row {
        case: "couette_startup",
        setting: format!("ny = {ny}, nu dt/dy^2 = {diffusion} ({steps} steps)"),
        wall_s: wall,
        error: err,
        reference: "series solution of the start-up",
    }
}

fn taylor_green(n: usize, diffusion: f64) -> Row {
    let (l, mu, rho, u0) = (1e-6, 21e-3, 1113.0, 0.01);
    let nu = mu / rho;
    let h = l / n as f64;
    let p = FluidParams {
        size: [l, l, 4.0 * h],
        cells: [n, n, 4],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: rho,
        viscosity: mu,
        body_force: [0.0; 3],
        viscous: ViscousScheme::CrankNicolson,
        advection: true,
    };
    let k = 2.0 * PI / l;
    let t0 = Instant::now();
    let mut s = FluidSolver::new(&p).expect("valid parameters");
    s.set_velocity(
        |x| u0 * (k * x[0]).sin() * (k * x[1]).cos(),
        |x| -u0 * (k * x[0]).cos() * (k * x[1]).sin(),
        |_| 0.0,
    );
    let energy = |s: &FluidSolver| s.u().iter().chain(s.v()).map(|v| v * v).sum::<f64>();
    let e0 = energy(&s);
    let t_end = 1.0 / (2.0 * nu * k * k);
    let steps = (t_end / (diffusion * h * h / nu)).round().max(1.0) as usize;
    let dt = t_end / steps as f64;
    for _ in 0..steps {
        s.step(dt).expect("stable");
    }
    let wall = t0.elapsed().as_secs_f64();
    let want = (-4.0 * nu * k * k * t_end).exp();
    Row {
        case: "taylor_green",
        setting: format!("{n}^2 x 4, nu dt/h^2 = {diffusion} ({steps} steps)"),
        wall_s: wall,
        error: energy(&s) / e0 / want - 1.0,
        reference: "kinetic energy decay exp(-4 nu k^2 t)",
    }
}

fn drag_array(n: usize) -> Row {
    let (phi, k_zh, g) = (0.125, 4.292, 1e-3);
    let p = FluidParams {
        size: [1.0; 3],
        cells: [n; 3],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: 1.0,
        viscosity: 1.0,
        body_force: [g, 0.0, 0.0],
        viscous: ViscousScheme::AdamsBashforth2,
        advection: true,
    };
    let a = (3.0 * phi / (4.0 * PI)).cbrt();
    let h = 1.0 / n as f64;
    let t0 = Instant::now();
    let mut s = FluidSolver::new(&p).expect("valid parameters");
    let mut ibm = Kajishima2001Ibm::new(&p, 1, a, IbmParams::default()).expect("valid IBM");
    let c = ((n / 2) as f64 + 0.5) * h;
    ibm.spheres_mut()[0].position = [c; 3];
    ibm.spheres_mut()[0].radius = a;
    // Started near the answer (only the converged value matters); converged when the
    // slowest viscous mode's remaining change is below 1e-5 of U.
    let u_start = g / (6.0 * PI * a * k_zh);
    s.set_velocity(|_| u_start, |_| 0.0, |_| 0.0);
    let dt = 0.08 * h * h;
    let n_slow = 1.0 / (4.0 * PI * PI) / dt;
    let mean = |s: &FluidSolver| s.u().iter().sum::<f64>() / s.u().len() as f64;
    let mut u_old = mean(&s);
    for it in 1..=40_000 {
        ibm.step(&mut s, dt).expect("stable");
        let u = mean(&s);
        if it > 2 && n_slow * ((u - u_old) / u).abs() < 1e-5 {
            break;
        }
        u_old = u;
    }
    let k = g / (6.0 * PI * a * mean(&s));
    Row {
        case: "drag_array",
        setting: format!("d/h = {:.1} ({n}^3)", 2.0 * a / h),
        wall_s: t0.elapsed().as_secs_f64(),
        error: k / k_zh - 1.0,
        reference: "Zick & Homsy (1982) at phi = 0.125",
    }
}

/// A torque-free sphere at the centre of a plane Couette cell (fluid + immersed boundary;
/// its rotation integrated from the IBM torque, I dω/dt = T): it turns with the fluid at
/// ω_z = -γ̇/2 (Jeffery 1922, unbounded Stokes flow; the walls 2.5 radii away slow it a
/// little, part of the error). The sphere's radius is a sixth of the gap; `n` cells.
fn free_sphere(n: usize) -> Row {
    let gamma = 1e-2; // 1/s: Re = gamma a^2 / nu ~ 3e-4
    let h = 1.0 / n as f64;
    let a = 1.0 / 6.0;
    let t0 = Instant::now();
    let (mut s, mut ibm) =
        fluid::scenes::sphere_in_unit_couette(n, gamma, a, ViscousScheme::CrankNicolson)
            .expect("valid scene");
    // Density 10: the rotational relaxation time rho_p a^2 / (15 mu) = 0.019 is several
    // steps, so the explicit update of omega is stable; the steady rate does not depend on it.
    let inertia = 0.4 * 10.0 * 4.0 / 3.0 * PI * a.powi(5);
    let dt = h * h; // nu dt / h^2 = 1
    // Ten channel viscous times (Ly^2 / (pi^2 nu)) and 50 rotational relaxation times.
    let steps = (1.0 / dt).ceil() as usize;
    let mut omega = 0.0;
    for _ in 0..steps {
        ibm.step(&mut s, dt).expect("stable step");
        omega += dt * ibm.loads()[0].torque[2] / inertia;
        ibm.spheres_mut()[0].angular_velocity = [0.0, 0.0, omega];
    }
    Row {
        case: "free_sphere_shear",
        setting: format!("d/h = {:.0} ({n}^3), {steps} steps", 2.0 * a / h),
        wall_s: t0.elapsed().as_secs_f64(),
        error: omega / (-0.5 * gamma) - 1.0,
        reference: "omega = -gamma_dot / 2 (Jeffery 1922; unbounded)",
    }
}

/// What the bench reads from a coupled run's `summary.json`.
struct Coupled {
    /// η_r and its standard error.
    eta: f64,
    stderr: f64,
    /// Volume fraction.
    phi: f64,
    /// Wall time of the whole run (launch included), s.
    wall: f64,
    /// The solvers' compute time, s: fluid, particles.
    compute: [f64; 2],
    /// CPU time of the run, s: user and system time of the `slurry run` process and of
    /// every solver process and thread it ran.
    cpu: f64,
    /// Seconds per stage (`summary.json` `timings_s.stages`), as `(role, stage, seconds)`
    /// with the stage names the solvers gave.
    stages: Vec<(String, String, f64)>,
}

impl Coupled {
    /// Seconds of stage `stage` of `role` (`"fluid"` or `"dem"`); NaN if the run did not
    /// report it.
    fn stage(&self, (role, stage): (&str, &str)) -> f64 {
        self.stages
            .iter()
            .find(|(r, s, _)| r == role && s == stage)
            .map_or(f64::NAN, |(_, _, t)| *t)
    }
}

/// The fluid's advection and the particles' DLVO stage, as [`Coupled::stage`] takes them.
const STAGE_ADVECTION: (&str, &str) = ("fluid", "advection");
const STAGE_DLVO: (&str, &str) = ("dem", "dlvo");

/// Rounds of the two speed comparisons (transport and scheme) in the full bench: this VM's
/// speed drifts by 10-20 % within minutes, more than the 5 % a target resolves, so each
/// comparison is made of pairs run back to back and judged on the median pair's ratio.
const ROUNDS: usize = 5;

/// Pairs per speed comparison: [`ROUNDS`], or one for `--quick`.
fn rounds(quick: bool) -> usize {
    if quick { 1 } else { ROUNDS }
}

/// `rounds` pairs of runs `(a(r), b(r))`, one after the other, in the order run (of the
/// first failure, its message).
fn alternated(
    rounds: usize,
    mut a: impl FnMut(usize) -> Result<Coupled, String>,
    mut b: impl FnMut(usize) -> Result<Coupled, String>,
) -> Result<Vec<(Coupled, Coupled)>, String> {
    (0..rounds).map(|r| Ok((a(r)?, b(r)?))).collect()
}

/// The pair of the median `ratio` (the upper one of an even count; `pairs` not empty).
fn median_pair(
    pairs: &[(Coupled, Coupled)],
    ratio: impl Fn(&Coupled, &Coupled) -> f64,
) -> &(Coupled, Coupled) {
    let mut order: Vec<&(Coupled, Coupled)> = pairs.iter().collect();
    order.sort_by(|x, y| ratio(&x.0, &x.1).total_cmp(&ratio(&y.0, &y.1)));
    order[order.len() / 2]
}

/// The ratios of the `pairs` (in the order run) as "1.71, 1.76, 1.80".
fn ratios(pairs: &[(Coupled, Coupled)], ratio: impl Fn(&Coupled, &Coupled) -> f64) -> String {
    pairs
        .iter()
        .map(|(a, b)| format!("{:.3}", ratio(a, b)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A coupled run of the dilute scene, or why it failed.
fn coupled(dir: &Path, name: &str, sets: &[String]) -> Result<Coupled, String> {
    coupled_scene(dir, "dilute.toml", name, sets)
}

/// A coupled run of the scene `dir/scene`, or why it failed.
fn coupled_scene(dir: &Path, scene: &str, name: &str, sets: &[String]) -> Result<Coupled, String> {
    let out = dir.join(name);
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("slurry"));
    let config = dir.join(scene);
    let t0 = Instant::now();
    let cpu0 = children_cpu_seconds();
    let mut cmd = Command::new(exe);
    cmd.arg("run").arg(&config).arg("--out").arg(&out);
    for s in sets {
        if let Some(t) = s.strip_prefix("--transport=") {
            cmd.args(["--transport", t]);
        } else {
            cmd.args(["--set", s]);
        }
    }
    let o = cmd.output().map_err(|e| e.to_string())?;
    let wall = t0.elapsed().as_secs_f64();
    let cpu = children_cpu_seconds() - cpu0;
    if !o.status.success() {
        return Err(String::from_utf8_lossy(&o.stderr)
            .lines()
            .last()
            .unwrap_or("")
            .to_owned());
    }
    let text = std::fs::read_to_string(out.join("summary.json")).map_err(|e| e.to_string())?;
    let s: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let f = |k: &str| s[k].as_f64().unwrap_or(f64::NAN);
    let t = |k: &str| s["timings_s"][k].as_f64().unwrap_or(f64::NAN);
    let mut stages = Vec::new();
    for role in ["fluid", "dem"] {
        if let Some(named) = s["timings_s"]["stages"][role].as_object() {
            for (name, t) in named {
                let t = t.as_f64().unwrap_or(f64::NAN);
                stages.push((role.to_owned(), name.clone(), t));
            }
        }
    }
    Ok(Coupled {
        stages,
        eta: f("relative_viscosity"),
        stderr: f("relative_viscosity_stderr"),
        phi: f("volume_fraction"),
        wall,
        compute: [t("fluid_compute"), t("dem_compute")],
        cpu,
    })
}

/// User and system time (s) of this process's children that have ended and been waited for,
/// with their own waited-for children (`getrusage(RUSAGE_CHILDREN)`): a `slurry run` waits
/// for its solvers, so their time is in its own.
fn children_cpu_seconds() -> f64 {
    // SAFETY: `getrusage` writes the struct it is given and nothing else.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `u` is a valid, writable `rusage`.
    if unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) } != 0 {
        return f64::NAN;
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + 1e-6 * t.tv_usec as f64;
    secs(u.ru_utime) + secs(u.ru_stime)
}

/// One skip of the scene analysis measured: the scene with the skip (`with`) against the
/// same scene computing everything (`full`): a row (wall time with the skip, the relative
/// change of η_r as its error) and a line for `bench.md`.
/// `stage` indexes [`Coupled::stages`]: the stage the skip removes, whose own time is the
/// saving (the wall times of two runs differ by a few percent anyway on this VM).
fn skip_row(
    case: &'static str,
    what: &str,
    stage: (&str, &str),
    with: &Coupled,
    full: &Coupled,
    reference: &'static str,
) -> (Row, String) {
    let change = with.eta / full.eta - 1.0;
    let bar = with.stderr.max(full.stderr) / full.eta;
    let line = format!(
        "{what}: the stage took {:.3} s of {:.2} s compute and takes {:.3} s; wall {:.2} s -> {:.2} s ({:+.1} %); eta_r {:.6} -> {:.6} ({change:+.1e}), error bar {bar:.1e}: {}",
        full.stage(stage),
        full.compute[0] + full.compute[1],
        with.stage(stage),
        full.wall,
        with.wall,
        100.0 * (with.wall / full.wall - 1.0),
        full.eta,
        with.eta,
        if change.abs() < bar {
            "moves less than its error bar"
        } else {
            "MOVES MORE THAN ITS ERROR BAR"
        }
    );
    let row = Row {
        case,
        setting: what.to_owned(),
        wall_s: with.wall,
        error: change,
        reference,
    };
    (row, line)
}

/// The exact torque skip of the particle solver alone: a frictionless sheared slurry
/// (`dem run` physics, no fluid) stepped with and without the angular integration. The
/// trajectories must agree bit for bit; returns the row and a line for `bench.md`.
fn skip_torque() -> Result<(Row, String), String> {
    use slurry_scene::config::Config;
    let mut c = Config::default();
    c.particles.volume_fraction = Some(0.2);
    c.contact.friction = 0.0;
    let u = c.shear.rate * c.domain.size[1];
    let steps = 20_000;
    let mut run = |skip: bool| -> Result<(f64, Vec<[f64; 3]>, bool), String> {
        c.analysis.skip_unneeded = skip;
        let mut s = dem_program::process::build(&c, [-0.5 * u, 0.5 * u], c.time.dt_particle, true)
            .map_err(|e| e.to_string())?;
        let t0 = Instant::now();
        s.advance(steps);
        let wall = t0.elapsed().as_secs_f64();
        let p = s.particles();
        let state = p.position.iter().chain(&p.velocity).copied().collect();
        Ok((wall, state, s.params().rotation))
    };
    // Alternating, best of three each (the first run also warms the caches).
    let (mut full_s, full, rot_full) = run(false)?;
    let (mut with_s, with, rot_with) = run(true)?;
    for _ in 0..2 {
        full_s = full_s.min(run(false)?.0);
        with_s = with_s.min(run(true)?.0);
    }
    if !rot_full || rot_with {
        return Err("the torque skip did not switch as expected".into());
    }
    let equal = full
        .iter()
        .flatten()
        .zip(with.iter().flatten())
        .all(|(a, b)| a.to_bits() == b.to_bits());
    let n = full.len() / 2;
    let line = format!(
        "torque (dem alone, {n} frictionless particles, {steps} steps, best of 3): {full_s:.3} s -> {with_s:.3} s ({:+.1} %); positions and velocities {}",
        100.0 * (with_s / full_s - 1.0),
        if equal { "bitwise equal" } else { "DIFFER" }
    );
    let row = Row {
        case: "skip_torque",
        setting: format!("dem alone, {n} frictionless particles, {steps} steps"),
        wall_s: with_s,
        error: if equal { 0.0 } else { f64::NAN },
        reference: "the same steps with the angular integration",
    };
    Ok((row, line))
}

const DILUTE: &str = r#"# The bench's dilute slurry: silica in ethylene glycol at 1e5 1/s, 2 µm box.
[domain]
size = [2e-6, 2e-6, 2e-6]
cells = [16, 16, 16]

[particles]
diameter = 0.54e-6
count = 5
seed = 3

[time]
duration_strain = 0.3
average_from_strain = 0.05

[output]
fields = false
checkpoint_every = 0
"#;

/// The scene of the scheme comparison: the paper's Fig. 6 water scene as shipped.
const WATER: &str = include_str!("../../configs/fig6_dispersed.toml");

/// The serial and the parallel scheme on the Fig. 6 water scene (n = 227 sub-steps: the
/// particles are a third of the compute there): two rows and the target's line.
fn schemes(dir: &Path, quick: bool) -> (Vec<Row>, String) {
    let strain = if quick { "0.1" } else { "0.5" };
    let sets = |scheme: &str| {
        vec![
            format!("coupling.scheme=\"{scheme}\""),
            format!("time.duration_strain={strain}"),
            "time.average_from_strain=0.02".to_owned(),
        ]
    };
    let speed_up = |serial: &Coupled, parallel: &Coupled| serial.wall / parallel.wall;
    let rounds = rounds(quick);
    let run = |scheme: &str, r: usize| {
        coupled_scene(
            dir,
            "water.toml",
            &format!("scheme_{scheme}_{r}"),
            &sets(scheme),
        )
    };
    let pairs = match alternated(rounds, |r| run("serial", r), |r| run("parallel", r)) {
        Ok(pairs) => pairs,
        Err(e) => return (Vec::new(), format!("the scheme comparison failed: {e}")),
    };
    let setting = |scheme: &str, r: usize| {
        format!(
            "fig6_dispersed (82 particles, n = 227), strain {strain}, {scheme}, pair {}",
            r + 1
        )
    };
    let mut rows = Vec::new();
    for (r, (serial, parallel)) in pairs.iter().enumerate() {
        rows.push(Row {
            case: "scheme",
            setting: setting("serial", r),
            wall_s: serial.wall,
            error: 0.0,
            reference: "the serial scheme",
        });
        rows.push(Row {
            case: "scheme",
            setting: setting("parallel", r),
            wall_s: parallel.wall,
            error: parallel.eta / serial.eta - 1.0,
            reference: "the serial scheme",
        });
    }
    let (serial, parallel) = median_pair(&pairs, speed_up);
    // The bound of the cores: no run finishes before its CPU time spread over all of them.
    // The serial run already keeps more than one core busy (the fluid's threads), so a
    // scheme that does the same work gains at most cores x serial wall / its CPU time.
    let [f, d] = serial.compute;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let line = format!(
        "serial {:.2} s against parallel {:.2} s: {:.2}x (target >= 1.7; the median of {} pairs run back to back, in the order run: {}); eta_r {:.4} +- {:.1e} against {:.4} +- {:.1e}, {:.2} error bars apart; the particles take {:.0} % of the serial compute ({d:.2} s of {:.2} s); the serial run used {:.2} CPU-s ({:.2} cores busy), the parallel one {:.2} CPU-s, so on {cores} cores it cannot finish in less than {:.2} s: at most {:.2}x with that work (its spin-waits included)",
        serial.wall,
        parallel.wall,
        speed_up(serial, parallel),
        pairs.len(),
        ratios(&pairs, speed_up),
        serial.eta,
        serial.stderr,
        parallel.eta,
        parallel.stderr,
        (parallel.eta - serial.eta).abs() / serial.stderr.max(parallel.stderr),
        100.0 * d / (f + d),
        f + d,
        serial.cpu,
        serial.cpu / serial.wall,
        parallel.cpu,
        parallel.cpu / cores,
        serial.wall * cores / parallel.cpu,
    );
    (rows, line)
}

/// Runs the bench into `dir`; `tolerance` is the relative error a setting must meet.
pub fn bench(dir: &Path, tolerance: f64, quick: bool) -> u8 {
    if let Err(e) = std::fs::create_dir_all(dir)
        .and_then(|()| std::fs::write(dir.join("dilute.toml"), DILUTE))
        .and_then(|()| std::fs::write(dir.join("water.toml"), WATER))
    {
        eprintln!("slurry: cannot write into {}: {e}", dir.display());
        return crate::EXIT_CONFIG;
    }
    let mut rows = Vec::new();
    let say = |r: Row, rows: &mut Vec<Row>| {
        println!(
            "{:<18} {:<40} {:>8.2} s  error {:+.3e}",
            r.case, r.setting, r.wall_s, r.error
        );
        rows.push(r);
    };
    let (ny, diff): (&[usize], &[f64]) = if quick {
        (&[16, 32], &[0.5, 4.0])
    } else {
        (&[16, 32, 64], &[0.25, 1.0, 4.0])
    };
    for &n in ny {
        for &d in diff {
            say(couette_startup(n, d), &mut rows);
        }
    }
    let tg: &[usize] = if quick { &[16, 32] } else { &[16, 32, 64] };
    for &n in tg {
        for &d in diff {
            say(taylor_green(n, d), &mut rows);
        }
    }
    let drag: &[usize] = if quick { &[10] } else { &[10, 16, 26] };
    for &n in drag {
        say(drag_array(n), &mut rows);
    }
    let free: &[usize] = if quick { &[12] } else { &[12, 18, 24] };
    for &n in free {
        say(free_sphere(n), &mut rows);
    }
    // The coupled scene over resolution and sub-cycling (n = 9 is the auto choice).
    let mut settings: Vec<(String, Vec<String>)> = vec![("16^3, n = 9".into(), vec![])];
    if !quick {
        settings.push(("16^3, n = 4".into(), vec!["time.subcycles=4".into()]));
        settings.push((
            "24^3 (d/dx 6.5), n = 9".into(),
            vec!["domain.cells=[24, 24, 24]".into()],
        ));
    }
    let mut dilute_ok: Option<(f64, f64)> = None;
    for (i, (name, sets)) in settings.iter().enumerate() {
        match coupled(dir, &format!("dilute_{i}"), sets) {
            Ok(Coupled { eta, phi, wall, .. }) => {
                let einstein = 1.0 + 2.5 * phi;
                let err = eta / einstein - 1.0;
                if err.abs() <= 0.03 && wall < 60.0 && dilute_ok.is_none() {
                    dilute_ok = Some((err, wall));
                }
                say(
                    Row {
                        case: "dilute_viscosity",
                        setting: format!("{name}, phi = {phi:.4}"),
                        wall_s: wall,
                        error: err,
                        reference: "Einstein 1 + 2.5 phi",
                    },
                    &mut rows,
                );
            }
            Err(e) => eprintln!("slurry: bench: dilute {name} failed: {e}"),
        }
    }
    // The dilute case's first setting over shared memory, each run just before its twin
    // over local threads.
    let rounds = rounds(quick);
    let by_wall = |shm: &Coupled, local: &Coupled| shm.wall / local.wall;
    let pairs = alternated(
        rounds,
        |r| coupled(dir, &format!("dilute_shm_{r}"), &[]),
        |r| {
            coupled(
                dir,
                &format!("dilute_local_{r}"),
                &["--transport=local".to_owned()],
            )
        },
    );
    let transport_line = match pairs {
        Ok(pairs) => {
            for (r, (shm, local)) in pairs.iter().enumerate() {
                say(
                    Row {
                        case: "transport",
                        setting: format!("16^3, n = 9, --transport local, pair {}", r + 1),
                        wall_s: local.wall,
                        error: local.eta / shm.eta - 1.0,
                        reference: "the same run over shared memory",
                    },
                    &mut rows,
                );
            }
            let (shm, local) = median_pair(&pairs, by_wall);
            let spread = pairs
                .iter()
                .map(|(a, b)| (b.eta / a.eta - 1.0).abs())
                .fold(0.0, f64::max);
            format!(
                "three processes (shm) {:.2} s against threads (local) {:.2} s: ratio {:.3} (target <= 1.05; the median of {} pairs run back to back, in the order run: {}); eta_r equal to {spread:.1e}",
                shm.wall,
                local.wall,
                by_wall(shm, local),
                pairs.len(),
                ratios(&pairs, by_wall),
            )
        }
        Err(e) => format!("the transport comparison failed: {e}"),
    };

    let (scheme_rows, scheme_line) = schemes(dir, quick);
    for r in scheme_rows {
        say(r, &mut rows);
    }
    // The skips of the scene analysis, each against the same run computing everything.
    let mut skip_lines = Vec::new();
    if !quick {
        let on = |sets: &[&str]| sets.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        type Pair = (
            &'static str,
            &'static str,
            (&'static str, &'static str),
            Vec<String>,
            Vec<String>,
            &'static str,
        );
        let pairs: [Pair; 2] = [
            (
                "skip_advection",
                "advection (Stokes mode, auto)",
                STAGE_ADVECTION,
                vec![],
                on(&["fluid.advection=\"on\""]),
                "the same run with fluid.advection = \"on\"",
            ),
            (
                "skip_dlvo",
                "DLVO (zeta 5 mV: negligible)",
                STAGE_DLVO,
                on(&["dlvo.zeta_potential=-0.005", "fluid.advection=\"off\""]),
                on(&[
                    "dlvo.zeta_potential=-0.005",
                    "fluid.advection=\"off\"",
                    "analysis.skip_unneeded=false",
                ]),
                "the same run with the DLVO forces evaluated",
            ),
        ];
        for (case, what, stage, with, full, reference) in pairs {
            match (
                coupled(dir, &format!("{case}_with"), &with),
                coupled(dir, &format!("{case}_full"), &full),
            ) {
                (Ok(w), Ok(f)) => {
                    let (row, line) = skip_row(case, what, stage, &w, &f, reference);
                    say(row, &mut rows);
                    skip_lines.push(line);
                }
                (Err(e), _) | (_, Err(e)) => {
                    eprintln!("slurry: bench: {case} failed: {e}");
                    skip_lines.push(format!("{what}: failed: {e}"));
                }
            }
        }
        match skip_torque() {
            Ok((row, line)) => {
                say(row, &mut rows);
                skip_lines.push(line);
            }
            Err(e) => skip_lines.push(format!("torque: failed: {e}")),
        }
        skip_lines.push(
            "contact search (one particle: no pair exists): exact, nothing to measure beyond the list's bookkeeping; pinned by a dem unit test".into(),
        );
    }
    // The tables.
    let mut csv = String::from("case,setting,wall_time_s,error,reference,meets_tolerance\n");
    for r in &rows {
        csv.push_str(&format!(
            "{},\"{}\",{:.4},{:.6e},\"{}\",{}\n",
            r.case,
            r.setting,
            r.wall_s,
            r.error,
            r.reference,
            r.error.abs() <= tolerance
        ));
    }
    let mut md = format!(
        "Fastest setting within {tolerance} (relative error) per case:\n\n| case | fastest setting within the tolerance | wall time | error |\n|---|---|---|---|\n"
    );
    let mut cases: Vec<&str> = rows.iter().map(|r| r.case).collect();
    cases.dedup();
    for case in &cases {
        let best = rows
            .iter()
            .filter(|r| r.case == *case && r.error.abs() <= tolerance)
            .min_by(|a, b| a.wall_s.total_cmp(&b.wall_s));
        match best {
            Some(r) => md.push_str(&format!(
                "| {case} | {} | {:.2} s | {:+.2e} |\n",
                r.setting, r.wall_s, r.error
            )),
            None => md.push_str(&format!("| {case} | none meets it | | |\n")),
        }
    }
    md.push_str(&format!(
        "\nTargets (issue 7):\n- {transport_line}\n- dilute viscosity within 3 % of Einstein in under 60 s: {}\n- parallel scheme at least 1.7x faster than serial at equal error: {scheme_line}\n",
        match dilute_ok {
            Some((e, w)) => format!("met ({:+.2} % in {w:.1} s)", 100.0 * e),
            None => "not met".into(),
        },
    ));
    if !skip_lines.is_empty() {
        md.push_str(
            "\nSkips of the scene analysis (each against the same run computing everything):\n",
        );
        for l in &skip_lines {
            md.push_str(&format!("- {l}\n"));
        }
    }
    let points: Vec<(String, Vec<(f64, f64)>)> = cases
        .iter()
        .filter(|c| !["transport", "scheme"].contains(*c) && !c.starts_with("skip_"))
        .map(|c| {
            (
                c.to_string(),
                rows.iter()
                    .filter(|r| r.case == *c)
                    .map(|r| (r.wall_s, r.error.abs().max(1e-16)))
                    .collect(),
            )
        })
        .collect();
    let written = std::fs::write(dir.join("bench.csv"), csv)
        .and_then(|()| std::fs::write(dir.join("bench.md"), &md))
        .map_err(|e| e.to_string())
        .and_then(|()| crate::plot::pareto_plot(&dir.join("bench.png"), &points));
    print!("\n{md}");
    match written {
        Ok(()) => {
            println!("written: {}/bench.csv, bench.md, bench.png", dir.display());
            0
        }
        Err(e) => {
            eprintln!("slurry: {e}");
            crate::EXIT_FAILED
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A run of wall time `wall` (s); the rest does not matter to the pairs.
    fn run(wall: f64) -> Coupled {
        Coupled {
            eta: 1.0,
            stderr: 0.0,
            phi: 0.0,
            wall,
            compute: [0.0; 2],
            cpu: 0.0,
            stages: Vec::new(),
        }
    }

    /// The pairs keep the order they ran in, the median pair is picked by its ratio (the
    /// tenth session's bench numbered the pairs after sorting them), and a failing run ends
    /// the comparison with its message.
    #[test]
    fn pairs_run_alternated_in_order_and_the_median_is_by_ratio() {
        let walls = [(6.0, 3.0), (6.0, 4.0), (6.0, 2.0), (6.0, 5.0), (6.0, 3.5)];
        let mut order = Vec::new();
        let pairs = alternated(
            walls.len(),
            |r| {
                order.push(format!("a{r}"));
                Ok(run(walls[r].0))
            },
            |r| Ok(run(walls[r].1)),
        )
        .unwrap();
        assert_eq!(order, ["a0", "a1", "a2", "a3", "a4"]);
        let speed_up = |a: &Coupled, b: &Coupled| a.wall / b.wall;
        assert_eq!(
            ratios(&pairs, speed_up),
            "2.000, 1.500, 3.000, 1.200, 1.714"
        );
        let (a, b) = median_pair(&pairs, speed_up);
        assert_eq!((a.wall, b.wall), (6.0, 3.5));
        let failed = alternated(
            3,
            |r| Ok(run(r as f64)),
            |r| {
                if r == 1 {
                    Err("run 1 failed".into())
                } else {
                    Ok(run(1.0))
                }
            },
        );
        assert_eq!(failed.err().as_deref(), Some("run 1 failed"));
        assert_eq!(rounds(true), 1);
        assert_eq!(rounds(false), ROUNDS);
    }
}
