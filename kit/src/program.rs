//! The command line shared by the solver programs (`dem`, `fluid`, and any
//! other solver built on this library): `--connect RUN_ID` joins a coupled
//! run (started by `slurry run`, or by hand under a debugger); `run CONFIG
//! --out DIR` runs the solver alone; `--replay TRACE` replays it alone against a
//! run recorded with `slurry run --record` ([`slurry_protocol::replay`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};

use slurry_protocol::RunId;
use slurry_protocol::error::LinkError;
use slurry_protocol::wait::WaitPolicy;

#[derive(Parser)]
struct Cli {
    /// Join the coupled run with this id (printed by `slurry run`).
    #[arg(long, value_name = "RUN_ID", conflicts_with = "command")]
    connect: Option<String>,
    /// Seconds to wait for the coupler of that run to exist.
    #[arg(long, default_value_t = 30.0)]
    connect_timeout: f64,
    /// Replay this solver alone against a trace (`slurry run --record` writes
    /// DIR/trace.bin): exit 0 if it reproduces the recording bitwise, 1 at the first
    /// difference (reported), 2 if the trace cannot be replayed.
    #[arg(long, value_name = "TRACE", conflicts_with_all = ["command", "connect"])]
    replay: Option<PathBuf>,
    /// Where a replay writes its output (default: beside the trace, replay-<program>).
    #[arg(long, value_name = "DIR", requires = "replay")]
    replay_out: Option<PathBuf>,
    #[command(subcommand)]
    command: Option<Cmd>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run this solver alone; writes DIR/run.h5.
    Run {
        /// The config file (TOML).
        config: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "out-solo")]
        out: PathBuf,
        /// Override a config key: KEY=VALUE, repeatable.
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
    },
}

/// What a solver program plugs into [`solver_main`]; `C` is the config it runs alone from.
pub struct SolverProgram<C> {
    /// Program name (for messages and `--help`).
    pub name: &'static str,
    /// One line for `--help`.
    pub about: &'static str,
    /// Joins a run over shared memory and serves it until Stop.
    pub connect: fn(&RunId, WaitPolicy, Duration) -> Result<(), LinkError>,
    /// Reads and checks the config file of a solo run with its `--set` overrides; an
    /// error exits 2.
    pub load: fn(&Path, &[String]) -> Result<C, String>,
    /// Runs alone: config, its path, the output folder; returns a summary line.
    pub alone: fn(&C, &Path, &Path) -> Result<String, String>,
    /// Replays the solver against a trace, writing into the folder given.
    pub replay: fn(
        &slurry_protocol::trace::Trace,
        &Path,
    ) -> Result<slurry_protocol::replay::Outcome, String>,
}

/// The `main` of a solver program. Exit codes: 0 done, 1 failed, 2 bad
/// arguments or config.
pub fn solver_main<C>(program: &SolverProgram<C>) -> ExitCode {
    use clap::{CommandFactory, FromArgMatches};
    let matches = Cli::command()
        .name(program.name)
        .about(program.about)
        .get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    let name = program.name;
    if let Some(trace_path) = cli.replay {
        let out = cli.replay_out.unwrap_or_else(|| {
            trace_path
                .parent()
                .unwrap_or(Path::new("."))
                .join(format!("replay-{name}"))
        });
        let trace = match slurry_protocol::trace::read(&trace_path) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("{name}: {e}");
                return ExitCode::from(2);
            }
        };
        return match (program.replay)(&trace, &out) {
            Ok(slurry_protocol::replay::Outcome::Match(line)) => {
                println!("{line}");
                ExitCode::SUCCESS
            }
            Ok(slurry_protocol::replay::Outcome::Diverged(what)) => {
                eprintln!("{name}: the replay differs from the recording at {what}");
                ExitCode::FAILURE
            }
            Err(e) => {
                eprintln!("{name}: cannot replay {}: {e}", trace_path.display());
                ExitCode::from(2)
            }
        };
    }
    match (cli.connect, cli.command) {
        (Some(id), _) => {
            let run = match RunId::parse(&id) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("{name}: {e}");
                    return ExitCode::from(2);
                }
            };
            let timeout = Duration::from_secs_f64(cli.connect_timeout.max(0.0));
            match (program.connect)(&run, WaitPolicy::default(), timeout) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => {
                    eprintln!("{name}: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        (None, Some(Cmd::Run { config, out, sets })) => {
            let c = match (program.load)(&config, &sets) {
                Ok(c) => c,
                Err(e) => {
                    eprintln!("{name}: {e}");
                    return ExitCode::from(2);
                }
            };
            match (program.alone)(&c, &config, &out) {
                Ok(line) => {
                    println!("{line}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("{name}: {e}");
                    ExitCode::FAILURE
                }
            }
        }
        (None, None) => {
            eprintln!(
                "{name}: give --connect RUN_ID, `run CONFIG --out DIR` or --replay TRACE (see {name} --help)"
            );
            ExitCode::from(2)
        }
    }
}
