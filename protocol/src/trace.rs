//! The recorded trace of a run (`slurry run --record`): every message of the control and
//! data planes, in the order the coupler saw them, in `DIR/trace.bin`.
//!
//! Format: the 8 bytes `SLTRACE\0`, then a [`TraceHeader`], then [`Entry`] records until
//! the end of the file, each encoded with bincode 2.0.1 (standard config, through serde).
//! This module is the only user of bincode, and nothing here is on the hot path: the
//! coupler copies what it records from its taps on the data services after each step.
//! A trace cut short by a crash reads up to its last whole entry.

use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::messages::{Command, MessageHeader, ParticleKinematics, ParticleLoad, Status};

/// The first bytes of a trace file.
pub const TRACE_MAGIC: [u8; 8] = *b"SLTRACE\0";
/// Version of the trace layout; a trace of another version is refused.
pub const TRACE_VERSION: u32 = 1;

/// What a trace begins with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceHeader {
    /// [`TRACE_VERSION`] of the writer.
    pub trace_version: u32,
    /// The protocol version of the run.
    pub protocol_version: u32,
    /// The run id.
    pub run_id: String,
    /// The resolved config of the run (TOML), so a replay needs nothing else.
    pub config_toml: String,
}

/// Which solver a control message was for or from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    /// The particle solver.
    Dem,
    /// The fluid solver.
    Fluid,
}

/// One recorded message.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Entry {
    /// A command the coupler sent.
    Command {
        /// To whom.
        to: Side,
        /// The command (boxed: 1760 B, against 56 B for the header of a data entry).
        command: Box<Command>,
    },
    /// A status the coupler received.
    Status {
        /// From whom.
        from: Side,
        /// The status.
        status: Box<Status>,
    },
    /// The particle solver's data of one step.
    Kinematics {
        /// Its header.
        header: MessageHeader,
        /// Its records.
        records: Vec<ParticleKinematics>,
    },
    /// The fluid solver's data of one step.
    Loads {
        /// Its header.
        header: MessageHeader,
        /// Its records.
        records: Vec<ParticleLoad>,
    },
}

fn config() -> impl bincode::config::Config {
    bincode::config::standard()
}

/// Writes a trace.
#[derive(Debug)]
pub struct TraceWriter {
    out: BufWriter<std::fs::File>,
}

impl TraceWriter {
    /// Creates (truncates) `path` and writes the header.
    pub fn create(path: &Path, header: &TraceHeader) -> Result<Self, String> {
        let file = std::fs::File::create(path)
            .map_err(|e| format!("cannot create the trace {}: {e}", path.display()))?;
        let mut w = Self {
            out: BufWriter::new(file),
        };
        w.out
            .write_all(&TRACE_MAGIC)
            .map_err(|e| format!("writing the trace: {e}"))?;
        bincode::serde::encode_into_std_write(header, &mut w.out, config())
            .map_err(|e| format!("writing the trace header: {e}"))?;
        Ok(w)
    }

    /// Appends one entry.
    pub fn write(&mut self, entry: &Entry) -> Result<(), String> {
        bincode::serde::encode_into_std_write(entry, &mut self.out, config())
            .map(|_| ())
            .map_err(|e| format!("writing the trace: {e}"))
    }

    /// Flushes to disk.
    pub fn flush(&mut self) -> Result<(), String> {
        self.out
            .flush()
            .map_err(|e| format!("writing the trace: {e}"))
    }
}

/// A trace read back.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// Its header.
    pub header: TraceHeader,
    /// Its entries in order.
    pub entries: Vec<Entry>,
    /// True if the file ended inside an entry (the run was killed while recording).
    pub truncated: bool,
}

/// Reads the trace at `path`; the error says what is wrong with it.
pub fn read(path: &Path) -> Result<Trace, String> {
    let file = std::fs::File::open(path)
        .map_err(|e| format!("cannot open the trace {}: {e}", path.display()))?;
    let mut r = BufReader::new(file);
    let mut magic = [0u8; 8];
    r.read_exact(&mut magic)
        .map_err(|e| format!("{}: not a trace ({e})", path.display()))?;
    if magic != TRACE_MAGIC {
        return Err(format!(
            "{}: not a slurry trace (it does not start with SLTRACE)",
            path.display()
        ));
    }
    let header: TraceHeader = bincode::serde::decode_from_std_read(&mut r, config())
        .map_err(|e| format!("{}: unreadable trace header: {e}", path.display()))?;
    if header.trace_version != TRACE_VERSION {
        return Err(format!(
            "{}: trace version {}, this program reads version {TRACE_VERSION}",
            path.display(),
            header.trace_version
        ));
    }
    let mut entries = Vec::new();
    let mut truncated = false;
    loop {
        let at_end = r
            .fill_buf()
            .map_err(|e| format!("reading {}: {e}", path.display()))?
            .is_empty();
        if at_end {
            break;
        }
        match bincode::serde::decode_from_std_read::<Entry, _, _>(&mut r, config()) {
            Ok(e) => entries.push(e),
            Err(_) => {
                truncated = true;
                break;
            }
        }
    }
    Ok(Trace {
        header,
        entries,
        truncated,
    })
}

/// Writes `trace` to `path` (tools and tests that edit a trace).
pub fn write(path: &Path, trace: &Trace) -> Result<(), String> {
    let mut w = TraceWriter::create(path, &trace.header)?;
    for e in &trace.entries {
        w.write(e)?;
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_round_trip_and_a_cut_trace_reads_to_its_last_whole_entry() {
        let dir = std::env::temp_dir().join(format!("slurry-trace-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("trace.bin");
        let header = TraceHeader {
            trace_version: TRACE_VERSION,
            protocol_version: crate::messages::PROTOCOL_VERSION,
            run_id: "0123456789ab".into(),
            config_toml: "[domain]\n".into(),
        };
        let mut command = Command {
            kind: 2,
            step: 7,
            time: 6.3e-9,
            ..Command::default()
        };
        command.path = crate::messages::Text::new("/some/where");
        let entries = vec![
            Entry::Command {
                to: Side::Fluid,
                command: Box::new(command),
            },
            Entry::Loads {
                header: MessageHeader {
                    step: 7,
                    count: 1,
                    ..MessageHeader::default()
                },
                records: vec![ParticleLoad {
                    id: 0,
                    force: [1e-12, -0.0, f64::MIN_POSITIVE],
                    torque: [0.0; 3],
                }],
            },
        ];
        let trace = Trace {
            header,
            entries,
            truncated: false,
        };
        write(&path, &trace).unwrap();
        assert_eq!(read(&path).unwrap(), trace);
        // Cut inside the last entry.
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 5]).unwrap();
        let cut = read(&path).unwrap();
        assert!(cut.truncated);
        assert_eq!(cut.entries, trace.entries[..1]);
        std::fs::write(&path, b"not a trace at all").unwrap();
        assert!(read(&path).unwrap_err().contains("not a slurry trace"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
