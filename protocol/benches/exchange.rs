//! Round trip of one coupling exchange through the real endpoints: the
//! particle side publishes N kinematics records, the fluid side (another
//! thread, its own node) receives them and publishes N loads, the particle
//! side receives those. For N = 100 and 10 000, over shared memory
//! (`ipc::Service`, what separate processes use) and iceoryx2's in-process
//! service (`--transport local`), with each wait mode.
//!
//! `cargo bench -p slurry-protocol --bench exchange`; numbers in docs/performance.md.

use std::sync::{Arc, Barrier};
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_main};
use iceoryx2::prelude::{Service, ipc, local};
use slurry_protocol::RunId;
use slurry_protocol::link::{CouplerLink, DemLink, FluidLink, Role};
use slurry_protocol::messages::{ParticleKinematics, ParticleLoad};
use slurry_protocol::wait::{WaitMode, WaitPolicy};

/// Step index that tells the echo thread to stop.
const STOP: u64 = u64::MAX - 1;

fn bench_transport<S: Service>(c: &mut Criterion, transport: &str) {
    let mut group = c.benchmark_group(format!("exchange_round_trip/{transport}"));
    group.measurement_time(Duration::from_secs(3));
    group.warm_up_time(Duration::from_secs(1));
    group.sample_size(30);
    for (mode_name, mode) in [
        (
            "spin50us_then_block",
            WaitMode::SpinThenBlock(Duration::from_micros(50)),
        ),
        ("block", WaitMode::Block),
        ("busy", WaitMode::Busy),
    ] {
        for n in [100usize, 10_000] {
            let policy = WaitPolicy {
                mode,
                timeout: Some(Duration::from_secs(30)),
                ..WaitPolicy::default()
            };
            let run = RunId::generate();
            {
                let _coupler = CouplerLink::<S>::create(&run, policy).expect("coupler link");
                let turn = Arc::new(Barrier::new(2));
                let echo_turn = turn.clone();
                let echo_run = run.clone();
                let echo = std::thread::spawn(move || {
                    let mut link = FluidLink::<S>::connect(
                        &echo_run,
                        Role::Fluid,
                        policy,
                        Duration::from_secs(5),
                    )
                    .expect("fluid link");
                    link.prepare_output(n).expect("fluid output");
                    echo_turn.wait();
                    echo_turn.wait();
                    link.publish(0, 0.0, n, |i| ParticleLoad {
                        id: i as u64,
                        ..ParticleLoad::default()
                    })
                    .expect("initial loads");
                    link.connect_input().expect("connect");
                    echo_turn.wait();
                    echo_turn.wait();
                    let mut step = 0;
                    loop {
                        let (header, input) = link.input(step).expect("kinematics");
                        if header.step == STOP {
                            return;
                        }
                        let first = input.first().map_or(0, |k| k.id);
                        link.publish(header.step + 1, 0.0, n, |i| ParticleLoad {
                            id: first + i as u64,
                            ..ParticleLoad::default()
                        })
                        .expect("loads");
                        step = header.step + 1;
                    }
                });
                let mut dem =
                    DemLink::<S>::connect(&run, Role::Dem, policy, Duration::from_secs(5))
                        .expect("dem link");
                dem.prepare_output(n).expect("dem output");
                turn.wait();
                let record = |i: usize| ParticleKinematics {
                    id: i as u64,
                    radius: 2.7e-7,
                    density: 2500.0,
                    ..ParticleKinematics::default()
                };
                dem.publish(0, 0.0, n, record).expect("initial kinematics");
                turn.wait();
                turn.wait();
                dem.connect_input().expect("connect");
                turn.wait();
                // The echo answers step s with loads of step s + 1; keep the
                // published steps even so they never collide with the answers.
                let mut step = 2;
                group.bench_with_input(BenchmarkId::new(mode_name, n), &n, |b, &n| {
                    b.iter(|| {
                        dem.publish(step, 0.0, n, record).expect("kinematics");
                        let (header, loads) = dem.input(step + 1).expect("loads");
                        assert_eq!(header.step, step + 1);
                        assert_eq!(loads.len(), n);
                        step += 2;
                    })
                });
                dem.publish(STOP, 0.0, n, record).expect("stop");
                echo.join().expect("echo thread");
            }
            run.remove_leftovers();
        }
    }
    group.finish();
}

fn exchange(c: &mut Criterion) {
    bench_transport::<ipc::Service>(c, "shm");
    bench_transport::<local::Service>(c, "local");
}

// criterion_group! generates an undocumented public function.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::exchange);
}
use group::benches;
criterion_main!(benches);
