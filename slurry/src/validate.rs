//! One validation path: everything `slurry run` would refuse before its first step,
//! `slurry check` refuses the same way, with the same message and exit code 2. In order:
//! the config's own ranges, the plan (time steps against every stability bound), what a
//! coupled run needs, each built-in solver's own checks as its handshake would make them,
//! the programs to start, and (given an output folder) the folder and its free space.

use std::path::{Path, PathBuf};

use crate::launch::{self, Programs};
use crate::{SolverRole, Transport};
use slurry_scene::config::{Config, DragClosure};
use slurry_scene::plan::Plan;

/// A config that passed every check before a run.
pub(crate) struct Valid {
    /// The resolved config, as the user gave it.
    pub config: Config,
    /// The scene the solvers run ([`Config::simulated`]: the config itself unless
    /// `shear.similarity_factor` asks for dynamic similarity).
    pub sim: Config,
    /// What the simulated scene resolves to.
    pub plan: Plan,
    /// The particle solver's stability report (None for another `coupling.dem_program`).
    pub dem: Option<dem::StabilityReport>,
    /// The solver programs (or threads) the run starts.
    pub programs: Programs,
}

/// How the solvers of a run are started, which decides what must exist.
pub(crate) struct Start<'a> {
    /// How the roles talk.
    pub transport: Transport,
    /// The solvers the user starts by hand (their programs need not be found).
    pub by_hand: &'a [SolverRole],
}

/// Checks a config file with its overrides for a run started as `start`. The error is the
/// whole message (without the `slurry: ` prefix).
pub(crate) fn validate(
    path: &Path,
    unsets: &[String],
    sets: &[String],
    start: &Start<'_>,
) -> Result<Valid, String> {
    let at = |e: slurry_scene::config::ConfigError| e.to_string();
    let config = Config::load_with(path, unsets, sets).map_err(at)?;
    config
        .validate_fluid_grid(config.particle_count() > 0)
        .map_err(at)?;
    let sim = config.simulated();
    let plan = Plan::new(&sim).map_err(at)?;
    if config.particles.drag_closure != DragClosure::None {
        return Err(
            "config error at 'particles.drag_closure': a coupled run computes the hydrodynamic \
             load itself; the drag closure is for `dem run` only: remove it or set \"none\""
                .into(),
        );
    }
    let dem = dem_preflight(&sim, &plan).map_err(|(key, why)| {
        format!("config error at '{key}': the particle solver refuses this scene: {why}")
    })?;
    if program_is(&config.coupling.fluid_program, "fluid") {
        fluid_program::process::preflight(&sim, plan.wall_velocity, plan.particle_count).map_err(
            |why| format!("config error at 'fluid': the fluid solver refuses this scene: {why}"),
        )?;
    }
    let programs = programs(&config, start).map_err(|e| format!("config error at {e}"))?;
    Ok(Valid {
        config,
        sim,
        plan,
        dem,
        programs,
    })
}

/// Whether the program a config names (a name or a path) is our `name`, by its file name.
fn program_is(program: &str, name: &str) -> bool {
    std::path::Path::new(program)
        .file_name()
        .is_some_and(|f| f == name)
}

/// The programs a run starts: for `--transport shm` found on disk (beside slurry or on
/// PATH, or the path given), for `--transport local` the built-in solvers the config names.
fn programs(config: &Config, start: &Start<'_>) -> Result<Programs, String> {
    if start.transport == Transport::Local {
        return launch::built_in_threads(config);
    }
    // Without particles no particle process starts (scene analysis): its program is not
    // needed (the name stays, for a --by-hand dem).
    let dem = if slurry_scene::analysis::particle_process(config).skipped
        || start.by_hand.contains(&SolverRole::Dem)
    {
        Ok(PathBuf::from(&config.coupling.dem_program))
    } else {
        launch::find_program(&config.coupling.dem_program, "coupling.dem_program")
    };
    let fluid = if start.by_hand.contains(&SolverRole::Fluid) {
        Ok(PathBuf::from(&config.coupling.fluid_program))
    } else {
        launch::find_program(&config.coupling.fluid_program, "coupling.fluid_program")
    };
    Ok(Programs::Processes(dem?, fluid?))
}

/// The particle solver's own checks of the scene, before any program starts: our `dem`
/// is built here as it will be at its handshake (placement, the pair reach of the DLVO
/// cutoff against the box, the time step against every force's time scale), so what it
/// would refuse at start is a config error naming the key to change. Skipped (None) for
/// another `coupling.dem_program`, whose checks we cannot know.
fn dem_preflight(
    config: &Config,
    plan: &Plan,
) -> Result<Option<dem::StabilityReport>, (&'static str, String)> {
    if !program_is(&config.coupling.dem_program, "dem") {
        return Ok(None);
    }
    use dem::DemError;
    use dem_program::process::BuildError;
    let e = match dem_program::process::build(config, plan.wall_velocity, plan.dt_particle, false) {
        Ok(solver) => return Ok(Some(solver.stability())),
        Err(e) => e,
    };
    let key = match &e {
        BuildError::Placement(_) => "particles.volume_fraction",
        BuildError::Solver(DemError::DomainTooSmall(_)) => "domain.size",
        BuildError::Solver(DemError::UnsafeTimeStep { .. }) => "time.dt_particle",
        // The dem names its parameters by the config's section and key.
        BuildError::Solver(DemError::InvalidParameter { name, .. })
            if name == "dlvo.evaluate_every" =>
        {
            "dlvo.evaluate_every"
        }
        BuildError::Solver(DemError::InvalidParameter { name, .. })
            if name.starts_with("contact.") =>
        {
            "contact"
        }
        BuildError::Solver(DemError::InvalidParameter { name, .. })
            if name.starts_with("dlvo.") =>
        {
            "dlvo"
        }
        BuildError::Solver(DemError::InvalidParticles(_)) => "particles.positions",
        BuildError::Solver(_) => "particles",
    };
    let hint = match key {
        "domain.size" => {
            " (the pair reach includes the DLVO cutoff, set by dlvo.cutoff_tolerance, dlvo.hamaker and dlvo.zeta_potential: enlarge the box or shorten the reach)"
        }
        "time.dt_particle" => " (or time.dt_particle = \"auto\")",
        _ => "",
    };
    Err((key, format!("{e}{hint}")))
}

/// Whether a new run may write into `out` (`--overwrite` given or not) and its output fits
/// on the folder's file system: what `slurry run` checks before it touches the folder.
pub(crate) fn output_folder(
    out: &Path,
    overwrite: bool,
    config: &Config,
    plan: &Plan,
) -> Result<(), String> {
    crate::out_dir::admissible(out, crate::out_dir::Kind::Run, overwrite)?;
    free_space(out, config, plan)
}

/// Refuses a run whose output would not fit on the file system of `out` (or of its
/// nearest existing parent, before it is created) ([`crate::check::output_size`]).
pub(crate) fn free_space(out: &Path, config: &Config, plan: &Plan) -> Result<(), String> {
    let size = crate::check::output_size(config, plan);
    let existing = out
        .ancestors()
        .find(|p| p.is_dir())
        .unwrap_or_else(|| Path::new("."));
    let free = free_bytes(existing)?;
    if size.total > free {
        return Err(format!(
            "the output folder {} has {:.1} MB free; this run writes about {:.1} MB ({} snapshots, checkpoints, time series): free space, write elsewhere (--out), or write fewer snapshots (output.snapshot_every_strain, output.fields = false)",
            out.display(),
            free / 1e6,
            size.total / 1e6,
            size.snapshots
        ));
    }
    Ok(())
}

/// Bytes available to this user on the file system of `path`.
fn free_bytes(path: &Path) -> Result<f64, String> {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes())
        .map_err(|_| format!("{}: a path with a NUL byte", path.display()))?;
    // SAFETY: statvfs writes into the zeroed struct we pass; the path is NUL-terminated.
    let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
    if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
        return Err(format!(
            "cannot read the free space of {}: {}",
            path.display(),
            std::io::Error::last_os_error()
        ));
    }
    Ok(st.f_bavail as f64 * st.f_frsize as f64)
}
