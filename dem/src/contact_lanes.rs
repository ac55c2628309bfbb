//! The pair contact pass of [`crate::contact::pair_contacts`] with the touching pairs
//! evaluated several at a time in the vector units: the same bits, faster.
//!
//! One pair's contact law is about 450 instructions of scalar arithmetic (the normal, the
//! contact-point velocities, the history's rotation, the Coulomb cap, with four square
//! roots and three divisions), and in an aggregated slurry nearly every listed near pair
//! touches. So the pass is split in three: the touching pairs are collected in list order
//! (the others' histories cleared), as arrays of their indices and separations; their forces
//! are computed [`LANES`] at a time with AVX-512 (or four at a time with AVX2), the
//! particles' velocities and the histories gathered by index; then the forces, torques and
//! virial are added in list order. Each lane's arithmetic is that of the plain pass and
//! [`crate::contact::ContactLaw::evaluate_damped`], operation by operation, their branches
//! taken as selects (Rust contracts no `a * b + c` into a fused multiply-add, and every
//! vector operation used is the correctly rounded IEEE one), and the additions to the
//! totals are the plain pass's in its order: the results are bit for bit the plain pass's
//! (`dem/tests/contact_lanes.rs`). The contacts of particles with the walls
//! ([`crate::walls::wall_contacts`]) go the same way, the wall's speed and normal in place of
//! the partner's motion. A CPU without AVX2 runs the plain passes.

use crate::contact::{ContactLaw, State};
use crate::vec3::{add_assign, clear, dot, sub_assign};

/// Pairs a batch holds; the collected pairs are padded to a whole number of batches.
pub(crate) const LANES: usize = 8;

/// An instruction set of the batched pass, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    /// The target's baseline: the plain pass.
    Baseline,
    /// AVX2, four pairs an instruction.
    Avx2,
    /// AVX-512 foundation, eight.
    Avx512,
}

impl Level {
    /// The widest level this CPU has.
    pub fn widest() -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            // A (virtual) CPU could report AVX-512 without AVX2; that version uses both.
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx2")
            {
                return Level::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Level::Avx2;
            }
        }
        Level::Baseline
    }
}

/// The touching pairs of a step and what the batches compute for them (structure of
/// arrays, one entry per pair), kept between steps so that the pass allocates nothing once
/// they have grown to the largest step's.
#[derive(Debug, Clone, Default)]
pub(crate) struct ContactScratch {
    /// The instruction set in use ([`Level::widest`] or below).
    level: Option<Level>,
    /// List index of each touching pair (into the list's `partner` and `history`).
    pair: Vec<u32>,
    /// Its particles `i < j`.
    i: Vec<i32>,
    j: Vec<i32>,
    /// Three times their indices: their entries' offsets in the flat arrays of 3-vectors.
    i3: Vec<i32>,
    j3: Vec<i32>,
    /// Three times the pair's list index: its history's offset.
    p3: Vec<i32>,
    /// The minimum-image separation `x_j - x_i`, m, per component.
    d: [Vec<f64>; 3],
    /// The dashpots `(eta_n, eta_t)` (kg/s) of each pair, where the particles differ.
    eta: [Vec<f64>; 2],
    /// Per pair: the history after the step (m), the force on j (N), the torques to take
    /// from i and from j (N m), per component, and the pair's virial (N m).
    xi: [Vec<f64>; 3],
    fj: [Vec<f64>; 3],
    ti: [Vec<f64>; 3],
    tj: [Vec<f64>; 3],
    virial: Vec<f64>,
}

impl ContactScratch {
    /// The scratch of the batched pass at `level` (capped at the CPU's widest).
    pub(crate) fn at(level: Level) -> Self {
        Self {
            level: Some(level.min(Level::widest())),
            ..Self::default()
        }
    }

    /// The instruction set in use.
    pub(crate) fn level(&mut self) -> Level {
        *self.level.get_or_insert_with(Level::widest)
    }

    /// Room for `n` pairs in every array.
    fn reserve(&mut self, n: usize) {
        if self.pair.len() >= n {
            return;
        }
        self.pair.resize(n, 0);
        for v in [
            &mut self.i,
            &mut self.j,
            &mut self.i3,
            &mut self.j3,
            &mut self.p3,
        ] {
            v.resize(n, 0);
        }
        let arrays = self.d.iter_mut().chain(&mut self.eta).chain(&mut self.xi);
        let arrays = arrays
            .chain(&mut self.fj)
            .chain(&mut self.ti)
            .chain(&mut self.tj);
        for v in arrays.chain([&mut self.virial]) {
            v.resize(n, 0.0);
        }
    }
}

/// [`crate::contact::pair_contacts`], the same arguments and bits, with `scratch` for the
/// touching pairs.
#[allow(clippy::too_many_arguments)] // the solver's arrays, passed apart to borrow them apart
pub(crate) fn pair_contacts_lanes(
    law: &ContactLaw,
    domain: &crate::geometry::Domain,
    list: &mut crate::neighbour::NeighbourList,
    s: State<'_>,
    f: &mut [[f64; 3]],
    t: &mut [[f64; 3]],
    dt: f64,
    virial_xy: &mut f64,
    scratch: &mut ContactScratch,
) {
    let level = scratch.level();
    let n = s.x.len();
    // The gathers' offsets are 32-bit.
    if level == Level::Baseline || 3 * list.history.len().max(n) > i32::MAX as usize {
        return crate::contact::pair_contacts(law, domain, list, s, f, t, dt, virial_xy);
    }
    // What the kernel's gathers rely on: every particle array has an entry for each
    // particle, and every pair of `partner` a history.
    assert!(
        [s.v.len(), s.w.len(), s.vp.len(), s.wp.len(), s.r.len()]
            .iter()
            .all(|&l| l == n),
        "a particle array of another length"
    );
    assert_eq!(
        list.partner.len(),
        list.history.len(),
        "a pair without a history"
    );
    let uniform = s.uniform_dashpots(law);
    scratch.reserve(list.near.len() + LANES);
    // The touching pairs, in list order; the others' contacts have ended.
    let mut m = 0;
    for i in 0..n {
        let (xi, ri) = (s.x[i], s.r[i]);
        for q in list.near_start[i]..list.near_start[i + 1] {
            let p = list.near[q] as usize;
            let j = list.partner[p] as usize;
            let dij = domain.min_image_wrapped(xi, s.x[j]);
            let rs = ri + s.r[j];
            if dot(dij, dij) >= rs * rs {
                clear(&mut list.history[p]);
                continue;
            }
            scratch.pair[m] = p as u32;
            (scratch.i[m], scratch.j[m]) = (i as i32, j as i32);
            scratch.i3[m] = 3 * i as i32;
            scratch.j3[m] = 3 * j as i32;
            scratch.p3[m] = 3 * p as i32;
            for c in 0..3 {
                scratch.d[c][m] = dij[c];
            }
            if uniform.is_none() {
                (scratch.eta[0][m], scratch.eta[1][m]) = s.pair_dashpots(law, i, j);
            }
            m += 1;
        }
    }
    if m == 0 {
        return;
    }
    // The last batch's unused lanes repeat its last pair (computed, not kept).
    for l in m..m.next_multiple_of(LANES) {
        (scratch.i[l], scratch.j[l]) = (scratch.i[m - 1], scratch.j[m - 1]);
        scratch.i3[l] = scratch.i3[m - 1];
        scratch.j3[l] = scratch.j3[m - 1];
        scratch.p3[l] = scratch.p3[m - 1];
        for c in 0..3 {
            scratch.d[c][l] = scratch.d[c][m - 1];
        }
        for e in &mut scratch.eta {
            e[l] = e[m - 1];
        }
    }
    let k = Kernel {
        kn: law.kn,
        kt: law.kt,
        mu: law.mu,
        dt,
        uniform,
        equal: s.equal,
        batches: m.div_ceil(LANES),
    };
    match level {
        // SAFETY: the CPU has the level (`ContactScratch::level` is at most the widest);
        // every offset in `scratch` is that of an entry of the arrays it indexes: i < n by
        // the loop, j < n as `s.x[j]` was indexed, p < the history's length as
        // `list.partner[p]` was, and the arrays' lengths are asserted above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { avx512::batches(&k, s, &list.history, scratch) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { avx2::batches(&k, s, &list.history, scratch) },
        _ => unreachable!("the baseline takes the plain pass"),
    }
    // The histories, and the totals in list order. The pairs of one particle i follow one
    // another, and no other pair of its run touches i's totals (j != i): they are held in
    // registers over the run, the same subtractions in the same order, instead of each
    // waiting for the store of the one before.
    let sc = &*scratch;
    let mut held = (sc.i[0] as usize, f[sc.i[0] as usize], t[sc.i[0] as usize]);
    for l in 0..m {
        list.history[sc.pair[l] as usize] = [sc.xi[0][l], sc.xi[1][l], sc.xi[2][l]];
        let (i, j) = (sc.i[l] as usize, sc.j[l] as usize);
        if i != held.0 {
            (f[held.0], t[held.0]) = (held.1, held.2);
            held = (i, f[i], t[i]);
        }
        let fj = [sc.fj[0][l], sc.fj[1][l], sc.fj[2][l]];
        *virial_xy += sc.virial[l];
        add_assign(&mut f[j], fj);
        sub_assign(&mut held.1, fj);
        sub_assign(&mut held.2, [sc.ti[0][l], sc.ti[1][l], sc.ti[2][l]]);
        sub_assign(&mut t[j], [sc.tj[0][l], sc.tj[1][l], sc.tj[2][l]]);
    }
    (f[held.0], t[held.0]) = (held.1, held.2);
}

/// The wall contacts of a step and what the batches compute for them (structure of
/// arrays, one entry per particle touching a wall), kept between steps.
#[derive(Debug, Clone, Default)]
pub(crate) struct WallScratch {
    /// The touching particle, and three times it (its offset in the arrays of 3-vectors).
    i: Vec<i32>,
    i3: Vec<i32>,
    /// Which wall (0: y = 0, 1: y = Ly), and its history's offset, `3 (2 i + wall)`.
    wall: Vec<u8>,
    h3: Vec<i32>,
    /// The overlap (m), the normal's y component (−1 or 1), the wall's speed (m/s) and the
    /// particle's height above the wall, `d_y` (m).
    overlap: Vec<f64>,
    normal: Vec<f64>,
    wall_speed: Vec<f64>,
    d_y: Vec<f64>,
    /// The dashpots `(eta_n, eta_t)` (kg/s) of each contact, where the particles differ.
    eta: [Vec<f64>; 2],
    /// Per contact: the history after the step (m), the force on the wall (N), the torque
    /// to take from the particle (N m), per component, and the contact's virial (N m).
    xi: [Vec<f64>; 3],
    fw: [Vec<f64>; 3],
    t: [Vec<f64>; 3],
    virial: Vec<f64>,
}

impl WallScratch {
    /// Room for `n` contacts in every array.
    fn reserve(&mut self, n: usize) {
        if self.i.len() >= n {
            return;
        }
        for v in [&mut self.i, &mut self.i3, &mut self.h3] {
            v.resize(n, 0);
        }
        self.wall.resize(n, 0);
        let scalars = [
            &mut self.overlap,
            &mut self.normal,
            &mut self.wall_speed,
            &mut self.d_y,
            &mut self.virial,
        ];
        let arrays = self.eta.iter_mut().chain(&mut self.xi).chain(&mut self.fw);
        for v in arrays.chain(&mut self.t).chain(scalars) {
            v.resize(n, 0.0);
        }
    }
}

/// [`crate::walls::wall_contacts`], the same arguments and bits, with `scratch` for the
/// touching particles, at the instruction set of `level` or the widest below it that the CPU
/// has (the plain pass at the baseline).
#[allow(clippy::too_many_arguments)] // the solver's arrays, passed apart to borrow them apart
pub(crate) fn wall_contacts_lanes(
    level: Level,
    law: &ContactLaw,
    ly: f64,
    wall_velocity: [f64; 2],
    s: State<'_>,
    history: &mut [[[f64; 3]; 2]],
    f: &mut [[f64; 3]],
    t: &mut [[f64; 3]],
    wall_force: &mut [[f64; 3]; 2],
    dt: f64,
    virial_xy: &mut f64,
    scratch: &mut WallScratch,
) {
    use crate::walls::{wall_contacts, wall_overlap};
    // At most what the CPU has, whatever the caller asks (the kernels need it).
    let level = level.min(Level::widest());
    let n = s.x.len();
    if level == Level::Baseline || 6 * n > i32::MAX as usize {
        return wall_contacts(
            law,
            ly,
            wall_velocity,
            s,
            history,
            f,
            t,
            wall_force,
            dt,
            virial_xy,
        );
    }
    // What the kernel's gathers rely on (as for the pairs).
    assert!(
        [
            s.v.len(),
            s.w.len(),
            s.vp.len(),
            s.wp.len(),
            s.r.len(),
            history.len()
        ]
        .iter()
        .all(|&l| l == n),
        "a particle array of another length"
    );
    let uniform = s.uniform_wall_dashpots(law);
    scratch.reserve(2 * n + LANES);
    let sc = &mut *scratch;
    // The touching particles, wall by wall for each, in the plain pass's order.
    let mut m = 0;
    for i in 0..n {
        for w in 0..2 {
            let (nrm, overlap) = wall_overlap(w, s.x[i][1], s.r[i], ly);
            if overlap <= 0.0 {
                clear(&mut history[i][w]);
                continue;
            }
            (sc.i[m], sc.i3[m]) = (i as i32, 3 * i as i32);
            (sc.wall[m], sc.h3[m]) = (w as u8, 3 * (2 * i + w) as i32);
            sc.overlap[m] = overlap;
            sc.normal[m] = nrm[1];
            sc.wall_speed[m] = wall_velocity[w];
            sc.d_y[m] = s.x[i][1] - if w == 0 { 0.0 } else { ly };
            if uniform.is_none() {
                (sc.eta[0][m], sc.eta[1][m]) = s.wall_dashpots(law, i);
            }
            m += 1;
        }
    }
    if m == 0 {
        return;
    }
    // The last batch's unused lanes repeat its last contact (computed, not kept).
    for l in m..m.next_multiple_of(LANES) {
        (sc.i[l], sc.i3[l], sc.h3[l]) = (sc.i[m - 1], sc.i3[m - 1], sc.h3[m - 1]);
        for v in [
            &mut sc.overlap,
            &mut sc.normal,
            &mut sc.wall_speed,
            &mut sc.d_y,
        ] {
            v[l] = v[m - 1];
        }
        for e in &mut sc.eta {
            e[l] = e[m - 1];
        }
    }
    let k = Kernel {
        kn: law.kn,
        kt: law.kt,
        mu: law.mu,
        dt,
        uniform,
        equal: s.equal,
        batches: m.div_ceil(LANES),
    };
    let flat = history.as_flattened();
    match level {
        // SAFETY: the CPU has the level (capped above); every offset in `sc` is that of an
        // entry of the arrays it indexes: i < n by the loop,
        // 2 i + w < 2 n = the flat history's length, the arrays' lengths asserted above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 => unsafe { avx512::wall_batches(&k, s, flat, sc) },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx2 => unsafe { avx2::wall_batches(&k, s, flat, sc) },
        _ => unreachable!("the baseline takes the plain pass"),
    }
    // The histories, and the totals in the plain pass's order.
    for l in 0..m {
        let (i, w) = (sc.i[l] as usize, sc.wall[l] as usize);
        history[i][w] = [sc.xi[0][l], sc.xi[1][l], sc.xi[2][l]];
        let fw = [sc.fw[0][l], sc.fw[1][l], sc.fw[2][l]];
        add_assign(&mut wall_force[w], fw);
        sub_assign(&mut f[i], fw);
        sub_assign(&mut t[i], [sc.t[0][l], sc.t[1][l], sc.t[2][l]]);
        *virial_xy -= sc.virial[l];
    }
}

/// What every batch of a pass shares: the contact law's stiffnesses (N/m) and friction
/// coefficient, the step (s), the dashpots (kg/s) where every pair has the same, whether
/// the particles are equal, and the number of batches.
struct Kernel {
    kn: f64,
    kt: f64,
    mu: f64,
    dt: f64,
    uniform: Option<(f64, f64)>,
    /// Every particle has the same radius (and mass), bit for bit.
    equal: bool,
    batches: usize,
}

/// The batched kernel for one instruction set: `$v` vectors of `$w` lanes, `$m` their
/// comparison masks, `$idx` their 32-bit offsets, and the intrinsics for each operation.
/// Each operation is that of [`crate::contact::pair_contacts`] and
/// [`ContactLaw::evaluate_damped`] on every lane, in their order (their branches as
/// selects), so that each lane has the bits of the plain pass.
#[cfg(target_arch = "x86_64")]
macro_rules! kernel {
    ($feature:literal, $w:literal, $v:ty, $m:ty, $idx:ty,
     set1 = $set1:ident, load = $load:ident, store = $store:ident, load_idx = $load_idx:expr,
     gather = $gather:expr,
     add = $add:ident, sub = $sub:ident, mul = $mul:ident, div = $div:ident,
     sqrt = $sqrt:ident, abs = $abs:expr, gt = $gt:expr, select = $select:expr) => {
        use super::{ContactScratch, Kernel, LANES, WallScratch};
        use crate::contact::State;
        use std::arch::x86_64::*;

        type V = $v;
        type V3 = [V; 3];
        const W: usize = $w;
        const _: () = assert!(LANES % W == 0);

        #[inline]
        #[target_feature(enable = $feature)]
        fn add(a: V, b: V) -> V {
            $add(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn sub(a: V, b: V) -> V {
            $sub(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn mul(a: V, b: V) -> V {
            $mul(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn div(a: V, b: V) -> V {
            $div(a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn sqrt(a: V) -> V {
            $sqrt(a)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn splat(x: f64) -> V {
            $set1(x)
        }
        /// `|a|`.
        #[inline]
        #[target_feature(enable = $feature)]
        fn abs(a: V) -> V {
            ($abs)(a)
        }
        /// `a > b`, false where either is NaN (as Rust's `>`).
        #[inline]
        #[target_feature(enable = $feature)]
        fn gt(a: V, b: V) -> $m {
            ($gt)(a, b)
        }
        /// `if c { a } else { b }` per lane.
        #[inline]
        #[target_feature(enable = $feature)]
        fn select(c: $m, a: V, b: V) -> V {
            ($select)(c, a, b)
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn select3(c: $m, a: V3, b: V3) -> V3 {
            [
                select(c, a[0], b[0]),
                select(c, a[1], b[1]),
                select(c, a[2], b[2]),
            ]
        }
        /// As [`crate::vec3::dot`].
        #[inline]
        #[target_feature(enable = $feature)]
        fn dot(a: V3, b: V3) -> V {
            add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn scale(a: V3, s: V) -> V3 {
            [mul(a[0], s), mul(a[1], s), mul(a[2], s)]
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn add3(a: V3, b: V3) -> V3 {
            [add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2])]
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn sub3(a: V3, b: V3) -> V3 {
            [sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2])]
        }
        /// As [`crate::vec3::cross`].
        #[inline]
        #[target_feature(enable = $feature)]
        fn cross(a: V3, b: V3) -> V3 {
            [
                sub(mul(a[1], b[2]), mul(a[2], b[1])),
                sub(mul(a[2], b[0]), mul(a[0], b[2])),
                sub(mul(a[0], b[1]), mul(a[1], b[0])),
            ]
        }
        /// `W` values of `a` from `at`.
        #[inline]
        #[target_feature(enable = $feature)]
        fn ld(a: &[f64], at: usize) -> V {
            let a = &a[at..at + W];
            // SAFETY: `a` holds W values.
            unsafe { $load(a.as_ptr()) }
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn ld3(a: &[Vec<f64>; 3], at: usize) -> V3 {
            [ld(&a[0], at), ld(&a[1], at), ld(&a[2], at)]
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn st(v: V, a: &mut [f64], at: usize) {
            let a = &mut a[at..at + W];
            // SAFETY: `a` has room for W values.
            unsafe { $store(a.as_mut_ptr(), v) }
        }
        #[inline]
        #[target_feature(enable = $feature)]
        fn st3(v: V3, a: &mut [Vec<f64>; 3], at: usize) {
            for c in 0..3 {
                st(v[c], &mut a[c], at);
            }
        }
        /// The `W` offsets of `a` from `at`.
        #[inline]
        #[target_feature(enable = $feature)]
        fn ld_idx(a: &[i32], at: usize) -> $idx {
            let a = &a[at..at + W];
            // SAFETY: `a` holds W offsets.
            unsafe { ($load_idx)(a.as_ptr()) }
        }
        /// The 3-vectors of `of` at the offsets `idx` (three times their indices).
        ///
        /// # Safety
        /// Every offset is that of an entry of `of`.
        #[inline]
        #[target_feature(enable = $feature)]
        unsafe fn gather3(of: &[[f64; 3]], idx: $idx) -> V3 {
            let base = of.as_ptr().cast::<f64>();
            // SAFETY: base + offset + c lies in `of` for c < 3 (the caller's promise).
            unsafe {
                [
                    ($gather)(base, idx),
                    ($gather)(base.add(1), idx),
                    ($gather)(base.add(2), idx),
                ]
            }
        }

        /// The contact law of [`crate::contact::ContactLaw::evaluate_damped`] on every
        /// lane: the normal force, the tangential force and the history after the step.
        #[inline]
        #[target_feature(enable = $feature)]
        fn law(
            k: &Kernel,
            nrm: V3,
            overlap: V,
            vch: V3,
            vc: V3,
            (eta_n, eta_t): (V, V),
            xi: V3,
        ) -> (V, V3, V3) {
            let vcn = dot(vc, nrm);
            let fn_ = sub(mul(splat(k.kn), overlap), mul(eta_n, vcn));
            let vt = sub3(vc, scale(nrm, vcn));
            let vt_half = sub3(vch, scale(nrm, dot(vch, nrm)));
            let old = sqrt(dot(xi, xi));
            let proj = sub3(xi, scale(nrm, dot(xi, nrm)));
            let pn = sqrt(dot(proj, proj));
            let zero = [splat(0.0); 3];
            let rotated = select3(gt(pn, splat(0.0)), scale(proj, div(old, pn)), zero);
            let xi = select3(gt(old, splat(0.0)), rotated, xi);
            let xi = add3(xi, scale(vt_half, splat(k.dt)));
            let ft = sub3(scale(xi, splat(-k.kt)), scale(vt, eta_t));
            let limit = mul(splat(k.mu), abs(fn_));
            let ftm = sqrt(dot(ft, ft));
            let capped = select3(gt(ftm, splat(0.0)), scale(ft, div(limit, ftm)), zero);
            let reset = if k.kt > 0.0 {
                let back = scale(add3(capped, scale(vt, eta_t)), splat(-1.0 / k.kt));
                select3(gt(limit, splat(0.0)), back, zero)
            } else {
                zero
            };
            let slides = gt(ftm, limit);
            (fn_, select3(slides, capped, ft), select3(slides, reset, xi))
        }

        /// Every batch of the collected wall contacts: their histories after the step, the
        /// forces on the walls, the torques to take from the particles and the virials into
        /// `sc` (`history` as before the step, flat).
        ///
        /// # Safety
        /// The CPU has `$feature`; every offset in `sc` is that of an entry of the particle
        /// arrays of `s` (`i`, `i3`) and of `history` (`h3`).
        #[target_feature(enable = $feature)]
        pub(super) unsafe fn wall_batches(
            k: &Kernel,
            s: State<'_>,
            history: &[[f64; 3]],
            sc: &mut WallScratch,
        ) {
            for at in (0..k.batches * LANES).step_by(W) {
                let r = if k.equal {
                    splat(s.r[0])
                } else {
                    // SAFETY: the indices are those of particles (the caller's promise).
                    unsafe { ($gather)(s.r.as_ptr(), ld_idx(&sc.i, at)) }
                };
                let eta = match k.uniform {
                    Some((n, t)) => (splat(n), splat(t)),
                    None => (ld(&sc.eta[0], at), ld(&sc.eta[1], at)),
                };
                let overlap = ld(&sc.overlap, at);
                // The geometry, as in `wall_contacts`: the normal (0, -1, 0) or (0, 1, 0).
                let nrm = [splat(0.0), ld(&sc.normal, at), splat(0.0)];
                let l = sub(r, mul(splat(0.5), overlap));
                let uw = [ld(&sc.wall_speed, at), splat(0.0), splat(0.0)];
                let arm = scale(nrm, l);
                // SAFETY: as above.
                let rel = |v: &[[f64; 3]], w: &[[f64; 3]]| unsafe {
                    let i = ld_idx(&sc.i3, at);
                    sub3(uw, add3(gather3(v, i), cross(gather3(w, i), arm)))
                };
                let vch = rel(s.v, s.w);
                let vc = rel(s.vp, s.wp);
                // SAFETY: the offsets index `history` (the caller's promise).
                let xi = unsafe { gather3(history, ld_idx(&sc.h3, at)) };
                let (fn_, ft, xi) = law(k, nrm, overlap, vch, vc, eta, xi);
                // What `wall_contacts` adds to the totals.
                let fw = add3(scale(nrm, fn_), ft);
                let virial = mul(mul(splat(0.5), ld(&sc.d_y, at)), fw[0]);
                st3(xi, &mut sc.xi, at);
                st3(fw, &mut sc.fw, at);
                st3(scale(cross(nrm, ft), l), &mut sc.t, at);
                st(virial, &mut sc.virial, at);
            }
        }

        /// Every batch of the collected pairs: their histories after the step, forces,
        /// torques and virials into `sc` (`history` as before the step).
        ///
        /// # Safety
        /// The CPU has `$feature`; every offset in `sc` is that of an entry of the particle
        /// arrays of `s` (`i`, `j`, `i3`, `j3`) and of `history` (`p3`).
        #[target_feature(enable = $feature)]
        pub(super) unsafe fn batches(
            k: &Kernel,
            s: State<'_>,
            history: &[[f64; 3]],
            sc: &mut ContactScratch,
        ) {
            for at in (0..k.batches * LANES).step_by(W) {
                let (ri, rj) = if k.equal {
                    (splat(s.r[0]), splat(s.r[0]))
                } else {
                    let r = s.r.as_ptr();
                    // SAFETY: the indices are those of particles (the caller's promise).
                    unsafe {
                        (
                            ($gather)(r, ld_idx(&sc.i, at)),
                            ($gather)(r, ld_idx(&sc.j, at)),
                        )
                    }
                };
                let (eta_n, eta_t) = match k.uniform {
                    Some((n, t)) => (splat(n), splat(t)),
                    None => (ld(&sc.eta[0], at), ld(&sc.eta[1], at)),
                };
                let d = ld3(&sc.d, at);
                // The geometry, as in `pair_contacts`.
                let dist = sqrt(dot(d, d));
                let nrm = scale(d, div(splat(1.0), dist));
                let overlap = sub(add(ri, rj), dist);
                let half = mul(splat(0.5), overlap);
                let (li, lj) = (sub(ri, half), sub(rj, half));
                let ai = scale(nrm, li);
                // `-lj`, exactly.
                let aj = scale(nrm, mul(lj, splat(-1.0)));
                // SAFETY: as above.
                let rel = |v: &[[f64; 3]], w: &[[f64; 3]]| unsafe {
                    let (i, j) = (ld_idx(&sc.i3, at), ld_idx(&sc.j3, at));
                    let (vi, vj) = (gather3(v, i), gather3(v, j));
                    let (wi, wj) = (gather3(w, i), gather3(w, j));
                    sub3(add3(vj, cross(wj, aj)), add3(vi, cross(wi, ai)))
                };
                let vch = rel(s.v, s.w);
                let vc = rel(s.vp, s.wp);
                // SAFETY: the offsets index `history` (the caller's promise).
                let xi = unsafe { gather3(history, ld_idx(&sc.p3, at)) };
                let (fn_, ft, xi) = law(k, nrm, overlap, vch, vc, (eta_n, eta_t), xi);
                // What `pair_contacts` adds to the totals.
                let fj = add3(scale(nrm, fn_), ft);
                let virial = mul(splat(0.5), add(mul(d[0], fj[1]), mul(d[1], fj[0])));
                let tq = cross(nrm, ft);
                st3(xi, &mut sc.xi, at);
                st3(fj, &mut sc.fj, at);
                st3(scale(tq, li), &mut sc.ti, at);
                st3(scale(tq, lj), &mut sc.tj, at);
                st(virial, &mut sc.virial, at);
            }
        }
    };
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
    kernel!(
        "avx512f",
        8,
        __m512d,
        __mmask8,
        __m256i,
        set1 = _mm512_set1_pd,
        load = _mm512_loadu_pd,
        store = _mm512_storeu_pd,
        load_idx = |p: *const i32| _mm256_loadu_si256(p.cast()),
        gather = |base: *const f64, idx| _mm512_i32gather_pd::<8>(idx, base),
        add = _mm512_add_pd,
        sub = _mm512_sub_pd,
        mul = _mm512_mul_pd,
        div = _mm512_div_pd,
        sqrt = _mm512_sqrt_pd,
        abs = |a| _mm512_abs_pd(a),
        gt = |a, b| _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b),
        select = |c, a, b| _mm512_mask_blend_pd(c, b, a)
    );
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    kernel!(
        "avx2",
        4,
        __m256d,
        __m256d,
        __m128i,
        set1 = _mm256_set1_pd,
        load = _mm256_loadu_pd,
        store = _mm256_storeu_pd,
        load_idx = |p: *const i32| _mm_loadu_si128(p.cast()),
        gather = |base: *const f64, idx| _mm256_i32gather_pd::<8>(base, idx),
        add = _mm256_add_pd,
        sub = _mm256_sub_pd,
        mul = _mm256_mul_pd,
        div = _mm256_div_pd,
        sqrt = _mm256_sqrt_pd,
        abs = |a| _mm256_andnot_pd(_mm256_set1_pd(-0.0), a),
        gt = |a, b| _mm256_cmp_pd::<_CMP_GT_OQ>(a, b),
        select = |c, a, b| _mm256_blendv_pd(b, a, c)
    );
}
