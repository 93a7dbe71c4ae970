//! The averaging engine: Eq. (1) of the paper over every volume, snapshot after snapshot.

use super::accumulator::Accumulator;
use super::config::{AverageConfig, Coordinates};
use super::contact_geometry::{ContactData, ContactPair, ContactSide, Side, NO_ROW};
use super::error::EngineError;
use super::field_table::FieldTable;
use super::fields::Deriver;
use super::imager::Imager;
use super::layout::*;
use super::prefetch::prefetch;
use super::warnings::Warnings;
use crate::volumes::Volumes;
use granavg_model::{Dimension, IdIndex, Matrix, Partner, Real, Snapshot, Vector};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Particles per parallel work item. Fixed, so the work split does not depend on the
/// number of threads (it would not matter for the result anyway: per-particle results
/// are independent and merged serially in particle order). Small, so that the threads
/// finish a wave close together: the pass waits for its slowest thread at the end of
/// every wave. On the bench snapshot 64 chunks of 32 took `add_snapshot` from 18.9 to
/// 16.7–17.1 ms (medians of 50) against 8 of 128. The two waves' Q rows are then 2.2 MB,
/// which a one-snapshot run faults in.
const CHUNK: usize = 32;

/// Chunks computed while the previous wave of chunks is summed.
const WAVE_CHUNKS: usize = 64;

/// Particles per wave.
const WAVE: usize = CHUNK * WAVE_CHUNKS;

/// How many particles ahead the per-particle pass loads the resolved contacts it will
/// need (on the bench snapshot, one thread: 2 rows ahead took about 25 % off the pass's
/// time, 4 about 40 %, 8 no more than 4).
const LOOK_AHEAD: usize = 4;

/// Contacts per parallel work item of the contact pass (fixed, like [`CHUNK`]).
const CONTACT_CHUNK: usize = 4096;
/// Contacts ahead whose particle rows the resolution asks for (see `resolve`).
const RESOLVE_AHEAD: usize = 16;

/// A particle whose weights sum to less than 1 − this lies partly outside the volumes
/// (weights of a particle inside sum to 1 within rounding).
const OUTSIDE_TOLERANCE: Real = 1e-9;

/// One contact list entry of a particle: which resolved contact (an index into them,
/// particle contacts first, then wall contacts) and which side, packed into 4 bytes:
/// the lists of a snapshot are written once and read once, and at 8 bytes they were
/// 170 more pages to fault in on the bench snapshot.
#[derive(Debug, Clone, Copy)]
struct Entry(u32);

impl Entry {
    /// Resolved contacts an entry can point to.
    const MAX_PAIRS: usize = 1 << 30;

    fn new(side: Side, pair: usize) -> Self {
        Entry((pair as u32) << 2 | side as u32)
    }

    fn pair(self) -> usize {
        (self.0 >> 2) as usize
    }

    fn side(self) -> Side {
        // The codes are the discriminants: the compiler maps one onto the other as is.
        match self.0 & 3 {
            0 => Side::First,
            1 => Side::Second,
            2 => Side::Wall,
            _ => unreachable!("no side has code 3"),
        }
    }
}

/// One particle's share of one volume: what the serial sum adds there.
#[derive(Debug, Clone, Copy)]
struct Share {
    /// The particle's row within its chunk.
    row: u32,
    vol: u32,
    w: Real,
    /// w V^p (x_p − centre), in the volume's coordinates.
    centroid: [Real; 3],
}

/// Per-chunk results, reused from wave to wave: Q^p V^p of every particle of the chunk,
/// its shares in particle order, and scratch. Neighbouring buffers are filled by
/// different threads, each pushing onto its vectors: aligned to 128 bytes, no two share
/// a cache line (or the pair of lines the prefetcher fetches together).
#[derive(Debug, Default)]
#[repr(align(128))]
struct ChunkBuf {
    q: Vec<[Real; PARTICLE_WIDTH]>,
    weights: Vec<Share>,
    scratch: Vec<(u32, Real)>,
    /// The positions the volumes share the particle at ([`Volumes::images`]).
    images: Vec<Vector>,
    /// Volume of the chunk's particles (once each, whatever their images).
    volume: Real,
    /// Largest overlap over radius δ/a seen from a particle of the chunk, and its id.
    worst_overlap: (Real, u64),
    /// Largest distance of a contact beyond a particle's surface, in its radii (see
    /// [`particle_q`]), and the particle's id.
    worst_apart: (Real, u64),
    /// Particle volume of the chunk outside every averaging volume, and how many of its
    /// particles lie at least partly outside.
    outside: (Real, u64),
}

/// Particle volume outside the averaging volumes, over the snapshots used.
#[derive(Debug, Clone, Copy, Default)]
struct Outside {
    /// Snapshots with some particle volume outside.
    snapshots: u64,
    /// The first such snapshot's TIMESTEP.
    first: u64,
    /// The largest fraction of a snapshot's particle volume outside: fraction, TIMESTEP,
    /// particles at least partly outside, particles in that snapshot.
    worst: (Real, u64, u64, usize),
    /// Particle volume outside and in total, summed over the snapshots used.
    volume: Real,
    total: Real,
}

/// Averages snapshots into the fields of every volume.
///
/// Feed it snapshots with [`Averager::add_snapshot`] (it keeps no snapshot, only sums),
/// then call [`Averager::finish`]. Results are bit-identical for every number of rayon
/// threads: per-particle work runs in parallel, sums are formed serially in particle
/// order.
pub struct Averager {
    volumes: Box<dyn Volumes>,
    config: AverageConfig,
    acc: Accumulator,
    centres: Vec<Vector>,
    box_lengths: Option<Vector>,
    periodic: [bool; 3],
    index: IdIndex,
    tables: ContactTables,
    /// The wave being summed and the wave being computed.
    waves: [Vec<ChunkBuf>; 2],
    /// Largest δ/a of the last snapshot, and its particle's id (the first in row order).
    worst_overlap: (Real, u64),
    /// The same for the distance of a contact beyond the particle's surface.
    worst_apart: (Real, u64),
    sums: Vec<Real>,
    /// The cells of the snapshot being averaged, where they follow a changing box
    /// ([`Averager::follow_box`]).
    moved: Option<MovedCells>,
    /// Particle volume the volumes do not hold, for the warning at the end.
    outside: Outside,
    /// Of the snapshot being summed: particle volume outside, particles partly outside,
    /// and the total particle volume.
    snap_outside: (Real, u64, Real),
    warnings: Warnings,
    in_window: u64,
    used: u64,
    seen: u64,
    first_time: Option<Real>,
    last_time: Option<Real>,
    /// The least and greatest TIMESTEP of the snapshots used.
    timesteps: Option<[u64; 2]>,
}

impl Averager {
    /// An averager over `volumes` with `config`.
    pub fn new(volumes: Box<dyn Volumes>, config: AverageConfig) -> Self {
        let n = volumes.len();

        let centres = centres_of(volumes.as_ref());
        let acc = Accumulator::new(n * WIDTH, config.blocks);
        Averager {
            volumes,
            config,
            acc,
            centres,
            box_lengths: None,
            periodic: [false; 3],
            index: IdIndex::default(),
            tables: ContactTables::default(),
            waves: [Vec::new(), Vec::new()],
            worst_overlap: (0.0, 0),
            worst_apart: (0.0, 0),
            sums: Vec::new(),
            moved: None,
            outside: Outside::default(),
            snap_outside: (0.0, 0, 0.0),
            warnings: Warnings::default(),
            in_window: 0,
            used: 0,
            seen: 0,
            first_time: None,
            last_time: None,
            timesteps: None,
        }
    }

    /// Averages the snapshots from now on over `volumes`, the same cells as the averager's
    /// own (same count, same order) laid out in another box, until called again.
    ///
    /// For a periodic cell that deforms (a LAMMPS `fix deform`, a YADE `PeriTriaxController`)
    /// the cells of the first box are no longer the material's: positions would wrap with
    /// the first period. Each snapshot is instead averaged over its own cells, and its sums
    /// are scaled by the measure of the first cell over that of its own, so that the
    /// densities (ν, ϱ, σ, ...) the averager derives with the first cells' measures are those
    /// of the snapshot's own cells. Everything derived from the volumes' geometry at the end
    /// (bounds, centres, the velocity gradient's spacings) stays the first cells'.
    pub fn follow_box(&mut self, volumes: Box<dyn Volumes>) -> Result<(), EngineError> {
        let n = self.volumes.len();
        if volumes.len() != n {
            return Err(EngineError::VolumeCount {
                was: n,
                now: volumes.len(),
            });
        }
        let scale = (0..n)
            .map(|v| self.volumes.measure(v) / volumes.measure(v))
            .collect();
        let centres = centres_of(volumes.as_ref());
        self.moved = Some(MovedCells {
            volumes,
            centres,
            scale,
        });
        Ok(())
    }

    /// The settings.
    pub fn config(&self) -> &AverageConfig {
        &self.config
    }

    /// The volumes.
    pub fn volumes(&self) -> &dyn Volumes {
        self.volumes.as_ref()
    }

    /// Snapshots averaged so far.
    pub fn snapshots_used(&self) -> u64 {
        self.used
    }

    /// Snapshots offered so far (in the window or not).
    pub fn snapshots_seen(&self) -> u64 {
        self.seen
    }

    /// Warnings so far.
    pub fn warnings(&self) -> &[String] {
        self.warnings.list()
    }

    /// The time of a snapshot: its own, or TIMESTEP × dt.
    pub fn time_of(&self, snap: &Snapshot) -> Option<Real> {
        self.config.window.time_of(snap.timestep, snap.time)
    }

    /// Whether the snapshot at `time` (TIMESTEP `timestep`) lies in the time window;
    /// an error where the window needs a time the snapshot lacks.
    pub fn in_time_window(&self, timestep: u64, time: Option<Real>) -> Result<bool, EngineError> {
        self.config
            .window
            .holds(time)
            .ok_or(EngineError::NoTime { timestep })
    }

    /// Averages `snap` if it lies in the time window and is one of every K-th there.
    /// Returns whether it was used.
    pub fn add_snapshot(&mut self, snap: &Snapshot) -> Result<bool, EngineError> {
        self.seen += 1;
        let time = self.time_of(snap);
        if !self.in_time_window(snap.timestep, time)? {
            return Ok(false);
        }
        self.in_window += 1;
        if (self.in_window - 1) % self.config.window.every.max(1) as u64 != 0 {
            return Ok(false);
        }
        snap.validate(&mut self.index)
            .map_err(|source| EngineError::Model {
                timestep: snap.timestep,
                source,
            })?;
        // The checks scan every particle on one thread: beside the contact resolution
        // (which reads no radius check's result, and is scratch where a check fails).
        let Averager {
            ref config,
            ref index,
            ref mut tables,
            ref mut warnings,
            ..
        } = *self;
        let (checked, ()) = rayon::join(
            || {
                Self::check_radii(config, snap)?;
                Self::check_masses(snap)?;
                Self::note_missing(config, warnings, snap);
                Ok(())
            },
            || tables.resolve(config, index, snap),
        );
        checked?;
        if self.box_lengths.is_none() {
            self.box_lengths = Some(snap.sim_box.lengths());
        }
        self.periodic = snap.sim_box.periodic();
        self.compute_and_accumulate(snap);
        // The readers refuse non-finite numbers: an infinite sum is an overflow (masses of
        // 1e300 times velocities of 1e10), and the mean of the snapshots then NaN. (NaN
        // sums are those of quantities a file does not carry, warned about already.)
        if self.sums.iter().any(|x| x.is_infinite()) {
            let t = snap.timestep;
            self.warnings.once("overflow", || format!("snapshot at TIMESTEP {t}: sums over the particles or contacts overflowed (beyond 1.8e308, the range of a double): the fields that depend on them are NaN"));
        }
        self.note_overlaps(snap);
        self.note_outside(snap);
        if let Some(moved) = &self.moved {
            // Densities are over the cell's measure, which the scale brings to the averager's
            // own cell; `contacts` is a count, which no measure divides (an acceptance probe
            // found it rescaled with the deforming box).
            for (block, &f) in self.sums.chunks_exact_mut(WIDTH).zip(&moved.scale) {
                for (k, x) in block.iter_mut().enumerate() {
                    if k != CONTACTS {
                        *x *= f;
                    }
                }
            }
        }
        self.acc.add_vec(&mut self.sums);
        self.used += 1;
        let ts = snap.timestep;
        self.timesteps = Some(
            self.timesteps
                .map_or([ts, ts], |[a, b]| [a.min(ts), b.max(ts)]),
        );
        if let Some(t) = time {
            // The least and greatest: times need not grow with TIMESTEP (a file's own TIME
            // beside TIMESTEP x dt), and a window [0.001, 0.0009] said nothing true.
            self.first_time = Some(self.first_time.map_or(t, |t0| t0.min(t)));
            self.last_time = Some(self.last_time.map_or(t, |t1| t1.max(t)));
        }
        Ok(true)
    }

    /// A negative mass is no particle (ρ and ekin would come out negative without a word);
    /// a zero mass is allowed (a tracer, a hand-made file) and said in a warning.
    fn check_masses(snap: &Snapshot) -> Result<(), EngineError> {
        if let Some(m) = snap.particles.mass.get() {
            if let Some(row) = m.iter().position(|m| !(m.is_finite() && *m >= 0.0)) {
                return Err(EngineError::BadMass {
                    timestep: snap.timestep,
                    id: snap.particles.id[row],
                    mass: m[row],
                });
            }
        }
        Ok(())
    }

    fn check_radii(config: &AverageConfig, snap: &Snapshot) -> Result<(), EngineError> {
        match snap.particles.radius.get() {
            Some(r) => {
                for (row, &a) in r.iter().enumerate() {
                    if !(a.is_finite() && a > 0.0) {
                        return Err(EngineError::BadRadius {
                            timestep: snap.timestep,
                            id: snap.particles.id[row],
                            radius: a,
                        });
                    }
                }
                Ok(())
            }
            None => match config.radius {
                Some(a) if a.is_finite() && a > 0.0 => Ok(()),
                Some(a) => Err(EngineError::BadRadius {
                    timestep: snap.timestep,
                    id: snap.particles.id.first().copied().unwrap_or(0),
                    radius: a,
                }),
                None if snap.particles.is_empty() => Ok(()),
                None => Err(EngineError::NoRadius {
                    timestep: snap.timestep,
                }),
            },
        }
    }

    fn note_missing(config: &AverageConfig, w: &mut Warnings, snap: &Snapshot) {
        let t = snap.timestep;
        let p = &snap.particles;
        if !p.velocity.is_present() && !p.is_empty() {
            w.once("velocity", || format!("snapshot at TIMESTEP {t} has no velocities: flux, v, mom, ekin, sigdyn, gradv, D, W, omega_c, omega_star are NaN"));
        }
        if let Some(m) = p.mass.get() {
            let bad = m.iter().filter(|m| **m == 0.0).count();
            if bad > 0 {
                w.once("bad-mass", || format!("snapshot at TIMESTEP {t}: {bad} particle(s) with zero mass: they add their volume to nu but nothing to rho, mom, ekin, sigdyn"));
            }
        }
        if let (true, Some(a)) = (p.radius.is_present(), config.radius) {
            // Probe 15: dropped without a word, where --density was warned about.
            w.once("radius-unused", || format!("--radius {a} is not used: the snapshot at TIMESTEP {t} carries its particles' radii"));
        }
        if let (true, Some(rho)) = (p.mass.is_present(), config.density) {
            w.once("density-unused", || format!("--density {rho} is not used: the snapshot at TIMESTEP {t} carries its particles' masses (a mass column, LIGGGHTS' density column, or for MercuryDPM the species' densities of the .restart file beside the .data file)"));
        }
        if !p.mass.is_present() && config.density.is_none() && !p.is_empty() {
            w.once("mass", || format!("snapshot at TIMESTEP {t} has no masses and no --density was given (MercuryDPM: put the run's .restart file beside its .data file): rho, mom, ekin, sigdyn are NaN"));
        }
        if !p.omega.is_present() && !p.is_empty() {
            w.once("omega", || format!("snapshot at TIMESTEP {t} has no angular velocities: spin, omega, omega_star are NaN"));
        }
        if !snap.has_contacts {
            if !config.contact_files {
                w.once("contacts", || "no contact file was given (--contacts): fabric, sigma, eps, couple, kappa, stiffnesses and contacts are NaN".to_string());
            } else if snap.walls.is_empty() {
                // Said of the whole run: a time mean takes every snapshot's sums, so one
                // snapshot without contacts makes the run's contact fields NaN (averaging
                // them over the other snapshots would mix two snapshot sets in one row).
                w.once("contacts", || format!("snapshot at TIMESTEP {t} has no contact data: its fabric, sigma, eps, couple, kappa, stiffnesses and contacts are NaN, and so are those of the time average over the snapshots used (fields.csv), which takes every snapshot's sums; give a time window without such snapshots for them, or --series for each snapshot's own"));
            } else {
                // Wall contacts alone would make a stress of the walls' share only.
                w.once("contacts", || format!("snapshot at TIMESTEP {t} has wall contacts but no particle-particle contact data (give the pair contacts with --contacts): fabric, sigma, eps, couple, kappa, stiffnesses and contacts are NaN"));
            }
            return;
        }
        for (name, list) in [("contacts", &snap.contacts), ("walls", &snap.walls)] {
            if list.is_empty() {
                continue;
            }
            if list.total_force(0).is_none() {
                w.once(&format!("force-{name}"), || format!("{name} at TIMESTEP {t} carry no force (need force, or fn and ft): sigma, couple, stiffnesses are NaN"));
            }
            if config.kt.is_none() && !list.history.is_present() {
                w.once("xi", || format!("{name} at TIMESTEP {t} carry no tangential displacement (history) and no --kt was given: kappa and torque_resistance are NaN; eps uses Delta = delta n only"));
            }
            let has_walls = list.partner.iter().any(|p| matches!(p, Partner::Wall(_)));
            if has_walls && !list.contact_point.is_present() && !list.overlap.is_present() {
                w.once("wall-delta", || format!("wall contacts at TIMESTEP {t} carry neither contact point nor overlap, so their branch vectors are unknown: sigma, eps, couple, kappa, bulk_stiffness, shear_stiffness and torque_resistance of the volumes their particles reach are NaN (a LIGGGHTS wall/gran/local gives the contact point with its pos keyword)"));
            } else if has_walls
                && !list.contact_point.is_present()
                && list.force_normal.get().is_none()
            {
                // An acceptance probe: with friction the total force leans off the normal,
                // and σ_zx came out 10 %, σ_xy 24 % off the wall contact points.
                w.once("wall-normal", || format!("wall contacts at TIMESTEP {t} carry no contact point and no normal force, so their normal is taken along the total force, which friction tilts: the wall parts of sigma, eps, couple and kappa are approximate (a LIGGGHTS wall/gran/local gives the contact point with its pos keyword, the normal force with force_normal)"));
            }
        }
    }

    /// Warns (once) where a contact overlaps by more than a particle's radius: the
    /// branch vector then points past the partner's centre and ε, κ there mean little;
    /// it is usually a unit or radius mix-up in the files.
    fn note_overlaps(&mut self, snap: &Snapshot) {
        let (ratio, id) = self.worst_overlap;
        if ratio > 1.0 {
            let t = snap.timestep;
            self.warnings.once("overlap", || format!("snapshot at TIMESTEP {t}: a contact of particle id {id} overlaps by {} times its radius (overlap larger than the radius): check the radii and units; eps and kappa of its volumes are unreliable", short(ratio)));
        }
        let (ratio, id) = self.worst_apart;
        if ratio > APART {
            let t = snap.timestep;
            self.warnings.once("apart", || format!("snapshot at TIMESTEP {t}: a contact of particle id {id} lies {} radii beyond its surface (a gap to its partner, or a contact point off the particle): a cohesive bond can do that; otherwise the contact rows belong to another particle snapshot, or a column (positions, contact point, radius) is not what it was taken for, and sigma, fabric and eps are wrong", short(ratio)));
        }
    }

    /// Counts the particle volume of the snapshot just summed that no volume holds.
    fn note_outside(&mut self, snap: &Snapshot) {
        let (vol, count, total) = self.snap_outside;
        let o = &mut self.outside;
        o.total += total;
        if count == 0 {
            return;
        }
        o.volume += vol;
        if o.snapshots == 0 {
            o.first = snap.timestep;
        }
        o.snapshots += 1;
        let fraction = if total > 0.0 { vol / total } else { 0.0 };
        if fraction > o.worst.0 || o.worst.2 == 0 {
            o.worst = (fraction, snap.timestep, count, snap.particles.len());
        }
    }

    /// Σ_p w_p Q^p V^p per volume (Eq. (1)): every particle's Q^p V^p and weights in
    /// parallel, a wave of chunks at a time, each wave summed serially in particle order
    /// (a fixed-order reduction, whatever the threads) while the next wave is computed.
    /// Only two waves of Q rows exist at a time, in buffers reused from wave to wave:
    /// a one-snapshot run used to fault in a fresh 14 MB table of every particle's Q,
    /// and the serial sum then read it back from memory.
    fn compute_and_accumulate(&mut self, snap: &Snapshot) {
        // Empty or a spare block after the last snapshot (see `Accumulator::add_vec`).
        self.sums.clear();
        self.sums.resize(self.acc.width(), 0.0);
        self.worst_overlap = (0.0, 0);
        self.worst_apart = (0.0, 0);
        self.snap_outside = (0.0, 0, 0.0);
        let n = snap.particles.len();
        let nwaves = n.div_ceil(WAVE);
        let [ready, next] = &mut self.waves;
        for bufs in [&mut *ready, &mut *next] {
            if bufs.len() < WAVE_CHUNKS {
                bufs.resize_with(WAVE_CHUNKS, ChunkBuf::default);
            }
        }
        let (volumes, centres) = match &self.moved {
            Some(m) => (m.volumes.as_ref(), m.centres.as_slice()),
            None => (self.volumes.as_ref(), self.centres.as_slice()),
        };
        let work = ParticleWork {
            snap,
            config: &self.config,
            volumes,
            centres,
            imager: Imager::new(&snap.sim_box),
            pairs: &self.tables.pairs,
            entries: &self.tables.entries,
            starts: &self.tables.entry_start,
            any_periodic: snap.sim_box.periodic().iter().any(|&b| b),
        };
        let sums = &mut self.sums;
        let worst = &mut self.worst_overlap;
        let apart = &mut self.worst_apart;
        let outside = &mut self.snap_outside;
        let mut sum = |bufs: &[ChunkBuf]| {
            for buf in bufs {
                if buf.worst_overlap.0 > worst.0 {
                    *worst = buf.worst_overlap;
                }
                if buf.worst_apart.0 > apart.0 {
                    *apart = buf.worst_apart;
                }
                outside.0 += buf.outside.0;
                outside.1 += buf.outside.1;
                outside.2 += buf.volume;
                for c in &buf.weights {
                    let q = &buf.q[c.row as usize];
                    let vol = c.vol as usize;
                    let s = &mut sums[vol * WIDTH..(vol + 1) * WIDTH];
                    for (acc, &x) in s[..PARTICLE_WIDTH].iter_mut().zip(q.iter()) {
                        *acc += c.w * x;
                    }
                    for a in 0..3 {
                        s[CENTROID + a] += c.centroid[a];
                    }
                }
            }
        };
        if nwaves == 0 {
            return;
        }
        let mut used = work.wave(0, ready);
        for k in 1..nwaves {
            let (_, now) = rayon::join(|| sum(&ready[..used]), || work.wave(k, next));
            std::mem::swap(ready, next);
            used = now;
        }
        sum(&ready[..used]);
    }

    /// The fields of every volume, time-averaged, with standard errors.
    pub fn finish(self) -> FieldTable {
        let Averager {
            volumes,
            config,
            acc,
            centres,
            box_lengths,
            periodic,
            mut warnings,
            used,
            outside,
            first_time,
            last_time,
            timesteps,
            tables,
            ..
        } = self;
        // The resolved contacts are spent: freed before the tables are built, so that the
        // tables and the outputs' buffers take their pages (see `allocator`).
        drop(tables);
        if used == 0 {
            warnings.push(
                "no snapshot was averaged (none in the time window): every field is NaN"
                    .to_string(),
            );
        }
        if outside.snapshots > 0 && config.warn_outside {
            let (fraction, t, count, n) = outside.worst;
            let mean = if outside.total > 0.0 {
                outside.volume / outside.total
            } else {
                0.0
            };
            warnings.push(format!(
                "particles lie outside the averaging volumes in {} of {used} snapshots (first at TIMESTEP {}): {:.3e} of the particle volume over all snapshots used, at most {:.3e} at TIMESTEP {t} ({count} of {n} particles at least partly outside); that part counts in no field (give --box, --r-min/--r-max or a time window that holds them to include them)",
                outside.snapshots, outside.first, mean, fraction
            ));
        }
        let deriver = Deriver {
            volumes: volumes.as_ref(),
            config: &config,
            centres: &centres,
            box_lengths,
            periodic,
        };
        let mean = acc.mean();
        // FieldTable::build derives the blocks only where there are two or more (a
        // standard error needs two); below that it needs only how many there are, and
        // the means of a lone block would be a fresh 70 numbers per volume for nothing.
        let blocks = if acc.blocks() >= 2 {
            acc.block_means()
        } else {
            vec![Vec::new(); acc.blocks()]
        };
        let mut table = FieldTable::build(&deriver, &mean, &blocks, &mut warnings);
        table.meta.snapshots_used = used;
        table.meta.block_len = acc.block_len();
        table.meta.time_window = first_time.zip(last_time).map(|(a, b)| [a, b]);
        table.meta.timestep_window = timesteps;
        table.warnings = warnings.into_vec();
        table
    }
}

/// A ratio for a warning: three decimals, or three digits and an exponent where it is
/// large (an overlap of 1e200 radii took 200 digits).
fn short(x: Real) -> String {
    if x.abs() < 1e4 {
        format!("{x:.3}")
    } else {
        format!("{x:.3e}")
    }
}

/// How far beyond its particle's surface, in radii, a contact may lie before it is warned
/// about: half a radius is far more than any elastic contact reaches, little enough to
/// catch contact rows of another snapshot.
const APART: Real = 0.5;

/// The cells of a box that changed, for [`Averager::follow_box`].
struct MovedCells {
    volumes: Box<dyn Volumes>,
    /// Their centres.
    centres: Vec<Vector>,
    /// Per volume, the measure of the averager's own cell over this one's.
    scale: Vec<Real>,
}

/// The centre of every volume of `volumes`, in its own coordinates.
fn centres_of(volumes: &dyn Volumes) -> Vec<Vector> {
    (0..volumes.len())
        .map(|v| {
            Vector::new(
                volumes.centre(v, 0),
                volumes.centre(v, 1),
                volumes.centre(v, 2),
            )
        })
        .collect()
}

/// The contacts of the snapshot being averaged, resolved, and every particle's list of
/// them; buffers reused from snapshot to snapshot.
#[derive(Debug, Default)]
struct ContactTables {
    /// Every contact of the snapshot resolved once, particle contacts then walls.
    pairs: Vec<ContactPair>,
    /// The particle rows of each of `pairs` (the second [`NO_ROW`] for a wall).
    pair_rows: Vec<[u32; 2]>,
    /// Row r's entries are `entries[entry_start[r]..entry_start[r + 1]]`.
    entry_start: Vec<u32>,
    entries: Vec<Entry>,
}

impl ContactTables {
    /// Resolves every contact once (rows, normal, branches, force, overlap, ξ of both
    /// sides), in parallel; each contact's result depends on that contact alone. The rows
    /// come first, in a pass of their own: the serial listing of every particle's
    /// contacts needs only them, and runs beside the parallel rest of the resolution
    /// instead of after it (on the bench snapshot it took about 1 ms on one thread).
    fn resolve(&mut self, config: &AverageConfig, index: &IdIndex, snap: &Snapshot) {
        let n = snap.particles.len();
        if !snap.has_contacts {
            self.pairs.clear();
            self.pair_rows.clear();
            build_entries(n, &self.pair_rows, &mut self.entry_start, &mut self.entries);
            return;
        }
        let p = &snap.particles;
        let data = ContactData {
            positions: &p.position,
            radii: p.radius.get(),
            default_radius: config.radius.unwrap_or(Real::NAN),
            index,
            imager: Imager::new(&snap.sim_box),
            config,
        };
        let (contacts, walls) = (&snap.contacts, &snap.walls);
        let nc = contacts.len();
        let list = |k: usize| {
            if k < nc {
                (contacts, k)
            } else {
                (walls, k - nc)
            }
        };
        (0..nc + walls.len())
            .into_par_iter()
            .with_min_len(CONTACT_CHUNK)
            .map(|k| {
                let (l, i) = list(k);
                data.rows(l, i)
            })
            .collect_into_vec(&mut self.pair_rows);
        let rows = &self.pair_rows;
        let (starts, entries, pairs) = (&mut self.entry_start, &mut self.entries, &mut self.pairs);
        rayon::join(
            || build_entries(n, rows, starts, entries),
            || {
                rows.par_iter()
                    .enumerate()
                    .with_min_len(CONTACT_CHUNK)
                    .map(|(k, &r)| {
                        // Contacts come in the engine's order, not the particles': the
                        // rows of the contact RESOLVE_AHEAD on are asked for now.
                        if let Some(&ahead) = rows.get(k + RESOLVE_AHEAD) {
                            data.prefetch_rows(ahead);
                        }
                        let (l, i) = list(k);
                        data.resolve_at(l, i, r)
                    })
                    .collect_into_vec(pairs)
            },
        );
    }
}

/// Lists, for every particle row `0..n`, its contact entries (contact order, id1 sides
/// and partner sides interleaved as they come; particle contacts before walls): row r's
/// are `entries[start[r]..start[r + 1]]`.
fn build_entries(n: usize, pair_rows: &[[u32; 2]], start: &mut Vec<u32>, entries: &mut Vec<Entry>) {
    assert!(
        pair_rows.len() <= Entry::MAX_PAIRS,
        "more than 2^30 contacts in one snapshot"
    );
    // A counting sort in place: row r's count goes to slot r + 2, so that after the
    // prefix sum slot r + 1 holds row r's start, serves as its cursor while filling,
    // and ends at row r's end, which is row r + 1's start.
    start.clear();
    start.resize(n + 2, 0);
    for &[row1, row2] in pair_rows {
        start[row1 as usize + 2] += 1;
        if row2 != NO_ROW {
            start[row2 as usize + 2] += 1;
        }
    }
    for r in 2..n + 2 {
        start[r] += start[r - 1];
    }
    let total = start[n + 1] as usize;
    entries.clear();
    entries.resize(total, Entry(0));
    for (k, &[row1, row2]) in pair_rows.iter().enumerate() {
        let wall = row2 == NO_ROW;
        let slot = &mut start[row1 as usize + 1];
        entries[*slot as usize] = Entry::new(if wall { Side::Wall } else { Side::First }, k);
        *slot += 1;
        if !wall {
            let slot = &mut start[row2 as usize + 1];
            entries[*slot as usize] = Entry::new(Side::Second, k);
            *slot += 1;
        }
    }
    start.truncate(n + 1);
}

/// What the per-particle pass reads: the snapshot, its resolved contacts and the volumes.
struct ParticleWork<'a> {
    snap: &'a Snapshot,
    config: &'a AverageConfig,
    volumes: &'a dyn Volumes,
    centres: &'a [Vector],
    imager: Imager<'a>,
    pairs: &'a [ContactPair],
    entries: &'a [Entry],
    starts: &'a [u32],
    any_periodic: bool,
}

impl ParticleWork<'_> {
    /// Q^p V^p and the shares of every particle of wave `k`, in parallel, one chunk per
    /// buffer of `bufs`; returns how many buffers the wave filled.
    fn wave(&self, k: usize, bufs: &mut [ChunkBuf]) -> usize {
        let n = self.snap.particles.len();
        let first = k * WAVE;
        let used = (n - first).min(WAVE).div_ceil(CHUNK);
        bufs[..used]
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, buf)| {
                let start = first + c * CHUNK;
                self.chunk(start..n.min(start + CHUNK), buf)
            });
        used
    }

    /// The contact entries of particle `row`.
    #[inline]
    fn entries_of(&self, row: usize) -> &[Entry] {
        &self.entries[self.starts[row] as usize..self.starts[row + 1] as usize]
    }

    /// Q^p V^p and the shares of the particles in `rows`, into `buf`.
    fn chunk(&self, rows: std::ops::Range<usize>, buf: &mut ChunkBuf) {
        let p = &self.snap.particles;
        let config = self.config;
        let default_radius = config.radius.unwrap_or(Real::NAN);
        let radius = |row: usize| p.radius.get().map_or(default_radius, |r| r[row]);
        buf.weights.clear();
        buf.q.clear();
        buf.worst_overlap = (0.0, 0);
        buf.worst_apart = (0.0, 0);
        buf.outside = (0.0, 0);
        buf.volume = 0.0;
        let n = p.len();
        for row in rows {
            // The partner sides of a particle's contacts lie anywhere in the 11 MB of
            // resolved contacts, and waiting for them was most of this loop: the contacts
            // of the particle LOOK_AHEAD rows on are asked for now, while this one is
            // computed, so that they are in cache when their turn comes (2 rows ahead
            // gave less, 6 and 8 no more).
            if row + LOOK_AHEAD < n {
                for e in self.entries_of(row + LOOK_AHEAD) {
                    prefetch(&self.pairs[e.pair()]);
                }
            }
            let a = radius(row);
            let es = self.entries_of(row);
            let x = if self.any_periodic {
                self.imager.wrap(&p.position[row])
            } else {
                p.position[row]
            };
            self.volumes
                .images(&x, a, &self.snap.sim_box, &mut buf.images);
            // Each image of the particle the volumes share it at has a row of its own, in
            // its own frame; nearly always there is one.
            let mut inside = 0.0;
            let mut nu = 0.0;
            for k in 0..buf.images.len() {
                let at = buf.images[k];
                let mut worst = [0.0; 2];
                let sides = es.iter().map(|e| self.pairs[e.pair()].side(e.side()));
                let q = particle_q(
                    self.snap,
                    row,
                    &at,
                    a,
                    sides,
                    config,
                    self.volumes,
                    &mut worst,
                );
                if k == 0 {
                    if worst[0] > buf.worst_overlap.0 {
                        buf.worst_overlap = (worst[0], p.id[row]);
                    }
                    if worst[1] > buf.worst_apart.0 {
                        buf.worst_apart = (worst[1], p.id[row]);
                    }
                    nu = q[NU];
                }
                self.volumes
                    .weights(&at, a, config.dimension, config.weight, &mut buf.scratch);
                inside += buf.scratch.iter().map(|&(_, w)| w).sum::<Real>();
                let local = buf.q.len() as u32;
                for &(vol, w) in &buf.scratch {
                    let offset = self.centroid_offset(row, &at, vol as usize);
                    buf.weights.push(Share {
                        row: local,
                        vol,
                        w,
                        centroid: [0, 1, 2].map(|a| w * q[NU] * offset[a]),
                    });
                }
                buf.q.push(q);
            }
            buf.volume += nu;
            if inside < 1.0 - OUTSIDE_TOLERANCE {
                buf.outside.0 += (1.0 - inside).min(1.0) * nu;
                buf.outside.1 += 1;
            }
        }
    }

    /// Particle position relative to the centre of volume `vol`, in the volume's
    /// coordinates (x, y, z or r, φ, z), taking the periodic image nearest the volume.
    /// `at` is the image of the particle the volumes share (rings in a periodic box take
    /// images themselves); Cartesian volumes take the image nearest the volume here.
    fn centroid_offset(&self, row: usize, at: &Vector, vol: usize) -> Vector {
        let snap = self.snap;
        let c = self.centres[vol];
        match self.config.coordinates {
            Coordinates::Cartesian => self.imager.image(&(snap.particles.position[row] - c)),
            Coordinates::Cylindrical { center } => {
                let x = at;
                let (dx, dy) = (x.x - center[0], x.y - center[1]);
                let r = dx.hypot(dy);
                let mut dphi = dy.atan2(dx) - c.y;
                dphi -= (dphi / (2.0 * PI)).round() * 2.0 * PI;
                let mut dz = snap
                    .sim_box
                    .minimum_image(&Vector::new(0.0, 0.0, x.z - c.z))
                    .z;
                if self.config.dimension == Dimension::Two {
                    dz = 0.0;
                }
                Vector::new(r - c.x, dphi, dz)
            }
        }
    }
}

/// V^p Q^p of every row of Eq. (1) and tables 1–3 for particle `row`, in the volume
/// frame at `at` (the particle's centre, or the image of it the volumes share), from its contacts as `sides` (in entry order: the
/// sums run in that order); raises `worst[0]` to the largest δ/a of its contacts and
/// `worst[1]` to the farthest any of them lies beyond its surface, in radii: the gap to the
/// partner (−δ/a) or the contact point's distance past the surface (|l|/a − 1).
#[allow(clippy::too_many_arguments)]
fn particle_q(
    snap: &Snapshot,
    row: usize,
    at: &Vector,
    a: Real,
    sides: impl ExactSizeIterator<Item = ContactSide>,
    cfg: &AverageConfig,
    volumes: &dyn Volumes,
    worst: &mut [Real; 2],
) -> [Real; PARTICLE_WIDTH] {
    let p = &snap.particles;
    let vp = match cfg.dimension {
        Dimension::Two => PI * a * a * cfg.height,
        Dimension::Three => 4.0 / 3.0 * PI * a * a * a,
    };
    let m = match (p.mass.get(), cfg.density) {
        (Some(m), _) => m[row],
        (None, Some(rho)) => rho * vp,
        (None, None) => Real::NAN,
    };
    let nan = Vector::repeat(Real::NAN);
    let v = p.velocity.get().map_or(nan, |v| v[row]);
    let w = p.omega.get().map_or(nan, |w| w[row]);
    let mut nn = Matrix::zeros();
    let mut fl = Matrix::zeros();
    let mut dl = Matrix::zeros();
    let mut lfl = Matrix::zeros();
    let mut ldl = Matrix::zeros();
    let count = sides.len();
    for s in sides {
        if s.delta > worst[0] * a {
            worst[0] = s.delta / a;
        }
        // Compared squared: a root only for the rare contact that is off its particle.
        let far = s.l.norm_squared();
        if -s.delta > worst[1] * a || far > (1.0 + worst[1]) * (1.0 + worst[1]) * a * a {
            worst[1] = worst[1].max(-s.delta / a).max(far.sqrt() / a - 1.0);
        }
        nn += s.n * s.n.transpose();
        fl += s.f * s.l.transpose();
        let xi_eps = if s.xi.iter().all(|c| c.is_finite()) {
            s.xi
        } else {
            Vector::zeros()
        };
        dl += (s.n * s.delta + xi_eps) * s.l.transpose();
        lfl += s.l.cross(&s.f) * s.l.transpose();
        ldl += s.l.cross(&(s.n * s.delta + s.xi)) * s.l.transpose();
    }
    // Cartesian frames are the identity: skip the rotations there.
    let r = match cfg.coordinates {
        Coordinates::Cartesian => None,
        Coordinates::Cylindrical { .. } => Some(volumes.frame(at)),
    };
    let rot = |t: &Matrix| match &r {
        Some(r) => r * t * r.transpose(),
        None => *t,
    };
    let (v, w) = match &r {
        Some(r) => (r * v, r * w),
        None => (v, w),
    };
    let mut q = [0.0; PARTICLE_WIDTH];
    q[NU] = vp;
    q[MASS] = m;
    put_vec(&mut q, FLUX, &(v * vp));
    put_vec(&mut q, MOM, &(v * m));
    q[EKIN] = 0.5 * m * v.norm_squared();
    put_mat(&mut q, SIGDYN, &(v * v.transpose() * m));
    let per_area = vp / (a * a);
    if snap.has_contacts {
        put_mat(&mut q, FABRIC, &(rot(&nn) * vp));
        put_mat(&mut q, SIGMA, &(-rot(&fl)));
        put_mat(&mut q, EPS, &(rot(&dl) * per_area));
        put_mat(&mut q, COUPLE, &(-rot(&lfl)));
        put_mat(&mut q, KAPPA, &(rot(&ldl) * per_area));
        q[CONTACTS] = count as Real;
    } else {
        for k in [FABRIC, SIGMA, EPS, COUPLE, KAPPA] {
            q[k..k + 9].iter_mut().for_each(|x| *x = Real::NAN);
        }
        q[CONTACTS] = Real::NAN;
    }
    put_vec(&mut q, SPIN, &(w * vp));
    q
}

fn put_vec(q: &mut [Real], at: usize, v: &Vector) {
    q[at..at + 3].copy_from_slice(v.as_slice());
}

/// Row-major, so that entry `3 a + b` is component `ab`.
fn put_mat(q: &mut [Real], at: usize, m: &Matrix) {
    for a in 0..3 {
        for b in 0..3 {
            q[at + 3 * a + b] = m[(a, b)];
        }
    }
}
