//! Plane-parallel loops over the grid (rayon over z-planes, which are contiguous).

use rayon::prelude::*;

/// Calls `f(i, j, k, &mut a[id])` for every point, parallel over k-planes.
pub(crate) fn update(
    n: [usize; 3],
    a: &mut [f64],
    f: impl Fn(usize, usize, usize, &mut f64) + Sync,
) {
    let [nx, ny, _] = n;
    a.par_chunks_mut(nx * ny).enumerate().for_each(|(k, pa)| {
        for j in 0..ny {
            for i in 0..nx {
                f(i, j, k, &mut pa[i + nx * j]);
            }
        }
    });
}
