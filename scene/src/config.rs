//! The run configuration (TOML, SI units; DESIGN.md §5), its defaults
//! (Table 1 of the paper), `--set KEY=VALUE` overrides and range checks.
//!
//! Every key is documented in `docs/config.md`. Unknown keys are refused with
//! the key named; every physical value is range-checked with a message that
//! says what is allowed. [`ConfigError`] maps to exit code 2.

use serde::{Deserialize, Serialize};

/// A config that cannot be used: which key, and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// Dotted path of the offending key (empty if the whole file is wrong).
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ConfigError {
    fn new(key: &str, message: impl Into<String>) -> Self {
        Self {
            key: key.to_owned(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.key.is_empty() {
            write!(f, "config error: {}", self.message)
        } else {
            write!(f, "config error at '{}': {}", self.key, self.message)
        }
    }
}

impl std::error::Error for ConfigError {}

/// The whole configuration of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// The box and the fluid grid.
    pub domain: Domain,
    /// The suspending fluid.
    pub fluid: Fluid,
    /// The imposed shear.
    pub shear: Shear,
    /// The particles.
    pub particles: Particles,
    /// The contact law.
    pub contact: Contact,
    /// DLVO colloidal forces.
    pub dlvo: Dlvo,
    /// Time stepping.
    pub time: Time,
    /// Coupling of the two solvers.
    pub coupling: Coupling,
    /// What is written.
    pub output: Output,
    /// How the rheology is evaluated.
    pub rheology: Rheology,
    /// What the scene analysis may skip.
    pub analysis: Analysis,
}

/// Boundary kind in y.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum YBoundary {
    /// No-slip walls at y = 0 and y = Ly (plane Couette).
    Walls,
    /// Periodic in y (fully periodic box).
    Periodic,
}

/// `[domain]`: the box and the grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// Lx (flow), Ly (wall-normal), Lz (span), m. Default 5 µm cube (Table 1, dispersion).
    pub size: [f64; 3],
    /// Fluid cells in x, y, z. Default 40³ (Table 1).
    pub cells: [usize; 3],
    /// Boundary in y. Default walls (plane Couette, Fig. 2).
    pub y_boundary: YBoundary,
}

impl Default for Domain {
    fn default() -> Self {
        Self {
            size: [5e-6; 3],
            cells: [40; 3],
            y_boundary: YBoundary::Walls,
        }
    }
}

/// Viscous time integration of the fluid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Viscous {
    /// Crank–Nicolson (implicit): free of the explicit limit dx²/(6ν).
    CrankNicolson,
    /// Adams–Bashforth 2 (explicit, as the paper).
    AdamsBashforth2,
}

/// `fluid.advection`: whether the advective term of eq. (3) is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Advection {
    /// Decided by the scene analysis from the Reynolds number ([`crate::analysis`]).
    Auto,
    /// Always computed.
    On,
    /// Never computed: Stokes mode, an approximation (the Navier-Stokes equations without
    /// their inertial term).
    Off,
}

/// `[fluid]`: the suspending liquid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Fluid {
    /// Density, kg/m³. Default 1113 (ethylene glycol, Table 1).
    pub density: f64,
    /// Dynamic viscosity, Pa s. Default 21e-3 (ethylene glycol, Table 1).
    pub viscosity: f64,
    /// Uniform body force on the fluid, m/s². Default zero.
    pub body_force: [f64; 3],
    /// Viscous scheme. Default Crank–Nicolson (the explicit limit is ~1.4e-10 s here).
    pub viscous: Viscous,
    /// The advective term: `"auto"` (off, as Stokes flow, when the particle and gap
    /// Reynolds numbers are below [`crate::analysis::STOKES_REYNOLDS`] and
    /// [`crate::analysis::STOKES_GAP_REYNOLDS`]; the reason is printed), `"on"`, or `"off"`
    /// (Stokes mode, an approximation). Default auto.
    pub advection: Advection,
    /// The immersed boundary (particle–fluid coupling).
    pub ibm: Ibm,
}

/// `[fluid.ibm]`: the Kajishima (2001) body-force immersed boundary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ibm {
    /// Sub-samples per cell direction for the solid fraction. Default 8
    /// (Σα dV within 1e-3 of the sphere volume at d/dx = 6).
    pub alpha_samples: u32,
    /// Time-step-independent forcing weight: dt_ref = c h²/ν with this c;
    /// 0 switches it off (plain Kajishima α). Default 0.04 (docs/validation.md).
    pub reference_diffusion_number: f64,
    /// Normal lubrication correction for gaps below the resolved range. Default false.
    pub lubrication: bool,
    /// Gap below which the lubrication correction acts, in cells. Default 1.
    pub lubrication_cutoff_cells: f64,
}

impl Default for Ibm {
    fn default() -> Self {
        Self {
            alpha_samples: 8,
            reference_diffusion_number: 0.04,
            lubrication: false,
            lubrication_cutoff_cells: 1.0,
        }
    }
}

impl Default for Fluid {
    fn default() -> Self {
        Self {
            density: 1113.0,
            viscosity: 21e-3,
            body_force: [0.0; 3],
            viscous: Viscous::CrankNicolson,
            advection: Advection::Auto,
            ibm: Ibm::default(),
        }
    }
}

/// `[shear]`: the imposed shear.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Shear {
    /// Mean shear rate U/Ly, 1/s; the walls move at ∓ rate·Ly/2. Default 1e5.
    pub rate: f64,
}

impl Default for Shear {
    fn default() -> Self {
        Self { rate: 1e5 }
    }
}

/// How the particles are placed initially.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Arrangement {
    /// Random non-overlapping (random sequential addition, seeded).
    Random,
    /// Simple cubic lattice.
    Lattice,
    /// Explicit `positions`.
    List,
    /// Pre-formed compact (block) aggregates of `aggregate_size` particles (section 4.4).
    Block,
    /// Pre-formed straight chain aggregates of `aggregate_size` particles (section 4.4).
    Chain,
}

/// Whether particles move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Free motion under all forces.
    Free,
    /// Held in place (verification).
    Fixed,
}

/// `[particles]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Particles {
    /// Diameter, m. Default 0.54 µm (Fig. 5 silica).
    pub diameter: f64,
    /// Density, kg/m³. Default 2500 (silica, Table 1).
    pub density: f64,
    /// Target solid volume fraction (exclusive with `count`). Default 0.1 when neither is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub volume_fraction: Option<f64>,
    /// Number of particles (exclusive with `volume_fraction`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Initial arrangement. Default random.
    pub arrangement: Arrangement,
    /// Positions with `arrangement = "list"`, m.
    pub positions: Vec<[f64; 3]>,
    /// Optional initial velocities with "list", m/s.
    pub velocities: Vec<[f64; 3]>,
    /// Optional initial angular velocities with "list", rad/s.
    pub angular_velocities: Vec<[f64; 3]>,
    /// Particles per aggregate with `arrangement = "block"` or `"chain"`. Default 8.
    pub aggregate_size: usize,
    /// Seed of the random arrangement. Default 1.
    pub seed: u64,
    /// Free or fixed. Default free.
    pub motion: Motion,
    /// Hydrodynamics of `dem run` (particles alone): none, or the Stokes
    /// drag of the imposed linear shear flow, an approximation. Default none.
    /// A coupled run computes the real load and refuses this.
    pub drag_closure: DragClosure,
}

/// Hydrodynamic closure of a particles-only run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DragClosure {
    /// No hydrodynamic force at all.
    None,
    /// Stokes drag 6πμa(u_shear − v) and torque 8πμa³(Ω_shear − ω) in the
    /// undisturbed linear shear flow: an approximation (no interactions).
    Stokes,
}

impl Default for Particles {
    fn default() -> Self {
        Self {
            diameter: 0.54e-6,
            density: 2500.0,
            volume_fraction: None,
            count: None,
            arrangement: Arrangement::Random,
            positions: Vec::new(),
            velocities: Vec::new(),
            angular_velocities: Vec::new(),
            aggregate_size: 8,
            seed: 1,
            motion: Motion::Free,
            drag_closure: DragClosure::None,
        }
    }
}

/// `[contact]`: Cundall–Strack contact (Table 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Contact {
    /// Normal spring stiffness, N/m. Default 2000.
    pub normal_stiffness: f64,
    /// Tangential spring stiffness, N/m. Default 1.
    pub tangential_stiffness: f64,
    /// Normal restitution coefficient, 0..=1. Default 1.
    pub normal_restitution: f64,
    /// Tangential restitution coefficient, 0..=1. Default 0.1.
    pub tangential_restitution: f64,
    /// Coulomb friction coefficient. Default 0.1.
    pub friction: f64,
    /// Gap below which two surfaces count as in contact for the coordination number, m. Default 15 nm (the DLVO clamp gap).
    pub coordination_gap: f64,
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            normal_stiffness: 2000.0,
            tangential_stiffness: 1.0,
            normal_restitution: 1.0,
            tangential_restitution: 0.1,
            friction: 0.1,
            coordination_gap: 15e-9,
        }
    }
}

/// `[dlvo]`: van der Waals (eq. 1) and double layer (eq. 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dlvo {
    /// Whether DLVO forces act. Default true.
    pub enabled: bool,
    /// Hamaker constant, J. Default 1.19e-22 (silica in ethylene glycol, Table 1).
    pub hamaker: f64,
    /// Zeta potential, V. Default -0.1.
    pub zeta_potential: f64,
    /// Ionic strength, mol/L. Default 1e-3.
    pub ionic_strength: f64,
    /// Relative permittivity of the fluid. Default 37.7 (ethylene glycol).
    pub relative_permittivity: f64,
    /// Temperature, K. Default 298.
    pub temperature: f64,
    /// Ion valence. Default 1.
    pub valence: u32,
    /// Smallest gap the DLVO laws are evaluated at, m. Default 15 nm (paper, section 3).
    pub min_gap: f64,
    /// The forces are cut off where |F_vdW| + |F_edl| falls below this fraction of its value
    /// at `min_gap`. Default 1e-3 (vdW ~ 1/h²: cutoff at 15 nm / √1e-3 = 0.47 µm, whatever
    /// the radius). The pair reach 2 r + cutoff + skin must fit in half the periodic box.
    pub cutoff_tolerance: f64,
}

impl Default for Dlvo {
    fn default() -> Self {
        Self {
            enabled: true,
            hamaker: 1.19e-22,
            zeta_potential: -0.1,
            ionic_strength: 1e-3,
            relative_permittivity: 37.7,
            temperature: 298.0,
            valence: 1,
            min_gap: 15e-9,
            cutoff_tolerance: 1e-3,
        }
    }
}

/// `time.subcycles`: "auto" or a fixed number of particle steps per fluid step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Subcycles {
    /// The largest n the scene's bounds allow.
    Auto,
    /// This n.
    Fixed(u64),
}

impl Serialize for Subcycles {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Auto => s.serialize_str("auto"),
            Self::Fixed(n) => s.serialize_u64(*n),
        }
    }
}

impl<'de> Deserialize<'de> for Subcycles {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Int(i64),
            Str(String),
        }
        match Raw::deserialize(d)? {
            Raw::Str(s) if s == "auto" => Ok(Self::Auto),
            Raw::Int(n) if n >= 1 => Ok(Self::Fixed(n as u64)),
            _ => Err(serde::de::Error::custom(
                "subcycles is \"auto\" or an integer >= 1 (particle steps per fluid step)",
            )),
        }
    }
}

/// `[time]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// Particle time step, s. Default 1e-10 (Table 1).
    pub dt_particle: f64,
    /// Particle steps per fluid step. Default "auto".
    pub subcycles: Subcycles,
    /// Total strain rate·t (exclusive with `duration`). Default 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration_strain: Option<f64>,
    /// Total simulated time, s (exclusive with `duration_strain`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Strain at which the averaging window starts. Default 0.5.
    pub average_from_strain: f64,
}

impl Default for Time {
    fn default() -> Self {
        Self {
            dt_particle: 1e-10,
            subcycles: Subcycles::Auto,
            duration_strain: None,
            duration: None,
            average_from_strain: 0.5,
        }
    }
}

/// Coupling scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Fluid step, then the particle sub-steps with that load (staggered).
    Serial,
    /// Both at once, the particles with the load of the previous fluid step, corrected over
    /// the sub-steps by a linear drag toward the velocities it was computed from
    /// ([`Coupling::lag_drag_factor`]).
    Parallel,
}

/// How receivers wait for messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Wait {
    /// Spin `spin_us`, then block on the event (default).
    SpinThenBlock,
    /// Block at once.
    Block,
    /// Never block (burns a core).
    Busy,
}

/// `[coupling]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Coupling {
    /// Scheme. Default serial.
    pub scheme: Scheme,
    /// The fluid program: a name (found beside `slurry`, then on PATH) or a path. Default "fluid".
    pub fluid_program: String,
    /// The particle program. Default "dem".
    pub dem_program: String,
    /// How receivers wait. Default spin_then_block.
    pub wait: Wait,
    /// Spin time before blocking, µs. Default 50.
    pub spin_us: u64,
    /// How long the coupler waits for a solver to connect, s. Default 30.
    pub connect_timeout_s: f64,
    /// How long one step may take before a solver counts as hung, s. Default 600.
    pub step_timeout_s: f64,
    /// Parallel scheme: the particle solver applies the lagged load `F` as
    /// `F - beta (v - v_ref)` (torque `T - beta_r (w - w_ref)`), `v_ref` the velocity the
    /// load was computed from, `beta = lag_drag_factor * 6 pi mu a`,
    /// `beta_r = lag_drag_factor * 8 pi mu a^3`. Default 5. Too small a factor leaves the
    /// lag unstable (0 is the uncorrected lag; measured: 1 fails at φ = 0.25, 2 at φ =
    /// 0.34); large ones are stable but damp the particles' response (30 moves η_r of the
    /// quickstart by 3 error bars; docs/performance.md).
    pub lag_drag_factor: f64,
}

impl Default for Coupling {
    fn default() -> Self {
        Self {
            scheme: Scheme::Serial,
            fluid_program: "fluid".into(),
            dem_program: "dem".into(),
            wait: Wait::SpinThenBlock,
            spin_us: 50,
            connect_timeout_s: 30.0,
            step_timeout_s: 600.0,
            lag_drag_factor: 5.0,
        }
    }
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Snapshot interval in strain (exclusive with `snapshot_every`). Default 0.5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapshot_every_strain: Option<f64>,
    /// Snapshot interval, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub snapshot_every: Option<f64>,
    /// Whether fluid field snapshots are written. Default true.
    pub fields: bool,
    /// Time-series sample interval in fluid steps. Default 1 (every step).
    pub timeseries_every: u64,
    /// Checkpoint interval in fluid steps (0: only on a termination request). Default 1000.
    pub checkpoint_every: u64,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            snapshot_every_strain: None,
            snapshot_every: None,
            fields: true,
            timeseries_every: 1,
            checkpoint_every: 1000,
        }
    }
}

/// `[rheology]`: how the viscosity and the structure are evaluated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rheology {
    /// Immobile-fluid threshold (section 4.4): a cell counts towards the apparent solid
    /// fraction when its local strain rate sqrt(2 S:S) is below this fraction of the mean
    /// shear rate. Default 0.1.
    pub immobile_threshold: f64,
    /// Start-up transient rule: `"mser"` (the averaging window starts at the later of
    /// `time.average_from_strain` and the MSER truncation point of the wall-stress series,
    /// White 1997) or `"fixed"` (at `time.average_from_strain`). Default mser.
    pub startup: Startup,
}

/// Rule for the end of the start-up transient.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Startup {
    /// Later of the configured start and the MSER truncation point.
    Mser,
    /// The configured start only.
    Fixed,
}

impl Default for Rheology {
    fn default() -> Self {
        Self {
            immobile_threshold: 0.1,
            startup: Startup::Mser,
        }
    }
}

/// `[analysis]`: the scene analysis (`crate::analysis`), printed by `slurry check`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Analysis {
    /// Skip what the scene does not need: the advective term at a negligible Reynolds
    /// number (with `fluid.advection = "auto"`), DLVO forces negligible at every reachable
    /// gap, the torque integration when nothing can exert a torque, the contact search when
    /// no pair exists, the particle process when there are no particles. `false` computes
    /// everything (for comparison). Default true.
    pub skip_unneeded: bool,
}

impl Default for Analysis {
    fn default() -> Self {
        Self {
            skip_unneeded: true,
        }
    }
}

/// Most fluid cells a config may ask for (memory: about 300 bytes per cell).
pub const MAX_CELLS: f64 = 4e7;

/// The dotted key (`section.key`) assigned on the line holding byte `offset` of `text`, and
/// that line's number (1-based): the last `[section]` header above it plus the name before
/// its `=`. Empty when the line assigns nothing (a broken header, say).
fn key_at(text: &str, offset: usize) -> (String, usize) {
    let offset = offset.min(text.len());
    let line_no = text[..offset].matches('\n').count() + 1;
    let start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = text[start..].lines().next().unwrap_or("");
    let Some((name, _)) = line.split_once('=') else {
        return (String::new(), line_no);
    };
    let name = name.trim().trim_matches('"');
    let section = text[..start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_owned());
    let key = match section {
        Some(sec) if !sec.is_empty() => format!("{sec}.{name}"),
        _ => name.to_owned(),
    };
    (key, line_no)
}

impl Config {
    /// Reads, overrides and checks a config file. `sets` are `KEY=VALUE`
    /// overrides by dotted path; VALUE is TOML (`0.2`, `[1,2,3]`, `"walls"`)
    /// or, if it does not parse as TOML, a bare string.
    pub fn load(path: &std::path::Path, sets: &[String]) -> Result<Self, ConfigError> {
        let bytes = std::fs::read(path).map_err(|e| {
            ConfigError::new(
                "",
                format!("cannot read the config file {}: {e}", path.display()),
            )
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            ConfigError::new(
                "",
                format!(
                    "the config file {} is not UTF-8 text (invalid byte at offset {})",
                    path.display(),
                    e.utf8_error().valid_up_to()
                ),
            )
        })?;
        Self::parse(&text, sets)
    }

    /// Parses, overrides and checks config text.
    pub fn parse(text: &str, sets: &[String]) -> Result<Self, ConfigError> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let (key, line) = e
                .span()
                .map(|span| key_at(text, span.start))
                .unwrap_or_default();
            let at = if line > 0 {
                format!(" (line {line})")
            } else {
                String::new()
            };
            ConfigError::new(&key, format!("not valid TOML{at}: {}", e.message().trim()))
        })?;
        for set in sets {
            apply_set(&mut table, set)?;
        }
        let config: Config =
            serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
                let path = e.path().to_string();
                let inner = e.into_inner().message().trim().to_owned();
                ConfigError::new(if path == "." { "" } else { &path }, inner)
            })?;
        config.validate()?;
        Ok(config)
    }

    /// The resolved config as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# could not serialize the config: {e}"))
    }

    /// Range checks of every value; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let d = &self.domain;
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            positive(
                &format!("domain.size[{i}]"),
                d.size[i],
                &format!("length of the box in {axis}, m"),
            )?;
            if d.size[i] > 1.0 {
                return Err(ConfigError::new(
                    &format!("domain.size[{i}]"),
                    format!(
                        "{} m is not a micro-scale box: allowed 0 < size <= 1 m",
                        d.size[i]
                    ),
                ));
            }
            if !(4..=4096).contains(&d.cells[i]) {
                return Err(ConfigError::new(
                    &format!("domain.cells[{i}]"),
                    format!("{} cells: allowed 4 ..= 4096 per direction", d.cells[i]),
                ));
            }
        }
        let total: f64 = d.cells.iter().map(|&c| c as f64).product();
        if total > MAX_CELLS {
            return Err(ConfigError::new(
                "domain.cells",
                format!(
                    "{:?} is {total:.3e} cells, above {MAX_CELLS:.0e}: the fluid needs about 300 bytes per cell (12 GB at the limit); allowed nx * ny * nz <= {MAX_CELLS:.0e}",
                    d.cells
                ),
            ));
        }
        let dx = [0, 1, 2].map(|i| d.size[i] / d.cells[i] as f64);
        let (lo, hi) = dx
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        if hi / lo > 1.0 + 1e-9 {
            return Err(ConfigError::new(
                "domain.cells",
                format!(
                    "the grid must be uniform (cubic cells): spacings are {:.4e}, {:.4e}, {:.4e} m; choose cells proportional to size",
                    dx[0], dx[1], dx[2]
                ),
            ));
        }
        let f = &self.fluid;
        in_range("fluid.density", f.density, 1.0, 1e5, "kg/m^3")?;
        in_range("fluid.viscosity", f.viscosity, 1e-6, 1e3, "Pa s")?;
        for (i, b) in f.body_force.iter().enumerate() {
            finite(&format!("fluid.body_force[{i}]"), *b, "m/s^2")?;
        }
        if !(1..=64).contains(&f.ibm.alpha_samples) {
            return Err(ConfigError::new(
                "fluid.ibm.alpha_samples",
                format!(
                    "{}: allowed 1 ..= 64 sub-samples per cell direction",
                    f.ibm.alpha_samples
                ),
            ));
        }
        in_range(
            "fluid.ibm.reference_diffusion_number",
            f.ibm.reference_diffusion_number,
            0.0,
            10.0,
            "(0 = off)",
        )?;
        in_range(
            "fluid.ibm.lubrication_cutoff_cells",
            f.ibm.lubrication_cutoff_cells,
            0.01,
            10.0,
            "cells",
        )?;
        let s = &self.shear;
        finite("shear.rate", s.rate, "1/s")?;
        if s.rate < 0.0 || s.rate > 1e9 {
            return Err(ConfigError::new(
                "shear.rate",
                format!(
                    "{} 1/s: allowed 0 ..= 1e9 (the sign is fixed by the walls: bottom -U/2, top +U/2)",
                    s.rate
                ),
            ));
        }
        if s.rate > 0.0 && d.y_boundary == YBoundary::Periodic {
            return Err(ConfigError::new(
                "shear.rate",
                "a shear rate needs walls: set domain.y_boundary = \"walls\" or shear.rate = 0",
            ));
        }
        self.validate_particles(dx[0])?;
        let c = &self.contact;
        in_range(
            "contact.normal_stiffness",
            c.normal_stiffness,
            1e-6,
            1e9,
            "N/m",
        )?;
        in_range(
            "contact.tangential_stiffness",
            c.tangential_stiffness,
            0.0,
            1e9,
            "N/m",
        )?;
        in_range(
            "contact.normal_restitution",
            c.normal_restitution,
            1e-3,
            1.0,
            "(dimensionless)",
        )?;
        in_range(
            "contact.tangential_restitution",
            c.tangential_restitution,
            0.0,
            1.0,
            "(dimensionless)",
        )?;
        in_range("contact.friction", c.friction, 0.0, 10.0, "(dimensionless)")?;
        in_range(
            "contact.coordination_gap",
            c.coordination_gap,
            0.0,
            self.particles.diameter,
            "m (at most one diameter)",
        )?;
        let v = &self.dlvo;
        in_range("dlvo.hamaker", v.hamaker, 0.0, 1e-17, "J")?;
        in_range("dlvo.zeta_potential", v.zeta_potential, -1.0, 1.0, "V")?;
        in_range("dlvo.ionic_strength", v.ionic_strength, 1e-9, 10.0, "mol/L")?;
        in_range(
            "dlvo.cutoff_tolerance",
            v.cutoff_tolerance,
            1e-9,
            0.5,
            "(fraction of the force at min_gap)",
        )?;
        in_range(
            "dlvo.relative_permittivity",
            v.relative_permittivity,
            1.0,
            1000.0,
            "(dimensionless)",
        )?;
        in_range("dlvo.temperature", v.temperature, 1.0, 1000.0, "K")?;
        if !(1..=4).contains(&v.valence) {
            return Err(ConfigError::new(
                "dlvo.valence",
                format!("{}: allowed 1 ..= 4", v.valence),
            ));
        }
        in_range("dlvo.min_gap", v.min_gap, 1e-11, 1e-6, "m")?;
        let t = &self.time;
        in_range("time.dt_particle", t.dt_particle, 1e-15, 1e-3, "s")?;
        if let Subcycles::Fixed(n) = t.subcycles
            && n > 1_000_000
        {
            return Err(ConfigError::new(
                "time.subcycles",
                format!("{n}: allowed \"auto\" or 1 ..= 1000000"),
            ));
        }
        match (t.duration_strain, t.duration) {
            (Some(_), Some(_)) => {
                return Err(ConfigError::new(
                    "time.duration",
                    "give either time.duration_strain or time.duration, not both",
                ));
            }
            (Some(g), None) => {
                if s.rate == 0.0 {
                    return Err(ConfigError::new(
                        "time.duration_strain",
                        "a duration in strain needs shear.rate > 0; give time.duration in seconds instead",
                    ));
                }
                in_range("time.duration_strain", g, 1e-9, 1e6, "(strain)")?;
            }
            (None, Some(secs)) => in_range("time.duration", secs, 1e-15, 1e3, "s")?,
            (None, None) if s.rate == 0.0 => {
                return Err(ConfigError::new(
                    "time.duration",
                    "without shear (shear.rate = 0) give time.duration in seconds",
                ));
            }
            (None, None) => {}
        }
        in_range(
            "time.average_from_strain",
            t.average_from_strain,
            0.0,
            1e6,
            "(strain)",
        )?;
        let cpl = &self.coupling;
        let lbm = std::path::Path::new(&cpl.fluid_program)
            .file_name()
            .is_some_and(|n| n == "fluid-lbm");
        if lbm && self.fluid.advection == Advection::Off {
            return Err(ConfigError::new(
                "fluid.advection",
                "\"off\" (Stokes mode) is not available with coupling.fluid_program = \"fluid-lbm\": \
                 the lattice Boltzmann scheme always carries the advective term; use \"auto\" or \"on\"",
            ));
        }
        if cpl.fluid_program.trim().is_empty() {
            return Err(ConfigError::new(
                "coupling.fluid_program",
                "must name a program",
            ));
        }
        if cpl.dem_program.trim().is_empty() {
            return Err(ConfigError::new(
                "coupling.dem_program",
                "must name a program",
            ));
        }
        if cpl.spin_us > 1_000_000 {
            return Err(ConfigError::new(
                "coupling.spin_us",
                format!("{} µs: allowed 0 ..= 1000000", cpl.spin_us),
            ));
        }
        in_range(
            "coupling.connect_timeout_s",
            cpl.connect_timeout_s,
            0.1,
            86400.0,
            "s",
        )?;
        in_range(
            "coupling.step_timeout_s",
            cpl.step_timeout_s,
            0.1,
            86400.0,
            "s",
        )?;
        in_range(
            "coupling.lag_drag_factor",
            cpl.lag_drag_factor,
            0.0,
            100.0,
            "(multiples of the Stokes drag 6 pi mu a)",
        )?;
        let o = &self.output;
        match (o.snapshot_every_strain, o.snapshot_every) {
            (Some(_), Some(_)) => {
                return Err(ConfigError::new(
                    "output.snapshot_every",
                    "give either output.snapshot_every_strain or output.snapshot_every, not both",
                ));
            }
            (Some(g), None) => {
                if s.rate == 0.0 {
                    return Err(ConfigError::new(
                        "output.snapshot_every_strain",
                        "needs shear.rate > 0; give output.snapshot_every in seconds instead",
                    ));
                }
                in_range("output.snapshot_every_strain", g, 1e-9, 1e6, "(strain)")?;
            }
            (None, Some(secs)) => in_range("output.snapshot_every", secs, 1e-15, 1e3, "s")?,
            (None, None) => {}
        }
        let end = match (self.time.duration_strain, self.time.duration) {
            (Some(g), _) => g,
            (None, Some(t)) => t * self.shear.rate,
            (None, None) => 2.0,
        };
        let from = self.time.average_from_strain;
        if self.shear.rate > 0.0 && from >= end {
            return Err(ConfigError::new(
                "time.average_from_strain",
                format!(
                    "{from} is not before the end of the run (strain {end}): the averaging window would be empty; allowed 0 <= average_from_strain < the run's strain"
                ),
            ));
        }
        if o.timeseries_every == 0 {
            return Err(ConfigError::new(
                "output.timeseries_every",
                "0: allowed >= 1 (fluid steps)",
            ));
        }
        in_range(
            "rheology.immobile_threshold",
            self.rheology.immobile_threshold,
            0.0,
            1.0,
            "(fraction of the mean shear rate)",
        )?;
        Ok(())
    }

    fn validate_particles(&self, dx: f64) -> Result<(), ConfigError> {
        let p = &self.particles;
        let d = &self.domain;
        in_range("particles.density", p.density, 1.0, 1e5, "kg/m^3")?;
        in_range("particles.diameter", p.diameter, 1e-9, 1e-3, "m")?;
        let min_extent = d.size.iter().cloned().fold(f64::MAX, f64::min);
        if p.diameter >= min_extent / 2.0 {
            return Err(ConfigError::new(
                "particles.diameter",
                format!(
                    "{:e} m does not fit the box: allowed below half the smallest box length ({:e} m)",
                    p.diameter,
                    min_extent / 2.0
                ),
            ));
        }
        if p.diameter / dx < 3.0 {
            return Err(ConfigError::new(
                "particles.diameter",
                format!(
                    "{:e} m is {:.2} fluid cells across: the immersed boundary needs d/dx >= 3 (dx = {:e} m); refine domain.cells",
                    p.diameter,
                    p.diameter / dx,
                    dx
                ),
            ));
        }
        if p.volume_fraction.is_some() && p.count.is_some() {
            return Err(ConfigError::new(
                "particles.count",
                "give either particles.volume_fraction or particles.count, not both",
            ));
        }
        if let Some(phi) = p.volume_fraction {
            // Random sequential addition jams near 0.38; denser states need a
            // compression run (not offered): refuse rather than hang.
            let max = if p.arrangement == Arrangement::Lattice {
                0.5
            } else {
                0.35
            };
            in_range(
                "particles.volume_fraction",
                phi,
                0.0,
                max,
                "(for this arrangement)",
            )?;
        }
        if let Some(n) = p.count
            && n > 1_000_000
        {
            return Err(ConfigError::new(
                "particles.count",
                format!("{n}: allowed 0 ..= 1000000"),
            ));
        }
        let list = p.arrangement == Arrangement::List;
        if !list
            && (!p.positions.is_empty()
                || !p.velocities.is_empty()
                || !p.angular_velocities.is_empty())
        {
            return Err(ConfigError::new(
                "particles.positions",
                "positions/velocities/angular_velocities are only read with particles.arrangement = \"list\"",
            ));
        }
        if list {
            if p.volume_fraction.is_some() || p.count.is_some() {
                return Err(ConfigError::new(
                    "particles.arrangement",
                    "with \"list\" the count is the number of positions: remove particles.count / volume_fraction",
                ));
            }
            let n = p.positions.len();
            for (key, v) in [
                ("velocities", &p.velocities),
                ("angular_velocities", &p.angular_velocities),
            ] {
                if !v.is_empty() && v.len() != n {
                    return Err(ConfigError::new(
                        &format!("particles.{key}"),
                        format!(
                            "{} entries for {n} positions: give one per position or none",
                            v.len()
                        ),
                    ));
                }
                for (i, x) in v.iter().enumerate() {
                    for (c, value) in x.iter().enumerate() {
                        finite(&format!("particles.{key}[{i}][{c}]"), *value, "")?;
                    }
                }
            }
            let r = p.diameter / 2.0;
            for (i, x) in p.positions.iter().enumerate() {
                for (c, &xc) in x.iter().enumerate() {
                    let key = format!("particles.positions[{i}][{c}]");
                    finite(&key, xc, "m")?;
                    let walls = c == 1 && d.y_boundary == YBoundary::Walls;
                    let (lo, hi) = if walls {
                        (r, d.size[c] - r)
                    } else {
                        (0.0, d.size[c])
                    };
                    if xc < lo || xc > hi {
                        return Err(ConfigError::new(
                            &key,
                            format!("{xc:e} m is outside the domain: allowed {lo:e} ..= {hi:e} m"),
                        ));
                    }
                }
                for (j, y) in p.positions.iter().enumerate().take(i) {
                    let mut dist2 = 0.0;
                    for c in 0..3 {
                        let mut dd = x[c] - y[c];
                        let periodic = !(c == 1 && d.y_boundary == YBoundary::Walls);
                        if periodic {
                            dd -= d.size[c] * (dd / d.size[c]).round();
                        }
                        dist2 += dd * dd;
                    }
                    if dist2 < (2.0 * r) * (2.0 * r) * (1.0 - 1e-12) {
                        return Err(ConfigError::new(
                            &format!("particles.positions[{i}]"),
                            format!(
                                "overlaps particle {j}: centres {:e} m apart, diameter {:e} m",
                                dist2.sqrt(),
                                2.0 * r
                            ),
                        ));
                    }
                }
            }
        }
        if !(1..=1000).contains(&p.aggregate_size) {
            return Err(ConfigError::new(
                "particles.aggregate_size",
                format!(
                    "{}: allowed 1 ..= 1000 particles per aggregate",
                    p.aggregate_size
                ),
            ));
        }
        Ok(())
    }

    /// The target volume fraction or count, resolved to a count.
    pub fn particle_count(&self) -> usize {
        let p = &self.particles;
        if p.arrangement == Arrangement::List {
            return p.positions.len();
        }
        if let Some(n) = p.count {
            return n;
        }
        let phi = p.volume_fraction.unwrap_or(0.1);
        let volume: f64 = self.domain.size.iter().product();
        let v1 = std::f64::consts::PI / 6.0 * p.diameter.powi(3);
        (phi * volume / v1).round() as usize
    }
}

fn finite(key: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("{v} is not a finite number {unit}"),
        ))
    }
}

fn positive(key: &str, v: f64, what: &str) -> Result<(), ConfigError> {
    finite(key, v, "")?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(key, format!("{v}: must be > 0 ({what})")))
    }
}

fn in_range(key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), ConfigError> {
    finite(key, v, unit)?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("{v}: allowed {lo:e} ..= {hi:e} {unit}"),
        ))
    }
}

/// Applies one `KEY=VALUE` override to the raw table.
fn apply_set(table: &mut toml::Table, set: &str) -> Result<(), ConfigError> {
    let (key, value) = set.split_once('=').ok_or_else(|| {
        ConfigError::new(
            set,
            "an override is KEY=VALUE, e.g. particles.volume_fraction=0.2",
        )
    })?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ConfigError::new(
            key,
            "not a dotted key path such as shear.rate",
        ));
    }
    let parsed: toml::Value = format!("v = {value}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(value.to_owned()));
    let mut cur = table;
    for part in &parts[..parts.len() - 1] {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry
            .as_table_mut()
            .ok_or_else(|| ConfigError::new(key, format!("'{part}' is a value, not a table")))?;
    }
    cur.insert(parts[parts.len() - 1].to_owned(), parsed);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_config_gives_table_1_defaults() {
        let c = Config::parse("", &[]).unwrap();
        assert_eq!(c.domain.cells, [40, 40, 40]);
        assert_eq!(c.contact.normal_stiffness, 2000.0);
        assert_eq!(c.fluid.viscosity, 21e-3);
        assert_eq!(c.time.dt_particle, 1e-10);
    }

    #[test]
    fn stokes_mode_keys_parse_and_lbm_refuses_it() {
        let c = Config::parse(
            "[fluid]\nadvection = \"off\"\n[analysis]\nskip_unneeded = false\n",
            &[],
        )
        .unwrap();
        assert_eq!(c.fluid.advection, Advection::Off);
        assert!(!c.analysis.skip_unneeded);
        assert_eq!(Config::default().fluid.advection, Advection::Auto);
        let e = Config::parse(
            "[fluid]\nadvection = \"off\"\n[coupling]\nfluid_program = \"fluid-lbm\"\n",
            &[],
        )
        .unwrap_err();
        assert_eq!(e.key, "fluid.advection", "{e}");
        let e = Config::parse("[fluid]\nadvection = \"maybe\"\n", &[]).unwrap_err();
        assert_eq!(e.key, "fluid.advection", "{e}");
    }

    #[test]
    fn unknown_key_is_named() {
        let e = Config::parse("[particles]\ndiametre = 1e-6\n", &[]).unwrap_err();
        assert!(e.to_string().contains("diametre"), "{e}");
        assert!(e.key.starts_with("particles"), "{e:?}");
    }

    #[test]
    fn wrong_type_is_named() {
        let e = Config::parse("[shear]\nrate = \"fast\"\n", &[]).unwrap_err();
        assert_eq!(e.key, "shear.rate", "{e}");
    }

    #[test]
    fn out_of_range_says_what_is_allowed() {
        let e = Config::parse("[contact]\nnormal_restitution = 1.5\n", &[]).unwrap_err();
        assert_eq!(e.key, "contact.normal_restitution");
        assert!(e.message.contains("allowed"), "{e}");
    }

    #[test]
    fn set_overrides_by_dotted_path() {
        let c = Config::parse(
            "",
            &[
                "particles.volume_fraction=0.2".into(),
                "domain.y_boundary=walls".into(),
            ],
        )
        .unwrap();
        assert_eq!(c.particles.volume_fraction, Some(0.2));
        let e = Config::parse("", &["shear.rat=3".into()]).unwrap_err();
        assert!(e.to_string().contains("rat"), "{e}");
    }

    #[test]
    fn particle_too_small_for_grid_is_refused() {
        let e = Config::parse("[particles]\ndiameter = 0.2e-6\n", &[]).unwrap_err();
        assert_eq!(e.key, "particles.diameter");
        assert!(e.message.contains("d/dx >= 3"), "{e}");
    }

    #[test]
    fn overlapping_list_is_refused() {
        let e = Config::parse(
            "[particles]\narrangement = \"list\"\npositions = [[1e-6, 2e-6, 1e-6], [1.2e-6, 2e-6, 1e-6]]\n",
            &[],
        )
        .unwrap_err();
        assert_eq!(e.key, "particles.positions[1]", "{e}");
    }

    #[test]
    fn ibm_keys_parse_and_unknown_ones_are_named() {
        let c =
            Config::parse("[fluid.ibm]\nlubrication = true\nalpha_samples = 16\n", &[]).unwrap();
        assert!(c.fluid.ibm.lubrication);
        assert_eq!(c.fluid.ibm.alpha_samples, 16);
        let e = Config::parse("[fluid.ibm]\nlubricate = true\n", &[]).unwrap_err();
        assert!(e.to_string().contains("lubricate"), "{e}");
    }

    #[test]
    fn resolved_config_round_trips() {
        let c = Config::parse("[time]\nsubcycles = 7\n", &[]).unwrap();
        let again = Config::parse(&c.to_toml(), &[]).unwrap();
        assert_eq!(c, again);
    }
}
