//! Per-stage wall-clock timers of the time step.

use std::time::{Duration, Instant};

/// Wall-clock time spent in each stage of [`crate::FluidSolver::step`], summed over steps
/// since construction or the last [`crate::FluidSolver::reset_timers`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimers {
    /// Advective tendency (AB2 right-hand side), eq. (4). It shares one pass over the planes
    /// with the viscous assembly: that pass's wall time is split between the two by the
    /// thread time each took inside it.
    pub advection: Duration,
    /// Viscous term: explicit Laplacian and predictor assembly (its share of the pass it
    /// shares with the advection), plus the Crank-Nicolson Helmholtz solves when implicit.
    pub viscous: Duration,
    /// External forcing hook (immersed boundary), if any.
    pub forcing: Duration,
    /// Divergence of the predicted velocity and the pressure Poisson solve.
    pub poisson: Duration,
    /// Projection of the velocity and pressure update.
    pub correct: Duration,
    /// End-of-step diagnostics (divergence, energy, wall stress, CFL).
    pub diagnostics: Duration,
    /// Number of steps timed.
    pub steps: u64,
}

impl StageTimers {
    /// Sum of all stages.
    pub fn total(&self) -> Duration {
        self.advection
            + self.viscous
            + self.forcing
            + self.poisson
            + self.correct
            + self.diagnostics
    }
}

/// Adds the time since `start` to `acc` and returns a new start instant.
#[inline]
pub(crate) fn lap(acc: &mut Duration, start: Instant) -> Instant {
    let now = Instant::now();
    *acc += now - start;
    now
}
