//! The LAMMPS/LIGGGHTS text `dump custom` particle reader.

use super::dump_header::{read_header, DumpHeader, DumpKind};
use super::text::{
    column_start, float_at, int_at, next_row, parse_rows, take_front, take_front_mut, token_end,
    u32_at, uint_at, RowError,
};
use crate::chunk_pipeline::{ChunkPipeline, RowSlices, RowTable};
use crate::error::{ErrorKind, ReadError};
use crate::read_options::ReadOptions;
use crate::reader::{ColumnInfo, ParticleReader};
use crate::source::{LineReader, Source};
use granavg_model::{Dimension, Particles, SimBox, Snapshot, Vector};
use rayon::prelude::*;
use std::path::Path;

/// How a position column is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Coord {
    /// `x`: inside the box for periodic axes.
    Wrapped,
    /// `xu`.
    Unwrapped,
    /// `xs`: fractional, wrapped.
    Scaled,
    /// `xsu`.
    ScaledUnwrapped,
}

impl Coord {
    fn unwrapped(self) -> bool {
        matches!(self, Coord::Unwrapped | Coord::ScaledUnwrapped)
    }
    fn scaled(self) -> bool {
        matches!(self, Coord::Scaled | Coord::ScaledUnwrapped)
    }
}

/// What a column fills.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Id,
    Type,
    Pos(usize),
    Vel(usize),
    Omega(usize),
    Force(usize),
    Torque(usize),
    Radius,
    Diameter,
    Mass,
    /// LIGGGHTS' per-atom `density`, where no `mass` column is: parsed into the masses and
    /// made masses as LIGGGHTS makes them ([`crate::reader::sphere_mass`]).
    Density,
    Image(usize),
    Ignore,
}

/// The meaning of every column, decided once per distinct ATOMS line.
#[derive(Debug, Clone, Default)]
struct Plan {
    targets: Vec<Target>,
    coord: Option<Coord>,
    has: Has,
    columns: Vec<ColumnInfo>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Has {
    kind: bool,
    radius: bool,
    mass: bool,
    vel: bool,
    omega: bool,
    force: bool,
    torque: bool,
    image: bool,
}

const AXES: [&str; 3] = ["x", "y", "z"];

type MakeTarget = fn(usize) -> Target;

fn vector_of(name: &str) -> Option<(&'static str, usize, MakeTarget)> {
    let groups: [(&[&str; 3], &'static str, MakeTarget); 5] = [
        (&["vx", "vy", "vz"], "velocity", Target::Vel),
        (
            &["omegax", "omegay", "omegaz"],
            "angular velocity",
            Target::Omega,
        ),
        (&["fx", "fy", "fz"], "force", Target::Force),
        (&["tqx", "tqy", "tqz"], "torque", Target::Torque),
        (&["ix", "iy", "iz"], "image flag", Target::Image),
    ];
    for (names, what, t) in groups {
        if let Some(k) = names.iter().position(|n| *n == name) {
            return Some((what, k, t));
        }
    }
    None
}

impl Plan {
    /// The plan for the columns `cols`; `skip_loads`: force and torque columns are
    /// skipped unparsed ([`ReadOptions::skip_particle_loads`]).
    fn new(cols: &[String], path: &Path, line: u64, skip_loads: bool) -> Result<Plan, ReadError> {
        let err = |m: String| ReadError::at_line(path, line, m);
        // The position columns: unwrapped ones win over wrapped (then image flags are
        // redundant), unscaled over scaled.
        let coord_of = |c: Coord| -> [&'static str; 3] {
            match c {
                Coord::Wrapped => ["x", "y", "z"],
                Coord::Unwrapped => ["xu", "yu", "zu"],
                Coord::Scaled => ["xs", "ys", "zs"],
                Coord::ScaledUnwrapped => ["xsu", "ysu", "zsu"],
            }
        };
        let has_all = |c: Coord| coord_of(c).iter().all(|n| cols.iter().any(|x| x == n));
        let coord = [
            Coord::Unwrapped,
            Coord::ScaledUnwrapped,
            Coord::Wrapped,
            Coord::Scaled,
        ]
        .into_iter()
        .find(|&c| has_all(c));
        let Some(coord) = coord else {
            return Err(err(
                "ITEM: ATOMS has no complete set of position columns (need x y z, xu yu zu, xs ys zs or xsu ysu zsu)".into(),
            ));
        };
        let pos_names = coord_of(coord);
        let mut plan = Plan {
            coord: Some(coord),
            ..Default::default()
        };
        let mut seen: Vec<Target> = Vec::new();
        let image_all = ["ix", "iy", "iz"]
            .iter()
            .all(|n| cols.iter().any(|x| x == n));
        let radius_col = cols.iter().any(|c| c == "radius");
        let mass_col = cols.iter().any(|c| c == "mass");
        let size_col = radius_col || cols.iter().any(|c| c == "diameter");
        for (j, name) in cols.iter().enumerate() {
            let (t, meaning) = if name == "id" {
                (Target::Id, "particle id".to_string())
            } else if name == "type" {
                (Target::Type, "particle type".to_string())
            } else if let Some(k) = pos_names.iter().position(|n| n == name) {
                let how = match coord {
                    Coord::Wrapped if image_all && !coord.unwrapped() => {
                        "wrapped; unwrapped with ix iy iz"
                    }
                    Coord::Wrapped => "as written",
                    Coord::Unwrapped => "unwrapped",
                    Coord::Scaled if image_all => "scaled; unwrapped with ix iy iz",
                    Coord::Scaled => "scaled",
                    Coord::ScaledUnwrapped => "scaled, unwrapped",
                };
                (Target::Pos(k), format!("position {} ({how})", AXES[k]))
            } else if name == "radius" {
                (Target::Radius, "radius".into())
            } else if name == "diameter" && !radius_col {
                (Target::Diameter, "radius (diameter / 2)".into())
            } else if name == "mass" {
                (Target::Mass, "mass".into())
            } else if name == "density" && !mass_col && size_col {
                // Acceptance probe 15: ignored, with `--density` as the cure offered, a
                // mixture of two materials got one density (ρ 0.61–0.85 of the truth).
                (
                    Target::Density,
                    "density (mass = 4/3 pi r^3 density, as LIGGGHTS sets it)".into(),
                )
            } else if name == "density" {
                let why = if mass_col {
                    "mass column used"
                } else {
                    "no radius or diameter to make masses of"
                };
                (Target::Ignore, format!("ignored (density; {why})"))
            } else if let Some((what, k, t)) = vector_of(name) {
                if what == "image flag" && !image_all {
                    (
                        Target::Ignore,
                        "ignored (image flag; incomplete set)".to_string(),
                    )
                } else if what == "image flag" && coord.unwrapped() {
                    (
                        t(k),
                        format!(
                            "image flag {} (kept; positions are unwrapped already)",
                            AXES[k]
                        ),
                    )
                } else {
                    (t(k), format!("{what} {}", AXES[k]))
                }
            } else if [
                "x", "y", "z", "xu", "yu", "zu", "xs", "ys", "zs", "xsu", "ysu", "zsu",
            ]
            .contains(&name.as_str())
            {
                (
                    Target::Ignore,
                    format!(
                        "ignored (positions taken from {} {} {})",
                        pos_names[0], pos_names[1], pos_names[2]
                    ),
                )
            } else if name == "diameter" {
                (Target::Ignore, "ignored (radius column used)".into())
            } else {
                (Target::Ignore, "ignored".into())
            };
            if t != Target::Ignore {
                if seen.contains(&t) {
                    return Err(err(format!("ITEM: ATOMS names column `{name}` twice")));
                }
                seen.push(t);
            }
            plan.targets.push(t);
            plan.columns
                .push(ColumnInfo::new(j + 1, name.clone(), meaning));
        }
        if !seen.contains(&Target::Id) {
            return Err(err("ITEM: ATOMS has no `id` column".into()));
        }
        let all = |f: fn(usize) -> Target| (0..3).all(|k| seen.contains(&f(k)));
        let any = |f: fn(usize) -> Target| (0..3).any(|k| seen.contains(&f(k)));
        for (f, what) in [
            (Target::Vel as fn(usize) -> Target, "vx vy vz"),
            (Target::Omega, "omegax omegay omegaz"),
            (Target::Force, "fx fy fz"),
            (Target::Torque, "tqx tqy tqz"),
        ] {
            if any(f) && !all(f) {
                return Err(err(format!(
                    "ITEM: ATOMS has only some of {what}: give all three"
                )));
            }
        }
        plan.has = Has {
            kind: seen.contains(&Target::Type),
            radius: seen.contains(&Target::Radius) || seen.contains(&Target::Diameter),
            mass: seen.contains(&Target::Mass) || seen.contains(&Target::Density),
            vel: all(Target::Vel),
            omega: all(Target::Omega),
            force: all(Target::Force) && !skip_loads,
            torque: all(Target::Torque) && !skip_loads,
            image: all(Target::Image),
        };
        if skip_loads {
            for (t, c) in plan.targets.iter_mut().zip(&mut plan.columns) {
                if matches!(t, Target::Force(_) | Target::Torque(_)) {
                    *t = Target::Ignore;
                    c.meaning = format!("skipped ({}: not used here)", c.meaning);
                }
            }
        }
        Ok(plan)
    }
}

/// Mutable views of the rows of one chunk.
struct Rows<'a> {
    id: &'a mut [u64],
    pos: &'a mut [Vector],
    kind: Option<&'a mut [u32]>,
    radius: Option<&'a mut [f64]>,
    mass: Option<&'a mut [f64]>,
    vel: Option<&'a mut [Vector]>,
    omega: Option<&'a mut [Vector]>,
    force: Option<&'a mut [Vector]>,
    torque: Option<&'a mut [Vector]>,
    image: Option<&'a mut [[i32; 3]]>,
}

/// The particle columns a plan fills.
struct ParticleTable<'s> {
    p: &'s mut Particles,
    has: Has,
}

impl RowTable for ParticleTable<'_> {
    type Rows<'a>
        = Rows<'a>
    where
        Self: 'a;

    fn grow(&mut self, n: usize) {
        fn grow<T: Clone>(c: &mut granavg_model::Column<T>, n: usize, zero: T) {
            if c.is_present() {
                c.buffer_mut().resize(n, zero);
            }
        }
        let p = &mut *self.p;
        p.id.resize(n, 0);
        p.position.resize(n, Vector::zeros());
        grow(&mut p.kind, n, 0);
        grow(&mut p.radius, n, 0.0);
        grow(&mut p.mass, n, 0.0);
        grow(&mut p.velocity, n, Vector::zeros());
        grow(&mut p.omega, n, Vector::zeros());
        grow(&mut p.force, n, Vector::zeros());
        grow(&mut p.torque, n, Vector::zeros());
        grow(&mut p.image, n, [0; 3]);
        debug_assert!(!self.has.kind || p.kind.is_present());
    }

    fn rows_from(&mut self, from: usize) -> Rows<'_> {
        let p = &mut *self.p;
        Rows {
            id: &mut p.id[from..],
            pos: &mut p.position[from..],
            kind: p.kind.get_mut().map(|s| &mut s[from..]),
            radius: p.radius.get_mut().map(|s| &mut s[from..]),
            mass: p.mass.get_mut().map(|s| &mut s[from..]),
            vel: p.velocity.get_mut().map(|s| &mut s[from..]),
            omega: p.omega.get_mut().map(|s| &mut s[from..]),
            force: p.force.get_mut().map(|s| &mut s[from..]),
            torque: p.torque.get_mut().map(|s| &mut s[from..]),
            image: p.image.get_mut().map(|s| &mut s[from..]),
        }
    }

    type Plan = [Target];

    fn parse(plan: &[Target], text: &[u8], rows: &mut Rows<'_>) -> Result<(), (usize, RowError)> {
        parse_chunk(text, plan, rows)
    }
}

impl<'a> RowSlices for Rows<'a> {
    fn take_front(&mut self, n: usize) -> Rows<'a> {
        Rows {
            id: take_front_mut(&mut self.id, n),
            pos: take_front_mut(&mut self.pos, n),
            kind: take_front(&mut self.kind, n),
            radius: take_front(&mut self.radius, n),
            mass: take_front(&mut self.mass, n),
            vel: take_front(&mut self.vel, n),
            omega: take_front(&mut self.omega, n),
            force: take_front(&mut self.force, n),
            torque: take_front(&mut self.torque, n),
            image: take_front(&mut self.image, n),
        }
    }
}

#[inline]
fn set(v: &mut Option<&mut [Vector]>, i: usize, k: usize, x: f64) {
    if let Some(s) = v {
        s[i][k] = x;
    }
}

/// Parses the rows of one chunk; on error returns the 0-based row within the chunk.
fn parse_chunk(text: &[u8], targets: &[Target], rows: &mut Rows) -> Result<(), (usize, RowError)> {
    parse_rows(text, rows.id.len(), |text, p, i| {
        parse_row(text, p, i, targets, rows)
    })?;
    // A density column's values become masses once the row's radius is known too.
    if targets.contains(&Target::Density) {
        if let (Some(m), Some(r)) = (&mut rows.mass, &rows.radius) {
            for (m, r) in m.iter_mut().zip(r.iter()) {
                *m = crate::reader::sphere_mass(*r, *m);
            }
        }
    }
    Ok(())
}

/// Parses the row at `start` of `line` (the chunk's text) into row `i`; returns the start
/// of the next row.
#[inline(always)]
fn parse_row(
    line: &[u8],
    start: usize,
    i: usize,
    targets: &[Target],
    rows: &mut Rows,
) -> Result<usize, RowError> {
    let ncol = targets.len();
    let mut p = start;
    for (j, &t) in targets.iter().enumerate() {
        p = column_start(line, p, j, ncol)?;
        p = match t {
            Target::Ignore => token_end(line, p),
            Target::Id => {
                let (v, e) = uint_at(line, p, j)?;
                rows.id[i] = v;
                e
            }
            Target::Type => {
                let (v, e) = u32_at(line, p, j)?;
                if let Some(s) = &mut rows.kind {
                    s[i] = v;
                }
                e
            }
            Target::Image(k) => {
                let (v, e) = int_at(line, p, j)?;
                if let Some(s) = &mut rows.image {
                    s[i][k] = v;
                }
                e
            }
            _ => {
                let (v, e) = float_at(line, p, j)?;
                match t {
                    Target::Pos(k) => rows.pos[i][k] = v,
                    Target::Vel(k) => set(&mut rows.vel, i, k, v),
                    Target::Omega(k) => set(&mut rows.omega, i, k, v),
                    Target::Force(k) => set(&mut rows.force, i, k, v),
                    Target::Torque(k) => set(&mut rows.torque, i, k, v),
                    Target::Radius => {
                        if let Some(s) = &mut rows.radius {
                            s[i] = v;
                        }
                    }
                    Target::Diameter => {
                        if let Some(s) = &mut rows.radius {
                            s[i] = 0.5 * v;
                        }
                    }
                    Target::Mass | Target::Density => {
                        if let Some(s) = &mut rows.mass {
                            s[i] = v;
                        }
                    }
                    _ => {}
                }
                e
            }
        };
    }
    next_row(line, p, ncol)
}

/// Turns a row error into a one-line message naming the column.
pub(crate) fn row_message(e: &RowError, names: &[String], what: &str) -> String {
    let name = |c: usize| names.get(c).map_or("?", String::as_str);
    match e {
        RowError::Short { found, expected } => format!(
            "row has {found} values, expected {expected} ({})",
            names.join(" ")
        ),
        RowError::Long { expected } => format!(
            "row has more than {expected} values ({})",
            names.join(" ")
        ),
        RowError::Bad { col, token, integer } => format!(
            "column {} ({}) holds `{token}`, expected {}",
            col + 1,
            name(*col),
            if *integer { "an integer" } else { "a number" }
        ),
        RowError::NonFinite { col, token } => format!(
            "column {} ({}) holds `{token}`, expected a finite number (NaN and infinity are not data)",
            col + 1,
            name(*col)
        ),
        RowError::Rounded { col, token } => format!(
            "column {} ({}) holds `{token}`, an integer rounded to fewer digits than it has (as %g writes ids above 999999): which one it was is lost; write the dump with full precision (dump_modify format, e.g. %.17g for dump local)",
            col + 1,
            name(*col)
        ),
        RowError::Item => format!("a new ITEM begins where {what} rows were expected: the snapshot has fewer rows than its header says"),
    }
}

/// Reads a text `dump custom` file snapshot by snapshot.
pub struct DumpCustomReader {
    lines: LineReader,
    header: DumpHeader,
    plan: Plan,
    plan_raw: Vec<u8>,
    pipeline: ChunkPipeline,
    opts: ReadOptions,
    perm: Vec<usize>,
    /// Said once: `--periodic` replacing the periodicity the file's box declares.
    notes: Vec<String>,
}

impl DumpCustomReader {
    /// Reads `source`.
    pub fn new(source: Source, opts: &ReadOptions) -> DumpCustomReader {
        DumpCustomReader {
            lines: LineReader::new(source),
            header: DumpHeader::default(),
            plan: Plan::default(),
            plan_raw: Vec::new(),
            pipeline: ChunkPipeline::default(),
            opts: opts.clone(),
            perm: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// The header of the last snapshot (units, box line, ...).
    pub fn header(&self) -> &DumpHeader {
        &self.header
    }

    /// The format's opener.
    pub fn open(source: Source, opts: &ReadOptions) -> Result<Box<dyn ParticleReader>, ReadError> {
        Ok(Box::new(Self::new(source, opts)))
    }

    fn fill(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        if !read_header(&mut self.lines, DumpKind::Atoms, &mut self.header)? {
            return Ok(false);
        }
        let h = &self.header;
        if self.plan_raw != h.columns_raw || self.plan.targets.is_empty() {
            self.plan = Plan::new(
                &h.columns,
                self.lines.path(),
                h.columns_line,
                self.opts.skip_particle_loads,
            )?;
            self.plan_raw.clone_from(&h.columns_raw);
        }
        snap.timestep = h.timestep;
        snap.time = h.time;
        snap.sim_box = h.sim_box.clone();
        if let Some(p) = self.opts.periodic {
            // The contract's `--periodic` is for files that do not say; a LAMMPS box does, so
            // replacing it is the user's choice, and said (ν changes where particles cross).
            let own = h.sim_box.periodic();
            if own != p && self.notes.is_empty() {
                let axes = |a: [bool; 3]| match SimBox::axis_letters(a) {
                    s if s.is_empty() => "none".to_string(),
                    s => s,
                };
                self.notes.push(format!(
                    "{}: --periodic makes {} the periodic axes where the file's BOX BOUNDS say {} (periodic: {})",
                    self.lines.path().display(),
                    axes(p),
                    h.sim_box.boundary_flags(),
                    axes(own)
                ));
            }
            snap.sim_box.set_periodic(p);
        }
        let first_row = self.lines.line() + 1;
        let count = h.count;
        let has = self.plan.has;
        let p = &mut snap.particles;
        p.id.clear();
        p.position.clear();
        fn prep<T>(c: &mut granavg_model::Column<T>, on: bool) {
            if on {
                c.start();
            } else {
                c.set_absent();
            }
        }
        prep(&mut p.kind, has.kind);
        prep(&mut p.radius, has.radius);
        prep(&mut p.mass, has.mass);
        prep(&mut p.velocity, has.vel);
        prep(&mut p.omega, has.omega);
        prep(&mut p.force, has.force);
        prep(&mut p.torque, has.torque);
        prep(&mut p.image, has.image);
        p.fixed.set_absent();
        // The rows grow with the data the file holds, never from the header's count alone.
        let targets = &self.plan.targets;
        let min_row_bytes = 2 * targets.len();
        let out = self.pipeline.read(
            &mut self.lines,
            count,
            min_row_bytes,
            &mut ParticleTable { p, has },
            targets.as_slice(),
        )?;
        if out.lines < count {
            return Err(h.truncated(&self.lines, out.lines));
        }
        if let Some((row, e)) = out.error {
            return Err(ReadError::at_line(
                self.lines.path(),
                first_row + row,
                row_message(&e, &self.header.columns, "ATOMS"),
            ));
        }
        self.finish(snap, first_row)?;
        Ok(true)
    }

    /// Positions in model form, dimension, sort by id, duplicate check.
    fn finish(&mut self, snap: &mut Snapshot, first_row: u64) -> Result<(), ReadError> {
        let coord = self.plan.coord.unwrap_or(Coord::Wrapped);
        let b = snap.sim_box.clone();
        let p = &mut snap.particles;
        let flat_scaled = self.opts.dimension.is_none()
            && coord.scaled()
            && flat_to_printed_digits(p.position.as_slice(), &b)
            && p.velocity.get().none_or_all(|v| v.z == 0.0);
        if coord.scaled() {
            p.position
                .par_iter_mut()
                .for_each(|x| *x = b.from_fractional(x));
        }
        if !coord.unwrapped() {
            if let Some(img) = p.image.get() {
                let cell = b.cell();
                p.position
                    .par_iter_mut()
                    .zip(img.par_iter())
                    .for_each(|(x, i)| {
                        *x += cell * Vector::new(i[0] as f64, i[1] as f64, i[2] as f64);
                    });
            }
        }
        if flat_scaled {
            p.position.par_iter_mut().for_each(|x| x.z = 0.0);
        }
        snap.dimension = match self.opts.dimension {
            Some(d) => d,
            None => {
                let flat = p.position.par_iter().all(|x| x.z == 0.0)
                    && p.velocity.get().none_or_all(|v| v.z == 0.0);
                if flat && !p.is_empty() {
                    Dimension::Two
                } else {
                    Dimension::Three
                }
            }
        };
        let moved = p.sort_by_id(&mut self.perm);
        if let Some(w) = p.id.windows(2).position(|w| w[0] == w[1]) {
            let id = p.id[w];
            // The file rows of this id: those the sort brought together, in file order.
            let mut rows: Vec<usize> = (w..p.id.len())
                .take_while(|&k| p.id[k] == id)
                .map(|k| if moved { self.perm[k] } else { k })
                .collect();
            rows.sort_unstable();
            return Err(ReadError::at_line(
                self.lines.path(),
                first_row + rows[1] as u64,
                format!(
                    "duplicate particle id {id} in TIMESTEP {} (first at line {})",
                    snap.timestep,
                    first_row + rows[0] as u64
                ),
            )
            .with_kind(ErrorKind::Inconsistent));
        }
        Ok(())
    }
}

/// Whether scaled positions (`xs ys zs`, not yet mapped) put every particle at z = 0 to the
/// digits the file prints: every zs the same value zs₀, and zlo + zs₀ L_z no further from 0
/// than half a unit in the sixth significant digit of zs₀ (LAMMPS' default `%g`) times L_z.
/// A 2D run has z = 0 for every atom, so zs = −zlo/L_z; with a z range not symmetric about 0
/// that is not exact in six digits, and z came out as 1e-9 instead of 0: the run was taken
/// as 3D, disks as spheres (ν 0.447 for 0.867, σ_xx 13 706 for 41.1: an acceptance probe).
/// More digits (`%.17g`) only make the bound tighter than the value needs.
fn flat_to_printed_digits(scaled: &[Vector], b: &SimBox) -> bool {
    let Some(zs0) = scaled.first().map(|x| x.z) else {
        return false;
    };
    if zs0 == 0.0 || !scaled.par_iter().all(|x| x.z == zs0) {
        return false;
    }
    let lz = b.hi.z - b.lo.z;
    let z0 = b.lo.z + zs0 * lz;
    let half_digit = 0.5 * 10f64.powi(zs0.abs().log10().floor() as i32 - 5);
    z0.abs() <= half_digit * lz.abs() * (1.0 + 1e-9)
}

trait AllOrNone<T> {
    fn none_or_all(self, f: impl Fn(&T) -> bool + Sync + Send) -> bool;
}

impl<T: Sync> AllOrNone<T> for Option<&[T]> {
    fn none_or_all(self, f: impl Fn(&T) -> bool + Sync + Send) -> bool {
        match self {
            None => true,
            Some(s) => s.par_iter().all(f),
        }
    }
}

impl ParticleReader for DumpCustomReader {
    fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        self.fill(snap)
    }
    fn path(&self) -> &Path {
        self.lines.path()
    }
    fn snapshot_line(&self) -> u64 {
        self.header.start_line
    }
    fn columns(&self) -> &[ColumnInfo] {
        &self.plan.columns
    }
    fn format(&self) -> &'static str {
        super::DUMP_CUSTOM.name
    }
    fn notes(&self) -> &[String] {
        &self.notes
    }
    fn recycle(&mut self, source: Source) -> Option<Source> {
        // Everything `new` sets, except the buffers (`block`, `perm`, the line buffer).
        self.lines.restart(source);
        self.header = DumpHeader::default();
        self.plan = Plan::default();
        self.plan_raw.clear();
        None
    }
}
