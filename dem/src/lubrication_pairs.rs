//! The lubrication correction with each pair's coefficients kept from step to step while its geometry stays within a tolerance: the fast path beside the plain [`crate::lubrication::lubricate`], the same update.
//!
//! Why: a pair's coefficients (its normal and tangents, the squeeze factor, the inverse of
//! the tangential block) cost a square root, a logarithm and a 3 x 3 inverse, while its
//! gap changes by about 1e-13 m per particle step against gaps of 15–250 nm. Evaluating
//! them every step made the correction three times the rest of the particle step; applying
//! kept coefficients to the step's velocities costs a few dot products per pair.
//!
//! How. Each pair of the list's wide-near sub-list (those within the activation gaps plus
//! the list's skin at its build; no other pair can come within the activation gaps before
//! the next build) keeps the centre vector d its coefficients were evaluated at. Each step
//! the present centre vector (a minimum image, no root) is compared with it, and the
//! coefficients are re-evaluated from it when they differ by more than
//! `gap_tolerance x max(h, h_min)`: the gap then differs from the evaluated one by less
//! than that relative tolerance and the normal's direction by less than its fraction of
//! h / |d|. The coefficients follow the gap continuously, each falling to zero at its
//! activation gap, so their error is that of the gap: the squeeze coefficient, about 1/h
//! near contact, changes by about the tolerance; the logarithm L = ln(h_c / h) by the
//! tolerance in absolute terms (relative to L more, where L is small near h_c). A pair
//! beyond both activation gaps applies nothing and is re-evaluated once its displacement
//! reaches its distance to them. The velocity update itself is the plain one
//! ([`crate::lubrication::apply_pair`]) with the present velocities at every step. All
//! pairs are re-evaluated at each list build, and their coefficients (not their geometry)
//! whenever the step changes. The virial takes the evaluated d, within the same tolerance
//! of the present one.
//!
//! A particle's coefficients against each wall are kept the same way, keyed on its
//! height.
//!
//! Checkpoints keep each pair's evaluated d and each particle's evaluated heights, so
//! that a resumed run re-evaluates the same coefficients at the same steps as the run it
//! continues (bitwise).

use crate::geometry::Domain;
use crate::lubrication::{
    Inertia, PairUpdate, ShearUpdate, WallUpdate, apply_pair, apply_wall, pair_update, stress_term,
    wall_impulse, wall_update,
};
use crate::neighbour::NeighbourList;
use crate::params::LubricationParams;
use crate::vec3::{dot, sub};

/// One wide-near pair's kept coefficients and the displacement since they were evaluated.
#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    i: u32,
    j: u32,
    /// Centre vector from i to j (minimum image) at the evaluation, m.
    d: [f64; 3],
    /// |d_now - d|² beyond which the pair is re-evaluated, m².
    limit2: f64,
    /// Whether any term acts (within an activation gap at the evaluation).
    active: bool,
    update: PairUpdate,
}

/// A particle's kept coefficients against one wall.
#[derive(Debug, Clone, Copy)]
struct WallEntry {
    /// The particle's height at the evaluation, m (infinite: none yet).
    y: f64,
    /// |y - y_eval| beyond which they are re-evaluated, m.
    limit: f64,
    /// None beyond the activation gaps.
    update: Option<WallUpdate>,
}

impl Default for WallEntry {
    fn default() -> Self {
        Self {
            y: f64::INFINITY,
            limit: 0.0,
            update: None,
        }
    }
}

/// The kept coefficients of the wide-near pairs and of the particles against the walls
/// ([`crate::lubrication_pairs`]).
#[derive(Debug, Clone)]
pub(crate) struct LubricationPairs {
    /// The list build the entries belong to (None: to be evaluated at the next step).
    build: Option<u64>,
    /// The step the coefficients are for, s.
    dt: f64,
    entries: Vec<Entry>,
    /// The tangential blocks, one per entry (read where the entry's update is sheared).
    shear: Vec<ShearUpdate>,
    /// Per particle, against the wall at y = 0 and at y = Ly (empty without walls).
    walls: Vec<[WallEntry; 2]>,
}

impl LubricationPairs {
    /// None yet: the first step evaluates every pair.
    pub(crate) fn new() -> Self {
        Self {
            build: None,
            dt: 0.0,
            entries: Vec::new(),
            shear: Vec::new(),
            walls: Vec::new(),
        }
    }

    /// Evaluates particle i's coefficients against `wall` at height `y`.
    #[allow(clippy::too_many_arguments)] // the particle, its wall and the step
    fn evaluate_wall(
        &mut self,
        i: usize,
        wall: usize,
        p: &LubricationParams,
        y: f64,
        r: &[f64],
        ly: f64,
        mass: Inertia,
        dt: f64,
    ) {
        let update = wall_update(p, wall, y, r[i], ly, i, mass, dt);
        let h = if wall == 0 { y - r[i] } else { ly - y - r[i] };
        let limit = match update {
            Some(_) => p.gap_tolerance * h.max(p.min_gap),
            None => h - p.normal_activation_gap.max(p.tangential_activation_gap),
        };
        self.walls[i][wall] = WallEntry { y, limit, update };
    }

    /// Evaluates entry `k` at centre vector `d`.
    #[allow(clippy::too_many_arguments)] // the pair, its geometry and the step
    fn evaluate(
        &mut self,
        k: usize,
        p: &LubricationParams,
        d: [f64; 3],
        r: &[f64],
        mass: Inertia,
        dt: f64,
    ) {
        let e = &mut self.entries[k];
        let (i, j) = (e.i as usize, e.j as usize);
        e.d = d;
        match pair_update(p, d, i, j, r[i], r[j], mass, dt) {
            Some((u, shear)) => {
                let h = dot(d, d).sqrt() - r[i] - r[j];
                let limit = p.gap_tolerance * h.max(p.min_gap);
                e.limit2 = limit * limit;
                e.active = true;
                e.update = u;
                self.shear[k] = shear;
            }
            None => {
                let reach = p.normal_activation_gap.max(p.tangential_activation_gap);
                let h = dot(d, d).sqrt() - r[i] - r[j];
                let limit = h - reach;
                e.limit2 = limit * limit;
                e.active = false;
                e.update = PairUpdate::default();
            }
        }
    }

    /// One entry per wide-near pair of the list's present build, in list order, not yet
    /// evaluated.
    fn take_pairs(&mut self, list: &NeighbourList) {
        self.entries.clear();
        for i in 0..list.wide_start.len() - 1 {
            for &q in &list.wide[list.wide_start[i]..list.wide_start[i + 1]] {
                self.entries.push(Entry {
                    i: i as u32,
                    j: list.partner[q as usize],
                    ..Entry::default()
                });
            }
        }
        self.shear.clear();
        self.shear
            .resize(self.entries.len(), ShearUpdate::default());
    }

    /// Takes the wide-near pairs of the list's present build, each evaluated at the present
    /// positions.
    fn rebuild(
        &mut self,
        p: &LubricationParams,
        domain: &Domain,
        list: &NeighbourList,
        x: &[[f64; 3]],
        r: &[f64],
        mass: Inertia,
        dt: f64,
    ) {
        self.take_pairs(list);
        for k in 0..self.entries.len() {
            let (i, j) = (self.entries[k].i as usize, self.entries[k].j as usize);
            self.evaluate(k, p, domain.min_image_wrapped(x[i], x[j]), r, mass, dt);
        }
        self.build = Some(list.builds);
        self.dt = dt;
    }

    /// The correction over a step of `dt` (s), as [`crate::lubrication::lubricate`] does
    /// it, with the kept coefficients (with a zero `gap_tolerance`, that function itself):
    /// updates the velocities `v` and spins `w`, adds the walls' share to `wall_force` (N)
    /// and the pairs' and walls' stress terms (`stress_term`) to `virial_xy` (N m).
    #[allow(clippy::too_many_arguments)] // the solver's arrays, passed apart to borrow them apart
    pub(crate) fn lubricate(
        &mut self,
        p: &LubricationParams,
        domain: &Domain,
        list: &NeighbourList,
        walls: Option<(f64, [f64; 2])>,
        x: &[[f64; 3]],
        r: &[f64],
        mass: Inertia,
        v: &mut [[f64; 3]],
        w: &mut [[f64; 3]],
        dt: f64,
        wall_force: &mut [[f64; 3]; 2],
        virial_xy: &mut f64,
    ) {
        if p.gap_tolerance == 0.0 {
            return crate::lubrication::lubricate(
                p, domain, list, walls, x, r, mass, v, w, dt, wall_force, virial_xy,
            );
        }
        // The coefficients hold the step; on a new one they are re-evaluated at the kept
        // geometry.
        let new_step = self.dt != dt;
        if self.build != Some(list.builds) {
            self.rebuild(p, domain, list, x, r, mass, dt);
        } else if new_step {
            for k in 0..self.entries.len() {
                self.evaluate(k, p, self.entries[k].d, r, mass, dt);
            }
        }
        if new_step && let Some((ly, _)) = walls {
            for i in 0..self.walls.len() {
                for wall in 0..2 {
                    let y = self.walls[i][wall].y;
                    if y.is_finite() {
                        self.evaluate_wall(i, wall, p, y, r, ly, mass, dt);
                    }
                }
            }
        }
        self.dt = dt;
        // Σ of the pairs' stress terms times dt (`stress_term`), summed here so that the
        // loop carries no division or store through `virial_xy`.
        let mut virial = 0.0;
        for k in 0..self.entries.len() {
            let (i, j) = (self.entries[k].i as usize, self.entries[k].j as usize);
            let d = domain.min_image_wrapped(x[i], x[j]);
            let moved = sub(d, self.entries[k].d);
            if dot(moved, moved) > self.entries[k].limit2 {
                self.evaluate(k, p, d, r, mass, dt);
            }
            let e = &self.entries[k];
            let rel = sub(v[j], v[i]);
            if e.active {
                let (impulse, couple_z) =
                    apply_pair(&e.update, &self.shear[k], i, j, rel, mass.inv_m, v, w, dt);
                virial += stress_term(e.d, impulse, couple_z, 1.0);
            }
        }
        *virial_xy += virial / dt;
        let Some((ly, wall_velocity)) = walls else {
            return;
        };
        if self.walls.len() != x.len() {
            self.walls = vec![[WallEntry::default(); 2]; x.len()];
        }
        for i in 0..x.len() {
            for wall in 0..2 {
                let y = x[i][1];
                if (y - self.walls[i][wall].y).abs() > self.walls[i][wall].limit {
                    self.evaluate_wall(i, wall, p, y, r, ly, mass, dt);
                }
                if let Some(u) = &self.walls[i][wall].update {
                    let uw = [wall_velocity[wall], 0.0, 0.0];
                    let (impulse, couple_z) = apply_wall(u, uw, i, mass.inv_m, v, w, dt);
                    wall_impulse(wall, y, ly, impulse, couple_z, dt, wall_force, virial_xy);
                }
            }
        }
    }

    /// Each pair's evaluated centre vector as checkpoint rows (m), with the list build they
    /// belong to (None: none kept).
    pub(crate) fn state(&self) -> Option<(u64, Vec<[f64; 3]>)> {
        let build = self.build?;
        Some((build, self.entries.iter().map(|e| e.d).collect()))
    }

    /// Each particle's heights at its wall coefficients' evaluation, as checkpoint rows
    /// `[y at wall 0, y at wall 1]` (m; infinite: none yet).
    pub(crate) fn wall_state(&self) -> Vec<[f64; 2]> {
        self.walls.iter().map(|[a, b]| [a.y, b.y]).collect()
    }

    /// Restores the state of [`Self::wall_state`]: each particle's coefficients re-evaluated
    /// at its kept heights (`ly` the wall gap, m).
    pub(crate) fn restore_walls(
        &mut self,
        p: &LubricationParams,
        rows: &[[f64; 2]],
        r: &[f64],
        ly: f64,
        mass: Inertia,
        dt: f64,
    ) {
        self.walls = vec![[WallEntry::default(); 2]; rows.len()];
        for (i, row) in rows.iter().enumerate() {
            for (wall, &y) in row.iter().enumerate() {
                if y.is_finite() {
                    self.evaluate_wall(i, wall, p, y, r, ly, mass, dt);
                }
            }
        }
    }

    /// Restores the state of [`Self::state`] for the list's present build (its wide-near
    /// pairs, in order): each pair re-evaluated at its kept d, as the saved run had it.
    /// Anything else (another build, another pair count) leaves the pairs to be evaluated
    /// afresh at the next step.
    #[allow(clippy::too_many_arguments)] // the saved rows and what the evaluation reads
    pub(crate) fn restore(
        &mut self,
        p: &LubricationParams,
        list: &NeighbourList,
        build: u64,
        rows: &[[f64; 3]],
        r: &[f64],
        mass: Inertia,
        dt: f64,
    ) {
        self.build = None;
        if build != list.builds || rows.len() != list.wide.len() {
            return;
        }
        self.take_pairs(list);
        for (k, &d) in rows.iter().enumerate() {
            self.evaluate(k, p, d, r, mass, dt);
        }
        self.build = Some(build);
        self.dt = dt;
    }
}
