//! Particle state as separate arrays (structure of arrays): spheres with possibly different radii.

use crate::error::DemError;
use std::f64::consts::PI;

/// Spheres, one entry per particle in each array (all arrays have the same length).
///
/// Mass and moment of inertia are derived from radius and density ([`Particles::mass`],
/// [`Particles::inertia`]), so they can never go stale.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    /// Stable particle identifier (kept through the run; used by output and coupling).
    pub id: Vec<u64>,
    /// Radius, m.
    pub radius: Vec<f64>,
    /// Density, kg/m^3 (silica 2500, Table 1).
    pub density: Vec<f64>,
    /// Centre position, m. Periodic coordinates are kept in [0, L).
    pub position: Vec<[f64; 3]>,
    /// Translational velocity, m/s.
    pub velocity: Vec<[f64; 3]>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vec<[f64; 3]>,
}

impl Particles {
    /// Empty set with room for `n` particles.
    pub fn with_capacity(n: usize) -> Self {
        Self {
            id: Vec::with_capacity(n),
            radius: Vec::with_capacity(n),
            density: Vec::with_capacity(n),
            position: Vec::with_capacity(n),
            velocity: Vec::with_capacity(n),
            angular_velocity: Vec::with_capacity(n),
        }
    }

    /// Appends a particle at rest with id = its index. `radius` m, `density` kg/m^3, `position` m.
    pub fn push(&mut self, radius: f64, density: f64, position: [f64; 3]) {
        self.push_moving(radius, density, position, [0.0; 3], [0.0; 3]);
    }

    /// Appends a particle with velocity (m/s) and angular velocity (rad/s); id = its index.
    pub fn push_moving(
        &mut self,
        radius: f64,
        density: f64,
        position: [f64; 3],
        velocity: [f64; 3],
        angular_velocity: [f64; 3],
    ) {
        self.id.push(self.id.len() as u64);
        self.radius.push(radius);
        self.density.push(density);
        self.position.push(position);
        self.velocity.push(velocity);
        self.angular_velocity.push(angular_velocity);
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }

    /// Mass of particle `i`, kg: (4/3) pi r^3 rho.
    pub fn mass(&self, i: usize) -> f64 {
        4.0 / 3.0 * PI * self.radius[i].powi(3) * self.density[i]
    }

    /// Moment of inertia of particle `i` about its centre, kg m^2: (2/5) m r^2 (solid sphere).
    pub fn inertia(&self, i: usize) -> f64 {
        0.4 * self.mass(i) * self.radius[i] * self.radius[i]
    }

    /// Total volume of the particles, m^3.
    pub fn volume(&self) -> f64 {
        self.radius.iter().map(|r| 4.0 / 3.0 * PI * r.powi(3)).sum()
    }

    /// Checks that all arrays have the same length and radii/densities are positive and finite.
    pub fn validate(&self) -> Result<(), DemError> {
        let n = self.radius.len();
        let lens = [
            ("id", self.id.len()),
            ("density", self.density.len()),
            ("position", self.position.len()),
            ("velocity", self.velocity.len()),
            ("angular_velocity", self.angular_velocity.len()),
        ];
        for (name, l) in lens {
            if l != n {
                return Err(DemError::InvalidParticles(format!(
                    "array {name} has {l} entries but radius has {n}; all arrays must have equal length"
                )));
            }
        }
        for i in 0..n {
            if !(self.radius[i].is_finite() && self.radius[i] > 0.0) {
                return Err(DemError::InvalidParticles(format!(
                    "particle {i} has radius {:e} m; allowed is a finite radius > 0",
                    self.radius[i]
                )));
            }
            if !(self.density[i].is_finite() && self.density[i] > 0.0) {
                return Err(DemError::InvalidParticles(format!(
                    "particle {i} has density {:e} kg/m^3; allowed is a finite density > 0",
                    self.density[i]
                )));
            }
            let finite = |v: &[f64; 3]| v.iter().all(|c| c.is_finite());
            if !(finite(&self.position[i])
                && finite(&self.velocity[i])
                && finite(&self.angular_velocity[i]))
            {
                return Err(DemError::InvalidParticles(format!(
                    "particle {i} has a non-finite position, velocity or angular velocity"
                )));
            }
        }
        Ok(())
    }
}
