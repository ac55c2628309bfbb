//! The particle solver as one role of a coupled run (`dem --connect RUN_ID`)
//! and alone (`dem run CONFIG --out DIR`), both on the same code path
//! ([`DemSide`] driven by the coupler or by [`run_alone`]).

use std::path::Path;
use std::time::Duration;

use iceoryx2::prelude::Service;
use slurry_kit::checkpoint::{StateReader, StateWriter};
use slurry_kit::output::{H5Writer, ParticleSnapshot, create_solo_run, finish_solo_run};
use slurry_kit::steplog::StepLog;
use slurry_protocol::link::{DemLink, Role};
use slurry_protocol::messages::{
    COORDINATION_BINS, Command, CommandKind, Diagnostics, ParticleKinematics, ParticleLoad, Scene,
    StageTimes, SuspensionDiagnostics, Text,
};
use slurry_protocol::serve::{Resume, SolverSide, serve};
use slurry_protocol::wait::WaitPolicy;
use slurry_protocol::{LinkError, RunId};
use slurry_scene::config::{
    Arrangement as ArrangementKind, Config, DragClosure, Motion, Scheme, YBoundary,
};
use slurry_scene::plan::Plan;

use dem::arrangement::{AggregateShape, Amount, Region, aggregates, lattice, random};
use dem::params::{DemParams, StokesDrag};
use dem::{DemError, DemSolver, Particles};

/// Why [`build`] failed: placing the particles, or the solver refusing the scene (its
/// [`DemError`] says which check: reach, time step, parameter).
#[derive(Debug, Clone, PartialEq)]
pub enum BuildError {
    /// The initial arrangement could not be made.
    Placement(DemError),
    /// The solver refused the parameters or the particles.
    Solver(DemError),
}

impl std::fmt::Display for BuildError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Placement(e) => write!(f, "placing the particles: {e}"),
            Self::Solver(e) => write!(f, "{e}"),
        }
    }
}

impl From<BuildError> for String {
    fn from(e: BuildError) -> Self {
        e.to_string()
    }
}

/// Builds the particle solver of a config: parameters (Table 1 defaults from
/// the config) and the initial arrangement. `alone` is true for `dem run`,
/// the only case where `particles.drag_closure` applies.
pub fn build(
    config: &Config,
    wall_velocity: [f64; 2],
    dt: f64,
    alone: bool,
) -> Result<DemSolver, BuildError> {
    let c = &config.contact;
    let y_walls = config.domain.y_boundary == YBoundary::Walls;
    let params = DemParams {
        domain: config.domain.size,
        y_walls,
        wall_velocity,
        dt,
        contact: c.params(),
        dlvo: (!slurry_scene::analysis::dlvo(config, alone).skipped).then(|| config.dlvo_params()),
        coordination_gap: c.coordination_gap,
        // The activation gaps in cells of the scene's fluid grid (for `dem run` alone, the
        // grid the config names).
        lubrication: config.lubrication.params(
            config.fluid.viscosity,
            config.domain.size[0] / config.domain.cells[0] as f64,
        ),
        stokes_drag: (alone && config.particles.drag_closure == DragClosure::Stokes).then_some(
            StokesDrag {
                viscosity: config.fluid.viscosity,
                shear_rate: config.shear.rate,
            },
        ),
        rotation: !slurry_scene::analysis::torque(config, !alone).skipped,
        contact_search: !slurry_scene::analysis::contact_search(config).skipped,
        unguarded_time_step: slurry_kit::unguarded::steps_unguarded(),
        dlvo_every: config.dlvo.evaluate_every,
        ..DemParams::default()
    };
    let p = &config.particles;
    let radius = p.diameter / 2.0;
    let mut region = Region::new(config.domain.size, y_walls);
    if p.arrangement == ArrangementKind::Random {
        region.clearance = slurry_scene::plan::placement_clearance(config);
    }
    let amount = Amount::Count(config.particle_count());
    let particles = match p.arrangement {
        ArrangementKind::Random => random(&region, radius, p.density, amount, p.seed),
        ArrangementKind::Lattice => lattice(&region, radius, p.density, amount),
        ArrangementKind::List => {
            let mut ps = Particles::with_capacity(p.positions.len());
            for (i, x) in p.positions.iter().enumerate() {
                let v = p.velocities.get(i).copied().unwrap_or([0.0; 3]);
                let w = p.angular_velocities.get(i).copied().unwrap_or([0.0; 3]);
                ps.push_moving(radius, p.density, *x, v, w);
            }
            Ok(ps)
        }
        ArrangementKind::Block | ArrangementKind::Chain => {
            let shape = if p.arrangement == ArrangementKind::Block {
                AggregateShape::Block
            } else {
                AggregateShape::Chain
            };
            aggregates(
                &region,
                radius,
                p.density,
                amount,
                shape,
                p.aggregate_size,
                p.seed,
            )
        }
    }
    .map_err(BuildError::Placement)?;
    DemSolver::new(params, particles).map_err(BuildError::Solver)
}

/// The solver's histogram (index = coordination number) folded into the protocol's
/// fixed bins, the last one collecting everything at or above it.
fn histogram_bins(h: &[usize]) -> [u32; COORDINATION_BINS] {
    let mut b = [0u32; COORDINATION_BINS];
    for (k, &c) in h.iter().enumerate() {
        b[k.min(COORDINATION_BINS - 1)] += c as u32;
    }
    b
}

/// The particle solver's side of the protocol.
pub struct DemSide {
    solver: Option<DemSolver>,
    fixed: bool,
    /// `particles.motion = "prescribed"`: the particles drift at their initial velocities.
    prescribed: bool,
    force: Vec<[f64; 3]>,
    torque: Vec<[f64; 3]>,
    out: Option<H5Writer>,
    /// The time series of a solo run (`dem run`); `None` in a coupled run, whose series
    /// the coupler records.
    series: Option<Series>,
    /// The program's log of settings and step statistics (None as a thread of `slurry`,
    /// whose terminal it would clutter).
    log: Option<StepLog>,
    /// Fluid steps of the run (the last one always logs).
    macro_steps: u64,
}

/// The particle time series written by a solo run.
#[derive(Default)]
struct Series {
    time: Vec<f64>,
    kinetic_energy: Vec<f64>,
    coordination: Vec<f64>,
}

impl DemSide {
    /// A side not set up yet: the handshake (or [`run_alone`]) does that.
    pub fn new() -> Self {
        Self {
            solver: None,
            fixed: false,
            prescribed: false,
            force: Vec::new(),
            torque: Vec::new(),
            out: None,
            series: None,
            log: None,
            macro_steps: 0,
        }
    }

    /// A side that logs its resolved settings and step statistics on stderr (the `dem`
    /// program, whose stderr `slurry run` writes to `DIR/dem.log`).
    pub fn logged() -> Self {
        Self {
            log: Some(StepLog::new("dem")),
            ..Self::new()
        }
    }

    /// The resolved settings, SI units, at the handshake.
    fn log_settings(&self, config: &Config) {
        let (Some(log), Some(s)) = (&self.log, &self.solver) else {
            return;
        };
        let p = s.params();
        let parts = s.particles();
        log.line(&format!(
            "{} particles, radius {:e} m, density {:e} kg/m^3; dt = {:e} s; box {:?} m, walls in y: {}, wall velocities {:?} m/s",
            parts.len(),
            parts.radius.first().copied().unwrap_or(f64::NAN),
            parts.density.first().copied().unwrap_or(f64::NAN),
            p.dt,
            p.domain,
            p.y_walls,
            p.wall_velocity
        ));
        log.line(&format!("contact {:?}", p.contact));
        match &p.dlvo {
            Some(d) => log.line(&format!("DLVO on: {d:?}")),
            None => log.line(&format!(
                "DLVO off: {}",
                if config.dlvo.enabled {
                    slurry_scene::analysis::dlvo(config, false).reason
                } else {
                    "dlvo.enabled = false".into()
                }
            )),
        }
        log.line(&format!(
            "rotation {}, contact search {}, neighbour skin {:e} m, coordination gap {:e} m, motion {:?}, coupling scheme {:?}, {} thread(s)",
            if p.rotation { "on" } else { "off" },
            if p.contact_search { "on" } else { "off" },
            p.neighbour_skin,
            p.coordination_gap,
            config.particles.motion,
            config.coupling.scheme,
            s.threads()
        ));
        let r = s.stability();
        log.line(&format!(
            "stability: largest accepted dt {:.4e} s ({:.0} % in use), limited by {}",
            r.recommended_max_dt,
            100.0 * p.dt / r.recommended_max_dt,
            r.limiting
        ));
    }

    fn solver(&self) -> &DemSolver {
        self.solver.as_ref().expect("hello comes first")
    }

    fn diagnostics(&self) -> Diagnostics {
        let d = self.solver().diagnostics();
        Diagnostics {
            kinetic_energy_particles: d.kinetic_energy_translational + d.kinetic_energy_rotational,
            ..Diagnostics::with_suspension(SuspensionDiagnostics {
                contact_count: d.contact_count as u64,
                mean_coordination_number: d.mean_coordination_number,
                max_overlap: d.max_overlap,
                coordination_histogram: histogram_bins(&d.coordination_histogram),
                ..SuspensionDiagnostics::default()
            })
        }
    }

    fn setup(
        &mut self,
        config: &Config,
        wall_velocity: [f64; 2],
        dt: f64,
        alone: bool,
        out: H5Writer,
    ) -> Result<(), String> {
        let mut solver = build(config, wall_velocity, dt, alone)?;
        solver
            .set_threads(threads_from_env()?)
            .map_err(|e| e.to_string())?;
        let n = solver.particles().len();
        self.fixed = config.particles.motion == Motion::Fixed;
        self.prescribed = config.particles.motion == Motion::Prescribed;
        self.force = vec![[0.0; 3]; n];
        self.torque = vec![[0.0; 3]; n];
        // A solo run (`dem run`) has no fluid, so no lagged load.
        let (mu, cpl) = (config.fluid.viscosity, &config.coupling);
        match cpl.scheme {
            _ if alone => {}
            Scheme::Parallel => solver.enable_lag_correction(cpl.lag_drag_factor, mu),
            Scheme::Serial if cpl.drag_response > 0.0 => {
                solver.enable_drag_response(cpl.drag_response, mu)
            }
            Scheme::Serial => {}
        }
        self.solver = Some(solver);
        self.out = Some(out);
        Ok(())
    }
}

/// The environment variable that sets the particle solver's threads (`DemSolver::set_threads`;
/// docs/performance.md): a count, 1 when unset. The results are the same bits on any.
pub const THREADS_ENV: &str = "SLURRY_DEM_THREADS";

/// The thread count [`THREADS_ENV`] asks for; an error names the variable and what it
/// allows.
fn threads_from_env() -> Result<usize, String> {
    match std::env::var(THREADS_ENV) {
        Err(_) => Ok(1),
        Ok(v) => match v.trim().parse::<usize>() {
            Ok(n) if (1..=1024).contains(&n) => Ok(n),
            _ => Err(format!(
                "{THREADS_ENV} = {v:?}: expected a thread count from 1 to 1024"
            )),
        },
    }
}

impl Default for DemSide {
    fn default() -> Self {
        Self::new()
    }
}

impl SolverSide for DemSide {
    type In = ParticleLoad;
    type Out = ParticleKinematics;

    fn hello(&mut self, scene: &Scene, resume: Option<&Resume>) -> Result<(), String> {
        // The scene to run: the config as given, scaled if it asks for dynamic similarity.
        let config = Config::load(Path::new(scene.config_path.as_str()), &[])
            .map_err(|e| e.to_string())?
            .simulated();
        // In a coupled run the particles go to particles.h5, linked from the
        // coupler's run.h5 (the README's Outputs).
        let path = Path::new(scene.out_dir.as_str()).join("particles.h5");
        let out = H5Writer::create_or_resume(&path, resume.map(|r| r.step), "dem")?;
        self.setup(&config, scene.wall_velocity, scene.dt_particle, false, out)?;
        if let Some(r) = resume {
            let state = StateReader::open(&r.dir, "dem", r.step)?;
            let solver = self.solver.as_mut().expect("set up above");
            solver.restore_state(&state)?;
            self.force.copy_from_slice(solver.external_force());
            self.torque.copy_from_slice(solver.external_torque());
        }
        self.macro_steps = scene.macro_steps;
        self.log_settings(&config);
        let n = self.solver().particles().len() as u64;
        if n != scene.particle_count {
            return Err(format!(
                "the scene has {} particles but the arrangement placed {n}",
                scene.particle_count
            ));
        }
        Ok(())
    }

    fn checkpoint(&mut self, dir: &Path, step: u64, _time: f64) -> Result<(), String> {
        let w = StateWriter::create(dir, "dem", step)?;
        self.solver().save_state(&w)?;
        w.commit()?;
        Ok(())
    }

    fn stage_names(&self) -> &'static [&'static str] {
        &[
            "neighbour_search",
            "contacts",
            "dlvo",
            "drag",
            "integration",
            "lubrication",
        ]
    }

    fn output_count(&self) -> usize {
        self.solver.as_ref().map_or(0, |s| s.particles().len())
    }

    fn output(&self, i: usize) -> ParticleKinematics {
        let p = self.solver().particles();
        ParticleKinematics {
            id: p.id[i],
            position: p.position[i],
            velocity: p.velocity[i],
            angular_velocity: p.angular_velocity[i],
            radius: p.radius[i],
            density: p.density[i],
        }
    }

    fn advance(
        &mut self,
        command: &Command,
        input: &[ParticleLoad],
    ) -> Result<(Diagnostics, StageTimes), String> {
        let solver = self.solver.as_mut().expect("hello comes first");
        let ids = &solver.particles().id;
        if input.len() != ids.len() {
            return Err(format!(
                "received {} loads for {} particles",
                input.len(),
                ids.len()
            ));
        }
        for (i, load) in input.iter().enumerate() {
            if load.id != ids[i] {
                return Err(format!(
                    "load {i} is for particle {}, expected {}",
                    load.id, ids[i]
                ));
            }
            if !load.force.iter().chain(&load.torque).all(|x| x.is_finite()) {
                return Err(format!(
                    "step {}: the fluid solver sent a non-finite hydrodynamic load for particle {}: \
                     force {:?} N, torque {:?} N m",
                    command.step, load.id, load.force, load.torque
                ));
            }
            self.force[i] = load.force;
            self.torque[i] = load.torque;
        }
        // The load as it came (serial) or with the lag correction's references moved on
        // (parallel, where setup switched the correction on).
        solver.set_lagged_load(&self.force, &self.torque);
        solver.reset_timers();
        let impulse_before = solver.wall_impulse();
        if self.prescribed {
            solver.drift_with(command.substeps as usize, command.dt);
        } else if !self.fixed {
            // The command's step: the run's dt_particle, or a shorter one for the last
            // fluid step, which ends on the configured duration.
            solver
                .advance_with(command.substeps as usize, command.dt)
                .map_err(|e| format!("step {}: {e}", command.step))?;
            if let Some(bad) = solver.first_non_finite() {
                return Err(format!(
                    "step {} (t = {:e} s): particle state became non-finite (diverged): {bad}",
                    command.step, command.time
                ));
            }
        }
        let t = solver.timers();
        // In the order of `stage_names`.
        let stages = [
            t.neighbour.as_secs_f64(),
            t.contacts.as_secs_f64(),
            t.dlvo.as_secs_f64(),
            t.drag.as_secs_f64(),
            t.integration.as_secs_f64(),
            t.lubrication.as_secs_f64(),
        ];
        let virial = solver.take_mean_pair_virial_xy();
        let domain = solver.params().domain;
        let y_walls = solver.params().y_walls;
        let impulse_after = solver.wall_impulse();
        let volume: f64 = domain.iter().product();
        let mut d = self.diagnostics();
        d.suspension.interparticle_stress_xy = -virial / volume;
        if y_walls && !self.fixed && !self.prescribed {
            d.wall_shear_stress = wall_shear_stress(
                impulse_before,
                impulse_after,
                command.substeps as f64 * command.dt,
                domain[0] * domain[2],
            );
        }
        // A blow-up that stays finite: spheres passing through each other.
        let r_min = self
            .solver()
            .particles()
            .radius
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        if d.suspension.max_overlap > 0.5 * r_min {
            return Err(format!(
                "step {} (t = {:e} s): an overlap of {:e} m, more than half the smallest radius \
                 ({r_min:e} m): the contact spring no longer holds the particles apart \
                 (lower time.dt_particle or raise contact.normal_stiffness)",
                command.step, command.time, d.suspension.max_overlap
            ));
        }
        if let Some(log) = &mut self.log {
            let compute = Duration::from_secs_f64(stages.iter().sum());
            if log.step(compute, command.step == self.macro_steps) {
                let per_step = log.take_mean_step_s();
                log.line(&format!(
                    "step {}/{}, t = {:.5e} s: {} contacts, Z = {:.3}, max overlap {:.3e} m, KE {:.4e} J; {:.1} µs per fluid step ({} sub-steps)",
                    command.step,
                    self.macro_steps,
                    command.time,
                    d.suspension.contact_count,
                    d.suspension.mean_coordination_number,
                    d.suspension.max_overlap,
                    d.kinetic_energy_particles,
                    per_step * 1e6,
                    command.substeps
                ));
            }
        }
        if let Some(series) = &mut self.series {
            series.time.push(command.time);
            series.kinetic_energy.push(d.kinetic_energy_particles);
            series
                .coordination
                .push(d.suspension.mean_coordination_number);
        }
        Ok((d, stages))
    }

    fn snapshot(&mut self, step: u64, time: f64) -> Result<(), String> {
        let p = self.solver().particles();
        let snap = ParticleSnapshot {
            id: &p.id,
            radius: &p.radius,
            position: &p.position,
            velocity: &p.velocity,
            angular_velocity: &p.angular_velocity,
            force_hydro: &self.force,
            torque_hydro: &self.torque,
        };
        self.out
            .as_ref()
            .ok_or("no output file")?
            .write_particles(step, time, &snap)
            .map_err(|e| e.to_string())
    }

    fn finish(&mut self, _step: u64, _time: f64) -> Result<(), String> {
        match self.out.take() {
            Some(out) => out.close().map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }
}

/// `dem --replay TRACE`: this solver alone against a recorded run ([`slurry_protocol::replay`]).
pub fn replay(
    trace: &slurry_protocol::trace::Trace,
    out: &Path,
) -> Result<slurry_protocol::replay::Outcome, String> {
    slurry_protocol::replay::replay(
        trace,
        slurry_protocol::trace::Side::Dem,
        &mut DemSide::new(),
        out,
    )
}

/// Joins run `run` and serves it until Stop (the body of `dem --connect`).
pub fn connect_and_serve<S: Service>(
    run: &RunId,
    policy: WaitPolicy,
    timeout: Duration,
) -> Result<(), LinkError> {
    let mut link = DemLink::<S>::connect(run, Role::Dem, policy, timeout)?;
    serve(&mut link, &mut DemSide::new())
}

/// The shear stress the particles' contact and DLVO forces exert on the walls over a
/// step of length `span` (s), Pa, from the walls' impulses before and after it (N s) and
/// the wall area (m²), in the fluid's convention (`Diagnostics::wall_shear_stress`): at
/// y = 0 the x-force on the wall, at y = Ly minus it, per area, so that the coupler adds
/// the two roles' values.
fn wall_shear_stress(
    before: [[f64; 3]; 2],
    after: [[f64; 3]; 2],
    span: f64,
    area: f64,
) -> [f64; 2] {
    if span <= 0.0 {
        return [0.0; 2];
    }
    let mean_x = |w: usize| (after[w][0] - before[w][0]) / span;
    [mean_x(0) / area, -mean_x(1) / area]
}

/// [`connect_and_serve`] with the settings and step statistics logged on stderr (the
/// `dem` program).
pub fn connect_and_serve_logged<S: Service>(
    run: &RunId,
    policy: WaitPolicy,
    timeout: Duration,
) -> Result<(), LinkError> {
    let mut link = DemLink::<S>::connect(run, Role::Dem, policy, timeout)?;
    serve(&mut link, &mut DemSide::logged())
}

/// `dem run CONFIG --out DIR`: the particles alone, with no hydrodynamic
/// force or the Stokes-drag approximation (`particles.drag_closure`), for the
/// duration and snapshot cadence of the config; writes `DIR/run.h5`.
pub fn run_alone(config: &Config, config_path: &Path, out: &Path) -> Result<String, String> {
    let plan = Plan::new(config).map_err(|e| e.to_string())?;
    let h5 = create_solo_run(out, &config.to_toml(), "dem").map_err(|e| e.to_string())?;
    let mut side = DemSide::new();
    side.series = Some(Series::default());
    side.setup(config, plan.wall_velocity, plan.dt_particle, true, h5)?;
    let scene = plan.scene(
        config,
        0,
        &config_path.display().to_string(),
        &out.display().to_string(),
    );
    let zero: Vec<ParticleLoad> = (0..side.output_count())
        .map(|i| ParticleLoad {
            id: side.solver().particles().id[i],
            ..ParticleLoad::default()
        })
        .collect();
    let started = std::time::Instant::now();
    for step in 1..=plan.macro_steps {
        let (dt, substeps) = plan.particle_dt(step);
        let command = Command {
            kind: CommandKind::Advance as u32,
            step,
            time: plan.time_at(step),
            dt,
            substeps,
            input_step: step,
            scene,
            path: Text::default(),
            snapshot: 0,
        };
        side.advance(&command, &zero)?;
        if plan.is_snapshot(step) {
            side.snapshot(step, command.time)?;
        }
    }
    let s = side.series.take().ok_or("no time series")?;
    let h5 = side.out.take().ok_or("no output file")?;
    finish_solo_run(
        h5,
        out,
        &s.time,
        &[
            ("kinetic_energy_particles", &s.kinetic_energy),
            ("mean_coordination_number", &s.coordination),
        ],
    )
    .map_err(|e| e.to_string())?;
    let d = side.diagnostics();
    Ok(format!(
        "dem: {} particles, {} steps of at most {:e} s ({:e} s) in {:.1} s; final kinetic energy {:.4e} J, mean coordination {:.3}, max overlap {:.3e} m",
        side.output_count(),
        plan.particle_steps_through(plan.macro_steps),
        plan.dt_particle,
        plan.duration,
        started.elapsed().as_secs_f64(),
        d.kinetic_energy_particles,
        d.suspension.mean_coordination_number,
        d.suspension.max_overlap
    ))
}

#[cfg(test)]
mod tests {
    /// A particle that drags the bottom wall along +x and the top wall along −x (as the
    /// fluid of a Couette cell does) gives a positive stress at both, as the fluid's.
    #[test]
    fn wall_stress_follows_the_fluid_convention() {
        let before = [[0.0, 5.0, 0.0], [0.0; 3]];
        let after = [[4e-10, 5.0, 0.0], [-6e-10, 0.0, 0.0]];
        let s = super::wall_shear_stress(before, after, 2e-10, 1e-12);
        assert!(
            (s[0] / 2e12 - 1.0).abs() < 1e-12 && (s[1] / 3e12 - 1.0).abs() < 1e-12,
            "{s:?}"
        );
        assert_eq!(super::wall_shear_stress(before, after, 0.0, 1.0), [0.0; 2]);
    }
}
