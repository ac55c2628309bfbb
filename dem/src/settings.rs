//! The particle solver's sections of the run config: `[particles]`, `[contact]` and
//! `[dlvo]`, with their defaults (the solver's own parameters', Table 1 of the paper) and
//! range checks. `slurry-scene` composes them into the run's config; a new contact or
//! colloidal law adds its keys here.

use serde::{Deserialize, Serialize};
use slurry_kit::settings::{ConfigError, finite, in_range};

use crate::params::{ContactParams, DemParams, DlvoParams};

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

/// `particles.clearance`: the smallest gap a random arrangement leaves between particle
/// surfaces and from the walls.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Clearance {
    /// This gap, m.
    Gap(f64),
    /// [`DEFAULT_CLEARANCE`], or wider where a repulsive double layer at that gap would
    /// push the closest pairs apart fast enough to decide the fluid step (the run plan's
    /// start-up bound): the gap beyond which it no longer does.
    #[default]
    Auto,
}

/// The clearance of a random arrangement unless a repulsion needs more, m: a clearly
/// positive gap (no contact at t = 0), negligible next to the radius.
pub const DEFAULT_CLEARANCE: f64 = 1e-9;

/// In a config: a gap in m or "auto".
impl Serialize for Clearance {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Auto => s.serialize_str("auto"),
            Self::Gap(g) => s.serialize_f64(*g),
        }
    }
}

impl<'de> Deserialize<'de> for Clearance {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Int(i64),
            Float(f64),
            Str(String),
        }
        match Raw::deserialize(d)? {
            Raw::Str(s) if s == "auto" => Ok(Self::Auto),
            Raw::Float(g) => Ok(Self::Gap(g)),
            Raw::Int(g) => Ok(Self::Gap(g as f64)),
            Raw::Str(_) => Err(serde::de::Error::custom(
                "clearance is \"auto\" or a gap in m (the smallest gap a random arrangement leaves)",
            )),
        }
    }
}

/// Whether particles move.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Free motion under all forces.
    Free,
    /// Held in place (verification).
    Fixed,
    /// Moving at their initial velocities and spins (`particles.velocities` and
    /// `angular_velocities` of a `"list"` arrangement) whatever the forces: the fluid's
    /// resistance to a sphere moving at a known speed (verification). Positions advance
    /// by v dt each particle step; no force is integrated.
    Prescribed,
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
    /// Smallest gap the random arrangement leaves between surfaces and from the walls.
    /// Default "auto" ([`Clearance::Auto`]: 1 nm unless a repulsion needs more).
    pub clearance: Clearance,
    /// Seed of the random arrangement. Default 1.
    pub seed: u64,
    /// Free, fixed or prescribed. Default free.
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
            clearance: Clearance::Auto,
            seed: 1,
            motion: Motion::Free,
            drag_closure: DragClosure::None,
        }
    }
}

/// The box the particles are placed in, as their checks need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Space {
    /// Lx, Ly, Lz, m.
    pub size: [f64; 3],
    /// Walls at y = 0 and y = Ly (else periodic in y).
    pub y_walls: bool,
}

impl Particles {
    /// Range checks of every key, and the placement's own limits in the box `space`; the
    /// first problem found is returned.
    pub fn validate(&self, space: &Space) -> Result<(), ConfigError> {
        let p = self;
        in_range("particles.density", p.density, 1.0, 1e5, "kg/m^3")?;
        in_range("particles.diameter", p.diameter, 1e-9, 1e-3, "m")?;
        let min_extent = space.size.iter().cloned().fold(f64::MAX, f64::min);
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
        if p.volume_fraction.is_some() && p.count.is_some() {
            return Err(ConfigError::new(
                "particles.count",
                "give either particles.volume_fraction or particles.count, not both (to replace \
                 the file's one from the command line, remove it with --unset, e.g. --unset \
                 particles.volume_fraction --set particles.count=10)",
            ));
        }
        if let Some(phi) = p.volume_fraction {
            // Random arrangements grow their particles above random sequential addition's
            // reach; aggregates are placed by addition alone, which jams near 0.38.
            let max = match p.arrangement {
                Arrangement::Lattice => 0.5,
                Arrangement::Random => crate::arrangement::RANDOM_MAX_VOLUME_FRACTION,
                _ => crate::arrangement::RSA_MAX_VOLUME_FRACTION,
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
                    let walls = c == 1 && space.y_walls;
                    let (lo, hi) = if walls {
                        (r, space.size[c] - r)
                    } else {
                        (0.0, space.size[c])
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
                        let periodic = !(c == 1 && space.y_walls);
                        if periodic {
                            dd -= space.size[c] * (dd / space.size[c]).round();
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
        if let Clearance::Gap(g) = p.clearance {
            if p.arrangement != Arrangement::Random {
                return Err(ConfigError::new(
                    "particles.clearance",
                    "a gap is only read with particles.arrangement = \"random\" (aggregates \
                     keep their members 1 nm apart); remove it or use \"auto\"",
                ));
            }
            in_range(
                "particles.clearance",
                g,
                0.0,
                0.5 * p.diameter,
                "m (at most a radius; \"auto\" picks it)",
            )?;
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
    /// Rolling stiffness of bonded pairs, N/m (Luding 2008; a relative rotation theta costs
    /// the torque k_r R^2 theta, R the reduced radius). Default 0: none, the paper's law.
    pub rolling_stiffness: f64,
    /// Rolling friction coefficient: the rolling torque is at most mu_r N R (N the bond's
    /// normal load). Default 0; > 0 exactly when `rolling_stiffness` is.
    pub rolling_friction: f64,
    /// Twisting stiffness of bonded pairs, N/m (torque k_o R^2 theta about the normal).
    /// Default 0.
    pub twisting_stiffness: f64,
    /// Twisting friction coefficient (torque at most mu_o N R). Default 0; > 0 exactly when
    /// `twisting_stiffness` is.
    pub twisting_friction: f64,
    /// Gap below which two surfaces count as in contact for the coordination number, m. Default 15 nm (the DLVO clamp gap).
    pub coordination_gap: f64,
}

/// The defaults are the solver's own ([`ContactParams::default`], Table 1).
impl Default for Contact {
    fn default() -> Self {
        let p = ContactParams::default();
        Self {
            normal_stiffness: p.normal_stiffness,
            tangential_stiffness: p.tangential_stiffness,
            normal_restitution: p.normal_restitution,
            tangential_restitution: p.tangential_restitution,
            friction: p.friction,
            rolling_stiffness: p.rolling_stiffness,
            rolling_friction: p.rolling_friction,
            twisting_stiffness: p.twisting_stiffness,
            twisting_friction: p.twisting_friction,
            coordination_gap: DemParams::default().coordination_gap,
        }
    }
}

impl Contact {
    /// Range checks of every key (`diameter` of the particles, m, bounds the coordination
    /// gap); the first problem found is returned.
    pub fn validate(&self, diameter: f64) -> Result<(), ConfigError> {
        let c = self;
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
        for (stiffness, friction, what) in [
            (c.rolling_stiffness, c.rolling_friction, "rolling"),
            (c.twisting_stiffness, c.twisting_friction, "twisting"),
        ] {
            in_range(
                &format!("contact.{what}_stiffness"),
                stiffness,
                0.0,
                1e9,
                "N/m",
            )?;
            in_range(
                &format!("contact.{what}_friction"),
                friction,
                0.0,
                1.0,
                "(dimensionless; the torque limit in units of N R)",
            )?;
            if (stiffness > 0.0) != (friction > 0.0) {
                return Err(ConfigError::new(
                    &format!("contact.{what}_friction"),
                    format!(
                        "{friction}: with contact.{what}_stiffness = {stiffness} N/m it resists \
                         nothing; set both above 0 for {what} resistance, or both to 0 (the \
                         default) for none"
                    ),
                ));
            }
        }
        in_range(
            "contact.coordination_gap",
            c.coordination_gap,
            0.0,
            diameter,
            "m (at most one diameter)",
        )?;
        Ok(())
    }

    /// The contact law's parameters of this section.
    pub fn params(&self) -> ContactParams {
        ContactParams {
            normal_stiffness: self.normal_stiffness,
            tangential_stiffness: self.tangential_stiffness,
            normal_restitution: self.normal_restitution,
            tangential_restitution: self.tangential_restitution,
            friction: self.friction,
            rolling_stiffness: self.rolling_stiffness,
            rolling_friction: self.rolling_friction,
            twisting_stiffness: self.twisting_stiffness,
            twisting_friction: self.twisting_friction,
        }
    }
}

/// `[lubrication]`: the correction for the gaps the fluid grid does not resolve
/// ([`crate::lubrication`]), evaluated by the particle solver at every step. Off by default
/// (the paper has none).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Lubrication {
    /// Whether it acts. Default false.
    pub enabled: bool,
    /// Gap below which the normal squeeze term acts, in fluid cells. Default 2.
    pub normal_activation_cells: f64,
    /// Offset of the gap the grid resolves between a sphere and a wall, in fluid cells: the
    /// immersed boundary gives about the squeeze resistance of a gap wider by this, and the
    /// correction adds the difference. Default 0.45, calibrated against the exact
    /// resistance of a sphere approaching a wall at d/Δ = 4.3 and 6.5
    /// (`docs/validation.md`); `inf` gives the published form (the squeeze term less its
    /// value at the activation gap).
    pub normal_offset_cells: f64,
    /// The same offset between two spheres, in fluid cells. Default 0.25, calibrated against
    /// the exact resistance of two approaching spheres at d/Δ = 4.3 and 6.5 with the summed
    /// forcing of overlapping bands (`fluid.ibm.overlapping_bands`; with `"in_turn"` the
    /// grid resolves less of the gap, and 0.45 fits); `inf`: the published form.
    pub pair_normal_offset_cells: f64,
    /// Gap below which the tangential and rotational terms act, in fluid cells. Default 0.5
    /// (MESA-PD's tangential cut-off).
    pub tangential_activation_cells: f64,
    /// Saturation gap, m: closer surfaces (overlaps included) keep the value at this gap.
    /// Default 15 nm (the DLVO clamp gap of the paper).
    pub min_gap: f64,
    /// Relative change of a pair's gap within which its coefficients are kept from step to
    /// step (re-evaluated from the positions beyond it). Default 2.5e-4; 0 evaluates them
    /// at every step.
    pub gap_tolerance: f64,
}

impl Default for Lubrication {
    fn default() -> Self {
        Self {
            enabled: false,
            normal_activation_cells: 2.0,
            normal_offset_cells: 0.45,
            pair_normal_offset_cells: 0.25,
            tangential_activation_cells: 0.5,
            min_gap: 15e-9,
            gap_tolerance: 2.5e-4,
        }
    }
}

impl Lubrication {
    /// Range checks of every key (`cell`: the fluid grid spacing, m).
    pub fn validate(&self, cell: f64) -> Result<(), ConfigError> {
        for (key, v) in [
            (
                "lubrication.normal_activation_cells",
                self.normal_activation_cells,
            ),
            (
                "lubrication.tangential_activation_cells",
                self.tangential_activation_cells,
            ),
        ] {
            in_range(key, v, 0.01, 10.0, "cells")?;
        }
        for (key, v) in [
            ("lubrication.normal_offset_cells", self.normal_offset_cells),
            (
                "lubrication.pair_normal_offset_cells",
                self.pair_normal_offset_cells,
            ),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(ConfigError::new(
                    key,
                    format!("{v}: allowed > 0 (cells; inf for the published form)"),
                ));
            }
        }
        in_range("lubrication.min_gap", self.min_gap, 1e-12, 1e-6, "m")?;
        if !(0.0..=0.1).contains(&self.gap_tolerance) {
            return Err(ConfigError::new(
                "lubrication.gap_tolerance",
                format!(
                    "{}: allowed 0 ..= 0.1 (a relative gap change; 0 evaluates every step)",
                    self.gap_tolerance
                ),
            ));
        }
        let smallest = self
            .normal_activation_cells
            .min(self.tangential_activation_cells)
            * cell;
        if self.enabled && self.min_gap >= smallest {
            return Err(ConfigError::new(
                "lubrication.min_gap",
                format!(
                    "{:e} m is not below the activation gaps ({:e} m and {:e} m at the grid \
                     spacing {cell:e} m): nothing would act; allowed below {smallest:e} m",
                    self.min_gap,
                    self.normal_activation_cells * cell,
                    self.tangential_activation_cells * cell
                ),
            ));
        }
        Ok(())
    }

    /// The solver's parameters with fluid viscosity `viscosity` (Pa s) on a grid of spacing
    /// `cell` (m), or None when off.
    pub fn params(&self, viscosity: f64, cell: f64) -> Option<crate::LubricationParams> {
        self.enabled.then_some(crate::LubricationParams {
            viscosity,
            normal_activation_gap: self.normal_activation_cells * cell,
            normal_offset: self.normal_offset_cells * cell,
            pair_normal_offset: self.pair_normal_offset_cells * cell,
            tangential_activation_gap: self.tangential_activation_cells * cell,
            min_gap: self.min_gap,
            gap_tolerance: self.gap_tolerance,
        })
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
    /// Factor on both forces (and energies). Default 1. Dynamic similarity
    /// (`shear.similarity_factor`) sets it in the scene the solvers run; by hand it scales
    /// the surface forces of a model study.
    pub force_scale: f64,
    /// Particle steps between evaluations of the forces, which then act as the impulse of
    /// the interval (multiple time stepping, [`crate::DlvoInterval`]): an integer >= 1 or
    /// "auto", the largest the DLVO stiffness and a third of the contact period allow.
    /// Default 1 (every step, the paper's scheme).
    pub evaluate_every: crate::DlvoInterval,
}

/// The defaults are the solver's own ([`DlvoParams::default`], Table 1), on.
impl Default for Dlvo {
    fn default() -> Self {
        let p = DlvoParams::default();
        Self {
            enabled: true,
            hamaker: p.hamaker,
            zeta_potential: p.zeta_potential,
            ionic_strength: p.ionic_strength,
            relative_permittivity: p.relative_permittivity,
            temperature: p.temperature,
            valence: p.valence,
            min_gap: p.min_gap,
            cutoff_tolerance: p.cutoff_tolerance,
            force_scale: p.force_scale,
            evaluate_every: crate::DlvoInterval::default(),
        }
    }
}

impl Dlvo {
    /// Range checks of every key; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let v = self;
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
        in_range("dlvo.force_scale", v.force_scale, 1e-6, 1e6, "(a factor)")?;
        Ok(())
    }

    /// The DLVO law's parameters of this section.
    pub fn params(&self) -> DlvoParams {
        DlvoParams {
            hamaker: self.hamaker,
            zeta_potential: self.zeta_potential,
            ionic_strength: self.ionic_strength,
            relative_permittivity: self.relative_permittivity,
            temperature: self.temperature,
            valence: self.valence,
            min_gap: self.min_gap,
            cutoff_tolerance: self.cutoff_tolerance,
            force_scale: self.force_scale,
            skip_negligible_double_layer: true,
        }
    }
}
