//! The scene analysis end to end: each approximation it takes moves the answer by
//! less than the answer's error bar. The exact skips are pinned bit for bit in
//! `dem/tests/skips.rs` and `tests/tests/run.rs`.

use slurry_tests::*;

/// η_r and its standard error of the tiny slurry (5 particles, 16³, strain 0.3) with
/// `sets`, each run in its own folder.
fn eta(name: &str, sets: &[&str]) -> (f64, f64, serde_json::Value) {
    let dir = scratch(name);
    let config = tiny_config(&dir, 0.3, "fields = false\n");
    let s = run_ok(&config, &dir.join("out"), "shm", sets);
    let f = |k: &str| s[k].as_f64().unwrap();
    (f("relative_viscosity"), f("relative_viscosity_stderr"), s)
}

fn skipped(s: &serde_json::Value, stage: &str) -> bool {
    s["physics"]["analysis"]
        .as_array()
        .unwrap()
        .iter()
        .any(|d| d["stage"] == stage && d["skipped"] == true)
}

/// Stokes mode (taken automatically: particle Re 3.9e-4 here) against the Navier-Stokes
/// run; and a negligible DLVO force (ζ = −5 mV: 1.6e-4 of the shear drag) switched off
/// against the run that evaluates it. Both moves must stay below the error bar (measured:
/// 1.8e-8 and 8.5e-9 in η_r against a bar of 2.5e-4).
#[test]
fn each_approximation_moves_eta_by_less_than_its_error_bar() {
    let (stokes, bar_s, s) = eta("analysis_stokes", &[]);
    assert!(skipped(&s, "advection"));
    let (navier, bar_n, s) = eta("analysis_navier", &["fluid.advection=\"on\""]);
    assert!(!skipped(&s, "advection"));
    let bar = bar_s.max(bar_n);
    eprintln!("Stokes mode: eta_r {navier} -> {stokes}, error bar {bar:e}");
    assert!(bar > 0.0 && bar.is_finite(), "error bar {bar}");
    assert!(
        (stokes - navier).abs() < bar,
        "Stokes mode moved eta_r from {navier} to {stokes}, error bar {bar}"
    );

    let weak = ["dlvo.zeta_potential=-0.005", "fluid.advection=\"off\""];
    let (off, bar_off, s) = eta("analysis_dlvo_off", &weak);
    assert!(skipped(&s, "DLVO"));
    let mut full = weak.to_vec();
    full.push("analysis.skip_unneeded=false");
    let (on, bar_on, s) = eta("analysis_dlvo_on", &full);
    assert!(!skipped(&s, "DLVO"));
    let bar = bar_off.max(bar_on);
    eprintln!("DLVO off: eta_r {on} -> {off}, error bar {bar:e}");
    assert!(
        (off - on).abs() < bar,
        "switching the negligible DLVO off moved eta_r from {on} to {off}, error bar {bar}"
    );
}
