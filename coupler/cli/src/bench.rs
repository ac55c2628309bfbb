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
//! - `dilute_viscosity` (the coupled run, three processes): η_r of a dilute slurry (φ ≈ 0.05)
//!   against Einstein's 1 + 2.5 φ;
//! - `transport`: the same coupled run over `--transport local` (threads), for the cost of
//!   the process split.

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

/// A coupled run of the dilute scene: (η_r, φ, wall seconds), or why it failed.
fn coupled(dir: &Path, name: &str, sets: &[String]) -> Result<(f64, f64, f64), String> {
    let out = dir.join(name);
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("slurry"));
    let config = dir.join("dilute.toml");
    let t0 = Instant::now();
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
    Ok((f("relative_viscosity"), f("volume_fraction"), wall))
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

/// Runs the bench into `dir`; `tolerance` is the relative error a setting must meet.
pub fn bench(dir: &Path, tolerance: f64, quick: bool) -> u8 {
    if let Err(e) =
        std::fs::create_dir_all(dir).and_then(|()| std::fs::write(dir.join("dilute.toml"), DILUTE))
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
    // The coupled scene over resolution and sub-cycling (n = 9 is the auto choice).
    let mut settings: Vec<(String, Vec<String>)> = vec![("16^3, n = 9".into(), vec![])];
    if !quick {
        settings.push(("16^3, n = 4".into(), vec!["time.subcycles=4".into()]));
        settings.push((
            "24^3 (d/dx 6.5), n = 9".into(),
            vec!["domain.cells=[24, 24, 24]".into()],
        ));
    }
    let mut shm_wall = f64::NAN;
    let mut shm_eta = f64::NAN;
    let mut dilute_ok: Option<(f64, f64)> = None;
    for (i, (name, sets)) in settings.iter().enumerate() {
        match coupled(dir, &format!("dilute_{i}"), sets) {
            Ok((eta, phi, wall)) => {
                let einstein = 1.0 + 2.5 * phi;
                let err = eta / einstein - 1.0;
                if i == 0 {
                    (shm_wall, shm_eta) = (wall, eta);
                }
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
    let local = coupled(dir, "dilute_local", &["--transport=local".to_owned()]);
    let transport_line = match local {
        Ok((eta, _, wall)) => {
            say(
                Row {
                    case: "transport",
                    setting: "16^3, n = 9, --transport local".into(),
                    wall_s: wall,
                    error: eta / shm_eta - 1.0,
                    reference: "the same run over shared memory",
                },
                &mut rows,
            );
            format!(
                "three processes (shm) {shm_wall:.2} s against threads (local) {wall:.2} s: ratio {:.3} (target <= 1.05); eta_r equal to {:.1e}",
                shm_wall / wall,
                (eta / shm_eta - 1.0).abs()
            )
        }
        Err(e) => format!("the local-transport run failed: {e}"),
    };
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
        "\nTargets (issue 7):\n- {transport_line}\n- dilute viscosity within 3 % of Einstein in under 60 s: {}\n- parallel scheme at least 1.7x faster than serial at equal error: not measurable (the parallel scheme is refused: unstable with this coupling, docs/performance.md)\n",
        match dilute_ok {
            Some((e, w)) => format!("met ({:+.2} % in {w:.1} s)", 100.0 * e),
            None => "not met".into(),
        }
    ));
    let points: Vec<(String, Vec<(f64, f64)>)> = cases
        .iter()
        .filter(|c| **c != "transport")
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
