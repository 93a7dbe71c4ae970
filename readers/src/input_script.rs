//! The compute and dump lines of a LAMMPS or LIGGGHTS input script, read to learn what the
//! columns of `dump local` files mean.

use crate::contact_layout::{ContactField, ContactLayout, SpecError};
use crate::error::ReadError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One `compute ID group style args...` line.
#[derive(Debug, Clone, PartialEq)]
pub struct ComputeDef {
    pub id: String,
    pub style: String,
    pub args: Vec<String>,
    pub line: u64,
}

/// One `dump ID group style N file args...` line.
#[derive(Debug, Clone, PartialEq)]
pub struct DumpDef {
    pub id: String,
    pub style: String,
    pub every: Option<u64>,
    pub file: String,
    pub args: Vec<String>,
    pub line: u64,
}

/// The parts of an input script granavg understands.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InputScript {
    pub path: PathBuf,
    pub computes: HashMap<String, ComputeDef>,
    pub dumps: Vec<DumpDef>,
}

/// The value names of a `pair/local` or `property/local` compute, without the optional
/// `cutoff type|radius` keyword that follows them.
fn values(args: &[String]) -> &[String] {
    let end = args
        .iter()
        .position(|a| a == "cutoff")
        .unwrap_or(args.len());
    &args[..end]
}

/// Meaning of the columns a compute produces: `Some((field, component))` or ignored.
type Columns = Vec<Option<(ContactField, u8)>>;

impl InputScript {
    /// Reads `path`.
    pub fn read(path: impl AsRef<Path>) -> Result<InputScript, ReadError> {
        let path = path.as_ref();
        let text = std::fs::read(path).map_err(|e| ReadError::io(path, &e))?;
        Ok(Self::parse(path, &String::from_utf8_lossy(&text)))
    }

    /// Parses script text (comments and `&` continuations handled).
    pub fn parse(path: impl Into<PathBuf>, text: &str) -> InputScript {
        let mut s = InputScript {
            path: path.into(),
            ..Default::default()
        };
        let mut pending = String::new();
        let mut first_line = 0;
        for (i, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim_end();
            if pending.is_empty() {
                first_line = i as u64 + 1;
            }
            if let Some(head) = line.strip_suffix('&') {
                pending.push_str(head);
                pending.push(' ');
                continue;
            }
            pending.push_str(line);
            let words: Vec<String> = pending.split_whitespace().map(str::to_string).collect();
            pending.clear();
            match words.first().map(String::as_str) {
                Some("compute") if words.len() >= 4 => {
                    s.computes.insert(
                        words[1].clone(),
                        ComputeDef {
                            id: words[1].clone(),
                            style: words[3].clone(),
                            args: words[4..].to_vec(),
                            line: first_line,
                        },
                    );
                }
                Some("uncompute") if words.len() >= 2 => {
                    s.computes.remove(&words[1]);
                }
                Some("dump") if words.len() >= 5 => s.dumps.push(DumpDef {
                    id: words[1].clone(),
                    style: words[3].clone(),
                    every: words[4].parse().ok(),
                    file: words.get(5).cloned().unwrap_or_default(),
                    args: words.get(6..).map(<[String]>::to_vec).unwrap_or_default(),
                    line: first_line,
                }),
                _ => {}
            }
        }
        s
    }

    /// The computes of a granular contact style (`pair/gran/local`, `wall/gran/local`).
    pub fn granular_computes(&self) -> impl Iterator<Item = &ComputeDef> {
        self.computes
            .values()
            .filter(|c| c.style == "pair/gran/local" || c.style == "wall/gran/local")
    }

    fn columns_of(&self, c: &ComputeDef) -> Result<(Columns, bool), SpecError> {
        let at = |msg: String| SpecError(format!("{}:{}: {msg}", self.path.display(), c.line));
        match c.style.as_str() {
            "pair/gran/local" | "wall/gran/local" => {
                let wall = c.style == "wall/gran/local";
                let kws: Vec<&str> = c.args.iter().map(String::as_str).collect();
                let l = ContactLayout::from_liggghts_keywords(&kws, wall).map_err(|e| at(e.0))?;
                Ok((l.columns, wall))
            }
            "pair/local" => {
                let mut cols = Vec::new();
                for a in values(&c.args) {
                    use ContactField as F;
                    cols.push(match a.as_str() {
                        // With pair_style granular: fx fy fz are the normal force on atom I,
                        // p1-p3 the tangential force, p10-p12 the branch vector xI - xJ
                        // (verified with lmp; docs/formats.md).
                        "fx" => Some((F::Fn, 0)),
                        "fy" => Some((F::Fn, 1)),
                        "fz" => Some((F::Fn, 2)),
                        "p1" => Some((F::Ft, 0)),
                        "p2" => Some((F::Ft, 1)),
                        "p3" => Some((F::Ft, 2)),
                        "p10" => Some((F::Branch, 0)),
                        "p11" => Some((F::Branch, 1)),
                        "p12" => Some((F::Branch, 2)),
                        "cutoff" | "dist" | "eng" | "force" => None,
                        a if a.starts_with('p') && a[1..].parse::<u32>().is_ok() => None,
                        other => return Err(at(format!("pair/local value `{other}` is not known to granavg; give --contact-columns"))),
                    });
                }
                Ok((cols, false))
            }
            "property/local" => {
                let mut cols = Vec::new();
                for a in values(&c.args) {
                    cols.push(match a.as_str() {
                        "patom1" => Some((ContactField::Id1, 0)),
                        "patom2" => Some((ContactField::Id2, 0)),
                        _ => None,
                    });
                }
                Ok((cols, false))
            }
            other => Err(at(format!(
                "compute {} has style {other}, which granavg does not read contacts from",
                c.id
            ))),
        }
    }

    /// The layout of a `dump local` file whose ENTRIES header is `header`: each `c_ID[k]`
    /// token is looked up in compute `ID`. `Ok(None)` where the header names no compute of
    /// this script.
    pub fn layout_for_header(&self, header: &[String]) -> Result<Option<ContactLayout>, SpecError> {
        let mut layout = ContactLayout {
            columns: Vec::with_capacity(header.len()),
            wall: false,
            origin: format!("--input-script {}", self.path.display()),
        };
        let mut found = false;
        let mut cache: HashMap<&str, (Columns, bool)> = HashMap::new();
        for tok in header {
            let Some(rest) = tok.strip_prefix("c_") else {
                layout.columns.push(None);
                continue;
            };
            let (id, k) = match rest.split_once('[') {
                Some((id, k)) => (
                    id,
                    k.strip_suffix(']').and_then(|k| k.parse::<usize>().ok()),
                ),
                None => (rest, Some(1)),
            };
            let Some(c) = self.computes.get(id) else {
                return Err(SpecError(format!(
                    "{}: the header's column {tok} names compute {id}, which the input script does not define",
                    self.path.display()
                )));
            };
            if !cache.contains_key(id) {
                cache.insert(id, self.columns_of(c)?);
            }
            let (cols, wall) = &cache[id];
            found = true;
            layout.wall |= *wall;
            let Some(k) = k else {
                return Err(SpecError(format!("column {tok} is not c_ID[k]")));
            };
            match k.checked_sub(1).and_then(|i| cols.get(i)) {
                Some(m) => layout.columns.push(*m),
                None => {
                    return Err(SpecError(format!(
                        "{}:{}: compute {id} has {} columns, the file's header asks for {tok}",
                        self.path.display(),
                        c.line,
                        cols.len()
                    )))
                }
            }
        }
        if !found {
            return Ok(None);
        }
        // LAMMPS pair/local gives the normal and tangential parts, never their sum; nothing
        // to add. Duplicates (the same compute twice) would be ambiguous.
        for (i, a) in layout.columns.iter().enumerate() {
            if a.is_some() && layout.columns[..i].contains(a) {
                return Err(SpecError(format!(
                    "the header names {} twice",
                    a.map(|(f, _)| f.name()).unwrap_or("?")
                )));
            }
        }
        layout.check_complete().map_err(SpecError)?;
        Ok(Some(layout))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn liggghts_script_with_continuation() {
        let s = InputScript::parse(
            "in.x",
            "# a comment\ncompute cpgl all pair/gran/local pos vel &\n  id force contactPoint # end\n\
             dump dc all local 1000 contacts.* c_cpgl[1] c_cpgl[2]\n",
        );
        let c = &s.computes["cpgl"];
        assert_eq!(c.style, "pair/gran/local");
        assert_eq!(c.args, ["pos", "vel", "id", "force", "contactPoint"]);
        assert_eq!(c.line, 2);
        assert_eq!(s.dumps[0].file, "contacts.*");
        assert_eq!(s.dumps[0].line, 4);
        let header: Vec<String> = (1..=21).map(|k| format!("c_cpgl[{k}]")).collect();
        let l = s.layout_for_header(&header).unwrap().unwrap();
        assert_eq!(l.find(ContactField::Id1).unwrap()[0], 12);
        assert_eq!(l.find(ContactField::Cp).unwrap(), [18, 19, 20]);
        let mut too_long = header.clone();
        too_long.push("c_cpgl[22]".into());
        assert_eq!(
            s.layout_for_header(&too_long).unwrap_err().0,
            "in.x:2: compute cpgl has 21 columns, the file's header asks for c_cpgl[22]"
        );
    }

    #[test]
    fn lammps_pair_local_with_property_local() {
        let s = InputScript::parse(
            "in.lmp",
            "compute pl all pair/local fx fy fz p1 p2 p3 p4 p10 p11 p12 cutoff radius\n\
             compute pa all property/local patom1 patom2 cutoff radius\n",
        );
        let header: Vec<String> = ["index", "c_pa[1]", "c_pa[2]"]
            .iter()
            .map(|s| s.to_string())
            .chain((1..=10).map(|k| format!("c_pl[{k}]")))
            .collect();
        let l = s.layout_for_header(&header).unwrap().unwrap();
        assert_eq!(l.find(ContactField::Id1).unwrap()[0], 1);
        assert_eq!(l.find(ContactField::Id2).unwrap()[0], 2);
        assert_eq!(l.find(ContactField::Fn).unwrap(), [3, 4, 5]);
        assert_eq!(l.find(ContactField::Ft).unwrap(), [6, 7, 8]);
        assert_eq!(l.find(ContactField::Branch).unwrap(), [10, 11, 12]);
        assert!(!l.has(ContactField::Force));
    }
}
