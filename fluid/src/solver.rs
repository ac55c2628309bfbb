//! The fluid solver's state, construction, initial conditions and accessors.

use crate::diagnostics::PlaneSums;
use crate::error::FluidError;
use crate::grid::Grid;
use crate::operators::Stencil;
use crate::params::{FluidParams, YBoundary};
use crate::spectral::{SpectralSolver, YKind, YOperator};
use crate::timers::StageTimers;

/// Incompressible Navier-Stokes solver on a staggered grid (paper section 3, eqs. 3-5).
///
/// Fields are in SI units with the layout and staggering described on [`Grid`]:
/// `u`, `v`, `w` in m/s on the x-, y-, z-faces, `p` in Pa at the cell centres.
pub struct FluidSolver {
    pub(crate) params: FluidParams,
    pub(crate) grid: Grid,
    pub(crate) stencil: Stencil,
    /// Kinematic viscosity, m^2/s.
    pub(crate) nu: f64,
    pub(crate) u: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) w: Vec<f64>,
    pub(crate) p: Vec<f64>,
    /// AB2 history: the explicit tendency `H` of the last step (advection, plus `nu L u`
    /// with AB2 viscosity), m/s^2; the predictor replaces it by this step's as it reads it.
    pub(crate) h: [Vec<f64>; 3],
    /// Predictor increments `u* - u^n`, m/s.
    pub(crate) du: [Vec<f64>; 3],
    /// Divergence of `u*`, 1/s (written only with Crank-Nicolson, whose pressure update
    /// reads it).
    pub(crate) div: Vec<f64>,
    /// Pressure-correction potential, m^2/s^2.
    pub(crate) phi: Vec<f64>,
    pub(crate) spectral: SpectralSolver,
    pub(crate) op_p: YOperator,
    pub(crate) op_uw: YOperator,
    pub(crate) op_v: YOperator,
    pub(crate) time: f64,
    /// Previous time step (None before the first step: AB2 starts with Euler).
    pub(crate) dt_old: Option<f64>,
    pub(crate) timers: StageTimers,
    /// `max|u|`, `max|v|`, `max|w|` of the velocity as the last step left it (its
    /// diagnostics), m/s, for the next step's stability check; `None` once anything else
    /// may have changed the velocity.
    pub(crate) maxima: Option<[f64; 3]>,
    /// Whether the per-step stability check is skipped ([`Self::set_unguarded_time_step`]).
    pub(crate) unguarded: bool,
    /// The per-step diagnostics' sums, one entry per z-plane (no allocation in the loop).
    pub(crate) plane_sums: Vec<PlaneSums>,
    /// One x row of divergences per z-plane, for the same pass.
    pub(crate) div_rows: Vec<f64>,
}

impl std::fmt::Debug for FluidSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FluidSolver")
            .field("params", &self.params)
            .field("time", &self.time)
            .finish_non_exhaustive()
    }
}

impl FluidSolver {
    /// Solver at rest (`u = v = w = p = 0`, t = 0) for `params`; plans the FFTs and factors
    /// the Poisson operator (allocates; the time loop then does not).
    pub fn new(params: &FluidParams) -> Result<Self, FluidError> {
        params.validate()?;
        let grid = Grid::new(params.size, params.cells);
        let walls = params.y_boundary == YBoundary::Walls;
        let stencil = Stencil::new(&grid, walls);
        let spectral = SpectralSolver::new(&grid);
        let (kp, kc, kf) = if walls {
            (
                YKind::CentreNeumann,
                YKind::CentreDirichlet,
                YKind::FaceDirichlet,
            )
        } else {
            (YKind::Periodic, YKind::Periodic, YKind::Periodic)
        };
        let op_p = spectral.operator(kp, 0.0, 1.0);
        // Helmholtz factors are (re)made for the first dt in the predictor.
        let op_uw = spectral.operator(kc, 1.0, 0.0);
        let op_v = spectral.operator(kf, 1.0, 0.0);
        let n = grid.len();
        let z = || vec![0.0; n];
        Ok(Self {
            params: params.clone(),
            nu: params.kinematic_viscosity(),
            grid,
            stencil,
            u: z(),
            v: z(),
            w: z(),
            p: z(),
            h: [z(), z(), z()],
            du: [z(), z(), z()],
            div: z(),
            phi: z(),
            spectral,
            op_p,
            op_uw,
            op_v,
            time: 0.0,
            dt_old: None,
            timers: StageTimers::default(),
            maxima: None,
            unguarded: false,
            plane_sums: vec![PlaneSums::default(); params.cells[2]],
            div_rows: vec![0.0; params.cells[0] * params.cells[2]],
        })
    }

    /// Sets `u` to the steady plane-Couette profile, linear in y between the two wall
    /// velocities (`u(y) = U_0 + (U_1 - U_0) y / Ly` at the cell centres), `v = w = p = 0`,
    /// and restarts the AB2 history. With periodic y it sets the fluid at rest.
    pub fn set_linear_shear_profile(&mut self) {
        let [nx, ny, nz] = self.grid.cells;
        let [u0, u1] = match self.params.y_boundary {
            YBoundary::Walls => self.params.wall_velocity,
            YBoundary::Periodic => [0.0; 2],
        };
        let ly = self.grid.size[1];
        for k in 0..nz {
            for j in 0..ny {
                let y = (j as f64 + 0.5) * self.grid.spacing[1];
                let val = u0 + (u1 - u0) * y / ly;
                let row = self.grid.index(0, j, k);
                self.u[row..row + nx].fill(val);
            }
        }
        self.v.fill(0.0);
        self.w.fill(0.0);
        self.p.fill(0.0);
        self.dt_old = None;
        self.maxima = None;
    }

    /// Sets the velocity from functions of the position (m) of each staggered point, m/s,
    /// `p = 0`, and restarts the AB2 history. The field is used as given (not projected);
    /// with walls `v` on the wall face is forced to 0.
    pub fn set_velocity(
        &mut self,
        fu: impl Fn([f64; 3]) -> f64,
        fv: impl Fn([f64; 3]) -> f64,
        fw: impl Fn([f64; 3]) -> f64,
    ) {
        use crate::grid::Component;
        let [nx, ny, nz] = self.grid.cells;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let id = self.grid.index(i, j, k);
                    self.u[id] = fu(self.grid.position(Component::U, i, j, k));
                    self.v[id] = fv(self.grid.position(Component::V, i, j, k));
                    self.w[id] = fw(self.grid.position(Component::W, i, j, k));
                }
            }
        }
        self.p.fill(0.0);
        self.boundary();
        self.dt_old = None;
        self.maxima = None;
    }

    /// Mutable access to the velocity for initial conditions or coupling (m/s, layout of
    /// [`Grid`]); restarts the AB2 history. The caller keeps `v = 0` on the wall face.
    pub fn velocity_mut(&mut self) -> crate::forcing::VelocityMut<'_> {
        self.dt_old = None;
        self.maxima = None;
        crate::forcing::VelocityMut {
            u: &mut self.u,
            v: &mut self.v,
            w: &mut self.w,
        }
    }

    /// Projects the current velocity onto the discretely divergence-free fields
    /// (`u <- u - grad phi`, `L phi = div u`), leaving `p` unchanged. For initial conditions.
    pub fn project(&mut self) {
        self.maxima = None;
        self.boundary();
        // poisson(1) solves L phi = div(u) / 1; correct-like update with dt = 1.
        self.poisson(1.0, &mut || {});
        let st = &self.stencil;
        let phi = &self.phi[..];
        let walls = st.walls;
        crate::kernel::update(st.n, &mut self.u, |i, j, k, x| {
            *x -= st.grad_x(phi, i, j, k)
        });
        crate::kernel::update(st.n, &mut self.v, |i, j, k, x| {
            if !(walls && j == 0) {
                *x -= st.grad_y(phi, i, j, k);
            }
        });
        crate::kernel::update(st.n, &mut self.w, |i, j, k, x| {
            *x -= st.grad_z(phi, i, j, k)
        });
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.time
    }
    /// x-velocity on the x-faces, m/s (layout and positions: [`Grid`]).
    pub fn u(&self) -> &[f64] {
        &self.u
    }
    /// y-velocity on the y-faces, m/s (layout and positions: [`Grid`]).
    pub fn v(&self) -> &[f64] {
        &self.v
    }
    /// z-velocity on the z-faces, m/s (layout and positions: [`Grid`]).
    pub fn w(&self) -> &[f64] {
        &self.w
    }
    /// Pressure at the cell centres, Pa, up to an additive constant (layout: [`Grid`]).
    pub fn p(&self) -> &[f64] {
        &self.p
    }
    /// The grid: cells, sizes (m), spacing (m), layout and staggering.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    /// The parameters the solver was made with.
    pub fn params(&self) -> &FluidParams {
        &self.params
    }
    /// Wall-clock time per stage since construction or [`Self::reset_timers`].
    pub fn timers(&self) -> &StageTimers {
        &self.timers
    }
    /// Sets all stage timers to zero.
    pub fn reset_timers(&mut self) {
        self.timers = StageTimers::default();
    }
    /// Skips (true) the stability check of every following step, so that a step above the
    /// CFL or viscous bound is taken as given and an unstable one grows until the
    /// non-finite check stops it: only for the time-step bounds study.
    pub fn set_unguarded_time_step(&mut self, on: bool) {
        self.unguarded = on;
    }
}
