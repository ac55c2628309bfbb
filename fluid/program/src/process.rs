//! The fluid solver as one role of a coupled run (`fluid --connect RUN_ID`)
//! and alone (`fluid run CONFIG --out DIR`), both on the same code path
//! ([`FluidSide`] driven by the coupler or by [`run_alone`]).
//!
//! In a coupled run each step takes the particles' kinematics, steps the flow with the
//! Kajishima (2001) body-force IBM ([`fluid::Kajishima2001Ibm`], through
//! [`FluidSolver::step_with_forcing`]) and returns each particle's hydrodynamic force (N)
//! and torque (N m).

use std::path::Path;
use std::time::Duration;

use iceoryx2::prelude::Service;
use slurry_kit::checkpoint::{StateReader, StateWriter, read_loads, write_loads};
use slurry_kit::output::{Field, H5Writer, create_solo_run, finish_solo_run};
use slurry_kit::steplog::StepLog;
use slurry_protocol::link::{FluidLink, Role};
use slurry_protocol::messages::{
    Command, Diagnostics, MessageHeader, ParticleKinematics, ParticleLoad, Scene, StageTimes,
    SuspensionDiagnostics,
};
use slurry_protocol::serve::{EarlyPoll, Resume, SolverSide, serve};
use slurry_protocol::wait::WaitPolicy;
use slurry_protocol::{LinkError, RunId};
use slurry_scene::config::{Config, YBoundary as CfgY};
use slurry_scene::plan::Plan;

use crate::threads::{join_pool, launch, prefetch_pays};
use fluid::{
    BandPrefetch, Component, FluidParams, FluidSolver, Kajishima2001Ibm, PrefetchHooks, YBoundary,
};

/// The checkpoint's dataset of the kept bands' centres and radii
/// ([`Kajishima2001Ibm::band_state`]), written with `fluid.ibm.band_refresh_cells > 0`.
const BAND_STATE: &str = "band_centres";

/// Builds the fluid solver of a config, started from the steady Couette
/// profile between the walls (zero velocity when periodic).
pub fn build(config: &Config, wall_velocity: [f64; 2]) -> Result<FluidSolver, String> {
    let params = fluid_params(config, wall_velocity);
    let mut solver = FluidSolver::new(&params).map_err(|e| e.to_string())?;
    solver.set_unguarded_time_step(slurry_kit::unguarded::steps_unguarded());
    if params.y_boundary == YBoundary::Walls {
        solver.set_linear_shear_profile();
    }
    Ok(solver)
}

/// The fluid solver's own checks of a scene, as its handshake would make them (the flow's
/// parameters and, with particles, the immersed boundary's), without allocating the
/// grid: what the fluid would refuse at start, `slurry check` and `slurry run` refuse
/// before it starts.
pub fn preflight(config: &Config, wall_velocity: [f64; 2], particles: usize) -> Result<(), String> {
    let params = fluid_params(config, wall_velocity);
    params.validate().map_err(|e| e.to_string())?;
    config
        .validate_fluid_grid(particles > 0)
        .map_err(|e| e.to_string())?;
    if particles > 0 {
        Kajishima2001Ibm::new(
            &params,
            particles,
            0.5 * config.particles.diameter,
            config.fluid.ibm.params(),
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The fluid solver's parameters of a config.
fn fluid_params(config: &Config, wall_velocity: [f64; 2]) -> FluidParams {
    let f = &config.fluid;
    FluidParams {
        size: config.domain.size,
        cells: config.domain.cells,
        y_boundary: match config.domain.y_boundary {
            CfgY::Walls => YBoundary::Walls,
            CfgY::Periodic => YBoundary::Periodic,
        },
        wall_velocity,
        density: f.density,
        viscosity: f.viscosity,
        body_force: f.body_force,
        viscous: f.viscous.scheme(),
        advection: !slurry_scene::analysis::advection(config).skipped,
    }
}

/// The fluid solver's side of the protocol.
pub struct FluidSide {
    solver: Option<FluidSolver>,
    /// The immersed boundary (None without particles).
    ibm: Option<Kajishima2001Ibm>,
    /// The next step's bands, computed ahead from the particles' positions as soon as they
    /// arrive ([`fluid::band_prefetch`]; with kept bands those the next step computes
    /// again; None without particles, where it does not pay, or with
    /// `SLURRY_BAND_PREFETCH=off`).
    prefetch: Option<BandPrefetch>,
    ids: Vec<u64>,
    fields: bool,
    out: Option<H5Writer>,
    /// Bands computed since the last progress line, and the steps they were computed in.
    bands_computed: (u64, u64),
    /// The time series of a solo run (`fluid run`); `None` in a coupled run, whose series
    /// the coupler records.
    series: Option<Series>,
    /// Strain rate below which a cell counts as immobile (section 4.4), 1/s.
    immobile_rate: f64,
    /// The apparent solid fraction is evaluated every this many steps (the coupler's
    /// time-series cadence).
    sample_every: u64,
    /// Scratch of the apparent solid fraction: a flag and a centre velocity per cell.
    apparent_scratch: fluid::ApparentScratch,
    /// A fault to inject (tests of the failure handling).
    fault: Fault,
    /// The program's log of settings and step statistics (None as a thread of `slurry`).
    log: Option<StepLog>,
    /// Fluid steps of the run (the last one always logs).
    macro_steps: u64,
}

/// Fault injection for the tests of the failure handling: `SLURRY_FAULT=fluid-nan@STEP`
/// plants a NaN in the flow just before fluid step STEP, as a blow-up would. Read at the
/// handshake of a coupled run; unset, nothing happens.
#[derive(Debug, Default, Clone, Copy)]
struct Fault {
    nan_at_step: Option<u64>,
}

impl Fault {
    fn from_env() -> Self {
        let nan_at_step = std::env::var("SLURRY_FAULT")
            .ok()
            .and_then(|v| v.strip_prefix("fluid-nan@").and_then(|s| s.parse().ok()));
        Self { nan_at_step }
    }

    /// A NaN in the v-velocity of the cell at the middle of the grid.
    fn plant_nan(&self, solver: &mut FluidSolver) {
        let [nx, ny, nz] = solver.grid().cells;
        let at = solver.grid().index(nx / 2, ny / 2, nz / 2);
        solver.velocity_mut().v[at] = f64::NAN;
        eprintln!(
            "fluid: SLURRY_FAULT: planted a NaN at cell ({}, {}, {})",
            nx / 2,
            ny / 2,
            nz / 2
        );
    }
}

#[derive(Default)]
struct Series {
    time: Vec<f64>,
    tau: Vec<f64>,
    eta_r: Vec<f64>,
    energy: Vec<f64>,
}

impl Default for FluidSide {
    fn default() -> Self {
        Self::new()
    }
}

impl FluidSide {
    /// A side not set up yet: the handshake (or [`run_alone`]) does that.
    pub fn new() -> Self {
        Self {
            solver: None,
            ibm: None,
            prefetch: None,
            ids: Vec::new(),
            fields: true,
            out: None,
            bands_computed: (0, 0),
            series: None,
            immobile_rate: 0.0,
            sample_every: 1,
            apparent_scratch: fluid::ApparentScratch::default(),
            fault: Fault::default(),
            log: None,
            macro_steps: 0,
        }
    }

    /// A side that logs its resolved settings and step statistics on stderr (the `fluid`
    /// program, whose stderr `slurry run` writes to `DIR/fluid.log`).
    pub fn logged() -> Self {
        Self {
            log: Some(StepLog::new("fluid")),
            ..Self::new()
        }
    }

    /// The resolved settings, SI units, at the handshake.
    fn log_settings(&self, config: &Config) {
        let (Some(log), Some(s)) = (&self.log, &self.solver) else {
            return;
        };
        log.line(&format!("{:?}", s.params()));
        match &self.ibm {
            Some(_) => log.line(&format!(
                "immersed boundary (Kajishima 2001): {} spheres of radius {:e} m, {:?}",
                self.ids.len(),
                0.5 * config.particles.diameter,
                config.fluid.ibm.params()
            )),
            None => log.line("no particles: no immersed boundary"),
        }
        log.line(&format!(
            "{} threads in the pool; band prefetch {}; fields written: {}",
            rayon::current_num_threads(),
            if self.prefetch.is_some() { "on" } else { "off" },
            self.fields
        ));
    }
    fn solver(&self) -> &FluidSolver {
        self.solver.as_ref().expect("hello comes first")
    }

    fn setup(
        &mut self,
        config: &Config,
        wall_velocity: [f64; 2],
        particles: usize,
        out: Option<H5Writer>,
    ) -> Result<(), String> {
        config
            .validate_fluid_grid(particles > 0)
            .map_err(|e| e.to_string())?;
        let solver = build(config, wall_velocity)?;
        self.immobile_rate = config.rheology.immobile_threshold * solver.params().mean_shear_rate();
        self.sample_every = config.output.timeseries_every.max(1);
        self.ibm = if particles > 0 {
            let radius = 0.5 * config.particles.diameter;
            Some(
                Kajishima2001Ibm::new(
                    solver.params(),
                    particles,
                    radius,
                    config.fluid.ibm.params(),
                )
                .map_err(|e| e.to_string())?,
            )
        } else {
            None
        };
        let asked = std::env::var("SLURRY_BAND_PREFETCH");
        let prefetch = self.ibm.is_some()
            && match asked.as_deref() {
                Ok("off") => false,
                Ok("on") => true,
                _ => prefetch_pays(config, particles),
            };
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let rayon_set = std::env::var_os("RAYON_NUM_THREADS").is_some();
        join_pool(if prefetch && !rayon_set {
            (cores - 1).max(1)
        } else {
            0
        });
        self.prefetch = match &self.ibm {
            Some(ibm) if prefetch => {
                eprintln!(
                    "fluid: computing each step's bands ahead, as the particles' positions \
                     arrive, on a thread of the lowest priority; {} threads in the fluid's pool",
                    rayon::current_num_threads()
                );
                Some(BandPrefetch::new(ibm.fraction()).map_err(|e| {
                    format!("starting the thread that computes the bands ahead: {e}")
                })?)
            }
            _ => None,
        };
        self.solver = Some(solver);
        self.ids = (0..particles as u64).collect();
        self.fields = config.output.fields;
        self.out = out;
        Ok(())
    }

    /// One fluid step of `dt`; returns the diagnostics for the protocol. `early` (a coupled
    /// run) is polled between the stages, and inside the longer ones
    /// ([`fluid::ForcingStage::between_stages`]), for the particles' next kinematics.
    fn step(
        &mut self,
        step: u64,
        dt: f64,
        time: f64,
        mut early: Option<&mut EarlyPoll<'_, ParticleKinematics>>,
    ) -> Result<(Diagnostics, StageTimes), String> {
        let solver = self.solver.as_mut().expect("hello comes first");
        solver.reset_timers();
        let started = std::time::Instant::now();
        let (ibm, prefetch) = (&mut self.ibm, self.prefetch.as_ref());
        // The step runs on a worker of the rayon pool: its parallel loops then start from a
        // worker (the others steal) instead of handing each loop over from this thread and
        // sleeping until it is done, a thread switch per loop (tens of loops per step, ~25 µs
        // each on the development VM: 40^3 step 3.9 -> 2.2 ms on one thread). The `fluid`
        // program makes its main thread a worker ([`crate::threads::use_main_thread_in_pool`]); elsewhere
        // (the roles as threads of one process) the step is handed to the pool, without the
        // early poll, which cannot leave this thread.
        let d = if rayon::current_thread_index().is_some() {
            match (ibm.as_mut(), prefetch) {
                (Some(ibm), Some(prefetch)) => {
                    let lead = ibm.band_lead();
                    let poll = || {
                        if let Some(early) = early.as_mut() {
                            early(&mut |_, next| launch(prefetch, lead, next));
                        }
                    };
                    ibm.step_hooked(solver, dt, &mut PrefetchHooks { prefetch, poll })
                }
                (Some(ibm), None) => ibm.step(solver, dt),
                (None, _) => solver.step(dt),
            }
        } else {
            rayon::scope(|_| match (ibm.as_mut(), prefetch) {
                (Some(ibm), Some(prefetch)) => {
                    let poll = || {};
                    ibm.step_hooked(solver, dt, &mut PrefetchHooks { prefetch, poll })
                }
                (Some(ibm), None) => ibm.step(solver, dt),
                (None, _) => solver.step(dt),
            })
        }
        .map_err(|e| e.to_string())?;
        let t = solver.timers();
        // The IBM's own work outside the solver's stages (the loads' momentum sums at the
        // end; alpha and those at the start are inside the forcing stage) counts as forcing.
        let ibm_extra = (started.elapsed().as_secs_f64() - t.total().as_secs_f64()).max(0.0);
        // In the order of `stage_names`.
        let stages = [
            t.advection.as_secs_f64(),
            t.viscous.as_secs_f64(),
            t.forcing.as_secs_f64() + ibm_extra,
            t.poisson.as_secs_f64(),
            t.correct.as_secs_f64(),
            t.diagnostics.as_secs_f64(),
        ];
        let tau = 0.5 * (d.wall_shear_stress[0] + d.wall_shear_stress[1]);
        let rate = solver.params().mean_shear_rate();
        if let Some(ibm) = &self.ibm {
            self.bands_computed.0 += ibm.fraction().bands_computed() as u64;
            self.bands_computed.1 += 1;
        }
        if let Some(log) = &mut self.log
            && log.step(started.elapsed(), step == self.macro_steps)
        {
            let per_step = log.take_mean_step_s();
            let bands = match std::mem::take(&mut self.bands_computed) {
                (_, 0) => String::new(),
                (n, steps) => format!(", {:.0} bands computed a step", n as f64 / steps as f64),
            };
            log.line(&format!(
                "step {step}/{}, t = {time:.5e} s: wall shear stress {tau:.5e} Pa, KE {:.4e} J, max divergence {:.3e} 1/s, CFL {:.3}; {:.2} ms per step{bands}",
                self.macro_steps,
                d.kinetic_energy,
                d.max_divergence,
                d.cfl,
                per_step * 1e3
            ));
        }
        if let Some(series) = &mut self.series {
            series.time.push(time);
            series.tau.push(tau);
            series.eta_r.push(if rate > 0.0 {
                tau / (rate * solver.params().viscosity)
            } else {
                f64::NAN
            });
            series.energy.push(d.kinetic_energy);
        }
        // The second route to the suspension stress: the particles' stresslets.
        let volume: f64 = solver.params().size.iter().product();
        let particle_stress_xy = self.ibm.as_ref().map_or(0.0, |ibm| {
            fluid::stresslet::particle_stress(ibm.loads(), volume)[0][1]
        });
        Ok((
            Diagnostics {
                wall_shear_stress: d.wall_shear_stress,
                kinetic_energy_fluid: d.kinetic_energy,
                max_divergence: d.max_divergence,
                cfl: d.cfl,
                ..Diagnostics::with_suspension(SuspensionDiagnostics {
                    particle_stress_xy,
                    // Only on sampled steps: the rest are not recorded.
                    apparent_solid_fraction: if step.is_multiple_of(self.sample_every) {
                        let spheres = self.ibm.as_ref().map_or(&[][..], |ibm| ibm.spheres());
                        solver.apparent_solid_fraction(
                            self.immobile_rate,
                            spheres,
                            &mut self.apparent_scratch,
                        )
                    } else {
                        f64::NAN
                    },
                    ..SuspensionDiagnostics::default()
                })
            },
            stages,
        ))
    }
}

impl SolverSide for FluidSide {
    type In = ParticleKinematics;
    type Out = ParticleLoad;

    fn hello(&mut self, scene: &Scene, resume: Option<&Resume>) -> Result<(), String> {
        // The scene to run: the config as given, scaled if it asks for dynamic similarity.
        let config = Config::load(Path::new(scene.config_path.as_str()), &[])
            .map_err(|e| e.to_string())?
            .simulated();
        // In a coupled run the fields go to fields.h5, linked from the
        // coupler's run.h5 (the README's Outputs).
        let out = if config.output.fields {
            let path = Path::new(scene.out_dir.as_str()).join("fields.h5");
            Some(H5Writer::create_or_resume(
                &path,
                resume.map(|r| r.step),
                "fluid",
            )?)
        } else {
            None
        };
        self.setup(
            &config,
            scene.wall_velocity,
            scene.particle_count as usize,
            out,
        )?;
        let s = self.solver().params();
        if s.size != scene.domain || s.cells.map(|c| c as u64) != scene.cells {
            return Err("the scene's domain differs from the config's".into());
        }
        self.macro_steps = scene.macro_steps;
        self.log_settings(&config);
        if let Some(r) = resume {
            let state = StateReader::open(&r.dir, "fluid", r.step)?;
            self.solver
                .as_mut()
                .expect("set up above")
                .restore_state(&state)?;
            if let Some(ibm) = self.ibm.as_mut() {
                // The load of the checkpoint's step, published again (docs/protocol.md: a
                // resumed solver publishes the data of step K).
                if let Some((force, torque)) = read_loads(&state, ibm.loads().len())? {
                    for ((l, f), t) in ibm.loads_mut().iter_mut().zip(force).zip(torque) {
                        (l.force, l.torque) = (f, t);
                    }
                }
                // The kept bands: those of the positions they were computed for.
                if state.has(BAND_STATE) {
                    let bands = state.rows::<4>(BAND_STATE, Some(ibm.loads().len()))?;
                    ibm.restore_band_state(&bands)
                        .map_err(|e| format!("resuming the kept bands: {e}"))?;
                }
            }
        }
        self.fault = Fault::from_env();
        Ok(())
    }

    fn checkpoint(&mut self, dir: &Path, step: u64, _time: f64) -> Result<(), String> {
        let w = StateWriter::create(dir, "fluid", step)?;
        self.solver().save_state(&w)?;
        if let Some(ibm) = &self.ibm {
            let force: Vec<[f64; 3]> = ibm.loads().iter().map(|l| l.force).collect();
            let torque: Vec<[f64; 3]> = ibm.loads().iter().map(|l| l.torque).collect();
            write_loads(&w, &force, &torque)?;
            if ibm.params().band_refresh_cells > 0.0 {
                w.rows(BAND_STATE, &ibm.band_state())?;
            }
        }
        w.commit()?;
        Ok(())
    }

    fn stage_names(&self) -> &'static [&'static str] {
        &[
            "advection",
            "viscous",
            "forcing",
            "poisson",
            "correct",
            "diagnostics",
        ]
    }

    fn output_count(&self) -> usize {
        self.ids.len()
    }

    /// The hydrodynamic force (N) and torque (N m) on particle `i` over the last step
    /// (zero before the first).
    fn output(&self, i: usize) -> ParticleLoad {
        let l = self
            .ibm
            .as_ref()
            .map(|ibm| ibm.loads()[i])
            .unwrap_or_default();
        ParticleLoad {
            id: self.ids[i],
            force: l.force,
            torque: l.torque,
        }
    }

    fn advance(
        &mut self,
        command: &Command,
        input: &[ParticleKinematics],
    ) -> Result<(Diagnostics, StageTimes), String> {
        self.advance_early(command, input, &mut |_| {})
    }

    fn wants_early_input(&self) -> bool {
        self.prefetch.is_some()
    }

    fn early_input(&mut self, _header: &MessageHeader, input: &[ParticleKinematics]) {
        if let (Some(prefetch), Some(ibm)) = (&self.prefetch, &self.ibm) {
            launch(prefetch, ibm.band_lead(), input);
        }
    }

    fn advance_early(
        &mut self,
        command: &Command,
        input: &[ParticleKinematics],
        early: &mut EarlyPoll<'_, ParticleKinematics>,
    ) -> Result<(Diagnostics, StageTimes), String> {
        if input.len() != self.ids.len() {
            return Err(format!(
                "received {} particles, the scene has {}",
                input.len(),
                self.ids.len()
            ));
        }
        // Non-finite kinematics would poison the flow: name the particle instead.
        if let Some(i) = input.iter().position(|k| !k.is_finite()) {
            let k = &input[i];
            return Err(format!(
                "step {}: the particle solver sent non-finite kinematics for particle {} (index {i}): \
                 position {:?} m, velocity {:?} m/s, angular velocity {:?} rad/s",
                command.step, k.id, k.position, k.velocity, k.angular_velocity
            ));
        }
        for (id, k) in self.ids.iter_mut().zip(input) {
            *id = k.id;
        }
        if self.fault.nan_at_step == Some(command.step) {
            self.fault
                .plant_nan(self.solver.as_mut().expect("hello comes first"));
        }
        if let Some(ibm) = self.ibm.as_mut() {
            for (s, k) in ibm.spheres_mut().iter_mut().zip(input) {
                s.position = k.position;
                s.velocity = k.velocity;
                s.angular_velocity = k.angular_velocity;
                s.radius = k.radius;
            }
        }
        self.step(command.step, command.dt, command.time, Some(early))
    }

    fn snapshot(&mut self, step: u64, time: f64) -> Result<(), String> {
        let (Some(out), true) = (self.out.as_ref(), self.fields) else {
            return Ok(());
        };
        let s = self.solver.as_ref().expect("hello comes first");
        let g = s.grid();
        let fields = [
            (Component::U, "u", s.u()),
            (Component::V, "v", s.v()),
            (Component::W, "w", s.w()),
            (Component::P, "p", s.p()),
        ]
        .map(|(c, name, data)| Field {
            name,
            data,
            shape: g.cells,
            origin: g.origin(c),
            spacing: g.spacing,
        });
        out.write_fields(step, time, &fields)
            .map_err(|e| e.to_string())?;
        // One vector per cell centre beside the staggered components, for viewers.
        out.write_field_vectors(
            step,
            "velocity",
            &s.cell_centre_velocities(),
            g.cells,
            g.origin(Component::P),
            g.spacing,
        )
        .map_err(|e| e.to_string())
    }

    fn finish(&mut self, _step: u64, _time: f64) -> Result<(), String> {
        if let Some(p) = &self.prefetch {
            let [missed, here, taken, again] = p.stats();
            eprintln!(
                "fluid: bands computed ahead: {taken} taken from the prefetch thread, {here} \
                 claimed by the fluid's thread, {again} computed here instead (the prefetch \
                 thread held them, or a newer launch replaced them); {missed} steps without a launch for their positions"
            );
        }
        match self.out.take() {
            Some(out) => out.close().map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
}

/// `fluid --replay TRACE`: this solver alone against a recorded run ([`slurry_protocol::replay`]).
pub fn replay(
    trace: &slurry_protocol::trace::Trace,
    out: &Path,
) -> Result<slurry_protocol::replay::Outcome, String> {
    slurry_protocol::replay::replay(
        trace,
        slurry_protocol::trace::Side::Fluid,
        &mut FluidSide::new(),
        out,
    )
}

/// Joins run `run` and serves it until Stop (the body of `fluid --connect`).
pub fn connect_and_serve<S: Service>(
    run: &RunId,
    policy: WaitPolicy,
    timeout: Duration,
) -> Result<(), LinkError> {
    let mut link = FluidLink::<S>::connect(run, Role::Fluid, policy, timeout)?;
    serve(&mut link, &mut FluidSide::new())
}

/// [`connect_and_serve`] with the settings and step statistics logged on stderr (the
/// `fluid` program).
pub fn connect_and_serve_logged<S: Service>(
    run: &RunId,
    policy: WaitPolicy,
    timeout: Duration,
) -> Result<(), LinkError> {
    let mut link = FluidLink::<S>::connect(run, Role::Fluid, policy, timeout)?;
    serve(&mut link, &mut FluidSide::logged())
}

/// `fluid run CONFIG --out DIR`: the fluid alone (particles absent) for the
/// duration and snapshot cadence of the config; writes `DIR/run.h5`.
pub fn run_alone(config: &Config, _config_path: &Path, out: &Path) -> Result<String, String> {
    let plan = Plan::new(config).map_err(|e| e.to_string())?;
    let h5 = create_solo_run(out, &config.to_toml(), "fluid").map_err(|e| e.to_string())?;
    let mut side = FluidSide::new();
    side.series = Some(Series::default());
    side.setup(config, plan.wall_velocity, 0, Some(h5))?;
    let started = std::time::Instant::now();
    for step in 1..=plan.macro_steps {
        let time = plan.time_at(step);
        side.step(step, plan.fluid_dt(step), time, None)?;
        if plan.is_snapshot(step) {
            side.snapshot(step, time)?;
        }
    }
    let s = side.series.take().ok_or("no time series")?;
    let h5 = side.out.take().ok_or("no output file")?;
    finish_solo_run(
        h5,
        out,
        &s.time,
        &[
            ("wall_shear_stress", &s.tau),
            ("relative_viscosity", &s.eta_r),
            ("kinetic_energy_fluid", &s.energy),
        ],
    )
    .map_err(|e| e.to_string())?;
    let last = s.eta_r.last().copied().unwrap_or(f64::NAN);
    Ok(format!(
        "fluid: {} steps of {:e} s in {:.1} s; final wall shear stress {:.6e} Pa, relative viscosity {last:.6}",
        plan.macro_steps,
        plan.dt_fluid,
        started.elapsed().as_secs_f64(),
        s.tau.last().copied().unwrap_or(f64::NAN)
    ))
}
