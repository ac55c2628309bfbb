//! `stokes-fluid`: a complete fluid program for slurry-cosim in a few hundred lines, built
//! on `slurry-protocol` alone, as a template for a third-party solver.
//!
//! Its "fluid" is the undisturbed flow of the scene: the plane Couette profile between the
//! walls (at rest in a box periodic in y). Each particle feels the Stokes drag and torque of
//! that flow, free draining (no particle disturbs the flow or another particle):
//!
//! - force `F = 6 π μ a (u(y) − v)`, with `u(y) = u₀ + (u₁ − u₀) y / L_y` along x;
//! - torque `T = 8 π μ a³ (Ω − ω)`, with `Ω = −½ du/dy` about z (half the vorticity).
//!
//! The wall shear stress is `μ du/dy` on both walls, the fluid's kinetic energy that of the
//! profile. It is an approximation for dilute suspensions and a test double, not a
//! resolved fluid. Run it as `coupling.fluid_program = "stokes-fluid"` (found beside
//! `slurry` after `cargo build --release`), or check it with `slurry conformance --fluid
//! stokes-fluid`.

use std::path::Path;
use std::process::ExitCode;
use std::time::Duration;

use iceoryx2::prelude::ipc;
use slurry_protocol::link::{FluidLink, Role};
use slurry_protocol::serve::{Resume, SolverSide, serve};
use slurry_protocol::wait::WaitPolicy;
use slurry_protocol::{
    Command, Diagnostics, ParticleKinematics, ParticleLoad, RunId, Scene, StageTimes,
};

/// First line of the checkpoint file, with its layout version.
const STATE_MAGIC: &str = "stokes-fluid state v1";

/// The fluid side: the scene's numbers and the loads of the last step.
#[derive(Default)]
struct StokesFluid {
    /// Fluid dynamic viscosity, Pa s.
    viscosity: f64,
    /// Fluid density, kg/m³.
    density: f64,
    /// Lx, Ly, Lz, m.
    domain: [f64; 3],
    /// x-velocity at y = 0 and at y = Ly, m/s (zero without walls).
    wall_velocity: [f64; 2],
    /// Particles of the run (the length of every data slice).
    particle_count: usize,
    /// The loads published after the last step, N and N m.
    loads: Vec<ParticleLoad>,
}

impl StokesFluid {
    /// du/dy of the profile, 1/s.
    fn shear_rate(&self) -> f64 {
        (self.wall_velocity[1] - self.wall_velocity[0]) / self.domain[1]
    }

    /// The flow's x-velocity at height `y`, m/s.
    fn velocity_at(&self, y: f64) -> f64 {
        self.wall_velocity[0] + self.shear_rate() * y
    }

    /// The free-draining Stokes load on one particle.
    fn load(&self, k: &ParticleKinematics) -> ParticleLoad {
        use std::f64::consts::PI;
        let a = k.radius;
        let drag = 6.0 * PI * self.viscosity * a;
        let rot = 8.0 * PI * self.viscosity * a * a * a;
        let u = [self.velocity_at(k.position[1]), 0.0, 0.0];
        let omega = [0.0, 0.0, -0.5 * self.shear_rate()];
        let mut l = ParticleLoad {
            id: k.id,
            ..ParticleLoad::default()
        };
        for d in 0..3 {
            l.force[d] = drag * (u[d] - k.velocity[d]);
            l.torque[d] = rot * (omega[d] - k.angular_velocity[d]);
        }
        l
    }

    /// Kinetic energy of the profile, ½ ρ Lx Lz ∫₀^Ly u(y)² dy, J.
    fn kinetic_energy(&self) -> f64 {
        let [lx, ly, lz] = self.domain;
        let (u0, g) = (self.wall_velocity[0], self.shear_rate());
        // ∫₀^L (u0 + g y)² dy = u0² L + u0 g L² + g² L³ / 3.
        let integral = u0 * u0 * ly + u0 * g * ly * ly + g * g * ly * ly * ly / 3.0;
        0.5 * self.density * lx * lz * integral
    }
}

impl SolverSide for StokesFluid {
    type In = ParticleKinematics;
    type Out = ParticleLoad;

    fn hello(&mut self, scene: &Scene, resume: Option<&Resume>) -> Result<(), String> {
        if scene.domain.iter().any(|&l| !(l.is_finite() && l > 0.0)) {
            return Err(format!(
                "the scene's domain {:?} m is not positive",
                scene.domain
            ));
        }
        self.viscosity = scene.fluid_viscosity;
        self.density = scene.fluid_density;
        self.domain = scene.domain;
        self.wall_velocity = if scene.y_walls != 0 {
            scene.wall_velocity
        } else {
            [0.0; 2]
        };
        self.particle_count = scene.particle_count as usize;
        self.loads = match resume {
            Some(r) => read_state(&r.dir.join("fluid.h5"), r.step, self.particle_count)?,
            None => vec![ParticleLoad::default(); self.particle_count],
        };
        Ok(())
    }

    fn output_count(&self) -> usize {
        self.loads.len()
    }

    fn output(&self, i: usize) -> ParticleLoad {
        self.loads[i]
    }

    fn advance(
        &mut self,
        _command: &Command,
        input: &[ParticleKinematics],
    ) -> Result<(Diagnostics, StageTimes), String> {
        if input.len() != self.particle_count {
            return Err(format!(
                "received kinematics of {} particles, the scene has {}",
                input.len(),
                self.particle_count
            ));
        }
        if let Some(k) = input.iter().find(|k| !k.is_finite()) {
            return Err(format!(
                "the kinematics of particle {} are not finite",
                k.id
            ));
        }
        let mut loads = std::mem::take(&mut self.loads);
        for (l, k) in loads.iter_mut().zip(input) {
            *l = self.load(k);
        }
        self.loads = loads;
        let tau = self.viscosity * self.shear_rate();
        let diagnostics = Diagnostics {
            wall_shear_stress: [tau, tau],
            kinetic_energy_fluid: self.kinetic_energy(),
            ..Diagnostics::default()
        };
        Ok((diagnostics, StageTimes::default()))
    }

    fn checkpoint(&mut self, dir: &Path, step: u64, _time: f64) -> Result<(), String> {
        write_state(&dir.join("fluid.h5"), step, &self.loads)
    }

    fn snapshot(&mut self, _step: u64, _time: f64) -> Result<(), String> {
        Ok(())
    }

    fn finish(&mut self, _step: u64, _time: f64) -> Result<(), String> {
        Ok(())
    }
}

/// Writes the loads of step `step` as text, each number as the hex of its bits (a resumed
/// run continues bitwise): `NAME.tmp`, synced, then renamed, as the protocol asks. The file
/// has the name the protocol gives every fluid state file (`fluid.h5`); its format is this
/// program's own.
fn write_state(path: &Path, step: u64, loads: &[ParticleLoad]) -> Result<(), String> {
    use std::fmt::Write as _;
    use std::io::Write as _;
    let mut text = format!("{STATE_MAGIC}\nstep {step}\ncount {}\n", loads.len());
    for l in loads {
        let _ = write!(text, "{}", l.id);
        for v in l.force.iter().chain(&l.torque) {
            let _ = write!(text, " {:016x}", v.to_bits());
        }
        text.push('\n');
    }
    let tmp = path.with_extension("h5.tmp");
    let fail = |e: std::io::Error| format!("writing the state file {}: {e}", tmp.display());
    let mut f = std::fs::File::create(&tmp).map_err(fail)?;
    f.write_all(text.as_bytes()).map_err(fail)?;
    f.sync_all().map_err(fail)?;
    std::fs::rename(&tmp, path).map_err(fail)
}

/// Reads what [`write_state`] wrote, checking the step and the particle count.
fn read_state(path: &Path, step: u64, count: usize) -> Result<Vec<ParticleLoad>, String> {
    let bad = |what: &str| format!("the state file {} {what}", path.display());
    let text = std::fs::read_to_string(path).map_err(|e| bad(&format!("cannot be read: {e}")))?;
    let mut lines = text.lines();
    if lines.next() != Some(STATE_MAGIC) {
        return Err(bad(&format!("does not start with '{STATE_MAGIC}'")));
    }
    let header = |line: Option<&str>, key: &str| -> Result<u64, String> {
        line.and_then(|l| l.strip_prefix(key))
            .and_then(|v| v.trim().parse().ok())
            .ok_or_else(|| bad(&format!("has no '{key}' line")))
    };
    let (file_step, file_count) = (
        header(lines.next(), "step")?,
        header(lines.next(), "count")?,
    );
    if file_step != step || file_count as usize != count {
        return Err(bad(&format!(
            "holds step {file_step} with {file_count} particles, the resume asks for step {step} with {count}"
        )));
    }
    let loads: Vec<ParticleLoad> = lines
        .map(|line| {
            let mut words = line.split_whitespace();
            let id = words.next().and_then(|w| w.parse().ok());
            let bits: Vec<f64> = words
                .filter_map(|w| u64::from_str_radix(w, 16).ok().map(f64::from_bits))
                .collect();
            match (id, bits.as_slice()) {
                (Some(id), [fx, fy, fz, tx, ty, tz]) => Ok(ParticleLoad {
                    id,
                    force: [*fx, *fy, *fz],
                    torque: [*tx, *ty, *tz],
                }),
                _ => Err(bad(&format!("has a bad line: '{line}'"))),
            }
        })
        .collect::<Result<_, _>>()?;
    if loads.len() != count {
        return Err(bad(&format!("holds {} loads, not {count}", loads.len())));
    }
    Ok(loads)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let run = match args.as_slice() {
        [flag, id] if flag == "--connect" => id,
        _ => {
            eprintln!(
                "stokes-fluid: the free-draining Stokes fluid of slurry-cosim\n\
                 usage: stokes-fluid --connect RUN_ID (started by `slurry run` with \
                 coupling.fluid_program = \"stokes-fluid\")"
            );
            return ExitCode::from(2);
        }
    };
    let run = match RunId::parse(run) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("stokes-fluid: {e}");
            return ExitCode::from(2);
        }
    };
    let served = FluidLink::<ipc::Service>::connect(
        &run,
        Role::Fluid,
        WaitPolicy::default(),
        Duration::from_secs(30),
    )
    .and_then(|mut link| serve(&mut link, &mut StokesFluid::default()));
    match served {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stokes-fluid: {e}");
            ExitCode::FAILURE
        }
    }
}
