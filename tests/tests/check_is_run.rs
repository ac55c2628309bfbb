//! One validation path: what `slurry run` refuses before its first step, `slurry check`
//! refuses with the same message and exit code 2, and a refused run leaves its output
//! folder untouched. Also the overrides that compose (`--unset`, `time.dt_particle =
//! "auto"`) and the caveats `slurry check` predicts.

use slurry_tests::*;

/// `slurry check` and `slurry run` on the same config and arguments: both exit 2 with the
/// same message, and the run creates no output folder.
fn both_refuse(name: &str, extra: &[&str], key: &str) {
    let dir = scratch(name);
    let config = tiny_config(&dir, 0.02, "");
    let cfg = config.to_str().unwrap();
    let out = dir.join("out");
    let mut check = vec!["check", cfg];
    check.extend(extra);
    let c = slurry(&check);
    let c_err = String::from_utf8_lossy(&c.stderr).into_owned();
    assert_eq!(c.status.code(), Some(2), "check: {c_err}");
    assert!(c_err.contains(key), "check names {key}: {c_err}");
    let mut run = vec!["run", cfg, "--out", out.to_str().unwrap()];
    run.extend(extra);
    let r = slurry(&run);
    let r_err = String::from_utf8_lossy(&r.stderr).into_owned();
    assert_eq!(r.status.code(), Some(2), "run: {r_err}");
    assert_eq!(c_err, r_err, "check and run say the same");
    assert!(!out.exists(), "a refused run leaves no folder");
}

/// The first shell word of `s`: up to a blank, or the whole of a quoted one unquoted.
fn shell_word(s: &str) -> String {
    match s.chars().next() {
        Some(q @ ('\'' | '"')) => s[1..].split(q).next().unwrap_or_default().to_owned(),
        _ => s.split_whitespace().next().unwrap_or_default().to_owned(),
    }
}

/// `V1,V2,...` split at the commas outside brackets and quotes, as `slurry sweep` does.
fn toml_values(list: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quoted) = (Vec::new(), String::new(), 0, false);
    for ch in list.chars() {
        match ch {
            '"' => quoted = !quoted,
            '[' if !quoted => depth += 1,
            ']' if !quoted => depth -= 1,
            ',' if depth == 0 && !quoted => {
                out.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    out.push(cur);
    out
}

/// Every shipped config is valid as shipped, and so is every point of the sweep its header
/// names (the `--vary` lists of the Table 1 studies zip a rate with its similarity factor).
#[test]
fn every_shipped_config_and_its_sweep_points_check() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    assert!(names.len() >= 10, "{names:?}");
    let mut points = 0;
    for config in &names {
        let cfg = config.to_str().unwrap();
        let o = slurry(&["check", cfg]);
        assert!(
            o.status.success(),
            "{cfg}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        // The sweep command of the header: its --vary lists, zipped.
        let text = std::fs::read_to_string(config)
            .unwrap()
            .replace("\\\n#", "");
        let lists: Vec<(String, Vec<String>)> = text
            .split("--vary ")
            .skip(1)
            .filter_map(|v| {
                let v = shell_word(v);
                let (key, values) = v.split_once('=')?;
                Some((key.to_owned(), toml_values(values)))
            })
            .collect();
        let Some(n) = lists.first().map(|l| l.1.len()) else {
            continue;
        };
        for i in 0..n {
            let mut args = vec!["check".to_owned(), cfg.to_owned()];
            for (key, values) in &lists {
                args.push("--set".into());
                args.push(format!("{key}={}", values[i]));
            }
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            let o = slurry(&args);
            assert!(
                o.status.success(),
                "{args:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            points += 1;
        }
    }
    // fig3-5 and both fig8s (3-4 points each), fig6's three Table 1 studies (5, 5, 4), both sec44s.
    assert!(points >= 31, "{points} sweep points checked");
}

#[test]
fn a_fluid_step_above_the_cfl_bound_is_refused_by_check_as_by_run() {
    // At 1e9 1/s the CFL bound (2e-11 s) is below one particle step of 1e-10 s.
    both_refuse(
        "check_cfl",
        &["--set", "shear.rate=1e9"],
        "time.dt_particle",
    );
}

#[test]
fn a_missing_program_is_refused_by_check_as_by_run() {
    both_refuse(
        "check_program",
        &["--set", "coupling.fluid_program=\"/nonexistent/fluid\""],
        "coupling.fluid_program",
    );
}

#[test]
fn a_drag_closure_in_a_coupled_run_is_refused_by_check_as_by_run() {
    both_refuse(
        "check_drag",
        &["--set", "particles.drag_closure=\"stokes\""],
        "particles.drag_closure",
    );
}

#[test]
fn a_rolling_spring_without_a_limit_is_refused_by_check_as_by_run() {
    // A stiffness with a zero slider limit resists nothing: refused, naming the partner key.
    both_refuse(
        "check_rolling",
        &["--set", "contact.rolling_stiffness=1.0"],
        "contact.rolling_friction",
    );
}

#[test]
fn a_rolling_friction_out_of_range_is_refused_by_check_as_by_run() {
    both_refuse(
        "check_rolling_range",
        &[
            "--set",
            "contact.twisting_stiffness=1.0",
            "--set",
            "contact.twisting_friction=2.0",
        ],
        "contact.twisting_friction",
    );
}

#[test]
fn a_similarity_factor_that_makes_inertia_matter_is_refused_by_check_as_by_run() {
    // The tiny scene's particle Reynolds number is 3.9e-4 at 1e5 1/s: a factor 100 would
    // put it at 3.9e-2, far above the advection rule's 1e-3.
    both_refuse(
        "check_similarity",
        &["--set", "shear.similarity_factor=100"],
        "shear.similarity_factor",
    );
}

#[test]
fn check_prints_the_rolling_springs_bound() {
    let dir = scratch("check_rolling_bound");
    let config = tiny_config(&dir, 0.02, "");
    let o = slurry(&[
        "check",
        config.to_str().unwrap(),
        "--set",
        "contact.rolling_stiffness=1.0",
        "--set",
        "contact.rolling_friction=0.1",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("contact (rolling)"), "{out}");
    // And what the lubrication correction does, in metres of the scene's grid (16 cells of
    // 0.125 µm: the normal term from two cells with an offset of 0.45 cells, the tangential
    // ones from half a cell).
    let o = slurry(&[
        "check",
        config.to_str().unwrap(),
        "--set",
        "lubrication.enabled=true",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains(
            "lubrication on (normal below 2.500e-7 m, the grid resolving a gap 3.125e-8 m wider \
             between spheres and 5.625e-8 m next to a wall; tangential below 6.250e-8 m"
        ),
        "{out}"
    );
}

/// `slurry check` names the bound that decides the fluid step, here the start-up drift of a
/// random start's closest pairs placed 1 nm apart (the dispersed water slurry at 120 1/s with
/// similarity x 100: the double layer, scaled x 100, pushes them at 3.3 m/s; n = 185), and
/// with the default clearance ("auto") the wider gap that lets the response time decide
/// again (n = 227); and how often the DLVO
/// forces are evaluated: every step by default, every 4 with `dlvo.evaluate_every = "auto"`
/// on Table 1's water scene (a third of its 14.3-step contact period).
#[test]
fn check_prints_the_start_up_bound_and_the_dlvo_interval() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let check = |config: &str, sets: &[&str]| {
        let path = dir.join(config);
        let mut args = vec!["check", path.to_str().unwrap()];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = slurry(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let start_up = |out: &str| {
        out.lines()
            .find(|l| l.trim_start().starts_with("advective CFL at start-up"))
            .unwrap_or_else(|| panic!("no start-up bound: {out}"))
            .to_owned()
    };
    let out = check(
        "fig6_dispersed.toml",
        &[
            "shear.rate=120",
            "shear.similarity_factor=100",
            "particles.clearance=1e-9",
        ],
    );
    assert!(start_up(&out).ends_with("<- decides"), "{out}");
    assert!(out.contains("subcycles n = 185 (auto)"), "{out}");
    assert!(out.contains("placed at least 1e-9 m apart and from the walls (particles.clearance)"));
    let out = check(
        "fig6_dispersed.toml",
        &["shear.rate=120", "shear.similarity_factor=100"],
    );
    assert!(!start_up(&out).ends_with("<- decides"), "{out}");
    assert!(out.contains("subcycles n = 227 (auto)"), "{out}");
    assert!(
        out.contains("placed at least 2.37e-8 m apart and from the walls (particles.clearance = \"auto\": at 1 nm"),
        "{out}"
    );
    let out = check("fig6_agglomerated.toml", &[]);
    assert!(
        out.contains("DLVO evaluated every 1 particle step (dlvo.evaluate_every; at most 4 here"),
        "{out}"
    );
    // There the particles are most of the run: the hint names the saving, and the
    // estimate with the interval is below the one without it.
    let hint = out
        .lines()
        .find(|l| l.starts_with("dlvo "))
        .unwrap_or_else(|| panic!("no DLVO interval hint: {out}"));
    let numbers: Vec<f64> = hint
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|w| w.parse().ok())
        .collect();
    assert!(
        hint.contains("(every 4 steps)") && numbers.len() >= 3 && numbers[2] < numbers[1],
        "{hint}"
    );
    let out = check("fig6_agglomerated.toml", &["dlvo.evaluate_every=\"auto\""]);
    assert!(
        out.contains("DLVO evaluated every 4 particle steps (") && out.contains("as the impulse"),
        "{out}"
    );
    assert!(!out.lines().any(|l| l.starts_with("dlvo ")), "{out}");
    // Where the particles cost little (ethylene glycol, 9 sub-steps), no hint.
    let out = check("quickstart.toml", &[]);
    assert!(!out.lines().any(|l| l.starts_with("dlvo ")), "{out}");
}

#[test]
fn check_with_out_refuses_a_folder_run_would_refuse() {
    let dir = scratch("check_out");
    let config = tiny_config(&dir, 0.02, "");
    let cfg = config.to_str().unwrap();
    // The folder of the config: not written by slurry.
    let o = slurry(&["check", cfg, "--out", dir.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("slurry did not write it"), "{err}");
    let fresh = dir.join("fresh");
    let o = slurry(&["check", cfg, "--out", fresh.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!fresh.exists(), "check creates nothing");
}

#[test]
fn unset_removes_a_file_key_so_another_can_replace_it() {
    let dir = scratch("check_unset");
    // quickstart-like: the file gives volume_fraction.
    let config = tiny_config(&dir, 0.02, "");
    let text = std::fs::read_to_string(&config)
        .unwrap()
        .replace("count = 5", "volume_fraction = 0.05");
    std::fs::write(&config, text).unwrap();
    let cfg = config.to_str().unwrap();
    let o = slurry(&["check", cfg, "--set", "particles.count=4"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--unset particles.volume_fraction"), "{err}");
    let o = slurry(&[
        "check",
        cfg,
        "--unset",
        "particles.volume_fraction",
        "--set",
        "particles.count=4",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("particles   4 x d"), "{out}");
    let o = slurry(&["check", cfg, "--unset", "particles.count"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing to remove"));
}

#[test]
fn a_refused_average_start_says_what_to_set() {
    let dir = scratch("check_average");
    let config = tiny_config(&dir, 0.02, "");
    let o = slurry(&[
        "check",
        config.to_str().unwrap(),
        "--set",
        "time.average_from_strain=0.05",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--set time.average_from_strain=0.01"), "{err}");
}

/// `time.dt_particle = "auto"`: 0.44 of the largest step the particle solver accepts.
/// For Table 1's 0.54 µm silica (kn = 2000 N/m) that step is 2.27e-10 s, so auto gives
/// 0.999e-10 s; for 0.3 µm particles, whose 1e-10 s default is refused, it gives a step
/// the solver accepts, and the run goes.
#[test]
fn auto_particle_step_keeps_the_default_margin_and_fixes_small_particles() {
    let dir = scratch("check_auto_dt");
    let config = tiny_config(&dir, 0.005, "");
    let cfg = config.to_str().unwrap();
    let o = slurry(&["check", cfg, "--set", "time.dt_particle=\"auto\""]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dt: f64 = out
        .split("dt_particle = ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{out}"));
    // The contact bound sqrt(m*/kn) of two 0.54 µm silica spheres, times 0.44.
    let m = 2500.0 * std::f64::consts::PI / 6.0 * 0.54e-6f64.powi(3);
    let bound = (m / 2.0 / 2000.0f64).sqrt();
    assert!(
        (dt / (0.44 * bound) - 1.0).abs() < 1e-12,
        "{dt} vs {}",
        0.44 * bound
    );
    let small = [
        "--set",
        "particles.diameter=0.3e-6",
        "--set",
        "domain.cells=[24,24,24]",
    ];
    let mut args = vec!["check", cfg];
    args.extend(small);
    let o = slurry(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("time.dt_particle = \"auto\""), "{err}");
    let out = dir.join("out");
    let mut sets = small.to_vec();
    sets.extend(["--set", "time.dt_particle=\"auto\""]);
    let sets: Vec<&str> = sets.chunks(2).map(|c| c[1]).collect();
    let s = run_ok(&config, &out, "local", &sets);
    assert_eq!(s["status"], "ok");
    assert!(s["dt_particle_s"].as_f64().unwrap() < 1e-10);
}

/// `slurry check` warns of the caveats the run will carry: the tiny scene's particles are
/// 4.3 cells across and 0.27 of the gap.
#[test]
fn check_warns_of_the_predictable_caveats() {
    let dir = scratch("check_caveats");
    let config = tiny_config(&dir, 0.02, "");
    let o = slurry(&["check", config.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for tag in ["warning: d/Δ = 4.3", "warning: D/L = 0.27"] {
        assert!(out.contains(tag), "{tag}: {out}");
    }
    let o = slurry(&[
        "check",
        config.to_str().unwrap(),
        "--set",
        "domain.size=[4e-6,4e-6,4e-6]",
        "--set",
        "domain.cells=[64,64,64]",
        "--set",
        "time.duration_strain=1.0",
        "--set",
        "particles.count=1",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.contains("warning: d/Δ"), "{out}");
    assert!(!out.contains("warning: D/L"), "{out}");
    // The in-turn forcing's step error, where the particles interact (φ = 0.21 here; the
    // five particles above are φ = 0.05): at the automatic step (ν dt_f/Δ² = 1.09 in
    // ethylene glycol), not at 2 sub-steps (0.24), and never with the summed forcing.
    for (n, overlap, warned) in [
        ("auto", "in_turn", true),
        ("2", "in_turn", false),
        ("auto", "summed", false),
    ] {
        let o = slurry(&[
            "check",
            config.to_str().unwrap(),
            "--set",
            "particles.count=20",
            "--set",
            &format!(
                "time.subcycles={}",
                if n == "auto" { "\"auto\"" } else { n }
            ),
            "--set",
            &format!("fluid.ibm.overlapping_bands=\"{overlap}\""),
        ]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(
            out.contains("warning: ν dt_f/Δ² = 1.09"),
            warned,
            "n = {n}, {overlap}: {out}"
        );
    }
    let o = slurry(&["check", config.to_str().unwrap()]);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("warning: ν dt_f"));
}

/// `dem run` checks what the particle solver needs, not the fluid's grid: particles one
/// cell across, or cells that are not cubes, are refused by a coupled run (the immersed
/// boundary needs d/Δ ≥ 3, the fluid a uniform grid) and run alone.
#[test]
fn dem_alone_does_not_check_the_fluid_grid() {
    let dir = scratch("check_dem_alone");
    let config = tiny_config(&dir, 0.005, "");
    let coarse = ["--set", "domain.cells=[4,4,4]"];
    let mut args = vec!["check", config.to_str().unwrap()];
    args.extend(coarse);
    let o = slurry(&args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("'particles.diameter'") && err.contains("d/dx >= 3"),
        "{err}"
    );
    let out = dir.join("dem");
    let mut args = vec![
        "run",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(coarse);
    let o = program("dem", &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `slurry check` names the coupling scheme that fits a scene: the parallel one where the
/// particles cost enough to overlap, aggregating (where its lag correction is the drag
/// response a held load lacks) or dispersed (where they agree), the serial one where they
/// cost too little.
#[test]
fn check_names_the_scheme_that_fits_the_scene() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    for (config, expect) in [
        (
            "fig6_agglomerated.toml",
            "scheme      parallel: an aggregating scene",
        ),
        (
            "fig6_dispersed.toml",
            "scheme      parallel: a dispersed scene",
        ),
        (
            "quickstart.toml",
            "scheme      serial: the particles cost too little",
        ),
    ] {
        let o = slurry(&["check", dir.join(config).to_str().unwrap()]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success() && out.contains(expect),
            "{config}: {out}"
        );
    }
}

/// A serial run of an aggregating scene is warned of its held load (no drag response within
/// the fluid step: 3.1 % low on Table 1's agglomerated scene), and not once it has one, nor
/// in the parallel scheme, nor in a dispersed scene (no attraction, no Mason number).
#[test]
fn check_warns_of_the_held_load_where_particles_aggregate() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let held = [
        "coupling.drag_response=0",
        "fluid.ibm.overlapping_bands=\"in_turn\"",
    ];
    for (config, sets, warned) in [
        ("fig6_agglomerated_3um.toml", &held[..], true),
        ("fig6_agglomerated_3um.toml", &[][..], false),
        (
            "fig6_agglomerated_3um.toml",
            &["coupling.scheme=\"parallel\""][..],
            false,
        ),
        ("fig6_dispersed_3um.toml", &[][..], false),
    ] {
        let path = dir.join(config);
        let mut args = vec!["check", path.to_str().unwrap()];
        for s in sets {
            args.extend(["--set", s]);
        }
        let o = slurry(&args);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{config} {sets:?}: {out}");
        assert_eq!(
            out.contains("warning: held load"),
            warned,
            "{config} {sets:?}: {out}"
        );
    }
}

/// The cost line of `slurry check CONFIG --set SETS...`, which must succeed.
fn cost_line(config: &std::path::Path, sets: &[&str]) -> String {
    let mut args = vec!["check", config.to_str().unwrap()];
    for s in sets {
        args.extend(["--set", s]);
    }
    let o = slurry(&args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{sets:?}: {out}");
    out.lines()
        .find(|l| l.starts_with("cost"))
        .expect("a cost line")
        .to_owned()
}

/// The number that follows `after` in `line`.
fn number_after(line: &str, after: &str) -> f64 {
    let at = line.find(after).expect(after) + after.len();
    line[at..]
        .split(' ')
        .next()
        .unwrap()
        .parse::<f64>()
        .unwrap_or_else(|e| panic!("{after}: {e} in {line}"))
}

/// `slurry check`'s cost estimate counts the particle stages the config switches on: the
/// rolling springs per particle (22 ns a sub-step) and per touching pair (33 ns for the
/// contact, 37 ns more with the springs), the touching pairs those of the start (a 2 x 2 x 2
/// block has 1.5 a particle) moving towards the network's, Z̄ = Z_n - (Z_n - Z_0) g with
/// g = (2 / strain) (1 - exp(-strain / 2)), as docs/performance.md § The cost estimate
/// states: section 4.4's blocks and the same particles from a random start, at Ma = 0.1 to
/// strain 35.
#[test]
fn the_cost_estimate_counts_rolling_springs_and_the_bonds_of_the_network() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let config = dir.join("sec44_aggregates.toml");
    let particles_s = |sets: &[&str]| number_after(&cost_line(&config, sets), "particles ");
    let off = [
        "contact.rolling_stiffness=0.0",
        "contact.rolling_friction=0.0",
        "contact.twisting_stiffness=0.0",
        "contact.twisting_friction=0.0",
    ];
    let random = ["particles.arrangement=\"random\""];
    let both: Vec<&str> = off.iter().chain(&random).copied().collect();
    // The network's coordination number, as printed (to three decimals).
    let o = slurry(&["check", config.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let line = out
        .lines()
        .find(|l| l.contains("counted: the touching pairs of an attractive scene"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(line.contains("Z from 3 towards about "), "{line}");
    let z_n = number_after(line, "towards about ");
    assert!((5.0..5.2).contains(&z_n), "{line}");
    // 214 146 fluid steps of 227 sub-steps, 256 particles, strain 35.
    let particle_steps = 214_146.0 * 227.0 * 256.0;
    let g = 2.0 / 35.0 * (1.0 - (-17.5f64).exp());
    let (random_bonds, block_bonds) = (0.5 * z_n * (1.0 - g), 0.5 * (z_n - (z_n - 3.0) * g));
    let springs = particles_s(&random) - particles_s(&both);
    let want = particle_steps * (22e-9 + random_bonds * 37e-9);
    assert!((springs / want - 1.0).abs() < 1e-3, "{springs} {want}");
    let bonds = particles_s(&[]) - particles_s(&random);
    let want = particle_steps * (block_bonds - random_bonds) * 70e-9;
    assert!((bonds / want - 1.0).abs() < 3e-3, "{bonds} {want}");
}

/// `slurry check` says what its cost estimate assumes beyond the config: where a run to a
/// steady state can stop at the earliest (its cost in proportion to the strain), and, on an
/// aggregating scene, the network its bonds form; neither on a scene without them.
#[test]
fn the_cost_estimate_names_the_earliest_steady_stop_and_the_bonds_to_come() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let lines = |config: &str| {
        let path = dir.join(config);
        let o = slurry(&["check", path.to_str().unwrap()]);
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        assert!(o.status.success(), "{config}: {out}");
        out
    };
    let minutes = |line: &str, after: &str| {
        let at = line.find(after).expect(after) + after.len();
        let t = line[at..]
            .split(' ')
            .next()
            .unwrap()
            .parse::<f64>()
            .unwrap();
        assert!(line[at..].split(' ').nth(1) == Some("min"), "{line}");
        t
    };
    // The Table 1 agglomerated scene: strain 20 at most, steady from strain 5 on, Ma = 1.
    let out = lines("fig6_agglomerated.toml");
    let cost = out.lines().find(|l| l.starts_with("cost")).expect("cost");
    let stop = out
        .lines()
        .find(|l| l.contains("a run steady at its first test stops at strain 5"))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(stop.trim_start().starts_with("to strain 20;"), "{stop}");
    let (whole, earliest) = (minutes(cost, "about "), minutes(stop, "), about "));
    // In proportion to the strain (the fixed half second aside), to the printed rounding.
    assert!((earliest / whole - 0.25).abs() < 0.01, "{whole} {earliest}");
    assert!(
        out.contains("counted: the touching pairs of an attractive scene (Ma = 1.03"),
        "{out}"
    );
    // A dispersed scene to a fixed strain: neither line.
    let out = lines("quickstart.toml");
    assert!(!out.contains("a run steady at its first test"), "{out}");
    assert!(
        !out.contains("the touching pairs of an attractive scene"),
        "{out}"
    );
}

/// The parallel scheme's estimate overlaps the two solvers: the particles' seconds as in
/// the serial scheme, the fluid's 1.25 times the serial one's (its threads share the cores
/// with the particle solver's), the whole run the longer of the two.
#[test]
fn the_parallel_scheme_estimate_overlaps_the_solvers() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
    let config = dir.join("fig6_agglomerated.toml");
    // (fluid s, particles s, total min) of the cost line.
    let estimate = |sets: &[&str]| {
        let line = cost_line(&config, sets);
        let number = |after: &str| number_after(&line, after);
        (
            number("fluid "),
            number("particles "),
            number("about "),
            line.clone(),
        )
    };
    let (fluid_s, particles_s, total_s, serial) = estimate(&[]);
    assert!(serial.contains("one after the other"), "{serial}");
    let (fluid_p, particles_p, total_p, parallel) = estimate(&["coupling.scheme=\"parallel\""]);
    assert!(
        parallel.contains("overlapped by the parallel scheme"),
        "{parallel}"
    );
    // Printed to 0.1 s and 0.1 min.
    assert!(
        (fluid_p - 1.25 * fluid_s).abs() < 0.2,
        "{serial}\n{parallel}"
    );
    assert_eq!(particles_p, particles_s);
    let longer = fluid_p.max(particles_p) / 60.0;
    assert!((total_p - longer).abs() < 0.06, "{parallel}");
    assert!(
        (total_s - (fluid_s + particles_s) / 60.0).abs() < 0.06,
        "{serial}"
    );
}
