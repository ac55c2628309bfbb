//! `slurry sweep` end to end and the rheology outputs:
//! pre-formed aggregates, the coordination number distribution and the apparent solid
//! fraction.

use slurry_tests::*;

fn is_png(path: &std::path::Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"\x89PNG\r\n\x1a\n") && b.len() > 10_000)
}

/// Two runs of the tiny scene at two shear rates: one folder each, `sweep.csv` with a
/// header and one row per value, and both plots.
#[test]
fn sweep_runs_each_value_and_writes_csv_and_plots() {
    let dir = scratch("sweep");
    let config = tiny_config(&dir, 0.02, "");
    let out = dir.join("out");
    let o = slurry(&[
        "sweep",
        config.to_str().unwrap(),
        "--vary",
        "shear.rate=5e4,1e5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "sweep failed: {stderr}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header[0], "shear.rate");
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for (line, rate) in lines[1..].iter().zip([5e4, 1e5]) {
        let v: Vec<&str> = line.split(',').collect();
        assert_eq!(v[col("status")], "ok", "{line}");
        assert_eq!(v[col("mean_shear_rate")].parse::<f64>().unwrap(), rate);
        let eta: f64 = v[col("relative_viscosity")].parse().unwrap();
        // 5 particles at phi = 0.012: Einstein gives 1.03; any sane run is within 1 .. 1.2.
        assert!(eta > 1.0 && eta < 1.2, "eta_r {eta}");
        let stresslet: f64 = v[col("relative_viscosity_stresslet")].parse().unwrap();
        assert!(stresslet.is_finite());
        let dir = std::path::Path::new(v[col("dir")]);
        assert!(dir.join("summary.json").is_file());
        // The run's caveats: the tiny scene's particles are 4.3 cells across.
        assert!(v[col("caveats")].contains("d/Δ = 4.3"), "{line}");
        assert!(is_png(&dir.join("timeseries.png")), "timeseries.png");
    }
    // The table marks the points with caveats.
    assert!(stderr.contains("* the run carries caveats"), "{stderr}");
    // Each run's line gives the estimate `slurry check` prints for its config, and what is
    // left of the sweep after it.
    for (n, rate) in [(1, "5e4"), (2, "1e5")] {
        let o = slurry(&[
            "check",
            config.to_str().unwrap(),
            "--set",
            &format!("shear.rate={rate}"),
        ]);
        let check = String::from_utf8_lossy(&o.stdout).into_owned();
        let cost = check.lines().find(|l| l.starts_with("cost")).unwrap();
        let about = cost
            .split("about ")
            .nth(1)
            .unwrap()
            .split(" here")
            .next()
            .unwrap();
        let line = stderr
            .lines()
            .find(|l| l.starts_with(&format!("slurry: sweep {n}/2:")))
            .unwrap();
        assert!(
            line.contains(&format!("fluid steps, about {about}; then about ")),
            "{line} against {cost}"
        );
    }
    assert!(stderr.contains("by slurry check's estimate"), "{stderr}");
    for plot in ["sweep", "coordination"] {
        assert!(is_png(&out.join(format!("{plot}.png"))), "{plot}.png");
        let svg = std::fs::read_to_string(out.join(format!("{plot}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("</svg>"),
            "{plot}.svg"
        );
    }
}

/// `--grid` combines its values with every value of the other axes: 2 shear rates × 2
/// particle counts are 4 runs, each folder and row with its own pair, and the plot draws one
/// series per count.
#[test]
fn grid_sweeps_the_cartesian_product() {
    let dir = scratch("sweep_grid");
    let config = tiny_config(&dir, 0.01, "");
    let out = dir.join("out");
    let o = slurry(&[
        "sweep",
        config.to_str().unwrap(),
        "--vary",
        "shear.rate=5e4,1e5",
        "--grid",
        "particles.count=3,5",
        "--out",
        out.to_str().unwrap(),
        "--transport",
        "local",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "sweep failed: {stderr}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(&header[..2], ["shear.rate", "particles.count"]);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut pairs = Vec::new();
    for line in &lines[1..] {
        let v: Vec<&str> = line.split(',').collect();
        assert_eq!(v[col("status")], "ok", "{line}");
        let rate: f64 = v[col("mean_shear_rate")].parse().unwrap();
        let n: u64 = v[col("particle_count")].parse().unwrap();
        assert_eq!(v[0].parse::<f64>().unwrap(), rate);
        assert_eq!(v[1].parse::<u64>().unwrap(), n);
        pairs.push((v[0].to_owned(), n));
    }
    assert_eq!(
        pairs,
        [
            ("5e4".into(), 3),
            ("1e5".into(), 3),
            ("5e4".into(), 5),
            ("1e5".into(), 5)
        ]
    );
    assert!(out.join("03_1e5_5").join("summary.json").is_file());
    assert!(is_png(&out.join("sweep.png")));
    let svg = std::fs::read_to_string(out.join("sweep.svg")).unwrap();
    for series in ["particles.count = 3", "particles.count = 5"] {
        assert!(svg.contains(series), "{series} in the legend");
    }
}

/// Every value is checked before the first run: a bad one exits 2 naming the key and the
/// value, and no run starts; zipped keys need equal counts.
#[test]
fn sweep_refuses_bad_values_before_running() {
    let dir = scratch("sweep_bad");
    let config = tiny_config(&dir, 0.02, "");
    let out = dir.join("out");
    let o = slurry(&[
        "sweep",
        config.to_str().unwrap(),
        "--vary",
        "particles.diameter=0.54e-6,0.2e-6",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("particles.diameter = 0.2e-6"), "{stderr}");
    assert!(!out.exists(), "a run started");
    let o = slurry(&[
        "sweep",
        config.to_str().unwrap(),
        "--vary",
        "shear.rate=1e4,1e5",
        "--vary",
        "particles.seed=1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("equal counts"), "{stderr}");
}

/// A block aggregate of 8 (a 2 x 2 x 2 cube of touching spheres): at the first sample every
/// particle has 3 neighbours within the coordination gap, which the coordination histogram
/// of run.h5 and the distribution in summary.json show; the apparent solid fraction counts
/// at least the particles' cells (phi = 0.0103 here).
#[test]
fn block_aggregate_shows_in_the_coordination_histogram() {
    let dir = scratch("block");
    let config = tiny_config(&dir, 0.002, "\n[rheology]\nimmobile_threshold = 0.1\n");
    let out = dir.join("out");
    let s = run_ok(
        &config,
        &out,
        "shm",
        &[
            "particles.count=8",
            "particles.arrangement=\"block\"",
            "particles.aggregate_size=8",
        ],
    );
    let h5 = hdf5::File::open(out.join("run.h5")).unwrap();
    let hist: Vec<u32> = h5
        .dataset("timeseries/coordination_histogram")
        .unwrap()
        .read_raw()
        .unwrap();
    assert_eq!(hist.len() % 16, 0);
    assert_eq!(
        &hist[..5],
        &[0, 0, 0, 8, 0],
        "first sample: {:?}",
        &hist[..16]
    );
    let d = s["coordination_distribution"].as_array().unwrap();
    assert_eq!(d.len(), 16);
    assert!(d[3].as_f64().unwrap() > 0.9, "{d:?}");
    let phi_app = s["apparent_solid_fraction"].as_f64().unwrap();
    let phi = s["volume_fraction"].as_f64().unwrap();
    assert!(
        phi_app >= 0.8 * phi && phi_app < 1.0,
        "{phi_app} vs phi {phi}"
    );
    assert!(s["empirical"]["mori_ototake_057"].as_f64().unwrap() > 1.0);
}

/// The stress balance (Batchelor 1970; 1977): the mean wall shear stress is μγ̇ plus the
/// particle stress, the hydrodynamic stresslets plus the interparticle (contact + DLVO)
/// forces −(1/V) Σ ½(d_x F_y + d_y F_x). A charged slurry in water (ζ = −100 mV, 1 mM: a double-layer
/// repulsion of ~1e-10 N reaching tens of nm) at φ ≈ 0.2 makes the interparticle part large
/// (the electroviscous effect); the two routes must still agree. Tolerance 1 %: the balance
/// holds for time averages, and this run is short (measured: 0.05 % over strain 0.15 at
/// φ = 0.25 in configs/fig6_dispersed_3um.toml).
#[test]
fn wall_stress_equals_fluid_plus_particle_stress() {
    let dir = scratch("stress_balance");
    let config = tiny_config(
        &dir,
        0.08,
        "\n[fluid]\ndensity = 997.0\nviscosity = 0.89e-3\n\n[dlvo]\nhamaker = 1.42e-20\nzeta_potential = -0.1\nionic_strength = 1e-3\nrelative_permittivity = 78.4\n",
    );
    let s = run_ok(
        &config,
        &dir.join("out"),
        "shm",
        &[
            "particles.count=20",
            "shear.rate=1e4",
            "time.average_from_strain=0.02",
        ],
    );
    let wall = s["relative_viscosity"].as_f64().unwrap();
    let balance = s["relative_viscosity_particle_stress"].as_f64().unwrap();
    let inter = s["relative_viscosity_interparticle"].as_f64().unwrap();
    assert!(inter > 0.02, "interparticle part {inter}");
    assert!(
        (balance / wall - 1.0).abs() < 0.01,
        "wall {wall} vs stress balance {balance} (interparticle {inter})"
    );
}

/// The stress balance of a lubricated dense slurry (44 spheres, φ = 0.45, in a 2 µm gap, ethylene glycol,
/// 1e5 1/s): much of the stress goes through the films the correction adds, between the
/// spheres and between the spheres and the walls. A sphere sliding along a wall feels a
/// film torque of only a fraction of the film force's moment about the wall (the wall takes
/// the rest), so the interparticle stress is −(1/V) Σ [d_y F_x − ½ T_z], not the symmetric
/// virial, which left this run 5 % short of the wall stress. The drag response's forces
/// act on the particles alone (the fluid never receives them), so their first moment is
/// in the interparticle stress too; without it this run's particle stress read 5.1 % above
/// the wall stress. Tolerance 0.1 %: measured −0.003 % over strain 0.05–0.3 (the defaults;
/// −0.005 % with the held load and the in-turn forcing), and in the parallel scheme, whose
/// lag correction is also a load the fluid never receives.
#[test]
fn the_stress_balance_holds_with_the_lubrication_films() {
    let dir = scratch("stress_balance_lubricated");
    let config = tiny_config(&dir, 0.3, "\n[lubrication]\nenabled = true\n");
    let s = run_ok(
        &config,
        &dir.join("out"),
        "shm",
        &[
            "particles.count=44",
            "time.average_from_strain=0.05",
            "output.snapshot_every_strain=0.1",
        ],
    );
    let wall = s["relative_viscosity"].as_f64().unwrap();
    let balance = s["relative_viscosity_particle_stress"].as_f64().unwrap();
    let inter = s["relative_viscosity_interparticle"].as_f64().unwrap();
    assert!(
        inter > 0.5 * (wall - 1.0),
        "interparticle part {inter} of {wall}"
    );
    assert!(
        (balance / wall - 1.0).abs() < 1e-3,
        "wall {wall} vs stress balance {balance} (interparticle {inter})"
    );
    // The parallel scheme's lag correction is such a load too (measured 5.6e-5).
    let s = run_ok(
        &config,
        &dir.join("parallel"),
        "shm",
        &[
            "particles.count=44",
            "time.average_from_strain=0.05",
            "output.snapshot_every_strain=0.1",
            "coupling.scheme=\"parallel\"",
        ],
    );
    let (wall, balance) = (
        s["relative_viscosity"].as_f64().unwrap(),
        s["relative_viscosity_particle_stress"].as_f64().unwrap(),
    );
    assert!(
        (balance / wall - 1.0).abs() < 1e-3,
        "parallel: wall {wall} vs stress balance {balance}"
    );
}

/// `--seeds 2`: each point runs with the config's seed and the next, in its own folder;
/// `sweep.csv` gives their mean and spread, `runs.csv` each run, `slurry show` the
/// ensemble.
#[test]
fn seed_ensembles_give_the_mean_and_the_spread() {
    let dir = scratch("sweep_seeds");
    let config = tiny_config(&dir, 0.01, "");
    let out = dir.join("out");
    let o = slurry(&[
        "sweep",
        config.to_str().unwrap(),
        "--vary",
        "shear.rate=1e5",
        "--seeds",
        "2",
        "--out",
        out.to_str().unwrap(),
        "--transport",
        "local",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "sweep failed: {stderr}");
    // The tiny config's seed is 3.
    let eta: Vec<f64> = [3, 4]
        .iter()
        .map(|seed| {
            let s = summary(&out.join("00_1e5").join(format!("seed_{seed}")));
            assert_eq!(s["config"]["particles"]["seed"], *seed);
            s["relative_viscosity"].as_f64().unwrap()
        })
        .collect();
    assert_ne!(eta[0], eta[1], "two seeds, two trajectories");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 2, "{csv}");
    let header: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let v: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(v[col("seeds")], "2");
    let mean: f64 = v[col("relative_viscosity")].parse().unwrap();
    assert!(
        (mean - 0.5 * (eta[0] + eta[1])).abs() < 1e-15,
        "{mean} vs {eta:?}"
    );
    let spread: f64 = v[col("relative_viscosity_seed_spread")].parse().unwrap();
    let want = (eta[0] - eta[1]).abs() / 2f64.sqrt();
    assert!(
        (spread - want).abs() < 1e-12 * want.max(1e-12),
        "{spread} vs {want}"
    );
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 3, "{runs}");
    assert!(
        runs.lines()
            .next()
            .unwrap()
            .starts_with("shear.rate,particles.seed,")
    );
    let o = slurry(&["show", out.to_str().unwrap()]);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains("seed ensemble") && table.contains("over 2 seeds"),
        "{table}"
    );
}
