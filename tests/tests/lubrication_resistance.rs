//! The resistance of nearly touching surfaces: the immersed boundary's force plus the
//! particle solver's lubrication correction against the exact Stokes resistance, for a
//! sphere approaching a wall and for two spheres approaching each other, at d/Δ = 4.3 and
//! 6.5 (`particles.motion = "prescribed"`: the spheres move at a set speed, and the fluid's
//! force on them is read from the snapshots).
//!
//! The references are the exact bispherical series, summed here: Brenner (1961, Chem. Eng.
//! Sci. 16, 242) for a sphere moving towards a no-slip plane, the same paper's free-surface
//! series for two equal spheres approaching each other with equal and opposite velocities
//! (Maude 1961), and Stimson & Jeffery (1926) for two equal spheres moving together along
//! their line of centres (used to check the series, whose near-contact limit is known). The
//! force is `F = 6 π μ a U λ(ε)`, ε = h/a the gap over the radius. The sphere radius, 0.5 µm,
//! puts ε = 0.06 (30 nm) outside the correction's 15 nm saturation gap.
//!
//! For the tangential motion of two equal spheres the resistance of a sphere sliding past a
//! held one grows like (1/6) ln(1/ε) (Jeffrey & Onishi 1984, Y^A_11: g_2 = 1/6 for equal
//! spheres); its O(1) part, unknown in closed form here, dominates the value over ε 0.06–0.5,
//! so the slope is what is checked.

use slurry_tests::*;
use std::f64::consts::PI;

/// Sphere radius, m.
const A: f64 = 0.5e-6;
/// Water, Pa s and kg/m³.
const MU: f64 = 0.89e-3;
const RHO: f64 = 997.0;
/// Duration of the approach, s: about 60 viscous times (2a)²/ν of the sphere, so that the
/// flow around it is quasi-steady.
const DURATION: f64 = 1e-4;
/// Gap at the start and at the end of the approach, over the radius.
const GAP_START: f64 = 2.0;
const GAP_END: f64 = 0.02;
/// Snapshots over the approach.
const SNAPSHOTS: usize = 120;
/// The correction's saturation gap (its default), m.
const MIN_GAP: f64 = 15e-9;

/// One term sum of the bispherical series: `(4/3) sinh α Σ n(n+1)/((2n−1)(2n+3)) t_n`.
fn series(alpha: f64, term: impl Fn(f64, f64) -> f64) -> f64 {
    let mut s = 0.0;
    for n in 1..100_000 {
        let k = (2 * n + 1) as f64;
        // Beyond this the terms are below 1e-200 of the first.
        if k * alpha > 700.0 {
            break;
        }
        let c = (n * (n + 1)) as f64 / ((2 * n - 1) * (2 * n + 3)) as f64;
        let t = c * term(k, alpha);
        s += t;
        if t.abs() < 1e-16 * s.abs() && n > 5 {
            break;
        }
    }
    4.0 / 3.0 * alpha.sinh() * s
}

/// A sphere moving towards a no-slip plane, its centre `cosh α` radii from it (Brenner).
fn towards_wall(alpha: f64) -> f64 {
    series(alpha, |k, a| {
        let num = 2.0 * (k * a).sinh() + k * (2.0 * a).sinh();
        let den = 4.0 * (0.5 * k * a).sinh().powi(2) - k * k * a.sinh().powi(2);
        num / den - 1.0
    })
}

/// Two equal spheres approaching each other, centres `2 cosh α` radii apart (Brenner's
/// free surface: the mid-plane of the pair).
fn approaching(alpha: f64) -> f64 {
    series(alpha, |k, a| {
        let num = 4.0 * (0.5 * k * a).cosh().powi(2) + k * k * a.sinh().powi(2);
        let den = 2.0 * (k * a).sinh() - k * (2.0 * a).sinh();
        num / den - 1.0
    })
}

/// Two equal spheres moving together along their line of centres (Stimson & Jeffery).
fn together(alpha: f64) -> f64 {
    series(alpha, |k, a| {
        let num = 4.0 * (0.5 * k * a).sinh().powi(2) - k * k * a.sinh().powi(2);
        let den = 2.0 * (k * a).sinh() + k * (2.0 * a).sinh();
        1.0 - num / den
    })
}

/// The series against their known limits: Brenner's table (α = 0.5, 1: 9.2518, 3.0361),
/// Stimson & Jeffery's touching pair (0.6451), the far fields (the reflections' series
/// 1 + y + y² with y = 9a/(8d) for the wall and 3a/(2r) for the approaching pair, 1 − y + y²
/// for the pair moving together; d the centre's distance to the wall, r the centres'), and
/// the near-contact limits a/h and a/(2h) of the wall and the pair.
#[test]
fn the_series_meet_their_limits() {
    assert!((towards_wall(0.5) - 9.2518).abs() < 1e-4);
    assert!((towards_wall(1.0) - 3.0361).abs() < 1e-4);
    assert!((together(0.01) - 0.6451).abs() < 1e-3);
    let far: f64 = 6.0;
    let (d, r) = (far.cosh(), 2.0 * far.cosh());
    let (yw, yp) = (9.0 / (8.0 * d), 1.5 / r);
    assert!((towards_wall(far) - (1.0 + yw + yw * yw)).abs() < 2.0 * yw.powi(3));
    assert!((approaching(far) - (1.0 + yp + yp * yp)).abs() < 2.0 * yp.powi(3));
    assert!((together(far) - (1.0 - yp + yp * yp)).abs() < 2.0 * yp.powi(3));
    // Near contact: the leading term and Cox & Brenner's log correction, (1/5) ln(a/h)
    // for the wall.
    let eps: f64 = 1e-3;
    let wall = towards_wall((1.0 + eps).acosh());
    assert!((wall - (1.0 / eps + 0.2 * (1.0 / eps).ln()) - 0.97).abs() < 0.05);
    let pair = approaching((1.0 + 0.5 * eps).acosh());
    assert!((pair * 2.0 * eps - 1.0).abs() < 0.01, "{pair}");
}

/// The two scenes.
#[derive(Clone, Copy, Debug)]
enum Scene {
    Wall,
    Pair,
}

/// The fluid cells of a scene at d/Δ = 4.3 or 6.5: the wall scene's far wall 12 radii off
/// (its effect is added to the reference), the pair's periodic images 10 radii off.
fn cells(scene: Scene, d_dx: f64) -> [usize; 3] {
    match (scene, d_dx < 5.0) {
        (Scene::Wall, true) => [32, 64, 32],
        (Scene::Wall, false) => [40, 80, 40],
        (Scene::Pair, true) => [48, 32, 32],
        (Scene::Pair, false) => [64, 40, 40],
    }
}

/// Runs spheres of radius A at `positions` moving at `velocities` (prescribed) for
/// `duration` at resolution `d_dx` and returns each snapshot's rows (`slurry export`'s
/// columns: id, time, radius, x, y, z, v (3), w (3), the fluid's force (3), ...).
fn run(
    name: &str,
    scene: Scene,
    d_dx: f64,
    positions: &[[f64; 3]],
    velocities: &[[f64; 3]],
    duration: f64,
    snapshots: usize,
) -> Vec<Vec<Vec<f64>>> {
    let dx = 2.0 * A / d_dx;
    let cells = cells(scene, d_dx);
    let size = cells.map(|n| n as f64 * dx);
    let y_boundary = match scene {
        Scene::Wall => "walls",
        Scene::Pair => "periodic",
    };
    // The fluid step at nu dt / dx^2 = 1 (Crank-Nicolson), the particle step below the
    // contact spring's bound; the particles only drift.
    let dt_fluid = dx * dx * RHO / MU;
    let subcycles = (dt_fluid / 4e-10).ceil();
    let list = |v: &[[f64; 3]]| {
        v.iter()
            .map(|p| format!("[{:e}, {:e}, {:e}]", p[0], p[1], p[2]))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let dir = scratch(&format!("lubrication_{name}"));
    let text = format!(
        r#"[domain]
size = [{:e}, {:e}, {:e}]
cells = [{}, {}, {}]
y_boundary = "{y_boundary}"

[fluid]
density = {RHO}
viscosity = {MU}
advection = "off"

[shear]
rate = 0.0

[particles]
diameter = {:e}
density = 2500.0
arrangement = "list"
positions = [{}]
velocities = [{}]
motion = "prescribed"

[dlvo]
enabled = false

[time]
dt_particle = {:e}
subcycles = {subcycles}
duration = {duration:e}

[output]
snapshot_every = {:e}
timeseries_every = 100
"#,
        size[0],
        size[1],
        size[2],
        cells[0],
        cells[1],
        cells[2],
        2.0 * A,
        list(positions),
        list(velocities),
        dt_fluid / subcycles,
        duration / snapshots as f64,
    );
    let config = dir.join("scene.toml");
    std::fs::write(&config, text).unwrap();
    let out = dir.join("run");
    run_ok(&config, &out, "shm", &[]);
    let o = slurry(&["export", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = exported_snapshots(&out.join("export"));
    let _ = std::fs::remove_dir_all(&dir);
    rows
}

/// One snapshot of an approach: the gap over the radius and the fluid's force on sphere 1
/// against its motion, N.
struct Sample {
    eps: f64,
    normal: f64,
}

/// The approach at resolution `d_dx`: one sphere towards the wall at u, or the two at ±u;
/// the gap closes from GAP_START to GAP_END radii either way. Returns the snapshots, u and
/// the box.
fn approach(scene: Scene, d_dx: f64) -> (Vec<Sample>, f64, [f64; 3]) {
    let dx = 2.0 * A / d_dx;
    let size = cells(scene, d_dx).map(|n| n as f64 * dx);
    let travel = (GAP_START - GAP_END) * A;
    let (u, positions, velocities) = match scene {
        Scene::Wall => {
            let u = travel / DURATION;
            let p = [0.5 * size[0], A * (1.0 + GAP_START), 0.5 * size[2]];
            (u, vec![p], vec![[0.0, -u, 0.0]])
        }
        Scene::Pair => {
            let u = 0.5 * travel / DURATION;
            let half = A * (1.0 + 0.5 * GAP_START);
            let c = [0.5 * size[0], 0.5 * size[1], 0.5 * size[2]];
            (
                u,
                vec![[c[0] - half, c[1], c[2]], [c[0] + half, c[1], c[2]]],
                vec![[u, 0.0, 0.0], [-u, 0.0, 0.0]],
            )
        }
    };
    let name = format!("{scene:?}_{d_dx}");
    let snaps = run(
        &name,
        scene,
        d_dx,
        &positions,
        &velocities,
        DURATION,
        SNAPSHOTS,
    );
    let samples = snaps
        .iter()
        .map(|rows| {
            let p = &rows[0];
            match scene {
                Scene::Wall => Sample {
                    eps: (p[4] - A) / A,
                    normal: p[13],
                },
                Scene::Pair => Sample {
                    eps: (rows[1][3] - p[3] - 2.0 * A) / A,
                    normal: -p[12],
                },
            }
        })
        .collect();
    (samples, u, size)
}

/// The lubrication parameters of the particle solver at grid spacing `dx` (the defaults).
fn lubrication(dx: f64) -> dem::LubricationParams {
    dem::settings::Lubrication {
        enabled: true,
        ..Default::default()
    }
    .params(MU, dx)
    .expect("on")
}

/// The correction's force on sphere 1 against its motion along the line of centres, N,
/// from `dem::lubrication::pair_force` at the run's velocities.
fn normal_correction(scene: Scene, dx: f64, eps: f64, u: f64) -> f64 {
    let p = lubrication(dx);
    let h = eps * A;
    let zero = [0.0; 3];
    match scene {
        // The wall below sphere 1: e points to it; the wall's velocity relative to the
        // sphere is u12 = -v1.
        Scene::Wall => {
            dem::lubrication::pair_force(
                &p,
                A,
                None,
                [0.0, -1.0, 0.0],
                h,
                [0.0, u, 0.0],
                zero,
                zero,
            )
            .0[1]
        }
        Scene::Pair => {
            -dem::lubrication::pair_force(
                &p,
                A,
                Some(1.0),
                [1.0, 0.0, 0.0],
                h,
                [-2.0 * u, 0.0, 0.0],
                zero,
                zero,
            )
            .0[0]
        }
    }
}

/// The resistance λ = F / (6 π μ a U) of each snapshot within [lo, hi] of ε: (ε, the
/// immersed boundary's alone, with the correction, the exact one).
fn resistances(scene: Scene, d_dx: f64, lo: f64, hi: f64) -> Vec<[f64; 4]> {
    let (samples, u, size) = approach(scene, d_dx);
    let dx = 2.0 * A / d_dx;
    let stokes = 6.0 * PI * MU * A;
    samples
        .iter()
        .filter(|s| s.eps >= lo && s.eps <= hi)
        .map(|s| {
            let c = normal_correction(scene, dx, s.eps, u);
            let exact = match scene {
                // The far wall added as its own correction (linear superposition: its
                // share is 4 % and changes little over the approach).
                Scene::Wall => {
                    let far = (size[1] - A * (1.0 + s.eps)) / A;
                    towards_wall((1.0 + s.eps).acosh()) + towards_wall(far.acosh()) - 1.0
                }
                Scene::Pair => approaching((1.0 + 0.5 * s.eps).acosh()),
            };
            [
                s.eps,
                s.normal / (stokes * u),
                (s.normal + c) / (stokes * u),
                exact,
            ]
        })
        .collect()
}

fn report(name: &str, rows: &[[f64; 4]]) {
    println!("{name}: eps, IBM alone, IBM + correction, exact, ratio");
    for r in rows {
        println!(
            "  {:.4} {:8.4} {:8.4} {:8.4} {:7.4}",
            r[0],
            r[1],
            r[2],
            r[3],
            r[2] / r[3]
        );
    }
}

fn check(scene: Scene, d_dx: f64) {
    let rows = resistances(scene, d_dx, MIN_GAP / A, 1.0);
    report(&format!("{scene:?} at d/dx = {d_dx}"), &rows);
    assert!(rows.len() > 40, "{} snapshots in range", rows.len());
    for r in &rows {
        assert!(
            (r[2] / r[3] - 1.0).abs() < 0.1,
            "{scene:?} at d/dx = {d_dx}, eps = {:.4}: {:.4} against the exact {:.4}",
            r[0],
            r[2],
            r[3]
        );
    }
}

/// Gaps of the sliding runs, over the radius.
const SLIDE_GAPS: [f64; 7] = [0.06, 0.08, 0.12, 0.18, 0.25, 0.35, 0.5];
/// Duration of a sliding run, s: about ten viscous times of the sphere.
const SLIDE_DURATION: f64 = 2e-5;

/// Sphere 1 sliding past a held sphere 2 across their line of centres at gap `eps` radii:
/// its resistance λ = F / (6 π μ a U) (the fluid's force averaged over the second half of
/// the run, with the correction; Y^A_11). It moves 24 nm, which changes the smallest gap
/// by 1 % of itself.
fn sliding(d_dx: f64, eps: f64) -> (f64, f64) {
    let dx = 2.0 * A / d_dx;
    let size = cells(Scene::Pair, d_dx).map(|n| n as f64 * dx);
    let c = [0.5 * size[0], 0.5 * size[1], 0.5 * size[2]];
    let half = A * (1.0 + 0.5 * eps);
    let u = 24e-9 / SLIDE_DURATION;
    let snaps = run(
        &format!("slide_{d_dx}_{eps}"),
        Scene::Pair,
        d_dx,
        &[[c[0] - half, c[1], c[2]], [c[0] + half, c[1], c[2]]],
        &[[0.0, 0.0, u], [0.0; 3]],
        SLIDE_DURATION,
        10,
    );
    let late = &snaps[snaps.len() / 2..];
    let f = -late.iter().map(|rows| rows[0][14]).sum::<f64>() / late.len() as f64;
    let p = lubrication(dx);
    let zero = [0.0; 3];
    let (fc, _) = dem::lubrication::pair_force(
        &p,
        A,
        Some(1.0),
        [1.0, 0.0, 0.0],
        eps * A,
        [0.0, 0.0, -u],
        zero,
        zero,
    );
    let stokes = 6.0 * PI * MU * A * u;
    (f / stokes, (f - fc[2]) / stokes)
}

/// Least-squares slope of y against ln(1/ε).
fn log_slope(pts: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = pts.iter().map(|p| ((1.0 / p.0).ln(), p.1)).collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

fn check_sliding(d_dx: f64) {
    println!("sliding at d/dx = {d_dx}: eps, IBM alone, IBM + correction");
    let pts: Vec<(f64, f64)> = SLIDE_GAPS
        .iter()
        .map(|&eps| {
            let (ibm, total) = sliding(d_dx, eps);
            println!("  {eps:.3} {ibm:8.4} {total:8.4}");
            (eps, total)
        })
        .collect();
    let slope = log_slope(&pts);
    println!("slope against ln(1/eps): {slope:.4} (Jeffrey & Onishi: 1/6)");
    assert!(
        (slope * 6.0 - 1.0).abs() < 0.15,
        "sliding at d/dx = {d_dx}: slope {slope} against 1/6"
    );
}

#[test]
fn a_sphere_approaching_a_wall_at_d_dx_4_3() {
    check(Scene::Wall, 4.3);
}

#[test]
fn a_sphere_approaching_a_wall_at_d_dx_6_5() {
    check(Scene::Wall, 6.5);
}

#[test]
fn two_spheres_approaching_at_d_dx_4_3() {
    check(Scene::Pair, 4.3);
}

#[test]
fn two_spheres_approaching_at_d_dx_6_5() {
    check(Scene::Pair, 6.5);
}

#[test]
fn a_sphere_sliding_past_another_at_d_dx_4_3() {
    check_sliding(4.3);
}

#[test]
fn a_sphere_sliding_past_another_at_d_dx_6_5() {
    check_sliding(6.5);
}
