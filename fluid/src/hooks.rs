//! The hooks a fluid step offers to speed machinery of a coupled run, kept out of the
//! numerics: the step calls them at fixed points and its result never depends on what they
//! do. [`NoHooks`] is the plain step, the reference every implementation is tested against
//! bit for bit (the coupled fluid's [`crate::band_prefetch::PrefetchHooks`]).

use crate::solid_fraction::SolidFraction;

/// What a step lets its caller do besides the numerics. Every method has a no-op default.
pub trait StepHooks {
    /// Called between the step's stages (after the explicit increment, the forcing, the
    /// viscous solve, the projection and the correction) and inside the longer ones (between
    /// the viscous solves of the components, between the Poisson right-hand side and its
    /// solve, before each block of the immersed boundary's momentum sums): a caller may look
    /// for work to start meanwhile. Default: nothing.
    fn between_stages(&mut self) {}

    /// Computes the solid fraction of the spheres' current positions (with kept bands, the
    /// bands of the spheres that moved past the refresh distance). Default:
    /// [`SolidFraction::compute`]; an override must give the same bits.
    fn solid_fraction(&mut self, fraction: &mut SolidFraction) {
        fraction.compute();
    }

    /// Spheres per block of the immersed boundary's momentum sums at the end of a step,
    /// [`Self::between_stages`] called before each block. Default: `None`, all in one.
    fn moment_block(&self) -> Option<usize> {
        None
    }
}

/// The plain step: no hooks.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoHooks;

impl StepHooks for NoHooks {}
