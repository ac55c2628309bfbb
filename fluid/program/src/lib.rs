//! The fluid solver as a program: one role of a coupled run (`fluid --connect RUN_ID`) and alone (`fluid run CONFIG --out DIR`).
//!
//! [`process`] adapts the solver library (`fluid`) to the protocol
//! (`slurry_protocol::serve::SolverSide`) and builds it from the run's config
//! (`slurry_scene::config::Config`); [`threads`] holds its thread rules in a coupled run;
//! `src/main.rs` is the program.

pub mod process;
pub mod threads;
