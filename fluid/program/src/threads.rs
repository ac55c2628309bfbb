//! The fluid program's thread rules in a coupled run, apart from the adapter: whether the
//! bands are computed ahead and the pool leaves a core to the particle solver (a rule
//! measured on the development VM, with every band computed at every step and with kept
//! bands; `SLURRY_BAND_PREFETCH=on|off` overrides it, `docs/debugging.md`),
//! and the main thread as worker 0 of the pool. None of it changes a
//! result: the prefetch's hooks give the plain step's bits (`fluid/tests/ibm_hooks.rs`).

use std::sync::OnceLock;
use std::thread::ThreadId;

use fluid::{BandLead, BandPrefetch};
use slurry_protocol::messages::ParticleKinematics;
use slurry_scene::config::{Config, Scheme};
use slurry_scene::plan::Plan;

/// Whether the bands are computed ahead ([`BandPrefetch`]), and the fluid's pool leaves a
/// core to the particle solver: with the parallel scheme, where the particle solver holds
/// a core for a good part of each fluid step, its particles times sub-steps at least a
/// tenth of the fluid's cells. There the fluid's second thread stalls behind it anyway
/// (its parallel loops wait for a worker the particle solver has displaced), and the
/// prefetch thread takes that core while the particle solver waits. Where the particle
/// solver is light (ethylene glycol, n = 9) the fluid keeps every core and its bands in
/// its parallel loops. Measured on the development VM (`docs/performance.md`, § The
/// parallel scheme): `fig6_dispersed` (ratio 1.35) and `sec44_aggregates_3um` (0.54) faster,
/// the quickstart (0.02) slower with it.
pub(crate) fn prefetch_pays(config: &Config, particles: usize) -> bool {
    let Ok(plan) = Plan::new(config) else {
        return false;
    };
    let cells: usize = config.domain.cells.iter().product();
    config.coupling.scheme == Scheme::Parallel
        && particles as f64 * plan.subcycles as f64 >= 0.1 * cells as f64
}

/// Starts the bands of the particles' kinematics `next` on the prefetch thread, where the
/// immersed boundary computes them (`lead`).
pub(crate) fn launch(prefetch: &BandPrefetch, lead: BandLead, next: &[ParticleKinematics]) {
    prefetch.launch(
        next.iter()
            .map(|k| (lead.centre(k.position, k.velocity), k.radius)),
    );
}

/// The thread [`use_main_thread_in_pool`] marked.
static MAIN_THREAD: OnceLock<ThreadId> = OnceLock::new();

/// Marks the calling thread (the `fluid` program's main thread, which serves the protocol)
/// as the one that becomes worker 0 of the global rayon pool when the run is set up: the
/// step then runs on it, with its parallel loops started from a worker, and it polls the
/// link between its stages. Call before any parallel work.
pub fn use_main_thread_in_pool() {
    let _ = MAIN_THREAD.set(std::thread::current().id());
}

/// Builds the global rayon pool of `threads` workers (0: rayon's default, the cores or
/// `RAYON_NUM_THREADS`) with the calling thread as worker 0, if it is the thread
/// [`use_main_thread_in_pool`] marked and no pool exists yet; otherwise nothing.
pub(crate) fn join_pool(threads: usize) {
    if MAIN_THREAD.get() == Some(&std::thread::current().id())
        && rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .use_current_thread()
            .build_global()
            .is_err()
    {
        eprintln!(
            "fluid: the rayon pool existed before the handshake: the step is handed to it, \
             without polling for the particles' next positions while it runs"
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn shipped(name: &str, scheme: &str) -> Config {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../configs")
            .join(name);
        Config::load(&path, &[format!("coupling.scheme=\"{scheme}\"")]).unwrap()
    }

    /// The rule of the bands computed ahead on the shipped scenes: on for the water scenes
    /// with the parallel scheme (particles × sub-steps / cells 1.35 and 0.54), off for the
    /// quickstart's ethylene glycol (0.02), where it made the parallel run slower, and off
    /// with the serial scheme.
    #[test]
    fn the_prefetch_is_on_where_the_particle_solver_is_busy() {
        for (name, particles, on) in [
            ("fig6_dispersed_3um.toml", 82, true),
            ("sec44_aggregates_3um.toml", 33, true),
            ("quickstart.toml", 33, false),
        ] {
            assert_eq!(
                prefetch_pays(&shipped(name, "parallel"), particles),
                on,
                "{name}"
            );
            assert!(
                !prefetch_pays(&shipped(name, "serial"), particles),
                "{name}"
            );
        }
    }
}
