//! `slurry`: runs, checks and sweeps coupled DEM–DNS slurry simulations. It spawns the
//! particle solver (`dem`) and the fluid solver (`fluid`) and drives them through the
//! coupling protocol; one file per command (`run.rs`, `check.rs`, `sweep.rs`, `stress.rs`
//! and its `--bounds` study `bounds.rs`,
//! `conformance.rs`; `slurry bench` is the crate `slurry-bench`).

#![recursion_limit = "256"]

mod bounds;
mod caveats;
mod check;
mod conformance;
mod driver;
mod empirical;
mod export;
mod launch;
mod log;
mod out_dir;
mod plot;
mod restart;
mod rheology;
mod run;
mod show;
mod stress;
mod summary;
mod sweep;
mod validate;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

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
        /// Remove a key the config file sets (dotted path), so its default applies or a
        /// --set gives it anew; repeatable.
        #[arg(long = "unset", conflicts_with = "resume", value_name = "KEY")]
        unsets: Vec<String>,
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
        #[arg(long, value_name = "KEY=V1,V2,...", required_unless_present = "grid")]
        vary: Vec<String>,
        /// A key and its values to combine with every other run: the sweep is the
        /// Cartesian product of the zipped --vary values and each --grid key. Repeatable.
        /// The plot draws one series per combination of the --grid values.
        #[arg(long, value_name = "KEY=V1,V2,...")]
        grid: Vec<String>,
        /// Run each point with N particle seeds (particles.seed, seed + 1, ...), each in
        /// DIR/POINT/seed_SEED/; sweep.csv gives their mean, spread and standard error,
        /// DIR/runs.csv every run (an aggregating suspension's trajectories diverge, so one
        /// run's own error bar understates the uncertainty).
        #[arg(long, value_name = "N", default_value_t = 1)]
        seeds: u64,
        /// Output folder (created).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
        /// Override a config key for every run: KEY=VALUE, repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Remove a key the config file sets (dotted path), so its default applies or a
        /// --set gives it anew; repeatable.
        #[arg(long = "unset", value_name = "KEY")]
        unsets: Vec<String>,
        /// How the roles talk.
        #[arg(long, value_enum, default_value = "shm")]
        transport: Transport,
        /// Replace an earlier sweep in the output folder, all of it (its run folders too).
        #[arg(long, conflicts_with = "resume")]
        overwrite: bool,
        /// Continue the interrupted sweep in the output folder, given with the arguments it
        /// was started with: its finished runs are kept, an interrupted (or failed) run
        /// continues from its latest checkpoint, the others run. A run folder of another
        /// config, or another number of seeds, is refused.
        #[arg(long)]
        resume: bool,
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
        /// Fewer settings (about 25 s instead of a few minutes).
        #[arg(long)]
        quick: bool,
        /// Also compare the schemes on Table 1's agglomerated scene (758 particles, Ma = 1):
        /// the parallel scheme against the serial one with the same drag response, and both
        /// against the serial scheme at a quarter of the step, and the serial scheme with the
        /// DLVO forces every few particle steps against every step; 5 runs per seed, to
        /// strain 1 (0.2 with --quick); about 20 minutes a seed here.
        #[arg(long)]
        aggregating: bool,
        /// Seeds of the --aggregating comparison.
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(2..=20))]
        seeds: u64,
    },
    /// The stability stress suite: short runs of hard scenes, each of which must run stably
    /// or be refused up front; writes DIR/stress.md and DIR/stress.csv. With --bounds, the
    /// time-step bounds study instead: each bound's scene at steps up to several times it,
    /// the guards off; writes DIR/bounds.md and DIR/bounds.csv.
    Stress {
        /// Output folder (created).
        #[arg(long, default_value = "out/stress")]
        out: PathBuf,
        /// Run the time-step bounds study (about eight minutes) instead of the suite.
        #[arg(long)]
        bounds: bool,
        /// Change a config key in every scene: KEY=VALUE (dotted path), repeatable (e.g.
        /// coupling.scheme="parallel": the suite with the parallel scheme).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
    /// One table of finished or interrupted runs: the config keys that differ between
    /// them, eta_r with its error bar, caveats, status and wall time. A sweep's folder
    /// stands for its runs.
    Show {
        /// Run folders (or sweep folders).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
    },
    /// Write a run's time series and particle snapshots as CSV files into DIR/export/.
    Export {
        /// The run's folder (holding run.h5).
        dir: PathBuf,
    },
    /// Validate a config as `slurry run` would before its first step (exit 2 on what it
    /// would refuse), print the scene as it will run and warn of the caveats it will carry.
    Check {
        /// The config file (TOML).
        config: PathBuf,
        /// Override a config key: KEY=VALUE (dotted path), repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Remove a key the config file sets (dotted path), so its default applies or a
        /// --set gives it anew; repeatable.
        #[arg(long = "unset", value_name = "KEY")]
        unsets: Vec<String>,
        /// Also check this output folder as `slurry run --out DIR` would (refused if it
        /// holds results, unless --overwrite; its free space).
        #[arg(long)]
        out: Option<PathBuf>,
        /// With --out: the run would replace the results in it.
        #[arg(long, requires = "out")]
        overwrite: bool,
        /// How the roles would talk (which programs must exist).
        #[arg(long, value_enum, default_value = "shm")]
        transport: Transport,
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
            aggregating,
            seeds,
        } => ExitCode::from(slurry_bench::bench(
            &out,
            tolerance,
            quick,
            aggregating.then_some(slurry_bench::Aggregating {
                seeds,
                strain: if quick { 0.2 } else { 1.0 },
            }),
            &plot::pareto_plot,
        )),
        Cmd::Stress {
            out,
            sets,
            bounds: false,
        } => ExitCode::from(stress::stress(&out, &sets)),
        Cmd::Stress {
            out,
            sets,
            bounds: true,
        } => {
            if !sets.is_empty() {
                eprintln!("slurry: --bounds runs its own scenes and takes no --set");
                return ExitCode::from(EXIT_CONFIG);
            }
            ExitCode::from(bounds::bounds(&out))
        }
        Cmd::Show { dirs } => ExitCode::from(show::show(&dirs)),
        Cmd::Export { dir } => ExitCode::from(export::export(&dir)),
        Cmd::Check {
            config,
            sets,
            unsets,
            out,
            overwrite,
            transport,
        } => ExitCode::from(check::check(
            &config,
            &unsets,
            &sets,
            out.as_deref(),
            overwrite,
            transport,
        )),
        Cmd::Run {
            config,
            out,
            resume,
            record,
            overwrite,
            sets,
            unsets,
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
                (Some(dir), _) => run::run(
                    &dir.join("config.toml"),
                    &dir,
                    &run::NO_OVERRIDES,
                    &how,
                    true,
                ),
                (None, Some(config)) => {
                    let out = out.unwrap_or_else(|| PathBuf::from("out"));
                    let overrides = run::Overrides { unsets, sets };
                    run::run(&config, &out, &overrides, &how, false)
                }
                (None, None) => EXIT_CONFIG,
            })
        }
        Cmd::Sweep {
            config,
            vary,
            grid,
            seeds,
            out,
            sets,
            unsets,
            transport,
            overwrite,
            resume,
        } => ExitCode::from(sweep::sweep(
            &config,
            &vary,
            &grid,
            &out,
            &run::Overrides {
                unsets: unsets.clone(),
                sets,
            },
            transport,
            (overwrite, resume),
            seeds,
            |out, sets, start| {
                let how = run::How {
                    transport,
                    by_hand: Vec::new(),
                    record: false,
                    overwrite: start == sweep::RunStart::Again,
                };
                if start == sweep::RunStart::Resume {
                    return run::run(
                        &out.join("config.toml"),
                        out,
                        &run::NO_OVERRIDES,
                        &how,
                        true,
                    );
                }
                let overrides = run::Overrides {
                    unsets: unsets.clone(),
                    sets: sets.to_vec(),
                };
                run::run(&config, out, &overrides, &how, false)
            },
        )),
    }
}
