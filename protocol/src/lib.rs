//! `slurry-protocol`: all a solver needs to take part in a slurry-cosim run.
//!
//! - [`messages`]: the `#[repr(C)]` zero-copy message types and the protocol version
//!   (re-exported at the crate root);
//! - [`link`]: the endpoints of each role over iceoryx2 (shared memory between
//!   processes, or the in-process `local` service for threads);
//! - [`wait`]: spin-then-block waiting with liveness checks;
//! - [`serve`]: the solver side of the step sequence ([`serve::SolverSide`], [`serve::serve`]);
//! - [`run_id`]: the run id that names a run's services, and the clean-up of crashed runs;
//! - with the `record` feature, [`trace`] and [`replay`]: the recorded messages of a run,
//!   and one solver replayed alone against them.
//!
//! `docs/protocol.md` gives the byte layout and the step sequence for solvers written in
//! other languages; `examples/stokes-fluid` is a complete fluid program built on this
//! crate alone.

pub mod error;
pub mod link;
pub mod messages;
#[cfg(feature = "record")]
pub mod replay;
pub mod run_id;
pub mod serve;
#[cfg(feature = "record")]
pub mod trace;
pub mod wait;

pub use error::LinkError;
pub use messages::*;
pub use run_id::RunId;
