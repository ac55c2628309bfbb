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
//! lines: on `configs/fig6_dispersed_3um.toml` 3.4 sums of `n^2` lines per row instead of 3.7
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
//!
//! Files: this one holds the API ([`SolidFraction`], [`BandPoint`]); `band.rs` the band of
//! one sphere (lattice, rows, classes); `face_sums.rs` the face sums with their AVX2 and
//! AVX-512 kernels; `reference.rs` the cell-by-cell reference ([`cell_fraction`]).

use rayon::prelude::*;

use crate::error::FluidError;
use crate::grid::{Component, Grid};
use crate::simd::{Level, multiversion};

mod band;
mod face_sums;
mod reference;

use band::*;
use face_sums::*;
pub use reference::cell_fraction;

/// One staggered velocity point covered (partly) by one sphere (its component is where it
/// lies in the band: [`SolidFraction::component_points`]). 40 bytes: the forcing streams
/// every band point several times a step, so nothing else is kept here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPoint {
    /// Flat index of the point in the component's field ([`Grid::index`]).
    pub index: usize,
    /// Solid volume fraction of the point's control volume, in (0, 1].
    pub alpha: f64,
    /// Vector from the sphere's centre to the point (nearest periodic image), m.
    pub r: [f64; 3],
}

const _: () = assert!(std::mem::size_of::<BandPoint>() == 40);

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
    /// Per sphere: the centre (m) and radius (m) its band was computed for (NaN before the
    /// first), kept only with a refresh distance ([`Self::set_refresh_distance`]).
    computed: Vec<([f64; 3], f64)>,
    /// The displacement (m) from which a sphere's band is computed again; 0: every band at
    /// every [`Self::compute`].
    refresh: f64,
    /// Per sphere: whether its band was computed in the last [`Self::compute`] (with a
    /// refresh distance).
    changed: Vec<bool>,
    /// Per sphere: whether [`Self::compute_kept`] computes its band itself (scratch).
    todo: Vec<bool>,
    /// With a refresh distance: how many bands hold each point (per component, per grid
    /// point; [`Self::coverage`]), and which points each band was counted with (the
    /// component in the top two bits of the index).
    cover: Option<Coverage>,
}

/// Bands computed on one thread between two calls of the `between` hook of
/// [`SolidFraction::compute_kept`].
pub(crate) const POLL_EVERY: usize = 8;

/// The number of bands holding each point, kept as the bands change.
#[derive(Debug, Clone)]
struct Coverage {
    count: [Vec<u16>; 3],
    /// Per component and point: the XOR of the spheres whose bands hold it, so that where
    /// one band alone holds a point it names that band's sphere.
    owners: [Vec<u32>; 3],
    counted: Vec<Vec<u32>>,
    /// Per sphere: the positions in its band, per component and ascending, of the points
    /// other bands hold too ([`SolidFraction::shared_points`]); `shared_ends` where each
    /// component's end.
    shared: Vec<Vec<u32>>,
    shared_ends: Vec<[usize; 3]>,
    /// Per sphere: the slots ([`Self::slot`]) of its shared points, in the order of `shared`.
    shared_slots: Vec<Vec<u32>>,
    /// Per component and point that two bands or more hold: its slot, a place in a compact
    /// numbering of those points (stale elsewhere), given when the point's count reaches 2
    /// and returned when it falls to 1. The summed forcing keeps its per-point sums there,
    /// in an array as long as the shared points rather than the grid.
    slot: [Vec<u32>; 3],
    /// Per component: the slots returned, given out again first.
    free: [Vec<u32>; 3],
    /// Per component: the slots given out so far (the largest plus one).
    slots: [u32; 3],
    /// Per sphere: whether a count of its points went from one to two or back since its
    /// shared points were last found.
    stale: Vec<bool>,
    /// Per component and point: scratch marks of a recount (`mark`: in the band as it is
    /// now; `mark + 1`: in it before too), so that only the points a band gained or lost
    /// change the counts.
    seen: [Vec<u32>; 3],
    /// The mark of the last recount (even; 0 before the first).
    mark: u32,
}

/// The bits of a counted point's index that hold its component.
const COMPONENT_SHIFT: u32 = 30;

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

impl Coverage {
    /// Where `component`'s entries of band `p`'s shared list (and of its slots) lie.
    #[inline]
    fn shared_range(&self, p: usize, component: usize) -> std::ops::Range<usize> {
        let ends = self.shared_ends[p];
        let start = if component == 0 {
            0
        } else {
            ends[component - 1]
        };
        start..ends[component]
    }

    /// Takes band `p`'s counted points out of the counts and counts its present ones.
    /// A point held by two bands and then by one (or by one and then two) changes the
    /// shared points of the band that holds it alone: that band's sphere is marked stale,
    /// as is `p`.
    fn recount(&mut self, p: usize, band: &Band) {
        let mask = (1u32 << COMPONENT_SHIFT) - 1;
        let me = p as u32;
        // A band computed again after a small move mostly holds the same points in the same
        // order (only its weights changed): then no count, owner or shared list changes.
        let entries = band
            .by_component()
            .into_iter()
            .enumerate()
            .flat_map(|(c, points)| {
                points
                    .iter()
                    .map(move |q| ((c as u32) << COMPONENT_SHIFT) | q.index as u32)
            });
        if self.counted[p].len() == band.points.len() && self.counted[p].iter().copied().eq(entries)
        {
            return;
        }
        // Only the points the band lost or gained change a count or an owner: the same
        // counts and owners as taking every old point out and counting every new one, and
        // the same bands made stale but those sharing a point the band kept (whose shared
        // points do not change).
        self.mark = match self.mark.checked_add(2) {
            Some(m) => m,
            None => {
                // Every mark stale, once in 2^31 recounts.
                self.seen.iter_mut().for_each(|s| s.fill(0));
                2
            }
        };
        let (now, kept) = (self.mark, self.mark + 1);
        for (c, points) in band.by_component().into_iter().enumerate() {
            for q in points {
                self.seen[c][q.index] = now;
            }
        }
        for &e in &self.counted[p] {
            let (c, i) = ((e >> COMPONENT_SHIFT) as usize, (e & mask) as usize);
            if self.seen[c][i] == now {
                self.seen[c][i] = kept;
                continue;
            }
            let n = &mut self.count[c][i];
            *n -= 1;
            self.owners[c][i] ^= me;
            if *n == 1 {
                self.stale[self.owners[c][i] as usize] = true;
                self.free[c].push(self.slot[c][i]);
            }
        }
        let counted = &mut self.counted[p];
        counted.clear();
        for (c, points) in band.by_component().into_iter().enumerate() {
            for q in points {
                counted.push(((c as u32) << COMPONENT_SHIFT) | q.index as u32);
                if self.seen[c][q.index] == kept {
                    continue;
                }
                let n = &mut self.count[c][q.index];
                if *n == 1 {
                    self.stale[self.owners[c][q.index] as usize] = true;
                    self.slot[c][q.index] = self.free[c].pop().unwrap_or_else(|| {
                        self.slots[c] += 1;
                        self.slots[c] - 1
                    });
                }
                *n += 1;
                self.owners[c][q.index] ^= me;
            }
        }
        self.stale[p] = true;
    }

    /// Finds the shared points of every stale band again (in parallel over the spheres).
    fn find_shared(&mut self, bands: &[Band]) {
        let (count, slot) = (&self.count, &self.slot);
        self.shared
            .par_iter_mut()
            .zip(&mut self.shared_slots)
            .zip(&mut self.shared_ends)
            .zip(&mut self.stale)
            .zip(bands)
            .for_each(|((((list, slots), ends), stale), band)| {
                if !*stale {
                    return;
                }
                *stale = false;
                list.clear();
                slots.clear();
                for (c, points) in band.by_component().into_iter().enumerate() {
                    for (k, q) in points.iter().enumerate() {
                        if count[c][q.index] > 1 {
                            list.push(k as u32);
                            slots.push(slot[c][q.index]);
                        }
                    }
                    ends[c] = list.len();
                }
            });
    }
}

/// `a - b` (m) with the nearest periodic image in the `periodic` directions of `g`'s box.
fn displacement(a: [f64; 3], b: [f64; 3], g: &Grid, periodic: [bool; 3]) -> [f64; 3] {
    let mut d = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    for k in 0..3 {
        if periodic[k] {
            d[k] -= g.size[k] * (d[k] / g.size[k]).round();
        }
    }
    d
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

impl Band {
    /// The points of `u`, `v` and `w`.
    fn by_component(&self) -> [&[BandPoint]; 3] {
        let [u, v, w] = self.ends;
        [&self.points[..u], &self.points[u..v], &self.points[v..w]]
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
            computed: vec![([f64::NAN; 3], f64::NAN); count],
            refresh: 0.0,
            changed: vec![false; count],
            todo: vec![false; count],
            cover: None,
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

    /// The most band points one sphere can have of one velocity component (its box's
    /// points, for the largest radius the storage was sized for).
    pub fn max_component_points(&self) -> usize {
        self.per_sphere / 3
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
    /// over the spheres; with a refresh distance ([`Self::set_refresh_distance`]) only the
    /// bands of the spheres that have moved that far since theirs was computed (or changed
    /// radius), the others kept as they are ([`Self::computed_for`]).
    pub fn compute(&mut self) {
        let geometry = self.geometry();
        if self.refresh == 0.0 {
            self.bands
                .par_iter_mut()
                .zip(&self.spheres)
                .for_each(|(band, &(centre, radius))| band.compute(&geometry, centre, radius));
            return;
        }
        self.compute_kept(|_, _| false, &mut || {});
    }

    /// Whether a band computed for `done` (centre, radius; NaN before the first) is kept for
    /// a sphere now at `sphere`: it has moved less than `refresh` (m) and kept its radius.
    pub(crate) fn keeps(
        grid: &Grid,
        periodic: [bool; 3],
        refresh: f64,
        sphere: ([f64; 3], f64),
        done: ([f64; 3], f64),
    ) -> bool {
        let d = displacement(sphere.0, done.0, grid, periodic);
        let moved = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        // A NaN (no band yet) compares false: computed.
        sphere.1 == done.1 && moved < refresh
    }

    /// [`Self::compute`] with a refresh distance: the bands of the spheres that moved that
    /// far are computed again, except those `take(p, band)` swaps in, computed elsewhere for
    /// sphere p's present centre and radius (it returns whether it did); `between` is called
    /// after every few bands computed here on one thread. The bits of [`Self::compute`]: a
    /// band is a function of its sphere alone.
    pub(crate) fn compute_kept(
        &mut self,
        mut take: impl FnMut(usize, &mut Band) -> bool,
        between: &mut dyn FnMut(),
    ) {
        let geometry = self.geometry();
        let (grid, periodic, refresh) = (&self.grid, self.periodic, self.refresh);
        let mut here = 0;
        for (p, ((band, &sphere), done)) in self
            .bands
            .iter_mut()
            .zip(&self.spheres)
            .zip(&mut self.computed)
            .enumerate()
        {
            let changed = !Self::keeps(grid, periodic, refresh, sphere, *done);
            self.changed[p] = changed;
            self.todo[p] = changed && !take(p, band);
            if changed {
                *done = sphere;
            }
            here += usize::from(self.todo[p]);
        }
        let (spheres, todo) = (&self.spheres, &self.todo);
        let compute = |(p, band): (usize, &mut Band)| {
            let (centre, radius) = spheres[p];
            band.compute(&geometry, centre, radius);
        };
        if rayon::current_num_threads() > 1 || here <= POLL_EVERY {
            self.bands
                .par_iter_mut()
                .enumerate()
                .filter(|(p, _)| todo[*p])
                .for_each(compute);
            between();
        } else {
            let mut done = 0;
            for (p, band) in self.bands.iter_mut().enumerate() {
                if todo[p] {
                    compute((p, band));
                    done += 1;
                    if done % POLL_EVERY == 0 {
                        between();
                    }
                }
            }
        }
        if let Some(cover) = &mut self.cover {
            for p in 0..self.bands.len() {
                if self.changed[p] {
                    cover.recount(p, &self.bands[p]);
                }
            }
            cover.find_shared(&self.bands);
        }
    }

    /// How many bands the last [`Self::compute`] computed (with kept bands those of the
    /// spheres that moved past the refresh distance; without, all).
    pub fn bands_computed(&self) -> usize {
        if self.refresh == 0.0 {
            self.bands.len()
        } else {
            self.changed.iter().filter(|&&c| c).count()
        }
    }

    /// The centre (m) and radius (m) each band was computed for (NaN before the first).
    pub(crate) fn computed(&self) -> &[([f64; 3], f64)] {
        &self.computed
    }

    /// How many bands hold each point of `component` (0, 1, 2), indexed as the
    /// component's field ([`Grid::index`]): kept with a refresh distance
    /// ([`Self::set_refresh_distance`]) for a grid of under 2^30 points and 65 535 spheres,
    /// else `None`. The immersed boundary forces a point in one band alone without gathering
    /// it over the spheres.
    #[inline]
    pub fn coverage(&self, component: usize) -> Option<&[u16]> {
        self.cover.as_ref().map(|c| &c.count[component][..])
    }

    /// The points of sphere `p`'s band of `component` that other bands hold too (coverage
    /// above 1), as positions in [`Self::component_points`], ascending: kept with the
    /// coverage ([`Self::coverage`]), else `None`. The summed forcing gathers these alone
    /// over the spheres.
    #[inline]
    pub fn shared_points(&self, p: usize, component: usize) -> Option<&[u32]> {
        self.cover
            .as_ref()
            .map(|c| &c.shared[p][c.shared_range(p, component)])
    }

    /// The slots of [`Self::shared_points`], one per shared point in its order: a numbering
    /// of the points of `component` that two bands or more hold, each point's the same in
    /// every band that holds it and below [`Self::slot_count`], kept while the point stays
    /// shared. `None` without the coverage.
    #[inline]
    pub fn shared_slots(&self, p: usize, component: usize) -> Option<&[u32]> {
        self.cover
            .as_ref()
            .map(|c| &c.shared_slots[p][c.shared_range(p, component)])
    }

    /// How many slots of `component` have been given out ([`Self::shared_slots`] are below
    /// it): at most the points two bands have held at once. 0 without the coverage.
    pub fn slot_count(&self, component: usize) -> usize {
        self.cover
            .as_ref()
            .map_or(0, |c| c.slots[component] as usize)
    }

    /// Keeps each sphere's band until the sphere has moved `metres` (m, >= 0) from where
    /// it was computed: the band is then that of the sphere where it was, its points' `r`
    /// from that centre. 0 (the default): every band computed at every [`Self::compute`].
    pub fn set_refresh_distance(&mut self, metres: f64) {
        self.refresh = if metres.is_finite() && metres > 0.0 {
            metres
        } else {
            0.0
        };
        let (n, count) = (self.grid.len(), self.bands.len());
        self.cover = (self.refresh > 0.0 && n < 1 << COMPONENT_SHIFT && count < u16::MAX as usize)
            .then(|| Coverage {
                count: std::array::from_fn(|_| vec![0; n]),
                owners: std::array::from_fn(|_| vec![0; n]),
                counted: (0..count)
                    .map(|_| Vec::with_capacity(self.per_sphere))
                    .collect(),
                shared: (0..count)
                    .map(|_| Vec::with_capacity(self.per_sphere))
                    .collect(),
                shared_ends: vec![[0; 3]; count],
                shared_slots: (0..count)
                    .map(|_| Vec::with_capacity(self.per_sphere))
                    .collect(),
                slot: std::array::from_fn(|_| vec![u32::MAX; n]),
                free: std::array::from_fn(|_| Vec::with_capacity(n)),
                slots: [0; 3],
                stale: vec![false; count],
                seen: std::array::from_fn(|_| vec![0; n]),
                mark: 0,
            });
        // Bands computed before count from the next computation of each.
        self.computed.fill(([f64::NAN; 3], f64::NAN));
    }

    /// The distance from which a band is computed again, m (0: every time).
    pub fn refresh_distance(&self) -> f64 {
        self.refresh
    }

    /// The centre (m) and radius (m) each band was computed for, `[x, y, z, a]` (NaN before
    /// the first): what a checkpoint keeps so that a resumed run keeps the same bands.
    pub fn computed_for(&self) -> Vec<[f64; 4]> {
        self.computed
            .iter()
            .map(|&(c, a)| [c[0], c[1], c[2], a])
            .collect()
    }

    /// Computes each band for the centre and radius of [`Self::computed_for`] (a NaN
    /// radius: left to the next [`Self::compute`]), as in the run that wrote them.
    ///
    /// Errors: another number of spheres than the storage's, or a radius above its largest.
    pub fn restore_computed_for(&mut self, spheres: &[[f64; 4]]) -> Result<(), FluidError> {
        if spheres.len() != self.bands.len() {
            return Err(FluidError::InvalidParams(format!(
                "IBM: {} band centres given, storage sized for {}",
                spheres.len(),
                self.bands.len()
            )));
        }
        let geometry = self.geometry();
        for (p, s) in spheres.iter().enumerate() {
            let (centre, radius) = ([s[0], s[1], s[2]], s[3]);
            if radius.is_nan() {
                self.computed[p] = ([f64::NAN; 3], f64::NAN);
                continue;
            }
            let fits = radius > 0.0 && radius <= self.max_radius * (1.0 + 1e-12);
            if !(fits && centre.iter().all(|x| x.is_finite())) {
                return Err(FluidError::InvalidParams(format!(
                    "IBM: band {p} was computed for centre {centre:?} m, radius {radius:e} m, \
                     which this storage cannot hold"
                )));
            }
            self.bands[p].compute(&geometry, centre, radius);
            self.computed[p] = (centre, radius);
            if let Some(cover) = &mut self.cover {
                cover.recount(p, &self.bands[p]);
            }
        }
        if let Some(cover) = &mut self.cover {
            cover.find_shared(&self.bands);
        }
        Ok(())
    }

    /// The band points of sphere `p`: those of `u`, then `v`, then `w`.
    pub fn points(&self, p: usize) -> &[BandPoint] {
        &self.bands[p].points
    }

    /// The band points of sphere `p` of one velocity component (0: `u`, 1: `v`, 2: `w`).
    pub fn component_points(&self, p: usize, component: usize) -> &[BandPoint] {
        self.bands[p].by_component()[component]
    }

    /// `sum alpha dV` of sphere `p` over the points of `component` (0, 1, 2), m^3: the
    /// sphere's volume as the grid of that component sees it.
    pub fn volume(&self, p: usize, component: u8) -> f64 {
        self.component_points(p, component as usize)
            .iter()
            .map(|q| q.alpha)
            .sum::<f64>()
            * self.grid.cell_volume()
    }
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
