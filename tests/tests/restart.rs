//! Reliability contracts: a run stopped by SIGTERM and resumed, or killed again
//! and again with SIGKILL and resumed each time, ends bitwise where the uninterrupted run
//! ends; the same config gives the same bits whatever the thread count; a NaN is reported
//! with its stage and cell and the last good checkpoint is kept.
//!
//! "Bitwise" is checked on every `summary.json` value except the wall-clock ones, and on
//! every dataset of `run.h5` (with the particle and field files it links), compared as the
//! bits of f64.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use slurry_tests::*;

/// The scene of the restart tests: the tiny scene over strain 2.5 (27 778 fluid steps),
/// checkpoints every 40 steps; long enough that 20 kills at 50-950 ms after each start land
/// before the end, with a margin for faster solvers and machines (at strain 1.5 the run
/// could finish after 18).
fn long_config(dir: &Path) -> PathBuf {
    tiny_config(dir, 2.5, "checkpoint_every = 40\n")
}

/// The uninterrupted run all others are compared with (run once per test binary).
fn reference() -> &'static (PathBuf, serde_json::Value) {
    static REF: OnceLock<(PathBuf, serde_json::Value)> = OnceLock::new();
    REF.get_or_init(|| {
        let dir = scratch("restart_reference");
        let out = dir.join("out");
        let s = run_ok(&long_config(&dir), &out, "shm", &[]);
        (out, s)
    })
}

/// Keys of `summary.json` that are not physics: wall-clock time, ids, how the run went.
const NOT_PHYSICS: [&str; 5] = [
    "wall_time_s",
    "timings_s",
    "run_id",
    "checkpoint",
    "transport",
];

fn assert_same_physics(a: &serde_json::Value, b: &serde_json::Value, what: &str) {
    let (a, b) = (a.as_object().unwrap(), b.as_object().unwrap());
    for (k, v) in a {
        if NOT_PHYSICS.contains(&k.as_str()) {
            continue;
        }
        // JSON numbers print the shortest text that reads back the same f64: equal text is
        // equal bits.
        assert_eq!(Some(v), b.get(k), "{what}: summary.json '{k}' differs");
    }
}

/// Every dataset under `group` (following external links), as f64 bits, by path.
fn datasets(group: &hdf5::Group, prefix: &str, into: &mut BTreeMap<String, Vec<u64>>) {
    for name in group.member_names().unwrap() {
        let path = format!("{prefix}/{name}");
        if let Ok(g) = group.group(&name) {
            datasets(&g, &path, into);
        } else if let Ok(d) = group.dataset(&name) {
            // Text (the config) and the provenance differ legitimately between runs.
            if let Ok(v) = d.read_raw::<f64>() {
                into.insert(path, v.iter().map(|x| x.to_bits()).collect());
            }
        }
    }
}

fn h5_bits(out: &Path) -> BTreeMap<String, Vec<u64>> {
    let f = hdf5::File::open(out.join("run.h5")).expect("run.h5");
    let mut m = BTreeMap::new();
    datasets(&f, "", &mut m);
    // Wall-clock seconds per stage are not physics.
    m.retain(|k, _| !k.starts_with("/timings"));
    m
}

/// `b`'s datasets are bitwise `a`'s: the same names, the same bits. With `partial_snapshots`
/// `b` may lack snapshots that `a` has (a snapshot file damaged by a kill and set aside),
/// but the final snapshot and every time series must be there.
fn assert_same_datasets(a: &Path, b: &Path, what: &str, partial_snapshots: bool) {
    let (da, db) = (h5_bits(a), h5_bits(b));
    assert!(
        da.keys().any(|k| k.starts_with("/particles/")),
        "{what}: no particle snapshots"
    );
    assert!(
        da.keys().any(|k| k.starts_with("/fields/")),
        "{what}: no field snapshots"
    );
    let last = |prefix: &str| da.keys().filter(|k| k.starts_with(prefix)).max().cloned();
    let finals = [last("/particles/"), last("/fields/")];
    for (k, v) in &da {
        match db.get(k) {
            Some(w) => assert!(v == w, "{what}: dataset {k} differs"),
            None if partial_snapshots
                && !k.starts_with("/timeseries")
                && !finals.contains(&Some(k.clone())) => {}
            None => panic!("{what}: dataset {k} is missing"),
        }
    }
    assert!(
        db.keys().all(|k| da.contains_key(k)),
        "{what}: extra datasets"
    );
}

/// `slurry run CONFIG --out OUT`, started (see [`spawn_slurry`]).
fn start_run(config: &Path, out: &Path) -> (Child, String, Vec<i32>) {
    spawn_slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

fn wait_gone(pids: &[i32]) {
    let t0 = Instant::now();
    while pids.iter().any(|p| alive(*p)) {
        assert!(
            t0.elapsed() < Duration::from_secs(5),
            "orphan process: {:?} still alive",
            pids.iter().filter(|p| alive(**p)).collect::<Vec<_>>()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The step of the latest checkpoint of `out`, after checking that its folder holds the
/// three state files.
fn latest_checkpoint(out: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(out.join("checkpoints/latest")).ok()?;
    let name = text.trim();
    let dir = out.join("checkpoints").join(name);
    for role in ["dem", "fluid", "coupler"] {
        assert!(
            dir.join(format!("{role}.h5")).is_file(),
            "latest names {name} but its {role}.h5 is missing"
        );
    }
    name.strip_prefix("step-").and_then(|s| s.parse().ok())
}

fn resume(out: &Path) -> serde_json::Value {
    let o = slurry(&["run", "--resume", out.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "resume failed: {stderr}");
    summary(out)
}

/// SIGTERM mid-run: exit 130 after a checkpoint of the step in flight; `--resume` then
/// finishes bitwise equal to the uninterrupted run (CaNS's start-stop test).
#[test]
fn terminated_and_resumed_run_is_bitwise_the_uninterrupted_run() {
    let (ref_out, ref_summary) = reference();
    let dir = scratch("restart_sigterm");
    let out = dir.join("out");
    let config = long_config(&dir);
    let (mut child, run_id, pids) = start_run(&config, &out);
    std::thread::sleep(Duration::from_millis(2500));
    // SAFETY: a signal to our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = wait_exit(&mut child, Duration::from_secs(20));
    assert_eq!(status.code(), Some(130));
    assert_run_gone(&run_id, &pids);
    let s = summary(&out);
    assert!(
        s["status"].as_str().unwrap().contains("interrupted"),
        "{}",
        s["status"]
    );
    let stopped_at = s["fluid_steps"].as_u64().unwrap();
    assert!(stopped_at > 0 && stopped_at < ref_summary["fluid_steps"].as_u64().unwrap());
    assert_eq!(s["checkpoint"]["last_step"].as_u64(), Some(stopped_at));
    assert_eq!(
        s["checkpoint"]["resume_command"].as_str(),
        Some(format!("slurry run --resume {}", out.display()).as_str())
    );
    assert_eq!(latest_checkpoint(&out), Some(stopped_at));
    let r = resume(&out);
    assert_eq!(
        r["checkpoint"]["resumed_from_step"].as_u64(),
        Some(stopped_at)
    );
    assert_same_physics(ref_summary, &r, "SIGTERM + resume");
    assert_same_datasets(ref_out, &out, "SIGTERM + resume", false);
    // A finished run is not resumed again.
    let o = slurry(&["run", "--resume", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("finished"));
}

/// xorshift64*: reproducible random moments and victims.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
}

/// 20 SIGKILLs of a random one of the three processes at a random moment (also during the
/// start, a checkpoint or a resume): each leaves a clear message, no process, no shared
/// memory (a dead coupler's is cleaned at the next start), and a latest checkpoint that the
/// next `--resume` continues from. The run then finishes bitwise where the uninterrupted
/// one does.
#[test]
fn twenty_kills_and_resumes_end_bitwise_where_the_uninterrupted_run_ends() {
    let (ref_out, ref_summary) = reference();
    let dir = scratch("restart_kills");
    let out = dir.join("out");
    let config = long_config(&dir);
    let out_s = out.to_str().unwrap().to_owned();
    let mut rng = Rng(0x5eed_1234_abcd_0001);
    let mut stale_run: Option<String> = None;
    let mut kills = 0;
    let mut progress = Vec::new();
    while kills < 20 {
        let fresh = latest_checkpoint(&out).is_none();
        let args: Vec<&str> = if fresh {
            vec!["run", config.to_str().unwrap(), "--out", &out_s]
        } else {
            vec!["run", "--resume", &out_s]
        };
        let (mut child, run_id, pids) = spawn_slurry(&args);
        if let Some(old) = stale_run.take() {
            // The dead coupler's shared memory is gone once the next run has started.
            assert!(
                leftovers(&old).is_empty(),
                "stale memory of {old}: {:?}",
                leftovers(&old)
            );
        }
        let delay = Duration::from_millis(50 + rng.next() % 900);
        let victim = (rng.next() % 3) as usize;
        std::thread::sleep(delay);
        if child.try_wait().unwrap().is_some() {
            panic!("the run finished after {kills} kills: make the scene longer");
        }
        // SAFETY: a signal to a process of this test's run.
        unsafe { libc::kill(pids[victim], libc::SIGKILL) };
        kills += 1;
        let status = wait_exit(&mut child, Duration::from_secs(20));
        wait_gone(&pids);
        if victim == 0 {
            // The coupler itself: its solvers die with it (no orphans); its shared memory
            // is cleaned by the next start.
            stale_run = Some(run_id);
        } else {
            let role = ["", "dem", "fluid"][victim];
            assert_eq!(status.code(), Some(1), "kill {kills} ({role})");
            assert_run_gone(&run_id, &pids);
            // The summary names the dead solver, unless it died before the run began.
            if let Ok(text) = std::fs::read_to_string(out.join("summary.json")) {
                let s: serde_json::Value = serde_json::from_str(&text).unwrap();
                let msg = s["status"].as_str().unwrap_or_default();
                assert!(msg.contains(role), "kill {kills} ({role}): status {msg}");
            }
        }
        progress.push(latest_checkpoint(&out).unwrap_or(0));
    }
    eprintln!("latest checkpoint after each kill: {progress:?}");
    assert!(
        progress.windows(2).all(|w| w[1] >= w[0]),
        "a kill lost a committed checkpoint: {progress:?}"
    );
    let r = if latest_checkpoint(&out).is_some() {
        resume(&out)
    } else {
        run_ok(&config, &out, "shm", &[])
    };
    if let Some(old) = stale_run {
        assert!(leftovers(&old).is_empty(), "stale memory of {old}");
    }
    assert_same_physics(ref_summary, &r, "20 kills + resumes");
    let damaged = ["particles.h5.damaged", "fields.h5.damaged"]
        .iter()
        .any(|f| out.join(f).exists());
    assert_same_datasets(ref_out, &out, "20 kills + resumes", damaged);
}

/// The same config and seed give the same bits with 1 and 3 threads in the fluid as with
/// the default (one per core), with the fluid's kernels on the baseline instruction set
/// as with the widest the CPU has, and with 3 threads in the particle solver as with one.
#[test]
fn same_config_same_bits_across_runs_and_thread_counts() {
    let dir = scratch("determinism");
    let config = tiny_config(&dir, 0.08, "");
    let mut outs = Vec::new();
    // The fluid's thread count, the instruction set of its kernels (the widest the CPU
    // has, or the baseline; `fluid::simd`), and the particle solver's thread count.
    for (threads, simd, dem_threads) in [
        ("default", "default", "default"),
        ("1", "default", "default"),
        ("3", "default", "default"),
        ("default", "baseline", "default"),
        ("default", "default", "3"),
    ] {
        let out = dir.join(format!("threads_{threads}_simd_{simd}_dem_{dem_threads}"));
        let mut cmd = Command::new(bin("slurry"));
        cmd.args([
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        if threads != "default" {
            cmd.env("RAYON_NUM_THREADS", threads);
        }
        if simd != "default" {
            cmd.env("SLURRY_SIMD", simd);
        }
        if dem_threads != "default" {
            cmd.env("SLURRY_DEM_THREADS", dem_threads);
        }
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outs.push(out);
    }
    let s0 = summary(&outs[0]);
    for out in &outs[1..] {
        let what = out.file_name().unwrap().to_string_lossy().into_owned();
        assert_same_physics(&s0, &summary(out), &what);
        assert_same_datasets(&outs[0], out, &what, false);
    }
}

/// A NaN planted in the flow (as a blow-up makes one) stops the run within that step with
/// the stage and the cell named; the last good checkpoint stays, and resuming from it
/// (without the fault) finishes the run.
#[test]
fn a_nan_is_reported_with_stage_and_cell_and_the_checkpoint_kept() {
    let dir = scratch("nan");
    let config = tiny_config(&dir, 0.05, "checkpoint_every = 100\n");
    let out = dir.join("out");
    let o = slurry_run_with_fault(&config, &out, &[], "fluid-nan@250");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    let s = summary(&out);
    let msg = s["status"].as_str().unwrap();
    assert!(
        msg.contains("fluid")
            && msg.contains("non-finite")
            && msg.contains("stage")
            && msg.contains("cell (i, j, k) = ("),
        "{msg}"
    );
    assert_eq!(
        s["fluid_steps"].as_u64(),
        Some(249),
        "stopped within the step: {msg}"
    );
    assert_eq!(latest_checkpoint(&out), Some(200));
    assert!(stderr.contains("slurry run --resume"), "{stderr}");
    let r = resume(&out);
    assert_eq!(r["status"], "ok");
    assert_eq!(r["checkpoint"]["resumed_from_step"].as_u64(), Some(200));
    // And it is the run that never failed.
    let clean = dir.join("clean");
    let c = run_ok(&config, &clean, "shm", &[]);
    assert_same_physics(&c, &r, "NaN, then resume");
}

/// What `--resume` refuses, each with exit 2 and the reason: a folder that is not a run, a
/// run without a checkpoint, an edited config.
#[test]
fn resume_refusals() {
    let dir = scratch("resume_refusals");
    let o = slurry(&["run", "--resume", dir.join("nothing").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("config.toml is missing"));
    let config = tiny_config(&dir, 0.02, "checkpoint_every = 0\n");
    let out = dir.join("out");
    // No checkpoint: interrupted at once, before any periodic checkpoint.
    let (mut child, run_id, pids) = start_run(&config, &out);
    // SAFETY: a signal to our own child.
    unsafe { libc::kill(pids[2], libc::SIGKILL) };
    wait_exit(&mut child, Duration::from_secs(20));
    assert_run_gone(&run_id, &pids);
    let o = slurry(&["run", "--resume", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no checkpoint"));
    // An edited config is refused (a new run, in a folder of its own: the killed run's
    // folder holds results).
    let config = tiny_config(&dir, 0.5, "checkpoint_every = 20\n");
    let out = dir.join("edited");
    let (mut child, run_id, pids) = start_run(&config, &out);
    while latest_checkpoint(&out).is_none() {
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: as above.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    assert_eq!(
        wait_exit(&mut child, Duration::from_secs(20)).code(),
        Some(130)
    );
    assert_run_gone(&run_id, &pids);
    let cfg = out.join("config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    std::fs::write(&cfg, text.replace("rate = 100000.0", "rate = 50000.0")).unwrap();
    let o = slurry(&["run", "--resume", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("differs"));
    // Resume takes no config changes.
    let o = slurry(&[
        "run",
        "--resume",
        out.to_str().unwrap(),
        "--set",
        "shear.rate=1",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

/// An output that cannot fit on its file system is refused before any solver starts.
#[test]
fn output_larger_than_the_free_space_is_refused_up_front() {
    let dir = scratch("disk_full");
    let config = tiny_config(&dir, 0.5, "");
    let o = slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
        "--set",
        "domain.cells=[320, 320, 320]",
        "--set",
        "output.snapshot_every_strain=1e-4",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("MB free") && stderr.contains("snapshots"),
        "{stderr}"
    );
    assert!(!stderr.contains("slurry: run "), "a run started: {stderr}");
}

/// An output folder that cannot be created is refused before any solver starts.
#[test]
fn uncreatable_output_folder_is_refused_up_front() {
    let dir = scratch("out_not_a_folder");
    let config = tiny_config(&dir, 0.05, "");
    let file = dir.join("a_file");
    std::fs::write(&file, "not a folder").unwrap();
    let o = slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        file.join("out").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("cannot create the output folder"),
        "{stderr}"
    );
    assert!(!stderr.contains("slurry: run "), "a run started: {stderr}");
}

/// SIGTERM to all three processes at once (a batch system stopping a job): the solvers
/// leave it to the coupler, which checkpoints the step in flight and stops them in order.
#[test]
fn sigterm_to_every_process_still_checkpoints() {
    let dir = scratch("sigterm_all");
    let config = tiny_config(&dir, 5.0, "checkpoint_every = 0\n");
    let out = dir.join("out");
    let (mut child, run_id, pids) = start_run(&config, &out);
    std::thread::sleep(Duration::from_millis(1500));
    for pid in &pids {
        // SAFETY: signals to the processes of this test's run.
        unsafe { libc::kill(*pid, libc::SIGTERM) };
    }
    assert_eq!(
        wait_exit(&mut child, Duration::from_secs(20)).code(),
        Some(130)
    );
    assert_run_gone(&run_id, &pids);
    let s = summary(&out);
    let steps = s["fluid_steps"].as_u64().unwrap();
    assert!(steps > 0);
    assert_eq!(latest_checkpoint(&out), Some(steps), "{}", s["status"]);
}

/// The lattice Boltzmann fluid program in a coupled run (`coupling.fluid_program =
/// "fluid-lbm"`, as the README shows): η_r of the dilute scene within the band its partially
/// saturated cells give (docs/validation.md §5: (η_r − 1) / 2.5 φ measured 0.84–0.94), and
/// a SIGTERM after its first checkpoint resumed bitwise to the uninterrupted run.
#[test]
fn lattice_boltzmann_run_resumes_bitwise() {
    let dir = scratch("restart_lbm");
    let config = tiny_config(
        &dir,
        0.1,
        "checkpoint_every = 100\n\n[coupling]\nfluid_program = \"fluid-lbm\"\n",
    );
    let reference = dir.join("reference");
    let r = run_ok(&config, &reference, "shm", &[]);
    let phi = r["volume_fraction"].as_f64().unwrap();
    let excess = (r["relative_viscosity"].as_f64().unwrap() - 1.0) / (2.5 * phi);
    assert!((0.6..1.1).contains(&excess), "(η_r - 1) / 2.5 φ = {excess}");
    stop_after_first_checkpoint_and_resume(&config, &dir, &reference, &r, "fluid-lbm");
}

/// Runs `config` into `dir/out`, stops it with SIGTERM after its first checkpoint, resumes
/// it, and checks that it ends bitwise where the uninterrupted run (`reference`, its
/// summary `r`) ended.
fn stop_after_first_checkpoint_and_resume(
    config: &Path,
    dir: &Path,
    reference: &Path,
    r: &serde_json::Value,
    what: &str,
) {
    let out = dir.join("out");
    let (mut child, run_id, pids) = start_run(config, &out);
    let t0 = Instant::now();
    while latest_checkpoint(&out).is_none() {
        assert!(t0.elapsed() < Duration::from_secs(30), "no checkpoint");
        std::thread::sleep(Duration::from_millis(10));
    }
    // SAFETY: a signal to our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    assert_eq!(
        wait_exit(&mut child, Duration::from_secs(20)).code(),
        Some(130)
    );
    assert_run_gone(&run_id, &pids);
    let stopped = summary(&out)["fluid_steps"].as_u64().unwrap();
    assert!(
        stopped < r["fluid_steps"].as_u64().unwrap(),
        "stopped at the end"
    );
    let resumed = resume(&out);
    assert_eq!(
        resumed["checkpoint"]["resumed_from_step"].as_u64(),
        Some(stopped)
    );
    let what = format!("{what} SIGTERM + resume");
    assert_same_physics(r, &resumed, &what);
    assert_same_datasets(reference, &out, &what, false);
}

/// The parallel scheme resumes bitwise: its state across a checkpoint includes the fluid's
/// load of the checkpoint's step (which the particles read next) and the lag correction's
/// reference velocities. A SIGTERM after the first checkpoint, then `--resume`, ends where
/// the uninterrupted parallel run ends.
#[test]
fn parallel_scheme_run_resumes_bitwise() {
    let dir = scratch("restart_parallel");
    let config = water_config(
        &dir,
        0.3,
        "checkpoint_every = 100\n\n[coupling]\nscheme = \"parallel\"\n",
    );
    let reference = dir.join("reference");
    let r = run_ok(&config, &reference, "shm", &[]);
    stop_after_first_checkpoint_and_resume(&config, &dir, &reference, &r, "parallel scheme");
}

/// `slurry sweep ARGS --out DIR` of two points stopped by SIGTERM in its second run,
/// then the same command with `--resume`: the first run is kept as it was, the second
/// continues from its checkpoint, and both end bitwise where an uninterrupted sweep's
/// runs end. A resume with other arguments is refused before anything runs.
#[test]
fn an_interrupted_sweep_resumes_keeping_its_finished_runs() {
    let dir = scratch("restart_sweep");
    let config = tiny_config(&dir, 0.3, "checkpoint_every = 40\n");
    let args = |out: &Path| -> Vec<String> {
        [
            "sweep",
            config.to_str().unwrap(),
            "--vary",
            "shear.rate=1e5,8e4",
            "--out",
            out.to_str().unwrap(),
        ]
        .map(String::from)
        .to_vec()
    };
    let reference = dir.join("reference");
    let o = Command::new(bin("slurry"))
        .args(args(&reference))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out = dir.join("out");
    let mut child = Command::new(bin("slurry"))
        .args(args(&out))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Stop it once the second run has written a checkpoint.
    let second = out.join("01_8e4");
    let start = std::time::Instant::now();
    while latest_checkpoint(&second).is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no checkpoint of the second run"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // SAFETY: a signal to our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = wait_exit(&mut child, Duration::from_secs(20));
    assert_eq!(status.code(), Some(130));
    let stopped = summary(&second);
    assert!(
        stopped["status"].as_str().unwrap().contains("interrupted"),
        "{}",
        stopped["status"]
    );
    let first = std::fs::read(out.join("00_1e5").join("summary.json")).unwrap();
    // Other arguments: refused, nothing touched.
    let mut other = args(&out);
    other.extend(["--set", "time.duration_strain=0.25", "--resume"].map(String::from));
    let o = Command::new(bin("slurry")).args(&other).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("holds a run of another config") && stderr.contains("duration_strain"),
        "{stderr}"
    );
    assert_eq!(summary(&second)["fluid_steps"], stopped["fluid_steps"]);
    // The same arguments with --resume.
    let mut again = args(&out);
    again.push("--resume".into());
    let o = Command::new(bin("slurry")).args(&again).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("finished earlier, kept"), "{stderr}");
    assert!(
        stderr.contains("resumed from its latest checkpoint"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read(out.join("00_1e5").join("summary.json")).unwrap(),
        first,
        "the finished run is kept as it was"
    );
    let resumed = summary(&second);
    assert!(
        resumed["checkpoint"]["resumed_from_step"]
            .as_u64()
            .is_some()
    );
    for point in ["00_1e5", "01_8e4"] {
        assert_same_physics(
            &summary(&reference.join(point)),
            &summary(&out.join(point)),
            point,
        );
    }
    let csv = |d: &Path| std::fs::read_to_string(d.join("sweep.csv")).unwrap();
    assert_eq!(csv(&out).lines().count(), 3, "{}", csv(&out));
    // Another number of seeds: refused (the runs of one seed are where an ensemble's
    // point folder would be).
    let mut ensemble = args(&out);
    ensemble.extend(["--seeds", "2", "--resume"].map(String::from));
    let o = Command::new(bin("slurry"))
        .args(&ensemble)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("the run of one seed"), "{stderr}");
    // A folder that holds no sweep is not resumed.
    let mut none = args(&dir.join("nothing"));
    none.push("--resume".into());
    let o = Command::new(bin("slurry")).args(&none).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("holds no sweep"));
}
