//! Criterion benchmarks: a full fluid step (Couette, 40^3 and 40x40x80; Crank-Nicolson and
//! AB2 viscous), the Poisson solve alone, and the FFT work a real Poisson solve cannot avoid:
//! one forward + inverse real FFT pair over the periodic directions of a 40^3 field (x rows
//! packed two per complex transform, then z over the nx/2 + 1 modes), without the transposes.
//! At the end it prints the two ratio targets of the fluid step, measured side by side ([`targets`]).
#![allow(missing_docs)] // criterion_group!/criterion_main! generate undocumented items
use criterion::{Criterion, criterion_group, criterion_main};
use fluid::spectral::{SpectralSolver, YKind, YOperator};
use fluid::{FluidParams, FluidSolver, Grid, ViscousScheme};
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::hint::black_box;
use std::sync::Arc;

fn couette(cells: [usize; 3], viscous: ViscousScheme) -> FluidSolver {
    let size = [
        5e-6 * cells[0] as f64 / 40.0,
        5e-6 * cells[1] as f64 / 40.0,
        5e-6 * cells[2] as f64 / 40.0,
    ];
    let mut p = FluidParams {
        size,
        cells,
        viscous,
        ..FluidParams::default()
    };
    let u = 1e5 * size[1];
    p.wall_velocity = [-0.5 * u, 0.5 * u];
    let mut s = FluidSolver::new(&p).unwrap();
    s.set_linear_shear_profile();
    s
}

/// The 40^3 pressure problem of the benches: the solver, its operator (walls, Neumann) and a
/// non-trivial right-hand side.
fn poisson_40() -> (SpectralSolver, YOperator, Vec<f64>) {
    let g = Grid::new([5e-6; 3], [40, 40, 40]);
    let sol = SpectralSolver::new(&g);
    let op = sol.operator(YKind::CentreNeumann, 0.0, 1.0);
    let rhs = (0..g.len())
        .map(|q| ((q * 7919) % 1000) as f64 * 1e-3)
        .collect();
    (sol, op, rhs)
}

/// The FFT work a real 40^3 Poisson solve cannot avoid: 40 x 20 packed x rows and 21 x 40
/// z rows per plane of modes, forward and inverse, for all 40 values of y (here as
/// contiguous batches, without the transposes).
struct RealFftPair {
    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    xrows: Vec<Complex64>,
    zrows: Vec<Complex64>,
    scratch: Vec<Complex64>,
}

impl RealFftPair {
    fn new() -> Self {
        let mut planner = FftPlanner::<f64>::new();
        let (fwd, inv) = (planner.plan_fft_forward(40), planner.plan_fft_inverse(40));
        let scratch_len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        let mut pair = Self {
            fwd,
            inv,
            xrows: vec![Complex64::default(); 40 * 20 * 40],
            zrows: vec![Complex64::default(); 21 * 40 * 40],
            scratch: vec![Complex64::default(); scratch_len],
        };
        pair.reset();
        pair
    }

    /// Ordinary data again (unnormalised transforms grow it 40x a pair; inf or NaN would
    /// not slow them, but a median should see ordinary data).
    fn reset(&mut self) {
        self.xrows.fill(Complex64::new(1.0, 0.5));
        self.zrows.fill(Complex64::new(1.0, 0.5));
    }

    /// Forward x and z, then inverse z and x.
    fn run(&mut self) {
        let scr = &mut self.scratch;
        self.fwd
            .process_with_scratch(black_box(&mut self.xrows), scr);
        self.fwd.process_with_scratch(&mut self.zrows, scr);
        self.inv.process_with_scratch(&mut self.zrows, scr);
        self.inv.process_with_scratch(&mut self.xrows, scr);
    }
}

fn benches(c: &mut Criterion) {
    let threads = std::env::var("RAYON_NUM_THREADS").unwrap_or_else(|_| "default".into());
    for (cells, viscous) in [
        ([40, 40, 40], ViscousScheme::CrankNicolson),
        ([40, 40, 80], ViscousScheme::CrankNicolson),
        ([40, 40, 40], ViscousScheme::AdamsBashforth2),
    ] {
        let mut s = couette(cells, viscous);
        // CN: 10x the explicit viscous limit, the intended use; AB2: half its limit.
        let dt = match viscous {
            ViscousScheme::CrankNicolson => 10.0,
            ViscousScheme::AdamsBashforth2 => 0.5,
        } * s.stable_dt().viscous_explicit;
        let name = format!(
            "step couette {}x{}x{} {viscous:?} (threads {threads})",
            cells[0], cells[1], cells[2]
        );
        c.bench_function(&name, |b| b.iter(|| black_box(s.step(dt).unwrap())));
        // The whole measurement loop on a pool worker, as the fluid process runs its steps
        // (`fluid::process`): no hand-over from the caller thread per parallel loop.
        c.bench_function(&format!("{name} in a rayon worker"), |b| {
            rayon::scope(|_| b.iter(|| black_box(s.step(dt).unwrap())))
        });
        s.reset_timers();
        rayon::scope(|_| {
            for _ in 0..50 {
                s.step(dt).unwrap();
            }
        });
        print_stages("stages (ms/step, in a rayon worker)", s.timers());
    }
    let (mut sol, op, mut f) = poisson_40();
    c.bench_function(
        &format!("poisson solve 40^3 walls (threads {threads})"),
        |b| b.iter(|| sol.solve(&op, black_box(&mut f))),
    );
    c.bench_function(
        &format!("poisson solve 40^3 walls (threads {threads}) in a rayon worker"),
        |b| rayon::scope(|_| b.iter(|| sol.solve(&op, black_box(&mut f)))),
    );
    let mut pair = RealFftPair::new();
    let mut buf = vec![Complex64::new(1.0, 0.5); f.len()];
    c.bench_function("fft pair 40^3 rows of 40 (serial)", |b| {
        b.iter(|| {
            pair.fwd
                .process_with_scratch(black_box(&mut buf), &mut pair.scratch);
            pair.inv.process_with_scratch(&mut buf, &mut pair.scratch);
        })
    });
    c.bench_function(
        "real fft pair 40^3 over x and z (serial, no transposes)",
        |b| b.iter(|| pair.run()),
    );
}

/// Prints the mean time per step of each stage in `t` (ms), after `label`.
fn print_stages(label: &str, t: &fluid::StageTimers) {
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3 / t.steps as f64;
    println!(
        "  {label}: advection {:.3}, viscous {:.3}, poisson (divergence + solve) {:.3}, \
         correct {:.3}, diagnostics {:.3}",
        ms(t.advection),
        ms(t.viscous),
        ms(t.poisson),
        ms(t.correct),
        ms(t.diagnostics)
    );
}

/// Median of `reps` calls of `timed`, each returning the seconds it measured.
fn median_s(reps: usize, mut timed: impl FnMut() -> f64) -> f64 {
    let mut t: Vec<f64> = (0..reps).map(|_| timed()).collect();
    t.sort_by(f64::total_cmp);
    t[reps / 2]
}

/// Seconds one call of `f` takes.
fn time_s(f: impl FnOnce()) -> f64 {
    let t0 = std::time::Instant::now();
    f();
    t0.elapsed().as_secs_f64()
}

/// The two ratio targets of the fluid step, measured side by side on a pool worker after the criterion
/// runs: an AB2 40^3 Couette step against one Poisson solve (target <= 3), and the Poisson
/// solve against the serial real FFT pair over the grid (target <= 2). The Poisson
/// right-hand side is the same non-trivial field every time (solved in place, a field
/// decays to zeros, which the criterion rows above do not mind but a median should not see).
fn targets(_c: &mut Criterion) {
    // Not when criterion only lists or smoke-tests the benches.
    if std::env::args().any(|a| a == "--list" || a == "--test") {
        return;
    }
    let threads = rayon::current_num_threads();
    let reps = 300;
    let mut s = couette([40, 40, 40], ViscousScheme::AdamsBashforth2);
    let dt = 0.5 * s.stable_dt().viscous_explicit;
    let (mut sol, op, rhs) = poisson_40();
    let mut f = rhs.clone();
    let mut pair = RealFftPair::new();
    let (step, poisson, fft) = rayon::scope(|_| {
        s.reset_timers();
        let step = median_s(reps, || {
            time_s(|| {
                black_box(s.step(dt).unwrap());
            })
        });
        let poisson = median_s(reps, || {
            f.copy_from_slice(&rhs);
            time_s(|| sol.solve(&op, black_box(&mut f)))
        });
        let fft = median_s(reps, || {
            pair.reset();
            time_s(|| pair.run())
        });
        (step, poisson, fft)
    });
    println!(
        "targets ({threads} threads, medians of {reps}, on a pool worker): \
         AB2 40^3 step {:.3} ms = {:.2}x one Poisson solve (target <= 3); \
         Poisson {:.3} ms = {:.2}x the serial real FFT pair {:.3} ms (target <= 2)",
        step * 1e3,
        step / poisson,
        poisson * 1e3,
        poisson / fft,
        fft * 1e3
    );
    let t = s.timers();
    print_stages(&format!("its stages (ms/step, means of the {reps})"), t);
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3 / t.steps as f64;
    // The same ratio with the Poisson stage as it runs inside the step (the divergence
    // formed, the caches as the other stages leave them), means over the same steps.
    println!(
        "  inside the step: the step {:.3} ms = {:.2}x its Poisson stage {:.3} ms",
        ms(t.total()),
        t.total().as_secs_f64() / t.poisson.as_secs_f64(),
        ms(t.poisson)
    );
}

criterion_group!(name = step; config = Criterion::default().sample_size(20); targets = benches, targets);
criterion_main!(step);
