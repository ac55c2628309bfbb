//! Predictor: `u* = u^n + dt [AB2(advection) + viscous - grad p^n / rho + f]`, eqs. (3)-(4),
//! with the viscous term by Crank-Nicolson (Helmholtz solve) or AB2.
//!
//! With `H = -d(u_j u_i)/dx_j` (+ `nu L u` when the viscous term is explicit), the
//! variable-step AB2 weights are `b1 = 1 + dt/(2 dt_old)`, `b0 = -dt/(2 dt_old)`
//! (first step: forward Euler). Crank-Nicolson is solved in increment form
//! (Kim & Moin 1985; CaNS, Costa 2018, eq. 6):
//! `(1 - nu dt/2 L) (u* - u^n) = dt [b1 H^n + b0 H^(n-1) - grad p^n / rho + f + nu L u^n]`,
//! whose wall conditions are homogeneous because the wall velocities are constant.

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use crate::grid::Component;
use crate::operators::Stencil;
use crate::params::ViscousScheme;
use crate::simd::multiversion;
use crate::solver::FluidSolver;

multiversion! {
    /// The advective tendencies `-d(u_j u_i)/dx_j` of the three components at the points of
    /// z-plane `k` (`pu`, `pv`, `pw`: that plane of the tendencies): the energy-conserving
    /// divergence form of `Stencil::adv_u`, `adv_v`, `adv_w` (tested against them), with the
    /// neighbouring rows as slices.
    ///
    /// The rows `1 .. ny - 1` have both y neighbours in the plane and no wall face term: they run
    /// as one straight loop over their points, taking the x neighbours `i +- 1` across the row
    /// ends (x rows are contiguous, so those rows are one slice of the plane); each row's two end
    /// points are then computed again with the periodic wrap. The rows next to the walls, or that
    /// wrap in y, go row by row; the wall rows are told apart at compile time
    /// ([`AdvRows::point`]), so no point runs a branch.
    ///
    /// Compiled for the baseline, AVX2 and AVX-512 ([`crate::simd`]); the widest the CPU
    /// has runs.
    fn advection_plane(
        st: &Stencil,
        u: &[f64],
        v: &[f64],
        w: &[f64],
        pu: &mut [f64],
        pv: &mut [f64],
        pw: &mut [f64],
        k: usize,
    ) {
        let [nx, ny, _] = st.n;
        let walls = st.walls;
        let (kp, km) = (st.kp[k], st.km[k]);
        // The `len` points from (0, j, kk) on.
        let at = |f, j, kk, len| row_at(f, st.id(0, j, kk), len);
        let long = if nx >= 3 && ny >= 3 { 1..ny - 1 } else { 0..0 };
        for j in (0..ny).filter(|j| !long.contains(j)) {
            let (jp, jm) = (st.jp[j], st.jm[j]);
            let r = |f, j, kk| at(f, j, kk, nx);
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
        if long.is_empty() {
            return;
        }
        // Rows `long` as one run of points: the neighbour "rows" are runs of the same length.
        let (j0, len) = (long.start, long.len() * nx);
        let r = |f, j, kk| at(f, j, kk, len);
        let rows = AdvRows {
            inv_h: st.inv_h,
            u0: r(u, j0, k),
            v0: r(v, j0, k),
            w0: r(w, j0, k),
            u_jp: r(u, j0 + 1, k),
            u_jm: r(u, j0 - 1, k),
            u_kp: r(u, j0, kp),
            u_km: r(u, j0, km),
            v_jp: r(v, j0 + 1, k),
            v_jm: r(v, j0 - 1, k),
            v_kp: r(v, j0, kp),
            v_km: r(v, j0, km),
            v_jp_km: r(v, j0 + 1, km),
            w_jp: r(w, j0 + 1, k),
            w_jm: r(w, j0 - 1, k),
            w_kp: r(w, j0, kp),
            w_km: r(w, j0, km),
            w_jm_kp: r(w, j0 - 1, kp),
        };
        let o = j0 * nx;
        let (ou, ov, ow) = (
            &mut pu[o..o + len],
            &mut pv[o..o + len],
            &mut pw[o..o + len],
        );
        for i in 1..len - 1 {
            (ou[i], ov[i], ow[i]) = rows.point::<false, false>(i, i + 1, i - 1);
        }
        // The row ends again, with the x neighbour across the periodic boundary.
        for r0 in (0..len).step_by(nx) {
            let last = r0 + nx - 1;
            for (i, ip, im) in [(r0, r0 + 1, last), (last, r0, last - 1)] {
                (ou[i], ov[i], ow[i]) = rows.point::<false, false>(i, ip, im);
            }
        }
    }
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

/// The `n` points `&f[b..b + n]`, a row or a plane (a function, so the slice borrows the
/// field, not a closure).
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

/// How many rows the long loop of [`viscous_plane`] takes at a time: the rows' end
/// values of `H_old` wait on the stack meanwhile (2 per row), and 16 rows of 40 are a loop
/// long enough for wide vectors.
const ROW_BLOCK: usize = 16;

multiversion! {
    /// The predictor increment of one velocity component at the points of z-plane `k`: the
    /// 7-point Laplacian of `f` with the wall closure of its staggering (`u`, `w`: image ghost
    /// `2 f_wall - f` at the walls; `v`: `v = 0` on the wall faces), the pressure gradient in the
    /// component's direction, and `dt [b1 H + b0 H_old - grad p / rho + force (+ nu L f)]` into
    /// `dp`, that plane of `d`. `hn` is the plane's advective tendency `H^n`; `hb`, that plane of
    /// the AB2 history, holds `H_old` on entry and `H` on return, `H = H^n` (`+ nu L f` with
    /// explicit viscosity). The same arithmetic as the point operators of `Stencil` (tested
    /// against them), at a fraction of their cost.
    ///
    /// Every loop is over equal-length slices, so that it vectorises:
    /// - the rows `1 .. ny - 1` have both y neighbours in the plane (walls or not): they run in
    ///   blocks of [`ROW_BLOCK`] rows as one loop over the block's points, taking the x
    ///   neighbours `i +- 1` across the row ends (x rows are contiguous, so a block of rows is
    ///   one slice). Each row's two end points, computed there with the wrong x neighbour, are
    ///   then computed again with the periodic wrap (`H_old` restored first);
    /// - the rows `0` and `ny - 1` go one by one, with the wall closure as a ghost row where a y
    ///   neighbour is missing, and their end points after them.
    ///
    /// Grids under 3 cells in x go point by point ([`lap_grad`]).
    ///
    /// Compiled for the baseline, AVX2 and AVX-512 ([`crate::simd`]); the widest the CPU
    /// has runs.
    fn viscous_plane(
        st: &Stencil,
        comp: Component,
        f: &[f64],
        p: &[f64],
        wall: [f64; 2],
        force: f64,
        hn: &[f64],
        hb: &mut [f64],
        dp: &mut [f64],
        k: usize,
        c: &Coefficients,
    ) {
        let [nx, ny, _] = st.n;
        if nx < 3 {
            for j in 0..ny {
                let o = j * nx;
                if comp == Component::V && st.walls && j == 0 {
                    hb[..nx].fill(0.0);
                    dp[..nx].fill(0.0);
                    continue;
                }
                for i in 0..nx {
                    let (lap, grad) = lap_grad(st, comp, f, p, wall, i, j, k);
                    (hb[o + i], dp[o + i]) = assemble(hn[o + i], hb[o + i], lap, grad, force, c);
                }
            }
            return;
        }
        let plane = nx * ny;
        let (kp, km) = (st.kp[k], st.km[k]);
        let pl = PlaneRows {
            fc: row_at(f, k * plane, plane),
            ft: row_at(f, kp * plane, plane),
            fb: row_at(f, km * plane, plane),
            pc: row_at(p, k * plane, plane),
            pkm: row_at(p, km * plane, plane),
            comp,
            nx,
            inv_h2: st.inv_h2,
            ginv: match comp {
                Component::U | Component::P => st.inv_h[0],
                Component::V => st.inv_h[1],
                Component::W => st.inv_h[2],
            },
        };
        let long = if ny >= 3 { 1..ny - 1 } else { 0..0 };
        for j in (0..ny).filter(|j| !long.contains(j)) {
            let o = j * nx;
            if comp == Component::V && st.walls && j == 0 {
                // Wall face: v = 0 for all time.
                hb[o..o + nx].fill(0.0);
                dp[o..o + nx].fill(0.0);
                continue;
            }
            // The y neighbours: rows of the plane, or the wall closure (`2 f_wall - f`, or 0
            // for v, whose top wall face is not stored).
            let top = st.walls && j + 1 == ny;
            let bottom = st.walls && j == 0;
            let north = if top {
                Ghost::Wall((comp != Component::V).then_some(wall[1]))
            } else {
                Ghost::Row(st.jp[j] * nx)
            };
            let south = if bottom {
                Ghost::Wall(Some(wall[0]))
            } else {
                Ghost::Row(st.jm[j] * nx)
            };
            pl.edge_row(o, north, south, st.jm[j] * nx, hn, hb, dp, force, c);
        }
        for ja in long.clone().step_by(ROW_BLOCK) {
            let jb = (ja + ROW_BLOCK).min(long.end);
            let (a, b) = (ja * nx, jb * nx);
            let mut ends = [[0.0; 2]; ROW_BLOCK];
            for (e, j) in ends.iter_mut().zip(ja..jb) {
                *e = [hb[j * nx], hb[j * nx + nx - 1]];
            }
            let y = (&pl.fc[a + nx..b + nx], &pl.fc[a - nx..b - nx]);
            let pts = pl.run((a, b), y, a - nx, hn);
            points(&pts, &mut hb[a..b], &mut dp[a..b], force, c);
            for (e, j) in ends.iter().zip(ja..jb) {
                let o = j * nx;
                for (i, h_old) in [(o, e[0]), (o + nx - 1, e[1])] {
                    let y = [pl.fc[i + nx], pl.fc[i - nx]];
                    let (lap, grad) = pl.end_point(i, o, y, o - nx);
                    (hb[i], dp[i]) = assemble(hn[i], h_old, lap, grad, force, c);
                }
            }
        }
    }
}

/// The y neighbours of a row next to the walls or across the periodic boundary: the row
/// from an offset of the plane on, or the wall closure, `2 f_wall - f` (`Some(f_wall)`) or
/// 0 (`None`).
#[derive(Clone, Copy)]
enum Ghost {
    Row(usize),
    Wall(Option<f64>),
}

impl Ghost {
    /// The neighbour of the point at offset `i` of its row, whose value is `x`.
    #[inline(always)]
    fn value(self, plane: &[f64], i: usize, x: f64) -> f64 {
        match self {
            Ghost::Row(o) => plane[o + i],
            Ghost::Wall(Some(fw)) => 2.0 * fw - x,
            Ghost::Wall(None) => 0.0,
        }
    }
}

/// One velocity component's planes around z-plane `k` and the constants of its stencil.
struct PlaneRows<'a> {
    /// The component in planes `k`, `k + 1`, `k - 1`.
    fc: &'a [f64],
    ft: &'a [f64],
    fb: &'a [f64],
    /// The pressure in planes `k` and `k - 1`.
    pc: &'a [f64],
    pkm: &'a [f64],
    comp: Component,
    nx: usize,
    inv_h2: [f64; 3],
    /// `1 / h` in the component's direction, 1/m.
    ginv: f64,
}

impl<'a> PlaneRows<'a> {
    /// The neighbours of the points `a .. b` of the plane, with their y neighbours `no`
    /// and `so` and the pressure row below from `pv` on (the gradient of v).
    #[inline(always)]
    fn run<'r>(
        &self,
        (a, b): (usize, usize),
        (no, so): (&'r [f64], &'r [f64]),
        pv: usize,
        hn: &'r [f64],
    ) -> Points<'r>
    where
        'a: 'r,
    {
        let n = b - a;
        Points {
            x: &self.fc[a..b],
            e: &self.fc[a + 1..b + 1],
            w: &self.fc[a - 1..b - 1],
            no,
            so,
            t: &self.ft[a..b],
            b: &self.fb[a..b],
            pc: &self.pc[a..b],
            // The point the gradient subtracts: the west neighbour for u, the row below (v)
            // or the plane behind (w) otherwise.
            pq: match self.comp {
                Component::U | Component::P => &self.pc[a - 1..b - 1],
                Component::V => &self.pc[pv..pv + n],
                Component::W => &self.pkm[a..b],
            },
            hn: &hn[a..b],
            inv_h2: self.inv_h2,
            ginv: self.ginv,
        }
    }

    /// The y neighbours on one side of the points `a .. b` (offsets `c0 ..` of their row):
    /// a row of the plane, or the wall closure, written into `buf`.
    #[inline(always)]
    fn neighbours<'b>(
        &'b self,
        ghost: Ghost,
        (a, b): (usize, usize),
        c0: usize,
        buf: &'b mut [f64; EDGE_CHUNK],
    ) -> &'b [f64] {
        match ghost {
            Ghost::Row(r) => &self.fc[r + c0..r + c0 + (b - a)],
            Ghost::Wall(_) => {
                for (g, &x) in buf.iter_mut().zip(&self.fc[a..b]) {
                    *g = ghost.value(self.fc, 0, x);
                }
                &buf[..b - a]
            }
        }
    }

    /// The Laplacian and the pressure gradient at the end point `i` of the row from `o` on
    /// (`i == o` or `o + nx - 1`: the x neighbour across the periodic boundary), with its y
    /// neighbours' values `[north, south]` and the pressure row below from `pv` on.
    #[inline(always)]
    fn end_point(&self, i: usize, o: usize, [n, s]: [f64; 2], pv: usize) -> (f64, f64) {
        let last = o + self.nx - 1;
        let (e, w) = if i == o { (i + 1, last) } else { (o, i - 1) };
        let pq = match self.comp {
            Component::U | Component::P => self.pc[w],
            Component::V => self.pc[pv + (i - o)],
            Component::W => self.pkm[i],
        };
        let f = self.fc;
        let v = [
            f[i], f[e], f[w], n, s, self.ft[i], self.fb[i], self.pc[i], pq,
        ];
        lap_grad_of(v, self.inv_h2, self.ginv)
    }

    /// [`viscous_plane`] on the row from `o` on that has y neighbours `north` and
    /// `south` (rows or the wall closure) and the pressure row below from `pv` on: its
    /// points `1 .. nx - 1` in chunks of [`EDGE_CHUNK`] (the ghost rows live on the stack),
    /// then its two end points.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn edge_row(
        &self,
        o: usize,
        north: Ghost,
        south: Ghost,
        pv: usize,
        hn: &[f64],
        hb: &mut [f64],
        dp: &mut [f64],
        force: f64,
        c: &Coefficients,
    ) {
        let nx = self.nx;
        let (mut gn, mut gs) = ([0.0; EDGE_CHUNK], [0.0; EDGE_CHUNK]);
        for c0 in (1..nx - 1).step_by(EDGE_CHUNK) {
            let c1 = (c0 + EDGE_CHUNK).min(nx - 1);
            let (a, b) = (o + c0, o + c1);
            let y = (
                self.neighbours(north, (a, b), c0, &mut gn),
                self.neighbours(south, (a, b), c0, &mut gs),
            );
            let pts = self.run((a, b), y, pv + c0, hn);
            points(&pts, &mut hb[a..b], &mut dp[a..b], force, c);
        }
        for i in [o, o + nx - 1] {
            let x = self.fc[i];
            let y = [
                north.value(self.fc, i - o, x),
                south.value(self.fc, i - o, x),
            ];
            let (lap, grad) = self.end_point(i, o, y, pv);
            (hb[i], dp[i]) = assemble(hn[i], hb[i], lap, grad, force, c);
        }
    }
}

/// How many points of a wall row [`PlaneRows::edge_row`] takes at a time (the size of its
/// ghost rows on the stack).
const EDGE_CHUNK: usize = 64;

/// The Laplacian and the pressure gradient from the values `[x, east, west, north, south,
/// top, bottom, p, p_behind]` of a point, its neighbours and the two pressures its gradient
/// differences: the one formula of every path.
#[inline(always)]
fn lap_grad_of(
    [x, e, w, n, s, t, b, pc, pq]: [f64; 9],
    [ix2, iy2, iz2]: [f64; 3],
    ginv: f64,
) -> (f64, f64) {
    let lap = (e - 2.0 * x + w) * ix2 + (n - 2.0 * x + s) * iy2 + (t - 2.0 * x + b) * iz2;
    (lap, (pc - pq) * ginv)
}

/// The Laplacian and the pressure gradient of component `comp` at point `(i, j, k)`, any
/// point: the wall closure where a y neighbour is missing (not for `v` on a wall face), the
/// periodic wrap otherwise; the arithmetic of [`points`], in the same order.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn lap_grad(
    st: &Stencil,
    comp: Component,
    f: &[f64],
    p: &[f64],
    wall: [f64; 2],
    i: usize,
    j: usize,
    k: usize,
) -> (f64, f64) {
    let [_, ny, _] = st.n;
    let [ix2, iy2, iz2] = st.inv_h2;
    let at = |g: &[f64], ii: usize, jj: usize, kk: usize| g[st.id(ii, jj, kk)];
    let x = at(f, i, j, k);
    let n_ = if st.walls && j + 1 == ny {
        if comp == Component::V {
            0.0
        } else {
            2.0 * wall[1] - x
        }
    } else {
        at(f, i, st.jp[j], k)
    };
    let s_ = if st.walls && j == 0 {
        2.0 * wall[0] - x
    } else {
        at(f, i, st.jm[j], k)
    };
    let lap = (at(f, st.ip[i], j, k) - 2.0 * x + at(f, st.im[i], j, k)) * ix2
        + (n_ - 2.0 * x + s_) * iy2
        + (at(f, i, j, st.kp[k]) - 2.0 * x + at(f, i, j, st.km[k])) * iz2;
    let pc = at(p, i, j, k);
    let grad = match comp {
        Component::U | Component::P => (pc - at(p, st.im[i], j, k)) * st.inv_h[0],
        Component::V => (pc - at(p, i, st.jm[j], k)) * st.inv_h[1],
        Component::W => (pc - at(p, i, j, st.km[k])) * st.inv_h[2],
    };
    (lap, grad)
}

/// The neighbours of a run of points of one velocity component, all slices of one length:
/// the point, its x (east, west), y (north, south) and z (top, bottom) neighbours, the two
/// pressures its gradient differences, and its advective tendency `H^n`; with the inverse
/// squared spacings (1/m^2) and the gradient's inverse spacing (1/m).
struct Points<'a> {
    x: &'a [f64],
    e: &'a [f64],
    w: &'a [f64],
    no: &'a [f64],
    so: &'a [f64],
    t: &'a [f64],
    b: &'a [f64],
    pc: &'a [f64],
    pq: &'a [f64],
    hn: &'a [f64],
    inv_h2: [f64; 3],
    ginv: f64,
}

/// The new AB2 history `H` and the predictor increment at one point, from its advective
/// tendency `hn`, old history `h_old`, Laplacian and pressure gradient (see
/// [`viscous_plane`]).
#[inline(always)]
fn assemble(hn: f64, h_old: f64, lap: f64, grad: f64, force: f64, c: &Coefficients) -> (f64, f64) {
    if c.implicit {
        let d = c.dt * (c.b1 * hn + c.b0 * h_old - grad * c.inv_rho + force + c.nu * lap);
        (hn, d)
    } else {
        let h = hn + c.nu * lap;
        (
            h,
            c.dt * (c.b1 * h + c.b0 * h_old - grad * c.inv_rho + force),
        )
    }
}

/// [`viscous_plane`] at a run of points whose neighbours are all given (`hb`: `H_old`
/// in, `H` out): straight-line code over equal-length slices (no wrap, no wall closure), so
/// the bounds checks go and the loop vectorises.
#[inline(always)]
fn points(r: &Points<'_>, hb: &mut [f64], d: &mut [f64], force: f64, c: &Coefficients) {
    let n = r.x.len();
    let (x, e, w, no, so) = (&r.x[..n], &r.e[..n], &r.w[..n], &r.no[..n], &r.so[..n]);
    let (t, b, pc, pq, hn) = (&r.t[..n], &r.b[..n], &r.pc[..n], &r.pq[..n], &r.hn[..n]);
    let (hb, d) = (&mut hb[..n], &mut d[..n]);
    for i in 0..n {
        let v = [x[i], e[i], w[i], no[i], so[i], t[i], b[i], pc[i], pq[i]];
        let (lap, grad) = lap_grad_of(v, r.inv_h2, r.ginv);
        (hb[i], d[i]) = assemble(hn[i], hb[i], lap, grad, force, c);
    }
}

thread_local! {
    /// Each worker's advective tendencies of one z-plane (three components), reused from
    /// plane to plane and step to step, so that they stay in its cache between the
    /// advection and the viscous assembly.
    static PLANE_H: RefCell<Vec<f64>> = const { RefCell::new(Vec::new()) };
}

impl FluidSolver {
    /// Predictor, first half: the advective tendencies `H^n` (unless `params.advection` is
    /// off: Stokes mode, `H^n = 0`) and the explicit increments
    /// `du = dt [b1 H^n + b0 H^(n-1) - grad p^n / rho + f + nu L u^n]` (the right-hand side
    /// of the Crank-Nicolson solve; with AB2 the whole predictor increment, and `nu L u^n`
    /// is part of `H`). `u^n + du` is the explicit predictor a forcing stage acts on.
    ///
    /// One pass over the z-planes, parallel: each plane's `H^n` goes into a worker's
    /// scratch plane, which stays in its cache for the viscous assembly, and replaces
    /// `H^(n-1)` in `h` as that is read; so `H^n` never makes a round trip through memory.
    /// Returns the fraction of the pass's thread time spent on the advection, by which the
    /// step splits the pass's wall time between the `advection` and `viscous` timers.
    pub(crate) fn explicit_increment(&mut self, dt: f64) -> f64 {
        let (b1, b0) = match self.dt_old {
            Some(dt_old) => (1.0 + 0.5 * dt / dt_old, -0.5 * dt / dt_old),
            None => (1.0, 0.0),
        };
        let implicit = self.params.viscous == ViscousScheme::CrankNicolson;
        let advection = self.params.advection;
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
        let [hu, hv, hw] = &mut self.h;
        let [du, dv, dw] = &mut self.du;
        let c = Coefficients {
            dt,
            b1,
            b0,
            nu,
            inv_rho,
            implicit,
        };
        let plane = st.n[0] * st.n[1];
        let (adv_ns, visc_ns) = (AtomicU64::new(0), AtomicU64::new(0));
        let ns = |a: Instant, b: Instant| (b - a).as_nanos() as u64;
        hu.par_chunks_mut(plane)
            .zip(du.par_chunks_mut(plane))
            .zip(hv.par_chunks_mut(plane).zip(dv.par_chunks_mut(plane)))
            .zip(hw.par_chunks_mut(plane).zip(dw.par_chunks_mut(plane)))
            .enumerate()
            .for_each(|(k, (((hu, du), (hv, dv)), (hw, dw)))| {
                PLANE_H.with_borrow_mut(|scratch| {
                    // Sized on a worker's first plane (again only if a solver with larger
                    // planes shares the worker); a no-op from then on.
                    scratch.resize(3 * plane, 0.0);
                    let (su, rest) = scratch.split_at_mut(plane);
                    let (sv, sw) = rest.split_at_mut(plane);
                    let t0 = Instant::now();
                    if advection {
                        advection_plane(st, u, v, w, su, sv, sw, k);
                    } else {
                        scratch.fill(0.0);
                    }
                    let t1 = Instant::now();
                    let (su, rest) = scratch.split_at(plane);
                    let (sv, sw) = rest.split_at(plane);
                    viscous_plane(st, Component::U, u, p, wall_u, f[0], su, hu, du, k, &c);
                    viscous_plane(st, Component::V, v, p, [0.0; 2], f[1], sv, hv, dv, k, &c);
                    viscous_plane(st, Component::W, w, p, [0.0; 2], f[2], sw, hw, dw, k, &c);
                    let t2 = Instant::now();
                    adv_ns.fetch_add(ns(t0, t1), Ordering::Relaxed);
                    visc_ns.fetch_add(ns(t1, t2), Ordering::Relaxed);
                });
            });
        let (a, v) = (adv_ns.into_inner() as f64, visc_ns.into_inner() as f64);
        if a + v > 0.0 { a / (a + v) } else { 0.0 }
    }

    /// Viscous term and predictor, second half: solves the Crank-Nicolson Helmholtz
    /// problems `(1 - nu dt/2 L) du' = du` if implicit, and sets `u <- u* = u^n + du'`.
    /// `poll` is called between its solves ([`crate::StepHooks::between_stages`]; the
    /// caller polls after it).
    pub(crate) fn viscous_solve(&mut self, dt: f64, poll: &mut dyn FnMut()) {
        let implicit = self.params.viscous == ViscousScheme::CrankNicolson;
        let nu = self.nu;
        if implicit {
            let alpha = 0.5 * nu * dt;
            self.spectral.refactor(&mut self.op_uw, 1.0, -alpha);
            self.spectral.refactor(&mut self.op_v, 1.0, -alpha);
            let [du, dv, dw] = &mut self.du;
            self.spectral.solve_pair(&self.op_uw, du, dw);
            poll();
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
    use crate::simd::each_level;
    use crate::testing::noise;

    /// Odd sizes; more rows than a block of the viscous pass ([`ROW_BLOCK`]) and exactly one
    /// block's worth; rows longer than the ghost chunk of the wall rows ([`EDGE_CHUNK`]);
    /// under 3 cells in x and y (the point-by-point path, rows that are both wall rows).
    const SIZES: [[usize; 3]; 6] = [
        [5, 7, 6],
        [3, 3, 3],
        [6, 21, 4],
        [5, 18, 3],
        [70, 4, 3],
        [2, 2, 3],
    ];

    /// The advection planes equal the point operators `adv_u`, `adv_v`, `adv_w` to
    /// round-off, with both instruction sets, bit for bit the same between them.
    #[test]
    fn advection_planes_match_the_point_operators() {
        for (cells, y_boundary) in SIZES
            .into_iter()
            .flat_map(|c| [YBoundary::Walls, YBoundary::Periodic].map(|y| (c, y)))
        {
            let params = FluidParams {
                cells,
                y_boundary,
                ..FluidParams::default()
            };
            let s = FluidSolver::new(&params).unwrap();
            let n = s.grid.len();
            let (u, v, w) = (noise(n, 1), noise(n, 2), noise(n, 3));
            let st = &s.stencil;
            let [nx, ny, nz] = st.n;
            let plane = nx * ny;
            let run = || {
                let mut h = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
                let [hu, hv, hw] = &mut h;
                for k in 0..nz {
                    let r = k * plane..(k + 1) * plane;
                    let (pu, pv) = (&mut hu[r.clone()], &mut hv[r.clone()]);
                    advection_plane(st, &u, &v, &w, pu, pv, &mut hw[r], k);
                }
                h
            };
            let h = each_level(run, &format!("{cells:?} {y_boundary:?}"));
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let id = st.id(i, j, k);
                        let want = [
                            st.adv_u(&u, &v, &w, i, j, k),
                            st.adv_v(&u, &v, &w, i, j, k),
                            st.adv_w(&u, &v, &w, i, j, k),
                        ];
                        for c in 0..3 {
                            let got = h[c][id];
                            assert!(
                                (got - want[c]).abs() <= 1e-12 * want[c].abs().max(1.0),
                                "{cells:?} {y_boundary:?} component {c} at ({i},{j},{k}): \
                                 {got} vs {}",
                                want[c]
                            );
                        }
                    }
                }
            }
        }
    }

    /// The explicit increment and the new AB2 history equal those of the point operators of
    /// `Stencil` (`adv_*`, `lap_centre_y`, `lap_face_y`, `grad_*`), to round-off, for walls
    /// and periodic y, both viscous schemes, advection on and off, on odd sizes with random
    /// fields; bit for bit the same with either instruction set.
    #[test]
    fn explicit_increment_matches_the_point_operators() {
        for cells in SIZES {
            for y_boundary in [YBoundary::Walls, YBoundary::Periodic] {
                for viscous in [ViscousScheme::CrankNicolson, ViscousScheme::AdamsBashforth2] {
                    for advection in [true, false] {
                        let params = FluidParams {
                            cells,
                            y_boundary,
                            viscous,
                            advection,
                            wall_velocity: [-0.3, 0.4],
                            body_force: [1.0, -2.0, 0.5],
                            ..FluidParams::default()
                        };
                        check_explicit_increment(&params);
                    }
                }
            }
        }
    }

    fn check_explicit_increment(params: &FluidParams) {
        let mut s = FluidSolver::new(params).unwrap();
        let n = s.grid.len();
        s.u = noise(n, 1);
        s.v = noise(n, 2);
        s.w = noise(n, 3);
        s.p = noise(n, 4);
        for c in 0..3 {
            s.h[c] = noise(n, 20 + c as u64);
        }
        s.dt_old = Some(2e-9);
        let h_old = s.h.clone();
        let dt = 3e-9;
        let what = format!(
            "{:?} {:?} {:?}",
            params.cells, params.y_boundary, params.viscous
        );
        (s.h, s.du) = each_level(
            || {
                s.h = h_old.clone();
                s.explicit_increment(dt);
                (s.h.clone(), s.du.clone())
            },
            &what,
        );
        let (b1, b0) = (1.0 + 0.5 * dt / 2e-9, -0.5 * dt / 2e-9);
        let st = &s.stencil;
        let walls = params.y_boundary == YBoundary::Walls;
        let wall_u = if walls {
            params.wall_velocity
        } else {
            [0.0; 2]
        };
        let implicit = params.viscous == ViscousScheme::CrankNicolson;
        let (nu, inv_rho) = (s.nu, 1.0 / params.density);
        let (u, v, w) = (&s.u, &s.v, &s.w);
        let [nx, ny, nz] = st.n;
        let mut worst = 0.0f64;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let id = st.id(i, j, k);
                    for c in 0..3 {
                        let (lap, grad, adv) = match c {
                            0 => (
                                st.lap_centre_y(u, wall_u, i, j, k),
                                st.grad_x(&s.p, i, j, k),
                                st.adv_u(u, v, w, i, j, k),
                            ),
                            1 => (
                                st.lap_face_y(v, i, j, k),
                                st.grad_y(&s.p, i, j, k),
                                st.adv_v(u, v, w, i, j, k),
                            ),
                            _ => (
                                st.lap_centre_y(w, [0.0; 2], i, j, k),
                                st.grad_z(&s.p, i, j, k),
                                st.adv_w(u, v, w, i, j, k),
                            ),
                        };
                        let mut h = if params.advection { adv } else { 0.0 };
                        let ho = h_old[c][id];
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
                            (s.h[c][id] - h).abs() <= 1e-12 * h.abs().max(1.0),
                            "{what}: h of component {c} at ({i},{j},{k}): {} vs {h}",
                            s.h[c][id]
                        );
                    }
                }
            }
        }
        assert!(worst < 1e-12, "{what}: worst relative {worst:e}");
    }
}
