//! The coupler's time loop: handshake, the sub-cycled serial or parallel scheme, stop.
//!
//! Per macro step k, serial scheme:
//! 1. fluid: advance one fluid step dt_f with the particles' kinematics of
//!    step k-1; publish the hydrodynamic load of step k;
//! 2. dem: advance n = dt_f / dt_p sub-steps with that load (corrected at each sub-step by
//!    the drag's response to the velocity change, `coupling.drag_response`); publish the
//!    kinematics of step k.
//!
//! Parallel scheme (`coupling.scheme = "parallel"`): both Advance commands at once, the
//! fluid with the kinematics of step k-1 as above, the particles with the load of step k-1
//! (lagged one fluid step), which the particle solver corrects by a linear drag toward the
//! velocities it was computed from (`dem::integrator::LagCorrection`; uncorrected the lag is
//! unstable). The two solvers then compute at the same time, on both cores.
//!
//! The coupler owns the clock; the data go straight between the solvers. The Advances of
//! up to [`slurry_protocol::link::AHEAD`] steps are sent before the answers of the step in hand
//! are in (not past a checkpoint, the end or a termination request; one step while a
//! trace is recorded): each solver starts its next step the moment its partner's data
//! arrive, not after a round trip through the coupler, and the coupler waits for the
//! answers blocked, off the solvers' cores, woken only when a solver runs short of
//! commands ([`slurry_protocol::link::LOW_WATER`]), and takes the answers queued meanwhile in turn.
//!
//! Every `checkpoint_every` steps, and when a termination request arrives, both solvers
//! write their state and the coupler its record ([`Checkpoints`]); a resumed run starts
//! the loop after the checkpoint's step with the record restored.

use std::path::PathBuf;
use std::time::Duration;

use iceoryx2::prelude::Service;

use slurry_protocol::error::LinkError;
use slurry_protocol::link::{CouplerLink, Role, Tapped};
use slurry_protocol::messages::*;
use slurry_scene::plan::Plan;

/// What the coupler records per sampled macro step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Record {
    /// Simulated time, s.
    pub time: Vec<f64>,
    /// Mean of both walls' shear stress, Pa: the fluid's and the particles' contacts'.
    pub wall_shear_stress: Vec<f64>,
    /// The particles' part of it (contact and DLVO forces on the walls), Pa.
    pub wall_contact_stress: Vec<f64>,
    /// Instantaneous relative viscosity τ_w / (γ̇ μ) (NaN without shear).
    pub relative_viscosity: Vec<f64>,
    /// Fluid kinetic energy, J.
    pub kinetic_energy_fluid: Vec<f64>,
    /// Particle kinetic energy, J.
    pub kinetic_energy_particles: Vec<f64>,
    /// Mean coordination number.
    pub mean_coordination_number: Vec<f64>,
    /// Largest divergence after projection, 1/s.
    pub max_divergence: Vec<f64>,
    /// Particle contribution to the shear stress from the stresslets, Pa.
    pub particle_stress_xy: Vec<f64>,
    /// Interparticle (contact + DLVO) part of the particle shear stress, Pa.
    pub interparticle_stress_xy: Vec<f64>,
    /// Apparent solid fraction (section 4.4; NaN where the fluid did not evaluate it).
    pub apparent_solid_fraction: Vec<f64>,
    /// Particles per coordination number k = 0 ..= 14 and >= 15, per sample.
    pub coordination_histogram: Vec<[u32; COORDINATION_BINS]>,
    /// Wall-clock seconds of the fluid's and the particles' compute per step, summed.
    pub compute_s: [f64; 2],
    /// Wall-clock seconds the solvers waited for data, summed.
    pub wait_data_s: [f64; 2],
    /// Per-stage seconds summed over the run, fluid then dem.
    pub stages: [StageTimes; 2],
    /// The names of those stages, as each solver gave them with `Ready`.
    pub stage_names: [Vec<String>; 2],
    /// The step at which a steady state was found (`time.until_steady`); the run then
    /// ended one step later.
    pub steady_at_step: Option<u64>,
    /// Macro steps completed.
    pub steps_done: u64,
    /// The last status received from the fluid and from the particles:
    /// kind and step (reported when a solver dies).
    pub last_status: [Option<(StatusKind, u64)>; 2],
}

impl Record {
    /// The record of a run under dynamic similarity at `factor`, converted to the
    /// requested rate: times × factor, stresses / factor, kinetic energies / factor², the
    /// divergence / factor; η_r, Z, the solid fraction and the timings as they are.
    pub fn at_requested_rate(&self, factor: f64) -> Record {
        let mut r = self.clone();
        if factor == 1.0 {
            return r;
        }
        let scale = |v: &mut Vec<f64>, by: f64| v.iter_mut().for_each(|x| *x *= by);
        scale(&mut r.time, factor);
        for v in [
            &mut r.wall_shear_stress,
            &mut r.wall_contact_stress,
            &mut r.particle_stress_xy,
            &mut r.interparticle_stress_xy,
            &mut r.max_divergence,
        ] {
            scale(v, 1.0 / factor);
        }
        for v in [&mut r.kinetic_energy_fluid, &mut r.kinetic_energy_particles] {
            scale(v, 1.0 / (factor * factor));
        }
        r
    }
}

/// What the loop reports as it goes (for a progress bar, and for a recorder of the trace).
pub trait Observer {
    /// Called after each macro step, with the record so far (its last sample is of this
    /// step when the step recorded one).
    fn step_done(&mut self, step: u64, of: u64, time: f64, record: &Record);
    /// A line for the user (waiting for a solver, ...).
    fn say(&mut self, line: &str);
    /// A command was sent to `role`.
    fn sent(&mut self, _role: Role, _command: &Command) {}
    /// A status arrived from `role`.
    fn received(&mut self, _role: Role, _status: &Status) {}
    /// A data sample read by the coupler's taps (only with [`CouplerLink::tap_data`]),
    /// handed over after the status of the step that published it.
    fn tapped(&mut self, _data: Tapped<'_>) {}
}

/// The link and the observer together: every message sent or received is shown to the
/// observer (and the data taps drained after each status).
struct Wire<'a, S: Service> {
    link: &'a CouplerLink<S>,
    observer: &'a mut dyn Observer,
}

impl<S: Service> Wire<'_, S> {
    fn send(&mut self, role: Role, command: Command) -> Result<(), LinkError> {
        self.link.send(role, command)?;
        self.observer.sent(role, &command);
        Ok(())
    }

    /// Receives a status of `role` and remembers its kind and step.
    fn recv(
        &mut self,
        role: Role,
        check: &mut dyn FnMut() -> Result<(), LinkError>,
        record: &mut Record,
    ) -> Result<Status, LinkError> {
        self.recv_with(role, check, record, false)
    }

    /// [`Self::recv`]; `patient`: the solvers hold their next commands, so the wait
    /// blocks at once ([`CouplerLink::recv_status_with`]).
    fn recv_with(
        &mut self,
        role: Role,
        check: &mut dyn FnMut() -> Result<(), LinkError>,
        record: &mut Record,
        patient: bool,
    ) -> Result<Status, LinkError> {
        let s = self.link.recv_status_with(role, check, patient)?;
        if let Some(kind) = StatusKind::from_u32(s.kind) {
            record.last_status[usize::from(role == Role::Dem)] = Some((kind, s.step));
        }
        self.observer.received(role, &s);
        let observer = &mut *self.observer;
        self.link.drain_taps(&mut |t| observer.tapped(t))?;
        Ok(s)
    }
}

/// How many steps' Advances to send ahead after `done` steps answered in `elapsed`:
/// [`slurry_protocol::link::AHEAD`] while they took under [`slurry_protocol::link::AHEAD_UNDER`] each on
/// average (a termination request lets the steps sent finish), one before any step is
/// done, for longer steps, and while the taps record a trace (they keep only the newest
/// data samples).
fn steps_ahead(done: u64, elapsed: Duration, tapping: bool) -> u64 {
    let short = done > 0
        && elapsed.as_secs_f64() < slurry_protocol::link::AHEAD_UNDER.as_secs_f64() * done as f64;
    if short && !tapping {
        slurry_protocol::link::AHEAD
    } else {
        1
    }
}

/// Liveness of the solvers and the user's termination request, checked
/// between blocking waits.
pub trait Peers {
    /// Fails if a solver is gone, or on a termination request that cannot wait for the
    /// end of the step (a second request, or one that has waited too long).
    fn check(&mut self) -> Result<(), LinkError>;
    /// A termination request arrived: checkpoint after this step and stop.
    fn interrupted(&mut self) -> bool;
    /// The run reached its Stop: solvers exiting cleanly from now on is expected.
    fn stopping(&mut self);
}

/// Where the loop's checkpoints go (the coupler writes its own state last).
pub trait Checkpoints {
    /// An empty folder for the checkpoint at the end of `step`.
    fn prepare(&mut self, step: u64) -> Result<PathBuf, String>;
    /// Both solvers wrote their state for `step` into its folder: write the coupler's
    /// (the record so far) and make this checkpoint the latest.
    fn commit(&mut self, step: u64, record: &Record) -> Result<(), String>;
}

/// The run's constants the loop needs.
pub struct Drive<'a> {
    /// The resolved plan.
    pub plan: &'a Plan,
    /// The handshake scene.
    pub scene: Scene,
    /// Shear rate, 1/s (for the instantaneous relative viscosity).
    pub shear_rate: f64,
    /// Fluid viscosity, Pa s.
    pub viscosity: f64,
    /// Sample the time series every this many steps.
    pub sample_every: u64,
    /// How long to wait for each solver to attach.
    pub connect_timeout: Duration,
    /// The parallel scheme: both solvers at once, the particles with the lagged load.
    pub parallel: bool,
    /// Checkpoint every this many steps (0: only on a termination request).
    pub checkpoint_every: u64,
    /// Resume: the checkpoint's step and folder (the record passed to [`drive`] must be
    /// the one saved with it). None: start at step 0.
    pub resume: Option<(u64, PathBuf)>,
    /// With `time.until_steady`: whether the record so far has reached a steady state
    /// (checked at the plan's `steady` steps).
    pub steady: Option<&'a dyn Fn(&Record) -> bool>,
}

fn expect(role: Role, s: &Status, want: StatusKind, step: u64) -> Result<(), LinkError> {
    match StatusKind::from_u32(s.kind) {
        Some(StatusKind::Error) => Err(LinkError::Remote {
            role: role.name().into(),
            text: s.text.as_str().to_owned(),
        }),
        Some(k) if k == want && s.step == step => {
            if s.protocol_version != PROTOCOL_VERSION {
                return Err(LinkError::VersionMismatch {
                    service: format!("status/{role}"),
                    theirs: s.protocol_version.to_string(),
                    ours: PROTOCOL_VERSION,
                });
            }
            Ok(())
        }
        other => Err(LinkError::Protocol(format!(
            "expected {want:?} for step {step} from {role}, got {other:?} for step {}",
            s.step
        ))),
    }
}

/// Runs the time loop from the start, or from the checkpoint of [`Drive::resume`] with
/// its `record`. Returns what was recorded and, if the run failed or was interrupted,
/// why (the record so far is kept so the caller can still write it).
pub fn drive<S: Service>(
    link: &CouplerLink<S>,
    run: &Drive<'_>,
    peers: &mut dyn Peers,
    observer: &mut dyn Observer,
    checkpoints: &mut dyn Checkpoints,
    mut record: Record,
) -> (Record, Option<LinkError>) {
    let error = drive_inner(link, run, peers, observer, checkpoints, &mut record)
        .err()
        .map(|e| match e {
            LinkError::PeerDied { role, detail } => {
                let i = usize::from(role == Role::Dem.name());
                let last = match record.last_status[i] {
                    Some((kind, step)) => format!("{kind:?} for step {step}"),
                    None => "none (it never answered)".into(),
                };
                LinkError::PeerDied {
                    role,
                    detail: format!("{detail}; its last status: {last}"),
                }
            }
            other => other,
        });
    (record, error)
}

/// A checkpoint folder as the protocol's text (refused if it does not fit).
fn path_text(dir: &std::path::Path) -> Result<Text, LinkError> {
    let s = dir.display().to_string();
    let t = Text::new(&s);
    if t.as_str() != s {
        return Err(LinkError::Checkpoint(format!(
            "the checkpoint path {s} is longer than the protocol's {TEXT_CAPACITY} bytes"
        )));
    }
    Ok(t)
}

/// Asks both solvers for their state at the end of `step`, then commits the checkpoint.
fn checkpoint<S: Service>(
    wire: &mut Wire<'_, S>,
    step: u64,
    time: f64,
    checkpoints: &mut dyn Checkpoints,
    check: &mut dyn FnMut() -> Result<(), LinkError>,
    record: &mut Record,
) -> Result<(), LinkError> {
    let dir = checkpoints.prepare(step).map_err(LinkError::Checkpoint)?;
    let path = path_text(&dir)?;
    // Both write at once, then both answers are collected.
    for role in [Role::Dem, Role::Fluid] {
        wire.send(
            role,
            Command {
                kind: CommandKind::Checkpoint as u32,
                step,
                time,
                path,
                ..Command::default()
            },
        )?;
    }
    for role in [Role::Dem, Role::Fluid] {
        let s = wire.recv(role, check, record)?;
        expect(role, &s, StatusKind::CheckpointDone, step)?;
    }
    checkpoints
        .commit(step, record)
        .map_err(LinkError::Checkpoint)
}

fn drive_inner<S: Service>(
    link: &CouplerLink<S>,
    run: &Drive<'_>,
    peers: &mut dyn Peers,
    observer: &mut dyn Observer,
    checkpoints: &mut dyn Checkpoints,
    record: &mut Record,
) -> Result<(), LinkError> {
    let plan = run.plan;
    let start = run.resume.as_ref().map_or(0, |(step, _)| *step);
    let start_time = plan.time_at(start);
    let resume_path = match &run.resume {
        Some((_, dir)) => path_text(dir)?,
        None => Text::default(),
    };
    // Before the first step there is nothing to checkpoint: a termination request stops
    // the start at once.
    let mut wire = Wire { link, observer };
    let mut check = || {
        if peers.interrupted() {
            return Err(LinkError::Interrupted);
        }
        peers.check()
    };
    // A spawned solver attaches within a fraction of a second; say what we
    // wait for only when it takes longer (e.g. a solver started by hand).
    let quiet = Duration::from_secs(2).min(run.connect_timeout);
    for role in [Role::Dem, Role::Fluid] {
        if link.wait_attached(role, quiet, &mut check).is_err() {
            wire.observer.say(&format!(
                "waiting up to {:.0} s for the {role} solver to connect (run id {})",
                run.connect_timeout.as_secs_f64(),
                link.run()
            ));
            link.wait_attached(role, run.connect_timeout, &mut check)?;
        }
    }
    // Handshake: the particles first (they publish the initial kinematics the
    // fluid needs), then the fluid. Resuming, both restore the checkpoint first.
    for role in [Role::Dem, Role::Fluid] {
        wire.send(
            role,
            Command {
                kind: CommandKind::Hello as u32,
                step: start,
                time: start_time,
                scene: run.scene,
                path: resume_path,
                ..Command::default()
            },
        )?;
        let s = wire.recv(role, &mut check, record)?;
        expect(role, &s, StatusKind::Ready, start)?;
        record.stage_names[usize::from(role == Role::Dem)] = stage_names(&s.text);
    }
    // Connect: each solver makes first contact with its partner's publisher
    // while the partner waits (see CommandKind::Connect).
    for role in [Role::Dem, Role::Fluid] {
        wire.send(
            role,
            Command {
                kind: CommandKind::Connect as u32,
                ..Command::default()
            },
        )?;
        let s = wire.recv(role, &mut check, record)?;
        expect(role, &s, StatusKind::Ready, start)?;
    }
    // The waits check the peers only when one of them lasts a check interval; with steps
    // of a few ms that never happens, so the loop checks (a termination request, a dead
    // solver) at least this often itself.
    let check_every = Duration::from_millis(100);
    let mut last_check = std::time::Instant::now();
    let mut interrupted = false;
    // The last step of the run: the plan's, or the one after a steady state was found.
    let last = std::cell::Cell::new(plan.macro_steps);
    let steady_at = |s: u64| run.steady.is_some() && plan.steady.is_some_and(|c| c.at(s));
    let advance = |step: u64| {
        let command = |dt: f64, substeps: u64, input_step: u64| Command {
            kind: CommandKind::Advance as u32,
            snapshot: u32::from(plan.is_snapshot(step) || step == last.get()),
            step,
            time: plan.time_at(step),
            dt,
            substeps,
            input_step,
            ..Command::default()
        };
        // The fluid with the kinematics of step - 1; the particles with its load of this
        // step (serial) or of step - 1 (parallel: both compute at once).
        let dem_input = if run.parallel { step - 1 } else { step };
        // The last step may be shorter, to end on the configured duration.
        let (dt_particle, substeps) = plan.particle_dt(step);
        [
            command(plan.fluid_dt(step), 1, step - 1),
            command(dt_particle, substeps, dem_input),
        ]
    };
    // Step `sent` is the newest whose Advances are out. Those of the next `ahead` steps go
    // out before this step's answers are in: each solver then starts a step the moment
    // its partner's data arrives, straight from the partner, instead of after a round
    // trip through the coupler, and wakes the coupler only when it runs short. Not past a
    // checkpoint, the end, or a termination request; one ahead while the taps record a
    // trace (they keep only the newest data samples).
    let mut sent = start;
    // Steps sent ahead: AHEAD while the steps are short, so that a termination request,
    // which lets the steps sent finish, waits for a fraction of a second at most.
    let loop_start = std::time::Instant::now();
    let mut last_checkpoint = None;
    let tapping = wire.link.tapping();
    let ahead = |step: u64| {
        steps_ahead(
            step.saturating_sub(start + 1),
            loop_start.elapsed(),
            tapping,
        )
    };
    let checkpoint_at = |s: u64| {
        run.checkpoint_every > 0 && s.is_multiple_of(run.checkpoint_every) && s < last.get()
    };
    let send_step = |wire: &mut Wire<'_, S>, step: u64| -> Result<(), LinkError> {
        let [fluid, dem] = advance(step);
        wire.send(Role::Fluid, fluid)?;
        wire.send(Role::Dem, dem)
    };
    let mut step = start;
    while step < last.get() {
        step += 1;
        if sent < step && peers.interrupted() {
            interrupted = true;
            break;
        }
        let mut check = || peers.check();
        if last_check.elapsed() >= check_every {
            check()?;
            last_check = std::time::Instant::now();
        }
        let time = plan.time_at(step);
        if sent < step {
            send_step(&mut wire, step)?;
            sent = step;
        }
        let checkpoint_due = checkpoint_at(step);
        if !peers.interrupted() {
            let ahead = ahead(step);
            while sent < (step + ahead).min(last.get()) && !checkpoint_at(sent) && !steady_at(sent)
            {
                send_step(&mut wire, sent + 1)?;
                sent += 1;
            }
        }
        let patient = sent > step;
        let mut check = || peers.check();
        let fluid = wire.recv_with(Role::Fluid, &mut check, record, patient)?;
        expect(Role::Fluid, &fluid, StatusKind::StepDone, step)?;
        let dem = wire.recv_with(Role::Dem, &mut check, record, patient)?;
        expect(Role::Dem, &dem, StatusKind::StepDone, step)?;
        accumulate(record, 0, &fluid.timings);
        accumulate(record, 1, &dem.timings);
        record.steps_done = step;
        if step.is_multiple_of(run.sample_every) || step == last.get() {
            // The study's quantities, where the solver filled them in the layout we know.
            let (fluid_ext, dem_ext) =
                (fluid.diagnostics.suspension(), dem.diagnostics.suspension());
            // The fluid's viscous stress on the walls plus what the particles' contact and
            // DLVO forces exert on them (0 from a particle solver that does not report it).
            let mean = |d: &slurry_protocol::messages::Diagnostics| {
                0.5 * (d.wall_shear_stress[0] + d.wall_shear_stress[1])
            };
            let contact = mean(&dem.diagnostics);
            let tau = mean(&fluid.diagnostics) + contact;
            record.wall_contact_stress.push(contact);
            record.time.push(time);
            record.wall_shear_stress.push(tau);
            record.relative_viscosity.push(if run.shear_rate > 0.0 {
                tau / (run.shear_rate * run.viscosity)
            } else {
                f64::NAN
            });
            record
                .kinetic_energy_fluid
                .push(fluid.diagnostics.kinetic_energy_fluid);
            record
                .kinetic_energy_particles
                .push(dem.diagnostics.kinetic_energy_particles);
            record
                .mean_coordination_number
                .push(dem_ext.map_or(0.0, |e| e.mean_coordination_number));
            record.max_divergence.push(fluid.diagnostics.max_divergence);
            record
                .particle_stress_xy
                .push(fluid_ext.map_or(f64::NAN, |e| e.particle_stress_xy));
            record
                .apparent_solid_fraction
                .push(fluid_ext.map_or(f64::NAN, |e| e.apparent_solid_fraction));
            record
                .interparticle_stress_xy
                .push(dem_ext.map_or(0.0, |e| e.interparticle_stress_xy));
            record
                .coordination_histogram
                .push(dem_ext.map_or([0; COORDINATION_BINS], |e| e.coordination_histogram));
        }
        // A steady state found here: one more step, with the final snapshot, ends the run
        // (this step's Advances went out without it).
        if steady_at(step) && step < last.get() && run.steady.is_some_and(|steady| steady(record)) {
            record.steady_at_step = Some(step);
            last.set(step + 1);
            wire.observer.say(&format!(
                "steady state at strain {:.3} (step {step}): the run ends after the next step",
                time * run.shear_rate
            ));
        }
        wire.observer.step_done(step, last.get(), time, record);
        if checkpoint_due {
            checkpoint(&mut wire, step, time, checkpoints, &mut check, record)?;
            last_checkpoint = Some(step);
        }
    }
    let end = record.steps_done.max(start);
    let end_time = plan.time_at(end);
    let mut check = || peers.check();
    // Not again if the last step was just checkpointed: writing it anew would first
    // remove the only checkpoint there is.
    if interrupted && end > start && last_checkpoint != Some(end) {
        wire.observer
            .say(&format!("termination requested: checkpointing step {end}"));
        checkpoint(&mut wire, end, end_time, checkpoints, &mut check, record)?;
    }
    peers.stopping();
    let mut check = || peers.check();
    for role in [Role::Fluid, Role::Dem] {
        wire.send(
            role,
            Command {
                kind: CommandKind::Stop as u32,
                step: end,
                time: end_time,
                ..Command::default()
            },
        )?;
        let s = wire.recv(role, &mut check, record)?;
        expect(role, &s, StatusKind::Stopped, end)?;
    }
    if interrupted {
        return Err(LinkError::Interrupted);
    }
    Ok(())
}

fn accumulate(record: &mut Record, i: usize, t: &Timings) {
    record.compute_s[i] += t.compute_s;
    record.wait_data_s[i] += t.wait_data_s;
    for (acc, v) in record.stages[i].iter_mut().zip(t.stages) {
        *acc += v;
    }
}

/// Sends Stop to both solvers without waiting (best effort, on failure paths).
pub fn stop_quietly<S: Service>(link: &CouplerLink<S>) {
    for role in [Role::Fluid, Role::Dem] {
        let _ = link.send(
            role,
            Command {
                kind: CommandKind::Stop as u32,
                ..Command::default()
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use slurry_protocol::link::{AHEAD, AHEAD_UNDER};

    /// AHEAD steps while they average under AHEAD_UNDER, one before the first is done,
    /// for longer steps, and while a trace is recorded.
    #[test]
    fn steps_are_sent_ahead_only_while_they_are_short() {
        let ms = Duration::from_millis;
        assert_eq!(steps_ahead(0, ms(0), false), 1);
        assert_eq!(steps_ahead(10, ms(20), false), AHEAD);
        assert_eq!(steps_ahead(10, AHEAD_UNDER * 10 + ms(1), false), 1);
        assert_eq!(steps_ahead(1, ms(3), false), AHEAD);
        assert_eq!(steps_ahead(1, ms(300), false), 1);
        assert_eq!(steps_ahead(10, ms(20), true), 1);
    }
}
