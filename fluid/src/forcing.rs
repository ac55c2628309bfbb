//! Hook for an extra stage between the predictor and the projection (e.g. the Kajishima 2001
//! body-force immersed boundary, which drives `u*` toward the rigid-body velocity).

use crate::grid::Grid;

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

/// A stage applied to the predicted velocity `u*` before the pressure projection.
///
/// The projection that follows removes the divergence the stage creates, so the stage may
/// modify `u*` freely (velocity-forcing form: `u* <- u* + dt f`).
pub trait ForcingStage {
    /// Modifies the predicted velocity in place. `time` is the start of the step (s),
    /// `dt` the step (s).
    fn apply(&mut self, grid: &Grid, time: f64, dt: f64, velocity: VelocityMut<'_>);
}
