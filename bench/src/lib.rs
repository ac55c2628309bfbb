//! `slurry-bench`, the engine of `slurry bench [--out DIR] [--tolerance T] [--quick]`: run time against error for the
//! verification cases, over resolutions and time steps; writes `bench.csv`, `bench.png`
//! (error against wall time, the Pareto front of each case) and `bench.md` (per case the
//! fastest setting within the tolerance, and the speed targets).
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
//! - `time_step`: the time-step error curve, η_r of a φ = 0.2 slurry against the smallest
//!   step's, each fluid step given by its viscous diffusion number ν dt_f/Δ² (which sets the
//!   error of the in-turn forcing of overlapping bands; the default summed forcing is flat,
//!   docs/reliability.md § The fluid step's error) and its fraction of the particle response
//!   time (which sets the automatic step);
//! - `transport`: the same coupled run over `--transport local` (threads), for the cost of
//!   the process split;
//! - `scheme`: the Fig. 6 water scene (`configs/fig6_dispersed_3um.toml`) with the serial and
//!   the parallel coupling scheme: wall time, and η_r against the serial scheme's;
//! - `scheme_aggregating` (with `--aggregating`): Table 1's agglomerated scene by seed: the
//!   parallel scheme against the serial one with the same drag response (the lag alone), and
//!   both schemes against the serial scheme at a quarter of the fluid step, and the serial
//!   scheme with the DLVO forces every few particle steps (`dlvo.evaluate_every = "auto"`)
//!   against every step;
//! - `skip_*`: each skip of the scene analysis (`slurry_scene::analysis`) against the same run
//!   computing everything: the time saved, and how far the answer moves (against its error
//!   bar for the approximations, bitwise for the exact skips).

//!
//! A crate of its own (not published) so that the `slurry` program stays one file per
//! command; it runs the `slurry` binary it is linked into for the coupled cases.

mod coupled;
mod pairs;
mod schemes;
mod skips;
mod verification;

use std::path::Path;

pub(crate) use coupled::*;
pub(crate) use pairs::*;
pub(crate) use schemes::*;
pub(crate) use skips::*;
pub(crate) use verification::*;

/// Exit code of an output folder that cannot be written.
pub const EXIT_CONFIG: u8 = 2;
/// Exit code of a bench whose results could not be written.
pub const EXIT_FAILED: u8 = 1;

/// Draws the Pareto plot (error against wall time, one series per case) into a file.
pub type PlotFn = dyn Fn(&Path, &[(String, Vec<(f64, f64)>)]) -> Result<(), String>;

/// One measured setting.
pub(crate) struct Row {
    pub(crate) case: &'static str,
    pub(crate) setting: String,
    pub(crate) wall_s: f64,
    /// Relative error against the reference (signed).
    pub(crate) error: f64,
    pub(crate) reference: String,
}

/// The optional comparison of the schemes on Table 1's agglomerated scene
/// (`slurry bench --aggregating`): seeds, and the strain of each run.
#[derive(Debug, Clone, Copy)]
pub struct Aggregating {
    /// Particle seeds, each run with both schemes and the reference.
    pub seeds: u64,
    /// Strain of each run.
    pub strain: f64,
}

/// Runs the bench into `dir`; `tolerance` is the relative error a setting must meet;
/// `aggregating` adds the schemes on Table 1's agglomerated scene.
pub fn bench(
    dir: &Path,
    tolerance: f64,
    quick: bool,
    aggregating: Option<Aggregating>,
    plot: &PlotFn,
) -> u8 {
    if let Err(e) = std::fs::create_dir_all(dir)
        .and_then(|()| std::fs::write(dir.join("dilute.toml"), DILUTE))
        .and_then(|()| std::fs::write(dir.join("water.toml"), WATER))
        .and_then(|()| std::fs::write(dir.join("time_step.toml"), TIME_STEP))
    {
        eprintln!("slurry: cannot write into {}: {e}", dir.display());
        return EXIT_CONFIG;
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
                        reference: "Einstein 1 + 2.5 phi".into(),
                    },
                    &mut rows,
                );
            }
            Err(e) => eprintln!("slurry: bench: dilute {name} failed: {e}"),
        }
    }
    // The time-step error curve: the fluid step at n particle steps of 1e-10 s (n = 9 is the
    // auto choice), η_r against the smallest step's; each step given by its viscous
    // diffusion number ν dt_f / Δ², which sets the in-turn forcing's error
    // (docs/reliability.md), and as a fraction of the particle response time τ_p, which sets
    // the automatic step.
    let steps: &[usize] = if quick { &[4, 9] } else { &[2, 4, 9] };
    let mut curve = Vec::new();
    for &n in steps {
        let sets = [format!("time.subcycles={n}")];
        match coupled_scene(dir, "time_step.toml", &format!("time_step_{n}"), &sets) {
            Ok(c) => curve.push((n, c)),
            Err(e) => eprintln!("slurry: bench: time step n = {n} failed: {e}"),
        }
    }
    let step_name = |c: &Coupled| {
        format!(
            "nu dt/dx^2 = {:.2} ({:.2} tau_p)",
            c.diffusion, c.step_over_response
        )
    };
    let mut time_line = String::from("not measured");
    if let Some(((_, finest), rest)) = curve.split_first() {
        let points: Vec<String> = rest
            .iter()
            .map(|(_, c)| {
                format!(
                    "{} {:+.2} %",
                    step_name(c),
                    100.0 * (c.eta / finest.eta - 1.0)
                )
            })
            .collect();
        time_line = format!(
            "{} against {} (eta_r {:.4} +- {:.1e}; the automatic step is n = 9)",
            points.join(", "),
            step_name(finest),
            finest.eta,
            finest.stderr
        );
        let reference = format!("the same run at {}", step_name(finest));
        for (n, c) in rest {
            say(
                Row {
                    case: "time_step",
                    setting: format!("{} (n = {n}), phi = {:.3}", step_name(c), c.phi),
                    wall_s: c.wall,
                    error: c.eta / finest.eta - 1.0,
                    reference: reference.clone(),
                },
                &mut rows,
            );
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
                        reference: "the same run over shared memory".into(),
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
    let aggregating_line = aggregating.map(|a| {
        let (agg_rows, line) = aggregating_schemes(dir, a.seeds, a.strain);
        for r in agg_rows {
            say(r, &mut rows);
        }
        line
    });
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
        "\nTargets:\n- {transport_line}\n- dilute viscosity within 3 % of Einstein in under 60 s: {}\n- parallel scheme at least 1.7x faster than serial at equal error: {scheme_line}\n{}\nTime-step error curve (phi = 0.2; the fluid step's viscous diffusion number nu dt/dx^2 sets the error of the in-turn forcing of overlapping bands, its fraction of the particle response time tau_p the automatic step: docs/reliability.md): {time_line}\n",
        match dilute_ok {
            Some((e, w)) => format!("met ({:+.2} % in {w:.1} s)", 100.0 * e),
            None => "not met".into(),
        },
        aggregating_line.map_or(String::new(), |l| format!(
            "- the schemes on an aggregating scene: {l}\n"
        )),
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
        .filter(|c| {
            !["transport", "scheme", "scheme_aggregating"].contains(*c) && !c.starts_with("skip_")
        })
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
        .and_then(|()| plot(&dir.join("bench.png"), &points));
    print!("\n{md}");
    match written {
        Ok(()) => {
            println!("written: {}/bench.csv, bench.md, bench.png", dir.display());
            0
        }
        Err(e) => {
            eprintln!("slurry: {e}");
            EXIT_FAILED
        }
    }
}
