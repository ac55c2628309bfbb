//! Per-stage wall-clock timers of the particle step.

use std::time::Duration;

/// Accumulated wall-clock time per stage since the solver was created (or the timers reset).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimers {
    /// Displacement check and neighbour-list rebuilds.
    pub neighbour: Duration,
    /// Contact forces (particle pairs and walls).
    pub contacts: Duration,
    /// DLVO forces (particle pairs and walls).
    pub dlvo: Duration,
    /// Stokes-drag closure (zero when off).
    pub drag: Duration,
    /// Lubrication correction (zero when off).
    pub lubrication: Duration,
    /// Velocity Verlet kicks and drift, external load, periodic wrapping.
    pub integration: Duration,
    /// Number of steps timed.
    pub steps: u64,
}

impl StageTimers {
    /// Sum of all stages.
    pub fn total(&self) -> Duration {
        self.neighbour + self.contacts + self.dlvo + self.drag + self.lubrication + self.integration
    }
}
