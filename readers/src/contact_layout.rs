//! What the columns of a contact file mean: from `--contact-columns`,
//! `--liggghts-keywords` or an input script.

use std::fmt;

/// A quantity a contact file can carry (the names of the contract's `--contact-columns`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ContactField {
    Id1,
    /// The partner: a particle id, or in wall files the wall's index.
    Id2,
    Pos1,
    Pos2,
    Vel1,
    Vel2,
    Periodic,
    Force,
    Fn,
    Ft,
    Torque,
    History,
    Area,
    Delta,
    Cp,
    Branch,
}

impl ContactField {
    /// Every field, in the contract's order.
    pub const ALL: [ContactField; 16] = [
        ContactField::Id1,
        ContactField::Id2,
        ContactField::Pos1,
        ContactField::Pos2,
        ContactField::Vel1,
        ContactField::Vel2,
        ContactField::Periodic,
        ContactField::Force,
        ContactField::Fn,
        ContactField::Ft,
        ContactField::Torque,
        ContactField::History,
        ContactField::Area,
        ContactField::Delta,
        ContactField::Cp,
        ContactField::Branch,
    ];

    /// The contract name.
    pub fn name(self) -> &'static str {
        match self {
            ContactField::Id1 => "id1",
            ContactField::Id2 => "id2",
            ContactField::Pos1 => "pos1",
            ContactField::Pos2 => "pos2",
            ContactField::Vel1 => "vel1",
            ContactField::Vel2 => "vel2",
            ContactField::Periodic => "periodic",
            ContactField::Force => "force",
            ContactField::Fn => "fn",
            ContactField::Ft => "ft",
            ContactField::Torque => "torque",
            ContactField::History => "history",
            ContactField::Area => "area",
            ContactField::Delta => "delta",
            ContactField::Cp => "cp",
            ContactField::Branch => "branch",
        }
    }

    /// From a contract name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s)
    }

    /// Number of columns (3 for vectors, 1 for scalars).
    pub fn width(self) -> usize {
        match self {
            ContactField::Id1
            | ContactField::Id2
            | ContactField::Periodic
            | ContactField::Area
            | ContactField::Delta => 1,
            _ => 3,
        }
    }

    /// A description for `info`.
    pub fn meaning(self, wall: bool) -> &'static str {
        match (self, wall) {
            (ContactField::Id1, false) => "id of particle 1",
            (ContactField::Id1, true) => "id of the particle",
            (ContactField::Id2, false) => "id of particle 2",
            (ContactField::Id2, true) => "index of the wall",
            (ContactField::Pos1, false) => "position of particle 1",
            (ContactField::Pos1, true) => "position of the particle",
            (ContactField::Pos2, false) => "position of particle 2 (wrapped)",
            (ContactField::Pos2, true) => "contact point on the wall",
            (ContactField::Vel1, false) => "velocity of particle 1",
            (ContactField::Vel1, true) => "velocity of the particle",
            (ContactField::Vel2, false) => "velocity of particle 2",
            (ContactField::Vel2, true) => "velocity of the wall",
            (ContactField::Periodic, _) => "contact across a periodic boundary (flag)",
            (ContactField::Force, false) => "total contact force on particle 1",
            (ContactField::Force, true) => "total contact force on the particle",
            (ContactField::Fn, _) => "normal contact force on particle 1",
            (ContactField::Ft, _) => "tangential contact force on particle 1",
            (ContactField::Torque, _) => "contact torque on particle 1",
            (ContactField::History, _) => "tangential spring displacement of particle 1",
            (ContactField::Area, _) => "contact area",
            (ContactField::Delta, _) => "overlap",
            (ContactField::Cp, _) => "contact point",
            (ContactField::Branch, _) => "branch vector x1 - x2",
        }
    }
}

/// A set of [`ContactField`]s: what a reader's caller uses ([`crate::ReadOptions`]).
///
/// Text readers skip the columns of the other fields unparsed (a row must still have every
/// column) and leave them absent, which saves a third of the parsing of LIGGGHTS' full
/// `pair/gran/local` rows. The fields a reader needs itself (ids, positions for the branch
/// vector, forces, overlap and contact point to confirm an inferred layout) are always read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ContactFields(u32);

impl ContactFields {
    /// Every field (the default: nothing skipped).
    pub const ALL: ContactFields = ContactFields::of(&ContactField::ALL);

    /// The set of `fields`.
    pub const fn of(fields: &[ContactField]) -> ContactFields {
        let mut bits = 0;
        let mut k = 0;
        while k < fields.len() {
            bits |= 1 << fields[k] as u32;
            k += 1;
        }
        ContactFields(bits)
    }

    /// Whether `field` is in the set.
    pub const fn has(self, field: ContactField) -> bool {
        self.0 & (1 << field as u32) != 0
    }

    /// Both sets together.
    pub const fn with(self, other: ContactFields) -> ContactFields {
        ContactFields(self.0 | other.0)
    }

    /// This set without the fields of `other`.
    pub const fn without(self, other: ContactFields) -> ContactFields {
        ContactFields(self.0 & !other.0)
    }
}

impl Default for ContactFields {
    fn default() -> Self {
        ContactFields::ALL
    }
}

impl fmt::Display for ContactField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The meaning of every column of a contact file: column `k` (0-based) holds component
/// `c` of field `f` where `columns[k] == Some((f, c))`, and is ignored where `None`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct ContactLayout {
    pub columns: Vec<Option<(ContactField, u8)>>,
    /// A wall file: `id2` is a wall index and particle 1 is the particle.
    pub wall: bool,
    /// Where the layout came from, for messages and `info` (`--contact-columns`, ...).
    pub origin: String,
    /// What an ignored column holds, where the source says (`notes[k]` for column `k`), so
    /// that `info` can tell a known but unused quantity from one nobody could name.
    pub notes: Vec<Option<String>>,
}

/// An option string that could not be understood; the caller names the option.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SpecError(pub String);

/// Columns LIGGGHTS `compute pair/gran/local` and `wall/gran/local` write per keyword.
///
/// LIGGGHTS 3.8 writes the groups in this fixed order whatever the order of the keywords
/// on the compute line (verified here with `liggghts`; see docs/formats.md).
pub const LIGGGHTS_KEYWORDS: [(&str, usize); 12] = [
    ("pos", 6),
    ("vel", 6),
    ("id", 3),
    ("force", 3),
    ("force_normal", 3),
    ("force_tangential", 3),
    ("torque", 3),
    ("history", 3),
    ("contactArea", 1),
    ("delta", 1),
    ("contactPoint", 3),
    // With `fix heat/gran`: after contactPoint (measured with LIGGGHTS 3.8.0,
    // fixtures/liggghts/heatflux), read as no field.
    ("heatFlux", 1),
];

/// The keywords whose 35 columns are inferred without being given (every keyword but
/// `heatFlux`, which only runs with heat transfer write).
pub const INFERRED_KEYWORDS: usize = 11;

/// History values of `tangential history`, the tangential spring ξ: what the `history`
/// keyword writes for every model except those below.
pub const HISTORY_TANGENTIAL: usize = 3;

/// History values of `tangential history` with `rolling_friction epsd`, `epsd2` or `epsd3`,
/// which keep a rolling spring torque after ξ (verified with LIGGGHTS 3.8.0: 38 columns with
/// every keyword; fixtures/liggghts/models).
pub const HISTORY_ROLLING_SPRING: usize = 6;

/// The history size a LIGGGHTS `pair_style gran` line gives: its rolling models with a
/// spring (`epsd`, `epsd2`, `epsd3`) add three values to the tangential spring's.
pub fn liggghts_history_width(pair_style_words: &[String]) -> usize {
    let spring = pair_style_words
        .windows(2)
        .any(|w| w[0] == "rolling_friction" && matches!(w[1].as_str(), "epsd" | "epsd2" | "epsd3"));
    if spring {
        HISTORY_ROLLING_SPRING
    } else {
        HISTORY_TANGENTIAL
    }
}

impl ContactLayout {
    /// Number of columns the layout covers.
    pub fn width(&self) -> usize {
        self.columns.len()
    }

    /// Whether `field` is given (all its components).
    pub fn has(&self, field: ContactField) -> bool {
        (0..field.width() as u8).all(|c| self.columns.contains(&Some((field, c))))
    }

    /// The 0-based column of each component of `field`, where present.
    pub fn find(&self, field: ContactField) -> Option<[usize; 3]> {
        let mut out = [usize::MAX; 3];
        for (c, slot) in out.iter_mut().enumerate().take(field.width()) {
            *slot = self
                .columns
                .iter()
                .position(|&m| m == Some((field, c as u8)))?;
        }
        Some(out)
    }

    /// Whether a `--contact-columns` spec names data arrays (`fn=normalForce`: a value that
    /// starts with a letter or `_`), as the contract has it for VTK inputs, rather than
    /// columns.
    pub fn names_arrays(spec: &str) -> bool {
        spec.split(',').any(|item| {
            item.split_once('=').is_some_and(|(_, v)| {
                v.trim()
                    .starts_with(|c: char| c.is_ascii_alphabetic() || c == '_')
            })
        })
    }

    /// Checks a spec of array names (`fn=normalForce,ft=shearForce`): every item is
    /// `NAME=ARRAY` with a known NAME and an array name, none a column number (a spec is one
    /// or the other).
    pub fn check_array_spec(spec: &str) -> Result<(), SpecError> {
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| SpecError(format!("`{item}` is not NAME=ARRAY")))?;
            spec_field(name)?;
            let v = value.trim();
            if !v.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_') {
                return Err(SpecError(format!(
                    "`{item}`: give either array names (VTK inputs: fn=normalForce) or column numbers (dump local: fn=19:21), not both"
                )));
            }
        }
        Ok(())
    }

    /// Parses the contract's `--contact-columns` syntax, 1-based, ranges inclusive:
    /// `id1=13,id2=14,force=16:18,cp=33:35`.
    pub fn parse_spec(spec: &str, wall: bool) -> Result<ContactLayout, SpecError> {
        let mut layout = ContactLayout {
            columns: Vec::new(),
            wall,
            origin: "--contact-columns".into(),
            notes: Vec::new(),
        };
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, range) = item
                .split_once('=')
                .ok_or_else(|| SpecError(format!("`{item}` is not NAME=COLUMN")))?;
            let field = spec_field(name)?;
            let parse = |s: &str| -> Result<usize, SpecError> {
                match s.trim().parse::<usize>() {
                    Ok(k) if (1..=100_000).contains(&k) => Ok(k),
                    _ if Self::names_arrays(item) => Err(SpecError(format!(
                        "`{item}`: `{}` names a data array, which VTK contact files have; this file's columns are 1-based numbers (fn=19:21)",
                        s.trim()
                    ))),
                    _ => Err(SpecError(format!(
                        "`{item}`: column `{}` is not a 1-based column number",
                        s.trim()
                    ))),
                }
            };
            let (a, b) = match range.split_once(':') {
                Some((a, b)) => (parse(a)?, parse(b)?),
                None => {
                    let a = parse(range)?;
                    (a, a)
                }
            };
            if b < a || b - a + 1 != field.width() {
                return Err(SpecError(format!(
                    "`{item}`: {field} takes {} column{}, the range gives {}",
                    field.width(),
                    if field.width() == 1 { "" } else { "s (a:b)" },
                    (b + 1).saturating_sub(a)
                )));
            }
            if layout.has(field) {
                return Err(SpecError(format!("`{item}`: {field} is given twice")));
            }
            for (c, col) in (a..=b).enumerate() {
                layout.set(col - 1, field, c as u8).map_err(SpecError)?;
            }
        }
        layout.check_complete().map_err(SpecError)?;
        Ok(layout)
    }

    fn set(&mut self, col: usize, field: ContactField, comp: u8) -> Result<(), String> {
        if self.columns.len() <= col {
            self.columns.resize(col + 1, None);
        }
        if let Some((f, _)) = self.columns[col] {
            return Err(format!(
                "column {} is given to both {f} and {field}",
                col + 1
            ));
        }
        self.columns[col] = Some((field, comp));
        Ok(())
    }

    /// The layout LIGGGHTS writes for the keyword list of `compute pair/gran/local`
    /// (`wall == false`) or `compute wall/gran/local` (`wall == true`).
    pub fn from_liggghts_keywords(list: &[&str], wall: bool) -> Result<ContactLayout, SpecError> {
        Self::from_liggghts_keywords_with_history(list, wall, HISTORY_TANGENTIAL)
    }

    /// The same for a contact model whose history holds `history` values: `history` writes
    /// the model's whole history, the tangential spring ξ first (the remaining values are
    /// left unread, with a note saying what they are).
    pub fn from_liggghts_keywords_with_history(
        list: &[&str],
        wall: bool,
        history: usize,
    ) -> Result<ContactLayout, SpecError> {
        let mut given = [false; LIGGGHTS_KEYWORDS.len()];
        for kw in list {
            let kw = kw.trim();
            if kw.is_empty() {
                continue;
            }
            match LIGGGHTS_KEYWORDS.iter().position(|(k, _)| *k == kw) {
                Some(i) => given[i] = true,
                None => {
                    let known: Vec<&str> = LIGGGHTS_KEYWORDS.iter().map(|k| k.0).collect();
                    return Err(SpecError(format!(
                        "keyword `{kw}` of pair/gran/local is not known to granavg (known: {}); give --contact-columns instead",
                        known.join(" ")
                    )));
                }
            }
        }
        let mut layout = ContactLayout {
            columns: Vec::new(),
            wall,
            origin: "--liggghts-keywords".into(),
            notes: Vec::new(),
        };
        let mut col = 0;
        let mut put = |layout: &mut ContactLayout, f: Option<ContactField>, n: usize| {
            for c in 0..n {
                layout.columns.push(f.map(|f| (f, c as u8)));
                layout.notes.push(None);
            }
            col += n;
        };
        use ContactField as F;
        for (i, &(kw, _)) in LIGGGHTS_KEYWORDS.iter().enumerate() {
            if !given[i] {
                continue;
            }
            match (kw, wall) {
                // wall/gran/local writes the wall's point and velocity first, then the particle's.
                ("pos", false) => {
                    put(&mut layout, Some(F::Pos1), 3);
                    put(&mut layout, Some(F::Pos2), 3);
                }
                ("pos", true) => {
                    put(&mut layout, Some(F::Pos2), 3);
                    put(&mut layout, Some(F::Pos1), 3);
                }
                ("vel", false) => {
                    put(&mut layout, Some(F::Vel1), 3);
                    put(&mut layout, Some(F::Vel2), 3);
                }
                ("vel", true) => {
                    put(&mut layout, Some(F::Vel2), 3);
                    put(&mut layout, Some(F::Vel1), 3);
                }
                ("id", false) => {
                    put(&mut layout, Some(F::Id1), 1);
                    put(&mut layout, Some(F::Id2), 1);
                    put(&mut layout, Some(F::Periodic), 1);
                }
                // Mesh index, element (triangle) index, particle id.
                ("id", true) => {
                    put(&mut layout, Some(F::Id2), 1);
                    put(&mut layout, None, 1);
                    put(&mut layout, Some(F::Id1), 1);
                }
                ("force", _) => put(&mut layout, Some(F::Force), 3),
                ("force_normal", _) => put(&mut layout, Some(F::Fn), 3),
                ("force_tangential", _) => put(&mut layout, Some(F::Ft), 3),
                ("torque", _) => put(&mut layout, Some(F::Torque), 3),
                ("history", _) => put(&mut layout, Some(F::History), HISTORY_TANGENTIAL),
                ("contactArea", _) => put(&mut layout, Some(F::Area), 1),
                ("delta", _) => put(&mut layout, Some(F::Delta), 1),
                // wall/gran/local writes zeros here (LIGGGHTS 3.8): the wall point of `pos` is the contact point.
                ("contactPoint", true) => put(&mut layout, None, 3),
                ("contactPoint", false) => put(&mut layout, Some(F::Cp), 3),
                ("heatFlux", _) => {
                    put(&mut layout, None, 1);
                    if let Some(n) = layout.notes.last_mut() {
                        *n = Some("heat flux (fix heat/gran): not used".into());
                    }
                }
                _ => unreachable!("every LIGGGHTS keyword is matched"),
            }
        }
        layout.check_complete().map_err(SpecError)?;
        match history {
            HISTORY_TANGENTIAL => Ok(layout),
            _ => Ok(layout.with_history_width(history).unwrap_or(layout)),
        }
    }

    /// A keyword layout with `history` history values instead of its own (3 more for a
    /// rolling spring), the extra ones unread; `None` without a `history` keyword.
    pub fn with_history_width(&self, history: usize) -> Option<ContactLayout> {
        let last = self
            .columns
            .iter()
            .rposition(|m| matches!(m, Some((ContactField::History, _))))?;
        let mut l = self.clone();
        l.notes.resize(l.columns.len(), None);
        for k in HISTORY_TANGENTIAL..history {
            l.columns.insert(last + 1 + k - HISTORY_TANGENTIAL, None);
            l.notes.insert(
                last + 1 + k - HISTORY_TANGENTIAL,
                Some(format!(
                    "history value {} of the contact model (rolling_friction epsd/epsd2/epsd3: its rolling spring torque)",
                    k + 1
                )),
            );
        }
        Some(l)
    }

    /// Parses a comma- or space-separated keyword list (`--liggghts-keywords`).
    pub fn parse_liggghts_keywords(list: &str, wall: bool) -> Result<ContactLayout, SpecError> {
        let kws: Vec<&str> = list
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        Self::from_liggghts_keywords(&kws, wall)
    }

    /// Every vector field has all components, and both ids are there.
    pub fn check_complete(&self) -> Result<(), String> {
        for f in ContactField::ALL {
            let n = (0..f.width() as u8)
                .filter(|&c| self.columns.contains(&Some((f, c))))
                .count();
            if n != 0 && n != f.width() {
                return Err(format!("{f} needs all {} components", f.width()));
            }
        }
        for f in [ContactField::Id1, ContactField::Id2] {
            if !self.has(f) {
                return Err(format!(
                    "no column for {f}: contacts need id1 and id2 (LIGGGHTS keyword `id`)"
                ));
            }
        }
        Ok(())
    }

    /// Describes the layout column by column, naming each header token.
    pub fn describe(&self, header: &[String]) -> Vec<crate::reader::ColumnInfo> {
        (0..header.len().max(self.columns.len()))
            .map(|k| {
                let name = header
                    .get(k)
                    .cloned()
                    .unwrap_or_else(|| format!("column {}", k + 1));
                let meaning = match self.columns.get(k).copied().flatten() {
                    Some((f, c)) if f.width() == 3 => {
                        format!(
                            "{} {} ({f})",
                            f.meaning(self.wall),
                            ["x", "y", "z"][c as usize]
                        )
                    }
                    Some((f, _)) => format!("{} ({f})", f.meaning(self.wall)),
                    None => match self.notes.get(k).cloned().flatten() {
                        Some(note) => format!("ignored: {note}"),
                        None => "ignored".into(),
                    },
                };
                crate::reader::ColumnInfo::new(k + 1, name, meaning)
            })
            .collect()
    }
}

/// The field a `--contact-columns` item names (`id1`, `force`, ...), by the contract's names.
fn spec_field(name: &str) -> Result<ContactField, SpecError> {
    ContactField::from_name(name.trim()).ok_or_else(|| {
        let names: Vec<&str> = ContactField::ALL.iter().map(|f| f.name()).collect();
        SpecError(format!(
            "unknown contact column name `{}` (known: {})",
            name.trim(),
            names.join(" ")
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contract_example_spec() {
        let l = ContactLayout::parse_spec("id1=13,id2=14,force=16:18,cp=33:35", false).unwrap();
        assert_eq!(l.width(), 35);
        assert_eq!(
            l.find(ContactField::Id1),
            Some([12, usize::MAX, usize::MAX])
        );
        assert_eq!(l.find(ContactField::Force), Some([15, 16, 17]));
        assert_eq!(l.find(ContactField::Cp), Some([32, 33, 34]));
        assert!(l.columns[0].is_none());
    }

    #[test]
    fn bad_specs_say_why() {
        let e = |s| ContactLayout::parse_spec(s, false).unwrap_err().0;
        assert_eq!(
            e("id1=1,id2=2,force=3:4"),
            "`force=3:4`: force takes 3 columns (a:b), the range gives 2"
        );
        assert!(e("id1=1,id2=2,bogus=3").starts_with("unknown contact column name `bogus`"));
        assert_eq!(e("id1=1,id2=1"), "column 1 is given to both id1 and id2");
        assert_eq!(
            e("id1=0,id2=1"),
            "`id1=0`: column `0` is not a 1-based column number"
        );
        assert!(e("force=1:3").contains("no column for id1"));
    }

    #[test]
    fn all_keywords_match_the_contract_example() {
        // The README's `--contact-columns id1=13,id2=14,force=16:18,cp=33:35` is the full
        // keyword list's layout; this pins both against each other.
        let all: Vec<&str> = LIGGGHTS_KEYWORDS[..INFERRED_KEYWORDS]
            .iter()
            .map(|k| k.0)
            .collect();
        let l = ContactLayout::from_liggghts_keywords(&all, false).unwrap();
        assert_eq!(l.width(), 35);
        // heatFlux (fix heat/gran) adds one column, last.
        let mut heat = all.clone();
        heat.push("heatFlux");
        let h = ContactLayout::from_liggghts_keywords(&heat, false).unwrap();
        assert_eq!(h.width(), 36);
        assert_eq!(&h.columns[..35], &l.columns[..]);
        assert_eq!(h.columns[35], None);
        let s = ContactLayout::parse_spec("id1=13,id2=14,force=16:18,cp=33:35", false).unwrap();
        for f in [
            ContactField::Id1,
            ContactField::Id2,
            ContactField::Force,
            ContactField::Cp,
        ] {
            assert_eq!(l.find(f), s.find(f), "{f}");
        }
        assert_eq!(
            l.find(ContactField::Delta),
            Some([31, usize::MAX, usize::MAX])
        );
        assert_eq!(
            l.find(ContactField::Area),
            Some([30, usize::MAX, usize::MAX])
        );
        // Keyword order on the compute line does not matter (LIGGGHTS writes a fixed order).
        let a =
            ContactLayout::parse_liggghts_keywords("delta,contactArea,id,force", false).unwrap();
        let b =
            ContactLayout::parse_liggghts_keywords("id force contactArea delta", false).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.find(ContactField::Id1).unwrap()[0], 0);
        assert_eq!(a.find(ContactField::Delta).unwrap()[0], 7);
    }

    #[test]
    fn wall_layout_puts_the_particle_first() {
        let all: Vec<&str> = LIGGGHTS_KEYWORDS[..INFERRED_KEYWORDS]
            .iter()
            .map(|k| k.0)
            .collect();
        let l = ContactLayout::from_liggghts_keywords(&all, true).unwrap();
        assert_eq!(l.find(ContactField::Id1).unwrap()[0], 14);
        assert_eq!(l.find(ContactField::Id2).unwrap()[0], 12);
        assert_eq!(l.find(ContactField::Pos1).unwrap(), [3, 4, 5]);
        assert_eq!(l.find(ContactField::Cp), None);
        assert!(
            ContactLayout::parse_liggghts_keywords("pos,contactVelocity", false)
                .unwrap_err()
                .0
                .contains("--contact-columns")
        );
    }
}
