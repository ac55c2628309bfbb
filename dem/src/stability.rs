//! Stability check of dt_p against the contact period 2 pi sqrt(m*/kn), the tangential, rolling and twisting springs, the DLVO stiffness and the drag relaxation times.
//!
//! Velocity Verlet on a linear oscillator of angular frequency w with damping ratio beta is
//! stable for dt < (2/w)(sqrt(1 + beta^2) - beta) (central-difference bound; 2/w undamped);
//! a relaxation of time tau (drag) is stable for dt < 2 tau. The solver refuses
//! dt > dt_safety * (smallest bound).

use crate::contact::ContactLaw;
use crate::integrator::DemSolver;
use crate::{DemParams, Dlvo, Particles};
use std::f64::consts::PI;

/// Time scales of the scene and the time-step bound they give.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityReport {
    /// Time step in use, s.
    pub dt: f64,
    /// Normal contact period 2 pi sqrt(m*/kn) of the lightest pair (m* = m_min/2), s.
    pub contact_period: f64,
    /// Duration of that contact (half the damped period), s.
    pub contact_duration: f64,
    /// Steps per contact duration at dt.
    pub steps_per_contact: f64,
    /// Tangential period 2 pi sqrt(m_t/kt) of the lightest pair (m_t = m_min/7), s (inf if kt = 0).
    pub tangential_period: f64,
    /// Period 2 pi sqrt(m_r/k_r) of the rolling spring for the lightest pair (rolling mass
    /// 1/m_r = R^2 (1/I_i + 1/I_j) of the smallest sphere against the smallest or the
    /// largest: 0.8 m for equal spheres), s (inf when off).
    pub rolling_period: f64,
    /// Period of the twisting spring, likewise, s (inf when off).
    pub twisting_period: f64,
    /// Largest DLVO stiffness |dF/dh| (at the clamp gap) of the smallest pair, N/m (0 if off).
    pub dlvo_stiffness: f64,
    /// Period 2 pi / w of the DLVO stiffness for the most sensitive particle, s (inf if off).
    pub dlvo_period: f64,
    /// Shortest Stokes-drag relaxation time, translation m/(6 pi mu a) or rotation
    /// I/(8 pi mu a^3), s (None without the drag closure).
    pub drag_relaxation_time: Option<f64>,
    /// Velocity Verlet stability limit (smallest bound), s.
    pub max_stable_dt: f64,
    /// Largest accepted dt = dt_safety * max_stable_dt, s.
    pub recommended_max_dt: f64,
    /// Name of the limiting mechanism with its time scale.
    pub limiting: String,
    /// The most particle steps the DLVO forces may be evaluated apart
    /// ([`crate::DlvoInterval`]): `k dt` within `dt_safety` times the DLVO stiffness's
    /// velocity Verlet bound and within [`DLVO_INTERVAL_CONTACT_FRACTION`] of the contact
    /// period, at most [`DLVO_INTERVAL_MAX`]; 1 where DLVO is off.
    pub max_dlvo_interval: u32,
}

/// The longest DLVO interval as a fraction of the normal contact period: a third, below the
/// first resonance of impulse multiple time stepping at half the fast period (Biesiadecki
/// & Skeel 1993, J. Comput. Phys. 109, 318) with a margin.
pub const DLVO_INTERVAL_CONTACT_FRACTION: f64 = 1.0 / 3.0;

/// The most particle steps between DLVO evaluations, whatever the bounds: past it the
/// saving is small next to the stages evaluated every step.
pub const DLVO_INTERVAL_MAX: u32 = 16;

fn damped_bound(omega: f64, beta: f64) -> f64 {
    if omega > 0.0 {
        2.0 / omega * ((1.0 + beta * beta).sqrt() - beta)
    } else {
        f64::INFINITY
    }
}

impl StabilityReport {
    pub(crate) fn compute(s: &DemSolver) -> Self {
        Self::of(&s.params, &s.particles)
    }

    /// The report of these parameters and particles, without building a solver (what
    /// [`DemSolver::new`] checks `params.dt` against).
    pub fn of(params: &DemParams, p: &Particles) -> Self {
        let n = p.len();
        let dt = params.dt;
        let mut m_min = f64::INFINITY;
        let mut r_over_m = 0.0f64;
        for i in 0..n {
            m_min = m_min.min(p.mass(i));
            r_over_m = r_over_m.max(p.radius[i] / p.mass(i));
        }
        if n == 0 {
            m_min = f64::INFINITY;
        }
        // Lightest pair (two smallest masses bound it by m_min/2); one particle: wall, m* = m.
        let m_star = if n >= 2 { 0.5 * m_min } else { m_min };
        let law = &ContactLaw::new(&params.contact);
        let wn = (law.kn / m_star).sqrt();
        let contact_period = 2.0 * PI / wn;
        let contact_duration = PI / (wn * (1.0 - law.beta_n * law.beta_n).sqrt());
        let m_t = if n >= 2 { m_min / 7.0 } else { m_min / 3.5 };
        let wt = (law.kt / m_t).sqrt();
        let tangential_period = if wt > 0.0 {
            2.0 * PI / wt
        } else {
            f64::INFINITY
        };
        let mut bounds: Vec<(f64, String)> = vec![
            (
                damped_bound(wn, law.beta_n),
                format!(
                    "the normal contact spring (kn = {:e} N/m, m* = {m_star:e} kg, contact period \
                     2 pi sqrt(m*/kn) = {contact_period:e} s)",
                    law.kn
                ),
            ),
            (
                damped_bound(wt, law.beta_t),
                format!(
                    "the tangential contact spring (kt = {:e} N/m, period {tangential_period:e} s)",
                    law.kt
                ),
            ),
        ];
        // Rolling and twisting springs on the rolling mass 1/m_r = R^2 (1/I_i + 1/I_j),
        // damped with the tangential damping ratio. Its least is the smallest sphere's
        // against either the smallest (0.8 m of two equal spheres) or the largest (down to
        // 0.4 m at large radius ratios).
        let c = &params.contact;
        let pick = |better: fn(f64, f64) -> bool| {
            (0..n).fold(None, |best: Option<usize>, i| match best {
                Some(b) if !better(p.radius[i], p.radius[b]) => Some(b),
                _ => Some(i),
            })
        };
        let m_r = match (pick(|a, b| a < b), pick(|a, b| a > b)) {
            (Some(s), Some(l)) => {
                let rolling_mass = |i: usize, j: usize| {
                    let rr = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                    crate::rolling::rolling_mass(rr, 1.0 / p.inertia(i), 1.0 / p.inertia(j))
                };
                rolling_mass(s, s).min(rolling_mass(s, l))
            }
            _ => f64::INFINITY,
        };
        let mut spring = |k: f64, what: &str| {
            let w = (k / m_r).sqrt();
            if k > 0.0 && n >= 2 {
                let period = 2.0 * PI / w;
                bounds.push((
                    damped_bound(w, law.beta_t),
                    format!("the {what} spring (k = {k:e} N/m, period {period:e} s)"),
                ));
                period
            } else {
                f64::INFINITY
            }
        };
        let rolling_period = spring(c.rolling_stiffness, "rolling");
        let twisting_period = spring(c.twisting_stiffness, "twisting");
        let (dlvo_stiffness, dlvo_period) = match &params.dlvo.as_ref().map(Dlvo::new) {
            Some(d) if n > 0 => {
                let c = d.stiffness_per_radius();
                let r_min = p.radius.iter().cloned().fold(f64::INFINITY, f64::min);
                let w = (c * r_over_m).sqrt();
                let period = if w > 0.0 { 2.0 * PI / w } else { f64::INFINITY };
                bounds.push((
                    damped_bound(w, 0.0),
                    format!(
                        "the DLVO stiffness at the {:e} m clamp gap ({:e} N/m per m of reduced \
                         radius, period {period:e} s)",
                        d.min_gap, c
                    ),
                ));
                (c * 0.5 * r_min, period)
            }
            _ => (0.0, f64::INFINITY),
        };
        let drag_relaxation_time = params.stokes_drag.as_ref().map(|d| {
            let mut tau = f64::INFINITY;
            for i in 0..n {
                let a = p.radius[i];
                let tt = p.mass(i) / (6.0 * PI * d.viscosity * a);
                let tr = p.inertia(i) / (8.0 * PI * d.viscosity * a * a * a);
                tau = tau.min(tt).min(tr);
            }
            bounds.push((
                2.0 * tau,
                format!("the Stokes-drag relaxation time ({tau:e} s; explicit limit 2 tau)"),
            ));
            tau
        });
        let dlvo_bound = if dlvo_period.is_finite() {
            params.dt_safety * dlvo_period / PI
        } else {
            f64::INFINITY
        };
        let interval = dlvo_bound.min(DLVO_INTERVAL_CONTACT_FRACTION * contact_period) / dt;
        let max_dlvo_interval = if params.dlvo.is_none() || n < 1 || !interval.is_finite() {
            1
        } else {
            (interval.floor() as u32).clamp(1, DLVO_INTERVAL_MAX)
        };
        let (max_stable_dt, limiting) = bounds
            .into_iter()
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("at least the contact bound");
        Self {
            dt,
            contact_period,
            contact_duration,
            steps_per_contact: contact_duration / dt,
            tangential_period,
            rolling_period,
            twisting_period,
            dlvo_stiffness,
            dlvo_period,
            drag_relaxation_time,
            max_stable_dt,
            recommended_max_dt: params.dt_safety * max_stable_dt,
            limiting,
            max_dlvo_interval,
        }
    }
}
