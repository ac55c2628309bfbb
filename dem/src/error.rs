//! Errors of the particle solver: what was wrong, and what is allowed.

use std::fmt;

/// Error returned when a scene, a parameter or a placement cannot be accepted.
#[derive(Debug, Clone, PartialEq)]
pub enum DemError {
    /// A parameter is outside its allowed range.
    InvalidParameter {
        /// Parameter name, as the field path of [`crate::DemParams`] (e.g. `contact.friction`).
        name: String,
        /// Offending value.
        value: f64,
        /// What is allowed.
        allowed: String,
    },
    /// The particle time step is unsafe for the explicit integrator.
    UnsafeTimeStep {
        /// Requested step, s.
        dt: f64,
        /// Largest accepted step, s.
        max_dt: f64,
        /// Name of the limiting mechanism and its time scale.
        bound: String,
    },
    /// The particle arrays are inconsistent or a particle lies outside the domain.
    InvalidParticles(String),
    /// The domain is too small for the interaction range (minimum image would be ambiguous).
    DomainTooSmall(String),
    /// An initial arrangement could not be produced.
    Placement(String),
}

impl fmt::Display for DemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DemError::InvalidParameter {
                name,
                value,
                allowed,
            } => write!(
                f,
                "invalid parameter {name} = {value:e}: allowed is {allowed}"
            ),
            DemError::UnsafeTimeStep { dt, max_dt, bound } => write!(
                f,
                "unsafe particle time step dt = {dt:e} s: the largest safe step is {max_dt:e} s, \
                 limited by {bound}; lower dt (or stiffness) to at most {max_dt:e} s"
            ),
            DemError::InvalidParticles(m) => write!(f, "invalid particles: {m}"),
            DemError::DomainTooSmall(m) => write!(f, "domain too small: {m}"),
            DemError::Placement(m) => write!(f, "initial arrangement failed: {m}"),
        }
    }
}

impl std::error::Error for DemError {}

/// Returns an [`DemError::InvalidParameter`] unless `ok`.
pub(crate) fn check(ok: bool, name: &str, value: f64, allowed: &str) -> Result<(), DemError> {
    if ok {
        Ok(())
    } else {
        Err(DemError::InvalidParameter {
            name: name.to_string(),
            value,
            allowed: allowed.to_string(),
        })
    }
}
