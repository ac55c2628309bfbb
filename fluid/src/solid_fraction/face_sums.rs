//! The face sums of a row, `sum_l min(x, c_l)` over its lines, in scalar code and with
//! AVX2 / AVX-512 where the CPU has them: the same additions in the same order, so the same
//! bits whichever runs.

use super::*;

/// Independent partial sums of [`covered_to`]: the additions are LANES chains, not one, so
/// that they overlap in the pipeline.
pub(super) const LANES: usize = 16;

/// Most face sums taken in one pass over a row's lines: with the AVX-512 kernel (two
/// registers per sum, of 32) ...
pub(super) const FACES: usize = 8;
/// ... and with the others (the AVX2 kernel's four registers per sum, of 16).
pub(super) const AVX2_FACES: usize = 3;

/// `sums[j] = sum_l min(ts[j], c_l)` (m) over the `n x n` half-chords `c_l` (m, >= 0) of
/// a row's lines, `lattice[first + y stride + z]` for `y, z < n`: the lengths of the lines
/// covered between the centre's plane and `x = ts[j]` (`>= 0`, m; all of it for infinity).
/// Line `l = y n + z` is added into lane `l mod LANES`, in increasing `l`, and the lanes
/// pairwise at the end; with AVX-512 (`n` a multiple of 8) or AVX2 (`n` = 4, 8 or a
/// multiple of 16) where the CPU has them ([`crate::simd::level`]), the same additions in
/// the same order, so the same sums bit for bit
/// (`tests::every_level_gives_the_same_fractions`). Up to [`FACES`] sums per pass over the
/// lines with the AVX-512 kernel, [`AVX2_FACES`] with the others.
pub(super) fn covered_to_at(
    level: Level,
    lattice: &[f64],
    first: usize,
    stride: usize,
    n: usize,
    ts: &[f64],
    sums: &mut [f64],
) {
    // The wide code indexes without checks.
    assert!(
        first + (n - 1) * stride + n <= lattice.len() && ts.len() == sums.len(),
        "the row's lines lie in the lattice"
    );
    let most = if level == Level::Avx512 && n.is_multiple_of(8) {
        FACES
    } else {
        AVX2_FACES
    };
    for (t, out) in ts.chunks(most).zip(sums.chunks_mut(most)) {
        match t.len() {
            1 => pass::<1>(level, lattice, first, stride, n, t, out),
            2 => pass::<2>(level, lattice, first, stride, n, t, out),
            3 => pass::<3>(level, lattice, first, stride, n, t, out),
            4 => pass::<4>(level, lattice, first, stride, n, t, out),
            5 => pass::<5>(level, lattice, first, stride, n, t, out),
            6 => pass::<6>(level, lattice, first, stride, n, t, out),
            7 => pass::<7>(level, lattice, first, stride, n, t, out),
            _ => pass::<8>(level, lattice, first, stride, n, t, out),
        }
    }
}

/// One pass of [`covered_to_at`] for `M` sums (`ts.len() == M`), in bounds (checked there).
#[inline(always)]
pub(super) fn pass<const M: usize>(
    level: Level,
    lattice: &[f64],
    first: usize,
    stride: usize,
    n: usize,
    ts: &[f64],
    out: &mut [f64],
) {
    let ts: [f64; M] = std::array::from_fn(|j| ts[j]);
    let sums = match level {
        // SAFETY: `level()` is at most the widest level the CPU has (checked at run time);
        // the lines read lie in `lattice` (the caller's assertion).
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 if n.is_multiple_of(8) => unsafe {
            wide::covered_to_avx512(lattice, first, stride, n, ts)
        },
        // SAFETY: as above.
        #[cfg(target_arch = "x86_64")]
        Level::Avx512 | Level::Avx2 if n == 4 || n == 8 || n.is_multiple_of(16) => unsafe {
            wide::covered_to_avx2(lattice, first, stride, n, ts)
        },
        _ => covered_to(lattice, first, stride, n, ts),
    };
    out.copy_from_slice(&sums);
}

/// The scalar form of [`covered_to_at`].
pub(super) fn covered_to<const M: usize>(
    lattice: &[f64],
    first: usize,
    stride: usize,
    n: usize,
    ts: [f64; M],
) -> [f64; M] {
    let mut lanes = [[0.0f64; LANES]; M];
    let mut l = 0;
    for y in 0..n {
        let from = first + y * stride;
        for &c in &lattice[from..from + n] {
            for (lanes, &t) in lanes.iter_mut().zip(&ts) {
                lanes[l] += if t < c { t } else { c };
            }
            l = (l + 1) % LANES;
        }
    }
    lanes.map(sum_lanes)
}

/// The lanes added pairwise: lane `l` takes lane `l + 8`, then `l + 4`, `l + 2`, `l + 1`.
pub(super) fn sum_lanes(mut lanes: [f64; LANES]) -> f64 {
    let mut width = LANES;
    while width > 1 {
        width /= 2;
        for l in 0..width {
            lanes[l] += lanes[l + width];
        }
    }
    lanes[0]
}

/// [`covered_to`] in AVX-512 (8 lines per instruction, the 16 lanes in two registers per
/// sum) and AVX2 (4 per instruction, four registers per sum). `MINPD a, b` is
/// `a < b ? a : b`, the select of the scalar code, operand for operand; the lanes are added
/// pairwise in its order.
#[cfg(target_arch = "x86_64")]
mod wide {
    use std::arch::x86_64::*;

    /// The 16 lanes of [`super::covered_to`] for `n` a multiple of 8: vector `q` of run
    /// `y` holds lines `y n + 8 q ..`, lanes `0..8` or `8..16` by the parity of `y n / 8 + q`.
    ///
    /// # Safety
    /// The CPU has AVX-512F; `first + (n - 1) stride + n <= lattice.len()`.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn covered_to_avx512<const M: usize>(
        lattice: &[f64],
        first: usize,
        stride: usize,
        n: usize,
        ts: [f64; M],
    ) -> [f64; M] {
        let tv = ts.map(|t| _mm512_set1_pd(t));
        // `lo` takes the next vector, then the two swap: with an even number of vectors
        // (n² / 8) they end as lanes 0..8 and 8..16.
        let (mut lo, mut hi) = ([_mm512_setzero_pd(); M], [_mm512_setzero_pd(); M]);
        let base = lattice.as_ptr();
        for y in 0..n {
            for q in 0..n / 8 {
                // SAFETY: within the lines of the row (the caller's bound).
                let c = unsafe { _mm512_loadu_pd(base.add(first + y * stride + 8 * q)) };
                let sum: [__m512d; M] =
                    std::array::from_fn(|j| _mm512_add_pd(lo[j], _mm512_min_pd(tv[j], c)));
                (lo, hi) = (hi, sum);
            }
        }
        // Lanes l += l + 8, then the rest as `sum4`.
        std::array::from_fn(|j| {
            let s8 = _mm512_add_pd(lo[j], hi[j]);
            sum4(_mm256_add_pd(
                _mm512_castpd512_pd256(s8),
                _mm512_extractf64x4_pd::<1>(s8),
            ))
        })
    }

    /// Four lanes added as the scalar code does: lanes 0, 1 take 2, 3, then lane 0 takes 1.
    #[target_feature(enable = "avx")]
    fn sum4(s4: __m256d) -> f64 {
        let s2 = _mm_add_pd(_mm256_castpd256_pd128(s4), _mm256_extractf128_pd::<1>(s4));
        _mm_cvtsd_f64(_mm_add_sd(s2, _mm_unpackhi_pd(s2, s2)))
    }

    /// As [`covered_to_avx512`], four lines per instruction, for `n` = 4, 8 or a multiple of
    /// 16: vector `q` of run `y` goes into lanes `4 r ..`, `r = (y n / 4 + q) mod 4`.
    ///
    /// # Safety
    /// The CPU has AVX2; `n` is 4, 8 or a multiple of 16; `first + (n - 1) stride + n <=
    /// lattice.len()`.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn covered_to_avx2<const M: usize>(
        lattice: &[f64],
        first: usize,
        stride: usize,
        n: usize,
        ts: [f64; M],
    ) -> [f64; M] {
        let tv = ts.map(|t| _mm256_set1_pd(t));
        let mut acc = [[_mm256_setzero_pd(); M]; 4];
        let base = lattice.as_ptr();
        let add = |acc: &mut [__m256d; M], at: usize| {
            // SAFETY: within the lines of the row (the caller's bound).
            let c = unsafe { _mm256_loadu_pd(base.add(at)) };
            for (a, t) in acc.iter_mut().zip(&tv) {
                *a = _mm256_add_pd(*a, _mm256_min_pd(*t, c));
            }
        };
        let [a0, a1, a2, a3] = &mut acc;
        match n {
            // Four runs of one vector.
            4 => {
                add(a0, first);
                add(a1, first + stride);
                add(a2, first + 2 * stride);
                add(a3, first + 3 * stride);
            }
            // Two runs of two vectors.
            8 => {
                for y in (0..8).step_by(2) {
                    let from = first + y * stride;
                    add(a0, from);
                    add(a1, from + 4);
                    add(a2, from + stride);
                    add(a3, from + stride + 4);
                }
            }
            // Runs of whole groups of four vectors (`n` a multiple of 16).
            _ => {
                for y in 0..n {
                    let from = first + y * stride;
                    for q in (0..n / 4).step_by(4) {
                        add(a0, from + 4 * q);
                        add(a1, from + 4 * q + 4);
                        add(a2, from + 4 * q + 8);
                        add(a3, from + 4 * q + 12);
                    }
                }
            }
        }
        // Lanes 0-3 and 4-7 take 8-11 and 12-15, then 0-3 takes 4-7, then as `sum4`.
        std::array::from_fn(|j| {
            sum4(_mm256_add_pd(
                _mm256_add_pd(acc[0][j], acc[2][j]),
                _mm256_add_pd(acc[1][j], acc[3][j]),
            ))
        })
    }
}
