//! The solver's state in a checkpoint: everything a step reads from the previous
//! ones, so that a restored solver continues bitwise as if never stopped.
//!
//! Carried from step to step are the velocity and pressure (SMAC updates `p` incrementally),
//! the AB2 history (the tendency of the last step, `h`, and its `dt`) and the time.
//! Everything else is rebuilt: the Helmholtz factors are a pure function of `dt`
//! (refactored on the first step), and `du`, `div`, `phi` are overwritten before they are
//! read.

use slurry_kit::checkpoint::{CheckpointError, StateReader, StateWriter};

use crate::solver::FluidSolver;

impl FluidSolver {
    /// Writes the state into `w` (datasets `u`, `v`, `w`, `p`, `h_old_u|v|w`, `time`,
    /// `dt_old`; SI units; NaN `dt_old` before the first step).
    pub fn save_state(&self, w: &StateWriter) -> Result<(), CheckpointError> {
        w.u64s("cells", &self.grid.cells.map(|c| c as u64))?;
        w.f64s("u", &self.u)?;
        w.f64s("v", &self.v)?;
        w.f64s("w", &self.w)?;
        w.f64s("p", &self.p)?;
        for (name, h) in ["h_old_u", "h_old_v", "h_old_w"].iter().zip(&self.h) {
            w.f64s(name, h)?;
        }
        w.f64("time", self.time)?;
        w.f64("dt_old", self.dt_old.unwrap_or(f64::NAN))
    }

    /// Restores the state written by [`Self::save_state`] into a solver built for the same
    /// grid (the error names the dataset that does not fit).
    pub fn restore_state(&mut self, r: &StateReader) -> Result<(), CheckpointError> {
        let cells = r.u64s("cells", Some(3))?;
        if cells != self.grid.cells.map(|c| c as u64) {
            return Err(CheckpointError(format!(
                "the checkpoint's grid is {cells:?} cells, the run's is {:?}",
                self.grid.cells
            )));
        }
        let n = self.grid.len();
        // First: a read that fails below leaves the velocity partly replaced.
        self.maxima = None;
        self.u = r.f64s("u", n)?;
        self.v = r.f64s("v", n)?;
        self.w = r.f64s("w", n)?;
        self.p = r.f64s("p", n)?;
        for (name, h) in ["h_old_u", "h_old_v", "h_old_w"].iter().zip(&mut self.h) {
            *h = r.f64s(name, n)?;
        }
        self.time = r.f64("time")?;
        let dt_old = r.f64("dt_old")?;
        self.dt_old = dt_old.is_finite().then_some(dt_old);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::testing::couette;
    use crate::{FluidSolver, ViscousScheme};
    use slurry_kit::checkpoint::{StateReader, StateWriter};

    fn solver(viscous: ViscousScheme) -> FluidSolver {
        let mut s = couette([12, 10, 8], viscous);
        // A perturbation, so that every term of the step is exercised.
        let n = s.u.len();
        for (i, x) in crate::testing::noise(n, 3).iter().enumerate() {
            s.u[i] += 1e-3 * x;
            s.w[i] += 1e-3 * x * x;
        }
        s
    }

    /// Stopping after 5 steps, saving, restoring into a fresh solver and stepping 5 more
    /// gives bitwise the fields of 10 uninterrupted steps (both viscous schemes).
    #[test]
    fn restored_solver_continues_bitwise() {
        for viscous in [ViscousScheme::CrankNicolson, ViscousScheme::AdamsBashforth2] {
            let dt = 1e-10;
            let mut a = solver(viscous);
            for _ in 0..10 {
                a.step(dt).unwrap();
            }
            let mut b = solver(viscous);
            for _ in 0..5 {
                b.step(dt).unwrap();
            }
            let dir = std::env::temp_dir().join(format!("fluid-ckpt-{}", std::process::id()));
            std::fs::create_dir_all(&dir).unwrap();
            let w = StateWriter::create(&dir, "fluid", 5).unwrap();
            b.save_state(&w).unwrap();
            w.commit().unwrap();
            let mut c = solver(viscous);
            c.restore_state(&StateReader::open(&dir, "fluid", 5).unwrap())
                .unwrap();
            let _ = std::fs::remove_dir_all(&dir);
            for _ in 0..5 {
                c.step(dt).unwrap();
            }
            let bits = |f: &[f64]| f.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            for (x, y) in [(&a.u, &c.u), (&a.v, &c.v), (&a.w, &c.w), (&a.p, &c.p)] {
                assert_eq!(bits(x), bits(y), "{viscous:?}");
            }
            assert_eq!(a.time.to_bits(), c.time.to_bits());
        }
    }
}
