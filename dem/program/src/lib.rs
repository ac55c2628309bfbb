//! The particle solver as a program: one role of a coupled run (`dem --connect RUN_ID`) and alone (`dem run CONFIG --out DIR`).
//!
//! [`process`] adapts the solver library (`dem`) to the protocol
//! (`slurry_protocol::serve::SolverSide`) and builds it from the run's config
//! (`slurry_scene::config::Config`); `src/main.rs` is the program.

pub mod process;
