//! The time stepper: structure-of-arrays particle state, a Verlet neighbour list with
//! contact history, and a velocity-Verlet integrator (LIGGGHTS `fix nve/sphere`), all
//! monomorphised over one [`ContactLaw`].
//!
//! Particles are kept in a spatial order (a Morton curve over the neighbour cells, renewed
//! every [`SORT_EVERY`] list builds) and cut into fixed blocks of [`BLOCK`] particles, the
//! parallel work units. The pairs of the list belong to the block of their first particle.
//! A block sums the forces of its own pairs straight into its particles; a pair whose
//! second particle lies in a later block leaves that particle's share in a slot, which the
//! particle adds in the integration pass.
//!
//! Determinism: the blocks depend on the particle count only, never on the thread pool,
//! and every particle sums its contributions in one fixed order (its own block's pairs in
//! list order, then its slots in list order, then walls, then gravity), so every thread
//! count gives bit-identical results.

use crate::contact_law::{ContactInput, ContactLaw, ContactOutput};
use crate::team::{Patience, PoisonOnPanic, SpinBarrier};
use granavg_model::math::{Arith, Dim};
use granavg_model::{Real, Vector};
use rayon::prelude::*;
use std::sync::{Mutex, RwLock};

/// Particles per block, the parallel work unit (fixed, so that nothing depends on the pool;
/// small enough that two threads balance, large enough that most pairs stay in one block).
pub const BLOCK: usize = 256;
/// List builds between two spatial sorts of the particles.
pub const SORT_EVERY: u64 = 8;
/// Marks a free particle in `body`.
pub const FREE: u32 = u32::MAX;
/// Marks a pair whose two particles lie in the same block.
const INTERNAL: u32 = u32::MAX;

/// The force result of one pair slot.
#[derive(Debug, Clone, Copy)]
pub struct PairOut<D: Dim> {
    pub force: D::Vect,
    pub torque_i: D::AngVect,
    pub torque_j: D::AngVect,
}

impl<D: Dim> PairOut<D> {
    pub fn zero() -> Self {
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

/// One pair of the neighbour list, i < j in the stepper's order, with what the kernel
/// would otherwise recompute every step.
#[derive(Debug, Clone, Copy)]
pub struct PairRec {
    pub i: u32,
    pub j: u32,
    /// Index of j's slot in the block's `xout`, or `INTERNAL`.
    slot: u32,
    /// r_i + r_j.
    pub radsum: Real,
    /// 1/(1/m_i + 1/m_j), the glued partner counting as infinitely heavy.
    pub meff: Real,
}

/// The pairs of one block of particles and their per-pair state.
pub struct PairBlock<D: Dim> {
    /// Sorted by (i, j).
    pub pairs: Vec<PairRec>,
    /// Periodic image correction of x_i − x_j, only kept for periodic domains.
    pub shift: Vec<D::Vect>,
    /// Tangential springs, only kept when the law has history.
    pub hist: Vec<D::Vect>,
    /// The forces of the last step of each `advance` (what snapshots report).
    pub pout: Vec<PairOut<D>>,
    /// Force on i and torque on j of the pairs whose j lies in a later block.
    xout: Vec<(D::Vect, D::AngVect)>,
    /// (particle, wall) that may touch before the next build, sorted.
    walls: Vec<(u32, u32)>,
}

impl<D: Dim> PairBlock<D> {
    fn new() -> Self {
        PairBlock {
            pairs: Vec::new(),
            shift: Vec::new(),
            hist: Vec::new(),
            pout: Vec::new(),
            xout: Vec::new(),
            walls: Vec::new(),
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
    /// Where the particle with id k + 1 sits in the stepper's order.
    pub pos_of_id: Vec<u32>,
    pub bodies: Vec<BodyMotion>,
    pub rings: Vec<RingMotion>,
    pub walls: Vec<WallGeom>,
    pub gravity: Option<D::Vect>,
    pub periodic: [bool; 3],
    pub lo: Vector,
    pub hi: Vector,
    skin: Real,
    /// Positions at the last list build, and its step.
    x_ref: Vec<D::Vect>,
    ref_step: u64,
    /// One per block of particles (none without contacts).
    pub blocks: Vec<PairBlock<D>>,
    /// Per particle, its slots in earlier blocks' pairs: (block, slot), in list order.
    xadj_start: Vec<u32>,
    xadj: Vec<(u32, u32)>,
    /// Per particle and wall (index i · walls + k).
    pub wall_hist: Vec<D::Vect>,
    pub wall_out: Vec<PairOut<D>>,
    pub rebuilds: u64,
    cells: CellGrid,
    /// The previous list, (i, j, ξ) sorted, while a new one is built.
    old: Vec<(u32, u32, D::Vect)>,
    /// Wall-clock seconds spent per phase: integrate, rebuild, pairs, gather.
    pub phase_seconds: [f64; 4],
    /// Per block, the seconds of its pairs and of its integration in a step, as the thread
    /// teams measured them (the next team's assignment of blocks; empty until a team ran).
    block_cost: Vec<[f64; 2]>,
    /// How long the team's barrier spins and yields before it sleeps.
    pub(crate) team_patience: Patience,
    /// List builds to go on the rayon passes after a team whose threads often lacked a
    /// core (their barrier outlasted its spin): on an overloaded machine rayon's threads
    /// take over each other's blocks, a team's cannot.
    team_backoff: u32,
}

/// What the integration pass of one step reads besides a block's own state (a macro, not
/// a method, so that the borrows stay per field).
macro_rules! gather_ctx {
    ($s:expr, $fused:expr, $record:expr) => {
        GatherCtx::<D, L> {
            law: $s.law,
            dt: $s.dt,
            t: $s.time(),
            t_next: ($s.step + 1) as Real * $s.dt,
            nw: $s.walls.len(),
            xadj_start: &$s.xadj_start,
            xadj: &$s.xadj,
            r: &$s.radius,
            mass: &$s.mass,
            body: &$s.body,
            dtfm: &$s.dtfm,
            dtirot: &$s.dtirot,
            x_ref: &$s.x_ref,
            x0: &$s.x0,
            bodies: &$s.bodies,
            walls: &$s.walls,
            rings: &$s.rings,
            gravity: $s.gravity,
            contacts: L::CONTACTS && !$s.blocks.is_empty(),
            fused: $fused,
            record: $record,
        }
    };
}

#[derive(Default)]
struct CellGrid {
    start: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
    dims: [usize; 3],
}

/// The neighbour cells' geometry of one list build.
#[derive(Clone, Copy)]
struct Grid {
    lo: Vector,
    size: Vector,
    dims: [usize; 3],
}

impl Grid {
    fn cell(&self, p: &Vector, d: usize) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..d {
            let q = ((p[k] - self.lo[k]) / self.size[k]).floor().max(0.0) as usize;
            c[k] = q.min(self.dims[k] - 1);
        }
        c
    }
}

/// Interleaves the bits of a cell's coordinates (Z-order), so that particles close in
/// space are close in memory.
fn morton(c: [usize; 3]) -> u64 {
    let mut key = 0u64;
    for bit in 0..21 {
        for (k, &ck) in c.iter().enumerate() {
            key |= (((ck >> bit) & 1) as u64) << (3 * bit + k);
        }
    }
    key
}

/// `v` in the order `perm` (new k holds old perm[k]).
fn permute<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
    if v.len() == perm.len() {
        *v = perm.iter().map(|&p| v[p as usize]).collect();
    }
}

/// Rows of `width` values of `v` in the order `perm`.
fn permute_rows<T: Copy>(v: &mut Vec<T>, perm: &[u32], width: usize) {
    if width == 0 || v.len() != perm.len() * width {
        return;
    }
    let mut out = Vec::with_capacity(v.len());
    for &p in perm {
        out.extend_from_slice(&v[p as usize * width..(p as usize + 1) * width]);
    }
    *v = out;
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
        let pos_of_id = (0..n as u32).collect();
        let mut s = Stepper {
            law,
            dt: init.dt,
            step: 0,
            f: vec![Arith::zero(); n],
            tq: vec![Arith::zero(); n],
            x_ref: init.x.clone(),
            ref_step: 0,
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
            pos_of_id,
            bodies: init.bodies,
            rings: init.rings,
            walls: init.walls,
            gravity: init.gravity,
            periodic: init.periodic,
            lo: init.lo,
            hi: init.hi,
            skin: init.skin,
            blocks: Vec::new(),
            xadj_start: vec![0; n + 1],
            xadj: Vec::new(),
            wall_hist: if L::HISTORY {
                vec![Arith::zero(); n * nw]
            } else {
                Vec::new()
            },
            wall_out: vec![PairOut::zero(); n * nw],
            rebuilds: 0,
            cells: CellGrid::default(),
            old: Vec::new(),
            phase_seconds: [0.0; 4],
            block_cost: Vec::new(),
            team_patience: Patience::default(),
            team_backoff: 0,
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

    /// Pairs in the neighbour list.
    pub fn pair_count(&self) -> usize {
        self.blocks.iter().map(|b| b.pairs.len()).sum()
    }

    /// Every pair of the list in list order: (block, index in the block).
    pub fn pair_slots(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        self.blocks
            .iter()
            .enumerate()
            .flat_map(|(b, blk)| (0..blk.pairs.len()).map(move |k| (b, k)))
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
        let mut k = 0;
        while k < n {
            let clock = std::time::Instant::now();
            self.step += 1;
            // The pair forces of the last step are kept for snapshots.
            let record = k + 1 == n;
            if L::CONTACTS
                && (max_disp > 0.25 * self.skin * self.skin || self.wall_travel() > 0.5 * self.skin)
            {
                self.rebuild();
                self.team_backoff = self.team_backoff.saturating_sub(1);
            }
            let t_reb = clock.elapsed().as_secs_f64();
            self.phase_seconds[1] += t_reb;
            let threads = self.team_size();
            if threads > 1 && self.team_backoff == 0 {
                // Every step up to the next list build on a team of threads.
                let (done, disp) = if self.any_periodic() {
                    self.team_steps::<true>(threads, n - k)
                } else {
                    self.team_steps::<false>(threads, n - k)
                };
                k += done;
                max_disp = disp;
                continue;
            }
            if self.any_periodic() {
                self.pair_pass::<true>(record);
            } else {
                self.pair_pass::<false>(record);
            }
            let t_pair = clock.elapsed().as_secs_f64();
            max_disp = self.gather_pass(k + 1 < n, record);
            let t_end = clock.elapsed().as_secs_f64();
            self.phase_seconds[2] += t_pair - t_reb;
            self.phase_seconds[3] += t_end - t_pair;
            k += 1;
        }
    }

    /// Threads for the steps between two list builds: the rayon pool's, at most one per
    /// block; 1 runs the passes on rayon as before (no team, no barrier).
    fn team_size(&self) -> usize {
        if !L::CONTACTS || self.blocks.len() < 2 {
            return 1;
        }
        rayon::current_num_threads().min(self.blocks.len())
    }

    /// Which thread computes each block, for `threads` threads: of about equal cost in
    /// each of the two phases (the seconds the last teams measured, or before any team
    /// ran, the pairs and a third of a pair per particle). Which thread computes a block
    /// changes no bits.
    fn assign_blocks(&self, threads: usize) -> Vec<usize> {
        let n = self.n();
        let nb = self.blocks.len();
        let measured =
            self.block_cost.len() == nb && self.block_cost.iter().all(|c| c[0] > 0.0 && c[1] > 0.0);
        let cost: Vec<[f64; 2]> = if measured {
            self.block_cost.clone()
        } else {
            self.blocks
                .iter()
                .enumerate()
                .map(|(b, blk)| {
                    let particles = ((b + 1) * BLOCK).min(n) - b * BLOCK;
                    [blk.pairs.len() as f64, particles as f64 / 3.0]
                })
                .collect()
        };
        if threads == 2 && nb <= 14 {
            // Every split (block 0 on thread 0): the step waits for the slower thread at
            // both barriers.
            let mut best = (f64::INFINITY, 0u32);
            for mask in 0..(1u32 << (nb - 1)) {
                let mut sum = [[0.0f64; 2]; 2];
                for (b, c) in cost.iter().enumerate() {
                    let t = if b == 0 {
                        0
                    } else {
                        ((mask >> (b - 1)) & 1) as usize
                    };
                    sum[t][0] += c[0];
                    sum[t][1] += c[1];
                }
                if mask == 0 {
                    continue;
                }
                let span = sum[0][0].max(sum[1][0]) + sum[0][1].max(sum[1][1]);
                if span < best.0 {
                    best = (span, mask);
                }
            }
            return (0..nb)
                .map(|b| {
                    if b == 0 {
                        0
                    } else {
                        ((best.1 >> (b - 1)) & 1) as usize
                    }
                })
                .collect();
        }
        // Largest first, each to the least loaded thread.
        let mut order: Vec<usize> = (0..nb).collect();
        order.sort_by(|&a, &b| (cost[b][0] + cost[b][1]).total_cmp(&(cost[a][0] + cost[a][1])));
        let mut load = vec![0.0f64; threads];
        let mut owner = vec![0usize; nb];
        for (k, &b) in order.iter().enumerate() {
            // The first `threads` blocks go one to each thread, so that none is idle.
            let t = if k < threads {
                k
            } else {
                (0..threads)
                    .min_by(|&x, &y| load[x].total_cmp(&load[y]))
                    .unwrap_or(0)
            };
            owner[b] = t;
            load[t] += cost[b][0] + cost[b][1];
        }
        owner
    }

    /// Runs steps from `self.step` (its list already built) on a team of `threads`
    /// threads until `left` steps are done or the list must be rebuilt before the next
    /// one; returns the steps done and the largest squared displacement since the list
    /// build. `self.step` is left at the last step done.
    ///
    /// Each thread owns a set of blocks (`assign_blocks`) for the whole run and meets the
    /// others at a [`SpinBarrier`] twice per step: after the pairs (their slots are read
    /// by later blocks) and after the integration (the new positions are read by other
    /// blocks' pairs). Each thread works on a full-length copy of x, v, ω, integrates its
    /// own blocks' particles in it, and before each pair phase copies in the particles of
    /// other threads its pairs reach (`imports`), which their owners publish after each
    /// integration (`exports`). Shared state crosses threads only through `RwLock`s,
    /// uncontended because the barrier separates the phases.
    fn team_steps<const P: bool>(&mut self, threads: usize, left: u64) -> (u64, Real) {
        let n = self.n();
        let nb = self.blocks.len();
        let block_owner = self.assign_blocks(threads);
        let mut owned: Vec<Vec<usize>> = vec![Vec::new(); threads];
        let mut block_slot = vec![0usize; nb];
        for (b, &t) in block_owner.iter().enumerate() {
            block_slot[b] = owned[t].len();
            owned[t].push(b);
        }
        let owner_of = |j: u32| block_owner[j as usize / BLOCK];
        // Which particles of other threads each thread's pairs read, and who publishes them.
        let mut exports: Vec<Vec<u32>> = vec![Vec::new(); threads];
        let mut needs: Vec<Vec<u32>> = Vec::with_capacity(threads);
        for (t, mine) in owned.iter().enumerate() {
            let mut need: Vec<u32> = mine
                .iter()
                .flat_map(|&b| self.blocks[b].pairs.iter().map(|p| p.j))
                .filter(|&j| owner_of(j) != t)
                .collect();
            need.sort_unstable();
            need.dedup();
            for &j in &need {
                exports[owner_of(j)].push(j);
            }
            needs.push(need);
        }
        for e in &mut exports {
            e.sort_unstable();
            e.dedup();
        }
        // Per thread: (owner, index in the owner's exports, particle).
        let imports: Vec<Vec<(u32, u32, u32)>> = needs
            .iter()
            .map(|need| {
                need.iter()
                    .map(|&j| {
                        let u = owner_of(j);
                        let k = exports[u].partition_point(|&e| e < j);
                        (u as u32, k as u32, j)
                    })
                    .collect()
            })
            .collect();
        let published: Vec<RwLock<Vec<Kin<D>>>> = exports
            .iter()
            .map(|e| {
                let (x, v, w) = (&self.x, &self.v, &self.w);
                RwLock::new(
                    e.iter()
                        .map(|&j| (x[j as usize], v[j as usize], w[j as usize]))
                        .collect(),
                )
            })
            .collect();
        // Thread 0 works on the stepper's own arrays, the others on copies.
        let mut copies: Vec<Kins<D>> = (1..threads)
            .map(|_| (self.x.clone(), self.v.clone(), self.w.clone()))
            .collect();
        let nw = self.walls.len();
        let first = self.step;
        let base = gather_ctx!(self, true, false);
        let skin = self.skin;
        let t_ref = self.ref_step as Real * self.dt;
        let law = self.law;
        let radius = &self.radius;
        // Per block: its pairs, f, τ and wall state, handed to its owner.
        let wall_chunk = BLOCK * nw.max(1);
        let mut wo: Vec<&mut [PairOut<D>]> = self.wall_out.chunks_mut(wall_chunk).collect();
        let mut wh: Vec<&mut [D::Vect]> = if L::HISTORY {
            self.wall_hist.chunks_mut(wall_chunk).collect()
        } else {
            Vec::new()
        };
        wo.resize_with(nb, || &mut []);
        wh.resize_with(nb, || &mut []);
        let mut blocks_of: Vec<Vec<&mut PairBlock<D>>> = (0..threads).map(|_| Vec::new()).collect();
        let mut own_of: Vec<Vec<OwnBlock<'_, D>>> = (0..threads).map(|_| Vec::new()).collect();
        for (b, ((((blk, f), tq), wo), wh)) in self
            .blocks
            .iter_mut()
            .zip(self.f.chunks_mut(BLOCK))
            .zip(self.tq.chunks_mut(BLOCK))
            .zip(wo)
            .zip(wh)
            .enumerate()
        {
            let t = block_owner[b];
            blocks_of[t].push(blk);
            own_of[t].push(OwnBlock {
                c: b,
                f,
                tq,
                wo,
                wh,
            });
        }
        let blocks: Vec<RwLock<Vec<&mut PairBlock<D>>>> =
            blocks_of.into_iter().map(RwLock::new).collect();
        let barrier = SpinBarrier::new(threads, self.team_patience);
        let shared = Team {
            block_owner: &block_owner,
            block_slot: &block_slot,
            blocks: &blocks,
            published: &published,
            exports: &exports,
            imports: &imports,
            barrier: &barrier,
            base,
            law,
            radius,
            skin,
            t_ref,
            first,
            left,
        };
        let mut members: Vec<Mutex<Option<Member<'_, D>>>> = Vec::with_capacity(threads);
        let mut own = Some((&mut self.x[..], &mut self.v[..], &mut self.w[..]));
        let mut copy_iter = copies.iter_mut();
        for blocks in own_of {
            let (x, v, w) = match own.take() {
                Some(o) => o,
                None => match copy_iter.next() {
                    Some((x, v, w)) => (&mut x[..], &mut v[..], &mut w[..]),
                    None => break,
                },
            };
            members.push(Mutex::new(Some(Member { x, v, w, blocks })));
        }
        let shared = &shared;
        let members = &members;
        // The pool's threads are the team: they are already running, and each wakes once
        // per run of steps instead of twice per step.
        let results: Vec<Option<Ran>> = rayon::broadcast(|ctx| {
            let t = ctx.index();
            let m = members
                .get(t)?
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .take()?;
            Some(shared.member::<P>(t, m))
        });
        drop(blocks);
        // More than one slow wait in eight steps: the machine is short of cores.
        if barrier.slow_waits() as u64 * TEAM_SLOW_STEPS > results_steps(&results) {
            self.team_backoff = TEAM_BACKOFF;
        }
        // The blocks integrated on copies go back into the stepper's arrays.
        for (t, (x, v, w)) in copies.iter().enumerate() {
            for &c in &owned[t + 1] {
                let (lo, hi) = (c * BLOCK, ((c + 1) * BLOCK).min(n));
                self.x[lo..hi].copy_from_slice(&x[lo..hi]);
                self.v[lo..hi].copy_from_slice(&v[lo..hi]);
                self.w[lo..hi].copy_from_slice(&w[lo..hi]);
            }
        }
        // Measured block costs make the next assignment.
        if self.block_cost.len() != nb {
            self.block_cost.clear();
            self.block_cost.resize(nb, [0.0; 2]);
        }
        let mut lead = None;
        for (t, r) in results.into_iter().flatten().enumerate() {
            for (&c, cost) in owned[t].iter().zip(&r.block_seconds) {
                let old = &mut self.block_cost[c];
                for k in 0..2 {
                    if cost[k].is_finite() {
                        old[k] = if old[k] > 0.0 {
                            0.5 * (old[k] + cost[k])
                        } else {
                            cost[k]
                        };
                    }
                }
            }
            if t == 0 {
                lead = Some(r);
            }
        }
        let Some(lead) = lead else {
            unreachable!("thread 0 of the pool runs the first member");
        };
        self.step = first + lead.steps - 1;
        self.phase_seconds[2] += lead.pairs_seconds;
        self.phase_seconds[3] += lead.gather_seconds;
        (lead.steps, lead.max_disp)
    }

    /// How far the walls' surfaces have moved since the last list build.
    fn wall_travel(&self) -> Real {
        wall_travel(
            &self.walls,
            &self.rings,
            self.time(),
            self.ref_step as Real * self.dt,
        )
    }

    /// Half kick and drift of the free particles, glued ones moved to the next step's
    /// time; returns the largest squared displacement since the last list build.
    fn initial_integrate(&mut self) -> Real {
        let dt = self.dt;
        let rot = L::ROTATION;
        (
            self.x.par_chunks_mut(BLOCK),
            self.v.par_chunks_mut(BLOCK),
            self.w.par_chunks_mut(BLOCK),
            self.f.par_chunks(BLOCK),
            self.tq.par_chunks(BLOCK),
            self.dtfm.par_chunks(BLOCK),
            self.dtirot.par_chunks(BLOCK),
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
            .par_chunks(BLOCK)
            .zip(self.x_ref.par_chunks(BLOCK))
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

    /// The cell grid of a list build: over the bounding box of the particles (the
    /// periodic box along periodic axes), cells at least `cut` wide.
    fn grid(&self, cut: Real) -> Grid {
        let mut lo = Vector::repeat(f64::INFINITY);
        let mut hi = Vector::repeat(f64::NEG_INFINITY);
        for p in &self.x {
            let p = D::to_model(p);
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        let mut dims = [1usize; 3];
        let mut size = Vector::repeat(cut);
        for k in 0..D::D {
            if self.periodic[k] {
                lo[k] = self.lo[k];
                hi[k] = self.hi[k];
            }
        }
        // Cells of at least `cut`, but no more than a few per particle: a few particles
        // spread far apart (1e5 diameters) would otherwise ask for ~1e17 empty cells.
        let max_cells = (8 * self.n()).max(64);
        let mut cell = if cut > 0.0 { cut } else { Real::MIN_POSITIVE };
        let mut fits = false;
        // Doubling from the smallest positive number reaches any finite size in 2100 steps;
        // past that (NaN positions) one cell holds everything, which is slow but right.
        for _ in 0..2100 {
            for k in 0..D::D {
                let len = hi[k] - lo[k];
                if self.periodic[k] {
                    dims[k] = ((len / cell).floor().min(1e9) as usize).max(1);
                    size[k] = len / dims[k] as Real;
                } else {
                    dims[k] = ((len / cell).floor().min(1e9) as usize + 1).max(1);
                    size[k] = cell;
                }
            }
            if dims
                .iter()
                .try_fold(1usize, |a, &d| a.checked_mul(d))
                .is_some_and(|c| c <= max_cells)
            {
                fits = true;
                break;
            }
            cell *= 2.0;
        }
        if !fits {
            dims = [1; 3];
        }
        Grid { lo, size, dims }
    }

    /// Reorders the particles along a Morton curve of their cells; returns the new index
    /// of every old one. The pair list is left in the old indices.
    fn spatial_sort(&mut self, grid: &Grid) -> Vec<u32> {
        let n = self.n();
        let mut keys: Vec<(u64, u32)> = (0..n)
            .map(|i| (morton(grid.cell(&D::to_model(&self.x[i]), D::D)), i as u32))
            .collect();
        keys.sort_unstable();
        let perm: Vec<u32> = keys.iter().map(|k| k.1).collect();
        let mut new_index = vec![0u32; n];
        for (k, &o) in perm.iter().enumerate() {
            new_index[o as usize] = k as u32;
        }
        let nw = self.walls.len();
        permute(&mut self.id, &perm);
        permute(&mut self.species, &perm);
        permute(&mut self.body, &perm);
        permute(&mut self.x, &perm);
        permute(&mut self.v, &perm);
        permute(&mut self.f, &perm);
        permute(&mut self.w, &perm);
        permute(&mut self.tq, &perm);
        permute(&mut self.radius, &perm);
        permute(&mut self.mass, &perm);
        permute(&mut self.inv_mass, &perm);
        permute(&mut self.dtfm, &perm);
        permute(&mut self.dtirot, &perm);
        permute(&mut self.image, &perm);
        permute(&mut self.x0, &perm);
        permute(&mut self.x_ref, &perm);
        permute_rows(&mut self.wall_hist, &perm, nw);
        permute_rows(&mut self.wall_out, &perm, nw);
        for (k, &id) in self.id.iter().enumerate() {
            self.pos_of_id[(id - 1) as usize] = k as u32;
        }
        new_index
    }

    /// Puts the per-particle constants (id, species, body, radius, mass and what derives
    /// from them, glued reference positions) into the order of `ids`; the caller sets
    /// the state that changes with time.
    pub(crate) fn order_constants(&mut self, ids: &[u64]) -> Result<(), String> {
        let n = self.n();
        let mut seen = vec![false; n];
        let mut perm = Vec::with_capacity(n);
        for &id in ids {
            if id == 0 || id as usize > n || seen[(id - 1) as usize] {
                return Err(format!(
                    "particle order names id {id} twice or out of range"
                ));
            }
            seen[(id - 1) as usize] = true;
            perm.push(self.pos_of_id[(id - 1) as usize]);
        }
        if perm.len() != n {
            return Err("particle order is incomplete".into());
        }
        permute(&mut self.id, &perm);
        permute(&mut self.species, &perm);
        permute(&mut self.body, &perm);
        permute(&mut self.radius, &perm);
        permute(&mut self.mass, &perm);
        permute(&mut self.inv_mass, &perm);
        permute(&mut self.dtfm, &perm);
        permute(&mut self.dtirot, &perm);
        permute(&mut self.x0, &perm);
        for (k, &id) in self.id.iter().enumerate() {
            self.pos_of_id[(id - 1) as usize] = k as u32;
        }
        Ok(())
    }

    /// The step of the last list build (kept in restarts).
    pub(crate) fn ref_step(&self) -> u64 {
        self.ref_step
    }

    /// Wraps periodic positions, sorts the particles every [`SORT_EVERY`] builds, rebuilds
    /// the pair list from a cell grid, carries every contact's history over to its new
    /// slot and lists the particles near each wall.
    pub fn rebuild(&mut self) {
        self.rebuilds += 1;
        self.ref_step = self.step;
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
        if !L::CONTACTS || n == 0 {
            self.x_ref.clone_from(&self.x);
            return;
        }
        let rmax = self.radius.iter().cloned().fold(0.0, f64::max);
        let cut = 2.0 * rmax + self.skin;
        let grid = self.grid(cut);
        let new_index = ((self.rebuilds - 1) % SORT_EVERY == 0).then(|| self.spatial_sort(&grid));
        self.x_ref.clone_from(&self.x);
        // The old list, in the new order where the particles were sorted.
        let mut old = std::mem::take(&mut self.old);
        old.clear();
        if L::HISTORY {
            for blk in &self.blocks {
                for (p, h) in blk.pairs.iter().zip(&blk.hist) {
                    let (mut a, mut b, mut h) = (p.i, p.j, *h);
                    if let Some(ni) = &new_index {
                        a = ni[a as usize];
                        b = ni[b as usize];
                        if a > b {
                            // ξ belongs to the first particle of a pair: −ξ to the other.
                            std::mem::swap(&mut a, &mut b);
                            h = -h;
                        }
                    }
                    old.push((a, b, h));
                }
            }
            if new_index.is_some() {
                old.sort_unstable_by_key(|e| (e.0, e.1));
            }
        }
        // Cells.
        let dims = grid.dims;
        let ncell = dims[0] * dims[1] * dims[2];
        let g = &mut self.cells;
        g.dims = dims;
        g.start.clear();
        g.start.resize(ncell + 1, 0);
        g.cell_of.clear();
        for p in &self.x {
            let c = grid.cell(&D::to_model(p), D::D);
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
        // Pairs and wall entries, block by block.
        let nblocks = n.div_ceil(BLOCK);
        self.blocks.truncate(nblocks);
        self.blocks.resize_with(nblocks, PairBlock::new);
        let periodic = self.periodic;
        let any_periodic = self.any_periodic();
        let box_len = self.hi - self.lo;
        let (x, body, radius, inv_mass) = (&self.x, &self.body, &self.radius, &self.inv_mass);
        let (cells, skin, walls, rings) = (&self.cells, self.skin, &self.walls, &self.rings);
        let t = self.time();
        let prev_list = &old;
        self.blocks.par_iter_mut().enumerate().for_each(|(b, blk)| {
            let min_image = |d: &mut Vector| {
                for k in 0..3 {
                    if periodic[k] {
                        d[k] -= (d[k] / box_len[k]).round() * box_len[k];
                    }
                }
            };
            let span = |k: usize, c: usize| -> ([usize; 3], usize) {
                let mut v = [0usize; 3];
                if k >= D::D {
                    return (v, 1);
                }
                let d = dims[k];
                let mut len = 0;
                for o in [-1i64, 0, 1] {
                    let q = c as i64 + o;
                    let q = if periodic[k] {
                        q.rem_euclid(d as i64)
                    } else if q >= 0 && (q as usize) < d {
                        q
                    } else {
                        continue;
                    } as usize;
                    if !v[..len].contains(&q) {
                        v[len] = q;
                        len += 1;
                    }
                }
                (v, len)
            };
            blk.pairs.clear();
            blk.shift.clear();
            blk.walls.clear();
            let (i_lo, i_hi) = (b * BLOCK, ((b + 1) * BLOCK).min(n));
            let mut row: Vec<(u32, Vector)> = Vec::new();
            for i in i_lo..i_hi {
                let xi = D::to_model(&x[i]);
                let c = cells.cell_of[i] as usize;
                let cc = [
                    c % dims[0],
                    (c / dims[0]) % dims[1],
                    c / (dims[0] * dims[1]),
                ];
                row.clear();
                let (sz, nz) = span(2, cc[2]);
                let (sy, ny) = span(1, cc[1]);
                let (sx, nx) = span(0, cc[0]);
                for &cz in &sz[..nz] {
                    for &cy in &sy[..ny] {
                        for &cx in &sx[..nx] {
                            let id = (cz * dims[1] + cy) * dims[0] + cx;
                            let items = &cells.items
                                [cells.start[id] as usize..cells.start[id + 1] as usize];
                            for &j in items {
                                let j = j as usize;
                                if j <= i || (body[i] != FREE && body[j] != FREE) {
                                    continue;
                                }
                                let raw = xi - D::to_model(&x[j]);
                                let mut d = raw;
                                if any_periodic {
                                    min_image(&mut d);
                                }
                                let reach = radius[i] + radius[j] + skin;
                                if d.norm_squared() < reach * reach {
                                    row.push((j as u32, d - raw));
                                }
                            }
                        }
                    }
                }
                row.sort_unstable_by_key(|e| e.0);
                for &(j, s) in &row {
                    let ju = j as usize;
                    blk.pairs.push(PairRec {
                        i: i as u32,
                        j,
                        slot: INTERNAL,
                        radsum: radius[i] + radius[ju],
                        meff: 1.0 / (inv_mass[i] + inv_mass[ju]),
                    });
                    if any_periodic {
                        blk.shift.push(D::from_model(&s));
                    }
                }
                if body[i] == FREE {
                    for (k, wall) in walls.iter().enumerate() {
                        if wall_gap(wall, rings, t, &xi, radius[i]) < skin {
                            blk.walls.push((i as u32, k as u32));
                        }
                    }
                }
            }
            // Carry history over: both lists are sorted by (i, j).
            blk.hist.clear();
            if L::HISTORY {
                let first = prev_list.partition_point(|e| (e.0 as usize) < i_lo);
                let last = prev_list.partition_point(|e| (e.0 as usize) < i_hi);
                let prev = &prev_list[first..last];
                let mut a = 0;
                for p in &blk.pairs {
                    let key = (p.i, p.j);
                    while a < prev.len() && (prev[a].0, prev[a].1) < key {
                        a += 1;
                    }
                    blk.hist
                        .push(if a < prev.len() && (prev[a].0, prev[a].1) == key {
                            prev[a].2
                        } else {
                            Arith::zero()
                        });
                }
            }
            blk.pout.clear();
            blk.pout.resize(blk.pairs.len(), PairOut::zero());
        });
        self.old = old;
        self.link_blocks();
        // A wall entry that is no longer listed cannot touch: its spring is gone.
        let nw = self.walls.len();
        if nw > 0 {
            let mut listed = vec![false; n * nw];
            for blk in &self.blocks {
                for &(i, k) in &blk.walls {
                    listed[i as usize * nw + k as usize] = true;
                }
            }
            for (slot, &l) in listed.iter().enumerate() {
                if !l {
                    self.wall_out[slot] = PairOut::zero();
                    if L::HISTORY {
                        self.wall_hist[slot] = Arith::zero();
                    }
                }
            }
        }
    }

    /// Numbers the slots of the pairs that reach into a later block and lists every
    /// particle's slots in list order.
    fn link_blocks(&mut self) {
        let n = self.n();
        self.xadj_start.clear();
        self.xadj_start.resize(n + 1, 0);
        for (b, blk) in self.blocks.iter_mut().enumerate() {
            let mut slots = 0u32;
            for p in blk.pairs.iter_mut() {
                if p.j as usize / BLOCK != b {
                    p.slot = slots;
                    slots += 1;
                    self.xadj_start[p.j as usize + 1] += 1;
                } else {
                    p.slot = INTERNAL;
                }
            }
            blk.xout.clear();
            blk.xout
                .resize(slots as usize, (Arith::zero(), Arith::zero()));
        }
        for i in 0..n {
            self.xadj_start[i + 1] += self.xadj_start[i];
        }
        self.xadj.clear();
        self.xadj.resize(self.xadj_start[n] as usize, (0, 0));
        let mut fill = self.xadj_start.clone();
        for (b, blk) in self.blocks.iter().enumerate() {
            for p in &blk.pairs {
                if p.slot != INTERNAL {
                    let j = p.j as usize;
                    self.xadj[fill[j] as usize] = (b as u32, p.slot);
                    fill[j] += 1;
                }
            }
        }
    }

    /// Replaces the pair list (restart): pairs sorted by (i, j) with their image shifts
    /// (periodic domains), springs (laws with history) and forces; then the wall entries
    /// as the build at the saved step listed them.
    pub(crate) fn set_pairs(
        &mut self,
        pairs: &[(u32, u32)],
        shift: &[D::Vect],
        hist: &[D::Vect],
        pout: &[PairOut<D>],
        ref_step: u64,
    ) {
        let n = self.n();
        let nblocks = if L::CONTACTS { n.div_ceil(BLOCK) } else { 0 };
        self.blocks.truncate(nblocks);
        self.blocks.resize_with(nblocks, PairBlock::new);
        for blk in &mut self.blocks {
            blk.pairs.clear();
            blk.shift.clear();
            blk.hist.clear();
            blk.pout.clear();
            blk.walls.clear();
        }
        for (k, &(i, j)) in pairs.iter().enumerate() {
            let blk = &mut self.blocks[i as usize / BLOCK];
            let (iu, ju) = (i as usize, j as usize);
            blk.pairs.push(PairRec {
                i,
                j,
                slot: INTERNAL,
                radsum: self.radius[iu] + self.radius[ju],
                meff: 1.0 / (self.inv_mass[iu] + self.inv_mass[ju]),
            });
            if let Some(s) = shift.get(k) {
                blk.shift.push(*s);
            }
            if let Some(h) = hist.get(k) {
                blk.hist.push(*h);
            }
            blk.pout
                .push(pout.get(k).copied().unwrap_or_else(PairOut::zero));
        }
        self.ref_step = ref_step;
        let t = ref_step as Real * self.dt;
        for i in 0..n {
            if self.body[i] != FREE || self.blocks.is_empty() {
                continue;
            }
            let xi = D::to_model(&self.x_ref[i]);
            for (k, wall) in self.walls.iter().enumerate() {
                if wall_gap(wall, &self.rings, t, &xi, self.radius[i]) < self.skin {
                    self.blocks[i / BLOCK].walls.push((i as u32, k as u32));
                }
            }
        }
        self.link_blocks();
    }

    /// Forces and torques on every particle at the start (no integration: the gather's
    /// half kick runs on zero time by saving and restoring the velocities).
    fn compute_forces(&mut self) {
        if self.any_periodic() {
            self.pair_pass::<true>(true);
        } else {
            self.pair_pass::<false>(true);
        }
        let (v, w) = (self.v.clone(), self.w.clone());
        self.gather_pass(false, true);
        self.v = v;
        self.w = w;
    }

    /// Per block: its pairs' forces, summed into its own particles in list order, the
    /// shares of particles in later blocks left in slots. With `record`, every pair's
    /// result is kept for snapshots.
    fn pair_pass<const P: bool>(&mut self, record: bool) {
        let law = self.law;
        let dt = self.dt;
        let (x, v, w, r) = (&self.x, &self.v, &self.w, &self.radius);
        self.blocks
            .par_iter_mut()
            .zip(self.f.par_chunks_mut(BLOCK))
            .zip(self.tq.par_chunks_mut(BLOCK))
            .enumerate()
            .for_each(|(b, ((blk, f), tq))| {
                pair_block::<D, L, P>(&law, dt, x, v, w, r, blk, f, tq, b * BLOCK, record);
            });
    }

    /// Per particle: adds its slots from earlier blocks in list order, then walls and
    /// gravity, then the final half kick; with `fused`, also the next step's half kick
    /// and drift (and glued particles moved to the next step's time), returning the
    /// largest squared displacement since the last list build (0 when not fused).
    fn gather_pass(&mut self, fused: bool, record: bool) -> Real {
        let ctx = gather_ctx!(self, fused, record);
        let blocks = &self.blocks;
        let nw = ctx.nw;
        let mut wall_hist_dummy: Vec<D::Vect> = Vec::new();
        let wall_hist: &mut Vec<D::Vect> = if L::HISTORY {
            &mut self.wall_hist
        } else {
            &mut wall_hist_dummy
        };
        let wall_chunk = BLOCK * nw.max(1);
        let mut empty_out: Vec<PairOut<D>> = Vec::new();
        let wall_out: &mut Vec<PairOut<D>> = if nw > 0 {
            &mut self.wall_out
        } else {
            &mut empty_out
        };
        let mut wo_chunks: Vec<&mut [PairOut<D>]> = wall_out.chunks_mut(wall_chunk).collect();
        let mut wh_chunks: Vec<&mut [D::Vect]> = wall_hist.chunks_mut(wall_chunk).collect();
        let nchunks = self.f.len().div_ceil(BLOCK);
        wo_chunks.resize_with(nchunks, || &mut []);
        wh_chunks.resize_with(nchunks, || &mut []);
        let ctx = &ctx;
        (
            self.f.par_chunks_mut(BLOCK),
            self.tq.par_chunks_mut(BLOCK),
            self.x.par_chunks_mut(BLOCK),
            self.v.par_chunks_mut(BLOCK),
            self.w.par_chunks_mut(BLOCK),
            wo_chunks.into_par_iter(),
            wh_chunks.into_par_iter(),
        )
            .into_par_iter()
            .enumerate()
            .map(|(c, (f, tq, x, v, w, wo, wh))| {
                let wall_list: &[(u32, u32)] = match blocks.get(c) {
                    Some(b) => &b.walls,
                    None => &[],
                };
                ctx.block(
                    c,
                    |b| &blocks[b].xout[..],
                    wall_list,
                    BlockState {
                        f,
                        tq,
                        x,
                        v,
                        w,
                        wo,
                        wh,
                    },
                )
            })
            .reduce(|| 0.0, Real::max)
    }

    /// Reference positions of the last neighbour-list build.
    pub(crate) fn x_ref(&self) -> &[D::Vect] {
        &self.x_ref
    }
    pub(crate) fn set_x_ref(&mut self, x: Vec<D::Vect>) {
        self.x_ref = x;
    }
}

/// x, v, ω of one particle.
type Kin<D> = (<D as Dim>::Vect, <D as Dim>::Vect, <D as Dim>::AngVect);
/// x, v, ω of every particle.
type Kins<D> = (
    Vec<<D as Dim>::Vect>,
    Vec<<D as Dim>::Vect>,
    Vec<<D as Dim>::AngVect>,
);

/// One block as its owner in a team holds it: its particles' f, τ and wall state.
struct OwnBlock<'a, D: Dim> {
    c: usize,
    f: &'a mut [D::Vect],
    tq: &'a mut [D::AngVect],
    wo: &'a mut [PairOut<D>],
    wh: &'a mut [D::Vect],
}

/// What one thread of a team owns for a run of steps: x, v, ω (full length; it integrates
/// its own blocks' particles, the rest is what its pairs read) and its blocks.
struct Member<'a, D: Dim> {
    x: &'a mut [D::Vect],
    v: &'a mut [D::Vect],
    w: &'a mut [D::AngVect],
    blocks: Vec<OwnBlock<'a, D>>,
}

/// What a team member reports: steps done, the largest squared displacement after the
/// last one, and (thread 0's are the stepper's profile) its seconds per phase.
#[derive(Debug, Clone)]
struct Ran {
    steps: u64,
    max_disp: Real,
    pairs_seconds: f64,
    gather_seconds: f64,
    /// Per own block, the fastest sampled step of its pairs and of its integration.
    block_seconds: Vec<[f64; 2]>,
}

/// A team that waits longer than its spin more than once per this many steps hands the
/// next [`TEAM_BACKOFF`] list builds to the rayon passes.
const TEAM_SLOW_STEPS: u64 = 8;
const TEAM_BACKOFF: u32 = 8;

/// Steps the team ran (the same on every member).
fn results_steps(results: &[Option<Ran>]) -> u64 {
    results
        .iter()
        .flatten()
        .map(|r| r.steps)
        .next()
        .unwrap_or(0)
}

/// Steps between two samples of the blocks' costs.
const COST_SAMPLE: u64 = 4;

/// What the members of a team share (see `Stepper::team_steps`).
struct Team<'a, 'b, D: Dim, L: ContactLaw<D>> {
    block_owner: &'a [usize],
    /// A block's index among its owner's blocks.
    block_slot: &'a [usize],
    /// Per thread, its blocks' pair lists.
    blocks: &'a [RwLock<Vec<&'b mut PairBlock<D>>>],
    published: &'a [RwLock<Vec<Kin<D>>>],
    exports: &'a [Vec<u32>],
    imports: &'a [Vec<(u32, u32, u32)>],
    barrier: &'a SpinBarrier,
    base: GatherCtx<'a, D, L>,
    law: L,
    radius: &'a [Real],
    skin: Real,
    t_ref: Real,
    first: u64,
    left: u64,
}

impl<D: Dim, L: ContactLaw<D>> Team<'_, '_, D, L> {
    /// Thread `t`'s share of every step (the same steps on every thread: each takes the
    /// rebuild decision from the same reduced displacement).
    fn member<const P: bool>(&self, t: usize, m: Member<'_, D>) -> Ran {
        let _poison = PoisonOnPanic(self.barrier);
        let Member {
            x,
            v,
            w,
            blocks: mut mine,
        } = m;
        let n = x.len();
        let dt = self.base.dt;
        let (mut pairs_seconds, mut gather_seconds) = (0.0, 0.0);
        let mut step = self.first;
        let mut k = 0;
        // The fastest sample of each: a thread that lost its core for a while measures
        // the machine, not the block.
        let mut block_seconds = vec![[f64::INFINITY; 2]; mine.len()];
        loop {
            let clock = std::time::Instant::now();
            let record = k + 1 == self.left;
            let sample = k % COST_SAMPLE == 0;
            // The particles of other threads this thread's pairs read, as their owners
            // left them.
            {
                let guards: Vec<_> = self
                    .published
                    .iter()
                    .map(|p| p.read().unwrap_or_else(|e| e.into_inner()))
                    .collect();
                for &(u, e, j) in &self.imports[t] {
                    let (xj, vj, wj) = guards[u as usize][e as usize];
                    let j = j as usize;
                    x[j] = xj;
                    v[j] = vj;
                    w[j] = wj;
                }
            }
            {
                let mut pairs = self.blocks[t].write().unwrap_or_else(|e| e.into_inner());
                for ((ob, blk), cost) in mine
                    .iter_mut()
                    .zip(pairs.iter_mut())
                    .zip(&mut block_seconds)
                {
                    let start = sample.then(std::time::Instant::now);
                    pair_block::<D, L, P>(
                        &self.law,
                        dt,
                        x,
                        v,
                        w,
                        self.radius,
                        blk,
                        ob.f,
                        ob.tq,
                        ob.c * BLOCK,
                        record,
                    );
                    if let Some(start) = start {
                        cost[0] = cost[0].min(start.elapsed().as_secs_f64());
                    }
                }
            }
            self.barrier.wait();
            let mid = clock.elapsed().as_secs_f64();
            let ctx = GatherCtx {
                t: step as Real * dt,
                t_next: (step + 1) as Real * dt,
                fused: !record,
                record,
                ..self.base
            };
            let mut worst: Real = 0.0;
            {
                let guards: Vec<_> = self
                    .blocks
                    .iter()
                    .map(|b| b.read().unwrap_or_else(|e| e.into_inner()))
                    .collect();
                let xout = |b: usize| &guards[self.block_owner[b]][self.block_slot[b]].xout[..];
                for ((ob, blk), cost) in mine
                    .iter_mut()
                    .zip(guards[t].iter())
                    .zip(&mut block_seconds)
                {
                    let (lo, hi) = (ob.c * BLOCK, ((ob.c + 1) * BLOCK).min(n));
                    let start = sample.then(std::time::Instant::now);
                    let st = BlockState {
                        f: ob.f,
                        tq: ob.tq,
                        x: &mut x[lo..hi],
                        v: &mut v[lo..hi],
                        w: &mut w[lo..hi],
                        wo: ob.wo,
                        wh: ob.wh,
                    };
                    let d = ctx.block(ob.c, xout, &blk.walls, st);
                    worst = worst.max(d);
                    if let Some(start) = start {
                        cost[1] = cost[1].min(start.elapsed().as_secs_f64());
                    }
                }
            }
            {
                let mut out = self.published[t].write().unwrap_or_else(|e| e.into_inner());
                for (o, &j) in out.iter_mut().zip(&self.exports[t]) {
                    let j = j as usize;
                    *o = (x[j], v[j], w[j]);
                }
            }
            let max_disp = self.barrier.wait_max(t, worst);
            pairs_seconds += mid;
            gather_seconds += clock.elapsed().as_secs_f64() - mid;
            k += 1;
            let next = (step + 1) as Real * dt;
            if k == self.left
                || max_disp > 0.25 * self.skin * self.skin
                || wall_travel(self.base.walls, self.base.rings, next, self.t_ref) > 0.5 * self.skin
            {
                return Ran {
                    steps: k,
                    max_disp,
                    pairs_seconds,
                    gather_seconds,
                    block_seconds,
                };
            }
            step += 1;
        }
    }
}

/// One block's particles' state in the integration pass (the block's own chunks).
struct BlockState<'s, D: Dim> {
    f: &'s mut [D::Vect],
    tq: &'s mut [D::AngVect],
    x: &'s mut [D::Vect],
    v: &'s mut [D::Vect],
    w: &'s mut [D::AngVect],
    /// Per particle and wall; empty without walls.
    wo: &'s mut [PairOut<D>],
    /// Per particle and wall; empty without walls or history.
    wh: &'s mut [D::Vect],
}

/// What the integration pass of one step reads that no block owns.
#[derive(Clone, Copy)]
struct GatherCtx<'a, D: Dim, L: ContactLaw<D>> {
    law: L,
    dt: Real,
    t: Real,
    t_next: Real,
    nw: usize,
    xadj_start: &'a [u32],
    xadj: &'a [(u32, u32)],
    r: &'a [Real],
    mass: &'a [Real],
    body: &'a [u32],
    dtfm: &'a [Real],
    dtirot: &'a [Real],
    x_ref: &'a [D::Vect],
    x0: &'a [Vector],
    bodies: &'a [BodyMotion],
    walls: &'a [WallGeom],
    rings: &'a [RingMotion],
    gravity: Option<D::Vect>,
    contacts: bool,
    fused: bool,
    record: bool,
}

impl<D: Dim, L: ContactLaw<D>> GatherCtx<'_, D, L> {
    /// Block `c`: adds its particles' slots from earlier blocks (`xout(b)`: block b's
    /// slots) in list order, then walls and gravity, then the final half kick; when fused,
    /// also the next step's half kick and drift (and glued particles moved to the next
    /// step's time), returning the largest squared displacement since the last list build
    /// (0 when not fused).
    #[inline(always)]
    fn block<'x>(
        &self,
        c: usize,
        xout: impl Fn(usize) -> &'x [(D::Vect, D::AngVect)],
        wall_list: &[(u32, u32)],
        st: BlockState<'_, D>,
    ) -> Real
    where
        D: 'x,
    {
        let BlockState {
            f,
            tq,
            x,
            v,
            w,
            wo,
            wh,
        } = st;
        let (law, dt, t, t_next, nw) = (self.law, self.dt, self.t, self.t_next, self.nw);
        let (xadj_start, xadj) = (self.xadj_start, self.xadj);
        let (r, mass, body, dtfm, dtirot) = (self.r, self.mass, self.body, self.dtfm, self.dtirot);
        let (x_ref, x0, bodies, walls, rings) =
            (self.x_ref, self.x0, self.bodies, self.walls, self.rings);
        let (fused, record, rot) = (self.fused, self.record, L::ROTATION);
        let i0 = c * BLOCK;
        if self.contacts {
            for m in 0..f.len() {
                let i = i0 + m;
                let mine = &xadj[xadj_start[i] as usize..xadj_start[i + 1] as usize];
                for &(b, s) in mine {
                    let (fo, to) = xout(b as usize)[s as usize];
                    f[m] -= fo;
                    tq[m] += to;
                }
            }
            for &(i, k) in wall_list {
                let m = i as usize - i0;
                let k = k as usize;
                let slot = m * nw + k;
                let mut dummy = <D::Vect as Arith>::zero();
                let xi = if L::HISTORY {
                    &mut wh[slot]
                } else {
                    &mut dummy
                };
                let out = wall_contact::<D, L>(
                    &law,
                    &walls[k],
                    rings,
                    t,
                    dt,
                    x[m],
                    v[m],
                    w[m],
                    r[i0 + m],
                    mass[i0 + m],
                    xi,
                );
                f[m] += out.force;
                tq[m] += out.torque_i;
                if record {
                    wo[slot] = out;
                }
            }
        } else {
            f.fill(Arith::zero());
            tq.fill(Arith::zero());
        }
        if let Some(g) = self.gravity {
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
    }
}

/// One block's pairs (the block starts at particle `i0`; `f`, `tq` are its particles'):
/// forces summed into its own particles in list order, the shares of particles in later
/// blocks left in slots. With `record`, every pair's result is kept for snapshots.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn pair_block<D: Dim, L: ContactLaw<D>, const P: bool>(
    law: &L,
    dt: Real,
    x: &[D::Vect],
    v: &[D::Vect],
    w: &[D::AngVect],
    r: &[Real],
    blk: &mut PairBlock<D>,
    f: &mut [D::Vect],
    tq: &mut [D::AngVect],
    i0: usize,
    record: bool,
) {
    f.fill(Arith::zero());
    tq.fill(Arith::zero());
    let PairBlock {
        pairs,
        shift,
        hist,
        pout,
        xout,
        ..
    } = blk;
    let mut no_hist = <D::Vect as Arith>::zero();
    for (k, p) in pairs.iter().enumerate() {
        let i = p.i as usize;
        let j = p.j as usize;
        let mut del = x[i] - x[j];
        if P {
            del += shift[k];
        }
        let rsq = del.norm_sq();
        if rsq >= p.radsum * p.radsum {
            if L::HISTORY {
                hist[k] = Arith::zero();
            }
            if p.slot != INTERNAL {
                xout[p.slot as usize] = (Arith::zero(), Arith::zero());
            }
            if record {
                pout[k] = PairOut::zero();
            }
            continue;
        }
        let rr = rsq.sqrt();
        let en = del * (1.0 / rr);
        let reff = if L::NEEDS_REFF {
            r[i] * r[j] / p.radsum
        } else {
            0.0
        };
        let c = ContactInput::<D> {
            en,
            delta: p.radsum - rr,
            vr: v[i] - v[j],
            wi: if L::ROTATION { w[i] } else { Arith::zero() },
            wj: if L::ROTATION { w[j] } else { Arith::zero() },
            ri: r[i],
            rj: r[j],
            meff: p.meff,
            reff,
        };
        let xi = if L::HISTORY {
            &mut hist[k]
        } else {
            &mut no_hist
        };
        let o: PairOut<D> = law.eval(&c, xi, dt).into();
        f[i - i0] += o.force;
        tq[i - i0] += o.torque_i;
        if p.slot == INTERNAL {
            f[j - i0] -= o.force;
            tq[j - i0] += o.torque_j;
        } else {
            xout[p.slot as usize] = (o.force, o.torque_j);
        }
        if record {
            pout[k] = o;
        }
    }
}

/// How far the walls' surfaces have moved between times `t_ref` and `t`.
fn wall_travel(walls: &[WallGeom], rings: &[RingMotion], t: Real, t_ref: Real) -> Real {
    let mut worst: Real = 0.0;
    for w in walls {
        let d = match *w {
            WallGeom::Cylinder { ring: Some(k), .. } => {
                (rings[k].at(t).0 - rings[k].at(t_ref).0).abs()
            }
            WallGeom::Cylinder { ring: None, .. } => 0.0,
            WallGeom::Plane {
                normal, velocity, ..
            } => velocity.dot(&normal).abs() * (t - t_ref),
        };
        worst = worst.max(d);
    }
    worst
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

/// The signed distance between a particle's surface and a wall at time t (negative
/// while they overlap).
pub fn wall_gap(wall: &WallGeom, rings: &[RingMotion], t: Real, x: &Vector, r: Real) -> Real {
    match *wall {
        WallGeom::Cylinder {
            center,
            radius,
            outside,
            ring,
            ..
        } => {
            let rad = match ring {
                Some(k) => rings[k].at(t).0,
                None => radius,
            };
            let d = Vector::new(x.x - center.x, x.y - center.y, 0.0).norm();
            if outside {
                d - rad - r
            } else {
                rad - r - d
            }
        }
        WallGeom::Plane {
            point,
            normal,
            velocity,
        } => (x - (point + velocity * t)).dot(&normal) - r,
    }
}
