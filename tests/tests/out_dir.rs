//! Results are never overwritten silently: `slurry run` and `slurry sweep` refuse an output
//! folder that holds results (exit 2, naming `--overwrite` and `--resume`), `--overwrite`
//! replaces all of it (no stale checkpoints or run folders), and a non-empty folder slurry
//! did not write is refused even with `--overwrite`.

use slurry_tests::*;

fn run(config: &std::path::Path, out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(extra);
    slurry(&args)
}

#[test]
fn a_second_run_into_the_same_folder_is_refused_unless_it_overwrites() {
    let dir = scratch("out_dir_run");
    let config = tiny_config(&dir, 0.02, "");
    let out = dir.join("out");
    assert!(
        run(&config, &out, &["--set", "output.checkpoint_every=100"])
            .status
            .success()
    );
    let first = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let latest = std::fs::read_to_string(out.join("checkpoints").join("latest")).unwrap();
    let old_checkpoint = out.join("checkpoints").join(latest.trim());
    assert!(old_checkpoint.is_dir(), "{}", old_checkpoint.display());
    let o = run(&config, &out, &["--set", "shear.rate=5e4"]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--overwrite") && stderr.contains("--resume"),
        "{stderr}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("summary.json")).unwrap(),
        first
    );
    let o = run(&config, &out, &["--set", "shear.rate=5e4", "--overwrite"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = summary(&out);
    assert_eq!(s["mean_shear_rate"], 5e4);
    // The old run's checkpoint went with it (the new run, at the default checkpoint_every
    // of 1000 steps, writes none at that step).
    assert!(!old_checkpoint.exists(), "{}", old_checkpoint.display());
}

#[test]
fn a_folder_slurry_did_not_write_is_refused_even_with_overwrite() {
    let dir = scratch("out_dir_foreign");
    let config = tiny_config(&dir, 0.02, "");
    // The folder holding the config itself: not slurry's.
    for extra in [&[][..], &["--overwrite"][..]] {
        let o = run(&config, &dir, extra);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(stderr.contains("slurry did not write it"), "{stderr}");
    }
    assert!(config.is_file());
}

#[test]
fn a_repeated_sweep_is_refused_and_overwrite_leaves_no_stale_run_folders() {
    let dir = scratch("out_dir_sweep");
    let config = tiny_config(&dir, 0.02, "");
    let out = dir.join("out");
    let sweep = |values: &str, extra: &[&str]| {
        let mut args = vec![
            "sweep",
            config.to_str().unwrap(),
            "--vary",
            values,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        slurry(&args)
    };
    assert!(sweep("shear.rate=5e4,1e5", &[]).status.success());
    let runs = |out: &std::path::Path| {
        std::fs::read_dir(out)
            .unwrap()
            .filter_map(Result::ok)
            .filter(|e| e.path().join("summary.json").is_file())
            .count()
    };
    assert_eq!(runs(&out), 2);
    let o = sweep("shear.rate=8e4", &[]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--overwrite"), "{stderr}");
    let o = sweep("shear.rate=8e4", &["--overwrite"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(runs(&out), 1);
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "{csv}");
}
