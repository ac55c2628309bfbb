//! The run plan: what a config resolves to (steps, sub-cycling, stability
//! bounds, snapshot cadence), computed once by the coupler and printed by
//! `slurry check`.

use crate::config::{Config, DragClosure, ParticleStep, Subcycles, Viscous, YBoundary};
use slurry_protocol::messages::{Scene, Text};

/// A stability or accuracy bound on the fluid step, s.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// Short name, e.g. "particle response time".
    pub name: &'static str,
    /// Largest fluid step this bound allows, s.
    pub dt_max: f64,
    /// How it is computed.
    pub formula: &'static str,
}

/// Everything a config resolves to.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Grid spacing (uniform), m.
    pub dx: f64,
    /// x-velocity of the walls at y = 0 and y = Ly, m/s.
    pub wall_velocity: [f64; 2],
    /// Particle step, s.
    pub dt_particle: f64,
    /// Particle steps per fluid step.
    pub subcycles: u64,
    /// Fluid step, s.
    pub dt_fluid: f64,
    /// Number of fluid (macro) steps.
    pub macro_steps: u64,
    /// Simulated time, s: the configured duration exactly (the last fluid step shortened
    /// to fit, [`Plan::last_dt_fluid`]), or a whole number of fluid steps with a fluid
    /// program that advances only those.
    pub duration: f64,
    /// Length of the last fluid step, s: `duration - (macro_steps - 1) dt_fluid`, at most
    /// `dt_fluid`.
    pub last_dt_fluid: f64,
    /// Particle sub-steps of the last fluid step: the fewest of at most `dt_particle`,
    /// all of `last_dt_fluid / last_subcycles`.
    pub last_subcycles: u64,
    /// Interval between snapshots, s (None: the final state only).
    pub snapshot_interval: Option<f64>,
    /// Start of the averaging window, s.
    pub average_from: f64,
    /// About this many macro steps between snapshots (0: final state only), for the
    /// output estimate; [`Plan::is_snapshot`] decides.
    pub snapshot_every_steps: u64,
    /// Number of particles.
    pub particle_count: usize,
    /// The smallest gap a random arrangement leaves between particles and from the walls,
    /// m (`particles.clearance` resolved).
    pub clearance: f64,
    /// Fluid-step bounds; the smallest decides `subcycles = "auto"`.
    pub bounds: Vec<Bound>,
    /// Contact period 2π√(m*/kn) of two equal particles, s (informational: the
    /// particle solver checks dt_particle against it).
    pub contact_period: f64,
    /// With `time.until_steady`: when the coupler looks for a steady state.
    pub steady: Option<SteadyChecks>,
}

/// Samples the blocking analysis needs to resolve a standard error: two levels of at
/// least 8 blocks (`slurry::rheology::blocked_mean` stops below 8), the coarser one with
/// blocks of two samples.
pub const STEADY_MIN_SAMPLES: u64 = 16;

/// When a run that stops at a steady state (`time.until_steady`) checks for one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyChecks {
    /// The first step checked (the one at `time.steady_min_strain`, or the next check
    /// after it).
    pub first_step: u64,
    /// Steps between checks.
    pub every_steps: u64,
    /// The relative standard error of η_r a steady state needs.
    pub stderr: f64,
}

impl SteadyChecks {
    /// Whether step `step` is checked.
    pub fn at(&self, step: u64) -> bool {
        step >= self.first_step && (step - self.first_step).is_multiple_of(self.every_steps)
    }
}

/// Safety factor on the particle response time: the load is computed once per fluid
/// step, an explicit exchange (forward Euler on dv/dt = -v/τ_p is stable below 2 τ_p);
/// measured with the default drag response, the coupled run is stable to 0.98 τ_p and
/// unstable at 1.97 τ_p (docs/reliability.md § Time-step bounds), so τ_p / 2 keeps a margin
/// of 2.
const RESPONSE_TIME_FRACTION: f64 = 0.5;

/// The parallel scheme's smallest particle-to-fluid density ratio: below it the lagged
/// load's inertial part (the fluid inside and around a particle, fed back one fluid step
/// late) outweighs the particle's own inertia. Measured on the stress suite's base scene
/// with the lag correction at its default: unstable at 1.12, stable at 1.17 (and at 1.17
/// with φ = 0.25); 1.25 keeps a margin.
const PARALLEL_MIN_DENSITY_RATIO: f64 = 1.25;
/// `time.dt_particle = "auto"` takes this fraction of the largest step the particle
/// solver accepts: the margin Table 1's 1e-10 s keeps for its 0.54 µm silica, whose
/// largest accepted step is 2.27e-10 s (the normal contact spring's velocity Verlet bound
/// times the solver's safety 0.5; `slurry check` prints it).
pub const AUTO_DT_FRACTION: f64 = 0.44;
/// Fluid programs that advance only whole steps of the handshake's `dt_fluid`: a run on
/// them ends after a whole number of fluid steps, not on the configured duration.
pub const WHOLE_STEPS_ONLY: [&str; 1] = ["fluid-lbm"];
/// Advective CFL number allowed for the fluid step.
const CFL_MAX: f64 = 0.5;
/// Fraction of the explicit viscous limit dx²/(6ν) used with AB2 viscous terms.
const VISCOUS_FRACTION: f64 = 0.8;

/// The particle step `time.dt_particle = "auto"` gives: [`AUTO_DT_FRACTION`] of the
/// largest step the particle solver accepts for two particles of the config (the lightest
/// pair bounds every contact), with DLVO counted whenever `dlvo.enabled` (whether or not
/// the scene analysis later skips it, so the step is never refused) and the drag
/// closure's relaxation time when `dem run` uses one. Without particles: Table 1's 1e-10 s.
fn auto_dt_particle(config: &Config, particle_count: usize) -> f64 {
    if particle_count == 0 {
        return 1e-10;
    }
    let p = &config.particles;
    let params = dem::DemParams {
        contact: config.contact.params(),
        dlvo: config.dlvo.enabled.then(|| config.dlvo_params()),
        stokes_drag: (p.drag_closure == DragClosure::Stokes).then_some(dem::StokesDrag {
            viscosity: config.fluid.viscosity,
            shear_rate: config.shear.rate,
        }),
        ..dem::DemParams::default()
    };
    let mut pair = dem::Particles::with_capacity(2);
    let r = 0.5 * p.diameter;
    pair.push(r, p.density, [0.0; 3]);
    pair.push(r, p.density, [4.0 * r, 0.0, 0.0]);
    AUTO_DT_FRACTION * dem::StabilityReport::of(&params, &pair).recommended_max_dt
}

/// The drift speed (m/s) at which the DLVO force drives the closest pairs of a random start
/// placed at least `clearance` (m) apart, `max |F(h)| / (6 pi mu a)` over the gaps they can
/// reach (Stokes drag; the particles reach it within their response time). At the default
/// 1 nm they sit at the clamp, `|F(h_min)|`. Where the force is repulsive from the clamp to
/// a wider clearance, no pair starts or is pulled closer than the clearance, and the
/// largest force is the one beyond it. Under dynamic similarity the force is the scaled one
/// (`dlvo.force_scale`), and a repulsive double layer at the clamp drives them at metres per
/// second. `None` without DLVO, without two particles, or for other arrangements.
fn start_up_speed(config: &Config, particle_count: usize, clearance: f64) -> Option<f64> {
    if !config.dlvo.enabled
        || particle_count < 2
        || config.particles.arrangement != crate::config::Arrangement::Random
    {
        return None;
    }
    let a = 0.5 * config.particles.diameter;
    let dlvo = dem::Dlvo::new(&config.dlvo_params());
    let drag = 6.0 * std::f64::consts::PI * config.fluid.viscosity * a;
    let at_clamp = dlvo.force(dlvo.min_gap, 0.5 * a).abs() / drag;
    if clearance <= dlvo.min_gap {
        return Some(at_clamp);
    }
    let gaps = sampled_gaps(dlvo.min_gap, dlvo.cutoff_gap.max(dlvo.min_gap));
    let repulsive_to_clearance = gaps
        .iter()
        .take_while(|&&h| h <= clearance)
        .chain([&clearance])
        .all(|&h| dlvo.force(h, 0.5 * a) > 0.0);
    if !repulsive_to_clearance {
        return Some(at_clamp);
    }
    let beyond = gaps
        .iter()
        .filter(|&&h| h > clearance)
        .chain([&clearance])
        .map(|&h| dlvo.force(h, 0.5 * a).abs())
        .fold(0.0, f64::max);
    Some(beyond / drag)
}

/// Gaps from `from` to `to` (m), geometrically spaced, for the largest DLVO force over a
/// range (the force varies on the Debye length, which the 512 points resolve over any
/// range the laws allow).
fn sampled_gaps(from: f64, to: f64) -> Vec<f64> {
    const N: usize = 512;
    let ratio = (to / from).max(1.0);
    (0..=N)
        .map(|k| from * ratio.powf(k as f64 / N as f64))
        .collect()
}

/// Margin on the start-up drift that `particles.clearance = "auto"` keeps below what the
/// fluid step allows: the drift is that of a lone sphere (a neighbour and the fluid it
/// drags slow it), and past the clearance a repulsive double layer falls by this factor
/// within ln 2 Debye lengths, so the margin costs little gap.
const CLEARANCE_DRIFT_MARGIN: f64 = 2.0;

/// The placement clearance (m) of `particles.clearance`: the gap given, or with `"auto"`
/// [`DEFAULT_CLEARANCE`](crate::config::DEFAULT_CLEARANCE) unless at that gap the start-up
/// drift would bound the fluid step below `dt_target` (s, what the other bounds allow): then
/// the smallest gap, to 0.1 nm, at which the drift is a factor [`CLEARANCE_DRIFT_MARGIN`]
/// below what `dt_target` allows (bisection: the drift beyond a gap never grows with it),
/// within the range over which the force stays repulsive.
fn resolve_clearance(
    config: &Config,
    particle_count: usize,
    dt_target: f64,
    umax: f64,
    dx: f64,
) -> f64 {
    use crate::config::{Clearance, DEFAULT_CLEARANCE};
    let auto = match config.particles.clearance {
        Clearance::Gap(g) => return g,
        Clearance::Auto => DEFAULT_CLEARANCE,
    };
    let Some(v0) = start_up_speed(config, particle_count, auto) else {
        return auto;
    };
    if !dt_target.is_finite()
        || v0 <= umax
        || CFL_MAX * dx / (umax + v0) >= dt_target * (1.0 - 1e-9)
    {
        return auto;
    }
    let allowed = (CFL_MAX * dx / dt_target - umax).max(0.0) / CLEARANCE_DRIFT_MARGIN;
    let dlvo = dem::Dlvo::new(&config.dlvo_params());
    let a = 0.5 * config.particles.diameter;
    if dlvo.force(dlvo.min_gap, 0.5 * a) <= 0.0 {
        // An attraction at the clamp pulls the closest pairs in from any gap.
        return auto;
    }
    // The widest gap to which the force stays repulsive from the clamp.
    let gaps = sampled_gaps(dlvo.min_gap, dlvo.cutoff_gap.max(dlvo.min_gap));
    let far = gaps
        .iter()
        .take_while(|&&h| dlvo.force(h, 0.5 * a) > 0.0)
        .last()
        .copied()
        .unwrap_or(dlvo.min_gap);
    let drift = |c: f64| start_up_speed(config, particle_count, c).unwrap_or(0.0);
    let (mut lo, mut hi) = (dlvo.min_gap, far);
    if drift(hi) > allowed {
        return hi;
    }
    while hi - lo > 1e-11 {
        let mid = 0.5 * (lo + hi);
        if drift(mid) > allowed {
            lo = mid
        } else {
            hi = mid
        }
    }
    // Up to the next 0.1 nm, a gap that reads plainly and still satisfies the bound.
    let rounded = (hi * 1e10).ceil() / 1e10;
    if rounded <= far { rounded } else { hi }
}

/// The clearance of a random arrangement for `config` (m): [`Plan::clearance`], or where the
/// config has no plan (refused before any solver starts) `particles.clearance` as given,
/// 1 nm for `"auto"`.
pub fn placement_clearance(config: &Config) -> f64 {
    use crate::config::{Clearance, DEFAULT_CLEARANCE};
    Plan::new(config).map_or(
        match config.particles.clearance {
            Clearance::Gap(g) => g,
            Clearance::Auto => DEFAULT_CLEARANCE,
        },
        |p| p.clearance,
    )
}

impl Plan {
    /// Resolves `config` (already validated). Fails with the bound named if a
    /// fixed `subcycles` is above it.
    pub fn new(config: &Config) -> Result<Self, crate::config::ConfigError> {
        let d = &config.domain;
        let dx = d.size[0] / d.cells[0] as f64;
        let ly = d.size[1];
        let u = config.shear.rate * ly;
        let wall_velocity = if d.y_boundary == YBoundary::Walls {
            [-u / 2.0, u / 2.0]
        } else {
            [0.0, 0.0]
        };
        let f = &config.fluid;
        let p = &config.particles;
        let nu = f.viscosity / f.density;
        let particle_count = config.particle_count();
        let mut bounds = Vec::new();
        if particle_count > 0 {
            let tau_p = p.density * p.diameter * p.diameter / (18.0 * f.viscosity);
            bounds.push(Bound {
                name: "particle response time",
                dt_max: RESPONSE_TIME_FRACTION * tau_p,
                formula: "0.5 * rho_p d^2 / (18 mu)",
            });
        }
        let umax = wall_velocity[0].abs().max(wall_velocity[1].abs());
        if umax > 0.0 {
            // The fluid checks dt (max|u|/dx + max|v|/dy + max|w|/dz) <= 0.5 every step. The
            // Couette profile alone stays below the wall speed, but particles add |v| and
            // |w| and are pushed past it: with them the bound keeps a factor 2 (found by the
            // stress suite: at 87 % of the plain bound the first step was refused).
            let (margin, formula) = if particle_count > 0 {
                (2.0, "0.5 * dx / (2 max|u_wall|): particles add |v| + |w|")
            } else {
                (1.0, "0.5 * dx / max|u_wall|")
            };
            bounds.push(Bound {
                name: "advective CFL",
                dt_max: CFL_MAX * dx / (margin * umax),
                formula,
            });
        }
        let viscous_bound = (f.viscous == Viscous::AdamsBashforth2).then(|| Bound {
            name: "explicit viscous limit",
            dt_max: VISCOUS_FRACTION * dx * dx / (6.0 * nu),
            formula: "0.8 * dx^2 / (6 nu)",
        });
        let dt_particle = match config.time.dt_particle {
            ParticleStep::Fixed(dt) => dt,
            ParticleStep::Auto => auto_dt_particle(config, particle_count),
        };
        // The fluid step the other bounds give (or the fixed sub-cycles'), which the
        // clearance of a random start keeps its start-up drift from lowering.
        let dt_target = match config.time.subcycles {
            Subcycles::Fixed(n) => n as f64 * dt_particle,
            Subcycles::Auto => bounds
                .iter()
                .chain(&viscous_bound)
                .map(|b| b.dt_max)
                .fold(f64::INFINITY, f64::min),
        };
        let clearance = resolve_clearance(config, particle_count, dt_target, umax, dx);
        if let Some(v) = start_up_speed(config, particle_count, clearance)
            && v > umax
        {
            bounds.push(Bound {
                name: "advective CFL at start-up",
                dt_max: CFL_MAX * dx / (umax + v),
                formula: "0.5 * dx / (max|u_wall| + F_dlvo / (6 pi mu a)): a random start's \
                          closest pairs, at the clamp gap or the clearance, pushed at their drift speed",
            });
        }
        bounds.extend(viscous_bound);
        let tightest = bounds
            .iter()
            .min_by(|a, b| a.dt_max.total_cmp(&b.dt_max))
            .cloned();
        // The time-step bounds study runs past the bounds on purpose.
        let unguarded = slurry_kit::unguarded::steps_unguarded();
        let subcycles = match config.time.subcycles {
            Subcycles::Fixed(n) => {
                if let Some(b) = &tightest
                    && !unguarded
                    && n as f64 * dt_particle > b.dt_max * (1.0 + 1e-9)
                {
                    return Err(crate::config::ConfigError {
                        key: "time.subcycles".into(),
                        message: format!(
                            "{n} gives a fluid step of {:e} s, above the {} bound of {:e} s ({}); allowed n <= {}",
                            n as f64 * dt_particle,
                            b.name,
                            b.dt_max,
                            b.formula,
                            (b.dt_max / dt_particle).floor().max(1.0) as u64
                        ),
                    });
                }
                n
            }
            Subcycles::Auto => tightest
                .as_ref()
                .map(|b| (b.dt_max / dt_particle).floor().max(1.0) as u64)
                .unwrap_or(1)
                .min(1_000_000),
        };
        let dt_fluid = subcycles as f64 * dt_particle;
        // One sub-step per fluid step is the least: a particle step above the tightest
        // bound cannot be sub-cycled under it.
        if let Some(b) = &tightest
            && !unguarded
            && dt_fluid > b.dt_max * (1.0 + 1e-9)
        {
            let name = if config.time.dt_particle == ParticleStep::Auto {
                "the particle step \"auto\" chose"
            } else {
                "the particle step"
            };
            return Err(crate::config::ConfigError {
                key: "time.dt_particle".into(),
                message: format!(
                    "{name}, {dt_particle:e} s, is above the {} bound on the fluid step, {:e} s \
                     ({}), so even one particle step per fluid step breaks it: lower \
                     time.dt_particle to at most {:e} s, or the shear rate / wall speed",
                    b.name, b.dt_max, b.formula, b.dt_max
                ),
            });
        }
        let rate = config.shear.rate;
        let duration = match (config.time.duration, config.time.duration_strain) {
            (Some(t), _) => t,
            (None, Some(g)) => g / rate,
            (None, None) => 2.0 / rate,
        };
        // Whole fluid steps up to the duration, less one part in 1e9 (rounding); the last
        // one shortened to end on the duration, except for a fluid program that advances
        // only whole steps of the handshake's dt_fluid (the lattice Boltzmann solver's
        // lattice steps).
        let macro_steps = (duration / dt_fluid * (1.0 - 1e-9)).ceil().max(1.0) as u64;
        let remainder = duration - (macro_steps - 1) as f64 * dt_fluid;
        let program = std::path::Path::new(&config.coupling.fluid_program)
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        let shorten = !WHOLE_STEPS_ONLY.contains(&program);
        let (duration, last_dt_fluid) = if shorten && remainder < dt_fluid * (1.0 - 1e-9) {
            (duration, remainder)
        } else {
            (macro_steps as f64 * dt_fluid, dt_fluid)
        };
        let last_subcycles = if last_dt_fluid < dt_fluid {
            (last_dt_fluid / dt_particle * (1.0 - 1e-9)).ceil().max(1.0) as u64
        } else {
            subcycles
        };
        let average_from = if rate > 0.0 {
            config.time.average_from_strain / rate
        } else {
            0.0
        };
        let snapshot_interval = match (
            config.output.snapshot_every,
            config.output.snapshot_every_strain,
        ) {
            (Some(t), _) => Some(t),
            (None, Some(g)) => Some(g / rate),
            (None, None) => None,
        };
        let snapshot_every_steps = snapshot_interval
            .map(|t| (t / dt_fluid).round().max(1.0) as u64)
            .unwrap_or(0);
        let mass = p.density * std::f64::consts::PI / 6.0 * p.diameter.powi(3);
        let contact_period =
            2.0 * std::f64::consts::PI * (mass / 2.0 / config.contact.normal_stiffness).sqrt();
        // The particle solver's own bound on the normal contact spring of two equal
        // particles (velocity Verlet, stable below 2/ω, times its safety 0.5, ω = √(kn/m*),
        // m* = m/2), checked here too so that `slurry check` and every value of a sweep are
        // refused before a solver starts. The solver still checks the rest (walls, DLVO).
        let dt_contact = (mass / 2.0 / config.contact.normal_stiffness).sqrt();
        if particle_count > 0 && !unguarded && dt_particle > dt_contact * (1.0 + 1e-9) {
            return Err(crate::config::ConfigError {
                key: "time.dt_particle".into(),
                message: format!(
                    "{dt_particle:e} s is above the stable step of the normal contact spring, \
                     sqrt(m*/kn) = {dt_contact:e} s (kn = {} N/m, m* = m/2 = {:e} kg, contact \
                     period {contact_period:e} s); allowed dt_particle <= {dt_contact:e} s, \
                     or time.dt_particle = \"auto\"",
                    config.contact.normal_stiffness,
                    mass / 2.0
                ),
            });
        }
        let density_ratio = p.density / f.density;
        if particle_count > 0
            && config.coupling.scheme == crate::config::Scheme::Parallel
            && p.motion == crate::config::Motion::Free
            && density_ratio < PARALLEL_MIN_DENSITY_RATIO
        {
            return Err(crate::config::ConfigError {
                key: "coupling.scheme".into(),
                message: format!(
                    "\"parallel\" needs particles at least {PARALLEL_MIN_DENSITY_RATIO} times \
                     denser than the fluid; here rho_p / rho_f = {density_ratio:.3}: the fluid's \
                     inertia, fed back one fluid step late, outweighs the particles' (measured \
                     unstable at 1.12, stable at 1.17; docs/performance.md); use \"serial\""
                ),
            });
        }
        let t = &config.time;
        let steady = (t.until_steady && rate > 0.0).then(|| {
            // On the sampling grid, so that a check sees a sample of its own step and the
            // series stay evenly spaced.
            let every = config.output.timeseries_every.max(1);
            let steps = |strain: f64| {
                ((strain / rate / dt_fluid).ceil().max(1.0) as u64).div_ceil(every) * every
            };
            SteadyChecks {
                first_step: steps(t.steady_min_strain),
                every_steps: steps(t.steady_check_every_strain),
                stderr: t.steady_stderr,
            }
        });
        if steady.is_some() {
            // The samples a steady check can use at the maximum strain: the averaging
            // window's, and with the MSER start-up rule at least those past the cut, which
            // the stationarity test keeps within the first half of the series.
            let every = config.output.timeseries_every.max(1) as f64;
            let window = ((duration - average_from).max(0.0) / dt_fluid).round();
            let reach = match config.rheology.startup {
                crate::config::Startup::Fixed => window,
                crate::config::Startup::Mser => window.min(0.5 * (duration / dt_fluid).round()),
            };
            let usable = (reach / every).floor() as u64;
            if usable < STEADY_MIN_SAMPLES {
                return Err(crate::config::ConfigError {
                    key: "output.timeseries_every".into(),
                    message: format!(
                        "{every} fluid steps: with time.until_steady the wall-stress series \
                         is sure of only {usable} samples in its averaging window by the \
                         maximum strain, fewer than the {STEADY_MIN_SAMPLES} of two blocking \
                         levels, so the steady-state test could not judge \
                         time.steady_stderr; allowed: output.timeseries_every <= {}, or a \
                         longer time.duration_strain",
                        (reach / STEADY_MIN_SAMPLES as f64).floor().max(1.0)
                    ),
                });
            }
        }
        Ok(Self {
            dx,
            wall_velocity,
            dt_particle,
            subcycles,
            dt_fluid,
            macro_steps,
            duration,
            last_dt_fluid,
            last_subcycles,
            snapshot_interval,
            average_from,
            snapshot_every_steps,
            particle_count,
            clearance,
            bounds,
            contact_period,
            steady,
        })
    }

    /// The bound that decides the fluid step, if any.
    pub fn deciding_bound(&self) -> Option<&Bound> {
        self.bounds
            .iter()
            .min_by(|a, b| a.dt_max.total_cmp(&b.dt_max))
    }

    /// Simulated time at the end of macro step `step`, s (0 at the start).
    pub fn time_at(&self, step: u64) -> f64 {
        if step >= self.macro_steps && self.last_dt_fluid < self.dt_fluid {
            self.duration
        } else {
            step as f64 * self.dt_fluid
        }
    }

    /// The fluid step of macro step `step`, s.
    pub fn fluid_dt(&self, step: u64) -> f64 {
        if step == self.macro_steps {
            self.last_dt_fluid
        } else {
            self.dt_fluid
        }
    }

    /// The particle step and the number of them in macro step `step`.
    pub fn particle_dt(&self, step: u64) -> (f64, u64) {
        if step == self.macro_steps && self.last_dt_fluid < self.dt_fluid {
            (
                self.last_dt_fluid / self.last_subcycles as f64,
                self.last_subcycles,
            )
        } else {
            (self.dt_particle, self.subcycles)
        }
    }

    /// Particle steps taken through macro step `steps`.
    pub fn particle_steps_through(&self, steps: u64) -> u64 {
        let whole = steps.min(self.macro_steps.saturating_sub(1)) * self.subcycles;
        if steps >= self.macro_steps {
            whole + self.last_subcycles
        } else {
            whole
        }
    }

    /// Whether macro step `step` (1-based) writes a snapshot: the first step at or after
    /// each multiple of the snapshot interval (to one part in 1e9), and the last step.
    /// Output settings pick steps only; they never change a step.
    pub fn is_snapshot(&self, step: u64) -> bool {
        if step == self.macro_steps {
            return true;
        }
        match self.snapshot_interval {
            Some(t) if step > 0 => {
                let k = |s: u64| (self.time_at(s) / t * (1.0 + 1e-9)).floor();
                k(step) > k(step - 1)
            }
            _ => false,
        }
    }

    /// The handshake scene for the solvers.
    pub fn scene(&self, config: &Config, run_id: u64, config_path: &str, out_dir: &str) -> Scene {
        let d = &config.domain;
        Scene {
            run_id,
            domain: d.size,
            cells: d.cells.map(|c| c as u64),
            y_walls: u32::from(d.y_boundary == YBoundary::Walls),
            particles_fixed: u32::from(config.particles.motion == crate::config::Motion::Fixed),
            wall_velocity: self.wall_velocity,
            fluid_density: config.fluid.density,
            fluid_viscosity: config.fluid.viscosity,
            body_force: config.fluid.body_force,
            dt_particle: self.dt_particle,
            dt_fluid: self.dt_fluid,
            subcycles: self.subcycles,
            macro_steps: self.macro_steps,
            particle_count: self.particle_count as u64,
            config_path: Text::new(config_path),
            out_dir: Text::new(out_dir),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs: `../shared/notes/time-scales.md` — 0.54 µm silica in ethylene
    /// glycol: τ_p = 2500 (0.54e-6)² / (18 · 21e-3) = 1.93e-9 s, so with
    /// dt_p = 1e-10 s and dt_f <= τ_p/2 the automatic n is 9.
    #[test]
    fn auto_subcycles_follow_the_response_time() {
        let c = Config::parse("", &[]).unwrap();
        let p = Plan::new(&c).unwrap();
        assert_eq!(p.deciding_bound().unwrap().name, "particle response time");
        assert_eq!(p.subcycles, 9);
        // contact period 2π√(m/2/kn): m = 2500·π/6·(0.54e-6)³ = 2.06e-16 kg → 1.43e-9 s
        assert!(
            (p.contact_period - 1.425e-9).abs() < 0.01e-9,
            "{}",
            p.contact_period
        );
    }

    /// The dispersed water slurry (1 mM, ζ = −100 mV) at 120 1/s with similarity × 100,
    /// placed 1 nm apart: the double layer at the 15 nm clamp, scaled × 100, drives a
    /// random start's closest pairs at 3.3 m/s, and the fluid step is held to
    /// 0.5 dx / (u_wall + v) = 1.85e-8 s, 16 % below the largest stable step the fluid named
    /// (2.2e-8 s) when such a run stopped on its CFL check at n = 227 (the drift is that of
    /// a sphere alone; its neighbour and the fluid it drags along slow it). Without
    /// similarity (33 mm/s, about the walls' speed) the particle response time decides.
    #[test]
    fn a_random_start_s_repulsion_at_the_clamp_bounds_the_fluid_step() {
        let sets = [
            "shear.rate=120",
            "shear.similarity_factor=100",
            "particles.clearance=1e-9",
        ]
        .map(String::from);
        let c = Config::parse(DISPERSED_WATER, &sets).unwrap().simulated();
        let p = Plan::new(&c).unwrap();
        assert_eq!(p.clearance, 1e-9);
        let b = p.deciding_bound().unwrap();
        assert_eq!(b.name, "advective CFL at start-up", "{:?}", p.bounds);
        let v = start_up_speed(&c, p.particle_count, p.clearance).unwrap();
        assert!((3.0..3.6).contains(&v), "drift {v} m/s");
        assert!(
            p.dt_fluid <= 2.2e-8 && p.dt_fluid >= 0.8 * 2.2e-8,
            "fluid step {} s",
            p.dt_fluid
        );
        let plain = Config::parse(DISPERSED_WATER, &["shear.rate=1.2e4".to_string()]).unwrap();
        let p = Plan::new(&plain).unwrap();
        assert_eq!(p.deciding_bound().unwrap().name, "particle response time");
        assert_eq!(p.subcycles, 227);
        assert_eq!(p.clearance, 1e-9);
    }

    /// The dispersed water slurry of Table 1's box at φ = 0.25.
    const DISPERSED_WATER: &str = "[fluid]\ndensity = 997.0\nviscosity = 0.89e-3\n\
        [dlvo]\nhamaker = 1.42e-20\nzeta_potential = -0.1\nionic_strength = 1e-3\n\
        relative_permittivity = 78.4\n[domain]\nsize = [5e-6, 5e-6, 10e-6]\n\
        cells = [40, 40, 80]\n[particles]\nvolume_fraction = 0.25\n";

    /// With `particles.clearance = "auto"` (the default) the same scene at × 100 and × 1000
    /// is placed at the gap where the scaled double layer drives the closest pairs at half
    /// the speed the response-time step allows, so that step decides again (n = 227); the
    /// gap follows the force's exponential decay, one Debye length (9.6 nm) wider per
    /// factor e of scaling (× 10: 2.3 Debye lengths). Scenes whose start-up drift does not
    /// decide keep 1 nm (their placements, and results, as before).
    #[test]
    fn an_auto_clearance_lifts_the_start_up_bound_where_it_would_decide() {
        let plan = |factor: &str| {
            let sets = [
                "shear.rate=12".to_string(),
                format!("shear.similarity_factor={factor}"),
            ];
            let c = Config::parse(DISPERSED_WATER, &sets).unwrap().simulated();
            let p = Plan::new(&c).unwrap();
            (c, p)
        };
        let mut gaps = Vec::new();
        for factor in ["100", "1000"] {
            let (c, p) = plan(factor);
            assert_eq!(p.deciding_bound().unwrap().name, "particle response time");
            assert_eq!(p.subcycles, 227, "x{factor}: {:?}", p.bounds);
            let allowed = CFL_MAX * p.dx / p.dt_fluid - p.wall_velocity[1];
            let v = start_up_speed(&c, p.particle_count, p.clearance).unwrap();
            assert!(
                v <= allowed / CLEARANCE_DRIFT_MARGIN && v > 0.4 * allowed / CLEARANCE_DRIFT_MARGIN,
                "x{factor}: drift {v} m/s at {:e} m, allowed {allowed}",
                p.clearance
            );
            // To 0.1 nm.
            assert!(((p.clearance * 1e10).round() - p.clearance * 1e10).abs() < 1e-6);
            gaps.push(p.clearance);
        }
        let debye = 9.61e-9;
        let widening = (gaps[1] - gaps[0]) / debye;
        assert!(
            (2.2..2.45).contains(&widening),
            "gaps {gaps:?}: {widening} Debye lengths"
        );
        // At x 10 the clamp's drift leaves the response-time step: 1 nm.
        let (_, p) = plan("10");
        assert_eq!(p.clearance, 1e-9);
        // An attractive scene keeps 1 nm whatever its drift.
        let c = Config::parse("", &[]).unwrap();
        assert_eq!(Plan::new(&c).unwrap().clearance, 1e-9);
        assert_eq!(placement_clearance(&plan("1000").0), gaps[1]);
    }

    #[test]
    fn fixed_subcycles_above_a_bound_are_refused_naming_it() {
        let c = Config::parse("[time]\nsubcycles = 50\n", &[]).unwrap();
        let e = Plan::new(&c).unwrap_err();
        assert_eq!(e.key, "time.subcycles");
        assert!(e.message.contains("particle response time"), "{e}");
        assert!(e.message.contains("n <= 9"), "{e}");
    }

    #[test]
    fn steps_cover_the_duration() {
        let c = Config::parse("[time]\nsubcycles = 5\nduration_strain = 1.0\n", &[]).unwrap();
        let p = Plan::new(&c).unwrap();
        // strain 1 at 1e5 1/s = 1e-5 s; dt_f = 5e-10 s -> 20000 steps
        assert_eq!(p.macro_steps, 20_000);
        assert!(p.is_snapshot(p.macro_steps));
    }

    /// A steady-state search whose series could never hold enough samples for the blocking
    /// analysis is refused up front, naming the sampling key; a dense enough one passes.
    /// Strain 6 at 1e5 1/s with n = 5: 120 000 fluid steps, the window from strain 1
    /// (100 000 steps), of which the MSER rule is sure of the last 60 000.
    #[test]
    fn a_steady_state_search_needs_samples_to_block() {
        let toml = |every: u64| {
            format!(
                "[time]
subcycles = 5
duration_strain = 6.0
average_from_strain = 1.0
                 until_steady = true
steady_min_strain = 5.0
[output]
timeseries_every = {every}
"
            )
        };
        // 60 000 steps at one sample per 3750 steps is 16 samples.
        assert!(Plan::new(&Config::parse(&toml(3750), &[]).unwrap()).is_ok());
        let e = Plan::new(&Config::parse(&toml(3800), &[]).unwrap()).unwrap_err();
        assert_eq!(e.key, "output.timeseries_every");
        assert!(
            e.message.contains("only 15 samples")
                && e.message.contains("output.timeseries_every <= 3750"),
            "{}",
            e.message
        );
        // With the fixed start-up rule the whole window counts: 100 000 / 3800 = 26.
        let fixed = format!("{}[rheology]\nstartup = \"fixed\"\n", toml(3800));
        assert!(Plan::new(&Config::parse(&fixed, &[]).unwrap()).is_ok());
    }

    /// `time.duration = 3e-6` with dt_f = 9e-10 s: 3334 steps, the last one 3e-10 s of
    /// three particle steps, ending on 3e-6 s, not 3.0006e-6 s.
    #[test]
    fn the_last_fluid_step_ends_on_the_duration() {
        let c = Config::parse("[time]\nduration = 3e-6\naverage_from_strain = 0.1\n", &[]).unwrap();
        let p = Plan::new(&c).unwrap();
        assert_eq!((p.subcycles, p.macro_steps), (9, 3334));
        assert!(
            (p.last_dt_fluid - 3e-10).abs() < 1e-20,
            "{}",
            p.last_dt_fluid
        );
        assert_eq!(p.last_subcycles, 3);
        assert_eq!(p.time_at(p.macro_steps), 3e-6);
        assert_eq!(p.time_at(3333), 3333.0 * 9e-10);
        let (dt, n) = p.particle_dt(p.macro_steps);
        assert_eq!(n, 3);
        assert!((dt - 1e-10).abs() < 1e-22);
        assert_eq!(p.particle_dt(1), (1e-10, 9));
        assert_eq!(p.particle_steps_through(p.macro_steps), 3333 * 9 + 3);
        // A whole number of steps is not shortened; the lattice Boltzmann solver advances
        // whole steps only.
        let c =
            Config::parse("[time]\nduration = 9e-7\naverage_from_strain = 0.01\n", &[]).unwrap();
        let p = Plan::new(&c).unwrap();
        assert_eq!((p.macro_steps, p.last_dt_fluid), (1000, p.dt_fluid));
        let c = Config::parse(
            "[time]\nduration = 3e-6\naverage_from_strain = 0.1\n[coupling]\nfluid_program = \"fluid-lbm\"\n",
            &[],
        )
        .unwrap();
        let p = Plan::new(&c).unwrap();
        assert_eq!((p.macro_steps, p.last_dt_fluid), (3334, p.dt_fluid));
        assert_eq!(p.time_at(p.macro_steps), 3334.0 * 9e-10);
    }

    /// Snapshots every 1e-7 s with dt_f = 9e-10 s: at the first step at or after each
    /// multiple (112, 223, 334, ...), never drifting from the requested times.
    #[test]
    fn snapshots_land_on_the_first_step_at_or_after_each_time() {
        let c = Config::parse(
            "[time]\nduration = 3e-6\naverage_from_strain = 0.1\n[output]\nsnapshot_every = 1e-7\n",
            &[],
        )
        .unwrap();
        let p = Plan::new(&c).unwrap();
        let steps: Vec<u64> = (1..=p.macro_steps).filter(|&s| p.is_snapshot(s)).collect();
        assert_eq!(steps.len(), 30, "{steps:?}");
        assert_eq!(&steps[..3], [112, 223, 334]);
        for (k, s) in steps.iter().enumerate() {
            let want = (k + 1) as f64 * 1e-7;
            let t = p.time_at(*s);
            assert!(
                t >= want * (1.0 - 1e-9) && t - want < p.dt_fluid,
                "{k}: {t}"
            );
        }
        assert_eq!(*steps.last().unwrap(), p.macro_steps);
    }
}
