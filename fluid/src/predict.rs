//! Predictor: `u* = u^n + dt [AB2(advection) + viscous - grad p^n / rho + f]`, eqs. (3)-(4),
//! with the viscous term by Crank-Nicolson (Helmholtz solve) or AB2.
//!
//! With `H = -d(u_j u_i)/dx_j` (+ `nu L u` when the viscous term is explicit), the
//! variable-step AB2 weights are `b1 = 1 + dt/(2 dt_old)`, `b0 = -dt/(2 dt_old)`
//! (first step: forward Euler). Crank-Nicolson is solved in increment form
//! (Kim & Moin 1985; CaNS, Costa 2018, eq. 6):
//! `(1 - nu dt/2 L) (u* - u^n) = dt [b1 H^n + b0 H^(n-1) - grad p^n / rho + f + nu L u^n]`,
//! whose wall conditions are homogeneous because the wall velocities are constant.

use rayon::prelude::*;

use crate::grid::Component;
use crate::operators::Stencil;
use crate::params::ViscousScheme;
use crate::solver::FluidSolver;

/// The advective tendencies `-d(u_j u_i)/dx_j` of the three components, row by row: the
/// energy-conserving divergence form of `Stencil::adv_u`, `adv_v`, `adv_w` (tested against
/// them) with the neighbouring rows as slices and the x neighbours wrapped only at the ends.
/// The wall rows are told apart at compile time ([`AdvRows::point`]), so the points of a
/// row away from the ends run without a branch.
#[allow(clippy::too_many_arguments)] // three fields in, three tendencies out
fn advection_rows(
    st: &Stencil,
    u: &[f64],
    v: &[f64],
    w: &[f64],
    hu: &mut [f64],
    hv: &mut [f64],
    hw: &mut [f64],
) {
    let [nx, ny, _] = st.n;
    let plane = nx * ny;
    let walls = st.walls;
    hu.par_chunks_mut(plane)
        .zip(hv.par_chunks_mut(plane))
        .zip(hw.par_chunks_mut(plane))
        .enumerate()
        .for_each(|(k, ((pu, pv), pw))| {
            let (kp, km) = (st.kp[k], st.km[k]);
            let r = |f, j, kk| row_at(f, st.id(0, j, kk), nx);
            for j in 0..ny {
                let (jp, jm) = (st.jp[j], st.jm[j]);
                let o = j * nx;
                let rows = AdvRows {
                    inv_h: st.inv_h,
                    u0: r(u, j, k),
                    v0: r(v, j, k),
                    w0: r(w, j, k),
                    u_jp: r(u, jp, k),
                    u_jm: r(u, jm, k),
                    u_kp: r(u, j, kp),
                    u_km: r(u, j, km),
                    v_jp: r(v, jp, k),
                    v_jm: r(v, jm, k),
                    v_kp: r(v, j, kp),
                    v_km: r(v, j, km),
                    v_jp_km: r(v, jp, km),
                    w_jp: r(w, jp, k),
                    w_jm: r(w, jm, k),
                    w_kp: r(w, j, kp),
                    w_km: r(w, j, km),
                    w_jm_kp: r(w, jm, kp),
                };
                let out = (&mut pu[o..o + nx], &mut pv[o..o + nx], &mut pw[o..o + nx]);
                match (walls && j + 1 == ny, walls && j == 0) {
                    (false, false) => rows.row::<false, false>(st, out),
                    (true, false) => rows.row::<true, false>(st, out),
                    (false, true) => rows.row::<false, true>(st, out),
                    (true, true) => rows.row::<true, true>(st, out),
                }
            }
        });
}

/// The rows around one x row of the three components that its advective tendencies read.
struct AdvRows<'a> {
    inv_h: [f64; 3],
    u0: &'a [f64],
    v0: &'a [f64],
    w0: &'a [f64],
    u_jp: &'a [f64],
    u_jm: &'a [f64],
    u_kp: &'a [f64],
    u_km: &'a [f64],
    v_jp: &'a [f64],
    v_jm: &'a [f64],
    v_kp: &'a [f64],
    v_km: &'a [f64],
    v_jp_km: &'a [f64],
    w_jp: &'a [f64],
    w_jm: &'a [f64],
    w_kp: &'a [f64],
    w_km: &'a [f64],
    w_jm_kp: &'a [f64],
}

impl AdvRows<'_> {
    /// The tendencies of the whole row: the ends with the periodic wrap, the points between
    /// with `i +- 1`.
    #[inline(always)]
    fn row<const TOP: bool, const BOT: bool>(
        &self,
        st: &Stencil,
        (ou, ov, ow): (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        let nx = ou.len();
        for i in 1..nx.saturating_sub(1) {
            let (a, b, c) = self.point::<TOP, BOT>(i, i + 1, i - 1);
            (ou[i], ov[i], ow[i]) = (a, b, c);
        }
        for i in [0, nx - 1] {
            let (a, b, c) = self.point::<TOP, BOT>(i, st.ip[i], st.im[i]);
            (ou[i], ov[i], ow[i]) = (a, b, c);
        }
    }

    /// `(H_u, H_v, H_w)` at point `i` with x neighbours `ip`, `im`; `TOP` / `BOT`: the row
    /// next to the top / bottom wall (walls in y), where the wall face terms vanish.
    #[inline(always)]
    fn point<const TOP: bool, const BOT: bool>(
        &self,
        i: usize,
        ip: usize,
        im: usize,
    ) -> (f64, f64, f64) {
        let [idx, idy, idz] = self.inv_h;
        let (u0, v0, w0) = (self.u0, self.v0, self.w0);
        let (u_jp, u_jm, u_kp, u_km) = (self.u_jp, self.u_jm, self.u_kp, self.u_km);
        let (v_jp, v_jm, v_kp, v_km) = (self.v_jp, self.v_jm, self.v_kp, self.v_km);
        let (w_jp, w_jm, w_kp, w_km) = (self.w_jp, self.w_jm, self.w_kp, self.w_km);
        let (v_jp_km, w_jm_kp) = (self.v_jp_km, self.w_jm_kp);
        // u at its x-face.
        let uc = u0[i];
        let ue = 0.5 * (uc + u0[ip]);
        let uw = 0.5 * (u0[im] + uc);
        let fx = (ue * ue - uw * uw) * idx;
        let gn = if TOP {
            0.0
        } else {
            0.25 * (v_jp[im] + v_jp[i]) * (uc + u_jp[i])
        };
        let gs = if BOT {
            0.0
        } else {
            0.25 * (v0[im] + v0[i]) * (u_jm[i] + uc)
        };
        let hn = 0.25 * (w_kp[im] + w_kp[i]) * (uc + u_kp[i]);
        let hs = 0.25 * (w0[im] + w0[i]) * (u_km[i] + uc);
        let hu = -(fx + (gn - gs) * idy + (hn - hs) * idz);
        // v at its y-face (0 on a wall face).
        let hv = if BOT {
            0.0
        } else {
            let vc = v0[i];
            let ge = 0.25 * (u0[ip] + u_jm[ip]) * (vc + v0[ip]);
            let gw = 0.25 * (u0[i] + u_jm[i]) * (v0[im] + vc);
            let vn_face = if TOP { 0.0 } else { v_jp[i] };
            let vn = 0.5 * (vc + vn_face);
            let vs = 0.5 * (v_jm[i] + vc);
            let hn = 0.25 * (w_kp[i] + w_jm_kp[i]) * (vc + v_kp[i]);
            let hs = 0.25 * (w0[i] + w_jm[i]) * (v_km[i] + vc);
            -((ge - gw) * idx + (vn * vn - vs * vs) * idy + (hn - hs) * idz)
        };
        // w at its z-face.
        let wc = w0[i];
        let ge = 0.25 * (u0[ip] + u_km[ip]) * (wc + w0[ip]);
        let gw = 0.25 * (u0[i] + u_km[i]) * (w0[im] + wc);
        let gn = if TOP {
            0.0
        } else {
            0.25 * (v_jp[i] + v_jp_km[i]) * (wc + w_jp[i])
        };
        let gs = if BOT {
            0.0
        } else {
            0.25 * (v0[i] + v_km[i]) * (w_jm[i] + wc)
        };
        let wt = 0.5 * (wc + w_kp[i]);
        let wb = 0.5 * (w_km[i] + wc);
        let hw = -((ge - gw) * idx + (gn - gs) * idy + (wt * wt - wb * wb) * idz);
        (hu, hv, hw)
    }
}

/// The row `&f[b..b + n]` (a function, so the slice borrows the field, not a closure).
#[inline(always)]
fn row_at(f: &[f64], b: usize, n: usize) -> &[f64] {
    &f[b..b + n]
}

/// The scalars of the predictor's assembly.
struct Coefficients {
    dt: f64,
    b1: f64,
    b0: f64,
    nu: f64,
    inv_rho: f64,
    implicit: bool,
}

/// The predictor increment of one velocity component, row by row (x rows are contiguous):
/// the 7-point Laplacian of `f` with the wall closure of its staggering (`u`, `w`: image
/// ghost `2 f_wall - f` at the walls; `v`: `v = 0` on the wall faces), the pressure gradient
/// in the component's direction, and `dt [b1 H + b0 H_old - grad p / rho + force (+ nu L f)]`
/// into `d`; with explicit viscosity `nu L f` is added to `h` first, for the rows of z-plane
/// `k` (`hp`, `dp`: that plane of `h` and `d`). The same arithmetic as the point operators
/// of `Stencil` (tested against them), at a fraction of their cost.
#[allow(clippy::too_many_arguments)] // one component's arrays, borrowed apart
fn viscous_plane(
    st: &Stencil,
    comp: Component,
    f: &[f64],
    p: &[f64],
    wall: [f64; 2],
    force: f64,
    h_old: &[f64],
    (hp, dp): (&mut [f64], &mut [f64]),
    k: usize,
    c: &Coefficients,
) {
    let [nx, ny, _] = st.n;
    let [ix2, iy2, iz2] = st.inv_h2;
    let walls = st.walls;
    let (kp, km) = (st.kp[k], st.km[k]);
    for j in 0..ny {
        let o = j * nx;
        let (hr, dr) = (&mut hp[o..o + nx], &mut dp[o..o + nx]);
        if comp == Component::V && walls && j == 0 {
            // Wall face: v = 0 for all time.
            hr.fill(0.0);
            dr.fill(0.0);
            continue;
        }
        let row = |jj: usize, kk: usize| {
            let b = st.id(0, jj, kk);
            &f[b..b + nx]
        };
        let prow = |jj: usize, kk: usize| {
            let b = st.id(0, jj, kk);
            &p[b..b + nx]
        };
        let fc = row(j, k);
        let ft = row(j, kp);
        let fb = row(j, km);
        let top = walls && j + 1 == ny;
        let bottom = walls && j == 0;
        // North and south neighbours in y, or the wall closure.
        let fno = (!top).then(|| row(st.jp[j], k));
        let fso = (!bottom).then(|| row(st.jm[j], k));
        let hold = &h_old[st.id(0, j, k)..st.id(0, j, k) + nx];
        let pc = prow(j, k);
        let pg: Option<&[f64]> = match comp {
            Component::U | Component::P => None,
            Component::V => Some(prow(st.jm[j], k)),
            Component::W => Some(prow(j, km)),
        };
        let ginv = match comp {
            Component::U | Component::P => st.inv_h[0],
            Component::V => st.inv_h[1],
            Component::W => st.inv_h[2],
        };
        // The Laplacian and the pressure gradient at point i, any row (the wall
        // closure where a y neighbour is missing, the periodic wrap at the ends).
        let lap_grad = |i: usize| {
            let (ip, im) = if i == 0 || i + 1 == nx {
                (st.ip[i], st.im[i])
            } else {
                (i + 1, i - 1)
            };
            let x = fc[i];
            let n_ = match fno {
                Some(r) => r[i],
                None if comp == Component::V => 0.0,
                None => 2.0 * wall[1] - x,
            };
            let s_ = match fso {
                Some(r) => r[i],
                None => 2.0 * wall[0] - x,
            };
            let lap = (fc[ip] - 2.0 * x + fc[im]) * ix2
                + (n_ - 2.0 * x + s_) * iy2
                + (ft[i] - 2.0 * x + fb[i]) * iz2;
            let grad = match pg {
                None => (pc[i] - pc[im]) * ginv,
                Some(q) => (pc[i] - q[i]) * ginv,
            };
            (lap, grad)
        };
        // Rows away from the walls (all rows when periodic): both y neighbours are
        // rows of the field, so the points 1 .. nx-1 need no branch at all and
        // vectorise; the same arithmetic, in the same order, as `lap_grad`.
        if let (Some(fno), Some(fso)) = (fno, fso)
            && nx >= 3
        {
            let row = Row {
                fc,
                ft,
                fb,
                fno,
                fso,
                hold,
                pc,
                pg,
            };
            interior_points(&row, hr, dr, [ix2, iy2, iz2], ginv, force, c);
            for i in [0, nx - 1] {
                let (lap, grad) = lap_grad(i);
                assemble(&mut hr[i], &mut dr[i], hold[i], lap, grad, force, c);
            }
            continue;
        }
        for i in 0..nx {
            let (lap, grad) = lap_grad(i);
            assemble(&mut hr[i], &mut dr[i], hold[i], lap, grad, force, c);
        }
    }
}

/// The neighbouring rows of one row of a velocity component, all of length `nx`.
struct Row<'a> {
    fc: &'a [f64],
    ft: &'a [f64],
    fb: &'a [f64],
    fno: &'a [f64],
    fso: &'a [f64],
    hold: &'a [f64],
    pc: &'a [f64],
    /// The pressure row the gradient differences against (`None`: the x neighbour in `pc`).
    pg: Option<&'a [f64]>,
}

/// The predictor increment at one point from its Laplacian and pressure gradient (see
/// [`viscous_plane`]).
#[inline(always)]
fn assemble(
    h: &mut f64,
    d: &mut f64,
    hold: f64,
    lap: f64,
    grad: f64,
    force: f64,
    c: &Coefficients,
) {
    if c.implicit {
        *d = c.dt * (c.b1 * *h + c.b0 * hold - grad * c.inv_rho + force + c.nu * lap);
    } else {
        *h += c.nu * lap;
        *d = c.dt * (c.b1 * *h + c.b0 * hold - grad * c.inv_rho + force);
    }
}

/// [`viscous_plane`] at the points `1 .. nx - 1` of a row whose y neighbours are field rows:
/// straight-line code over equal-length slices (no wrap, no wall closure), so the bounds
/// checks go and the loop vectorises.
#[inline(always)]
fn interior_points(
    r: &Row<'_>,
    h: &mut [f64],
    d: &mut [f64],
    [ix2, iy2, iz2]: [f64; 3],
    ginv: f64,
    force: f64,
    c: &Coefficients,
) {
    let n = r.fc.len() - 2;
    let (w, x, e) = (&r.fc[..n], &r.fc[1..n + 1], &r.fc[2..n + 2]);
    let (no, so) = (&r.fno[1..n + 1], &r.fso[1..n + 1]);
    let (t, b) = (&r.ft[1..n + 1], &r.fb[1..n + 1]);
    let hold = &r.hold[1..n + 1];
    let (h, d) = (&mut h[1..n + 1], &mut d[1..n + 1]);
    let pc = &r.pc[1..n + 1];
    // The pressure the gradient subtracts: the west neighbour for u, the row below (v) or
    // behind (w) otherwise.
    let pq = match r.pg {
        None => &r.pc[..n],
        Some(q) => &q[1..n + 1],
    };
    let lap = |i: usize| {
        let xi = x[i];
        (e[i] - 2.0 * xi + w[i]) * ix2
            + (no[i] - 2.0 * xi + so[i]) * iy2
            + (t[i] - 2.0 * xi + b[i]) * iz2
    };
    // The scheme chosen outside the loop, so that each loop is branch-free.
    if c.implicit {
        for i in 0..n {
            let grad = (pc[i] - pq[i]) * ginv;
            d[i] = c.dt * (c.b1 * h[i] + c.b0 * hold[i] - grad * c.inv_rho + force + c.nu * lap(i));
        }
    } else {
        for i in 0..n {
            let grad = (pc[i] - pq[i]) * ginv;
            h[i] += c.nu * lap(i);
            d[i] = c.dt * (c.b1 * h[i] + c.b0 * hold[i] - grad * c.inv_rho + force);
        }
    }
}

impl FluidSolver {
    /// Advective tendency `H^n = -d(u_j u_i)/dx_j` of every component into `h_new`.
    pub(crate) fn advection(&mut self) {
        let st = &self.stencil;
        let (u, v, w) = (&self.u[..], &self.v[..], &self.w[..]);
        let [hu, hv, hw] = &mut self.h_new;
        advection_rows(st, u, v, w, hu, hv, hw);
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
        let c = Coefficients {
            dt,
            b1,
            b0,
            nu,
            inv_rho,
            implicit,
        };
        // The three components plane by plane in one parallel loop (one fork and join per
        // step instead of three; the pressure rows are read while in cache).
        let plane = st.n[0] * st.n[1];
        hu.par_chunks_mut(plane)
            .zip(du.par_chunks_mut(plane))
            .zip(hv.par_chunks_mut(plane).zip(dv.par_chunks_mut(plane)))
            .zip(hw.par_chunks_mut(plane).zip(dw.par_chunks_mut(plane)))
            .enumerate()
            .for_each(|(k, ((pu, pv), pw))| {
                viscous_plane(st, Component::U, u, p, wall_u, f[0], ou, pu, k, &c);
                viscous_plane(st, Component::V, v, p, [0.0; 2], f[1], ov, pv, k, &c);
                viscous_plane(st, Component::W, w, p, [0.0; 2], f[2], ow, pw, k, &c);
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
        let plane = self.stencil.n[0] * self.stencil.n[1];
        let add = |f: &mut [f64], d: &[f64]| f.iter_mut().zip(d).for_each(|(x, y)| *x += y);
        let [du, dv, dw] = &self.du;
        self.u
            .par_chunks_mut(plane)
            .zip(self.v.par_chunks_mut(plane))
            .zip(self.w.par_chunks_mut(plane))
            .zip(du.par_chunks(plane))
            .zip(dv.par_chunks(plane).zip(dw.par_chunks(plane)))
            .for_each(|((((u, v), w), du), (dv, dw))| {
                add(u, du);
                add(v, dv);
                add(w, dw);
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{FluidParams, YBoundary};
    use crate::testing::noise;

    /// The advection rows equal the point operators `adv_u`, `adv_v`, `adv_w` to round-off.
    #[test]
    fn advection_rows_match_the_point_operators() {
        for y_boundary in [YBoundary::Walls, YBoundary::Periodic] {
            let params = FluidParams {
                cells: [5, 7, 6],
                y_boundary,
                ..FluidParams::default()
            };
            let mut s = FluidSolver::new(&params).unwrap();
            let n = s.grid.len();
            s.u = noise(n, 1);
            s.v = noise(n, 2);
            s.w = noise(n, 3);
            s.advection();
            let st = &s.stencil;
            let [nx, ny, nz] = st.n;
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let id = st.id(i, j, k);
                        let want = [
                            st.adv_u(&s.u, &s.v, &s.w, i, j, k),
                            st.adv_v(&s.u, &s.v, &s.w, i, j, k),
                            st.adv_w(&s.u, &s.v, &s.w, i, j, k),
                        ];
                        for c in 0..3 {
                            let got = s.h_new[c][id];
                            assert!(
                                (got - want[c]).abs() <= 1e-12 * want[c].abs().max(1.0),
                                "{y_boundary:?} component {c} at ({i},{j},{k}): {got} vs {}",
                                want[c]
                            );
                        }
                    }
                }
            }
        }
    }

    /// The row kernels give the same increments as the point operators of `Stencil`
    /// (`lap_centre_y`, `lap_face_y`, `grad_*`), to round-off, for walls and periodic y,
    /// both viscous schemes, on odd sizes with random fields.
    #[test]
    fn rows_match_the_point_operators() {
        for y_boundary in [YBoundary::Walls, YBoundary::Periodic] {
            for viscous in [ViscousScheme::CrankNicolson, ViscousScheme::AdamsBashforth2] {
                let params = FluidParams {
                    cells: [5, 7, 6],
                    y_boundary,
                    viscous,
                    wall_velocity: [-0.3, 0.4],
                    body_force: [1.0, -2.0, 0.5],
                    ..FluidParams::default()
                };
                let mut s = FluidSolver::new(&params).unwrap();
                let n = s.grid.len();
                s.u = noise(n, 1);
                s.v = noise(n, 2);
                s.w = noise(n, 3);
                s.p = noise(n, 4);
                for c in 0..3 {
                    s.h_new[c] = noise(n, 10 + c as u64);
                    s.h_old[c] = noise(n, 20 + c as u64);
                }
                s.dt_old = Some(2e-9);
                let h_before = s.h_new.clone();
                let dt = 3e-9;
                s.viscous_rhs(dt);
                let (b1, b0) = (1.0 + 0.5 * dt / 2e-9, -0.5 * dt / 2e-9);
                let st = &s.stencil;
                let walls = y_boundary == YBoundary::Walls;
                let wall_u = if walls {
                    params.wall_velocity
                } else {
                    [0.0; 2]
                };
                let implicit = viscous == ViscousScheme::CrankNicolson;
                let (nu, inv_rho) = (s.nu, 1.0 / params.density);
                let [nx, ny, nz] = st.n;
                let mut worst = 0.0f64;
                for k in 0..nz {
                    for j in 0..ny {
                        for i in 0..nx {
                            let id = st.id(i, j, k);
                            for c in 0..3 {
                                let (lap, grad) = match c {
                                    0 => (
                                        st.lap_centre_y(&s.u, wall_u, i, j, k),
                                        st.grad_x(&s.p, i, j, k),
                                    ),
                                    1 => (st.lap_face_y(&s.v, i, j, k), st.grad_y(&s.p, i, j, k)),
                                    _ => (
                                        st.lap_centre_y(&s.w, [0.0; 2], i, j, k),
                                        st.grad_z(&s.p, i, j, k),
                                    ),
                                };
                                let (mut h, ho) = (h_before[c][id], s.h_old[c][id]);
                                let f = params.body_force[c];
                                let d = if c == 1 && walls && j == 0 {
                                    h = 0.0;
                                    0.0
                                } else if implicit {
                                    dt * (b1 * h + b0 * ho - grad * inv_rho + f + nu * lap)
                                } else {
                                    h += nu * lap;
                                    dt * (b1 * h + b0 * ho - grad * inv_rho + f)
                                };
                                let scale = d.abs().max(1e-30);
                                worst = worst.max((s.du[c][id] - d).abs() / scale.max(1e-6));
                                assert!(
                                    (s.h_new[c][id] - h).abs() <= 1e-12 * h.abs().max(1.0),
                                    "h of component {c} at ({i},{j},{k})"
                                );
                            }
                        }
                    }
                }
                assert!(
                    worst < 1e-12,
                    "{y_boundary:?} {viscous:?}: worst relative {worst:e}"
                );
            }
        }
    }
}
