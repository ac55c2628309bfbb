//! A crew of threads for the particle stages of one [`crate::DemSolver::advance`] call: the
//! caller and its helpers run each parallel stage together, one share each.
//!
//! Why not a pool that sleeps between stages: a particle step takes ~80 µs, and waking a
//! sleeping thread on a virtual machine costs tens of µs (docs/performance.md), so the
//! helpers of a pool arrive when the stage is half over. The crew's helpers exist only while
//! `advance` runs (started and joined once per call, which a coupled run makes once per
//! fluid step), and wait for the next stage by polling, yielding the core after a short
//! spin, so a helper that the system has descheduled costs a time slice, not a deadlock.
//! A panic in a stage, on the caller or a helper, is carried to the caller once every
//! helper has left the stage, and stops the helpers.

use std::cell::UnsafeCell;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// A stage's work: called once with each share index 0..threads.
pub(crate) type Job<'a> = &'a (dyn Fn(usize) + Sync);

/// The stage in hand, shared with the helpers.
struct Slot(UnsafeCell<Option<Job<'static>>>);

// SAFETY: the slot is written by the caller only while no helper reads it (before a stage
// is announced by `epoch`, and after every helper has reported it done through
// `remaining`); the helpers read it only between those two points.
unsafe impl Sync for Slot {}

/// The shared state of a crew.
pub(crate) struct Crew {
    threads: usize,
    /// Counts the stages announced; a helper starts a stage when it changes.
    epoch: AtomicU64,
    /// Helpers still running the stage in hand.
    remaining: AtomicUsize,
    stop: AtomicBool,
    /// Set by a helper whose share of a stage panicked.
    panicked: AtomicBool,
    job: Slot,
}

/// Stops the helpers when dropped, also while a panic unwinds.
struct StopOnDrop<'a>(&'a Crew);

impl Drop for StopOnDrop<'_> {
    fn drop(&mut self) {
        self.0.stop.store(true, Ordering::Release);
        self.0.epoch.fetch_add(1, Ordering::Release);
    }
}

impl Crew {
    /// Runs `body` with a crew of `threads` (the caller and `threads - 1` helpers, scoped
    /// to this call).
    pub(crate) fn with<R>(threads: usize, body: impl FnOnce(&Crew) -> R) -> R {
        let crew = Crew {
            threads,
            epoch: AtomicU64::new(0),
            remaining: AtomicUsize::new(0),
            stop: AtomicBool::new(false),
            panicked: AtomicBool::new(false),
            job: Slot(UnsafeCell::new(None)),
        };
        std::thread::scope(|scope| {
            let _stop = StopOnDrop(&crew);
            for k in 1..threads {
                let crew = &crew;
                std::thread::Builder::new()
                    .name(format!("dem-{k}"))
                    .spawn_scoped(scope, move || crew.serve(k))
                    .expect("start a particle solver thread");
            }
            body(&crew)
        })
    }

    /// Threads of the crew, the caller included.
    pub(crate) fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `job(k)` for every share k, share 0 on the calling thread, and returns when all
    /// are done.
    pub(crate) fn run(&self, job: Job<'_>) {
        // SAFETY: no helper reads the slot now (the previous stage has been reported done,
        // or there was none); the reference outlives its use, since this call returns only
        // after every helper has reported this stage done, and the slot is cleared then.
        unsafe {
            *self.job.0.get() = Some(std::mem::transmute::<Job<'_>, Job<'static>>(job));
        }
        self.remaining.store(self.threads - 1, Ordering::Relaxed);
        self.epoch.fetch_add(1, Ordering::Release);
        let own = catch_unwind(AssertUnwindSafe(|| job(0)));
        // The helpers may still read what the job borrows: wait for them, also when share 0
        // panicked.
        wait_until(|| self.remaining.load(Ordering::Acquire) == 0);
        // SAFETY: every helper is done with the stage.
        unsafe {
            *self.job.0.get() = None;
        }
        if let Err(panic) = own {
            resume_unwind(panic);
        }
        if self.panicked.load(Ordering::Acquire) {
            panic!("a particle solver thread panicked in a parallel stage");
        }
    }

    /// A helper's loop: the stages as they are announced, share `k` of each, until stopped.
    fn serve(&self, k: usize) {
        let mut seen = 0;
        loop {
            wait_until(|| self.epoch.load(Ordering::Acquire) != seen);
            seen = self.epoch.load(Ordering::Acquire);
            if self.stop.load(Ordering::Acquire) {
                return;
            }
            // SAFETY: the stage was announced (epoch) and is not yet reported done by this
            // helper, so the caller keeps the slot and the job alive.
            let job = unsafe { (*self.job.0.get()).expect("an announced stage") };
            if catch_unwind(AssertUnwindSafe(|| job(k))).is_err() {
                self.panicked.store(true, Ordering::Release);
            }
            self.remaining.fetch_sub(1, Ordering::Release);
        }
    }
}

/// Polls `ready` until it holds: a short spin, then yielding the core between polls.
pub(crate) fn wait_until(ready: impl Fn() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        if spins < 1 << 12 {
            spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every share of every stage runs once, on its own thread.
    #[test]
    fn each_share_runs_once_a_stage() {
        let counts: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
        Crew::with(3, |crew| {
            for _ in 0..1000 {
                crew.run(&|k| {
                    counts[k].fetch_add(1, Ordering::Relaxed);
                });
            }
        });
        for c in &counts {
            assert_eq!(c.load(Ordering::Relaxed), 1000);
        }
    }

    /// A panic in a share, a helper's or the caller's, reaches the caller of `with` (no
    /// hang), after every helper has left the stage.
    #[test]
    fn a_panicking_share_reaches_the_caller() {
        for bad in [0, 2] {
            let r = catch_unwind(|| {
                Crew::with(3, |crew| {
                    crew.run(&|k| {
                        if k == bad {
                            panic!("share {k}");
                        }
                    });
                })
            });
            assert!(r.is_err(), "share {bad}");
        }
    }
}
