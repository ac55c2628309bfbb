//! The coupling library of slurry-cosim: the only code the particle solver
//! (`dem`), the fluid solver (`fluid`) and the coupler (`slurry`) share.
//!
//! - [`protocol`]: the `#[repr(C)]` zero-copy message types and the protocol version;
//! - [`link`]: the endpoints of each role over iceoryx2 (shared memory between
//!   processes, or the in-process `local` service for threads);
//! - [`wait`]: spin-then-block waiting with liveness checks;
//! - [`serve`]: the solver side of the step sequence;
//! - [`driver`]: the coupler's time loop;
//! - [`config`], [`plan`]: the TOML config, its checks, and what it resolves to;
//! - [`output`], [`xdmf`]: HDF5 output in the layout of DESIGN.md §6, and its ParaView index;
//! - [`rheology`]: apparent viscosity with a block-averaged error;
//! - [`checkpoint`]: the atomic checkpoint layout and the state files of the three roles.
//! - [`trace`], [`replay`]: the recorded messages of a run, and one solver replayed alone against them.

pub mod analysis;
pub mod checkpoint;
pub mod config;
pub mod driver;
pub mod empirical;
pub mod error;
pub mod link;
pub mod output;
pub mod plan;
pub mod program;
pub mod protocol;
pub mod replay;
pub mod rheology;
pub mod run_id;
pub mod serve;
pub mod trace;
pub mod wait;
pub mod xdmf;

pub use error::LinkError;
pub use run_id::RunId;
