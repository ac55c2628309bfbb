//! `slurry run`: one case, as separate processes or as threads of this process, from the
//! start or resumed from its latest checkpoint. The coupler's time loop itself is
//! [`crate::driver`]; this file prepares the output folder, starts the solvers, drives
//! them and writes the summary.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::driver::{Drive, Observer, drive, stop_quietly};
use crate::launch::{self, BuiltInFluid, Programs, Solver, Solvers};
use crate::log::say;
use crate::{
    EXIT_CONFIG, EXIT_FAILED, EXIT_INTERRUPTED, SolverRole, Transport, check, restart, summary,
    validate,
};
use iceoryx2::prelude::{Service, ipc, local};
use slurry_protocol::link::{CouplerLink, Role, node_alive};
use slurry_protocol::wait::{WaitMode, WaitPolicy};
use slurry_protocol::{LinkError, RunId};
use slurry_scene::config::{Config, Wait};
use slurry_scene::plan::Plan;

fn wait_policy(config: &Config) -> WaitPolicy {
    let c = &config.coupling;
    WaitPolicy {
        mode: match c.wait {
            Wait::Busy => WaitMode::Busy,
            Wait::Block => WaitMode::Block,
            Wait::SpinThenBlock => WaitMode::SpinThenBlock(Duration::from_micros(c.spin_us)),
        },
        check_every: Duration::from_millis(100),
        timeout: Some(Duration::from_secs_f64(c.step_timeout_s)),
    }
}

/// How a run is carried out (not physics: the same run either way).
pub(crate) struct How {
    /// How the roles talk.
    pub(crate) transport: Transport,
    /// The solvers the user starts by hand.
    pub(crate) by_hand: Vec<SolverRole>,
    /// Record the trace.
    pub(crate) record: bool,
    /// Replace the results already in the output folder (`--overwrite`).
    pub(crate) overwrite: bool,
}

/// The changes to a config file given on the command line.
pub(crate) struct Overrides {
    /// Keys of the file removed (`--unset KEY`), before the sets.
    pub(crate) unsets: Vec<String>,
    /// `KEY=VALUE` overrides (`--set`).
    pub(crate) sets: Vec<String>,
}

/// The file as it is (a resume).
pub(crate) const NO_OVERRIDES: Overrides = Overrides {
    unsets: Vec::new(),
    sets: Vec::new(),
};

/// Runs one case into `out`, or with `resume` continues the run in `out` (`config_path`
/// is then its `config.toml`) from its latest checkpoint. Everything that can be checked
/// before a solver starts is checked first, as `slurry check` does
/// ([`crate::validate`]); a problem there exits 2 with the output folder untouched.
pub(crate) fn run(
    config_path: &Path,
    out: &Path,
    overrides: &Overrides,
    how: &How,
    resume: bool,
) -> u8 {
    let (transport, by_hand) = (how.transport, &how.by_hand[..]);
    if resume && !config_path.is_file() {
        say!(
            "slurry: cannot resume: {} is missing: is {} the folder of a run?",
            config_path.display(),
            out.display()
        );
        return EXIT_CONFIG;
    }
    let start = validate::Start { transport, by_hand };
    let valid = validate::validate(config_path, &overrides.unsets, &overrides.sets, &start)
        .and_then(|v| {
            if resume {
                Ok(v)
            } else {
                validate::output_folder(out, how.overwrite, &v.config, &v.plan).map(|()| v)
            }
        });
    let validate::Valid {
        config,
        sim,
        plan,
        dem: dem_report,
        programs,
    } = match valid {
        Ok(v) => v,
        Err(e) => {
            say!("slurry: {e}");
            return EXIT_CONFIG;
        }
    };
    let prepared = if resume {
        prepare_out_dir(out)
    } else {
        crate::out_dir::prepare(out, crate::out_dir::Kind::Run, how.overwrite)
    };
    if let Err(e) = prepared
        .and_then(|()| validate::free_space(out, &config, &plan))
        .and_then(|()| crate::log::open(out, resume))
    {
        say!("slurry: {e}");
        return EXIT_CONFIG;
    }
    let dlvo_every = dem_report
        .as_ref()
        .and_then(|r| check::dlvo_interval(&sim, r));
    let code = run_in(
        config_path,
        out,
        overrides,
        how,
        resume,
        Scenes {
            config,
            sim,
            dlvo_every,
        },
        plan,
        programs,
    );
    crate::log::close();
    code
}

/// A run's config as given and the scene its solvers run (the same unless dynamic
/// similarity scales it, [`Config::simulated`]).
struct Scenes {
    config: Config,
    sim: Config,
    /// The particle steps between DLVO evaluations ([`check::dlvo_interval`]).
    dlvo_every: Option<u32>,
}

/// [`run`] once the output folder is ready and its log open. The run goes on the
/// simulated scene; `config.toml` and the results are the config as given (each solver
/// derives the simulated scene from it alike).
#[allow(clippy::too_many_arguments)]
fn run_in(
    config_path: &Path,
    out: &Path,
    overrides: &Overrides,
    how: &How,
    resume: bool,
    scenes: Scenes,
    plan: Plan,
    programs: Programs,
) -> u8 {
    let Scenes {
        config: requested,
        sim: config,
        dlvo_every,
    } = scenes;
    let transport = how.transport;
    crate::log::file(&format!(
        "slurry {} {}: {}{}{}",
        env!("CARGO_PKG_VERSION"),
        if resume { "resume" } else { "run" },
        config_path.display(),
        overrides
            .unsets
            .iter()
            .map(|k| format!(" --unset {k}"))
            .collect::<String>(),
        overrides
            .sets
            .iter()
            .map(|k| format!(" --set {k}"))
            .collect::<String>()
    ));
    let config_file = out.join("config.toml");
    let resumed = if resume {
        let text = std::fs::read_to_string(&config_file).unwrap_or_default();
        match resume_point(out, &text) {
            Ok(r) => Some(r),
            Err(e) => {
                say!("slurry: cannot resume: {e}");
                return EXIT_CONFIG;
            }
        }
    } else {
        if let Err(e) = std::fs::write(&config_file, requested.to_toml()) {
            say!("slurry: cannot write {}: {e}", config_file.display());
            return EXIT_CONFIG;
        }
        None
    };
    let toml_text = std::fs::read_to_string(&config_file).unwrap_or_default();
    let mut checkpoints = restart::RunCheckpoints::new(
        out,
        &toml_text,
        resumed.as_ref().map(|r| r.step),
        resumed.as_ref().map_or(0.0, |r| r.wall_before),
    );
    let resumed_from = resumed.as_ref().map(|r| r.step);
    launch::install_signal_handlers();
    for id in slurry_protocol::run_id::remove_stale_runs() {
        say!("slurry: removed the shared memory left by crashed run {id}");
    }
    let run = RunId::generate();
    slurry_protocol::run_id::register_pid(&run, std::process::id());
    // What the scene analysis skips, on the same line (scripts read the run id off it).
    let skipped: Vec<&str> = slurry_scene::analysis::decisions(&config, true)
        .into_iter()
        .filter(|d| d.skipped)
        .map(|d| d.stage)
        .collect();
    say!(
        "slurry: run {run}: {} particles, {} fluid steps of {:.3e} s, {} particle steps each{}{}",
        plan.particle_count,
        plan.macro_steps,
        plan.dt_fluid,
        plan.subcycles,
        if skipped.is_empty() {
            String::new()
        } else {
            format!(
                "; not needed, skipped: {} (slurry check says why)",
                skipped.join(", ")
            )
        },
        match &resumed {
            Some(r) => format!("; resuming after step {} ({})", r.step, r.dir.display()),
            None => String::new(),
        }
    );
    if config.coupling.scheme == slurry_scene::config::Scheme::Parallel && plan.particle_count > 0 {
        say!("slurry: coupling {}", check::scheme_line(&config));
    }
    let start = resumed.map(|r| ((r.step, r.dir), r.record));
    let outcome = match transport {
        Transport::Shm => run_with::<ipc::Service>(
            &run,
            &config,
            &plan,
            out,
            &config_file,
            programs,
            how,
            start,
            &mut checkpoints,
        ),
        Transport::Local => run_with::<local::Service>(
            &run,
            &config,
            &plan,
            out,
            &config_file,
            programs,
            how,
            start,
            &mut checkpoints,
        ),
    };
    // Every node of the run is gone now: remove whatever a crashed peer left.
    run.remove_leftovers();
    let wall = checkpoints.wall_s();
    let (simulated_record, error) = outcome;
    let factor = requested.shear.similarity_factor;
    let record = simulated_record.at_requested_rate(factor);
    let transport_name = if transport == Transport::Shm {
        "shm"
    } else {
        "local"
    };
    let s = summary::Summary::new(
        &config,
        &plan,
        &simulated_record,
        wall,
        error.as_ref(),
        &run,
        transport_name,
    )
    .reported_at(&requested)
    .with_dlvo_interval(dlvo_every)
    .with_restarts(&summary::Restarts {
        every_steps: config.output.checkpoint_every,
        last_step: checkpoints.last,
        resumed_from_step: resumed_from,
        resume_command: format!("slurry run --resume {}", out.display()),
    });
    if let Err(e) = s.write(out, &requested, &record) {
        say!("slurry: {e}");
    }
    if let Err(e) = s.write_timeseries_plot(out, &record) {
        say!("slurry: {e}");
    }
    match error {
        None => {
            say!("{}", s.one_line());
            say!("{}", summary::Summary::stage_line(&record));
            0
        }
        Some(LinkError::Interrupted) => {
            say!(
                "slurry: interrupted after step {} of {}; the solvers were stopped; partial results in {}",
                record.steps_done,
                plan.macro_steps,
                out.display()
            );
            say!("{}", resume_hint(out, checkpoints.last));
            EXIT_INTERRUPTED
        }
        Some(e) => {
            say!("slurry: run failed: {e}");
            say!("{}", resume_hint(out, checkpoints.last));
            EXIT_FAILED
        }
    }
}

/// The mean instantaneous η_r of the samples in the configured averaging window so far
/// (of all samples before the window opens), for the progress lines.
fn running_eta(record: &crate::driver::Record, from: f64) -> String {
    let pick = |from: f64| {
        let v: Vec<f64> = record
            .time
            .iter()
            .zip(&record.relative_viscosity)
            .filter(|(t, x)| **t >= from && x.is_finite())
            .map(|(_, x)| *x)
            .collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    match pick(from) {
        Some(m) => format!("{m:.4}"),
        None => match pick(f64::NEG_INFINITY) {
            Some(m) => format!("{m:.4} (before the averaging window)"),
            None => "-".into(),
        },
    }
}

/// Where a stopped run can go on from.
fn resume_hint(out: &Path, last: Option<u64>) -> String {
    match last {
        Some(step) => format!(
            "slurry: the latest checkpoint is of step {step}: continue with `slurry run --resume {}`",
            out.display()
        ),
        None => "slurry: no checkpoint was written (output.checkpoint_every sets how often)".into(),
    }
}

/// The checkpoint a resume starts from; refuses a run that already finished.
fn resume_point(out: &Path, config_toml: &str) -> Result<restart::Resumed, String> {
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap_or_default();
    if summary.contains("\"status\": \"ok\"") {
        return Err(format!(
            "the run in {} has finished (summary.json: status ok); nothing to resume",
            out.display()
        ));
    }
    restart::load(out, config_toml)
}

/// Creates the output folder and proves it writable before any solver starts.
fn prepare_out_dir(out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out)
        .map_err(|e| format!("cannot create the output folder {}: {e}", out.display()))?;
    let probe = out.join(".slurry-write-test");
    std::fs::write(&probe, b"ok")
        .map_err(|e| format!("the output folder {} is not writable: {e}", out.display()))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

struct Progress {
    bar: indicatif::ProgressBar,
    last_line: Instant,
    interactive: bool,
    /// A thermo line every this many fluid steps (on a sampled step).
    thermo_every: u64,
    /// Shear rate, 1/s (the strain column and the running η_r's window).
    shear_rate: f64,
    /// Start of the configured averaging window, s (the running η_r).
    average_from: f64,
    /// When this session's stepping started, and its first step (the ETA).
    started: Instant,
    first_step: Option<u64>,
    /// The trace being recorded (`--record`), and its first write error.
    trace: Option<(slurry_protocol::trace::TraceWriter, Option<String>)>,
}

impl Progress {
    fn record(&mut self, entry: slurry_protocol::trace::Entry) {
        if let Some((w, error)) = self.trace.as_mut()
            && error.is_none()
        {
            *error = w.write(&entry).err();
        }
    }
}

fn side(role: Role) -> slurry_protocol::trace::Side {
    if role == Role::Dem {
        slurry_protocol::trace::Side::Dem
    } else {
        slurry_protocol::trace::Side::Fluid
    }
}

impl Observer for Progress {
    fn sent(&mut self, role: Role, command: &slurry_protocol::messages::Command) {
        self.record(slurry_protocol::trace::Entry::Command {
            to: side(role),
            command: Box::new(*command),
        });
    }

    fn received(&mut self, role: Role, status: &slurry_protocol::messages::Status) {
        self.record(slurry_protocol::trace::Entry::Status {
            from: side(role),
            status: Box::new(*status),
        });
    }

    fn tapped(&mut self, data: slurry_protocol::link::Tapped<'_>) {
        use slurry_protocol::link::Tapped;
        use slurry_protocol::trace::Entry;
        self.record(match data {
            Tapped::Kinematics(header, r) => Entry::Kinematics {
                header,
                records: r.to_vec(),
            },
            Tapped::Loads(header, r) => Entry::Loads {
                header,
                records: r.to_vec(),
            },
        });
    }

    fn step_done(&mut self, step: u64, of: u64, time: f64, record: &crate::driver::Record) {
        self.bar.set_position(step);
        let first = *self.first_step.get_or_insert(step.saturating_sub(1));
        let sampled = record.time.last() == Some(&time);
        if sampled && (step.is_multiple_of(self.thermo_every) || step == of) {
            if record.time.len() == 1 || step <= first + self.thermo_every {
                crate::log::file(crate::log::THERMO_HEADER);
            }
            crate::log::file(&crate::log::thermo_line(step, self.shear_rate, record));
        }
        // Each step on disk: a crash keeps the trace up to it.
        if let Some((w, error)) = self.trace.as_mut()
            && error.is_none()
        {
            *error = w.flush().err();
        }
        if !self.interactive && (self.last_line.elapsed() > Duration::from_secs(10) || step == of) {
            let done = (step - first) as f64;
            let eta = self.started.elapsed().as_secs_f64() * (of - step) as f64 / done.max(1.0);
            say!(
                "slurry: step {step}/{of}, strain {:.4}, t = {time:.4e} s, running eta_r {}, ETA {}",
                time * self.shear_rate,
                running_eta(record, self.average_from),
                indicatif::HumanDuration(Duration::from_secs_f64(eta))
            );
            self.last_line = Instant::now();
        }
    }
    fn say(&mut self, line: &str) {
        if self.interactive {
            self.bar.println(format!("slurry: {line}"));
            crate::log::file(&format!("slurry: {line}"));
        } else {
            say!("slurry: {line}");
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_with<S: Service + 'static>(
    run: &RunId,
    config: &Config,
    plan: &Plan,
    out: &Path,
    config_file: &Path,
    programs: Programs,
    how: &How,
    start: Option<((u64, PathBuf), crate::driver::Record)>,
    checkpoints: &mut restart::RunCheckpoints,
) -> (crate::driver::Record, Option<LinkError>) {
    let by_hand = &how.by_hand[..];
    let policy = wait_policy(config);
    let fail = |e: LinkError| (crate::driver::Record::default(), Some(e));
    let mut link = match CouplerLink::<S>::create(run, policy) {
        Ok(l) => l,
        Err(e) => return fail(e),
    };
    let trace = if how.record {
        let header = slurry_protocol::trace::TraceHeader {
            trace_version: slurry_protocol::trace::TRACE_VERSION,
            protocol_version: slurry_protocol::messages::PROTOCOL_VERSION,
            run_id: run.as_str().to_owned(),
            config_toml: std::fs::read_to_string(config_file).unwrap_or_default(),
        };
        let writer = link.tap_data().map_err(|e| e.to_string()).and_then(|()| {
            slurry_protocol::trace::TraceWriter::create(&out.join("trace.bin"), &header)
        });
        match writer {
            Ok(w) => Some((w, None)),
            Err(e) => return fail(LinkError::Usage(e)),
        }
    } else {
        None
    };
    // No particles: the particle role is a thread here, not a process (scene analysis).
    let dem_thread = slurry_scene::analysis::particle_process(config).skipped;
    let mut solvers = match start_solvers::<S>(run, programs, by_hand, policy, out, dem_thread) {
        Ok(s) => s,
        Err(e) => return fail(e),
    };
    if !by_hand.is_empty() {
        // The by-hand solvers are watched through the node list of the run.
        let node_run = run.clone();
        let checker = slurry_protocol::link::create_node::<S>(&node_run, Role::Coupler);
        if let Ok(node) = checker {
            solvers.by_hand = Some(Box::new(move |role| node_alive(&node, role)));
        }
        for r in by_hand {
            let name = if *r == SolverRole::Dem {
                "dem"
            } else {
                "fluid"
            };
            say!("slurry: start the {name} solver by hand: {name} --connect {run}");
        }
    }
    let out_abs = std::fs::canonicalize(out).unwrap_or_else(|_| out.to_owned());
    let config_abs = std::fs::canonicalize(config_file).unwrap_or_else(|_| config_file.to_owned());
    let scene = plan.scene(
        config,
        run.value(),
        &config_abs.display().to_string(),
        &out_abs.display().to_string(),
    );
    let bar = indicatif::ProgressBar::new(plan.macro_steps);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} steps, ETA {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let interactive = !bar.is_hidden();
    let mut progress = Progress {
        bar,
        last_line: Instant::now(),
        interactive,
        thermo_every: crate::log::thermo_every(plan.macro_steps, config.output.timeseries_every),
        shear_rate: config.shear.rate,
        average_from: plan.average_from,
        started: Instant::now(),
        first_step: None,
        trace,
    };
    let steady = |r: &crate::driver::Record| summary::steady(config, plan, r);
    let drive_args = Drive {
        plan,
        scene,
        shear_rate: config.shear.rate,
        viscosity: config.fluid.viscosity,
        sample_every: config.output.timeseries_every,
        connect_timeout: Duration::from_secs_f64(config.coupling.connect_timeout_s),
        parallel: config.coupling.scheme == slurry_scene::config::Scheme::Parallel,
        checkpoint_every: config.output.checkpoint_every,
        resume: start.as_ref().map(|(at, _)| at.clone()),
        steady: plan
            .steady
            .map(|_| &steady as &dyn Fn(&crate::driver::Record) -> bool),
    };
    if let Some(((step, _), _)) = &start {
        progress.bar.set_position(*step);
        progress.bar.reset_eta();
    }
    let record = start.map(|(_, r)| r).unwrap_or_default();
    let (record, error) = drive(
        &link,
        &drive_args,
        &mut solvers,
        &mut progress,
        checkpoints,
        record,
    );
    progress.bar.finish_and_clear();
    let trace_error = progress
        .trace
        .take()
        .and_then(|(mut w, error)| error.or(w.flush().err()));
    let grace = if error.is_none() {
        Duration::from_secs(5)
    } else {
        stop_quietly(&link);
        Duration::from_millis(500)
    };
    let problems: Vec<String> = [("dem", &mut solvers.dem), ("fluid", &mut solvers.fluid)]
        .into_iter()
        .filter_map(|(name, s)| s.finish(grace).map(|p| format!("{name}: {p}")))
        .collect();
    if error.is_some() {
        // The failing solver's exit is the error itself; one that had to be killed did not
        // obey the Stop after it, which is worth knowing.
        for p in problems.iter().filter(|p| p.ends_with("killed")) {
            say!("slurry: after the failure, {p} (it did not obey the Stop)");
        }
    }
    drop(link);
    match error {
        None if trace_error.is_some() => (
            record,
            Some(LinkError::Usage(format!(
                "the run finished but its trace is incomplete: {}",
                trace_error.unwrap_or_default()
            ))),
        ),
        None if !problems.is_empty() => (
            record,
            Some(LinkError::Protocol(format!(
                "the run finished but a solver did not exit cleanly: {}",
                problems.join("; ")
            ))),
        ),
        e => (record, e),
    }
}

/// Starts the solvers: as processes of `programs` (or left to the user, `by_hand`), or as
/// threads of this process running the built-in solvers (`--transport local`). With
/// `dem_thread` the particle role is a thread even with programs (a scene without
/// particles: nothing for a process to do).
fn start_solvers<S: Service>(
    run: &RunId,
    programs: Programs,
    by_hand: &[SolverRole],
    policy: WaitPolicy,
    out: &Path,
    dem_thread: bool,
) -> Result<Solvers, LinkError> {
    let connect_timeout = Duration::from_secs(30);
    // The particle role as a thread: with solver processes (`dem_thread`) it waits like one
    // (spin, then block: a busy-polling idle thread would take a core from the fluid).
    let thread_policy = if matches!(programs, Programs::Processes(..)) {
        WaitPolicy::default()
    } else {
        policy
    };
    // A solver role served by a thread of this process.
    let thread = |name: &str,
                  serve: Box<dyn FnOnce() -> Result<(), String> + Send>|
     -> Result<Solver, LinkError> {
        let handle = std::thread::Builder::new()
            .name(name.into())
            .spawn(serve)
            .map_err(|e| LinkError::Usage(format!("cannot start the {name} thread: {e}")))?;
        Ok(Solver::Thread(Some(handle)))
    };
    let start_dem_thread = || {
        let r = run.clone();
        thread(
            "dem",
            Box::new(move || {
                dem_program::process::connect_and_serve::<S>(&r, thread_policy, connect_timeout)
                    .map_err(|e| e.to_string())
            }),
        )
    };
    let (dem, fluid) = match programs {
        Programs::Processes(dem_prog, fluid_prog) => {
            let start = |role: SolverRole, prog: &Path, log: &str| -> Result<Solver, LinkError> {
                if by_hand.contains(&role) {
                    return Ok(Solver::ByHand { seen: false });
                }
                let log = out.join(log);
                let s = launch::spawn(prog, run.as_str(), &log).map_err(LinkError::Usage)?;
                if let Solver::Process { child, .. } = &s {
                    slurry_protocol::run_id::register_pid(run, child.id());
                }
                Ok(s)
            };
            let dem = if dem_thread && !by_hand.contains(&SolverRole::Dem) {
                start_dem_thread()?
            } else {
                start(SolverRole::Dem, &dem_prog, "dem.log")?
            };
            (dem, start(SolverRole::Fluid, &fluid_prog, "fluid.log")?)
        }
        Programs::Threads(fluid_solver) => {
            let dem = start_dem_thread()?;
            let r = run.clone();
            let fluid = thread(
                fluid_solver.program(),
                Box::new(move || {
                    match fluid_solver {
                        BuiltInFluid::Dns => fluid_program::process::connect_and_serve::<S>(
                            &r,
                            policy,
                            connect_timeout,
                        ),
                        BuiltInFluid::Lbm => {
                            lbm::process::connect_and_serve::<S>(&r, policy, connect_timeout)
                        }
                    }
                    .map_err(|e| e.to_string())
                }),
            )?;
            (dem, fluid)
        }
    };
    Ok(Solvers {
        dem,
        fluid,
        by_hand: None,
        stopping: false,
        interrupted_at: None,
    })
}
