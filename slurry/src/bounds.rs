//! `slurry stress --bounds [--out DIR]`: where the time-step bounds really lie. For each
//! bound the plan and the particle solver enforce (the particle response time and the
//! advective CFL on the fluid step; the contact spring and the DLVO stiffness on the
//! particle step), a scene in which that bound is the tightest runs at a series of steps,
//! from under the one in use to several times the bound, each to strain 1 or more, with
//! the refusals that guard every other run switched off ([`slurry_kit::unguarded`]). A
//! run is unstable when it stops on a non-finite value, an overlap past half a radius or
//! an energy past the stability suite's bounds ([`crate::stress`]); for each stable one
//! the table gives η_r and its departure from the smallest step's. Writes DIR/bounds.md
//! and DIR/bounds.csv; not part of `make test` (about eight minutes here).
//!
//! The DLVO stiffness bound has no study: with Table 1's contact stiffness it is looser
//! than the contact spring's by a factor of 100 or more in every scene the similarity
//! rule admits, and a scene built to make it the tightest (forces × 1e5, a soft contact)
//! is wrecked by its start at any step (`docs/reliability.md`).

use std::path::Path;
use std::time::Instant;

use slurry_scene::config::Config;

use crate::stress::{BASE, judge, run_child};

/// One bound's study: the scene that makes it the tightest, and the steps to run.
struct Study {
    bound: &'static str,
    what: &'static str,
    /// The step in use, as a fraction of the bound (the safety factor), for the table.
    in_use: f64,
    /// The bound, s (the plan's or the particle solver's value for this scene, as
    /// `slurry check` prints it).
    bound_s: f64,
    sets: &'static [&'static str],
    /// Per run: the step's fraction of the bound and the keys that set it.
    steps: &'static [(f64, &'static [&'static str])],
}

const BOX3: &str = "domain.size=[3e-6, 3e-6, 3e-6]";
const CELLS24: &str = "domain.cells=[24, 24, 24]";
const WATER: [&str; 2] = ["fluid.density=997.0", "fluid.viscosity=0.89e-3"];
const WATER_DLVO: [&str; 4] = [
    "dlvo.hamaker=1.42e-20",
    "dlvo.zeta_potential=-0.01",
    "dlvo.ionic_strength=0.079",
    "dlvo.relative_permittivity=78.4",
];

const STUDIES: &[Study] = &[
    Study {
        bound: "particle response time",
        what: "dt_fluid against τ_p = ρ_p d²/(18 μ): ethylene glycol, φ = 0.2, 1e5 1/s, 3 µm box (65 particles)",
        in_use: 0.5,
        bound_s: 1.9286e-9,
        sets: &[
            BOX3,
            CELLS24,
            "particles.volume_fraction=0.2",
            "time.duration_strain=1.0",
            "time.average_from_strain=0.2",
        ],
        steps: &[
            (0.207, &["time.subcycles=4"]),
            (0.467, &["time.subcycles=9"]),
            (0.622, &["time.subcycles=12"]),
            (0.778, &["time.subcycles=15"]),
            (0.985, &["time.subcycles=19"]),
            (1.97, &["time.subcycles=38"]),
            (3.99, &["time.subcycles=77"]),
            (7.99, &["time.subcycles=154"]),
        ],
    },
    Study {
        bound: "advective CFL",
        what: "dt_fluid against 0.5 Δ / (2 max|u_wall|): water, φ = 0.1, 1e7 1/s (gap Reynolds number 25, advection on), no DLVO, 3 µm box, strain 5",
        in_use: 1.0,
        bound_s: 2.0833e-9,
        sets: &[
            BOX3,
            CELLS24,
            WATER[0],
            WATER[1],
            "dlvo.enabled=false",
            "shear.rate=1e7",
            "particles.volume_fraction=0.1",
            "time.duration_strain=5.0",
            "time.average_from_strain=1.0",
        ],
        steps: &[
            (0.48, &["time.subcycles=10"]),
            (0.96, &["time.subcycles=20"]),
            (1.92, &["time.subcycles=40"]),
            (3.84, &["time.subcycles=80"]),
            (7.68, &["time.subcycles=160"]),
        ],
    },
    Study {
        bound: "contact spring",
        what: "dt_particle against the step the plan and the particle solver accept for the normal spring (Table 1's kn), √(m*/kn), half velocity Verlet's limit 2/ω: water at pH 1.1, φ = 0.25, 1e4 1/s (Ma = 8.6: collisions and contacts), the fluid step held at 2.24e-8 s",
        in_use: 0.44,
        bound_s: 2.27e-10,
        sets: &[
            BOX3,
            CELLS24,
            WATER[0],
            WATER[1],
            WATER_DLVO[0],
            WATER_DLVO[1],
            WATER_DLVO[2],
            WATER_DLVO[3],
            "shear.rate=1e4",
            "particles.volume_fraction=0.25",
            "time.duration_strain=1.0",
            "time.average_from_strain=0.2",
        ],
        steps: &[
            (0.22, &["time.dt_particle=5e-11", "time.subcycles=448"]),
            (0.44, &["time.dt_particle=1e-10", "time.subcycles=224"]),
            (0.88, &["time.dt_particle=2e-10", "time.subcycles=112"]),
            (1.76, &["time.dt_particle=4e-10", "time.subcycles=56"]),
            (3.52, &["time.dt_particle=8e-10", "time.subcycles=28"]),
        ],
    },
];

/// How one run ended: η_r and detail when stable, the reason when not.
enum Ended {
    Stable(f64, String),
    Unstable(String),
}

/// Runs `sets` on the base scene into `out` with the time-step guards off.
fn run(base: &Path, out: &Path, sets: &[String]) -> Ended {
    let (code, last_error) = match run_child(base, out, sets, &[(slurry_kit::unguarded::ENV, "1")])
    {
        Ok(ended) => ended,
        Err(e) => return Ended::Unstable(e),
    };
    if code != Some(0) {
        return Ended::Unstable(format!("exit {code:?}: {last_error}"));
    }
    let judged = Config::load(base, sets)
        .map_err(|e| e.to_string())
        .and_then(|c| judge(out, &c));
    match (judged, read_eta(out)) {
        (Ok(detail), Ok(eta)) => Ended::Stable(eta, detail),
        (Err(why), _) | (_, Err(why)) => Ended::Unstable(why),
    }
}

fn read_eta(out: &Path) -> Result<f64, String> {
    let text = std::fs::read_to_string(out.join("summary.json")).map_err(|e| e.to_string())?;
    let s: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    s["relative_viscosity"]
        .as_f64()
        .filter(|v| v.is_finite())
        .ok_or_else(|| "no finite relative_viscosity".into())
}

/// Runs every study into `dir`; writes `dir/bounds.md` and `dir/bounds.csv`. Exit 0 when
/// every step at or below the one in use ran stably (the guards' margin holds).
pub fn bounds(dir: &Path) -> u8 {
    if let Err(e) = std::fs::create_dir_all(dir) {
        eprintln!("slurry: cannot create {}: {e}", dir.display());
        return crate::EXIT_CONFIG;
    }
    let base = dir.join("base.toml");
    if let Err(e) = std::fs::write(&base, BASE) {
        eprintln!("slurry: cannot write {}: {e}", base.display());
        return crate::EXIT_CONFIG;
    }
    let mut md = String::from(
        "| bound | step / bound | step (s) | outcome | η_r | η_r against the smallest step | wall time |\n|---|---|---|---|---|---|---|\n",
    );
    let mut csv = String::from(
        "bound,step_over_bound,step_s,outcome,eta_r,eta_r_departure,wall_time_s,detail\n",
    );
    let mut failed = 0;
    for study in STUDIES {
        println!("{} ({}): {}", study.bound, study.in_use, study.what);
        let mut reference: Option<f64> = None;
        for (k, (fraction, keys)) in study.steps.iter().enumerate() {
            let mut sets: Vec<String> = study.sets.iter().map(|s| s.to_string()).collect();
            sets.extend(keys.iter().map(|s| s.to_string()));
            let name = format!("{}_{k}", study.bound.replace(' ', "_"));
            let t0 = Instant::now();
            let ended = run(&base, &dir.join(&name), &sets);
            let secs = t0.elapsed().as_secs_f64();
            let step = fraction * study.bound_s;
            let (word, eta, departure, detail) = match &ended {
                Ended::Stable(eta, detail) => {
                    let r = *reference.get_or_insert(*eta);
                    let dep = eta / r - 1.0;
                    (
                        "stable",
                        format!("{eta:.4}"),
                        format!("{:+.2} %", 100.0 * dep),
                        detail.clone(),
                    )
                }
                Ended::Unstable(why) => {
                    if *fraction <= study.in_use * (1.0 + 1e-3) {
                        failed += 1;
                    }
                    ("unstable", String::new(), String::new(), why.clone())
                }
            };
            println!(
                "  {fraction:>5.2} x bound ({step:.3e} s): {word:<8} {eta:>7} {departure:>9}  ({secs:.1} s) {detail}"
            );
            md.push_str(&format!(
                "| {} | {fraction:.2} | {step:.3e} | {word} | {eta} | {departure} | {secs:.0} s |\n",
                study.bound
            ));
            csv.push_str(&format!(
                "{},{fraction},{step:e},{word},{eta},{departure},{secs:.1},\"{}\"\n",
                study.bound,
                detail.replace('"', "'")
            ));
        }
    }
    let _ = std::fs::write(dir.join("bounds.md"), md);
    let _ = std::fs::write(dir.join("bounds.csv"), csv);
    println!(
        "{} bounds studied; {failed} unstable at or below the step in use; table in {}",
        STUDIES.len(),
        dir.join("bounds.md").display()
    );
    if failed == 0 { 0 } else { crate::EXIT_FAILED }
}
