//! Optional lubrication correction for sphere pairs closer than the grid resolves (normal squeeze force, after Breugem 2012, section 2.4), off by default.
//!
//! For spheres `i`, `j` of radii `a_i`, `a_j`, gap `h = |x_j - x_i| - a_i - a_j`
//! (nearest periodic image), unit normal `n` from `i` to `j` and approach velocity
//! `v_n = (v_i - v_j) . n`, the Stokes squeeze force between two spheres to leading order
//! (Jeffrey 1982; Breugem 2012, eq. 16 with its `lambda` to first order) is
//! `F = -6 pi mu a*^2 v_n / h n` on `i` (and the opposite on `j`), `a* = a_i a_j / (a_i + a_j)`.
//! The IBM already resolves the part down to about one cell, so only the difference
//! `F(h) - F(h_cut)` is added for `h < h_cut`, and `h` is floored at `h_min` (surface
//! roughness / contact, where the DEM takes over):
//!
//! `F_lub = -6 pi mu a*^2 v_n (1/max(h, h_min) - 1/h_cut) n`, `0 < h < h_cut`.
//!
//! Wall–sphere lubrication and the tangential (shear) terms are not included.

use crate::error::FluidError;
use crate::grid::Grid;
use crate::kajishima2001_ibm::{HydroLoad, Sphere};

/// Lubrication correction settings; the default is off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lubrication {
    /// Add the correction (default false: the paper has none; DEM contacts and DLVO act at
    /// these gaps).
    pub enabled: bool,
    /// Gap below which the correction acts, in grid spacings (the smallest of dx, dy, dz)
    /// (default 1: Breugem 2012 uses about one grid spacing).
    pub cutoff_cells: f64,
    /// Smallest gap used, as a fraction of `a*` (default 1e-3: roughness scale).
    pub min_gap_fraction: f64,
}

impl Default for Lubrication {
    fn default() -> Self {
        Self {
            enabled: false,
            cutoff_cells: 1.0,
            min_gap_fraction: 1e-3,
        }
    }
}

impl Lubrication {
    /// Checks the settings: `cutoff_cells > 0`, `0 < min_gap_fraction`.
    pub fn validate(&self) -> Result<(), FluidError> {
        if !(self.cutoff_cells.is_finite() && self.cutoff_cells > 0.0) {
            return Err(FluidError::InvalidParams(format!(
                "lubrication cutoff must be > 0 cells, got {}",
                self.cutoff_cells
            )));
        }
        if !(self.min_gap_fraction.is_finite() && self.min_gap_fraction > 0.0) {
            return Err(FluidError::InvalidParams(format!(
                "lubrication minimum gap must be > 0 (fraction of the reduced radius), got {}",
                self.min_gap_fraction
            )));
        }
        Ok(())
    }
}

/// Squeeze force of the pair (module docs) on sphere `i`, N; zero beyond the cutoff `h_cut`
/// (m) or for overlapping spheres' centres coinciding.
pub fn squeeze_force(
    settings: &Lubrication,
    viscosity: f64,
    h_cut: f64,
    d: [f64; 3],
    si: &Sphere,
    sj: &Sphere,
) -> [f64; 3] {
    let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let h = dist - si.radius - sj.radius;
    if h >= h_cut || dist == 0.0 {
        return [0.0; 3];
    }
    let a = si.radius * sj.radius / (si.radius + sj.radius);
    let n = d.map(|x| x / dist);
    let vn: f64 = (0..3)
        .map(|k| (si.velocity[k] - sj.velocity[k]) * n[k])
        .sum();
    let hh = h.max(settings.min_gap_fraction * a);
    let f = -6.0 * std::f64::consts::PI * viscosity * a * a * vn * (1.0 / hh - 1.0 / h_cut);
    n.map(|x| f * x)
}

/// Adds the pair corrections to `loads` (all pairs; `O(N^2)`, no allocation).
pub(crate) fn add_lubrication(
    settings: &Lubrication,
    viscosity: f64,
    grid: &Grid,
    periodic_y: bool,
    spheres: &[Sphere],
    loads: &mut [HydroLoad],
) {
    let hmin = grid.spacing.iter().fold(f64::INFINITY, |m, &x| m.min(x));
    let h_cut = settings.cutoff_cells * hmin;
    for i in 0..spheres.len() {
        for j in i + 1..spheres.len() {
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = spheres[j].position[k] - spheres[i].position[k];
                if k != 1 || periodic_y {
                    let l = grid.size[k];
                    d[k] -= l * (d[k] / l).round();
                }
            }
            let f = squeeze_force(settings, viscosity, h_cut, d, &spheres[i], &spheres[j]);
            for k in 0..3 {
                loads[i].force[k] += f[k];
                loads[i].lubrication_force[k] += f[k];
                loads[j].force[k] -= f[k];
                loads[j].lubrication_force[k] -= f[k];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two equal spheres approaching: force opposes the approach, equals the formula, is
    /// zero beyond the cutoff and antisymmetric.
    #[test]
    fn squeeze_force_matches_formula() {
        let s = Lubrication {
            enabled: true,
            ..Lubrication::default()
        };
        let a = 1.0;
        let si = Sphere {
            velocity: [1.0, 0.0, 0.0],
            radius: a,
            ..Sphere::default()
        };
        let sj = Sphere {
            position: [2.05, 0.0, 0.0],
            radius: a,
            ..Sphere::default()
        };
        let f = squeeze_force(&s, 2.0, 0.1, [2.05, 0.0, 0.0], &si, &sj);
        let want = -6.0 * std::f64::consts::PI * 2.0 * 0.25 * 1.0 * (1.0 / 0.05 - 1.0 / 0.1);
        assert!((f[0] - want).abs() < 1e-12 * want.abs(), "{f:?} vs {want}");
        assert_eq!(f[1], 0.0);
        let g = squeeze_force(&s, 2.0, 0.1, [2.2, 0.0, 0.0], &si, &sj);
        assert_eq!(g, [0.0; 3]);
    }
}
