//! The one parameters struct of the particle solver, with defaults (paper Table 1) and why.

use crate::error::{DemError, check};

/// Contact law parameters (Cundall & Strack 1979 linear spring-dashpot; paper Table 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactParams {
    /// Normal spring stiffness kn, N/m. Default 2000 (Table 1).
    pub normal_stiffness: f64,
    /// Tangential spring stiffness kt, N/m. Default 1 (Table 1).
    pub tangential_stiffness: f64,
    /// Normal restitution coefficient e_n in (0, 1]. Default 1 (Table 1: elastic). Sets the
    /// normal dashpot: eta_n = 2 beta(e_n) sqrt(m* kn), beta(e) = -ln e / sqrt(pi^2 + ln^2 e),
    /// which makes the rebound/impact normal velocity ratio of an isolated contact exactly e_n.
    pub normal_restitution: f64,
    /// Tangential restitution coefficient e_t in (0, 1]. Default 0.1 (Table 1). It enters the
    /// same way as e_n, on the tangential oscillator: eta_t = 2 beta(e_t) sqrt(m_t kt), with the
    /// tangential effective mass 1/m_t = 1/m_i + 1/m_j + r_i^2/I_i + r_j^2/I_j (for a wall the
    /// wall terms vanish). So in a sticking contact the tangential velocity of the contact point
    /// reverses with ratio e_t over one half-period of the tangential oscillator.
    pub tangential_restitution: f64,
    /// Coulomb friction coefficient mu >= 0. Default 0.1 (Table 1). |F_t| <= mu |F_n|.
    pub friction: f64,
    /// Rolling stiffness k_r of bonded pairs, N/m, on the rolling displacement (a relative
    /// rotation angle theta costs the torque k_r R^2 theta, R the reduced radius). Default 0:
    /// no rolling resistance (the paper's law). See [`crate::rolling`].
    pub rolling_stiffness: f64,
    /// Rolling friction coefficient mu_r >= 0: the rolling torque is at most mu_r N R, N the
    /// bond's normal load. Default 0.
    pub rolling_friction: f64,
    /// Twisting stiffness k_o of bonded pairs, N/m (torque k_o R^2 theta about the normal).
    /// Default 0.
    pub twisting_stiffness: f64,
    /// Twisting friction coefficient mu_o >= 0 (torque at most mu_o N R). Default 0.
    pub twisting_friction: f64,
}

impl Default for ContactParams {
    fn default() -> Self {
        Self {
            normal_stiffness: 2000.0,
            tangential_stiffness: 1.0,
            normal_restitution: 1.0,
            tangential_restitution: 0.1,
            friction: 0.1,
            rolling_stiffness: 0.0,
            rolling_friction: 0.0,
            twisting_stiffness: 0.0,
            twisting_friction: 0.0,
        }
    }
}

/// DLVO parameters (paper eqs. 1 and 2; defaults: ethylene glycol, silica, Table 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DlvoParams {
    /// Hamaker constant A_H, J. Default 1.19e-22 (Table 1, ethylene glycol; water 1.42e-20).
    /// Both are the paper's seed values, not confirmed by an independent source (see
    /// `shared/reference/dlvo_silica_reference.txt`).
    pub hamaker: f64,
    /// Zeta potential zeta_0 used as surface potential, V. Default -0.1 (dispersed case).
    pub zeta_potential: f64,
    /// Ionic strength I of a symmetric z:z electrolyte, mol/L. Default 1e-3. The salt
    /// concentration is c = I / z^2 and the bulk ion number density n_inf = 1000 N_A c, m^-3.
    pub ionic_strength: f64,
    /// Relative permittivity of the liquid. Default 37.7 (ethylene glycol at 25 C; water 78.4).
    pub relative_permittivity: f64,
    /// Temperature T, K. Default 298.
    pub temperature: f64,
    /// Ion valence z >= 1. Default 1.
    pub valence: u32,
    /// Smallest gap used in the DLVO formulas, m: h is clamped to at least this. Default 15e-9
    /// (the paper: "the distance between the particles is limited to 15 nm").
    pub min_gap: f64,
    /// Relative tolerance defining the DLVO cutoff gap: beyond the cutoff, |F_vdW| + |F_edl| is
    /// below `cutoff_tolerance` times its value at `min_gap` (its largest value). Default 1e-3:
    /// the truncated force is then 0.1 % of the strongest DLVO force, well below the accuracy of
    /// the DLVO model itself.
    pub cutoff_tolerance: f64,
    /// Factor on both DLVO forces (and energies), > 0. Default 1. Dynamic similarity runs
    /// a scene at a higher shear rate with its surface forces scaled by the same factor,
    /// which keeps the Mason number (the scene's `shear.similarity_factor`).
    pub force_scale: f64,
    /// Leaves the double-layer force out where it is negligible: where at every gap from
    /// the clamp gap on it is below `cutoff_tolerance` times the van der Waals force at
    /// that gap ([`crate::Dlvo::double_layer_share`]), the relative error the cutoff
    /// already makes. Default true; the scene's `analysis.skip_unneeded` sets it.
    pub skip_negligible_double_layer: bool,
}

impl Default for DlvoParams {
    fn default() -> Self {
        Self {
            hamaker: 1.19e-22,
            zeta_potential: -0.1,
            ionic_strength: 1e-3,
            relative_permittivity: 37.7,
            temperature: 298.0,
            valence: 1,
            min_gap: 15e-9,
            cutoff_tolerance: 1e-3,
            force_scale: 1.0,
            skip_negligible_double_layer: true,
        }
    }
}

/// Optional Stokes-drag closure in the imposed linear shear flow u = (shear_rate (y - Ly/2), 0, 0).
///
/// This is an APPROXIMATION (isolated sphere in unbounded Stokes flow, no hydrodynamic
/// interactions, no lubrication): drag F = 6 pi mu a (u(y) - v) and torque
/// T = 8 pi mu a^3 (Omega - omega) with Omega = (0, 0, -shear_rate / 2). It exists only so that a
/// particles-only run can be sheared without the fluid solver; the coupled run leaves it off.
/// With walls, set the wall velocities to [`DemParams::couette_wall_velocity`] of the same rate
/// so flow and walls agree. With periodic y there are no Lees-Edwards images: u(y) jumps at the
/// y boundary, so use shear with walls (periodic y is for shear-free collision scenes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StokesDrag {
    /// Fluid dynamic viscosity mu, Pa s (ethylene glycol 21e-3, Table 1).
    pub viscosity: f64,
    /// Shear rate of the imposed flow, 1/s (0 gives a quiescent fluid).
    pub shear_rate: f64,
}

/// The lubrication correction for gaps the fluid grid does not resolve ([`crate::lubrication`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LubricationParams {
    /// Fluid dynamic viscosity mu, Pa s.
    pub viscosity: f64,
    /// Gap below which the normal squeeze term acts, m (a few grid spacings: where the
    /// grid's share of the squeeze film stops resolving it).
    pub normal_activation_gap: f64,
    /// Offset δ of the gap the grid resolves, m: the immersed boundary gives about the
    /// squeeze resistance of a gap h + δ, so the correction adds that of h less that of
    /// h + δ (an infinite offset gives the published form, the squeeze term less its value
    /// at the activation gap alone). Between a sphere and a wall.
    pub normal_offset: f64,
    /// The same offset between two spheres, m (the forcing of the points in both spheres'
    /// bands resolves more of their gap than the grid does next to a wall).
    pub pair_normal_offset: f64,
    /// Gap below which the tangential and rotational terms act, m.
    pub tangential_activation_gap: f64,
    /// Saturation gap, m: below it (overlaps included) the terms keep their value at this gap.
    pub min_gap: f64,
    /// Relative change of a pair's gap within which its coefficients are kept from step to
    /// step (`crate::lubrication_pairs`); 0 evaluates them every step (the plain path).
    pub gap_tolerance: f64,
}

/// All parameters of the particle solver.
#[derive(Debug, Clone, PartialEq)]
pub struct DemParams {
    /// Domain size (Lx, Ly, Lz), m: x flow (periodic), y wall-normal, z span (periodic).
    /// Default 5e-6 m cube (Table 1, dispersion case).
    pub domain: [f64; 3],
    /// true: walls at y = 0 and y = Ly; false: periodic y. Default true (plane Couette cell).
    pub y_walls: bool,
    /// x-velocity of the wall at y = 0 and of the wall at y = Ly, m/s. Default [0, 0]; a shear
    /// run sets [-U/2, +U/2] with U = shear_rate Ly (see [`DemParams::couette_wall_velocity`]).
    pub wall_velocity: [f64; 2],
    /// Particle time step dt_p, s. Default 1e-10 (Table 1).
    pub dt: f64,
    /// Contact law.
    pub contact: ContactParams,
    /// DLVO forces; `None` switches them off. Default on, with [`DlvoParams::default`].
    pub dlvo: Option<DlvoParams>,
    /// Gap below which two surfaces count as "in contact" for the coordination number, m.
    /// Default 15e-9 = the paper's DLVO clamp: closer than that the paper freezes the DLVO
    /// forces, i.e. treats the surfaces as touching (primary minimum); a geometric-overlap
    /// criterion alone would miss pairs held at the clamp distance.
    pub coordination_gap: f64,
    /// Lubrication correction evaluated at every step with the step's velocities; `None`
    /// (default): none, the paper's model.
    pub lubrication: Option<LubricationParams>,
    /// Optional approximate Stokes-drag closure; `None` (default): no hydrodynamic force at all
    /// (the coupler supplies it through [`crate::DemSolver::set_external_load`]).
    pub stokes_drag: Option<StokesDrag>,
    /// Verlet skin of the neighbour list, m. Default 50e-9 (0.1 particle diameter of the 0.54 um
    /// spheres): large next to the displacement per step (~1e-11 m at 0.1 m/s, so rebuilds are
    /// rare) and small next to the cell size (few extra candidate pairs).
    pub neighbour_skin: f64,
    /// Safety factor (0, 1] applied to the linear stability limit of velocity Verlet when
    /// checking dt. Default 0.5: the paper's dt = 1e-10 s passes for 0.54 um silica
    /// (limit 2.3e-10 s), while a step at the edge of instability is refused.
    pub dt_safety: f64,
    /// Skip the time-step check of [`crate::DemSolver::new`] (a step above the stability
    /// bound is taken as given): only for the time-step bounds study. Default false.
    pub unguarded_time_step: bool,
    /// Whether the angular velocities are integrated. `false` when nothing can exert a
    /// torque (frictionless contacts, no fluid): every force is then central and the
    /// angular velocities stay as they are, exactly. Default true.
    pub rotation: bool,
    /// Whether pairs are searched and their forces evaluated. `false` when no pair exists
    /// (one particle). Default true.
    pub contact_search: bool,
    /// How often the DLVO forces are evaluated. Default every step (the paper's scheme).
    pub dlvo_every: DlvoInterval,
}

/// How often the DLVO forces (pairs and walls) are evaluated ([`DemParams::dlvo_every`]).
///
/// Every `k` steps they act as an impulse `k dt F` split over the two half kicks at that
/// step, the contacts, the load and the lubrication every step: the impulse form of
/// multiple time stepping (r-RESPA; Tuckerman, Berne & Martyna 1992, J. Chem. Phys. 97,
/// 1990), symplectic and time-reversible like velocity Verlet itself. It is accurate where
/// the DLVO force changes little over `k dt`: on Table 1's agglomerated water scene its
/// stiffness period at the clamp gap is about a thousand contact periods long (1.5e-6 s
/// against 1.4e-9 s), and at gaps below the clamp, where the contact spring acts, the
/// force is constant. The solver takes `k dt` within the DLVO stiffness's
/// velocity Verlet bound (times the safety factor) and within a third of the contact
/// period, below the first resonance of impulse multiple time stepping at half the fast
/// period (Biesiadecki & Skeel 1993, J. Comput. Phys. 109, 318)
/// ([`crate::StabilityReport::max_dlvo_interval`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DlvoInterval {
    /// Every this many steps (>= 1; 1: every step).
    Steps(u32),
    /// The largest interval the bounds above allow ([`crate::StabilityReport`]).
    Auto,
}

impl Default for DlvoInterval {
    fn default() -> Self {
        Self::Steps(1)
    }
}

/// In a config: an integer >= 1 or "auto".
impl serde::Serialize for DlvoInterval {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Auto => s.serialize_str("auto"),
            Self::Steps(k) => s.serialize_u32(*k),
        }
    }
}

impl<'de> serde::Deserialize<'de> for DlvoInterval {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(untagged)]
        enum Raw {
            Int(i64),
            Float(#[allow(dead_code)] f64),
            Str(String),
        }
        match Raw::deserialize(d)? {
            Raw::Str(s) if s == "auto" => Ok(Self::Auto),
            Raw::Int(k) if (1..=i64::from(u32::MAX)).contains(&k) => Ok(Self::Steps(k as u32)),
            Raw::Float(_) | Raw::Int(_) | Raw::Str(_) => Err(serde::de::Error::custom(
                "evaluate_every is \"auto\" or an integer >= 1 (particle steps between DLVO evaluations)",
            )),
        }
    }
}

impl Default for DemParams {
    fn default() -> Self {
        Self {
            domain: [5e-6, 5e-6, 5e-6],
            y_walls: true,
            wall_velocity: [0.0, 0.0],
            dt: 1e-10,
            contact: ContactParams::default(),
            dlvo: Some(DlvoParams::default()),
            coordination_gap: 15e-9,
            stokes_drag: None,
            lubrication: None,
            neighbour_skin: 50e-9,
            dt_safety: 0.5,
            unguarded_time_step: false,
            rotation: true,
            contact_search: true,
            dlvo_every: DlvoInterval::default(),
        }
    }
}

impl DemParams {
    /// Wall velocities [-U/2, +U/2] with U = shear_rate Ly, m/s (plane Couette cell).
    pub fn couette_wall_velocity(&self, shear_rate: f64) -> [f64; 2] {
        let u = shear_rate * self.domain[1];
        [-0.5 * u, 0.5 * u]
    }

    /// Checks every value against its allowed range.
    pub fn validate(&self) -> Result<(), DemError> {
        for (k, &l) in self.domain.iter().enumerate() {
            check(
                l.is_finite() && l > 0.0,
                &format!("domain[{k}]"),
                l,
                "a finite length > 0 m",
            )?;
        }
        for (k, &u) in self.wall_velocity.iter().enumerate() {
            check(
                u.is_finite(),
                &format!("wall_velocity[{k}]"),
                u,
                "finite m/s",
            )?;
        }
        check(
            self.dt.is_finite() && self.dt > 0.0,
            "dt",
            self.dt,
            "a finite time step > 0 s",
        )?;
        let c = &self.contact;
        check(
            c.normal_stiffness.is_finite() && c.normal_stiffness > 0.0,
            "contact.normal_stiffness",
            c.normal_stiffness,
            "> 0 N/m",
        )?;
        check(
            c.tangential_stiffness.is_finite() && c.tangential_stiffness >= 0.0,
            "contact.tangential_stiffness",
            c.tangential_stiffness,
            ">= 0 N/m",
        )?;
        check(
            c.normal_restitution > 0.0 && c.normal_restitution <= 1.0,
            "contact.normal_restitution",
            c.normal_restitution,
            "0 < e_n <= 1",
        )?;
        check(
            c.tangential_restitution > 0.0 && c.tangential_restitution <= 1.0,
            "contact.tangential_restitution",
            c.tangential_restitution,
            "0 < e_t <= 1",
        )?;
        check(
            c.friction.is_finite() && c.friction >= 0.0,
            "contact.friction",
            c.friction,
            "a finite coefficient >= 0",
        )?;
        for (stiffness, friction, what) in [
            (c.rolling_stiffness, c.rolling_friction, "rolling"),
            (c.twisting_stiffness, c.twisting_friction, "twisting"),
        ] {
            check(
                stiffness.is_finite() && stiffness >= 0.0,
                &format!("contact.{what}_stiffness"),
                stiffness,
                ">= 0 N/m",
            )?;
            check(
                friction.is_finite() && friction >= 0.0,
                &format!("contact.{what}_friction"),
                friction,
                "a finite coefficient >= 0",
            )?;
            // A spring without a slider limit (or a limit without a spring) resists nothing.
            check(
                (stiffness > 0.0) == (friction > 0.0),
                &format!("contact.{what}_friction"),
                friction,
                &format!(
                    "> 0 together with contact.{what}_stiffness (now {stiffness:e} N/m): \
                     set both, or neither for no {what} resistance"
                ),
            )?;
        }
        if let Some(l) = &self.lubrication {
            check(
                l.viscosity.is_finite() && l.viscosity > 0.0,
                "lubrication.viscosity",
                l.viscosity,
                "> 0 Pa s",
            )?;
            check(
                l.min_gap.is_finite() && l.min_gap > 0.0,
                "lubrication.min_gap",
                l.min_gap,
                "> 0 m",
            )?;
            check(
                l.normal_offset > 0.0,
                "lubrication.normal_offset",
                l.normal_offset,
                "> 0 m (infinite: the published form)",
            )?;
            check(
                l.pair_normal_offset > 0.0,
                "lubrication.pair_normal_offset",
                l.pair_normal_offset,
                "> 0 m (infinite: the published form)",
            )?;
            check(
                (0.0..=0.1).contains(&l.gap_tolerance),
                "lubrication.gap_tolerance",
                l.gap_tolerance,
                "0 ..= 0.1 (0: evaluated every step)",
            )?;
            for (gap, what) in [
                (l.normal_activation_gap, "lubrication.normal_activation_gap"),
                (
                    l.tangential_activation_gap,
                    "lubrication.tangential_activation_gap",
                ),
            ] {
                check(
                    gap.is_finite() && gap > l.min_gap,
                    what,
                    gap,
                    &format!(
                        "a gap above the saturation gap lubrication.min_gap = {:e} m (below it nothing acts)",
                        l.min_gap
                    ),
                )?;
            }
        }
        if let Some(d) = &self.dlvo {
            check(
                d.force_scale.is_finite() && d.force_scale > 0.0,
                "dlvo.force_scale",
                d.force_scale,
                "a finite factor > 0",
            )?;
            check(
                d.hamaker.is_finite() && d.hamaker >= 0.0,
                "dlvo.hamaker",
                d.hamaker,
                ">= 0 J",
            )?;
            check(
                d.zeta_potential.is_finite() && d.zeta_potential.abs() <= 1.0,
                "dlvo.zeta_potential",
                d.zeta_potential,
                "|zeta| <= 1 V",
            )?;
            check(
                d.ionic_strength.is_finite() && d.ionic_strength > 0.0,
                "dlvo.ionic_strength",
                d.ionic_strength,
                "> 0 mol/L",
            )?;
            check(
                d.relative_permittivity.is_finite() && d.relative_permittivity >= 1.0,
                "dlvo.relative_permittivity",
                d.relative_permittivity,
                ">= 1",
            )?;
            check(
                d.temperature.is_finite() && d.temperature > 0.0,
                "dlvo.temperature",
                d.temperature,
                "> 0 K",
            )?;
            check(
                d.valence >= 1,
                "dlvo.valence",
                d.valence as f64,
                "an integer >= 1",
            )?;
            check(
                d.min_gap.is_finite() && d.min_gap > 0.0,
                "dlvo.min_gap",
                d.min_gap,
                "> 0 m (the paper uses 15e-9)",
            )?;
            check(
                d.cutoff_tolerance > 0.0 && d.cutoff_tolerance < 1.0,
                "dlvo.cutoff_tolerance",
                d.cutoff_tolerance,
                "0 < tolerance < 1",
            )?;
        }
        check(
            self.coordination_gap.is_finite() && self.coordination_gap >= 0.0,
            "coordination_gap",
            self.coordination_gap,
            ">= 0 m",
        )?;
        if let Some(s) = &self.stokes_drag {
            check(
                s.viscosity.is_finite() && s.viscosity > 0.0,
                "stokes_drag.viscosity",
                s.viscosity,
                "> 0 Pa s",
            )?;
            check(
                s.shear_rate.is_finite(),
                "stokes_drag.shear_rate",
                s.shear_rate,
                "finite 1/s",
            )?;
        }
        check(
            self.neighbour_skin.is_finite() && self.neighbour_skin > 0.0,
            "neighbour_skin",
            self.neighbour_skin,
            "> 0 m",
        )?;
        if let DlvoInterval::Steps(k) = self.dlvo_every {
            check(
                k >= 1,
                "dlvo.evaluate_every",
                k as f64,
                "an integer >= 1 (particle steps)",
            )?;
        }
        check(
            self.dt_safety > 0.0 && self.dt_safety <= 1.0,
            "dt_safety",
            self.dt_safety,
            "0 < safety <= 1",
        )?;
        Ok(())
    }
}
