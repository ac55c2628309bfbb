//! Second-order central finite-difference operators of the staggered grid, one grid point at a
//! time: advection (divergence form), Laplacian with the wall closures, gradient, divergence.
//!
//! Advection uses the divergence form `d(u_j u_i)/dx_j` with the interpolations of Morinishi
//! et al. (1998, J. Comput. Phys. 143, eq. "(Div.)_2" on the staggered grid): it conserves
//! momentum, and kinetic energy when the discrete continuity equation holds (which the
//! projection enforces to round-off); the energy identity is tested below. The fluxes through
//! the walls vanish because `v = 0` there.
//!
//! Walls (no slip): `u` and `w` live half a cell from the wall and use the image ghost
//! `u(-1) = 2 U_wall - u(0)` (second order, exact for linear profiles); `v` lives on the wall
//! face, `v(0) = v(ny) = 0`.

use crate::grid::Grid;

/// Neighbour tables and inverse spacings for the point operators.
#[derive(Debug, Clone)]
pub struct Stencil {
    /// Cells `[nx, ny, nz]`.
    pub n: [usize; 3],
    /// Walls in y (else periodic).
    pub walls: bool,
    /// `1/dx, 1/dy, 1/dz`, 1/m.
    pub inv_h: [f64; 3],
    /// `1/dx^2, 1/dy^2, 1/dz^2`, 1/m^2.
    pub inv_h2: [f64; 3],
    /// `i+1`, `i-1` (periodic).
    pub ip: Vec<usize>,
    /// `i-1` (periodic).
    pub im: Vec<usize>,
    /// `j+1` (periodic wrap; with walls only meaningful below `ny-1`).
    pub jp: Vec<usize>,
    /// `j-1` (periodic wrap; with walls only meaningful above 0).
    pub jm: Vec<usize>,
    /// `k+1` (periodic).
    pub kp: Vec<usize>,
    /// `k-1` (periodic).
    pub km: Vec<usize>,
}

fn wrap_tables(n: usize) -> (Vec<usize>, Vec<usize>) {
    (
        (0..n).map(|i| (i + 1) % n).collect(),
        (0..n).map(|i| (i + n - 1) % n).collect(),
    )
}

impl Stencil {
    /// Tables for `grid`, with or without walls in y.
    pub fn new(grid: &Grid, walls: bool) -> Self {
        let [dx, dy, dz] = grid.spacing;
        let (ip, im) = wrap_tables(grid.cells[0]);
        let (jp, jm) = wrap_tables(grid.cells[1]);
        let (kp, km) = wrap_tables(grid.cells[2]);
        Self {
            n: grid.cells,
            walls,
            inv_h: [1.0 / dx, 1.0 / dy, 1.0 / dz],
            inv_h2: [1.0 / (dx * dx), 1.0 / (dy * dy), 1.0 / (dz * dz)],
            ip,
            im,
            jp,
            jm,
            kp,
            km,
        }
    }

    /// Flat index `i + nx (j + ny k)`.
    #[inline(always)]
    pub fn id(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.n[0] * (j + self.n[1] * k)
    }

    /// Advective tendency `-d(u_j u)/dx_j` at `u(i, j, k)`, m/s^2.
    #[inline]
    pub fn adv_u(&self, u: &[f64], v: &[f64], w: &[f64], i: usize, j: usize, k: usize) -> f64 {
        let (ip, im) = (self.ip[i], self.im[i]);
        let (jp, jm) = (self.jp[j], self.jm[j]);
        let (kp, km) = (self.kp[k], self.km[k]);
        let c = self.id(i, j, k);
        let uc = u[c];
        // d(uu)/dx: (u u) at the cell centres i and i-1.
        let ue = 0.5 * (uc + u[self.id(ip, j, k)]);
        let uw = 0.5 * (u[self.id(im, j, k)] + uc);
        let fx = (ue * ue - uw * uw) * self.inv_h[0];
        // d(vu)/dy: (v u) on the x-y edges at y-faces j+1 and j.
        let top = !(self.walls && j + 1 == self.n[1]);
        let bot = !(self.walls && j == 0);
        let gn = if top {
            0.25 * (v[self.id(im, jp, k)] + v[self.id(i, jp, k)]) * (uc + u[self.id(i, jp, k)])
        } else {
            0.0
        };
        let gs = if bot {
            0.25 * (v[self.id(im, j, k)] + v[c]) * (u[self.id(i, jm, k)] + uc)
        } else {
            0.0
        };
        let fy = (gn - gs) * self.inv_h[1];
        // d(wu)/dz: (w u) on the x-z edges at z-faces k+1 and k.
        let hn =
            0.25 * (w[self.id(im, j, kp)] + w[self.id(i, j, kp)]) * (uc + u[self.id(i, j, kp)]);
        let hs = 0.25 * (w[self.id(im, j, k)] + w[c]) * (u[self.id(i, j, km)] + uc);
        let fz = (hn - hs) * self.inv_h[2];
        -(fx + fy + fz)
    }

    /// Advective tendency `-d(u_j v)/dx_j` at `v(i, j, k)`, m/s^2 (0 on a wall face).
    #[inline]
    pub fn adv_v(&self, u: &[f64], v: &[f64], w: &[f64], i: usize, j: usize, k: usize) -> f64 {
        if self.walls && j == 0 {
            return 0.0;
        }
        let (ip, im) = (self.ip[i], self.im[i]);
        let (jp, jm) = (self.jp[j], self.jm[j]);
        let (kp, km) = (self.kp[k], self.km[k]);
        let c = self.id(i, j, k);
        let vc = v[c];
        // d(uv)/dx on the x-y edges at x-faces i+1 and i.
        let ge =
            0.25 * (u[self.id(ip, j, k)] + u[self.id(ip, jm, k)]) * (vc + v[self.id(ip, j, k)]);
        let gw = 0.25 * (u[c] + u[self.id(i, jm, k)]) * (v[self.id(im, j, k)] + vc);
        let fx = (ge - gw) * self.inv_h[0];
        // d(vv)/dy at the cell centres j and j-1 (v = 0 on the top wall face ny).
        let vn_face = if self.walls && j + 1 == self.n[1] {
            0.0
        } else {
            v[self.id(i, jp, k)]
        };
        let vn = 0.5 * (vc + vn_face);
        let vs = 0.5 * (v[self.id(i, jm, k)] + vc);
        let fy = (vn * vn - vs * vs) * self.inv_h[1];
        // d(wv)/dz on the y-z edges at z-faces k+1 and k.
        let hn =
            0.25 * (w[self.id(i, j, kp)] + w[self.id(i, jm, kp)]) * (vc + v[self.id(i, j, kp)]);
        let hs = 0.25 * (w[c] + w[self.id(i, jm, k)]) * (v[self.id(i, j, km)] + vc);
        let fz = (hn - hs) * self.inv_h[2];
        -(fx + fy + fz)
    }

    /// Advective tendency `-d(u_j w)/dx_j` at `w(i, j, k)`, m/s^2.
    #[inline]
    pub fn adv_w(&self, u: &[f64], v: &[f64], w: &[f64], i: usize, j: usize, k: usize) -> f64 {
        let (ip, im) = (self.ip[i], self.im[i]);
        let (jp, jm) = (self.jp[j], self.jm[j]);
        let (kp, km) = (self.kp[k], self.km[k]);
        let c = self.id(i, j, k);
        let wc = w[c];
        // d(uw)/dx on the x-z edges at x-faces i+1 and i.
        let ge =
            0.25 * (u[self.id(ip, j, k)] + u[self.id(ip, j, km)]) * (wc + w[self.id(ip, j, k)]);
        let gw = 0.25 * (u[c] + u[self.id(i, j, km)]) * (w[self.id(im, j, k)] + wc);
        let fx = (ge - gw) * self.inv_h[0];
        // d(vw)/dy on the y-z edges at y-faces j+1 and j (zero on the walls).
        let gn = if self.walls && j + 1 == self.n[1] {
            0.0
        } else {
            0.25 * (v[self.id(i, jp, k)] + v[self.id(i, jp, km)]) * (wc + w[self.id(i, jp, k)])
        };
        let gs = if self.walls && j == 0 {
            0.0
        } else {
            0.25 * (v[c] + v[self.id(i, j, km)]) * (w[self.id(i, jm, k)] + wc)
        };
        let fy = (gn - gs) * self.inv_h[1];
        // d(ww)/dz at the cell centres k and k-1.
        let wt = 0.5 * (wc + w[self.id(i, j, kp)]);
        let wb = 0.5 * (w[self.id(i, j, km)] + wc);
        let fz = (wt * wt - wb * wb) * self.inv_h[2];
        -(fx + fy + fz)
    }

    /// Laplacian (1/s per m/s, i.e. 1/m^2 times the field) at a cell-centred-in-y point
    /// (`u` or `w`) with the wall values `wall = [at y = 0, at y = Ly]` imposed by the image
    /// ghost `f(-1) = 2 f_wall - f(0)`.
    #[inline]
    pub fn lap_centre_y(&self, f: &[f64], wall: [f64; 2], i: usize, j: usize, k: usize) -> f64 {
        let c = self.id(i, j, k);
        let fc = f[c];
        let lx = f[self.id(self.ip[i], j, k)] - 2.0 * fc + f[self.id(self.im[i], j, k)];
        let lz = f[self.id(i, j, self.kp[k])] - 2.0 * fc + f[self.id(i, j, self.km[k])];
        let fn_ = if self.walls && j + 1 == self.n[1] {
            2.0 * wall[1] - fc
        } else {
            f[self.id(i, self.jp[j], k)]
        };
        let fs = if self.walls && j == 0 {
            2.0 * wall[0] - fc
        } else {
            f[self.id(i, self.jm[j], k)]
        };
        lx * self.inv_h2[0] + (fn_ - 2.0 * fc + fs) * self.inv_h2[1] + lz * self.inv_h2[2]
    }

    /// Laplacian at a y-face point (`v`), with `v = 0` on both walls (0 on the wall face).
    #[inline]
    pub fn lap_face_y(&self, f: &[f64], i: usize, j: usize, k: usize) -> f64 {
        if self.walls && j == 0 {
            return 0.0;
        }
        let c = self.id(i, j, k);
        let fc = f[c];
        let lx = f[self.id(self.ip[i], j, k)] - 2.0 * fc + f[self.id(self.im[i], j, k)];
        let lz = f[self.id(i, j, self.kp[k])] - 2.0 * fc + f[self.id(i, j, self.km[k])];
        let fn_ = if self.walls && j + 1 == self.n[1] {
            0.0
        } else {
            f[self.id(i, self.jp[j], k)]
        };
        let fs = f[self.id(i, self.jm[j], k)];
        lx * self.inv_h2[0] + (fn_ - 2.0 * fc + fs) * self.inv_h2[1] + lz * self.inv_h2[2]
    }

    /// Divergence `du/dx + dv/dy + dw/dz` of cell `(i, j, k)`, 1/s.
    #[inline]
    pub fn div(&self, u: &[f64], v: &[f64], w: &[f64], i: usize, j: usize, k: usize) -> f64 {
        let c = self.id(i, j, k);
        let vn = if self.walls && j + 1 == self.n[1] {
            0.0
        } else {
            v[self.id(i, self.jp[j], k)]
        };
        (u[self.id(self.ip[i], j, k)] - u[c]) * self.inv_h[0]
            + (vn - v[c]) * self.inv_h[1]
            + (w[self.id(i, j, self.kp[k])] - w[c]) * self.inv_h[2]
    }

    /// [`Self::div`] at every point of the x row `(j, k)` into `out` (length `nx`): the same
    /// arithmetic, with the rows as equal-length slices and the top wall told apart outside
    /// the loop, so that the points vectorise.
    #[inline(always)]
    pub fn div_row(&self, [u, v, w]: [&[f64]; 3], j: usize, k: usize, out: &mut [f64]) {
        let nx = self.n[0];
        assert_eq!(out.len(), nx, "div_row needs a row of nx values");
        let b = self.id(0, j, k);
        let (uc, vc, wc) = (&u[b..b + nx], &v[b..b + nx], &w[b..b + nx]);
        let bt = self.id(0, j, self.kp[k]);
        let wt = &w[bt..bt + nx];
        let top = self.walls && j + 1 == self.n[1];
        let bn = self.id(0, self.jp[j], k);
        let vn = &v[bn..bn + nx];
        let [idx, idy, idz] = self.inv_h;
        let point = |i: usize, ip: usize| {
            let vn = if top { 0.0 } else { vn[i] };
            (uc[ip] - uc[i]) * idx + (vn - vc[i]) * idy + (wt[i] - wc[i]) * idz
        };
        let m = nx - 1;
        let (uw, ue) = (&uc[..m], &uc[1..]);
        let (vs, wb, wf, o) = (&vc[..m], &wc[..m], &wt[..m], &mut out[..m]);
        if top {
            // v = 0 on the top wall face.
            for i in 0..m {
                o[i] = (ue[i] - uw[i]) * idx + (0.0 - vs[i]) * idy + (wf[i] - wb[i]) * idz;
            }
        } else {
            let vn = &vn[..m];
            for i in 0..m {
                o[i] = (ue[i] - uw[i]) * idx + (vn[i] - vs[i]) * idy + (wf[i] - wb[i]) * idz;
            }
        }
        out[m] = point(m, self.ip[m]);
    }

    /// `dp/dx` of the cell-centred `p` at the x-face `u(i, j, k)`, units of `p` per m.
    #[inline]
    pub fn grad_x(&self, p: &[f64], i: usize, j: usize, k: usize) -> f64 {
        (p[self.id(i, j, k)] - p[self.id(self.im[i], j, k)]) * self.inv_h[0]
    }

    /// `dp/dy` of the cell-centred `p` at the y-face `v(i, j, k)` (0 on a wall face).
    #[inline]
    pub fn grad_y(&self, p: &[f64], i: usize, j: usize, k: usize) -> f64 {
        if self.walls && j == 0 {
            0.0
        } else {
            (p[self.id(i, j, k)] - p[self.id(i, self.jm[j], k)]) * self.inv_h[1]
        }
    }

    /// `dp/dz` of the cell-centred `p` at the z-face `w(i, j, k)`.
    #[inline]
    pub fn grad_z(&self, p: &[f64], i: usize, j: usize, k: usize) -> f64 {
        (p[self.id(i, j, k)] - p[self.id(i, j, self.km[k])]) * self.inv_h[2]
    }

    /// Laplacian of the cell-centred `p` with homogeneous Neumann walls (the operator the
    /// pressure Poisson equation inverts: `div(grad p)` with `dp/dy = 0` on the walls).
    #[inline]
    pub fn lap_pressure(&self, p: &[f64], i: usize, j: usize, k: usize) -> f64 {
        let c = self.id(i, j, k);
        let pc = p[c];
        let lx = p[self.id(self.ip[i], j, k)] - 2.0 * pc + p[self.id(self.im[i], j, k)];
        let lz = p[self.id(i, j, self.kp[k])] - 2.0 * pc + p[self.id(i, j, self.km[k])];
        let pn = if self.walls && j + 1 == self.n[1] {
            pc
        } else {
            p[self.id(i, self.jp[j], k)]
        };
        let ps = if self.walls && j == 0 {
            pc
        } else {
            p[self.id(i, self.jm[j], k)]
        };
        lx * self.inv_h2[0] + (pn - 2.0 * pc + ps) * self.inv_h2[1] + lz * self.inv_h2[2]
    }
}

#[cfg(test)]
mod tests {
    //! The point operators against slow, obviously-right versions written from the formulas
    //! with explicit ghost values and signed, wrapped indices.
    use super::*;
    use crate::testing::noise;

    struct Ref<'a> {
        g: &'a Grid,
        walls: bool,
    }

    impl Ref<'_> {
        fn n(&self) -> [i64; 3] {
            self.g.cells.map(|c| c as i64)
        }
        /// Value of a face/centre field at signed indices; x, z wrap; y wraps if periodic.
        /// With walls: `v` is 0 on faces 0 and ny; `u`, `w` are never read beyond the walls
        /// by the advection (the wall flux multiplies v = 0), NaN poisons any such read.
        fn at(&self, f: &[f64], is_v: bool, i: i64, j: i64, k: i64) -> f64 {
            let [nx, ny, nz] = self.n();
            let (i, k) = (i.rem_euclid(nx) as usize, k.rem_euclid(nz) as usize);
            if self.walls {
                if is_v && (j == 0 || j == ny) {
                    return 0.0;
                }
                if j < 0 || j >= ny {
                    return f64::NAN;
                }
                return f[self.g.index(i, j as usize, k)];
            }
            f[self.g.index(i, j.rem_euclid(ny) as usize, k)]
        }
        /// Morinishi's (Div.)_2 on the staggered grid, written per term.
        #[allow(clippy::too_many_arguments)]
        fn adv(&self, u: &[f64], v: &[f64], w: &[f64], c: usize, i: i64, j: i64, k: i64) -> f64 {
            let [dx, dy, dz] = self.g.spacing;
            let uu = |i, j, k| self.at(u, false, i, j, k);
            let vv = |i, j, k| self.at(v, true, i, j, k);
            let ww = |i, j, k| self.at(w, false, i, j, k);
            // product of a and b on an edge, each averaged over its two neighbours, 0 if the
            // advecting velocity (first) is 0 on the wall.
            let edge = |a0: f64, a1: f64, b0: f64, b1: f64| {
                let a = 0.5 * (a0 + a1);
                if a == 0.0 { 0.0 } else { a * 0.5 * (b0 + b1) }
            };
            let sq = |a: f64, b: f64| (0.5 * (a + b)).powi(2);
            match c {
                0 => {
                    let fx =
                        (sq(uu(i, j, k), uu(i + 1, j, k)) - sq(uu(i - 1, j, k), uu(i, j, k))) / dx;
                    let fy = (edge(
                        vv(i - 1, j + 1, k),
                        vv(i, j + 1, k),
                        uu(i, j, k),
                        uu(i, j + 1, k),
                    ) - edge(vv(i - 1, j, k), vv(i, j, k), uu(i, j - 1, k), uu(i, j, k)))
                        / dy;
                    let fz = (edge(
                        ww(i - 1, j, k + 1),
                        ww(i, j, k + 1),
                        uu(i, j, k),
                        uu(i, j, k + 1),
                    ) - edge(ww(i - 1, j, k), ww(i, j, k), uu(i, j, k - 1), uu(i, j, k)))
                        / dz;
                    -(fx + fy + fz)
                }
                1 => {
                    let fx = (edge(
                        uu(i + 1, j - 1, k),
                        uu(i + 1, j, k),
                        vv(i, j, k),
                        vv(i + 1, j, k),
                    ) - edge(uu(i, j - 1, k), uu(i, j, k), vv(i - 1, j, k), vv(i, j, k)))
                        / dx;
                    let fy =
                        (sq(vv(i, j, k), vv(i, j + 1, k)) - sq(vv(i, j - 1, k), vv(i, j, k))) / dy;
                    let fz = (edge(
                        ww(i, j - 1, k + 1),
                        ww(i, j, k + 1),
                        vv(i, j, k),
                        vv(i, j, k + 1),
                    ) - edge(ww(i, j - 1, k), ww(i, j, k), vv(i, j, k - 1), vv(i, j, k)))
                        / dz;
                    -(fx + fy + fz)
                }
                _ => {
                    let fx = (edge(
                        uu(i + 1, j, k - 1),
                        uu(i + 1, j, k),
                        ww(i, j, k),
                        ww(i + 1, j, k),
                    ) - edge(uu(i, j, k - 1), uu(i, j, k), ww(i - 1, j, k), ww(i, j, k)))
                        / dx;
                    let fy = (edge(
                        vv(i, j + 1, k - 1),
                        vv(i, j + 1, k),
                        ww(i, j, k),
                        ww(i, j + 1, k),
                    ) - edge(vv(i, j, k - 1), vv(i, j, k), ww(i, j - 1, k), ww(i, j, k)))
                        / dy;
                    let fz =
                        (sq(ww(i, j, k), ww(i, j, k + 1)) - sq(ww(i, j, k - 1), ww(i, j, k))) / dz;
                    -(fx + fy + fz)
                }
            }
        }
    }

    #[test]
    fn advection_matches_reference() {
        for walls in [true, false] {
            let g = Grid::new([1.0e-6, 0.8e-6, 1.4e-6], [6, 5, 4]);
            let st = Stencil::new(&g, walls);
            let (u, mut v, w) = (noise(g.len(), 1), noise(g.len(), 2), noise(g.len(), 3));
            if walls {
                for k in 0..4 {
                    for i in 0..6 {
                        v[g.index(i, 0, k)] = 0.0;
                    }
                }
            }
            let r = Ref { g: &g, walls };
            let mut worst = 0.0f64;
            for k in 0..4 {
                for j in 0..5 {
                    for i in 0..6 {
                        let (a, b, c) = (i as i64, j as i64, k as i64);
                        let fast = [
                            st.adv_u(&u, &v, &w, i, j, k),
                            st.adv_v(&u, &v, &w, i, j, k),
                            st.adv_w(&u, &v, &w, i, j, k),
                        ];
                        for comp in 0..3 {
                            if walls && comp == 1 && j == 0 {
                                assert_eq!(fast[1], 0.0);
                                continue;
                            }
                            let slow = r.adv(&u, &v, &w, comp, a, b, c);
                            assert!(slow.is_finite());
                            worst = worst.max((fast[comp] - slow).abs() / slow.abs().max(1e6));
                        }
                    }
                }
            }
            // Same arithmetic up to the order of operations: agreement to ~1e-15 relative
            // (values ~1e6-1e7 1/m * (m/s)^2); 1e-13 is a strict round-off bound.
            assert!(worst < 1e-13, "walls={walls}: {worst}");
        }
    }

    #[test]
    fn laplacian_divergence_gradient_match_reference() {
        let g = Grid::new([1.0, 2.0, 3.0], [5, 6, 4]);
        let wall = [0.3, -0.7];
        for walls in [true, false] {
            let st = Stencil::new(&g, walls);
            let f = noise(g.len(), 5);
            // v-like copy with the wall face j = 0 at 0, as the solver keeps it.
            let mut fw = f.clone();
            if walls {
                for k in 0..g.cells[2] {
                    for i in 0..g.cells[0] {
                        fw[g.index(i, 0, k)] = 0.0;
                    }
                }
            }
            let [dx, dy, dz] = g.spacing;
            let [nx, ny, nz] = g.cells.map(|c| c as i64);
            let at = |i: i64, j: i64, k: i64| {
                f[g.index(
                    i.rem_euclid(nx) as usize,
                    j.rem_euclid(ny) as usize,
                    k.rem_euclid(nz) as usize,
                )]
            };
            for k in 0..nz {
                for j in 0..ny {
                    for i in 0..nx {
                        let c = at(i, j, k);
                        // centre-in-y unknown with image ghosts 2 U_wall - f
                        let (s, n) = if walls {
                            (
                                if j == 0 {
                                    2.0 * wall[0] - c
                                } else {
                                    at(i, j - 1, k)
                                },
                                if j == ny - 1 {
                                    2.0 * wall[1] - c
                                } else {
                                    at(i, j + 1, k)
                                },
                            )
                        } else {
                            (at(i, j - 1, k), at(i, j + 1, k))
                        };
                        let lx = (at(i + 1, j, k) - 2.0 * c + at(i - 1, j, k)) / (dx * dx);
                        let lz = (at(i, j, k + 1) - 2.0 * c + at(i, j, k - 1)) / (dz * dz);
                        let want = lx + (n - 2.0 * c + s) / (dy * dy) + lz;
                        let (iu, ju, ku) = (i as usize, j as usize, k as usize);
                        let got =
                            st.lap_centre_y(&f, if walls { wall } else { [0.0; 2] }, iu, ju, ku);
                        assert!((got - want).abs() < 1e-12 * want.abs().max(1.0));
                        // Neumann pressure Laplacian: ghost = f itself.
                        let (ps, pn) = if walls {
                            (
                                if j == 0 { c } else { at(i, j - 1, k) },
                                if j == ny - 1 { c } else { at(i, j + 1, k) },
                            )
                        } else {
                            (s, n)
                        };
                        let want_p = lx + (pn - 2.0 * c + ps) / (dy * dy) + lz;
                        assert!(
                            (st.lap_pressure(&f, iu, ju, ku) - want_p).abs()
                                < 1e-12 * want_p.abs().max(1.0)
                        );
                        // face-in-y unknown: v = 0 on faces 0 and ny.
                        let fv = |j: i64| {
                            if walls && (j == 0 || j == ny) {
                                0.0
                            } else {
                                at(i, j, k)
                            }
                        };
                        let want_v = if walls && j == 0 {
                            0.0
                        } else {
                            (at(i + 1, j, k) - 2.0 * fv(j) + at(i - 1, j, k)) / (dx * dx)
                                + (fv(j + 1) - 2.0 * fv(j) + fv(j - 1)) / (dy * dy)
                                + (at(i, j, k + 1) - 2.0 * fv(j) + at(i, j, k - 1)) / (dz * dz)
                        };
                        assert!(
                            (st.lap_face_y(&fw, iu, ju, ku) - want_v).abs()
                                < 1e-12 * want_v.abs().max(1.0)
                        );
                        // gradient at the low faces and divergence with v = 0 on the walls.
                        assert!(
                            (st.grad_x(&f, iu, ju, ku) - (c - at(i - 1, j, k)) / dx).abs() < 1e-12
                        );
                        assert!(
                            (st.grad_z(&f, iu, ju, ku) - (c - at(i, j, k - 1)) / dz).abs() < 1e-12
                        );
                        let gy = if walls && j == 0 {
                            0.0
                        } else {
                            (c - at(i, j - 1, k)) / dy
                        };
                        assert!((st.grad_y(&f, iu, ju, ku) - gy).abs() < 1e-12);
                        let div = (at(i + 1, j, k) - c) / dx
                            + (fv(j + 1) - fv(j)) / dy
                            + (at(i, j, k + 1) - c) / dz;
                        assert!(
                            (st.div(&f, &fw, &f, iu, ju, ku) - div).abs()
                                < 1e-12 * div.abs().max(1.0)
                        );
                    }
                }
            }
        }
    }
}
