//! Cost of one particle step per particle (criterion): N = 100, 1 000, 10 000 silica spheres
//! (r = 0.27 um) at phi = 0.3 in a walled box (periodic x, z), random velocities of 1 m/s
//! (seeded) so contacts occur, Table 1 contact law, DLVO on (defaults: ethylene glycol) and off.
//! Throughput is reported in particles: time per element = time per particle-step.

// criterion_group! expands to an undocumented public fn.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dem::arrangement::{Amount, Region, random};
use dem::{DemParams, DemSolver};
use std::time::Duration;

fn scene(n: usize, dlvo: bool) -> DemSolver {
    let r: f64 = 0.27e-6;
    let phi = 0.3;
    let l = (n as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) / phi).cbrt();
    let domain = [l, l, l];
    let mut p = random(&Region::new(domain, true), r, 2500.0, Amount::Count(n), 1).unwrap();
    let mut rng = dem::rng::Rng::new(9);
    for v in p.velocity.iter_mut() {
        *v = [
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
        ];
    }
    let mut params = DemParams {
        domain,
        ..DemParams::default()
    };
    if !dlvo {
        params.dlvo = None;
    }
    let mut s = DemSolver::new(params, p).unwrap();
    s.set_timing(false);
    s.advance(200); // let contacts form
    s
}

fn bench_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("dem_step_phi0.3");
    g.sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for n in [100usize, 1_000, 10_000] {
        for dlvo in [false, true] {
            let mut s = scene(n, dlvo);
            g.throughput(Throughput::Elements(n as u64));
            let name = if dlvo { "dlvo_on" } else { "dlvo_off" };
            g.bench_function(BenchmarkId::new(name, n), |b| b.iter(|| s.step()));
            let d = s.diagnostics();
            eprintln!(
                "N = {n}, DLVO {dlvo}: pairs listed {}, overlaps {}, list builds {}",
                s.neighbour_list().pair_count(),
                d.overlap_count,
                d.neighbour_builds
            );
        }
    }
    g.finish();
    // Stage breakdown (timers on) for the report.
    for dlvo in [false, true] {
        let mut s = scene(10_000, dlvo);
        s.set_timing(true);
        s.reset_timers();
        s.advance(300);
        let t = s.timers();
        let per = |d: Duration| d.as_secs_f64() * 1e6 / (t.steps as f64 * 1e4);
        eprintln!(
            "N = 10000, DLVO {dlvo}: us per particle-step: neighbour {:.4}, contacts {:.4}, \
             dlvo {:.4}, integration {:.4}, total {:.4}",
            per(t.neighbour),
            per(t.contacts),
            per(t.dlvo),
            per(t.integration),
            per(t.total())
        );
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
