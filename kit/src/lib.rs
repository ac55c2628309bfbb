//! `slurry-kit`: what the solver programs of slurry-cosim share beyond the protocol.
//!
//! - [`program`]: the `main` of a solver program (`--connect RUN_ID`, `run CONFIG --out
//!   DIR`, `--replay TRACE`);
//! - [`settings`]: the error and range checks every config section shares;
//! - [`checkpoint`]: the atomic checkpoint layout and the state files of the three roles;
//! - [`steplog`]: a solver program's log of its settings and step statistics;
//! - [`output`], [`xdmf`]: HDF5 output in the layout of `docs/config.md` § Outputs, and
//!   its ParaView index;
//! - [`unguarded`]: the switch with which the time-step bounds study runs past them.

pub mod checkpoint;
pub mod output;
pub mod program;
pub mod settings;
pub mod steplog;
pub mod unguarded;
pub mod xdmf;
