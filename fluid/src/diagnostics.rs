//! Diagnostics of the flow state: divergence, kinetic energy, wall shear stress, mean profile,
//! CFL and diffusion numbers, and the stability limits of the time step.

use crate::kernel;
use crate::params::{ViscousScheme, YBoundary};
use crate::solver::FluidSolver;

/// Largest advective CFL number `dt (max|u|/dx + max|v|/dy + max|w|/dz)` a step accepts.
///
/// AB2 applied to central (purely imaginary-eigenvalue) advection is only weakly unstable
/// (amplification `1 + (omega dt)^4 / 4` per step), so there is no sharp bound; 0.5 is the
/// usual practical limit for AB2/central codes, and the viscous term damps the residual growth.
pub const MAX_CFL: f64 = 0.5;

/// Largest diffusion number `nu dt (1/dx^2 + 1/dy^2 + 1/dz^2)` for explicit (AB2) viscosity.
///
/// The AB2 stability interval on the negative real axis is `[-1, 0]` and the most negative
/// eigenvalue of the discrete Laplacian is `-4 (1/dx^2 + 1/dy^2 + 1/dz^2)`, so
/// `dt <= 1 / (4 nu sum 1/h^2)` (`= dx^2 / (12 nu)` on a cubic grid; forward Euler would
/// allow twice that, `dx^2 / (6 nu)`).
pub const MAX_DIFFUSION_NUMBER_AB2: f64 = 0.25;

/// Largest stable time steps, s (`f64::INFINITY` where a bound does not apply).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityLimits {
    /// Advective bound `MAX_CFL / (max|u|/dx + max|v|/dy + max|w|/dz)` (wall velocities
    /// included), s.
    pub advective: f64,
    /// Explicit (AB2) viscous bound `MAX_DIFFUSION_NUMBER_AB2 / (nu sum 1/h^2)`, s; reported
    /// whatever the scheme.
    pub viscous_explicit: f64,
    /// The viscous bound that applies to the configured scheme: `viscous_explicit` for AB2,
    /// infinite for Crank-Nicolson, s.
    pub viscous: f64,
    /// The largest time step a step accepts now: `min(advective, viscous)`, s.
    pub max_dt: f64,
}

/// What one step produced (all at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepDiagnostics {
    /// Simulated time at the end of the step, s.
    pub time: f64,
    /// Time step taken, s.
    pub dt: f64,
    /// Largest |divergence| of a cell after the projection, 1/s.
    pub max_divergence: f64,
    /// Advective CFL number `dt (max|u|/dx + max|v|/dy + max|w|/dz)`, dimensionless.
    pub cfl: f64,
    /// Diffusion number `nu dt (1/dx^2 + 1/dy^2 + 1/dz^2)`, dimensionless.
    pub diffusion_number: f64,
    /// Kinetic energy `rho/2 sum |u|^2 dV`, J.
    pub kinetic_energy: f64,
    /// Area-averaged wall shear stress `mu du/dy` at `y = 0` and `y = Ly`, Pa (0 if periodic).
    pub wall_shear_stress: [f64; 2],
}

impl FluidSolver {
    /// `max|u|/dx + max|v|/dy + max|w|/dz` including the wall velocities, 1/s.
    pub(crate) fn advective_rate(&self) -> f64 {
        let amax = |f: &[f64]| f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let mut umax = amax(&self.u);
        if self.params.y_boundary == YBoundary::Walls {
            umax = umax
                .max(self.params.wall_velocity[0].abs())
                .max(self.params.wall_velocity[1].abs());
        }
        let ih = self.stencil.inv_h;
        umax * ih[0] + amax(&self.v) * ih[1] + amax(&self.w) * ih[2]
    }

    /// `nu (1/dx^2 + 1/dy^2 + 1/dz^2)`, 1/s.
    pub(crate) fn diffusion_rate(&self) -> f64 {
        self.nu * self.stencil.inv_h2.iter().sum::<f64>()
    }

    /// Largest stable time steps for the current velocity field.
    pub fn stable_dt(&self) -> StabilityLimits {
        let rate = self.advective_rate();
        let advective = if rate > 0.0 {
            MAX_CFL / rate
        } else {
            f64::INFINITY
        };
        let viscous_explicit = MAX_DIFFUSION_NUMBER_AB2 / self.diffusion_rate();
        let viscous = match self.params.viscous {
            ViscousScheme::AdamsBashforth2 => viscous_explicit,
            ViscousScheme::CrankNicolson => f64::INFINITY,
        };
        StabilityLimits {
            advective,
            viscous_explicit,
            viscous,
            max_dt: advective.min(viscous),
        }
    }

    /// Largest |divergence| over the cells, 1/s.
    pub fn max_divergence(&self) -> f64 {
        let st = &self.stencil;
        let (u, v, w) = (&self.u[..], &self.v[..], &self.w[..]);
        kernel::max(st.n, |i, j, k| st.div(u, v, w, i, j, k).abs())
    }

    /// Kinetic energy `rho/2 sum (u^2 + v^2 + w^2) dV`, J, each component summed over its own
    /// staggered points (the discrete energy the advection scheme conserves).
    pub fn kinetic_energy(&self) -> f64 {
        let sq = |f: &[f64]| f.iter().map(|x| x * x).sum::<f64>();
        0.5 * self.params.density
            * self.grid.cell_volume()
            * (sq(&self.u) + sq(&self.v) + sq(&self.w))
    }

    /// Area-averaged wall shear stress `mu du/dy`, Pa, at `y = 0` and at `y = Ly`: one-sided
    /// difference between the wall velocity and the first cell centre, `mu (u_0 - U_0)/(dy/2)`
    /// and `mu (U_1 - u_(ny-1))/(dy/2)`; exact for linear and, area-averaged, consistent with
    /// the discrete momentum balance. Positive for the default Couette cell at both walls.
    /// Zero if periodic in y.
    pub fn wall_shear_stress(&self) -> [f64; 2] {
        if self.params.y_boundary == YBoundary::Periodic {
            return [0.0; 2];
        }
        let [nx, ny, nz] = self.grid.cells;
        let mut sums = [0.0; 2];
        for k in 0..nz {
            for i in 0..nx {
                sums[0] += self.u[self.grid.index(i, 0, k)];
                sums[1] += self.u[self.grid.index(i, ny - 1, k)];
            }
        }
        let inv_area_n = 1.0 / (nx * nz) as f64;
        let [u0, u1] = self.params.wall_velocity;
        let c = self.params.viscosity * 2.0 / self.grid.spacing[1];
        [
            c * (sums[0] * inv_area_n - u0),
            c * (u1 - sums[1] * inv_area_n),
        ]
    }

    /// x-z average of u at each cell-centre y, m/s, into `out` (length ny; no allocation).
    pub fn mean_profile_into(&self, out: &mut [f64]) {
        let [nx, ny, nz] = self.grid.cells;
        assert_eq!(out.len(), ny, "mean profile needs ny values");
        out.fill(0.0);
        for k in 0..nz {
            for (j, o) in out.iter_mut().enumerate() {
                let row = self.grid.index(0, j, k);
                *o += self.u[row..row + nx].iter().sum::<f64>();
            }
        }
        let inv = 1.0 / (nx * nz) as f64;
        out.iter_mut().for_each(|o| *o *= inv);
    }

    /// x-z average of u at each cell-centre y (`(j + 1/2) dy`), m/s (allocates).
    pub fn mean_profile(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.grid.cells[1]];
        self.mean_profile_into(&mut out);
        out
    }

    /// Diagnostics of the current state after a step of `dt` (s).
    pub(crate) fn diagnostics(&self, dt: f64) -> StepDiagnostics {
        StepDiagnostics {
            time: self.time,
            dt,
            max_divergence: self.max_divergence(),
            cfl: dt * self.advective_rate(),
            diffusion_number: dt * self.diffusion_rate(),
            kinetic_energy: self.kinetic_energy(),
            wall_shear_stress: self.wall_shear_stress(),
        }
    }
}
