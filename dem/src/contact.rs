//! Contact law (Cundall & Strack 1979): linear normal spring-dashpot, tangential spring with history and Coulomb friction.
//!
//! For an overlap delta > 0 between body A and body B, with unit normal n from A to B and the
//! velocity of B's contact point relative to A's, v_c = v_cn n + v_t:
//! * normal force on B: f_n = kn delta - eta_n v_cn (along n); the dashpot eta_n = 2 beta(e_n)
//!   sqrt(m* kn), beta(e) = -ln e / sqrt(pi^2 + ln^2 e), makes the rebound/impact velocity
//!   ratio of an isolated linear contact exactly e_n (analytic damped oscillator). The force is
//!   not clipped at zero: the contact ends when the overlap does (the usual linear
//!   spring-dashpot convention; it keeps the e_n relation exact).
//! * tangential spring: the history xi (relative tangential displacement of B's contact point)
//!   is rotated into the current tangent plane, incremented by v_t dt, and
//!   F_t = -kt xi - eta_t v_t with eta_t = 2 beta(e_t) sqrt(m_t kt) (how e_t enters: see
//!   [`crate::ContactParams::tangential_restitution`]).
//! * Coulomb: if |F_t| > mu |f_n| the force is scaled to mu |f_n| (the magnitude of the damped
//!   normal force) and the history reset to xi = -(F_t + eta_t v_t) / kt, consistent with the
//!   capped force, as LAMMPS `pair gran/hooke/history` does. (Resetting to -F_t/kt instead
//!   breaks the stick-regime e_t relation: the contact-point reversal at e_t = 0.5 came out
//!   0.463 instead of 0.500 in `tests/chung_ooi.rs`.) With a zero limit (mu = 0) the spring is
//!   left slack, xi = 0, so no tangential energy is stored in frictionless contacts.
//!
//! Torques follow from F_t at the lever arms l = r - delta/2 (see the integrator).

use crate::params::ContactParams;
use crate::vec3::{add, dot, norm, scale, sub};

/// Damping ratio beta(e) = -ln e / sqrt(pi^2 + ln^2 e) of a linear spring-dashpot with
/// restitution coefficient `e` in (0, 1] (beta = 0 for e = 1).
pub fn damping_ratio(e: f64) -> f64 {
    let l = e.ln();
    -l / (std::f64::consts::PI * std::f64::consts::PI + l * l).sqrt()
}

/// Contact law with the restitution coefficients already turned into damping ratios.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Normal stiffness, N/m.
    pub kn: f64,
    /// Tangential stiffness, N/m.
    pub kt: f64,
    /// Normal damping ratio, from e_n.
    pub beta_n: f64,
    /// Tangential damping ratio, from e_t.
    pub beta_t: f64,
    /// Friction coefficient.
    pub mu: f64,
}

/// Result of one contact evaluation: forces on body B (the force on A is minus these).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactForce {
    /// Signed normal force magnitude on B along n, N (positive = repulsive).
    pub normal: f64,
    /// Tangential force on B, N.
    pub tangential: [f64; 3],
}

impl ContactLaw {
    /// From the contact parameters.
    pub fn new(p: &ContactParams) -> Self {
        Self {
            kn: p.normal_stiffness,
            kt: p.tangential_stiffness,
            beta_n: damping_ratio(p.normal_restitution),
            beta_t: damping_ratio(p.tangential_restitution),
            mu: p.friction,
        }
    }

    /// Evaluates the contact and updates the tangential history `xi` (m) in place.
    ///
    /// `overlap` m (> 0), `n` unit normal A -> B; `vc_half` and `vc` the velocity of B's
    /// contact point relative to A's (m/s) at the half step (increments the history: midpoint
    /// rule for the displacement) and predicted at the full step (drives the dashpots);
    /// `m_eff` normal effective mass (kg), `m_tan` tangential effective mass (kg), `dt` s.
    #[inline]
    pub fn evaluate(
        &self,
        overlap: f64,
        n: [f64; 3],
        vc_half: [f64; 3],
        vc: [f64; 3],
        m_eff: f64,
        m_tan: f64,
        xi: &mut [f64; 3],
        dt: f64,
    ) -> ContactForce {
        let d = self.dashpots(m_eff, m_tan);
        self.evaluate_damped(overlap, n, vc_half, vc, d, xi, dt)
    }

    /// The dashpot coefficients `(eta_n, eta_t)` (kg/s) of a pair of normal and tangential
    /// effective masses `m_eff`, `m_tan` (kg).
    #[inline]
    pub fn dashpots(&self, m_eff: f64, m_tan: f64) -> (f64, f64) {
        (
            2.0 * self.beta_n * (m_eff * self.kn).sqrt(),
            2.0 * self.beta_t * (m_tan * self.kt).sqrt(),
        )
    }

    /// [`Self::evaluate`] with the pair's dashpot coefficients `(eta_n, eta_t)` (kg/s) of
    /// [`Self::dashpots`] given: the same bits, without their square roots where every pair
    /// has the same masses.
    #[inline]
    #[allow(clippy::too_many_arguments)] // the pair's kinematics and its history
    pub fn evaluate_damped(
        &self,
        overlap: f64,
        n: [f64; 3],
        vc_half: [f64; 3],
        vc: [f64; 3],
        (eta_n, eta_t): (f64, f64),
        xi: &mut [f64; 3],
        dt: f64,
    ) -> ContactForce {
        let vcn = dot(vc, n);
        let fn_ = self.kn * overlap - eta_n * vcn;
        let vt = sub(vc, scale(n, vcn));
        let vt_half = sub(vc_half, scale(n, dot(vc_half, n)));
        // Rotate the history into the current tangent plane, keeping its length.
        let old = norm(*xi);
        if old > 0.0 {
            let proj = sub(*xi, scale(n, dot(*xi, n)));
            let pn = norm(proj);
            *xi = if pn > 0.0 {
                scale(proj, old / pn)
            } else {
                [0.0; 3]
            };
        }
        *xi = add(*xi, scale(vt_half, dt));
        let mut ft = sub(scale(*xi, -self.kt), scale(vt, eta_t));
        let limit = self.mu * fn_.abs();
        let ftm = norm(ft);
        if ftm > limit {
            ft = if ftm > 0.0 {
                scale(ft, limit / ftm)
            } else {
                [0.0; 3]
            };
            *xi = if self.kt > 0.0 && limit > 0.0 {
                scale(add(ft, scale(vt, eta_t)), -1.0 / self.kt)
            } else {
                [0.0; 3]
            };
        }
        ContactForce {
            normal: fn_,
            tangential: ft,
        }
    }
}

/// Normal effective mass m_i m_j / (m_i + m_j) from inverse masses (1/kg; 0 = wall), kg.
#[inline]
pub fn effective_mass(inv_mi: f64, inv_mj: f64) -> f64 {
    1.0 / (inv_mi + inv_mj)
}

/// Tangential effective mass, kg: 1/m_t = 1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j (inverse
/// masses and inertias in 1/kg and 1/(kg m^2); 0 for a wall).
#[inline]
pub fn tangential_mass(
    inv_mi: f64,
    inv_mj: f64,
    ri: f64,
    inv_ii: f64,
    rj: f64,
    inv_ij: f64,
) -> f64 {
    1.0 / (inv_mi + inv_mj + ri * ri * inv_ii + rj * rj * inv_ij)
}

/// Read-only particle state the force passes need (structure of arrays).
#[derive(Debug, Clone, Copy)]
pub(crate) struct State<'a> {
    pub x: &'a [[f64; 3]],
    /// Half-step velocities (m/s) and angular velocities (rad/s).
    pub v: &'a [[f64; 3]],
    pub w: &'a [[f64; 3]],
    /// Predicted full-step velocities and angular velocities (for the dashpots and drag).
    pub vp: &'a [[f64; 3]],
    pub wp: &'a [[f64; 3]],
    pub r: &'a [f64],
    pub inv_m: &'a [f64],
    pub inv_i: &'a [f64],
    /// Every particle has the same inverse mass, radius and inverse inertia, bit for bit
    /// (fixed for a solver's life: its masses and radii do not change).
    pub equal: bool,
}

impl State<'_> {
    /// Where every particle is equal (the usual monodisperse scene), the dashpots
    /// `(eta_n, eta_t)` (kg/s) of every pair: one pair's, the same bits as each pair's own.
    pub(crate) fn uniform_dashpots(&self, law: &ContactLaw) -> Option<(f64, f64)> {
        (!self.x.is_empty() && self.equal).then(|| self.pair_dashpots(law, 0, 0))
    }

    /// The dashpots `(eta_n, eta_t)` (kg/s) of the pair of particles `i` and `j`.
    #[inline]
    pub(crate) fn pair_dashpots(&self, law: &ContactLaw, i: usize, j: usize) -> (f64, f64) {
        let m_eff = effective_mass(self.inv_m[i], self.inv_m[j]);
        let (ri, rj) = (self.r[i], self.r[j]);
        let m_tan = tangential_mass(
            self.inv_m[i],
            self.inv_m[j],
            ri,
            self.inv_i[i],
            rj,
            self.inv_i[j],
        );
        law.dashpots(m_eff, m_tan)
    }

    /// The dashpots `(eta_n, eta_t)` (kg/s) of particle `i` against a wall (infinite mass).
    #[inline]
    pub(crate) fn wall_dashpots(&self, law: &ContactLaw, i: usize) -> (f64, f64) {
        let m_eff = 1.0 / self.inv_m[i];
        let m_tan = tangential_mass(self.inv_m[i], 0.0, self.r[i], self.inv_i[i], 0.0, 0.0);
        law.dashpots(m_eff, m_tan)
    }

    /// Where every particle is equal, the dashpots of every particle against a wall.
    pub(crate) fn uniform_wall_dashpots(&self, law: &ContactLaw) -> Option<(f64, f64)> {
        (!self.x.is_empty() && self.equal).then(|| self.wall_dashpots(law, 0))
    }
}

/// Whether every entry of each array equals its first, bit for bit ([`State::equal`]).
pub(crate) fn all_equal(arrays: &[&[f64]]) -> bool {
    arrays
        .iter()
        .all(|a| a.iter().all(|&v| v.to_bits() == a[0].to_bits()))
}

/// Contact forces and torques of all listed pairs, added to `f` (N) and `t` (N m). Pairs not
/// overlapping get their tangential history cleared (the contact has ended). `virial_xy`
/// gains the symmetric Σ ½(d_x F_y + d_y F_x) over the pairs (d = x_j − x_i, F the force
/// on j; N m): the fluid's stresslets are symmetric too, and the antisymmetric parts, the
/// friction's couples, balance the particles' torques.
#[allow(clippy::too_many_arguments)] // the solver's arrays, passed apart to borrow them apart
pub(crate) fn pair_contacts(
    law: &ContactLaw,
    domain: &crate::geometry::Domain,
    list: &mut crate::neighbour::NeighbourList,
    s: State<'_>,
    f: &mut [[f64; 3]],
    t: &mut [[f64; 3]],
    dt: f64,
    virial_xy: &mut f64,
) {
    use crate::vec3::{add_assign, clear, cross, sub_assign};
    let n = s.x.len();
    let uniform = s.uniform_dashpots(law);
    for i in 0..n {
        let (xi, ri) = (s.x[i], s.r[i]);
        // Only near pairs can touch; the others' histories stay zero.
        for q in list.near_start[i]..list.near_start[i + 1] {
            let p = list.near[q] as usize;
            let j = list.partner[p] as usize;
            let d = domain.min_image_wrapped(xi, s.x[j]);
            let dist2 = dot(d, d);
            let rs = ri + s.r[j];
            if dist2 >= rs * rs {
                clear(&mut list.history[p]);
                continue;
            }
            let dist = dist2.sqrt();
            let nrm = scale(d, 1.0 / dist);
            let overlap = rs - dist;
            let li = ri - 0.5 * overlap;
            let lj = s.r[j] - 0.5 * overlap;
            // Contact-point velocities: v + w x (lever vector from the centre).
            let (ai, aj) = (scale(nrm, li), scale(nrm, -lj));
            let vch = sub(
                add(s.v[j], cross(s.w[j], aj)),
                add(s.v[i], cross(s.w[i], ai)),
            );
            let vc = sub(
                add(s.vp[j], cross(s.wp[j], aj)),
                add(s.vp[i], cross(s.wp[i], ai)),
            );
            let dashpots = uniform.unwrap_or_else(|| s.pair_dashpots(law, i, j));
            let c = law.evaluate_damped(overlap, nrm, vch, vc, dashpots, &mut list.history[p], dt);
            let fj = add(scale(nrm, c.normal), c.tangential);
            *virial_xy += 0.5 * (d[0] * fj[1] + d[1] * fj[0]);
            add_assign(&mut f[j], fj);
            sub_assign(&mut f[i], fj);
            // Torque on i: (l_i n) x (-F_t); on j: (-l_j n) x F_t.
            let tq = cross(nrm, c.tangential);
            sub_assign(&mut t[i], scale(tq, li));
            sub_assign(&mut t[j], scale(tq, lj));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contact with its dashpots given is the contact, bit for bit (what the pass over
    /// equal particles relies on).
    #[test]
    fn given_dashpots_give_the_same_bits() {
        let law = ContactLaw::new(&ContactParams {
            normal_restitution: 0.7,
            tangential_restitution: 0.5,
            tangential_stiffness: 500.0,
            ..ContactParams::default()
        });
        let n = [0.6, 0.8, 0.0];
        for (overlap, v) in [(1e-10, [1e-3, -2e-3, 5e-4]), (3e-9, [0.5, 0.1, -0.2])] {
            let (mut a, mut b) = ([1e-11, -2e-11, 3e-12], [1e-11, -2e-11, 3e-12]);
            let f = law.evaluate(overlap, n, v, v, 1e-16, 3e-17, &mut a, 1e-10);
            let g =
                law.evaluate_damped(overlap, n, v, v, law.dashpots(1e-16, 3e-17), &mut b, 1e-10);
            assert_eq!(f, g);
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
        }
    }

    /// beta(e) inverts e = exp(-beta pi / sqrt(1 - beta^2)) (analytic damped oscillator).
    #[test]
    fn damping_ratio_inverts_restitution() {
        assert_eq!(damping_ratio(1.0), 0.0);
        for e in [0.1, 0.3, 0.5, 0.9, 0.99] {
            let b = damping_ratio(e);
            let back = (-b * std::f64::consts::PI / (1.0 - b * b).sqrt()).exp();
            assert!((back - e).abs() < 1e-14);
        }
    }

    /// Coulomb cap: a large sliding velocity saturates |F_t| at mu |f_n|, opposing v_t, and the
    /// history is consistent with the cap.
    #[test]
    fn coulomb_cap_and_history() {
        let law = ContactLaw::new(&ContactParams {
            tangential_stiffness: 500.0,
            ..ContactParams::default()
        });
        let mut xi = [0.0; 3];
        let n = [0.0, 1.0, 0.0];
        let f = law.evaluate(
            1e-9,
            n,
            [5.0, 0.0, 0.0],
            [5.0, 0.0, 0.0],
            1e-16,
            3e-17,
            &mut xi,
            1e-10,
        );
        let cap = law.mu * f.normal.abs();
        assert!((norm(f.tangential) - cap).abs() < 1e-12 * cap);
        assert!(f.tangential[0] < 0.0);
        assert!(
            (law.kt * xi[0] + f.tangential[0]).abs()
                <= 1e-9 * cap + 2.0 * law.beta_t * (3e-17 * law.kt).sqrt() * 5.0
        );
        // Stick: tiny v_t stays below the cap and the spring alone acts (e_t = 1 -> no dashpot).
        let elastic = ContactLaw::new(&ContactParams {
            tangential_restitution: 1.0,
            tangential_stiffness: 500.0,
            ..ContactParams::default()
        });
        let mut xi = [0.0; 3];
        let f = elastic.evaluate(
            1e-9,
            n,
            [1e-6, 0.0, 0.0],
            [1e-6, 0.0, 0.0],
            1e-16,
            3e-17,
            &mut xi,
            1e-10,
        );
        assert!((f.tangential[0] + 500.0 * 1e-16).abs() < 1e-25);
    }

    /// The history is rotated into the new tangent plane with its length kept.
    #[test]
    fn history_rotation() {
        let law = ContactLaw::new(&ContactParams {
            friction: 1e9,
            ..ContactParams::default()
        });
        let mut xi = [1e-9, 0.0, 0.0];
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let n = [s, s, 0.0];
        law.evaluate(1e-9, n, [0.0; 3], [0.0; 3], 1e-16, 3e-17, &mut xi, 1e-10);
        assert!(dot(xi, n).abs() < 1e-24);
        assert!((norm(xi) - 1e-9).abs() < 1e-24);
    }
}
