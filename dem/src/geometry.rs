//! Box geometry: periodic wrapping and minimum-image separation vectors.

/// The simulation box: lengths and which directions are periodic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Box lengths (Lx, Ly, Lz), m.
    pub length: [f64; 3],
    /// Periodicity per direction (x and z always periodic; y periodic unless walls).
    pub periodic: [bool; 3],
}

impl Domain {
    /// Box of size `length` (m), periodic in x and z, and in y unless `y_walls`.
    pub fn new(length: [f64; 3], y_walls: bool) -> Self {
        Self {
            length,
            periodic: [true, !y_walls, true],
        }
    }

    /// Minimum-image separation `b - a`, m (unchanged in non-periodic directions). Fast path
    /// for wrapped coordinates (|b - a| < 1.5 L: one compare and subtract), general otherwise.
    #[inline]
    pub fn min_image(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        let mut d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.length[k];
                let h = 0.5 * l;
                if d[k] > h {
                    d[k] -= l;
                } else if d[k] < -h {
                    d[k] += l;
                }
                if d[k] > h || d[k] < -h {
                    d[k] -= l * (d[k] / l).round();
                }
            }
        }
        d
    }

    /// Minimum-image separation `b - a` (m) for wrapped positions (periodic coordinates in
    /// [0, L), as the solver keeps them): one compare-and-shift suffices (it does for any
    /// |b - a| < 1.5 L). Equal to [`Domain::min_image`] for such input, without its
    /// general-path test.
    #[inline]
    pub fn min_image_wrapped(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        let mut d = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.length[k];
                let h = 0.5 * l;
                if d[k] > h {
                    d[k] -= l;
                } else if d[k] < -h {
                    d[k] += l;
                }
            }
        }
        d
    }

    /// Wraps periodic coordinates of `x` into [0, L).
    #[inline]
    pub fn wrap(&self, x: &mut [f64; 3]) {
        for k in 0..3 {
            if self.periodic[k] {
                let l = self.length[k];
                if x[k] < 0.0 || x[k] >= l {
                    x[k] -= l * (x[k] / l).floor();
                    // Guard the rounding case x = -tiny -> x = L.
                    if x[k] >= l {
                        x[k] -= l;
                    }
                }
            }
        }
    }

    /// Box volume, m^3.
    pub fn volume(&self) -> f64 {
        self.length[0] * self.length[1] * self.length[2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_image_and_wrap() {
        let d = Domain::new([1.0, 2.0, 3.0], true);
        let s = d.min_image([0.1, 0.1, 0.1], [0.9, 1.9, 2.9]);
        assert!((s[0] + 0.2).abs() < 1e-15);
        assert!((s[1] - 1.8).abs() < 1e-15); // walls in y: no image
        assert!((s[2] + 0.2).abs() < 1e-15);
        let mut x = [-0.25, 0.5, 3.5];
        d.wrap(&mut x);
        assert!((x[0] - 0.75).abs() < 1e-15 && x[1] == 0.5 && (x[2] - 0.5).abs() < 1e-15);
        // Far images (unwrapped input) take the general path.
        let s = d.min_image([0.0; 3], [5.3, 0.0, -7.9]);
        assert!((s[0] - 0.3).abs() < 1e-14 && (s[2] - 1.1).abs() < 1e-14);
        let mut y = [-1e-18, 0.0, 0.0];
        d.wrap(&mut y);
        assert!(y[0] >= 0.0 && y[0] < 1.0);
    }
}
