//! Errors of the fluid solver.

use std::fmt;

/// What went wrong in the fluid solver.
#[derive(Debug, Clone, PartialEq)]
pub enum FluidError {
    /// The parameters are not usable; the message says which one and why.
    InvalidParams(String),
    /// The time step is not a finite positive number of seconds.
    InvalidTimeStep(f64),
    /// The time step breaks a stability bound; nothing was advanced.
    UnstableTimeStep {
        /// Which bound, in words.
        bound: &'static str,
        /// The requested time step, s.
        dt: f64,
        /// The largest time step this bound allows, s.
        max_stable_dt: f64,
    },
    /// The solution became non-finite; the state is no longer usable.
    Diverged {
        /// Simulated time at the end of the failed step, s.
        time: f64,
        /// The stage and cell where it first shows (None if no array holds it).
        at: Option<crate::non_finite::NonFinite>,
    },
}

impl fmt::Display for FluidError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidParams(msg) => write!(f, "invalid fluid parameters: {msg}"),
            Self::InvalidTimeStep(dt) => {
                write!(f, "fluid time step must be finite and > 0 s, got {dt:e} s")
            }
            Self::UnstableTimeStep {
                bound,
                dt,
                max_stable_dt,
            } => write!(
                f,
                "fluid time step {dt:e} s breaks the {bound} bound; the largest stable time step is {max_stable_dt:e} s"
            ),
            Self::Diverged { time, at: None } => write!(
                f,
                "fluid solution became non-finite at t = {time:e} s (diverged)"
            ),
            Self::Diverged { time, at: Some(a) } => write!(
                f,
                "fluid solution became non-finite at t = {time:e} s (diverged): first in the {} stage, \
                 {} = {} at cell (i, j, k) = ({}, {}, {})",
                a.stage, a.field, a.value, a.cell[0], a.cell[1], a.cell[2]
            ),
        }
    }
}

impl std::error::Error for FluidError {}
