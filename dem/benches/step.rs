//! Cost of one particle step per particle (criterion): N = 100, 1 000, 10 000 silica spheres
//! (r = 0.27 um) at phi = 0.3 in a walled box (periodic x, z), random velocities of 1 m/s
//! (seeded) so contacts occur, Table 1 contact law, DLVO on (defaults: ethylene glycol) and off;
//! and with DLVO on, with the lubrication correction (ethylene glycol, Table 1's grid) and
//! with rolling and twisting resistance, for the cost they add.
//! Throughput is reported in particles: time per element = time per particle-step.

// criterion_group! expands to an undocumented public fn.
#![allow(missing_docs)]

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dem::arrangement::{Amount, Region, random};
use dem::{DemParams, DemSolver};
use std::time::Duration;

/// What a scene has on beyond the contacts.
#[derive(Clone, Copy, PartialEq)]
enum Extra {
    None,
    Dlvo,
    DlvoLubrication,
    DlvoRolling,
}

impl Extra {
    fn name(self) -> &'static str {
        match self {
            Extra::None => "dlvo_off",
            Extra::Dlvo => "dlvo_on",
            Extra::DlvoLubrication => "dlvo_lubrication",
            Extra::DlvoRolling => "dlvo_rolling",
        }
    }
}

fn scene(n: usize, extra: Extra) -> DemSolver {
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
    match extra {
        Extra::None => params.dlvo = None,
        Extra::Dlvo => {}
        Extra::DlvoLubrication => {
            params.lubrication = Some(dem::LubricationParams {
                viscosity: 21e-3,
                normal_activation_gap: 0.125e-6 * 2.0,
                normal_offset: 0.125e-6 * 0.45,
                pair_normal_offset: 0.125e-6 * 0.25,
                tangential_activation_gap: 0.125e-6 * 0.5,
                min_gap: 15e-9,
                gap_tolerance: 1e-3,
            })
        }
        Extra::DlvoRolling => {
            let c = &mut params.contact;
            (c.rolling_stiffness, c.rolling_friction) = (1.0, 0.1);
            (c.twisting_stiffness, c.twisting_friction) = (1.0, 0.1);
        }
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
        for extra in [
            Extra::None,
            Extra::Dlvo,
            Extra::DlvoLubrication,
            Extra::DlvoRolling,
        ] {
            if n == 10_000 && matches!(extra, Extra::DlvoLubrication | Extra::DlvoRolling) {
                continue;
            }
            let mut s = scene(n, extra);
            g.throughput(Throughput::Elements(n as u64));
            let name = extra.name();
            g.bench_function(BenchmarkId::new(name, n), |b| b.iter(|| s.step()));
            let d = s.diagnostics();
            eprintln!(
                "N = {n}, {name}: pairs listed {}, overlaps {}, list builds {}",
                s.neighbour_list().pair_count(),
                d.overlap_count,
                d.neighbour_builds
            );
        }
    }
    g.finish();
    // Stage breakdown (timers on) for the report.
    for (dlvo, extra) in [(false, Extra::None), (true, Extra::Dlvo)] {
        let mut s = scene(10_000, extra);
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
