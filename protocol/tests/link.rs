//! The endpoints against real iceoryx2 services: version check on open, the
//! data-plane exchange between threads, and cleanup of a run's shared memory.

use std::sync::{Arc, Barrier};
use std::time::Duration;

use iceoryx2::prelude::{Service, ipc, local};
use slurry_protocol::link::{CouplerLink, DemLink, FluidLink, Role, create_node, open_pubsub};
use slurry_protocol::messages::{Command, PROTOCOL_VERSION, ParticleKinematics, ParticleLoad};
use slurry_protocol::wait::WaitPolicy;
use slurry_protocol::{LinkError, RunId};

/// Removes the run's shared memory even when a test fails.
struct Cleanup(RunId);

impl Drop for Cleanup {
    fn drop(&mut self) {
        self.0.remove_leftovers();
    }
}

/// A service created by a program of another protocol version must be
/// refused with an error that names both versions, never misread.
#[test]
fn wrong_protocol_version_is_a_clear_error() {
    let run = RunId::generate();
    let _cleanup = Cleanup(run.clone());
    {
        let node = create_node::<ipc::Service>(&run, Role::Coupler).unwrap();
        let name = run.service_name("control/dem").unwrap();
        let theirs = PROTOCOL_VERSION + 998;
        let _old = open_pubsub::<ipc::Service, Command>(&node, &name, theirs, 1, 2).unwrap();
        let err = open_pubsub::<ipc::Service, Command>(&node, &name, PROTOCOL_VERSION, 1, 2)
            .expect_err("a version mismatch must be refused");
        match &err {
            LinkError::VersionMismatch {
                theirs: t, ours, ..
            } => {
                assert_eq!(t, &theirs.to_string());
                assert_eq!(*ours, PROTOCOL_VERSION);
            }
            other => panic!("expected a version mismatch, got {other:?}"),
        }
        let text = err.to_string();
        assert!(text.contains(&format!("version {theirs}")), "{text}");
        assert!(
            text.contains(&format!("version {PROTOCOL_VERSION}")),
            "{text}"
        );
    }
    run.remove_leftovers();
    assert!(run.leftovers().is_empty());
}

fn kin(step: u64, i: usize) -> ParticleKinematics {
    ParticleKinematics {
        id: i as u64,
        position: [i as f64, 0.0, 0.0],
        velocity: [step as f64, i as f64 * 0.5, -1.0],
        angular_velocity: [0.25, step as f64, i as f64],
        radius: 1e-6,
        density: 2500.0,
    }
}

/// Kinematics out, loads back, through the real endpoints, with the
/// handshake order of `driver.rs`: attach, publish the initial data and make
/// first contact (`connect_input`) one side at a time, then exchange
/// concurrently. The records arrive bit for bit; nothing is left in /dev/shm.
fn exchange<S: Service>(n: usize) {
    let run = RunId::generate();
    let _cleanup = Cleanup(run.clone());
    {
        let policy = WaitPolicy {
            timeout: Some(Duration::from_secs(20)),
            ..WaitPolicy::default()
        };
        let _coupler = CouplerLink::<S>::create(&run, policy).unwrap();
        let turn = Arc::new(Barrier::new(2));
        let fluid_turn = turn.clone();
        let fluid_run = run.clone();
        let fluid = std::thread::spawn(move || -> Result<(), LinkError> {
            let link =
                FluidLink::<S>::connect(&fluid_run, Role::Fluid, policy, Duration::from_secs(5))
                    .and_then(|mut l| l.prepare_output(n).map(|()| l));
            fluid_turn.wait(); // 1: both attached
            fluid_turn.wait(); // 2: dem published its initial kinematics
            let mut link = link?;
            link.publish(0, 0.0, n, |i| ParticleLoad {
                id: i as u64,
                ..ParticleLoad::default()
            })?;
            link.connect_input()?;
            fluid_turn.wait(); // 3: fluid published and connected
            fluid_turn.wait(); // 4: dem connected
            for step in 0..3u64 {
                let (header, input) = link.input(step)?;
                assert_eq!(header.step, step);
                let loads: Vec<ParticleLoad> = input
                    .iter()
                    .map(|k| ParticleLoad {
                        id: k.id,
                        force: k.velocity,
                        torque: k.angular_velocity,
                    })
                    .collect();
                link.publish(step + 1, 0.0, n, |i| loads[i])?;
            }
            Ok(())
        });
        let dem = DemLink::<S>::connect(&run, Role::Dem, policy, Duration::from_secs(5))
            .and_then(|mut l| l.prepare_output(n).map(|()| l));
        turn.wait(); // 1
        let mut dem = dem.unwrap();
        dem.publish(0, 0.0, n, |i| kin(0, i)).unwrap();
        turn.wait(); // 2
        turn.wait(); // 3
        dem.connect_input().unwrap();
        turn.wait(); // 4
        let mut run_dem = || -> Result<(), LinkError> {
            for step in 0..3u64 {
                if step > 0 {
                    dem.publish(step, step as f64, n, |i| kin(step, i))?;
                }
                let (header, loads) = dem.input(step + 1)?;
                assert_eq!(header.step, step + 1);
                assert_eq!(loads.len(), n);
                for (i, l) in loads.iter().enumerate() {
                    let k = kin(step, i);
                    assert_eq!(
                        (l.id, l.force, l.torque),
                        (k.id, k.velocity, k.angular_velocity)
                    );
                }
            }
            Ok(())
        };
        let dem_result = run_dem();
        let fluid_result = fluid.join().unwrap();
        assert_eq!((dem_result, fluid_result), (Ok(()), Ok(())));
    }
    run.remove_leftovers();
    assert!(run.leftovers().is_empty(), "{:?}", run.leftovers());
}

/// Two threads, each with its own node, over shared memory (what
/// `slurry run --transport local` uses); repeated, because a lost sample
/// showed up in only some runs before the Connect step existed.
#[test]
fn exchange_over_shared_memory() {
    for _ in 0..10 {
        exchange::<ipc::Service>(1000);
    }
}

#[test]
fn zero_particles_exchange() {
    exchange::<ipc::Service>(0);
}

/// iceoryx2 0.10's in-process service (`local::Service`) between threads:
/// kept as a probe, not used by `--transport local`.
#[test]
fn exchange_over_iceoryx2_local_service() {
    for _ in 0..10 {
        exchange::<local::Service>(1000);
    }
}

/// With Advances queued ahead, a solver answers a step without waking the coupler until it
/// holds fewer than `LOW_WATER` of them, and wakes it with every other answer; the
/// coupler reads the quiet answers in order all the same, and `AHEAD` Advances fit the
/// queue (a full one would drop the oldest silently).
#[test]
fn a_solver_with_commands_in_hand_answers_without_waking_the_coupler() {
    use slurry_protocol::link::{AHEAD, LOW_WATER};
    use slurry_protocol::messages::{CommandKind, Status, StatusKind};
    let run = RunId::generate();
    let _cleanup = Cleanup(run.clone());
    {
        let policy = WaitPolicy {
            timeout: Some(Duration::from_secs(20)),
            ..WaitPolicy::default()
        };
        let coupler = CouplerLink::<ipc::Service>::create(&run, policy).unwrap();
        // One thread plays both: the coupler's services exist, so connecting waits for
        // nothing.
        let mut fluid =
            FluidLink::<ipc::Service>::connect(&run, Role::Fluid, policy, Duration::from_secs(5))
                .unwrap();
        coupler
            .wait_attached(Role::Fluid, Duration::from_secs(10), &mut || Ok(()))
            .unwrap();
        let advance = |step: u64| Command {
            kind: CommandKind::Advance as u32,
            step,
            ..Command::default()
        };
        for step in 1..=AHEAD {
            coupler.send(Role::Fluid, advance(step)).unwrap();
        }
        let done = |step: u64| Status {
            kind: StatusKind::StepDone as u32,
            step,
            ..Status::default()
        };
        let _ = coupler.take_wakeups().unwrap();
        for step in 1..=AHEAD {
            let c = fluid.next_command().unwrap();
            assert_eq!((c.kind, c.step), (CommandKind::Advance as u32, step));
            fluid.send_status(done(step)).unwrap();
            let held = (AHEAD - step) as usize;
            let woken = coupler.take_wakeups().unwrap() > 0;
            assert_eq!(woken, held < LOW_WATER, "step {step}, {held} Advances held");
            let mut check = || Ok(());
            let s = coupler
                .recv_status_with(Role::Fluid, &mut check, true)
                .unwrap();
            assert_eq!((s.kind, s.step), (StatusKind::StepDone as u32, step));
        }
        // The Stop comes once every answer is in (one before them would drop the
        // Advances in hand: the partner failed).
        coupler
            .send(
                Role::Fluid,
                Command {
                    kind: CommandKind::Stop as u32,
                    step: AHEAD,
                    ..Command::default()
                },
            )
            .unwrap();
        let c = fluid.next_command().unwrap();
        assert_eq!(c.kind, CommandKind::Stop as u32);
        fluid
            .send_status(Status {
                kind: StatusKind::Stopped as u32,
                step: AHEAD,
                ..Status::default()
            })
            .unwrap();
        assert!(
            coupler.take_wakeups().unwrap() > 0,
            "a Stopped always wakes"
        );
    }
    run.remove_leftovers();
    assert!(run.leftovers().is_empty(), "{:?}", run.leftovers());
}
