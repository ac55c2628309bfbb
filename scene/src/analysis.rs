//! Scene analysis: which stages a scene does not need, decided from the config alone before
//! any solver starts, printed by `slurry check` and `slurry run`, recorded in `summary.json`
//! and obeyed by the solvers (each solver calls the same function, so they cannot disagree).
//!
//! Decided here (config only):
//! - **particle process** ([`particle_process`]): without particles the particle role is
//!   served by an idle thread of the coupler instead of a process (and the fluid has no
//!   immersed boundary), exact;
//! - **advection** ([`advection`]): off (Stokes flow) when the particle and gap Reynolds
//!   numbers are below [`STOKES_REYNOLDS`] and [`STOKES_GAP_REYNOLDS`], an approximation
//!   whose size is stated (exact without particles: plane Couette flow);
//! - **torque integration** ([`torque`]): off when nothing can exert a torque, exact;
//! - **contact search** ([`contact_search`]): off when no pair exists, exact;
//! - **DLVO** ([`dlvo`]): off when negligible at every reachable gap against the shear drag
//!   ([`DLVO_NEGLIGIBLE`]), an approximation.
//!
//! `analysis.skip_unneeded = false` computes everything (the bench compares both).

use crate::config::{Advection, Arrangement, Config, DragClosure, Motion, YBoundary};

/// Particle Reynolds number `ρ (γ̇ a + |v| + |ω| a) a / μ` ([`scene_reynolds`]) below which
/// `fluid.advection = "auto"` drops the advective term.
///
/// The first inertial correction to the viscosity of a dilute suspension in shear is
/// `1.34 φ Re^(3/2)` with `Re = ρ γ̇ a² / μ` (Lin, Peery & Schowalter 1970, J. Fluid Mech. 44, 1):
/// at `Re = 1e-3` it is `4.2e-5 φ`, far below the error bar of a run.
pub const STOKES_REYNOLDS: f64 = 1e-3;

/// Gap Reynolds number `ρ γ̇ (Ly/2)² / μ` below which the box also counts as Stokes flow:
/// half the gap is then within `0.32 sqrt(ν/γ̇)`, the distance at which inertia starts to
/// reshape a particle's disturbance flow (the inertial screening length of shear flow).
pub const STOKES_GAP_REYNOLDS: f64 = 0.1;

/// One stage the analysis considered.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The stage, e.g. "advection".
    pub stage: &'static str,
    /// Whether the stage is skipped.
    pub skipped: bool,
    /// Why, with the numbers that decided it.
    pub reason: String,
    /// Whether skipping it changes the answer (false: exact, e.g. a force that is zero).
    pub approximation: bool,
}

impl Decision {
    fn keep(stage: &'static str, reason: String) -> Self {
        Self {
            stage,
            skipped: false,
            reason,
            approximation: false,
        }
    }

    fn skip(stage: &'static str, reason: String, approximation: bool) -> Self {
        Self {
            stage,
            skipped: true,
            reason,
            approximation,
        }
    }

    /// One line for `slurry check`: "advection   skipped (approximation): ...".
    pub fn line(&self) -> String {
        let what = match (self.skipped, self.approximation) {
            (false, _) => "computed",
            (true, false) => "skipped (exact)",
            (true, true) => "skipped (approximation)",
        };
        format!("{:<17} {what}: {}", self.stage, self.reason)
    }
}

/// The Reynolds numbers of a scene with particles: of the particles, `ρ (γ̇ a + |v|) a / μ`
/// (|v| the largest initial surface speed `|v| + |ω| a` of a `"list"` arrangement), and of
/// the gap, `ρ γ̇ (Ly/2)² / μ`; or why they are not known before the run (a body force
/// drives a flow of unknown speed).
pub fn scene_reynolds(config: &Config) -> Result<(f64, f64), String> {
    if config.fluid.body_force.iter().any(|&g| g != 0.0) {
        return Err("a body force drives the flow: its speed is not known before the run".into());
    }
    let f = &config.fluid;
    let a = 0.5 * config.particles.diameter;
    let shear = if config.domain.y_boundary == YBoundary::Walls {
        config.shear.rate.abs()
    } else {
        0.0
    };
    // The fastest initial surface speed of a "list" arrangement: |v| + |omega| a.
    let norm = |v: &[f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let v_max = if config.particles.arrangement == Arrangement::List {
        let p = &config.particles;
        let speed = p.velocities.iter().map(norm).fold(0.0, f64::max);
        let spin = p.angular_velocities.iter().map(norm).fold(0.0, f64::max);
        speed + spin * a
    } else {
        0.0
    };
    let half_gap = 0.5 * config.domain.size[1];
    let re_p = f.density * (shear * a + v_max) * a / f.viscosity;
    let re_gap = f.density * shear * half_gap * half_gap / f.viscosity;
    Ok((re_p, re_gap))
}

/// The advective term of eq. (3): computed, or dropped as Stokes flow.
pub fn advection(config: &Config) -> Decision {
    const STAGE: &str = "advection";
    match config.fluid.advection {
        Advection::On => return Decision::keep(STAGE, "fluid.advection = \"on\"".into()),
        Advection::Off => {
            return Decision::skip(
                STAGE,
                "fluid.advection = \"off\": Stokes mode, the inertial term of the \
                 Navier-Stokes equations neglected"
                    .into(),
                true,
            );
        }
        Advection::Auto => {}
    }
    if !config.analysis.skip_unneeded {
        return Decision::keep(STAGE, "analysis.skip_unneeded = false".into());
    }
    // Only the staggered DNS has a Stokes mode; another fluid program (fluid-lbm, a third
    // party's) solves its own equations.
    let program = std::path::Path::new(&config.coupling.fluid_program);
    if program.file_name().is_some_and(|n| n != "fluid") {
        return Decision::keep(
            STAGE,
            format!(
                "coupling.fluid_program = {:?} solves its own equations (only the DNS \
                 program `fluid` has a Stokes mode)",
                config.coupling.fluid_program
            ),
        );
    }
    let (re_p, re_gap) = match scene_reynolds(config) {
        Err(why) => return Decision::keep(STAGE, why),
        Ok(re) => re,
    };
    if config.particle_count() == 0 {
        return Decision::skip(
            STAGE,
            "no particles and no body force: plane Couette flow (or rest), whose advective \
             term is zero"
                .into(),
            false,
        );
    }
    let numbers = format!(
        "particle Reynolds number rho (gamma_dot a + |v|) a / mu = {re_p:.2e} (limit {STOKES_REYNOLDS:e}), \
         gap Reynolds number rho gamma_dot (Ly/2)^2 / mu = {re_gap:.2e} (limit {STOKES_GAP_REYNOLDS:e})"
    );
    if re_p < STOKES_REYNOLDS && re_gap < STOKES_GAP_REYNOLDS {
        Decision::skip(
            STAGE,
            format!(
                "Stokes flow: {numbers}; the inertial viscosity correction 1.34 phi Re^1.5 \
                 (Lin et al. 1970) is {:.1e} phi",
                1.34 * re_p.powf(1.5)
            ),
            true,
        )
    } else {
        Decision::keep(STAGE, format!("inertia may matter: {numbers}"))
    }
}

/// The angular velocity update of the particles: needed only when something can exert a
/// torque. In a coupled run the fluid always can (unless the particles are held); alone,
/// only friction (tangential contact forces) and the Stokes-drag closure can, since the
/// normal contact and the DLVO forces are central. `coupled` is false for `dem run`.
pub fn torque(config: &Config, coupled: bool) -> Decision {
    const STAGE: &str = "torque";
    let p = &config.particles;
    let c = &config.contact;
    if !config.analysis.skip_unneeded {
        return Decision::keep(STAGE, "analysis.skip_unneeded = false".into());
    }
    if p.motion == Motion::Fixed {
        return Decision::skip(STAGE, "the particles are held fixed".into(), false);
    }
    if p.motion == Motion::Prescribed {
        return Decision::skip(
            STAGE,
            "the particles move as prescribed: no force or torque is integrated".into(),
            false,
        );
    }
    if coupled {
        return Decision::keep(STAGE, "the fluid exerts a torque on free particles".into());
    }
    if p.drag_closure == DragClosure::Stokes {
        return Decision::keep(STAGE, "the Stokes-drag closure exerts a torque".into());
    }
    if c.friction == 0.0 || c.tangential_stiffness == 0.0 {
        return Decision::skip(
            STAGE,
            format!(
                "no tangential contact force (contact.friction = {}, \
                 contact.tangential_stiffness = {}) and no fluid: every force is central",
                c.friction, c.tangential_stiffness
            ),
            false,
        );
    }
    Decision::keep(STAGE, "friction exerts a torque at contacts".into())
}

/// The pair search (neighbour list) and the pair forces: needed when a pair exists.
pub fn contact_search(config: &Config) -> Decision {
    const STAGE: &str = "contact search";
    let n = config.particle_count();
    if !config.analysis.skip_unneeded {
        return Decision::keep(STAGE, "analysis.skip_unneeded = false".into());
    }
    if n <= 1 {
        return Decision::skip(STAGE, format!("{n} particle(s): no pair exists"), false);
    }
    Decision::keep(STAGE, format!("{n} particles"))
}

/// The particle solver's process: not started when there are no particles. The protocol
/// still has its particle role (checkpoints, traces and the time loop stay the same), served
/// by a thread of the coupler that has nothing to integrate; the fluid then has no immersed
/// boundary.
pub fn particle_process(config: &Config) -> Decision {
    const STAGE: &str = "particle process";
    let n = config.particle_count();
    if !config.analysis.skip_unneeded {
        return Decision::keep(STAGE, "analysis.skip_unneeded = false".into());
    }
    if n == 0 {
        return Decision::skip(
            STAGE,
            "no particles: the particle role is an idle thread of the coupler, and the fluid \
             has no immersed boundary"
                .into(),
            false,
        );
    }
    Decision::keep(STAGE, format!("{n} particles"))
}

/// DLVO forces below this fraction of the hydrodynamic force scale `6 pi mu a (gamma_dot a)`
/// at every reachable gap are negligible (`analysis.skip_unneeded`): the viscous drag of
/// the shear on one particle. A force a thousand times smaller moves a particle by a
/// thousandth of the distance the shear moves it relative to its neighbour.
pub const DLVO_NEGLIGIBLE: f64 = 1e-3;

/// The DLVO decision: off when the largest DLVO
/// force at any gap the laws are evaluated at (from the clamp `dlvo.min_gap` to the
/// computed cutoff, sphere-sphere or sphere-wall) is below [`DLVO_NEGLIGIBLE`] of the
/// hydrodynamic force scale. Both terms fall off monotonically with the gap, so
/// `|F_vdW| + |F_edl|` at the clamp, with the wall's reduced radius `a` (twice a pair's),
/// bounds it. The bound is per pair (or per wall): a particle with many neighbours within
/// the cutoff feels several such forces, partly cancelling; the bench measures the effect
/// (`slurry bench`, `skip_dlvo`). `alone` (`dem run`): without the drag closure no
/// hydrodynamic force exists to compare with, and DLVO is kept.
pub fn dlvo(config: &Config, alone: bool) -> Decision {
    let v = &config.dlvo;
    let decision = |skipped, reason: String| Decision {
        stage: "DLVO",
        skipped,
        reason,
        approximation: skipped && v.enabled,
    };
    if !v.enabled {
        return decision(true, "switched off (dlvo.enabled = false)".into());
    }
    if !config.analysis.skip_unneeded {
        return decision(false, "analysis.skip_unneeded = false".into());
    }
    if alone && config.particles.drag_closure == DragClosure::None {
        return decision(
            false,
            "no hydrodynamic force to compare with (dem run without the drag closure)".into(),
        );
    }
    let m = dem::Dlvo::new(&config.dlvo_params());
    let a = 0.5 * config.particles.diameter;
    let h = m.min_gap;
    let f_max = m.vdw_force_unclamped(h, a).abs() + m.edl_force_unclamped(h, a).abs();
    let f_hydro =
        6.0 * std::f64::consts::PI * config.fluid.viscosity * a * a * config.shear.rate.abs();
    let ratio = f_max / f_hydro;
    let what = format!(
        "largest force {f_max:.3e} N (at the clamp gap {h:.1e} m; cutoff {:.3e} m) is {ratio:.2e} of \
         the shear drag 6 pi mu a^2 gamma_dot = {f_hydro:.3e} N",
        m.cutoff_gap
    );
    if ratio < DLVO_NEGLIGIBLE {
        decision(true, format!("{what}, below {DLVO_NEGLIGIBLE:e}"))
    } else {
        decision(false, format!("{what}, not below {DLVO_NEGLIGIBLE:e}"))
    }
}

/// Whether the particle solver computes the double-layer force of the DLVO law (asked only
/// where DLVO itself is computed). It is left out where it is below `dlvo.cutoff_tolerance`
/// times the van der Waals force at every gap from the clamp gap on, the relative error the
/// cutoff already makes (`dem::Dlvo::double_layer_share`): a screened double layer, as at
/// pH 1.1 (Debye length 1.1 nm, 1e-4 of the attraction at the 15 nm clamp), costs an
/// exponential per pair and step for nothing. `dem::Dlvo::new` decides by the same rule.
pub fn double_layer(config: &Config) -> Decision {
    let stage = "double layer";
    if !config.analysis.skip_unneeded {
        return Decision::keep(stage, "analysis.skip_unneeded = false".into());
    }
    let m = dem::Dlvo::new(&config.dlvo_params());
    let share = m.double_layer_share();
    let tol = config.dlvo.cutoff_tolerance;
    let what = format!(
        "at most {share:.2e} of the van der Waals force at any gap from the clamp on \
         (Debye length {:.2e} m)",
        m.debye_length()
    );
    if m.double_layer {
        Decision::keep(
            stage,
            format!("{what}, not below dlvo.cutoff_tolerance = {tol:e}"),
        )
    } else {
        Decision::skip(
            stage,
            format!("{what}, below dlvo.cutoff_tolerance = {tol:e}"),
            true,
        )
    }
}

/// The dimensionless groups of a scene (`summary.json`'s definitions). Where the Stokes and
/// Reynolds numbers are small, η_r depends on the Mason number, φ, the ratios of the
/// interaction ranges to the particle size and the structure alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Groups {
    /// Shear drag over the bond: `6 π μ a² γ̇ / F_att`, `F_att` the largest attractive
    /// pair force of two particles (reduced radius a/2) at gaps from the clamp gap to the
    /// cutoff. None without an attraction (DLVO off, or repulsive at every gap).
    pub mason: Option<f64>,
    /// The largest attractive pair force, N (None without one).
    pub bond_force: Option<f64>,
    /// Particle inertia over viscous drag: `2 ρ_p a² γ̇ / (9 μ)`.
    pub stokes: f64,
    /// The particle Reynolds number of the advection rule, `ρ (γ̇ a + |v|) a / μ`
    /// ([`scene_reynolds`]); None where a body force drives a flow of unknown speed.
    pub reynolds: Option<f64>,
}

/// Gaps at which [`groups`] looks for the largest attraction, log-spaced from the clamp
/// gap to the cutoff.
const BOND_SCAN_POINTS: usize = 4000;

/// The [`Groups`] of a scene.
pub fn groups(config: &Config) -> Groups {
    let p = &config.particles;
    let f = &config.fluid;
    let a = 0.5 * p.diameter;
    let rate = config.shear.rate.abs();
    let bond_force = config.dlvo.enabled.then(|| {
        let m = dem::Dlvo::new(&config.dlvo_params());
        let (h0, h1) = (m.min_gap, m.cutoff_gap.max(m.min_gap * (1.0 + 1e-9)));
        (0..BOND_SCAN_POINTS)
            .map(|i| h0 * (h1 / h0).powf(i as f64 / (BOND_SCAN_POINTS - 1) as f64))
            .map(|h| -m.force(h.min(h1 * (1.0 - 1e-12)), 0.5 * a))
            .fold(0.0, f64::max)
    });
    let bond_force = bond_force.filter(|&b| b > 0.0);
    let drag = 6.0 * std::f64::consts::PI * f.viscosity * a * a * rate;
    Groups {
        mason: bond_force.map(|b| drag / b),
        bond_force,
        stokes: 2.0 * p.density * a * a * rate / (9.0 * f.viscosity),
        reynolds: scene_reynolds(config).ok().map(|(re_p, _)| re_p),
    }
}

/// The decisions of a scene, in the order `slurry check` prints them (`coupled`: a coupled
/// run, else a solver alone); the solvers obey the same functions.
pub fn decisions(config: &Config, coupled: bool) -> Vec<Decision> {
    let mut d = vec![
        particle_process(config),
        advection(config),
        torque(config, coupled),
        contact_search(config),
    ];
    if config.particle_count() > 0 {
        let forces = dlvo(config, !coupled);
        let computed = !forces.skipped;
        d.push(forces);
        if computed {
            d.push(double_layer(config));
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The screened double layer of the pH 1.1 water scenes is left out, and computed with
    /// `analysis.skip_unneeded = false`; the glycol's at 1 mM is kept; and the solver's
    /// parameters follow the same decision.
    #[test]
    fn a_screened_double_layer_is_left_out_unless_asked_for() {
        let acid = "[fluid]\ndensity = 997.0\nviscosity = 0.89e-3\n[dlvo]\nhamaker = 1.42e-20\n\
                    zeta_potential = -0.01\nionic_strength = 0.079\nrelative_permittivity = 78.4\n";
        let c = Config::parse(acid, &[]).unwrap();
        let d = double_layer(&c);
        assert!(d.skipped && d.approximation, "{}", d.reason);
        assert!(!dem::Dlvo::new(&c.dlvo_params()).double_layer);
        let all =
            Config::parse(&format!("{acid}[analysis]\nskip_unneeded = false\n"), &[]).unwrap();
        assert!(!double_layer(&all).skipped);
        assert!(dem::Dlvo::new(&all.dlvo_params()).double_layer);
        assert!(!double_layer(&quickstart()).skipped);
        // A non-positive resolved-gap offset of the lubrication is refused by name.
        let e = Config::parse(
            "[lubrication]\nenabled = true\nnormal_offset_cells = 0.0\n",
            &[],
        )
        .unwrap_err();
        assert_eq!(e.key, "lubrication.normal_offset_cells", "{e}");
    }

    fn quickstart() -> Config {
        let mut c = Config::default();
        c.domain.size = [3e-6; 3];
        c.domain.cells = [24; 3];
        c
    }

    #[test]
    fn paper_scenes_are_stokes_flow() {
        // Ethylene glycol at 1e5 1/s, a = 0.27 um, in a 3 um gap.
        let c = quickstart();
        let (re_p, re_gap) = scene_reynolds(&c).unwrap();
        let rel = |x: f64, y: f64| (x / y - 1.0).abs();
        assert!(
            rel(re_p, 1113.0 * 1e5 * 0.27e-6 * 0.27e-6 / 21e-3) < 1e-12,
            "{re_p}"
        );
        assert!(
            rel(re_gap, 1113.0 * 1e5 * 1.5e-6 * 1.5e-6 / 21e-3) < 1e-12,
            "{re_gap}"
        );
        let d = advection(&c);
        assert!(d.skipped && d.approximation, "{d:?}");
        // Without particles the Couette flow has no advective term at all.
        let mut c = quickstart();
        c.particles.volume_fraction = None;
        c.particles.count = Some(0);
        let d = advection(&c);
        assert!(d.skipped && !d.approximation, "{d:?}");
    }

    #[test]
    fn advection_kept_when_inertial_or_asked() {
        let mut c = quickstart();
        c.shear.rate = 1e7; // particle Re = 0.04
        assert!(!advection(&c).skipped);
        let mut c = quickstart();
        c.fluid.advection = Advection::On;
        assert!(!advection(&c).skipped);
        let mut c = quickstart();
        c.analysis.skip_unneeded = false;
        assert!(!advection(&c).skipped);
        let mut c = quickstart();
        c.fluid.body_force = [1.0, 0.0, 0.0];
        assert!(!advection(&c).skipped);
        let mut c = quickstart();
        c.domain.size = [30e-6; 3]; // gap Re = 1.2
        assert!(!advection(&c).skipped);
        let mut c = quickstart();
        c.particles.arrangement = Arrangement::List;
        c.particles.positions = vec![[1e-6; 3]];
        c.particles.angular_velocities = vec![[0.0, 0.0, 1e7]]; // surface 2.7 m/s: Re = 0.04
        assert!(!advection(&c).skipped);
        let mut c = quickstart();
        c.coupling.fluid_program = "fluid-lbm".into();
        assert!(!advection(&c).skipped);
        c.coupling.fluid_program = "/opt/slurry/bin/fluid".into();
        assert!(advection(&c).skipped);
        let mut c = quickstart();
        c.shear.rate = 1e9;
        c.fluid.advection = Advection::Off;
        assert!(advection(&c).skipped);
    }

    #[test]
    fn torque_only_when_something_can_exert_it() {
        let mut c = quickstart();
        assert!(!torque(&c, true).skipped);
        assert!(!torque(&c, false).skipped, "friction 0.1 by default");
        c.contact.friction = 0.0;
        assert!(torque(&c, false).skipped);
        assert!(!torque(&c, true).skipped);
        c.particles.drag_closure = DragClosure::Stokes;
        assert!(!torque(&c, false).skipped);
    }

    #[test]
    fn particle_process_only_with_particles() {
        let mut c = quickstart();
        assert!(!particle_process(&c).skipped);
        c.particles.volume_fraction = None;
        c.particles.count = Some(0);
        assert!(particle_process(&c).skipped);
        c.analysis.skip_unneeded = false;
        assert!(!particle_process(&c).skipped);
    }

    #[test]
    fn contact_search_only_with_pairs() {
        let mut c = quickstart();
        c.particles.volume_fraction = None;
        c.particles.count = Some(1);
        assert!(contact_search(&c).skipped);
        c.particles.count = Some(2);
        assert!(!contact_search(&c).skipped);
    }

    /// Without a double layer (ζ = 0) the bond is eq. (1)'s van der Waals force at the
    /// clamp, A a / (12 h_min²) for two spheres of radius a, and Ma = 6πμa²γ̇ / F_b; with
    /// one, the strongest net attraction, at least that at the clamp. With DLVO off there
    /// is no Mason number.
    #[test]
    fn mason_number_is_drag_over_the_strongest_attraction() {
        let water = "[fluid]\ndensity = 997.0\nviscosity = 0.89e-3\n[shear]\nrate = 1e3\n\
                     [dlvo]\nhamaker = 1.42e-20\nrelative_permittivity = 78.5\n";
        let c = Config::parse(&format!("{water}zeta_potential = 0.0\n"), &[]).unwrap();
        let g = groups(&c);
        let a = 0.27e-6;
        let vdw = 1.42e-20 * a / (12.0 * 15e-9f64.powi(2));
        let bond = g.bond_force.unwrap();
        assert!((bond / vdw - 1.0).abs() < 1e-12, "{bond} vs {vdw}");
        let drag = 6.0 * std::f64::consts::PI * 0.89e-3 * a * a * 1e3;
        assert!((g.mason.unwrap() / (drag / vdw) - 1.0).abs() < 1e-12);
        assert!((g.stokes - 2.0 * 2500.0 * a * a * 1e3 / (9.0 * 0.89e-3)).abs() < 1e-15);
        let c = Config::parse(&format!("{water}zeta_potential = -0.01\n"), &[]).unwrap();
        let m = dem::Dlvo::new(&c.dlvo_params());
        let bond = groups(&c).bond_force.unwrap();
        assert!(bond >= -m.force(m.min_gap, 0.5 * a) && bond < vdw, "{bond}");
        let off = Config::parse("[dlvo]\nenabled = false\n", &[]).unwrap();
        assert_eq!(groups(&off).mason, None);
    }
}
