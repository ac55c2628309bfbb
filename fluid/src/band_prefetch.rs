//! The next fluid step's solid fraction, computed ahead on a thread of its own.
//!
//! In the parallel coupling scheme the particles' kinematics of step k arrive while the
//! fluid still computes step k (`docs/performance.md`, § The parallel scheme), and the bands
//! of step k+1 depend on those positions alone. [`BandPrefetch::launch`] hands them to a
//! background thread, which computes one sphere's band after another while the fluid
//! finishes its step and the particle solver waits for its next command. At step k+1
//! [`SolidFraction::compute_with`] takes the bands that are done and computes the others
//! itself, claiming spheres from the same queue, so it never waits for the thread.
//!
//! The thread runs at the lowest priority (`SCHED_IDLE`): it gets a core only when neither
//! solver wants one, so it does not delay either. A band is a function of its sphere alone,
//! so the bands are bitwise those of [`SolidFraction::compute`], whichever thread computed
//! which.
//!
//! The queue is lock-free for the fluid's thread: a claim is a compare-and-swap on one word
//! (generation, next sphere), a finished band is taken with `try_lock` (a band still being
//! computed, by a thread the scheduler has set aside, is computed again instead of waited
//! for), and the thread is woken with `unpark`.

use std::ops::Range;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering, fence};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;

use rayon::prelude::*;

use crate::hooks::StepHooks;
use crate::solid_fraction::{Band, BandGeometry, POLL_EVERY, SolidFraction, wrap};

/// The counters of [`BandPrefetch::stats`]: steps without a matching launch, spheres claimed
/// by the fluid's thread, bands taken from the prefetch thread, spheres computed by the
/// fluid's thread after the prefetch thread had claimed them (or a newer launch had replaced
/// them).
const MISSED: usize = 0;
const HERE: usize = 1;
const TAKEN: usize = 2;
const AGAIN: usize = 3;

/// A slot's generation when it holds no band of any launch.
const NONE: u64 = u64::MAX;

/// `claim` of [`Shared`]: the launch's generation in the high half, the next sphere to
/// claim in the low half.
fn pack(generation: u64, next: u64) -> u64 {
    (generation << 32) | next
}

fn unpack(claim: u64) -> (u64, u64) {
    (claim >> 32, claim & 0xffff_ffff)
}

/// One sphere's band computed ahead, and the launch it belongs to.
struct Slot {
    band: Band,
    generation: u64,
}

/// What the fluid's thread and the prefetch thread share.
struct Shared {
    geometry: BandGeometry,
    /// The largest radius the bands were sized for, m.
    max_radius: f64,
    /// [`pack`]ed (generation, next sphere): the queue.
    claim: AtomicU64,
    /// The launched spheres: wrapped centre (m) and radius (m), as `f64` bits, written by
    /// [`BandPrefetch::launch`] while no sphere can be claimed.
    spheres: Vec<[AtomicU64; 4]>,
    slots: Vec<Mutex<Slot>>,
    stop: AtomicBool,
    /// With kept bands ([`SolidFraction::set_refresh_distance`]): the distance, m, and the
    /// centre and radius each band was computed for as of the fluid's last step (f64
    /// bits), from which the thread skips the bands the next step will keep. Only a hint:
    /// the step takes a band computed here only for its sphere as it is.
    refresh: f64,
    kept_at: Vec<[AtomicU64; 4]>,
}

impl Shared {
    fn sphere(&self, p: usize) -> ([f64; 3], f64) {
        let b = self.spheres[p]
            .each_ref()
            .map(|x| f64::from_bits(x.load(Ordering::Relaxed)));
        ([b[0], b[1], b[2]], b[3])
    }

    /// Claims the next sphere of `generation` (any generation if `None`): its index and
    /// generation, or `None` when all are claimed (or the launch is another one).
    fn claim(&self, generation: Option<u64>) -> Option<(usize, u64)> {
        self.claim_up_to(generation, 1)
            .map(|(range, g)| (range.start, g))
    }

    /// Claims up to `most` of the next spheres of `generation` (any if `None`): their
    /// indices and the generation, or `None` as [`Self::claim`].
    fn claim_up_to(&self, generation: Option<u64>, most: u64) -> Option<(Range<usize>, u64)> {
        let n = self.spheres.len() as u64;
        let mut now = self.claim.load(Ordering::Acquire);
        loop {
            let (g, next) = unpack(now);
            if next >= n || generation.is_some_and(|want| want != g) {
                return None;
            }
            let end = next + most.min(n - next);
            match self.claim.compare_exchange_weak(
                now,
                pack(g, end),
                Ordering::AcqRel,
                Ordering::Acquire,
            ) {
                Ok(_) => return Some((next as usize..end as usize, g)),
                Err(actual) => now = actual,
            }
        }
    }

    fn generation(&self) -> u64 {
        unpack(self.claim.load(Ordering::Acquire)).0
    }

    /// The prefetch thread: claims spheres and computes their bands until stopped.
    fn work(&self, lowest: bool) {
        if lowest {
            lowest_priority();
        }
        while !self.stop.load(Ordering::Acquire) {
            let Some((p, generation)) = self.claim(None) else {
                // Polling here at `SCHED_IDLE` instead (it takes only a core nobody wants)
                // saved nothing measurable: 3.66-4.07 s against 3.73-3.83 s.
                std::thread::park();
                continue;
            };
            self.compute(p, generation);
        }
    }

    /// Computes the band of sphere `p`, claimed for launch `generation`, into its slot
    /// (with kept bands only if the next step will compute it again).
    fn compute(&self, p: usize, generation: u64) {
        let (centre, radius) = self.sphere(p);
        if self.refresh > 0.0 {
            let b = self.kept_at[p]
                .each_ref()
                .map(|x| f64::from_bits(x.load(Ordering::Relaxed)));
            let (grid, periodic) = (self.geometry.grid(), self.geometry.periodic());
            let done = ([b[0], b[1], b[2]], b[3]);
            if SolidFraction::keeps(grid, periodic, self.refresh, (centre, radius), done) {
                return;
            }
        }
        // The fluid's thread takes a slot only with `try_lock`, and only after it has
        // claimed every sphere: it does not hold this one long.
        let mut slot = lock(&self.slots[p]);
        slot.generation = NONE;
        slot.band.compute(&self.geometry, centre, radius);
        // A launch since the claim may have changed the sphere as it was read (the loads of
        // the sphere must not pass the check of the generation: a seqlock's read side).
        fence(Ordering::Acquire);
        if unpack(self.claim.load(Ordering::Relaxed)).0 == generation {
            slot.generation = generation;
        }
    }
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// Puts the calling thread at `SCHED_IDLE`, the policy that runs only when nothing else
/// wants the core (nice 19 where that is refused).
fn lowest_priority() {
    // SAFETY: plain system calls on the calling thread (pid 0) with a valid parameter.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        if libc::sched_setscheduler(0, libc::SCHED_IDLE, &param) != 0 {
            libc::setpriority(libc::PRIO_PROCESS, 0, 19);
        }
    }
}

/// The next step's bands, computed ahead on a thread of the lowest priority (module docs).
pub struct BandPrefetch {
    shared: Arc<Shared>,
    worker: Option<JoinHandle<()>>,
    /// Which spheres the fluid's thread claimed in [`SolidFraction::compute_with`].
    mine: Mutex<Vec<bool>>,
    /// Whether the last launch was used (or there was none).
    used: AtomicBool,
    /// [`Self::stats`], indexed by [`MISSED`], [`HERE`], [`TAKEN`], [`AGAIN`].
    stats: [AtomicU64; 4],
}

impl std::fmt::Debug for BandPrefetch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BandPrefetch")
            .field("spheres", &self.shared.spheres.len())
            .field("generation", &self.shared.generation())
            .finish()
    }
}

/// The hooks of a coupled step with bands computed ahead ([`StepHooks`]): `poll` between
/// the stages (it looks for the particles' next positions and launches their bands), the
/// solid fraction from the bands done ([`SolidFraction::compute_with`]), the momentum sums in
/// blocks of [`MOMENT_BLOCK`] spheres with `poll` before each. Bitwise the plain step.
pub struct PrefetchHooks<'a, F: FnMut()> {
    /// The bands computed ahead.
    pub prefetch: &'a BandPrefetch,
    /// Called between the stages.
    pub poll: F,
}

/// Spheres per block of the momentum sums at the end of a step with a prefetch, between two
/// polls (~20 µs on the development VM): the particles' next kinematics often arrive about
/// then, and the sooner they are taken the longer the prefetch thread has for them.
pub const MOMENT_BLOCK: usize = 16;

impl<F: FnMut()> StepHooks for PrefetchHooks<'_, F> {
    fn between_stages(&mut self) {
        (self.poll)();
    }

    fn solid_fraction(&mut self, fraction: &mut SolidFraction) {
        fraction.compute_with(self.prefetch, &mut self.poll);
    }

    fn moment_block(&self) -> Option<usize> {
        Some(MOMENT_BLOCK)
    }
}

impl BandPrefetch {
    /// A prefetch for the bands of `fraction` (its spheres, grid and sub-samples), with its
    /// thread started; storage allocated here, none after.
    pub fn new(fraction: &SolidFraction) -> std::io::Result<Self> {
        Self::with_priority(fraction, true)
    }

    /// [`Self::new`], its thread at the lowest priority or (tests, which must not wait on
    /// a starved thread) at the default one.
    fn with_priority(fraction: &SolidFraction, lowest: bool) -> std::io::Result<Self> {
        let mut prefetch = Self::without_thread(fraction);
        let shared = Arc::clone(&prefetch.shared);
        prefetch.worker = Some(
            std::thread::Builder::new()
                .name("fluid-bands".into())
                .spawn(move || shared.work(lowest))?,
        );
        Ok(prefetch)
    }

    /// The queue and storage alone (tests play the thread's part).
    fn without_thread(fraction: &SolidFraction) -> Self {
        let count = fraction.count();
        let shared = Arc::new(Shared {
            geometry: fraction.geometry(),
            max_radius: fraction.max_radius(),
            claim: AtomicU64::new(pack(0, count as u64)),
            spheres: (0..count)
                .map(|_| [0; 4].map(|_| AtomicU64::new(0)))
                .collect(),
            slots: (0..count)
                .map(|_| {
                    Mutex::new(Slot {
                        band: fraction.new_band(),
                        generation: NONE,
                    })
                })
                .collect(),
            stop: AtomicBool::new(false),
            refresh: fraction.refresh_distance(),
            kept_at: (0..count)
                .map(|_| [f64::NAN; 4].map(|x| AtomicU64::new(x.to_bits())))
                .collect(),
        });
        Self {
            shared,
            worker: None,
            mine: Mutex::new(vec![false; count]),
            used: AtomicBool::new(true),
            stats: [0; 4].map(|_| AtomicU64::new(0)),
        }
    }

    /// Starts the bands of the spheres `(centre (m), radius (m))` (centres in any periodic
    /// image, wrapped as [`crate::Kajishima2001Ibm`] wraps them), one per sphere; those of
    /// an earlier launch not yet taken are dropped. Spheres the step would refuse (another
    /// count, a centre not finite, a radius outside (0, the largest]) are not launched: the
    /// step that uses them reports the error.
    pub fn launch(&self, spheres: impl ExactSizeIterator<Item = ([f64; 3], f64)> + Clone) {
        let s = &self.shared;
        let n = s.spheres.len() as u64;
        let max = s.max_radius * (1.0 + 1e-12);
        if spheres.len() as u64 != n
            || !spheres
                .clone()
                .all(|(c, a)| c.iter().all(|x| x.is_finite()) && a > 0.0 && a <= max)
        {
            return;
        }
        let generation = (s.generation() + 1) & 0xffff_ffff;
        // No sphere can be claimed while they are written, and a band computed from a
        // sphere being written is not kept (the fence keeps the writes after this store:
        // a seqlock's write side).
        s.claim.store(pack(generation, n), Ordering::Relaxed);
        fence(Ordering::Release);
        let periodic = s.geometry.periodic();
        for (slot, (centre, radius)) in s.spheres.iter().zip(spheres) {
            let c = wrap(centre, s.geometry.grid(), periodic);
            for (x, v) in slot.iter().zip([c[0], c[1], c[2], radius]) {
                x.store(v.to_bits(), Ordering::Relaxed);
            }
        }
        self.used.store(false, Ordering::Relaxed);
        s.claim.store(pack(generation, 0), Ordering::Release);
        if let Some(w) = &self.worker {
            w.thread().unpark();
        }
    }
}

impl BandPrefetch {
    /// Counts: steps without a matching launch, spheres claimed by the fluid's thread,
    /// taken from the prefetch thread, computed by the fluid's thread after the prefetch
    /// thread had claimed them (or a newer launch had replaced them).
    pub fn stats(&self) -> [u64; 4] {
        self.stats.each_ref().map(|x| x.load(Ordering::Relaxed))
    }

    fn count(&self, what: usize, n: usize) {
        self.stats[what].fetch_add(n as u64, Ordering::Relaxed);
    }
}

impl Drop for BandPrefetch {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        if let Some(w) = self.worker.take() {
            w.thread().unpark();
            let _ = w.join();
        }
    }
}

impl SolidFraction {
    /// [`Self::compute`], taking the bands `prefetch` has computed ahead if its last launch
    /// holds exactly the spheres of the last [`Self::set_spheres`] (bitwise): the spheres
    /// not yet done are claimed and computed on this thread, one after another, while the
    /// prefetch thread goes on with the others. Otherwise as [`Self::compute`].
    /// `between` is called after every few spheres (it may launch the next step's bands:
    /// the prefetch thread then turns to those, and this thread finishes these alone).
    /// With a refresh distance ([`Self::set_refresh_distance`]) only the bands the step
    /// computes again are taken or computed.
    pub fn compute_with(&mut self, prefetch: &BandPrefetch, between: &mut dyn FnMut()) {
        if self.refresh_distance() > 0.0 {
            self.compute_kept_with(prefetch, between);
            return;
        }
        let s = &prefetch.shared;
        let generation = s.generation();
        if self.launched(prefetch) {
            prefetch.used.store(true, Ordering::Relaxed);
        } else {
            prefetch.count(MISSED, 1);
            self.compute();
            return;
        }
        let geometry = &s.geometry;
        let mut mine = lock(&prefetch.mine);
        mine.fill(false);
        if rayon::current_num_threads() > 1 {
            // A pool of several threads (a machine of more than two cores): the rest at
            // once, over the pool, as `compute` does.
            let rest = s
                .claim_up_to(Some(generation), u64::MAX)
                .map_or(0..0, |(range, _)| range);
            mine[rest.clone()].fill(true);
            prefetch.count(HERE, rest.len());
            let spheres = &self.spheres[rest.clone()];
            self.bands[rest]
                .par_iter_mut()
                .zip(spheres)
                .for_each(|(band, &(c, a))| band.compute(geometry, c, a));
            between();
        } else {
            let mut claimed = 0;
            while let Some((p, _)) = s.claim(Some(generation)) {
                let (c, a) = self.spheres[p];
                self.bands[p].compute(geometry, c, a);
                mine[p] = true;
                prefetch.count(HERE, 1);
                claimed += 1;
                if claimed % POLL_EVERY == 0 {
                    between();
                }
            }
        }
        for p in 0..self.bands.len() {
            if mine[p] {
                continue;
            }
            match s.slots[p].try_lock() {
                Ok(mut slot) if slot.generation == generation => {
                    std::mem::swap(&mut slot.band, &mut self.bands[p]);
                    slot.generation = NONE;
                    prefetch.count(TAKEN, 1);
                }
                // Still being computed, claimed and not yet started, or left when a newer
                // launch came: here.
                _ => {
                    let (c, a) = self.spheres[p];
                    self.bands[p].compute(geometry, c, a);
                    prefetch.count(AGAIN, 1);
                }
            }
        }
    }

    /// Whether the last launch of `prefetch`, not yet used, holds exactly the spheres of the
    /// last [`Self::set_spheres`] (bitwise). A launch for other positions is kept: it is the
    /// next step's when the particles were done before this step got here.
    fn launched(&self, prefetch: &BandPrefetch) -> bool {
        let s = &prefetch.shared;
        !prefetch.used.load(Ordering::Relaxed)
            && s.spheres.len() == self.spheres.len()
            && self.spheres.iter().enumerate().all(|(p, &(c, a))| {
                let (lc, la) = s.sphere(p);
                c.map(f64::to_bits) == lc.map(f64::to_bits) && a.to_bits() == la.to_bits()
            })
    }

    /// [`Self::compute_with`] with kept bands: of the bands the step computes again, those
    /// the prefetch thread has done for the launched spheres are taken, the others computed
    /// here ([`Self::compute_kept`]); then the bands' centres are handed to the thread for
    /// its next launch.
    fn compute_kept_with(&mut self, prefetch: &BandPrefetch, between: &mut dyn FnMut()) {
        let s = &prefetch.shared;
        let generation = s.generation();
        if self.launched(prefetch) {
            prefetch.used.store(true, Ordering::Relaxed);
            // The spheres the thread has not claimed are this thread's.
            let mut mine = lock(&prefetch.mine);
            mine.fill(false);
            if let Some((rest, _)) = s.claim_up_to(Some(generation), u64::MAX) {
                mine[rest].fill(true);
            }
            self.compute_kept(
                |p, band| {
                    if mine[p] {
                        prefetch.count(HERE, 1);
                        return false;
                    }
                    match s.slots[p].try_lock() {
                        Ok(mut slot) if slot.generation == generation => {
                            std::mem::swap(&mut slot.band, band);
                            slot.generation = NONE;
                            prefetch.count(TAKEN, 1);
                            true
                        }
                        // Still being computed, or skipped by a stale hint: here.
                        _ => {
                            prefetch.count(AGAIN, 1);
                            false
                        }
                    }
                },
                between,
            );
        } else {
            prefetch.count(MISSED, 1);
            self.compute_kept(|_, _| false, between);
        }
        for (at, &(c, a)) in s.kept_at.iter().zip(self.computed()) {
            for (x, v) in at.iter().zip([c[0], c[1], c[2], a]) {
                x.store(v.to_bits(), Ordering::Relaxed);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    use super::*;
    use crate::BandPoint;
    use crate::grid::Grid;

    /// 30 spheres of radius 0.07 m in a periodic 1 m box of 20^3 cells (d/h = 2.8), some
    /// across the boundary, moved by `shift` (m) in x; 4 sub-samples.
    fn spheres(shift: f64) -> Vec<([f64; 3], f64)> {
        (0..30)
            .map(|i| {
                let t = i as f64;
                let c = [0.033 * t + shift, 0.61 * t, 0.37 * t + 0.02].map(|x| x.rem_euclid(1.0));
                (c, 0.07)
            })
            .collect()
    }

    fn fraction() -> SolidFraction {
        SolidFraction::new(&Grid::new([1.0; 3], [20; 3]), true, 30, 0.07, 4).unwrap()
    }

    fn bands(f: &SolidFraction) -> Vec<Vec<BandPoint>> {
        (0..f.count()).map(|p| f.points(p).to_vec()).collect()
    }

    fn direct(s: &[([f64; 3], f64)]) -> Vec<Vec<BandPoint>> {
        let mut f = fraction();
        f.update(s.iter().copied()).unwrap();
        bands(&f)
    }

    /// Runs `case` in a pool of one thread (the 2-core fluid's: spheres claimed one by one)
    /// and of two (the rest at once, over the pool).
    fn in_pools(case: fn()) {
        for threads in [1, 2] {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(case);
        }
    }

    fn wait_until(what: &str, done: impl Fn() -> bool) {
        let start = Instant::now();
        while !done() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "{what}: timed out"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Whichever thread computed a band, and whether a launch matched or not, the bands are
    /// those computed directly, point for point.
    #[test]
    fn prefetched_bands_equal_the_direct_ones() {
        in_pools(prefetched_bands_equal_the_direct_ones_case);
    }

    fn prefetched_bands_equal_the_direct_ones_case() {
        let mut f = fraction();
        let prefetch = BandPrefetch::with_priority(&f, false).unwrap();
        for round in 0..6 {
            let s = spheres(0.011 * round as f64);
            prefetch.launch(s.iter().copied());
            match round % 3 {
                // All done by the prefetch thread.
                0 => wait_until("the launch", || {
                    let g = prefetch.shared.generation();
                    (0..s.len()).all(|p| lock(&prefetch.shared.slots[p]).generation == g)
                }),
                // Some, or none, done: the rest claimed here.
                1 => {}
                _ => std::thread::sleep(Duration::from_micros(200)),
            }
            f.set_spheres(s.iter().copied()).unwrap();
            f.compute_with(&prefetch, &mut || {});
            assert_eq!(bands(&f), direct(&s), "round {round}");
        }
        let [missed, here, taken, _] = prefetch.stats();
        assert_eq!(missed, 0);
        assert!(taken >= 60, "the thread computed {taken} bands");
        assert_eq!(here + taken + prefetch.stats()[3], 6 * 30);
        // A launch for other positions is not used...
        prefetch.launch(spheres(0.5).into_iter());
        let s = spheres(0.25);
        f.set_spheres(s.iter().copied()).unwrap();
        f.compute_with(&prefetch, &mut || {});
        assert_eq!(bands(&f), direct(&s));
        assert_eq!(prefetch.stats()[0], 1);
        // ... but kept: it is the next step's when it came early.
        let next = spheres(0.5);
        f.set_spheres(next.iter().copied()).unwrap();
        f.compute_with(&prefetch, &mut || {});
        assert_eq!(bands(&f), direct(&next));
        assert_eq!(prefetch.stats()[0], 1);
        // No launch since the last step: not used.
        f.compute_with(&prefetch, &mut || {});
        assert_eq!(bands(&f), direct(&next));
        assert_eq!(prefetch.stats()[0], 2);
    }

    /// With kept bands the step computes again only the bands of the spheres that moved
    /// past the refresh distance: those the thread computed for the launch are taken, the
    /// others computed here, and the bands, their coverage and shared points are those of a
    /// fraction computing them itself, whichever thread computed which.
    #[test]
    fn kept_bands_computed_ahead_equal_those_computed_in_the_step() {
        in_pools(kept_bands_computed_ahead_case);
    }

    fn kept_bands_computed_ahead_case() {
        // h = 0.05 m: 0.08 cells.
        let refresh = 0.004;
        let mut f = fraction();
        f.set_refresh_distance(refresh);
        let mut plain = fraction();
        plain.set_refresh_distance(refresh);
        let prefetch = BandPrefetch::with_priority(&f, false).unwrap();
        let mut recomputed = 0;
        for round in 0..12 {
            // Sphere p moves 0 .. 0.0045 m a round: some bands kept, some computed again.
            let s: Vec<_> = spheres(0.0)
                .into_iter()
                .enumerate()
                .map(|(p, (c, a))| {
                    let x = c[0] + 0.0015 * (round * (p % 4)) as f64;
                    ([x.rem_euclid(1.0), c[1], c[2]], a)
                })
                .collect();
            prefetch.launch(s.iter().copied());
            if round % 2 == 0 {
                // The thread done with every sphere it takes.
                let n = s.len() as u64;
                wait_until("the launch", || {
                    unpack(prefetch.shared.claim.load(Ordering::Acquire)).1 >= n
                });
                for slot in &prefetch.shared.slots {
                    drop(lock(slot));
                }
            }
            f.set_spheres(s.iter().copied()).unwrap();
            f.compute_with(&prefetch, &mut || {});
            let before = plain.computed_for();
            plain.update(s.iter().copied()).unwrap();
            recomputed += before
                .iter()
                .zip(plain.computed_for())
                .filter(|(a, b)| a.map(f64::to_bits) != b.map(f64::to_bits))
                .count();
            assert_eq!(bands(&f), bands(&plain), "round {round}");
            for c in 0..3 {
                assert_eq!(f.coverage(c), plain.coverage(c), "round {round}");
                for p in 0..s.len() {
                    assert_eq!(f.shared_points(p, c), plain.shared_points(p, c));
                }
            }
        }
        let [missed, here, taken, again] = prefetch.stats();
        assert_eq!(missed, 0);
        assert!(taken > 0, "no band taken from the thread");
        assert!(recomputed < 12 * 30, "every band computed again: none kept");
        assert_eq!(here + taken + again, recomputed as u64);
    }

    /// Spheres the step would refuse are not launched: a radius above the largest, a
    /// centre not finite, another count.
    #[test]
    fn spheres_the_step_refuses_are_not_launched() {
        let f = fraction();
        let prefetch = BandPrefetch::without_thread(&f);
        let g = prefetch.shared.generation();
        let mut s = spheres(0.0);
        s[4].1 = 1e300;
        prefetch.launch(s.iter().copied());
        s[4].1 = 0.07;
        s[7].0[1] = f64::NAN;
        prefetch.launch(s.iter().copied());
        prefetch.launch(spheres(0.0)[..29].iter().copied());
        assert_eq!(prefetch.shared.generation(), g);
        prefetch.launch(spheres(0.0).into_iter());
        assert_eq!(prefetch.shared.generation(), g + 1);
    }

    /// A band the prefetch thread still holds is computed again here, not waited for; a
    /// launch from the `between` hook (the next step's positions) leaves this step's bands
    /// exact and is used by the next step.
    #[test]
    fn a_band_held_by_the_thread_is_computed_again_and_a_launch_midway_is_kept() {
        in_pools(held_band_case);
    }

    fn held_band_case() {
        let mut f = fraction();
        let prefetch = BandPrefetch::with_priority(&f, false).unwrap();
        let s = spheres(0.0);
        let held = 3;
        let guard = lock(&prefetch.shared.slots[held]);
        prefetch.launch(s.iter().copied());
        // The thread computes 0, 1, 2, then waits for slot 3, which this thread holds.
        wait_until("the thread at slot 3", || {
            unpack(prefetch.shared.claim.load(Ordering::Acquire)).1 > held as u64
        });
        f.set_spheres(s.iter().copied()).unwrap();
        let next = spheres(0.02);
        let mut launched = false;
        f.compute_with(&prefetch, &mut || {
            if !launched {
                prefetch.launch(next.iter().copied());
                launched = true;
            }
        });
        assert!(launched);
        assert_eq!(bands(&f), direct(&s));
        assert!(prefetch.stats()[3] >= 1, "{:?}", prefetch.stats());
        drop(guard);
        f.set_spheres(next.iter().copied()).unwrap();
        f.compute_with(&prefetch, &mut || {});
        assert_eq!(bands(&f), direct(&next));
        assert_eq!(prefetch.stats()[0], 0, "{:?}", prefetch.stats());
    }

    /// Bands the thread computed for a launch that was never used are not taken for the
    /// next one, even for a sphere the thread has claimed but not yet started (its slot
    /// still holds the old band). This test plays the thread's part itself.
    #[test]
    fn bands_of_an_unused_launch_are_not_taken() {
        in_pools(unused_launch_case);
    }

    fn unused_launch_case() {
        let mut f = fraction();
        let prefetch = BandPrefetch::without_thread(&f);
        let sh = &prefetch.shared;
        prefetch.launch(spheres(0.3).into_iter());
        while let Some((p, g)) = sh.claim(None) {
            sh.compute(p, g);
        }
        let s = spheres(0.0);
        prefetch.launch(s.iter().copied());
        let (first, g) = sh.claim(None).unwrap();
        sh.compute(first, g);
        // Claimed, not started.
        let _ = sh.claim(None).unwrap();
        f.set_spheres(s.iter().copied()).unwrap();
        f.compute_with(&prefetch, &mut || {});
        assert_eq!(bands(&f), direct(&s));
        assert_eq!(prefetch.stats(), [0, 28, 1, 1]);
    }
}
