//! `slurry check`: the scene as it will run, its bounds and its cost.

use std::fmt::Write;
use std::path::Path;

use crate::validate::{self, Start};
use crate::{EXIT_CONFIG, Transport};
use slurry_scene::config::{Arrangement, Config, ParticleStep, Viscous, YBoundary};
use slurry_scene::plan::Plan;

/// The cost model of `slurry check`'s estimate, fitted to twelve scenes measured on the
/// development VM (2 cores; `docs/performance.md` § The cost estimate): the quickstart,
/// `fig6_dispersed`, `fig6_agglomerated` at its 24³ box and at Table 1's 40 × 40 × 80
/// (serial and parallel, with kept bands and without), a particle-free 40³ box,
/// `fig5_concentration` at φ = 0.3 with and without lubrication, and `sec44_aggregates`'
/// blocks. Within 35 % of each one's wall time. Only for the estimate.
mod cost {
    /// Fluid time per cell and fluid step, s (the particle-free 40³ step: 2.4 ms).
    pub const FLUID_PER_CELL: f64 = 38e-9;
    /// Immersed-boundary time per particle and fluid step, s, its bands kept (the
    /// forcing passes and the momentum sums at d/Δ = 4.3).
    pub const FLUID_PER_PARTICLE: f64 = 5.2e-6;
    /// A band computed again, per particle, s (the bands of Table 1's agglomerated scene
    /// every step against kept ones: 17.5 µs).
    pub const FLUID_PER_BAND: f64 = 17.5e-6;
    /// Particle time per particle and sub-step, s, without neighbours in reach.
    pub const DEM_PER_PARTICLE: f64 = 45e-9;
    /// Particle time per neighbour within the pair reach, per particle and sub-step, s
    /// (the DLVO pairs dominate: 14 neighbours in the agglomerated scenes' 0.47 µm
    /// cutoff cost 70 ns).
    pub const DEM_PER_NEIGHBOUR: f64 = 5e-9;
    /// Rolling and twisting resistance, per particle and sub-step, s (Table 1's
    /// agglomerated particle scene from a random start: +16.8 µs a step for 758 particles,
    /// `cargo bench -p dem --bench table1`).
    pub const ROLLING_PER_PARTICLE: f64 = 22e-9;
    /// A touching pair's contact force, per pair and sub-step, s (Table 1's agglomerated
    /// scene at Z = 2: about 27 µs a sub-step for 758 bonds).
    pub const CONTACT_PER_PAIR: f64 = 33e-9;
    /// A touching pair's rolling and twisting springs, per pair and sub-step, s
    /// (`configs/sec44_aggregates.toml`'s blocks: contacts and springs 68 ns a pair).
    pub const ROLLING_PER_PAIR: f64 = 37e-9;
    /// The lubrication correction, per pair within its normal activation gap and sub-step,
    /// s (`fig5_concentration` at φ = 0.3 in Table 1's box: 106 µs a sub-step for about
    /// 1 160 such pairs).
    pub const LUBRICATION_PER_PAIR: f64 = 95e-9;
    /// The fluid's time in the parallel scheme against the serial one's: its threads share
    /// the cores with the particle solver's instead of having both while the particles
    /// wait (Table 1's agglomerated scene to strain 0.2, the DLVO forces every 4 steps:
    /// fluid compute 12.5-13.0 s parallel against 9.9-10.7 s serial; its dispersed scene
    /// at 1.2e4 1/s to strain 1: 45.3 s against 35.0 s).
    pub const PARALLEL_FLUID: f64 = 1.25;
    /// Start-up and shut-down of a run (programs, handshake, output), s.
    pub const FIXED: f64 = 0.5;
}

/// The DLVO interval the cost estimate takes: the particle solver's (its `stability`
/// report); without it (another `coupling.dem_program`) a fixed interval as given and
/// "auto" as every step.
fn estimate_dlvo_every(c: &Config, stability: Option<&dem::StabilityReport>) -> u32 {
    match stability {
        Some(r) => dlvo_interval(c, r).unwrap_or(1),
        None => match c.dlvo.evaluate_every {
            dem::DlvoInterval::Steps(k) => k,
            dem::DlvoInterval::Auto => 1,
        },
    }
}

/// The estimated wall time of a whole run of a checked config, s: the total of `slurry
/// check`'s cost line.
pub(crate) fn estimated_seconds(v: &validate::Valid) -> f64 {
    let every = estimate_dlvo_every(&v.sim, v.dem.as_ref());
    cost_estimate(&v.sim, &v.plan, every).2
}

/// The estimated wall time of a run, s: (fluid, particles, total), with the DLVO pairs
/// evaluated every `dlvo_every` particle steps ([`dlvo_interval`]). The serial scheme adds
/// the two; the parallel one overlaps them.
pub(crate) fn cost_estimate(c: &Config, plan: &Plan, dlvo_every: u32) -> (f64, f64, f64) {
    let cells: f64 = c.domain.cells.iter().map(|&n| n as f64).product();
    let n = plan.particle_count as f64;
    // The share of the bands computed again each step: a particle at the mean speed of the
    // Couette flow (half the walls') moves `band_refresh_cells` in 1/share steps.
    let refresh = c.fluid.ibm.band_refresh_cells;
    let mean_speed = 0.5 * plan.wall_velocity[0].abs().max(plan.wall_velocity[1].abs());
    let bands = if refresh > 0.0 {
        (mean_speed * plan.dt_fluid / (refresh * plan.dx)).min(1.0)
    } else {
        1.0
    };
    let fluid = plan.macro_steps as f64
        * (cells * cost::FLUID_PER_CELL
            + n * (cost::FLUID_PER_PARTICLE + bands * cost::FLUID_PER_BAND));
    // Neighbours per particle within the pair reach: the contact diameter plus the DLVO
    // cutoff (where DLVO is computed) plus the list's skin, at the mean number density.
    let a = 0.5 * c.particles.diameter;
    let dlvo = !slurry_scene::analysis::dlvo(c, false).skipped;
    let cutoff = if dlvo {
        dem::Dlvo::new(&c.dlvo_params()).cutoff_gap
    } else {
        0.0
    };
    let reach = 2.0 * a + cutoff + dem::DemParams::default().neighbour_skin;
    let volume: f64 = c.domain.size.iter().product();
    // Neighbours within a gap of the surface, at the mean number density.
    let shell = |gap: f64| {
        n / volume * 4.0 / 3.0
            * std::f64::consts::PI
            * ((2.0 * a + gap).powi(3) - (2.0 * a).powi(3))
    };
    // The DLVO pairs' share of the neighbour term comes every `dlvo_every` steps.
    let every = if dlvo {
        f64::from(dlvo_every.max(1))
    } else {
        1.0
    };
    let neighbours = shell(reach - 2.0 * a);
    // The lubrication pairs: half the neighbours within the normal activation gap.
    let lubrication = if c.lubrication.enabled {
        0.5 * shell(c.lubrication.normal_activation_cells * plan.dx) * cost::LUBRICATION_PER_PAIR
    } else {
        0.0
    };
    let rolling_on = c.contact.rolling_stiffness > 0.0 || c.contact.twisting_stiffness > 0.0;
    let rolling = if rolling_on {
        cost::ROLLING_PER_PARTICLE
    } else {
        0.0
    };
    let strain = plan.duration * c.shear.rate.abs();
    let bonds = mean_bonds(c, strain);
    let per_bond = cost::CONTACT_PER_PAIR
        + if rolling_on {
            cost::ROLLING_PER_PAIR
        } else {
            0.0
        };
    let dem = plan.particle_steps_through(plan.macro_steps) as f64
        * n
        * (cost::DEM_PER_PARTICLE
            + neighbours / every * cost::DEM_PER_NEIGHBOUR
            + rolling
            + bonds * per_bond
            + lubrication);
    let overlapped = c.coupling.scheme == slurry_scene::config::Scheme::Parallel && n > 0.0;
    let (fluid, total) = if overlapped {
        let fluid = fluid * cost::PARALLEL_FLUID;
        (fluid, fluid.max(dem))
    } else {
        (fluid, fluid + dem)
    };
    (fluid, dem, cost::FIXED + total)
}

/// The touching pairs per particle of the start: a pre-formed aggregate's bonds (a 2 x 2 x
/// 2 block has 12 for 8 particles, a chain of k has k - 1, other blocks at least k - 1).
fn start_bonds(c: &Config) -> f64 {
    let k = c.particles.aggregate_size.max(1) as f64;
    match c.particles.arrangement {
        Arrangement::Block if c.particles.aggregate_size == 8 => 1.5,
        Arrangement::Block | Arrangement::Chain => (k - 1.0) / k,
        _ => 0.0,
    }
}

/// The coordination number an attractive scene's particles reach, against its Mason number:
/// Table 1's agglomerated scene from a random start, to its steady state or strain 20
/// (φ = 0.25; docs/reproducing-the-paper.md § Figs. 6 and 7 and § Fig. 8; the blocks of
/// section 4.4 at φ = 0.1 and Ma = 0.1 reach 5.25, so it is taken as independent of φ): a
/// network below Ma ~ 1, the pairs the shear presses together above. Interpolated in log
/// Ma, held below the first point; none counted beyond [`NETWORK_MASON`].
const NETWORK_COORDINATION: [(f64, f64); 7] = [
    (0.0103, 5.6),
    (0.103, 5.1),
    (0.517, 3.8),
    (1.03, 2.0),
    (2.07, 1.4),
    (10.3, 1.27),
    (86.1, 1.22),
];

/// The largest Mason number of [`NETWORK_COORDINATION`]'s runs: beyond it (a dispersed
/// slurry's weak secondary minimum) no bonds are counted.
const NETWORK_MASON: f64 = 100.0;

/// The strain over which an aggregating scene's coordination number approaches the
/// network's, `Z(γ) = Z_n - (Z_n - Z_0) exp(-γ / γ_n)`: from the random starts at Ma = 0.01
/// and 0.1, 1.3 and 2.9.
const NETWORK_STRAIN: f64 = 2.0;

/// The coordination number reached at Mason number `ma` ([`NETWORK_COORDINATION`]).
fn network_coordination(ma: f64) -> f64 {
    let t = &NETWORK_COORDINATION;
    let x = ma.max(t[0].0).min(t[t.len() - 1].0).ln();
    let k = t
        .windows(2)
        .position(|w| x <= w[1].0.ln())
        .unwrap_or(t.len() - 2);
    let ((m0, z0), (m1, z1)) = (t[k], t[k + 1]);
    z0 + (z1 - z0) * (x - m0.ln()) / (m1.ln() - m0.ln())
}

/// The touching pairs per particle over a run to `strain`, on average: the start's bonds,
/// and in an attractive scene (Ma at most [`NETWORK_MASON`]) those that form or break on
/// the way to [`network_coordination`] (one pair per two coordinations),
/// `Z̄ = Z_n - (Z_n - Z_0) g`, `g = (γ_n / γ) (1 - exp(-γ / γ_n))`.
fn mean_bonds(c: &Config, strain: f64) -> f64 {
    let start = start_bonds(c);
    let Some(ma) = network_mason(c) else {
        return start;
    };
    if c.particle_count() == 0 || strain <= 0.0 {
        return start;
    }
    let (z_n, z_0) = (network_coordination(ma), 2.0 * start);
    let g = -NETWORK_STRAIN / strain * (-strain / NETWORK_STRAIN).exp_m1();
    0.5 * (z_n - (z_n - z_0) * g)
}

/// The Mason number of an attractive scene whose bonds [`mean_bonds`] counts.
fn network_mason(c: &Config) -> Option<f64> {
    slurry_scene::analysis::groups(c)
        .mason
        .filter(|&m| m <= NETWORK_MASON)
}

/// What the cost estimate of a whole run does not foresee, one line each: where a run to a
/// steady state can stop (`time.until_steady`: from `time.steady_min_strain` on, the cost
/// in proportion to the strain), and that bonds forming from a random start add their
/// contacts (the estimate counts the start's bonds only).
fn cost_caveats(c: &Config, plan: &Plan, requested: &Config, total: f64) -> Vec<String> {
    let mut lines = Vec::new();
    let strain = plan.duration * c.shear.rate.abs();
    if c.time.until_steady && strain > 0.0 && c.time.steady_min_strain < strain {
        let share = c.time.steady_min_strain / strain;
        lines.push(format!(
            "to strain {}; a run steady at its first test stops at strain {} (time.steady_min_strain), about {}",
            short(strain),
            short(c.time.steady_min_strain),
            human_seconds(cost::FIXED + (total - cost::FIXED) * share)
        ));
    }
    let strain = plan.duration * c.shear.rate.abs();
    if let Some(ma) = network_mason(requested).filter(|_| plan.particle_count > 0) {
        lines.push(format!(
            "counted: the touching pairs of an attractive scene (Ma = {}): Z from {} towards about {} over a strain of about {}, {} a particle on average (docs/performance.md § The cost estimate)",
            short(ma),
            short(2.0 * start_bonds(c)),
            short(network_coordination(ma)),
            short(NETWORK_STRAIN),
            short(mean_bonds(c, strain)),
        ));
    }
    lines
}

/// `slurry check`: validates as `slurry run` would before its first step (the output
/// folder too, given one), then prints the scene. Returns the exit code: 0, or 2 with the
/// message `slurry run` would give.
pub(crate) fn check(
    config: &Path,
    unsets: &[String],
    sets: &[String],
    out: Option<&Path>,
    overwrite: bool,
    transport: Transport,
) -> u8 {
    let start = Start {
        transport,
        by_hand: &[],
    };
    let valid = validate::validate(config, unsets, sets, &start).and_then(|v| match out {
        Some(out) => validate::output_folder(out, overwrite, &v.config, &v.plan).map(|()| v),
        None => Ok(v),
    });
    match valid {
        Ok(v) => {
            print!("{}", describe(&v.config, &v.sim, &v.plan, v.dem.as_ref()));
            0
        }
        Err(e) => {
            eprintln!("slurry: {e}");
            EXIT_CONFIG
        }
    }
}

/// What dynamic similarity scales and why, for `slurry check` (`sim` the scene the
/// solvers run).
fn similarity_lines(requested: &Config, sim: &Config) -> String {
    let f = requested.shear.similarity_factor;
    let g = slurry_scene::analysis::groups(requested);
    let gs = slurry_scene::analysis::groups(sim);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "similarity  the solvers run at {:e} 1/s ({f} x shear.rate) with both DLVO forces x {f}: \
         the Mason number{} and every force ratio are kept, a strain takes {f} x fewer fluid \
         steps; results are reported at {:e} 1/s (the time series against strain)",
        sim.shear.rate,
        g.mason.map_or(String::new(), |m| format!(" ({m:.3e})")),
        requested.shear.rate
    );
    let _ = writeln!(
        s,
        "            valid while inertia stays negligible there: Stokes {:.3e} (requested \
         {:.3e}; limit {}), particle Reynolds {}",
        gs.stokes,
        g.stokes,
        slurry_scene::config::SIMILARITY_MAX_STOKES,
        gs.reynolds.map_or("unknown".into(), |r| format!(
            "{r:.3e} (limit {:e})",
            slurry_scene::analysis::STOKES_REYNOLDS
        ))
    );
    if let Some(fb) = gs.bond_force {
        let a = 0.5 * sim.particles.diameter;
        let _ = writeln!(
            s,
            "            the contact stiffness is kept: a bond's overlap F_bond / kn = {:.3e} of \
             the radius (the particle step keeps its bound)",
            fb / sim.contact.normal_stiffness / a
        );
    }
    s
}

/// The particle steps between DLVO evaluations the particle solver takes for `c`
/// (`dlvo.evaluate_every`, "auto" resolved by its stability report `r`); `None` where no
/// DLVO force is evaluated (off, skipped, or no report).
pub(crate) fn dlvo_interval(c: &Config, r: &dem::StabilityReport) -> Option<u32> {
    r.dlvo_period
        .is_finite()
        .then_some(match c.dlvo.evaluate_every {
            dem::DlvoInterval::Auto => r.max_dlvo_interval,
            dem::DlvoInterval::Steps(k) => k,
        })
}

/// Where the DLVO forces are evaluated every step, the scene allows a longer interval and
/// it would save a tenth of the run or more: what `dlvo.evaluate_every = "auto"` would save
/// on the cost estimate, and its measured bias.
fn dlvo_interval_hint(c: &Config, plan: &Plan, r: &dem::StabilityReport) -> Option<String> {
    if dlvo_interval(c, r) != Some(1) || r.max_dlvo_interval < 2 {
        return None;
    }
    let (_, now, total) = cost_estimate(c, plan, 1);
    let (_, then, total_then) = cost_estimate(c, plan, r.max_dlvo_interval);
    // Only where it matters: a tenth of the run or more.
    if total_then > 0.9 * total {
        return None;
    }
    Some(format!(
        "evaluated every particle step; dlvo.evaluate_every = \"auto\" (every {} steps) would \
         take the particles' estimate from {now:.1} s to {then:.1} s, the run's from {} to {}, \
         at a bias of -0.13 % in eta_r on Table 1's agglomerated scene (docs/performance.md \
         § The DLVO forces every few steps)",
        r.max_dlvo_interval,
        human_seconds(total),
        human_seconds(total_then),
    ))
}

/// The text `slurry check` prints: of the config as given (`requested`) and the scene the
/// solvers run (`c`, the same unless dynamic similarity scales it) with its plan.
pub fn describe(
    requested: &Config,
    c: &Config,
    plan: &Plan,
    dem: Option<&dem::StabilityReport>,
) -> String {
    let stability = dem;
    let mut s = String::new();
    let d = &c.domain;
    let volume: f64 = d.size.iter().product();
    let phi = plan.particle_count as f64 * std::f64::consts::PI / 6.0
        * c.particles.diameter.powi(3)
        / volume;
    let _ = writeln!(s, "config is valid.");
    let _ = writeln!(
        s,
        "domain      {:?} m, cells {:?}, dx = {:.4e} m, y: {}",
        d.size,
        d.cells,
        plan.dx,
        if d.y_boundary == YBoundary::Walls {
            "walls (plane Couette)"
        } else {
            "periodic"
        }
    );
    let _ = writeln!(
        s,
        "fluid       rho = {} kg/m^3, mu = {} Pa s, viscous term {}",
        c.fluid.density,
        c.fluid.viscosity,
        if c.fluid.viscous == Viscous::CrankNicolson {
            "Crank-Nicolson (implicit)"
        } else {
            "Adams-Bashforth 2 (explicit)"
        }
    );
    let _ = writeln!(
        s,
        "shear       rate = {:e} 1/s, walls at {:e} and {:e} m/s",
        c.shear.rate, plan.wall_velocity[0], plan.wall_velocity[1]
    );
    let factor = requested.shear.similarity_factor;
    if factor != 1.0 {
        let _ = write!(s, "{}", similarity_lines(requested, c));
    }
    let _ = writeln!(
        s,
        "particles   {} x d = {:e} m (d/dx = {:.2}), phi = {:.4}, {:?}, {:?}",
        plan.particle_count,
        c.particles.diameter,
        c.particles.diameter / plan.dx,
        phi,
        c.particles.arrangement,
        c.particles.motion
    );
    if c.particles.arrangement == slurry_scene::config::Arrangement::Random
        && plan.particle_count > 1
    {
        let why = match c.particles.clearance {
            slurry_scene::config::Clearance::Gap(_) => "particles.clearance",
            slurry_scene::config::Clearance::Auto
                if plan.clearance == slurry_scene::config::DEFAULT_CLEARANCE =>
            {
                "particles.clearance = \"auto\""
            }
            slurry_scene::config::Clearance::Auto => {
                "particles.clearance = \"auto\": at 1 nm the double layer would push the \
                 closest pairs apart fast enough to bound the fluid step (advective CFL at \
                 start-up); from this gap on they drift at most half as fast as the other \
                 bounds' step allows"
            }
        };
        let _ = writeln!(
            s,
            "            placed at least {:e} m apart and from the walls ({why})",
            plan.clearance
        );
    }
    let decisions = slurry_scene::analysis::decisions(c, true);
    let dlvo_on = c.dlvo.enabled && !decisions.iter().any(|d| d.stage == "DLVO" && d.skipped);
    let dx = c.domain.size[0] / c.domain.cells[0] as f64;
    let lubrication = match c.lubrication.params(c.fluid.viscosity, dx) {
        Some(l) => format!(
            "lubrication on (normal below {:.3e} m, the grid resolving a gap {:.3e} m wider between spheres and {:.3e} m next to a wall; tangential below {:.3e} m; saturated at {:.1e} m; implicit at every particle step, {})",
            l.normal_activation_gap,
            l.pair_normal_offset,
            l.normal_offset,
            l.tangential_activation_gap,
            l.min_gap,
            if l.gap_tolerance > 0.0 {
                format!(
                    "each pair's coefficients kept while its gap changes by less than {:e} of itself",
                    l.gap_tolerance
                )
            } else {
                "each pair's coefficients evaluated every step".into()
            }
        ),
        None => "lubrication off".into(),
    };
    let _ = writeln!(
        s,
        "physics     contacts on; DLVO {}; {lubrication}; particle-fluid coupling: {}",
        if dlvo_on { "on" } else { "off" },
        if plan.particle_count > 0 {
            "Kajishima (2001) body-force IBM"
        } else {
            "none (no particles)"
        }
    );
    if plan.particle_count > 0 {
        let g = slurry_scene::analysis::groups(requested);
        let _ = writeln!(
            s,
            "numbers     Mason Ma = 6 pi mu a^2 gamma_dot / F_bond = {}; Stokes St = 2 rho_p a^2 gamma_dot / (9 mu) = {:.3e}; particle Reynolds Re = {}",
            match (g.mason, g.bond_force) {
                (Some(ma), Some(f)) => format!(
                    "{ma:.3e} (F_bond = {f:.3e} N, the strongest pair attraction from the clamp gap on; aggregates break above Ma ~ 1)"
                ),
                _ => "none (no attraction)".into(),
            },
            g.stokes,
            g.reynolds.map_or(
                "unknown (a body force drives the flow)".into(),
                |r| format!("{r:.3e}")
            )
        );
    }
    let _ = writeln!(s, "coupling    {}", scheme_line(c));
    let _ = writeln!(
        s,
        "analysis    what the scene needs (analysis.skip_unneeded = {}):",
        c.analysis.skip_unneeded
    );
    for d in &decisions {
        let _ = writeln!(s, "  {}", d.line());
    }
    let _ = writeln!(
        s,
        "time        dt_particle = {:e} s{}, subcycles n = {} ({}), dt_fluid = {:e} s (viscous \
         diffusion number nu dt_fluid / dx^2 = {:.2}: with fluid.ibm.overlapping_bands = \
         \"in_turn\" the step error of a dense suspension's eta_r grows with it, docs/reliability.md)",
        plan.dt_particle,
        if c.time.dt_particle == ParticleStep::Auto {
            format!(
                " (auto: {} of the largest step the particle solver accepts)",
                slurry_scene::plan::AUTO_DT_FRACTION
            )
        } else {
            String::new()
        },
        plan.subcycles,
        match c.time.subcycles {
            slurry_scene::config::Subcycles::Auto => "auto",
            _ => "fixed",
        },
        plan.dt_fluid,
        crate::caveats::viscous_diffusion_number(c, plan)
    );
    let _ = writeln!(
        s,
        "            {} fluid steps, {} particle steps, {:e} s simulated{}; averaging from {:e} s",
        plan.macro_steps,
        plan.particle_steps_through(plan.macro_steps),
        plan.duration,
        if plan.last_dt_fluid < plan.dt_fluid {
            format!(
                " (the last fluid step {:.4e} s, of {} particle steps, to end on the duration)",
                plan.last_dt_fluid, plan.last_subcycles
            )
        } else {
            String::new()
        },
        plan.average_from
    );
    let _ = writeln!(s, "bounds on dt_fluid:");
    let decide = plan.deciding_bound().map(|b| b.name);
    for b in &plan.bounds {
        let mark = if Some(b.name) == decide {
            "  <- decides"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "  {:<26} {:.4e} s  ({}){mark}",
            b.name, b.dt_max, b.formula
        );
    }
    if plan.particle_count > 0 {
        let _ = writeln!(
            s,
            "  contact period 2pi sqrt(m*/kn) = {:.4e} s = {:.1} particle steps (checked by dem)",
            plan.contact_period,
            plan.contact_period / plan.dt_particle
        );
        // The particle solver's own bounds on dt_particle, from the solver as the
        // pre-flight built it (None for another dem program).
        if let Some(r) = dem {
            let _ = writeln!(
                s,
                "bounds on dt_particle (velocity Verlet, checked by dem):"
            );
            let _ = writeln!(
                s,
                "  contact (normal)           period {:.4e} s",
                r.contact_period
            );
            if r.tangential_period.is_finite() {
                let _ = writeln!(
                    s,
                    "  contact (tangential)       period {:.4e} s",
                    r.tangential_period
                );
            }
            for (period, what) in [
                (r.rolling_period, "rolling"),
                (r.twisting_period, "twisting"),
            ] {
                if period.is_finite() {
                    let name = format!("contact ({what})");
                    let _ = writeln!(s, "  {name:<27}period {period:.4e} s");
                }
            }
            if r.dlvo_period.is_finite() {
                let _ = writeln!(
                    s,
                    "  DLVO stiffness             period {:.4e} s (|dF/dh| = {:.3e} N/m at the clamp gap)",
                    r.dlvo_period, r.dlvo_stiffness
                );
                let every = dlvo_interval(c, r).unwrap_or(1);
                let _ = writeln!(
                    s,
                    "  DLVO evaluated every {every} particle step{} (dlvo.evaluate_every; at most {} \
                     here: the DLVO stiffness's bound and a third of the contact period){}",
                    if every == 1 { "" } else { "s" },
                    r.max_dlvo_interval,
                    if every > 1 {
                        ", acting as the impulse of the interval"
                    } else {
                        ""
                    }
                );
            }
            let _ = writeln!(
                s,
                "  largest accepted dt_particle {:.4e} s, limited by {}; in use {:.4e} s ({:.0} % of it)",
                r.recommended_max_dt,
                r.limiting,
                plan.dt_particle,
                100.0 * plan.dt_particle / r.recommended_max_dt
            );
        }
    }
    let size = output_size(c, plan);
    let every = c.output.checkpoint_every;
    let _ = writeln!(
        s,
        "output      about {:.1} MB ({} snapshots); {}, about {:.2} MB each",
        size.total / 1e6,
        size.snapshots,
        if every > 0 {
            format!("checkpoints every {every} fluid steps and on Ctrl-C")
        } else {
            "checkpoints on Ctrl-C / SIGTERM only".to_owned()
        },
        size.checkpoint / 1e6
    );
    let dlvo_every = estimate_dlvo_every(c, stability);
    let (fluid, dem, total) = cost_estimate(c, plan, dlvo_every);
    let _ = writeln!(
        s,
        "cost        about {} here (fluid {:.1} s, particles {:.1} s, {}; within ~35 % on the scenes of docs/performance.md, 2 cores)",
        human_seconds(total),
        fluid,
        dem,
        if c.coupling.scheme == slurry_scene::config::Scheme::Parallel {
            "overlapped by the parallel scheme"
        } else {
            "one after the other"
        }
    );
    for line in cost_caveats(c, plan, requested, total) {
        let _ = writeln!(s, "            {line}");
    }
    if plan.particle_count > 0 {
        let _ = writeln!(
            s,
            "scheme      {}",
            scheme_advice(c, plan, requested, dlvo_every)
        );
    }
    if let Some(hint) = stability.and_then(|r| dlvo_interval_hint(c, plan, r)) {
        let _ = writeln!(s, "dlvo        {hint}");
    }
    let caveats = crate::caveats::predicted(c, plan);
    if caveats.is_empty() {
        let _ = writeln!(s, "caveats     none predicted");
    } else {
        let _ = writeln!(
            s,
            "caveats     {} predicted; the result will carry them (summary.json physics.caveats):",
            caveats.len()
        );
        for cv in &caveats {
            let _ = writeln!(s, "  warning: {}: {}", cv.tag, cv.text);
        }
    }
    s
}

/// A number with at most three decimals, trailing zeros dropped (`20`, `0.25`).
fn short(x: f64) -> String {
    let s = format!("{x:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// Seconds as "12 s", "3.4 min" or "2.1 h".
pub(crate) fn human_seconds(t: f64) -> String {
    if t < 10.0 {
        format!("{t:.1} s")
    } else if t < 120.0 {
        format!("{t:.0} s")
    } else if t < 7200.0 {
        format!("{:.1} min", t / 60.0)
    } else {
        format!("{:.1} h", t / 3600.0)
    }
}

/// What a run writes, estimated from the grid and the particle count (bytes).
pub(crate) struct OutputSize {
    /// Particle (and field) snapshots, the final state included.
    pub snapshots: u64,
    /// One checkpoint (all three state files).
    pub checkpoint: f64,
    /// Everything: the snapshots, two checkpoints (the next is written before the last is
    /// removed) and the time series.
    pub total: f64,
}

/// [`OutputSize`] of a run.
pub(crate) fn output_size(config: &Config, plan: &Plan) -> OutputSize {
    let cells: f64 = config.domain.cells.iter().map(|&c| c as f64).product();
    let particles = plan.particle_count as f64;
    let snapshots = plan
        .macro_steps
        .checked_div(plan.snapshot_every_steps)
        .map_or(1, |n| n + 1);
    let fields = if config.output.fields {
        // u, v, w, p and the cell-centred velocity vector.
        7.0 * 8.0 * cells
    } else {
        0.0
    };
    let per_snapshot = fields + 8.0 * 17.0 * particles;
    // The time series: 11 f64 and 16 u32 per sample (in run.h5 and in each checkpoint).
    let series = 152.0 * (plan.macro_steps / config.output.timeseries_every.max(1)) as f64;
    // Fluid state: u, v, w, p and the AB2 history (7 arrays); the DEM's is ~60 values per
    // particle plus its pair list.
    let checkpoint = 7.0 * 8.0 * cells + 8.0 * 100.0 * particles + series;
    OutputSize {
        snapshots,
        checkpoint,
        total: snapshots as f64 * per_snapshot + 2.0 * checkpoint + series,
    }
}

/// Which coupling scheme fits the scene, from the measured accuracy of the parallel scheme
/// (docs/performance.md § The parallel scheme) and both schemes' estimated cost here.
fn scheme_advice(c: &Config, plan: &Plan, requested: &Config, dlvo_every: u32) -> String {
    use slurry_scene::config::Scheme;
    let mut serial = c.clone();
    serial.coupling.scheme = Scheme::Serial;
    let mut parallel = c.clone();
    parallel.coupling.scheme = Scheme::Parallel;
    let (ts, tp) = (
        cost_estimate(&serial, plan, dlvo_every).2,
        cost_estimate(&parallel, plan, dlvo_every).2,
    );
    let mason = slurry_scene::analysis::groups(requested).mason;
    let light = c.particles.density / c.fluid.density < 1.25;
    let aggregating = mason.is_some_and(|m| m <= crate::caveats::AGGREGATING_MASON);
    let fits = if light {
        "serial (the parallel scheme is refused below rho_p / rho_f = 1.25)".to_owned()
    } else if tp < 0.8 * ts && aggregating {
        format!(
            "parallel: an aggregating scene (Ma = {:.2e}), and the particles cost enough to \
             overlap; its lag correction is a drag response within the fluid step, which the \
             serial scheme has too (coupling.drag_response, 5 by default): on Table 1's \
             agglomerated scene at Ma = 1 (3 seeds, strain 1, in turn) it reads as the serial \
             scheme with coupling.drag_response = 5 to 0.1 %, and 3.4 % above a held load \
             (drag_response = 0; docs/performance.md)",
            mason.unwrap_or_default()
        )
    } else if tp < 0.8 * ts {
        "parallel: a dispersed scene, where both schemes agree within the error bar \
         (docs/performance.md), and the particles cost enough to overlap"
            .to_owned()
    } else {
        "serial: the particles cost too little beside the fluid for the parallel scheme to \
         save a fifth"
            .to_owned()
    };
    format!(
        "{fits}; estimated here: serial {}, parallel {}",
        human_seconds(ts),
        human_seconds(tp)
    )
}

/// The coupling scheme, as `slurry check` and `slurry run` name it.
pub fn scheme_line(c: &Config) -> String {
    match c.coupling.scheme {
        slurry_scene::config::Scheme::Serial => {
            "serial: the fluid step, then the particle sub-steps with its load".into()
        }
        slurry_scene::config::Scheme::Parallel => format!(
            "parallel: both solvers at once, the particles with the previous fluid step's load \
             corrected by -{f} x 6 pi mu a (v - v_ref) (coupling.lag_drag_factor = {f})",
            f = c.coupling.lag_drag_factor
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(text: &str, sets: &[&str]) -> Config {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Config::parse(text, &sets).unwrap()
    }

    const AGGLOMERATED: &str = include_str!("../../configs/fig6_agglomerated.toml");
    const DISPERSED: &str = include_str!("../../configs/fig6_dispersed.toml");

    /// The network's coordination number passes through its measured points, falls with
    /// the Mason number between them and is held beyond the ends.
    #[test]
    fn the_network_coordination_follows_the_measured_runs() {
        for (ma, z) in NETWORK_COORDINATION {
            assert!((network_coordination(ma) - z).abs() < 1e-12, "{ma}");
        }
        let mut last = f64::INFINITY;
        for k in 0..200 {
            let z = network_coordination(1e-3 * 1.05f64.powi(k));
            assert!(z <= last, "{k}");
            last = z;
        }
        assert_eq!(network_coordination(1e-4), 5.6);
        assert_eq!(network_coordination(1e3), 1.22);
    }

    /// The mean touching pairs a particle: none from a random start in a short run, half the
    /// network's coordination in a long one, pre-formed blocks' 1.5 pairs moving towards it;
    /// a dispersed scene and one beyond the runs' Mason numbers keep the start's.
    #[test]
    fn bonds_form_towards_the_network_in_an_aggregating_scene() {
        let c = config(
            AGGLOMERATED,
            &["shear.rate=12", "shear.similarity_factor=1000"],
        );
        let ma = network_mason(&c).expect("aggregating");
        assert!((ma - 0.0103).abs() < 1e-3, "{ma}");
        let z = network_coordination(ma);
        assert!(mean_bonds(&c, 1e-9) < 1e-8);
        assert!((mean_bonds(&c, 1e6) - 0.5 * z).abs() < 1e-5);
        // Strain 20: Z̄ = Z_n (1 - (2/20)(1 - e^-10)).
        let want = 0.5 * z * (1.0 - 0.1 * (1.0 - (-10.0f64).exp()));
        assert!((mean_bonds(&c, 20.0) - want).abs() < 1e-12 * want);
        let blocks = config(
            AGGLOMERATED,
            &[
                "shear.rate=12",
                "shear.similarity_factor=1000",
                "particles.arrangement=\"block\"",
                "particles.aggregate_size=8",
            ],
        );
        assert!(mean_bonds(&blocks, 1e-9) > 1.5 - 1e-8);
        assert!(mean_bonds(&blocks, 20.0) > mean_bonds(&c, 20.0));
        assert!((mean_bonds(&blocks, 1e6) - 0.5 * z).abs() < 1e-5);
        // Past break-up (Ma = 86) the pairs the shear presses together; beyond the runs'
        // Mason numbers and without attraction, the start's bonds only.
        let fast = config(
            AGGLOMERATED,
            &["shear.rate=1e5", "shear.similarity_factor=1"],
        );
        let z = network_coordination(network_mason(&fast).expect("Ma = 86"));
        assert!((z - 1.22).abs() < 1e-3, "{z}");
        let faster = config(
            AGGLOMERATED,
            &["shear.rate=2e6", "shear.similarity_factor=1"],
        );
        assert!(network_mason(&faster).is_none());
        assert_eq!(mean_bonds(&faster, 20.0), 0.0);
        let dispersed = config(DISPERSED, &[]);
        assert!(network_mason(&dispersed).is_none());
        assert_eq!(mean_bonds(&dispersed, 20.0), 0.0);
    }
}
