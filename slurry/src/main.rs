//! `slurry`: runs, checks and sweeps coupled DEM–DNS slurry simulations. It spawns the
//! particle solver (`dem`) and the fluid solver (`fluid`) and drives them through the
//! coupling protocol; one file per command (`run.rs`, `check.rs`, `sweep.rs`, `stress.rs`,
//! `conformance.rs`; `slurry bench` is the crate `slurry-bench`).

mod check;
mod conformance;
mod driver;
mod empirical;
mod launch;
mod out_dir;
mod plot;
mod restart;
mod rheology;
mod run;
mod stress;
mod summary;
mod sweep;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use slurry_scene::config::Config;
use slurry_scene::plan::Plan;

/// Exit code of a config or usage error.
pub(crate) const EXIT_CONFIG: u8 = 2;
/// Exit code of a run that failed.
pub(crate) const EXIT_FAILED: u8 = 1;
/// Exit code of a run stopped by Ctrl-C / SIGTERM.
pub(crate) const EXIT_INTERRUPTED: u8 = 130;

#[derive(Parser)]
#[command(
    name = "slurry",
    version,
    about = "Coupled DEM-DNS simulation of slurry viscosity"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum Transport {
    /// Separate processes over iceoryx2 shared memory.
    Shm,
    /// The three roles as threads of this process (what the process split costs).
    Local,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum SolverRole {
    /// The particle solver.
    Dem,
    /// The fluid solver.
    Fluid,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run one case; writes DIR/summary.json and DIR/run.h5.
    Run {
        /// The config file (TOML).
        #[arg(required_unless_present = "resume")]
        config: Option<PathBuf>,
        /// Output folder (created; default "out").
        #[arg(long)]
        out: Option<PathBuf>,
        /// Continue the interrupted or crashed run in DIR from its latest checkpoint, with
        /// the config it was started with (DIR/config.toml).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "out", "sets"])]
        resume: Option<PathBuf>,
        /// Override a config key: KEY=VALUE (dotted path), repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// How the roles talk.
        #[arg(long, value_enum, default_value = "shm")]
        transport: Transport,
        /// Record every message of the control and data planes in DIR/trace.bin, for
        /// `fluid --replay` / `dem --replay`.
        #[arg(long, conflicts_with = "resume")]
        record: bool,
        /// Replace the results of an earlier run in the output folder (without it a folder
        /// that holds results is refused). A non-empty folder slurry did not write is
        /// refused either way.
        #[arg(long, conflicts_with = "resume")]
        overwrite: bool,
        /// Do not spawn this solver: wait for it to be started by hand with
        /// `<program> --connect RUN_ID` (e.g. under a debugger). Repeatable.
        #[arg(long = "by-hand", value_enum)]
        by_hand: Vec<SolverRole>,
    },
    /// One run per value of a config key; writes DIR/sweep.csv and DIR/sweep.png
    /// (and DIR/coordination.png), each run in its own folder under DIR.
    Sweep {
        /// The config file (TOML).
        config: PathBuf,
        /// The key and its values: KEY=V1,V2,... (values are TOML; commas inside
        /// brackets belong to the value).
        /// Repeat --vary to change several keys together (zipped, equal counts).
        #[arg(long, value_name = "KEY=V1,V2,...", required = true)]
        vary: Vec<String>,
        /// Output folder (created).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Override a config key for every run: KEY=VALUE, repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// How the roles talk.
        #[arg(long, value_enum, default_value = "shm")]
        transport: Transport,
        /// Replace an earlier sweep in the output folder, all of it (its run folders too).
        #[arg(long)]
        overwrite: bool,
    },
    /// Drive a fluid program through fixed exchanges of the protocol and report pass or
    /// fail per check (docs/protocol.md); exit 0 if all pass.
    Conformance {
        /// The fluid program: a path, or a name found beside slurry or on PATH.
        #[arg(long, value_name = "PROGRAM")]
        fluid: String,
    },
    /// Run time against error for the verification cases over resolutions and time steps;
    /// writes DIR/bench.csv, DIR/bench.png (Pareto fronts) and DIR/bench.md.
    Bench {
        /// Output folder (created).
        #[arg(long, default_value = "out/bench")]
        out: PathBuf,
        /// Relative error a setting must meet to count.
        #[arg(long, default_value_t = 0.03)]
        tolerance: f64,
        /// Fewer settings (about 20 s instead of a few minutes).
        #[arg(long)]
        quick: bool,
    },
    /// The stability stress suite: short runs of hard scenes, each of which must run stably
    /// or be refused up front; writes DIR/stress.md and DIR/stress.csv.
    Stress {
        /// Output folder (created).
        #[arg(long, default_value = "out/stress")]
        out: PathBuf,
        /// Change a config key in every scene: KEY=VALUE (dotted path), repeatable (e.g.
        /// coupling.scheme="parallel": the suite with the parallel scheme).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// Validate a config and print the scene as it will run.
    Check {
        /// The config file (TOML).
        config: PathBuf,
        /// Override a config key: KEY=VALUE (dotted path), repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Conformance { fluid } => match launch::find_program(&fluid, "--fluid") {
            Ok(p) => ExitCode::from(conformance::conformance(&p)),
            Err(e) => {
                eprintln!("slurry: {e}");
                ExitCode::from(EXIT_CONFIG)
            }
        },
        Cmd::Bench {
            out,
            tolerance,
            quick,
        } => ExitCode::from(slurry_bench::bench(
            &out,
            tolerance,
            quick,
            &plot::pareto_plot,
        )),
        Cmd::Stress { out, sets } => ExitCode::from(stress::stress(&out, &sets)),
        Cmd::Check { config, sets } => match load(&config, &sets) {
            Ok((c, plan, dem)) => {
                print!("{}", check::describe(&c, &plan, dem.as_ref()));
                ExitCode::SUCCESS
            }
            Err(code) => code,
        },
        Cmd::Run {
            config,
            out,
            resume,
            record,
            overwrite,
            sets,
            transport,
            by_hand,
        } => {
            let how = run::How {
                transport,
                by_hand,
                record,
                overwrite,
            };
            ExitCode::from(match (resume, config) {
                (Some(dir), _) => run::run(&dir.join("config.toml"), &dir, &[], &how, true),
                (None, Some(config)) => {
                    let out = out.unwrap_or_else(|| PathBuf::from("out"));
                    run::run(&config, &out, &sets, &how, false)
                }
                (None, None) => EXIT_CONFIG,
            })
        }
        Cmd::Sweep {
            config,
            vary,
            out,
            sets,
            transport,
            overwrite,
        } => ExitCode::from(sweep::sweep(
            &config,
            &vary,
            &out,
            &sets,
            overwrite,
            |out, sets| {
                let how = run::How {
                    transport,
                    by_hand: Vec::new(),
                    record: false,
                    overwrite: false,
                };
                run::run(&config, out, sets, &how, false)
            },
        )),
    }
}

/// Loads and resolves a config, and runs the particle solver's own checks on it
/// ([`preflight`]); returns its stability report when it was built. Prints the error and
/// returns exit code 2 on failure.
pub(crate) fn load(
    path: &Path,
    sets: &[String],
) -> Result<(Config, Plan, Option<dem::StabilityReport>), ExitCode> {
    let fail = |e: slurry_scene::config::ConfigError| {
        eprintln!("slurry: {e}");
        ExitCode::from(EXIT_CONFIG)
    };
    let config = Config::load(path, sets).map_err(fail)?;
    let plan = Plan::new(&config).map_err(fail)?;
    match preflight(&config, &plan) {
        Ok(dem) => Ok((config, plan, dem)),
        Err((key, why)) => {
            eprintln!(
                "slurry: config error at '{key}': the particle solver refuses this scene: {why}"
            );
            Err(ExitCode::from(EXIT_CONFIG))
        }
    }
}

/// The particle solver's own checks of the scene, before any program starts: our `dem`
/// is built here as it will be at its handshake (placement, the pair reach of the DLVO
/// cutoff against the box, the time step against every force's time scale), so what it
/// would refuse at start is a config error naming the key to change. Skipped (None) for
/// another `coupling.dem_program`, whose checks we cannot know.
fn preflight(
    config: &Config,
    plan: &Plan,
) -> Result<Option<dem::StabilityReport>, (&'static str, String)> {
    if config.coupling.dem_program != "dem" {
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
    let hint = if key == "domain.size" {
        " (the pair reach includes the DLVO cutoff, set by dlvo.cutoff_tolerance, dlvo.hamaker and dlvo.zeta_potential: enlarge the box or shorten the reach)"
    } else {
        ""
    };
    Err((key, format!("{e}{hint}")))
}
