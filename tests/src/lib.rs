//! Helpers of the end-to-end tests: they run the real programs (`slurry`,
//! `dem`, `fluid`) from the build folder, as a user runs them.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The folder holding the built programs (`target/release` beside the test
/// executable's `deps/`).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(|deps| deps.parent())
        .expect("target folder")
        .to_owned()
}

/// Path of a built program; fails with the command that builds it.
pub fn bin(name: &str) -> PathBuf {
    let p = bin_dir().join(name);
    assert!(
        p.is_file(),
        "{} is not built: run `cargo build --release` (or `make test`, which does) first",
        p.display()
    );
    p
}

/// The particle snapshots `slurry export` wrote into `export`, in step order: each a row per
/// particle of its CSV columns (id, time, radius, x, y, z, v (3), w (3), the fluid's force
/// (3), its torque (3)).
pub fn exported_snapshots(export: &Path) -> Vec<Vec<Vec<f64>>> {
    let mut files: Vec<_> = std::fs::read_dir(export)
        .expect("the export folder")
        .map(|e| e.expect("a folder entry").path())
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            name.starts_with("particles_") && name.ends_with(".csv")
        })
        .collect();
    files.sort();
    files
        .iter()
        .map(|f| {
            std::fs::read_to_string(f)
                .expect("a snapshot")
                .lines()
                .skip(1)
                .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
                .collect()
        })
        .collect()
}

/// A fresh, empty scratch folder under the target folder.
pub fn scratch(name: &str) -> PathBuf {
    let dir = bin_dir().join("e2e-scratch").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// A small real scene: 2 µm box, 16³ cells (dx = 0.125 µm as in Table 1),
/// 5 silica particles of 0.54 µm in ethylene glycol at 1e5 1/s. `extra` is
/// appended (TOML) and may override tables' keys through `--set` instead.
pub fn tiny_config(dir: &Path, duration_strain: f64, extra: &str) -> PathBuf {
    let text = format!(
        r#"[domain]
size = [2e-6, 2e-6, 2e-6]
cells = [16, 16, 16]

[particles]
diameter = 0.54e-6
count = 5
seed = 3

[time]
duration_strain = {duration_strain}
average_from_strain = 0.0

[output]
snapshot_every_strain = 0.02
{extra}
"#
    );
    write_config(dir, "scene.toml", &text)
}

/// A small dense scene in water (Table 1's "Aggregation" fluid): 2 µm box, 16³ cells,
/// φ = 0.25 (24 particles of 0.54 µm) at 1e4 1/s, default DLVO. The particle response time
/// sets n = 227 sub-steps per fluid step of 2.27e-8 s; the particles' coupling to the flow
/// is stiff enough that the parallel scheme's uncorrected lag blows up. `extra` is appended
/// to the `[output]` table.
pub fn water_config(dir: &Path, duration_strain: f64, extra: &str) -> PathBuf {
    let text = format!(
        r#"[domain]
size = [2e-6, 2e-6, 2e-6]
cells = [16, 16, 16]

[fluid]
density = 997.0
viscosity = 0.89e-3

[shear]
rate = 1e4

[particles]
diameter = 0.54e-6
volume_fraction = 0.25
seed = 1

[time]
duration_strain = {duration_strain}
average_from_strain = 0.02

[output]
{extra}
"#
    );
    write_config(dir, "water.toml", &text)
}

/// Writes `text` to `dir/name` and returns the path.
fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write config");
    path
}

/// `slurry run CONFIG --out OUT --transport TRANSPORT --set ...`, which must succeed and
/// leave no shared memory behind; returns its `summary.json`.
pub fn run_ok(config: &Path, out: &Path, transport: &str, sets: &[&str]) -> serde_json::Value {
    run_ok_logged(config, out, transport, sets).0
}

/// [`run_ok`], also returning what the run printed on stderr.
pub fn run_ok_logged(
    config: &Path,
    out: &Path,
    transport: &str,
    sets: &[&str],
) -> (serde_json::Value, String) {
    let mut args = vec![
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--transport",
        transport,
    ];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = slurry(&args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "slurry run failed: {stderr}");
    let s = summary(out);
    let run_id = s["run_id"].as_str().expect("run_id in summary").to_owned();
    assert!(
        leftovers(&run_id).is_empty(),
        "left behind: {:?}",
        leftovers(&run_id)
    );
    (s, stderr.into_owned())
}

/// Runs a built program (`slurry`, `dem`, `fluid`) with `args`.
pub fn program(name: &str, args: &[&str]) -> Output {
    Command::new(bin(name))
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("start {name}: {e}"))
}

/// Runs `slurry` with `args` and returns its output.
pub fn slurry(args: &[&str]) -> Output {
    program("slurry", args)
}

/// Runs `slurry run CONFIG --out OUT` and `args` with a fault planted by the solvers'
/// `SLURRY_FAULT` (e.g. `fluid-nan@250`), and returns its output.
pub fn slurry_run_with_fault(config: &Path, out: &Path, args: &[&str], fault: &str) -> Output {
    Command::new(bin("slurry"))
        .args([
            "run",
            &config.display().to_string(),
            "--out",
            &out.display().to_string(),
        ])
        .args(args)
        .env("SLURRY_FAULT", fault)
        .output()
        .unwrap_or_else(|e| panic!("start slurry: {e}"))
}

/// Asserts that none of `pids` is alive and that the run left nothing in
/// /dev/shm or its iceoryx2 folder.
pub fn assert_run_gone(run_id: &str, pids: &[i32]) {
    for pid in pids {
        assert!(
            !alive(*pid),
            "process {pid} is still alive after the run ended"
        );
    }
    assert!(
        leftovers(run_id).is_empty(),
        "left behind: {:?}",
        leftovers(run_id)
    );
}

/// Reads `DIR/summary.json`.
pub fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json exists");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

/// Shared-memory files and iceoryx2 folders that a run left behind.
pub fn leftovers(run_id: &str) -> Vec<PathBuf> {
    let prefix = format!("slurry_{run_id}_");
    let mut found: Vec<PathBuf> = std::fs::read_dir("/dev/shm")
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
        .collect();
    let root = Path::new("/tmp/slurry-iox2").join(run_id);
    if root.exists() {
        found.push(root);
    }
    found
}

/// The run id `slurry` printed on stderr (`slurry: run <id>: ...`).
pub fn run_id_from(stderr: &str) -> Option<String> {
    stderr
        .lines()
        .find_map(|l| l.strip_prefix("slurry: run "))
        .and_then(|rest| rest.split(':').next())
        .map(str::to_owned)
}

/// Whether a process exists (and is not a zombie).
pub fn alive(pid: i32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// The contract keys of `summary.json`.
pub const SUMMARY_KEYS: [&str; 16] = [
    "relative_viscosity",
    "relative_viscosity_stderr",
    "apparent_viscosity",
    "mean_shear_rate",
    "volume_fraction",
    "particle_count",
    "wall_time_s",
    "fluid_steps",
    "particle_steps",
    "mean_coordination_number",
    "status",
    "config",
    "mason_number",
    "stokes_number",
    "reynolds_number",
    "stationary",
];

/// Starts `slurry ARGS` with stderr drained in the background; returns the child, its run
/// id, and the pids of (coupler, dem, fluid) once all three exist.
pub fn spawn_slurry(args: &[&str]) -> (Child, String, Vec<i32>) {
    let mut child = Command::new(bin("slurry"))
        .args(args)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .expect("start slurry");
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    // The run line may follow a note about a crashed run's shared memory removed first.
    let mut seen = Vec::new();
    let run_id = loop {
        let line = lines.next().expect("a run line").unwrap();
        if let Some(id) = run_id_from(&line) {
            break id;
        }
        seen.push(line);
        assert!(seen.len() < 10, "no run id in {seen:?}");
    };
    // Keep draining stderr so slurry never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    let pid_file = Path::new("/tmp/slurry-iox2").join(&run_id).join("pids");
    let start = Instant::now();
    let pids = loop {
        let pids: Vec<i32> = std::fs::read_to_string(&pid_file)
            .unwrap_or_default()
            .split_whitespace()
            .filter_map(|p| p.parse().ok())
            .collect();
        if pids.len() == 3 {
            break pids;
        }
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "solvers did not start: {pids:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    (child, run_id, pids)
}

/// Waits for `child` to exit (killing it and failing after `limit`).
pub fn wait_exit(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("slurry did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}
