//! Discrete element particle solver: spheres with Cundall-Strack contacts, friction and DLVO forces (paper section 3, eqs. 1, 2, 6, 7; Table 1).
//!
//! Stages, one per file, in the order of a step ([`DemSolver::step`]):
//! [`integrator`] (velocity Verlet half kick, drift), [`neighbour`] (cell list + Verlet skin),
//! [`contact`] (linear spring-dashpot, tangential history, Coulomb; pairs and walls evaluated
//! in the vector units by `contact_lanes.rs`, the same bits), [`rolling`] (optional
//! rolling and twisting resistance of bonded pairs), [`walls`] (moving plane
//! walls), [`dlvo`] (van der Waals + double layer), [`drag`] (optional Stokes closure),
//! [`integrator`] (half kick), [`lubrication`] (optional correction of the unresolved gaps,
//! implicit). [`diagnostics`] and [`stability`] inspect the state;
//! [`arrangement`] makes initial placements. All quantities are SI.

// Index loops over the 3 components and over particle arrays mirror the formulas; force
// kernels take the structure-of-arrays slices explicitly rather than bundling them.
#![allow(clippy::needless_range_loop, clippy::too_many_arguments)]

pub mod arrangement;
mod checkpoint;
pub mod contact;
mod contact_lanes;
mod crew;
pub mod diagnostics;
pub mod dlvo;
pub mod drag;
pub mod error;
pub mod geometry;
pub mod integrator;
pub mod lubrication;
mod lubrication_pairs;
pub mod neighbour;
pub mod params;
pub mod particles;
pub mod rng;
pub mod rolling;
pub mod settings;
pub mod stability;
pub mod timers;
pub mod vec3;
pub mod walls;

pub use contact_lanes::Level as ContactLevel;
pub use diagnostics::DemDiagnostics;
pub use dlvo::Dlvo;
pub use error::DemError;
pub use integrator::DemSolver;
pub use params::{
    ContactParams, DemParams, DlvoInterval, DlvoParams, LubricationParams, StokesDrag,
};
pub use particles::Particles;
pub use stability::StabilityReport;
pub use timers::StageTimers;
