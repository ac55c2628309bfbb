//! Known limits of the physics that apply to a run (docs/validation.md): those a config
//! predicts, which `slurry check` warns of before the run, and those only the run's
//! series shows (a drifting wall stress). Each has a short tag, for the last line of a
//! run, `sweep.csv` and `slurry show`, and a sentence saying what it means and what to do.

use crate::rheology::MSER_BATCH;
use slurry_scene::config::{Config, Motion, Scheme, Startup, YBoundary};
use slurry_scene::plan::Plan;

/// Particle diameter in grid cells below which the immersed boundary's drag error exceeds
/// a few percent (docs/validation.md: the calibration of the forcing weight).
pub(crate) const MIN_CELLS_PER_DIAMETER: f64 = 6.0;
/// Particle diameter over the wall gap, D/L, from which the walls raise the viscosity:
/// the paper's recommendation from its Fig. 4 (measured here: flat to 0.24, +11 % in
/// (η_r − 1)/φ at 0.36; docs/reproducing-the-paper.md).
pub(crate) const MAX_DIAMETER_OVER_GAP: f64 = 0.2;
/// Volume fraction from which the fluid step's error is worth a caveat (about a per cent
/// or more): at φ = 0.05 halving the step moves η_r by 5e-4, at φ = 0.2 by 1.4 %
/// (`slurry bench`).
pub(crate) const STEP_CAVEAT_PHI: f64 = 0.15;
/// Fluid step over the particle response time from which it is (the automatic step is
/// 0.47 of it).
pub(crate) const STEP_CAVEAT_RATIO: f64 = 0.25;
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
                "parallel coupling scheme: the particles move with the previous fluid step's load, corrected by a linear drag (coupling.lag_drag_factor = {}); it agrees with the serial scheme within the error bar on dispersed scenes, and on aggregating ones within the spread that any perturbation of the trajectory gives (docs/performance.md), not bit for bit",
                config.coupling.lag_drag_factor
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
    let tau_p = p.density * p.diameter * p.diameter / (18.0 * config.fluid.viscosity);
    let ratio = plan.dt_fluid / tau_p;
    if particles && p.motion == Motion::Free && phi >= STEP_CAVEAT_PHI && ratio >= STEP_CAVEAT_RATIO
    {
        c.push(Caveat::new(
            format!("dt_f = {ratio:.2} τ_p"),
            format!(
                "the fluid step is {ratio:.2} of the particle response time τ_p = ρ_p d²/(18μ): the solvers exchange explicitly once a step, so η_r reads low, by about 1 % (dispersed) to 4 % (agglomerating) at the automatic half of τ_p against a quarter of it at φ = 0.2–0.25 (docs/performance.md § The parallel scheme; `slurry bench` draws the curve); a smaller time.subcycles lowers it, and two steps extrapolate it"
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
