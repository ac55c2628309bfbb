//! The D3Q19 lattice: velocities, weights, opposites (Qian, d'Humières & Lallemand 1992).

/// Number of discrete velocities.
pub const Q: usize = 19;

/// The discrete velocities `c_q`, in lattice units; `q` and `q + 1` are opposite for odd `q`.
pub const C: [[i32; 3]; Q] = [
    [0, 0, 0],
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
    [1, 1, 0],
    [-1, -1, 0],
    [1, -1, 0],
    [-1, 1, 0],
    [1, 0, 1],
    [-1, 0, -1],
    [1, 0, -1],
    [-1, 0, 1],
    [0, 1, 1],
    [0, -1, -1],
    [0, 1, -1],
    [0, -1, 1],
];

/// The weights `w_q`: 1/3 at rest, 1/18 along the axes, 1/36 along the face diagonals.
pub const W: [f64; Q] = [
    1.0 / 3.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 18.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
    1.0 / 36.0,
];

/// The opposite of each velocity: `C[OPP[q]] = -C[q]`.
pub const OPP: [usize; Q] = [
    0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13, 16, 15, 18, 17,
];

/// The squared lattice speed of sound, c_s² = 1/3.
pub const CS2: f64 = 1.0 / 3.0;

/// `c_q · v`.
#[inline]
pub fn dot(q: usize, v: [f64; 3]) -> f64 {
    C[q][0] as f64 * v[0] + C[q][1] as f64 * v[1] + C[q][2] as f64 * v[2]
}

/// The equilibrium `f_q^eq(rho, u)` to second order in `u`.
#[inline]
pub fn equilibrium(q: usize, rho: f64, u: [f64; 3]) -> f64 {
    let cu = dot(q, u);
    let uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    W[q] * rho * (1.0 + cu / CS2 + 0.5 * cu * cu / (CS2 * CS2) - 0.5 * uu / CS2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_is_consistent() {
        let sum: f64 = W.iter().sum();
        assert!((sum - 1.0).abs() < 1e-15);
        for q in 0..Q {
            assert_eq!(OPP[OPP[q]], q);
            for d in 0..3 {
                assert_eq!(C[OPP[q]][d], -C[q][d]);
            }
        }
        // Second moment: sum w c_a c_b = c_s^2 delta_ab.
        for a in 0..3 {
            for b in 0..3 {
                let m: f64 = (0..Q).map(|q| W[q] * (C[q][a] * C[q][b]) as f64).sum();
                let want = if a == b { CS2 } else { 0.0 };
                assert!((m - want).abs() < 1e-15);
            }
        }
        // The equilibrium carries rho and rho u.
        let u = [0.01, -0.02, 0.005];
        let rho: f64 = (0..Q).map(|q| equilibrium(q, 1.2, u)).sum();
        assert!((rho - 1.2).abs() < 1e-14);
        for d in 0..3 {
            let m: f64 = (0..Q)
                .map(|q| equilibrium(q, 1.2, u) * C[q][d] as f64)
                .sum();
            assert!((m - 1.2 * u[d]).abs() < 1e-15);
        }
    }
}
