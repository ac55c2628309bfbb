//! Solid volume fraction `alpha` of each sphere at each staggered velocity point (narrow band, periodic images), for the Kajishima (2001) body-force IBM.
//!
//! `alpha` of a point is the fraction of its control volume (a box of one cell, `dx dy dz`,
//! centred on the staggered point) that lies inside the sphere. It is computed by sub-cell
//! sampling in y and z (`n x n` lines per control volume) with the **exact** chord of the
//! sphere along x on each line: `alpha = (1 / (n^2 dx)) sum_lines |[x0, x1] ∩ [-c, c]|`,
//! `c = sqrt(a^2 - y^2 - z^2)`. Summed over a band this is a composite midpoint rule of
//! the area integral of the chord, so `sum alpha dV` approaches the sphere volume quickly
//! (measured: `tests/ibm_solid_fraction.rs`). Points whose control volume is certainly
//! inside (`|r| + h_diag/2 <= a`) get 1, certainly outside are skipped, without sampling.
//!
//! Only the points within `a + h/2` of the centre in each direction are visited (the
//! band), with indices wrapped in the periodic directions; `r` is the vector from the centre
//! to the point's image nearest to it. With walls in y, points beyond the walls and the
//! wall face of `v` (`j = 0`, always 0) are left out.

use rayon::prelude::*;

use crate::error::FluidError;
use crate::grid::{Component, Grid};

/// One staggered velocity point covered (partly) by one sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPoint {
    /// Velocity component: 0 (`u`), 1 (`v`) or 2 (`w`).
    pub component: u8,
    /// Flat index of the point in the component's field ([`Grid::index`]).
    pub index: usize,
    /// Solid volume fraction of the point's control volume, in (0, 1].
    pub alpha: f64,
    /// Vector from the sphere's centre to the point (nearest periodic image), m.
    pub r: [f64; 3],
}

/// The band points of every sphere, recomputed as the spheres move without allocating
/// (storage sized once for a number of spheres and a largest radius). The spheres are
/// independent, so their bands are computed in parallel, each into its own storage.
#[derive(Debug, Clone)]
pub struct SolidFraction {
    grid: Grid,
    periodic: [bool; 3],
    /// Sub-samples per direction (y and z) of a control volume.
    samples: usize,
    max_radius: f64,
    /// Per sphere: its band points, and scratch for the x-chords of the `samples²` lines
    /// of one row of cells ([`line_chords`]).
    bands: Vec<Band>,
    /// The spheres of the last update: centre (m) and radius (m).
    spheres: Vec<([f64; 3], f64)>,
}

/// One sphere's band points and its scratch.
#[derive(Debug, Clone)]
struct Band {
    points: Vec<BandPoint>,
    chords: Vec<f64>,
}

impl SolidFraction {
    /// Storage for `count` spheres of radius at most `max_radius` (m) on `grid`, periodic in
    /// x and z and, if `periodic_y`, in y; `samples` sub-samples per direction (>= 1).
    /// Refuses spheres whose band would wrap onto itself (diameter + 2 cells > box).
    pub fn new(
        grid: &Grid,
        periodic_y: bool,
        count: usize,
        max_radius: f64,
        samples: usize,
    ) -> Result<Self, FluidError> {
        if !(max_radius.is_finite() && max_radius > 0.0) || samples == 0 {
            return Err(FluidError::InvalidParams(format!(
                "IBM: radius must be finite and > 0 m (got {max_radius}) and sub-samples >= 1 (got {samples})"
            )));
        }
        let periodic = [true, periodic_y, true];
        // Points of one component one sphere can cover, times three components.
        let mut per_component = 1;
        for d in 0..3 {
            let span = Self::span(grid, max_radius, d);
            if periodic[d] && span > grid.cells[d] {
                return Err(FluidError::InvalidParams(format!(
                    "IBM: a sphere of radius {max_radius:e} m spans {span} cells in direction {d}, \
                     more than the {} of the periodic box",
                    grid.cells[d]
                )));
            }
            per_component *= span.min(grid.cells[d]);
        }
        let per_sphere = 3 * per_component;
        // Each band built on its own: a clone of a Vec keeps its length, not its capacity.
        let bands = (0..count)
            .map(|_| Band {
                points: Vec::with_capacity(per_sphere),
                chords: vec![0.0; samples * samples],
            })
            .collect();
        Ok(Self {
            grid: grid.clone(),
            periodic,
            samples,
            max_radius,
            bands,
            spheres: Vec::with_capacity(count),
        })
    }

    /// Largest number of points of one component a sphere of radius `a` covers in
    /// direction `d`: those within `a + h/2` of the centre.
    fn span(grid: &Grid, a: f64, d: usize) -> usize {
        ((2.0 * a + grid.spacing[d]) / grid.spacing[d]).floor() as usize + 1
    }

    /// Number of spheres the storage holds.
    pub fn count(&self) -> usize {
        self.bands.len()
    }

    /// Largest radius the storage was sized for, m.
    pub fn max_radius(&self) -> f64 {
        self.max_radius
    }

    /// Recomputes the band of every sphere from `(centre (m), radius (m))`, one per sphere
    /// (`spheres.len() == count`). Refuses a radius above the one the storage was sized for.
    pub fn update(
        &mut self,
        spheres: impl ExactSizeIterator<Item = ([f64; 3], f64)>,
    ) -> Result<(), FluidError> {
        if spheres.len() != self.bands.len() {
            return Err(FluidError::InvalidParams(format!(
                "IBM: {} spheres given, storage sized for {}",
                spheres.len(),
                self.bands.len()
            )));
        }
        self.spheres.clear();
        for (p, (centre, radius)) in spheres.enumerate() {
            if !(radius > 0.0 && radius <= self.max_radius * (1.0 + 1e-12)) {
                return Err(FluidError::InvalidParams(format!(
                    "IBM: sphere {p} has radius {radius:e} m; allowed (0, {:e}] m (the size the IBM storage was made for)",
                    self.max_radius
                )));
            }
            if !centre.iter().all(|x| x.is_finite()) {
                return Err(FluidError::InvalidParams(format!(
                    "IBM: sphere {p} has a non-finite centre {centre:?} m"
                )));
            }
            self.spheres.push((centre, radius));
        }
        let (grid, periodic, samples) = (&self.grid, self.periodic, self.samples);
        self.bands
            .par_iter_mut()
            .zip(&self.spheres)
            .for_each(|(band, &(centre, radius))| {
                band.points.clear();
                for comp in [Component::U, Component::V, Component::W] {
                    band.add(grid, periodic, samples, comp, centre, radius);
                }
            });
        Ok(())
    }

    /// The band points of sphere `p`.
    pub fn points(&self, p: usize) -> &[BandPoint] {
        &self.bands[p].points
    }

    /// `sum alpha dV` of sphere `p` over the points of `component` (0, 1, 2), m^3: the
    /// sphere's volume as the grid of that component sees it.
    pub fn volume(&self, p: usize, component: u8) -> f64 {
        self.points(p)
            .iter()
            .filter(|q| q.component == component)
            .map(|q| q.alpha)
            .sum::<f64>()
            * self.grid.cell_volume()
    }
}

impl Band {
    /// Appends the points of `comp` covered by the sphere of radius `a` (m) at `c` (m).
    fn add(
        &mut self,
        g: &Grid,
        periodic: [bool; 3],
        samples: usize,
        comp: Component,
        c: [f64; 3],
        a: f64,
    ) {
        let h = g.spacing;
        let o = g.origin(comp);
        let ci = match comp {
            Component::U => 0u8,
            Component::V => 1,
            _ => 2,
        };
        let walls = !periodic[1];
        let half_diag = 0.5 * (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        let per_length = 1.0 / ((samples * samples) as f64 * h[0]);
        // Unwrapped index range of the points within a + h/2 of the centre.
        let lo = |d: usize| ((c[d] - a - 0.5 * h[d] - o[d]) / h[d]).ceil() as i64;
        let hi = |d: usize| ((c[d] + a + 0.5 * h[d] - o[d]) / h[d]).floor() as i64;
        let n = g.cells.map(|x| x as i64);
        // The chords depend on y and z only: computed once per row of cells along x, not
        // once per cell (the same numbers, so the same fractions, bit for bit).
        let mut chords = std::mem::take(&mut self.chords);
        for kk in lo(2)..=hi(2) {
            let k = kk.rem_euclid(n[2]) as usize;
            let rz = o[2] + kk as f64 * h[2] - c[2];
            for jj in lo(1)..=hi(1) {
                let j = if walls {
                    // Beyond the walls, or the wall face of v (always 0): not forced.
                    if jj < 0 || jj >= n[1] || (ci == 1 && jj == 0) {
                        continue;
                    }
                    jj as usize
                } else {
                    jj.rem_euclid(n[1]) as usize
                };
                let ry = o[1] + jj as f64 * h[1] - c[1];
                let mut row_chords = false;
                for ii in lo(0)..=hi(0) {
                    let i = ii.rem_euclid(n[0]) as usize;
                    let r = [o[0] + ii as f64 * h[0] - c[0], ry, rz];
                    let alpha = match inside_or_outside(r, a, half_diag) {
                        Some(alpha) => alpha,
                        None => {
                            if !row_chords {
                                line_chords(ry, rz, a, h, samples, &mut chords);
                                row_chords = true;
                            }
                            fraction_from_chords(&chords, r[0], h, per_length)
                        }
                    };
                    if alpha > 0.0 {
                        // Capacity was reserved for the largest sphere: no reallocation.
                        self.points.push(BandPoint {
                            component: ci,
                            index: i + g.cells[0] * (j + g.cells[1] * k),
                            alpha,
                            r,
                        });
                    }
                }
            }
        }
        self.chords = chords;
    }
}

/// 1 if the box around `r` lies inside the sphere, 0 if outside, None if the surface may
/// cross it (its centre within half a diagonal of the surface).
fn inside_or_outside(r: [f64; 3], a: f64, half_diag: f64) -> Option<f64> {
    let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
    if d + half_diag <= a {
        Some(1.0)
    } else if d - half_diag >= a {
        Some(0.0)
    } else {
        None
    }
}

/// The half-chords `sqrt(a² - y² - z²)` of the `n x n` x-lines through the box of a cell
/// row at offsets `ry`, `rz` (m) from the centre; -1 for a line that misses the sphere.
fn line_chords(ry: f64, rz: f64, a: f64, h: [f64; 3], n: usize, out: &mut [f64]) {
    let (sy, sz) = (h[1] / n as f64, h[2] / n as f64);
    let a2 = a * a;
    for l in 0..n {
        let y = ry - 0.5 * h[1] + (l as f64 + 0.5) * sy;
        let c2y = a2 - y * y;
        for m in 0..n {
            let z = rz - 0.5 * h[2] + (m as f64 + 0.5) * sz;
            let c2 = c2y - z * z;
            out[l * n + m] = if c2y <= 0.0 || c2 <= 0.0 {
                -1.0
            } else {
                c2.sqrt()
            };
        }
    }
}

/// Independent partial sums of [`fraction_from_chords`]: the additions of one cell are
/// LANES chains (of n^2 / LANES links), not one, so they overlap in the pipeline.
const LANES: usize = 16;

/// The fraction of the box at x-offset `rx` (m) inside the sphere, from the chords of its
/// row: the mean covered length of the lines over h_x (`per_length = 1 / (n^2 h_x)`, 1/m:
/// one multiplication per cell instead of two dependent divisions).
fn fraction_from_chords(chords: &[f64], rx: f64, h: [f64; 3], per_length: f64) -> f64 {
    let (x0, x1) = (rx - 0.5 * h[0], rx + 0.5 * h[0]);
    // A missed line (c = -1 m, far beyond any cell) and a line that does not reach this
    // cell both give a negative length, clamped to +0.
    // LANES partial sums, added pairwise at the end, so that the lines overlap (the order
    // of the additions is fixed: the result depends on nothing but the chords). The chords
    // are never NaN, so the comparisons are plain selects, which vectorise.
    let covered = |c: f64| {
        let hi = if x1 < c { x1 } else { c };
        let lo = if x0 > -c { x0 } else { -c };
        let len = hi - lo;
        if len > 0.0 { len } else { 0.0 }
    };
    let mut lanes = [0.0f64; LANES];
    let mut blocks = chords.chunks_exact(LANES);
    for q in &mut blocks {
        for l in 0..LANES {
            lanes[l] += covered(q[l]);
        }
    }
    let tail: f64 = blocks.remainder().iter().map(|&c| covered(c)).sum();
    let mut width = LANES;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            lanes[l] += lanes[l + width];
        }
    }
    let sum = lanes[0] + tail;
    (sum * per_length).min(1.0)
}

/// Fraction of the box `r + [-h/2, h/2]^3` (m) inside the sphere of radius `a` (m) centred
/// at the origin: `n x n` lines in y, z, exact chord in x (module docs).
pub fn cell_fraction(r: [f64; 3], a: f64, h: [f64; 3], half_diag: f64, n: usize) -> f64 {
    if let Some(alpha) = inside_or_outside(r, a, half_diag) {
        return alpha;
    }
    let mut chords = vec![0.0; n * n];
    line_chords(r[1], r[2], a, h, n, &mut chords);
    fraction_from_chords(&chords, r[0], h, 1.0 / ((n * n) as f64 * h[0]))
}
