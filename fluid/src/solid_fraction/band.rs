//! The band of one sphere: its line lattice, the rows of cells it visits and their classes
//! (inside, outside, cut), and the fractions of the cut cells from the face sums
//! ([`super::face_sums`]).

use super::*;

/// Where the x-lines of a sphere's rows lie: line `l` (of `n`) of row `jj` of a component
/// is at `y = m (h_y / 2n)` with the integer `m = 2 (jj n + l) + 1`, less `n` where the
/// component's origin in y is a face (`v`); the same in z (`w`). Neighbouring lines differ
/// by 2 in `m`; the components whose `m` have the same parity (all three for even `n`)
/// share a lattice, which holds the lines `m = m0 + 2 t`, `t = 0 .. len`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Lattice {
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
pub(super) fn lattice_groups(samples: usize) -> &'static [&'static [Component]] {
    const ALL: [Component; 3] = [Component::U, Component::V, Component::W];
    if samples.is_multiple_of(2) {
        &[&ALL]
    } else {
        &[&[Component::U], &[Component::V], &[Component::W]]
    }
}

/// Index of a velocity component (0: `u`, 1: `v`, 2: `w`): its slot in a band's `ends`.
pub(super) fn slot(comp: Component) -> usize {
    match comp {
        Component::U => 0,
        Component::V => 1,
        _ => 2,
    }
}

/// Unwrapped index range in direction `d` of the points of `comp` within `a + h/2` of the
/// centre `c` (m) of a sphere of radius `a` (m).
pub(super) fn row_range(g: &Grid, comp: Component, c: [f64; 3], a: f64, d: usize) -> (i64, i64) {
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
pub(super) fn wrap_index(i: i64, n: i64) -> usize {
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
pub(super) fn row_squares(ry: f64, rz: f64, h: [f64; 3]) -> [f64; 2] {
    let far = |x: f64, h: f64| x.abs() + 0.5 * h;
    let near = |x: f64, h: f64| (x.abs() - 0.5 * h).max(0.0);
    let (fy, fz) = (far(ry, h[1]), far(rz, h[2]));
    let (ny, nz) = (near(ry, h[1]), near(rz, h[2]));
    [fy * fy + fz * fz, ny * ny + nz * nz]
}

/// Where a control volume lies against a sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Class {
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
pub(super) fn class(rx: f64, yz: [f64; 2], a2: f64, hx: f64) -> Class {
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
pub(super) fn inside_or_outside(r: [f64; 3], a2: f64, h: [f64; 3]) -> Option<f64> {
    match class(r[0], row_squares(r[1], r[2], h), a2, h[0]) {
        Class::Inside => Some(1.0),
        Class::Outside => Some(0.0),
        Class::Cut => None,
    }
}

/// The half-chords `sqrt(a² - y² - z²)` of the `n x n` x-lines through the box of a cell
/// row at offsets `ry`, `rz` (m) from the centre; -1 for a line that misses the sphere (the
/// direct form of [`Band::fill_lattice`], for [`cell_fraction`]).
pub(super) fn line_chords(ry: f64, rz: f64, a: f64, h: [f64; 3], n: usize, out: &mut [f64]) {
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
