//! Waiting for a message: spin briefly, then block on the iceoryx2 event.
//!
//! Measured on the 2-core machine (`docs/performance.md`): a blocking wake-up
//! costs ~80-120 µs per round trip (the VM's cross-CPU wake-up), busy polling
//! ~3 µs but burns the core the other solver needs. Spin-then-block gets the
//! busy-poll latency when the answer is quick and frees the core when it is not.

use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::Service;

use crate::error::LinkError;

/// How a receiver waits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WaitMode {
    /// Poll without ever blocking (lowest latency, burns a core).
    Busy,
    /// Block on the event at once.
    Block,
    /// Poll for the given time, then block.
    SpinThenBlock(Duration),
}

/// Waiting policy of an endpoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaitPolicy {
    /// How to wait.
    pub mode: WaitMode,
    /// Longest single block before the liveness check runs again (detection
    /// latency of a dead peer).
    pub check_every: Duration,
    /// Give up after this long without the awaited message (`None`: never,
    /// as long as the peers are alive).
    pub timeout: Option<Duration>,
}

impl Default for WaitPolicy {
    /// Spin 50 µs (about 15 exchanges' worth of busy-poll latency), then block;
    /// check liveness every 100 ms so a dead peer is reported well within 1 s.
    fn default() -> Self {
        Self {
            mode: WaitMode::SpinThenBlock(Duration::from_micros(50)),
            check_every: Duration::from_millis(100),
            timeout: None,
        }
    }
}

/// Waits until `poll` yields a value. Between blocking waits on `listener`
/// (woken by the sender's notification) `check` runs and may fail (dead peer,
/// termination request); the timeout of `policy` ends the wait.
pub fn wait_for<S: Service, T>(
    listener: &Listener<S>,
    policy: &WaitPolicy,
    poll: &mut dyn FnMut() -> Result<Option<T>, LinkError>,
    check: &mut dyn FnMut() -> Result<(), LinkError>,
) -> Result<T, LinkError> {
    let start = Instant::now();
    let spin = match policy.mode {
        WaitMode::Busy => Duration::MAX,
        WaitMode::Block => Duration::ZERO,
        WaitMode::SpinThenBlock(d) => d,
    };
    let mut last_check = start;
    loop {
        if let Some(v) = poll()? {
            return Ok(v);
        }
        let now = Instant::now();
        if now.duration_since(last_check) >= policy.check_every {
            check()?;
            last_check = now;
            if let Some(limit) = policy.timeout
                && now.duration_since(start) > limit
            {
                return Err(LinkError::Timeout {
                    what: "a message from a peer".into(),
                    seconds: limit.as_secs_f64(),
                });
            }
        }
        if now.duration_since(start) < spin {
            std::hint::spin_loop();
            continue;
        }
        // Notifications are latched by the event, so one sent between the
        // poll above and this wait is not lost: the wait returns at once.
        let remaining = policy
            .check_every
            .saturating_sub(now.duration_since(last_check));
        // An interrupted wait (a signal: Ctrl-C) is a wake-up like any
        // other: the check above sees the termination request next time.
        if listener
            .timed_wait(|_| {}, remaining.max(Duration::from_micros(100)))
            .is_err()
        {
            std::thread::sleep(Duration::from_micros(200));
            check()?;
        }
    }
}
