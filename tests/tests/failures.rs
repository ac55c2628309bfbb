//! Failure handling: a solver killed mid-run, a termination request, a
//! solver that is missing. The coupler must say which solver and why within
//! about a second, stop the other one, exit non-zero and leave no process
//! and no shared memory of the run.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use slurry_tests::*;

/// Starts a long run and returns the child, its run id and the pids of
/// (coupler, dem, fluid) once all three are up and stepping.
fn start_long_run(name: &str) -> (Child, String, Vec<i32>, std::path::PathBuf) {
    start_long_run_with(name, "")
}

/// As [`start_long_run`] with `extra` TOML appended to the scene.
fn start_long_run_with(name: &str, extra: &str) -> (Child, String, Vec<i32>, std::path::PathBuf) {
    let dir = scratch(name);
    let config = tiny_config(&dir, 5.0, extra);
    let out = dir.join("out");
    let (mut child, run_id, pids) = spawn_slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    // Let the run get into its time loop.
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "the run ended early");
    (child, run_id, pids, out)
}

fn kill_solver(which: usize, role: &str) {
    let (mut child, run_id, pids, out) = start_long_run(&format!("kill_{role}"));
    let killed_at = Instant::now();
    // SAFETY: sending a signal to a child process of this test.
    unsafe { libc::kill(pids[which], libc::SIGKILL) };
    let status = wait_exit(&mut child, Duration::from_secs(10));
    let took = killed_at.elapsed();
    assert!(!status.success(), "slurry must fail when {role} dies");
    assert_eq!(status.code(), Some(1));
    // The issue asks for about 1 s; the liveness check runs every 100 ms.
    assert!(took < Duration::from_secs(3), "took {took:?} to notice");
    let s = summary(&out);
    let msg = s["status"].as_str().unwrap();
    assert!(
        msg.contains(role) && msg.contains("SIGKILL"),
        "status: {msg}"
    );
    assert_run_gone(&run_id, &pids);
}

#[test]
fn sigkill_of_the_particle_solver_is_reported() {
    kill_solver(1, "dem");
}

#[test]
fn sigkill_of_the_fluid_solver_is_reported() {
    kill_solver(2, "fluid");
}

/// Ctrl-C (SIGINT) or SIGTERM to the coupler stops all three cleanly.
#[test]
fn termination_request_stops_all_three() {
    terminate(start_long_run("sigterm"));
}

/// The same while every wait is a busy poll that never blocks (no EINTR to wake on, no
/// wait long enough to run the peer check): the time loop checks on its own.
#[test]
fn termination_request_is_seen_while_spinning() {
    terminate(start_long_run_with(
        "sigterm_busy",
        "\n[coupling]\nwait = \"busy\"\n",
    ));
}

fn terminate((mut child, run_id, pids, out): (Child, String, Vec<i32>, std::path::PathBuf)) {
    // SAFETY: sending a signal to our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let status = wait_exit(&mut child, Duration::from_secs(10));
    assert_eq!(status.code(), Some(130));
    let s = summary(&out);
    assert!(
        s["status"].as_str().unwrap().contains("interrupted"),
        "{}",
        s["status"]
    );
    assert!(s["fluid_steps"].as_u64().unwrap() > 0);
    // ParaView's index lists the snapshots written so far, fluid and particles alike.
    let xdmf = std::fs::read_to_string(out.join("run.xdmf")).unwrap();
    for (file, group, grid) in [
        ("fields.h5", "fields", "<Grid Name=\"fluid "),
        ("particles.h5", "particles", "<Grid Name=\"particles "),
    ] {
        let h5 = hdf5::File::open(out.join(file)).unwrap();
        let written = h5.group(group).unwrap().member_names().unwrap().len();
        assert!(written > 0, "{file}: no snapshot yet");
        assert_eq!(xdmf.matches(grid).count(), written, "{file}: {xdmf}");
    }
    assert_run_gone(&run_id, &pids);
}

/// A solver started by hand (`--by-hand fluid`, then `fluid --connect ID`),
/// as a user does under a debugger.
#[test]
fn solver_started_by_hand_joins_the_run() {
    let dir = scratch("by_hand");
    let config = tiny_config(&dir, 0.02, "");
    let out = dir.join("out");
    let mut child = Command::new(bin("slurry"))
        .args([
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--by-hand",
            "fluid",
        ])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    let run_id = run_id_from(&first).unwrap();
    let hint = lines.next().unwrap().unwrap();
    assert!(
        hint.contains(&format!("fluid --connect {run_id}")),
        "{hint}"
    );
    std::thread::spawn(move || for _ in lines {});
    let fluid = program("fluid", &["--connect", &run_id]);
    assert!(
        fluid.status.success(),
        "{}",
        String::from_utf8_lossy(&fluid.stderr)
    );
    let status = wait_exit(&mut child, Duration::from_secs(60));
    assert!(status.success());
    assert_eq!(summary(&out)["status"], "ok");
    assert!(leftovers(&run_id).is_empty());
}

/// A solver program that does not exist is a config error (exit 2) before
/// anything starts.
#[test]
fn missing_solver_program_is_a_config_error() {
    let dir = scratch("missing_program");
    let config = tiny_config(&dir, 0.02, "");
    let o = slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        dir.join("out").to_str().unwrap(),
        "--set",
        "coupling.fluid_program=no-such-fluid-solver",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("coupling.fluid_program") && err.contains("no-such-fluid-solver"),
        "{err}"
    );
}

/// A particle solver thread count that is not a count stops the run at the handshake with
/// the variable named and what it allows.
#[test]
fn a_bad_particle_thread_count_is_named() {
    let dir = scratch("bad_dem_threads");
    let config = tiny_config(&dir, 0.02, "");
    let o = Command::new(bin("slurry"))
        .args([
            "run",
            config.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .env("SLURRY_DEM_THREADS", "two")
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("SLURRY_DEM_THREADS") && err.contains("from 1 to 1024"),
        "{err}"
    );
}

/// A connecting solver whose run id names no coupler gives up with a clear
/// message instead of hanging.
#[test]
fn connect_without_a_coupler_times_out_clearly() {
    let o = program(
        "dem",
        &["--connect", "0123456789ab", "--connect-timeout", "0.3"],
    );
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("0123456789ab") && err.contains("timed out"),
        "{err}"
    );
}

/// The coupler sends each step's Advance ahead, so when the fluid fails, the particle solver
/// already waits for the fluid's data of a step that never comes. It must obey the Stop that
/// follows (not be killed at the end of the grace time), in either scheme, and the run
/// reports the fluid's failure.
#[test]
fn a_failing_fluid_leaves_the_particle_solver_to_stop_when_told() {
    let dir = scratch("fluid_fails_mid_run");
    for scheme in ["serial", "parallel"] {
        let config = water_config(&dir, 0.05, "");
        let out = dir.join(format!("out-{scheme}"));
        let set = format!("coupling.scheme=\"{scheme}\"");
        let o = slurry_run_with_fault(&config, &out, &["--set", &set], "fluid-nan@30");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{scheme}: {stderr}");
        let msg = summary(&out)["status"].as_str().unwrap().to_owned();
        assert!(
            msg.contains("fluid") && msg.contains("non-finite"),
            "{scheme}: {msg}"
        );
        assert!(
            !stderr.contains("did not obey the Stop"),
            "{scheme}: the particle solver had to be killed: {stderr}"
        );
        let run_id = run_id_from(&stderr).expect("the run id is printed");
        assert!(
            leftovers(&run_id).is_empty(),
            "{scheme}: shared memory left"
        );
    }
}
