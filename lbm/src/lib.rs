//! A second, independent fluid solver for slurry-cosim: lattice Boltzmann,
//! D3Q19 with the two-relaxation-time collision (Ginzburg 2008), Guo forcing, moving-wall
//! halfway bounce-back for the Couette walls, and its own particle coupling: partially
//! saturated cells (Noble & Torczynski 1998). It shares nothing with the DNS (`fluid`)
//! but the protocol: the program `fluid-lbm` speaks `docs/protocol.md` and passes
//! `slurry conformance`; a run uses it with `coupling.fluid_program = "fluid-lbm"`.
//!
//! - [`lattice`]: velocities, weights, equilibrium;
//! - [`solver`]: the lattice and its step, walls, particles, loads, diagnostics;
//! - [`process`]: the protocol side (`fluid-lbm --connect`, `run`, `--replay`).
//!
//! Units: the solver works in lattice units (dx = dt = 1) and converts at its surface;
//! everything it reports is SI. Each fluid step of the coupler is `n` lattice steps, with `n`
//! chosen so that tau+ is near 1 (`process::lattice_steps`).

// Component loops index several arrays with the same lattice indices (c_q, the moments, the
// force); iterator rewrites would obscure the formulas.
#![allow(clippy::needless_range_loop)]

pub mod lattice;
pub mod process;
pub mod solver;

pub use solver::{LbmParams, LbmSolver, Load, Particle};
