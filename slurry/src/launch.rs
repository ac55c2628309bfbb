//! Starting the solvers (child processes or threads) and watching them.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::driver::Peers;
use slurry_protocol::LinkError;
use slurry_protocol::link::Role;
use slurry_scene::config::Config;

/// SIGINT / SIGTERM received so far.
pub static SIGNALS: AtomicU32 = AtomicU32::new(0);

/// How long a first termination request waits for the step in flight to end (and the
/// checkpoint after it) before the run is stopped without one.
const GRACE: Duration = Duration::from_secs(30);

extern "C" fn on_signal(_: libc::c_int) {
    SIGNALS.fetch_add(1, Ordering::SeqCst);
}

/// Routes SIGINT and SIGTERM to [`SIGNALS`]: the first makes the loop checkpoint after the
/// step in flight and stop all three roles cleanly; a second stops at once.
pub fn install_signal_handlers() {
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Where the solver roles of a run come from.
pub enum Programs {
    /// Processes of these programs: particles, fluid (`--transport shm`).
    Processes(PathBuf, PathBuf),
    /// Threads of this process running the built-in particle solver and this fluid
    /// solver (`--transport local`).
    Threads(BuiltInFluid),
}

/// The fluid solvers built into `slurry`, which `--transport local` can run as threads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BuiltInFluid {
    /// The DNS (`fluid`).
    Dns,
    /// The lattice Boltzmann solver (`fluid-lbm`).
    Lbm,
}

impl BuiltInFluid {
    /// The program this solver is built as.
    pub fn program(self) -> &'static str {
        match self {
            Self::Dns => "fluid",
            Self::Lbm => "fluid-lbm",
        }
    }
}

/// The solvers `--transport local` runs for a config: the programs it names must be the
/// built-in ones (by name, as `find_program` finds them beside `slurry`), since a thread
/// cannot run another program. The error names the key and what to do.
pub fn built_in_threads(config: &Config) -> Result<Programs, String> {
    let refuse = |key: &str, name: &str, built_in: &str| {
        format!(
            "{key} = '{name}': --transport local runs the solvers built into slurry as threads \
             ({built_in}) and cannot run another program; use --transport shm (the default) for it"
        )
    };
    let dem = &config.coupling.dem_program;
    if dem != "dem" && !slurry_scene::analysis::particle_process(config).skipped {
        return Err(refuse("coupling.dem_program", dem, "dem"));
    }
    let fluid = &config.coupling.fluid_program;
    [BuiltInFluid::Dns, BuiltInFluid::Lbm]
        .into_iter()
        .find(|b| b.program() == fluid)
        .map(Programs::Threads)
        .ok_or_else(|| refuse("coupling.fluid_program", fluid, "fluid, fluid-lbm"))
}

/// Finds a solver program: a path if it contains '/', else beside this
/// executable, else on PATH.
pub fn find_program(name: &str, key: &str) -> Result<PathBuf, String> {
    if name.contains('/') {
        let p = PathBuf::from(name);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(format!("{key} = '{name}': no such file"))
        };
    }
    let beside = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(|d| d.join(name)));
    if let Some(p) = beside.as_ref().filter(|p| p.is_file()) {
        return Ok(p.clone());
    }
    if let Some(path) = std::env::var_os("PATH") {
        for dir in std::env::split_paths(&path) {
            let p = dir.join(name);
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    Err(format!(
        "{key} = '{name}': program not found beside slurry ({}) nor on PATH; build it with `make build` or give a path",
        beside
            .as_ref()
            .and_then(|p| p.parent())
            .map(|d| d.display().to_string())
            .unwrap_or_default()
    ))
}

/// One solver as the coupler sees it.
pub enum Solver {
    /// A child process, its output going to a log file.
    Process {
        /// The child.
        child: Child,
        /// Its log file.
        log: PathBuf,
    },
    /// A thread of this process (`--transport local`).
    Thread(Option<JoinHandle<Result<(), String>>>),
    /// Started by hand (`--connect`); watched through iceoryx2's node list.
    ByHand {
        /// Whether its node has been seen alive.
        seen: bool,
    },
}

/// Tells whether a role's node is alive (`Err` if it died).
pub type NodeCheck = Box<dyn FnMut(Role) -> Result<bool, LinkError>>;

/// The two solvers of a run.
pub struct Solvers {
    /// The particle solver.
    pub dem: Solver,
    /// The fluid solver.
    pub fluid: Solver,
    /// Node checker for solvers started by hand.
    pub by_hand: Option<NodeCheck>,
    /// Whether the run has reached its Stop (a clean exit is then expected).
    pub stopping: bool,
    /// When the first termination request was seen.
    pub interrupted_at: Option<Instant>,
}

/// Spawns `program --connect RUN_ID` with its output in `log`, in its own
/// process group (a terminal Ctrl-C reaches only the coupler, which stops the
/// solvers cleanly), ignoring SIGTERM and SIGINT (the coupler's to act on), and
/// killed if the coupler dies.
pub fn spawn(program: &Path, run: &str, log: &Path) -> Result<Solver, String> {
    use std::os::unix::process::CommandExt;
    let out = File::create(log).map_err(|e| format!("cannot create {}: {e}", log.display()))?;
    let err = out.try_clone().map_err(|e| e.to_string())?;
    let mut cmd = Command::new(program);
    cmd.arg("--connect")
        .arg(run)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .process_group(0);
    // SAFETY: prctl and signal are async-signal-safe; they run in the child before exec.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            // A termination request for the whole job (a batch system's SIGTERM to every
            // process, a Ctrl-C to the group) is the coupler's to handle: it checkpoints
            // and stops the solvers in order. Ignored dispositions survive exec.
            libc::signal(libc::SIGTERM, libc::SIG_IGN);
            libc::signal(libc::SIGINT, libc::SIG_IGN);
            Ok(())
        });
    }
    let child = cmd
        .spawn()
        .map_err(|e| format!("cannot start {}: {e}", program.display()))?;
    Ok(Solver::Process {
        child,
        log: log.to_owned(),
    })
}

fn log_tail(log: &Path) -> String {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let tail = &lines[lines.len().saturating_sub(3)..];
    if tail.is_empty() {
        String::new()
    } else {
        format!(
            "; its last output ({}): {}",
            log.display(),
            tail.join(" | ")
        )
    }
}

fn describe_exit(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = status.signal() {
        let name = match sig {
            libc::SIGKILL => "SIGKILL",
            libc::SIGTERM => "SIGTERM",
            libc::SIGSEGV => "SIGSEGV",
            libc::SIGABRT => "SIGABRT",
            libc::SIGBUS => "SIGBUS",
            libc::SIGINT => "SIGINT",
            _ => "signal",
        };
        format!("killed by signal {sig} ({name})")
    } else {
        format!("exited with code {}", status.code().unwrap_or(-1))
    }
}

impl Solver {
    fn check(
        &mut self,
        role: Role,
        stopping: bool,
        by_hand: &mut Option<NodeCheck>,
    ) -> Result<(), LinkError> {
        match self {
            Solver::Process { child, log } => match child.try_wait() {
                Ok(Some(status)) if !(stopping && status.success()) => Err(LinkError::PeerDied {
                    role: role.name().into(),
                    detail: format!("its process {}{}", describe_exit(status), log_tail(log)),
                }),
                _ => Ok(()),
            },
            Solver::Thread(handle) => {
                if handle.as_ref().is_some_and(|h| h.is_finished()) && !stopping {
                    let detail = match handle.take().map(|h| h.join()) {
                        Some(Ok(Err(e))) => format!("its thread ended: {e}"),
                        Some(Ok(Ok(()))) => "its thread ended early".into(),
                        Some(Err(_)) => "its thread panicked".into(),
                        None => "its thread is gone".into(),
                    };
                    return Err(LinkError::PeerDied {
                        role: role.name().into(),
                        detail,
                    });
                }
                Ok(())
            }
            Solver::ByHand { seen } => {
                if let Some(f) = by_hand.as_mut() {
                    let alive = f(role)?;
                    if *seen && !alive && !stopping {
                        return Err(LinkError::PeerDied {
                            role: role.name().into(),
                            detail: "the program started by hand is no longer running".into(),
                        });
                    }
                    *seen |= alive;
                }
                Ok(())
            }
        }
    }

    /// Waits up to `grace` for the solver to end, then kills it.
    pub fn finish(&mut self, grace: Duration) -> Option<String> {
        match self {
            Solver::Process { child, .. } => {
                let start = Instant::now();
                loop {
                    if let Ok(Some(status)) = child.try_wait() {
                        return (!status.success()).then(|| describe_exit(status));
                    }
                    if start.elapsed() > grace {
                        let _ = child.kill();
                        let _ = child.wait();
                        return Some("did not exit; killed".into());
                    }
                    std::thread::sleep(Duration::from_millis(10));
                }
            }
            Solver::Thread(handle) => {
                let start = Instant::now();
                while handle.as_ref().is_some_and(|h| !h.is_finished()) && start.elapsed() < grace {
                    std::thread::sleep(Duration::from_millis(10));
                }
                match handle.take() {
                    Some(h) if h.is_finished() => match h.join() {
                        Ok(Ok(())) => None,
                        Ok(Err(e)) => Some(e),
                        Err(_) => Some("panicked".into()),
                    },
                    Some(_) => Some("did not end in time (thread left running)".into()),
                    None => None,
                }
            }
            Solver::ByHand { .. } => None,
        }
    }
}

impl Peers for Solvers {
    fn check(&mut self) -> Result<(), LinkError> {
        let signals = SIGNALS.load(Ordering::SeqCst);
        if signals >= 2
            || (signals == 1
                && self.interrupted()
                && self.interrupted_at.is_some_and(|t| t.elapsed() > GRACE))
        {
            return Err(LinkError::Interrupted);
        }
        self.dem
            .check(Role::Dem, self.stopping, &mut self.by_hand)?;
        self.fluid
            .check(Role::Fluid, self.stopping, &mut self.by_hand)
    }

    fn interrupted(&mut self) -> bool {
        if SIGNALS.load(Ordering::SeqCst) == 0 {
            return false;
        }
        self.interrupted_at.get_or_insert_with(Instant::now);
        true
    }

    fn stopping(&mut self) {
        self.stopping = true;
    }
}
