//! `slurry bench --quick`: every case is measured against its reference and the
//! tables and the plot are written. Speed is reported, never asserted (STYLE: benchmarks, not
//! timed tests); the errors are checked against the references the cases state.

use slurry_tests::*;

#[test]
fn bench_measures_every_case_against_its_reference() {
    let dir = scratch("bench");
    let o = slurry(&["bench", "--quick", "--out", dir.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let csv = std::fs::read_to_string(dir.join("bench.csv")).unwrap();
    for case in [
        "couette_startup",
        "taylor_green",
        "drag_array",
        "free_sphere_shear",
        "dilute_viscosity",
        "transport",
        "scheme",
        "time_step",
    ] {
        assert!(
            csv.lines().any(|l| l.starts_with(case)),
            "no {case} row:\n{csv}"
        );
    }
    // The references hold where the cases are resolved, with second-order convergence in
    // space (the 16 -> 32 error ratio near 4; measured 3.9 and 3.4): Couette within 1e-3 and
    // Taylor-Green within 1e-2 at 32 cells; the drag array within 5 % (docs/validation.md),
    // the dilute viscosity within 3 % of Einstein, and the threads give the processes' bits.
    let error = |case: &str, setting: &str| -> f64 {
        let line = csv
            .lines()
            .find(|l| l.starts_with(case) && l.contains(setting))
            .unwrap_or_else(|| panic!("{case} {setting}:\n{csv}"));
        let fields: Vec<&str> = line.rsplitn(4, ',').collect();
        fields[2].parse().unwrap()
    };
    let (c16, c32) = (
        error("couette_startup", "ny = 16, nu dt/dy^2 = 0.5").abs(),
        error("couette_startup", "ny = 32, nu dt/dy^2 = 0.5").abs(),
    );
    assert!(c32 < 1e-3 && c16 / c32 > 3.0, "Couette: {c16:e} -> {c32:e}");
    let (t16, t32) = (
        error("taylor_green", "16^2 x 4, nu dt/h^2 = 0.5").abs(),
        error("taylor_green", "32^2 x 4, nu dt/h^2 = 0.5").abs(),
    );
    assert!(
        t32 < 1e-2 && t16 / t32 > 3.0,
        "Taylor-Green: {t16:e} -> {t32:e}"
    );
    assert!(error("drag_array", "10^3").abs() < 0.05);
    // The free sphere turns at -gamma_dot/2 less the IBM's torque error at d/h = 4 and the
    // walls' slowing (measured -10.3 %; -6.6 % and -4.3 % at d/h = 6 and 8, full bench).
    let free = error("free_sphere_shear", "12^3");
    assert!((-0.15..0.0).contains(&free), "free sphere: {free:+e}");
    assert!(error("dilute_viscosity", "16^3").abs() < 0.03);
    assert_eq!(error("transport", "local"), 0.0);
    // The parallel scheme on the Fig. 6 water scene to strain 0.1 agrees with the serial one
    // within 1 % (measured -0.61 %, 2.4 of the error bars of so short a run, whose block
    // averages underestimate them; uncorrected it fails).
    assert!(error("scheme", "parallel").abs() < 0.01);
    // The time-step curve: η_r falls with the fluid step's viscous diffusion number
    // (docs/reliability.md § The fluid step's error: -3.2 % at 1.3 in a dense water scene);
    // the automatic step (1.09 here) costs under 3 % against 0.48 (measured here -1.4 %).
    let dt_error = error("time_step", "nu dt/dx^2 = 1.09");
    assert!((-0.03..0.0).contains(&dt_error), "time step: {dt_error:+e}");
    let png = std::fs::metadata(dir.join("bench.png")).unwrap();
    assert!(png.len() > 10_000);
    let md = std::fs::read_to_string(dir.join("bench.md")).unwrap();
    assert!(
        md.contains("Targets")
            && md.contains("fastest setting")
            && md.contains("Time-step error curve"),
        "{md}"
    );
    // The scheme target states the bound of the cores from the runs' CPU time: how many
    // cores the serial run keeps busy on average (measured 1.43 on 2 cores: the fluid's
    // threads, and spin-waits). A measurement that works gives at least half a core for so
    // busy a run and never more than the machine has.
    let busy: f64 = md
        .split(" cores busy")
        .next()
        .and_then(|head| head.rsplit('(').next())
        .and_then(|x| x.trim().parse().ok())
        .unwrap_or_else(|| panic!("no cores-busy figure in:\n{md}"));
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    assert!(
        (0.5..=cores + 0.05).contains(&busy),
        "serial run: {busy} cores busy of {cores}\n{md}"
    );
}
