//! Time integration: velocity Verlet at dt_p for translation and rotation (paper eqs. 6, 7), with the external load held over the sub-steps.
//!
//! Why velocity Verlet: it is symplectic and second order for the conservative forces (spring,
//! DLVO), so the energy of an elastic (e_n = 1) collision is recovered without drift, and it
//! needs one force evaluation per step. Velocity-dependent forces (dashpots, tangential spring
//! and Stokes drag) are evaluated with the predicted full-step velocity
//! v* = v(t + dt/2) + (dt/2) F(t)/m (and likewise for w); with the plain half-step velocity
//! (LAMMPS `fix nve/sphere`) they would be first order: a 12 % restitution error at e_n = 0.5
//! and the paper's dt, and 1.4 % in the drag relaxation at dt = tau/20. The tangential history
//! is incremented with the half-step velocity (midpoint rule for the displacement). Spheres
//! have an isotropic inertia tensor I = (2/5) m r^2, so eq. (7) reduces to I dw/dt = T.
//!
//! One step: half kick with the old forces; drift (and periodic wrap); neighbour-list update;
//! new forces (external load + contacts + DLVO + optional drag); half kick.

use crate::contact::{ContactLaw, State};
use crate::contact_lanes::{
    ContactScratch, Level as ContactLevel, WallScratch, pair_contacts_lanes, wall_contacts_lanes,
};
use crate::crew::Crew;
use crate::dlvo::{Dlvo, PairScratch, pair_dlvo};
use crate::drag::stokes_drag;
use crate::error::DemError;
use crate::geometry::Domain;
use crate::lubrication::Inertia;
use crate::lubrication_pairs::LubricationPairs;
use crate::neighbour::{NeighbourList, check_reach};
use crate::params::{DemParams, DlvoInterval};
use crate::particles::Particles;
use crate::rolling::{RollingLaw, pair_rolling};
use crate::stability::StabilityReport;
use crate::timers::StageTimers;
use crate::walls::wall_dlvo;
use std::time::{Duration, Instant};

/// The particle solver: parameters, particle state and the scratch of the step.
#[derive(Debug, Clone)]
pub struct DemSolver {
    pub(crate) params: DemParams,
    pub(crate) domain: Domain,
    pub(crate) particles: Particles,
    pub(crate) inv_mass: Vec<f64>,
    /// Every particle has the same mass, radius and inertia ([`State::equal`]).
    equal_particles: bool,
    pub(crate) inv_inertia: Vec<f64>,
    pub(crate) force: Vec<[f64; 3]>,
    pub(crate) torque: Vec<[f64; 3]>,
    pub(crate) ext_force: Vec<[f64; 3]>,
    /// Predicted full-step velocities (scratch), m/s and rad/s.
    v_pred: Vec<[f64; 3]>,
    w_pred: Vec<[f64; 3]>,
    pub(crate) ext_torque: Vec<[f64; 3]>,
    /// True while the external load is all +0 (then the force reset writes zeros instead of
    /// streaming the two load arrays through the cache every step).
    pub(crate) ext_zero: bool,
    pub(crate) list: NeighbourList,
    pub(crate) wall_history: Vec<[[f64; 3]; 2]>,
    pub(crate) wall_force: [[f64; 3]; 2],
    pub(crate) wall_impulse: [[f64; 3]; 2],
    /// Σ [d_y F_x − ½(T_i + T_j)_z] of the pair and wall forces and of the lag correction
    /// (`half_kick_lagged`), summed over the force evaluations since the last
    /// [`DemSolver::take_mean_pair_virial_xy`], N m.
    pub(crate) pair_virial_xy: f64,
    /// Force evaluations summed in `pair_virial_xy`.
    pub(crate) virial_samples: u64,
    pub(crate) law: ContactLaw,
    /// Rolling and twisting resistance of bonded pairs, if on.
    pub(crate) rolling: Option<RollingLaw>,
    pub(crate) dlvo: Option<Dlvo>,
    pub(crate) time: f64,
    /// Time and step count where the step last changed ([`DemSolver::advance_with`]):
    /// `time = t0 + (steps - n0) dt`.
    pub(crate) time_base: (f64, u64),
    pub(crate) steps: u64,
    timers: StageTimers,
    timing: bool,
    /// The lagged load's linear correction (the parallel coupling scheme), if on.
    pub(crate) lag: Option<LagCorrection>,
    /// The lubrication correction and its kept pair coefficients, when on (a zero
    /// `gap_tolerance` keeps none: [`crate::lubrication::lubricate`] every step).
    pub(crate) lub_pairs: Option<LubricationPairs>,
    /// Threads of the parallel stages in [`DemSolver::advance`] ([`DemSolver::set_threads`]).
    threads: usize,
    /// The touching pairs of the batched contact pass ([`DemSolver::set_contact_level`]).
    contact_scratch: ContactScratch,
    /// The touching particles of the batched wall contact pass.
    wall_scratch: WallScratch,
    /// Scratch of the parallel DLVO pass.
    dlvo_scratch: PairScratch,
    /// Particle steps between DLVO evaluations ([`crate::DlvoInterval`], resolved), >= 1.
    dlvo_every: u32,
    /// The DLVO forces of the last evaluation, N (scratch; used with `dlvo_every` > 1).
    slow_force: Vec<[f64; 3]>,
}

/// Linear correction of an external load computed from other kinematics than the present
/// ones. Over the sub-steps the load acts as `F_ext - beta_f (v - v_ref)` and
/// `T_ext - beta_t (w - w_ref)`, with `v_ref`, `w_ref` the velocities the load was
/// computed from: the drag's response to the velocity change since then, which a held load
/// lacks, taken at the new velocity of each sub-step (implicit, stable for any coefficient;
/// `DemSolver::half_kick_lagged`). Which velocities the load was computed from depends on
/// the coupling scheme ([`LoadReference`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LagCorrection {
    /// Where the reference velocities come from.
    pub(crate) reference: LoadReference,
    /// Force per unit velocity, N s/m, per particle.
    pub(crate) beta_f: Vec<f64>,
    /// Torque per unit angular velocity, N m s, per particle.
    pub(crate) beta_t: Vec<f64>,
    /// The velocities the load in use was computed from, m/s and rad/s.
    pub(crate) v_ref: Vec<[f64; 3]>,
    pub(crate) w_ref: Vec<[f64; 3]>,
    /// The velocities at the start of the current macro step (the next load's reference;
    /// before the first, those the correction was switched on with), m/s and rad/s.
    pub(crate) v_start: Vec<[f64; 3]>,
    pub(crate) w_start: Vec<[f64; 3]>,
}

/// The velocities a load was computed from, which [`LagCorrection`] takes as its reference.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LoadReference {
    /// Those at the start of the previous macro step: the parallel coupling scheme, where
    /// the load of fluid step k-1 drives the particle sub-steps of step k.
    #[default]
    PreviousStart,
    /// Those when the load is set: the serial scheme, where the fluid computed the load of
    /// step k from the kinematics the sub-steps start from, and the correction is the drag's
    /// response within the fluid step, which the held load lacks.
    Present,
}

impl DemSolver {
    /// Checks the parameters, the particles and the time step, and computes the initial forces.
    ///
    /// Errors: a parameter out of range, inconsistent particle arrays, a particle centre outside
    /// 0 < y < Ly with walls, a periodic box shorter than twice the pair reach, or a time step
    /// above the stability bound (the error names the limiting mechanism).
    pub fn new(params: DemParams, mut particles: Particles) -> Result<Self, DemError> {
        params.validate()?;
        particles.validate()?;
        let domain = Domain::new(params.domain, params.y_walls);
        let n = particles.len();
        for i in 0..n {
            let y = particles.position[i][1];
            if params.y_walls && !(y > 0.0 && y < params.domain[1]) {
                return Err(DemError::InvalidParticles(format!(
                    "particle {i} has y = {y:e} m; with walls the centre must lie in 0 < y < Ly = {:e} m",
                    params.domain[1]
                )));
            }
            domain.wrap(&mut particles.position[i]);
        }
        let dlvo = params.dlvo.as_ref().map(Dlvo::new);
        // The list reaches only as far as a force acts (the DLVO cutoff; overlap alone without
        // DLVO). The coordination gap is a diagnostic: `diagnostics` searches it separately
        // when it exceeds this range. The domain must still admit that search.
        let lubrication_range = params.lubrication.map_or(0.0, |l| {
            l.normal_activation_gap.max(l.tangential_activation_gap)
        });
        let range = dlvo.map_or(0.0, |d| d.cutoff_gap).max(lubrication_range);
        let r_max = particles.radius.iter().cloned().fold(0.0, f64::max);
        check_reach(
            &domain,
            r_max,
            range.max(params.coordination_gap),
            params.neighbour_skin,
        )?;
        let rolling = RollingLaw::new(&params.contact, dlvo.as_ref());
        // A bond reaches to the clamp gap; the DLVO range (the list's) always covers it.
        let mut list = NeighbourList::new(domain, n, r_max, range, params.neighbour_skin)?;
        if rolling.is_some() {
            list.keep_rolling_history();
        }
        // The stages acting on touching or bonded pairs visit the pairs near enough for
        // them, the lubrication correction those within its activation gaps.
        let bond_gap = rolling.as_ref().map_or(0.0, |law| law.bond_gap());
        list.set_near_gap(bond_gap);
        list.set_wide_gap(lubrication_range);
        let inv_mass: Vec<f64> = (0..n).map(|i| 1.0 / particles.mass(i)).collect();
        let inv_inertia: Vec<f64> = (0..n).map(|i| 1.0 / particles.inertia(i)).collect();
        let equal_particles =
            crate::contact::all_equal(&[&inv_mass, &particles.radius, &inv_inertia]);
        let mut s = Self {
            law: ContactLaw::new(&params.contact),
            rolling,
            params,
            domain,
            particles,
            inv_mass,
            inv_inertia,
            equal_particles,
            force: vec![[0.0; 3]; n],
            torque: vec![[0.0; 3]; n],
            ext_force: vec![[0.0; 3]; n],
            v_pred: vec![[0.0; 3]; n],
            w_pred: vec![[0.0; 3]; n],
            ext_torque: vec![[0.0; 3]; n],
            ext_zero: true,
            list,
            wall_history: vec![[[0.0; 3]; 2]; n],
            wall_force: [[0.0; 3]; 2],
            wall_impulse: [[0.0; 3]; 2],
            pair_virial_xy: 0.0,
            virial_samples: 0,
            dlvo,
            time: 0.0,
            time_base: (0.0, 0),
            steps: 0,
            timers: StageTimers::default(),
            timing: true,
            lag: None,
            lub_pairs: None,
            threads: 1,
            contact_scratch: ContactScratch::default(),
            wall_scratch: WallScratch::default(),
            dlvo_scratch: PairScratch::default(),
            dlvo_every: 1,
            slow_force: Vec::new(),
        };
        s.lub_pairs = s.params.lubrication.map(|_| LubricationPairs::new());
        let rep = s.stability();
        if s.params.dt > rep.recommended_max_dt && !s.params.unguarded_time_step {
            return Err(DemError::UnsafeTimeStep {
                dt: s.params.dt,
                max_dt: rep.recommended_max_dt,
                bound: format!(
                    "{} (velocity Verlet stability limit {:e} s times safety {})",
                    rep.limiting, rep.max_stable_dt, s.params.dt_safety
                ),
            });
        }
        if s.dlvo.is_some() {
            s.dlvo_every = match s.params.dlvo_every {
                DlvoInterval::Auto => rep.max_dlvo_interval,
                DlvoInterval::Steps(k) if k > rep.max_dlvo_interval => {
                    return Err(DemError::InvalidParameter {
                        name: "dlvo.evaluate_every".into(),
                        value: k as f64,
                        allowed: format!(
                            "at most {} particle steps of {:e} s here: the interval must stay \
                             within the DLVO stiffness's bound (period {:e} s, times the safety \
                             {}) and a third of the contact period ({:e} s)",
                            rep.max_dlvo_interval,
                            s.params.dt,
                            rep.dlvo_period,
                            s.params.dt_safety,
                            rep.contact_period
                        ),
                    });
                }
                DlvoInterval::Steps(k) => k,
            };
        }
        if s.dlvo_every > 1 {
            s.slow_force = vec![[0.0; 3]; n];
        }
        s.list.build(&s.particles.position, &s.particles.radius);
        // Initial forces with dt = 0 for the history increment (no motion has happened yet);
        // step 0 is one where the DLVO forces act.
        s.v_pred.copy_from_slice(&s.particles.velocity);
        s.w_pred.copy_from_slice(&s.particles.angular_velocity);
        s.force.copy_from_slice(&s.ext_force);
        s.torque.copy_from_slice(&s.ext_torque);
        let weight = s.dlvo_every as f64;
        s.compute_forces(0.0, weight, None);
        s.timers = StageTimers::default();
        Ok(s)
    }

    /// Sets the external force (N) and torque (N m) per particle (the coupler's hydrodynamic
    /// load), held constant over the following sub-steps until set again.
    ///
    /// # Panics
    /// If a slice length differs from the particle count.
    pub fn set_external_load(&mut self, force: &[[f64; 3]], torque: &[[f64; 3]]) {
        let n = self.particles.len();
        assert!(
            force.len() == n && torque.len() == n,
            "set_external_load: got {} forces and {} torques for {n} particles",
            force.len(),
            torque.len()
        );
        // Keep the stored force consistent for the next half kick: swap old load for new.
        for i in 0..n {
            for k in 0..3 {
                self.force[i][k] += force[i][k] - self.ext_force[i][k];
                self.torque[i][k] += torque[i][k] - self.ext_torque[i][k];
            }
        }
        self.ext_force.copy_from_slice(force);
        self.ext_torque.copy_from_slice(torque);
        let zero = |a: &[[f64; 3]]| a.iter().flatten().all(|c| c.to_bits() == 0);
        self.ext_zero = zero(force) && zero(torque);
    }

    /// Switches the lagged-load correction on ([`LagCorrection`]): per particle of radius
    /// `a`, `beta_f = factor 6 pi mu a` and `beta_t = factor 8 pi mu a^3` (the Stokes drag
    /// and rotational drag coefficients times `factor`; `mu` the fluid viscosity, Pa s).
    /// From then on [`Self::set_lagged_load`] sets the load. Between walls the correction's
    /// first moment enters [`Self::take_mean_pair_virial_xy`], as the drag response's does
    /// ([`Self::enable_drag_response`]).
    pub fn enable_lag_correction(&mut self, factor: f64, mu: f64) {
        self.enable_load_correction(LoadReference::PreviousStart, factor, mu);
    }

    /// Switches the drag response within a fluid step on (the serial scheme): as
    /// [`Self::enable_lag_correction`], with the reference the velocities when
    /// [`Self::set_lagged_load`] sets the load ([`LoadReference::Present`]). With
    /// `factor = 1` the held load becomes the Stokes drag integrated implicitly over the
    /// sub-steps, `F_ext - 6 pi mu a (v - v_ref)`.
    ///
    /// The correction acts on the particles alone; between walls its first moment enters
    /// [`Self::take_mean_pair_virial_xy`], so the particle stress still balances the wall
    /// stress.
    pub fn enable_drag_response(&mut self, factor: f64, mu: f64) {
        self.enable_load_correction(LoadReference::Present, factor, mu);
    }

    fn enable_load_correction(&mut self, reference: LoadReference, factor: f64, mu: f64) {
        let pi = std::f64::consts::PI;
        let r = &self.particles.radius;
        self.lag = Some(LagCorrection {
            reference,
            beta_f: r.iter().map(|a| factor * 6.0 * pi * mu * a).collect(),
            beta_t: r
                .iter()
                .map(|a| factor * 8.0 * pi * mu * a * a * a)
                .collect(),
            v_ref: self.particles.velocity.clone(),
            w_ref: self.particles.angular_velocity.clone(),
            v_start: self.particles.velocity.clone(),
            w_start: self.particles.angular_velocity.clone(),
        });
    }

    /// Sets the load for the coming macro step's sub-steps, called once before them: the
    /// correction's reference becomes the velocities the load was computed from (at the
    /// start of the previous macro step with [`Self::enable_lag_correction`], at the first
    /// the present ones; the present ones with [`Self::enable_drag_response`]), and the
    /// stored force takes the correction's change, as [`Self::set_external_load`] does for
    /// the load. Without a correction it is `set_external_load`.
    pub fn set_lagged_load(&mut self, force: &[[f64; 3]], torque: &[[f64; 3]]) {
        if let Some(l) = &mut self.lag {
            if l.reference == LoadReference::Present {
                l.v_start.copy_from_slice(&self.particles.velocity);
                l.w_start.copy_from_slice(&self.particles.angular_velocity);
            }
            for i in 0..l.v_ref.len() {
                for k in 0..3 {
                    self.force[i][k] += l.beta_f[i] * (l.v_start[i][k] - l.v_ref[i][k]);
                    self.torque[i][k] += l.beta_t[i] * (l.w_start[i][k] - l.w_ref[i][k]);
                }
            }
            l.v_ref.copy_from_slice(&l.v_start);
            l.w_ref.copy_from_slice(&l.w_start);
            l.v_start.copy_from_slice(&self.particles.velocity);
            l.w_start.copy_from_slice(&self.particles.angular_velocity);
        }
        self.set_external_load(force, torque);
    }

    /// Runs the particle stages of [`Self::advance`] on `threads` threads from now on (1:
    /// the caller's alone, the default). The results are the same bits on any number: the
    /// parallel stages add every force in the order of the one-thread pass. The helpers
    /// are started for each `advance` call and wait for each stage by polling, so they
    /// hold their cores while it runs (`dem/src/crew.rs`); [`Self::step`] runs on the caller
    /// alone.
    ///
    /// Errors: `threads` = 0.
    pub fn set_threads(&mut self, threads: usize) -> Result<(), DemError> {
        if threads == 0 {
            return Err(DemError::InvalidParameter {
                name: "threads".into(),
                value: 0.0,
                allowed: "at least 1".into(),
            });
        }
        self.threads = threads;
        Ok(())
    }

    /// Evaluates the pair and wall contacts with the instruction set `level` (capped at the
    /// CPU's widest, the default), [`ContactLevel::Baseline`] one contact at a time: the
    /// plain passes, which the batched ones reproduce bit for bit
    /// (`dem/src/contact_lanes.rs`); for comparing them. Returns the level in use.
    pub fn set_contact_level(&mut self, level: ContactLevel) -> ContactLevel {
        self.contact_scratch = ContactScratch::at(level);
        self.contact_scratch.level()
    }

    /// Particle steps between DLVO evaluations in use (`DemParams::dlvo_every`, resolved):
    /// 1 for every step.
    pub fn dlvo_every(&self) -> u32 {
        self.dlvo_every
    }

    /// Threads the particle stages of [`Self::advance`] run on ([`Self::set_threads`]).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Advances one particle step dt_p.
    pub fn step(&mut self) {
        self.step_with(None);
    }

    /// [`Self::step`], its parallel stages on `crew` if given.
    fn step_with(&mut self, crew: Option<&Crew>) {
        let dt = self.params.dt;
        let mut clock = Clock::start(self.timing);
        let moved = self.kick_drift_predict(dt);
        self.timers.integration += clock.lap();
        if moved {
            self.list
                .build(&self.particles.position, &self.particles.radius);
        }
        self.timers.neighbour += clock.lap();
        // The DLVO forces act at every `dlvo_every`-th step end, as the impulse of the
        // interval (crate::DlvoInterval).
        let weight = match self.dlvo_every as u64 {
            1 => 1.0,
            k if (self.steps + 1).is_multiple_of(k) => k as f64,
            _ => 0.0,
        };
        self.compute_forces(dt, weight, crew);
        let mut clock = Clock::start(self.timing);
        self.half_kick(dt);
        self.timers.integration += clock.lap();
        if let Some(l) = &self.params.lubrication
            && self.params.contact_search
        {
            let p = &mut self.particles;
            let mass = Inertia {
                inv_m: &self.inv_mass,
                // Without rotation the spins are held: no inverse inertia.
                inv_i: self.params.rotation.then_some(&self.inv_inertia[..]),
            };
            let walls = self
                .params
                .y_walls
                .then_some((self.params.domain[1], self.params.wall_velocity));
            if let Some(pairs) = &mut self.lub_pairs {
                pairs.lubricate(
                    l,
                    &self.domain,
                    &self.list,
                    walls,
                    &p.position,
                    &p.radius,
                    mass,
                    &mut p.velocity,
                    &mut p.angular_velocity,
                    dt,
                    &mut self.wall_force,
                    &mut self.pair_virial_xy,
                );
            }
            self.timers.lubrication += clock.lap();
        }
        for w in 0..2 {
            for k in 0..3 {
                self.wall_impulse[w][k] += self.wall_force[w][k] * dt;
            }
        }
        self.steps += 1;
        // steps * dt rather than a running sum: no roundoff drift over 1e7 steps (counted
        // from where the step last changed, `time_base`).
        let (t0, n0) = self.time_base;
        self.time = t0 + (self.steps - n0) as f64 * dt;
        self.timers.integration += clock.lap();
        self.timers.steps += 1;
    }

    /// Prescribed motion: `n` steps of `dt` (s) in which every particle moves at its
    /// present velocity, x += v dt, its velocity and spin kept whatever the forces (the
    /// resistance of a sphere moving at a known speed). The neighbour list follows and the
    /// contact and DLVO forces are evaluated at each step's positions (the diagnostics);
    /// none is integrated, and the lubrication correction, an update of the velocities,
    /// is not applied (nor in the interparticle stress).
    pub fn drift_with(&mut self, n: usize, dt: f64) {
        for _ in 0..n {
            let p = &mut self.particles;
            let mut moved = false;
            for (i, (x, v)) in p.position.iter_mut().zip(&p.velocity).enumerate() {
                for k in 0..3 {
                    x[k] += v[k] * dt;
                }
                self.domain.wrap(x);
                moved |= self.params.contact_search && self.list.moved_too_far(i, *x);
            }
            if moved {
                self.list
                    .build(&self.particles.position, &self.particles.radius);
            }
            self.v_pred.copy_from_slice(&self.particles.velocity);
            self.w_pred
                .copy_from_slice(&self.particles.angular_velocity);
            self.force.copy_from_slice(&self.ext_force);
            self.torque.copy_from_slice(&self.ext_torque);
            self.compute_forces(dt, 1.0, None);
            self.steps += 1;
            self.time += dt;
            self.time_base = (self.time, self.steps);
        }
    }

    /// Advances `n` particle steps.
    pub fn advance(&mut self, n: usize) {
        if self.threads > 1 && n > 1 {
            Crew::with(self.threads, |crew| {
                for _ in 0..n {
                    self.step_with(Some(crew));
                }
            });
        } else {
            for _ in 0..n {
                self.step_with(None);
            }
        }
    }

    /// Advances `n` particle steps of `dt` (s), then goes on with the step of the
    /// parameters: for a shorter last step that ends a run on its duration. A `dt` above
    /// the parameters' step by more than rounding (1e-9) is refused, since the stability
    /// check was made for that step; one within rounding of it counts as it.
    pub fn advance_with(&mut self, n: usize, dt: f64) -> Result<(), DemError> {
        let own = self.params.dt;
        if !(dt > 0.0 && dt <= own * (1.0 + 1e-9)) {
            return Err(DemError::UnsafeTimeStep {
                dt,
                max_dt: own,
                bound: "the step the solver was checked and set up for".into(),
            });
        }
        if (dt / own - 1.0).abs() <= 1e-9 {
            self.advance(n);
            return Ok(());
        }
        self.time_base = (self.time, self.steps);
        self.params.dt = dt;
        self.advance(n);
        self.params.dt = own;
        self.time_base = (self.time, self.steps);
        Ok(())
    }

    /// The particle state.
    pub fn particles(&self) -> &Particles {
        &self.particles
    }

    /// Time integral since the start of the force the particles exert on wall 0 (y = 0) and
    /// wall 1 (y = Ly), N s (contacts and DLVO).
    pub fn wall_impulse(&self) -> [[f64; 3]; 2] {
        self.wall_impulse
    }

    /// The parameters in use.
    pub fn params(&self) -> &DemParams {
        &self.params
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Mean over the force evaluations since the last call of
    /// Σ [d_y F_x − ½(T_i + T_j)_z] over the pairs (d = x_j − x_i, F the contact, DLVO and
    /// lubrication force on j, T_i and T_j the same interaction's torques on i and j) and
    /// the particles' forces and torques from the walls (d from the wall to the centre),
    /// and, between walls, the lag correction's force and torque (d from the mid-plane
    /// y = Ly/2 to the centre: the load the fluid never receives, see
    /// [`Self::enable_drag_response`]), N m, and restarts the mean. The interparticle part of the particle stress is
    /// σ_xy = −(1/V) of it (Love–Weber / Batchelor 1977): positive for repulsion along the
    /// compressional axis of the shear. For interactions that keep angular momentum it is
    /// the symmetric Σ ½(d_x F_y + d_y F_x); otherwise the rest is the share of the
    /// hydrodynamic torques that balance them, which the fluid's symmetric stresslets leave
    /// out ([`crate::lubrication`]'s wall terms; `stress_term` there).
    pub fn take_mean_pair_virial_xy(&mut self) -> f64 {
        let mean = if self.virial_samples > 0 {
            self.pair_virial_xy / self.virial_samples as f64
        } else {
            0.0
        };
        self.pair_virial_xy = 0.0;
        self.virial_samples = 0;
        mean
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Total force (N) on each particle at the last evaluation (external + contact + DLVO + drag).
    pub fn forces(&self) -> &[[f64; 3]] {
        &self.force
    }

    /// The external force (N) per particle, as last set by [`Self::set_external_load`].
    pub fn external_force(&self) -> &[[f64; 3]] {
        &self.ext_force
    }

    /// The external torque (N m) per particle, as last set.
    pub fn external_torque(&self) -> &[[f64; 3]] {
        &self.ext_torque
    }

    /// Total torque (N m) on each particle at the last evaluation.
    pub fn torques(&self) -> &[[f64; 3]] {
        &self.torque
    }

    /// The DLVO model in use (kappa, cutoff gap, ...), if on.
    pub fn dlvo(&self) -> Option<&Dlvo> {
        self.dlvo.as_ref()
    }

    /// The neighbour list (pair count, builds).
    pub fn neighbour_list(&self) -> &NeighbourList {
        &self.list
    }

    /// Per-stage wall-clock timers.
    pub fn timers(&self) -> StageTimers {
        self.timers
    }

    /// Resets the stage timers.
    pub fn reset_timers(&mut self) {
        self.timers = StageTimers::default();
    }

    /// Switches the stage timers on or off (on by default; each lap costs one clock read).
    pub fn set_timing(&mut self, on: bool) {
        self.timing = on;
    }

    /// Stability of dt against the contact, tangential, DLVO and drag time scales.
    pub fn stability(&self) -> StabilityReport {
        StabilityReport::compute(self)
    }

    /// The first half of a step, fused into one pass over the particles (each value is the
    /// same as from separate passes): half kick v += (dt/2) F/m, w += (dt/2) T/I with the old
    /// forces; drift x += v dt and periodic wrap; the predicted full-step velocities
    /// v* = v + (dt/2) F/m, w* = w + (dt/2) T/I (old forces again); the force and torque reset
    /// to the external load for the new evaluation. Returns whether some particle has moved
    /// more than half the Verlet skin since the last list build (the list needs a rebuild).
    fn kick_drift_predict(&mut self, dt: f64) -> bool {
        let h = 0.5 * dt;
        let p = &mut self.particles;
        let mut moved = false;
        let (rotation, search) = (self.params.rotation, self.params.contact_search);
        for i in 0..p.len() {
            let a = h * self.inv_mass[i];
            let b = h * self.inv_inertia[i];
            let (f, t) = (self.force[i], self.torque[i]);
            let v = &mut p.velocity[i];
            v[0] += a * f[0];
            v[1] += a * f[1];
            v[2] += a * f[2];
            let w = &mut p.angular_velocity[i];
            if rotation {
                w[0] += b * t[0];
                w[1] += b * t[1];
                w[2] += b * t[2];
            }
            let (v, w) = (*v, *w);
            let x = &mut p.position[i];
            x[0] += v[0] * dt;
            x[1] += v[1] * dt;
            x[2] += v[2] * dt;
            self.domain.wrap(x);
            moved |= search && self.list.moved_too_far(i, *x);
            self.v_pred[i] = [v[0] + a * f[0], v[1] + a * f[1], v[2] + a * f[2]];
            self.w_pred[i] = if rotation {
                [w[0] + b * t[0], w[1] + b * t[1], w[2] + b * t[2]]
            } else {
                w
            };
            if self.ext_zero {
                self.force[i] = [0.0; 3];
                self.torque[i] = [0.0; 3];
            } else {
                self.force[i] = self.ext_force[i];
                self.torque[i] = self.ext_torque[i];
            }
        }
        moved
    }

    fn half_kick(&mut self, dt: f64) {
        let h = 0.5 * dt;
        if self.lag.is_some() {
            return self.half_kick_lagged(h);
        }
        let p = &mut self.particles;
        let rotation = self.params.rotation;
        for i in 0..p.len() {
            let a = h * self.inv_mass[i];
            let b = h * self.inv_inertia[i];
            let (f, t) = (self.force[i], self.torque[i]);
            let v = &mut p.velocity[i];
            v[0] += a * f[0];
            v[1] += a * f[1];
            v[2] += a * f[2];
            if rotation {
                let w = &mut p.angular_velocity[i];
                w[0] += b * t[0];
                w[1] += b * t[1];
                w[2] += b * t[2];
            }
        }
    }

    /// The second half kick with the lag correction `-beta (v - v_ref)` taken at the new
    /// velocity (implicit): `v' = (v + h/m (F + beta v_ref)) / (1 + h beta / m)`, then the
    /// stored force becomes `F - beta (v' - v_ref)` for the next first half kick (explicit).
    /// Over a step the correction alone then decays by `(1 - x) / (1 + x)`, `x = h beta / m`:
    /// stable for any beta (the explicit form needs `2 x < 1`, which the rotational
    /// coefficient breaks at `lag_drag_factor > 0.3 tau_p / dt_p`). `h = dt / 2`.
    ///
    /// Between walls the correction's force and torque, sampled here once per step, enter
    /// the pair virial as a load from the mid-plane, `d_y F_x − ½ T_z` with `d_y = y − Ly/2`:
    /// the fluid never receives them, so they carry a share of the stress the wall sees
    /// that neither the fluid's stresslets nor the pair forces hold (a body force's first
    /// moment, the difference between the volume-averaged and the wall shear stress).
    fn half_kick_lagged(&mut self, h: f64) {
        let l = self.lag.as_ref().expect("called with the correction on");
        let p = &mut self.particles;
        let rotation = self.params.rotation;
        let mid = 0.5 * self.params.domain[1];
        let mut moment = 0.0;
        // Each component's update as a whole array, so that the compiler packs the three
        // divisions by one denominator (the same operations, the same bits).
        #[inline(always)]
        fn implicit(x: &mut [f64; 3], load: &mut [f64; 3], c: f64, beta: f64, x_ref: [f64; 3]) {
            let den = 1.0 + c * beta;
            let num: [f64; 3] = std::array::from_fn(|k| x[k] + c * (load[k] + beta * x_ref[k]));
            *x = num.map(|n| n / den);
            for k in 0..3 {
                load[k] -= beta * (x[k] - x_ref[k]);
            }
        }
        for i in 0..p.len() {
            let (a, bf) = (h * self.inv_mass[i], l.beta_f[i]);
            let (f, v, v_ref) = (&mut self.force[i], &mut p.velocity[i], l.v_ref[i]);
            implicit(v, f, a, bf, v_ref);
            moment -= (p.position[i][1] - mid) * bf * (v[0] - v_ref[0]);
            if rotation {
                let (b, bt) = (h * self.inv_inertia[i], l.beta_t[i]);
                let (t, w, w_ref) = (&mut self.torque[i], &mut p.angular_velocity[i], l.w_ref[i]);
                implicit(w, t, b, bt, w_ref);
                moment += 0.5 * bt * (w[2] - w_ref[2]);
            }
        }
        if self.params.y_walls {
            self.pair_virial_xy += moment;
        }
    }

    /// Adds all forces at the current positions (and half-step velocities) to `force` and
    /// `torque`, which hold the external load on entry; `dt` is the increment of the
    /// tangential histories; the DLVO forces count `dlvo_weight` times (0: not evaluated;
    /// 1: as they are; `k`: the impulse of `k` steps, with their share of the wall force
    /// and the pair virial); the parallel stages run on `crew` if given.
    fn compute_forces(&mut self, dt: f64, dlvo_weight: f64, crew: Option<&Crew>) {
        let mut clock = Clock::start(self.timing);
        self.virial_samples += 1;
        self.wall_force = [[0.0; 3]; 2];
        let p = &self.particles;
        let s = State {
            x: &p.position,
            v: &p.velocity,
            w: &p.angular_velocity,
            vp: &self.v_pred,
            wp: &self.w_pred,
            r: &p.radius,
            inv_m: &self.inv_mass,
            inv_i: &self.inv_inertia,
            equal: self.equal_particles,
        };
        self.timers.integration += clock.lap();
        let search = self.params.contact_search;
        if search {
            pair_contacts_lanes(
                &self.law,
                &self.domain,
                &mut self.list,
                s,
                &mut self.force,
                &mut self.torque,
                dt,
                &mut self.pair_virial_xy,
                &mut self.contact_scratch,
            );
            if let Some(law) = &self.rolling {
                pair_rolling(law, &self.domain, &mut self.list, s, &mut self.torque, dt);
            }
        }
        if self.params.y_walls {
            wall_contacts_lanes(
                self.contact_scratch.level(),
                &self.law,
                self.params.domain[1],
                self.params.wall_velocity,
                s,
                &mut self.wall_history,
                &mut self.force,
                &mut self.torque,
                &mut self.wall_force,
                dt,
                &mut self.pair_virial_xy,
                &mut self.wall_scratch,
            );
        }
        self.timers.contacts += clock.lap();
        if let Some(m) = &self.dlvo
            && dlvo_weight > 0.0
        {
            // Every step, straight into the totals; every k-th, the impulse of the interval:
            // the forces of these positions times its steps.
            let spaced = dlvo_weight != 1.0;
            let (mut virial, mut wall) = (0.0, [[0.0; 3]; 2]);
            let (force, virial_to, wall_to) = if spaced {
                self.slow_force.fill([0.0; 3]);
                (&mut self.slow_force[..], &mut virial, &mut wall)
            } else {
                (
                    &mut self.force[..],
                    &mut self.pair_virial_xy,
                    &mut self.wall_force,
                )
            };
            if search {
                pair_dlvo(
                    m,
                    &self.domain,
                    &self.list,
                    s.x,
                    s.r,
                    force,
                    virial_to,
                    crew.map(|c| (&mut self.dlvo_scratch, c)),
                );
            }
            if self.params.y_walls {
                wall_dlvo(m, self.params.domain[1], s.x, s.r, force, wall_to);
            }
            if spaced {
                for (f, g) in self.force.iter_mut().zip(&self.slow_force) {
                    for k in 0..3 {
                        f[k] += dlvo_weight * g[k];
                    }
                }
                for (w, g) in self.wall_force.iter_mut().zip(&wall) {
                    for k in 0..3 {
                        w[k] += dlvo_weight * g[k];
                    }
                }
                self.pair_virial_xy += dlvo_weight * virial;
            }
        }
        self.timers.dlvo += clock.lap();
        if let Some(d) = &self.params.stokes_drag {
            stokes_drag(
                d,
                self.params.domain[1],
                s.x,
                s.vp,
                s.wp,
                s.r,
                &mut self.force,
                &mut self.torque,
            );
            self.timers.drag += clock.lap();
        }
    }
}

/// Lap clock for the stage timers (no clock reads when timing is off).
struct Clock(Option<Instant>);

impl Clock {
    #[inline]
    fn start(on: bool) -> Self {
        Self(on.then(Instant::now))
    }

    /// Time since the previous lap (or the start).
    #[inline]
    fn lap(&mut self) -> Duration {
        match self.0 {
            Some(t0) => {
                let t = Instant::now();
                self.0 = Some(t);
                t - t0
            }
            None => Duration::ZERO,
        }
    }
}
