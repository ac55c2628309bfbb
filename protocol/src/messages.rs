//! The wire protocol between the coupler, the particle solver and the fluid solver.
//!
//! Every type here is `#[repr(C)]`, made only of fixed-size numbers and
//! arrays, and travels zero-copy through iceoryx2 shared memory. Each carries an
//! explicit, versioned type name, so iceoryx2 refuses to connect two programs
//! whose layouts differ, and every service carries [`PROTOCOL_VERSION`] as an
//! attribute, checked when a service is opened (see `docs/protocol.md` for the
//! byte offsets and the step sequence).
//!
//! Units are SI throughout: m, s, kg, N, N m, Pa, J.

use iceoryx2::prelude::ZeroCopySend;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Version of this protocol. Bump it on any change of a type below or of the
/// step sequence; programs of different versions refuse to talk.
pub const PROTOCOL_VERSION: u32 = 7;

/// Name of the service attribute that carries [`PROTOCOL_VERSION`].
pub const VERSION_ATTRIBUTE: &str = "slurry.protocol_version";

/// Capacity of the fixed text fields (paths, error messages), in bytes.
pub const TEXT_CAPACITY: usize = 512;

/// Kinematics of one particle, sent from the particle solver to the fluid
/// solver after every macro step (96 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.ParticleKinematics.v1")]
pub struct ParticleKinematics {
    /// Particle identifier, stable over the run.
    pub id: u64,
    /// Centre position, m.
    pub position: [f64; 3],
    /// Translational velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
    /// Radius, m.
    pub radius: f64,
    /// Material density, kg/m^3.
    pub density: f64,
}

impl ParticleKinematics {
    /// Whether every number of the record is finite (a fluid solver refuses the step
    /// otherwise, naming the particle).
    pub fn is_finite(&self) -> bool {
        let finite = |v: &[f64; 3]| v.iter().all(|x| x.is_finite());
        finite(&self.position)
            && finite(&self.velocity)
            && finite(&self.angular_velocity)
            && self.radius.is_finite()
            && self.density.is_finite()
    }
}

/// Hydrodynamic load on one particle, sent from the fluid solver to the
/// particle solver after every fluid step (56 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.ParticleLoad.v1")]
pub struct ParticleLoad {
    /// Particle identifier, as in [`ParticleKinematics::id`].
    pub id: u64,
    /// Hydrodynamic force on the particle, N.
    pub force: [f64; 3],
    /// Hydrodynamic torque about the particle centre, N m.
    pub torque: [f64; 3],
}

/// Header of every data message (the iceoryx2 user header of the slices).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.MessageHeader.v1")]
pub struct MessageHeader {
    /// Numeric run id (see [`crate::RunId::value`]).
    pub run_id: u64,
    /// Macro step after which the data hold; 0 is the initial state.
    pub step: u64,
    /// Simulated time the data hold at, s.
    pub time: f64,
    /// Number of records in the slice.
    pub count: u64,
}

/// A fixed-capacity UTF-8 text, zero padded (paths, error messages).
#[repr(C)]
#[derive(Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("slurry.Text512.v1")]
pub struct Text {
    len: u32,
    bytes: [u8; TEXT_CAPACITY],
}

impl Default for Text {
    fn default() -> Self {
        Self {
            len: 0,
            bytes: [0; TEXT_CAPACITY],
        }
    }
}

impl Text {
    /// Stores `s`, cut at a character boundary if longer than the capacity.
    pub fn new(s: &str) -> Self {
        let mut end = s.len().min(TEXT_CAPACITY);
        while !s.is_char_boundary(end) {
            end -= 1;
        }
        let mut t = Self::default();
        t.bytes[..end].copy_from_slice(&s.as_bytes()[..end]);
        t.len = end as u32;
        t
    }

    /// The stored text (empty if the bytes are not UTF-8).
    pub fn as_str(&self) -> &str {
        let len = (self.len as usize).min(TEXT_CAPACITY);
        std::str::from_utf8(&self.bytes[..len]).unwrap_or("")
    }
}

/// Serialized as its string (the recorded trace, [`crate::trace`]).
impl Serialize for Text {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Text {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d).map(|s| Self::new(&s))
    }
}

impl std::fmt::Debug for Text {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

/// The scene as the coupler resolved it, sent in the handshake. A third-party
/// fluid solver can run from these numbers alone; our own solvers also read
/// the full resolved config at `config_path`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.Scene.v1")]
pub struct Scene {
    /// Numeric run id.
    pub run_id: u64,
    /// Domain lengths Lx (flow), Ly (wall-normal), Lz (span), m.
    pub domain: [f64; 3],
    /// Fluid cells in x, y, z.
    pub cells: [u64; 3],
    /// 1: walls at y = 0 and y = Ly; 0: periodic in y.
    pub y_walls: u32,
    /// 1: particles held fixed (verification); 0: free.
    pub particles_fixed: u32,
    /// x-velocity of the wall at y = 0 and at y = Ly, m/s.
    pub wall_velocity: [f64; 2],
    /// Fluid density, kg/m^3.
    pub fluid_density: f64,
    /// Fluid dynamic viscosity, Pa s.
    pub fluid_viscosity: f64,
    /// Uniform body force on the fluid, m/s^2.
    pub body_force: [f64; 3],
    /// Particle time step, s.
    pub dt_particle: f64,
    /// Fluid time step (= `subcycles * dt_particle`), s.
    pub dt_fluid: f64,
    /// Particle sub-steps per fluid step.
    pub subcycles: u64,
    /// Number of macro (fluid) steps of the run.
    pub macro_steps: u64,
    /// Number of particles (the length of every data slice).
    pub particle_count: u64,
    /// Path of the resolved config (TOML) of the run.
    pub config_path: Text,
    /// Folder the solvers write their output into.
    pub out_dir: Text,
}

/// What a [`Command`] asks of a solver.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// Handshake: set up from [`Command::scene`], publish the initial data, answer `Ready`.
    /// With a non-empty [`Command::path`] it resumes instead: restore the state of the
    /// checkpoint in that folder, taken at the end of [`Command::step`] (simulated time
    /// [`Command::time`]), and publish the data of that step.
    Hello = 1,
    /// Advance one macro step: to `time`, with `substeps` steps of `dt`.
    Advance = 2,
    /// Write this solver's state at the end of [`Command::step`] into the folder
    /// [`Command::path`] (as `ROLE.h5`, atomically: ours use `slurry_kit::checkpoint`), answer
    /// `CheckpointDone`.
    Checkpoint = 3,
    /// Write the final output, answer `Stopped` and exit.
    Stop = 4,
    /// Sent to each solver after both answered Hello, while the other is
    /// idle: receive the partner's initial data once without waiting (this
    /// makes the first contact of each data connection while nobody sends),
    /// answer `Ready`. iceoryx2 0.10 can lose a sample whose send races with
    /// the subscriber's first contact with a new publisher (measured here).
    Connect = 5,
}

impl CommandKind {
    /// Decodes the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        Some(match v {
            1 => Self::Hello,
            2 => Self::Advance,
            3 => Self::Checkpoint,
            4 => Self::Stop,
            5 => Self::Connect,
            _ => return None,
        })
    }
}

/// A command from the coupler to one solver (the control plane).
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.Command.v1")]
pub struct Command {
    /// A [`CommandKind`] as `u32`.
    pub kind: u32,
    /// 1 if the solver should write an output snapshot after this step.
    pub snapshot: u32,
    /// Macro step index this command completes (1-based; 0 for Hello).
    pub step: u64,
    /// Simulated time at the end of the step, s.
    pub time: f64,
    /// Time step of this solver, s.
    pub dt: f64,
    /// Number of steps of `dt` to take.
    pub substeps: u64,
    /// Step index of the partner's data this step must use (serial scheme:
    /// the fluid uses kinematics of `step - 1`, the particles loads of `step`).
    pub input_step: u64,
    /// The scene (meaningful with Hello).
    pub scene: Scene,
    /// A checkpoint folder (Checkpoint; Hello when resuming), else empty.
    pub path: Text,
}

/// What a [`Status`] reports.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatusKind {
    /// Handshake done, initial data published.
    Ready = 1,
    /// The step in [`Status::step`] is done, its output published.
    StepDone = 2,
    /// Checkpoint written.
    CheckpointDone = 3,
    /// Final output written; the solver exits.
    Stopped = 4,
    /// The solver failed; [`Status::text`] says why. It exits.
    Error = 5,
}

impl StatusKind {
    /// Decodes the wire value.
    pub fn from_u32(v: u32) -> Option<Self> {
        Some(match v {
            1 => Self::Ready,
            2 => Self::StepDone,
            3 => Self::CheckpointDone,
            4 => Self::Stopped,
            5 => Self::Error,
            _ => return None,
        })
    }
}

/// Diagnostics a solver reports with every step: the quantities of any coupled particle
/// and fluid run, then a versioned extension block with the quantities of this study, a
/// suspension's rheology and structure ([`SuspensionDiagnostics`]), valid where
/// [`Self::extension`] is [`SUSPENSION_VERSION`]. Fields that a solver does not compute are
/// left at 0; a solver that computes none of the extension leaves `extension` at 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.Diagnostics.v4")]
pub struct Diagnostics {
    /// Area-averaged shear stress at the wall y = 0 and y = Ly, Pa, positive where the
    /// Couette flow drags the wall: the fluid's mu du/dy; the particle solver's the x-force
    /// of its contacts and interaction forces on the walls over the step per wall area (the
    /// top wall's with the sign turned). The coupler adds the two.
    pub wall_shear_stress: [f64; 2],
    /// Kinetic energy of the fluid, J (fluid).
    pub kinetic_energy_fluid: f64,
    /// Largest |div u| after projection, 1/s (fluid).
    pub max_divergence: f64,
    /// Advective CFL number of the step (fluid).
    pub cfl: f64,
    /// Kinetic energy of the particles (translation + rotation), J (particles).
    pub kinetic_energy_particles: f64,
    /// The layout version of [`Self::suspension`]: [`SUSPENSION_VERSION`], or 0 when the
    /// solver fills none of it.
    pub extension: u32,
    /// Zero (explicit padding).
    pub reserved: u32,
    /// This study's quantities (valid when [`Self::extension`] says so).
    pub suspension: SuspensionDiagnostics,
}

/// Layout version of [`SuspensionDiagnostics`], carried in [`Diagnostics::extension`].
pub const SUSPENSION_VERSION: u32 = 1;

impl Diagnostics {
    /// The extension block, if the solver filled it in the layout this program knows.
    pub fn suspension(&self) -> Option<&SuspensionDiagnostics> {
        (self.extension == SUSPENSION_VERSION).then_some(&self.suspension)
    }

    /// Diagnostics carrying `suspension` as the extension block, the rest 0.
    pub fn with_suspension(suspension: SuspensionDiagnostics) -> Self {
        Self {
            extension: SUSPENSION_VERSION,
            suspension,
            ..Self::default()
        }
    }
}

/// The suspension's rheology and structure (the extension block of [`Diagnostics`],
/// version [`SUSPENSION_VERSION`]). A solver fills the fields of its side, the rest 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.SuspensionDiagnostics.v1")]
pub struct SuspensionDiagnostics {
    /// Number of particle pairs in contact (particles).
    pub contact_count: u64,
    /// Mean coordination number (particles).
    pub mean_coordination_number: f64,
    /// Largest overlap of two surfaces, m (particles).
    pub max_overlap: f64,
    /// Particle contribution to the shear stress, (1/V) Σ S_xy of the
    /// particles' stresslets (Batchelor 1970), Pa (fluid).
    pub particle_stress_xy: f64,
    /// Particles with k neighbours within the coordination gap, for
    /// k = 0 ..= 14; the last bin counts k >= 15 (particles).
    pub coordination_histogram: [u32; COORDINATION_BINS],
    /// Apparent solid fraction (paper section 4.4): the volume fraction of
    /// the cells whose local strain rate is below the immobile threshold
    /// times the mean shear rate (fluid).
    pub apparent_solid_fraction: f64,
    /// Interparticle part of the particle shear stress, −(1/V) Σ [d_y F_x − ½(T_i + T_j)_z]
    /// over the contact, DLVO and lubrication forces of the pairs (d = x_j − x_i, F on j,
    /// T_i and T_j the same interaction's torques; the symmetric −(1/V) Σ ½(d_x F_y + d_y
    /// F_x) where an interaction keeps angular momentum) and of the particles with the
    /// walls (d from the wall to the centre), averaged over the step's sub-steps, Pa
    /// (particles). A particle solver that corrects the fluid's load within the step (a
    /// drag response, or a lagged load's correction) adds that correction's share, which
    /// the fluid never receives: −(1/V) Σ [(y − Ly/2) F_x − ½ T_z] of it.
    pub interparticle_stress_xy: f64,
}

/// Bins of [`SuspensionDiagnostics::coordination_histogram`]: k = 0 ..= 14, and >= 15.
pub const COORDINATION_BINS: usize = 16;

/// Stage slots of [`Timings::stages`].
pub const STAGE_SLOTS: usize = 6;

/// Wall-clock seconds per stage of one step, in the solver's own order (its
/// [`crate::serve::SolverSide::stage_names`]); unused slots stay 0.
pub type StageTimes = [f64; STAGE_SLOTS];

/// Start of a `Ready` status's [`Status::text`] that names the solver's stages, comma
/// separated in the order of [`Timings::stages`] (`stages: advection,viscous,...`).
pub const STAGES_PREFIX: &str = "stages: ";

/// The `Ready` text naming `names` (at most [`STAGE_SLOTS`] of them are kept).
pub fn stage_names_text(names: &[&str]) -> Text {
    let kept = &names[..names.len().min(STAGE_SLOTS)];
    Text::new(&format!("{STAGES_PREFIX}{}", kept.join(",")))
}

/// The stage names a `Ready` status's text gives; empty when it names none (a solver may
/// leave its stages unnamed).
pub fn stage_names(text: &Text) -> Vec<String> {
    text.as_str()
        .strip_prefix(STAGES_PREFIX)
        .map(|rest| {
            rest.split(',')
                .map(str::trim)
                .filter(|n| !n.is_empty())
                .take(STAGE_SLOTS)
                .map(str::to_owned)
                .collect()
        })
        .unwrap_or_default()
}

/// Wall-clock timings of one step, s.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.Timings.v1")]
pub struct Timings {
    /// Time computing the step.
    pub compute_s: f64,
    /// Time waiting for the partner's data.
    pub wait_data_s: f64,
    /// Per-stage times, in the order of the names the solver gave with `Ready`.
    pub stages: StageTimes,
}

/// A status message from a solver to the coupler.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, PartialEq, ZeroCopySend, Serialize, Deserialize)]
#[type_name("slurry.Status.v2")]
pub struct Status {
    /// A [`StatusKind`] as `u32`.
    pub kind: u32,
    /// Protocol version the solver speaks.
    pub protocol_version: u32,
    /// Macro step this status is about.
    pub step: u64,
    /// Simulated time of the solver, s.
    pub time: f64,
    /// Timings of the step.
    pub timings: Timings,
    /// Diagnostics of the step.
    pub diagnostics: Diagnostics,
    /// Error text (with `Error`) or a short note.
    pub text: Text,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The byte layout is part of the protocol (docs/protocol.md): pin it.
    #[test]
    fn layouts_are_pinned() {
        assert_eq!(std::mem::size_of::<ParticleKinematics>(), 96);
        assert_eq!(std::mem::size_of::<ParticleLoad>(), 56);
        assert_eq!(std::mem::size_of::<MessageHeader>(), 32);
        assert_eq!(std::mem::size_of::<Text>(), 4 + TEXT_CAPACITY);
        assert_eq!(std::mem::offset_of!(ParticleKinematics, radius), 80);
        assert_eq!(std::mem::offset_of!(ParticleLoad, torque), 32);
        assert_eq!(std::mem::align_of::<Scene>(), 8);
        // The offsets docs/protocol.md gives to third-party solvers.
        use std::mem::{offset_of, size_of};
        assert_eq!(size_of::<Scene>(), 1192);
        assert_eq!(offset_of!(Scene, particle_count), 152);
        assert_eq!(offset_of!(Scene, config_path), 160);
        assert_eq!(offset_of!(Scene, out_dir), 676);
        assert_eq!(size_of::<Command>(), 1760);
        assert_eq!(offset_of!(Command, input_step), 40);
        assert_eq!(offset_of!(Command, scene), 48);
        assert_eq!(offset_of!(Command, path), 1240);
        assert_eq!(size_of::<Diagnostics>(), 168);
        assert_eq!(offset_of!(Diagnostics, kinetic_energy_particles), 40);
        assert_eq!(offset_of!(Diagnostics, extension), 48);
        assert_eq!(offset_of!(Diagnostics, suspension), 56);
        assert_eq!(size_of::<SuspensionDiagnostics>(), 112);
        assert_eq!(offset_of!(SuspensionDiagnostics, particle_stress_xy), 24);
        assert_eq!(
            offset_of!(SuspensionDiagnostics, coordination_histogram),
            32
        );
        assert_eq!(
            offset_of!(SuspensionDiagnostics, apparent_solid_fraction),
            96
        );
        assert_eq!(
            offset_of!(SuspensionDiagnostics, interparticle_stress_xy),
            104
        );
        assert_eq!(size_of::<Timings>(), 64);
        assert_eq!(size_of::<Status>(), 776);
        assert_eq!(offset_of!(Status, timings), 24);
        assert_eq!(offset_of!(Status, diagnostics), 88);
        assert_eq!(offset_of!(Status, text), 256);
    }

    #[test]
    fn the_extension_block_counts_only_in_its_version() {
        let s = SuspensionDiagnostics {
            contact_count: 3,
            ..SuspensionDiagnostics::default()
        };
        let d = Diagnostics::with_suspension(s);
        assert_eq!(d.suspension().map(|s| s.contact_count), Some(3));
        assert!(Diagnostics::default().suspension().is_none());
        let other = Diagnostics {
            extension: SUSPENSION_VERSION + 1,
            ..d
        };
        assert!(other.suspension().is_none());
    }

    #[test]
    fn stage_names_round_trip_through_the_ready_text() {
        let t = stage_names_text(&["advection", "viscous", "forcing"]);
        assert_eq!(stage_names(&t), ["advection", "viscous", "forcing"]);
        assert!(stage_names(&Text::new("")).is_empty());
        assert!(stage_names(&Text::new("a short note")).is_empty());
        let many = ["a", "b", "c", "d", "e", "f", "g"];
        assert_eq!(stage_names(&stage_names_text(&many)).len(), STAGE_SLOTS);
    }

    #[test]
    fn text_round_trips_and_cuts_at_char_boundary() {
        assert_eq!(Text::new("hello").as_str(), "hello");
        let long = "é".repeat(TEXT_CAPACITY);
        let t = Text::new(&long);
        assert!(t.as_str().len() <= TEXT_CAPACITY);
        assert!(t.as_str().chars().all(|c| c == 'é'));
    }

    #[test]
    fn kinds_round_trip() {
        for k in [
            CommandKind::Hello,
            CommandKind::Advance,
            CommandKind::Checkpoint,
            CommandKind::Stop,
            CommandKind::Connect,
        ] {
            assert_eq!(CommandKind::from_u32(k as u32), Some(k));
        }
        for k in [
            StatusKind::Ready,
            StatusKind::StepDone,
            StatusKind::CheckpointDone,
            StatusKind::Stopped,
            StatusKind::Error,
        ] {
            assert_eq!(StatusKind::from_u32(k as u32), Some(k));
        }
        assert_eq!(CommandKind::from_u32(0), None);
    }
}
