//! Body-force immersed boundary after Kajishima et al. (2001) (paper section 3): drives `u*` toward the rigid-body velocity in proportion to `alpha`, and returns each sphere's force, torque and stresslet.
//!
//! # Forcing (a stage inside the predictor, before the implicit viscous solve)
//! At every staggered velocity point `x` covered by sphere `p` with solid fraction `alpha`
//! ([`crate::solid_fraction`]), with `u_p(x) = v_p + omega_p x r` and `r = x - x_p`, the
//! force is evaluated at the explicit predictor
//! `u~ = u^n + dt [AB2(advection) + nu L u^n - grad p^n / rho + g]` (viscous term explicit):
//!
//! `f = alpha (u_p(x) - u~) / dt`
//!
//! (Kajishima et al. 2001, eq. for the body force `f`; the paper's section 3 cites it), and
//! `dt f` is added to the predictor increment ([`crate::ForcingStage`]). With AB2 this is
//! `u* = (1 - alpha) u~ + alpha u_p`. With Crank-Nicolson `dt f` enters the right-hand side
//! of the implicit solve (Uhlmann 2005, section 2.3; Kempe & Froehlich 2012):
//!
//! `(1 - nu dt/2 L) (u* - u^n) = dt [AB2(advection) + nu L u^n - grad p^n / rho + g + f]`.
//!
//! The projection that follows makes the field divergence-free.
//!
//! # Overlapping bands
//! A point in the bands of several spheres (a gap under about a cell) is driven toward all of
//! them by one implicit penalty: with `K_k = alpha_k s / (1 - alpha_k)` (the rate of the
//! rescaled weight below times the step), the point's velocity after the forcing is
//!
//! `u* = (u~ + sum_k K_k u_k(x)) / (1 + sum_k K_k)`,
//!
//! a convex combination whatever the number of spheres and independent of their order (for
//! one sphere, `u~ + alpha' (u_p - u~)` with the weight `alpha'` below), and sphere `k`'s
//! share of the increment is `dt f_k = K_k (u_k(x) - u*)`, which add up to `u* - u~`. A
//! sphere that covers the point fully (`alpha` within 1e-6 of 1, an infinite rate) sets `u*` to its
//! velocity and takes the rest of the increment. In a steady state each point obeys
//! `R + sum_k kappa_k (u_k - u) = 0` with the rates `kappa_k = alpha_k / ((1 - alpha_k)
//! dt_ref)`, and each sphere receives `kappa_k (u_k - u)`: both the same for any step
//! (`tests/ibm_overlap.rs`: a gap of 0.3 cells squeezed at a fixed position reads the same
//! steady force at `nu dt/h^2` = 0.25 and 2.5 to 2e-4). [`OverlappingBands::InTurn`] keeps
//! the form in which each sphere acts on the `u~` the earlier ones left, with its share
//! `alpha' (u_p - u~)`: at large steps (`alpha' -> 1`) the point takes the last sphere's
//! velocity, and the squeezed gap's force falls by 22 % from 0.25 to 2.5.
//!
//! # Kept bands
//! A sphere's `alpha` changes by at most its displacement over the cell size, and a sphere
//! moves a small fraction of a cell per fluid step (at 1e5 1/s in Table 1's box about 0.002
//! of a cell in ethylene glycol, 0.05 in water). With [`IbmParams::band_refresh_cells`] `= b`
//! a band is kept until its sphere has moved `b` cells from where it was computed, and the
//! forcing sees the sphere there: a rigid body at the band's centre, moving and spinning
//! with the sphere's velocities about that centre (its points' `r` are from it), its loads
//! those of that body. The fluid thus sees each sphere up to `b h` behind, as the serial
//! scheme already sees it where the particle step starts; at `b = 0` every band is
//! computed at every step. (The rigid-body velocity about the present centre instead
//! would add a spurious translation, `omega` times the lag, to the body the fluid sees.)
//!
//! Kept that way, at its sphere's centre, the body trails the sphere by 0 ... `b h`, `b h / 2`
//! on average, and the loads carry an error linear in `b`. With [`IbmParams::band_lead`]
//! (the default) a band is computed for
//! the point `b h / 2` ahead of the sphere along its velocity ([`BandLead`]) and kept while
//! that point stays within `b h` of it: a sphere moving steadily passes through the body
//! the fluid sees, which lags by `-b h / 2 ... b h / 2`, zero on average, so the error of
//! the mean lag cancels and what remains is of second order in `b` (η_r of a φ = 0.3
//! slurry: −0.14 % at `b` = 0.1 trailing, +0.005 % led; docs/performance.md). The band is
//! computed as often as a trailing one of the same `b`, and a sphere at rest is seen where
//! it is. What the lead leaves is the body's jump by `b h` at each refresh, which fast
//! spheres make often: in water at 1e5 1/s (0.03 cells a step) η_r reads the same with and
//! without it (−0.016 % at `b` = 0.05, −0.05 % at 0.1).
//!
//! # Time-step dependence
//! In a steady state both schemes reduce, point by point, to
//! `(1 - alpha) R + alpha (u_p - u) / dt = 0` with `R` the explicit tendency: the fluid
//! points (`alpha = 0`) satisfy the discrete momentum equation exactly and the covered ones
//! hold `u = u_p`, for any dt and either viscous scheme (forcing after the implicit solve, the
//! earlier form, left a source `(1 - nu dt/2 L) du` in the fluid next to the body and lost
//! 18-71 % of the drag at `nu dt/h^2 = 0.5-8`). The partly covered points remain: their
//! penalty rate `alpha / ((1 - alpha) dt)` depends on dt, hence the rescaling
//! `alpha' = alpha s / ((1 - alpha) + alpha s)`, `s = dt / dt_ref`, which makes it
//! `alpha / ((1 - alpha) dt_ref)` ([`IbmParams::reference_diffusion_number`], on by default:
//! without it the Zick-Homsy drag at d/h 6.2 is +8 % at `nu dt/h^2 = 0.02` and -10 / -36 /
//! -48 / -55 % at 0.08 / 0.5 / 2 / 8). With it the drag is the same for AB2 and CN at
//! `nu dt/h^2 = 0.02-8` to 0.03 % (`tests/ibm_zick_homsy.rs`).
//!
//! Known limit: with Crank-Nicolson the error `u - u_p` inside a sphere is not removed in
//! one step; its stiffest modes decay by `c lambda / (1 + c lambda)` per step
//! (`c lambda <= 6 nu dt / h^2`), i.e. over about `1 + 6 nu dt / h^2` steps. The loads stay
//! exact for the discrete momentum budget (the internal-inertia term below measures the lag).
//!
//! # Force and torque on a sphere (the form used, and why)
//! Momentum balance of the fluid occupying the sphere's cells over the step, with the
//! cells (and `alpha`) held at the positions of the step (Eulerian form):
//!
//! `F_p = - rho sum_x f dV + rho sum_x alpha (u^(n+1) - u^n) dV / dt`,
//! `T_p = - rho sum_x r x f dV + rho sum_x alpha r x (u^(n+1) - u^n) dV / dt`,
//!
//! sums over the sphere's points of all three components, `dV = dx dy dz`. The first term is
//! minus the forcing the fluid received (Kajishima 2001; Uhlmann 2005, eq. 19); the second
//! is the rate of change of the momentum of the fluid inside the particle. It is measured on
//! the grid rather than approximated by the rigid-body value `rho V_p dv_p/dt` (Uhlmann
//! 2005) because (i) the fluid process knows no particle acceleration (DEM sub-cycles and
//! sends velocities only), (ii) the measured term is exact for the discrete momentum budget,
//! including the lag of the internal fluid behind the rigid motion, and (iii) keeping the
//! cells fixed over the step adds no noise when a sphere crosses cells (the moving-region
//! form differs from it by the flux `rho ∮ u (v_p . n) dS`, which vanishes for a rigid
//! surface velocity on a sphere). In a steady state the second term is zero.
//!
//! With a uniform fluid acceleration `g` ([`crate::FluidParams::body_force`], a mean
//! pressure gradient `G = rho g`) the forcing also cancels `g` inside the sphere, so `F_p`
//! contains `rho V_p g` (the force of the mean pressure gradient on the particle's volume):
//! in a periodic array in steady state `F_p = G L^3`, the convention of Zick & Homsy (1982).
//!
//! # Stresslet (Batchelor 1970)
//! `S_ij = sum_x 1/2 (r_i F_j + r_j F_i)` with `F = -rho f dV + rho alpha (u^(n+1) - u^n)
//! dV / dt` the per-point load on the particle (the immersed boundary's form plus the
//! internal-inertia correction).
//! The full symmetric first moment is returned (N m); its traceless part is the stresslet
//! that enters the suspension stress `(1/V) sum_p S^p`; off-diagonal components are unaffected.

use crate::error::FluidError;
use crate::forcing::{ForcingStage, VelocityMut};
use crate::grid::Grid;
use crate::hooks::{NoHooks, StepHooks};
use crate::params::YBoundary;
use crate::solid_fraction::{BandPoint, SolidFraction};
use crate::solver::FluidSolver;
use crate::{FluidParams, StepDiagnostics};
use rayon::prelude::*;

/// Kinematics of one rigid sphere, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sphere {
    /// Centre, m (any periodic image: wrapped internally).
    pub position: [f64; 3],
    /// Translational velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
    /// Radius, m (> 0).
    pub radius: f64,
}

/// Hydrodynamic load on one sphere over the last step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HydroLoad {
    /// Total hydrodynamic force on the sphere, N (forcing + internal inertia).
    pub force: [f64; 3],
    /// Total hydrodynamic torque about the centre, N m.
    pub torque: [f64; 3],
    /// Symmetric first moment of the load (stresslet incl. its trace), N m; `[i][j]`.
    pub stresslet: [[f64; 3]; 3],
    /// The forcing part alone, `-rho sum f dV`, N (minus what the fluid received).
    pub forcing_force: [f64; 3],
    /// The forcing part of the torque, `-rho sum r x f dV`, N m.
    pub forcing_torque: [f64; 3],
}

/// Parameters of the IBM, with their defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IbmParams {
    /// Sub-samples per direction of a control volume for `alpha` (default 8: `sum alpha dV`
    /// within ~1e-4 of the sphere volume at d/dx = 6, see `tests/ibm_solid_fraction.rs`).
    pub samples: usize,
    /// `Some(c)`: time-step-independent forcing, `alpha` of partly covered points replaced
    /// by `alpha' = alpha s / ((1 - alpha) + alpha s)`, `s = dt / dt_ref`,
    /// `dt_ref = c h^2 / nu` (module docs, "Time-step dependence"; still needed with the
    /// forcing inside the Crank-Nicolson step). `None`: Kajishima's `alpha` as it is.
    /// Default `Some(0.04)`.
    pub reference_diffusion_number: Option<f64>,
    /// How the spheres whose bands cover one point share its forcing (module docs,
    /// "Overlapping bands"). Default [`OverlappingBands::Summed`].
    pub overlapping_bands: OverlappingBands,
    /// A sphere's band is computed again once the sphere (with [`Self::band_lead`] the point
    /// it leads) has moved this many cells (of the smallest spacing) from where it was last
    /// computed; until then the forcing sees the sphere where its band was computed (module
    /// docs, "Kept bands"). 0: every band at every step. Default 0.05 (with the lead, η_r
    /// of a φ = 0.3 slurry in ethylene glycol as with 0 to 1e-5, of a water slurry at
    /// 1e5 1/s 0.016 % below it; a fifth of the bands of 0.01: docs/performance.md).
    pub band_refresh_cells: f64,
    /// With kept bands: compute each band half the refresh distance ahead of its sphere,
    /// along the sphere's velocity, so that the sphere passes through the body the fluid
    /// sees instead of trailing behind it (module docs, "Kept bands"). Default true.
    pub band_lead: bool,
}

/// Where the band of a moving sphere is computed ([`IbmParams::band_lead`]): the sphere's
/// centre, or with the lead half the refresh distance ahead along its velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandLead {
    /// How far ahead, m (0: at the centre).
    ahead: f64,
}

impl BandLead {
    /// The point (m, not wrapped) a band is computed for, of a sphere at `position` (m)
    /// moving at `velocity` (m/s): `position + ahead v / |v|` (the centre when at rest).
    #[inline]
    pub fn centre(&self, position: [f64; 3], velocity: [f64; 3]) -> [f64; 3] {
        let speed =
            (velocity[0] * velocity[0] + velocity[1] * velocity[1] + velocity[2] * velocity[2])
                .sqrt();
        if self.ahead == 0.0 || speed == 0.0 {
            return position;
        }
        let k = self.ahead / speed;
        [
            position[0] + k * velocity[0],
            position[1] + k * velocity[1],
            position[2] + k * velocity[2],
        ]
    }
}

/// How the forcing treats a grid point in the bands of several spheres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OverlappingBands {
    /// The spheres' penalty rates add up in one implicit penalty: the point's forcing does
    /// not depend on the spheres' order, and its steady state not on the step.
    #[default]
    Summed,
    /// Each sphere forces the predictor the earlier ones left, in index order: the last
    /// one's velocity wins where the weights are near 1 (large steps).
    InTurn,
}

impl Default for IbmParams {
    fn default() -> Self {
        Self {
            samples: 8,
            reference_diffusion_number: Some(0.04),
            overlapping_bands: OverlappingBands::Summed,
            band_refresh_cells: 0.05,
            band_lead: true,
        }
    }
}

/// First moments of `alpha u dV` of one sphere's cells: momentum per unit density (m^4/s),
/// angular momentum (m^5/s), symmetric moment (m^5/s).
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    m: [f64; 3],
    l: [f64; 3],
    s: [[f64; 3]; 3],
}

/// The Kajishima (2001) body-force IBM for a fixed number of spheres (module docs).
///
/// Use: set the kinematics with [`Self::spheres_mut`], then [`Self::step`] instead of
/// [`FluidSolver::step`]; read [`Self::loads`]. No allocation after construction.
#[derive(Debug, Clone)]
pub struct Kajishima2001Ibm {
    params: IbmParams,
    /// Fluid density, kg/m^3.
    density: f64,
    /// Dynamic viscosity, Pa s (the forcing weight's reference step).
    viscosity: f64,
    grid: Grid,
    periodic_y: bool,
    fraction: SolidFraction,
    spheres: Vec<Sphere>,
    loads: Vec<HydroLoad>,
    start: Vec<Moments>,
    /// What the summed forcing gathers at a point over the spheres covering it, per shared
    /// point's slot with the coverage counted ([`SolidFraction::shared_slots`]), per grid
    /// point without it ([`OverlappingBands::Summed`]; as long as the grid, for both).
    shared: Vec<Shared>,
    /// The stamp of the current component's sums in `shared` (one per component and step;
    /// an entry with another stamp is stale, i.e. zero).
    stamp: u32,
    /// Gathers every point through `shared`, also those in one band alone (the plain form
    /// the fast one is tested against; [`Self::set_gather_all`]).
    gather_all: bool,
    /// Per sphere, the increments at its points shared with other bands (point index and
    /// `dt f`), added to the field after the parallel pass in the order of the spheres
    /// (the summed forcing; capacity for a whole band, so that no step allocates).
    pending: Vec<Vec<(usize, f64)>>,
    /// The spheres in the order the passes that are independent per sphere visit them:
    /// by the grid cell of their centre, so that neighbours in the list are neighbours in
    /// memory (the fields' and the scratch's points they touch stay in cache). Each entry
    /// `(cell, sphere)`; recomputed at every step, in place.
    order: Vec<(usize, usize)>,
}

impl Kajishima2001Ibm {
    /// IBM for `count` spheres of radius at most `max_radius` (m) in the flow of `fluid`.
    pub fn new(
        fluid: &FluidParams,
        count: usize,
        max_radius: f64,
        params: IbmParams,
    ) -> Result<Self, FluidError> {
        fluid.validate()?;
        if let Some(c) = params.reference_diffusion_number
            && !(c.is_finite() && c > 0.0)
        {
            return Err(FluidError::InvalidParams(format!(
                "IBM: reference diffusion number must be finite and > 0, got {c}"
            )));
        }
        let grid = Grid::new(fluid.size, fluid.cells);
        let points = grid.len();
        let periodic_y = fluid.y_boundary == YBoundary::Periodic;
        if !(params.band_refresh_cells.is_finite() && params.band_refresh_cells >= 0.0) {
            return Err(FluidError::InvalidParams(format!(
                "IBM: the band refresh distance must be finite and >= 0 cells, got {}",
                params.band_refresh_cells
            )));
        }
        let mut fraction =
            SolidFraction::new(&grid, periodic_y, count, max_radius, params.samples)?;
        let h = grid.spacing.iter().copied().fold(f64::INFINITY, f64::min);
        fraction.set_refresh_distance(params.band_refresh_cells * h);
        let pending = match params.overlapping_bands {
            OverlappingBands::Summed => (0..count)
                .map(|_| Vec::with_capacity(fraction.max_component_points()))
                .collect(),
            OverlappingBands::InTurn => Vec::new(),
        };
        Ok(Self {
            params,
            density: fluid.density,
            viscosity: fluid.viscosity,
            grid,
            periodic_y,
            fraction,
            spheres: vec![Sphere::default(); count],
            loads: vec![HydroLoad::default(); count],
            start: vec![Moments::default(); count],
            shared: match params.overlapping_bands {
                OverlappingBands::Summed => vec![Shared::default(); points],
                OverlappingBands::InTurn => Vec::new(),
            },
            stamp: 0,
            gather_all: false,
            pending,
            order: (0..count).map(|p| (0, p)).collect(),
        })
    }

    /// With `true`, the summed forcing gathers every point over the spheres through its
    /// per-point scratch, also where the coverage counts of kept bands
    /// ([`SolidFraction::coverage`]) say one band alone holds it: the plain form, the same
    /// bits (the tests compare them). Default `false`.
    pub fn set_gather_all(&mut self, on: bool) {
        self.gather_all = on;
    }

    /// The spheres' kinematics, to be set before each step (held fixed, prescribed, or from
    /// the particle solver).
    pub fn spheres_mut(&mut self) -> &mut [Sphere] {
        &mut self.spheres
    }

    /// The spheres' kinematics.
    pub fn spheres(&self) -> &[Sphere] {
        &self.spheres
    }

    /// The loads of the last [`Self::step`], one per sphere.
    pub fn loads(&self) -> &[HydroLoad] {
        &self.loads
    }

    /// The loads, to restore the published force and torque from a checkpoint (the parallel
    /// coupling scheme reads the load of the checkpoint's step after a resume).
    pub fn loads_mut(&mut self) -> &mut [HydroLoad] {
        &mut self.loads
    }

    /// The solid fraction of the current positions, or with kept bands of those each band
    /// was computed for (updated by [`Self::step`] or [`Self::update_fraction`]).
    pub fn fraction(&self) -> &SolidFraction {
        &self.fraction
    }

    /// The parameters.
    pub fn params(&self) -> &IbmParams {
        &self.params
    }

    /// The centre and radius each sphere's band was computed for, `[x, y, z, a]` (m; NaN
    /// before the first): with kept bands ([`IbmParams::band_refresh_cells`]) part of the
    /// state a checkpoint must keep for a resumed run to continue bitwise.
    pub fn band_state(&self) -> Vec<[f64; 4]> {
        self.fraction.computed_for()
    }

    /// Recomputes each band for the centre and radius of [`Self::band_state`].
    ///
    /// Errors: another number of spheres, or a radius the storage cannot hold.
    pub fn restore_band_state(&mut self, state: &[[f64; 4]]) -> Result<(), FluidError> {
        self.fraction.restore_computed_for(state)
    }

    /// Computes `alpha` for the current positions (done by [`Self::step`]; with kept bands
    /// only the bands of the spheres that moved past the refresh distance).
    pub fn update_fraction(&mut self) -> Result<(), FluidError> {
        self.set_fraction_spheres()?;
        self.fraction.compute();
        Ok(())
    }

    /// Where the bands are computed ([`IbmParams::band_lead`]).
    pub fn band_lead(&self) -> BandLead {
        BandLead {
            ahead: if self.params.band_lead {
                0.5 * self.fraction.refresh_distance()
            } else {
                0.0
            },
        }
    }

    /// Checks the current positions and radii and gives them to the solid fraction.
    fn set_fraction_spheres(&mut self) -> Result<(), FluidError> {
        let lead = self.band_lead();
        self.fraction.set_spheres(self.spheres.iter().map(|s| {
            let centre = lead.centre(s.position, s.velocity);
            (wrap(centre, &self.grid, self.periodic_y), s.radius)
        }))
    }

    /// One fluid step of `dt` (s) with the spheres at their current kinematics: explicit
    /// predictor, then `alpha` and the momentum sums at the start, forcing, implicit viscous
    /// solve (Crank-Nicolson), projection, then the loads. `solver` must have the grid this
    /// IBM was made for.
    pub fn step(
        &mut self,
        solver: &mut FluidSolver,
        dt: f64,
    ) -> Result<StepDiagnostics, FluidError> {
        self.step_hooked(solver, dt, &mut NoHooks)
    }

    /// [`Self::step`] with `hooks` called at their points ([`StepHooks`]: between the
    /// stages, computing the solid fraction, between blocks of the momentum sums at the
    /// end). The same result, bit for bit.
    pub fn step_hooked(
        &mut self,
        solver: &mut FluidSolver,
        dt: f64,
        hooks: &mut dyn StepHooks,
    ) -> Result<StepDiagnostics, FluidError> {
        if solver.grid() != &self.grid {
            return Err(FluidError::InvalidParams(
                "IBM: the solver's grid differs from the IBM's".into(),
            ));
        }
        self.set_fraction_spheres()?;
        self.sort_spheres();
        self.loads.fill(HydroLoad::default());
        // The bands and the momentum sums at the start are computed inside the forcing
        // stage, after the explicit increment, which needs neither.
        let d = solver.step_with_forcing_hooked(dt, &mut Stage(self), hooks)?;
        let c = self.density * self.grid.cell_volume() / dt;
        let fraction = &self.fraction;
        let fields = [solver.u(), solver.v(), solver.w()];
        let block = hooks.moment_block().unwrap_or(self.loads.len()).max(1);
        let (loads, start) = (PerSphere::new(&mut self.loads), &self.start);
        for part in self.order.chunks(block) {
            hooks.between_stages();
            part.par_iter().for_each(|&(_, p)| {
                // SAFETY: `order` holds every sphere once, so no other task of the
                // pass takes sphere p's load.
                let l = unsafe { loads.get(p) };
                let s0 = &start[p];
                let end = moments(fraction, p, fields);
                for i in 0..3 {
                    l.force[i] = l.forcing_force[i] + c * (end.m[i] - s0.m[i]);
                    l.torque[i] = l.forcing_torque[i] + c * (end.l[i] - s0.l[i]);
                    for j in 0..3 {
                        l.stresslet[i][j] += c * (end.s[i][j] - s0.s[i][j]);
                    }
                }
            });
        }
        Ok(d)
    }
}

/// The forcing stage of [`Kajishima2001Ibm::step_hooked`]: the bands and the momentum sums
/// at the start of the step, then the forcing.
struct Stage<'a>(&'a mut Kajishima2001Ibm);

impl ForcingStage for Stage<'_> {
    fn apply(
        &mut self,
        grid: &Grid,
        time: f64,
        dt: f64,
        velocity: [&[f64]; 3],
        increment: VelocityMut<'_>,
    ) {
        self.apply_hooked(grid, time, dt, velocity, increment, &mut NoHooks);
    }

    fn apply_hooked(
        &mut self,
        grid: &Grid,
        time: f64,
        dt: f64,
        velocity: [&[f64]; 3],
        increment: VelocityMut<'_>,
        hooks: &mut dyn StepHooks,
    ) {
        let ibm = &mut *self.0;
        hooks.solid_fraction(&mut ibm.fraction);
        // The momentum sums at the start: the summed forcing takes them in its second pass,
        // which visits the same points in the same order; for the forcing in turn they are
        // taken here. Each sphere's are independent: in parallel over the spheres (so is
        // the summed forcing's second pass; its first gathers the points that overlapping
        // bands share, one sphere after the other).
        if ibm.params.overlapping_bands == OverlappingBands::InTurn {
            let fraction = &ibm.fraction;
            ibm.start
                .par_iter_mut()
                .enumerate()
                .for_each(|(p, m)| *m = moments(fraction, p, velocity));
        }
        hooks.between_stages();
        ibm.apply(grid, time, dt, velocity, increment);
    }
}

impl ForcingStage for Kajishima2001Ibm {
    fn apply(
        &mut self,
        _grid: &Grid,
        _time: f64,
        dt: f64,
        velocity: [&[f64]; 3],
        increment: VelocityMut<'_>,
    ) {
        let incs = [increment.u, increment.v, increment.w];
        match self.params.overlapping_bands {
            OverlappingBands::Summed => self.force_summed(dt, velocity, incs),
            OverlappingBands::InTurn => self.force_in_turn(dt, velocity, incs),
        }
    }
}

impl Kajishima2001Ibm {
    /// The forcing with the penalty rates of the spheres covering a point summed (module
    /// docs, "Overlapping bands").
    fn force_summed(&mut self, dt: f64, velocity: [&[f64]; 3], incs: [&mut [f64]; 3]) {
        // Load on the particle per unit dt f: -rho dV / dt.
        let c = -self.density * self.grid.cell_volume() / dt;
        let ratio = self.time_step_ratio(dt);
        let Self {
            spheres,
            loads,
            fraction,
            shared,
            stamp,
            gather_all,
            pending,
            start,
            order,
            ..
        } = self;
        start.fill(Moments::default());
        for (comp, inc) in incs.into_iter().enumerate() {
            let vel = velocity[comp];
            *stamp = stamp.checked_add(1).unwrap_or_else(|| {
                // Every entry stale, once in 2^32 components' passes.
                shared.iter_mut().for_each(|s| s.stamp = 0);
                1
            });
            let now = *stamp;
            // With the coverage counted (kept bands), a point in one band alone is forced
            // in pass 2 from the same sums taken there, bitwise as through `shared`: only
            // the points other bands hold too (each band's `shared_points`) are gathered.
            let counted = !*gather_all && fraction.coverage(comp).is_some();
            // The shared points' positions in the band and their slots, where the scratch
            // keeps their sums (compact: as many entries as shared points, so that the
            // scattered visits stay in cache); without the coverage every point, at its
            // grid index.
            let shared_of = |p: usize| {
                fraction
                    .shared_points(p, comp)
                    .zip(fraction.shared_slots(p, comp))
                    .filter(|_| counted)
            };
            // Pass 1: every shared point's sums over the spheres that cover it.
            let scratch = shared.as_ptr();
            for (p, s) in spheres.iter().enumerate() {
                let points = fraction.component_points(p, comp);
                let mut gather = |q: &BandPoint, at: usize| {
                    let target = rigid_velocity(s, comp, q.r);
                    let at = &mut shared[at];
                    if at.stamp != now {
                        *at = Shared {
                            stamp: now,
                            ..Shared::default()
                        };
                    }
                    at.gather(q.alpha, ratio, target);
                };
                match shared_of(p) {
                    Some((list, slots)) => {
                        for (m, (&k, &slot)) in list.iter().zip(slots).enumerate() {
                            if let Some(&ahead) = slots.get(m + PREFETCH_AHEAD) {
                                prefetch(scratch, ahead as usize);
                            }
                            if let Some(&ahead) = list.get(m + PREFETCH_AHEAD) {
                                prefetch(points.as_ptr(), ahead as usize);
                            }
                            gather(&points[k as usize], slot as usize);
                        }
                    }
                    None => points.iter().for_each(|q| gather(q, q.index)),
                }
            }
            // Pass 2, in parallel over the spheres: each sphere's share dt f_k = K_k (u_k -
            // u*) of the point's increment u* - u~ (a fully covering sphere takes the rest
            // of it) and its load. A point in one band alone takes its increment at once
            // (no other sphere touches it); the shared ones are kept and added after, in
            // the order of the spheres: the bits of one pass over the spheres in turn.
            let field = Disjoint(inc.as_mut_ptr());
            let len = inc.len();
            let shared = &*shared;
            let (loads, pending_at, start) = (
                PerSphere::new(loads),
                PerSphere::new(pending),
                PerSphere::new(start),
            );
            let spheres = &*spheres;
            order.par_iter().for_each(|&(_, p)| {
                let s = &spheres[p];
                // SAFETY: `order` holds every sphere once, so no other task of the
                // pass takes sphere p's load, pending increments or start sums.
                let (l, pend, m0) = unsafe { (loads.get(p), pending_at.get(p), start.get(p)) };
                pend.clear();
                let mut sums = ComponentSums::default();
                // The momentum sums at the start of the step ([`moments`], the same
                // additions in the same order).
                let mut before = ComponentSums::default();
                // The shared points, in the band's order, with their slots; without the
                // coverage, all.
                let list = shared_of(p);
                // The next shared point's place in `list`.
                let mut next = 0;
                let points = fraction.component_points(p, comp);
                for (k, q) in points.iter().enumerate() {
                    if let Some(ahead) = points.get(k + PREFETCH_AHEAD) {
                        prefetch(vel.as_ptr(), ahead.index);
                        prefetch(field.0, ahead.index);
                    }
                    before.add(q.r, q.alpha * vel[q.index]);
                    let target = rigid_velocity(s, comp, q.r);
                    // The point's scratch entry if it is shared (without the coverage,
                    // every point's, at its grid index); `None` for one in this band alone.
                    let entry = match list {
                        Some((l, slots)) if l.get(next).is_some_and(|&j| j as usize == k) => {
                            if let Some(&ahead) = slots.get(next + PREFETCH_AHEAD) {
                                prefetch(shared.as_ptr(), ahead as usize);
                            }
                            next += 1;
                            Some(slots[next - 1] as usize)
                        }
                        Some(_) => None,
                        None => Some(q.index),
                    };
                    assert!(q.index < len);
                    // SAFETY: in bounds (above). A point in one band alone is read and
                    // written by this sphere's task only (its coverage count is 1); a
                    // shared point is only read during the pass (its increments are kept
                    // and added after); no other reference to the field is used meanwhile.
                    // The explicit predictor u~, before any forcing.
                    let predictor = vel[q.index] + unsafe { field.at(q.index).read() };
                    let du = if let Some(entry) = entry {
                        let at = &shared[entry];
                        let du = if at.full > 0 {
                            let full = f64::from(at.full);
                            let end = at.full_pull / full;
                            if q.alpha < FULLY_COVERED {
                                penalty(q.alpha, ratio) * (target - end)
                            } else {
                                ((end - predictor) - (at.pull - at.rate * end)) / full
                            }
                        } else {
                            // K (u_k - u*) = K / (1 + sum K) ((u_k - u~) + sum_(j != k) K_j (u_k - u_j)),
                            // the sphere's own rate taken out of the sums exactly (both are zero at
                            // a point in one band), so that no difference of nearly equal large
                            // terms is multiplied by a large K.
                            let k = penalty(q.alpha, ratio);
                            let others = target * (at.rate - k) - (at.pull - k * target);
                            k / (1.0 + at.rate) * ((target - predictor) + others)
                        };
                        pend.push((q.index, du));
                        du
                    } else {
                        // The shared form above with the sums of this sphere alone: a
                        // fully covering sphere sets u* to its velocity, a partly covering
                        // one moves u~ by K / (1 + K) of the way (the same bits).
                        let weight = if q.alpha < FULLY_COVERED {
                            let k = penalty(q.alpha, ratio);
                            k / (1.0 + k)
                        } else {
                            1.0
                        };
                        let du = weight * (target - predictor);
                        // SAFETY: as for the read above.
                        unsafe {
                            let d = field.at(q.index);
                            d.write(d.read() + du);
                        }
                        du
                    };
                    // Load on the particle at this point, along e_comp.
                    sums.add(q.r, c * du);
                }
                before.fold(comp, &mut m0.m, &mut m0.l, &mut m0.s);
                sums.fold(
                    comp,
                    &mut l.forcing_force,
                    &mut l.forcing_torque,
                    &mut l.stresslet,
                );
            });
            for pend in pending.iter() {
                for &(index, du) in pend {
                    inc[index] += du;
                }
            }
        }
    }

    /// The forcing with the spheres acting one after the other, each on the predictor the
    /// earlier ones left (module docs, "Overlapping bands").
    fn force_in_turn(&mut self, dt: f64, velocity: [&[f64]; 3], incs: [&mut [f64]; 3]) {
        let c = -self.density * self.grid.cell_volume() / dt;
        let ratio = self.time_step_ratio(dt);
        for (p, s) in self.spheres.iter().enumerate() {
            let l = &mut self.loads[p];
            for comp in 0..3 {
                let (inc, vel) = (&mut *incs[comp], velocity[comp]);
                let mut sums = ComponentSums::default();
                let points = self.fraction.component_points(p, comp);
                for (k, q) in points.iter().enumerate() {
                    if let Some(ahead) = points.get(k + PREFETCH_AHEAD) {
                        prefetch(vel.as_ptr(), ahead.index);
                        prefetch(inc.as_ptr(), ahead.index);
                    }
                    let r = q.r;
                    let target = rigid_velocity(s, comp, r);
                    let d = &mut inc[q.index];
                    // The explicit predictor u~ (with the earlier spheres' forcing, if any).
                    let u_tilde = vel[q.index] + *d;
                    let alpha = if q.alpha < 1.0 {
                        q.alpha * ratio / ((1.0 - q.alpha) + q.alpha * ratio)
                    } else {
                        1.0
                    };
                    // dt f = alpha (u_p - u~).
                    let du = alpha * (target - u_tilde);
                    *d += du;
                    sums.add(q.r, c * du);
                }
                sums.fold(
                    comp,
                    &mut l.forcing_force,
                    &mut l.forcing_torque,
                    &mut l.stresslet,
                );
            }
        }
    }
}

/// The base pointer of per-sphere storage, for a parallel pass over a permutation of the
/// spheres (each task takes one sphere's entry, no two the same).
struct PerSphere<T>(*mut T, usize);

impl<T> Clone for PerSphere<T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for PerSphere<T> {}

// SAFETY: the entries are only reached through `get`, whose callers take each sphere's
// entry in one task alone.
unsafe impl<T: Send> Send for PerSphere<T> {}
unsafe impl<T: Send> Sync for PerSphere<T> {}

impl<T> PerSphere<T> {
    fn new(v: &mut [T]) -> Self {
        Self(v.as_mut_ptr(), v.len())
    }

    /// Sphere `p`'s entry.
    ///
    /// # Safety
    /// No other reference to entry `p` may exist while the returned one is used, and the
    /// storage must outlive it.
    #[inline]
    unsafe fn get<'a>(self, p: usize) -> &'a mut T {
        assert!(p < self.1);
        // SAFETY: in bounds (above); exclusive by the caller's contract.
        unsafe { &mut *self.0.add(p) }
    }
}

/// A field's base pointer, for a parallel pass whose tasks each read and write points no
/// other task touches (the summed forcing's points in one band alone).
#[derive(Clone, Copy)]
struct Disjoint(*mut f64);

// SAFETY: the pointer is only dereferenced at points that one task alone owns during the
// pass (see its uses).
unsafe impl Send for Disjoint {}
unsafe impl Sync for Disjoint {}

impl Disjoint {
    /// The pointer to point `i` (the caller keeps it in bounds).
    #[inline]
    fn at(self, i: usize) -> *mut f64 {
        self.0.wrapping_add(i)
    }
}

/// The solid fraction from which a point counts as fully covered (an infinite rate, `u*` the
/// sphere's velocity): the weight `alpha'` of a single sphere is then within `1e-6 / s` of
/// 1, and the rates stay below `1e6 s`, where their sums lose nothing that matters.
const FULLY_COVERED: f64 = 1.0 - 1e-6;

/// A partly covered point's penalty rate times the step, `K = alpha s / (1 - alpha)` (module
/// docs, "Time-step dependence"; `alpha < FULLY_COVERED`).
#[inline]
fn penalty(alpha: f64, ratio: f64) -> f64 {
    alpha * ratio / (1.0 - alpha)
}

/// Sphere `s`'s rigid-body velocity `v + omega x r`, component `comp`, at `r` from its centre
/// (m/s): `v_c + w_a r_b - w_b r_a`.
#[inline]
fn rigid_velocity(s: &Sphere, comp: usize, r: [f64; 3]) -> f64 {
    let (a, b) = ((comp + 1) % 3, (comp + 2) % 3);
    let w = s.angular_velocity;
    s.velocity[comp] + (w[a] * r[b] - w[b] * r[a])
}

/// What the summed forcing gathers at one grid point over the spheres that cover it; the
/// point's velocity after the forcing is `u*` = the fully covering spheres' mean velocity if
/// any (their rate is infinite), else `(u~ + sum K_k u_k) / (1 + sum K_k)`.
#[derive(Debug, Clone, Copy, Default)]
struct Shared {
    /// `sum K_k` over the partly covering spheres.
    rate: f64,
    /// `sum K_k u_k` over them, m/s.
    pull: f64,
    /// The sum of the fully covering spheres' rigid-body velocities, m/s.
    full_pull: f64,
    /// The number of spheres that cover the point fully.
    full: u32,
    /// Which component and step these sums belong to (`Kajishima2001Ibm::stamp`).
    stamp: u32,
}

// Two entries to a cache line: the scratch is read at scattered points.
const _: () = assert!(std::mem::size_of::<Shared>() == 32);

impl Shared {
    /// Adds one sphere's penalty rate and pull at a point it covers by `alpha` (its
    /// rigid-body velocity there `target`, m/s; `ratio` = dt / dt_ref): pass 1 of the
    /// summed forcing.
    #[inline]
    fn gather(&mut self, alpha: f64, ratio: f64, target: f64) {
        if alpha < FULLY_COVERED {
            let k = penalty(alpha, ratio);
            self.rate += k;
            self.pull += k * target;
        } else {
            self.full += 1;
            self.full_pull += target;
        }
    }
}

impl Kajishima2001Ibm {
    /// Orders the spheres by the grid cell of their centre ([`Self::order`]; ties by index).
    fn sort_spheres(&mut self) {
        let g = &self.grid;
        for (o, s) in self.order.iter_mut().zip(0..) {
            let x = wrap(self.spheres[s].position, g, self.periodic_y);
            let cell =
                |d: usize| ((x[d] / g.spacing[d]).floor().max(0.0) as usize).min(g.cells[d] - 1);
            *o = (g.index(cell(0), cell(1), cell(2)), s);
        }
        self.order.sort_unstable();
    }

    /// `s = dt / dt_ref` of the time-step-independent form (1: Kajishima's alpha as it is).
    fn time_step_ratio(&self, dt: f64) -> f64 {
        match self.params.reference_diffusion_number {
            Some(cref) => {
                let h = self
                    .grid
                    .spacing
                    .iter()
                    .fold(f64::INFINITY, |m, &x| m.min(x));
                dt * self.viscosity / (self.density * cref * h * h)
            }
            None => 1.0,
        }
    }
}

/// `t += r x (q e_c)`.
#[inline]
fn add_cross(t: &mut [f64; 3], r: [f64; 3], c: usize, q: f64) {
    match c {
        0 => {
            t[1] += r[2] * q;
            t[2] -= r[1] * q;
        }
        1 => {
            t[2] += r[0] * q;
            t[0] -= r[2] * q;
        }
        _ => {
            t[0] += r[1] * q;
            t[1] -= r[0] * q;
        }
    }
}

/// `s += 1/2 (r (q e_c)^T + (q e_c) r^T)`.
#[inline]
fn add_sym(s: &mut [[f64; 3]; 3], r: [f64; 3], c: usize, q: f64) {
    for d in 0..3 {
        let h = 0.5 * r[d] * q;
        s[d][c] += h;
        s[c][d] += h;
    }
}

/// `sum q` and `sum r q` of loads `q e_c` at the points of one component `c`: all that the
/// load's total, torque and first moment need (they are linear in `q`), four independent
/// sums per point instead of ten updates of the totals.
#[derive(Debug, Clone, Copy, Default)]
struct ComponentSums {
    q: f64,
    rq: [f64; 3],
}

impl ComponentSums {
    #[inline]
    fn add(&mut self, r: [f64; 3], q: f64) {
        self.q += q;
        for d in 0..3 {
            self.rq[d] += r[d] * q;
        }
    }

    /// Adds `e_c sum q` to `total`, `sum r x (q e_c)` to `torque` and
    /// `1/2 sum (r (q e_c)^T + (q e_c) r^T)` to `moment`.
    fn fold(
        &self,
        c: usize,
        total: &mut [f64; 3],
        torque: &mut [f64; 3],
        moment: &mut [[f64; 3]; 3],
    ) {
        total[c] += self.q;
        add_cross(torque, self.rq, c, 1.0);
        add_sym(moment, self.rq, c, 1.0);
    }
}

/// Moments of `alpha u` (without `dV`) over sphere `p`'s points.
fn moments(fr: &SolidFraction, p: usize, fields: [&[f64]; 3]) -> Moments {
    let mut m = Moments::default();
    for (c, field) in fields.iter().enumerate() {
        let mut sums = ComponentSums::default();
        for q in fr.component_points(p, c) {
            sums.add(q.r, q.alpha * field[q.index]);
        }
        sums.fold(c, &mut m.m, &mut m.l, &mut m.s);
    }
    m
}

/// How many band points ahead the passes over a band ask for the field's cache line. A
/// band's points lie on short rows scattered over several planes of the field, which the
/// hardware's stride prefetchers do not foresee.
const PREFETCH_AHEAD: usize = 32;

/// Asks for the cache line of element `i` of the field at `field` (a hint: the results do
/// not change).
#[inline(always)]
fn prefetch<T>(field: *const T, i: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch never faults and makes nothing visible to the program, whatever
    // the address; `wrapping_add` computes it without dereferencing.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>(field.wrapping_add(i).cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (field, i);
}

/// The position wrapped into the box in the periodic directions, m.
fn wrap(x: [f64; 3], g: &Grid, periodic_y: bool) -> [f64; 3] {
    crate::solid_fraction::wrap(x, g, [true, periodic_y, true])
}
