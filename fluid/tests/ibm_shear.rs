//! A sphere held fixed at the centre of a plane Couette cell (low Re): no spurious net force,
//! torque against `-4 pi mu a^3 gamma_dot` (about z; the fluid turns at `-gamma_dot / 2`),
//! stresslet `S_xy` against `(10/3) pi mu a^3 gamma_dot` (Batchelor 1970).

use fluid::ViscousScheme;
use fluid::scenes::sphere_in_unit_couette;
use std::f64::consts::PI;

/// Explicit viscous term (AB2) at nu dt / h^2 = 0.08.
#[test]
fn fixed_sphere_in_simple_shear() {
    shear_case(ViscousScheme::AdamsBashforth2, 0.08);
}

/// Crank-Nicolson at nu dt / h^2 = 1 and 2 (the coupled runs' range), same tolerances: the
/// forcing inside the implicit step gives the steady state of the explicit scheme (measured:
/// torque -2.49 % / -2.50 %, AB2 -2.49 %). The previous scheme (forcing after the implicit
/// solve) was not measured here; its Zick-Homsy drag was 11-42 % low at these dt.
#[test]
fn fixed_sphere_in_simple_shear_crank_nicolson() {
    for dn in [1.0, 2.0] {
        shear_case(ViscousScheme::CrankNicolson, dn);
    }
}

fn shear_case(scheme: ViscousScheme, diffusion: f64) {
    let n = 24;
    let h = 1.0 / n as f64;
    let gamma = 1e-2; // 1/s: Re = gamma a^2 / nu ~ 3e-4
    let a = 4.0 * h; // d/h = 8
    let (mut s, mut ibm) = sphere_in_unit_couette(n, gamma, a, scheme).unwrap();
    let dt = diffusion * h * h;
    // Slowest decay, in steps: the channel's viscous mode, or with Crank-Nicolson the
    // stiffest mode inside the sphere (`1 + 6 nu dt / h^2`, see tests/ibm_zick_homsy.rs).
    let n_slow = (1.0 / (PI * PI * dt)).max(1.0 + 6.0 * diffusion);
    let t_ref = -4.0 * PI * a.powi(3) * gamma;
    let mut t_old = 0.0;
    let mut steps = 0;
    for it in 1..=20_000 {
        ibm.step(&mut s, dt).unwrap();
        let t = ibm.loads()[0].torque[2];
        steps = it;
        // Remaining error ~ n_slow |dT| (n_slow: above; tau = Ly^2 / (pi^2 nu) for the channel).
        if it > 2 && n_slow * (t - t_old).abs() < 1e-5 * t_ref.abs() {
            break;
        }
        t_old = t;
    }
    let l = ibm.loads()[0];
    let f_scale = 6.0 * PI * a * gamma * a;
    let f_rel = l.force.iter().map(|x| x * x).sum::<f64>().sqrt() / f_scale;
    let t_err = l.torque[2] / t_ref - 1.0;
    let s_ref = 10.0 / 3.0 * PI * a.powi(3) * gamma;
    let s_err = l.stresslet[0][1] / s_ref - 1.0;
    println!(
        "{scheme:?} nu dt/h^2 {diffusion}: steps {steps}: |F| / (6 pi mu a (gamma a)) = {f_rel:.2e}; T_z / (-4 pi mu a^3 gamma) - 1 = {t_err:+.4}; \
         S_xy / ((10/3) pi mu a^3 gamma) - 1 = {s_err:+.4}; T_x, T_y = {:.1e}, {:.1e} of T_z",
        l.torque[0] / t_ref,
        l.torque[1] / t_ref
    );
    assert!(steps < 20_000);
    assert!(f_rel < 1e-2, "spurious force {f_rel:e}");
    assert!(t_err.abs() < 0.06, "torque error {t_err:+}");
    assert!(s_err.abs() < 0.10, "stresslet error {s_err:+}");
}
