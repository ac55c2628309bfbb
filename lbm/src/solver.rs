//! The lattice Boltzmann solver: D3Q19, two-relaxation-time collision, Guo forcing,
//! moving-wall bounce-back, and partially saturated cells for the particles.
//!
//! One step (lattice units, dx = dt = 1), "pull" form: each node gathers the post-collision
//! populations of its upstream neighbours, `f_q(x) <- f*_q(x - c_q)`, replaced across a wall
//! by the halfway bounce-back of a moving wall (Ladd 1994),
//! `f_q(x) = f*_opp(q)(x) + 2 w_q rho_0 (c_q . u_w) / c_s^2`;
//! then computes `rho = sum f`, `u = (sum f c + F / 2) / rho` and collides
//! (Ginzburg 2008, TRT; Guo et al. 2002 forcing, split into its even and odd parts):
//!
//! ```text
//! f*_q = f_q - l+ (f+_q - feq+_q) - l- (f-_q - feq-_q) + (1 - l+/2) S+_q + (1 - l-/2) S-_q
//! ```
//!
//! with `l+ = 1 / tau+`, `nu = (tau+ - 1/2) / 3`, and the "magic" product
//! `(tau+ - 1/2)(tau- - 1/2) = 3/16`, for which the halfway wall sits exactly midway between
//! nodes whatever the viscosity. In a cell a particle covers the fraction `eps` of, the
//! collision is blended with the solid operator of Noble & Torczynski (1998),
//! `f*_q = f_q + (1 - B) [TRT + forcing]_q + B Omega^s_q`,
//! `Omega^s_q = (f_opp - feq_opp(rho, u)) - (f_q - feq_q(rho, u_s))` (the form that bounces
//! the non-equilibrium part back; the "superposition" form, relaxing to the solid's
//! equilibrium, measured 10 % lower drag in `tests/drag_array.rs`),
//! `B = eps (tau+ - 1/2) / ((1 - eps) + (tau+ - 1/2))`, `u_s = v + omega x r` the particle's
//! velocity there; the particle receives `-B sum_q Omega^s_q c_q` per step from that cell.

use crate::lattice::{C, CS2, OPP, Q, W, dot, equilibrium};

/// What the solver is built from, in SI units.
#[derive(Debug, Clone, PartialEq)]
pub struct LbmParams {
    /// Domain lengths, m (the cells must be cubes).
    pub size: [f64; 3],
    /// Cells (nodes at the cell centres) per direction.
    pub cells: [usize; 3],
    /// Walls at y = 0 and y = Ly (plane Couette) if true, else periodic in y.
    pub walls: bool,
    /// x-velocity of the wall at y = 0 and at y = Ly, m/s.
    pub wall_velocity: [f64; 2],
    /// Fluid density, kg/m^3.
    pub density: f64,
    /// Dynamic viscosity, Pa s.
    pub viscosity: f64,
    /// Uniform body acceleration, m/s^2.
    pub body_force: [f64; 3],
    /// The lattice time step, s.
    pub dt: f64,
}

impl LbmParams {
    /// Grid spacing, m.
    pub fn dx(&self) -> f64 {
        self.size[0] / self.cells[0] as f64
    }

    /// The lattice viscosity `nu dt / dx^2`.
    pub fn lattice_viscosity(&self) -> f64 {
        self.viscosity / self.density * self.dt / (self.dx() * self.dx())
    }

    /// Checks the parameters; the message names what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let dx = self.dx();
        for d in 0..3 {
            if self.cells[d] < 2 {
                return Err(format!(
                    "at least 2 cells per direction, got {:?}",
                    self.cells
                ));
            }
            let h = self.size[d] / self.cells[d] as f64;
            if !(h.is_finite() && h > 0.0) || ((h - dx) / dx).abs() > 1e-9 {
                return Err(format!(
                    "the lattice needs cubic cells: size {:?} m over {:?} cells",
                    self.size, self.cells
                ));
            }
        }
        let positive = [self.density, self.viscosity, self.dt];
        if positive.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err("density, viscosity and dt must be finite and > 0".into());
        }
        let nu = self.lattice_viscosity();
        if nu > 2.0 {
            return Err(format!(
                "lattice viscosity {nu:.3} (tau = {:.2}): too large a time step for this grid",
                3.0 * nu + 0.5
            ));
        }
        Ok(())
    }
}

/// A particle as the lattice sees it (SI units).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Particle {
    /// Centre, m.
    pub position: [f64; 3],
    /// Velocity, m/s.
    pub velocity: [f64; 3],
    /// Angular velocity, rad/s.
    pub angular_velocity: [f64; 3],
    /// Radius, m.
    pub radius: f64,
}

/// What the fluid exerted on one particle, averaged over the steps since the last reset.
///
/// No stresslet: with partially saturated cells the fluid inside a particle's cells still
/// carries viscous stress, so the first moment of the solid operator's force alone is not
/// the particle stress (measured: 18 % of it for a sphere in shear at a = 4.3 dx).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Load {
    /// Force, N.
    pub force: [f64; 3],
    /// Torque about the centre, N m.
    pub torque: [f64; 3],
}

/// A cell covered (partly) by a particle.
#[derive(Debug, Clone, Copy)]
struct Covered {
    /// The weight B of the solid operator.
    b: f64,
    /// Which particle.
    particle: u32,
}

/// `v` wrapped into `0..m` (one period at most).
#[inline]
fn wrap(v: i64, m: usize) -> usize {
    let m = m as i64;
    (if v < 0 {
        v + m
    } else if v >= m {
        v - m
    } else {
        v
    }) as usize
}

/// Sub-samples per direction of a cell the particle surface crosses.
const SAMPLES: usize = 4;

/// The lattice Boltzmann solver.
#[derive(Debug, Clone)]
pub struct LbmSolver {
    params: LbmParams,
    n: [usize; 3],
    /// Post-collision populations, `f[q * cells + node]`.
    f: Vec<f64>,
    f_new: Vec<f64>,
    /// Density and velocity at each node after the last step (lattice units).
    rho: Vec<f64>,
    u: [Vec<f64>; 3],
    lam_p: f64,
    lam_m: f64,
    wall_u: [f64; 2],
    force: [f64; 3],
    /// Cells covered by particles (None where no particle reaches).
    covered: Vec<Option<Covered>>,
    touched: Vec<usize>,
    particles: Vec<Particle>,
    /// Per particle: force and torque summed over the steps since the reset (lattice units).
    sums: Vec<([f64; 3], [f64; 3])>,
    /// Momentum given to each wall, summed since the reset (lattice units).
    wall_sums: [[f64; 3]; 2],
    summed_steps: u64,
    steps: u64,
}

impl LbmSolver {
    /// A solver for `params`, started from the steady plane-Couette profile between the
    /// walls (fluid at rest when periodic), including the non-equilibrium part that carries
    /// its shear stress, so the steady state holds from the first step.
    pub fn new(params: &LbmParams) -> Result<Self, String> {
        params.validate()?;
        let n = params.cells;
        let cells = n[0] * n[1] * n[2];
        let nu = params.lattice_viscosity();
        let tau_p = 3.0 * nu + 0.5;
        let tau_m = 0.5 + (3.0 / 16.0) / (tau_p - 0.5);
        let dx = params.dx();
        let to_lattice_velocity = params.dt / dx;
        let wall_u = if params.walls {
            params.wall_velocity.map(|u| u * to_lattice_velocity)
        } else {
            [0.0; 2]
        };
        let mut s = Self {
            n,
            f: vec![0.0; Q * cells],
            f_new: vec![0.0; Q * cells],
            rho: vec![1.0; cells],
            u: [vec![0.0; cells], vec![0.0; cells], vec![0.0; cells]],
            lam_p: 1.0 / tau_p,
            lam_m: 1.0 / tau_m,
            wall_u,
            force: params.body_force.map(|g| g * params.dt * params.dt / dx),
            covered: vec![None; cells],
            touched: Vec::new(),
            particles: Vec::new(),
            sums: Vec::new(),
            wall_sums: [[0.0; 3]; 2],
            summed_steps: 0,
            steps: 0,
            params: params.clone(),
        };
        s.set_couette();
        Ok(s)
    }

    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.n[0] * (j + self.n[1] * k)
    }

    /// The linear profile `u_x(y)` between the wall velocities, as equilibrium plus the
    /// first-order non-equilibrium part `-(w_q rho tau+ / c_s^2) c_qx c_qy du/dy`
    /// (Chapman-Enskog; the post-collision value, so scaled by `1 - l+`).
    fn set_couette(&mut self) {
        let [nx, ny, nz] = self.n;
        let cells = nx * ny * nz;
        let (g, u0) = if self.params.walls {
            let g = (self.wall_u[1] - self.wall_u[0]) / ny as f64;
            (g, self.wall_u[0])
        } else {
            (0.0, 0.0)
        };
        let tau_p = 1.0 / self.lam_p;
        for k in 0..nz {
            for j in 0..ny {
                let ux = u0 + g * (j as f64 + 0.5);
                for i in 0..nx {
                    let n = self.index(i, j, k);
                    for q in 0..Q {
                        let neq = -W[q] * tau_p / CS2 * (C[q][0] * C[q][1]) as f64 * g;
                        self.f[q * cells + n] =
                            equilibrium(q, 1.0, [ux, 0.0, 0.0]) + (1.0 - self.lam_p) * neq;
                    }
                    self.u[0][n] = ux;
                }
            }
        }
    }

    /// Places the particles (their kinematics held over the next steps) and computes the
    /// cells they cover: exact inside and outside, sub-sampled where the surface crosses.
    pub fn set_particles(&mut self, particles: &[Particle]) {
        for &n in &self.touched {
            self.covered[n] = None;
        }
        self.touched.clear();
        // Buffers keep their capacity: no allocation once the count is known.
        self.particles.clear();
        self.particles.extend_from_slice(particles);
        self.sums.clear();
        self.sums.resize(particles.len(), ([0.0; 3], [0.0; 3]));
        let dx = self.params.dx();
        let tau_half = 1.0 / self.lam_p - 0.5;
        let [nx, ny, nz] = self.n;
        let n_i = [nx as i64, ny as i64, nz as i64];
        for (p, part) in particles.iter().enumerate() {
            let r = part.radius / dx;
            let c = part.position.map(|x| x / dx);
            let lo = c.map(|x| (x - r - 1.0).floor() as i64);
            let hi = c.map(|x| (x + r + 1.0).ceil() as i64);
            for k in lo[2]..=hi[2] {
                for j in lo[1]..=hi[1] {
                    if self.params.walls && !(0..n_i[1]).contains(&j) {
                        continue;
                    }
                    for i in lo[0]..=hi[0] {
                        let node = [i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5];
                        let d: Vec<f64> = (0..3).map(|a| node[a] - c[a]).collect();
                        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        let half_diag = 0.5 * 3f64.sqrt();
                        let eps = if dist <= r - half_diag {
                            1.0
                        } else if dist >= r + half_diag {
                            continue;
                        } else {
                            let mut inside = 0;
                            let s = SAMPLES as f64;
                            for a in 0..SAMPLES {
                                for b in 0..SAMPLES {
                                    for e in 0..SAMPLES {
                                        let x = d[0] - 0.5 + (a as f64 + 0.5) / s;
                                        let y = d[1] - 0.5 + (b as f64 + 0.5) / s;
                                        let z = d[2] - 0.5 + (e as f64 + 0.5) / s;
                                        if x * x + y * y + z * z < r * r {
                                            inside += 1;
                                        }
                                    }
                                }
                            }
                            if inside == 0 {
                                continue;
                            }
                            inside as f64 / (s * s * s)
                        };
                        let w = |v: i64, m: i64| v.rem_euclid(m) as usize;
                        let n = self.index(w(i, n_i[0]), w(j, n_i[1]), w(k, n_i[2]));
                        let b = eps * tau_half / ((1.0 - eps) + tau_half);
                        // A cell two particles reach belongs to the one covering more of it.
                        match self.covered[n] {
                            Some(old) if old.b >= b => {}
                            _ => {
                                if self.covered[n].is_none() {
                                    self.touched.push(n);
                                }
                                self.covered[n] = Some(Covered {
                                    b,
                                    particle: p as u32,
                                });
                            }
                        }
                    }
                }
            }
        }
        // A deterministic order for the force sums (the cells, not the particles' order
        // of arrival).
        self.touched.sort_unstable();
    }

    /// The particle's velocity at node `n` (lattice units) and the node's offset from its
    /// centre (nearest periodic image, lattice units).
    fn solid_velocity(&self, p: usize, i: usize, j: usize, k: usize) -> ([f64; 3], [f64; 3]) {
        let part = &self.particles[p];
        let dx = self.params.dx();
        let node = [i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5];
        let mut r = [0.0; 3];
        for a in 0..3 {
            let l = self.n[a] as f64;
            let mut d = node[a] - part.position[a] / dx;
            if a != 1 || !self.params.walls {
                d -= l * (d / l).round();
            }
            r[a] = d;
        }
        let w = part.angular_velocity.map(|x| x * self.params.dt);
        let v = part.velocity.map(|x| x * self.params.dt / dx);
        let u = [
            v[0] + w[1] * r[2] - w[2] * r[1],
            v[1] + w[2] * r[0] - w[0] * r[2],
            v[2] + w[0] * r[1] - w[1] * r[0],
        ];
        (u, r)
    }

    /// One lattice step.
    pub fn step(&mut self) {
        let [nx, ny, nz] = self.n;
        let cells = nx * ny * nz;
        let walls = self.params.walls;
        let force = self.force;
        let (lam_p, lam_m) = (self.lam_p, self.lam_m);
        let mut fl = [0.0f64; Q];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let n = self.index(i, j, k);
                    // 1. gather (streaming), with bounce-back across the walls
                    for q in 0..Q {
                        let [cx, cy, cz] = C[q];
                        let js = j as i64 - cy as i64;
                        if walls && (js < 0 || js >= ny as i64) {
                            let w = usize::from(js >= 0);
                            let o = OPP[q];
                            let uw = [self.wall_u[w], 0.0, 0.0];
                            let back = self.f[o * cells + n] + 2.0 * W[q] * dot(q, uw) / CS2;
                            fl[q] = back;
                            // The wall takes the momentum of the link: in along c_o, out along c_q.
                            let m = self.f[o * cells + n] + back;
                            for a in 0..3 {
                                self.wall_sums[w][a] += m * C[o][a] as f64;
                            }
                        } else {
                            let is = wrap(i as i64 - cx as i64, nx);
                            let js = wrap(js, ny);
                            let ks = wrap(k as i64 - cz as i64, nz);
                            fl[q] = self.f[q * cells + self.index(is, js, ks)];
                        }
                    }
                    // 2. moments
                    let rho: f64 = fl.iter().sum();
                    let mut mom = [0.0; 3];
                    for q in 0..Q {
                        for a in 0..3 {
                            mom[a] += fl[q] * C[q][a] as f64;
                        }
                    }
                    let fr = force.map(|g| g * rho);
                    let u = [0, 1, 2].map(|a| (mom[a] + 0.5 * fr[a]) / rho);
                    self.rho[n] = rho;
                    for a in 0..3 {
                        self.u[a][n] = u[a];
                    }
                    // 3. collide (TRT + Guo), blended with the solid operator where covered
                    let covered = self.covered[n];
                    let solid = covered.map(|c| {
                        let (us, r) = self.solid_velocity(c.particle as usize, i, j, k);
                        (c, us, r)
                    });
                    let uf = u[0] * fr[0] + u[1] * fr[1] + u[2] * fr[2];
                    let mut feq = [0.0; Q];
                    let mut src = [0.0; Q];
                    for q in 0..Q {
                        feq[q] = equilibrium(q, rho, u);
                        src[q] = W[q]
                            * (dot(q, fr) / CS2 + dot(q, u) * dot(q, fr) / (CS2 * CS2) - uf / CS2);
                    }
                    let mut exchange = [0.0; 3];
                    for q in 0..Q {
                        let o = OPP[q];
                        let (fq, fo) = (fl[q], fl[o]);
                        let (eq, eo) = (feq[q], feq[o]);
                        let (sq, so) = (src[q], src[o]);
                        let fluid = -lam_p * (0.5 * (fq + fo) - 0.5 * (eq + eo))
                            - lam_m * (0.5 * (fq - fo) - 0.5 * (eq - eo))
                            + (1.0 - 0.5 * lam_p) * 0.5 * (sq + so)
                            + (1.0 - 0.5 * lam_m) * 0.5 * (sq - so);
                        let post = match solid {
                            None => fq + fluid,
                            Some((c, us, _)) => {
                                let omega_s = (fo - eo) - (fq - equilibrium(q, rho, us));
                                for a in 0..3 {
                                    exchange[a] += c.b * omega_s * C[q][a] as f64;
                                }
                                fq + (1.0 - c.b) * fluid + c.b * omega_s
                            }
                        };
                        self.f_new[q * cells + n] = post;
                    }
                    if let Some((c, _, r)) = solid {
                        // The particle receives what the solid operator took from the fluid.
                        let s = &mut self.sums[c.particle as usize];
                        let fp = exchange.map(|x| -x);
                        for a in 0..3 {
                            s.0[a] += fp[a];
                        }
                        s.1[0] += r[1] * fp[2] - r[2] * fp[1];
                        s.1[1] += r[2] * fp[0] - r[0] * fp[2];
                        s.1[2] += r[0] * fp[1] - r[1] * fp[0];
                    }
                }
            }
        }
        std::mem::swap(&mut self.f, &mut self.f_new);
        self.summed_steps += 1;
        self.steps += 1;
    }

    /// Restarts the load and wall sums (at the start of a fluid step).
    pub fn reset_sums(&mut self) {
        for s in &mut self.sums {
            *s = ([0.0; 3], [0.0; 3]);
        }
        self.wall_sums = [[0.0; 3]; 2];
        self.summed_steps = 0;
    }

    /// The load on particle `p` averaged over the steps since [`Self::reset_sums`], SI.
    pub fn load(&self, p: usize) -> Load {
        let dx = self.params.dx();
        let dt = self.params.dt;
        let f_unit = self.params.density * dx.powi(4) / (dt * dt);
        let m = self.summed_steps.max(1) as f64;
        let (f, t) = self.sums[p];
        Load {
            force: f.map(|x| x * f_unit / m),
            torque: t.map(|x| x * f_unit * dx / m),
        }
    }

    /// [`Self::load`] of every particle.
    pub fn loads(&self) -> Vec<Load> {
        (0..self.sums.len()).map(|p| self.load(p)).collect()
    }

    /// The shear stress of each wall, Pa, averaged since [`Self::reset_sums`] (momentum
    /// exchange): `mu du/dy` at y = 0 and at y = Ly, the sign of the DNS's.
    pub fn wall_shear_stress(&self) -> [f64; 2] {
        let dx = self.params.dx();
        let dt = self.params.dt;
        let area = (self.n[0] * self.n[2]) as f64;
        let unit = self.params.density * dx * dx / (dt * dt);
        let m = self.summed_steps.max(1) as f64;
        // The fluid drags the lower wall along +x when du/dy > 0, the upper along -x.
        [
            self.wall_sums[0][0] / area * unit / m,
            -self.wall_sums[1][0] / area * unit / m,
        ]
    }

    /// Velocity at every node (cell centres), m/s, component `a`.
    pub fn velocity(&self, a: usize) -> Vec<f64> {
        let c = self.params.dx() / self.params.dt;
        self.u[a].iter().map(|u| u * c).collect()
    }

    /// Pressure deviation `c_s^2 (rho - 1)` at every node, Pa.
    pub fn pressure(&self) -> Vec<f64> {
        let dx = self.params.dx();
        let unit = self.params.density * dx * dx / (self.params.dt * self.params.dt);
        self.rho.iter().map(|r| CS2 * (r - 1.0) * unit).collect()
    }

    /// Kinetic energy of the fluid, J.
    pub fn kinetic_energy(&self) -> f64 {
        let dx = self.params.dx();
        let c = dx / self.params.dt;
        let mut e = 0.0;
        for n in 0..self.rho.len() {
            let uu = self.u[0][n] * self.u[0][n]
                + self.u[1][n] * self.u[1][n]
                + self.u[2][n] * self.u[2][n];
            e += 0.5 * self.rho[n] * uu;
        }
        e * self.params.density * c * c * dx.powi(3)
    }

    /// Largest |du/dx + dv/dy + dw/dz| by central differences between nodes (at the walls
    /// against their velocity), 1/s.
    pub fn max_divergence(&self) -> f64 {
        let [nx, ny, nz] = self.n;
        let mut m: f64 = 0.0;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let at =
                        |a: usize, i: usize, j: usize, k: usize| self.u[a][self.index(i, j, k)];
                    let du = at(0, (i + 1) % nx, j, k) - at(0, (i + nx - 1) % nx, j, k);
                    let dw = at(2, i, j, (k + 1) % nz) - at(2, i, j, (k + nz - 1) % nz);
                    let up = if j + 1 < ny {
                        at(1, i, j + 1, k)
                    } else if self.params.walls {
                        -at(1, i, j, k)
                    } else {
                        at(1, i, 0, k)
                    };
                    let dn = if j > 0 {
                        at(1, i, j - 1, k)
                    } else if self.params.walls {
                        -at(1, i, j, k)
                    } else {
                        at(1, i, ny - 1, k)
                    };
                    m = m.max((0.5 * (du + up - dn + dw)).abs());
                }
            }
        }
        m / self.params.dt
    }

    /// Largest |u| dt_fluid / dx for a fluid step of `dt_fluid` s.
    pub fn cfl(&self, dt_fluid: f64) -> f64 {
        let mut m: f64 = 0.0;
        for a in 0..3 {
            m = self.u[a].iter().fold(m, |m, u| m.max(u.abs()));
        }
        m * dt_fluid / self.params.dt
    }

    /// The parameters.
    pub fn params(&self) -> &LbmParams {
        &self.params
    }

    /// Lattice steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The relaxation time tau+ (sets the viscosity).
    pub fn tau(&self) -> f64 {
        1.0 / self.lam_p
    }

    /// The populations (for a checkpoint) and the step count.
    pub fn state(&self) -> (&[f64], u64) {
        (&self.f, self.steps)
    }

    /// Restores populations and step count written by [`Self::state`]; the macroscopic
    /// fields follow at the next step.
    pub fn restore(&mut self, f: Vec<f64>, steps: u64) -> Result<(), String> {
        if f.len() != self.f.len() {
            return Err(format!(
                "the checkpoint holds {} populations, the lattice {}",
                f.len(),
                self.f.len()
            ));
        }
        self.f = f;
        self.steps = steps;
        Ok(())
    }
}
