//! The conformance kit: `slurry conformance --fluid PROGRAM` passes our fluid
//! solver, and reports each failing check, with exit 1, for programs that break the
//! protocol or the physics.

use slurry_tests::*;

fn conformance(fluid: &str, env: &[(&str, &str)]) -> (Option<i32>, String) {
    let o = std::process::Command::new(bin("slurry"))
        .args(["conformance", "--fluid", fluid])
        .envs(env.iter().copied())
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
    )
}

#[test]
fn our_fluid_solver_passes_every_check() {
    let (code, out) = conformance(bin("fluid").to_str().unwrap(), &[]);
    assert_eq!(code, Some(0), "{out}");
    assert_eq!(out.matches("PASS").count(), 8, "{out}");
    assert!(out.contains("8 of 8 checks passed"), "{out}");
}

/// The example third-party fluid program (`examples/stokes-fluid`, built on
/// `slurry-protocol` alone) passes the kit too.
#[test]
fn the_example_third_party_fluid_passes_every_check() {
    let (code, out) = conformance(bin("stokes-fluid").to_str().unwrap(), &[]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("8 of 8 checks passed"), "{out}");
}

/// A coupled run on the example's free-draining fluid: its walls carry exactly μγ̇, so
/// η_r = 1 (to rounding), and the particles move with the flow.
#[test]
fn a_coupled_run_on_the_example_fluid_gives_the_free_draining_viscosity() {
    let dir = scratch("stokes_fluid_run");
    let config = tiny_config(&dir, 0.05, "");
    let s = run_ok(
        &config,
        &dir.join("out"),
        "shm",
        &["coupling.fluid_program=\"stokes-fluid\""],
    );
    assert_eq!(s["status"], "ok");
    let eta = s["relative_viscosity"].as_f64().unwrap();
    assert!((eta - 1.0).abs() < 1e-12, "eta_r = {eta}");
    assert!(s["particle_steps"].as_u64().unwrap() > 0);
}

#[test]
fn a_program_that_does_not_speak_the_protocol_fails_every_check() {
    let dir = scratch("conformance_exit");
    let script = dir.join("fluid-that-exits");
    std::fs::write(&script, "#!/bin/sh\nexit 0\n").unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).unwrap();
    let (code, out) = conformance(script.to_str().unwrap(), &[]);
    assert_eq!(code, Some(1), "{out}");
    assert_eq!(out.matches("FAIL").count(), 8, "{out}");
    assert!(out.contains("did not connect"), "{out}");
}

/// A fluid that blows up at its 5th step fails exactly the checks that step 5 times (the
/// resume check steps 10, the queued one 9).
#[test]
fn a_fluid_that_fails_mid_run_fails_the_checks_that_reach_it() {
    let (code, out) = conformance(
        bin("fluid").to_str().unwrap(),
        &[("SLURRY_FAULT", "fluid-nan@5")],
    );
    assert_eq!(code, Some(1), "{out}");
    for failing in [
        "plane Couette",
        "zero load",
        "uniform stream",
        "checkpoint and resume",
        "Advances queued ahead",
    ] {
        let line = out.lines().find(|l| l.contains(failing)).unwrap();
        assert!(
            line.starts_with("FAIL") && line.contains("non-finite"),
            "{line}"
        );
    }
    for passing in ["handshake", "stop", "bad input"] {
        let line = out.lines().find(|l| l.contains(passing)).unwrap();
        assert!(line.starts_with("PASS"), "{line}");
    }
}

/// The second fluid solver, the lattice Boltzmann `fluid-lbm`, passes the same checks.
#[test]
fn the_lattice_boltzmann_solver_passes_every_check() {
    let (code, out) = conformance(bin("fluid-lbm").to_str().unwrap(), &[]);
    assert_eq!(code, Some(0), "{out}");
    assert_eq!(out.matches("PASS").count(), 8, "{out}");
}
