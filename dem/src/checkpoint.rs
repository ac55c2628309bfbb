//! The solver's state in a checkpoint: everything a step reads from the previous
//! ones, so that a restored solver continues bitwise as if never stopped.
//!
//! Carried from step to step are the particles, the total force and torque of the last
//! evaluation (the next half kick uses them), the external load they include (a new load
//! replaces it by difference, [`DemSolver::set_external_load`]), the neighbour list with
//! its tangential contact history (and rolling and twisting displacements, when on) and the positions of its last build (which decide the
//! next rebuild), the wall contact history, force and impulse, the pair-virial sums, and
//! the step count (time = steps × dt), and with a load correction on (the parallel
//! scheme's lag correction, the serial scheme's drag response) its reference velocities
//! ([`crate::integrator::LagCorrection`]), and with the lubrication correction's kept
//! coefficients each pair's evaluated centre vector and each particle's evaluated heights
//! against the walls ([`crate::lubrication_pairs`]). The rest (inverse masses, the contact law, the
//! DLVO tables, scratch) follows from the parameters.

use slurry_kit::checkpoint::{CheckpointError, StateReader, StateWriter};

use crate::integrator::DemSolver;
use crate::lubrication::Inertia;
use crate::lubrication_pairs::LubricationPairs;

impl DemSolver {
    /// Writes the state into `w` (SI units; one dataset per array, vectors flattened).
    pub fn save_state(&self, w: &StateWriter) -> Result<(), CheckpointError> {
        let p = &self.particles;
        w.u64s("id", &p.id)?;
        w.f64s("radius", &p.radius)?;
        w.f64s("density", &p.density)?;
        w.rows("position", &p.position)?;
        w.rows("velocity", &p.velocity)?;
        w.rows("angular_velocity", &p.angular_velocity)?;
        w.rows("force", &self.force)?;
        w.rows("torque", &self.torque)?;
        w.rows("external_force", &self.ext_force)?;
        w.rows("external_torque", &self.ext_torque)?;
        let l = &self.list;
        w.usizes("list_start", &l.start)?;
        w.u32s("list_partner", &l.partner)?;
        w.rows("list_history", &l.history)?;
        if self.rolling.is_some() {
            w.rows("list_rolling_history", &l.roll)?;
        }
        w.rows("list_build_position", &l.x_build)?;
        w.u64("list_builds", l.builds)?;
        let wall: Vec<[f64; 6]> = self
            .wall_history
            .iter()
            .map(|[a, b]| [a[0], a[1], a[2], b[0], b[1], b[2]])
            .collect();
        w.rows("wall_history", &wall)?;
        w.rows("wall_force", &self.wall_force)?;
        w.rows("wall_impulse", &self.wall_impulse)?;
        w.f64("pair_virial_xy", self.pair_virial_xy)?;
        w.u64("virial_samples", self.virial_samples)?;
        w.u64("steps", self.steps)?;
        if let Some(l) = &self.lag {
            // The correction's references: the one in use (its fix-up of the stored force)
            // and, in the parallel scheme, the next load's (the velocities at the start of
            // the last macro step).
            w.rows("lag_v_ref", &l.v_ref)?;
            w.rows("lag_w_ref", &l.w_ref)?;
            w.rows("lag_v_start", &l.v_start)?;
            w.rows("lag_w_start", &l.w_start)?;
        }
        if let Some(pairs) = &self.lub_pairs {
            if let Some((build, rows)) = pairs.state() {
                w.u64("lubrication_pairs_build", build)?;
                w.rows("lubrication_pairs", &rows)?;
            }
            let walls = pairs.wall_state();
            if !walls.is_empty() {
                w.rows("lubrication_walls", &walls)?;
            }
        }
        w.f64("time", self.time)
    }

    /// Restores the state written by [`Self::save_state`] into a solver built from the same
    /// config (same particle count; the error names the dataset that does not fit).
    pub fn restore_state(&mut self, r: &StateReader) -> Result<(), CheckpointError> {
        let n = self.particles.len();
        let id = r.u64s("id", Some(n))?;
        let radius = r.f64s("radius", n)?;
        let density = r.f64s("density", n)?;
        if radius != self.particles.radius || density != self.particles.density {
            return Err(CheckpointError(
                "the checkpoint's particle radii or densities differ from the config's".into(),
            ));
        }
        self.particles.id = id;
        self.particles.position = r.rows("position", Some(n))?;
        self.particles.velocity = r.rows("velocity", Some(n))?;
        self.particles.angular_velocity = r.rows("angular_velocity", Some(n))?;
        self.force = r.rows("force", Some(n))?;
        self.torque = r.rows("torque", Some(n))?;
        self.ext_force = r.rows("external_force", Some(n))?;
        self.ext_torque = r.rows("external_torque", Some(n))?;
        let zero = |a: &[[f64; 3]]| a.iter().flatten().all(|c| c.to_bits() == 0);
        self.ext_zero = zero(&self.ext_force) && zero(&self.ext_torque);
        let start = r.usizes("list_start")?;
        let partner = r.u32s("list_partner", start.last().copied().unwrap_or(0))?;
        if start.len() != n + 1 || partner.iter().any(|&j| j as usize >= n) {
            return Err(CheckpointError(
                "the checkpoint's neighbour list does not fit its particles".into(),
            ));
        }
        let history = r.rows("list_history", Some(partner.len()))?;
        let l = &mut self.list;
        l.start = start;
        l.partner = partner;
        l.history = history;
        if self.rolling.is_some() {
            l.roll = r.rows("list_rolling_history", Some(l.partner.len()))?;
        }
        l.x_build = r.rows("list_build_position", Some(n))?;
        l.builds = r.u64("list_builds")?;
        l.find_near(&self.particles.radius);
        self.wall_history = r
            .rows::<6>("wall_history", Some(n))?
            .into_iter()
            .map(|h| [[h[0], h[1], h[2]], [h[3], h[4], h[5]]])
            .collect();
        let two = |v: Vec<[f64; 3]>| [v[0], v[1]];
        self.wall_force = two(r.rows("wall_force", Some(2))?);
        self.wall_impulse = two(r.rows("wall_impulse", Some(2))?);
        self.pair_virial_xy = r.f64("pair_virial_xy")?;
        self.virial_samples = r.u64("virial_samples")?;
        self.steps = r.u64("steps")?;
        self.time = r.f64("time")?;
        // A state saved after a changed step no longer has time = steps * dt.
        self.time_base = if self.time == self.steps as f64 * self.params.dt {
            (0.0, 0)
        } else {
            (self.time, self.steps)
        };
        if let Some(l) = &mut self.lag {
            l.v_ref = r.rows("lag_v_ref", Some(n))?;
            l.w_ref = r.rows("lag_w_ref", Some(n))?;
            l.v_start = r.rows("lag_v_start", Some(n))?;
            l.w_start = r.rows("lag_w_start", Some(n))?;
        }
        if let (Some(pairs), Some(l)) = (&mut self.lub_pairs, &self.params.lubrication) {
            // Without the kept coefficients (a checkpoint of an older version) they are
            // evaluated afresh at the next step.
            *pairs = LubricationPairs::new();
            let mass = Inertia {
                inv_m: &self.inv_mass,
                inv_i: self.params.rotation.then_some(&self.inv_inertia[..]),
            };
            if r.has("lubrication_walls") {
                let rows = r.rows::<2>("lubrication_walls", None)?;
                if rows.is_empty() || rows.len() == n {
                    pairs.restore_walls(
                        l,
                        &rows,
                        &self.particles.radius,
                        self.params.domain[1],
                        mass,
                        self.params.dt,
                    );
                }
            }
            if r.has("lubrication_pairs") {
                let rows = r.rows::<3>("lubrication_pairs", None)?;
                pairs.restore(
                    l,
                    &self.list,
                    r.u64("lubrication_pairs_build")?,
                    &rows,
                    &self.particles.radius,
                    mass,
                    self.params.dt,
                );
            }
        }
        Ok(())
    }
}
