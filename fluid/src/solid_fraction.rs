//! Solid volume fraction `alpha` of each sphere at each staggered velocity point (narrow band, periodic images), for the Kajishima (2001) body-force IBM.
//!
//! `alpha` of a point is the fraction of its control volume (a box of one cell, `dx dy dz`,
//! centred on the staggered point) that lies inside the sphere. It is computed by sub-cell
//! sampling in y and z (`n x n` lines per control volume) with the **exact** chord of the
//! sphere along x on each line: `alpha = (1 / (n^2 dx)) sum_lines |[x0, x1] ∩ [-c, c]|`,
//! `c = sqrt(a^2 - y^2 - z^2)`. Summed over a band this is a composite midpoint rule of
//! the area integral of the chord, so `sum alpha dV` approaches the sphere volume quickly
//! (measured: `tests/ibm_solid_fraction.rs`). Points whose control volume lies inside (its
//! farthest corner within `a`) get 1, outside (its nearest point beyond `a`) are skipped,
//! without sampling.
//!
//! The lines of the three staggered components lie on one lattice: the control volumes of
//! `u`, `v` and `w` are offset by `h/2`, which is a whole number of line spacings `h/n` for
//! even `n`. Each sphere's chords are computed once on that lattice (`Lattice`) and read
//! by all three components: at d/h = 4.3 and `n` = 8 about 2 200 lattice lines per sphere
//! (~930 of them meet it and take a square root) instead of ~5 000 chords of the rows that
//! needed them. For odd `n` the lines of `v` (in y) and `w` (in z) fall half-way between
//! those of `u`, so each component gets a lattice of its own, as many lines as its rows.
//!
//! The cells of one row along x share their lines, so the covered length of a cell is a
//! difference of one sum at its two faces: `|[x0, x1] ∩ [-c, c]| = clamp(x1, -c, c) -
//! clamp(x0, -c, c)`, and with `G(x) = sum_l clamp(x, -c_l, c_l)` the cell's fraction is
//! `(G(x1) - G(x0)) / (n^2 dx)`. `G` needs no lines at a face next to a cell inside the
//! sphere (every line covers the face: `n^2 x`) or next to one outside it (no line
//! reaches past the face: `-C` on the left, `C` on the right, `C = sum_l c_l`), so a row
//! takes `C` and the sums at the faces between two cut cells, all in one pass over its
//! lines: on `configs/fig6_dispersed.toml` 3.4 sums of `n^2` lines per row instead of 3.7
//! cut cells of `n^2` lines each with three more operations per line. The fractions are
//! those of the cell-by-cell form [`cell_fraction`] to rounding (tests below).
//!
//! The two loops that take the time run 4 or 8 lines per instruction where the CPU has
//! AVX2 or AVX-512 ([`crate::simd`], chosen at run time): the lattice's square roots, only
//! for the lines of each row that can meet the sphere, and the face sums, added in the same
//! order as the scalar code, so the bands are the same bit for bit whichever runs. Rows of
//! cells that miss the sphere are skipped whole.
//!
//! Only the points within `a + h/2` of the centre in each direction are visited (the
//! band), with indices wrapped in the periodic directions; `r` is the vector from the centre
//! to the point's image nearest to it. With walls in y, points beyond the walls and the
//! wall face of `v` (`j = 0`, always 0) are left out.

use rayon::prelude::*;

use crate::error::FluidError;
use crate::grid::{Component, Grid};
use crate::simd::{Level, multiversion};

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
    /// Points one sphere can cover (the capacity of a band).
    per_sphere: usize,
    /// Per sphere: its band points, its chord lattice, and scratch for one row of cells
    /// (the cells' classes and the faces' line sums).
    pub(crate) bands: Vec<Band>,
    /// The spheres of the last update: centre (m) and radius (m).
    pub(crate) spheres: Vec<([f64; 3], f64)>,
}

/// What the band of one sphere depends on besides the sphere: the grid, its periodic
/// directions and the sub-samples.
#[derive(Debug, Clone)]
pub(crate) struct BandGeometry {
    grid: Grid,
    periodic: [bool; 3],
    samples: usize,
}

impl BandGeometry {
    pub(crate) fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Periodic in x, y, z.
    pub(crate) fn periodic(&self) -> [bool; 3] {
        self.periodic
    }
}

/// The position `x` (m) wrapped into the box of `g` in its `periodic` directions, m.
pub(crate) fn wrap(x: [f64; 3], g: &Grid, periodic: [bool; 3]) -> [f64; 3] {
    let mut y = x;
    for d in 0..3 {
        if periodic[d] {
            y[d] = x[d].rem_euclid(g.size[d]);
        }
    }
    y
}

/// One sphere's band points and its scratch.
#[derive(Debug, Clone)]
pub(crate) struct Band {
    /// The points of `u`, then those of `v`, then those of `w`.
    points: Vec<BandPoint>,
    /// Where the points of each component end in `points`.
    ends: [usize; 3],
    /// The cells of the row being visited: their offset in x (m) and [`Class`].
    classes: Vec<(f64, Class)>,
    /// The row's face offsets `|x|` (m) whose line sums are taken, and those sums (m).
    faces: Vec<f64>,
    sums: Vec<f64>,
    /// The half-chords on the sphere's line lattice ([`Lattice`]), `z` fastest; 0 for a
    /// line that misses the sphere.
    lattice: Vec<f64>,
}

/// Where the x-lines of a sphere's rows lie: line `l` (of `n`) of row `jj` of a component
/// is at `y = m (h_y / 2n)` with the integer `m = 2 (jj n + l) + 1`, less `n` where the
/// component's origin in y is a face (`v`); the same in z (`w`). Neighbouring lines differ
/// by 2 in `m`; the components whose `m` have the same parity (all three for even `n`)
/// share a lattice, which holds the lines `m = m0 + 2 t`, `t = 0 .. len`.
#[derive(Debug, Clone, Copy)]
struct Lattice {
    /// First `m` in y and z.
    m0: [i64; 2],
    /// Lines in y and z.
    len: [usize; 2],
}

impl Lattice {
    /// `m` of line `l` of row `jj` in direction `d` (1: y, 2: z) of component `comp`.
    fn m(comp: Component, d: usize, n: i64, jj: i64, l: i64) -> i64 {
        let face = matches!((comp, d), (Component::V, 1) | (Component::W, 2));
        2 * (jj * n + l) + 1 - if face { n } else { 0 }
    }

    /// Lattice index of line `l` of row `jj` in direction `d` of `comp`.
    fn index(&self, comp: Component, d: usize, n: i64, jj: i64, l: i64) -> usize {
        ((Self::m(comp, d, n, jj, l) - self.m0[d - 1]) / 2) as usize
    }
}

/// The components that share a lattice: all three for even `samples`, each alone for odd.
fn lattice_groups(samples: usize) -> &'static [&'static [Component]] {
    const ALL: [Component; 3] = [Component::U, Component::V, Component::W];
    if samples.is_multiple_of(2) {
        &[&ALL]
    } else {
        &[&[Component::U], &[Component::V], &[Component::W]]
    }
}

/// Index of a velocity component (0: `u`, 1: `v`, 2: `w`): its [`BandPoint::component`]
/// and its slot in a band's `ends`.
fn slot(comp: Component) -> usize {
    match comp {
        Component::U => 0,
        Component::V => 1,
        _ => 2,
    }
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
        // The lattice numbers its lines in half spacings in i32 ([`half_chords`]).
        let most_lines = grid.cells.iter().max().map_or(0, |&n| n)
            + 2 * Self::span(grid, max_radius, 1).max(Self::span(grid, max_radius, 2))
            + 2;
        if most_lines.saturating_mul(samples).saturating_mul(2) >= i32::MAX as usize {
            return Err(FluidError::InvalidParams(format!(
                "IBM: {samples} sub-samples on {:?} cells number more lattice lines than the solid fraction handles",
                grid.cells
            )));
        }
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
        let mut fraction = Self {
            grid: grid.clone(),
            periodic,
            samples,
            max_radius,
            per_sphere: 3 * per_component,
            bands: Vec::with_capacity(count),
            spheres: Vec::with_capacity(count),
        };
        for _ in 0..count {
            let band = fraction.new_band();
            fraction.bands.push(band);
        }
        Ok(fraction)
    }

    /// Storage for the band of one sphere of radius up to the largest, allocated once: a
    /// clone of a Vec keeps its length, not its capacity, so each band is built on its own.
    pub(crate) fn new_band(&self) -> Band {
        let samples = self.samples;
        // Lattice lines per direction: the rows of the components sharing it, which are
        // offset by half a cell, span at most `span + 1` rows of `samples` lines.
        let lattice_len = |d: usize| (Self::span(&self.grid, self.max_radius, d) + 2) * samples;
        Band {
            points: Vec::with_capacity(self.per_sphere),
            ends: [0; 3],
            // A row's cells: one more than the span for a radius a rounding above the
            // largest (`set_spheres` allows 1e-12); its faces' sums: `C` and at most one
            // per cell.
            classes: Vec::with_capacity(Self::span(&self.grid, self.max_radius, 0) + 1),
            faces: Vec::with_capacity(Self::span(&self.grid, self.max_radius, 0) + 1),
            sums: Vec::with_capacity(Self::span(&self.grid, self.max_radius, 0) + 1),
            lattice: Vec::with_capacity(lattice_len(1) * lattice_len(2)),
        }
    }

    /// The grid, periodic directions and sub-samples a band is computed with.
    pub(crate) fn geometry(&self) -> BandGeometry {
        BandGeometry {
            grid: self.grid.clone(),
            periodic: self.periodic,
            samples: self.samples,
        }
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
        self.set_spheres(spheres)?;
        self.compute();
        Ok(())
    }

    /// Checks and keeps the spheres `(centre (m), radius (m))` of the next
    /// [`Self::compute`] (or [`Self::compute_with`]); the bands are left as they are.
    pub fn set_spheres(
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
        Ok(())
    }

    /// Computes the band of every sphere of the last [`Self::set_spheres`], in parallel
    /// over the spheres.
    pub fn compute(&mut self) {
        let geometry = self.geometry();
        self.bands
            .par_iter_mut()
            .zip(&self.spheres)
            .for_each(|(band, &(centre, radius))| band.compute(&geometry, centre, radius));
    }

    /// The band points of sphere `p`: those of `u`, then `v`, then `w`.
    pub fn points(&self, p: usize) -> &[BandPoint] {
        &self.bands[p].points
    }

    /// The band points of sphere `p` of one velocity component (0: `u`, 1: `v`, 2: `w`).
    pub fn component_points(&self, p: usize, component: usize) -> &[BandPoint] {
        let b = &self.bands[p];
        let start = if component == 0 {
            0
        } else {
            b.ends[component - 1]
        };
        &b.points[start..b.ends[component]]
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

/// Unwrapped index range in direction `d` of the points of `comp` within `a + h/2` of the
/// centre `c` (m) of a sphere of radius `a` (m).
fn row_range(g: &Grid, comp: Component, c: [f64; 3], a: f64, d: usize) -> (i64, i64) {
    let (h, o) = (g.spacing[d], g.origin(comp)[d]);
    let lo = ((c[d] - a - 0.5 * h - o) / h).ceil() as i64;
    let hi = ((c[d] + a + 0.5 * h - o) / h).floor() as i64;
    (lo, hi)
}

impl Band {
    /// The band of the sphere of radius `a` (m) at `c` (m), replacing this one's points.
    pub(crate) fn compute(&mut self, geometry: &BandGeometry, c: [f64; 3], a: f64) {
        let BandGeometry {
            grid,
            periodic,
            samples,
        } = geometry;
        self.points.clear();
        let level = crate::simd::level();
        // In the order u, v, w either way.
        for group in lattice_groups(*samples) {
            let lattice = self.fill_lattice(grid, *samples, group, c, a);
            for &comp in *group {
                self.add(grid, *periodic, *samples, &lattice, comp, c, a, level);
                self.ends[slot(comp)] = self.points.len();
            }
        }
    }

    /// Computes the half-chords of the sphere of radius `a` (m) at `c` (m) on the lattice
    /// of the lines of the rows of `comps` ([`Lattice`]; their `m` of one parity).
    fn fill_lattice(
        &mut self,
        g: &Grid,
        samples: usize,
        comps: &[Component],
        c: [f64; 3],
        a: f64,
    ) -> Lattice {
        let n = samples as i64;
        let mut m0 = [i64::MAX; 2];
        let mut m1 = [i64::MIN; 2];
        for d in 1..3 {
            for &comp in comps {
                let (lo, hi) = row_range(g, comp, c, a, d);
                m0[d - 1] = m0[d - 1].min(Lattice::m(comp, d, n, lo, 0));
                m1[d - 1] = m1[d - 1].max(Lattice::m(comp, d, n, hi, n - 1));
            }
        }
        let len = [0, 1].map(|e| ((m1[e] - m0[e]).max(0) / 2 + 1) as usize);
        let lattice = Lattice { m0, len };
        // Line positions relative to the centre: m half line spacings, less the centre.
        let half = [1, 2].map(|d| 0.5 * g.spacing[d] / samples as f64);
        // Every line is written: grown once, up to the capacity reserved for the largest
        // sphere (no reallocation), never cleared.
        let lines = len[0] * len[1];
        if self.lattice.len() < lines {
            self.lattice.resize(lines, 0.0);
        }
        half_chords(
            &mut self.lattice[..lines],
            len[1],
            m0,
            half,
            [c[1], c[2]],
            a * a,
        );
        lattice
    }

    /// Appends the points of `comp` covered by the sphere of radius `a` (m) at `c` (m), whose
    /// chords `self.lattice` holds on the lines `lattice` places ([`Self::fill_lattice`]).
    ///
    /// A row of cells along x shares its `n x n` lines, so the covered length of a cell is
    /// a difference of one sum at its two faces (module docs): `G(x1) - G(x0)` with
    /// `G(x) = sum_l clamp(x, -c_l, c_l)`. `G` is known without the lines at a face next to
    /// a cell inside the sphere (every line covers it: `n^2 x`) and at a face next to a cell
    /// outside it or beyond the band (no line reaches past it: `-C` on the left, `C` on the
    /// right, `C = sum_l c_l`), so only the faces between two cut cells and `C` are summed.
    /// `level`: the instruction set of [`covered_to_at`].
    #[allow(clippy::too_many_arguments)] // the geometry of one sphere and one component
    fn add(
        &mut self,
        g: &Grid,
        periodic: [bool; 3],
        samples: usize,
        lattice: &Lattice,
        comp: Component,
        c: [f64; 3],
        a: f64,
        level: Level,
    ) {
        let h = g.spacing;
        let o = g.origin(comp);
        let ci = slot(comp) as u8;
        let walls = !periodic[1];
        let a2 = a * a;
        let lines = (samples * samples) as f64;
        let per_length = 1.0 / (lines * h[0]);
        let ranges = [0, 1, 2].map(|d| row_range(g, comp, c, a, d));
        let (lo, hi) = (ranges.map(|r| r.0), ranges.map(|r| r.1));
        let n = g.cells.map(|x| x as i64);
        let ns = samples as i64;
        let stride = lattice.len[1];
        let mut classes = std::mem::take(&mut self.classes);
        let (mut faces, mut sums) = (
            std::mem::take(&mut self.faces),
            std::mem::take(&mut self.sums),
        );
        for kk in lo[2]..=hi[2] {
            let k = wrap_index(kk, n[2]);
            let rz = o[2] + kk as f64 * h[2] - c[2];
            for jj in lo[1]..=hi[1] {
                let j = if walls {
                    // Beyond the walls, or the wall face of v (always 0): not forced.
                    if jj < 0 || jj >= n[1] || (ci == 1 && jj == 0) {
                        continue;
                    }
                    jj as usize
                } else {
                    wrap_index(jj, n[1])
                };
                let ry = o[1] + jj as f64 * h[1] - c[1];
                let yz = row_squares(ry, rz, h);
                if yz[1] >= a2 {
                    continue;
                }
                // Each cell's offset in x and whether it is inside, outside or cut.
                let row = (j + g.cells[1] * k) * g.cells[0];
                classes.clear();
                classes.extend((lo[0]..=hi[0]).map(|ii| {
                    let rx = o[0] + ii as f64 * h[0] - c[0];
                    (rx, class(rx, yz, a2, h[0]))
                }));
                let point = |ii: i64, rx: f64, alpha: f64| BandPoint {
                    component: ci,
                    index: wrap_index(ii, n[0]) + row,
                    alpha,
                    r: [rx, ry, rz],
                };
                // Face t is the left face of cell t (and the right one of cell t - 1), at
                // its cut cell's offset ± h/2 (the left cell's where both are cut).
                let face = |t: usize| {
                    let left = t.checked_sub(1).map(|s| classes[s]);
                    match left {
                        Some((rx, Class::Cut)) => rx + 0.5 * h[0],
                        _ => classes[t].0 - 0.5 * h[0],
                    }
                };
                // The sums of the row's lines: `C` first, then `|x|` of each face between
                // two cut cells, left to right, in one pass over the lines.
                faces.clear();
                faces.push(f64::INFINITY);
                for t in 1..classes.len() {
                    if classes[t - 1].1 == Class::Cut && classes[t].1 == Class::Cut {
                        faces.push(face(t).abs());
                    }
                }
                sums.clear();
                sums.resize(faces.len(), 0.0);
                // The row's lines: `n` runs of `n` lattice entries, `stride` apart.
                let first =
                    lattice.index(comp, 1, ns, jj, 0) * stride + lattice.index(comp, 2, ns, kk, 0);
                covered_to_at(
                    level,
                    &self.lattice,
                    first,
                    stride,
                    samples,
                    &faces,
                    &mut sums,
                );
                let total = sums[0];
                let mut next_sum = 1;
                // `G` at the left face of the cell being visited.
                let mut g_left = if classes[0].1 == Class::Cut {
                    -total
                } else {
                    0.0
                };
                for (t, (&(rx, class), ii)) in classes.iter().zip(lo[0]..).enumerate() {
                    // `G` at the right face, where a cut cell touches it.
                    let right = classes.get(t + 1).map_or(Class::Outside, |r| r.1);
                    let g_right = match (class, right) {
                        (Class::Cut, Class::Cut) => {
                            let (x, sum) = (face(t + 1), sums[next_sum]);
                            next_sum += 1;
                            if x < 0.0 { -sum } else { sum }
                        }
                        (Class::Inside, Class::Cut) | (Class::Cut, Class::Inside) => {
                            lines * face(t + 1)
                        }
                        (Class::Cut, Class::Outside) => total,
                        (Class::Outside, Class::Cut) => -total,
                        _ => 0.0,
                    };
                    match class {
                        Class::Inside => self.points.push(point(ii, rx, 1.0)),
                        Class::Cut => {
                            let alpha = ((g_right - g_left) * per_length).min(1.0);
                            if alpha > 0.0 {
                                // Capacity was reserved for the largest sphere.
                                self.points.push(point(ii, rx, alpha));
                            }
                        }
                        Class::Outside => {}
                    }
                    g_left = g_right;
                }
            }
        }
        (self.classes, self.faces, self.sums) = (classes, faces, sums);
    }
}

multiversion! {
    /// The half-chords `sqrt(a2 - y² - z²)` (m) of the lattice lines at `y = m0[0] + 2 ty`,
    /// `z = m0[1] + 2 tz` half spacings `half` (m) less the centre `cyz` (m), `z` fastest
    /// (`nz` per row), into `out`; 0 for a line that misses the sphere. Only the lines
    /// within `|z| < sqrt(a2 - y²)`, and one more each side (rounding), are computed:
    /// beyond them `a2 - y² - z²` is negative by far (a line spacing, 1e8 ulps). Compiled
    /// for the baseline, AVX2 and AVX-512 ([`crate::simd`]): the square roots of 8 lines at
    /// once where the CPU has them, the same values.
    fn half_chords(out: &mut [f64], nz: usize, m0: [i64; 2], half: [f64; 2], cyz: [f64; 2], a2: f64) {
        let at = |e: usize, t: usize| (m0[e] + 2 * t as i64) as f64 * half[e] - cyz[e];
        // The (fractional) lattice index of the line at z, m.
        let index = |z: f64| ((z + cyz[1]) / half[1] - m0[1] as f64) / 2.0;
        for (ty, row) in out.chunks_exact_mut(nz).enumerate() {
            let y = at(0, ty);
            let c2y = a2 - y * y;
            if c2y <= 0.0 {
                row.fill(0.0);
                continue;
            }
            let reach = c2y.sqrt();
            let clamp = |t: f64| (t.max(0.0) as usize).min(nz);
            let (lo, hi) = (clamp(index(-reach).floor() - 1.0), clamp(index(reach).ceil() + 2.0));
            row[..lo].fill(0.0);
            row[hi..].fill(0.0);
            // `at(1, tz)` with the whole number m in i32 (exact, and converted 8 at a time).
            let m_lo = (m0[1] + 2 * lo as i64) as i32;
            for (t, x) in row[lo..hi].iter_mut().enumerate() {
                let z = (m_lo + 2 * t as i32) as f64 * half[1] - cyz[1];
                let c2 = c2y - z * z;
                *x = if c2 <= 0.0 { 0.0 } else { c2.sqrt() };
            }
        }
    }
}

/// `i mod n` in `0..n`: one addition or subtraction for the indices of a band, which lie
/// within one period of the box (the band is narrower than the box, [`SolidFraction::new`]).
#[inline]
fn wrap_index(i: i64, n: i64) -> usize {
    let w = if i < 0 {
        i + n
    } else if i >= n {
        i - n
    } else {
        i
    };
    if (0..n).contains(&w) {
        w as usize
    } else {
        i.rem_euclid(n) as usize
    }
}

/// The squared distances (m²) in y and z from the centre to the farthest and to the
/// nearest points of the boxes of the row of cells at offsets `ry`, `rz` (m) from it:
/// `[far, near]`, computed once per row for [`class`]. With `near >= a²` every box of the
/// row lies outside ([`class`] adds a square >= 0 to it, and rounding is monotonic), so
/// the row is skipped with the same result.
#[inline(always)]
fn row_squares(ry: f64, rz: f64, h: [f64; 3]) -> [f64; 2] {
    let far = |x: f64, h: f64| x.abs() + 0.5 * h;
    let near = |x: f64, h: f64| (x.abs() - 0.5 * h).max(0.0);
    let (fy, fz) = (far(ry, h[1]), far(rz, h[2]));
    let (ny, nz) = (near(ry, h[1]), near(rz, h[2]));
    [fy * fy + fz * fz, ny * ny + nz * nz]
}

/// Where a control volume lies against a sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    /// Its farthest corner within the sphere: fraction 1.
    Inside,
    /// Its nearest point beyond the sphere: fraction 0.
    Outside,
    /// Crossed by the surface.
    Cut,
}

/// Where the box at x-offset `rx` (m) of a row whose [`row_squares`] are `yz` (m²), of
/// length `hx` (m) in x, lies against the sphere of squared radius `a2` (m²) centred at the
/// origin.
#[inline(always)]
fn class(rx: f64, yz: [f64; 2], a2: f64, hx: f64) -> Class {
    let x = rx.abs();
    let far = x + 0.5 * hx;
    let near = (x - 0.5 * hx).max(0.0);
    if yz[0] + far * far <= a2 {
        Class::Inside
    } else if yz[1] + near * near >= a2 {
        Class::Outside
    } else {
        Class::Cut
    }
}

/// 1 if the box `r + [-h/2, h/2]^3` (m) lies inside the sphere of squared radius `a2` (m²)
/// centred at the origin, 0 if outside, None if the surface crosses it ([`class`]).
fn inside_or_outside(r: [f64; 3], a2: f64, h: [f64; 3]) -> Option<f64> {
    match class(r[0], row_squares(r[1], r[2], h), a2, h[0]) {
        Class::Inside => Some(1.0),
        Class::Outside => Some(0.0),
        Class::Cut => None,
    }
}

/// The half-chords `sqrt(a² - y² - z²)` of the `n x n` x-lines through the box of a cell
/// row at offsets `ry`, `rz` (m) from the centre; -1 for a line that misses the sphere (the
/// direct form of [`Band::fill_lattice`], for [`cell_fraction`]).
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

/// Independent partial sums of [`covered_to`]: the additions are LANES chains, not one, so
/// that they overlap in the pipeline.
const LANES: usize = 16;

/// Most face sums taken in one pass over a row's lines: with the AVX-512 kernel (two
/// registers per sum, of 32) ...
const FACES: usize = 8;
/// ... and with the others (the AVX2 kernel's four registers per sum, of 16).
const AVX2_FACES: usize = 3;

/// `sums[j] = sum_l min(ts[j], c_l)` (m) over the `n x n` half-chords `c_l` (m, >= 0) of
/// a row's lines, `lattice[first + y stride + z]` for `y, z < n`: the lengths of the lines
/// covered between the centre's plane and `x = ts[j]` (`>= 0`, m; all of it for infinity).
/// Line `l = y n + z` is added into lane `l mod LANES`, in increasing `l`, and the lanes
/// pairwise at the end; with AVX-512 (`n` a multiple of 8) or AVX2 (`n` = 4, 8 or a
/// multiple of 16) where the CPU has them ([`crate::simd::level`]), the same additions in
/// the same order, so the same sums bit for bit
/// (`tests::every_level_gives_the_same_fractions`). Up to [`FACES`] sums per pass over the
/// lines with the AVX-512 kernel, [`AVX2_FACES`] with the others.
fn covered_to_at(
    level: Level,
    lattice: &[f64],
    first: usize,
    stride: usize,
    n: usize,
    ts: &[f64],
    sums: &mut [f64],
) {
    // The wide code indexes without checks.
    assert!(
        first + (n - 1) * stride + n <= lattice.len() && ts.len() == sums.len(),
        "the row's lines lie in the lattice"
    );
    let most = if level == Level::Avx512 && n.is_multiple_of(8) {
        FACES
    } else {
        AVX2_FACES
    };
    for (t, out) in ts.chunks(most).zip(sums.chunks_mut(most)) {
        match t.len() {
            1 => pass::<1>(level, lattice, first, stride, n, t, out),
            2 => pass::<2>(level, lattice, first, stride, n, t, out),
            3 => pass::<3>(level, lattice, first, stride, n, t, out),
            4 => pass::<4>(level, lattice, first, stride, n, t, out),
            5 => pass::<5>(level, lattice, first, stride, n, t, out),
            6 => pass::<6>(level, lattice, first, stride, n, t, out),
            7 => pass::<7>(level, lattice, first, stride, n, t, out),
            _ => pass::<8>(level, lattice, first, stride, n, t, out),
        }
    }
}

/// One pass of [`covered_to_at`] for `M` sums (`ts.len() == M`), in bounds (checked there).
#[inline(always)]
fn pass<const M: usize>(
    level: Level,
    lattice: &[f64],
    first: usize,
    stride: usize,
    n: usize,
    ts: &[f64],
    out: &mut [f64],
) {
    let ts: [f64; M] = std::array::from_fn(|j| ts[j]);
    let sums = match level {
        // SAFETY: `level()` is at most the widest level the CPU has (checked at run time);
        // the lines read lie in `lattice` (the caller's assertion).
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 if n.is_multiple_of(8) => unsafe {
            wide::covered_to_avx512(lattice, first, stride, n, ts)
        },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 | Level::Avx2 if n == 4 || n == 8 || n.is_multiple_of(16) => unsafe {
            wide::covered_to_avx2(lattice, first, stride, n, ts)
        },
        _ => covered_to(lattice, first, stride, n, ts),
    };
    out.copy_from_slice(&sums);
}

/// The scalar form of [`covered_to_at`].
fn covered_to<const M: usize>(
    lattice: &[f64],
    first: usize,
    stride: usize,
    n: usize,
    ts: [f64; M],
) -> [f64; M] {
    let mut lanes = [[0.0f64; LANES]; M];
    let mut l = 0;
    for y in 0..n {
        let from = first + y * stride;
        for &c in &lattice[from..from + n] {
            for (lanes, &t) in lanes.iter_mut().zip(&ts) {
                lanes[l] += if t < c { t } else { c };
            }
            l = (l + 1) % LANES;
        }
    }
    lanes.map(sum_lanes)
}

/// The lanes added pairwise: lane `l` takes lane `l + 8`, then `l + 4`, `l + 2`, `l + 1`.
fn sum_lanes(mut lanes: [f64; LANES]) -> f64 {
    let mut width = LANES;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            lanes[l] += lanes[l + width];
        }
    }
    lanes[0]
}

/// [`covered_to`] in AVX-512 (8 lines per instruction, the 16 lanes in two registers per
/// sum) and AVX2 (4 per instruction, four registers per sum). `MINPD a, b` is
/// `a < b ? a : b`, the select of the scalar code, operand for operand; the lanes are added
/// pairwise in its order.
#[cfg(target_arch = "x86_64")]
mod wide {
    use std::arch::x86_64::*;

    /// The 16 lanes of [`super::covered_to`] for `n` a multiple of 8: vector `q` of run
    /// `y` holds lines `y n + 8 q ..`, lanes `0..8` or `8..16` by the parity of `y n / 8 + q`.
    ///
    /// # Safety
    /// The CPU has AVX-512F; `first + (n - 1) stride + n <= lattice.len()`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn covered_to_avx512<const M: usize>(
        lattice: &[f64],
        first: usize,
        stride: usize,
        n: usize,
        ts: [f64; M],
    ) -> [f64; M] {
        let tv = ts.map(|t| _mm512_set1_pd(t));
        // `lo` takes the next vector, then the two swap: with an even number of vectors
        // (n² / 8) they end as lanes 0..8 and 8..16.
        let (mut lo, mut hi) = ([_mm512_setzero_pd(); M], [_mm512_setzero_pd(); M]);
        let base = lattice.as_ptr();
        for y in 0..n {
            for q in 0..n / 8 {
                // SAFETY: within the lines of the row (the caller's bound).
                let c = unsafe { _mm512_loadu_pd(base.add(first + y * stride + 8 * q)) };
                let sum: [__m512d; M] =
                    std::array::from_fn(|j| _mm512_add_pd(lo[j], _mm512_min_pd(tv[j], c)));
                (lo, hi) = (hi, sum);
            }
        }
        // Lanes l += l + 8, then the rest as `sum4`.
        std::array::from_fn(|j| {
            let s8 = _mm512_add_pd(lo[j], hi[j]);
            sum4(_mm256_add_pd(
                _mm512_castpd512_pd256(s8),
                _mm512_extractf64x4_pd::<1>(s8),
            ))
        })
    }

    /// Four lanes added as the scalar code does: lanes 0, 1 take 2, 3, then lane 0 takes 1.
    #[target_feature(enable = "avx")]
    fn sum4(s4: __m256d) -> f64 {
        let s2 = _mm_add_pd(_mm256_castpd256_pd128(s4), _mm256_extractf128_pd::<1>(s4));
        _mm_cvtsd_f64(_mm_add_sd(s2, _mm_unpackhi_pd(s2, s2)))
    }

    /// As [`covered_to_avx512`], four lines per instruction, for `n` = 4, 8 or a multiple of
    /// 16: vector `q` of run `y` goes into lanes `4 r ..`, `r = (y n / 4 + q) mod 4`.
    ///
    /// # Safety
    /// The CPU has AVX2; `n` is 4, 8 or a multiple of 16; `first + (n - 1) stride + n <=
    /// lattice.len()`.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn covered_to_avx2<const M: usize>(
        lattice: &[f64],
        first: usize,
        stride: usize,
        n: usize,
        ts: [f64; M],
    ) -> [f64; M] {
        let tv = ts.map(|t| _mm256_set1_pd(t));
        let mut acc = [[_mm256_setzero_pd(); M]; 4];
        let base = lattice.as_ptr();
        let add = |acc: &mut [__m256d; M], at: usize| {
            // SAFETY: within the lines of the row (the caller's bound).
            let c = unsafe { _mm256_loadu_pd(base.add(at)) };
            for (a, t) in acc.iter_mut().zip(&tv) {
                *a = _mm256_add_pd(*a, _mm256_min_pd(*t, c));
            }
        };
        let [a0, a1, a2, a3] = &mut acc;
        match n {
            // Four runs of one vector.
            4 => {
                add(a0, first);
                add(a1, first + stride);
                add(a2, first + 2 * stride);
                add(a3, first + 3 * stride);
            }
            // Two runs of two vectors.
            8 => {
                for y in (0..8).step_by(2) {
                    let from = first + y * stride;
                    add(a0, from);
                    add(a1, from + 4);
                    add(a2, from + stride);
                    add(a3, from + stride + 4);
                }
            }
            // Runs of whole groups of four vectors (`n` a multiple of 16).
            _ => {
                for y in 0..n {
                    let from = first + y * stride;
                    for q in (0..n / 4).step_by(4) {
                        add(a0, from + 4 * q);
                        add(a1, from + 4 * q + 4);
                        add(a2, from + 4 * q + 8);
                        add(a3, from + 4 * q + 12);
                    }
                }
            }
        }
        // Lanes 0-3 and 4-7 take 8-11 and 12-15, then 0-3 takes 4-7, then as `sum4`.
        std::array::from_fn(|j| {
            sum4(_mm256_add_pd(
                _mm256_add_pd(acc[0][j], acc[2][j]),
                _mm256_add_pd(acc[1][j], acc[3][j]),
            ))
        })
    }
}

/// The fraction of the box at x-offset `rx` (m) inside the sphere, from the chords of its
/// lines (-1 for a miss): the mean covered length over h_x (`per_length = 1 / (n^2 h_x)`,
/// 1/m), summed cell by cell: the reference's direct form of [`Band::add`]'s face sums.
fn fraction_from_chords(chords: &[f64], rx: f64, h: [f64; 3], per_length: f64) -> f64 {
    let (x0, x1) = (rx - 0.5 * h[0], rx + 0.5 * h[0]);
    // A missed line (c = -1 m, far beyond any cell) and a line that does not reach this
    // cell both give a negative length, clamped to 0.
    let sum: f64 = chords
        .iter()
        .map(|&c| (x1.min(c) - x0.max(-c)).max(0.0))
        .sum();
    (sum * per_length).min(1.0)
}

/// Fraction of the box `r + [-h/2, h/2]^3` (m) inside the sphere of radius `a` (m) centred
/// at the origin: `n x n` lines in y, z, exact chord in x (module docs). One cell at a time:
/// the reference for the bands of [`SolidFraction`].
pub fn cell_fraction(r: [f64; 3], a: f64, h: [f64; 3], n: usize) -> f64 {
    if let Some(alpha) = inside_or_outside(r, a * a, h) {
        return alpha;
    }
    let mut chords = vec![0.0; n * n];
    line_chords(r[1], r[2], a, h, n, &mut chords);
    fraction_from_chords(&chords, r[0], h, 1.0 / ((n * n) as f64 * h[0]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::each_level;

    /// More lattice lines than the i32 numbering of [`half_chords`] holds are refused.
    #[test]
    fn a_lattice_beyond_i32_is_refused() {
        let grid = Grid::new([3e-6; 3], [24, 24, 24]);
        assert!(SolidFraction::new(&grid, false, 1, 0.27e-6, 8).is_ok());
        let e = SolidFraction::new(&grid, false, 1, 0.27e-6, 1 << 26).unwrap_err();
        assert!(e.to_string().contains("lattice lines"), "{e}");
    }

    /// Each band holds exactly the points the one-cell reference [`cell_fraction`] finds
    /// covered, over every staggered point of the grid (nearest periodic image in x and z;
    /// the walls in y: none beyond them, none on the wall face of `v`), with its fraction
    /// to rounding: the face sums of [`Band::add`] leave out no cut cell and invent none.
    /// Spheres on the seam, at a wall, between the lattice lines and centred on a face, with
    /// even and odd line counts.
    #[test]
    fn bands_hold_exactly_the_covered_points_of_the_reference() {
        let grid = Grid::new([3e-6; 3], [24, 24, 24]);
        let h = grid.spacing;
        let spheres = [
            ([0.01e-6, 1.5e-6, 2.99e-6], 0.27e-6),
            ([1.37e-6, 0.2e-6, 1.11e-6], 0.27e-6),
            ([2.2e-6, 2.1e-6, 0.4e-6], 0.6e-6),
            ([1.5e-6, 1.5e-6, 1.5e-6], 0.3e-6),
            ([1.0e-6, 1.0e-6, 1.0e-6], 0.05e-6),
        ];
        for samples in [8, 5] {
            let mut fraction = SolidFraction::new(&grid, false, spheres.len(), 0.6e-6, samples)
                .expect("valid storage");
            fraction.update(spheres.into_iter()).expect("valid spheres");
            for (p, &(c, a)) in spheres.iter().enumerate() {
                for (ci, comp) in [Component::U, Component::V, Component::W]
                    .into_iter()
                    .enumerate()
                {
                    let o = grid.origin(comp);
                    let mut want = std::collections::BTreeMap::new();
                    for k in 0..24 {
                        for j in 0..24 {
                            if ci == 1 && j == 0 {
                                continue;
                            }
                            for i in 0..24 {
                                let x = [i, j, k].map(|q| q as f64);
                                let mut r = [0, 1, 2].map(|d| o[d] + x[d] * h[d] - c[d]);
                                for d in [0, 2] {
                                    r[d] -= 3e-6 * (r[d] / 3e-6).round();
                                }
                                let alpha = cell_fraction(r, a, h, samples);
                                if alpha > 1e-12 {
                                    want.insert(grid.index(i, j, k), alpha);
                                }
                            }
                        }
                    }
                    let got = fraction.component_points(p, ci);
                    for q in got {
                        let w = want.remove(&q.index).unwrap_or(0.0);
                        assert!(
                            (q.alpha - w).abs() <= 1e-12,
                            "n {samples}, sphere {p}, component {ci}, point {}: {} against {w}",
                            q.index,
                            q.alpha
                        );
                    }
                    assert!(
                        want.is_empty(),
                        "n {samples}, sphere {p}, component {ci}: covered points missing from the band: {want:?}"
                    );
                }
            }
        }
    }

    /// The bands of spheres at awkward places (across the periodic seam in x and z, at a
    /// wall, tiny and large against a cell, with 8, 4, 16, 24 and 32 lines per direction,
    /// which take one or both wide kernels (24: AVX-512 only; 32: more than one vector per
    /// run in each), and 3 and 12, which take neither) are the same, bit for bit, with each
    /// instruction set the CPU has, and each point's fraction is the one-cell reference's
    /// [`cell_fraction`] to rounding.
    #[test]
    fn every_level_gives_the_same_fractions() {
        let grid = Grid::new([3e-6; 3], [24, 24, 24]);
        let spheres = [
            ([0.01e-6, 1.5e-6, 2.99e-6], 0.27e-6),
            ([1.37e-6, 0.2e-6, 1.11e-6], 0.27e-6),
            ([2.2e-6, 2.1e-6, 0.4e-6], 0.6e-6),
            ([1.0e-6, 1.0e-6, 1.0e-6], 0.05e-6),
        ];
        for samples in [8, 4, 3, 16, 12, 24, 32] {
            let mut fraction = SolidFraction::new(&grid, false, spheres.len(), 0.6e-6, samples)
                .expect("valid storage");
            let points = each_level(
                || {
                    fraction.update(spheres.into_iter()).expect("valid spheres");
                    (0..spheres.len())
                        .map(|p| fraction.points(p).to_vec())
                        .collect::<Vec<_>>()
                },
                &format!("{samples} lines per direction"),
            );
            for (p, &(_, a)) in spheres.iter().enumerate() {
                assert!(points[p].len() > 3, "sphere {p} has a band");
                for q in &points[p] {
                    // The lattice places its lines by whole half-spacings from the centre,
                    // the reference from the cell's corner: a few ulps apart.
                    let want = cell_fraction(q.r, a, grid.spacing, samples);
                    assert!(
                        (q.alpha - want).abs() <= 1e-12,
                        "sphere {p} at {:?}: {} against {want}",
                        q.r,
                        q.alpha
                    );
                }
            }
        }
    }
}
