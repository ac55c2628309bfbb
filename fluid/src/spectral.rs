//! Direct solver of `(sigma + beta * Laplacian) phi = rhs` on the staggered grid: FFTs in the
//! periodic directions, a tridiagonal (Thomas) solve per Fourier mode in y with walls.
//!
//! The discrete operator is the second-order 7-point Laplacian of the staggered grid, so it is
//! diagonalised exactly by discrete Fourier modes in every periodic direction with the
//! modified wavenumbers `lambda(k) = (2 - 2 cos(2 pi k / n)) / h^2` (Schumann & Sweet 1988;
//! CaNS, Costa 2018, sec. 2.2). In y with walls each mode is tridiagonal; the rows next to the
//! walls depend on where the unknown lives ([`YKind`]).
//!
//! Transforms: the real fields are transformed with rustfft's *complex* FFT (real data in the
//! real part). The u and w Helmholtz problems share one operator, so they are solved together
//! as `u + i w` ([`SpectralSolver::solve_pair`]): the operator is real and even in the
//! wavenumber, hence maps the real and imaginary parts independently and no transform work is
//! wasted there. Pressure and v go alone through a real-to-complex path
//! ([`SpectralSolver::solve`]): two x rows per complex transform, and only the `nx/2 + 1`
//! non-negative x modes transposed, transformed in z and solved in y. Plans, modified
//! wavenumbers, the per-mode Thomas factors and all buffers are made once; a solve does not
//! allocate. The transposes, forward and back, move blocks of 4 planes so that each cache
//! line of the strided side is read once per block.
//!
//! Data path (`i`, `j`, `k` = x, y, z indices):
//! field `[k][j][i]` -> FFT x (rows contiguous) -> transpose to `[i][j][k]` -> FFT z ->
//! tridiagonal solve (or FFT) in y -> inverse FFT z -> transpose back -> inverse FFT x.
//! Every stage is parallel over planes (`k` planes before the transpose, `i` planes after).
//! The transpose back is a gather: each block of 4 k-planes reads its modes from the
//! `[i][j][k]` spectrum while it fills the rows of its inverse x transforms. The real path also
//! separates its packed row pairs while transposing forward, and each k-plane is loaded
//! (or packed) and transformed in one pass, and transformed back and stored in one.

use std::f64::consts::PI;
use std::sync::Arc;

use rayon::prelude::*;
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};

use crate::grid::Grid;
use crate::simd::multiversion;

/// Where the unknown lives in y, which fixes the wall rows of the y-operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum YKind {
    /// Periodic in y: diagonal in Fourier space (`lambda_y` as in x and z).
    Periodic,
    /// Cell-centred with homogeneous Neumann walls (pressure, `d phi / dy = 0`):
    /// ghost `phi(-1) = phi(0)`, so the wall rows have `-1/dy^2` on the diagonal.
    CentreNeumann,
    /// Cell-centred with homogeneous Dirichlet walls imposed by the image ghost
    /// `phi(-1) = -phi(0)` (u and w increments): wall rows have `-3/dy^2` on the diagonal.
    CentreDirichlet,
    /// On y-faces with the wall on face 0 (v increments): `phi(0) = 0` and `phi(ny) = 0`.
    FaceDirichlet,
}

/// Precomputed per-mode data for one operator `sigma + beta * Laplacian` and [`YKind`].
#[derive(Debug, Clone)]
pub struct YOperator {
    kind: YKind,
    sigma: f64,
    beta: f64,
    /// The off-diagonals `beta / dy^2` of the tridiagonal rows (walls), in the units of
    /// `sigma`.
    off: f64,
    /// Thomas `1 / den_j` per mode (walls) or `1 / eigenvalue` per mode (periodic),
    /// layout `[i][j][k]`; 0 where the equation is replaced by `phi = 0`. (The other
    /// Thomas factor, `c'_j = off / den_j`, is taken as `off * inv` when solving rather
    /// than stored: one array fewer to read, and the working set of a 40³ solve fits L2.)
    inv: Vec<f64>,
}

impl YOperator {
    /// The `sigma` the factors were made for.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }
    /// The `beta` the factors were made for, m^2.
    pub fn beta(&self) -> f64 {
        self.beta
    }
    /// The kind of unknown.
    pub fn kind(&self) -> YKind {
        self.kind
    }
}

/// Shared FFT machinery and work buffers for all the direct solves on one grid.
pub struct SpectralSolver {
    n: [usize; 3],
    inv_h2: [f64; 3],
    fft_x: [Arc<dyn Fft<f64>>; 2],
    fft_z: [Arc<dyn Fft<f64>>; 2],
    fft_y: [Arc<dyn Fft<f64>>; 2],
    lam_x: Vec<f64>,
    lam_y: Vec<f64>,
    lam_z: Vec<f64>,
    /// Layout `[k][j][i]`.
    buf_a: Vec<Complex64>,
    /// Layout `[i][j][k]`.
    buf_b: Vec<Complex64>,
    scratch_a: Vec<Complex64>,
    scratch_a_len: usize,
    scratch_b: Vec<Complex64>,
    scratch_b_len: usize,
    /// The real path's packed row pairs, `ny/2` (rounded up) x rows per k-plane: the input of
    /// the forward x transform, and its spectrum until it is separated and transposed.
    rows: Vec<Complex64>,
}

impl std::fmt::Debug for SpectralSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SpectralSolver")
            .field("n", &self.n)
            .finish()
    }
}

/// Modified wavenumbers `(2 - 2 cos(2 pi m / n)) / h^2`, 1/m^2, of the 3-point second
/// difference, for `m = 0..n`.
pub fn modified_wavenumbers(n: usize, h: f64) -> Vec<f64> {
    (0..n)
        .map(|m| (2.0 - 2.0 * (2.0 * PI * m as f64 / n as f64).cos()) / (h * h))
        .collect()
}

impl SpectralSolver {
    /// Plans and buffers for `grid` (allocates; call once).
    pub fn new(grid: &Grid) -> Self {
        let n = grid.cells;
        let [dx, dy, dz] = grid.spacing;
        let mut planner = FftPlanner::<f64>::new();
        let fft_x = [
            planner.plan_fft_forward(n[0]),
            planner.plan_fft_inverse(n[0]),
        ];
        let fft_y = [
            planner.plan_fft_forward(n[1]),
            planner.plan_fft_inverse(n[1]),
        ];
        let fft_z = [
            planner.plan_fft_forward(n[2]),
            planner.plan_fft_inverse(n[2]),
        ];
        let scr = |f: &[Arc<dyn Fft<f64>>; 2]| {
            f[0].get_inplace_scratch_len()
                .max(f[1].get_inplace_scratch_len())
        };
        let scratch_a_len = scr(&fft_x).max(1);
        // The i-plane stage needs the z scratch, or a y line plus the y scratch.
        let scratch_b_len = scr(&fft_z).max(n[1] + scr(&fft_y)).max(1);
        let len = grid.len();
        Self {
            n,
            inv_h2: [1.0 / (dx * dx), 1.0 / (dy * dy), 1.0 / (dz * dz)],
            lam_x: modified_wavenumbers(n[0], dx),
            lam_y: modified_wavenumbers(n[1], dy),
            lam_z: modified_wavenumbers(n[2], dz),
            fft_x,
            fft_y,
            fft_z,
            buf_a: vec![Complex64::default(); len],
            buf_b: vec![Complex64::default(); len],
            scratch_a: vec![Complex64::default(); scratch_a_len * n[2]],
            scratch_a_len,
            scratch_b: vec![Complex64::default(); scratch_b_len * n[0]],
            scratch_b_len,
            rows: vec![Complex64::default(); n[0] * n[1].div_ceil(2) * n[2]],
        }
    }

    /// Factors of `sigma + beta * Laplacian` for unknowns of `kind` (allocates; setup only).
    pub fn operator(&self, kind: YKind, sigma: f64, beta: f64) -> YOperator {
        let len = self.n[0] * self.n[1] * self.n[2];
        let mut op = YOperator {
            kind,
            sigma: f64::NAN,
            beta: f64::NAN,
            off: 0.0,
            inv: vec![0.0; len],
        };
        self.refactor(&mut op, sigma, beta);
        op
    }

    /// Recomputes the factors of `op` for new `sigma`, `beta` (no allocation; e.g. when the
    /// Crank-Nicolson coefficient `nu dt / 2` changes with dt). No-op if unchanged.
    pub fn refactor(&self, op: &mut YOperator, sigma: f64, beta: f64) {
        if op.sigma == sigma && op.beta == beta {
            return;
        }
        op.sigma = sigma;
        op.beta = beta;
        let [nx, ny, nz] = self.n;
        let c = beta * self.inv_h2[1];
        op.off = c;
        if op.kind == YKind::Periodic {
            for i in 0..nx {
                for j in 0..ny {
                    for k in 0..nz {
                        let eig = sigma - beta * (self.lam_x[i] + self.lam_y[j] + self.lam_z[k]);
                        // The singular mean mode of the Poisson problem is set to 0.
                        op.inv[(i * ny + j) * nz + k] = if eig == 0.0 { 0.0 } else { 1.0 / eig };
                    }
                }
            }
            return;
        }
        // Tridiagonal in y: sub_j phi_{j-1} + diag_j phi_j + sup_j phi_{j+1}.
        let wall_diag = match op.kind {
            YKind::CentreNeumann => -c,
            YKind::CentreDirichlet => -3.0 * c,
            YKind::FaceDirichlet | YKind::Periodic => -2.0 * c,
        };
        for i in 0..nx {
            for k in 0..nz {
                let diag0 = sigma - beta * (self.lam_x[i] + self.lam_z[k]);
                // Mean mode of the Neumann Poisson problem is singular: replace row 0 by
                // phi_0 = 0 (fixes the gauge; the dropped row holds by compatibility).
                // FaceDirichlet: row 0 is the wall face, phi_0 = 0 for every mode.
                let pin_row0 = op.kind == YKind::FaceDirichlet
                    || (op.kind == YKind::CentreNeumann && diag0 == 0.0);
                let mut cprev = 0.0;
                for j in 0..ny {
                    let id = (i * ny + j) * nz + k;
                    if j == 0 && pin_row0 {
                        op.inv[id] = 0.0;
                        cprev = 0.0;
                        continue;
                    }
                    let ydiag = if (j == 0 || j == ny - 1) && op.kind != YKind::FaceDirichlet {
                        wall_diag
                    } else {
                        -2.0 * c
                    };
                    let sub = if j == 0 { 0.0 } else { c };
                    let sup = if j + 1 < ny { c } else { 0.0 };
                    let den = diag0 + ydiag - sub * cprev;
                    op.inv[id] = 1.0 / den;
                    cprev = sup / den;
                }
            }
        }
    }

    /// Solves `op` in place for one real field (layout of [`Grid::index`]).
    ///
    /// Real-to-complex in x: two neighbouring rows `a`, `b` go through one complex FFT as
    /// `a + i b` and are separated by the Hermitian symmetry
    /// `A(m) = (Z(m) + conj Z(n - m)) / 2`, `B(m) = (Z(m) - conj Z(n - m)) / 2i`; only the
    /// `nx/2 + 1` non-negative x modes are transposed, transformed in z and solved in y (the
    /// others are their conjugates, as the operator is real and even in the wavenumber), and
    /// the inverse rebuilds the full spectra of the pair. Half the work of the complex path.
    pub fn solve(&mut self, op: &YOperator, field: &mut [f64]) {
        let [nx, ny, nz] = self.n;
        let nxh = nx / 2 + 1;
        let pairs = ny.div_ceil(2);
        let sa = self.scratch_a_len;
        // Forward FFT in x: per k-plane, the ny/2 packed rows go through one batched call and
        // stay packed in `rows` (`[k][q][i]`).
        let fx = &self.fft_x[0];
        self.rows
            .par_chunks_mut(pairs * nx)
            .zip(self.scratch_a.par_chunks_mut(sa))
            .enumerate()
            .for_each(|(k, (z, scr))| {
                let src = &field[k * nx * ny..(k + 1) * nx * ny];
                // Rows 2q and 2q + 1 packed as row q (the last pair of an odd ny has one row).
                for (zq, pair) in z.chunks_exact_mut(nx).zip(src.chunks(2 * nx)) {
                    let (ra, rb) = pair.split_at(nx);
                    if rb.is_empty() {
                        for (x, &a) in zq.iter_mut().zip(ra) {
                            *x = Complex64::new(a, 0.0);
                        }
                    } else {
                        for ((x, &a), &b) in zq.iter_mut().zip(ra).zip(rb) {
                            *x = Complex64::new(a, b);
                        }
                    }
                }
                fx.process_with_scratch(z, scr);
            });
        // The pairs separated and transposed to `[m][j][k]` in one pass over `rows`.
        unpack_transpose(&self.rows, &mut self.buf_b, self.n);
        self.solve_planes(op, nxh);
        // Inverse, per block of BLOCK k-planes: gather their modes from `buf_b` (the inverse
        // transpose; the BLOCK values of k next to each other share a cache line, read once),
        // rebuild the full spectra of the packed pairs, transform and unpack each plane.
        let periodic_y = op.kind == YKind::Periodic;
        let points = if periodic_y { nx * ny * nz } else { nx * nz };
        let scale = 1.0 / points as f64;
        let ix = &self.fft_x[1];
        let spec = &self.buf_b;
        let plane_b = ny * nz;
        let zplane = pairs * nx;
        field
            .par_chunks_mut(BLOCK * nx * ny)
            .zip(self.rows.par_chunks_mut(BLOCK * zplane))
            .zip(self.scratch_a.par_chunks_mut(sa))
            .enumerate()
            .for_each(|(blk, ((out, z), scr))| {
                let k0 = blk * BLOCK;
                for q in 0..pairs {
                    let (j, two) = (2 * q, 2 * q + 1 < ny);
                    for (dk, zk) in z.chunks_exact_mut(zplane).enumerate() {
                        let k = k0 + dk;
                        let (ia, ib) = (j * nz + k, (j + 1) * nz + k);
                        let (lo, hi) = zk[q * nx..(q + 1) * nx].split_at_mut(nxh);
                        // The modes nx - 1, nx - 2, .., nxh: the mirrors of m = 1, 2, ...
                        let mut mirrors = hi.iter_mut().rev();
                        let cols = spec.chunks_exact(plane_b);
                        for (m, (x, col)) in lo.iter_mut().zip(cols).enumerate() {
                            let a = col[ia];
                            if two {
                                // Z = A + iB over the full spectrum, A(n-m) = conj A(m).
                                let b = col[ib];
                                *x = Complex64::new(a.re - b.im, a.im + b.re);
                                if m > 0
                                    && let Some(y) = mirrors.next()
                                {
                                    *y = Complex64::new(a.re + b.im, b.re - a.im);
                                }
                            } else {
                                *x = a;
                                if m > 0
                                    && let Some(y) = mirrors.next()
                                {
                                    *y = a.conj();
                                }
                            }
                        }
                    }
                }
                for (zk, ok) in z.chunks_exact_mut(zplane).zip(out.chunks_mut(nx * ny)) {
                    ix.process_with_scratch(zk, scr);
                    // Rows 2q and 2q + 1 are the real and imaginary parts of packed row q
                    // (the last pair of an odd ny has one row).
                    for (zq, pair) in zk.chunks_exact(nx).zip(ok.chunks_mut(2 * nx)) {
                        let (ra, rb) = pair.split_at_mut(nx);
                        for (o, x) in ra.iter_mut().zip(zq) {
                            *o = x.re * scale;
                        }
                        for (o, x) in rb.iter_mut().zip(zq) {
                            *o = x.im * scale;
                        }
                    }
                }
            });
    }

    /// Solves `op` in place for two real fields at once (packed as `a + i b`).
    pub fn solve_pair(&mut self, op: &YOperator, a: &mut [f64], b: &mut [f64]) {
        let [nx, ny, nz] = self.n;
        let plane = nx * ny;
        let sa = self.scratch_a_len;
        // Load `a + i b` and transform in x, each k-plane while it is in cache: ny
        // contiguous rows of length nx.
        let fx = &self.fft_x[0];
        self.buf_a
            .par_chunks_mut(plane)
            .zip(self.scratch_a.par_chunks_mut(sa))
            .enumerate()
            .for_each(|(k, (dst, scr))| {
                let (ra, rb) = (
                    &a[k * plane..(k + 1) * plane],
                    &b[k * plane..(k + 1) * plane],
                );
                for ((x, &re), &im) in dst.iter_mut().zip(ra).zip(rb) {
                    *x = Complex64::new(re, im);
                }
                fx.process_with_scratch(dst, scr);
            });
        transpose_a_to_b(&self.buf_a, &mut self.buf_b, self.n);
        self.solve_planes(op, nx);
        // Per k-plane: gather its modes from `buf_b` (the inverse transpose), transform back
        // in x and store. rustfft's transforms are unnormalised: divide by the number of
        // transformed points.
        let points = if op.kind == YKind::Periodic {
            nx * ny * nz
        } else {
            nx * nz
        };
        let scale = 1.0 / points as f64;
        let ix = &self.fft_x[1];
        let spec = &self.buf_b;
        let plane_b = ny * nz;
        a.par_chunks_mut(BLOCK * plane)
            .zip(b.par_chunks_mut(BLOCK * plane))
            .zip(self.buf_a.par_chunks_mut(BLOCK * plane))
            .zip(self.scratch_a.par_chunks_mut(sa))
            .enumerate()
            .for_each(|(blk, (((ra, rb), src), scr))| {
                // Blocks of BLOCK k-planes, as in the real path's gather.
                let k0 = blk * BLOCK;
                for j in 0..ny {
                    for (dk, sk) in src.chunks_exact_mut(plane).enumerate() {
                        let at = j * nz + k0 + dk;
                        let row = &mut sk[j * nx..(j + 1) * nx];
                        for (x, col) in row.iter_mut().zip(spec.chunks_exact(plane_b)) {
                            *x = col[at];
                        }
                    }
                }
                let planes = src.chunks_exact_mut(plane).zip(ra.chunks_mut(plane));
                for ((sk, ak), bk) in planes.zip(rb.chunks_mut(plane)) {
                    ix.process_with_scratch(sk, scr);
                    for ((x, oa), ob) in sk.iter().zip(ak).zip(bk) {
                        *oa = x.re * scale;
                        *ob = x.im * scale;
                    }
                }
            });
    }

    /// The i-plane stage on the first `planes` x modes of `buf_b` (`[i][j][k]`): FFT in z,
    /// the solve in y (tridiagonal, or FFT when periodic), inverse FFT in z.
    fn solve_planes(&mut self, op: &YOperator, planes: usize) {
        let [_, ny, nz] = self.n;
        let plane_b = ny * nz;
        let sb = self.scratch_b_len;
        let (fz, iz) = (&self.fft_z[0], &self.fft_z[1]);
        let (fy, iy) = (&self.fft_y[0], &self.fft_y[1]);
        self.buf_b[..planes * plane_b]
            .par_chunks_mut(plane_b)
            .zip(self.scratch_b.par_chunks_mut(sb))
            .enumerate()
            .for_each(|(i, (p, s))| {
                // Forward FFT in z: ny contiguous rows of length nz.
                fz.process_with_scratch(p, s);
                let base = i * plane_b;
                let inv = &op.inv[base..base + plane_b];
                if op.kind == YKind::Periodic {
                    let (line, s) = s.split_at_mut(ny);
                    for k in 0..nz {
                        for j in 0..ny {
                            line[j] = p[j * nz + k];
                        }
                        fy.process_with_scratch(line, s);
                        for j in 0..ny {
                            line[j] *= inv[j * nz + k];
                        }
                        iy.process_with_scratch(line, s);
                        for j in 0..ny {
                            p[j * nz + k] = line[j];
                        }
                    }
                } else {
                    thomas_plane(p, op.off, inv, ny, nz);
                }
                iz.process_with_scratch(p, s);
            });
    }
}

multiversion! {
    /// Thomas algorithm for one `i`-plane (`[j][k]`, all `nz` modes at once, vectorised over k)
    /// with the precomputed pivots `inv_j = 1 / den_j` and the off-diagonals `off` of rows
    /// `1 ..` (sub) and `.. ny - 1` (super): forward `d'_j = (r_j - off d'_{j-1}) inv_j`,
    /// backward `x_j = d'_j - c'_j x_{j+1}` with `c'_j = off inv_j`.
    ///
    /// The rows are walked with zipped iterators, not indices: `prev[k]` and `inv_j[k]` are
    /// slices whose length the compiler cannot tie to `nz`, so indexing kept a bounds check
    /// per point and the loops scalar (65 against 53 µs for the 21 planes of a 40³ pressure
    /// solve). Each part is multiplied by the real factor alone.
    ///
    /// Compiled for the baseline, AVX2 and AVX-512 ([`crate::simd`]); the widest the CPU
    /// has runs.
    fn thomas_plane(p: &mut [Complex64], off: f64, inv: &[f64], ny: usize, nz: usize) {
        for (x, &f) in p[..nz].iter_mut().zip(&inv[..nz]) {
            *x = Complex64::new(x.re * f, x.im * f);
        }
        for j in 1..ny {
            let (lo, hi) = p.split_at_mut(j * nz);
            let prev = &lo[(j - 1) * nz..];
            let cur = &mut hi[..nz];
            let inv_j = &inv[j * nz..(j + 1) * nz];
            for ((x, y), &f) in cur.iter_mut().zip(prev).zip(inv_j) {
                *x = Complex64::new((x.re - y.re * off) * f, (x.im - y.im * off) * f);
            }
        }
        for j in (0..ny - 1).rev() {
            let (lo, hi) = p.split_at_mut((j + 1) * nz);
            let cur = &mut lo[j * nz..];
            let next = &hi[..nz];
            let inv_j = &inv[j * nz..(j + 1) * nz];
            for ((x, y), &f) in cur.iter_mut().zip(next).zip(inv_j) {
                let c = off * f;
                *x = Complex64::new(x.re - y.re * c, x.im - y.im * c);
            }
        }
    }
}

/// Planes per block of the transposes: 4 complex values fill a 64-byte cache line, so each
/// line of the source is read once per block instead of once per plane.
const BLOCK: usize = 4;

/// The forward real path's separation of the packed pairs and transpose, in one pass:
/// `rows[(k pairs + q) nx + i]` holds the x spectrum `Z = A + iB` of rows `j = 2q` and
/// `j + 1`, and `b[(m ny + j) nz + k]` receives `A(m) = (Z(m) + conj Z(n - m)) / 2` and
/// `b[(m ny + j + 1) nz + k]` `B(m) = (Z(m) - conj Z(n - m)) / 2i`, for the `nx/2 + 1`
/// non-negative modes, in blocks of [`BLOCK`] m-planes (parallel over the blocks).
fn unpack_transpose(rows: &[Complex64], b: &mut [Complex64], n: [usize; 3]) {
    let [nx, ny, nz] = n;
    let nxh = nx / 2 + 1;
    let pairs = ny.div_ceil(2);
    let plane = ny * nz;
    b[..nxh * plane]
        .par_chunks_mut(BLOCK * plane)
        .enumerate()
        .for_each(|(blk, p)| {
            let m0 = blk * BLOCK;
            // Per packed row q, the block's planes in turn: the rows of q (one per k) are
            // read for every plane of the block while in L1, the output rows are written
            // contiguously.
            for q in 0..pairs {
                let j = 2 * q;
                for (dm, pm) in p.chunks_exact_mut(plane).enumerate() {
                    let m = m0 + dm;
                    let mc = (nx - m) % nx;
                    let src = rows.chunks_exact(nx).skip(q).step_by(pairs);
                    if j + 1 < ny {
                        let (pa, pb) = pm[j * nz..(j + 2) * nz].split_at_mut(nz);
                        for ((xa, xb), zq) in pa.iter_mut().zip(pb.iter_mut()).zip(src) {
                            let (zm, zc) = (zq[m], zq[mc].conj());
                            *xa = 0.5 * (zm + zc);
                            // (zm - zc) / 2i
                            let d = 0.5 * (zm - zc);
                            *xb = Complex64::new(d.im, -d.re);
                        }
                    } else {
                        for (xa, zq) in pm[j * nz..(j + 1) * nz].iter_mut().zip(src) {
                            *xa = zq[m];
                        }
                    }
                }
            }
        });
}

/// `b[(i ny + j) nz + k] = a[(k ny + j) nx + i]`, in blocks of [`BLOCK`] i-planes of `b`
/// (parallel over the blocks).
fn transpose_a_to_b(a: &[Complex64], b: &mut [Complex64], n: [usize; 3]) {
    let [nx, ny, nz] = n;
    let plane = ny * nz;
    b[..nx * plane]
        .par_chunks_mut(BLOCK * plane)
        .enumerate()
        .for_each(|(blk, p)| {
            let m0 = blk * BLOCK;
            // Per y row j, the block's planes in turn (the source rows of j, one per k, stay
            // in L1 for the whole block), each output row written contiguously.
            for j in 0..ny {
                for (dm, pm) in p.chunks_exact_mut(plane).enumerate() {
                    let src = a.chunks_exact(nx).skip(j).step_by(ny);
                    for (x, row) in pm[j * nz..(j + 1) * nz].iter_mut().zip(src) {
                        *x = row[m0 + dm];
                    }
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::noise;

    /// Slow, obviously-right `(sigma + beta L) phi` with explicit ghost values per kind.
    fn reference_apply(g: &Grid, kind: YKind, sigma: f64, beta: f64, phi: &[f64]) -> Vec<f64> {
        let [nx, ny, nz] = g.cells.map(|c| c as i64);
        let [dx, dy, dz] = g.spacing;
        let get = |i: i64, j: i64, k: i64| -> f64 {
            let i = i.rem_euclid(nx) as usize;
            let k = k.rem_euclid(nz) as usize;
            let at = |j: i64| phi[g.index(i, j as usize, k)];
            match kind {
                YKind::Periodic => at(j.rem_euclid(ny)),
                YKind::CentreNeumann if j < 0 => at(0),
                YKind::CentreNeumann if j >= ny => at(ny - 1),
                YKind::CentreDirichlet if j < 0 => -at(0),
                YKind::CentreDirichlet if j >= ny => -at(ny - 1),
                YKind::FaceDirichlet if j <= 0 || j >= ny => 0.0,
                _ => at(j),
            }
        };
        let mut out = vec![0.0; g.len()];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let id = g.index(i as usize, j as usize, k as usize);
                    if kind == YKind::FaceDirichlet && j == 0 {
                        out[id] = phi[id];
                        continue;
                    }
                    let c = get(i, j, k);
                    let lap = (get(i + 1, j, k) - 2.0 * c + get(i - 1, j, k)) / (dx * dx)
                        + (get(i, j + 1, k) - 2.0 * c + get(i, j - 1, k)) / (dy * dy)
                        + (get(i, j, k + 1) - 2.0 * c + get(i, j, k - 1)) / (dz * dz);
                    out[id] = sigma * c + beta * lap;
                }
            }
        }
        out
    }

    fn max_abs(a: &[f64]) -> f64 {
        a.iter().fold(0.0, |m, x| m.max(x.abs()))
    }

    /// Solves `(sigma + beta L) phi = reference(phi_exact)` and returns the max error of phi
    /// relative to max|phi| (after removing the mean where the problem fixes phi only up to a
    /// constant).
    fn roundtrip(cells: [usize; 3], kind: YKind, sigma: f64, beta: f64, pair: bool) -> f64 {
        let g = Grid::new([1.3e-6, 0.7e-6, 2.1e-6], cells);
        let mut sol = SpectralSolver::new(&g);
        let op = sol.operator(kind, sigma, beta);
        let mut exact = noise(g.len(), 7);
        let mut exact2 = noise(g.len(), 11);
        if kind == YKind::FaceDirichlet {
            for k in 0..cells[2] {
                for i in 0..cells[0] {
                    exact[g.index(i, 0, k)] = 0.0;
                    exact2[g.index(i, 0, k)] = 0.0;
                }
            }
        }
        let singular = sigma == 0.0 && matches!(kind, YKind::CentreNeumann | YKind::Periodic);
        let mut rhs = reference_apply(&g, kind, sigma, beta, &exact);
        let mut rhs2 = reference_apply(&g, kind, sigma, beta, &exact2);
        if pair {
            sol.solve_pair(&op, &mut rhs, &mut rhs2);
        } else {
            sol.solve(&op, &mut rhs);
        }
        let err = |got: &mut [f64], want: &mut [f64]| {
            if singular {
                for f in [&mut *got, &mut *want] {
                    let m = f.iter().sum::<f64>() / f.len() as f64;
                    f.iter_mut().for_each(|x| *x -= m);
                }
            }
            let d: Vec<f64> = got.iter().zip(want.iter()).map(|(a, b)| a - b).collect();
            max_abs(&d) / max_abs(want)
        };
        let e1 = err(&mut rhs, &mut exact);
        if pair {
            e1.max(err(&mut rhs2, &mut exact2))
        } else {
            e1
        }
    }

    // Tolerance 1e-12: the solve is exact up to round-off; the condition number of the
    // discrete Laplacian at these sizes is ~(n/pi)^2 ~ 1e2-1e3, times ~1e-16 per operation and
    // the FFT's log n growth gives errors ~1e-15 (measured: <= 2e-15); 1e-12 leaves margin but fails any wrong
    // stencil row, wavenumber or normalisation by many orders of magnitude.
    const TOL: f64 = 1e-12;

    #[test]
    fn poisson_and_helmholtz_match_reference_operator_all_kinds() {
        let alpha = 0.3 * (0.1e-6f64).powi(2); // m^2, a Helmholtz coefficient ~ nu dt / 2
        for kind in [
            YKind::Periodic,
            YKind::CentreNeumann,
            YKind::CentreDirichlet,
            YKind::FaceDirichlet,
        ] {
            let mut worst = 0.0f64;
            for cells in [[8, 6, 5], [12, 9, 1], [1, 7, 4], [7, 5, 6], [2, 4, 3]] {
                for (sigma, beta) in [(0.0, 1.0), (1.0, -alpha)] {
                    for pair in [false, true] {
                        let e = roundtrip(cells, kind, sigma, beta, pair);
                        worst = worst.max(e);
                        assert!(
                            e < TOL,
                            "{kind:?} {cells:?} sigma={sigma} beta={beta} pair={pair}: rel err {e:e}"
                        );
                    }
                }
            }
            println!("{kind:?}: worst relative error {worst:.2e}");
        }
    }

    #[test]
    fn refactor_changes_coefficients_without_reallocating() {
        let g = Grid::new([1.0, 1.0, 1.0], [6, 5, 4]);
        let sol = SpectralSolver::new(&g);
        let mut op = sol.operator(YKind::CentreDirichlet, 1.0, -0.01);
        let ptr = op.inv.as_ptr();
        sol.refactor(&mut op, 1.0, -0.02);
        assert_eq!(ptr, op.inv.as_ptr());
        let fresh = sol.operator(YKind::CentreDirichlet, 1.0, -0.02);
        assert_eq!(op.inv, fresh.inv);
        assert_eq!(op.off, fresh.off);
    }
}
