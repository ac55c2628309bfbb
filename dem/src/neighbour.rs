//! Neighbour search: a cell list over the (periodic) box feeding a Verlet pair list with a skin, rebuilt when a particle has moved more than half the skin.
//!
//! A pair (i, j), i < j, is listed when its centre distance is below
//! r_i + r_j + range + skin, where `range` is the largest surface gap at which anything acts
//! (the DLVO cutoff or the lubrication's activation gaps, whichever is larger; 0 for
//! contacts alone). Until some particle has moved skin/2 since the last
//! build no pair can come into range unlisted, so the list stays exact. Cells are at least
//! 2 r_max + range + skin wide, so only the 27 neighbouring cells are searched: O(N) per build.
//! The particles are counting-sorted by cell at each build, with a copy of their positions in
//! that order, so that scanning a cell reads contiguous memory. The list is stored per particle
//! (CSR, sorted by j) together with the tangential contact history of each pair, which is
//! carried over to the new list at a rebuild by a merge of the two sorted lists (so are the
//! rolling and twisting displacements, when rolling resistance is on). Buffers keep
//! their capacity: after the first builds nothing is allocated.

use crate::geometry::Domain;
use crate::vec3::dot;

/// Verlet pair list built from a cell list.
#[derive(Debug, Clone)]
pub struct NeighbourList {
    domain: Domain,
    /// Extra distance beyond r_i + r_j within which pairs are listed (range + skin), m.
    extra: f64,
    skin: f64,
    range: f64,
    ncell: [usize; 3],
    cell_size: [f64; 3],
    /// Cell of each particle (flat index), at the last build.
    cell_of: Vec<u32>,
    /// Counting sort by cell: the particles of cell c are `cell_idx[cell_start[c]..cell_start[c + 1]]`,
    /// with their positions in `cell_x` in the same order.
    cell_start: Vec<usize>,
    cell_idx: Vec<u32>,
    cell_x: Vec<[f64; 3]>,
    /// CSR offsets: pairs of i are `start[i]..start[i + 1]`.
    pub(crate) start: Vec<usize>,
    /// Partner j > i of each pair.
    pub(crate) partner: Vec<u32>,
    /// Tangential history of each pair, m.
    pub(crate) history: Vec<[f64; 3]>,
    /// Rolling (xyz) and twisting displacements of each pair, m: kept only with rolling
    /// resistance on ([`NeighbourList::keep_rolling_history`]), empty otherwise.
    pub(crate) roll: Vec<[f64; 4]>,
    keep_roll: bool,
    new_start: Vec<usize>,
    new_partner: Vec<u32>,
    new_history: Vec<[f64; 3]>,
    new_roll: Vec<[f64; 4]>,
    pub(crate) x_build: Vec<[f64; 3]>,
    pub(crate) builds: u64,
    /// Surface gap within which a pair is "near" (contacts, bonds), m: at most `range`.
    near_gap: f64,
    /// CSR offsets into `near`: the near pairs of i are `near[near_start[i]..near_start[i + 1]]`.
    pub(crate) near_start: Vec<usize>,
    /// List positions (indices into `partner`) of the pairs within `near_gap + skin` of
    /// touching at the last build, in list order: until the next build no other pair can
    /// come within `near_gap`, so a stage acting only there need visit no other pair.
    pub(crate) near: Vec<u32>,
    /// Surface gap within which a pair is "wide-near" (the lubrication correction), m: at
    /// most `range`.
    wide_gap: f64,
    /// CSR offsets into `wide`, as `near_start` into `near`.
    pub(crate) wide_start: Vec<usize>,
    /// List positions of the pairs within `wide_gap + skin` of touching at the last build,
    /// in list order.
    pub(crate) wide: Vec<u32>,
    /// The transpose of the list, for the stages that sum each particle's forces apart
    /// (in parallel): the pairs with partner j are `incoming[incoming_start[j]..
    /// incoming_start[j + 1]]`, list positions in list order (i ascending).
    pub(crate) incoming_start: Vec<usize>,
    pub(crate) incoming: Vec<u32>,
}

impl NeighbourList {
    /// List for `n` particles with largest radius `r_max` (m), interaction `range` (m, surface
    /// gap) and Verlet `skin` (m) in `domain`. Errors when a periodic length is below twice the
    /// listing distance (the minimum image would not be unique).
    pub fn new(
        domain: Domain,
        n: usize,
        r_max: f64,
        range: f64,
        skin: f64,
    ) -> Result<Self, crate::DemError> {
        check_reach(&domain, r_max, range, skin)?;
        let reach = 2.0 * r_max + range + skin;
        // Cells at least `reach` wide; enlarged if that would give far more cells than
        // particles (a dilute scene in a big box), so memory stays O(N).
        let max_cells = 8 * n + 64;
        let mut size = reach;
        let (ncell, cell_size) = loop {
            let mut ncell = [1usize; 3];
            let mut cell_size = [0.0; 3];
            for k in 0..3 {
                let l = domain.length[k];
                ncell[k] = ((l / size).floor() as usize).max(1);
                cell_size[k] = l / ncell[k] as f64;
            }
            if ncell.iter().product::<usize>() <= max_cells {
                break (ncell, cell_size);
            }
            size *= 1.25;
        };
        let cells = ncell[0] * ncell[1] * ncell[2];
        Ok(Self {
            domain,
            extra: range + skin,
            skin,
            range,
            ncell,
            cell_size,
            cell_of: vec![0; n],
            cell_start: vec![0; cells + 1],
            cell_idx: vec![0; n],
            cell_x: vec![[0.0; 3]; n],
            start: vec![0; n + 1],
            partner: Vec::with_capacity(8 * n),
            history: Vec::with_capacity(8 * n),
            roll: Vec::new(),
            keep_roll: false,
            new_start: vec![0; n + 1],
            new_partner: Vec::with_capacity(8 * n),
            new_history: Vec::with_capacity(8 * n),
            new_roll: Vec::new(),
            x_build: vec![[f64::INFINITY; 3]; n],
            builds: 0,
            near_gap: 0.0,
            near_start: vec![0; n + 1],
            near: Vec::with_capacity(n),
            wide_gap: 0.0,
            wide_start: vec![0; n + 1],
            wide: Vec::new(),
            incoming_start: vec![0; n + 1],
            incoming: Vec::new(),
        })
    }

    /// Sets the surface gap of the near pairs (m, within the interaction range): the
    /// stages that act only on touching or bonded pairs visit those ([`Self::near`] after
    /// the next build).
    pub(crate) fn set_near_gap(&mut self, gap: f64) {
        assert!(
            (0.0..=self.range).contains(&gap),
            "the near gap {gap} m lies outside the listed range {} m",
            self.range
        );
        self.near_gap = gap;
    }

    /// Sets the surface gap of the wide-near pairs (m, within the interaction range): the
    /// lubrication correction visits those ([`Self::wide`] after the next build).
    pub(crate) fn set_wide_gap(&mut self, gap: f64) {
        assert!(
            (0.0..=self.range).contains(&gap),
            "the wide gap {gap} m lies outside the listed range {} m",
            self.range
        );
        self.wide_gap = gap;
    }

    /// Recomputes the near and wide-near pairs from the build positions: at each build, and
    /// after a checkpoint restores a list. The others' tangential histories and rolling
    /// displacements are zeroed, as a visit would zero them (a pair that jumped from
    /// touching to beyond the near reach within the rebuild's step keeps none).
    pub(crate) fn find_near(&mut self, r: &[f64]) {
        self.near.clear();
        self.wide.clear();
        for i in 0..self.start.len() - 1 {
            self.near_start[i] = self.near.len();
            self.wide_start[i] = self.wide.len();
            let (xi, ri) = (self.x_build[i], r[i]);
            for p in self.start[i]..self.start[i + 1] {
                let j = self.partner[p] as usize;
                let d = self.domain.min_image_wrapped(xi, self.x_build[j]);
                let d2 = dot(d, d);
                let cut = ri + r[j] + self.near_gap + self.skin;
                if d2 < cut * cut {
                    self.near.push(p as u32);
                } else {
                    self.history[p] = [0.0; 3];
                    if self.keep_roll {
                        self.roll[p] = [0.0; 4];
                    }
                }
                let wide = ri + r[j] + self.wide_gap + self.skin;
                if self.wide_gap > 0.0 && d2 < wide * wide {
                    self.wide.push(p as u32);
                }
            }
        }
        let n = self.start.len() - 1;
        self.near_start[n] = self.near.len();
        self.wide_start[n] = self.wide.len();
        self.find_incoming();
    }

    /// Builds the transpose of the list (`incoming`) by a counting sort on the partner,
    /// which keeps the list order within each partner.
    fn find_incoming(&mut self) {
        let n = self.start.len() - 1;
        let c = &mut self.incoming_start;
        c.iter_mut().for_each(|k| *k = 0);
        for &j in &self.partner {
            c[j as usize + 1] += 1;
        }
        for j in 0..n {
            c[j + 1] += c[j];
        }
        self.incoming.resize(self.partner.len(), 0);
        // c[j] serves as the fill cursor of partner j, then is shifted back.
        for (p, &j) in self.partner.iter().enumerate() {
            let k = &mut c[j as usize];
            self.incoming[*k] = p as u32;
            *k += 1;
        }
        for j in (1..=n).rev() {
            c[j] = c[j - 1];
        }
        c[0] = 0;
    }

    /// Keeps a rolling and twisting displacement per pair from now on, carried over at
    /// rebuilds like the tangential history (zero for the pairs listed now).
    pub(crate) fn keep_rolling_history(&mut self) {
        self.keep_roll = true;
        self.roll = vec![[0.0; 4]; self.partner.len()];
    }

    /// Number of builds so far.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Number of listed pairs.
    pub fn pair_count(&self) -> usize {
        self.partner.len()
    }

    /// Interaction range (surface gap, m) within which every pair is listed at all times.
    pub fn range(&self) -> f64 {
        self.range
    }

    /// Cells per direction.
    pub fn cells(&self) -> [usize; 3] {
        self.ncell
    }

    /// True when some particle has moved more than half the skin since the last build.
    pub fn needs_rebuild(&self, x: &[[f64; 3]]) -> bool {
        let lim = 0.25 * self.skin * self.skin;
        x.iter().zip(&self.x_build).any(|(a, b)| {
            let d = self.domain.min_image(*b, *a);
            let d2 = dot(d, d);
            d2 > lim || d2.is_nan()
        })
    }

    /// [`Self::needs_rebuild`] for one particle `i` now at `x`, which must be wrapped (as the
    /// build positions are, so that the cheap minimum image applies). The integrator calls
    /// it inside its drift loop.
    #[inline]
    pub(crate) fn moved_too_far(&self, i: usize, x: [f64; 3]) -> bool {
        let lim = 0.25 * self.skin * self.skin;
        let d = self.domain.min_image_wrapped(self.x_build[i], x);
        let d2 = dot(d, d);
        d2 > lim || d2.is_nan()
    }

    /// Rebuilds if needed; returns whether it did.
    pub fn update(&mut self, x: &[[f64; 3]], r: &[f64]) -> bool {
        if self.needs_rebuild(x) {
            self.build(x, r);
            true
        } else {
            false
        }
    }

    #[inline]
    fn cell_coord(&self, x: &[f64; 3]) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = (x[k] / self.cell_size[k]).floor();
            c[k] = if f < 0.0 {
                0
            } else {
                (f as usize).min(self.ncell[k] - 1)
            };
        }
        c
    }

    /// Builds the list from scratch (keeping the tangential histories of surviving pairs).
    pub fn build(&mut self, x: &[[f64; 3]], r: &[f64]) {
        let n = x.len();
        // Counting sort of the particles by cell.
        self.cell_start.iter_mut().for_each(|c| *c = 0);
        for (i, xi) in x.iter().enumerate() {
            let c = self.cell_coord(xi);
            let ci = (c[0] * self.ncell[1] + c[1]) * self.ncell[2] + c[2];
            self.cell_of[i] = ci as u32;
            self.cell_start[ci + 1] += 1;
        }
        for c in 0..self.cell_start.len() - 1 {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        for i in 0..n {
            // cell_start[c] is used as the fill cursor of cell c, then restored below.
            let c = self.cell_of[i] as usize;
            let k = self.cell_start[c];
            self.cell_idx[k] = i as u32;
            self.cell_x[k] = x[i];
            self.cell_start[c] = k + 1;
        }
        for c in (1..self.cell_start.len()).rev() {
            self.cell_start[c] = self.cell_start[c - 1];
        }
        self.cell_start[0] = 0;
        // Neighbour cell offsets per direction, without duplicates when there are < 3 cells.
        let mut offs = [[0isize; 3]; 3];
        let mut noff = [0usize; 3];
        for k in 0..3 {
            let o: &[isize] = match (self.ncell[k], self.domain.periodic[k]) {
                (1, _) => &[0],
                (2, true) => &[0, 1],
                _ => &[-1, 0, 1],
            };
            offs[k][..o.len()].copy_from_slice(o);
            noff[k] = o.len();
        }
        self.new_partner.clear();
        self.new_history.clear();
        self.new_roll.clear();
        for i in 0..n {
            self.new_start[i] = self.new_partner.len();
            let c = self.cell_coord(&x[i]);
            let (xi, ri) = (x[i], r[i]);
            for &ox in &offs[0][..noff[0]] {
                let Some(cx) = self.shift(0, c[0], ox) else {
                    continue;
                };
                for &oy in &offs[1][..noff[1]] {
                    let Some(cy) = self.shift(1, c[1], oy) else {
                        continue;
                    };
                    for &oz in &offs[2][..noff[2]] {
                        let Some(cz) = self.shift(2, c[2], oz) else {
                            continue;
                        };
                        let cell = (cx * self.ncell[1] + cy) * self.ncell[2] + cz;
                        for k in self.cell_start[cell]..self.cell_start[cell + 1] {
                            let j = self.cell_idx[k] as usize;
                            if j > i {
                                let d = self.domain.min_image_wrapped(xi, self.cell_x[k]);
                                let cut = ri + r[j] + self.extra;
                                if dot(d, d) < cut * cut {
                                    self.new_partner.push(j as u32);
                                }
                            }
                        }
                    }
                }
            }
            let s = self.new_start[i];
            self.new_partner[s..].sort_unstable();
            // Carry the history over from the old list (both sorted by partner).
            let (os, oe) = if self.builds > 0 {
                (self.start[i], self.start[i + 1])
            } else {
                (0, 0)
            };
            let mut o = os;
            for p in s..self.new_partner.len() {
                let j = self.new_partner[p];
                while o < oe && self.partner[o] < j {
                    o += 1;
                }
                let old = o < oe && self.partner[o] == j;
                self.new_history
                    .push(if old { self.history[o] } else { [0.0; 3] });
                if self.keep_roll {
                    self.new_roll
                        .push(if old { self.roll[o] } else { [0.0; 4] });
                }
            }
        }
        self.new_start[n] = self.new_partner.len();
        std::mem::swap(&mut self.start, &mut self.new_start);
        std::mem::swap(&mut self.partner, &mut self.new_partner);
        std::mem::swap(&mut self.history, &mut self.new_history);
        std::mem::swap(&mut self.roll, &mut self.new_roll);
        self.x_build.copy_from_slice(x);
        self.find_near(r);
        self.builds += 1;
    }

    #[inline]
    fn shift(&self, k: usize, c: usize, o: isize) -> Option<usize> {
        let n = self.ncell[k] as isize;
        let v = c as isize + o;
        if self.domain.periodic[k] {
            Some(v.rem_euclid(n) as usize)
        } else if v < 0 || v >= n {
            None
        } else {
            Some(v as usize)
        }
    }

    /// Listed pairs (i, j), i < j, in list order.
    pub fn pairs(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::with_capacity(self.partner.len());
        for i in 0..self.start.len() - 1 {
            for p in self.start[i]..self.start[i + 1] {
                out.push((i, self.partner[p] as usize));
            }
        }
        out
    }
}

/// Errors when a periodic length of `domain` is below twice the pair reach
/// 2 `r_max` + `range` + `skin` (m): the minimum image would not be unique.
pub fn check_reach(
    domain: &Domain,
    r_max: f64,
    range: f64,
    skin: f64,
) -> Result<(), crate::DemError> {
    let reach = 2.0 * r_max + range + skin;
    for k in 0..3 {
        let l = domain.length[k];
        if domain.periodic[k] && l < 2.0 * reach {
            return Err(crate::DemError::DomainTooSmall(format!(
                "periodic length L[{k}] = {l:e} m is below twice the pair reach \
                 2 r_max + range + skin = {reach:e} m (r_max {r_max:e}, interaction range \
                 {range:e}, skin {skin:e}); allowed is L >= {:e} m",
                2.0 * reach
            )));
        }
    }
    Ok(())
}

/// Slow, obviously right reference: all pairs i < j with minimum-image centre distance below
/// r_i + r_j + extra (m). O(N^2); for tests.
pub fn all_pairs(domain: &Domain, x: &[[f64; 3]], r: &[f64], extra: f64) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let d = domain.min_image(x[i], x[j]);
            let cut = r[i] + r[j] + extra;
            if dot(d, d) < cut * cut {
                out.push((i, j));
            }
        }
    }
    out
}
