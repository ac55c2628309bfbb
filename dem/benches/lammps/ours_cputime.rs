//! Not a cargo target (cargo only auto-discovers benches/*.rs and benches/*/main.rs).
//! The dem bench scene (copied from ../step.rs) timed like the LAMMPS runs: after 200 warm-up
//! steps, REPS runs of `steps` steps each, reporting wall time and this thread's CPU time
//! (/proc/thread-self/schedstat, ns) per particle-step, so that a loaded machine (time-slicing)
//! can be factored out. Build against the rlib of the bench build, e.g.:
//!   rustc --edition 2024 -C opt-level=3 ours_cputime.rs -o /tmp/ours_cputime \
//!     --extern dem=$(ls /work/target-lammps/release/deps/libdem-*.rlib) \
//!     -L dependency=/work/target-lammps/release/deps -L native=/usr/lib/x86_64-linux-gnu/hdf5/serial
//!   /tmp/ours_cputime [REPS=3] [N=all] [DLVO=both|off|on]
use dem::arrangement::{Amount, Region, random};
use dem::{DemParams, DemSolver};
use std::time::Instant;

fn scene(n: usize, dlvo: bool) -> DemSolver {
    let r: f64 = 0.27e-6;
    let phi = 0.3;
    let l = (n as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / phi).cbrt();
    let domain = [l, l, l];
    let mut p = random(&Region::new(domain, true), r, 2500.0, Amount::Count(n), 1).unwrap();
    let mut rng = dem::rng::Rng::new(9);
    for v in p.velocity.iter_mut() {
        *v = [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)];
    }
    let mut params = DemParams { domain, ..DemParams::default() };
    if !dlvo {
        params.dlvo = None;
    }
    let mut s = DemSolver::new(params, p).unwrap();
    s.set_timing(false);
    s.advance(200);
    s
}

fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").unwrap();
    s.split_whitespace().next().unwrap().parse().unwrap()
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let reps: usize = a.get(1).map_or(3, |x| x.parse().unwrap());
    let ns: Vec<usize> = a.get(2).map_or(vec![100, 1_000, 10_000], |x| vec![x.parse().unwrap()]);
    let dl: Vec<bool> = match a.get(3).map(String::as_str) {
        Some("off") => vec![false],
        Some("on") => vec![true],
        _ => vec![false, true],
    };
    for n in ns {
        let steps = match n { 100 => 20_000, 1_000 => 10_000, _ => 2_000 };
        for &dlvo in &dl {
            let mut s = scene(n, dlvo);
            let (mut w, mut c) = (Vec::new(), Vec::new());
            for _ in 0..reps {
                let (t0, c0) = (Instant::now(), cpu_ns());
                s.advance(steps);
                let (dt, dc) = (t0.elapsed().as_secs_f64(), (cpu_ns() - c0) as f64 * 1e-9);
                w.push(dt * 1e6 / (steps * n) as f64);
                c.push(dc * 1e6 / (steps * n) as f64);
            }
            let f = |v: &Vec<f64>| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(" ");
            let mn = |v: &Vec<f64>| v.iter().cloned().fold(f64::INFINITY, f64::min);
            let mx = |v: &Vec<f64>| v.iter().cloned().fold(0.0, f64::max);
            println!(
                "N {n:5} steps {steps:5} dlvo {dlvo:5}: wall [{}] min {:.4} spread {:.0}% | cpu [{}] min {:.4} spread {:.0}% | list builds {}",
                f(&w), mn(&w), (mx(&w) / mn(&w) - 1.0) * 100.0,
                f(&c), mn(&c), (mx(&c) / mn(&c) - 1.0) * 100.0,
                s.diagnostics().neighbour_builds
            );
        }
    }
}
