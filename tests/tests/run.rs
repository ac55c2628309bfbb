//! `slurry run` end to end: the three processes, `summary.json` with every
//! contract key, `run.h5` in the layout of the README's Outputs, both transports,
//! and no shared memory left behind.

use slurry_tests::*;

/// Pure fluid between the walls (no particles) is exactly plane Couette
/// flow, whose wall shear stress is μγ̇, so η_r = 1. The fluid crate holds
/// the steady profile to round-off (fluid/tests/couette.rs); 1e-9 leaves
/// room for the summation of ~500 samples.
const ETA_R_TOLERANCE: f64 = 1e-9;

fn run_tiny(name: &str, transport: &str) -> (std::path::PathBuf, serde_json::Value) {
    run_tiny_with(name, transport, &[])
}

fn run_tiny_with(
    name: &str,
    transport: &str,
    sets: &[&str],
) -> (std::path::PathBuf, serde_json::Value) {
    run_edited(name, transport, sets, |t| t)
}

/// As [`run_tiny_with`] with the tiny config's text passed through `edit`
/// first (for keys `--set` cannot remove).
fn run_edited(
    name: &str,
    transport: &str,
    sets: &[&str],
    edit: impl Fn(String) -> String,
) -> (std::path::PathBuf, serde_json::Value) {
    let dir = scratch(name);
    let config = tiny_config(&dir, 0.05, "");
    std::fs::write(&config, edit(std::fs::read_to_string(&config).unwrap())).unwrap();
    let out = dir.join("out");
    let s = run_ok(&config, &out, transport, sets);
    (out, s)
}

#[test]
fn coupled_run_writes_summary_and_h5() {
    let (out, s) = run_tiny("coupled_shm", "shm");
    for key in SUMMARY_KEYS {
        assert!(s.get(key).is_some(), "summary.json lacks '{key}': {s}");
    }
    assert_eq!(s["status"], "ok");
    assert_eq!(s["particle_count"], 5);
    assert_eq!(s["mean_shear_rate"], 1e5);
    // Five resolved spheres (φ ≈ 1 %, d/L = 0.27) make the suspension more
    // viscous than the fluid. Not an accuracy check (that is the dilute
    // Einstein study): Einstein gives 1.025 unbounded, the
    // walls raise it (paper Fig. 4); 1.5 bounds any sane answer at 1 %.
    let eta = s["relative_viscosity"].as_f64().unwrap();
    assert!(eta > 1.0 && eta < 1.5, "eta_r = {eta}");
    // the second estimate, from the particles' stresslets (Batchelor 1970)
    let eta_s = s["relative_viscosity_stresslet"].as_f64().unwrap();
    assert!(
        eta_s > 1.0 && eta_s < 1.5,
        "eta_r from stresslets = {eta_s}"
    );
    assert!(s["relative_viscosity_stderr"].as_f64().unwrap() < 0.05);
    // strain 0.05 at 1e5 1/s = 5e-7 s; n = 9 sub-steps of 1e-10 s (τ_p/2 bound): 556 fluid
    // steps, the last one shortened to 5 sub-steps so that the run ends on 5e-7 s, 5000
    // particle steps in all.
    let fluid_steps = s["fluid_steps"].as_u64().unwrap();
    assert_eq!(fluid_steps, (5e-7f64 / 9e-10).ceil() as u64);
    assert_eq!(
        s["particle_steps"].as_u64().unwrap(),
        9 * (fluid_steps - 1) + 5
    );
    let phi = s["volume_fraction"].as_f64().unwrap();
    let expect = 5.0 * std::f64::consts::PI / 6.0 * 0.54e-6f64.powi(3) / 8e-18;
    assert!((phi - expect).abs() < 1e-12, "{phi} vs {expect}");
    assert_eq!(s["config"]["domain"]["cells"][0], 16);
    // D/L of Fig. 4: 0.54 µm in a 2 µm gap.
    assert!((s["diameter_over_gap"].as_f64().unwrap() - 0.27).abs() < 1e-12);
    // The empirical models at the run's φ, beside the simulated value.
    let e = &s["empirical"];
    assert!((e["einstein"].as_f64().unwrap() - (1.0 + 2.5 * phi)).abs() < 1e-12);
    let mo = 1.0 + 3.0 * phi / (1.0 - phi / 0.57);
    assert!((e["mori_ototake_057"].as_f64().unwrap() - mo).abs() < 1e-12);
    for key in [
        "batchelor_green",
        "mori_ototake_052",
        "krieger_dougherty_064",
    ] {
        assert!(e[key].as_f64().unwrap() > 1.0, "{key}");
    }
    // The tiny scene starts averaging at strain 0: MSER decides, and a fixed rule keeps 0.
    assert!(
        s["averaging"]["startup_rule"]
            .as_str()
            .unwrap()
            .starts_with("mser")
    );

    // The scene analysis: each decision with its reason. The tiny slurry is Stokes flow, so
    // the advective term is dropped, and the approximation is named among the caveats.
    let analysis = s["physics"]["analysis"]
        .as_array()
        .expect("physics.analysis");
    let stages: Vec<&str> = analysis
        .iter()
        .map(|d| d["stage"].as_str().unwrap())
        .collect();
    assert_eq!(
        stages,
        [
            "particle process",
            "advection",
            "torque",
            "contact search",
            "DLVO",
            "double layer"
        ]
    );
    // The glycol's double layer at 1 mM is what keeps the particles apart: computed.
    assert_eq!(analysis[5]["skipped"], false, "{}", analysis[5]);
    let advection = &analysis[1];
    assert!(
        advection["skipped"] == true && advection["approximation"] == true,
        "{advection}"
    );
    assert!(
        s["physics"]["caveats"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c.as_str().unwrap().starts_with("advection skipped")),
        "{}",
        s["physics"]["caveats"]
    );

    // run.h5: config, provenance, equal-length time series, and the
    // particles and fields of the solvers through external links.
    let h5 = hdf5::File::open(out.join("run.h5")).expect("run.h5");
    let config: hdf5::types::VarLenUnicode = h5.dataset("config").unwrap().read_scalar().unwrap();
    assert!(config.as_str().contains("[particles]"));
    let prov = h5.group("provenance").unwrap();
    assert!(prov.attr("version").is_ok() && prov.attr("command_line").is_ok());
    // Per-stage timers of both solvers, summed over the run: every stage that runs took
    // time, and the fluid's stages add up to no more than its compute time.
    let timings = h5.group("timings").unwrap();
    let stage = |n: &str| -> f64 { timings.dataset(n).unwrap().read_scalar().unwrap() };
    for n in [
        "advection",
        "viscous",
        "poisson",
        "correct",
        "contacts",
        "integration",
    ] {
        assert!(stage(n) > 0.0, "stage {n}");
    }
    let fluid_sum: f64 = [
        "advection",
        "viscous",
        "forcing",
        "poisson",
        "correct",
        "diagnostics",
    ]
    .iter()
    .map(|n| stage(n))
    .sum();
    let fluid_compute = s["timings_s"]["fluid_compute"].as_f64().unwrap();
    assert!(
        fluid_sum <= fluid_compute * 1.001,
        "{fluid_sum} > {fluid_compute}"
    );
    let ts = h5.group("timeseries").unwrap();
    let n = fluid_steps as usize;
    for name in [
        "time",
        "wall_shear_stress",
        "relative_viscosity",
        "kinetic_energy_fluid",
        "kinetic_energy_particles",
        "mean_coordination_number",
    ] {
        let d = ts
            .dataset(name)
            .unwrap_or_else(|_| panic!("/timeseries/{name}"));
        assert_eq!(d.size(), n, "/timeseries/{name}");
    }
    let particles = h5
        .group("particles")
        .expect("/particles (link to particles.h5)");
    let steps = particles.member_names().unwrap();
    assert!(steps.len() >= 2, "snapshots: {steps:?}");
    let last = particles.group(steps.last().unwrap()).unwrap();
    let t: f64 = last.attr("time").unwrap().read_scalar().unwrap();
    // The run ends on its duration, 5e-7 s.
    assert_eq!(t, 5e-7, "final snapshot time {t}");
    for name in [
        "position",
        "velocity",
        "angular_velocity",
        "force_hydro",
        "torque_hydro",
    ] {
        assert_eq!(last.dataset(name).unwrap().shape(), vec![5, 3], "{name}");
    }
    assert_eq!(last.dataset("id").unwrap().shape(), vec![5]);
    let x: Vec<f64> = last.dataset("position").unwrap().read_raw().unwrap();
    assert!(x.iter().all(|v| v.is_finite() && *v >= 0.0 && *v <= 2e-6));
    let fields = h5.group("fields").expect("/fields (link to fields.h5)");
    let f = fields
        .group(fields.member_names().unwrap().last().unwrap())
        .unwrap();
    assert_eq!(f.dataset("u").unwrap().shape(), vec![16, 16, 16]);
    // The velocity stays within the wall speeds ±U/2 = ±0.1 m/s (the
    // spheres only slow the flow down locally).
    let u: Vec<f64> = f.dataset("u").unwrap().read_raw().unwrap();
    assert!(
        u.iter().all(|v| v.is_finite() && v.abs() <= 0.1 + 1e-9),
        "u out of bounds"
    );
}

/// Without particles the coupled run is exact plane Couette flow: η_r = 1.
#[test]
fn coupled_run_without_particles_is_plane_couette() {
    let dir = scratch("couette");
    let config = tiny_config(&dir, 0.05, "");
    let out = dir.join("out");
    let (s, stderr) = run_ok_logged(&config, &out, "shm", &["particles.count=0"]);
    // The run's first line names what the scene analysis skipped.
    let first = stderr.lines().next().unwrap_or_default();
    assert!(
        first.contains("; not needed, skipped: particle process, advection, contact search ("),
        "{first}"
    );
    assert_eq!(s["status"], "ok");
    assert_eq!(s["particle_count"], 0);
    let eta = s["relative_viscosity"].as_f64().unwrap();
    assert!((eta - 1.0).abs() < ETA_R_TOLERANCE, "eta_r = {eta}");
    assert_eq!(
        s["relative_viscosity_stresslet"], 1.0,
        "no particles, no stresslet"
    );
    // The scene analysis: no particle process (its role is a thread of the coupler, so
    // no dem.log), and no advective term (plane Couette flow has none), both exact.
    let analysis = s["physics"]["analysis"].as_array().unwrap();
    for stage in ["particle process", "advection"] {
        let d = analysis.iter().find(|d| d["stage"] == stage).unwrap();
        assert!(d["skipped"] == true && d["approximation"] == false, "{d}");
    }
    assert!(out.join("fluid.log").exists() && !out.join("dem.log").exists());
    // u at the cell centres next to the top wall (j = 15, y = 15.5 dy):
    // the Couette profile u = U (y/Ly - 1/2) with U = γ̇ Ly = 0.2 m/s.
    let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
    let fields = h5.group("fields").unwrap();
    let f = fields
        .group(fields.member_names().unwrap().last().unwrap())
        .unwrap();
    let u: Vec<f64> = f.dataset("u").unwrap().read_raw().unwrap();
    let top = u[16 * 15];
    assert!(
        (top - 0.2 * (15.5 / 16.0 - 0.5)).abs() < 1e-12,
        "u near the top wall {top}"
    );
}

/// The serial scheme's drag response (`coupling.drag_response`, 5 by default) moves η_r of
/// this dilute scene by less than its error bar against the held load (0, with the in-turn
/// forcing it needs; the particles barely change speed within a fluid step in ethylene
/// glycol).
#[test]
fn coupled_run_with_the_drag_response() {
    let (_, plain) = run_tiny_with(
        "drag_response_off",
        "shm",
        &[
            "coupling.drag_response=0.0",
            "fluid.ibm.overlapping_bands=\"in_turn\"",
        ],
    );
    let (_, s) = run_tiny_with(
        "drag_response",
        "shm",
        &["fluid.ibm.overlapping_bands=\"in_turn\""],
    );
    assert_eq!(s["status"], "ok");
    assert_eq!(s["config"]["coupling"]["drag_response"], 5.0);
    let (a, b) = (
        plain["relative_viscosity"].as_f64().unwrap(),
        s["relative_viscosity"].as_f64().unwrap(),
    );
    let err = s["relative_viscosity_stderr"].as_f64().unwrap();
    assert!(a != b, "the response changes the run");
    assert!(
        (a - b).abs() < err,
        "eta_r {a} held, {b} with the response, error {err}"
    );
}

/// `dlvo.evaluate_every` reaches the particle solver (the run's bits change), "auto"
/// resolves to the interval of the stability report, which `summary.json` records
/// (`physics.dlvo_evaluate_every`), and the default is every step. Here the contact
/// period decides: a third of 2π √(m*/kn) = 1.43e-9 s for 0.54 µm silica at kn = 2e3 N/m
/// is 4.8 steps of 1e-10 s, so 4. The tiny scene's DLVO forces are 4 % of the shear drag,
/// so η_r moves by far less than its error bar.
#[test]
fn the_dlvo_interval_reaches_the_particles_and_the_summary() {
    let (_, every_step) = run_tiny_with("dlvo_every_1", "shm", &[]);
    assert_eq!(every_step["physics"]["dlvo_evaluate_every"], 1);
    let (_, auto) = run_tiny_with("dlvo_every_auto", "shm", &["dlvo.evaluate_every=\"auto\""]);
    assert_eq!(auto["status"], "ok");
    assert_eq!(auto["config"]["dlvo"]["evaluate_every"], "auto");
    assert_eq!(auto["physics"]["dlvo_evaluate_every"], 4);
    let (a, b) = (
        every_step["relative_viscosity"].as_f64().unwrap(),
        auto["relative_viscosity"].as_f64().unwrap(),
    );
    let err = auto["relative_viscosity_stderr"].as_f64().unwrap();
    assert!(a != b, "the interval changes the particles' run");
    assert!(
        (a - b).abs() < err,
        "eta_r {a} every step, {b} every 4, error {err}"
    );
}

/// The optional lubrication correction (`[lubrication]`, in the particle solver) runs.
#[test]
fn coupled_run_with_lubrication() {
    let (_, s) = run_tiny_with("lubrication", "shm", &["lubrication.enabled=true"]);
    assert_eq!(s["status"], "ok");
    assert_eq!(s["config"]["lubrication"]["enabled"], true);
    let eta = s["relative_viscosity"].as_f64().unwrap();
    assert!(eta > 1.0 && eta < 1.5, "eta_r = {eta}");
}

/// Each solver names its stages with Ready, and `summary.json` reports every stage's time
/// under its solver's name (the fluid's forcing, the particles' DLVO), summing to no more
/// than the solver's compute time.
#[test]
fn stage_times_are_reported_under_the_solvers_names() {
    let (_, s) = run_tiny("stage_names", "shm");
    let t = &s["timings_s"];
    for (role, names) in [
        (
            "fluid",
            &[
                "advection",
                "viscous",
                "forcing",
                "poisson",
                "correct",
                "diagnostics",
            ][..],
        ),
        (
            "dem",
            &[
                "neighbour_search",
                "contacts",
                "dlvo",
                "drag",
                "integration",
                "lubrication",
            ][..],
        ),
    ] {
        let stages = t["stages"][role]
            .as_object()
            .expect("a stages object per role");
        let listed: Vec<&str> = stages.keys().map(String::as_str).collect();
        assert_eq!(listed.len(), names.len(), "{role}: {listed:?}");
        for n in names {
            assert!(stages[*n].as_f64().is_some_and(|v| v >= 0.0), "{role}.{n}");
        }
        let sum: f64 = stages.values().filter_map(|v| v.as_f64()).sum();
        let compute = t[format!("{role}_compute")].as_f64().unwrap();
        assert!(
            sum <= compute * (1.0 + 1e-9) + 1e-6,
            "{role}: {sum} > {compute}"
        );
    }
    assert!(t["stages"]["fluid"]["forcing"].as_f64().unwrap() > 0.0);
}

/// The in-process transport runs the same code on the same data: the
/// physics values are bit-identical to the shared-memory run.
#[test]
fn local_transport_matches_shared_memory() {
    let (_, a) = run_tiny("transport_shm", "shm");
    let (_, b) = run_tiny("transport_local", "local");
    assert_eq!(b["transport"], "local");
    for key in [
        "relative_viscosity",
        "relative_viscosity_stderr",
        "apparent_viscosity",
        "fluid_steps",
        "particle_steps",
        "mean_coordination_number",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
}

/// `--transport local` runs the configured fluid program: the lattice Boltzmann solver as a
/// thread gives the bits its process gives.
#[test]
fn local_transport_runs_the_configured_fluid_program() {
    let lbm = ["coupling.fluid_program=\"fluid-lbm\""];
    let (_, a) = run_tiny_with("lbm_shm", "shm", &lbm);
    let (_, b) = run_tiny_with("lbm_local", "local", &lbm);
    assert_eq!(b["transport"], "local");
    assert_eq!(b["config"]["coupling"]["fluid_program"], "fluid-lbm");
    for key in [
        "relative_viscosity",
        "relative_viscosity_stderr",
        "fluid_steps",
    ] {
        assert_eq!(a[key], b[key], "{key}");
    }
    // The DNS gives another number on the same scene: the program really changed.
    let (_, dns) = run_tiny("lbm_local_dns", "local");
    assert_ne!(dns["relative_viscosity"], b["relative_viscosity"]);
}

/// `--transport local` refuses a program it cannot run as a thread, naming the key, before
/// anything starts (exit 2).
#[test]
fn local_transport_refuses_a_program_it_cannot_run_in_process() {
    let dir = scratch("local_refuses");
    let config = tiny_config(&dir, 0.02, "");
    for (key, value) in [
        ("coupling.fluid_program", "stokes-fluid"),
        ("coupling.dem_program", "/usr/bin/true"),
    ] {
        let set = format!("{key}=\"{value}\"");
        let out = dir.join("out");
        let o = slurry(&[
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--transport",
            "local",
            "--set",
            &set,
        ]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains(&format!("config error at {key} = '{value}'"))
                && stderr.contains("--transport shm"),
            "{stderr}"
        );
        assert!(!out.join("summary.json").exists());
    }
}

/// Each solver alone writes its run.h5.
#[test]
fn solvers_run_alone() {
    let dir = scratch("alone");
    let config = tiny_config(&dir, 0.02, "");
    for name in ["dem", "fluid"] {
        let out = dir.join(name);
        let o = program(
            name,
            &[
                "run",
                config.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        assert!(
            o.status.success(),
            "{name} run: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
        assert!(h5.dataset("config").is_ok());
        let t = h5.group("timeseries").unwrap().dataset("time").unwrap();
        assert_eq!(t.size(), (2e-7f64 / 9e-10).ceil() as usize, "{name}");
    }
    let fluid = hdf5::File::open(dir.join("fluid").join("run.h5")).unwrap();
    let tau: Vec<f64> = fluid
        .group("timeseries")
        .unwrap()
        .dataset("wall_shear_stress")
        .unwrap()
        .read_raw()
        .unwrap();
    // plane Couette: τ = μ γ̇ = 21e-3 · 1e5 = 2100 Pa at every step
    assert!(
        tau.iter().all(|t| (t - 2100.0).abs() < 1e-8),
        "{:?}",
        &tau[..3]
    );
    let dem = hdf5::File::open(dir.join("dem").join("run.h5")).unwrap();
    let snaps = dem.group("particles").unwrap().member_names().unwrap();
    assert!(!snaps.is_empty());
}

/// `slurry check` prints the scene and its bounds and starts nothing.
#[test]
fn check_prints_the_scene() {
    let dir = scratch("check");
    let config = tiny_config(&dir, 0.05, "");
    let o = slurry(&["check", config.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        text.contains("particle response time") && text.contains("<- decides"),
        "{text}"
    );
    assert!(text.contains("subcycles n = 9"), "{text}");
    // The dem's own bounds, from the solver the pre-flight built: the normal contact
    // period 2π√(m*/kn) of two 0.54 µm silica spheres (m* = m/2, kn = 2000 N/m) limits.
    let m = 2500.0 * std::f64::consts::PI / 6.0 * 0.54e-6f64.powi(3);
    let period = 2.0 * std::f64::consts::PI * (0.5 * m / 2000.0).sqrt();
    assert!(
        text.contains("bounds on dt_particle")
            && text.contains(&format!("contact (normal)           period {period:.4e} s"))
            && text.contains("limited by the normal contact spring"),
        "{text}"
    );
    assert!(
        text.contains("checkpoints every 1000 fluid steps"),
        "{text}"
    );
    // The scene analysis, one line per stage with the numbers that decided it.
    assert!(
        text.contains("advection         skipped (approximation): Stokes flow")
            && text.contains("torque            computed: the fluid exerts a torque")
            && text.contains("DLVO              computed: largest force"),
        "{text}"
    );
    // Everything computed on request.
    let o = slurry(&[
        "check",
        config.to_str().unwrap(),
        "--set",
        "analysis.skip_unneeded=false",
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && !text.contains("skipped"), "{text}");
}

/// `dem run` with the Stokes-drag approximation: a lone particle in the
/// imposed shear relaxes to the local flow velocity u = γ̇ (y − Ly/2) within
/// a few response times τ_p = ρ_p d²/(18μ) = 1.9e-9 s; after 2e-7 s (≈ 100
/// τ_p) the residual is e^-100 of the start, so only the velocity-Verlet
/// splitting error of the drag term is left (relative 1e-6 is generous).
/// A coupled run refuses the closure (it computes the real load).
#[test]
fn dem_alone_with_stokes_drag_follows_the_shear() {
    let dir = scratch("stokes_drag");
    let config = tiny_config(&dir, 0.02, "");
    let out = dir.join("dem");
    let o = program(
        "dem",
        &[
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "particles.count=1",
            "--set",
            "particles.drag_closure=stokes",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
    let particles = h5.group("particles").unwrap();
    let last = particles
        .group(particles.member_names().unwrap().last().unwrap())
        .unwrap();
    let x: Vec<f64> = last.dataset("position").unwrap().read_raw().unwrap();
    let v: Vec<f64> = last.dataset("velocity").unwrap().read_raw().unwrap();
    let u = 1e5 * (x[1] - 1e-6);
    assert!((v[0] - u).abs() <= 1e-6 * 0.1, "v_x {} vs u(y) {u}", v[0]);
    assert!(v[1].abs() < 1e-9 && v[2].abs() < 1e-9, "{v:?}");

    let refused = slurry(&[
        "check",
        config.to_str().unwrap(),
        "--set",
        "particles.drag_closure=stokes",
    ]);
    // `slurry check` validates a coupled run, as `slurry run` does.
    assert_eq!(
        refused.status.code(),
        Some(2),
        "check refuses it as run does"
    );
    let refused = slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        dir.join("coupled").to_str().unwrap(),
        "--set",
        "particles.drag_closure=stokes",
    ]);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("particles.drag_closure"));
}

/// `run.xdmf` is well-formed XML (balanced tags) and every HDF5 path it
/// names exists with the dimensions it states, so ParaView can open it.
#[test]
fn xdmf_index_points_at_real_datasets() {
    let (out, _) = run_tiny("xdmf", "shm");
    let text = std::fs::read_to_string(out.join("run.xdmf")).expect("run.xdmf");
    assert!(text.starts_with("<?xml") && text.contains("<Xdmf Version=\"3.0\">"));
    // balanced tags
    let mut stack: Vec<String> = Vec::new();
    for tag in text
        .split('<')
        .skip(1)
        .map(|t| t.split('>').next().unwrap())
    {
        if tag.starts_with('?') || tag.ends_with('/') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop().as_deref(), Some(name), "unbalanced </{name}>");
        } else {
            stack.push(tag.split_whitespace().next().unwrap().to_owned());
        }
    }
    assert!(stack.is_empty(), "unclosed: {stack:?}");
    // every HDF data item resolves
    let mut checked = 0;
    for item in text.split("<DataItem ").skip(1) {
        if !item.contains("Format=\"HDF\"") {
            continue;
        }
        let dims: Vec<usize> = item
            .split("Dimensions=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap()
            .split_whitespace()
            .map(|d| d.parse().unwrap())
            .collect();
        let body = item.split('>').nth(1).unwrap().split('<').next().unwrap();
        let (file, path) = body.split_once(':').unwrap();
        let h5 = hdf5::File::open(out.join(file)).unwrap();
        let d = h5.dataset(path).unwrap_or_else(|_| panic!("{file}:{path}"));
        assert_eq!(d.shape(), dims, "{file}:{path}");
        checked += 1;
    }
    // 4 fields + 6 particle items per snapshot, at least 2 snapshots each
    assert!(checked >= 2 * 4 + 2 * 6, "only {checked} data items");
}

/// Collision scenes: no shear and a fully periodic box work for the
/// particles alone; the time is then given in seconds.
#[test]
fn dem_alone_without_shear_in_a_periodic_box() {
    let dir = scratch("periodic_no_shear");
    let config = tiny_config(&dir, 0.02, "");
    let out = dir.join("dem");
    let o = program(
        "dem",
        &[
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "domain.y_boundary=periodic",
            "--set",
            "shear.rate=0",
        ],
    );
    // a duration in strain without shear is refused, naming the key to use
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("time.duration_strain") && err.contains("time.duration in seconds"),
        "{err}"
    );
    let config = tiny_config(&dir, 0.02, "");
    let text = std::fs::read_to_string(&config)
        .unwrap()
        .replace("duration_strain = 0.02", "duration = 2e-8")
        .replace("snapshot_every_strain = 0.02", "snapshot_every = 1e-8");
    std::fs::write(&config, text).unwrap();
    let o = program(
        "dem",
        &[
            "run",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--set",
            "domain.y_boundary=periodic",
            "--set",
            "shear.rate=0",
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
    let ke: Vec<f64> = h5
        .group("timeseries")
        .unwrap()
        .dataset("kinetic_energy_particles")
        .unwrap()
        .read_raw()
        .unwrap();
    // particles start at rest, no shear, no fluid: only DLVO moves them,
    // and the (repulsive, tiny) double layer leaves them almost at rest
    assert!(ke.iter().all(|e| e.is_finite() && *e >= 0.0), "{ke:?}");
    let tau: Vec<f64> = h5
        .group("timeseries")
        .unwrap()
        .dataset("wall_shear_stress")
        .unwrap()
        .read_raw()
        .unwrap();
    assert!(tau.iter().all(|t| t.is_nan()), "no fluid: written as NaN");
}

/// Config keys the other tests do not reach, each with an observable effect:
/// an explicit `list` of particles held `fixed` (they do not move), no field
/// output (`output.fields = false`: no fields.h5), a time series sampled
/// every 2 fluid steps, and the `block` wait mode; then a `lattice` with
/// `busy` waiting.
#[test]
fn list_fixed_no_fields_sparse_series_and_wait_modes() {
    let (out, s) = run_edited(
        "list_fixed",
        "shm",
        &[
            "particles.arrangement=list",
            "particles.positions=[[0.5e-6, 0.6e-6, 0.5e-6], [1.4e-6, 1.3e-6, 1.5e-6]]",
            "particles.motion=fixed",
            "output.fields=false",
            "output.timeseries_every=2",
            "coupling.wait=block",
        ],
        |t| t.replace("count = 5\n", ""),
    );
    assert_eq!(s["status"], "ok");
    assert_eq!(s["particle_count"], 2);
    assert!(!out.join("fields.h5").exists(), "fields were written");
    let steps = s["fluid_steps"].as_u64().unwrap() as usize;
    let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
    let n = h5
        .group("timeseries")
        .unwrap()
        .dataset("time")
        .unwrap()
        .size();
    assert_eq!(n, steps.div_ceil(2), "every 2nd step and the last");
    let particles = h5.group("particles").unwrap();
    let last = particles
        .group(particles.member_names().unwrap().last().unwrap())
        .unwrap();
    let x: Vec<f64> = last.dataset("position").unwrap().read_raw().unwrap();
    assert_eq!(
        x,
        vec![0.5e-6, 0.6e-6, 0.5e-6, 1.4e-6, 1.3e-6, 1.5e-6],
        "fixed particles moved"
    );
    let f: Vec<f64> = last.dataset("force_hydro").unwrap().read_raw().unwrap();
    assert!(
        f.iter().any(|v| *v != 0.0),
        "held particles feel the shear flow"
    );

    let (_, s) = run_tiny_with(
        "lattice_busy",
        "shm",
        &["particles.arrangement=lattice", "coupling.wait=busy"],
    );
    assert_eq!(s["status"], "ok");
    assert_eq!(s["particle_count"], 5);
}

/// `rheology.startup = "fixed"` averages from `time.average_from_strain` whatever the
/// series does; the default MSER rule may only start later.
#[test]
fn fixed_startup_rule_keeps_the_configured_window() {
    let (_, fixed) = run_tiny_with(
        "startup_fixed",
        "shm",
        &[
            "rheology.startup=\"fixed\"",
            "time.average_from_strain=0.01",
        ],
    );
    let a = &fixed["averaging"];
    assert!(
        a["startup_rule"].as_str().unwrap().starts_with("fixed"),
        "{a}"
    );
    assert!(
        (a["window_start_strain"].as_f64().unwrap() - 0.01).abs() < 1e-9,
        "{a}"
    );
    let (_, mser) = run_tiny_with("startup_mser", "shm", &["time.average_from_strain=0.01"]);
    assert!(mser["averaging"]["window_start_strain"].as_f64().unwrap() >= 0.01 - 1e-9);
}

/// `dlvo.cutoff_tolerance` reaches the particle solver: with van der Waals dominant (water's
/// Hamaker constant, the double layer screened as in configs/fig8_diameter_3um.toml), 0.27 µm
/// particles in a 1.5 µm box do not fit the default DLVO reach (cutoff gap
/// 15 nm/√1e-3 = 0.47 µm; the solver needs 2 r + cutoff + skin ≤ L/2), and do at 1e-2
/// (cutoff 150 nm). The first is refused before any solver starts (exit 2, the key named:
/// the particle solver's checks run in `slurry`'s pre-flight).
#[test]
fn dlvo_cutoff_tolerance_sets_the_pair_reach() {
    let small = [
        "particles.diameter=0.27e-6",
        "domain.size=[1.5e-6,1.5e-6,1.5e-6]",
        "domain.cells=[24,24,24]",
        "time.dt_particle=5e-11",
        "particles.count=3",
        "dlvo.hamaker=1.42e-20",
        "dlvo.zeta_potential=-0.01",
        "dlvo.ionic_strength=0.079",
    ];
    let dir = scratch("dlvo_reach");
    let config = tiny_config(&dir, 0.01, "");
    let out = dir.join("out");
    let mut args = vec![
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    for s in small {
        args.extend(["--set", s]);
    }
    let o = slurry(&args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("config error at 'domain.size'")
            && stderr.contains("pair reach")
            && stderr.contains("dlvo.cutoff_tolerance"),
        "{stderr}"
    );
    assert!(!stderr.contains("slurry: run "), "a run started: {stderr}");
    let sets: Vec<&str> = small
        .iter()
        .copied()
        .chain(["dlvo.cutoff_tolerance=1e-2"])
        .collect();
    let (_, s) = run_tiny_with("dlvo_reach_ok", "shm", &sets);
    assert_eq!(s["status"], "ok");
}

/// The parallel scheme (both solvers at once, the particles with the previous fluid step's
/// load and the lag correction) on a dense water scene: η_r agrees with the serial scheme's
/// within its error bar (measured: 1.966572 against 1.965242 ± 3.0e-3, 0.45 of it), while
/// the same scene with the correction off (`lag_drag_factor = 0`) breaks the fluid's CFL
/// bound as the particle velocities oscillate (the instability the correction removes).
/// `slurry check` and `summary.json` name the scheme, and a caveat says it is not bitwise
/// the serial one.
#[test]
fn parallel_scheme_agrees_with_serial_where_the_uncorrected_lag_blows_up() {
    let dir = scratch("scheme_parallel");
    let config = water_config(&dir, 0.1, "");
    // Every band computed at every step, the prefetch's most work (with kept bands, the
    // default, it computes those the next step computes again: checked at the end).
    let every = "fluid.ibm.band_refresh_cells=0";
    let serial = run_ok(&config, &dir.join("serial"), "shm", &[every]);
    let (parallel, log) = run_ok_logged(
        &config,
        &dir.join("parallel"),
        "shm",
        &["coupling.scheme=\"parallel\"", every],
    );
    assert!(log.contains("slurry: coupling parallel"), "{log}");
    // The fluid computes each step's bands ahead, as the particles' positions arrive
    // (`fluid/src/band_prefetch.rs`); without that the run is the same, bit for bit.
    // A run of `config` into `dir/out` with `env`, whose η_r and its error must be
    // `reference`'s to the last bit.
    let same_run =
        |out: &str, sets: &[&str], env: &[(&str, &str)], reference: &serde_json::Value| {
            let mut cmd = std::process::Command::new(bin("slurry"));
            cmd.args(["run", config.to_str().unwrap(), "--out"])
                .arg(dir.join(out))
                .envs(env.iter().copied());
            for set in sets {
                cmd.args(["--set", set]);
            }
            let o = cmd.output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let s = summary(&dir.join(out));
            for key in ["relative_viscosity", "relative_viscosity_stderr"] {
                assert_eq!(s[key], reference[key], "{key} of {out}");
            }
        };
    same_run(
        "parallel_no_prefetch",
        &["coupling.scheme=\"parallel\"", every],
        &[("SLURRY_BAND_PREFETCH", "off")],
        &parallel,
    );
    let fluid_log = |d: &str| std::fs::read_to_string(dir.join(d).join("fluid.log")).unwrap();
    // The prefetch was used: a launch matched some of the steps, those whose positions
    // arrived while the fluid still computed the step before. Since the coupler sends
    // each Advance ahead, a step starts as soon as its positions arrive, so how many match
    // depends on the machine's load (on 2 cores, 30-70 % of these 441 steps with the other
    // tests of this file running, 85-99 % alone: a timing, not asserted). Whichever thread
    // computed which band, the bands are the same (the runs above and below, bit for bit;
    // the unit tests of band_prefetch.rs).
    let log = fluid_log("parallel");
    let missed: u64 = log
        .lines()
        .find(|l| l.contains("bands computed ahead"))
        .and_then(|l| l.split("; ").nth(1))
        .and_then(|l| l.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no prefetch summary in fluid.log: {log}"));
    let steps = parallel["fluid_steps"].as_u64().unwrap();
    assert!(missed < steps, "{missed} of {steps} steps missed: {log}");
    assert!(!fluid_log("parallel_no_prefetch").contains("bands computed ahead"));
    assert!(!fluid_log("serial").contains("bands computed ahead"));
    // Forced on in the serial scheme, with two fluid threads (the fluid's share of the
    // bands then runs over its pool): the serial run, bit for bit.
    same_run(
        "serial_prefetch",
        &[every],
        &[("SLURRY_BAND_PREFETCH", "on"), ("RAYON_NUM_THREADS", "2")],
        &serial,
    );
    let log = fluid_log("serial_prefetch");
    assert!(
        log.contains("bands computed ahead") && log.contains("2 threads in the fluid's pool"),
        "{log}"
    );
    // With kept bands (the default) the thread computes ahead the bands the next step
    // computes again; the same bits as the step computing them itself.
    let kept = run_ok(
        &config,
        &dir.join("parallel_kept"),
        "shm",
        &["coupling.scheme=\"parallel\""],
    );
    assert!(fluid_log("parallel_kept").contains("bands computed ahead"));
    assert_eq!(kept["config"]["fluid"]["ibm"]["band_refresh_cells"], 0.05);
    assert_eq!(kept["config"]["fluid"]["ibm"]["band_lead"], true);
    same_run(
        "parallel_kept_no_prefetch",
        &["coupling.scheme=\"parallel\""],
        &[("SLURRY_BAND_PREFETCH", "off")],
        &kept,
    );
    assert!(!fluid_log("parallel_kept_no_prefetch").contains("bands computed ahead"));
    let (a, b) = (
        serial["relative_viscosity"].as_f64().unwrap(),
        parallel["relative_viscosity"].as_f64().unwrap(),
    );
    let err = serial["relative_viscosity_stderr"].as_f64().unwrap();
    assert!(
        (a - b).abs() < err,
        "serial {a} parallel {b} (stderr {err})"
    );
    assert_eq!(serial["subcycles"], 227);
    assert_eq!(parallel["config"]["coupling"]["scheme"], "parallel");
    let scheme = parallel["physics"]["coupling_scheme"].as_str().unwrap();
    assert!(scheme.starts_with("parallel"), "{scheme}");
    assert!(
        parallel["physics"]["caveats"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c.as_str().unwrap().contains("parallel coupling scheme")),
        "{}",
        parallel["physics"]["caveats"]
    );
    let o = slurry(&[
        "check",
        config.to_str().unwrap(),
        "--set",
        "coupling.scheme=\"parallel\"",
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("coupling    parallel"), "{stdout}");
    let o = slurry(&[
        "run",
        config.to_str().unwrap(),
        "--out",
        dir.join("uncorrected").to_str().unwrap(),
        "--set",
        "coupling.scheme=\"parallel\"",
        "--set",
        "coupling.lag_drag_factor=0",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the uncorrected lag ran: {stderr}");
    assert!(stderr.contains("advective CFL"), "{stderr}");
}
