//! DLVO surface forces: van der Waals (paper eq. 1) and electric double layer (eq. 2), sphere-sphere and sphere-plate.
//!
//! Paper eqs. (1), (2) for two equal spheres of radius r at surface gap h:
//!   F_vdW = -A r / (12 h^2),
//!   F_edl = 64 pi k T r n_inf tanh^2(z e zeta / 4kT) exp(-kappa h) / kappa,
//! with h clamped to at least `min_gap` (15 nm). For unequal radii these are written with the
//! Derjaguin reduced radius R = r_i r_j / (r_i + r_j) (= r/2 for equal spheres), as in
//! `shared/reference/dlvo_silica_reference.txt` items 2 and 3:
//!   F_vdW = -A R / (6 h^2),   F_edl = 128 pi k T R n_inf gamma^2 exp(-kappa h) / kappa,
//! and the sphere-plate forms follow with R = r (Derjaguin, plate = sphere of infinite radius).
//! Energies (F = -dV/dh): V_vdW = -A R / (6 h), V_edl = 128 pi k T R n_inf gamma^2 exp(-kappa h)/kappa^2.
//! Positive force = repulsive (pushes the surfaces apart).

use crate::crew::{Crew, wait_until};
use crate::params::DlvoParams;
use std::f64::consts::PI;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Boltzmann constant, J/K (CODATA 2018, exact).
pub const BOLTZMANN: f64 = 1.380649e-23;
/// Elementary charge, C (CODATA 2018, exact).
pub const ELEMENTARY_CHARGE: f64 = 1.602176634e-19;
/// Vacuum permittivity, F/m (CODATA 2018).
pub const VACUUM_PERMITTIVITY: f64 = 8.8541878128e-12;
/// Avogadro constant, 1/mol (CODATA 2018, exact).
pub const AVOGADRO: f64 = 6.02214076e23;

/// Precomputed DLVO model: everything that does not depend on the gap or the radii.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dlvo {
    /// Hamaker constant times the force scale ([`DlvoParams::force_scale`]), J.
    pub hamaker: f64,
    /// Inverse Debye length kappa, 1/m.
    pub kappa: f64,
    /// Bulk number density of each ion species n_inf, 1/m^3.
    pub n_inf: f64,
    /// gamma = tanh(z e zeta / 4kT), dimensionless.
    pub gamma: f64,
    /// Thermal energy k T, J.
    pub kt: f64,
    /// Clamp gap, m.
    pub min_gap: f64,
    /// EDL force per unit reduced radius at zero gap, 128 pi kT n_inf gamma^2 / kappa, N/m.
    edl_prefactor: f64,
    /// Cutoff gap beyond which the DLVO force is neglected, m.
    pub cutoff_gap: f64,
    /// Whether the double-layer force is computed: false where it is negligible next to
    /// the van der Waals force ([`DlvoParams::skip_negligible_double_layer`]).
    pub double_layer: bool,
}

impl Dlvo {
    /// Builds the model from parameters (validated by [`crate::DemParams::validate`]).
    pub fn new(p: &DlvoParams) -> Self {
        let kt = BOLTZMANN * p.temperature;
        let z = p.valence as f64;
        let c = p.ionic_strength / (z * z); // mol/L of the z:z salt
        let n_inf = 1000.0 * AVOGADRO * c;
        let e = ELEMENTARY_CHARGE;
        // kappa^2 = 2 n_inf z^2 e^2 / (eps0 eps_r k T) (reference item 1).
        let kappa = (2.0 * n_inf * z * z * e * e
            / (VACUUM_PERMITTIVITY * p.relative_permittivity * kt))
            .sqrt();
        let gamma = (z * e * p.zeta_potential / (4.0 * kt)).tanh();
        // Both forces scale alike, so the cutoff (a relative tolerance) does not change.
        let edl_prefactor = p.force_scale * 128.0 * PI * kt * n_inf * gamma * gamma / kappa;
        let mut m = Self {
            hamaker: p.force_scale * p.hamaker,
            kappa,
            n_inf,
            gamma,
            kt,
            min_gap: p.min_gap,
            edl_prefactor,
            cutoff_gap: f64::INFINITY,
            double_layer: true,
        };
        m.cutoff_gap = m.cutoff_for(p.cutoff_tolerance);
        m.double_layer =
            !(p.skip_negligible_double_layer && m.double_layer_share() < p.cutoff_tolerance);
        m
    }

    /// Largest ratio of the double-layer force to the van der Waals force over the gaps
    /// h >= min_gap (infinite without van der Waals). The ratio, `6 h^2 edl(0) exp(-kappa h)
    /// / A`, peaks at kappa h = 2, so the largest is at h = max(min_gap, 2 / kappa).
    pub fn double_layer_share(&self) -> f64 {
        let h = self.min_gap.max(2.0 / self.kappa);
        let edl = self.edl_force_unclamped(h, 1.0);
        let vdw = self.vdw_force_unclamped(h, 1.0).abs();
        if edl == 0.0 { 0.0 } else { edl / vdw }
    }

    /// Debye length 1/kappa, m.
    pub fn debye_length(&self) -> f64 {
        1.0 / self.kappa
    }

    /// Unclamped van der Waals force at gap `h` (m) for reduced radius `r_red` (m), N (< 0).
    #[inline]
    pub fn vdw_force_unclamped(&self, h: f64, r_red: f64) -> f64 {
        -self.hamaker * r_red / (6.0 * h * h)
    }

    /// Unclamped double-layer force at gap `h` (m) for reduced radius `r_red` (m), N (>= 0).
    #[inline]
    pub fn edl_force_unclamped(&self, h: f64, r_red: f64) -> f64 {
        self.edl_prefactor * r_red * (-self.kappa * h).exp()
    }

    /// Unclamped van der Waals energy, J.
    pub fn vdw_energy_unclamped(&self, h: f64, r_red: f64) -> f64 {
        -self.hamaker * r_red / (6.0 * h)
    }

    /// Unclamped double-layer energy, J.
    pub fn edl_energy_unclamped(&self, h: f64, r_red: f64) -> f64 {
        self.edl_prefactor * r_red * (-self.kappa * h).exp() / self.kappa
    }

    /// Total DLVO force (N, positive = repulsive) at gap `h` (m, may be negative = overlap) with
    /// the clamp h -> max(h, min_gap) and zero beyond the cutoff gap (without the double
    /// layer where [`Self::double_layer`] is false).
    #[inline]
    pub fn force(&self, h: f64, r_red: f64) -> f64 {
        if self.double_layer {
            self.force_of::<true>(h, r_red)
        } else {
            self.force_of::<false>(h, r_red)
        }
    }

    /// [`Self::force`] with (`EDL`) or without the double layer: the pair loop picks one
    /// once, so that its body has no branch or call for it.
    #[inline(always)]
    pub(crate) fn force_of<const EDL: bool>(&self, h: f64, r_red: f64) -> f64 {
        if h >= self.cutoff_gap {
            return 0.0;
        }
        let h = h.max(self.min_gap);
        let h2 = h * h;
        let edl = if EDL {
            self.edl_prefactor * (-self.kappa * h).exp()
        } else {
            0.0
        };
        r_red * (edl - self.hamaker / (6.0 * h2))
    }

    /// DLVO energy (J) consistent with [`Dlvo::force`] (F = -dV/dh): the unclamped energy for
    /// min_gap <= h < cutoff, linear continuation V(h_min) + F(h_min)(h_min - h) below the clamp,
    /// and zero beyond the cutoff (where the truncation leaves a jump of at most the tolerance).
    pub fn energy(&self, h: f64, r_red: f64) -> f64 {
        if h >= self.cutoff_gap {
            return 0.0;
        }
        let edl = |g: f64| {
            if self.double_layer {
                self.edl_energy_unclamped(g, r_red)
            } else {
                0.0
            }
        };
        let v = |g: f64| self.vdw_energy_unclamped(g, r_red) + edl(g);
        if h >= self.min_gap {
            v(h)
        } else {
            v(self.min_gap) + self.force(self.min_gap, r_red) * (self.min_gap - h)
        }
    }

    /// Largest |dF/dh| per unit reduced radius over h >= min_gap (at the clamp), N/m^2:
    /// A / (3 h^3) + kappa * 128 pi kT n gamma^2 exp(-kappa h) / kappa.
    pub fn stiffness_per_radius(&self) -> f64 {
        let h = self.min_gap;
        self.hamaker / (3.0 * h * h * h) + self.edl_prefactor * self.kappa * (-self.kappa * h).exp()
    }

    /// Smallest gap h_c >= min_gap with |F_vdW(h)| + |F_edl(h)| <= tol (|F_vdW| + |F_edl|)(min_gap)
    /// for all h >= h_c (the sum is decreasing in h, so bisection on it is exact). Independent
    /// of the radius, since both terms scale with it.
    pub fn cutoff_for(&self, tol: f64) -> f64 {
        let mag = |h: f64| {
            self.vdw_force_unclamped(h, 1.0).abs() + self.edl_force_unclamped(h, 1.0).abs()
        };
        let target = tol * mag(self.min_gap);
        if target == 0.0 || mag(self.min_gap) == 0.0 {
            return self.min_gap;
        }
        let mut lo = self.min_gap;
        let mut hi = self.min_gap;
        while mag(hi) > target {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mag(mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-12 * hi {
                break;
            }
        }
        hi
    }
}

/// Reduced (Derjaguin) radius r_i r_j / (r_i + r_j), m.
#[inline]
pub fn reduced_radius(ri: f64, rj: f64) -> f64 {
    ri * rj / (ri + rj)
}

/// DLVO forces of all listed pairs within the cutoff, added to `f` (N). Central forces: no
/// torque. `virial_xy` gains Σ d_x F_y over the pairs (d = x_j − x_i, F the force on j),
/// which for a central force is the symmetric ½(d_x F_y + d_y F_x), summed per particle i
/// over its pairs and then over i. The sphere–plate forces ([`crate::walls::wall_dlvo`]) are
/// normal to the walls and add nothing. With `parallel` the pairs run on the threads of a
/// crew ([`pairs_parallel`]), with the same bits as the one-thread pass.
#[allow(clippy::too_many_arguments)] // the solver's arrays, passed apart to borrow them apart
pub(crate) fn pair_dlvo(
    m: &Dlvo,
    domain: &crate::geometry::Domain,
    list: &crate::neighbour::NeighbourList,
    x: &[[f64; 3]],
    r: &[f64],
    f: &mut [[f64; 3]],
    virial_xy: &mut f64,
    parallel: Option<(&mut PairScratch, &Crew)>,
) {
    match (m.double_layer, parallel) {
        (true, None) => pairs::<true>(m, domain, list, x, r, f, virial_xy),
        (false, None) => pairs::<false>(m, domain, list, x, r, f, virial_xy),
        (true, Some((s, c))) => pairs_parallel::<true>(m, domain, list, x, r, f, virial_xy, s, c),
        (false, Some((s, c))) => pairs_parallel::<false>(m, domain, list, x, r, f, virial_xy, s, c),
    }
}

/// The DLVO force on j of a pair at centre vector `d` (from i to j, m) with radii `ri`,
/// `rj` (m), N; None beyond the cutoff. [`Dlvo::force`] divided by the centre distance,
/// arranged for one division: `F / dist = r_i r_j (6 h^2 edl(h) - A) / ((r_i + r_j) 6 h^2
/// dist)` with the clamped gap h (equal to `force(h, R) / dist` up to rounding), with
/// (`EDL`) or without the double layer.
#[inline(always)]
fn pair_force<const EDL: bool>(m: &Dlvo, d: [f64; 3], ri: f64, rj: f64) -> Option<[f64; 3]> {
    use crate::vec3::{dot, scale};
    let rs = ri + rj;
    let reach = rs + m.cutoff_gap;
    let dist2 = dot(d, d);
    if dist2 >= reach * reach {
        return None;
    }
    let dist = dist2.sqrt();
    let h = (dist - rs).max(m.min_gap);
    let h6 = 6.0 * h * h;
    let num = if EDL {
        h6 * m.edl_prefactor * (-m.kappa * h).exp() - m.hamaker
    } else {
        -m.hamaker
    };
    Some(scale(d, ri * rj * num / (rs * h6 * dist)))
}

/// [`pair_dlvo`] on one thread. Particle i's force is summed in a register (its partners j
/// are all greater than i, so no update in its loop touches it): the same operations in
/// the same order as adding into `f[i]`.
#[inline(always)]
fn pairs<const EDL: bool>(
    m: &Dlvo,
    domain: &crate::geometry::Domain,
    list: &crate::neighbour::NeighbourList,
    x: &[[f64; 3]],
    r: &[f64],
    f: &mut [[f64; 3]],
    virial_xy: &mut f64,
) {
    use crate::vec3::{add_assign, sub_assign};
    for i in 0..x.len() {
        let (xi, ri) = (x[i], r[i]);
        let mut fi = f[i];
        let mut virial = 0.0;
        for p in list.start[i]..list.start[i + 1] {
            let j = list.partner[p] as usize;
            let d = domain.min_image_wrapped(xi, x[j]);
            let Some(fj) = pair_force::<EDL>(m, d, ri, r[j]) else {
                continue;
            };
            virial += d[0] * fj[1];
            add_assign(&mut f[j], fj);
            sub_assign(&mut fi, fj);
        }
        f[i] = fi;
        *virial_xy += virial;
    }
}

/// Scratch of the parallel pair pass: each listed pair's force on j (the bits of its
/// components; NaN: beyond the cutoff) and each particle's virial sum.
#[derive(Debug, Default)]
pub(crate) struct PairScratch {
    force: Vec<[AtomicU64; 3]>,
    virial: Vec<f64>,
}

impl Clone for PairScratch {
    /// A fresh scratch: it holds nothing between steps.
    fn clone(&self) -> Self {
        Self::default()
    }
}

/// The bits a pair beyond the cutoff leaves in [`PairScratch::force`]: a signalling NaN,
/// which no arithmetic produces (a NaN force from a diverged state is a quiet one, and
/// is carried on as the one-thread pass carries it).
const INACTIVE: u64 = 0x7FF4_0000_0000_0000;

/// [`pairs`] on the threads of a [`Crew`]. The particles are cut into one segment per
/// thread; each segment computes its particles' pairs (each pair's force on j, and each
/// particle's virial sum), marks itself done, and then totals the forces on its own
/// particles: for particle j, those of the pairs it is the partner of, in list order (the
/// list's transpose), then those of its own pairs. Every force is so added in the order of
/// the one-thread pass, and the bits are its bits on any number of threads. The pairs that
/// push on a particle come from lower particles, computed by its own or a lower segment, so
/// a segment waits only for the lower ones.
#[allow(clippy::too_many_arguments)] // as `pairs`, and the scratch and crew
fn pairs_parallel<const EDL: bool>(
    m: &Dlvo,
    domain: &crate::geometry::Domain,
    list: &crate::neighbour::NeighbourList,
    x: &[[f64; 3]],
    r: &[f64],
    f: &mut [[f64; 3]],
    virial_xy: &mut f64,
    s: &mut PairScratch,
    crew: &Crew,
) {
    use crate::vec3::{add_assign, sub_assign};
    let n = x.len();
    let pairs = list.partner.len();
    if s.force.len() < pairs {
        s.force.resize_with(pairs, Default::default);
    }
    s.virial.resize(n, 0.0);
    let segments = crew.threads();
    let len = n.div_ceil(segments).max(1);
    let done: Vec<AtomicBool> = (0..segments).map(|_| AtomicBool::new(false)).collect();
    // Each segment's rows of the forces and the virial sums, taken by its share alone.
    let mut rows: Vec<_> = f
        .chunks_mut(len)
        .zip(s.virial.chunks_mut(len))
        .map(Some)
        .collect();
    rows.resize_with(segments, || None);
    let rows: Vec<Mutex<_>> = rows.into_iter().map(Mutex::new).collect();
    let force = &s.force;
    let (start, partner) = (&list.start, &list.partner);
    let get = |p: usize| {
        let b = &force[p];
        let x = b[0].load(Ordering::Relaxed);
        (x != INACTIVE).then(|| {
            [
                f64::from_bits(x),
                f64::from_bits(b[1].load(Ordering::Relaxed)),
                f64::from_bits(b[2].load(Ordering::Relaxed)),
            ]
        })
    };
    crew.run(&|c| {
        // Marks the segment's pairs done when they are, or when this share panics (the
        // crew then carries the panic to the caller), so the higher segments never wait
        // for ever.
        struct Done<'a>(&'a AtomicBool);
        impl Drop for Done<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Release);
            }
        }
        let mut rows = rows[c].lock().unwrap_or_else(|e| e.into_inner());
        let Some((fc, vc)) = rows.as_mut() else {
            drop(Done(&done[c]));
            return;
        };
        let mark = Done(&done[c]);
        let i0 = c * len;
        for (k, vi) in vc.iter_mut().enumerate() {
            let i = i0 + k;
            let (xi, ri) = (x[i], r[i]);
            let mut sum = 0.0;
            for p in start[i]..start[i + 1] {
                let j = partner[p] as usize;
                let d = domain.min_image_wrapped(xi, x[j]);
                let bits = match pair_force::<EDL>(m, d, ri, r[j]) {
                    Some(fj) => {
                        sum += d[0] * fj[1];
                        fj.map(f64::to_bits)
                    }
                    None => [INACTIVE; 3],
                };
                for (slot, b) in force[p].iter().zip(bits) {
                    slot.store(b, Ordering::Relaxed);
                }
            }
            *vi = sum;
        }
        drop(mark);
        for d in &done[..c] {
            wait_until(|| d.load(Ordering::Acquire));
        }
        for (k, fj) in fc.iter_mut().enumerate() {
            let j = i0 + k;
            let mut acc = *fj;
            for &p in &list.incoming[list.incoming_start[j]..list.incoming_start[j + 1]] {
                if let Some(v) = get(p as usize) {
                    add_assign(&mut acc, v);
                }
            }
            for p in start[j]..start[j + 1] {
                if let Some(v) = get(p) {
                    sub_assign(&mut acc, v);
                }
            }
            *fj = acc;
        }
    });
    for v in &s.virial {
        *virial_xy += v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn water_reference() -> Dlvo {
        // Reference test vector: T = 298.15 K, 1 mM 1:1, water eps 78.4, zeta -40 mV, A 1.42e-20 J.
        Dlvo::new(&DlvoParams {
            hamaker: 1.42e-20,
            zeta_potential: -0.040,
            ionic_strength: 1e-3,
            relative_permittivity: 78.4,
            temperature: 298.15,
            valence: 1,
            min_gap: 15e-9,
            cutoff_tolerance: 1e-3,
            force_scale: 1.0,
            skip_negligible_double_layer: false,
        })
    }

    /// Debye lengths against the table of the reference file (4-5 significant digits given:
    /// tolerance 1e-4 relative covers their rounding).
    #[test]
    fn debye_length_table() {
        let table = [
            (1e-5, 96.1370, 66.6658),
            (1e-4, 30.4012, 21.0816),
            (1e-3, 9.6137, 6.6666),
            (1e-2, 3.0401, 2.1082),
            (1e-1, 0.9614, 0.6667),
            (1.0, 0.3040, 0.2108),
        ];
        for (i, w, eg) in table {
            for (eps, want) in [(78.4, w), (37.7, eg)] {
                let m = Dlvo::new(&DlvoParams {
                    ionic_strength: i,
                    relative_permittivity: eps,
                    temperature: 298.15,
                    ..DlvoParams::default()
                });
                let got = m.debye_length() * 1e9;
                assert!(
                    (got / want - 1.0).abs() < 2e-4,
                    "I = {i}, eps = {eps}: {got} nm vs {want}"
                );
            }
        }
    }

    /// Valence enters n_inf = 1000 N_A I / z^2 but not kappa at fixed ionic strength.
    #[test]
    fn valence_at_fixed_ionic_strength() {
        let a = Dlvo::new(&DlvoParams::default());
        let b = Dlvo::new(&DlvoParams {
            valence: 2,
            ..DlvoParams::default()
        });
        assert!((a.kappa / b.kappa - 1.0).abs() < 1e-14);
        assert!((a.n_inf / b.n_inf - 4.0).abs() < 1e-12);
    }

    /// Force and energy test vector of the reference file (r = 0.5 um equal spheres, so the
    /// reduced radius is 0.25 um), unclamped formulas, at 7 gaps 0.5-50 nm. The file gives 5
    /// significant digits: tolerance 1e-4 relative.
    #[test]
    fn reference_test_vector() {
        let m = water_reference();
        assert!((m.debye_length() * 1e9 / 9.6137 - 1.0).abs() < 1e-4);
        assert!((m.gamma / -0.370685 - 1.0).abs() < 1e-5);
        let rows = [
            (0.5, 3.1252e-10, -2.3667e-09, 729.8870, -287.4677),
            (1.0, 2.9669e-10, -5.9167e-10, 692.8965, -143.7338),
            (2.0, 2.6738e-10, -1.4792e-10, 624.4445, -71.8669),
            (5.0, 1.9570e-10, -2.3667e-11, 457.0569, -28.7468),
            (10.0, 1.1634e-10, -5.9167e-12, 271.7049, -14.3734),
            (20.0, 4.1113e-11, -1.4792e-12, 96.0179, -7.1867),
            (50.0, 1.8144e-12, -2.3667e-13, 4.2376, -2.8747),
        ];
        let r_red = reduced_radius(0.5e-6, 0.5e-6);
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        for (h_nm, fe, fv, ve, vv) in rows {
            let h = h_nm * 1e-9;
            assert!(
                rel(m.edl_force_unclamped(h, r_red), fe) < 1e-4,
                "F_edl at {h_nm} nm"
            );
            assert!(
                rel(m.vdw_force_unclamped(h, r_red), fv) < 1e-4,
                "F_vdW at {h_nm} nm"
            );
            assert!(
                rel(m.edl_energy_unclamped(h, r_red) / m.kt, ve) < 1e-4,
                "V_edl at {h_nm}"
            );
            assert!(
                rel(m.vdw_energy_unclamped(h, r_red) / m.kt, vv) < 1e-4,
                "V_vdW at {h_nm}"
            );
        }
    }

    /// Paper eqs. (1), (2) written literally for equal spheres of radius r (the 64 pi form),
    /// against the reduced-radius implementation; and the sphere-plate form = twice the
    /// equal-sphere force (R = r instead of r/2). Pure algebra: tolerance 1e-13.
    #[test]
    fn paper_equal_sphere_form_and_plate() {
        let p = DlvoParams::default();
        let m = Dlvo::new(&p);
        let r = 0.27e-6;
        let k = m.kt;
        for h in [15e-9, 20e-9, 40e-9, 80e-9] {
            let f1 = -p.hamaker * r / (12.0 * h * h);
            let g = (ELEMENTARY_CHARGE * p.zeta_potential / (4.0 * k)).tanh();
            let f2 = 64.0 * PI * k * r * m.n_inf * g * g * (-m.kappa * h).exp() / m.kappa;
            let rr = reduced_radius(r, r);
            assert!((m.vdw_force_unclamped(h, rr) / f1 - 1.0).abs() < 1e-13);
            assert!((m.edl_force_unclamped(h, rr) / f2 - 1.0).abs() < 1e-13);
            let plate = m.vdw_force_unclamped(h, r) + m.edl_force_unclamped(h, r);
            assert!((plate / (2.0 * (f1 + f2)) - 1.0).abs() < 1e-13);
        }
    }

    /// The clamp: below min_gap (and in overlap) the force is the value at min_gap; the energy
    /// is the matching linear continuation, F = -dV/dh checked by central differences (tol
    /// 1e-6: O(dh^2) truncation with dh = 1e-12 m on a scale of 1e-8 m).
    #[test]
    fn clamp_and_energy_derivative() {
        let m = water_reference();
        let r = 0.25e-6;
        let f15 = m.force(15e-9, r);
        for h in [14.9e-9, 5e-9, 0.0, -2e-9] {
            assert_eq!(m.force(h, r), f15);
        }
        for h in [5e-9, 16e-9, 20e-9, 40e-9] {
            let dh = 1e-12;
            let dv = (m.energy(h + dh, r) - m.energy(h - dh, r)) / (2.0 * dh);
            assert!((-dv / m.force(h, r) - 1.0).abs() < 1e-6, "h = {h}");
        }
        // Energy continuous at the clamp (relative to the size of its two terms, since they
        // nearly cancel there in this case).
        let scale = m.vdw_energy_unclamped(15e-9, r).abs() + m.edl_energy_unclamped(15e-9, r);
        // Left and right values differ only by F dh (the linear continuation), to roundoff.
        let eps = 1e-15;
        let jump = (m.energy(15e-9 - eps, r) - m.energy(15e-9, r) - f15 * eps).abs();
        assert!(jump < 8.0 * f64::EPSILON * scale, "{jump:e} vs {scale:e}");
    }

    /// Cutoff: at h_c the force magnitudes sum to tol times their value at min_gap. EDL
    /// dominated (default EG): h_c ~ min_gap + ln(1/tol)/kappa; vdW dominated (no charge):
    /// h_c = min_gap / sqrt(tol) exactly.
    #[test]
    fn cutoff_from_tolerance() {
        let m = Dlvo::new(&DlvoParams::default());
        let mag =
            |h: f64| m.vdw_force_unclamped(h, 1.0).abs() + m.edl_force_unclamped(h, 1.0).abs();
        let hc = m.cutoff_gap;
        assert!((mag(hc) / (1e-3 * mag(15e-9)) - 1.0).abs() < 1e-9);
        let approx = 15e-9 + (1e3f64).ln() / m.kappa;
        assert!((hc / approx - 1.0).abs() < 0.02, "{hc} vs {approx}");
        assert_eq!(m.force(hc * 1.0001, 1e-7), 0.0);
        let v = Dlvo::new(&DlvoParams {
            zeta_potential: 0.0,
            ..DlvoParams::default()
        });
        assert!((v.cutoff_gap / (15e-9 / 1e-3f64.sqrt()) - 1.0).abs() < 1e-9);
    }
}
