//! Lubrication correction for the gaps the fluid grid does not resolve: normal squeeze, tangential and rotational terms, sphere–sphere and sphere–wall, evaluated at every particle step, off by default.
//!
//! The immersed boundary resolves the flow in a gap down to about a cell; below that the
//! squeeze film (force ∝ 1/gap) and the logarithmic shear terms are missing. Each term here
//! is the published near-contact form minus its value at an activation gap h_c (what the
//! grid already resolves is not counted twice), zero beyond h_c, and saturated below a
//! minimum gap h_min (surfaces closer than that, overlaps included, keep the value at
//! h_min). Notation as in `shared/reference/lubrication.md`: radii a1 = a_i, a2 = a_j,
//! kappa = a2/a1, a* = a1 a2 / (a1 + a2), e the unit vector from i to j, h the surface gap,
//! u12 = v_j - v_i, L = ln(h_c / max(h, h_min)), ⊥ the part perpendicular to e.
//!
//! * Normal squeeze (leading term; Jeffrey 1982, as in Breugem 2012 and Kempe & Fröhlich
//!   2012): `F_i = 6 pi mu a*^2 (1/max(h, h_min) - 1/h_c) (u12 . e) e`, `F_j = -F_i`;
//!   sphere–wall with a* -> a.
//! * Tangential translation and rotation (Simeonov & Calantoni 2012, the forms of
//!   waLBerla MESA-PD's `LubricationCorrectionKernel`):
//!   `F_i = 6 pi mu a1 [4 kappa (2 + kappa + 2 kappa^2) / (15 (1 + kappa)^3)] L u12⊥`,
//!   `T_i = 8 pi mu a1^2 [kappa (4 + kappa) / (10 (1 + kappa)^2)] L (e x u12)`,
//!   `F_i += 6 pi mu a1^2 [2 kappa^2 / (15 (1 + kappa)^2)] L (e x (w_i + w_j + 4 w_i / kappa + 4 kappa w_j))`,
//!   `T_i -= 8 pi mu a1^3 [2 kappa / (5 (1 + kappa))] L (w_i + kappa w_j / 4)⊥`,
//!   and for j the same with i and j exchanged (kappa -> 1/kappa, e -> -e), which gives
//!   `F_j = -F_i`; sphere–wall as kappa -> infinity (coefficients 8/15, 1/10, 2/15, 2/5,
//!   the wall's velocity in u12 and no wall spin). Twisting about e is left out, as in
//!   the reference codes.
//!
//! The signs of the two rotation terms are fixed here, the reference leaving them to a
//! pair test: the rotation force is `e x spin`, since only that makes the resistance
//! matrix symmetric (Lorentz reciprocity: the force from a spin is the transpose of the
//! torque from a translation, whose sign the wall case fixes: a sphere sliding along a wall
//! is turned to roll along it), and the own-spin torque opposes the spin, which makes it
//! dissipative.
//!
//! Time integration. The terms are stiff: at the 15 nm saturation gap the normal rate
//! `beta (1/m_i + 1/m_j)`, `beta = 6 pi mu a*^2 / h_min`, is 0.47 per particle step of
//! 1e-10 s for 0.54 µm silica in ethylene glycol, the spin's about 0.1, and a particle has
//! up to twelve such neighbours. So the correction is applied after the step's velocity
//! update as an implicit (backward Euler) update of each pair's velocities and spins, pair
//! by pair in list order (the splitting Shardlow 2003 uses for dissipative particle
//! dynamics): `(1 + dt W R) x' = x`, with R the pair's resistance and W its inverse masses
//! and inertias, in three decoupled blocks (the normal velocities, and velocities and
//! spins in each of the two tangential directions), each solved in closed form. R is symmetric and positive, so each
//! update only removes kinetic energy and is stable at any step; and since the velocities
//! it damps already hold the step's other forces, a steady motion under a force F comes out
//! at `R^-1 F`, exactly.

use crate::geometry::Domain;
use crate::neighbour::NeighbourList;
use crate::params::LubricationParams;
use crate::vec3::{add, add_assign, cross, dot, scale, sub, sub_assign};
use crate::walls::wall_overlap;
use std::f64::consts::PI;

/// The normal squeeze coefficient beta, N s/m, of reduced radius `a_star` (m) at gap `h`
/// (m): `6 pi mu a*^2 (g(max(h, h_min)) - g(h_c))` below the activation gap h_c, else 0,
/// with `g(h) = 1/h - 1/(h + delta)` the squeeze the grid misses (`offset` = delta, m, the
/// offset of the gap it resolves: [`LubricationParams::normal_offset`] next to a wall,
/// [`LubricationParams::pair_normal_offset`] between two spheres).
#[inline]
pub fn normal_coefficient(p: &LubricationParams, a_star: f64, h: f64, offset: f64) -> f64 {
    let hc = p.normal_activation_gap;
    if h >= hc {
        return 0.0;
    }
    let g = |h: f64| 1.0 / h - 1.0 / (h + offset);
    6.0 * PI * p.viscosity * a_star * a_star * (g(h.max(p.min_gap)) - g(hc))
}

/// The shear terms' logarithm `ln(h_c / max(h, h_min))` below the tangential activation
/// gap, else 0.
#[inline]
pub fn log_factor(p: &LubricationParams, h: f64) -> f64 {
    if h >= p.tangential_activation_gap {
        return 0.0;
    }
    (p.tangential_activation_gap / h.max(p.min_gap)).ln()
}

/// The Simeonov & Calantoni coefficients of sphere 1 against sphere 2 (`kappa = a2/a1`):
/// translation force, translation torque, rotation force, rotation torque (the bracketed
/// factors of the module's formulas).
#[inline]
pub fn shear_coefficients(kappa: f64) -> [f64; 4] {
    let k1 = 1.0 + kappa;
    [
        4.0 * kappa * (2.0 + kappa + 2.0 * kappa * kappa) / (15.0 * k1 * k1 * k1),
        kappa * (4.0 + kappa) / (10.0 * k1 * k1),
        2.0 * kappa * kappa / (15.0 * k1 * k1),
        2.0 * kappa / (5.0 * k1),
    ]
}

/// The sphere–wall limits (kappa -> infinity) of [`shear_coefficients`].
pub const WALL_SHEAR_COEFFICIENTS: [f64; 4] = [8.0 / 15.0, 1.0 / 10.0, 2.0 / 15.0, 2.0 / 5.0];

/// Two unit vectors completing `e` to an orthonormal basis (t, e x t).
#[inline]
fn tangents(e: [f64; 3]) -> [[f64; 3]; 2] {
    let a = if e[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let t = sub(a, scale(e, dot(a, e)));
    let t = scale(t, 1.0 / dot(t, t).sqrt());
    [t, cross(e, t)]
}

/// The inverse of a 3 x 3 matrix (adjugate over determinant).
#[inline]
fn inverse3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c =
        |r0: usize, r1: usize, c0: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    let adj = [
        [c(1, 2, 1, 2), -c(0, 2, 1, 2), c(0, 1, 1, 2)],
        [-c(1, 2, 0, 2), c(0, 2, 0, 2), -c(0, 1, 0, 2)],
        [c(1, 2, 0, 1), -c(0, 2, 0, 1), c(0, 1, 0, 1)],
    ];
    let det = m[0][0] * adj[0][0] + m[0][1] * adj[1][0] + m[0][2] * adj[2][0];
    adj.map(|row| row.map(|x| x / det))
}

/// The tangential resistance of a pair (sphere 1 of radius `a1` against sphere 2, `kappa =
/// a2/a1`) in one tangential direction t, with b = e x t: the force on 1 along t and the
/// torques on 1 and 2 along b in terms of the relative velocity u = (v2 - v1).t and the
/// spins w1.b, w2.b, as rows `[of u, of w1, of w2]` of
/// `F1 = A u - r13 w1 - r14 w2`, `T1 = C1 u - D1 w1 - E1 w2`, `T2 = C2 u - E2 w1 - D2 w2`
/// (the module's formulas; F2 = -F1).
#[inline]
fn pair_tangential_rows(mu: f64, a1: f64, kappa: f64, l: f64) -> [[f64; 3]; 3] {
    let a2 = kappa * a1;
    // Equal spheres, the common case, without the divisions.
    const EQUAL: [f64; 4] = [1.0 / 6.0, 1.0 / 8.0, 1.0 / 30.0, 1.0 / 5.0];
    let (c, c2) = if kappa == 1.0 {
        (EQUAL, EQUAL)
    } else {
        (shear_coefficients(kappa), shear_coefficients(1.0 / kappa))
    };
    let pl = PI * mu * l;
    let a = 6.0 * pl * a1 * c[0];
    let b1 = 6.0 * pl * a1 * a1 * c[2];
    let (c1, d1) = (8.0 * pl * a1 * a1 * c[1], 8.0 * pl * a1 * a1 * a1 * c[3]);
    let (c2_, d2) = (8.0 * pl * a2 * a2 * c2[1], 8.0 * pl * a2 * a2 * a2 * c2[3]);
    [
        [a, -b1 * (1.0 + 4.0 / kappa), -b1 * (1.0 + 4.0 * kappa)],
        [c1, -d1, -0.25 * kappa * d1],
        [c2_, -0.25 * d2 / kappa, -d2],
    ]
}

/// The pair's resistance matrix in the unknowns (v1.t, v2.t, w1.b, w2.b), F = -R x (for
/// the tests: symmetric by reciprocity).
#[cfg(test)]
fn pair_tangential_resistance(mu: f64, a1: f64, kappa: f64, l: f64) -> [[f64; 4]; 4] {
    let q = pair_tangential_rows(mu, a1, kappa, l);
    // F1 = q0 . (u, w1, w2) with u = v2 - v1: -R row of v1 is q00, of v2 -q00, ...
    [
        [q[0][0], -q[0][0], -q[0][1], -q[0][2]],
        [-q[0][0], q[0][0], q[0][1], q[0][2]],
        [q[1][0], -q[1][0], -q[1][1], -q[1][2]],
        [q[2][0], -q[2][0], -q[2][1], -q[2][2]],
    ]
}

/// The coefficients of one pair's implicit update over a step: what its geometry, the
/// particles' masses and the step decide, before any velocity is read.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct PairUpdate {
    /// Unit vector from i to j.
    pub e: [f64; 3],
    /// Normal impulse on i per unit relative normal velocity (v_j - v_i).e, N s/(m/s):
    /// `beta dt / (1 + beta dt (1/m_i + 1/m_j))` (0 beyond the normal activation gap).
    pub normal: f64,
    /// Whether the tangential terms act (below their activation gap).
    pub sheared: bool,
}

/// The tangential block of a [`PairUpdate`]: in each of two tangential directions t (with
/// b = e x t) the same 3 x 3 system in the relative velocity along t and the spins about b.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct ShearUpdate {
    /// The two tangential directions t and the two b = e x t.
    pub t: [[f64; 3]; 2],
    pub b: [[f64; 3]; 2],
    /// Inverse of `1 + dt W R` in the unknowns (u, w_i.b, w_j.b).
    pub inv: [[f64; 3]; 3],
    /// The tangential force on i in those unknowns, N per (m/s, rad/s, rad/s).
    pub force: [f64; 3],
    /// The torques on i and on j about b in those unknowns, N m per (m/s, rad/s, rad/s).
    pub torque: [[f64; 3]; 2],
}

/// The masses the pair update reads, and which spins are held.
#[derive(Clone, Copy)]
pub(crate) struct Inertia<'a> {
    pub inv_m: &'a [f64],
    /// None where the spins are held (no rotation): infinitely inert.
    pub inv_i: Option<&'a [f64]>,
}

impl Inertia<'_> {
    #[inline]
    fn inv_i(&self, k: usize) -> f64 {
        self.inv_i.map_or(0.0, |a| a[k])
    }
}

/// The update of pair (i, j) with centre vector `d` (from i to j, minimum image, m) over a
/// step of `dt` (s); None where the gap is beyond both activation gaps. Each block is
/// solved in the pair's own unknowns: the normal relative velocity u = (v_j - v_i).e,
/// u' = u / (1 + beta dt (1/m_i + 1/m_j)), and per tangential direction the relative
/// velocity and the two spins (a 3 x 3 system).
#[allow(clippy::too_many_arguments)] // the pair, its geometry and the step
#[inline]
pub(crate) fn pair_update(
    p: &LubricationParams,
    d: [f64; 3],
    i: usize,
    j: usize,
    ri: f64,
    rj: f64,
    mass: Inertia,
    dt: f64,
) -> Option<(PairUpdate, ShearUpdate)> {
    let reach = p.normal_activation_gap.max(p.tangential_activation_gap);
    let dist2 = dot(d, d);
    let cut = ri + rj + reach;
    if dist2 >= cut * cut {
        return None;
    }
    let dist = dist2.sqrt();
    let h = dist - ri - rj;
    let e = scale(d, 1.0 / dist);
    let wij = mass.inv_m[i] + mass.inv_m[j];
    let beta = normal_coefficient(p, ri * rj / (ri + rj), h, p.pair_normal_offset);
    let normal = if beta > 0.0 {
        beta * dt / (1.0 + beta * dt * wij)
    } else {
        0.0
    };
    let l = log_factor(p, h);
    let mut shear = ShearUpdate::default();
    if l > 0.0 {
        let q3 = pair_tangential_rows(p.viscosity, ri, rj / ri, l);
        let (ii, ij) = (mass.inv_i(i), mass.inv_i(j));
        let m = [
            [
                1.0 + dt * wij * q3[0][0],
                dt * wij * q3[0][1],
                dt * wij * q3[0][2],
            ],
            [
                -dt * ii * q3[1][0],
                1.0 - dt * ii * q3[1][1],
                -dt * ii * q3[1][2],
            ],
            [
                -dt * ij * q3[2][0],
                -dt * ij * q3[2][1],
                1.0 - dt * ij * q3[2][2],
            ],
        ];
        let t = tangents(e);
        shear = ShearUpdate {
            t,
            b: t.map(|t| cross(e, t)),
            inv: inverse3(m),
            force: q3[0],
            torque: [q3[1], q3[2]],
        };
    }
    Some((
        PairUpdate {
            e,
            normal,
            sheared: l > 0.0,
        },
        shear,
    ))
}

/// Applies a pair's update to the velocities `v` and spins `w` of i and j (`rel` = v_j -
/// v_i, m/s); returns the impulse on i, N s (that on j is its negative), and the z
/// component of the angular impulses on i and j together, N m s. The impulses go to each
/// particle in proportion to its inverse mass, so momentum is kept.
#[allow(clippy::too_many_arguments)] // the pair, its update and the solver's arrays
#[inline]
pub(crate) fn apply_pair(
    u: &PairUpdate,
    shear: &ShearUpdate,
    i: usize,
    j: usize,
    rel: [f64; 3],
    inv_m: &[f64],
    v: &mut [[f64; 3]],
    w: &mut [[f64; 3]],
    dt: f64,
) -> ([f64; 3], f64) {
    let mut impulse = scale(u.e, u.normal * dot(rel, u.e));
    let mut couple_z = 0.0;
    if u.sheared {
        let row = |c: [f64; 3], y: [f64; 3]| c[0] * y[0] + c[1] * y[1] + c[2] * y[2];
        for (t, b) in shear.t.into_iter().zip(shear.b) {
            let y0 = [dot(rel, t), dot(w[i], b), dot(w[j], b)];
            let y = shear.inv.map(|r| row(r, y0));
            impulse = add(impulse, scale(t, row(shear.force, y) * dt));
            let couple = row(shear.torque[0], y) + row(shear.torque[1], y);
            couple_z += couple * b[2] * dt;
            add_assign(&mut w[i], scale(b, y[1] - y0[1]));
            add_assign(&mut w[j], scale(b, y[2] - y0[2]));
        }
    }
    add_assign(&mut v[i], scale(impulse, inv_m[i]));
    sub_assign(&mut v[j], scale(impulse, inv_m[j]));
    (impulse, couple_z)
}

/// A pair's contribution to the interparticle stress over a step of `dt` (s), N m, from
/// its impulse on i `impulse` (N s), the z component of its angular impulses on both
/// members `couple_z` (N m s) and the centre vector `d` from i to j (m): `d_y F_x -
/// (T_i + T_j)_z / 2`, F the mean force on j. The wall shear stress is the flux of x
/// momentum across the planes y = const, `-(1/V) Σ d_y F_x` of the interparticle forces,
/// while the fluid's stresslets are symmetric: the hydrodynamic torques, which balance
/// the interparticle ones, carry the antisymmetric half. For a pair whose torques keep
/// its angular momentum, `(T_i + T_j)_z = -(d x F)_z`, this is the symmetric
/// `(d_x F_y + d_y F_x) / 2`. The pair terms keep it up to the gap over the centre
/// distance (their torques are the force's moment at contact, `(r_i + r_j) / |d|` of it);
/// the wall terms, whose torque on the sphere is a fraction of the force's moment about
/// the wall (the wall takes the rest), are far from it.
#[inline]
pub(crate) fn stress_term(d: [f64; 3], impulse: [f64; 3], couple_z: f64, dt: f64) -> f64 {
    (-d[1] * impulse[0] - 0.5 * couple_z) / dt
}

/// The lubrication correction of a step of `dt` (s), every pair's coefficients evaluated
/// from the present positions (the plain reference of
/// [`crate::lubrication_pairs::LubricationPairs`]): implicit updates of the velocities `v`
/// (m/s) and spins `w` (rad/s) at the end of the step, pair by pair in list order
/// ([`pair_update`], [`apply_pair`]), then particle by wall ([`lubricate_walls`]). Adds
/// the mean force over the step to `wall_force[w]` (N, on wall w) and the pairs' and the
/// walls' stress terms ([`stress_term`]) to `virial_xy` (N m; a wall standing at the foot
/// of its particle's normal).
#[allow(clippy::too_many_arguments)] // the solver's arrays, passed apart to borrow them apart
pub(crate) fn lubricate(
    p: &LubricationParams,
    domain: &Domain,
    list: &NeighbourList,
    walls: Option<(f64, [f64; 2])>,
    x: &[[f64; 3]],
    r: &[f64],
    mass: Inertia,
    v: &mut [[f64; 3]],
    w: &mut [[f64; 3]],
    dt: f64,
    wall_force: &mut [[f64; 3]; 2],
    virial_xy: &mut f64,
) {
    for i in 0..x.len() {
        // The wide-near pairs of the list reach the activation gaps.
        for &q in &list.wide[list.wide_start[i]..list.wide_start[i + 1]] {
            let j = list.partner[q as usize] as usize;
            let d = domain.min_image_wrapped(x[i], x[j]);
            let Some((u, shear)) = pair_update(p, d, i, j, r[i], r[j], mass, dt) else {
                continue;
            };
            let (impulse, couple_z) =
                apply_pair(&u, &shear, i, j, sub(v[j], v[i]), mass.inv_m, v, w, dt);
            *virial_xy += stress_term(d, impulse, couple_z, dt);
        }
    }
    if let Some(walls) = walls {
        lubricate_walls(p, walls, x, r, mass, v, w, dt, wall_force, virial_xy);
    }
}

/// The coefficients of one particle's implicit update against a wall over a step, as
/// [`PairUpdate`] and [`ShearUpdate`] for a pair: the wall is infinitely inert and does not
/// spin, so the tangential block is 2 x 2 in the relative velocity along t and the spin
/// about b.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct WallUpdate {
    /// Unit normal from the particle to the wall.
    pub e: [f64; 3],
    /// Normal impulse on the particle per unit relative normal velocity (u_wall - v).e,
    /// N s/(m/s): `beta dt / (1 + beta dt / m)`.
    pub normal: f64,
    /// Whether the tangential terms act.
    pub sheared: bool,
    /// The two tangential directions t and b = e x t.
    pub t: [[f64; 3]; 2],
    pub b: [[f64; 3]; 2],
    /// Inverse of the 2 x 2 system in (u, w.b).
    pub inv: [[f64; 2]; 2],
    /// The tangential force on the particle in those unknowns.
    pub force: [f64; 2],
    /// The torque on the particle about b in those unknowns.
    pub torque: [f64; 2],
}

/// The update of particle i (radius `ri`) against wall `wall` (0 at y = 0, 1 at y = `ly`)
/// at height `y` over a step of `dt`; None beyond both activation gaps. In each
/// tangential direction F = A u - B w, T = C u - D w with u = (u_wall - v).t, w = w.b:
/// u' = u - dt F / m, w' = w + dt T / I, solved for (u', w').
#[allow(clippy::too_many_arguments)] // the particle, its wall and the step
#[inline]
pub(crate) fn wall_update(
    p: &LubricationParams,
    wall: usize,
    y: f64,
    ri: f64,
    ly: f64,
    i: usize,
    mass: Inertia,
    dt: f64,
) -> Option<WallUpdate> {
    let reach = p.normal_activation_gap.max(p.tangential_activation_gap);
    let (e, overlap) = wall_overlap(wall, y, ri, ly);
    let h = -overlap;
    if h >= reach {
        return None;
    }
    let im = mass.inv_m[i];
    let beta = normal_coefficient(p, ri, h, p.normal_offset);
    let mut u = WallUpdate {
        e,
        normal: if beta > 0.0 {
            beta * dt / (1.0 + beta * dt * im)
        } else {
            0.0
        },
        ..WallUpdate::default()
    };
    let l = log_factor(p, h);
    if l > 0.0 {
        let c = WALL_SHEAR_COEFFICIENTS;
        let pl = PI * p.viscosity * l;
        let (a, bb) = (6.0 * pl * ri * c[0], 6.0 * pl * ri * ri * c[2]);
        let (cc, dd) = (8.0 * pl * ri * ri * c[1], 8.0 * pl * ri * ri * ri * c[3]);
        let ii = mass.inv_i(i);
        let m = [
            [1.0 + dt * im * a, -dt * im * bb],
            [-dt * ii * cc, 1.0 + dt * ii * dd],
        ];
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let t = tangents(e);
        u.sheared = true;
        u.t = t;
        u.b = t.map(|t| cross(e, t));
        u.inv = [
            [m[1][1] / det, -m[0][1] / det],
            [-m[1][0] / det, m[0][0] / det],
        ];
        u.force = [a, -bb];
        u.torque = [cc, -dd];
    }
    Some(u)
}

/// Applies a wall update to particle i's velocity and spin (the wall moving at `uw`, m/s);
/// returns the impulse on the particle, N s, and the z component of its angular impulse,
/// N m s.
#[inline]
pub(crate) fn apply_wall(
    u: &WallUpdate,
    uw: [f64; 3],
    i: usize,
    inv_m: &[f64],
    v: &mut [[f64; 3]],
    w: &mut [[f64; 3]],
    dt: f64,
) -> ([f64; 3], f64) {
    let rel = sub(uw, v[i]);
    let mut impulse = scale(u.e, u.normal * dot(rel, u.e));
    let mut couple_z = 0.0;
    if u.sheared {
        for (t, b) in u.t.into_iter().zip(u.b) {
            let y0 = [dot(rel, t), dot(w[i], b)];
            let y = [
                u.inv[0][0] * y0[0] + u.inv[0][1] * y0[1],
                u.inv[1][0] * y0[0] + u.inv[1][1] * y0[1],
            ];
            let f = u.force[0] * y[0] + u.force[1] * y[1];
            impulse = add(impulse, scale(t, f * dt));
            couple_z += (u.torque[0] * y[0] + u.torque[1] * y[1]) * b[2] * dt;
            add_assign(&mut w[i], scale(b, y[1] - y0[1]));
        }
    }
    add_assign(&mut v[i], scale(impulse, inv_m[i]));
    (impulse, couple_z)
}

/// The sphere–wall part of [`lubricate`] (`walls`: the gap Ly and the two walls' x
/// velocities), evaluated from the present positions ([`wall_update`], [`apply_wall`]).
#[allow(clippy::too_many_arguments)] // the solver's arrays, passed apart to borrow them apart
pub(crate) fn lubricate_walls(
    p: &LubricationParams,
    (ly, wall_velocity): (f64, [f64; 2]),
    x: &[[f64; 3]],
    r: &[f64],
    mass: Inertia,
    v: &mut [[f64; 3]],
    w: &mut [[f64; 3]],
    dt: f64,
    wall_force: &mut [[f64; 3]; 2],
    virial_xy: &mut f64,
) {
    for i in 0..x.len() {
        for wall in 0..2 {
            let Some(u) = wall_update(p, wall, x[i][1], r[i], ly, i, mass, dt) else {
                continue;
            };
            let uw = [wall_velocity[wall], 0.0, 0.0];
            let (impulse, couple_z) = apply_wall(&u, uw, i, mass.inv_m, v, w, dt);
            wall_impulse(
                wall, x[i][1], ly, impulse, couple_z, dt, wall_force, virial_xy,
            );
        }
    }
}

/// Books a particle's impulse `impulse` (N s) and the z component of its angular impulse
/// `couple_z` (N m s) from wall `wall` over a step: the mean force on the wall, and the
/// stress term of the wall as the pair's other member ([`stress_term`]), at the foot of
/// the particle's normal (`y` its height).
#[allow(clippy::too_many_arguments)] // the impulses, where they act, and the sums
#[inline]
pub(crate) fn wall_impulse(
    wall: usize,
    y: f64,
    ly: f64,
    impulse: [f64; 3],
    couple_z: f64,
    dt: f64,
    wall_force: &mut [[f64; 3]; 2],
    virial_xy: &mut f64,
) {
    sub_assign(&mut wall_force[wall], scale(impulse, 1.0 / dt));
    let d_y = y - if wall == 0 { 0.0 } else { ly };
    // The force on the particle (the pair's j) is the impulse's.
    *virial_xy += (d_y * impulse[0] - 0.5 * couple_z) / dt;
}

/// Force and torque of the correction on sphere 1 (radius `a1`) at given velocities, N
/// and N m (the explicit evaluation of the module's formulas, for tests): `u12` the
/// velocity of 2 relative to 1, `w1`, `w2` the spins, `e` the unit vector from 1 to 2,
/// `kappa = a2/a1` (None for a wall, where `w2` is ignored), `h` the gap.
#[allow(clippy::too_many_arguments)] // the pair's kinematics, each named by its role
pub fn pair_force(
    p: &LubricationParams,
    a1: f64,
    kappa: Option<f64>,
    e: [f64; 3],
    h: f64,
    u12: [f64; 3],
    w1: [f64; 3],
    w2: [f64; 3],
) -> ([f64; 3], [f64; 3]) {
    let mu = p.viscosity;
    let a_star = kappa.map_or(a1, |k| a1 * k / (1.0 + k));
    let offset = kappa.map_or(p.normal_offset, |_| p.pair_normal_offset);
    let f_n = scale(e, normal_coefficient(p, a_star, h, offset) * dot(u12, e));
    let l = log_factor(p, h);
    let c = kappa.map_or(WALL_SHEAR_COEFFICIENTS, shear_coefficients);
    let perp = |v: [f64; 3]| sub(v, scale(e, dot(v, e)));
    let f_t = scale(perp(u12), 6.0 * PI * mu * a1 * c[0] * l);
    let t_t = scale(cross(e, u12), 8.0 * PI * mu * a1 * a1 * c[1] * l);
    let (spin, own) = match kappa {
        Some(k) => (
            add(add(w1, w2), add(scale(w1, 4.0 / k), scale(w2, 4.0 * k))),
            add(w1, scale(w2, 0.25 * k)),
        ),
        None => (w1, w1),
    };
    let f_r = scale(cross(e, spin), 6.0 * PI * mu * a1 * a1 * c[2] * l);
    let t_r = scale(perp(own), -8.0 * PI * mu * a1 * a1 * a1 * c[3] * l);
    (add(add(f_n, f_t), f_r), add(t_t, t_r))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> LubricationParams {
        LubricationParams {
            viscosity: 1e-3,
            normal_activation_gap: 100e-9,
            normal_offset: f64::INFINITY,
            pair_normal_offset: f64::INFINITY,
            tangential_activation_gap: 60e-9,
            min_gap: 10e-9,
            gap_tolerance: 0.0,
        }
    }

    /// The normal coefficient is the leading term minus its value at the activation gap:
    /// zero there, saturated below the minimum gap.
    #[test]
    fn normal_coefficient_is_offset_and_saturated() {
        let p = params();
        let a = 1e-7;
        assert_eq!(normal_coefficient(&p, a, 100e-9, p.normal_offset), 0.0);
        let at = |h: f64| 6.0 * PI * 1e-3 * a * a * (1.0 / h - 1.0 / 100e-9);
        assert!(
            (normal_coefficient(&p, a, 50e-9, p.normal_offset) / at(50e-9) - 1.0).abs() < 1e-14
        );
        assert_eq!(
            normal_coefficient(&p, a, 1e-9, p.normal_offset),
            normal_coefficient(&p, a, 10e-9, p.normal_offset)
        );
        assert_eq!(
            normal_coefficient(&p, a, -5e-9, p.normal_offset),
            normal_coefficient(&p, a, 10e-9, p.normal_offset)
        );
        // With a resolved-gap offset delta: the squeeze of h less that of h + delta, less
        // its value at the activation gap.
        let delta = 30e-9;
        let q = LubricationParams {
            normal_offset: delta,
            ..p
        };
        let g = |h: f64| 1.0 / h - 1.0 / (h + delta);
        let want = 6.0 * PI * 1e-3 * a * a * (g(50e-9) - g(100e-9));
        assert!((normal_coefficient(&q, a, 50e-9, delta) / want - 1.0).abs() < 1e-14);
        assert_eq!(normal_coefficient(&q, a, 100e-9, delta), 0.0);
        assert_eq!(
            normal_coefficient(&q, a, 1e-9, delta),
            normal_coefficient(&q, a, 10e-9, delta)
        );
    }

    /// Equal spheres: the tangential translation coefficient is 1/6 (the reference's
    /// check), and the coefficients tend to the wall's as kappa grows.
    #[test]
    fn shear_coefficients_limits() {
        let c = shear_coefficients(1.0);
        assert!((c[0] - 1.0 / 6.0).abs() < 1e-15);
        let far = shear_coefficients(1e9);
        for k in 0..4 {
            assert!(
                (far[k] - WALL_SHEAR_COEFFICIENTS[k]).abs() < 1e-8,
                "{k}: {far:?}"
            );
        }
    }

    /// For unequal spheres the translation and rotation forces on the two are equal and
    /// opposite (momentum is conserved), as the exchange of i and j gives.
    #[test]
    fn pair_forces_are_equal_and_opposite() {
        let (a1, a2) = (1e-7, 2.5e-7);
        let e = [0.6, 0.8, 0.0];
        let u12 = [1e-3, -2e-3, 5e-4];
        let (w1, w2) = ([1e3, -2e3, 3e3], [-5e2, 1e3, 2e3]);
        let k = a2 / a1;
        let p = params();
        let h = 20e-9;
        let (f1, _) = pair_force(&p, a1, Some(k), e, h, u12, w1, w2);
        let (f2, _) = pair_force(
            &p,
            a2,
            Some(1.0 / k),
            scale(e, -1.0),
            h,
            scale(u12, -1.0),
            w2,
            w1,
        );
        let scale_f = dot(f1, f1).sqrt();
        for c in 0..3 {
            assert!((f1[c] + f2[c]).abs() < 1e-12 * scale_f, "{f1:?} {f2:?}");
        }
    }

    /// The implicit update's matrix is the explicit forms' resistance: R x reproduces
    /// `pair_force` in a tangential direction, and R is symmetric (reciprocity).
    #[test]
    fn tangential_resistance_matches_the_forces_and_is_symmetric() {
        let p = params();
        let (a1, k, h) = (1e-7, 1.7, 20e-9);
        let l = log_factor(&p, h);
        let r = pair_tangential_resistance(p.viscosity, a1, k, l);
        for i in 0..4 {
            for j in 0..4 {
                let (x, y) = (r[i][j], r[j][i]);
                assert!(
                    (x - y).abs() <= 1e-12 * x.abs().max(y.abs()),
                    "R[{i}][{j}] {x:e} vs {y:e}"
                );
            }
        }
        // e = z, t = x, b = e x t = y; the pair's unknowns (v1.t, v2.t, w1.b, w2.b).
        let e = [0.0, 0.0, 1.0];
        let x = [1e-3, -2e-3, 3e3, -1e3];
        let (f1, t1) = pair_force(
            &p,
            a1,
            Some(k),
            e,
            h,
            [x[1] - x[0], 0.0, 0.0],
            [0.0, x[2], 0.0],
            [0.0, x[3], 0.0],
        );
        let (_, t2) = pair_force(
            &p,
            k * a1,
            Some(1.0 / k),
            [0.0, 0.0, -1.0],
            h,
            [x[0] - x[1], 0.0, 0.0],
            [0.0, x[3], 0.0],
            [0.0, x[2], 0.0],
        );
        let rx = |row: usize| -(0..4).map(|c| r[row][c] * x[c]).sum::<f64>();
        for (got, want) in [(f1[0], rx(0)), (t1[1], rx(2)), (t2[1], rx(3))] {
            assert!(
                (got - want).abs() < 1e-12 * want.abs(),
                "{got:e} vs {want:e}"
            );
        }
        // Positive: the dissipation x.R x of any motion is >= 0.
        let diss: f64 = (0..4).map(|i| x[i] * -rx(i)).sum();
        assert!(diss > 0.0, "{diss:e}");
    }
}
