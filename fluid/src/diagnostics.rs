//! Diagnostics of the flow state: divergence, kinetic energy, wall shear stress, mean profile,
//! CFL and diffusion numbers, and the stability limits of the time step.

use crate::operators::Stencil;
use crate::params::{ViscousScheme, YBoundary};
use crate::simd::multiversion;
use crate::solver::FluidSolver;

/// Largest advective CFL number `dt (max|u|/dx + max|v|/dy + max|w|/dz)` a step accepts.
///
/// AB2 applied to central (purely imaginary-eigenvalue) advection is only weakly unstable
/// (amplification `1 + (omega dt)^4 / 4` per step), so there is no sharp bound; 0.5 is the
/// usual practical limit for AB2/central codes, and the viscous term damps the residual growth.
pub const MAX_CFL: f64 = 0.5;

/// Largest diffusion number `nu dt (1/dx^2 + 1/dy^2 + 1/dz^2)` for explicit (AB2) viscosity.
///
/// The AB2 stability interval on the negative real axis is `[-1, 0]` and the most negative
/// eigenvalue of the discrete Laplacian is `-4 (1/dx^2 + 1/dy^2 + 1/dz^2)`, so
/// `dt <= 1 / (4 nu sum 1/h^2)` (`= dx^2 / (12 nu)` on a cubic grid; forward Euler would
/// allow twice that, `dx^2 / (6 nu)`).
pub const MAX_DIFFUSION_NUMBER_AB2: f64 = 0.25;

/// Largest stable time steps, s (`f64::INFINITY` where a bound does not apply).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityLimits {
    /// Advective bound `MAX_CFL / (max|u|/dx + max|v|/dy + max|w|/dz)` (wall velocities
    /// included), s.
    pub advective: f64,
    /// Explicit (AB2) viscous bound `MAX_DIFFUSION_NUMBER_AB2 / (nu sum 1/h^2)`, s; reported
    /// whatever the scheme.
    pub viscous_explicit: f64,
    /// The viscous bound that applies to the configured scheme: `viscous_explicit` for AB2,
    /// infinite for Crank-Nicolson, s.
    pub viscous: f64,
    /// The largest time step a step accepts now: `min(advective, viscous)`, s.
    pub max_dt: f64,
}

/// What one step produced (all at the end of the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepDiagnostics {
    /// Simulated time at the end of the step, s.
    pub time: f64,
    /// Time step taken, s.
    pub dt: f64,
    /// Largest |divergence| of a cell after the projection, 1/s.
    pub max_divergence: f64,
    /// Advective CFL number `dt (max|u|/dx + max|v|/dy + max|w|/dz)`, dimensionless.
    pub cfl: f64,
    /// Diffusion number `nu dt (1/dx^2 + 1/dy^2 + 1/dz^2)`, dimensionless.
    pub diffusion_number: f64,
    /// Kinetic energy `rho/2 sum |u|^2 dV`, J.
    pub kinetic_energy: f64,
    /// Area-averaged wall shear stress `mu du/dy` at `y = 0` and `y = Ly`, Pa (0 if periodic).
    pub wall_shear_stress: [f64; 2],
}

/// How many independent lanes the reductions below keep: a vector add or max waits ~4 cycles
/// for the one before it in the same lane, so 16 lanes (four AVX2 registers, eight SSE2
/// ones) keep the adder busy where 4 lanes left it waiting most of the time.
const LANES: usize = 16;

/// `max |x|` over `f` (0 if empty), in [`LANES`] independent lanes so that the comparisons
/// overlap; the maximum does not depend on the order, so the result is exact.
#[inline(always)]
fn abs_max(f: &[f64]) -> f64 {
    let mut m = [0.0f64; LANES];
    abs_max_into(&mut m, f);
    max_of_lanes(&m)
}

/// Folds `|x|` of every `x` of `f` into the lane maxima `m` (the tail into the first lanes),
/// so that the maximum of many short rows is finished only once ([`max_of_lanes`]). A
/// comparison, not `f64::max`: the same value (a NaN is skipped by both), but it compiles to
/// one vector max per lane group instead of a NaN-handling sequence.
#[inline(always)]
fn abs_max_into(m: &mut [f64; LANES], f: &[f64]) {
    let mut chunks = f.chunks_exact(LANES);
    for c in &mut chunks {
        for l in 0..LANES {
            let a = c[l].abs();
            if a > m[l] {
                m[l] = a;
            }
        }
    }
    for (l, x) in chunks.remainder().iter().enumerate() {
        let a = x.abs();
        if a > m[l] {
            m[l] = a;
        }
    }
}

/// The largest of the lane maxima of [`abs_max_into`].
#[inline(always)]
fn max_of_lanes(m: &[f64; LANES]) -> f64 {
    m.iter().fold(0.0, |a, &x| if x > a { x } else { a })
}

/// `sum x²` over `f` in [`LANES`] independent lanes (so that the additions overlap), the
/// lanes then added pairwise (lane `l` with `l + 8`, then `l + 4`, ...) and the tail last. The
/// grouping is fixed, so the result is the same on any number of threads and with either
/// instruction set (the determinism tests rely on that).
#[inline(always)]
fn sum_of_squares(f: &[f64]) -> f64 {
    let mut s = [0.0f64; LANES];
    let mut chunks = f.chunks_exact(LANES);
    for c in &mut chunks {
        for l in 0..LANES {
            s[l] += c[l] * c[l];
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|x| x * x).sum();
    let mut half = LANES / 2;
    while half > 0 {
        for l in 0..half {
            s[l] += s[l + half];
        }
        half /= 2;
    }
    s[0] + tail
}

/// The largest |divergence| of the cells of z-plane `k`, 1/s: each row's divergence into
/// `row` (length nx), folded into lane maxima (a running scalar max would chain every point
/// on the one before), finished once for the plane.
#[inline(always)]
fn plane_max_divergence(st: &Stencil, fields: [&[f64]; 3], k: usize, row: &mut [f64]) -> f64 {
    let mut m = [0.0f64; LANES];
    for j in 0..st.n[1] {
        st.div_row(fields, j, k, row);
        abs_max_into(&mut m, row);
    }
    max_of_lanes(&m)
}

multiversion! {
    /// The maxima, sums of squares and largest |divergence| of z-plane `k` of the velocity
    /// `fields` (`plane` points per plane; `row`: scratch of one x row).
    ///
    /// Compiled for the baseline, AVX2 and AVX-512 ([`crate::simd`]); the widest the CPU
    /// has runs.
    fn plane_sums(
        st: &Stencil,
        fields: [&[f64]; 3],
        plane: usize,
        k: usize,
        row: &mut [f64],
    ) -> PlaneSums {
        let mut ps = PlaneSums::default();
        for (c, f) in fields.iter().enumerate() {
            let f = &f[k * plane..(k + 1) * plane];
            ps.amax[c] = abs_max(f);
            ps.squares[c] = sum_of_squares(f);
        }
        ps.max_div = plane_max_divergence(st, fields, k, row);
        ps
    }
}

/// The per-step field sums of one z-plane (see [`FluidSolver::diagnostics`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PlaneSums {
    /// `max|u|`, `max|v|`, `max|w|` over the plane, m/s.
    amax: [f64; 3],
    /// The sums of `u^2`, `v^2`, `w^2` over the plane, m^2/s^2.
    squares: [f64; 3],
    /// The largest |divergence| of the plane's cells, 1/s.
    max_div: f64,
}

/// Scratch of [`FluidSolver::apparent_solid_fraction`]: a flag and the centre velocity per
/// cell, sized at the first call.
#[derive(Debug, Clone, Default)]
pub struct ApparentScratch {
    mask: Vec<bool>,
    centre: Vec<[f64; 3]>,
}

impl FluidSolver {
    /// `max|u|/dx + max|v|/dy + max|w|/dz` including the wall velocities, 1/s: from the
    /// maxima the last step's diagnostics took of this very velocity (the same values), else
    /// a pass over the fields.
    pub(crate) fn advective_rate(&self) -> f64 {
        match self.maxima {
            Some(m) => self.rate_from_maxima(m),
            None => self.scanned_advective_rate(),
        }
    }

    /// [`Self::advective_rate`] from a pass over the fields.
    fn scanned_advective_rate(&self) -> f64 {
        use rayon::prelude::*;
        let plane = self.stencil.n[0] * self.stencil.n[1];
        // Maxima, so the planes may be reduced in any order; the three fields in one loop.
        let max3 = |a: [f64; 3], b: [f64; 3]| [a[0].max(b[0]), a[1].max(b[1]), a[2].max(b[2])];
        let m = self
            .u
            .par_chunks(plane)
            .zip(self.v.par_chunks(plane))
            .zip(self.w.par_chunks(plane))
            .map(|((u, v), w)| [abs_max(u), abs_max(v), abs_max(w)])
            .reduce(|| [0.0; 3], max3);
        self.rate_from_maxima(m)
    }

    /// [`Self::advective_rate`] from `max|u|`, `max|v|`, `max|w|` of the field.
    fn rate_from_maxima(&self, [mut umax, vmax, wmax]: [f64; 3]) -> f64 {
        if self.params.y_boundary == YBoundary::Walls {
            umax = umax
                .max(self.params.wall_velocity[0].abs())
                .max(self.params.wall_velocity[1].abs());
        }
        let ih = self.stencil.inv_h;
        umax * ih[0] + vmax * ih[1] + wmax * ih[2]
    }

    /// `nu (1/dx^2 + 1/dy^2 + 1/dz^2)`, 1/s.
    pub(crate) fn diffusion_rate(&self) -> f64 {
        self.nu * self.stencil.inv_h2.iter().sum::<f64>()
    }

    /// Largest stable time steps for the current velocity field.
    pub fn stable_dt(&self) -> StabilityLimits {
        let rate = self.advective_rate();
        let advective = if rate > 0.0 {
            MAX_CFL / rate
        } else {
            f64::INFINITY
        };
        let viscous_explicit = MAX_DIFFUSION_NUMBER_AB2 / self.diffusion_rate();
        let viscous = match self.params.viscous {
            ViscousScheme::AdamsBashforth2 => viscous_explicit,
            ViscousScheme::CrankNicolson => f64::INFINITY,
        };
        StabilityLimits {
            advective,
            viscous_explicit,
            viscous,
            max_dt: advective.min(viscous),
        }
    }

    /// Largest |divergence| over the cells, 1/s.
    pub fn max_divergence(&self) -> f64 {
        use rayon::prelude::*;
        // Row by row (`Stencil::div` at every point, pinned by
        // `max_divergence_rows_match_point_operator`); a maximum, so the order is free. Not
        // on the time loop (the per-step diagnostics reuse their own rows), so each plane
        // may allocate its row.
        let st = &self.stencil;
        let [nx, _, nz] = st.n;
        let fields = [&self.u[..], &self.v[..], &self.w[..]];
        (0..nz)
            .into_par_iter()
            .map(|k| plane_max_divergence(st, fields, k, &mut vec![0.0; nx]))
            .reduce(|| 0.0, f64::max)
    }

    /// Kinetic energy `rho/2 sum (u^2 + v^2 + w^2) dV`, J, each component summed over its own
    /// staggered points (the discrete energy the advection scheme conserves).
    ///
    /// Each sum of squares is taken per z-plane (in lanes, `sum_of_squares`) and the planes are added in
    /// order: the grouping of the per-step diagnostics, which sum the planes in parallel.
    pub fn kinetic_energy(&self) -> f64 {
        let plane = self.stencil.n[0] * self.stencil.n[1];
        let sum = |f: &[f64]| f.chunks(plane).map(sum_of_squares).fold(0.0, |a, x| a + x);
        self.energy_from_sums([sum(&self.u), sum(&self.v), sum(&self.w)])
    }

    /// [`Self::kinetic_energy`] from the sums of squares of `u`, `v`, `w`.
    fn energy_from_sums(&self, [su, sv, sw]: [f64; 3]) -> f64 {
        0.5 * self.params.density * self.grid.cell_volume() * (su + sv + sw)
    }

    /// Area-averaged wall shear stress `mu du/dy`, Pa, at `y = 0` and at `y = Ly`: one-sided
    /// difference between the wall velocity and the first cell centre, `mu (u_0 - U_0)/(dy/2)`
    /// and `mu (U_1 - u_(ny-1))/(dy/2)`; exact for linear and, area-averaged, consistent with
    /// the discrete momentum balance. Positive for the default Couette cell at both walls.
    /// Zero if periodic in y.
    pub fn wall_shear_stress(&self) -> [f64; 2] {
        if self.params.y_boundary == YBoundary::Periodic {
            return [0.0; 2];
        }
        let [nx, ny, nz] = self.grid.cells;
        let mut sums = [0.0; 2];
        for k in 0..nz {
            for i in 0..nx {
                sums[0] += self.u[self.grid.index(i, 0, k)];
                sums[1] += self.u[self.grid.index(i, ny - 1, k)];
            }
        }
        let inv_area_n = 1.0 / (nx * nz) as f64;
        let [u0, u1] = self.params.wall_velocity;
        let c = self.params.viscosity * 2.0 / self.grid.spacing[1];
        [
            c * (sums[0] * inv_area_n - u0),
            c * (u1 - sums[1] * inv_area_n),
        ]
    }

    /// x-z average of u at each cell-centre y, m/s, into `out` (length ny; no allocation).
    pub fn mean_profile_into(&self, out: &mut [f64]) {
        let [nx, ny, nz] = self.grid.cells;
        assert_eq!(out.len(), ny, "mean profile needs ny values");
        out.fill(0.0);
        for k in 0..nz {
            for (j, o) in out.iter_mut().enumerate() {
                let row = self.grid.index(0, j, k);
                *o += self.u[row..row + nx].iter().sum::<f64>();
            }
        }
        let inv = 1.0 / (nx * nz) as f64;
        out.iter_mut().for_each(|o| *o *= inv);
    }

    /// x-z average of u at each cell-centre y (`(j + 1/2) dy`), m/s (allocates).
    pub fn mean_profile(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.grid.cells[1]];
        self.mean_profile_into(&mut out);
        out
    }

    /// Local strain rate `sqrt(2 S:S)` of cell `(i, j, k)`, 1/s, `S` the symmetric part of
    /// the velocity gradient at the cell centre: the normal rates from the cell's own faces,
    /// the shear rates from centred differences of the cell-centre velocities (with walls, the
    /// first cell uses the wall velocity dy/2 away: a one-sided difference over 1.5 dy).
    /// Equals the shear rate for a simple shear flow; 0 for rigid-body motion.
    pub fn local_strain_rate(&self, i: usize, j: usize, k: usize) -> f64 {
        self.strain_rate_with(i, j, k, |i, j, k| self.cell_centre_velocity(i, j, k))
    }

    /// The velocity at the centre of every cell, m/s, flat in the grid's order (`i`
    /// fastest; [`crate::grid::Grid::index`]): what a viewer draws as one vector field
    /// beside the staggered components.
    pub fn cell_centre_velocities(&self) -> Vec<[f64; 3]> {
        let [nx, ny, nz] = self.grid.cells;
        let mut out = Vec::with_capacity(nx * ny * nz);
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    out.push(self.cell_centre_velocity(i, j, k));
                }
            }
        }
        out
    }

    /// The velocity at the centre of cell `(i, j, k)`, m/s: the mean of the two faces of
    /// each component (`v` is 0 on the top wall).
    #[inline]
    fn cell_centre_velocity(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        let st = &self.stencil;
        let g = &self.grid;
        let (u, v, w) = (&self.u[..], &self.v[..], &self.w[..]);
        let v_top = if st.walls && j + 1 == st.n[1] {
            0.0
        } else {
            v[g.index(i, st.jp[j], k)]
        };
        [
            0.5 * (u[g.index(i, j, k)] + u[g.index(st.ip[i], j, k)]),
            0.5 * (v[g.index(i, j, k)] + v_top),
            0.5 * (w[g.index(i, j, k)] + w[g.index(i, j, st.kp[k])]),
        ]
    }

    /// [`Self::local_strain_rate`] with the cell-centre velocities from `centre` (computed
    /// on the spot, or read from an array of them: the same numbers either way).
    #[inline]
    fn strain_rate_with(
        &self,
        i: usize,
        j: usize,
        k: usize,
        centre: impl Fn(usize, usize, usize) -> [f64; 3],
    ) -> f64 {
        let st = &self.stencil;
        let g = &self.grid;
        let [_, ny, _] = st.n;
        let (u, v, w) = (&self.u[..], &self.v[..], &self.w[..]);
        // v on the top face of cell (i, j, k) (0 on the top wall).
        let v_top = |i: usize, j: usize, k: usize| {
            if st.walls && j + 1 == ny {
                0.0
            } else {
                v[g.index(i, st.jp[j], k)]
            }
        };
        // c (a - b), componentwise.
        let scaled_diff = |a: [f64; 3], b: [f64; 3], c: f64| {
            [c * (a[0] - b[0]), c * (a[1] - b[1]), c * (a[2] - b[2])]
        };
        let ih = st.inv_h;
        let dx = scaled_diff(centre(st.ip[i], j, k), centre(st.im[i], j, k), 0.5 * ih[0]);
        let dz = scaled_diff(centre(i, j, st.kp[k]), centre(i, j, st.km[k]), 0.5 * ih[2]);
        let [u0, u1] = self.params.wall_velocity;
        let dy = if !st.walls || (j > 0 && j + 1 < ny) {
            scaled_diff(centre(i, st.jp[j], k), centre(i, st.jm[j], k), 0.5 * ih[1])
        } else if ny == 1 {
            [(u1 - u0) * ih[1], 0.0, 0.0]
        } else if j == 0 {
            scaled_diff(centre(i, 1, k), [u0, 0.0, 0.0], ih[1] / 1.5)
        } else {
            scaled_diff([u1, 0.0, 0.0], centre(i, ny - 2, k), ih[1] / 1.5)
        };
        let c = g.index(i, j, k);
        let exx = (u[g.index(st.ip[i], j, k)] - u[c]) * ih[0];
        let eyy = (v_top(i, j, k) - v[c]) * ih[1];
        let ezz = (w[g.index(i, j, st.kp[k])] - w[c]) * ih[2];
        // dx[m] = d(u_m)/dx, dy[m] = d(u_m)/dy, dz[m] = d(u_m)/dz.
        let sxy = dy[0] + dx[1];
        let sxz = dz[0] + dx[2];
        let syz = dz[1] + dy[2];
        (2.0 * (exx * exx + eyy * eyy + ezz * ezz) + sxy * sxy + sxz * sxz + syz * syz).sqrt()
    }

    /// Apparent solid fraction (paper section 4.4): the fraction of the cells that are solid
    /// (their centre inside one of `spheres`) or immobile fluid (their
    /// [`local_strain_rate`](Self::local_strain_rate) below `threshold`, 1/s). The solid
    /// cells are counted by geometry because the strain-rate stencil reaches a cell beyond
    /// the surface, which at a few cells per diameter would miss most of a sphere's inside.
    /// `scratch` holds a flag and the centre velocity per cell (sized once; no
    /// allocation after).
    /// 0 when `threshold <= 0` and there are no spheres.
    pub fn apparent_solid_fraction(
        &self,
        threshold: f64,
        spheres: &[crate::Sphere],
        scratch: &mut ApparentScratch,
    ) -> f64 {
        use rayon::prelude::*;
        let g = &self.grid;
        let [nx, ny, nz] = g.cells;
        let ApparentScratch { mask, centre } = scratch;
        mask.clear();
        mask.resize(nx * ny * nz, false);
        // The cell-centre velocities once per cell (each cell's strain rate reads six).
        if threshold > 0.0 {
            centre.resize(nx * ny * nz, [0.0; 3]);
            centre
                .par_chunks_mut(nx * ny)
                .enumerate()
                .for_each(|(k, plane)| {
                    for j in 0..ny {
                        for i in 0..nx {
                            plane[i + nx * j] = self.cell_centre_velocity(i, j, k);
                        }
                    }
                });
        }
        let h = g.spacing;
        for s in spheres {
            let r2 = s.radius * s.radius;
            let mut lo = [0isize; 3];
            let mut hi = [0isize; 3];
            for k in 0..3 {
                lo[k] = ((s.position[k] - s.radius) / h[k] - 0.5).floor() as isize;
                hi[k] = ((s.position[k] + s.radius) / h[k] - 0.5).ceil() as isize;
            }
            for ck in lo[2]..=hi[2] {
                for cj in lo[1]..=hi[1] {
                    for ci in lo[0]..=hi[0] {
                        let c = [ci, cj, ck];
                        let mut d2 = 0.0;
                        let mut idx = [0usize; 3];
                        let mut inside = true;
                        for k in 0..3 {
                            let n = g.cells[k] as isize;
                            let periodic = k != 1 || !self.stencil.walls;
                            if !periodic && !(0..n).contains(&c[k]) {
                                inside = false;
                                break;
                            }
                            idx[k] = c[k].rem_euclid(n) as usize;
                            let d = (c[k] as f64 + 0.5) * h[k] - s.position[k];
                            d2 += d * d;
                        }
                        if inside && d2 <= r2 {
                            mask[g.index(idx[0], idx[1], idx[2])] = true;
                        }
                    }
                }
            }
        }
        // A count, so the planes can be counted in parallel in any order.
        let (mask, centre) = (&mask[..], &centre[..]);
        let at = |i: usize, j: usize, k: usize| centre[g.index(i, j, k)];
        let count: usize = (0..nz)
            .into_par_iter()
            .map(|k| {
                let mut count = 0usize;
                for j in 0..ny {
                    for i in 0..nx {
                        let id = g.index(i, j, k);
                        if mask[id]
                            || (threshold > 0.0 && self.strain_rate_with(i, j, k, at) < threshold)
                        {
                            count += 1;
                        }
                    }
                }
                count
            })
            .sum();
        count as f64 / (nx * ny * nz) as f64
    }

    /// Diagnostics of the current state after a step of `dt` (s).
    ///
    /// The field sums behind them (|u|, |v|, |w| maxima, sums of squares, the largest
    /// |divergence|) are taken in one parallel pass over the z-planes, each plane's into
    /// `plane_sums`, then reduced in plane order: the same values as
    /// [`Self::max_divergence`], [`Self::advective_rate`] and [`Self::kinetic_energy`] (pinned
    /// by `fused_diagnostics_match_the_separate_sums`), each plane read from memory once
    /// (its three scans run while it is in cache). The maxima are kept for the next step's
    /// `check_dt` (`maxima`; every other writer of the velocity drops them).
    pub(crate) fn diagnostics(&mut self, dt: f64) -> StepDiagnostics {
        use rayon::prelude::*;
        let st = &self.stencil;
        let [nx, ny, _] = st.n;
        let plane = nx * ny;
        let fields = [&self.u[..], &self.v[..], &self.w[..]];
        self.plane_sums
            .par_iter_mut()
            .zip(self.div_rows.par_chunks_mut(nx))
            .enumerate()
            .for_each(|(k, (ps, row))| *ps = plane_sums(st, fields, plane, k, row));
        let (mut amax, mut squares, mut max_div) = ([0.0f64; 3], [0.0f64; 3], 0.0f64);
        for ps in &self.plane_sums {
            for c in 0..3 {
                amax[c] = amax[c].max(ps.amax[c]);
                squares[c] += ps.squares[c];
            }
            max_div = max_div.max(ps.max_div);
        }
        self.maxima = Some(amax);
        StepDiagnostics {
            time: self.time,
            dt,
            max_divergence: max_div,
            cfl: dt * self.rate_from_maxima(amax),
            diffusion_number: dt * self.diffusion_rate(),
            kinetic_energy: self.energy_from_sums(squares),
            wall_shear_stress: self.wall_shear_stress(),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::ViscousScheme;
    use crate::testing::{couette, noise};

    /// The row kernel of the divergence against the point operator, bit for bit.
    #[test]
    fn max_divergence_rows_match_point_operator() {
        let mut s = couette([7, 5, 6], ViscousScheme::CrankNicolson);
        let n = s.stencil.n;
        let len = n.iter().product();
        s.u = noise(len, 7);
        s.v = noise(len, 8);
        s.w = noise(len, 9);
        let st = &s.stencil;
        let mut expected = 0.0f64;
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    expected = expected.max(st.div(&s.u, &s.v, &s.w, i, j, k).abs());
                }
            }
        }
        assert_eq!(s.max_divergence(), expected);
    }

    /// The fused per-step pass gives the same numbers as the separate diagnostics.
    #[test]
    fn fused_diagnostics_match_the_separate_sums() {
        let mut s = couette([7, 5, 6], ViscousScheme::AdamsBashforth2);
        let len = s.stencil.n.iter().product();
        s.u = noise(len, 3);
        s.v = noise(len, 4);
        s.w = noise(len, 5);
        let dt = 1e-9;
        assert_eq!(s.maxima, None);
        let d = s.diagnostics(dt);
        assert_eq!(d.max_divergence, s.max_divergence());
        assert_eq!(d.cfl, dt * s.scanned_advective_rate());
        assert_eq!(d.cfl, dt * s.advective_rate());
        assert_eq!(d.kinetic_energy, s.kinetic_energy());
        // Against a plain serial sum (another grouping): equal to round-off.
        let plain: f64 = [&s.u, &s.v, &s.w]
            .iter()
            .flat_map(|f| f.iter())
            .map(|x| x * x)
            .sum();
        let ke = 0.5 * s.params.density * s.grid.cell_volume() * plain;
        assert!(
            (d.kinetic_energy - ke).abs() <= 1e-14 * ke,
            "{} vs {ke}",
            d.kinetic_energy
        );
    }

    /// The maxima a step keeps for the next stability check are those of the velocity as
    /// it is, and every writer of the velocity outside the step drops them: a stale maximum
    /// would let an unstable dt through (or refuse a stable one).
    #[test]
    fn kept_maxima_are_dropped_by_every_other_writer_of_the_velocity() {
        let mut s = couette([7, 5, 6], ViscousScheme::AdamsBashforth2);
        let dt = 0.5 * s.stable_dt().max_dt;
        let kept = |s: &mut crate::FluidSolver| {
            s.step(dt).unwrap();
            assert!(s.maxima.is_some());
            assert_eq!(s.advective_rate(), s.scanned_advective_rate());
        };
        kept(&mut s);
        s.velocity_mut().u[3] = 7.0;
        assert_eq!(s.maxima, None, "velocity_mut");
        kept(&mut s);
        s.project();
        assert_eq!(s.maxima, None, "project");
        kept(&mut s);
        s.set_velocity(|_| 0.1, |_| 0.0, |_| 0.0);
        assert_eq!(s.maxima, None, "set_velocity");
        kept(&mut s);
        s.set_linear_shear_profile();
        assert_eq!(s.maxima, None, "set_linear_shear_profile");
    }
}
