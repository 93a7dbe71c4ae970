//! The time stepper: structure-of-arrays particle state, a Verlet neighbour list with
//! contact history, and a velocity-Verlet integrator (LIGGGHTS `fix nve/sphere`), all
//! monomorphised over one [`ContactLaw`].
//!
//! Determinism: pair forces are computed in parallel into one slot per pair, then every
//! particle sums its own slots in the fixed order of the pair list. No sum depends on
//! how the work was split, so every thread count gives bit-identical results.

use crate::contact_law::{ContactInput, ContactLaw, ContactOutput};
use granavg_model::math::{Arith, Dim};
use granavg_model::{Real, Vector};
use rayon::prelude::*;

/// Particles per parallel work unit (fixed, so that nothing depends on the pool).
const PARTICLE_CHUNK: usize = 512;
/// Pairs per parallel work unit.
const PAIR_CHUNK: usize = 2048;
/// Marks a free particle in `body`.
pub const FREE: u32 = u32::MAX;

/// The force result of one pair slot.
#[derive(Debug, Clone, Copy)]
pub struct PairOut<D: Dim> {
    pub force: D::Vect,
    pub torque_i: D::AngVect,
    pub torque_j: D::AngVect,
}

impl<D: Dim> PairOut<D> {
    fn zero() -> Self {
        PairOut {
            force: Arith::zero(),
            torque_i: Arith::zero(),
            torque_j: Arith::zero(),
        }
    }
}

impl<D: Dim> From<ContactOutput<D>> for PairOut<D> {
    #[inline(always)]
    fn from(o: ContactOutput<D>) -> Self {
        PairOut {
            force: o.force,
            torque_i: o.torque_i,
            torque_j: o.torque_j,
        }
    }
}

/// Prescribed motion of a glued body: x(t) = c + V t + s(t) R_z(Ω t)(x₀ − c).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMotion {
    pub center: Vector,
    pub omega: Real,
    pub velocity: Vector,
    /// The shrinking ring that scales this body radially, if any.
    pub ring: Option<usize>,
}

/// A cylinder radius R(t) going linearly from `from` to `to` in `duration`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingMotion {
    pub from: Real,
    pub to: Real,
    pub duration: Real,
}

impl RingMotion {
    /// Radius and its rate at time t.
    pub fn at(&self, t: Real) -> (Real, Real) {
        if t >= self.duration || self.duration <= 0.0 {
            (self.to, 0.0)
        } else {
            let rate = (self.to - self.from) / self.duration;
            (self.from + rate * t, rate)
        }
    }
}

/// A primitive wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallGeom {
    /// Axis along z through `center`; `outside` means particles live at r > R.
    Cylinder {
        center: Vector,
        radius: Real,
        outside: bool,
        omega: Real,
        ring: Option<usize>,
    },
    /// Through `point`, unit `normal` towards the particles, translating at `velocity`.
    Plane {
        point: Vector,
        normal: Vector,
        velocity: Vector,
    },
}

/// Everything the stepper starts from.
pub struct Init<D: Dim> {
    pub id: Vec<u64>,
    pub species: Vec<u32>,
    pub body: Vec<u32>,
    pub x: Vec<D::Vect>,
    pub v: Vec<D::Vect>,
    pub w: Vec<D::AngVect>,
    pub radius: Vec<Real>,
    pub mass: Vec<Real>,
    pub bodies: Vec<BodyMotion>,
    pub rings: Vec<RingMotion>,
    pub walls: Vec<WallGeom>,
    pub gravity: Option<D::Vect>,
    pub periodic: [bool; 3],
    pub lo: Vector,
    pub hi: Vector,
    pub dt: Real,
    pub skin: Real,
}

/// The state of a running simulation.
pub struct Stepper<D: Dim, L: ContactLaw<D>> {
    pub law: L,
    pub dt: Real,
    pub step: u64,
    pub id: Vec<u64>,
    pub species: Vec<u32>,
    pub body: Vec<u32>,
    pub x: Vec<D::Vect>,
    pub v: Vec<D::Vect>,
    pub f: Vec<D::Vect>,
    pub w: Vec<D::AngVect>,
    pub tq: Vec<D::AngVect>,
    pub radius: Vec<Real>,
    pub mass: Vec<Real>,
    pub inv_mass: Vec<Real>,
    /// ½ dt / m (LIGGGHTS `dtfm`), 0 for glued particles.
    dtfm: Vec<Real>,
    /// ½ dt / I (LIGGGHTS `dtirotate`), 0 for glued particles.
    dtirot: Vec<Real>,
    pub image: Vec<[i32; 3]>,
    /// Glued particles' positions at t = 0.
    x0: Vec<Vector>,
    pub bodies: Vec<BodyMotion>,
    pub rings: Vec<RingMotion>,
    pub walls: Vec<WallGeom>,
    pub gravity: Option<D::Vect>,
    pub periodic: [bool; 3],
    pub lo: Vector,
    pub hi: Vector,
    skin: Real,
    x_ref: Vec<D::Vect>,
    // Neighbour list: pairs (i, j), i < j, sorted; one slot each.
    pub pi: Vec<u32>,
    pub pj: Vec<u32>,
    /// Periodic image correction of x_i − x_j, only kept for periodic domains.
    pub shift: Vec<D::Vect>,
    /// Tangential springs, only kept when the law has history.
    pub hist: Vec<D::Vect>,
    pub pout: Vec<PairOut<D>>,
    adj_start: Vec<u32>,
    adj: Vec<u32>,
    /// Per particle and wall (index i · walls + k).
    pub wall_hist: Vec<D::Vect>,
    pub wall_out: Vec<PairOut<D>>,
    pub rebuilds: u64,
    cells: CellGrid,
    /// Wall-clock seconds spent per phase: integrate, rebuild, pairs, gather.
    pub phase_seconds: [f64; 4],
}

#[derive(Default)]
struct CellGrid {
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
}

impl<D: Dim, L: ContactLaw<D>> Stepper<D, L> {
    pub fn new(law: L, init: Init<D>) -> Self {
        let n = init.id.len();
        let dtf = 0.5 * init.dt;
        // LIGGGHTS: I = 0.5 m r² for discs (2D), 0.4 m r² for spheres.
        let dtfrot = if D::D == 2 { dtf / 0.5 } else { dtf / 0.4 };
        let mut dtfm = vec![0.0; n];
        let mut dtirot = vec![0.0; n];
        let mut inv_mass = vec![0.0; n];
        for i in 0..n {
            if init.body[i] == FREE {
                dtfm[i] = dtf / init.mass[i];
                dtirot[i] = dtfrot / (init.radius[i] * init.radius[i] * init.mass[i]);
                inv_mass[i] = 1.0 / init.mass[i];
            }
        }
        let x0 = init.x.iter().map(D::to_model).collect();
        let nw = init.walls.len();
        let mut s = Stepper {
            law,
            dt: init.dt,
            step: 0,
            f: vec![Arith::zero(); n],
            tq: vec![Arith::zero(); n],
            x_ref: init.x.clone(),
            id: init.id,
            species: init.species,
            body: init.body,
            x: init.x,
            v: init.v,
            w: init.w,
            radius: init.radius,
            mass: init.mass,
            inv_mass,
            dtfm,
            dtirot,
            image: vec![[0; 3]; n],
            x0,
            bodies: init.bodies,
            rings: init.rings,
            walls: init.walls,
            gravity: init.gravity,
            periodic: init.periodic,
            lo: init.lo,
            hi: init.hi,
            skin: init.skin,
            pi: Vec::new(),
            pj: Vec::new(),
            shift: Vec::new(),
            hist: Vec::new(),
            pout: Vec::new(),
            adj_start: Vec::new(),
            adj: Vec::new(),
            wall_hist: if L::HISTORY {
                vec![Arith::zero(); n * nw]
            } else {
                Vec::new()
            },
            wall_out: vec![PairOut::zero(); n * nw],
            rebuilds: 0,
            cells: CellGrid::default(),
            phase_seconds: [0.0; 4],
        };
        s.place_glued(0.0);
        s.rebuild();
        s.compute_forces();
        s
    }

    pub fn n(&self) -> usize {
        self.id.len()
    }

    pub fn time(&self) -> Real {
        self.step as Real * self.dt
    }

    fn any_periodic(&self) -> bool {
        self.periodic.iter().any(|&p| p)
    }

    /// Advances `n` steps.
    ///
    /// One step is LIGGGHTS' order: half kick and drift (`initial_integrate`), glued
    /// bodies moved, neighbour list checked, forces, half kick (`final_integrate`). Inside
    /// a block of steps the final half kick of one step, the initial one of the next and
    /// the displacement check run in the same pass over the particles, each particle's
    /// operations in the same order as unfused, so the bits do not depend on the block.
    pub fn advance(&mut self, n: u64) {
        if n == 0 {
            return;
        }
        let clock = std::time::Instant::now();
        let mut max_disp = self.initial_integrate();
        self.phase_seconds[0] += clock.elapsed().as_secs_f64();
        for k in 0..n {
            let clock = std::time::Instant::now();
            self.step += 1;
            if L::CONTACTS && max_disp > 0.25 * self.skin * self.skin {
                self.rebuild();
            }
            let t_reb = clock.elapsed().as_secs_f64();
            if L::CONTACTS {
                if self.any_periodic() {
                    self.pair_pass::<true>();
                } else {
                    self.pair_pass::<false>();
                }
            }
            let t_pair = clock.elapsed().as_secs_f64();
            max_disp = self.gather_pass(k + 1 < n);
            let t_end = clock.elapsed().as_secs_f64();
            self.phase_seconds[1] += t_reb;
            self.phase_seconds[2] += t_pair - t_reb;
            self.phase_seconds[3] += t_end - t_pair;
        }
    }

    /// Half kick and drift of the free particles, glued ones moved to the next step's
    /// time; returns the largest squared displacement since the last list build.
    fn initial_integrate(&mut self) -> Real {
        let dt = self.dt;
        let rot = L::ROTATION;
        (
            self.x.par_chunks_mut(PARTICLE_CHUNK),
            self.v.par_chunks_mut(PARTICLE_CHUNK),
            self.w.par_chunks_mut(PARTICLE_CHUNK),
            self.f.par_chunks(PARTICLE_CHUNK),
            self.tq.par_chunks(PARTICLE_CHUNK),
            self.dtfm.par_chunks(PARTICLE_CHUNK),
            self.dtirot.par_chunks(PARTICLE_CHUNK),
        )
            .into_par_iter()
            .for_each(|(x, v, w, f, tq, dtfm, dtirot)| {
                for k in 0..x.len() {
                    if dtfm[k] == 0.0 {
                        continue;
                    }
                    v[k] += f[k] * dtfm[k];
                    x[k] += v[k] * dt;
                    if rot {
                        w[k] += tq[k] * dtirot[k];
                    }
                }
            });
        self.place_glued((self.step + 1) as Real * self.dt);
        self.x
            .par_chunks(PARTICLE_CHUNK)
            .zip(self.x_ref.par_chunks(PARTICLE_CHUNK))
            .map(|(x, r)| {
                x.iter()
                    .zip(r)
                    .map(|(a, b)| (*a - *b).norm_sq())
                    .fold(0.0, f64::max)
            })
            .reduce(|| 0.0, f64::max)
    }

    /// Puts glued particles where their bodies carry them at time t.
    fn place_glued(&mut self, t: Real) {
        if self.bodies.is_empty() {
            return;
        }
        for i in 0..self.n() {
            let b = self.body[i];
            if b == FREE {
                continue;
            }
            let (x, v, w) = glued_state::<D>(&self.bodies[b as usize], &self.rings, &self.x0[i], t);
            self.x[i] = x;
            self.v[i] = v;
            self.w[i] = w;
        }
    }

    /// Wraps periodic positions, rebuilds the pair list from a cell grid and carries
    /// every contact's history over to its new slot.
    pub fn rebuild(&mut self) {
        self.rebuilds += 1;
        let n = self.n();
        if self.any_periodic() {
            let l = self.hi - self.lo;
            for i in 0..n {
                let mut xm = D::to_model(&self.x[i]);
                for k in 0..D::D {
                    if self.periodic[k] {
                        let s = ((xm[k] - self.lo[k]) / l[k]).floor();
                        if s != 0.0 {
                            xm[k] -= s * l[k];
                            self.image[i][k] += s as i32;
                        }
                    }
                }
                self.x[i] = D::from_model(&xm);
            }
        }
        self.x_ref.clone_from(&self.x);
        if !L::CONTACTS {
            return;
        }
        let rmax = self.radius.iter().cloned().fold(0.0, f64::max);
        let cut = 2.0 * rmax + self.skin;
        // Cell grid over the bounding box (the periodic box where periodic).
        let xm: Vec<Vector> = self.x.iter().map(D::to_model).collect();
        let mut lo = Vector::repeat(f64::INFINITY);
        let mut hi = Vector::repeat(f64::NEG_INFINITY);
        for p in &xm {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        let mut dims = [1usize; 3];
        let mut size = Vector::repeat(cut);
        for k in 0..D::D {
            if self.periodic[k] {
                lo[k] = self.lo[k];
                hi[k] = self.hi[k];
                let len = hi[k] - lo[k];
                dims[k] = ((len / cut).floor() as usize).max(1);
                size[k] = len / dims[k] as Real;
            } else {
                dims[k] = (((hi[k] - lo[k]) / cut).floor() as usize + 1).max(1);
            }
        }
        let ncell = dims[0] * dims[1] * dims[2];
        let cell_index = |p: &Vector| -> [usize; 3] {
            let mut c = [0usize; 3];
            for k in 0..D::D {
                let q = ((p[k] - lo[k]) / size[k]).floor().max(0.0) as usize;
                c[k] = q.min(dims[k] - 1);
            }
            c
        };
        let g = &mut self.cells;
        g.start.clear();
        g.start.resize(ncell + 1, 0);
        g.cell_of.clear();
        for p in &xm {
            let c = cell_index(p);
            let id = (c[2] * dims[1] + c[1]) * dims[0] + c[0];
            g.cell_of.push(id as u32);
            g.start[id + 1] += 1;
        }
        for c in 0..ncell {
            g.start[c + 1] += g.start[c];
        }
        g.items.clear();
        g.items.resize(n, 0);
        let mut fill = g.start.clone();
        for (i, &c) in g.cell_of.iter().enumerate() {
            g.items[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        let periodic = self.periodic;
        let box_len = self.hi - self.lo;
        let min_image = |d: &mut Vector| {
            for k in 0..3 {
                if periodic[k] {
                    d[k] -= (d[k] / box_len[k]).round() * box_len[k];
                }
            }
        };
        let mut new_pi = Vec::with_capacity(self.pi.len() + 16);
        let mut new_pj = Vec::with_capacity(self.pi.len() + 16);
        let mut new_shift = Vec::new();
        let mut row: Vec<(u32, Vector)> = Vec::new();
        let span = |k: usize, c: usize| -> Vec<usize> {
            if k >= D::D {
                return vec![0];
            }
            let d = dims[k];
            let mut v = Vec::with_capacity(3);
            for o in [-1i64, 0, 1] {
                let q = c as i64 + o;
                if periodic[k] {
                    v.push(q.rem_euclid(d as i64) as usize);
                } else if q >= 0 && (q as usize) < d {
                    v.push(q as usize);
                }
            }
            v.sort_unstable();
            v.dedup();
            v
        };
        for i in 0..n {
            let c = cell_index(&xm[i]);
            row.clear();
            for cz in span(2, c[2]) {
                for cy in span(1, c[1]) {
                    for cx in span(0, c[0]) {
                        let id = (cz * dims[1] + cy) * dims[0] + cx;
                        let g = &self.cells;
                        for &j in &g.items[g.start[id] as usize..g.start[id + 1] as usize] {
                            if (j as usize) <= i {
                                continue;
                            }
                            let j = j as usize;
                            if self.body[i] != FREE && self.body[j] != FREE {
                                continue;
                            }
                            let raw = xm[i] - xm[j];
                            let mut d = raw;
                            min_image(&mut d);
                            let reach = self.radius[i] + self.radius[j] + self.skin;
                            if d.norm_squared() < reach * reach {
                                row.push((j as u32, d - raw));
                            }
                        }
                    }
                }
            }
            row.sort_unstable_by_key(|e| e.0);
            row.dedup_by_key(|e| e.0);
            for (j, s) in &row {
                new_pi.push(i as u32);
                new_pj.push(*j);
                if self.any_periodic() {
                    new_shift.push(D::from_model(s));
                }
            }
        }
        // Carry history over: both lists are sorted by (i, j).
        if L::HISTORY {
            let mut new_hist = vec![<D::Vect as Arith>::zero(); new_pi.len()];
            let mut a = 0;
            for (k, h) in new_hist.iter_mut().enumerate() {
                let key = (new_pi[k], new_pj[k]);
                while a < self.pi.len() && (self.pi[a], self.pj[a]) < key {
                    a += 1;
                }
                if a < self.pi.len() && (self.pi[a], self.pj[a]) == key {
                    *h = self.hist[a];
                }
            }
            self.hist = new_hist;
        }
        self.pi = new_pi;
        self.pj = new_pj;
        self.shift = new_shift;
        self.pout = vec![PairOut::zero(); self.pi.len()];
        self.build_adjacency();
    }

    fn build_adjacency(&mut self) {
        let n = self.n();
        self.adj_start.clear();
        self.adj_start.resize(n + 1, 0);
        for k in 0..self.pi.len() {
            self.adj_start[self.pi[k] as usize + 1] += 1;
            self.adj_start[self.pj[k] as usize + 1] += 1;
        }
        for i in 0..n {
            self.adj_start[i + 1] += self.adj_start[i];
        }
        self.adj.clear();
        self.adj.resize(self.adj_start[n] as usize, 0);
        let mut fill = self.adj_start.clone();
        for k in 0..self.pi.len() {
            let (i, j) = (self.pi[k] as usize, self.pj[k] as usize);
            self.adj[fill[i] as usize] = (k as u32) << 1;
            fill[i] += 1;
            self.adj[fill[j] as usize] = ((k as u32) << 1) | 1;
            fill[j] += 1;
        }
    }

    /// Forces and torques on every particle at the start (no integration: the gather's
    /// half kick runs on zero time by saving and restoring the velocities).
    fn compute_forces(&mut self) {
        if L::CONTACTS {
            if self.any_periodic() {
                self.pair_pass::<true>();
            } else {
                self.pair_pass::<false>();
            }
        }
        let (v, w) = (self.v.clone(), self.w.clone());
        self.gather_pass(false);
        self.v = v;
        self.w = w;
    }

    fn pair_pass<const P: bool>(&mut self) {
        let law = self.law;
        let dt = self.dt;
        let (x, v, w, r, im) = (&self.x, &self.v, &self.w, &self.radius, &self.inv_mass);
        let (pi, pj, shift) = (&self.pi, &self.pj, &self.shift);
        let kernel = move |k: usize, xi: &mut D::Vect| -> PairOut<D> {
            let i = pi[k] as usize;
            let j = pj[k] as usize;
            let mut del = x[i] - x[j];
            if P {
                del += shift[k];
            }
            let rsq = del.norm_sq();
            let radsum = r[i] + r[j];
            if rsq >= radsum * radsum {
                *xi = Arith::zero();
                return PairOut::zero();
            }
            let rr = rsq.sqrt();
            let en = del * (1.0 / rr);
            let reff = if L::NEEDS_REFF {
                r[i] * r[j] / radsum
            } else {
                0.0
            };
            let c = ContactInput::<D> {
                en,
                delta: radsum - rr,
                vr: v[i] - v[j],
                wi: if L::ROTATION { w[i] } else { Arith::zero() },
                wj: if L::ROTATION { w[j] } else { Arith::zero() },
                ri: r[i],
                rj: r[j],
                meff: 1.0 / (im[i] + im[j]),
                reff,
            };
            law.eval(&c, xi, dt).into()
        };
        if L::HISTORY {
            self.pout
                .par_chunks_mut(PAIR_CHUNK)
                .zip(self.hist.par_chunks_mut(PAIR_CHUNK))
                .enumerate()
                .for_each(|(c, (out, hist))| {
                    let k0 = c * PAIR_CHUNK;
                    for (m, (o, h)) in out.iter_mut().zip(hist.iter_mut()).enumerate() {
                        *o = kernel(k0 + m, h);
                    }
                });
        } else {
            self.pout
                .par_chunks_mut(PAIR_CHUNK)
                .enumerate()
                .for_each(|(c, out)| {
                    let k0 = c * PAIR_CHUNK;
                    let mut h = <D::Vect as Arith>::zero();
                    for (m, o) in out.iter_mut().enumerate() {
                        *o = kernel(k0 + m, &mut h);
                    }
                });
        }
    }

    /// Per particle: sums its pair slots in list order, adds walls and gravity, then the
    /// final half kick; with `fused`, also the next step's half kick and drift (and glued
    /// particles moved to the next step's time), returning the largest squared
    /// displacement since the last list build (0 when not fused).
    fn gather_pass(&mut self, fused: bool) -> Real {
        let law = self.law;
        let dt = self.dt;
        let t = self.time();
        let t_next = (self.step + 1) as Real * self.dt;
        let nw = self.walls.len();
        let (adj_start, adj, pout) = (&self.adj_start, &self.adj, &self.pout);
        let (r, mass, body, dtfm, dtirot) = (
            &self.radius,
            &self.mass,
            &self.body,
            &self.dtfm,
            &self.dtirot,
        );
        let (x_ref, x0, bodies) = (&self.x_ref, &self.x0, &self.bodies);
        let walls = &self.walls;
        let rings = &self.rings;
        let gravity = self.gravity;
        let contacts = L::CONTACTS;
        let rot = L::ROTATION;
        let mut wall_hist_dummy: Vec<D::Vect> = Vec::new();
        let wall_hist: &mut Vec<D::Vect> = if L::HISTORY {
            &mut self.wall_hist
        } else {
            &mut wall_hist_dummy
        };
        let wall_chunk = PARTICLE_CHUNK * nw.max(1);
        let mut empty_out: Vec<PairOut<D>> = Vec::new();
        let wall_out: &mut Vec<PairOut<D>> = if nw > 0 {
            &mut self.wall_out
        } else {
            &mut empty_out
        };
        let mut wo_chunks: Vec<&mut [PairOut<D>]> = wall_out.chunks_mut(wall_chunk).collect();
        let mut wh_chunks: Vec<&mut [D::Vect]> = wall_hist.chunks_mut(wall_chunk).collect();
        let nchunks = self.f.len().div_ceil(PARTICLE_CHUNK);
        wo_chunks.resize_with(nchunks, || &mut []);
        wh_chunks.resize_with(nchunks, || &mut []);
        (
            self.f.par_chunks_mut(PARTICLE_CHUNK),
            self.tq.par_chunks_mut(PARTICLE_CHUNK),
            self.x.par_chunks_mut(PARTICLE_CHUNK),
            self.v.par_chunks_mut(PARTICLE_CHUNK),
            self.w.par_chunks_mut(PARTICLE_CHUNK),
            wo_chunks.into_par_iter(),
            wh_chunks.into_par_iter(),
        )
            .into_par_iter()
            .enumerate()
            .map(|(c, (f, tq, x, v, w, wo, wh))| {
                let i0 = c * PARTICLE_CHUNK;
                for (m, (fi, ti)) in f.iter_mut().zip(tq.iter_mut()).enumerate() {
                    let i = i0 + m;
                    let mut fs = <D::Vect as Arith>::zero();
                    let mut ts = <D::AngVect as Arith>::zero();
                    if contacts {
                        for &e in &adj[adj_start[i] as usize..adj_start[i + 1] as usize] {
                            let o = &pout[(e >> 1) as usize];
                            if e & 1 == 0 {
                                fs += o.force;
                                ts += o.torque_i;
                            } else {
                                fs -= o.force;
                                ts += o.torque_j;
                            }
                        }
                    }
                    *fi = fs;
                    *ti = ts;
                }
                if nw > 0 && contacts {
                    for m in 0..f.len() {
                        let i = i0 + m;
                        if body[i] != FREE {
                            continue;
                        }
                        for (k, wall) in walls.iter().enumerate() {
                            let slot = m * nw + k;
                            let mut dummy = <D::Vect as Arith>::zero();
                            let xi = if L::HISTORY {
                                &mut wh[slot]
                            } else {
                                &mut dummy
                            };
                            let out = wall_contact::<D, L>(
                                &law, wall, rings, t, dt, x[m], v[m], w[m], r[i], mass[i], xi,
                            );
                            f[m] += out.force;
                            tq[m] += out.torque_i;
                            wo[slot] = out;
                        }
                    }
                }
                if let Some(g) = gravity {
                    for m in 0..f.len() {
                        if body[i0 + m] == FREE {
                            f[m] += g * mass[i0 + m];
                        }
                    }
                }
                let mut worst: Real = 0.0;
                for m in 0..f.len() {
                    let i = i0 + m;
                    if body[i] == FREE {
                        // final_integrate of this step
                        v[m] += f[m] * dtfm[i];
                        if rot {
                            w[m] += tq[m] * dtirot[i];
                        }
                        if fused {
                            // initial_integrate of the next
                            v[m] += f[m] * dtfm[i];
                            x[m] += v[m] * dt;
                            if rot {
                                w[m] += tq[m] * dtirot[i];
                            }
                        }
                    } else if fused {
                        let (xg, vg, wg) =
                            glued_state::<D>(&bodies[body[i] as usize], rings, &x0[i], t_next);
                        x[m] = xg;
                        v[m] = vg;
                        w[m] = wg;
                    }
                    if fused {
                        worst = worst.max((x[m] - x_ref[i]).norm_sq());
                    }
                }
                worst
            })
            .reduce(|| 0.0, Real::max)
    }
}

/// Position, velocity and spin of a glued particle at time t.
#[inline]
fn glued_state<D: Dim>(
    m: &BodyMotion,
    rings: &[RingMotion],
    x0: &Vector,
    t: Real,
) -> (D::Vect, D::Vect, D::AngVect) {
    let (s, sdot) = match m.ring {
        Some(r) => {
            let ring = rings[r];
            let (rad, rate) = ring.at(t);
            (rad / ring.from, rate / ring.from)
        }
        None => (1.0, 0.0),
    };
    let (sn, cs) = (m.omega * t).sin_cos();
    let d = x0 - m.center;
    let rd = Vector::new(cs * d.x - sn * d.y, sn * d.x + cs * d.y, d.z);
    let rd_xy = Vector::new(rd.x, rd.y, 0.0);
    let x = m.center + m.velocity * t + rd_xy * s + Vector::new(0.0, 0.0, rd.z);
    let v = m.velocity + Vector::new(-m.omega * rd.y, m.omega * rd.x, 0.0) * s + rd_xy * sdot;
    (
        D::from_model(&x),
        D::from_model(&v),
        D::ang_from_model(&Vector::new(0.0, 0.0, m.omega)),
    )
}

/// Geometry of a particle against a wall at time t: (overlap, unit normal from the wall
/// to the particle, wall velocity at the contact point), all in model vectors.
pub fn wall_geometry(
    wall: &WallGeom,
    rings: &[RingMotion],
    t: Real,
    x: &Vector,
    r: Real,
) -> Option<(Real, Vector, Vector)> {
    match *wall {
        WallGeom::Cylinder {
            center,
            radius,
            outside,
            omega,
            ring,
        } => {
            let (rad, rate) = match ring {
                Some(k) => rings[k].at(t),
                None => (radius, 0.0),
            };
            let rel = Vector::new(x.x - center.x, x.y - center.y, 0.0);
            let d = rel.norm();
            let delta = if outside { rad + r - d } else { d + r - rad };
            if delta <= 0.0 || d == 0.0 {
                return None;
            }
            let radial = rel / d;
            let en = if outside { radial } else { -radial };
            // The wall point under the contact, at the wall's radius.
            let cp = radial * rad;
            let vw = Vector::new(-omega * cp.y, omega * cp.x, 0.0) + radial * rate;
            Some((delta, en, vw))
        }
        WallGeom::Plane {
            point,
            normal,
            velocity,
        } => {
            let p = point + velocity * t;
            let delta = r - (x - p).dot(&normal);
            if delta <= 0.0 {
                return None;
            }
            Some((delta, normal, velocity))
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline]
fn wall_contact<D: Dim, L: ContactLaw<D>>(
    law: &L,
    wall: &WallGeom,
    rings: &[RingMotion],
    t: Real,
    dt: Real,
    x: D::Vect,
    v: D::Vect,
    w: D::AngVect,
    r: Real,
    m: Real,
    xi: &mut D::Vect,
) -> PairOut<D> {
    let xm = D::to_model(&x);
    match wall_geometry(wall, rings, t, &xm, r) {
        None => {
            *xi = Arith::zero();
            PairOut::zero()
        }
        Some((delta, en, vw)) => {
            let c = ContactInput::<D> {
                en: D::from_model(&en),
                delta,
                vr: v - D::from_model(&vw),
                wi: if L::ROTATION { w } else { Arith::zero() },
                wj: Arith::zero(),
                ri: r,
                rj: 0.0,
                meff: m,
                reff: r,
            };
            law.eval(&c, xi, dt).into()
        }
    }
}

impl<D: Dim, L: ContactLaw<D>> Stepper<D, L> {
    /// Reference positions of the last neighbour-list build.
    pub(crate) fn x_ref_clone(&self) -> Vec<D::Vect> {
        self.x_ref.clone()
    }
    pub(crate) fn set_x_ref(&mut self, x: Vec<D::Vect>) {
        self.x_ref = x;
    }
    /// Rebuilds what is derived from the restored pair list.
    pub(crate) fn after_load(&mut self) {
        self.build_adjacency();
    }
}
