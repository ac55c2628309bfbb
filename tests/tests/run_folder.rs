//! What a run leaves for its user to find again: the last line naming the caveats,
//! `slurry.log` with the terminal's lines and the thermo table, the solvers' logs with
//! their settings and step statistics, a `units` attribute on every HDF5 dataset,
//! `slurry show` over runs and `slurry export` to CSV.

use std::path::Path;

use slurry_tests::*;

/// Every dataset under `group`, by path.
fn datasets(group: &hdf5::Group, prefix: &str, into: &mut Vec<(String, hdf5::Dataset)>) {
    for name in group.member_names().unwrap() {
        let path = format!("{prefix}/{name}");
        if let Ok(d) = group.dataset(&name) {
            into.push((path, d));
        } else if let Ok(g) = group.group(&name) {
            datasets(&g, &path, into);
        }
    }
}

fn units(d: &hdf5::Dataset) -> Option<String> {
    d.attr("units")
        .ok()?
        .read_scalar::<hdf5::types::VarLenUnicode>()
        .ok()
        .map(|s| s.as_str().to_owned())
}

fn run_once(dir: &Path, sets: &[&str]) -> (std::path::PathBuf, String) {
    let config = tiny_config(dir, 0.02, "");
    let out = dir.join("out");
    let (_, stderr) = run_ok_logged(&config, &out, "shm", sets);
    (out, stderr)
}

#[test]
fn the_run_folder_holds_the_logs_and_every_dataset_has_its_unit() {
    let dir = scratch("run_folder_logs");
    let (out, stderr) = run_once(&dir, &[]);
    // The last line names the caveats: the tiny scene's particles are 4.3 cells across.
    let done = stderr
        .lines()
        .find(|l| l.starts_with("slurry: done:"))
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(
        done.contains("caveats: ") && done.contains("d/Δ = 4.3"),
        "{done}"
    );
    // Without a terminal, progress lines give the strain, the running η_r and the ETA (at
    // least the one of the last step).
    let progress = stderr
        .lines()
        .rfind(|l| l.starts_with("slurry: step "))
        .unwrap_or_else(|| panic!("{stderr}"));
    assert!(
        progress.contains("strain 0.0200")
            && progress.contains("running eta_r 1.")
            && progress.contains("ETA"),
        "{progress}"
    );
    // slurry.log: the terminal's lines, and the thermo table from the first sample to the
    // last step.
    let log = std::fs::read_to_string(out.join("slurry.log")).unwrap();
    assert!(log.contains(done), "{log}");
    assert!(log.contains("slurry: run "), "{log}");
    let header = log
        .lines()
        .filter(|l| l.starts_with("thermo      step"))
        .count();
    assert_eq!(header, 1, "{log}");
    let s = summary(&out);
    let steps = s["fluid_steps"].as_u64().unwrap();
    let thermo: Vec<Vec<&str>> = log
        .lines()
        .filter(|l| l.starts_with("thermo ") && !l.starts_with("thermo      step"))
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert!(thermo.len() >= 10, "{log}");
    let last = thermo.last().unwrap();
    assert_eq!(last[1].parse::<u64>().unwrap(), steps, "{log}");
    // strain = t * rate, and eta_r = tau / (mu rate) on every line.
    for row in &thermo {
        let strain: f64 = row[2].parse().unwrap();
        let t: f64 = row[3].parse().unwrap();
        assert!((strain - t * 1e5).abs() < 1e-4, "{row:?}");
        let tau: f64 = row[4].parse().unwrap();
        let eta: f64 = row[5].parse().unwrap();
        assert!((eta - tau / (0.021 * 1e5)).abs() < 1e-4 * eta, "{row:?}");
    }
    // The solvers' logs: settings at the start, a statistics line at the last step.
    let dem = std::fs::read_to_string(out.join("dem.log")).unwrap();
    assert!(
        dem.contains("dem: 5 particles") && dem.contains("dem: stability:"),
        "{dem}"
    );
    assert!(dem.contains(&format!("dem: step {steps}/{steps}")), "{dem}");
    let fluid = std::fs::read_to_string(out.join("fluid.log")).unwrap();
    assert!(
        fluid.contains("fluid: FluidParams") && fluid.contains("immersed boundary"),
        "{fluid}"
    );
    assert!(
        fluid.contains(&format!("fluid: step {steps}/{steps}")),
        "{fluid}"
    );
    // Every dataset of run.h5 (with particles.h5 and fields.h5 linked in) has a unit.
    let file = hdf5::File::open(out.join("run.h5")).unwrap();
    let mut all = Vec::new();
    datasets(&file, "", &mut all);
    for group in ["/timeseries/wall_shear_stress", "/particles/", "/fields/"] {
        assert!(
            all.iter().any(|(p, _)| p.starts_with(group)),
            "{group} in run.h5"
        );
    }
    for (path, d) in &all {
        let u = units(d).unwrap_or_else(|| panic!("{path} has no units attribute"));
        if path.ends_with("/wall_shear_stress") || path.ends_with("/p") {
            assert_eq!(u, "Pa", "{path}");
        }
        if path.ends_with("/position") {
            assert_eq!(u, "m", "{path}");
        }
    }
}

#[test]
fn show_tabulates_what_differs_and_export_writes_csv() {
    let dir = scratch("run_folder_show");
    let config = tiny_config(&dir, 0.02, "");
    let a = dir.join("a");
    let b = dir.join("b");
    let sa = run_ok(&config, &a, "local", &[]);
    let sb = run_ok(&config, &b, "local", &["shear.rate=5e4"]);
    let o = slurry(&["show", a.to_str().unwrap(), b.to_str().unwrap()]);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(lines.len(), 3, "{table}");
    // The one key that differs is a column; the rest are not.
    assert!(
        lines[0].contains("shear.rate") && !lines[0].contains("domain.cells"),
        "{table}"
    );
    for (line, s) in lines[1..].iter().zip([&sa, &sb]) {
        let eta = format!("{:.5}", s["relative_viscosity"].as_f64().unwrap());
        assert!(line.contains(&eta) && line.contains(" ok "), "{line}");
        assert!(line.contains("d/Δ = 4.3"), "{line}");
    }
    let o = slurry(&["show", dir.join("nothing").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));

    let o = slurry(&["export", a.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ts = std::fs::read_to_string(a.join("export/timeseries.csv")).unwrap();
    let rows: Vec<&str> = ts.lines().collect();
    assert!(
        rows[0].starts_with("time [s],wall_shear_stress [Pa],relative_viscosity [1]"),
        "{}",
        rows[0]
    );
    let file = hdf5::File::open(a.join("run.h5")).unwrap();
    let tau = file
        .dataset("timeseries/wall_shear_stress")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    assert_eq!(rows.len(), tau.len() + 1);
    // Full precision: the CSV gives back the HDF5 values bit for bit.
    for (row, t) in rows[1..].iter().zip(&tau) {
        let v: f64 = row.split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(v.to_bits(), t.to_bits(), "{row}");
    }
    let snaps: Vec<_> = std::fs::read_dir(a.join("export"))
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().starts_with("particles_"))
        .collect();
    let steps = file.group("particles").unwrap().member_names().unwrap();
    assert_eq!(snaps.len(), steps.len());
    let p = std::fs::read_to_string(snaps[0].path()).unwrap();
    assert!(
        p.starts_with("id,time [s],radius [m],x [m],y [m],z [m],vx [m/s]"),
        "{p}"
    );
    assert_eq!(p.lines().count(), 6, "five particles and the header: {p}");
}

/// `time.duration` is honoured exactly (the last fluid step shortened), snapshots land on
/// the first step at or after each requested time with that step's time, and output
/// settings never change the trajectory: the same run with snapshots every 5e-8 s and
/// with the final state only ends bit for bit the same.
#[test]
fn the_run_ends_on_its_duration_and_snapshots_do_not_change_it() {
    let dir = scratch("run_folder_duration");
    let config = tiny_config(&dir, 0.02, "");
    let run = |name: &str, snapshots: &[&str]| {
        let out = dir.join(name);
        let mut args = vec![
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--transport",
            "local",
            "--unset",
            "time.duration_strain",
            "--unset",
            "output.snapshot_every_strain",
            "--set",
            "time.duration=2.05e-7",
        ];
        args.extend(snapshots);
        let o = slurry(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let every = run("every", &["--set", "output.snapshot_every=5e-8"]);
    let last = run("last", &[]);
    let s = summary(&every);
    // 2.05e-7 s of 9e-10 s steps: 227 whole ones and a last one of 7e-10 s (7 sub-steps).
    assert_eq!(s["fluid_steps"], 228);
    assert_eq!(s["particle_steps"], 227 * 9 + 7);
    let h5 = hdf5::File::open(every.join("run.h5")).unwrap();
    let time = h5
        .dataset("timeseries/time")
        .unwrap()
        .read_raw::<f64>()
        .unwrap();
    assert_eq!(*time.last().unwrap(), 2.05e-7);
    let particles = h5.group("particles").unwrap();
    let mut steps = particles.member_names().unwrap();
    steps.sort();
    let times: Vec<f64> = steps
        .iter()
        .map(|s| {
            particles
                .group(s)
                .unwrap()
                .attr("time")
                .unwrap()
                .read_scalar()
                .unwrap()
        })
        .collect();
    assert_eq!(times.len(), 5, "{times:?}");
    for (k, t) in times[..4].iter().enumerate() {
        let want = (k + 1) as f64 * 5e-8;
        assert!(
            *t >= want * (1.0 - 1e-9) && t - want < 9e-10,
            "snapshot {k} at {t}"
        );
    }
    assert_eq!(times[4], 2.05e-7);
    let final_state = |out: &Path| {
        let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
        let g = h5.group("particles").unwrap();
        let mut steps = g.member_names().unwrap();
        steps.sort();
        let last = g.group(steps.last().unwrap()).unwrap();
        let bits = |name: &str| -> Vec<u64> {
            let v: Vec<f64> = last.dataset(name).unwrap().read_raw().unwrap();
            v.iter().map(|x| x.to_bits()).collect()
        };
        (bits("position"), bits("velocity"))
    };
    assert_eq!(final_state(&every), final_state(&last));
    assert_eq!(
        s["relative_viscosity"].as_f64().unwrap().to_bits(),
        summary(&last)["relative_viscosity"]
            .as_f64()
            .unwrap()
            .to_bits()
    );
}

/// `time.until_steady`: the run stops one step after the first check, past the minimum
/// strain, at which the wall stress and Z are stationary and η_r's error is below the
/// target, with the final snapshot there; with an unreachable target it runs to the
/// maximum and says so. Bad targets are refused (exit 2) naming the key.
#[test]
fn a_run_stops_at_a_steady_state_or_says_it_found_none() {
    let dir = scratch("run_folder_steady");
    let config = tiny_config(&dir, 0.2, "");
    let run = |name: &str, stderr: &str| {
        let out = dir.join(name);
        let target = format!("time.steady_stderr={stderr}");
        let o = slurry(&[
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--transport",
            "local",
            "--set",
            "time.until_steady=true",
            "--set",
            "time.steady_min_strain=0.02",
            "--set",
            "time.steady_check_every_strain=0.01",
            "--set",
            &target,
        ]);
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success(), "{err}");
        (summary(&out), err, out)
    };
    let (s, err, out) = run("steady", "0.01");
    let found = s["steady_state"]["found_at_strain"].as_f64().unwrap();
    assert!((0.02..0.2).contains(&found), "{found}");
    let steps = s["fluid_steps"].as_u64().unwrap();
    assert!(steps < 2223, "stopped early: {steps}");
    assert_eq!(s["stationary"], true);
    assert!(err.contains("steady state at strain"), "{err}");
    let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
    let snaps = h5.group("particles").unwrap().member_names().unwrap();
    assert!(
        snaps.contains(&format!("{steps:08}")),
        "final snapshot: {snaps:?}"
    );
    let (s, err, _) = run("unreachable", "1e-6");
    assert_eq!(
        s["steady_state"]["found_at_strain"],
        serde_json::Value::Null
    );
    assert_eq!(s["fluid_steps"], 2223);
    assert!(
        err.contains("NO steady state by the maximum strain"),
        "{err}"
    );
    for (set, key) in [
        ("time.steady_stderr=0", "time.steady_stderr"),
        ("time.steady_min_strain=0.5", "time.steady_min_strain"),
    ] {
        let o = slurry(&[
            "check",
            config.to_str().unwrap(),
            "--set",
            "time.until_steady=true",
            "--set",
            set,
        ]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.contains(key), "{e}");
    }
}
