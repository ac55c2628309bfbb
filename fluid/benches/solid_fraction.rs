//! Criterion benchmark of the immersed boundary's solid fraction (`SolidFraction::update`,
//! the `Band::add` of `perf` profiles): the 82 spheres of `configs/fig6_dispersed_3um.toml`
//! (d = 0.54 µm, 24³ cells of 0.125 µm, 8 × 8 lines per control volume) at random places,
//! moved a little each iteration as in a coupled run.
#![allow(missing_docs)] // criterion_group!/criterion_main! generate undocumented items
use criterion::{Criterion, criterion_group, criterion_main};
use fluid::Grid;
use fluid::solid_fraction::SolidFraction;
use std::hint::black_box;

fn update(c: &mut Criterion) {
    let grid = Grid::new([3e-6; 3], [24, 24, 24]);
    let (a, count) = (0.27e-6, 82);
    let mut fraction = SolidFraction::new(&grid, false, count, a, 8).unwrap();
    // xorshift: reproducible centres clear of the walls
    let mut x = 12345u64;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    let centres: Vec<[f64; 3]> = (0..count)
        .map(|_| [3e-6 * rnd(), 0.3e-6 + 2.4e-6 * rnd(), 3e-6 * rnd()])
        .collect();
    let mut step = 0u64;
    c.bench_function("solid fraction, 82 spheres d/h 4.3 on 24^3", |b| {
        b.iter(|| {
            step += 1;
            let d = (step % 1000) as f64 * 1e-10;
            fraction
                .update(
                    centres
                        .iter()
                        .map(|p| ([p[0] + d, p[1], p[2] + 0.5 * d], a)),
                )
                .unwrap();
            black_box(fraction.points(0).len())
        })
    });
}

criterion_group!(name = solid_fraction; config = Criterion::default().sample_size(30); targets = update);
criterion_main!(solid_fraction);
