//! The time step, read as the algorithm: check dt, predict (AB2 advection + CN/AB2 viscous),
//! optional forcing stage (inside the predictor, before the implicit viscous solve), Poisson,
//! correct, boundary, diagnostics.

use std::time::Instant;

use crate::diagnostics::{MAX_CFL, MAX_DIFFUSION_NUMBER_AB2, StepDiagnostics};
use crate::error::FluidError;
use crate::forcing::{ForcingStage, VelocityMut};
use crate::hooks::{NoHooks, StepHooks};
use crate::params::ViscousScheme;
use crate::solver::FluidSolver;
use crate::timers::lap;

impl FluidSolver {
    /// Advances the flow by `dt` (s). Refuses (and advances nothing) if `dt` breaks a
    /// stability bound, naming it and the largest stable dt.
    pub fn step(&mut self, dt: f64) -> Result<StepDiagnostics, FluidError> {
        if self.unguarded {
            return self.step_unchecked(dt);
        }
        self.check_dt(dt)?;
        self.advance(dt, None, &mut NoHooks)
    }

    /// [`Self::step`] with `forcing` applied to the explicit predictor, its `dt f` added to
    /// the right-hand side of the Crank-Nicolson solve (or to the AB2 predictor) before the
    /// projection (the slot of the immersed-boundary stage; [`crate::ForcingStage`]).
    pub fn step_with_forcing(
        &mut self,
        dt: f64,
        forcing: &mut dyn ForcingStage,
    ) -> Result<StepDiagnostics, FluidError> {
        self.step_with_forcing_hooked(dt, forcing, &mut NoHooks)
    }

    /// [`Self::step_with_forcing`] with `hooks` called at their points ([`StepHooks`]): the
    /// same result, bit for bit.
    pub fn step_with_forcing_hooked(
        &mut self,
        dt: f64,
        forcing: &mut dyn ForcingStage,
        hooks: &mut dyn StepHooks,
    ) -> Result<StepDiagnostics, FluidError> {
        if self.unguarded {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(FluidError::InvalidTimeStep(dt));
            }
        } else {
            self.check_dt(dt)?;
        }
        self.advance(dt, Some(forcing), hooks)
    }

    /// [`Self::step`] without the stability check (dt must still be finite and > 0): for
    /// stability studies only; an unstable dt makes the solution grow without bound.
    pub fn step_unchecked(&mut self, dt: f64) -> Result<StepDiagnostics, FluidError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FluidError::InvalidTimeStep(dt));
        }
        self.advance(dt, None, &mut NoHooks)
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
        mut forcing: Option<&mut dyn ForcingStage>,
        hooks: &mut dyn StepHooks,
    ) -> Result<StepDiagnostics, FluidError> {
        let t0 = Instant::now();
        // 1. Predictor, eq. (4): u* = u^n + dt [AB2(-div(uu)) + viscous - grad p^n / rho + f].
        //    Explicit increment du = dt [AB2(-div(uu)) + nu L u^n - grad p^n / rho + f]:
        //    the advection (none in Stokes mode) and the viscous assembly in one pass, whose
        //    wall time is split between their timers by the time each took in it.
        let advection_share = self.explicit_increment(dt);
        let mut t = Instant::now();
        self.timers.advection += (t - t0).mul_f64(advection_share);
        self.timers.viscous += (t - t0).mul_f64(1.0 - advection_share);
        hooks.between_stages();
        // 2. Optional forcing stage on the explicit predictor u~ = u^n + du (immersed
        //    boundary): du += dt f, so that the implicit viscous solve sees the forcing.
        if let Some(f) = forcing.as_mut() {
            let [du, dv, dw] = &mut self.du;
            let inc = VelocityMut {
                u: du,
                v: dv,
                w: dw,
            };
            f.apply_hooked(
                &self.grid,
                self.time,
                dt,
                [&self.u, &self.v, &self.w],
                inc,
                hooks,
            );
            if self.stencil.walls {
                // Wall face j = 0: v = 0 for all time.
                let [nx, ny, nz] = self.stencil.n;
                for k in 0..nz {
                    self.du[1][nx * ny * k..nx * ny * k + nx].fill(0.0);
                }
            }
            hooks.between_stages();
            t = lap(&mut self.timers.forcing, t);
        }
        // 3. Crank-Nicolson Helmholtz solve (1 - nu dt/2 L)(u* - u^n) = du (implicit
        //    scheme), u* = u^n + (u* - u^n).
        self.viscous_solve(dt, &mut || hooks.between_stages());
        hooks.between_stages();
        let t = lap(&mut self.timers.viscous, t);
        self.boundary();
        // 4. Pressure Poisson equation, eq. (5): L phi = div(u*) / dt.
        self.poisson(dt, &mut || hooks.between_stages());
        hooks.between_stages();
        let t = lap(&mut self.timers.poisson, t);
        // 5. Correction: u = u* - dt grad phi, p += rho (phi - nu dt/2 L phi).
        self.correct(dt);
        self.boundary();
        hooks.between_stages();
        let t = lap(&mut self.timers.correct, t);
        // 6. Bookkeeping: time, diagnostics (the AB2 history `h` was renewed in step 1).
        self.dt_old = Some(dt);
        self.time += dt;
        let d = self.diagnostics(dt);
        lap(&mut self.timers.diagnostics, t);
        self.timers.steps += 1;
        // The energy is a sum over every velocity cell, so a NaN or inf anywhere shows in it
        // (a max would skip a NaN); the search for where runs only then.
        if !(d.kinetic_energy.is_finite() && d.max_divergence.is_finite()) {
            return Err(FluidError::Diverged {
                time: self.time,
                at: self.locate_non_finite(),
            });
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
