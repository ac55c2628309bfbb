//! Points in the bands of two spheres (a gap under a cell): with the penalty rates summed
//! (`OverlappingBands::Summed`, the default) the forcing of a shared point is the implicit
//! penalty toward both spheres, `u* - u~ = sum_k K_k (u_k - u*)`, it does not depend on the
//! spheres' order, and the steady force of a squeezed gap does not depend on the step (the
//! fixed point `R + sum_k kappa_k (u_k - u) = 0`, each sphere's share `kappa_k (u_k - u)`:
//! `fluid/src/kajishima2001_ibm.rs`, "Overlapping bands"). The in-turn form fails all three,
//! which shows that the scene exercises the overlap.

use fluid::{
    FluidParams, FluidSolver, ForcingStage, HydroLoad, IbmParams, Kajishima2001Ibm,
    OverlappingBands, VelocityMut, ViscousScheme,
};

mod common;

/// Unit periodic box, 16³, Stokes flow (ν = 1 m²/s, ρ = 1 kg/m³).
fn stokes_box() -> FluidParams {
    FluidParams {
        advection: false,
        ..common::periodic_box([16; 3], 1.0, ViscousScheme::CrankNicolson)
    }
}

/// Radius 0.16 m (d/h = 5.1); the two surfaces 0.3 h apart along x.
const RADIUS: f64 = 0.16;
const GAP: f64 = 0.3 / 16.0;

/// Sphere `a` moves at +0.1 m/s along x, toward `b`, which moves at -0.1 m/s: the gap is
/// squeezed (its shared points are x-velocity points, 9 of them), and the total force is
/// zero (the fluid's mean momentum stays put). `swap`: `b` is sphere 0.
fn pair(overlap: OverlappingBands, swap: bool) -> Kajishima2001Ibm {
    pair_at(overlap, swap, GAP)
}

/// [`pair`] with the surfaces `gap` (m) apart (negative: interpenetrating).
fn pair_at(overlap: OverlappingBands, swap: bool, gap: f64) -> Kajishima2001Ibm {
    let params = IbmParams {
        overlapping_bands: overlap,
        ..IbmParams::default()
    };
    let mut ibm = Kajishima2001Ibm::new(&stokes_box(), 2, RADIUS, params).unwrap();
    let half = RADIUS + 0.5 * gap;
    let (ia, ib) = if swap { (1, 0) } else { (0, 1) };
    let s = ibm.spheres_mut();
    s[ia].position = [0.5 - half, 0.47, 0.52];
    s[ia].velocity = [0.1, 0.0, 0.0];
    s[ib].position = [0.5 + half, 0.47, 0.52];
    s[ib].velocity = [-0.1, 0.0, 0.0];
    for q in s.iter_mut() {
        q.radius = RADIUS;
    }
    ibm
}

/// The loads after `steps` steps of `dt`, in the order a, b, and the velocity fields.
fn run(overlap: OverlappingBands, swap: bool, dt: f64, steps: usize) -> ([HydroLoad; 2], Vec<f64>) {
    let mut s = FluidSolver::new(&stokes_box()).unwrap();
    let mut ibm = pair(overlap, swap);
    for _ in 0..steps {
        ibm.step(&mut s, dt).unwrap();
    }
    let l = ibm.loads();
    let loads = if swap { [l[1], l[0]] } else { [l[0], l[1]] };
    let field = [s.u(), s.v(), s.w()].concat();
    (loads, field)
}

#[test]
fn a_point_in_two_bands_is_forced_the_same_in_either_order() {
    let dt = 2.0 / 256.0; // nu dt / h^2 = 2
    let scale = 0.1;
    let gap = |o| {
        let (la, fa) = run(o, false, dt, 3);
        let (lb, fb) = run(o, true, dt, 3);
        let field = common::max_diff(&fa, &fb) / scale;
        let force = (0..2)
            .map(|p| (la[p].force[0] - lb[p].force[0]).abs() / la[p].force[0].abs())
            .fold(0.0, f64::max);
        (field, force)
    };
    let (field, force) = gap(OverlappingBands::Summed);
    assert!(
        field < 1e-12 && force < 1e-12,
        "summed: field {field:.2e}, force {force:.2e}"
    );
    let (field, force) = gap(OverlappingBands::InTurn);
    assert!(
        field > 1e-3,
        "in turn: the order should show, field {field:.2e} (force {force:.2e})"
    );
}

/// The largest violation, over the points in both bands, of the implicit penalty
/// `du = sum_k K_k (u_k - (u~ + du))` (relative to the largest `|du|` there), and the number
/// of such points, after one forcing stage on a noisy predictor.
fn penalty_residual(overlap: OverlappingBands) -> (f64, usize) {
    penalty_residual_at(overlap, GAP)
}

/// [`penalty_residual`] at a surface gap `gap` (m): where a sphere covers a point fully
/// (alpha within 1e-6 of 1) the point must end at the fully covering spheres' mean
/// velocity; the second number counts the points in both bands.
fn penalty_residual_at(overlap: OverlappingBands, gap: f64) -> (f64, usize) {
    let p = stokes_box();
    let mut ibm = pair_at(overlap, false, gap);
    ibm.update_fraction().unwrap();
    let s = FluidSolver::new(&p).unwrap();
    let grid = s.grid().clone();
    let n = grid.len();
    let dt = 2.0 / 256.0; // nu dt / h^2 = 2
    let ratio = dt * p.viscosity / (p.density * 0.04 * grid.spacing[0].powi(2));
    let velocity: Vec<Vec<f64>> = (0..3).map(|c| common::noise(n, 7 + c as u64)).collect();
    let mut inc: Vec<Vec<f64>> = (0..3)
        .map(|c| {
            common::noise(n, 17 + c as u64)
                .iter()
                .map(|x| 0.05 * x)
                .collect()
        })
        .collect();
    let before = inc.clone();
    {
        let [u, v, w] = &mut inc[..] else {
            unreachable!()
        };
        ibm.apply(
            &grid,
            0.0,
            dt,
            [&velocity[0], &velocity[1], &velocity[2]],
            VelocityMut { u, v, w },
        );
    }
    let spheres = ibm.spheres().to_vec();
    let fraction = ibm.fraction();
    let (mut worst, mut scale, mut shared) = (0.0f64, 0.0f64, 0);
    for c in 0..3 {
        // index -> [(K, target)] over the spheres covering it.
        let mut at = std::collections::HashMap::<usize, Vec<(f64, f64)>>::new();
        for (k, sp) in spheres.iter().enumerate() {
            for q in fraction.component_points(k, c) {
                let w = sp.angular_velocity;
                let (a, b) = ((c + 1) % 3, (c + 2) % 3);
                let target = sp.velocity[c] + (w[a] * q.r[b] - w[b] * q.r[a]);
                let kk = if q.alpha < 1.0 - 1e-6 {
                    q.alpha * ratio / (1.0 - q.alpha)
                } else {
                    f64::INFINITY
                };
                at.entry(q.index).or_default().push((kk, target));
            }
        }
        for (&i, list) in at.iter().filter(|(_, l)| l.len() == 2) {
            shared += 1;
            let du = inc[c][i] - before[c][i];
            let end = velocity[c][i] + inc[c][i];
            let full: Vec<f64> = list
                .iter()
                .filter(|(k, _)| k.is_infinite())
                .map(|(_, t)| *t)
                .collect();
            let miss = if full.is_empty() {
                let rhs: f64 = list.iter().map(|(k, t)| k * (t - end)).sum();
                du - rhs
            } else {
                end - full.iter().sum::<f64>() / full.len() as f64
            };
            worst = worst.max(miss.abs());
            scale = scale.max(du.abs());
        }
    }
    (worst / scale, shared)
}

/// Two spheres interpenetrating by 1.5 cells (a contact's overlap is nm; this is the
/// limit): points inside both take their mean velocity, points inside one and in the other's
/// band that one's velocity.
#[test]
fn points_inside_two_interpenetrating_spheres_take_their_mean_velocity() {
    let (residual, shared) = penalty_residual_at(OverlappingBands::Summed, -1.5 / 16.0);
    assert!(shared >= 20, "only {shared} shared points");
    // The fully covering sphere takes the rest, (u* - u~) - (sum K u - u* sum K): the sums'
    // rounding, eps times rates up to 1e6 s (s = 50 here), bounds it at about 1e-8.
    assert!(
        residual < 1e-8,
        "residual {residual:.2e} at {shared} points"
    );
}

#[test]
fn a_point_in_two_bands_gets_the_implicit_penalty_toward_both_spheres() {
    let (summed, shared) = penalty_residual(OverlappingBands::Summed);
    assert!(shared >= 9, "only {shared} shared points");
    assert!(
        summed < 1e-12,
        "summed: residual {summed:.2e} at {shared} points"
    );
    let (in_turn, _) = penalty_residual(OverlappingBands::InTurn);
    assert!(in_turn > 1e-3, "in turn: residual {in_turn:.2e}");
}

/// The x-force on sphere a after `t` (s) with steps of `number` = ν dt/h².
fn squeeze_force(overlap: OverlappingBands, number: f64, t: f64) -> f64 {
    let dt = number / 256.0;
    let mut s = FluidSolver::new(&stokes_box()).unwrap();
    let mut ibm = pair(overlap, false);
    for _ in 0..(t / dt).ceil() as usize {
        ibm.step(&mut s, dt).unwrap();
    }
    ibm.loads()[0].force[0]
}

#[test]
fn the_steady_squeeze_force_does_not_depend_on_the_step() {
    // The approach to the steady state slows as the step grows (the pressure around the
    // spheres settles over hundreds of steps at nu dt/h^2 = 2.5): t = 20 leaves 2e-4 of it.
    let small = squeeze_force(OverlappingBands::Summed, 0.25, 2.5);
    let large = squeeze_force(OverlappingBands::Summed, 2.5, 20.0);
    let summed = (large - small) / small;
    assert!(
        summed.abs() < 1e-3,
        "summed: {small:.6e} at nu dt/h^2 = 0.25, {large:.6e} at 2.5 ({summed:+.2e})"
    );
    // In turn the gap's points take the last sphere's velocity at the large step: -22 %.
    let small = squeeze_force(OverlappingBands::InTurn, 0.25, 1.0);
    let large = squeeze_force(OverlappingBands::InTurn, 2.5, 5.0);
    let in_turn = (large - small) / small;
    assert!(in_turn < -0.1, "in turn: {in_turn:+.2e}");
}
