//! The `dump local` contact reader: LIGGGHTS `compute pair/gran/local` and
//! `wall/gran/local`, LAMMPS `compute pair/local` + `property/local`.

use super::dump_custom::row_message;
use super::dump_header::{read_header, DumpHeader, DumpKind};
use super::text::{
    column_start, float_at, next_row, parse_rows, take_front, take_front_mut, token_end, u32_at,
    uint_at, RowError,
};
use crate::chunk_pipeline::{ChunkPipeline, RowSlices, RowTable};
use crate::contact_layout::{
    ContactField, ContactFields, ContactLayout, HISTORY_ROLLING_SPRING, HISTORY_TANGENTIAL,
    INFERRED_KEYWORDS, LIGGGHTS_KEYWORDS,
};
use crate::error::{ErrorKind, ReadError};
use crate::read_options::ReadOptions;
use crate::reader::{ColumnInfo, ContactReader, ContactSnapshot};
use crate::source::{LineReader, Source};
use granavg_model::{Contacts, Partner, Snapshot, Vector};
use std::path::Path;

/// What a column fills.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Id1,
    Id2,
    Periodic,
    Vec(usize, usize),
    Scalar(usize),
    /// Component `k` of x1 − x2 into the branch column, from whichever of pos1 and pos2
    /// comes first in the row: stored as it is.
    BranchFirst(usize),
    /// ... then pos2 second: subtracted, `b = b − x2`.
    BranchLessPos2(usize),
    /// ... or pos1 second: `b = x1 − b`.
    BranchPos1Less(usize),
    Ignore,
}

/// Vector fields in the order of [`vector_columns`].
const VECTORS: [ContactField; 11] = [
    ContactField::Pos1,
    ContactField::Pos2,
    ContactField::Vel1,
    ContactField::Vel2,
    ContactField::Force,
    ContactField::Fn,
    ContactField::Ft,
    ContactField::Torque,
    ContactField::History,
    ContactField::Cp,
    ContactField::Branch,
];
const SCALARS: [ContactField; 2] = [ContactField::Area, ContactField::Delta];

/// The fields this reader uses itself, read whatever the caller asks for: the ids; the
/// positions (the branch vector, a wall's contact point); forces and overlap (to confirm an
/// inferred layout); the contact point (to tell an inferred wall file from a pair file).
const READER_USES: ContactFields = ContactFields::of(&[
    ContactField::Id1,
    ContactField::Id2,
    ContactField::Pos1,
    ContactField::Pos2,
    ContactField::Force,
    ContactField::Fn,
    ContactField::Ft,
    ContactField::Delta,
    ContactField::Cp,
]);

/// The parts of the force, which [`ReadOptions::force_parts_for_total_only`] may leave out.
const FORCE_PARTS: ContactFields = ContactFields::of(&[ContactField::Fn, ContactField::Ft]);

/// Both positions, which a caller that wants only the branch vector from them does not get.
const POSITIONS: ContactFields = ContactFields::of(&[ContactField::Pos1, ContactField::Pos2]);

/// Where the vector columns are in [`VECTORS`].
const fn vector_index(f: ContactField) -> usize {
    let mut k = 0;
    while k < VECTORS.len() {
        if VECTORS[k] as u32 == f as u32 {
            return k;
        }
        k += 1;
    }
    panic!("not a vector field")
}
const BRANCH: usize = vector_index(ContactField::Branch);

fn vector_columns(c: &mut Contacts) -> [&mut granavg_model::Column<Vector>; 11] {
    [
        &mut c.pos1,
        &mut c.pos2,
        &mut c.vel1,
        &mut c.vel2,
        &mut c.force,
        &mut c.force_normal,
        &mut c.force_tangential,
        &mut c.torque,
        &mut c.history,
        &mut c.contact_point,
        &mut c.branch,
    ]
}

struct Rows<'a> {
    id1: &'a mut [u64],
    partner: &'a mut [Partner],
    vecs: [Option<&'a mut [Vector]>; 11],
    scalars: [Option<&'a mut [f64]>; 2],
    periodic: Option<&'a mut [bool]>,
}

/// The contact columns a layout fills.
struct ContactTable<'s> {
    c: &'s mut Contacts,
}

/// What parsing a row needs: what each column fills, and whether partners are walls.
struct RowPlan {
    targets: Vec<Target>,
    wall: bool,
}

impl RowTable for ContactTable<'_> {
    type Rows<'a>
        = Rows<'a>
    where
        Self: 'a;
    type Plan = RowPlan;

    fn grow(&mut self, n: usize) {
        let c = &mut *self.c;
        c.id1.resize(n, 0);
        c.partner.resize(n, Partner::Wall(0));
        for col in vector_columns(c) {
            if col.is_present() {
                col.buffer_mut().resize(n, Vector::zeros());
            }
        }
        for col in [&mut c.area, &mut c.overlap] {
            if col.is_present() {
                col.buffer_mut().resize(n, 0.0);
            }
        }
        if c.periodic.is_present() {
            c.periodic.buffer_mut().resize(n, false);
        }
    }

    fn rows_from(&mut self, from: usize) -> Rows<'_> {
        let mut rows = all_rows(self.c);
        rows.take_front(from);
        rows
    }

    fn parse(plan: &RowPlan, text: &[u8], rows: &mut Rows<'_>) -> Result<(), (usize, RowError)> {
        parse_chunk(text, &plan.targets, plan.wall, rows)
    }
}

/// Views of every row of every column in use.
fn all_rows(c: &mut Contacts) -> Rows<'_> {
    Rows {
        id1: &mut c.id1,
        partner: &mut c.partner,
        vecs: [
            c.pos1.get_mut(),
            c.pos2.get_mut(),
            c.vel1.get_mut(),
            c.vel2.get_mut(),
            c.force.get_mut(),
            c.force_normal.get_mut(),
            c.force_tangential.get_mut(),
            c.torque.get_mut(),
            c.history.get_mut(),
            c.contact_point.get_mut(),
            c.branch.get_mut(),
        ],
        scalars: [c.area.get_mut(), c.overlap.get_mut()],
        periodic: c.periodic.get_mut(),
    }
}

impl<'a> RowSlices for Rows<'a> {
    fn take_front(&mut self, n: usize) -> Rows<'a> {
        Rows {
            id1: take_front_mut(&mut self.id1, n),
            partner: take_front_mut(&mut self.partner, n),
            vecs: std::array::from_fn(|k| take_front(&mut self.vecs[k], n)),
            scalars: std::array::from_fn(|k| take_front(&mut self.scalars[k], n)),
            periodic: take_front(&mut self.periodic, n),
        }
    }
}

fn parse_chunk(
    text: &[u8],
    targets: &[Target],
    wall: bool,
    rows: &mut Rows,
) -> Result<(), (usize, RowError)> {
    parse_rows(text, rows.id1.len(), |text, p, i| {
        parse_row(text, p, i, targets, wall, rows)
    })
}

/// Parses the row at `start` of `line` (the chunk's text) into row `i`; returns the start of the next row.
#[inline(always)]
fn parse_row(
    line: &[u8],
    start: usize,
    i: usize,
    targets: &[Target],
    wall: bool,
    rows: &mut Rows,
) -> Result<usize, RowError> {
    let ncol = targets.len();
    let mut p = start;
    for (j, &t) in targets.iter().enumerate() {
        p = column_start(line, p, j, ncol)?;
        p = match t {
            Target::Ignore => token_end(line, p),
            Target::Id1 => {
                let (v, e) = uint_at(line, p, j)?;
                rows.id1[i] = v;
                e
            }
            Target::Id2 if wall => {
                let (v, e) = u32_at(line, p, j)?;
                rows.partner[i] = Partner::Wall(v);
                e
            }
            Target::Id2 => {
                let (v, e) = uint_at(line, p, j)?;
                rows.partner[i] = Partner::Particle(v);
                e
            }
            Target::Periodic => {
                let (v, e) = float_at(line, p, j)?;
                if let Some(s) = &mut rows.periodic {
                    s[i] = v != 0.0;
                }
                e
            }
            Target::Vec(f, k) => {
                let (v, e) = float_at(line, p, j)?;
                if let Some(s) = &mut rows.vecs[f] {
                    s[i][k] = v;
                }
                e
            }
            Target::Scalar(f) => {
                let (v, e) = float_at(line, p, j)?;
                if let Some(s) = &mut rows.scalars[f] {
                    s[i] = v;
                }
                e
            }
            Target::BranchFirst(k) | Target::BranchLessPos2(k) | Target::BranchPos1Less(k) => {
                let (v, e) = float_at(line, p, j)?;
                if let Some(s) = &mut rows.vecs[BRANCH] {
                    let b = &mut s[i][k];
                    *b = match t {
                        Target::BranchFirst(_) => v,
                        Target::BranchLessPos2(_) => *b - v,
                        _ => v - *b,
                    };
                }
                e
            }
        };
    }
    next_row(line, p, ncol)
}

/// How the layout was decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Provenance {
    /// From an option or the input script.
    Given,
    /// Inferred from the column count; confirmed numerically by `attach`.
    Inferred,
}

/// Reads a `dump local` file of contacts snapshot by snapshot.
pub struct DumpLocalReader {
    lines: LineReader,
    header: DumpHeader,
    opts: ReadOptions,
    wall: bool,
    layout: ContactLayout,
    /// The fields the caller and the reader use: the caller's and [`READER_USES`].
    read: ContactFields,
    /// The fields that get a column for the current layout: those of the layout in `read`,
    /// less the force parts where [`ReadOptions::force_parts_for_total_only`] lets them go,
    /// less the positions where they become the branch vector, and then with the branch.
    filled: ContactFields,
    /// Whether the rows' x1 − x2 goes into the branch column instead of both positions
    /// (see [`DumpLocalReader::install`]).
    branch_from_positions: bool,
    row: RowPlan,
    columns: Vec<ColumnInfo>,
    plan_raw: Vec<u8>,
    provenance: Provenance,
    confirmed: bool,
    /// Whether a snapshot with contacts has shown an inferred layout to be that of pairs.
    told_apart: bool,
    block: Vec<u8>,
    pipeline: ChunkPipeline,
}

impl DumpLocalReader {
    /// Reads `source`; `wall` for a file given as wall contacts.
    pub fn new(source: Source, opts: &ReadOptions, wall: bool) -> DumpLocalReader {
        let read = opts.contact_fields.with(READER_USES);
        DumpLocalReader {
            lines: LineReader::new(source),
            header: DumpHeader::default(),
            opts: opts.clone(),
            wall,
            layout: ContactLayout::default(),
            read,
            filled: read,
            branch_from_positions: false,
            row: RowPlan {
                targets: Vec::new(),
                wall,
            },
            columns: Vec::new(),
            plan_raw: Vec::new(),
            provenance: Provenance::Given,
            confirmed: false,
            told_apart: false,
            block: Vec::new(),
            pipeline: ChunkPipeline::default(),
        }
    }

    /// The format's opener.
    pub fn open(
        source: Source,
        opts: &ReadOptions,
        wall: bool,
    ) -> Result<Box<dyn ContactReader>, ReadError> {
        Ok(Box::new(Self::new(source, opts, wall)))
    }

    /// The layout in use (after the first snapshot).
    pub fn layout(&self) -> &ContactLayout {
        &self.layout
    }

    fn plan(&mut self) -> Result<(), ReadError> {
        let h = &self.header;
        let path = self.lines.path();
        let at = |m: String| ReadError::at_line(path, h.columns_line, m);
        let given = self
            .opts
            .contact_layout(&h.columns, self.wall)
            .map_err(|e| at(e.0).with_kind(ErrorKind::Ambiguous))?;
        let (layout, prov) = match given {
            Some(l) => (l, Provenance::Given),
            None => match infer(&h.columns, self.wall) {
                Some(l) => (l, Provenance::Inferred),
                None => {
                    // With the script given, its computes named no column of this header
                    // (a LAMMPS `dump_modify colname` renames them): saying "give
                    // --input-script" again would not help.
                    let hint = match &self.opts.input_script {
                        Some(s) => format!(
                            "the input script {} names none of them (the dump's columns are not c_ID[k] of its computes, as after `dump_modify colname`): give --contact-columns, or --liggghts-keywords",
                            s.path.display()
                        ),
                        None => "give --liggghts-keywords (the keywords of compute pair/gran/local), --input-script, or --contact-columns".to_string(),
                    };
                    return Err(at(format!(
                        "cannot tell what the {} columns `{}` mean: {hint}",
                        h.columns.len(),
                        abbreviate(&h.columns)
                    ))
                    .with_kind(ErrorKind::Ambiguous));
                }
            },
        };
        // A layout from keywords must match the file exactly: a different count means the
        // keywords are not the ones the file was written with, except for three more
        // history values, which a rolling spring (rolling_friction epsd/epsd2/epsd3) keeps.
        let spring = layout.width() + HISTORY_ROLLING_SPRING - HISTORY_TANGENTIAL;
        let layout = match layout.with_history_width(HISTORY_ROLLING_SPRING) {
            Some(l) if layout.origin == "--liggghts-keywords" && h.columns.len() == spring => l,
            _ => layout,
        };
        if layout.origin == "--liggghts-keywords" && layout.width() != h.columns.len() {
            return Err(at(format!(
                "--liggghts-keywords give {} columns, the file has {}: the keywords differ from those the file was written with (or the history has another size): give --contact-columns",
                layout.width(),
                h.columns.len()
            ))
            .with_kind(ErrorKind::Ambiguous));
        }
        if layout.width() > h.columns.len() {
            return Err(at(format!(
                "the contact layout from {} needs {} columns, the file has {} (`{}`)",
                layout.origin,
                layout.width(),
                h.columns.len(),
                abbreviate(&h.columns)
            ))
            .with_kind(ErrorKind::Ambiguous));
        }
        if self.wall && !layout.wall && layout.origin.starts_with("--input-script") {
            // Probe 15: a pair file given with --walls was averaged as walls (σ 23–61 % off,
            // the fabric 35–50 %), although the script says what it holds.
            return Err(at(format!(
                "these are the columns of a compute of particle pairs in {} (pair/gran/local or pair/local, not wall/gran/local), but the file was given with --walls: give it with --contacts",
                layout.origin.trim_start_matches("--input-script ")
            ))
            .with_kind(ErrorKind::Inconsistent));
        }
        self.wall |= layout.wall;
        self.install(layout, prov);
        Ok(())
    }

    /// Uses `layout` for the columns of the current header.
    fn install(&mut self, mut layout: ContactLayout, prov: Provenance) {
        let h = &self.header;
        layout.columns.resize(h.columns.len(), None);
        layout.wall = self.wall;
        self.row.wall = self.wall;
        let only_total = self.opts.force_parts_for_total_only
            && prov == Provenance::Given
            && layout.has(ContactField::Force)
            && layout.has(ContactField::Cp);
        let mut read = if only_total {
            self.read.without(FORCE_PARTS)
        } else {
            self.read
        };
        // A caller that wants the branch vector but not the positions (`average`) gets the
        // rows' x1 − x2, which `snapshot_stream::complete` images in place: the same
        // subtraction and image that made the branch from both position columns, without
        // the two columns (two fresh 24-byte vectors per contact) or the pass over them.
        // Only for a given layout of pairs: an inferred one confirms itself with the
        // positions, and a wall file's pos2 is the wall's contact point.
        let from_positions = prov == Provenance::Given
            && !self.wall
            && !self.opts.contact_fields.has(ContactField::Pos1)
            && !self.opts.contact_fields.has(ContactField::Pos2)
            && read.has(ContactField::Branch)
            && !layout.has(ContactField::Branch)
            && layout.has(ContactField::Pos1)
            && layout.has(ContactField::Pos2);
        if from_positions {
            read = read.without(POSITIONS);
        }
        // Which of the two positions comes first in a row, per component.
        let first_pos1 = |k: u8| {
            let at = |f| layout.columns.iter().position(|&m| m == Some((f, k)));
            at(ContactField::Pos1) < at(ContactField::Pos2)
        };
        self.branch_from_positions = from_positions;
        let mut filled = ContactFields::of(&[]);
        for f in ContactField::ALL {
            if layout.has(f) && read.has(f) {
                filled = filled.with(ContactFields::of(&[f]));
            }
        }
        if from_positions {
            filled = filled.with(ContactFields::of(&[ContactField::Branch]));
        }
        self.filled = filled;
        self.row.targets = layout
            .columns
            .iter()
            .map(|m| match *m {
                None => Target::Ignore,
                Some((ContactField::Pos1, k)) if from_positions => match first_pos1(k) {
                    true => Target::BranchFirst(k as usize),
                    false => Target::BranchPos1Less(k as usize),
                },
                Some((ContactField::Pos2, k)) if from_positions => match first_pos1(k) {
                    true => Target::BranchLessPos2(k as usize),
                    false => Target::BranchFirst(k as usize),
                },
                Some((f, _)) if !read.has(f) => Target::Ignore,
                Some((ContactField::Id1, _)) => Target::Id1,
                Some((ContactField::Id2, _)) => Target::Id2,
                Some((ContactField::Periodic, _)) => Target::Periodic,
                Some((f, c)) => match VECTORS.iter().position(|&v| v == f) {
                    Some(k) => Target::Vec(k, c as usize),
                    None => Target::Scalar(SCALARS.iter().position(|&s| s == f).unwrap_or(0)),
                },
            })
            .collect();
        self.columns = layout.describe(&h.columns);
        if prov == Provenance::Inferred {
            for c in &mut self.columns {
                c.meaning.push_str(&format!(" [{}]", layout.origin));
            }
        }
        self.layout = layout;
        self.provenance = prov;
        self.plan_raw.clone_from(&self.header.columns_raw);
    }

    fn fill(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError> {
        frame.clear();
        if !read_header(&mut self.lines, DumpKind::Entries, &mut self.header)? {
            return Ok(false);
        }
        if self.plan_raw != self.header.columns_raw || self.row.targets.is_empty() {
            self.plan()?;
        }
        let h = &self.header;
        frame.path.clear();
        frame.path.push(self.lines.path());
        frame.timestep = h.timestep;
        frame.time = h.time;
        let mut b = h.sim_box.clone();
        if let Some(p) = self.opts.periodic {
            b.set_periodic(p);
        }
        frame.sim_box = Some(b);
        frame.box_line = h.box_line;
        let first_row = self.lines.line() + 1;
        frame.first_row_line = first_row;
        // An inferred layout cannot know a wall file from a pair file by its header: until
        // the rows have told them apart, they are kept whole to be parsed a second time as
        // walls (below); after that they stream through the pipeline.
        if self.provenance == Provenance::Inferred && !self.wall && !self.told_apart {
            self.told_apart = self.header.count > 0 && self.first_row_is_pair()?;
            if !self.told_apart {
                return self.fill_whole(frame, first_row);
            }
        }
        self.parse_rows(frame, first_row, false)?;
        Ok(true)
    }

    /// Parses the snapshot's rows into `frame` through the chunk pipeline: from the file, or
    /// (`from_block`) from the rows already read whole into `block`, which stay there.
    fn parse_rows(
        &mut self,
        frame: &mut ContactSnapshot,
        first_row: u64,
        from_block: bool,
    ) -> Result<(), ReadError> {
        let count = self.header.count;
        prepare_columns(&mut frame.contacts, self.filled, 0);
        frame.branch_unimaged = self.branch_from_positions;
        let min_row_bytes = 2 * self.row.targets.len();
        let mut table = ContactTable {
            c: &mut frame.contacts,
        };
        let out = if from_block {
            let text = Source::from_text(self.lines.path(), self.block.clone());
            let mut block = LineReader::new(text);
            self.pipeline
                .read(&mut block, count, min_row_bytes, &mut table, &self.row)?
        } else {
            self.pipeline
                .read(&mut self.lines, count, min_row_bytes, &mut table, &self.row)?
        };
        if out.lines < count {
            return Err(self.truncated(out.lines));
        }
        if let Some((row, e)) = out.error {
            return Err(ReadError::at_line(
                self.lines.path(),
                first_row + row,
                row_message(&e, &self.header.columns, "ENTRIES"),
            ));
        }
        self.finish_rows(&mut frame.contacts);
        Ok(())
    }

    fn truncated(&self, got: u64) -> ReadError {
        self.header.truncated(&self.lines, got)
    }

    /// The rows of a snapshot read whole, then parsed (an inferred layout, walls unknown).
    fn fill_whole(
        &mut self,
        frame: &mut ContactSnapshot,
        first_row: u64,
    ) -> Result<bool, ReadError> {
        self.block.clear();
        let count = self.header.count;
        let got = self.lines.read_lines_into(count, &mut self.block)?;
        if got < count {
            return Err(self.truncated(got));
        }
        self.parse_rows(frame, first_row, true)?;
        if frame.contacts.is_empty() {
            return Ok(true);
        }
        // LIGGGHTS writes wall/gran/local's contactPoint as zeros, which no pair contact has.
        let zeros = frame
            .contacts
            .contact_point
            .get()
            .is_some_and(|cp| cp.iter().all(|v| *v == Vector::zeros()));
        if zeros {
            if let Some(l) = infer(&self.header.columns, true) {
                self.wall = true;
                self.install(l, Provenance::Inferred);
                self.parse_rows(frame, first_row, true)?;
            }
        }
        self.told_apart = true;
        self.block = Vec::new();
        Ok(true)
    }

    /// Whether the first data row, parsed with the pair layout, has a nonzero contact point,
    /// which LIGGGHTS' wall/gran/local never writes.
    fn first_row_is_pair(&mut self) -> Result<bool, ReadError> {
        let Some(line) = self.lines.peek_line()? else {
            return Ok(false);
        };
        let mut one = Contacts::default();
        prepare_columns(&mut one, self.filled, 1);
        let parsed = ContactTable::parse(&self.row, line, &mut all_rows(&mut one));
        Ok(parsed.is_ok()
            && one
                .contact_point
                .get()
                .is_some_and(|cp| cp[0] != Vector::zeros()))
    }

    /// What every block's rows need after parsing.
    fn finish_rows(&self, c: &mut Contacts) {
        // wall/gran/local writes zeros as contactPoint: the wall point is the contact point.
        if self.wall && !c.contact_point.is_present() {
            if let Some(w) = c.pos2.get() {
                let w = w.to_vec();
                c.contact_point.start().extend(w);
            }
        }
    }
}

/// Empties the columns and sizes those of `filled` to `n` rows (the others absent).
fn prepare_columns(c: &mut Contacts, filled: ContactFields, n: usize) {
    let has = |f| filled.has(f);
    c.id1.clear();
    c.id1.resize(n, 0);
    c.partner.clear();
    c.partner.resize(n, Partner::Wall(0));
    for (col, f) in vector_columns(c).into_iter().zip(VECTORS) {
        if has(f) {
            col.start().resize(n, Vector::zeros());
        } else {
            col.set_absent();
        }
    }
    for (col, f) in [&mut c.area, &mut c.overlap].into_iter().zip(SCALARS) {
        if has(f) {
            col.start().resize(n, 0.0);
        } else {
            col.set_absent();
        }
    }
    if has(ContactField::Periodic) {
        c.periodic.start().resize(n, false);
    } else {
        c.periodic.set_absent();
    }
}

fn abbreviate(cols: &[String]) -> String {
    if cols.len() <= 6 {
        cols.join(" ")
    } else {
        format!("{} {} .. {}", cols[0], cols[1], cols[cols.len() - 1])
    }
}

/// The one layout a header allows without being told: 35 columns `c_ID[1]`..`c_ID[35]`
/// of one compute, which only the full LIGGGHTS keyword list produces, or 38, the same
/// with a rolling spring's three more history values (rolling_friction epsd/epsd2/epsd3).
fn infer(cols: &[String], wall: bool) -> Option<ContactLayout> {
    let inferred = &LIGGGHTS_KEYWORDS[..INFERRED_KEYWORDS];
    let full: usize = inferred.iter().map(|k| k.1).sum();
    let history = match cols.len() {
        n if n == full => HISTORY_TANGENTIAL,
        n if n == full + HISTORY_ROLLING_SPRING - HISTORY_TANGENTIAL => HISTORY_ROLLING_SPRING,
        _ => return None,
    };
    let id = cols.first()?.strip_prefix("c_")?.split_once('[')?.0;
    let all_one_compute = cols
        .iter()
        .enumerate()
        .all(|(k, c)| *c == format!("c_{id}[{}]", k + 1));
    if !all_one_compute {
        return None;
    }
    let kws: Vec<&str> = inferred.iter().map(|k| k.0).collect();
    let mut l = ContactLayout::from_liggghts_keywords_with_history(&kws, wall, history).ok()?;
    l.origin = format!("inferred from {} columns", cols.len());
    Some(l)
}

/// Numerical confirmation of an inferred layout: force = fn + ft, and the overlap agrees
/// with the radii and positions of the particles.
fn confirm(snap: &Snapshot, frame: &ContactSnapshot) -> Result<(), String> {
    let c = &frame.contacts;
    let (Some(f), Some(fnn), Some(ft)) = (
        c.force.get(),
        c.force_normal.get(),
        c.force_tangential.get(),
    ) else {
        return Err("force, fn and ft columns are missing".into());
    };
    for i in 0..c.len() {
        let sum = fnn[i] + ft[i];
        let scale = f[i].norm().max(fnn[i].norm()).max(ft[i].norm());
        if (f[i] - sum).norm() > 1e-4 * scale {
            return Err(format!("row {}: force is not fn + ft", i + 1));
        }
    }
    if let (Some(r), Some(d), Some(p1), Some(p2)) = (
        snap.particles.radius.get(),
        c.overlap.get(),
        c.pos1.get(),
        c.pos2.get(),
    ) {
        let mut index = granavg_model::IdIndex::default();
        if index.rebuild(&snap.particles.id).is_err() {
            return Ok(());
        }
        for i in 0..c.len() {
            let Some(a) = index.get(c.id1[i]) else {
                continue;
            };
            let expect = match c.partner[i] {
                Partner::Particle(id2) => {
                    let Some(b) = index.get(id2) else { continue };
                    r[a] + r[b] - snap.sim_box.minimum_image(&(p1[i] - p2[i])).norm()
                }
                Partner::Wall(_) => r[a] - (p1[i] - p2[i]).norm(),
            };
            if (d[i] - expect).abs() > 1e-3 * r[a].max(f64::MIN_POSITIVE) {
                return Err(format!(
                    "row {}: delta {} is not r1 + r2 - |x1 - x2| = {expect}",
                    i + 1,
                    d[i]
                ));
            }
        }
    }
    Ok(())
}

impl ContactReader for DumpLocalReader {
    fn next(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError> {
        self.fill(frame)
    }

    fn attach(
        &mut self,
        particles: &Snapshot,
        frame: &mut ContactSnapshot,
    ) -> Result<(), ReadError> {
        if self.provenance == Provenance::Inferred && !self.confirmed && !frame.contacts.is_empty()
        {
            confirm(particles, frame).map_err(|why| {
                ReadError::at_line(
                    &frame.path,
                    self.header.columns_line,
                    format!(
                        "the {} columns look like all keywords of pair/gran/local, but {why}: give --liggghts-keywords, --input-script or --contact-columns",
                        self.columns.len()
                    ),
                )
                .with_kind(ErrorKind::Ambiguous)
            })?;
            self.confirmed = true;
        }
        Ok(())
    }

    fn path(&self) -> &Path {
        self.lines.path()
    }
    fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }
    fn format(&self) -> &'static str {
        super::DUMP_LOCAL.name
    }
    fn is_wall(&self) -> bool {
        self.wall
    }
    fn recycle(&mut self, source: Source, wall: bool) -> Option<Source> {
        // Everything `new` sets, except the buffers (`block`, the line buffer).
        self.lines.restart(source);
        self.header = DumpHeader::default();
        self.wall = wall;
        self.layout = ContactLayout::default();
        self.row.targets.clear();
        self.columns.clear();
        self.plan_raw.clear();
        self.provenance = Provenance::Given;
        self.confirmed = false;
        self.told_apart = false;
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row `i`'s values, or the error of the first bad row, as a line-by-line parse with
    /// `str` finds them (the rows' split at '\n', the tokens' at blanks, `str::parse`).
    type Parsed = (Vec<(u64, u64, [f64; 4])>, Option<(usize, RowError)>);

    fn reference(text: &str, targets: &[Target], n: usize) -> Parsed {
        let ncol = targets.len();
        let mut out = Vec::new();
        let lines: Vec<&str> = text.split('\n').collect();
        for (i, line) in lines.iter().take(n).enumerate() {
            let tokens: Vec<&str> = line
                .split([' ', '\t', '\r'])
                .filter(|t| !t.is_empty())
                .collect();
            let row = (|| {
                if tokens.first().is_some_and(|t| t.starts_with("ITEM:")) {
                    return Err(RowError::Item);
                }
                let mut r = (0, 0, [0.0; 4]);
                for (j, t) in targets.iter().enumerate() {
                    let Some(tok) = tokens.get(j) else {
                        return Err(RowError::Short {
                            found: j,
                            expected: ncol,
                        });
                    };
                    let float = || match tok.parse::<f64>() {
                        Ok(v) if v.is_finite() => Ok(v),
                        Ok(_) => Err(RowError::NonFinite {
                            col: j,
                            token: tok.to_string(),
                        }),
                        Err(_) => Err(RowError::Bad {
                            col: j,
                            token: tok.to_string(),
                            integer: false,
                        }),
                    };
                    let int = || {
                        // An exponent form with fewer digits than the integer: %g's rounding.
                        if let (Some((m, _)), Ok(f)) =
                            (tok.split_once(['e', 'E']), tok.parse::<f64>())
                        {
                            let digits = m.trim_start_matches(['0', '.']).replace('.', "").len();
                            if f >= 1.0 && digits < f.log10() as usize + 1 {
                                return Err(RowError::Rounded {
                                    col: j,
                                    token: tok.to_string(),
                                });
                            }
                        }
                        tok.parse::<u64>()
                            .ok()
                            .or_else(|| {
                                let f = tok.parse::<f64>().ok()?;
                                (f >= 0.0 && f.fract() == 0.0 && f < 9.007_199_254_740_992e15)
                                    .then_some(f as u64)
                            })
                            .ok_or(RowError::Bad {
                                col: j,
                                token: tok.to_string(),
                                integer: true,
                            })
                    };
                    match *t {
                        Target::Ignore => {}
                        Target::Id1 => r.0 = int()?,
                        Target::Id2 => r.1 = int()?,
                        Target::Vec(0, k) => r.2[k] = float()?,
                        Target::Scalar(0) => r.2[3] = float()?,
                        _ => unreachable!(),
                    }
                }
                if tokens.len() > ncol {
                    return Err(RowError::Long { expected: ncol });
                }
                Ok(r)
            })();
            match row {
                Ok(r) => out.push(r),
                Err(e) => return (out, Some((i, e))),
            }
        }
        (out, None)
    }

    /// The one-pass chunk parse (each row finds its own end) against [`reference`], on
    /// random chunks of rows as engines write them and mangled: blanks of every kind and
    /// count, `\r\n` and ` \n` endings, a last line with or without its newline, short and
    /// long rows, empty lines, `ITEM:` lines, junk in skipped and read columns, ids written
    /// as floats. Values bit for bit, and the same first bad row with the same error.
    #[test]
    fn one_pass_rows_match_a_line_by_line_parse() {
        use Target::*;
        let targets = [
            Vec(0, 0),
            Ignore,
            Ignore,
            Id1,
            Id2,
            Vec(0, 1),
            Ignore,
            Scalar(0),
            Vec(0, 2),
        ];
        let mut st = 0x0123_4567_89ab_cdefu64;
        let mut rnd = move |n: u64| {
            st ^= st << 13;
            st ^= st >> 7;
            st ^= st << 17;
            st % n
        };
        let (mut errors, mut whole) = (0, 0);
        for _ in 0..3000 {
            let nrows = 1 + rnd(12) as usize;
            let mut text = String::new();
            for r in 0..nrows {
                let mut ncol = targets.len();
                match rnd(40) {
                    0 => ncol -= 1 + rnd(3) as usize,
                    1 => ncol += 1,
                    2 => ncol = 0,
                    _ => {}
                }
                if rnd(60) == 0 {
                    text.push_str("ITEM: TIMESTEP");
                    ncol = 0;
                }
                for j in 0..ncol {
                    if j > 0 || rnd(10) == 0 {
                        text.push_str([" ", " ", " ", "  ", "\t", " \r "][rnd(6) as usize]);
                    }
                    let x = (rnd(1 << 53) as f64 / (1u64 << 53) as f64)
                        * 10f64.powi(rnd(20) as i32 - 12);
                    let tok = match (targets.get(j), rnd(80)) {
                        (_, 0) => "1.5x".to_string(),
                        (_, 1) => "nan".to_string(),
                        (_, 2) => "x".to_string(),
                        (_, 3) => "12345678901234567890123".to_string(),
                        (Some(Id1 | Id2), 4) => "1.2e+06".to_string(),
                        (Some(Id1 | Id2), _) => {
                            let bits = 4 * rnd(12);
                            rnd(1 << bits).to_string()
                        }
                        (Some(Ignore), 5) => "\x0cjunk".to_string(),
                        (_, 6) => format!("{x:e}"),
                        (_, 7) => format!("{x}"),
                        (_, 8) => "0".to_string(),
                        _ => format!("{:.*e}", 16, if rnd(2) == 0 { -x } else { x }),
                    };
                    text.push_str(&tok);
                }
                if r + 1 < nrows || rnd(2) == 0 {
                    text.push_str(["\n", "\n", " \n", "\r\n", " \t\n"][rnd(5) as usize]);
                }
            }
            let (want, want_err) = reference(&text, &targets, nrows);
            let mut id1 = vec![0u64; nrows];
            let mut partner = vec![Partner::Wall(0); nrows];
            let mut v0 = vec![Vector::zeros(); nrows];
            let mut s0 = vec![0.0; nrows];
            let mut vecs: [Option<&mut [Vector]>; 11] = Default::default();
            vecs[0] = Some(&mut v0);
            let mut rows = Rows {
                id1: &mut id1,
                partner: &mut partner,
                vecs,
                scalars: [Some(&mut s0), None],
                periodic: None,
            };
            let got_err = parse_chunk(text.as_bytes(), &targets, false, &mut rows).err();
            assert_eq!(got_err, want_err, "{text:?}");
            for (i, w) in want.iter().enumerate() {
                let got = (
                    id1[i],
                    match partner[i] {
                        Partner::Particle(p) => p,
                        Partner::Wall(_) => unreachable!(),
                    },
                    [v0[i].x, v0[i].y, v0[i].z, s0[i]].map(f64::to_bits),
                );
                assert_eq!(
                    got,
                    (w.0, w.1, w.2.map(f64::to_bits)),
                    "row {i} of {text:?}"
                );
            }
            match want_err {
                Some(_) => errors += 1,
                None => whole += 1,
            }
        }
        // Both kinds of chunks were met often.
        assert!(
            errors > 500 && whole > 500,
            "{errors} bad chunks, {whole} good"
        );
    }
}
