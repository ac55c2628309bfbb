//! The skips of the scene analysis, each against the same run computing everything.

use std::time::Instant;

use crate::*;

/// One skip of the scene analysis measured: the scene with the skip (`with`) against the
/// same scene computing everything (`full`): a row (wall time with the skip, the relative
/// change of η_r as its error) and a line for `bench.md`.
/// `stage` indexes [`Coupled::stages`]: the stage the skip removes, whose own time is the
/// saving (the wall times of two runs differ by a few percent anyway on this VM).
pub(crate) fn skip_row(
    case: &'static str,
    what: &str,
    stage: (&str, &str),
    with: &Coupled,
    full: &Coupled,
    reference: &'static str,
) -> (Row, String) {
    let change = with.eta / full.eta - 1.0;
    let bar = with.stderr.max(full.stderr) / full.eta;
    let line = format!(
        "{what}: the stage took {:.3} s of {:.2} s compute and takes {:.3} s; wall {:.2} s -> {:.2} s ({:+.1} %); eta_r {:.6} -> {:.6} ({change:+.1e}), error bar {bar:.1e}: {}",
        full.stage(stage),
        full.compute[0] + full.compute[1],
        with.stage(stage),
        full.wall,
        with.wall,
        100.0 * (with.wall / full.wall - 1.0),
        full.eta,
        with.eta,
        if change.abs() < bar {
            "moves less than its error bar"
        } else {
            "MOVES MORE THAN ITS ERROR BAR"
        }
    );
    let row = Row {
        case,
        setting: what.to_owned(),
        wall_s: with.wall,
        error: change,
        reference: reference.into(),
    };
    (row, line)
}

/// The exact torque skip of the particle solver alone: a frictionless sheared slurry
/// (`dem run` physics, no fluid) stepped with and without the angular integration. The
/// trajectories must agree bit for bit; returns the row and a line for `bench.md`.
pub(crate) fn skip_torque() -> Result<(Row, String), String> {
    use slurry_scene::config::Config;
    let mut c = Config::default();
    c.particles.volume_fraction = Some(0.2);
    c.contact.friction = 0.0;
    let u = c.shear.rate * c.domain.size[1];
    let dt = slurry_scene::plan::Plan::new(&c)
        .map_err(|e| e.to_string())?
        .dt_particle;
    let steps = 20_000;
    let mut run = |skip: bool| -> Result<(f64, Vec<[f64; 3]>, bool), String> {
        c.analysis.skip_unneeded = skip;
        let mut s = dem_program::process::build(&c, [-0.5 * u, 0.5 * u], dt, true)
            .map_err(|e| e.to_string())?;
        let t0 = Instant::now();
        s.advance(steps);
        let wall = t0.elapsed().as_secs_f64();
        let p = s.particles();
        let state = p.position.iter().chain(&p.velocity).copied().collect();
        Ok((wall, state, s.params().rotation))
    };
    // Alternating, best of three each (the first run also warms the caches).
    let (mut full_s, full, rot_full) = run(false)?;
    let (mut with_s, with, rot_with) = run(true)?;
    for _ in 0..2 {
        full_s = full_s.min(run(false)?.0);
        with_s = with_s.min(run(true)?.0);
    }
    if !rot_full || rot_with {
        return Err("the torque skip did not switch as expected".into());
    }
    let equal = full
        .iter()
        .flatten()
        .zip(with.iter().flatten())
        .all(|(a, b)| a.to_bits() == b.to_bits());
    let n = full.len() / 2;
    let line = format!(
        "torque (dem alone, {n} frictionless particles, {steps} steps, best of 3): {full_s:.3} s -> {with_s:.3} s ({:+.1} %); positions and velocities {}",
        100.0 * (with_s / full_s - 1.0),
        if equal { "bitwise equal" } else { "DIFFER" }
    );
    let row = Row {
        case: "skip_torque",
        setting: format!("dem alone, {n} frictionless particles, {steps} steps"),
        wall_s: with_s,
        error: if equal { 0.0 } else { f64::NAN },
        reference: "the same steps with the angular integration".into(),
    };
    Ok((row, line))
}
