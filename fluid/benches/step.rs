//! Criterion benchmarks: a full fluid step (Couette, 40^3 and 40x40x80), the Poisson solve
//! alone, and one FFT pair (forward + inverse, complex, length 40, all rows of a 40^3 field).
#![allow(missing_docs)] // criterion_group!/criterion_main! generate undocumented items
use criterion::{Criterion, criterion_group, criterion_main};
use fluid::spectral::{SpectralSolver, YKind};
use fluid::{FluidParams, FluidSolver, Grid};
use rustfft::FftPlanner;
use rustfft::num_complex::Complex64;
use std::hint::black_box;

fn couette(cells: [usize; 3]) -> FluidSolver {
    let size = [
        5e-6 * cells[0] as f64 / 40.0,
        5e-6 * cells[1] as f64 / 40.0,
        5e-6 * cells[2] as f64 / 40.0,
    ];
    let mut p = FluidParams {
        size,
        cells,
        ..FluidParams::default()
    };
    let u = 1e5 * size[1];
    p.wall_velocity = [-0.5 * u, 0.5 * u];
    let mut s = FluidSolver::new(&p).unwrap();
    s.set_linear_shear_profile();
    s
}

fn benches(c: &mut Criterion) {
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "default".into());
    for cells in [[40, 40, 40], [40, 40, 80]] {
        let mut s = couette(cells);
        // 10x the explicit viscous limit, the intended CN use.
        let dt = 10.0 * s.stable_dt().viscous_explicit;
        let name = format!(
            "step couette {}x{}x{} (threads {threads})",
            cells[0], cells[1], cells[2]
        );
        c.bench_function(&name, |b| b.iter(|| black_box(s.step(dt).unwrap())));
        s.reset_timers();
        for _ in 0..50 {
            s.step(dt).unwrap();
        }
        let t = s.timers();
        let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3 / t.steps as f64;
        println!(
            "  stages (ms/step): advection {:.3}, viscous {:.3}, poisson {:.3}, correct {:.3}, diagnostics {:.3}",
            ms(t.advection),
            ms(t.viscous),
            ms(t.poisson),
            ms(t.correct),
            ms(t.diagnostics)
        );
    }
    let g = Grid::new([5e-6; 3], [40, 40, 40]);
    let mut sol = SpectralSolver::new(&g);
    let op = sol.operator(YKind::CentreNeumann, 0.0, 1.0);
    let mut f: Vec<f64> = (0..g.len())
        .map(|q| ((q * 7919) % 1000) as f64 * 1e-3)
        .collect();
    c.bench_function(
        &format!("poisson solve 40^3 walls (threads {threads})"),
        |b| b.iter(|| sol.solve(&op, black_box(&mut f))),
    );
    let mut planner = FftPlanner::<f64>::new();
    let (fwd, inv) = (planner.plan_fft_forward(40), planner.plan_fft_inverse(40));
    let mut buf = vec![Complex64::new(1.0, 0.5); g.len()];
    let mut scratch = vec![
        Complex64::default();
        fwd.get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len())
    ];
    c.bench_function("fft pair 40^3 rows of 40 (serial)", |b| {
        b.iter(|| {
            fwd.process_with_scratch(black_box(&mut buf), &mut scratch);
            inv.process_with_scratch(&mut buf, &mut scratch);
        })
    });
}

criterion_group!(name = step; config = Criterion::default().sample_size(20); targets = benches);
criterion_main!(step);
