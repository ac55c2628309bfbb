//! The rolling resistance with the fluid: a rigid touching doublet in shear
//! (`configs/jeffery_doublet.toml`: d/Δ = 8, its ends four diameters from the walls,
//! Mason number 0.0086) turns as one body in a Jeffery orbit. A touching doublet moves as
//! a prolate spheroid of effective aspect ratio r_e ≈ 2, whose orbit in the flow-gradient
//! plane has the period T = 2π (r_e + 1/r_e) / γ̇ = 15.7 / γ̇. The doublet starts across
//! the flow, at 90°, turns through the aligned orientation (where it is slowest) and is
//! at 90° again after half a period, whatever r_e.

use slurry_tests::*;
use std::f64::consts::PI;

/// The relative position (x, y) of the second particle to the first (periodic in x), the
/// spins about z and the time of each snapshot, from `slurry export`'s CSV files.
fn orbit(export: &std::path::Path, lx: f64) -> Vec<(f64, f64, f64, f64, f64)> {
    exported_snapshots(export)
        .iter()
        .map(|rows| {
            let (a, b) = (&rows[0], &rows[1]);
            let mut dx = b[3] - a[3];
            dx -= lx * (dx / lx).round();
            (a[1], dx, b[4] - a[4], a[11], b[11])
        })
        .collect()
}

#[test]
fn a_rigid_doublet_turns_in_a_jeffery_orbit() {
    let dir = scratch("jeffery");
    let out = dir.join("run");
    let config =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs/jeffery_doublet.toml");
    // To strain 8.6: past the return to 90 degrees (at T/2 = 7.85; r_e up to 2.3).
    run_ok(&config, &out, "shm", &["time.duration_strain=8.6"]);
    let o = slurry(&["export", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let snaps = orbit(&out.join("export"), 4.32e-6);
    let rate = 1e5;
    // The axis angle, unwrapped (it turns clockwise, so it falls).
    let mut angle: Vec<f64> = Vec::new();
    for s in &snaps {
        let mut a = s.2.atan2(s.1);
        if let Some(&prev) = angle.last() {
            while a - prev > 0.5 * PI {
                a -= PI;
            }
            while a - prev < -0.5 * PI {
                a += PI;
            }
        }
        angle.push(a);
    }
    let crossing = |target: f64| {
        (1..snaps.len())
            .find(|&i| {
                (angle[i - 1] - target) * (angle[i] - target) <= 0.0 && angle[i] != angle[i - 1]
            })
            .map(|i| {
                let f = (target - angle[i - 1]) / (angle[i] - angle[i - 1]);
                rate * (snaps[i - 1].0 + f * (snaps[i].0 - snaps[i - 1].0))
            })
            .expect("the axis crosses it")
    };
    // The first snapshot is at strain 0.05, where it has turned by about 0.8 x 0.05 rad.
    assert!(
        angle[0] < 0.5 * PI && angle[0] > 0.5 * PI - 0.1,
        "starts across the flow: {}",
        angle[0]
    );
    let back = crossing(-0.5 * PI);
    let period = 2.0 * back;
    let r_e = 2.0;
    let jeffery = 2.0 * PI * (r_e + 1.0 / r_e);
    println!(
        "at 90 degrees at strain 0 and again at {back:.3}: period {period:.3} (Jeffery, r_e = 2: {jeffery:.3})"
    );
    assert!(
        (period / jeffery - 1.0).abs() < 0.05,
        "period {period} against {jeffery}"
    );
    // One body: the bond keeps its length and both spheres spin alike.
    for s in &snaps {
        let bond = (s.1 * s.1 + s.2 * s.2).sqrt();
        assert!(
            (bond / 0.54e-6 - 1.0).abs() < 1e-4,
            "bond {bond:e} m at t = {:e} s",
            s.0
        );
        assert!(
            (s.3 - s.4).abs() < 1e-3 * s.3.abs(),
            "spins {} and {} rad/s",
            s.3,
            s.4
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
