//! The log of a solver program (its stderr, which `slurry run` writes to `DIR/dem.log` or
//! `DIR/fluid.log`): the settings the solver resolved at its handshake, then a line of
//! step statistics every so often (wall-clock paced, so a fast run writes a few lines and
//! a long one one every [`StepLog::EVERY`]).

use std::time::{Duration, Instant};

/// When the next statistics line is due, and what the steps cost since the last.
#[derive(Debug)]
pub struct StepLog {
    name: &'static str,
    last: Instant,
    steps_since: u64,
    compute_since: Duration,
}

impl StepLog {
    /// Wall-clock time between statistics lines.
    pub const EVERY: Duration = Duration::from_secs(10);

    /// The log of the solver `name` (the prefix of its lines).
    pub fn new(name: &'static str) -> Self {
        Self {
            name,
            last: Instant::now(),
            steps_since: 0,
            compute_since: Duration::ZERO,
        }
    }

    /// A line of the solver's prefix and `text`, now.
    pub fn line(&self, text: &str) {
        eprintln!("{}: {text}", self.name);
    }

    /// Counts one step that computed for `compute`; true when a statistics line is due
    /// (every [`Self::EVERY`], and at `last_step`).
    pub fn step(&mut self, compute: Duration, last_step: bool) -> bool {
        self.steps_since += 1;
        self.compute_since += compute;
        last_step || self.last.elapsed() >= Self::EVERY
    }

    /// The mean compute time per step since the last line, s, and starts a new interval.
    pub fn take_mean_step_s(&mut self) -> f64 {
        let mean = self.compute_since.as_secs_f64() / self.steps_since.max(1) as f64;
        self.last = Instant::now();
        self.steps_since = 0;
        self.compute_since = Duration::ZERO;
        mean
    }
}
