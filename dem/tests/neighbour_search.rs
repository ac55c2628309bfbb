//! Property test: the cell list finds exactly the pairs of an all-pairs search on random dense
//! packings (overlaps allowed, mixed radii, periodic and walled boxes, 1 to many cells per
//! direction), and the Verlet list stays complete until a rebuild is due.

#![allow(clippy::needless_range_loop)] // component loops mirror the formulas

use dem::geometry::Domain;
use dem::neighbour::{NeighbourList, all_pairs};
use dem::rng::Rng;

fn random_cloud(
    rng: &mut Rng,
    n: usize,
    l: [f64; 3],
    r_lo: f64,
    r_hi: f64,
) -> (Vec<[f64; 3]>, Vec<f64>) {
    let x = (0..n)
        .map(|_| {
            [
                rng.uniform(0.0, l[0]),
                rng.uniform(0.0, l[1]),
                rng.uniform(0.0, l[2]),
            ]
        })
        .collect();
    let r = (0..n).map(|_| rng.uniform(r_lo, r_hi)).collect();
    (x, r)
}

/// 60 random cases (seeded): N up to 800, phi up to ~0.6 counting overlaps, radii varying up
/// to 2x, boxes from 2 to ~10 reaches per side, walls or periodic y. Equality of pair sets is
/// exact (same comparison as the reference).
#[test]
fn cell_list_equals_all_pairs() {
    let mut rng = Rng::new(2024);
    let mut total_pairs = 0;
    for case in 0..60 {
        let y_walls = case % 2 == 0;
        let r_hi = 0.27e-6 * rng.uniform(1.0, 2.0);
        let range = rng.uniform(0.0, 100e-9);
        let skin = rng.uniform(10e-9, 100e-9);
        let reach = 2.0 * r_hi + range + skin;
        let l = [
            reach * rng.uniform(2.0, 10.0),
            reach * rng.uniform(if y_walls { 0.5 } else { 2.0 }, 10.0),
            reach * rng.uniform(2.0, 10.0),
        ];
        let vol = l[0] * l[1] * l[2];
        let phi = rng.uniform(0.05, 0.6);
        let vp = 4.0 / 3.0 * std::f64::consts::PI * (0.75 * r_hi).powi(3);
        let n = ((phi * vol / vp) as usize).clamp(2, 800);
        let (x, r) = random_cloud(&mut rng, n, l, 0.5 * r_hi, r_hi);
        let d = Domain::new(l, y_walls);
        let mut list = NeighbourList::new(d, n, r_hi, range, skin).unwrap();
        list.build(&x, &r);
        let mut got = list.pairs();
        got.sort_unstable();
        let want = all_pairs(&d, &x, &r, range + skin);
        assert_eq!(got, want, "case {case}: cells {:?}, n {n}", list.cells());
        total_pairs += want.len();
    }
    assert!(total_pairs > 10_000, "too few pairs tested: {total_pairs}");
}

/// After moves below skin/2 without rebuild, every pair within r_i + r_j + range is listed;
/// a move beyond skin/2 triggers the rebuild.
#[test]
fn verlet_skin_keeps_list_complete() {
    let mut rng = Rng::new(7);
    let l = [4e-6, 4e-6, 4e-6];
    let d = Domain::new(l, false);
    let (range, skin) = (60e-9, 50e-9);
    let (x0, r) = random_cloud(&mut rng, 400, l, 0.2e-6, 0.27e-6);
    let mut list = NeighbourList::new(d, x0.len(), 0.27e-6, range, skin).unwrap();
    list.build(&x0, &r);
    let mut x = x0.clone();
    for _ in 0..5 {
        x.copy_from_slice(&x0);
        for xi in x.iter_mut() {
            for c in xi.iter_mut() {
                *c += rng.uniform(-0.28, 0.28) * skin; // |move| < sqrt(3) 0.28 skin < skin/2
            }
            d.wrap(xi);
        }
        assert!(
            !list.update(&x, &r),
            "rebuilt although nothing moved skin/2"
        );
        let mut listed = list.pairs();
        listed.sort_unstable();
        for p in all_pairs(&d, &x, &r, range) {
            assert!(listed.binary_search(&p).is_ok(), "pair {p:?} missing");
        }
    }
    x[0][0] = (x[0][0] + 0.6 * skin) % l[0];
    assert!(list.update(&x, &r));
}
