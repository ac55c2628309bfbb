//! The fluid solver's settings in the run config: the viscous scheme and the advective
//! term of `[fluid]`, and `[fluid.ibm]`. Their defaults are the solver's own parameters'
//! ([`IbmParams::default`]); `slurry-scene` composes them into the run's config, beside the
//! fluid's material properties, which every role reads.

use serde::{Deserialize, Serialize};
use slurry_kit::settings::{ConfigError, in_range};

use crate::{IbmParams, OverlappingBands, ViscousScheme};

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
    /// Decided by the scene analysis from the Reynolds number (the scene analysis, `slurry_scene::analysis::advection`).
    Auto,
    /// Always computed.
    On,
    /// Never computed: Stokes mode, an approximation (the Navier-Stokes equations without
    /// their inertial term).
    Off,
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
    /// How a point in several spheres' bands is forced: `summed` (their penalty rates add
    /// up, independent of order and step; the default) or `in_turn` (one sphere after the
    /// other). Docs: `fluid/src/kajishima2001_ibm.rs`, "Overlapping bands".
    pub overlapping_bands: Overlap,
    /// A sphere's band (its solid fractions) is computed again once the sphere (with
    /// `band_lead` the point it leads) has moved this many cells from where it was last
    /// computed; until then the forcing sees its surface where the band was computed
    /// (`fluid/src/kajishima2001_ibm.rs`, "Kept bands"). 0: every band at every step.
    /// Default 0.05.
    pub band_refresh_cells: f64,
    /// With kept bands: each band computed half the refresh distance ahead of its sphere
    /// along its velocity, so that the sphere passes through the body the fluid sees
    /// instead of trailing it (`fluid/src/kajishima2001_ibm.rs`, "Kept bands"). Default
    /// true.
    pub band_lead: bool,
    /// Refused: the lubrication correction is the particle solver's, `[lubrication]`
    /// (evaluated at every particle step with that step's velocities, with tangential and
    /// rotational terms), no longer a load the fluid holds over the sub-steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lubrication: Option<bool>,
    /// Refused, as `lubrication`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lubrication_cutoff_cells: Option<f64>,
}

/// The defaults are the solver's own ([`IbmParams::default`]).
impl Default for Ibm {
    fn default() -> Self {
        let p = IbmParams::default();
        Self {
            alpha_samples: p.samples as u32,
            reference_diffusion_number: p.reference_diffusion_number.unwrap_or(0.0),
            overlapping_bands: p.overlapping_bands.into(),
            band_refresh_cells: p.band_refresh_cells,
            band_lead: p.band_lead,
            lubrication: None,
            lubrication_cutoff_cells: None,
        }
    }
}

impl Ibm {
    /// Range checks of every key; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(1..=64).contains(&self.alpha_samples) {
            return Err(ConfigError::new(
                "fluid.ibm.alpha_samples",
                format!(
                    "{}: allowed 1 ..= 64 sub-samples per cell direction",
                    self.alpha_samples
                ),
            ));
        }
        in_range(
            "fluid.ibm.reference_diffusion_number",
            self.reference_diffusion_number,
            0.0,
            10.0,
            "(0 = off)",
        )?;
        in_range(
            "fluid.ibm.band_refresh_cells",
            self.band_refresh_cells,
            0.0,
            0.5,
            "cells (0 = every band at every step)",
        )?;
        for (key, set) in [
            ("fluid.ibm.lubrication", self.lubrication.is_some()),
            (
                "fluid.ibm.lubrication_cutoff_cells",
                self.lubrication_cutoff_cells.is_some(),
            ),
        ] {
            if set {
                return Err(ConfigError::new(
                    key,
                    "the fluid no longer corrects lubrication (its load was held over the \
                     particle sub-steps and went unstable at small gaps): the particle solver \
                     does, at every sub-step, with tangential and rotational terms; remove \
                     this key and set `[lubrication]` enabled = true (activation gaps \
                     lubrication.normal_activation_cells and tangential_activation_cells, \
                     saturation lubrication.min_gap; docs/config.md)",
                ));
            }
        }
        Ok(())
    }

    /// The immersed boundary's parameters of this section.
    pub fn params(&self) -> IbmParams {
        IbmParams {
            samples: self.alpha_samples as usize,
            reference_diffusion_number: (self.reference_diffusion_number > 0.0)
                .then_some(self.reference_diffusion_number),
            overlapping_bands: self.overlapping_bands.into(),
            band_refresh_cells: self.band_refresh_cells,
            band_lead: self.band_lead,
        }
    }
}

/// `fluid.ibm.overlapping_bands`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Overlap {
    /// The spheres' penalty rates summed in one implicit penalty.
    Summed,
    /// One sphere after the other, in index order.
    InTurn,
}

impl From<OverlappingBands> for Overlap {
    fn from(o: OverlappingBands) -> Self {
        match o {
            OverlappingBands::Summed => Self::Summed,
            OverlappingBands::InTurn => Self::InTurn,
        }
    }
}

impl From<Overlap> for OverlappingBands {
    fn from(o: Overlap) -> Self {
        match o {
            Overlap::Summed => Self::Summed,
            Overlap::InTurn => Self::InTurn,
        }
    }
}

impl From<ViscousScheme> for Viscous {
    fn from(scheme: ViscousScheme) -> Self {
        match scheme {
            ViscousScheme::CrankNicolson => Self::CrankNicolson,
            ViscousScheme::AdamsBashforth2 => Self::AdamsBashforth2,
        }
    }
}

impl Viscous {
    /// The solver's scheme of this setting.
    pub fn scheme(self) -> ViscousScheme {
        match self {
            Self::CrankNicolson => ViscousScheme::CrankNicolson,
            Self::AdamsBashforth2 => ViscousScheme::AdamsBashforth2,
        }
    }
}
