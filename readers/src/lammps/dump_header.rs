//! The header of one snapshot of a LAMMPS/LIGGGHTS text dump (`dump custom` and
//! `dump local` share it).

use super::text::{float_at, skip_space, uint_at};
use crate::error::{ErrorKind, ReadError};
use crate::source::LineReader;
use granavg_model::{Boundary, SimBox, Vector};

/// What the ITEM lines before the data say.
#[derive(Debug, Clone, Default)]
pub struct DumpHeader {
    pub timestep: u64,
    pub time: Option<f64>,
    pub units: Option<String>,
    /// NUMBER OF ATOMS / ENTRIES, as written (never used to allocate).
    pub count: u64,
    pub sim_box: SimBox,
    pub box_line: u64,
    /// The names after `ITEM: ATOMS` / `ITEM: ENTRIES`.
    pub columns: Vec<String>,
    /// The raw column line, to notice a change cheaply.
    pub columns_raw: Vec<u8>,
    pub columns_line: u64,
    /// Line of the snapshot's first ITEM.
    pub start_line: u64,
}

impl DumpHeader {
    /// The error of a file that ends after `got` of this snapshot's rows.
    pub fn truncated(&self, lines: &LineReader, got: u64) -> ReadError {
        ReadError::at_line(
            lines.path(),
            lines.line() + 1,
            format!(
                "file ends after {got} of the {} rows of TIMESTEP {} (snapshot from line {})",
                self.count, self.timestep, self.start_line
            ),
        )
        .with_kind(ErrorKind::Truncated)
    }
}

/// Which dump the header belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DumpKind {
    Atoms,
    Entries,
}

impl DumpKind {
    fn count_item(self) -> &'static [u8] {
        match self {
            DumpKind::Atoms => b"NUMBER OF ATOMS",
            DumpKind::Entries => b"NUMBER OF ENTRIES",
        }
    }
    fn data_item(self) -> &'static [u8] {
        match self {
            DumpKind::Atoms => b"ATOMS",
            DumpKind::Entries => b"ENTRIES",
        }
    }
    fn name(self) -> &'static str {
        match self {
            DumpKind::Atoms => "ATOMS",
            DumpKind::Entries => "ENTRIES",
        }
    }
}

fn trim(l: &[u8]) -> &[u8] {
    let s = l
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(l.len());
    let e = l
        .iter()
        .rposition(|b| !b.is_ascii_whitespace())
        .map_or(s, |e| e + 1);
    &l[s..e]
}

fn text(l: &[u8]) -> String {
    String::from_utf8_lossy(l).into_owned()
}

/// The next line, copied into `buf` (headers are a few short lines).
fn value_line<'b>(
    r: &mut LineReader,
    what: &str,
    buf: &'b mut Vec<u8>,
) -> Result<&'b [u8], ReadError> {
    buf.clear();
    match r.next_line()? {
        Some(l) => buf.extend_from_slice(l),
        None => return Err(r.truncated(what)),
    }
    Ok(buf)
}

/// Reads the header of the next snapshot into `h`. `Ok(false)` at a clean end of file.
pub fn read_header(
    r: &mut LineReader,
    kind: DumpKind,
    h: &mut DumpHeader,
) -> Result<bool, ReadError> {
    let mut have_timestep = false;
    let mut have_count = false;
    let mut have_box = false;
    h.time = None;
    h.start_line = 0;
    let mut item_buf = Vec::new();
    let mut vbuf = Vec::new();
    // `dump_modify label NAME` of a dump local: `NUMBER OF NAME` and `NAME cols`.
    let mut label: Option<Vec<u8>> = None;
    loop {
        item_buf.clear();
        let line = match r.next_nonblank()? {
            Some(l) => {
                item_buf.extend_from_slice(l);
                trim(&item_buf)
            }
            None if h.start_line == 0 => return Ok(false),
            None => return Err(r.truncated(&format!("ITEM: {} and its rows", kind.name()))),
        };
        let Some(item) = line.strip_prefix(b"ITEM:") else {
            return Err(r.error(format!(
                "expected an `ITEM:` line, found `{}`",
                text(&line[..line.len().min(60)])
            )));
        };
        let item = trim(item);
        if h.start_line == 0 {
            h.start_line = r.line();
        }
        if item == b"TIMESTEP" {
            let l = value_line(r, "the TIMESTEP value", &mut vbuf)?;
            let p = skip_space(l, 0);
            h.timestep = match uint_at(l, p, 0) {
                Ok((v, e)) if skip_space(l, e) == l.len() => v,
                _ => {
                    return Err(r.error(format!(
                        "TIMESTEP `{}` is not a non-negative integer",
                        text(trim(l))
                    )))
                }
            };
            have_timestep = true;
        } else if item == b"TIME" {
            let l = value_line(r, "the TIME value", &mut vbuf)?;
            let p = skip_space(l, 0);
            h.time = match float_at(l, p, 0) {
                Ok((v, e)) if skip_space(l, e) == l.len() => Some(v),
                _ => {
                    return Err(r.error(format!("TIME `{}` is not a finite number", text(trim(l)))))
                }
            };
        } else if item == b"UNITS" {
            let l = value_line(r, "the UNITS value", &mut vbuf)?;
            h.units = Some(text(trim(l)));
        } else if item == kind.count_item()
            || (kind == DumpKind::Entries && local_label(item).is_some())
        {
            label = local_label(item).map(<[u8]>::to_vec);
            let l = value_line(r, "the number of rows", &mut vbuf)?;
            let p = skip_space(l, 0);
            h.count = match uint_at(l, p, 0) {
                Ok((v, e)) if skip_space(l, e) == l.len() => v,
                _ => {
                    return Err(r.error(format!(
                        "{} `{}` is not a non-negative integer",
                        text(kind.count_item()),
                        text(trim(l))
                    )))
                }
            };
            have_count = true;
        } else if let Some(flags) = item.strip_prefix(b"BOX BOUNDS") {
            h.box_line = r.line();
            read_box(r, flags, h)?;
            have_box = true;
        } else if let Some(cols) = item
            .strip_prefix(kind.data_item())
            .or_else(|| label.as_deref().and_then(|l| item.strip_prefix(l)))
        {
            if !cols.is_empty() && !cols[0].is_ascii_whitespace() {
                return Err(r.error(format!("unknown item `ITEM: {}`", text(item))));
            }
            h.columns_line = r.line();
            if h.columns_raw != cols {
                h.columns_raw.clear();
                h.columns_raw.extend_from_slice(cols);
                h.columns = cols
                    .split(|b| b.is_ascii_whitespace())
                    .filter(|t| !t.is_empty())
                    .map(text)
                    .collect();
            }
            let missing = [
                (have_timestep, "ITEM: TIMESTEP"),
                (
                    have_count,
                    std::str::from_utf8(kind.count_item()).unwrap_or("NUMBER OF"),
                ),
                (have_box, "ITEM: BOX BOUNDS"),
            ];
            if let Some((_, what)) = missing.iter().find(|(have, _)| !have) {
                return Err(r.error(format!("ITEM: {} comes before {what}", kind.name())));
            }
            return Ok(true);
        } else {
            let other = match kind {
                DumpKind::Atoms => DumpKind::Entries,
                DumpKind::Entries => DumpKind::Atoms,
            };
            if item.starts_with(other.data_item()) || item == other.count_item() {
                return Err(r.error(format!(
                    "`ITEM: {}` belongs to a dump {}, not to this dump {} file",
                    text(item),
                    if other == DumpKind::Atoms {
                        "custom"
                    } else {
                        "local"
                    },
                    if kind == DumpKind::Atoms {
                        "custom"
                    } else {
                        "local"
                    },
                )));
            }
            return Err(r.error(format!("unknown item `ITEM: {}`", text(item))));
        }
    }
}

fn read_box(r: &mut LineReader, flags: &[u8], h: &mut DumpHeader) -> Result<(), ReadError> {
    let words: Vec<&[u8]> = flags
        .split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
        .collect();
    let tilted = words.len() >= 3 && words[..3] == [&b"xy"[..], b"xz", b"yz"];
    let bflags = if tilted { &words[3..] } else { &words[..] };
    let mut boundary = [[Boundary::Fixed; 2]; 3];
    if !bflags.is_empty() {
        if bflags.len() != 3 {
            return Err(r.error(format!(
                "BOX BOUNDS flags `{}`: expected three like `pp pp ff`",
                text(flags).trim()
            )));
        }
        for (k, f) in bflags.iter().enumerate() {
            let cs: Vec<Option<Boundary>> =
                f.iter().map(|&c| Boundary::from_flag(c as char)).collect();
            match cs.as_slice() {
                [Some(a)] => boundary[k] = [*a, *a],
                [Some(a), Some(b)] => boundary[k] = [*a, *b],
                _ => {
                    return Err(r.error(format!(
                        "BOX BOUNDS flag `{}` is not one or two of p f s m",
                        text(f)
                    )))
                }
            }
        }
    }
    let mut lo = Vector::zeros();
    let mut hi = Vector::zeros();
    let mut tilt = [0.0; 3];
    let want = if tilted { 3 } else { 2 };
    let mut vbuf = Vec::new();
    for k in 0..3 {
        let l = value_line(r, "a BOX BOUNDS line", &mut vbuf)?;
        let mut vals = [0.0; 3];
        let mut p = skip_space(l, 0);
        for (j, v) in vals.iter_mut().enumerate().take(want) {
            if p >= l.len() {
                return Err(r.error(format!(
                    "BOX BOUNDS line has {j} values, expected {want}{}",
                    if tilted { " (lo hi tilt)" } else { " (lo hi)" }
                )));
            }
            match float_at(l, p, j) {
                Ok((x, e)) => {
                    *v = x;
                    p = skip_space(l, e);
                }
                Err(_) => {
                    return Err(r.error(format!(
                        "BOX BOUNDS value `{}` is not a finite number",
                        text(trim(&l[p..]))
                    )))
                }
            }
        }
        if p < l.len() {
            return Err(r.error(format!("BOX BOUNDS line has more than {want} values")));
        }
        if vals[1] < vals[0] {
            return Err(r.error(format!(
                "BOX BOUNDS along {}: lo {} is above hi {}, expected lo <= hi",
                ["x", "y", "z"][k],
                vals[0],
                vals[1]
            )));
        }
        lo[k] = vals[0];
        hi[k] = vals[1];
        tilt[k] = vals[2];
    }
    // The tilt lines give xy, xz, yz in that order.
    h.sim_box = if tilted {
        SimBox::from_bounding_box(lo, hi, tilt, boundary)
    } else {
        SimBox {
            lo,
            hi,
            tilt: [0.0; 3],
            boundary,
        }
    };
    Ok(())
}

/// The TIMESTEP of the first snapshot in `head` (for ordering one-snapshot files).
pub fn first_timestep(head: &[u8]) -> Option<u64> {
    let mut lines = head.split(|&b| b == b'\n');
    while let Some(l) = lines.next() {
        if trim(l) == b"ITEM: TIMESTEP" {
            let v = trim(lines.next()?);
            return std::str::from_utf8(v).ok()?.parse().ok();
        }
    }
    None
}

/// Whether `head` starts like a dump of `kind`: ITEM lines up to the data item.
/// The label of a `dump local` written with `dump_modify label NAME` (LAMMPS then writes
/// `ITEM: NUMBER OF NAME` and `ITEM: NAME cols` for ENTRIES): NAME, where `item` is
/// `NUMBER OF NAME` with NAME one word other than ATOMS and ENTRIES.
fn local_label(item: &[u8]) -> Option<&[u8]> {
    let name = item.strip_prefix(b"NUMBER OF ")?;
    let word = !name.is_empty() && !name.iter().any(u8::is_ascii_whitespace);
    (word && name != b"ATOMS" && name != b"ENTRIES").then_some(name)
}

pub fn sniff(head: &[u8], kind: DumpKind) -> bool {
    let mut seen_timestep = false;
    for l in head
        .split(|&b| b == b'\n')
        .map(trim)
        .filter(|l| !l.is_empty())
        .take(64)
    {
        if let Some(item) = l.strip_prefix(b"ITEM:") {
            let item = trim(item);
            if item == b"TIMESTEP" {
                seen_timestep = true;
            }
            if item == kind.count_item()
                || (kind == DumpKind::Entries && local_label(item).is_some())
            {
                return seen_timestep;
            }
            if item == b"NUMBER OF ATOMS" || item == b"NUMBER OF ENTRIES" {
                return false;
            }
        }
    }
    false
}
