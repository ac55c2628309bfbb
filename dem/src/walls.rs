//! Plane walls at y = 0 and y = Ly moving in x: contact with friction (same law as pairs, wall of infinite mass) and sphere-plate DLVO.
//!
//! Wall 0 is at y = 0 with outward normal (from the particle to the wall) -y; wall 1 at y = Ly
//! with +y. Each particle keeps one tangential history per wall. The force the particles exert
//! on each wall is accumulated for the wall stress (minus the force on the particles).

use crate::contact::{ContactLaw, State};
use crate::dlvo::Dlvo;
use crate::vec3::{add, add_assign, clear, cross, scale, sub, sub_assign};

/// Normal (particle -> wall) and signed overlap of particle at height `y` (m) with radius `r`
/// (m) and wall `w` (0: y = 0, 1: y = ly); the overlap is minus the surface gap.
#[inline]
pub fn wall_overlap(w: usize, y: f64, r: f64, ly: f64) -> ([f64; 3], f64) {
    if w == 0 {
        ([0.0, -1.0, 0.0], r - y)
    } else {
        ([0.0, 1.0, 0.0], y + r - ly)
    }
}

/// Wall contact forces and torques, added to `f` (N) and `t` (N m); `wall_force[w]` receives
/// the force on wall w (N). `wall_velocity` m/s (x-velocities of the walls), `ly` m.
/// `virial_xy` gains each contact's ½ d_y F_x, as a pair's (d from the wall to the
/// particle's centre, F the force on the particle; N m).
pub(crate) fn wall_contacts(
    law: &ContactLaw,
    ly: f64,
    wall_velocity: [f64; 2],
    s: State<'_>,
    history: &mut [[[f64; 3]; 2]],
    f: &mut [[f64; 3]],
    t: &mut [[f64; 3]],
    wall_force: &mut [[f64; 3]; 2],
    dt: f64,
    virial_xy: &mut f64,
) {
    // Computed once where all particles are equal: the same bits as each particle's own.
    let uniform = s.uniform_wall_dashpots(law);
    for i in 0..s.x.len() {
        for w in 0..2 {
            let (nrm, overlap) = wall_overlap(w, s.x[i][1], s.r[i], ly);
            if overlap <= 0.0 {
                clear(&mut history[i][w]);
                continue;
            }
            let l = s.r[i] - 0.5 * overlap;
            let uw = [wall_velocity[w], 0.0, 0.0];
            let arm = scale(nrm, l);
            let vch = sub(uw, add(s.v[i], cross(s.w[i], arm)));
            let vc = sub(uw, add(s.vp[i], cross(s.wp[i], arm)));
            let d = uniform.unwrap_or_else(|| s.wall_dashpots(law, i));
            let c = law.evaluate_damped(overlap, nrm, vch, vc, d, &mut history[i][w], dt);
            let fw = add(scale(nrm, c.normal), c.tangential);
            add_assign(&mut wall_force[w], fw);
            sub_assign(&mut f[i], fw);
            sub_assign(&mut t[i], scale(cross(nrm, c.tangential), l));
            // The wall as the pair's other member, at the foot of the particle's normal:
            // d = (0, y - y_wall, 0), the force on the particle -fw (a tangential one only
            // has a share: d_x = 0).
            let d_y = s.x[i][1] - if w == 0 { 0.0 } else { ly };
            *virial_xy -= 0.5 * d_y * fw[0];
        }
    }
}

/// Sphere-plate DLVO forces (reduced radius = r), added to `f` (N) and `wall_force` (N).
pub(crate) fn wall_dlvo(
    m: &Dlvo,
    ly: f64,
    x: &[[f64; 3]],
    r: &[f64],
    f: &mut [[f64; 3]],
    wall_force: &mut [[f64; 3]; 2],
) {
    for i in 0..x.len() {
        for w in 0..2 {
            let (nrm, overlap) = wall_overlap(w, x[i][1], r[i], ly);
            let gap = -overlap;
            if gap >= m.cutoff_gap {
                continue;
            }
            let fw = scale(nrm, m.force(gap, r[i]));
            add_assign(&mut wall_force[w], fw);
            sub_assign(&mut f[i], fw);
        }
    }
}
