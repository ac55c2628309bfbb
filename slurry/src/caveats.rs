//! Known limits of the physics that apply to a run (docs/validation.md): those a config
//! predicts, which `slurry check` warns of before the run, and those only the run's
//! series shows (a drifting wall stress). Each has a short tag, for the last line of a
//! run, `sweep.csv` and `slurry show`, and a sentence saying what it means and what to do.

use crate::rheology::MSER_BATCH;
use slurry_scene::config::{Config, Motion, Overlap, Scheme, Startup, YBoundary};
use slurry_scene::plan::Plan;

/// Particle diameter in grid cells below which the immersed boundary's drag error exceeds
/// a few percent (docs/validation.md: the calibration of the forcing weight).
pub(crate) const MIN_CELLS_PER_DIAMETER: f64 = 6.0;
/// Particle diameter over the wall gap, D/L, from which the walls raise the viscosity:
/// the paper's recommendation from its Fig. 4 (measured here: flat to 0.24, +11 % in
/// (η_r − 1)/φ at 0.36; docs/reproducing-the-paper.md).
pub(crate) const MAX_DIAMETER_OVER_GAP: f64 = 0.2;
/// Volume fraction from which the step error of the in-turn forcing of overlapping bands
/// (`fluid.ibm.overlapping_bands = "in_turn"`) is worth a caveat (about a per cent or
/// more): at φ = 0.1 a quarter of the automatic step moves η_r by 0.28 %, at φ = 0.25 by
/// 1.9 % (docs/reliability.md § The fluid step's error).
pub(crate) const STEP_CAVEAT_PHI: f64 = 0.15;
/// The fluid step's viscous diffusion number ν dt_f / Δ² from which it is: with the in-turn
/// forcing η_r of a dense suspension falls as it grows (at φ = 0.25, −1.3 % at 0.32 against
/// the summed forcing; the automatic step gives 1.1 in ethylene glycol and 1.3 in water).
pub(crate) const STEP_CAVEAT_DIFFUSION: f64 = 0.25;
/// Mason number up to which a scene counts as aggregating, for the held-load caveat and
/// `slurry check`'s scheme advice: the bonds survive the shear at least in part (break-up
/// is at Ma ~ 1; the 3 µm scenes measured at Ma 2.5 and 8.6 still form flocs).
pub(crate) const AGGREGATING_MASON: f64 = 10.0;
/// Wall-stress samples the MSER-5 start-up rule needs: four batches.
pub(crate) const MSER_MIN_SAMPLES: u64 = 4 * MSER_BATCH as u64;
/// Samples in the averaging window below which the blocked error bar is itself
/// unreliable (the blocking analysis starts from 8 blocks; `crate::rheology`).
pub(crate) const MIN_WINDOW_SAMPLES: u64 = 8;

/// One caveat.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Caveat {
    /// A few words (`d/Δ = 4.3`).
    pub tag: String,
    /// What it means for the result and what to change.
    pub text: String,
}

impl Caveat {
    fn new(tag: impl Into<String>, text: impl Into<String>) -> Self {
        Self {
            tag: tag.into(),
            text: text.into(),
        }
    }
}

/// The fluid step's viscous diffusion number ν dt_f / Δ²: what the step error of a dense
/// suspension's η_r follows with the in-turn forcing of overlapping bands (docs/reliability.md
/// § The fluid step's error).
pub(crate) fn viscous_diffusion_number(config: &Config, plan: &Plan) -> f64 {
    config.fluid.viscosity / config.fluid.density * plan.dt_fluid / (plan.dx * plan.dx)
}

/// The caveats a config predicts before it runs.
pub(crate) fn predicted(config: &Config, plan: &Plan) -> Vec<Caveat> {
    let mut c = Vec::new();
    let particles = plan.particle_count > 0;
    for d in slurry_scene::analysis::decisions(config, true) {
        if d.skipped && d.approximation {
            c.push(Caveat::new(
                format!("{} skipped", d.stage),
                format!("{} skipped, an approximation: {}", d.stage, d.reason),
            ));
        }
    }
    if particles && config.coupling.scheme == Scheme::Parallel {
        c.push(Caveat::new(
            "parallel scheme",
            format!(
                "parallel coupling scheme: the particles move with the previous fluid step's load, corrected by a linear drag (coupling.lag_drag_factor = {}); it agrees with the serial scheme within the error bar on dispersed scenes; on aggregating ones that correction is a drag response within the fluid step, as the serial scheme's coupling.drag_response, and it reads as the serial scheme with the same response to 0.1 % and 3.4 % above a held load (drag_response = 0) on Table 1's agglomerated scene (in turn; docs/performance.md); not bit for bit",
                config.coupling.lag_drag_factor
            ),
        ));
    }
    let mason = slurry_scene::analysis::groups(config).mason;
    if particles
        && config.particles.motion == Motion::Free
        && config.coupling.scheme == Scheme::Serial
        && config.coupling.drag_response == 0.0
        && mason.is_some_and(|m| m <= AGGREGATING_MASON)
    {
        c.push(Caveat::new(
            "held load",
            format!(
                "the serial scheme holds the fluid's load over the sub-steps (coupling.drag_response = 0, the paper's scheme) in an aggregating scene (Ma = {:.2e}): bonds and collisions change the particles' velocities within a fluid step with no hydrodynamic response, and η_r reads low: 3.1 % below coupling.drag_response = 1 (the Stokes drag's response; 5 reads 0.2 % higher still) on Table 1's agglomerated scene at Ma = 1 (docs/performance.md); set coupling.drag_response = 1",
                mason.unwrap_or_default()
            ),
        ));
    }
    let cells = config.particles.diameter / plan.dx;
    if particles && cells < MIN_CELLS_PER_DIAMETER {
        c.push(Caveat::new(
            format!("d/Δ = {cells:.1}"),
            format!(
                "particles are {cells:.1} cells across: below d/Δ = {MIN_CELLS_PER_DIAMETER} the IBM drag error exceeds a few percent (docs/validation.md); refine domain.cells for a smaller error"
            ),
        ));
    }
    if particles && config.domain.y_boundary == YBoundary::Walls {
        let dl = config.particles.diameter / config.domain.size[1];
        if dl >= MAX_DIAMETER_OVER_GAP {
            c.push(Caveat::new(
                format!("D/L = {dl:.2}"),
                format!(
                    "the particle diameter is {dl:.2} of the wall gap: from D/L = {MAX_DIAMETER_OVER_GAP} the walls raise the viscosity (the paper's Fig. 4; docs/reproducing-the-paper.md): widen domain.size[1]"
                ),
            ));
        }
    }
    let p = &config.particles;
    let volume: f64 = config.domain.size.iter().product();
    let phi = plan.particle_count as f64 * std::f64::consts::PI / 6.0 * p.diameter.powi(3) / volume;
    let diffusion = viscous_diffusion_number(config, plan);
    if particles
        && p.motion == Motion::Free
        && config.fluid.ibm.overlapping_bands == Overlap::InTurn
        && phi >= STEP_CAVEAT_PHI
        && diffusion >= STEP_CAVEAT_DIFFUSION
    {
        c.push(Caveat::new(
            format!("ν dt_f/Δ² = {diffusion:.2}"),
            format!(
                "the fluid step's viscous diffusion number ν dt_f/Δ² is {diffusion:.2} with fluid.ibm.overlapping_bands = \"in_turn\": in a suspension this dense η_r reads low by a step error that grows with it (at φ = 0.25: −3.2 % at 1.3 in water, −2.1 % at 0.65, −1.3 % at 0.32 against the default \"summed\", which does not depend on the step; docs/reliability.md § The fluid step's error): use \"summed\", or a smaller time.subcycles"
            ),
        ));
    }
    let every = config.output.timeseries_every.max(1);
    let samples = plan.macro_steps / every;
    if config.rheology.startup == Startup::Mser && samples < MSER_MIN_SAMPLES {
        c.push(Caveat::new(
            "start-up unchecked",
            format!(
                "the run records {samples} wall-stress samples (every {every} fluid steps): the MSER-5 start-up rule needs {MSER_MIN_SAMPLES}, so the window starts at time.average_from_strain unchecked: run longer or lower output.timeseries_every"
            ),
        ));
    }
    let window_steps = plan
        .macro_steps
        .saturating_sub((plan.average_from / plan.dt_fluid).floor() as u64);
    let in_window = window_steps / every;
    if in_window < MIN_WINDOW_SAMPLES {
        c.push(Caveat::new(
            "short window",
            format!(
                "the averaging window holds about {in_window} wall-stress samples: an error bar from fewer than {MIN_WINDOW_SAMPLES} is unreliable: run longer, start the window earlier (time.average_from_strain) or lower output.timeseries_every"
            ),
        ));
    }
    c
}

/// The caveat of a run whose wall stress still drifts at its end (the MSER-5 cut at its
/// search limit).
pub(crate) fn drifting() -> Caveat {
    Caveat::new(
        "still drifting",
        "the wall shear stress still drifts at the end of the run (the MSER-5 start-up cut sits at its limit, half the run): the microstructure has not reached a steady state; the viscosity is that of the second half and the error bar does not include the drift; run to a larger time.duration_strain",
    )
}

/// The caveat tags of a run's `summary.json` joined by "; ", or `none`.
pub(crate) fn tags_of(summary: &serde_json::Value) -> String {
    let tags: Vec<&str> = summary["physics"]["caveat_tags"]
        .as_array()
        .map(|a| a.iter().filter_map(serde_json::Value::as_str).collect())
        .unwrap_or_default();
    if tags.is_empty() {
        "none".into()
    } else {
        tags.join("; ")
    }
}
