//! The run configuration (TOML, SI units), its defaults
//! (Table 1 of the paper), `--set KEY=VALUE` overrides and range checks.
//!
//! Every key is documented in `docs/config.md`. Unknown keys are refused with
//! the key named; every physical value is range-checked with a message that
//! says what is allowed. [`ConfigError`] maps to exit code 2.

use serde::{Deserialize, Serialize};

pub use dem::settings::{
    Arrangement, Clearance, Contact, DEFAULT_CLEARANCE, Dlvo, DragClosure, Lubrication, Motion,
    Particles,
};
pub use fluid::settings::{Advection, Ibm, Overlap, Viscous};
pub use slurry_kit::settings::ConfigError;
use slurry_kit::settings::{finite, in_range, positive};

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
    /// The lubrication correction of the unresolved gaps (particle solver).
    pub lubrication: Lubrication,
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

/// The box and grid of the fluid solver's defaults ([`fluid::FluidParams`], Table 1).
impl Default for Domain {
    fn default() -> Self {
        let p = fluid::FluidParams::default();
        Self {
            size: p.size,
            cells: p.cells,
            y_boundary: match p.y_boundary {
                fluid::YBoundary::Walls => YBoundary::Walls,
                fluid::YBoundary::Periodic => YBoundary::Periodic,
            },
        }
    }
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

/// The material and the scheme are the fluid solver's defaults ([`fluid::FluidParams`],
/// Table 1's ethylene glycol).
impl Default for Fluid {
    fn default() -> Self {
        let p = fluid::FluidParams::default();
        Self {
            density: p.density,
            viscosity: p.viscosity,
            body_force: p.body_force,
            viscous: Viscous::from(p.viscous),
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
    /// Dynamic similarity, opt-in: the solvers run the scene at `similarity_factor × rate`
    /// with the DLVO forces times the same factor, which keeps the Mason number (shear
    /// drag over bond force), so a strain takes `similarity_factor` times fewer fluid
    /// steps ([`Config::simulated`]). Valid where particle inertia and fluid inertia stay
    /// negligible at the higher rate: refused unless its Stokes number is below
    /// [`SIMILARITY_MAX_STOKES`] and its Reynolds numbers below the advection rule's
    /// limits. The results are reported at `rate`. Default 1 (off).
    pub similarity_factor: f64,
}

impl Default for Shear {
    fn default() -> Self {
        Self {
            rate: 1e5,
            similarity_factor: 1.0,
        }
    }
}

/// The largest Stokes number `2 ρ_p a² γ̇ / (9 μ)` dynamic similarity runs at: particle
/// inertia is then 1 % of the viscous drag, and η_r's error from it of that order or less.
pub const SIMILARITY_MAX_STOKES: f64 = 0.01;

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

/// `time.dt_particle`: a step in seconds, or "auto".
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParticleStep {
    /// [`crate::plan::AUTO_DT_FRACTION`] of the largest step the particle solver accepts
    /// for the scene (its velocity Verlet bound on the contact springs and the DLVO
    /// stiffness, times its safety factor).
    Auto,
    /// This step, s.
    Fixed(f64),
}

impl Serialize for ParticleStep {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Auto => s.serialize_str("auto"),
            Self::Fixed(dt) => s.serialize_f64(*dt),
        }
    }
}

impl<'de> Deserialize<'de> for ParticleStep {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Float(f64),
            Int(i64),
            Str(String),
        }
        match Raw::deserialize(d) {
            Ok(Raw::Float(x)) => Ok(Self::Fixed(x)),
            Ok(Raw::Int(n)) => Ok(Self::Fixed(n as f64)),
            Ok(Raw::Str(s)) if s == "auto" => Ok(Self::Auto),
            _ => Err(serde::de::Error::custom(
                "dt_particle is a step in seconds (e.g. 1e-10) or \"auto\"",
            )),
        }
    }
}

/// `[time]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Time {
    /// Particle time step, s, or "auto" ([`ParticleStep::Auto`]). Default 1e-10 (Table 1).
    pub dt_particle: ParticleStep,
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
    /// Stop at a steady state instead of at the duration, which is then the maximum:
    /// the first check, past `steady_min_strain`, at which the wall stress and the
    /// coordination number are both stationary and η_r's relative standard error is below
    /// `steady_stderr`. Default false.
    pub until_steady: bool,
    /// Strain before which a steady state is not looked for. Default 5.
    pub steady_min_strain: f64,
    /// Relative standard error of η_r a steady state needs. Default 0.01.
    pub steady_stderr: f64,
    /// Strain between two checks of the steady state. Default 0.5.
    pub steady_check_every_strain: f64,
}

impl Default for Time {
    fn default() -> Self {
        Self {
            dt_particle: ParticleStep::Fixed(1e-10),
            subcycles: Subcycles::Auto,
            duration_strain: None,
            duration: None,
            average_from_strain: 0.5,
            until_steady: false,
            steady_min_strain: 5.0,
            steady_stderr: 0.01,
            steady_check_every_strain: 0.5,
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
    /// Serial scheme: the particle solver applies the fluid's load `F`, computed from the
    /// velocities `v_0` the sub-steps start from, as `F - beta (v - v_0)` (torque
    /// `T - beta_r (w - w_0)`) with `beta = drag_response * 6 pi mu a`,
    /// `beta_r = drag_response * 8 pi mu a^3`, taken implicitly at every sub-step: the
    /// Stokes drag's response to the velocity change within the fluid step, which a held
    /// load lacks. 0 holds the load (the paper's staggered scheme; refused for free
    /// particles with `fluid.ibm.overlapping_bands = "summed"`, unstable there); 1 is the
    /// Stokes coefficient. Default 5, the parallel scheme's `lag_drag_factor`: with the summed
    /// forcing a lattice at φ = 0.45 with 1 nm gaps (the stress suite's `dense_lattice`) is
    /// unstable at 1 and stable at 5; η_r moves by under 0.2 % from 1 to 5 on the scenes
    /// measured (docs/reliability.md). The parallel scheme has its own correction
    /// (`lag_drag_factor`) and ignores this key.
    pub drag_response: f64,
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
            drag_response: 5.0,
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

/// Most fluid cells a config may ask for (memory: about 340 bytes per cell).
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
        Self::load_with(path, &[], sets)
    }

    /// [`Config::load`] that first removes the file's keys named in `unsets` (dotted
    /// paths, `--unset KEY`), so that their defaults apply or `sets` give them anew.
    pub fn load_with(
        path: &std::path::Path,
        unsets: &[String],
        sets: &[String],
    ) -> Result<Self, ConfigError> {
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
        Self::parse_with(&text, unsets, sets)
    }

    /// Parses, overrides and checks config text.
    pub fn parse(text: &str, sets: &[String]) -> Result<Self, ConfigError> {
        Self::parse_with(text, &[], sets)
    }

    /// [`Config::parse`] that first removes the keys named in `unsets` from the text's
    /// table; a key the text does not hold is an error (a misspelt key would otherwise be
    /// ignored silently).
    pub fn parse_with(text: &str, unsets: &[String], sets: &[String]) -> Result<Self, ConfigError> {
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
        for key in unsets {
            apply_unset(&mut table, key)?;
        }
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

    /// Range checks of every value, section by section (each solver's own sections check
    /// themselves); the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.validate_domain()?;
        self.validate_fluid()?;
        self.validate_shear()?;
        self.validate_particles()?;
        self.validate_time()?;
        self.validate_coupling()?;
        self.validate_output()?;
        self.validate_similarity()
    }

    /// `shear.similarity_factor`: a factor >= 1 on a sheared scene whose simulated rate
    /// keeps particle and fluid inertia negligible.
    fn validate_similarity(&self) -> Result<(), ConfigError> {
        let key = "shear.similarity_factor";
        let f = self.shear.similarity_factor;
        in_range(key, f, 1.0, 1e4, "(a factor; 1 is off)")?;
        if f == 1.0 {
            return Ok(());
        }
        if self.shear.rate == 0.0 {
            return Err(ConfigError::new(
                key,
                "dynamic similarity scales a shear rate: it needs shear.rate > 0",
            ));
        }
        let requested = crate::analysis::groups(self);
        let (re_p, re_gap) = crate::analysis::scene_reynolds(self).map_err(|why| {
            ConfigError::new(
                key,
                format!("{why}, so dynamic similarity cannot be judged"),
            )
        })?;
        let (re_p_max, re_gap_max) = (
            crate::analysis::STOKES_REYNOLDS,
            crate::analysis::STOKES_GAP_REYNOLDS,
        );
        // Each group grows in proportion to the rate (the initial speeds of a "list"
        // arrangement scale with it too).
        let allowed = (SIMILARITY_MAX_STOKES / requested.stokes)
            .min(re_p_max / re_p)
            .min(re_gap_max / re_gap);
        if f > allowed * (1.0 + 1e-9) {
            return Err(ConfigError::new(
                key,
                format!(
                    "{f}: at {:e} 1/s the Stokes number would be {:.3e} (allowed below \
                     {SIMILARITY_MAX_STOKES}), the particle Reynolds number {:.3e} (below \
                     {re_p_max:e}) and the gap Reynolds number {:.3e} (below {re_gap_max}): \
                     inertia would no longer be negligible; allowed factors 1 ..= {:.4e}",
                    f * self.shear.rate,
                    f * requested.stokes,
                    f * re_p,
                    f * re_gap,
                    allowed.max(1.0)
                ),
            ));
        }
        Ok(())
    }

    /// The scene the solvers run. With `shear.similarity_factor` f > 1 (dynamic
    /// similarity): the shear rate and the initial speeds of a `"list"` arrangement times
    /// f, both DLVO forces times f (`dlvo.force_scale`), so the Mason number, every force
    /// ratio and the strain are unchanged, and the durations and intervals given in seconds
    /// divided by f; the factor in the copy is 1. The contact and rolling stiffnesses are
    /// kept: their displacements stay small fractions of the radius (`slurry check` prints
    /// the overlap a bond then takes) and the particle step keeps its bound. Otherwise a
    /// copy.
    pub fn simulated(&self) -> Config {
        let mut c = self.clone();
        let f = self.shear.similarity_factor;
        if f == 1.0 {
            return c;
        }
        c.shear.rate *= f;
        c.shear.similarity_factor = 1.0;
        c.dlvo.force_scale *= f;
        c.time.duration = c.time.duration.map(|t| t / f);
        c.output.snapshot_every = c.output.snapshot_every.map(|t| t / f);
        for v in c
            .particles
            .velocities
            .iter_mut()
            .chain(c.particles.angular_velocities.iter_mut())
        {
            *v = v.map(|x| x * f);
        }
        c
    }

    /// `[domain]`: the box and the ranges of its cell counts (the grid's own needs in
    /// [`Config::validate_fluid_grid`]).
    fn validate_domain(&self) -> Result<(), ConfigError> {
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
        Ok(())
    }

    /// `[fluid]`: the material here, the solver's own settings in [`Ibm::validate`].
    fn validate_fluid(&self) -> Result<(), ConfigError> {
        let f = &self.fluid;
        in_range("fluid.density", f.density, 1.0, 1e5, "kg/m^3")?;
        in_range("fluid.viscosity", f.viscosity, 1e-6, 1e3, "Pa s")?;
        for (i, b) in f.body_force.iter().enumerate() {
            finite(&format!("fluid.body_force[{i}]"), *b, "m/s^2")?;
        }
        f.ibm.validate()?;
        Ok(())
    }

    /// `[shear]`, against the boundary.
    fn validate_shear(&self) -> Result<(), ConfigError> {
        let d = &self.domain;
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
        Ok(())
    }

    /// The particle solver's sections.
    fn validate_particles(&self) -> Result<(), ConfigError> {
        let d = &self.domain;
        self.particles.validate(&dem::settings::Space {
            size: d.size,
            y_walls: d.y_boundary == YBoundary::Walls,
        })?;
        self.contact.validate(self.particles.diameter)?;
        self.dlvo.validate()?;
        self.lubrication
            .validate(self.domain.size[0] / self.domain.cells[0] as f64)?;
        Ok(())
    }

    /// What the fluid's grid needs: cubic cells, and with `particles` (the immersed
    /// boundary's spheres) particles at least 3 cells across. Checked where the fluid runs
    /// (a coupled run, and the fluid programs), not by `Config::load`, so that `dem run`
    /// alone takes a config whose grid it never uses.
    pub fn validate_fluid_grid(&self, particles: bool) -> Result<(), ConfigError> {
        let d = &self.domain;
        let spacing = [0, 1, 2].map(|i| d.size[i] / d.cells[i] as f64);
        let (lo, hi) = spacing
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        if hi / lo > 1.0 + 1e-9 {
            return Err(ConfigError::new(
                "domain.cells",
                format!(
                    "the grid must be uniform (cubic cells): spacings are {:.4e}, {:.4e}, {:.4e} m; choose cells proportional to size",
                    spacing[0], spacing[1], spacing[2]
                ),
            ));
        }
        let dx = spacing[0];
        let p = &self.particles;
        if particles && p.diameter / dx < 3.0 {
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
        Ok(())
    }

    /// `[time]`.
    fn validate_time(&self) -> Result<(), ConfigError> {
        let t = &self.time;
        let s = &self.shear;
        if t.until_steady {
            if s.rate <= 0.0 {
                return Err(ConfigError::new(
                    "time.until_steady",
                    "a steady state under shear needs shear.rate > 0",
                ));
            }
            in_range(
                "time.steady_min_strain",
                t.steady_min_strain,
                0.0,
                1e6,
                "(strain)",
            )?;
            // Below 1e-6 the blocking analysis cannot resolve the error of any run that
            // fits the step limits (1e12 samples would be needed for a noise of order 1).
            in_range(
                "time.steady_stderr",
                t.steady_stderr,
                1e-6,
                0.5,
                "(relative)",
            )?;
            in_range(
                "time.steady_check_every_strain",
                t.steady_check_every_strain,
                1e-6,
                1e6,
                "(strain)",
            )?;
        }
        if let ParticleStep::Fixed(dt) = t.dt_particle {
            in_range("time.dt_particle", dt, 1e-15, 1e-3, "s")?;
        }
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
                    "give either time.duration_strain or time.duration, not both (to replace the file's one from the command line, remove it with --unset, e.g. --unset time.duration_strain)",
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
        Ok(())
    }

    /// `[coupling]`.
    fn validate_coupling(&self) -> Result<(), ConfigError> {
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
        in_range(
            "coupling.drag_response",
            cpl.drag_response,
            0.0,
            10.0,
            "(multiples of the Stokes drag 6 pi mu a; 1 is the Stokes coefficient)",
        )?;
        if !lbm
            && cpl.scheme == Scheme::Serial
            && cpl.drag_response == 0.0
            && self.fluid.ibm.overlapping_bands == Overlap::Summed
            && self.particles.motion == Motion::Free
            && self.particle_count() > 1
        {
            return Err(ConfigError::new(
                "coupling.drag_response",
                "0 (a held load) with fluid.ibm.overlapping_bands = \"summed\" is unstable once \
                 particles touch: the summed forcing passes momentum between spheres whose bands \
                 overlap, at the penalty's rate, and a load held over the sub-steps overshoots it \
                 (docs/reliability.md § The fluid step's error); set drag_response > 0 (the \
                 default is 5; 1 is the Stokes coefficient), or overlapping_bands = \"in_turn\" for \
                 the paper's held load",
            ));
        }
        Ok(())
    }

    /// `[output]` and `[rheology]`, and the averaging window against the run's length.
    fn validate_output(&self) -> Result<(), ConfigError> {
        let o = &self.output;
        let s = &self.shear;
        match (o.snapshot_every_strain, o.snapshot_every) {
            (Some(_), Some(_)) => {
                return Err(ConfigError::new(
                    "output.snapshot_every",
                    "give either output.snapshot_every_strain or output.snapshot_every, not both (to replace the file's one from the command line, remove it with --unset)",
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
        if self.time.until_steady && self.time.steady_min_strain >= end {
            return Err(ConfigError::new(
                "time.steady_min_strain",
                format!(
                    "{} is not below the maximum strain of the run ({end}, the duration with time.until_steady): lower it or raise the duration",
                    self.time.steady_min_strain
                ),
            ));
        }
        if self.shear.rate > 0.0 && from >= end {
            return Err(ConfigError::new(
                "time.average_from_strain",
                format!(
                    "{from} is not before the end of the run (strain {end}): the averaging window would be empty; allowed 0 <= average_from_strain < the run's strain: lower it (e.g. --set time.average_from_strain={}) or run longer ({})",
                    end / 2.0,
                    if self.time.duration.is_some() {
                        format!("time.duration above {:e} s", from / self.shear.rate)
                    } else {
                        format!("time.duration_strain above {from}")
                    }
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

    /// The DLVO law's parameters as the particle solver uses them: the `[dlvo]` section's,
    /// with a negligible double layer left out unless `analysis.skip_unneeded = false`
    /// ([`crate::analysis::double_layer`]).
    pub fn dlvo_params(&self) -> dem::DlvoParams {
        dem::DlvoParams {
            skip_negligible_double_layer: self.analysis.skip_unneeded,
            ..self.dlvo.params()
        }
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

/// Removes the dotted `key` from `table` (`--unset KEY`).
fn apply_unset(table: &mut toml::Table, key: &str) -> Result<(), ConfigError> {
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(ConfigError::new(
            key,
            "--unset takes a dotted key path such as particles.volume_fraction",
        ));
    }
    let absent = || {
        ConfigError::new(
            key,
            "--unset: the config file does not set this key, so there is nothing to remove",
        )
    };
    let mut cur = &mut *table;
    for part in &parts[..parts.len() - 1] {
        cur = cur
            .get_mut(*part)
            .and_then(toml::Value::as_table_mut)
            .ok_or_else(absent)?;
    }
    cur.remove(parts[parts.len() - 1]).ok_or_else(absent)?;
    Ok(())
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

    /// Dynamic similarity scales the rate, the DLVO forces, the list speeds and the
    /// durations in seconds by the factor, leaves strains alone, and the scaled scene
    /// asks for no more scaling.
    #[test]
    fn the_simulated_scene_scales_rate_forces_and_seconds() {
        let c = Config::parse(
            "[domain]\nsize = [3e-6, 3e-6, 3e-6]\ncells = [24, 24, 24]\n\
             [fluid]\ndensity = 997.0\nviscosity = 0.89e-3\n\
             [shear]\nrate = 1e3\nsimilarity_factor = 10.0\n\
             [particles]\narrangement = \"list\"\npositions = [[1.5e-6, 1.5e-6, 1.5e-6]]\n\
             velocities = [[1e-5, 0.0, 0.0]]\n\
             [time]\nduration = 1e-3\naverage_from_strain = 0.2\n\
             [output]\nsnapshot_every = 2e-4\n",
            &[],
        )
        .unwrap();
        let s = c.simulated();
        assert_eq!(s.shear.rate, 1e4);
        assert_eq!(s.shear.similarity_factor, 1.0);
        assert_eq!(s.dlvo.force_scale, 10.0);
        assert_eq!(s.time.duration, Some(1e-4));
        assert_eq!(s.output.snapshot_every, Some(2e-5));
        assert_eq!(s.time.average_from_strain, 0.2);
        assert_eq!(s.particles.velocities, vec![[1e-4, 0.0, 0.0]]);
        assert_eq!(s.simulated(), s);
        assert_eq!(Config::default().simulated(), Config::default());
    }

    #[test]
    fn empty_config_gives_table_1_defaults() {
        let c = Config::parse("", &[]).unwrap();
        assert_eq!(c.domain.cells, [40, 40, 40]);
        assert_eq!(c.contact.normal_stiffness, 2000.0);
        assert_eq!(c.fluid.viscosity, 21e-3);
        assert_eq!(c.time.dt_particle, ParticleStep::Fixed(1e-10));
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
    fn particle_too_small_for_grid_is_refused_where_it_meets_the_fluid() {
        let c = Config::parse("[particles]\ndiameter = 0.2e-6\n", &[]).unwrap();
        let e = c.validate_fluid_grid(true).unwrap_err();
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
        let c = Config::parse("[fluid.ibm]\nalpha_samples = 16\n", &[]).unwrap();
        assert_eq!(c.fluid.ibm.alpha_samples, 16);
        // The fluid-side lubrication is refused, naming the particle solver's section.
        for key in ["lubrication = true", "lubrication_cutoff_cells = 1.0"] {
            let e = Config::parse(&format!("[fluid.ibm]\n{key}\n"), &[]).unwrap_err();
            assert!(e.key.starts_with("fluid.ibm.lubrication"), "{e}");
            assert!(e.to_string().contains("[lubrication]"), "{e}");
        }
        let c = Config::parse("[lubrication]\nenabled = true\n", &[]).unwrap();
        assert!(c.lubrication.enabled);
        let e = Config::parse("[fluid.ibm]\nlubricate = true\n", &[]).unwrap_err();
        assert!(e.to_string().contains("lubricate"), "{e}");
    }

    #[test]
    fn resolved_config_round_trips() {
        let c = Config::parse("[time]\nsubcycles = 7\n", &[]).unwrap();
        let again = Config::parse(&c.to_toml(), &[]).unwrap();
        assert_eq!(c, again);
    }

    #[test]
    fn unset_removes_a_file_key_and_refuses_one_it_lacks() {
        let text = "[particles]\nvolume_fraction = 0.2\n";
        let both = Config::parse(text, &["particles.count=10".into()]).unwrap_err();
        assert!(both.to_string().contains("--unset"), "{both}");
        let c = Config::parse_with(
            text,
            &["particles.volume_fraction".into()],
            &["particles.count=10".into()],
        )
        .unwrap();
        assert_eq!(c.particles.count, Some(10));
        assert_eq!(c.particles.volume_fraction, None);
        for absent in ["particles.count", "shear.rate", "particles..x"] {
            let e = Config::parse_with(text, &[absent.into()], &[]).unwrap_err();
            assert_eq!(e.key, absent, "{e}");
        }
    }
}
