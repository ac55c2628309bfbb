//! Errors of the coupling layer, each saying what failed, where, and what to do.

use std::fmt;

/// An error of the coupling layer (transport, peers, protocol).
#[derive(Debug, Clone, PartialEq)]
pub enum LinkError {
    /// A service speaks another protocol version than this program.
    VersionMismatch {
        /// The service's name.
        service: String,
        /// The version the existing service was created with.
        theirs: String,
        /// The version this program speaks.
        ours: u32,
    },
    /// A peer process or thread is gone.
    PeerDied {
        /// Which peer ("dem", "fluid", "coupler").
        role: String,
        /// What is known: exit status, signal, last status.
        detail: String,
    },
    /// Waited too long for something.
    Timeout {
        /// What was awaited.
        what: String,
        /// How long, s.
        seconds: f64,
    },
    /// iceoryx2 refused an operation.
    Transport {
        /// What was being done.
        context: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// A message broke the protocol (wrong kind, step, count).
    Protocol(String),
    /// A peer reported an error status.
    Remote {
        /// Which peer.
        role: String,
        /// Its error text.
        text: String,
    },
    /// Wrong use (bad run id, bad arguments).
    Usage(String),
    /// A termination request (Ctrl-C, SIGTERM) arrived.
    Interrupted,
    /// A checkpoint could not be written.
    Checkpoint(String),
}

impl LinkError {
    /// Wraps an iceoryx2 error with its context.
    pub fn iox(context: &str, e: impl fmt::Debug) -> Self {
        Self::Transport {
            context: context.to_owned(),
            detail: format!("{e:?}"),
        }
    }
}

impl fmt::Display for LinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::VersionMismatch {
                service,
                theirs,
                ours,
            } => write!(
                f,
                "protocol version mismatch on service '{service}': it speaks protocol version {theirs}, \
                 this program speaks version {ours}; use solver programs built from the same release as the coupler"
            ),
            Self::PeerDied { role, detail } => write!(f, "the {role} solver died: {detail}"),
            Self::Timeout { what, seconds } => {
                write!(f, "timed out after {seconds:.1} s waiting for {what}")
            }
            Self::Transport { context, detail } => {
                write!(f, "shared-memory transport failed ({context}): {detail}")
            }
            Self::Protocol(s) => write!(f, "protocol error: {s}"),
            Self::Remote { role, text } => write!(f, "the {role} solver reported an error: {text}"),
            Self::Usage(s) => f.write_str(s),
            Self::Interrupted => f.write_str("interrupted by a termination request"),
            Self::Checkpoint(s) => write!(f, "checkpoint failed: {s}"),
        }
    }
}

impl std::error::Error for LinkError {}
