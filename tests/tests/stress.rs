//! The stability stress suite as a test target: `slurry stress` runs its hard
//! scenes (φ = 0.45, strong attraction, shear at the CFL bound, n at its bound, particles
//! touching the walls, density ratio 1.03, particles small and large for the grid, and the
//! scenes just beyond those limits); each must run stably or be refused up front, with the
//! key to change named. Once with the serial coupling scheme, once with the parallel one.

use slurry_tests::*;

#[test]
fn every_stress_scene_runs_stably_or_is_refused_up_front() {
    every_scene_stable_or_refused("stress", &[], 9, ("density_ratio_near_1", "stable"));
}

/// The same suite with the parallel coupling scheme (its lag correction at the default):
/// the same outcomes, except that particles 1.03 times as dense as the fluid are refused up
/// front (the lagged load is unstable below a density ratio of about 1.15).
#[test]
fn with_the_parallel_scheme_too() {
    every_scene_stable_or_refused(
        "stress_parallel",
        &["--set", "coupling.scheme=\"parallel\""],
        8,
        ("density_ratio_near_1", "refused"),
    );
    // A bad key is refused up front, not counted as 14 refused scenes.
    let o = slurry(&[
        "stress",
        "--out",
        scratch("stress_bad_set").to_str().unwrap(),
        "--set",
        "coupling.scheme=\"sideways\"",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("coupling.scheme"));
}

/// Runs the suite with `extra` arguments: `stable` scenes run stably, the rest are refused;
/// `differs` is the one scene whose outcome depends on the scheme.
fn every_scene_stable_or_refused(name: &str, extra: &[&str], stable: usize, differs: (&str, &str)) {
    let dir = scratch(name);
    let mut args = vec!["stress", "--out", dir.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = slurry(&args);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let table = std::fs::read_to_string(dir.join("stress.md")).unwrap();
    let rows: Vec<&str> = table.lines().skip(2).collect();
    assert_eq!(rows.len(), 14, "{table}");
    let ran = rows.iter().filter(|r| r.contains("| stable |")).count();
    let refused: Vec<&&str> = rows.iter().filter(|r| r.contains("| refused |")).collect();
    assert_eq!(ran + refused.len(), 14, "{table}");
    assert_eq!(ran, stable, "{table}");
    for r in refused {
        assert!(
            r.contains("config error at '"),
            "a refusal without its key: {r}"
        );
    }
    // The scenes at a limit run; those beyond it are refused.
    for (scene, outcome) in [
        ("dense_lattice", "stable"),
        ("dense_random", "stable"),
        ("shear_near_cfl", "stable"),
        ("shear_above_cfl", "refused"),
        ("n_at_bound", "stable"),
        ("n_above_bound", "refused"),
        ("attraction_reach_beyond_box", "refused"),
        differs,
    ] {
        let row = rows
            .iter()
            .find(|r| r.contains(&format!("`{scene}`")))
            .unwrap();
        assert!(row.contains(&format!("| {outcome} |")), "{row}");
    }
}

/// The time-step bounds study (`slurry stress --bounds`, not run here: minutes) runs its
/// scenes past the bounds with `slurry_kit::unguarded::ENV` set; without it the same step
/// is refused, naming the bound. The study takes no `--set`.
#[test]
fn the_bounds_study_runs_past_the_refusals_only_with_its_switch() {
    let dir = scratch("bounds_switch");
    let config = tiny_config(&dir, 0.02, "");
    let cfg = config.to_str().unwrap();
    let above = ["check", cfg, "--set", "time.subcycles=40"];
    let o = slurry(&above);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("particle response time bound"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = std::process::Command::new(bin("slurry"))
        .args(above)
        .env(slurry_kit::unguarded::ENV, "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = slurry(&[
        "stress",
        "--bounds",
        "--out",
        dir.join("b").to_str().unwrap(),
        "--set",
        "shear.rate=1e4",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("takes no --set"));
    let _ = std::fs::remove_dir_all(&dir);
}
