//! Hook for an immersed-boundary stage inside the predictor (e.g. the Kajishima 2001
//! body-force immersed boundary, which drives the predicted velocity toward the rigid-body
//! velocity).
//!
//! The stage sees the explicit predictor `u~ = u^n + du`, where `du = dt [AB2(advection) +
//! nu L u^n - grad p^n / rho + g]` (the viscous term fully explicit in `u~`), and adds
//! `dt f` to `du`. The solver then goes on with the forced increment: with Crank-Nicolson
//! it solves `(1 - nu dt/2 L) (u* - u^n) = du + dt f` (the forcing inside the implicit
//! step, Uhlmann 2005 section 2.3; Kempe & Froehlich 2012), with AB2 `u* = u~ + dt f`.

use crate::grid::Grid;
use crate::hooks::StepHooks;

/// Mutable access to the three staggered velocity components (m/s), layout of [`Grid`].
#[derive(Debug)]
pub struct VelocityMut<'a> {
    /// x-velocity on the x-faces, m/s.
    pub u: &'a mut [f64],
    /// y-velocity on the y-faces, m/s (the wall face `j = 0` is reset to 0 after the hook).
    pub v: &'a mut [f64],
    /// z-velocity on the z-faces, m/s.
    pub w: &'a mut [f64],
}

/// A forcing stage applied inside the predictor, before the implicit viscous solve (if any)
/// and the pressure projection (module docs).
///
/// The projection that follows removes the divergence the stage creates, so the stage may
/// modify the increment freely (velocity-forcing form: `du <- du + dt f`).
pub trait ForcingStage {
    /// Adds `dt f` (m/s) to `increment`. `velocity` is `u^n` (`[u, v, w]`, m/s), and
    /// `velocity + increment` the explicit predictor `u~` at which `f` is evaluated; `time`
    /// is the start of the step (s), `dt` the step (s). With walls the increment of `v` on
    /// the wall face `j = 0` is reset to 0 after the hook.
    fn apply(
        &mut self,
        grid: &Grid,
        time: f64,
        dt: f64,
        velocity: [&[f64]; 3],
        increment: VelocityMut<'_>,
    );

    /// [`Self::apply`] with the step's hooks at hand, for a stage with work they may take
    /// over (the immersed boundary's solid fraction, [`StepHooks::solid_fraction`]).
    /// Default: [`Self::apply`].
    fn apply_hooked(
        &mut self,
        grid: &Grid,
        time: f64,
        dt: f64,
        velocity: [&[f64]; 3],
        increment: VelocityMut<'_>,
        hooks: &mut dyn StepHooks,
    ) {
        let _ = hooks;
        self.apply(grid, time, dt, velocity, increment);
    }
}
