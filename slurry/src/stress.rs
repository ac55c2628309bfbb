//! `slurry stress [--out DIR] [--set KEY=VALUE ...]`: the stability stress suite. Every scene either runs stably
//! or is refused up front with the reason; a scene that starts and then fails, or runs but
//! breaks a stability criterion, fails the suite.
//!
//! Each scene is a short real run (`slurry run` as a child process, so a crash stays in its
//! folder) of a small base scene with a few keys changed. A run is stable when its
//! `summary.json` says ok and, over its whole time series:
//! - every sample is finite;
//! - the divergence after projection stays at round-off: max |div u| dt_fluid < 1e-10;
//! - the fluid's kinetic energy stays below twice that of the undisturbed Couette profile,
//!   `rho V (gamma_dot L)^2 / 24`;
//! - the particles' kinetic energy stays below `m_total U_wall^2` (each particle slower than
//!   about 1.4 wall speeds).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use slurry_scene::config::Config;

/// The base scene: 2 µm box, 16³ cells (dx = 0.125 µm, Table 1), silica of 0.54 µm in
/// ethylene glycol at 1e5 1/s, strain 0.03; φ = 0.05 unless a scene lists its particles.
pub(crate) const BASE: &str = r#"[domain]
size = [2e-6, 2e-6, 2e-6]
cells = [16, 16, 16]

[particles]
diameter = 0.54e-6
seed = 3

[time]
duration_strain = 0.03
average_from_strain = 0.0

[output]
fields = false
checkpoint_every = 0
"#;

/// One scene: a name, what it stresses, and the keys it changes.
struct Scene {
    name: &'static str,
    what: &'static str,
    sets: &'static [&'static str],
}

const BOX3: &str = "domain.size=[3e-6, 3e-6, 3e-6]";
const CELLS24: &str = "domain.cells=[24, 24, 24]";

const SCENES: &[Scene] = &[
    Scene {
        name: "baseline",
        what: "dispersed, φ = 0.05",
        sets: &[],
    },
    Scene {
        name: "dense_lattice",
        what: "φ = 0.45 on a simple cubic lattice (1 nm gaps)",
        sets: &[
            "domain.size=[2.75e-6, 2.75e-6, 2.75e-6]",
            "domain.cells=[22, 22, 22]",
            "particles.arrangement=\"lattice\"",
            "particles.volume_fraction=0.45",
        ],
    },
    Scene {
        name: "dense_random",
        what: "φ = 0.45, random placement",
        sets: &["particles.volume_fraction=0.45"],
    },
    // Below ~1.5e-20 J the attraction is under 1e-3 of the shear drag at 1e5 1/s and the
    // scene analysis switches it off (slurry_scene::analysis::dlvo): no stress at all.
    Scene {
        name: "strong_attraction",
        what: "ζ = −1 mV, Hamaker 5e-20 J (420× Table 1, 3.5× silica in water), φ = 0.2, 3 µm box",
        sets: &[
            BOX3,
            CELLS24,
            "dlvo.zeta_potential=-0.001",
            "dlvo.hamaker=5e-20",
            "particles.volume_fraction=0.2",
        ],
    },
    Scene {
        name: "attraction_reach_beyond_box",
        what: "the same attraction in the 2 µm box",
        sets: &["dlvo.zeta_potential=-0.001", "dlvo.hamaker=5e-20"],
    },
    Scene {
        name: "shear_near_cfl",
        what: "γ̇ = 3e7 1/s: dt_fluid at 87 % of the advective CFL bound",
        sets: &["shear.rate=3e7", "time.duration_strain=3.0"],
    },
    Scene {
        name: "shear_above_cfl",
        what: "γ̇ = 8e7 1/s with n = 9 fixed: above the CFL bound",
        sets: &[
            "shear.rate=8e7",
            "time.duration_strain=5.0",
            "time.subcycles=9",
        ],
    },
    Scene {
        name: "n_at_bound",
        what: "n = 9 given: the largest the particle response time allows",
        sets: &["time.subcycles=9"],
    },
    Scene {
        name: "n_above_bound",
        what: "n = 10 given: above the particle response time bound",
        sets: &["time.subcycles=10"],
    },
    Scene {
        name: "touching_walls",
        what: "particles 1 nm from each wall (and two in the middle)",
        sets: &[
            "particles.arrangement=\"list\"",
            "particles.positions=[[0.5e-6, 0.271e-6, 0.5e-6], [1.5e-6, 1.729e-6, 1.5e-6], [0.5e-6, 1e-6, 1.5e-6], [1.5e-6, 1e-6, 0.5e-6]]",
        ],
    },
    Scene {
        name: "overlapping",
        what: "two particles overlapping by 0.1 µm",
        sets: &[
            "particles.arrangement=\"list\"",
            "particles.positions=[[0.8e-6, 1e-6, 1e-6], [1.24e-6, 1e-6, 1e-6]]",
        ],
    },
    Scene {
        name: "density_ratio_near_1",
        what: "ρ_p = 1150 kg/m³, ρ_p/ρ_f = 1.03",
        sets: &["particles.density=1150.0"],
    },
    Scene {
        name: "small_for_grid",
        what: "d = 0.3 µm: d/Δ = 2.4",
        sets: &["particles.diameter=0.3e-6"],
    },
    Scene {
        name: "large_for_grid",
        what: "d = 1.2 µm: d/Δ = 9.6 (4 µm box, 32³)",
        sets: &[
            "domain.size=[4e-6, 4e-6, 4e-6]",
            "domain.cells=[32, 32, 32]",
            "particles.diameter=1.2e-6",
            "particles.volume_fraction=0.1",
        ],
    },
];

/// How a scene ended.
enum Outcome {
    Stable(String),
    Refused(String),
    Failed(String),
}

fn read_series(h5: &Path, name: &str) -> Result<Vec<f64>, String> {
    hdf5::File::open(h5)
        .and_then(|f| f.dataset(&format!("timeseries/{name}")))
        .and_then(|d| d.read_raw::<f64>())
        .map_err(|e| format!("{}: {name}: {e}", h5.display()))
}

/// The stability criteria of the module doc on a finished run, whose fluid step and
/// particle count its own `summary.json` gives.
pub(crate) fn judge(out: &Path, config: &Config) -> Result<String, String> {
    let text = std::fs::read_to_string(out.join("summary.json")).map_err(|e| e.to_string())?;
    let s: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    if s["status"] != "ok" {
        return Err(format!("status: {}", s["status"]));
    }
    let dt_fluid = s["dt_fluid_s"].as_f64().ok_or("no dt_fluid_s")?;
    let particle_count = s["particle_count"].as_u64().ok_or("no particle_count")?;
    let h5 = out.join("run.h5");
    let volume: f64 = config.domain.size.iter().product();
    let u_wall = 0.5 * config.shear.rate * config.domain.size[1];
    let ke_couette = config.fluid.density * volume * (2.0 * u_wall).powi(2) / 24.0;
    let d = config.particles.diameter;
    let m_total =
        particle_count as f64 * config.particles.density * std::f64::consts::PI / 6.0 * d.powi(3);
    let checks: [(&str, f64); 3] = [
        ("max_divergence", 1e-10 / dt_fluid),
        ("kinetic_energy_fluid", 2.0 * ke_couette),
        ("kinetic_energy_particles", m_total * u_wall * u_wall),
    ];
    let mut worst = Vec::new();
    for (name, bound) in checks {
        let v = read_series(&h5, name)?;
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("{name} is not finite at sample {i}"));
        }
        let max = v.iter().cloned().fold(0.0f64, f64::max);
        if max > bound {
            return Err(format!(
                "{name} reached {max:.3e}, above its bound {bound:.3e}"
            ));
        }
        worst.push(max / bound);
    }
    Ok(format!(
        "η_r = {:.4}, {} steps; worst fraction of each bound: divergence {:.0e}, fluid energy {:.2}, particle energy {:.2e}",
        s["relative_viscosity"].as_f64().unwrap_or(f64::NAN),
        s["fluid_steps"],
        worst[0],
        worst[1],
        worst[2]
    ))
}

/// Runs `slurry run BASE --out OUT --overwrite` with `sets` (and the environment `env`) as
/// a child process, so that a crash stays in its folder; returns its exit code and the
/// last line of its stderr that names an error or a failure, or why it could not start.
pub(crate) fn run_child(
    base: &Path,
    out: &Path,
    sets: &[String],
    env: &[(&str, &str)],
) -> Result<(Option<i32>, String), String> {
    let _ = std::fs::remove_dir_all(out);
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("slurry"));
    let mut cmd = Command::new(exe);
    cmd.envs(env.iter().copied())
        .arg("run")
        .arg(base)
        .arg("--out")
        .arg(out)
        .arg("--overwrite");
    for s in sets {
        cmd.args(["--set", s]);
    }
    let o = cmd
        .output()
        .map_err(|e| format!("cannot start slurry: {e}"))?;
    let stderr = String::from_utf8_lossy(&o.stderr);
    let last_error = stderr
        .lines()
        .rev()
        .find(|l| l.contains("error") || l.contains("failed"))
        .unwrap_or("")
        .trim_start_matches("slurry: ")
        .to_owned();
    Ok((o.status.code(), last_error))
}

/// Runs one scene: the base scene with `extra` (every scene's) and then the scene's keys.
fn run_scene(scene: &Scene, base: &Path, dir: &Path, extra: &[String]) -> Outcome {
    let out = dir.join(scene.name);
    let mut sets: Vec<String> = extra.to_vec();
    sets.extend(scene.sets.iter().map(|s| s.to_string()));
    let listed = sets.iter().any(|s| s.contains("\"list\""));
    if !listed
        && !sets
            .iter()
            .any(|s| s.starts_with("particles.volume_fraction"))
    {
        sets.push("particles.volume_fraction=0.05".into());
    }
    let (code, last_error) = match run_child(base, &out, &sets, &[]) {
        Ok(ended) => ended,
        Err(e) => return Outcome::Failed(e),
    };
    match code {
        Some(2) => Outcome::Refused(last_error),
        Some(0) => {
            let judged = Config::load(base, &sets)
                .map_err(|e| e.to_string())
                .and_then(|c| judge(&out, &c));
            match judged {
                Ok(detail) => Outcome::Stable(detail),
                Err(why) => Outcome::Failed(format!("unstable: {why}")),
            }
        }
        code => Outcome::Failed(format!("exit {code:?}: {last_error}")),
    }
}

/// Runs every scene into `dir`, each with the keys `extra` changed too (e.g.
/// `coupling.scheme="parallel"`); writes `dir/stress.md` (the table) and `dir/stress.csv`.
/// Exit 0 when every scene ran stably or was refused up front.
pub fn stress(dir: &Path, extra: &[String]) -> u8 {
    if let Err(e) = std::fs::create_dir_all(dir) {
        eprintln!("slurry: cannot create {}: {e}", dir.display());
        return crate::EXIT_CONFIG;
    }
    let base = dir.join("base.toml");
    if let Err(e) = std::fs::write(&base, BASE) {
        eprintln!("slurry: cannot write {}: {e}", base.display());
        return crate::EXIT_CONFIG;
    }
    // A bad --set would make every scene a refusal, which the suite counts as a pass.
    if let Err(e) = Config::load(&base, extra) {
        eprintln!("slurry: {e}");
        return crate::EXIT_CONFIG;
    }
    let mut md = String::from(
        "| scene | stresses | outcome | detail | wall time |\n|---|---|---|---|---|\n",
    );
    let mut csv = String::from("scene,outcome,wall_time_s,detail\n");
    let mut failed = 0;
    for scene in SCENES {
        let t0 = Instant::now();
        let outcome = run_scene(scene, &base, dir, extra);
        let secs = t0.elapsed().as_secs_f64();
        let (word, detail) = match &outcome {
            Outcome::Stable(d) => ("stable", d.clone()),
            Outcome::Refused(d) => ("refused", d.clone()),
            Outcome::Failed(d) => {
                failed += 1;
                ("FAILED", d.clone())
            }
        };
        println!("{word:<8} {:<28} ({secs:.1} s) {detail}", scene.name);
        md.push_str(&format!(
            "| `{}` | {} | {word} | {} | {secs:.1} s |\n",
            scene.name,
            scene.what,
            detail.replace('|', "/")
        ));
        csv.push_str(&format!(
            "{},{word},{secs:.2},\"{}\"\n",
            scene.name,
            detail.replace('"', "'")
        ));
    }
    let _ = std::fs::write(dir.join("stress.md"), md);
    let _ = std::fs::write(dir.join("stress.csv"), csv);
    println!(
        "{} scenes: {} failed; table in {}",
        SCENES.len(),
        failed,
        dir.join("stress.md").display()
    );
    if failed == 0 { 0 } else { crate::EXIT_FAILED }
}
