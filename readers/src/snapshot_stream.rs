//! Particle snapshots paired with their contact and wall snapshots by TIMESTEP.

use crate::error::{ErrorKind, ReadError};
use crate::reader::{ContactReader, ContactSnapshot, ParticleReader};
use granavg_model::{Contacts, IdIndex, Partner, SimBox, Snapshot, Vector};
use rayon::prelude::*;
use std::path::PathBuf;

/// One contact input (contacts or walls) and the snapshot read ahead from it.
struct Side {
    reader: Box<dyn ContactReader>,
    frame: ContactSnapshot,
    /// `frame` holds a snapshot not yet paired.
    ahead: bool,
    /// The error of a read ahead, reported where `fill` would have met it.
    failed: Option<ReadError>,
    wall: bool,
}

impl Side {
    /// Reads the next snapshot into `frame` unless it holds one; an error is kept for `fill`.
    fn prefetch(&mut self) {
        if !self.ahead && self.failed.is_none() {
            self.frame.clear();
            match self.reader.next(&mut self.frame) {
                Ok(a) => self.ahead = a,
                Err(e) => self.failed = Some(e),
            }
        }
    }

    fn fill(&mut self) -> Result<(), ReadError> {
        self.prefetch();
        match self.failed.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

/// The stream `granavg average` consumes: each call refills one [`Snapshot`] with a
/// particle snapshot and the contacts of the same TIMESTEP.
///
/// A particle snapshot without contacts, or a contact snapshot without particles, is an
/// error naming it, unless `allow_missing_contacts` (then the snapshot has
/// `has_contacts == false`, and unpaired contact snapshots are skipped). Contacts are
/// checked against the particles (known ids, same box) and completed: where the file
/// gives no branch vector, `branch = x1 − x2` by minimum image (from the file's `pos1`,
/// `pos2` where given, else from the particle positions).
pub struct SnapshotStream {
    particles: Box<dyn ParticleReader>,
    contacts: Option<Side>,
    walls: Option<Side>,
    allow_missing_contacts: bool,
    index: IdIndex,
    last: Option<(u64, PathBuf)>,
    skipped: Vec<String>,
    /// Rows the contact and wall readers left out of the last snapshot.
    left_out: [usize; 2],
    /// Particle snapshots (TIMESTEP, time) that need no contact snapshot: those the caller
    /// will not average ([`SnapshotStream::excuse_unpaired`]).
    excused: Option<Excuse>,
    /// The all-zero contact rows left out so far, for their one warning.
    empty_rows: Option<EmptyRows>,
}

/// See [`leave_out_untouching`]: where their warning is in `skipped`, the first TIMESTEP
/// with such rows, how many there were and of how many rows from then on.
struct EmptyRows {
    at: usize,
    first: u64,
    rows: usize,
    of: usize,
}

/// See [`SnapshotStream::excuse_unpaired`].
type Excuse = Box<dyn FnMut(u64, Option<f64>) -> bool + Send + Sync>;

impl SnapshotStream {
    /// Pairs `particles` with `contacts` and `walls`.
    pub fn new(
        particles: Box<dyn ParticleReader>,
        contacts: Option<Box<dyn ContactReader>>,
        walls: Option<Box<dyn ContactReader>>,
        allow_missing_contacts: bool,
    ) -> Self {
        let side = |r: Box<dyn ContactReader>, wall| Side {
            reader: r,
            frame: ContactSnapshot::default(),
            ahead: false,
            failed: None,
            wall,
        };
        SnapshotStream {
            particles,
            contacts: contacts.map(|r| side(r, false)),
            walls: walls.map(|r| side(r, true)),
            allow_missing_contacts,
            index: IdIndex::default(),
            last: None,
            skipped: Vec::new(),
            left_out: [0; 2],
            excused: None,
            empty_rows: None,
        }
    }

    /// Lets the particle snapshots for which `unused(timestep, time)` holds go without a
    /// contact snapshot, silently: `average` passes the snapshots it does not average, those
    /// outside its time window and those `--every` skips (MercuryDPM, say, writes no `.fstat`
    /// frame for t = 0). `unused` is asked once per particle snapshot, in order, so that it
    /// can count them.
    pub fn excuse_unpaired(
        &mut self,
        unused: impl FnMut(u64, Option<f64>) -> bool + Send + Sync + 'static,
    ) {
        self.excused = Some(Box::new(unused));
    }

    /// Warnings about snapshots skipped under `allow_missing_contacts`, and the readers'
    /// own (rows left out, forces they could not read), each once.
    pub fn warnings(&self) -> &[String] {
        &self.skipped
    }

    /// How many rows of the last snapshot's contact and wall files their readers left out
    /// (see [`ContactSnapshot::left_out`]).
    pub fn left_out(&self) -> [usize; 2] {
        self.left_out
    }

    /// Whether a file of wall contacts is read: given as walls, or found to be one among
    /// the contact files (LIGGGHTS' `wall/gran/local`, by the script or by its rows).
    pub fn reads_walls(&self) -> bool {
        self.walls.is_some() || self.contacts.as_ref().is_some_and(|c| c.reader.is_wall())
    }

    /// The particle reader (for its columns and path).
    pub fn particle_reader(&self) -> &dyn ParticleReader {
        self.particles.as_ref()
    }

    /// The id → row index of the last snapshot's particles.
    pub fn index(&self) -> &IdIndex {
        &self.index
    }

    /// Refills `snap` with the next paired snapshot; `Ok(false)` at the end.
    pub fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        snap.clear();
        // The contact files are read while the particle file is: each reader's own serial
        // part (the read calls, the line splitting) then overlaps the other's.
        let (particles, contacts, walls) =
            (&mut self.particles, &mut self.contacts, &mut self.walls);
        let (more, ()) = rayon::join(
            || particles.next(snap),
            || {
                for side in [contacts, walls].into_iter().flatten() {
                    side.prefetch();
                }
            },
        );
        if !more? {
            for side in [&mut self.contacts, &mut self.walls].into_iter().flatten() {
                side.fill()?;
                while side.ahead {
                    let what = if side.wall { "wall" } else { "contact" };
                    let msg = format!(
                        "{what} snapshot at TIMESTEP {} has no particle snapshot (the particle files end before it)",
                        side.frame.timestep
                    );
                    if !self.allow_missing_contacts {
                        return Err(ReadError::at_timestep(
                            &side.frame.path,
                            side.frame.timestep,
                            msg,
                        )
                        .with_kind(ErrorKind::Pairing));
                    }
                    self.skipped.push(msg);
                    side.ahead = false;
                    side.fill()?;
                }
            }
            return Ok(false);
        }
        for w in self.particles.notes() {
            if !self.skipped.contains(w) {
                self.skipped.push(w.clone());
            }
        }
        let t = snap.timestep;
        let ppath = self.particles.path().to_path_buf();
        if let Some((last, lpath)) = &self.last {
            if t <= *last {
                let msg = if t == *last {
                    // A run continued from a restart into the same dump (LAMMPS/LIGGGHTS
                    // `dump_modify append yes`) writes its first step again: which copy is
                    // meant is the user's choice, and averaging both would count it twice.
                    format!(
                        "TIMESTEP {t} appears twice (before in {}): a run continued from a restart with `dump_modify append yes` writes its first step again; remove one of the two snapshots (granavg does not count a TIMESTEP twice, nor choose between them)",
                        lpath.display()
                    )
                } else {
                    format!(
                        "TIMESTEP {t} does not follow TIMESTEP {last} (of {}): snapshots must be in increasing TIMESTEP order",
                        lpath.display()
                    )
                };
                return Err(
                    ReadError::at_line(&ppath, self.particles.snapshot_line().max(1), msg)
                        .with_kind(ErrorKind::Pairing),
                );
            }
        }
        self.last = Some((t, ppath.clone()));
        self.index.rebuild(&snap.particles.id).map_err(|id| {
            ReadError::at_timestep(&ppath, t, format!("duplicate particle id {id}"))
        })?;
        self.left_out = [0; 2];
        let unused = self
            .excused
            .as_mut()
            .is_some_and(|unused| unused(t, snap.time));
        let walls_given = self.walls.is_some();
        for (side, is_walls) in [(&mut self.contacts, false), (&mut self.walls, true)] {
            let Some(side) = side else { continue };
            side.fill()?;
            while side.ahead && side.frame.timestep < t {
                // The particle snapshot named is where a particle file out of TIMESTEP order
                // shows itself (it is checked only when its next snapshot is read).
                let msg = format!(
                    "{} snapshot at TIMESTEP {} has no particle snapshot of the same TIMESTEP (the particle snapshot read next is TIMESTEP {t} of {})",
                    if side.wall { "wall" } else { "contact" },
                    side.frame.timestep,
                    ppath.display()
                );
                if !self.allow_missing_contacts {
                    return Err(
                        ReadError::at_timestep(&side.frame.path, side.frame.timestep, msg)
                            .with_kind(ErrorKind::Pairing),
                    );
                }
                self.skipped.push(msg);
                side.ahead = false;
                side.fill()?;
            }
            if !(side.ahead && side.frame.timestep == t) {
                if unused {
                    continue;
                }
                let what = if side.wall { "wall" } else { "contact" };
                let msg = format!(
                    "particle snapshot at TIMESTEP {t} has no {what} snapshot of the same TIMESTEP"
                );
                if !self.allow_missing_contacts {
                    return Err(ReadError::at_timestep(
                        &ppath,
                        t,
                        format!("{msg} (give --allow-missing-contacts to accept this)"),
                    )
                    .with_kind(ErrorKind::Pairing));
                }
                self.skipped.push(format!(
                    "{msg}: averaged without them (--allow-missing-contacts): its {what} contribution is missing{}",
                    if side.wall {
                        " from the contact fields"
                    } else {
                        ", so the contact fields of the time average are NaN; the particle fields take every snapshot"
                    }
                ));
                continue;
            }
            side.ahead = false;
            check_box(&snap.sim_box, &ppath, &side.frame)?;
            side.reader.attach(snap, &mut side.frame)?;
            self.left_out[is_walls as usize] = side.frame.left_out;
            for w in side.frame.warnings.drain(..) {
                if !self.skipped.contains(&w) {
                    self.skipped.push(w);
                }
            }
            let [untouching, empty, reimaged] =
                complete(snap, &self.index, &mut side.frame, &ppath)?;
            if reimaged > 0 {
                let path = side.frame.path.display().to_string();
                if !self
                    .skipped
                    .iter()
                    .any(|w| w.starts_with(&format!("{path}: ")) && w.contains(THROUGH_IMAGES))
                {
                    let c = &side.frame.contacts;
                    // Probe 14b: with cohesive forces (JKR) and no geometry in the rows, the
                    // force rule took the image that does not touch.
                    let by_force = if c.contact_point.is_present() || c.overlap.is_present() {
                        ""
                    } else {
                        "; this file has neither, so its force told: right for forces that push the particles apart, wrong for a cohesive contact (JKR, DMT, cohesion models pull)"
                    };
                    self.skipped.push(format!(
                        "{path}: {THROUGH_IMAGES}, first at TIMESTEP {} ({reimaged} of {} rows): each such row takes the image that its own contact point, else its overlap, else its force shows touching, not the nearest one; give the file's branch vector (LAMMPS pair/local dx dy dz) where it has neither{by_force}",
                        snap.timestep,
                        c.len(),
                    ));
                }
            }
            // Counted over the run and said once, its counts rewritten as snapshots follow
            // (also those without such rows, which still add to the rows read).
            if empty > 0 || self.empty_rows.is_some() {
                let path = side.frame.path.display().to_string();
                let e = self.empty_rows.get_or_insert(EmptyRows {
                    at: self.skipped.len(),
                    first: snap.timestep,
                    rows: 0,
                    of: 0,
                });
                e.rows += empty;
                e.of += empty + untouching + side.frame.contacts.len();
                let msg = format!(
                    "{path}: {} contact rows (of {} from TIMESTEP {} on) have no force and a branch vector of (0, 0, 0), every value zero, and are left out: no contact can be made of them (LAMMPS `compute pair/local` writes such rows where the pair style gives it nothing for a pair, as `pair granular jkr` does)",
                    e.rows, e.of, e.first
                );
                if e.at == self.skipped.len() {
                    self.skipped.push(msg);
                } else {
                    self.skipped[e.at] = msg;
                }
            }
            if untouching > 0 {
                let path = side.frame.path.display().to_string();
                if !self
                    .skipped
                    .iter()
                    .any(|w| w.starts_with(&format!("{path}: ")) && w.contains(UNTOUCHING))
                {
                    self.skipped.push(format!(
                        "{path}: rows of {UNTOUCHING} are left out as no contacts, first at TIMESTEP {} ({untouching} of {} rows; LAMMPS `compute pair/local` without `cutoff radius` writes every pair of the neighbour list)",
                        snap.timestep,
                        untouching + empty + side.frame.contacts.len(),
                    ));
                }
            }
            // A wall file among --contacts (LIGGGHTS' wall/gran/local, known by the script
            // or by its rows) holds wall contacts, not the pairs': alone, a stress of the
            // walls' share only (probe 15), so it is what a --walls file is.
            let walls_here = is_walls || side.reader.is_wall();
            if walls_here && !is_walls && walls_given {
                return Err(ReadError::in_file(
                    &side.frame.path,
                    "given with --contacts, holds wall contacts (compute wall/gran/local), and --walls gives wall contacts too: give the particle-pair contacts with --contacts",
                )
                .with_kind(ErrorKind::Inconsistent));
            }
            let target = if walls_here {
                &mut snap.walls
            } else {
                &mut snap.contacts
            };
            std::mem::swap(target, &mut side.frame.contacts);
            if !walls_here {
                snap.has_contacts = true;
            }
        }
        Ok(true)
    }
}

/// The contact file's box must be the particle file's.
pub fn check_box(
    pbox: &SimBox,
    ppath: &std::path::Path,
    frame: &ContactSnapshot,
) -> Result<(), ReadError> {
    let Some(cbox) = &frame.sim_box else {
        return Ok(());
    };
    let l = pbox.lengths();
    let scale =
        l.x.abs()
            .max(l.y.abs())
            .max(l.z.abs())
            .max(f64::MIN_POSITIVE);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * scale;
    let same = (0..3).all(|k| close(cbox.lo[k], pbox.lo[k]) && close(cbox.hi[k], pbox.hi[k]))
        && (0..3).all(|k| close(cbox.tilt[k], pbox.tilt[k]));
    if same {
        return Ok(());
    }
    let show = |b: &SimBox| {
        format!(
            "[{} {}] x [{} {}] x [{} {}]{}",
            b.lo.x,
            b.hi.x,
            b.lo.y,
            b.hi.y,
            b.lo.z,
            b.hi.z,
            if b.is_triclinic() {
                format!(" tilt {:?}", b.tilt)
            } else {
                String::new()
            }
        )
    };
    let msg = format!(
        "box {} differs from the box {} of {} at TIMESTEP {}",
        show(cbox),
        show(pbox),
        ppath.display(),
        frame.timestep
    );
    Err(if frame.box_line > 0 {
        ReadError::at_line(&frame.path, frame.box_line, msg)
    } else {
        ReadError::at_timestep(&frame.path, frame.timestep, msg)
    }
    .with_kind(ErrorKind::Inconsistent))
}

/// What the warning calls the rows [`leave_out_untouching`] leaves out.
const THROUGH_IMAGES: &str = "the periodic box is narrower than two contact distances, and pairs touch through another periodic image than the nearest";

const UNTOUCHING: &str = "pairs that do not touch (zero force, centres at least r1 + r2 apart)";

/// Checks that contacts name known particles, leaves out the rows of particle pairs that do
/// not touch ([`leave_out_untouching`]; returns how many: pairs apart, all-zero rows) and fills the branch vector where
/// absent, with the image that touches in a box narrower than two contact distances
/// ([`touching_images`]; the third count: rows that took another image than the nearest).
pub fn complete(
    snap: &Snapshot,
    index: &IdIndex,
    frame: &mut ContactSnapshot,
    ppath: &std::path::Path,
) -> Result<[usize; 3], ReadError> {
    let c = &frame.contacts;
    let unknown = |row: usize, id: u64| {
        frame
            .row_error(
                row,
                format!(
                    "contact names particle id {id}, which the particle snapshot at TIMESTEP {} ({}) does not have",
                    snap.timestep,
                    ppath.display()
                ),
            )
            .with_kind(ErrorKind::Inconsistent)
    };
    // In parallel (a serial step between the parallel parse and the engine otherwise), and
    // still the first unknown id in file order.
    let known = |id: u64| index.get(id).is_some();
    let bad = c
        .id1
        .par_iter()
        .zip(&c.partner)
        .enumerate()
        .find_first(|(_, (&id1, p))| {
            !known(id1) || matches!(**p, Partner::Particle(id2) if !known(id2) || id2 == id1)
        });
    if let Some((i, (&id1, p))) = bad {
        let id = match *p {
            // A particle in contact with itself: no engine writes one; counted, it would
            // add a force with no reaction and a branch of zero length (σ silently off).
            Partner::Particle(id2) if id2 == id1 && known(id1) => {
                return Err(frame
                    .row_error(
                        i,
                        format!("contact joins particle id {id1} with itself (expected two different particles; a contact of a particle with its own periodic image, in a box narrower than its diameter, is not averaged by granavg)"),
                    )
                    .with_kind(ErrorKind::Inconsistent));
            }
            Partner::Particle(id2) if known(id1) => id2,
            _ => id1,
        };
        return Err(unknown(i, id));
    }
    let untouching = leave_out_untouching(snap, index, &mut frame.contacts);
    let c = &frame.contacts;
    let all_particles = !c.partner.par_iter().any(|p| matches!(p, Partner::Wall(_)));
    if frame.branch_unimaged {
        frame.branch_unimaged = false;
        match frame.contacts.branch.get_mut() {
            Some(b) if all_particles => image_branch(b, &snap.sim_box),
            // x1 − x2 means nothing for a wall.
            _ => frame.contacts.branch.set_absent(),
        }
    } else if !frame.contacts.branch.is_present() && all_particles {
        fill_branch(&mut frame.contacts, snap, index);
    } else {
        // The file's own branch vector says which image touches.
        return Ok([untouching[0], untouching[1], 0]);
    }
    let reimaged = touching_images(&mut frame.contacts, snap, index);
    Ok([untouching[0], untouching[1], reimaged])
}

/// Per axis, the distance between the opposite faces of the periodic box: ∞ along an axis
/// that is not periodic, and along z in 2D (disks do not touch across z).
fn face_distances(snap: &Snapshot) -> [f64; 3] {
    let b = &snap.sim_box;
    let per = b.periodic();
    let axes = match snap.dimension {
        granavg_model::Dimension::Two => 2,
        granavg_model::Dimension::Three => 3,
    };
    let mut w = [f64::INFINITY; 3];
    if let Some(inv) = b.cell().try_inverse() {
        for k in 0..axes {
            let r = inv.row(k).norm();
            if per[k] && r > 0.0 {
                w[k] = 1.0 / r;
            }
        }
    }
    w
}

/// In a periodic box narrower than two contact distances (a quasi-2D slab, L < 2(a1 + a2))
/// a pair can touch through two images at once, and the engines then write a row for each:
/// the minimum image gives both rows the same normal, wrong for one of them (acceptance
/// probe 14: 100 of 301 LIGGGHTS rows, ε_zz 0.006 for 0.140; σ_zz −90 % from a LAMMPS
/// `gran/hooke/history` file without a branch column). Such rows take the image of the
/// partner that touches as the row itself says: the one whose segment between the centres
/// holds the file's contact point, else the one the normal force (else the force) pushes
/// particle 1 away from. Returns how many rows took another image than the minimum one.
fn touching_images(c: &mut Contacts, snap: &Snapshot, index: &IdIndex) -> usize {
    let widths = face_distances(snap);
    let narrowest = widths.iter().copied().fold(f64::INFINITY, f64::min);
    let Some(radius) = snap.particles.radius.get() else {
        return 0;
    };
    if !narrowest.is_finite() {
        return 0;
    }
    let largest = radius.par_iter().copied().reduce(|| 0.0, f64::max);
    if largest.is_nan() || 4.0 * largest <= narrowest {
        return 0;
    }
    let cell = snap.sim_box.cell();
    let b = &snap.sim_box;
    let x = &snap.particles.position;
    let (cp, fnorm, overlap) = (c.contact_point.get(), c.force_normal.get(), c.overlap.get());
    let force: Vec<Option<Vector>> = (0..c.len()).map(|i| c.total_force(i)).collect();
    let (id1, partner) = (&c.id1, &c.partner);
    let Some(branch) = c.branch.get_mut() else {
        return 0;
    };
    branch
        .par_iter_mut()
        .enumerate()
        .map(|(i, br)| {
            let Partner::Particle(id2) = partner[i] else {
                return 0;
            };
            let (Some(r1), Some(r2)) = (index.get(id1[i]), index.get(id2)) else {
                return 0;
            };
            let reach = radius[r1] + radius[r2];
            if reach.is_nan() || 2.0 * reach <= narrowest {
                return 0;
            }
            // d: from particle 1 to the image of particle 2 (the branch is x1 − x2).
            let d0 = -*br;
            let from1 = cp.map(|cp| b.minimum_image(&(cp[i] - x[r1])));
            let gap = overlap.map(|o| reach - o[i]);
            let push = fnorm.map(|f| f[i]).or(force[i]);
            // The least for the image that touches. The contact point and the overlap are
            // geometry; the force comes last, as a cohesive force pulls the other way.
            let score = |d: &Vector| -> f64 {
                match (from1, gap, push) {
                    // Zero for the image whose centre segment holds the contact point.
                    (Some(l), _, _) => l.norm() + (l - d).norm() - d.norm(),
                    // Zero for the image at the distance the overlap gives.
                    (None, Some(g), _) if g.is_finite() => (d.norm() - g).abs(),
                    // The force on 1 points away from the 2 that pushes it.
                    (None, _, Some(f)) if f.norm() > 0.0 => f.dot(d) / d.norm(),
                    _ => d.norm(),
                }
            };
            let m = |k: usize| {
                if widths[k].is_finite() {
                    ((reach / widths[k] + 0.5).ceil() as i32).min(3)
                } else {
                    0
                }
            };
            let (mx, my, mz) = (m(0), m(1), m(2));
            let (mut best, mut best_score) = (d0, score(&d0));
            for kx in -mx..=mx {
                for ky in -my..=my {
                    for kz in -mz..=mz {
                        if (kx, ky, kz) == (0, 0, 0) {
                            continue;
                        }
                        let d = d0 + cell * Vector::new(kx as f64, ky as f64, kz as f64);
                        if d.norm() > reach * (1.0 + 1e-9) {
                            continue;
                        }
                        let s = score(&d);
                        if s < best_score {
                            (best, best_score) = (d, s);
                        }
                    }
                }
            }
            if best == d0 {
                0
            } else {
                *br = -best;
                1
            }
        })
        .sum()
}

/// Leaves out the rows of particle pairs that do not touch: exactly zero force and centres
/// (minimum image) at least r1 + r2 apart. LAMMPS' `compute pair/local` writes a row for
/// every pair of the neighbour list unless given `cutoff radius`, all zeros for the pairs
/// apart; counted as contacts they made the fabric 47 % too large, ε of the wrong sign and
/// the contact count 1.5 times the real one (an acceptance probe, session 15). A row with a
/// force, or of overlapping particles, is a contact whatever its values (cohesive laws pull
/// across a gap); without radii nothing is left out.
///
/// Rows of touching particles with no force and a branch column of exactly (0, 0, 0) are
/// left out too (counted apart from those of pairs apart): LAMMPS `compute pair/local` writes such all-zero rows where the pair
/// style's `single()` gives nothing for a pair (an acceptance probe saw 5 in 126 rows of a
/// `pair granular jkr` run, of pairs overlapping by their distances). They carry no
/// information, and a zero branch between centres 2 mm apart made the fabric and ε of the
/// whole box NaN and gave a 2.2-radii overlap warning. Returns how many rows it left out:
/// [pairs apart, all-zero rows].
fn leave_out_untouching(snap: &Snapshot, index: &IdIndex, c: &mut Contacts) -> [usize; 2] {
    let Some(radius) = snap.particles.radius.get() else {
        return [0; 2];
    };
    let zero = Vector::zeros();
    // One pass that reads only the forces finds out whether any row can be such a pair.
    let zero_force: Vec<bool> = match (
        c.force.get(),
        c.force_normal.get(),
        c.force_tangential.get(),
    ) {
        (Some(f), _, _) => {
            if !f.par_iter().any(|f| *f == zero) {
                return [0; 2];
            }
            f.iter().map(|f| *f == zero).collect()
        }
        (None, Some(n), Some(t)) => {
            if !n.par_iter().zip(t).any(|(n, t)| *n == zero && *t == zero) {
                return [0; 2];
            }
            n.iter()
                .zip(t)
                .map(|(n, t)| *n == zero && *t == zero)
                .collect()
        }
        _ => return [0; 2],
    };
    let x = &snap.particles.position;
    let branch = c.branch.get();
    let mut empty = 0;
    let keep: Vec<bool> = zero_force
        .iter()
        .enumerate()
        .map(|(i, &z)| {
            let Partner::Particle(id2) = c.partner[i] else {
                return true;
            };
            if !z {
                return true;
            }
            let touching = match (index.get(c.id1[i]), index.get(id2)) {
                (Some(p), Some(q)) => {
                    snap.sim_box.minimum_image(&(x[p] - x[q])).norm() < radius[p] + radius[q]
                }
                _ => true,
            };
            if touching && branch.is_some_and(|b| b[i] == zero) {
                empty += 1;
                return false;
            }
            touching
        })
        .collect();
    let left_out = keep.iter().filter(|&&k| !k).count();
    if left_out > 0 {
        c.retain_rows(&keep);
    }
    [left_out - empty, empty]
}

/// The minimum image of every x1 − x2 a reader left in `branch`: what [`fill_branch`]
/// makes of both position columns.
fn image_branch(branch: &mut [Vector], b: &SimBox) {
    branch
        .par_iter_mut()
        .with_min_len(4096)
        .for_each(|d| *d = b.minimum_image(d));
}

fn fill_branch(c: &mut Contacts, snap: &Snapshot, index: &IdIndex) {
    let b = &snap.sim_box;
    let n = c.len();
    let out = c.branch.start();
    out.reserve(n);
    match (c.pos1.get(), c.pos2.get()) {
        (Some(p1), Some(p2)) => {
            out.par_extend(
                p1.par_iter()
                    .zip(p2)
                    .map(|(a, bb)| b.minimum_image(&(a - bb))),
            );
        }
        _ => {
            let x = &snap.particles.position;
            out.par_extend(c.id1.par_iter().zip(&c.partner).map(|(&id1, p)| {
                // Both ids were checked against the index by `complete`, and every partner
                // is a particle.
                let id2 = match *p {
                    Partner::Particle(id2) => id2,
                    Partner::Wall(_) => id1,
                };
                let (i, j) = (index.get(id1).unwrap_or(0), index.get(id2).unwrap_or(0));
                b.minimum_image(&(x[i] - x[j]))
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Particles 1, 2, 3 of radius 1 at `xs` on a line along x through a periodic box 10
    /// long, and their id index.
    fn on_the_x_axis(xs: [f64; 3]) -> (Snapshot, IdIndex) {
        let mut snap = Snapshot {
            sim_box: SimBox::orthogonal(Vector::zeros(), Vector::repeat(10.0), [true; 3]),
            ..Snapshot::default()
        };
        let p = &mut snap.particles;
        p.id.extend([1, 2, 3]);
        p.position.extend(xs.map(|x| Vector::new(x, 5.0, 5.0)));
        p.radius.start().extend([1.0; 3]);
        let mut index = IdIndex::default();
        index.rebuild(&snap.particles.id).unwrap();
        (snap, index)
    }

    /// Three particles of radius 1 on the x axis of a periodic box 10 long, at 0, 1.5 and
    /// 8.5 (so 0 and 8.5 touch across the boundary), and one row per case.
    #[test]
    fn only_forceless_rows_of_pairs_apart_are_left_out() {
        let (mut snap, index) = on_the_x_axis([0.0, 1.5, 8.5]);
        let f = Vector::new(1.0, 0.0, 0.0);
        let zero = Vector::zeros();
        let rows = [
            (1, Partner::Particle(2), zero), // overlapping, no force: kept
            (2, Partner::Particle(3), zero), // 3 apart (the image of 7): left out
            (1, Partner::Particle(3), zero), // 1.5 apart across the boundary: kept
            (2, Partner::Particle(3), f),    // apart with a force (cohesion): kept
            (2, Partner::Wall(0), zero),     // a wall: kept
        ];
        let mut c = Contacts::default();
        c.force.start();
        for (id1, partner, force) in rows {
            c.id1.push(id1);
            c.partner.push(partner);
            c.force.push(force);
        }
        assert_eq!(leave_out_untouching(&snap, &index, &mut c), [1, 0]);
        assert_eq!(c.id1, [1, 1, 2, 2]);
        assert_eq!(c.force.get().unwrap()[2], f);
        // Without radii nothing can be decided, and nothing is left out.
        snap.particles.radius.set_absent();
        let before = c.clone();
        c.force.get_mut().unwrap()[2] = zero;
        let mut d = c.clone();
        assert_eq!(leave_out_untouching(&snap, &index, &mut d), [0, 0]);
        assert_eq!(d.id1, before.id1);
    }

    /// Rows with no force and a zero branch are left out where the particles touch too (the
    /// JKR rows of an acceptance probe overlapped by their distance), counted apart from
    /// the pairs apart; a zero force with a branch, or a zero branch with a force, is kept.
    #[test]
    fn rows_of_zeros_are_left_out_even_between_overlapping_particles() {
        let (snap, index) = on_the_x_axis([0.0, 1.5, 3.0]);
        let (f, zero) = (Vector::new(1.0, 0.0, 0.0), Vector::zeros());
        let l = Vector::new(-1.5, 0.0, 0.0);
        let rows = [
            (1, 2, zero, zero), // overlapping, all zero: left out
            (1, 2, zero, l),    // overlapping, no force, a branch: kept
            (2, 3, f, zero),    // a force and a zero branch: kept
            (2, 3, zero, zero), // overlapping, all zero: left out
            (1, 3, zero, l),    // 3 apart, no force: left out as apart
        ];
        let mut c = Contacts::default();
        c.force.start();
        c.branch.start();
        for (id1, id2, force, branch) in rows {
            c.id1.push(id1);
            c.partner.push(Partner::Particle(id2));
            c.force.push(force);
            c.branch.push(branch);
        }
        assert_eq!(leave_out_untouching(&snap, &index, &mut c), [1, 2]);
        assert_eq!(c.id1, [1, 2]);
        assert_eq!(c.force.get().unwrap(), [zero, f]);
    }
}
