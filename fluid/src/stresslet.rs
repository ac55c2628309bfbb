//! Particle stresslets and the particle contribution to the suspension stress (Batchelor 1970), from the IBM loads.
//!
//! The IBM gives each sphere the symmetric first moment of its load
//! ([`crate::HydroLoad::stresslet`], N m; `../shared/reference/viscosity_extraction_methods.txt`,
//! C). The stresslet is its traceless part, and the particle stress of a box of volume `V`
//! is `Sigma^p_ij = (1/V) sum_p S^p_ij` (Batchelor 1970, J. Fluid Mech. 41, 545), so
//! in simple shear `mu_r = 1 + Sigma^p_xy / (mu gamma_dot)` (neglecting the fluid's
//! Reynolds stress): the second route to the suspension viscosity besides the wall stress.

use crate::kajishima2001_ibm::HydroLoad;

/// Traceless part `S - (tr S / 3) I` of a symmetric moment, same unit.
pub fn traceless(s: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let t = (s[0][0] + s[1][1] + s[2][2]) / 3.0;
    let mut o = s;
    for (i, row) in o.iter_mut().enumerate() {
        row[i] -= t;
    }
    o
}

/// Particle stress `(1/V) sum_p S^p` (traceless), Pa, of the loads in a box of volume
/// `volume` (m^3).
pub fn particle_stress(loads: &[HydroLoad], volume: f64) -> [[f64; 3]; 3] {
    let mut sum = [[0.0; 3]; 3];
    for l in loads {
        let s = traceless(l.stresslet);
        for i in 0..3 {
            for j in 0..3 {
                sum[i][j] += s[i][j] / volume;
            }
        }
    }
    sum
}

/// Relative viscosity from the stresslets in simple shear `u_x = gamma_dot y`:
/// `1 + Sigma^p_xy / (mu gamma_dot)` (dimensionless); `viscosity` in Pa s,
/// `shear_rate` in 1/s, `volume` in m^3.
pub fn relative_viscosity(
    loads: &[HydroLoad],
    volume: f64,
    viscosity: f64,
    shear_rate: f64,
) -> f64 {
    1.0 + particle_stress(loads, volume)[0][1] / (viscosity * shear_rate)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn traceless_removes_trace_only() {
        let s = [[1.0, 2.0, 3.0], [2.0, 5.0, 4.0], [3.0, 4.0, 9.0]];
        let t = traceless(s);
        assert!((t[0][0] + t[1][1] + t[2][2]).abs() < 1e-15);
        assert_eq!((t[0][1], t[0][2], t[1][2]), (2.0, 3.0, 4.0));
        assert!((t[0][0] - (1.0 - 5.0)).abs() < 1e-15);
    }
}
