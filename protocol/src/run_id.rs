//! Run ids: the unique name of one coupled run, and everything named after it
//! (iceoryx2 services, the shared-memory prefix, the iceoryx2 root folder).

use std::path::PathBuf;

use iceoryx2::config::Config;
use iceoryx2::prelude::{FileName, Path, SemanticString, ServiceName};

use crate::error::LinkError;

/// Number of hex digits of a run id.
const RUN_ID_DIGITS: usize = 12;

/// Folder under which each run's iceoryx2 root folder (node and service files) lives.
pub const IOX_ROOT: &str = "/tmp/slurry-iox2";

/// Folder of POSIX shared memory on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// The unique id of one run: 12 lowercase hex digits. Two runs on one machine
/// never share a service, a shared-memory segment or a node file.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunId {
    hex: String,
}

impl RunId {
    /// A fresh id from the clock, the process id and a counter.
    pub fn generate() -> Self {
        use std::sync::atomic::{AtomicU64, Ordering};
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        let seed = nanos
            ^ (u64::from(std::process::id()) << 32)
            ^ COUNTER
                .fetch_add(1, Ordering::Relaxed)
                .wrapping_mul(0x9E37_79B9_7F4A_7C15);
        // SplitMix64 finaliser: spreads the bits of the seed over the id.
        let mut z = seed.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        Self {
            hex: format!("{:012x}", z & 0xFFFF_FFFF_FFFF),
        }
    }

    /// Parses an id as printed by the coupler (`--connect RUN_ID`).
    pub fn parse(s: &str) -> Result<Self, LinkError> {
        let ok = s.len() == RUN_ID_DIGITS
            && s.bytes()
                .all(|b| b.is_ascii_digit() || (b'a'..=b'f').contains(&b));
        if ok {
            Ok(Self { hex: s.to_owned() })
        } else {
            Err(LinkError::Usage(format!(
                "run id '{s}' is not valid: it is {RUN_ID_DIGITS} lowercase hex digits, as printed by `slurry run`"
            )))
        }
    }

    /// The id as text.
    pub fn as_str(&self) -> &str {
        &self.hex
    }

    /// The id as a number (carried in every message header).
    pub fn value(&self) -> u64 {
        u64::from_str_radix(&self.hex, 16).unwrap_or(0)
    }

    /// Prefix of every shared-memory object of this run in `/dev/shm`.
    pub fn shm_prefix(&self) -> String {
        format!("slurry_{}_", self.hex)
    }

    /// The iceoryx2 root folder of this run (node and service description files).
    pub fn iox_root(&self) -> PathBuf {
        PathBuf::from(IOX_ROOT).join(&self.hex)
    }

    /// The iceoryx2 configuration of this run: its own prefix and root folder,
    /// so its resources are isolated from every other run and easy to remove.
    pub fn iceoryx_config(&self) -> Result<Config, LinkError> {
        let mut config = Config::default();
        config.global.prefix = FileName::new(self.shm_prefix().as_bytes())
            .map_err(|e| LinkError::iox("run prefix", e))?;
        let root = format!("{}/", self.iox_root().display());
        config.global.set_root_path(
            &Path::new(root.as_bytes()).map_err(|e| LinkError::iox("run root path", e))?,
        );
        Ok(config)
    }

    /// The iceoryx2 name of one service of this run, e.g. `slurry/<id>/kinematics`.
    pub fn service_name(&self, what: &str) -> Result<ServiceName, LinkError> {
        ServiceName::new(&format!("slurry/{}/{what}", self.hex))
            .map_err(|e| LinkError::iox("service name", e))
    }

    /// Files of this run left in `/dev/shm` and its iceoryx2 root folder, if any.
    pub fn leftovers(&self) -> Vec<PathBuf> {
        let prefix = self.shm_prefix();
        let mut found: Vec<PathBuf> = std::fs::read_dir(SHM_DIR)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
            .map(|e| e.path())
            .collect();
        let root = self.iox_root();
        if root.exists() {
            found.push(root);
        }
        found
    }

    /// Removes every leftover of this run (after all its nodes are gone).
    /// Returns how many entries were removed.
    pub fn remove_leftovers(&self) -> usize {
        let mut removed = 0;
        for path in self.leftovers() {
            let ok = if path.is_dir() {
                std::fs::remove_dir_all(&path).is_ok()
            } else {
                std::fs::remove_file(&path).is_ok()
            };
            removed += usize::from(ok);
        }
        removed
    }
}

impl std::fmt::Display for RunId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.hex)
    }
}

/// Removes the leftovers of runs whose processes are all gone (crashed runs):
/// a run folder under [`IOX_ROOT`] counts as stale when no process named in
/// its node files is alive. Returns the ids cleaned.
pub fn remove_stale_runs() -> Vec<String> {
    let mut cleaned = Vec::new();
    let Ok(entries) = std::fs::read_dir(IOX_ROOT) else {
        return cleaned;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let Ok(id) = RunId::parse(&name) else {
            continue;
        };
        let pid_file = entry.path().join("pids");
        let alive = std::fs::read_to_string(&pid_file)
            .map(|s| {
                let pids: Vec<i32> = s
                    .split_whitespace()
                    .filter_map(|p| p.parse::<i32>().ok())
                    .collect();
                // An empty file is being written right now ([`register_pid`] creates it,
                // then writes the pid): keep it, unless it stayed empty for a minute (its
                // run died in between).
                if pids.is_empty() {
                    std::fs::metadata(&pid_file)
                        .and_then(|m| m.modified())
                        .ok()
                        .and_then(|t| t.elapsed().ok())
                        .is_none_or(|age| age < std::time::Duration::from_secs(60))
                } else {
                    pids.into_iter().any(process_alive)
                }
            })
            // A run without a pid file yet is being set up right now: keep it.
            .unwrap_or(true);
        if !alive {
            id.remove_leftovers();
            cleaned.push(name);
        }
    }
    cleaned
}

/// Records `pid` as one of the processes of `run` (read by [`remove_stale_runs`]).
pub fn register_pid(run: &RunId, pid: u32) {
    use std::io::Write;
    let dir = run.iox_root();
    let _ = std::fs::create_dir_all(&dir);
    if let Ok(mut f) = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join("pids"))
    {
        let _ = writeln!(f, "{pid}");
    }
}

/// Whether a process with this pid exists and is not a zombie. A solver orphaned by a
/// killed coupler stays a zombie where nobody reaps it (PID 1 of many containers does
/// not): it holds nothing, so its run's memory counts as stale.
pub fn process_alive(pid: i32) -> bool {
    // SAFETY: kill with signal 0 only checks for existence and permission.
    let r = unsafe { libc::kill(pid, 0) };
    let exists = r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM);
    exists && !is_zombie(pid)
}

/// Whether `/proc` shows the process as a zombie (state Z) or dead (X).
fn is_zombie(pid: i32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|stat| {
            // The state follows the command name in parentheses, which may hold spaces.
            stat.rsplit_once(')')
                .and_then(|(_, rest)| rest.split_whitespace().next().map(|s| s == "Z" || s == "X"))
        })
        .unwrap_or(false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_ids_parse_and_differ() {
        let a = RunId::generate();
        let b = RunId::generate();
        assert_ne!(a, b);
        assert_eq!(RunId::parse(a.as_str()).unwrap(), a);
        assert_eq!(a.value(), u64::from_str_radix(a.as_str(), 16).unwrap());
    }

    /// A run folder whose recorded processes are all gone is removed with
    /// its shared memory; one with a live process is kept.
    #[test]
    fn stale_runs_are_removed_live_ones_kept() {
        let dead = RunId::generate();
        let live = RunId::generate();
        // pid 0x7fff_fff0 does not exist on Linux (pid_max <= 2^22).
        register_pid(&dead, 0x7fff_fff0);
        register_pid(&live, std::process::id());
        // A pid file created but not yet written: a run being set up, kept.
        let starting = RunId::generate();
        std::fs::create_dir_all(starting.iox_root()).unwrap();
        std::fs::write(starting.iox_root().join("pids"), "").unwrap();
        let shm = std::path::Path::new(SHM_DIR).join(format!("{}test", dead.shm_prefix()));
        std::fs::write(&shm, b"x").unwrap();
        let cleaned = remove_stale_runs();
        assert!(cleaned.contains(&dead.as_str().to_owned()), "{cleaned:?}");
        assert!(!cleaned.contains(&live.as_str().to_owned()));
        assert!(!cleaned.contains(&starting.as_str().to_owned()));
        assert!(dead.leftovers().is_empty(), "{:?}", dead.leftovers());
        assert!(live.iox_root().exists() && starting.iox_root().exists());
        live.remove_leftovers();
        starting.remove_leftovers();
    }

    #[test]
    fn bad_ids_are_refused() {
        for bad in ["", "xyz", "ABCDEF012345", "0123456789abc", "../../etc/pa"] {
            assert!(RunId::parse(bad).is_err(), "{bad}");
        }
    }
}
