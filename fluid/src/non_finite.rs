//! Where a step went non-finite: the first stage, in the order of the step, whose output
//! holds a NaN or an infinity, and the first such cell.
//!
//! The stages' outputs survive the step, so this costs nothing until a step fails: the
//! explicit tendency (the AB2 history `h`), the predictor increment after
//! the forcing and the viscous solve (`du`), the pressure correction potential (`phi`),
//! then the corrected velocity and the pressure.

use crate::solver::FluidSolver;

/// A non-finite value: the stage that produced it, the array and the cell (i, j, k).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NonFinite {
    /// Stage of the step, in words.
    pub stage: &'static str,
    /// The array holding it.
    pub field: &'static str,
    /// Cell indices (i, j, k) of its first occurrence.
    pub cell: [usize; 3],
    /// The value (NaN or ±inf).
    pub value: f64,
}

impl FluidSolver {
    /// The first non-finite value of the last step, searched stage by stage (None if all
    /// finite).
    pub(crate) fn locate_non_finite(&self) -> Option<NonFinite> {
        let [hu, hv, hw] = &self.h;
        let [du, dv, dw] = &self.du;
        let stages: [(&'static str, &'static str, &[f64]); 11] = [
            ("advection (AB2 tendency)", "h_u", hu),
            ("advection (AB2 tendency)", "h_v", hv),
            ("advection (AB2 tendency)", "h_w", hw),
            ("predictor (forcing + viscous solve)", "du", du),
            ("predictor (forcing + viscous solve)", "dv", dv),
            ("predictor (forcing + viscous solve)", "dw", dw),
            ("pressure Poisson solve", "phi", &self.phi),
            ("projection (correction)", "u", &self.u),
            ("projection (correction)", "v", &self.v),
            ("projection (correction)", "w", &self.w),
            ("projection (correction)", "p", &self.p),
        ];
        let [nx, ny, _] = self.grid.cells;
        stages.iter().find_map(|&(stage, field, data)| {
            data.iter().position(|x| !x.is_finite()).map(|n| NonFinite {
                stage,
                field,
                cell: [n % nx, (n / nx) % ny, n / (nx * ny)],
                value: data[n],
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use crate::testing::couette;
    use crate::{FluidError, ViscousScheme};

    /// A NaN planted in one velocity cell is reported by the step that meets it, with the
    /// stage that first carries it and that cell.
    #[test]
    fn a_nan_is_reported_with_its_stage_and_cell() {
        let mut s = couette([8, 8, 8], ViscousScheme::CrankNicolson);
        s.step(1e-10).unwrap();
        let at = s.grid.index(3, 4, 5);
        s.v[at] = f64::NAN;
        let e = s.step(1e-10).unwrap_err();
        let FluidError::Diverged { at: Some(nf), .. } = e else {
            panic!("expected a located divergence, got {e:?}");
        };
        assert_eq!(nf.stage, "advection (AB2 tendency)", "{nf:?}");
        // The advective tendency of a neighbouring face reads it first.
        let [i, j, k] = nf.cell;
        let near = |a: usize, b: usize| a.abs_diff(b) <= 1;
        assert!(near(i, 3) && near(j, 4) && near(k, 5), "{nf:?}");
        let msg = e.to_string();
        assert!(
            msg.contains("advection") && msg.contains(&format!("({i}, {j}, {k})")),
            "{msg}"
        );
    }
}
