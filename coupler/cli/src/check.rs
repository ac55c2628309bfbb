//! `slurry check`: the scene as it will run, its bounds and its cost.

use std::fmt::Write;

use coupler::config::{Config, Viscous, YBoundary};
use coupler::plan::Plan;

/// Fluid cost per cell and step, s: 2.4 ms per 24³ step and 11.3 ms per
/// 40³ step measured here (`docs/performance.md`); only for the estimate.
const FLUID_S_PER_CELL_STEP: f64 = 175e-9;
/// Particle cost per particle and sub-step, s (0.03–0.1 µs measured, with
/// DLVO and the per-step exchange; same source).
const DEM_S_PER_PARTICLE_STEP: f64 = 0.1e-6;

/// The text `slurry check` prints.
pub fn describe(c: &Config, plan: &Plan) -> String {
    let mut s = String::new();
    let d = &c.domain;
    let cells: usize = d.cells.iter().product();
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
    let _ = writeln!(
        s,
        "physics     contacts on; DLVO {}; particle-fluid coupling: {}",
        if c.dlvo.enabled { "on" } else { "off" },
        if plan.particle_count > 0 {
            "Kajishima (2001) body-force IBM"
        } else {
            "none (no particles)"
        }
    );
    let _ = writeln!(
        s,
        "time        dt_particle = {:e} s, subcycles n = {} ({}), dt_fluid = {:e} s",
        plan.dt_particle,
        plan.subcycles,
        match c.time.subcycles {
            coupler::config::Subcycles::Auto => "auto",
            _ => "fixed",
        },
        plan.dt_fluid
    );
    let _ = writeln!(
        s,
        "            {} fluid steps, {} particle steps, {:e} s simulated; averaging from {:e} s",
        plan.macro_steps,
        plan.macro_steps * plan.subcycles,
        plan.duration,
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
    }
    let fluid = plan.macro_steps as f64 * cells as f64 * FLUID_S_PER_CELL_STEP;
    let dem = (plan.macro_steps * plan.subcycles) as f64
        * plan.particle_count as f64
        * DEM_S_PER_PARTICLE_STEP;
    let _ = writeln!(
        s,
        "cost        about {:.0} s here (fluid {:.0} s + particles {:.0} s; rough)",
        fluid + dem,
        fluid,
        dem
    );
    s
}
