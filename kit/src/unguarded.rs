//! The switch of the time-step bounds study (`slurry stress --bounds`): its scenes run past
//! the time-step bounds to find where the coupled run really becomes unstable or
//! inaccurate, so the refusals that guard every other run are skipped there: the plan's
//! (the fluid step against its bounds, the particle step against the contact spring's),
//! the particle solver's step check and the fluid's per-step CFL check. The suite sets it
//! on the runs it starts; it is not a setting of runs.

/// The environment variable: `1` skips the time-step refusals.
pub const ENV: &str = "SLURRY_STRESS_UNGUARDED_STEPS";

/// Whether this process runs a scene of the bounds study (the variable is `1`).
pub fn steps_unguarded() -> bool {
    std::env::var_os(ENV).is_some_and(|v| v == "1")
}
