//! Rolling and twisting resistance of bonded pairs: spring–dashpot–slider on the relative rolling and twisting displacements (Luding 2008), off by default.
//!
//! Luding, "Cohesive, frictional powders: contact models for tension", Granular Matter 10
//! (2008) 235, §2.4; the same model as the `rolling sds` and `twisting sds` sub-models of
//! LAMMPS's `pair granular`. It goes beyond the paper, whose contact law has no rolling or
//! twisting resistance, so that an aggregate is rigid and not a mechanism of spheres rolling
//! on each other.
//!
//! For a pair (i, j), unit normal n from i to j and reduced radius R = r_i r_j / (r_i + r_j),
//! with the angular velocities w:
//! * rolling velocity `v_r = R (w_i - w_j) x n`; the rolling displacement `xi_r` (m) is
//!   rotated into the current tangent plane (keeping its length) and incremented by
//!   `v_r dt`; the rolling "force" `F_r = -k_r xi_r - eta_r v_r` acts at the lever R:
//!   torque `R n x F_r` on i and `-R n x F_r` on j (a couple: no force, so the pair virial
//!   is unchanged);
//! * twisting velocity `v_o = R (w_i - w_j) . n`, displacement `xi_o += v_o dt`,
//!   `F_o = -k_o xi_o - eta_o v_o`, torque `R F_o n` on i and `-R F_o n` on j;
//! * sliders: `|F_r| <= mu_r N` and `|F_o| <= mu_o N`, the displacement reset as in the
//!   Coulomb slider of the tangential contact ([`crate::contact`]), so beyond the limit the
//!   pair rolls (twists) against a constant torque `mu_r N R` (`mu_o N R`);
//! * dashpots `eta = 2 beta(e_t) sqrt(m_r k)` on the rolling mass
//!   `1/m_r = R^2 (1/I_i + 1/I_j)`, with the tangential restitution's damping ratio.
//!
//! Both velocities vanish for a rigid co-rotation (w_i = w_j), so a rigid aggregate turns
//! freely. In the elastic range a relative rotation angle theta costs the torque
//! `k_r R^2 theta` (rolling) and `k_o R^2 theta` (twisting).
//!
//! A pair is bonded, and resists, while it overlaps or, with DLVO, while its surface gap is
//! below the clamp gap and the DLVO force there attracts. The normal load of the sliders is
//! `N = max(f_n, F_a)`: the contact's normal force (spring and dashpot, which in a contact
//! at rest balances what presses the pair together, the attraction included) and the DLVO
//! attraction at the clamp gap `F_a`, which alone holds a pair within the clamp gap short
//! of contact. Walls do not resist rolling.

use crate::contact::{ContactLaw, State, damping_ratio};
use crate::dlvo::Dlvo;
use crate::geometry::Domain;
use crate::neighbour::NeighbourList;
use crate::params::ContactParams;
use crate::vec3::{add, add_assign, cross, dot, norm, scale, sub, sub_assign};

/// The rolling and twisting law of a scene, built when a stiffness is above zero.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollingLaw {
    /// Rolling stiffness k_r, N/m.
    pub kr: f64,
    /// Rolling friction coefficient mu_r.
    pub mu_r: f64,
    /// Twisting stiffness k_o, N/m.
    pub ko: f64,
    /// Twisting friction coefficient mu_o.
    pub mu_o: f64,
    /// Damping ratio of both, beta(e_t).
    pub beta: f64,
    /// Normal contact stiffness and damping ratio (for the contact's normal force), N/m.
    kn: f64,
    beta_n: f64,
    /// Gap below which a non-touching pair is bonded (the DLVO clamp gap; 0 without DLVO), m.
    bond_gap: f64,
    /// DLVO attraction at the clamp gap per metre of reduced radius, N/m (0 where it repels).
    attraction_per_radius: f64,
}

impl RollingLaw {
    /// The law of these contact parameters and DLVO model, or None when both stiffnesses are
    /// zero (the paper's contact law).
    pub fn new(p: &ContactParams, dlvo: Option<&Dlvo>) -> Option<Self> {
        if p.rolling_stiffness == 0.0 && p.twisting_stiffness == 0.0 {
            return None;
        }
        let law = ContactLaw::new(p);
        let (bond_gap, attraction_per_radius) = match dlvo {
            Some(d) => (d.min_gap, (-d.force(d.min_gap, 1.0)).max(0.0)),
            None => (0.0, 0.0),
        };
        Some(Self {
            kr: p.rolling_stiffness,
            mu_r: p.rolling_friction,
            ko: p.twisting_stiffness,
            mu_o: p.twisting_friction,
            beta: damping_ratio(p.tangential_restitution),
            kn: law.kn,
            beta_n: law.beta_n,
            bond_gap: if attraction_per_radius > 0.0 {
                bond_gap
            } else {
                0.0
            },
            attraction_per_radius,
        })
    }

    /// Surface gap below which a non-touching pair is bonded, m.
    pub fn bond_gap(&self) -> f64 {
        self.bond_gap
    }

    /// Rolling and twisting torques of one bonded pair: updates the displacements `h`
    /// (rolling xyz, twisting; m) and returns the torque on i (that on j is its negative),
    /// N m. `n` unit normal i -> j, `rr` reduced radius (m), `load` the sliders' normal load
    /// (N), `dw_half` and `dw` the relative angular velocity w_i - w_j at the half step
    /// (increments the displacements) and predicted at the full step (drives the dashpots),
    /// `m_r` the rolling mass (kg), `dt` s.
    #[allow(clippy::too_many_arguments)] // the pair's kinematics, each named by its role
    #[inline]
    pub fn torque(
        &self,
        n: [f64; 3],
        rr: f64,
        load: f64,
        dw_half: [f64; 3],
        dw: [f64; 3],
        m_r: f64,
        h: &mut [f64; 4],
        dt: f64,
    ) -> [f64; 3] {
        // Without a rolling spring the rolling displacement is not kept (it would only grow).
        let mut xi = if self.kr > 0.0 {
            [h[0], h[1], h[2]]
        } else {
            [0.0; 3]
        };
        let old = norm(xi);
        if old > 0.0 {
            let proj = sub(xi, scale(n, dot(xi, n)));
            let pn = norm(proj);
            xi = if pn > 0.0 {
                scale(proj, old / pn)
            } else {
                [0.0; 3]
            };
        }
        let vr_half = scale(cross(dw_half, n), rr);
        let vr = scale(cross(dw, n), rr);
        if self.kr > 0.0 {
            xi = add(xi, scale(vr_half, dt));
        }
        let eta_r = 2.0 * self.beta * (m_r * self.kr).sqrt();
        let mut fr = sub(scale(xi, -self.kr), scale(vr, eta_r));
        let limit = self.mu_r * load;
        let frm = norm(fr);
        if frm > limit {
            fr = if frm > 0.0 {
                scale(fr, limit / frm)
            } else {
                [0.0; 3]
            };
            xi = if self.kr > 0.0 && limit > 0.0 {
                scale(add(fr, scale(vr, eta_r)), -1.0 / self.kr)
            } else {
                [0.0; 3]
            };
        }
        let vo_half = rr * dot(dw_half, n);
        let vo = rr * dot(dw, n);
        let mut xo = if self.ko > 0.0 {
            h[3] + vo_half * dt
        } else {
            0.0
        };
        let eta_o = 2.0 * self.beta * (m_r * self.ko).sqrt();
        let mut fo = -self.ko * xo - eta_o * vo;
        let limit = self.mu_o * load;
        if fo.abs() > limit {
            fo = limit.copysign(fo);
            xo = if self.ko > 0.0 && limit > 0.0 {
                -(fo + eta_o * vo) / self.ko
            } else {
                0.0
            };
        }
        *h = [xi[0], xi[1], xi[2], xo];
        add(scale(cross(n, fr), rr), scale(n, rr * fo))
    }
}

/// Rolling mass m_r, kg: 1/m_r = R^2 (1/I_i + 1/I_j) (inverse inertias in 1/(kg m^2), R m).
#[inline]
pub fn rolling_mass(rr: f64, inv_ii: f64, inv_ij: f64) -> f64 {
    1.0 / (rr * rr * (inv_ii + inv_ij))
}

/// Rolling and twisting torques of all bonded listed pairs, added to `t` (N m). Pairs not
/// bonded get their displacements cleared (the bond has broken).
pub(crate) fn pair_rolling(
    law: &RollingLaw,
    domain: &Domain,
    list: &mut NeighbourList,
    s: State<'_>,
    t: &mut [[f64; 3]],
    dt: f64,
) {
    for i in 0..s.x.len() {
        let (xi, ri) = (s.x[i], s.r[i]);
        // Only near pairs (within the bond gap, `NeighbourList::set_near_gap`) can be
        // bonded; the others' displacements stay zero.
        for q in list.near_start[i]..list.near_start[i + 1] {
            let p = list.near[q] as usize;
            let j = list.partner[p] as usize;
            let rj = s.r[j];
            let d = domain.min_image_wrapped(xi, s.x[j]);
            let dist2 = dot(d, d);
            let reach = ri + rj + law.bond_gap;
            if dist2 >= reach * reach {
                list.roll[p] = [0.0; 4];
                continue;
            }
            let dist = dist2.sqrt();
            let nrm = scale(d, 1.0 / dist);
            let rr = ri * rj / (ri + rj);
            let overlap = ri + rj - dist;
            let contact = if overlap > 0.0 {
                // The contact's normal force, as `ContactLaw::evaluate` computes it (the
                // spin adds no normal component to the contact-point velocity).
                let m_eff = crate::contact::effective_mass(s.inv_m[i], s.inv_m[j]);
                let eta_n = 2.0 * law.beta_n * (m_eff * law.kn).sqrt();
                law.kn * overlap - eta_n * dot(sub(s.vp[j], s.vp[i]), nrm)
            } else {
                0.0
            };
            let load = contact.max(law.attraction_per_radius * rr);
            let m_r = rolling_mass(rr, s.inv_i[i], s.inv_i[j]);
            let tq = law.torque(
                nrm,
                rr,
                load,
                sub(s.w[i], s.w[j]),
                sub(s.wp[i], s.wp[j]),
                m_r,
                &mut list.roll[p],
                dt,
            );
            add_assign(&mut t[i], tq);
            sub_assign(&mut t[j], tq);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> RollingLaw {
        RollingLaw::new(
            &ContactParams {
                rolling_stiffness: 2.0,
                rolling_friction: 0.1,
                twisting_stiffness: 1.0,
                twisting_friction: 0.05,
                tangential_restitution: 1.0,
                ..ContactParams::default()
            },
            None,
        )
        .unwrap()
    }

    /// The paper's law (both stiffnesses zero) builds no rolling law.
    #[test]
    fn off_by_default() {
        assert!(RollingLaw::new(&ContactParams::default(), None).is_none());
    }

    /// A rigid co-rotation (w_i = w_j) has no rolling or twisting velocity: no torque, and
    /// the displacements stay zero.
    #[test]
    fn no_torque_for_co_rotation() {
        let mut h = [0.0; 4];
        let t = law().torque(
            [1.0, 0.0, 0.0],
            1e-7,
            1e-12,
            [0.0; 3],
            [0.0; 3],
            1e-16,
            &mut h,
            1e-10,
        );
        assert_eq!((t, h), ([0.0; 3], [0.0; 4]));
    }

    /// Below the limit the spring acts: a rolling displacement xi along y gives the torque
    /// R n x (-k_r xi) on i, opposing the relative spin that built it; beyond the limit the
    /// torque is mu_r N R and the displacement is reset to the limit.
    #[test]
    fn spring_then_slider() {
        let l = law();
        let (n, rr, load) = ([1.0, 0.0, 0.0], 1e-7, 1e-12);
        // Relative spin (w_i - w_j) along z: v_r = R w x n along y.
        let mut h = [0.0, 1e-14, 0.0, 0.0];
        let t = l.torque(n, rr, load, [0.0; 3], [0.0; 3], 1e-16, &mut h, 1e-10);
        // n x (-k xi y) = -k xi z, times R.
        assert!((t[2] + rr * 2.0 * 1e-14).abs() < 1e-30, "{t:?}");
        let mut h = [0.0, 1e-9, 0.0, 0.0];
        let t = l.torque(n, rr, load, [0.0; 3], [0.0; 3], 1e-16, &mut h, 1e-10);
        assert!((t[2] + rr * 0.1 * load).abs() < 1e-12 * rr * load, "{t:?}");
        assert!((h[1] - 0.1 * load / 2.0).abs() < 1e-12 * h[1], "{h:?}");
        // Twisting: xi_o beyond mu_o N / k_o is capped likewise, the torque along n.
        let mut h = [0.0, 0.0, 0.0, 1e-9];
        let t = l.torque(n, rr, load, [0.0; 3], [0.0; 3], 1e-16, &mut h, 1e-10);
        assert!((t[0] + rr * 0.05 * load).abs() < 1e-12 * rr * load, "{t:?}");
    }
}
