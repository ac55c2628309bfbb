//! The coupled fluid's speed machinery behind [`fluid::StepHooks`] changes no bit: a step
//! with the bands computed ahead ([`fluid::PrefetchHooks`]: the solid fraction taken from
//! the prefetch, polls between the stages, the momentum sums in blocks) gives the flow and
//! the loads of the plain step ([`fluid::NoHooks`]), step after step, with the next
//! positions launched from inside the step as a coupled run does.

use fluid::{
    BandPrefetch, FluidParams, FluidSolver, IbmParams, Kajishima2001Ibm, PrefetchHooks,
    ViscousScheme, YBoundary,
};

/// A periodic box with 40 spheres in motion, more than one block of momentum sums.
fn scene() -> (FluidSolver, Kajishima2001Ibm) {
    let n = 24;
    let p = FluidParams {
        size: [1.0; 3],
        cells: [n; 3],
        y_boundary: YBoundary::Periodic,
        wall_velocity: [0.0; 2],
        density: 1.0,
        viscosity: 0.05,
        body_force: [0.1, 0.0, 0.0],
        viscous: ViscousScheme::CrankNicolson,
        advection: true,
    };
    let mut s = FluidSolver::new(&p).unwrap();
    s.set_velocity(
        |x| 0.1 * (6.3 * x[1]).sin(),
        |_| 0.0,
        |x| 0.05 * (6.3 * x[0]).cos(),
    );
    s.project();
    let count = 40;
    let mut ibm = Kajishima2001Ibm::new(&p, count, 0.06, IbmParams::default()).unwrap();
    for (i, q) in ibm.spheres_mut().iter_mut().enumerate() {
        let f = i as f64;
        q.position = [
            (0.13 * f) % 1.0,
            (0.37 * f + 0.1) % 1.0,
            (0.71 * f + 0.2) % 1.0,
        ];
        q.velocity = [0.02 * (f * 0.5).sin(), -0.01, 0.015 * (f * 0.3).cos()];
        q.angular_velocity = [0.3, -0.2 * f / 40.0, 0.1];
        q.radius = 0.06 - 0.0005 * (i % 7) as f64;
    }
    (s, ibm)
}

/// The spheres' positions after `step` steps of a fixed drift (what the particles would
/// publish next).
fn positions(ibm: &Kajishima2001Ibm, step: usize) -> Vec<([f64; 3], f64)> {
    ibm.spheres()
        .iter()
        .map(|s| {
            let t = step as f64 * 0.01;
            let x = s.position.map(|c| (c + t * 0.3).rem_euclid(1.0));
            (x, s.radius)
        })
        .collect()
}

fn move_to(ibm: &mut Kajishima2001Ibm, next: &[([f64; 3], f64)]) {
    for (s, &(x, _)) in ibm.spheres_mut().iter_mut().zip(next) {
        s.position = x;
    }
}

#[test]
fn a_step_with_the_prefetch_hooks_equals_the_plain_step_bitwise() {
    let (mut plain_fluid, mut plain_ibm) = scene();
    let (mut fluid, mut ibm) = scene();
    let prefetch = BandPrefetch::new(ibm.fraction()).unwrap();
    let dt = 0.004;
    let mut polls = 0;
    for step in 1..=6 {
        let next = positions(&ibm, step);
        plain_ibm.step(&mut plain_fluid, dt).unwrap();
        // The next positions arrive during the step; the first poll launches their bands.
        let mut launched = false;
        let poll = || {
            polls += 1;
            if !launched {
                prefetch.launch(next.iter().copied());
                launched = true;
            }
        };
        ibm.step_hooked(
            &mut fluid,
            dt,
            &mut PrefetchHooks {
                prefetch: &prefetch,
                poll,
            },
        )
        .unwrap();
        for (a, b) in [
            (plain_fluid.u(), fluid.u()),
            (plain_fluid.v(), fluid.v()),
            (plain_fluid.w(), fluid.w()),
            (plain_fluid.p(), fluid.p()),
        ] {
            assert!(
                a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()),
                "step {step}"
            );
        }
        for (a, b) in plain_ibm.loads().iter().zip(ibm.loads()) {
            assert_eq!(format!("{a:?}"), format!("{b:?}"), "step {step}");
        }
        move_to(&mut plain_ibm, &next);
        move_to(&mut ibm, &next);
    }
    // Between the stages, inside the solves and before each of the 3 blocks of sums.
    assert!(polls >= 6 * 8, "{polls} polls");
}
