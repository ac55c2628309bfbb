//! Coupled runs of the bench: `slurry run` as a user runs it, and what the bench reads from
//! its `summary.json`; the scenes they run.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// What the bench reads from a coupled run's `summary.json`.
#[derive(Debug)]
pub(crate) struct Coupled {
    /// η_r and its standard error.
    pub(crate) eta: f64,
    pub(crate) stderr: f64,
    /// Volume fraction.
    pub(crate) phi: f64,
    /// Wall time of the whole run (launch included), s.
    pub(crate) wall: f64,
    /// The solvers' compute time, s: fluid, particles.
    pub(crate) compute: [f64; 2],
    /// CPU time of the run, s: user and system time of the `slurry run` process and of
    /// every solver process and thread it ran.
    pub(crate) cpu: f64,
    /// Seconds per stage (`summary.json` `timings_s.stages`), as `(role, stage, seconds)`
    /// with the stage names the solvers gave.
    pub(crate) stages: Vec<(String, String, f64)>,
    /// The fluid step's viscous diffusion number ν dt_f / Δ² (`summary.json`).
    pub(crate) diffusion: f64,
    /// The fluid step over the particle response time ρ_p d² / (18 μ), from the run's
    /// config.
    pub(crate) step_over_response: f64,
}

impl Coupled {
    /// Seconds of stage `stage` of `role` (`"fluid"` or `"dem"`); NaN if the run did not
    /// report it.
    pub(crate) fn stage(&self, (role, stage): (&str, &str)) -> f64 {
        self.stages
            .iter()
            .find(|(r, s, _)| r == role && s == stage)
            .map_or(f64::NAN, |(_, _, t)| *t)
    }
}

/// The fluid's advection and the particles' DLVO stage, as [`Coupled::stage`] takes them.
pub(crate) const STAGE_ADVECTION: (&str, &str) = ("fluid", "advection");
pub(crate) const STAGE_DLVO: (&str, &str) = ("dem", "dlvo");

pub(crate) fn coupled(dir: &Path, name: &str, sets: &[String]) -> Result<Coupled, String> {
    coupled_scene(dir, "dilute.toml", name, sets)
}

/// A coupled run of the scene `dir/scene`, or why it failed.
pub(crate) fn coupled_scene(
    dir: &Path,
    scene: &str,
    name: &str,
    sets: &[String],
) -> Result<Coupled, String> {
    let out = dir.join(name);
    let exe = std::env::current_exe().unwrap_or_else(|_| PathBuf::from("slurry"));
    let config = dir.join(scene);
    let t0 = Instant::now();
    let cpu0 = children_cpu_seconds();
    let mut cmd = Command::new(exe);
    cmd.arg("run")
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .arg("--overwrite");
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
    let c = &s["config"];
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let d = num(&c["particles"]["diameter"]);
    let tau_p = num(&c["particles"]["density"]) * d * d / (18.0 * num(&c["fluid"]["viscosity"]));
    Ok(Coupled {
        stages,
        diffusion: num(&s["physics"]["viscous_diffusion_number"]),
        step_over_response: f("dt_fluid_s") / tau_p,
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
pub(crate) fn children_cpu_seconds() -> f64 {
    // SAFETY: `getrusage` writes the struct it is given and nothing else.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `u` is a valid, writable `rusage`.
    if unsafe { libc::getrusage(libc::RUSAGE_CHILDREN, &mut u) } != 0 {
        return f64::NAN;
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + 1e-6 * t.tv_usec as f64;
    secs(u.ru_utime) + secs(u.ru_stime)
}

pub(crate) const DILUTE: &str = r#"# The bench's dilute slurry: silica in ethylene glycol at 1e5 1/s, 2 µm box.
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

/// The scene of the time-step curve: the dilute scene at φ = 0.2 (19 particles), where the
/// fluid step's bound (half the particle response time ρ_p d²/(18μ) = 1.93e-9 s) decides
/// and η_r moves with the step (docs/reliability.md § Time-step bounds).
pub(crate) const TIME_STEP: &str = r#"# The bench's time-step scene: silica in ethylene glycol at 1e5 1/s, 2 µm box, phi = 0.2.
[domain]
size = [2e-6, 2e-6, 2e-6]
cells = [16, 16, 16]

[particles]
diameter = 0.54e-6
volume_fraction = 0.2
seed = 3

[time]
duration_strain = 0.3
average_from_strain = 0.05

[output]
fields = false
checkpoint_every = 0
"#;

/// The scene of the scheme comparison: the paper's Fig. 6 dispersed water scene in its
/// reduced box (82 particles, n = 227 sub-steps).
pub(crate) const WATER: &str = include_str!("../../configs/fig6_dispersed_3um.toml");
