//! Boundary conditions on the stored fields: `v = 0` on the wall face `y = 0` (the other
//! wall conditions enter through the stencils' ghost values; x and z are periodic by indexing).

use crate::solver::FluidSolver;

impl FluidSolver {
    /// Re-imposes the no-penetration condition on the wall face (no-op if periodic in y).
    pub(crate) fn boundary(&mut self) {
        if !self.stencil.walls {
            return;
        }
        let [nx, ny, nz] = self.stencil.n;
        for k in 0..nz {
            self.v[k * nx * ny..k * nx * ny + nx].fill(0.0);
        }
    }
}
