//! Solid fraction `alpha` (`fluid::solid_fraction`): against a slow brute-force reference per
//! point, `sum alpha dV` = sphere volume at random positions, and while a sphere crosses cells
//! and the periodic boundary.

use fluid::solid_fraction::cell_fraction;
use fluid::{Grid, SolidFraction};
use std::f64::consts::PI;

mod common;

/// Slow reference: 3-D midpoint rule with `m^3` samples of the control volume.
fn brute(r: [f64; 3], a: f64, h: [f64; 3], m: usize) -> f64 {
    let mut inside = 0usize;
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let x = r[0] + h[0] * ((i as f64 + 0.5) / m as f64 - 0.5);
                let y = r[1] + h[1] * ((j as f64 + 0.5) / m as f64 - 0.5);
                let z = r[2] + h[2] * ((k as f64 + 0.5) / m as f64 - 0.5);
                if x * x + y * y + z * z < a * a {
                    inside += 1;
                }
            }
        }
    }
    inside as f64 / (m * m * m) as f64
}

/// Every band point against the brute-force fraction (200^3 samples, error ~1e-3): the
/// 8 x 8 lines + exact chord are within 2e-2 of it per point. Error model: about `n` of the
/// `n^2` lines cross the surface, each off by up to `1/(2 n^2)` with random sign, so
/// `~ sqrt(n) / (2 n^2) = 2.2e-2` at `n = 8` (measured max 9.0e-3 on 72 edge points). With
/// 16 x 16 lines the error must fall (model: by `2^1.5 = 2.8`).
#[test]
fn alpha_matches_brute_force_reference() {
    let grid = Grid::new([1.0; 3], [16; 3]);
    let a = 3.1 / 16.0;
    let mut f = SolidFraction::new(&grid, true, 1, a, 8).unwrap();
    f.update([([0.4837, 0.5121, 0.4719], a)].into_iter())
        .unwrap();
    let mut worst: f64 = 0.0;
    let mut checked = 0;
    for q in f.points(0).iter().filter(|q| q.alpha < 1.0).step_by(7) {
        let b = brute(q.r, a, grid.spacing, 200);
        worst = worst.max((q.alpha - b).abs());
        checked += 1;
    }
    println!("alpha vs brute force: {checked} points, max |diff| = {worst:.2e}");
    assert!(checked > 50);
    assert!(worst < 2e-2, "max |alpha - reference| = {worst:e}");
    let mut f16 = SolidFraction::new(&grid, true, 1, a, 16).unwrap();
    f16.update([([0.4837, 0.5121, 0.4719], a)].into_iter())
        .unwrap();
    let mut worst16: f64 = 0.0;
    for q in f16.points(0).iter().filter(|q| q.alpha < 1.0).step_by(7) {
        worst16 = worst16.max((q.alpha - brute(q.r, a, grid.spacing, 200)).abs());
    }
    println!("with 16 x 16 lines: max |diff| = {worst16:.2e}");
    assert!(worst16 < 0.6 * worst, "{worst16:e} vs {worst:e}");
    // The fast path agrees with sampling where it applies.
    let h = grid.spacing;
    let hd = 0.5 * (3.0f64).sqrt() * h[0];
    assert_eq!(cell_fraction([0.0; 3], a, h, 8), 1.0);
    assert_eq!(cell_fraction([a + hd, 0.0, 0.0], a, h, 8), 0.0);
}

/// The bands read their chords from one lattice shared by the three staggered components
/// (`Lattice` in `solid_fraction/band.rs`); each point's `alpha` must be that of its own control
/// volume's lines, computed cell by cell (`cell_fraction`), to rounding (the line positions
/// are formed differently: measured max 2.6e-15 here), no point twice, and every point with
/// `alpha` above the same 1e-14 of the cell-by-cell reference must be in the band (the
/// bands take a cell's fraction as a difference of two sums over its row's lines, which can
/// round a fraction of a few ulps to 0: such a point is within the bound, and left out). For even and odd `n` (the
/// lattice differs), with walls and periodic in y, for a sphere straddling the periodic
/// boundary in x and z and one across the wall plane y = 0 (cut off by the wall, or wrapped).
#[test]
fn bands_equal_the_cell_by_cell_fraction() {
    let grid = Grid::new([1.0, 0.8, 1.2], [16, 14, 18]);
    let h = grid.spacing;
    let a = 0.19;
    for samples in [8, 7, 1, 4] {
        for (periodic_y, c) in [
            (true, [0.97, 0.4137, 0.0521]),
            (false, [0.97, 0.4137, 0.0521]),
            (true, [0.31, 0.052, 0.66]),
            (false, [0.31, 0.052, 0.66]),
        ] {
            let mut f = SolidFraction::new(&grid, periodic_y, 1, a, samples).unwrap();
            f.update([(c, a)].into_iter()).unwrap();
            let mut in_band = vec![false; 3 * grid.len()];
            let mut worst: f64 = 0.0;
            for (c, q) in (0..3).flat_map(|c| f.component_points(0, c).iter().map(move |q| (c, q)))
            {
                let reference = cell_fraction(q.r, a, h, samples);
                worst = worst.max((q.alpha - reference).abs());
                let key = c * grid.len() + q.index;
                assert!(!in_band[key], "n = {samples}: a point twice");
                in_band[key] = true;
            }
            println!(
                "n = {samples}, periodic y {periodic_y}: max |alpha - cell by cell| = {worst:.1e}"
            );
            assert!(worst < 1e-14, "n = {samples}: {worst:e}");
            // Every point the reference covers is in the band (nearest image of each point).
            let mut missing = 0;
            for comp in 0..3 {
                let o = [
                    [0.0, 0.5 * h[1], 0.5 * h[2]],
                    [0.5 * h[0], 0.0, 0.5 * h[2]],
                    [0.5 * h[0], 0.5 * h[1], 0.0],
                ][comp];
                for k in 0..grid.cells[2] {
                    for j in 0..grid.cells[1] {
                        if !periodic_y && comp == 1 && j == 0 {
                            continue; // the wall face of v: never forced
                        }
                        for i in 0..grid.cells[0] {
                            let p = [i, j, k];
                            let r = [0, 1, 2].map(|d| {
                                let x = o[d] + p[d] as f64 * h[d] - c[d];
                                if d == 1 && !periodic_y {
                                    x
                                } else {
                                    x - grid.size[d] * (x / grid.size[d]).round()
                                }
                            });
                            let index = i + grid.cells[0] * (j + grid.cells[1] * k);
                            if cell_fraction(r, a, h, samples) > 1e-14
                                && !in_band[comp * grid.len() + index]
                            {
                                missing += 1;
                            }
                        }
                    }
                }
            }
            assert_eq!(missing, 0, "n = {samples}, periodic y {periodic_y}");
        }
    }
}

/// `sum alpha dV` of each component at 40 random positions, d/dx = 6 and 10, is the sphere
/// volume to `2e-3 (6 / (d/dx))^1.5` relative: the sum is a midpoint rule (step h/8) of the
/// area integral of the chord, whose square-root edge makes the error `O((h / 8a)^1.5)`;
/// measured max 9.7e-4 at d/dx = 6 (printed for both).
#[test]
fn alpha_integrates_to_sphere_volume_at_random_positions() {
    let rnd = common::noise(40 * 3, 7);
    for (n, d_cells) in [(16usize, 6.0), (24, 10.0)] {
        let grid = Grid::new([1.0; 3], [n; 3]);
        let a = 0.5 * d_cells / n as f64;
        let v = 4.0 / 3.0 * PI * a * a * a;
        let mut f = SolidFraction::new(&grid, true, 1, a, 8).unwrap();
        let mut worst: f64 = 0.0;
        for s in 0..40 {
            let c = [0, 1, 2].map(|d| 0.5 + 0.5 * rnd[3 * s + d]);
            f.update([(c, a)].into_iter()).unwrap();
            for comp in 0..3 {
                worst = worst.max((f.volume(0, comp) / v - 1.0).abs());
            }
        }
        println!("d/dx = {d_cells}: max |sum alpha dV / V - 1| = {worst:.2e}");
        let tol = 2e-3 * (6.0f64 / d_cells).powf(1.5);
        assert!(worst < tol, "d/dx = {d_cells}: {worst:e} > {tol:e}");
    }
}

/// A sphere moved by 0.07 cells per step along a diagonal across cells and through the
/// periodic boundary in x, y and z: the volume stays within 2e-3 (d/dx = 6, as above), no point is
/// counted twice, and all `r` are nearest images (|r| < a + h).
#[test]
fn alpha_stays_right_across_cells_and_periodic_boundary() {
    let n = 16;
    let grid = Grid::new([1.0; 3], [n; 3]);
    let h = 1.0 / n as f64;
    let a = 3.0 * h;
    let v = 4.0 / 3.0 * PI * a * a * a;
    let mut f = SolidFraction::new(&grid, true, 1, a, 8).unwrap();
    let mut worst: f64 = 0.0;
    let mut seen = vec![false; 3 * grid.len()];
    for s in 0..120 {
        let t = s as f64 * 0.07 * h;
        let c = [0.9 + t, 0.95 + 0.8 * t, 0.02 - 0.6 * t];
        f.update([(c, a)].into_iter()).unwrap();
        for comp in 0..3 {
            worst = worst.max((f.volume(0, comp) / v - 1.0).abs());
        }
        seen.fill(false);
        for (c, q) in (0..3).flat_map(|c| f.component_points(0, c).iter().map(move |q| (c, q))) {
            let key = c * grid.len() + q.index;
            assert!(!seen[key], "point counted twice at step {s}");
            seen[key] = true;
            let r = (q.r[0].powi(2) + q.r[1].powi(2) + q.r[2].powi(2)).sqrt();
            assert!(r < a + h, "not the nearest image: |r| = {r}");
        }
    }
    println!("moving sphere: max |sum alpha dV / V - 1| = {worst:.2e}");
    assert!(worst < 2e-3, "{worst:e}");
}

/// Too large a sphere for the periodic box is refused rather than double counted.
#[test]
fn oversized_sphere_is_refused() {
    let grid = Grid::new([1.0; 3], [8; 3]);
    assert!(SolidFraction::new(&grid, true, 1, 0.49, 8).is_err());
}
