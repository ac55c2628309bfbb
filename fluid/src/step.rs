//! The time step, read as the algorithm: check dt, predict (AB2 advection + CN/AB2 viscous),
//! optional forcing stage, Poisson, correct, boundary, diagnostics.

use std::time::Instant;

use crate::diagnostics::{MAX_CFL, MAX_DIFFUSION_NUMBER_AB2, StepDiagnostics};
use crate::error::FluidError;
use crate::forcing::{ForcingStage, VelocityMut};
use crate::params::ViscousScheme;
use crate::solver::FluidSolver;
use crate::timers::lap;

impl FluidSolver {
    /// Advances the flow by `dt` (s). Refuses (and advances nothing) if `dt` breaks a
    /// stability bound, naming it and the largest stable dt.
    pub fn step(&mut self, dt: f64) -> Result<StepDiagnostics, FluidError> {
        self.check_dt(dt)?;
        self.advance(dt, None)
    }

    /// [`Self::step`] with `forcing` applied to the predicted velocity before the projection
    /// (the slot of the immersed-boundary stage).
    pub fn step_with_forcing(
        &mut self,
        dt: f64,
        forcing: &mut dyn ForcingStage,
    ) -> Result<StepDiagnostics, FluidError> {
        self.check_dt(dt)?;
        self.advance(dt, Some(forcing))
    }

    /// [`Self::step`] without the stability check (dt must still be finite and > 0): for
    /// stability studies only; an unstable dt makes the solution grow without bound.
    pub fn step_unchecked(&mut self, dt: f64) -> Result<StepDiagnostics, FluidError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FluidError::InvalidTimeStep(dt));
        }
        self.advance(dt, None)
    }

    fn check_dt(&self, dt: f64) -> Result<(), FluidError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FluidError::InvalidTimeStep(dt));
        }
        let lim = self.stable_dt();
        // A relative slack of 1e-12 lets a caller pass the limit itself.
        let tol = 1.0 + 1e-12;
        if dt > lim.advective * tol {
            return Err(FluidError::UnstableTimeStep {
                bound: ADVECTIVE_BOUND,
                dt,
                max_stable_dt: lim.max_dt,
            });
        }
        if dt > lim.viscous * tol {
            return Err(FluidError::UnstableTimeStep {
                bound: VISCOUS_BOUND,
                dt,
                max_stable_dt: lim.max_dt,
            });
        }
        Ok(())
    }

    fn advance(
        &mut self,
        dt: f64,
        forcing: Option<&mut dyn ForcingStage>,
    ) -> Result<StepDiagnostics, FluidError> {
        let t0 = Instant::now();
        // 1. Predictor, eq. (4): u* = u^n + dt [AB2(-div(uu)) + viscous - grad p^n / rho + f].
        self.advection();
        let t = lap(&mut self.timers.advection, t0);
        self.viscous_predict(dt);
        let mut t = lap(&mut self.timers.viscous, t);
        // 2. Optional forcing stage on u* (immersed boundary).
        if let Some(f) = forcing {
            let vel = VelocityMut {
                u: &mut self.u,
                v: &mut self.v,
                w: &mut self.w,
            };
            f.apply(&self.grid, self.time, dt, vel);
            t = lap(&mut self.timers.forcing, t);
        }
        self.boundary();
        // 3. Pressure Poisson equation, eq. (5): L phi = div(u*) / dt.
        self.poisson(dt);
        let t = lap(&mut self.timers.poisson, t);
        // 4. Correction: u = u* - dt grad phi, p += rho (phi - nu dt/2 L phi).
        self.correct(dt);
        self.boundary();
        let t = lap(&mut self.timers.correct, t);
        // 5. Bookkeeping: AB2 history, time, diagnostics.
        std::mem::swap(&mut self.h_new, &mut self.h_old);
        self.dt_old = Some(dt);
        self.time += dt;
        let d = self.diagnostics(dt);
        lap(&mut self.timers.diagnostics, t);
        self.timers.steps += 1;
        if !(d.kinetic_energy.is_finite() && d.max_divergence.is_finite()) {
            return Err(FluidError::Diverged { time: self.time });
        }
        Ok(d)
    }

    /// Which viscous scheme is in use.
    pub fn viscous_scheme(&self) -> ViscousScheme {
        self.params.viscous
    }
}

/// Names of the bounds in the refusal message (kept in sync with the constants by the
/// compile-time assertion below).
const ADVECTIVE_BOUND: &str = "advective CFL (dt (max|u|/dx + max|v|/dy + max|w|/dz) <= 0.5)";
const VISCOUS_BOUND: &str = "explicit (AB2) viscous diffusion-number (nu dt sum 1/h^2 <= 1/4)";
const _: () = assert!(MAX_CFL == 0.5 && MAX_DIFFUSION_NUMBER_AB2 == 0.25);
