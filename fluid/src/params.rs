//! Physical and numerical parameters of the fluid solver, and their validation.

use crate::error::FluidError;

/// Time integration of the viscous term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViscousScheme {
    /// Crank-Nicolson (implicit, unconditionally stable); one direct Helmholtz solve per
    /// velocity component and step. The default.
    #[default]
    CrankNicolson,
    /// Adams-Bashforth 2 (explicit), like advection; stable for a diffusion number
    /// `nu dt (1/dx^2 + 1/dy^2 + 1/dz^2) <= 1/4`.
    AdamsBashforth2,
}

/// Boundary condition in y (x and z are always periodic).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YBoundary {
    /// No-slip, no-penetration walls at `y = 0` and `y = Ly`, each moving in x with its own
    /// velocity ([`FluidParams::wall_velocity`]). The default (plane Couette cell).
    #[default]
    Walls,
    /// Periodic in y too (fully periodic box).
    Periodic,
}

/// Parameters of a [`crate::FluidSolver`].
#[derive(Debug, Clone, PartialEq)]
pub struct FluidParams {
    /// Domain lengths `[Lx, Ly, Lz]`, m.
    pub size: [f64; 3],
    /// Number of cells `[nx, ny, nz]` (`ny >= 2` with walls).
    pub cells: [usize; 3],
    /// Boundary condition in y.
    pub y_boundary: YBoundary,
    /// x-velocity (m/s) of the wall at `y = 0` and of the wall at `y = Ly` (ignored if periodic).
    pub wall_velocity: [f64; 2],
    /// Density, kg/m^3.
    pub density: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Uniform acceleration on the fluid (body force per unit mass, or a mean pressure gradient
    /// divided by the density), m/s^2.
    pub body_force: [f64; 3],
    /// Time integration of the viscous term.
    pub viscous: ViscousScheme,
    /// Whether the advective term `-div(u u)` is computed; `false` solves the unsteady
    /// Stokes equations (an approximation, valid at vanishing Reynolds number). Default true.
    pub advection: bool,
}

impl Default for FluidParams {
    /// The paper's default scene: a 5 um cube of 40^3 cells of ethylene glycol
    /// (1113 kg/m^3, 21 mPa s) sheared at `U / Ly = 1e5` 1/s (walls at -U/2 and +U/2).
    fn default() -> Self {
        let ly = 5e-6;
        let shear_rate = 1e5;
        let u = shear_rate * ly;
        Self {
            size: [5e-6, ly, 5e-6],
            cells: [40, 40, 40],
            y_boundary: YBoundary::Walls,
            wall_velocity: [-0.5 * u, 0.5 * u],
            density: 1113.0,
            viscosity: 21e-3,
            body_force: [0.0; 3],
            viscous: ViscousScheme::CrankNicolson,
            advection: true,
        }
    }
}

impl FluidParams {
    /// Kinematic viscosity `mu / rho`, m^2/s.
    pub fn kinematic_viscosity(&self) -> f64 {
        self.viscosity / self.density
    }

    /// Mean shear rate `(U_top - U_bottom) / Ly`, 1/s (0 if periodic in y).
    pub fn mean_shear_rate(&self) -> f64 {
        match self.y_boundary {
            YBoundary::Walls => (self.wall_velocity[1] - self.wall_velocity[0]) / self.size[1],
            YBoundary::Periodic => 0.0,
        }
    }

    /// Checks that the parameters describe a solvable problem.
    pub fn validate(&self) -> Result<(), FluidError> {
        let bad = |msg: String| Err(FluidError::InvalidParams(msg));
        for (d, name) in ["x", "y", "z"].iter().enumerate() {
            if !(self.size[d].is_finite() && self.size[d] > 0.0) {
                return bad(format!(
                    "domain length in {name} must be finite and > 0 m, got {}",
                    self.size[d]
                ));
            }
            if self.cells[d] == 0 {
                return bad(format!("number of cells in {name} must be >= 1"));
            }
        }
        if self.y_boundary == YBoundary::Walls && self.cells[1] < 2 {
            return bad(format!(
                "walls in y need at least 2 cells in y, got {}",
                self.cells[1]
            ));
        }
        if !(self.density.is_finite() && self.density > 0.0) {
            return bad(format!(
                "density must be finite and > 0 kg/m^3, got {}",
                self.density
            ));
        }
        if !(self.viscosity.is_finite() && self.viscosity > 0.0) {
            return bad(format!(
                "viscosity must be finite and > 0 Pa s, got {}",
                self.viscosity
            ));
        }
        if !self.wall_velocity.iter().all(|x| x.is_finite()) {
            return bad(format!(
                "wall velocities must be finite, got {:?} m/s",
                self.wall_velocity
            ));
        }
        if !self.body_force.iter().all(|x| x.is_finite()) {
            return bad(format!(
                "body force must be finite, got {:?} m/s^2",
                self.body_force
            ));
        }
        Ok(())
    }
}
