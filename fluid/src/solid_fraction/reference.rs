//! The reference the bands are tested against: one cell at a time, from the chords of its
//! lines.

use super::*;

/// The fraction of the box at x-offset `rx` (m) inside the sphere, from the chords of its
/// lines (-1 for a miss): the mean covered length over h_x (`per_length = 1 / (n^2 h_x)`,
/// 1/m), summed cell by cell: the reference's direct form of [`Band::add`]'s face sums.
pub(super) fn fraction_from_chords(chords: &[f64], rx: f64, h: [f64; 3], per_length: f64) -> f64 {
    let (x0, x1) = (rx - 0.5 * h[0], rx + 0.5 * h[0]);
    // A missed line (c = -1 m, far beyond any cell) and a line that does not reach this
    // cell both give a negative length, clamped to 0.
    let sum: f64 = chords
        .iter()
        .map(|&c| (x1.min(c) - x0.max(-c)).max(0.0))
        .sum();
    (sum * per_length).min(1.0)
}

/// Fraction of the box `r + [-h/2, h/2]^3` (m) inside the sphere of radius `a` (m) centred
/// at the origin: `n x n` lines in y, z, exact chord in x (module docs). One cell at a time:
/// the reference for the bands of [`SolidFraction`].
pub fn cell_fraction(r: [f64; 3], a: f64, h: [f64; 3], n: usize) -> f64 {
    if let Some(alpha) = inside_or_outside(r, a * a, h) {
        return alpha;
    }
    let mut chords = vec![0.0; n * n];
    line_chords(r[1], r[2], a, h, n, &mut chords);
    fraction_from_chords(&chords, r[0], h, 1.0 / ((n * n) as f64 * h[0]))
}
