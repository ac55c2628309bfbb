//! Predictor: `u* = u^n + dt [AB2(advection) + viscous - grad p^n / rho + f]`, eqs. (3)-(4),
//! with the viscous term by Crank-Nicolson (Helmholtz solve) or AB2.
//!
//! With `H = -d(u_j u_i)/dx_j` (+ `nu L u` when the viscous term is explicit), the
//! variable-step AB2 weights are `b1 = 1 + dt/(2 dt_old)`, `b0 = -dt/(2 dt_old)`
//! (first step: forward Euler). Crank-Nicolson is solved in increment form
//! (Kim & Moin 1985; CaNS, Costa 2018, eq. 6):
//! `(1 - nu dt/2 L) (u* - u^n) = dt [b1 H^n + b0 H^(n-1) - grad p^n / rho + f + nu L u^n]`,
//! whose wall conditions are homogeneous because the wall velocities are constant.

use crate::kernel;
use crate::params::ViscousScheme;
use crate::solver::FluidSolver;

impl FluidSolver {
    /// Advective tendency `H^n = -d(u_j u_i)/dx_j` of every component into `h_new`.
    pub(crate) fn advection(&mut self) {
        let st = &self.stencil;
        let (u, v, w) = (&self.u[..], &self.v[..], &self.w[..]);
        let [hu, hv, hw] = &mut self.h_new;
        kernel::fill(st.n, hu, |i, j, k| st.adv_u(u, v, w, i, j, k));
        kernel::fill(st.n, hv, |i, j, k| st.adv_v(u, v, w, i, j, k));
        kernel::fill(st.n, hw, |i, j, k| st.adv_w(u, v, w, i, j, k));
    }

    /// Viscous term and predictor, first half: assembles the explicit increments
    /// `du = dt [b1 H^n + b0 H^(n-1) - grad p^n / rho + f + nu L u^n]` (the right-hand side
    /// of the Crank-Nicolson solve; with AB2 the whole predictor increment). `u^n + du` is
    /// the explicit predictor a forcing stage acts on.
    pub(crate) fn viscous_rhs(&mut self, dt: f64) {
        let (b1, b0) = match self.dt_old {
            Some(dt_old) => (1.0 + 0.5 * dt / dt_old, -0.5 * dt / dt_old),
            None => (1.0, 0.0),
        };
        let implicit = self.params.viscous == ViscousScheme::CrankNicolson;
        let nu = self.nu;
        let inv_rho = 1.0 / self.params.density;
        let f = self.params.body_force;
        let walls = self.stencil.walls;
        let wall_u = if walls {
            self.params.wall_velocity
        } else {
            [0.0; 2]
        };
        let st = &self.stencil;
        let (u, v, w, p) = (&self.u[..], &self.v[..], &self.w[..], &self.p[..]);
        let [hu, hv, hw] = &mut self.h_new;
        let [ou, ov, ow] = &self.h_old;
        let [du, dv, dw] = &mut self.du;
        // dt (b1 H^n + b0 H^(n-1) - grad p / rho + f) + dt nu L u^n (CN);
        // with explicit viscosity nu L u^n is part of H instead.
        let assemble = |h: &mut f64, d: &mut f64, h_old: f64, lap: f64, grad: f64, force: f64| {
            if implicit {
                *d = dt * (b1 * *h + b0 * h_old - grad * inv_rho + force + nu * lap);
            } else {
                *h += nu * lap;
                *d = dt * (b1 * *h + b0 * h_old - grad * inv_rho + force);
            }
        };
        kernel::update2(st.n, hu, du, |i, j, k, h, d| {
            let id = st.id(i, j, k);
            let lap = st.lap_centre_y(u, wall_u, i, j, k);
            assemble(h, d, ou[id], lap, st.grad_x(p, i, j, k), f[0]);
        });
        kernel::update2(st.n, hv, dv, |i, j, k, h, d| {
            if walls && j == 0 {
                // Wall face: v = 0 for all time.
                *h = 0.0;
                *d = 0.0;
                return;
            }
            let id = st.id(i, j, k);
            let lap = st.lap_face_y(v, i, j, k);
            assemble(h, d, ov[id], lap, st.grad_y(p, i, j, k), f[1]);
        });
        kernel::update2(st.n, hw, dw, |i, j, k, h, d| {
            let id = st.id(i, j, k);
            let lap = st.lap_centre_y(w, [0.0; 2], i, j, k);
            assemble(h, d, ow[id], lap, st.grad_z(p, i, j, k), f[2]);
        });
    }

    /// Viscous term and predictor, second half: solves the Crank-Nicolson Helmholtz
    /// problems `(1 - nu dt/2 L) du' = du` if implicit, and sets `u <- u* = u^n + du'`.
    pub(crate) fn viscous_solve(&mut self, dt: f64) {
        let implicit = self.params.viscous == ViscousScheme::CrankNicolson;
        let nu = self.nu;
        if implicit {
            let alpha = 0.5 * nu * dt;
            self.spectral.refactor(&mut self.op_uw, 1.0, -alpha);
            self.spectral.refactor(&mut self.op_v, 1.0, -alpha);
            let [du, dv, dw] = &mut self.du;
            self.spectral.solve_pair(&self.op_uw, du, dw);
            self.spectral.solve(&self.op_v, dv);
        }
        let n = self.stencil.n;
        let [du, dv, dw] = &self.du;
        kernel::update(n, &mut self.u, |i, j, k, x| {
            *x += du[i + n[0] * (j + n[1] * k)]
        });
        kernel::update(n, &mut self.v, |i, j, k, x| {
            *x += dv[i + n[0] * (j + n[1] * k)]
        });
        kernel::update(n, &mut self.w, |i, j, k, x| {
            *x += dw[i + n[0] * (j + n[1] * k)]
        });
    }
}
