//! Staggered-grid DNS of the incompressible Navier-Stokes equations (paper section 3,
//! eqs. 3-5) for the fluid half of the slurry co-simulation.
//!
//! - Uniform MAC grid ([`Grid`]), second-order central differences, constant density and
//!   viscosity; periodic in x and z, walls (plane Couette, each with its own x-velocity) or
//!   periodic in y; optional uniform body force.
//! - Time: Adams-Bashforth 2 for advection; viscous term Crank-Nicolson (default) or AB2;
//!   SMAC projection ([`FluidSolver::step`]).
//! - Direct solvers ([`spectral`]): FFTs in the periodic directions, tridiagonal in y with
//!   walls, for the pressure Poisson and the Crank-Nicolson Helmholtz problems.
//!
//! Stage order of a step (one file each): `predict` (advection, explicit viscous increment),
//! an optional [`ForcingStage`] on the explicit predictor, `predict` again (the
//! Crank-Nicolson solve with the forcing in its right-hand side), `poisson`, `correct`,
//! `boundary`; then diagnostics.
//!
//! Resolved particles: [`Kajishima2001Ibm`] (body-force IBM, paper section 3) with the solid
//! fraction of [`solid_fraction`] and the stresslet of [`stresslet`]. The lubrication of
//! the gaps the grid does not resolve is the particle solver's (`dem::lubrication`).
// Stencil code indexes several arrays with the same grid indices; iterator rewrites would
// obscure the formulas.
#![allow(clippy::needless_range_loop)]

pub mod band_prefetch;
mod boundary;
mod checkpoint;
mod correct;
mod diagnostics;
mod error;
mod forcing;
mod grid;
pub mod hooks;
pub mod kajishima2001_ibm;
mod kernel;
mod non_finite;
pub mod operators;
mod params;
mod poisson;
mod predict;
pub mod scenes;
pub mod settings;
pub mod simd;
pub mod solid_fraction;
mod solver;
pub mod spectral;
mod step;
pub mod stresslet;
#[cfg(test)]
mod testing;
mod timers;

pub use band_prefetch::{BandPrefetch, PrefetchHooks};
pub use diagnostics::{
    ApparentScratch, MAX_CFL, MAX_DIFFUSION_NUMBER_AB2, StabilityLimits, StepDiagnostics,
};
pub use error::FluidError;
pub use forcing::{ForcingStage, VelocityMut};
pub use grid::{Component, Grid};
pub use hooks::{NoHooks, StepHooks};
pub use kajishima2001_ibm::{
    BandLead, HydroLoad, IbmParams, Kajishima2001Ibm, OverlappingBands, Sphere,
};
pub use non_finite::NonFinite;
pub use params::{FluidParams, ViscousScheme, YBoundary};
pub use solid_fraction::{BandPoint, SolidFraction};
pub use solver::FluidSolver;
pub use timers::StageTimers;
