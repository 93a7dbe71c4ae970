//! ASCII legacy VTK (`# vtk DataFile Version ...`), as `yade.export.VTKExporter` and LIGGGHTS
//! write it.
//!
//! A parser of our own rather than vtkio's: errors must name the line, and a malformed file
//! must give an error, never a panic (vtkio panics on some real files; see
//! docs/formats-yade-mercury.md).

use super::data::{CellKind, VtkData};
use super::tokens::{parse_finite, Tokens};
use crate::error::ReadError;
use std::path::Path;

/// Parses the legacy VTK `text` of `path` into `out` (buffers reused).
pub fn parse_legacy(path: &Path, text: &str, out: &mut VtkData) -> Result<(), ReadError> {
    out.clear();
    let err = |line: u64, msg: String| ReadError::at_line(path, line, msg);
    let mut lines = text.lines();
    let first = lines.next().unwrap_or("");
    if !first.starts_with("# vtk DataFile") {
        return Err(err(
            1,
            format!(
                "expected '# vtk DataFile Version ...', found '{}'",
                clip(first)
            ),
        ));
    }
    let mut tok = Tokens::new(text);
    tok.rest_of_line(); // version line
    tok.rest_of_line(); // title line (free text)
    match tok.next_token() {
        Some((t, _)) if t.eq_ignore_ascii_case("ASCII") => {}
        Some((t, l)) if t.eq_ignore_ascii_case("BINARY") => {
            return Err(err(
                l,
                "binary legacy VTK is not supported (expected ASCII)".into(),
            ))
        }
        Some((t, l)) => return Err(err(l, format!("expected ASCII, found '{}'", clip(t)))),
        None => return Err(err(tok.line(), "file ends before the ASCII line".into())),
    }
    // Which attribute section (POINT_DATA or CELL_DATA) we are in, and its tuple count.
    let mut section: Option<(bool, usize)> = None;
    while let Some((key, line)) = tok.next_token() {
        let k = key.to_ascii_uppercase();
        match k.as_str() {
            "DATASET" => {
                let (t, _) = expect(&mut tok, path, "a dataset type after DATASET")?;
                out.dataset.push_str(t);
            }
            "POINTS" => {
                let n = count(&mut tok, path, "POINTS")?;
                let _ty = expect(&mut tok, path, "a data type after POINTS n")?;
                out.points_line = line;
                read_numbers(&mut tok, path, 3 * n, &mut out.points, "POINTS", line)?;
            }
            "VERTICES" | "LINES" | "POLYGONS" | "CELLS" => {
                let n = count(&mut tok, path, &k)?;
                let size = count(&mut tok, path, &k)?;
                out.cell_kind = match k.as_str() {
                    "VERTICES" => CellKind::Vertices,
                    "LINES" => CellKind::Lines,
                    "POLYGONS" => CellKind::Polygons,
                    _ => CellKind::Cells,
                };
                out.cells_line = line;
                let npts = out.n_points();
                // VTK 5.1 legacy (LIGGGHTS writes it): `OFFSETS type` with n values (the first
                // 0), then `CONNECTIVITY type` with `size` values.
                let mut peek = tok.clone();
                if matches!(peek.next_token(), Some((t, _)) if t.eq_ignore_ascii_case("OFFSETS")) {
                    tok.next_token();
                    expect(&mut tok, path, "a type after OFFSETS")?;
                    let mut offs = Vec::new();
                    read_numbers(&mut tok, path, n, &mut offs, "OFFSETS", line)?;
                    let (t, l) = expect(&mut tok, path, "CONNECTIVITY")?;
                    if !t.eq_ignore_ascii_case("CONNECTIVITY") {
                        return Err(err(
                            l,
                            format!("expected CONNECTIVITY, found '{}'", clip(t)),
                        ));
                    }
                    expect(&mut tok, path, "a type after CONNECTIVITY")?;
                    let mut conn = Vec::new();
                    read_numbers(&mut tok, path, size, &mut conn, "CONNECTIVITY", l)?;
                    let mut prev = 0usize;
                    for (c, &o) in offs.iter().enumerate() {
                        if o.fract() != 0.0
                            || o < prev as f64
                            || o > size as f64
                            || (c == 0 && o != 0.0)
                        {
                            return Err(err(
                                line,
                                format!(
                                    "{k} offset {c} is {o}: offsets must rise from 0 to {size}"
                                ),
                            ));
                        }
                        prev = o as usize;
                        if c > 0 {
                            out.offsets.push(prev);
                        }
                    }
                    for &p in &conn {
                        if p.fract() != 0.0 || p < 0.0 || p >= npts as f64 {
                            return Err(err(
                                l,
                                format!("{k} names point {p}, but there are {npts} points"),
                            ));
                        }
                        out.connectivity.push(p as usize);
                    }
                    continue;
                }
                let mut used = 0usize;
                for c in 0..n {
                    let (m, l) = int_token(&mut tok, path, &format!("{k} cell {c}: point count"))?;
                    used += m + 1;
                    if used > size {
                        return Err(err(
                            l,
                            format!("{k} cells use more than the {size} values the header gives"),
                        ));
                    }
                    for _ in 0..m {
                        let (p, l) =
                            int_token(&mut tok, path, &format!("{k} cell {c}: a point index"))?;
                        if p >= npts {
                            return Err(err(
                                l,
                                format!(
                                    "{k} cell {c} names point {p}, but there are {npts} points"
                                ),
                            ));
                        }
                        out.connectivity.push(p);
                    }
                    out.offsets.push(out.connectivity.len());
                }
                if used != size {
                    return Err(err(
                        line,
                        format!("{k} header gives {size} values, the cells use {used}"),
                    ));
                }
            }
            "CELL_TYPES" => {
                let n = count(&mut tok, path, "CELL_TYPES")?;
                for _ in 0..n {
                    int_token(&mut tok, path, "a cell type")?;
                }
            }
            "POINT_DATA" | "CELL_DATA" => {
                let n = count(&mut tok, path, &k)?;
                let is_point = k == "POINT_DATA";
                let expected = if is_point {
                    out.n_points()
                } else {
                    out.n_cells()
                };
                if n != expected {
                    return Err(err(
                        line,
                        format!(
                            "{k} {n} does not match the {expected} {}",
                            if is_point { "points" } else { "cells" }
                        ),
                    ));
                }
                section = Some((is_point, n));
            }
            "SCALARS" | "VECTORS" | "NORMALS" | "TENSORS" => {
                let (is_point, n) = section
                    .ok_or_else(|| err(line, format!("{k} before POINT_DATA or CELL_DATA")))?;
                let (name, _) = expect(&mut tok, path, &format!("a name after {k}"))?;
                let name = name.to_string();
                let _ty = expect(&mut tok, path, &format!("a data type after {k} {name}"))?;
                let mut comps = match k.as_str() {
                    "TENSORS" => 9,
                    "SCALARS" => 1,
                    _ => 3,
                };
                if k == "SCALARS" {
                    // Optional component count, then an optional LOOKUP_TABLE line.
                    let rest = tok.rest_of_line();
                    if !rest.is_empty() {
                        comps = match rest.parse::<usize>() {
                            Ok(c) if (1..=4).contains(&c) => c,
                            _ => {
                                return Err(err(
                                    line,
                                    format!(
                                    "SCALARS {name}: expected a component count 1..4, found '{}'",
                                    clip(rest)
                                ),
                                ))
                            }
                        };
                    }
                    let mut peek = tok.clone();
                    if let Some((t, _)) = peek.next_token() {
                        if t.eq_ignore_ascii_case("LOOKUP_TABLE") {
                            tok.next_token();
                            expect(&mut tok, path, "a table name after LOOKUP_TABLE")?;
                        }
                    }
                }
                read_array(&mut tok, path, out, (is_point, n), &name, comps, line)?;
            }
            "FIELD" => {
                let (is_point, n) = section
                    .ok_or_else(|| err(line, "FIELD before POINT_DATA or CELL_DATA".into()))?;
                expect(&mut tok, path, "a name after FIELD")?;
                let m = count(&mut tok, path, "FIELD")?;
                for _ in 0..m {
                    let (name, l) = expect(&mut tok, path, "a FIELD array name")?;
                    let name = name.to_string();
                    let comps = count(&mut tok, path, &name)?;
                    let tuples = count(&mut tok, path, &name)?;
                    expect(&mut tok, path, "a data type")?;
                    if tuples != n || comps == 0 || comps > 9 {
                        return Err(err(
                            l,
                            format!("FIELD array {name}: {comps} components × {tuples} tuples, expected 1..9 × {n}"),
                        ));
                    }
                    read_array(&mut tok, path, out, (is_point, n), &name, comps, l)?;
                }
            }
            "METADATA" => {
                // Free-form until an empty line: skip it.
                tok.rest_of_line();
                loop {
                    let l = tok.rest_of_line();
                    if l.is_empty() {
                        break;
                    }
                }
            }
            _ => {
                return Err(err(
                    line,
                    format!(
                        "unexpected '{}' (expected a VTK section keyword)",
                        clip(key)
                    ),
                ))
            }
        }
    }
    if out.points_line == 0 {
        return Err(ReadError::at_line(
            path,
            tok.line(),
            "file ends without a POINTS section",
        ));
    }
    Ok(())
}

fn clip(s: &str) -> String {
    let mut c: String = s.chars().take(40).collect();
    if s.chars().count() > 40 {
        c.push('…');
    }
    c
}

fn expect<'a>(tok: &mut Tokens<'a>, path: &Path, what: &str) -> Result<(&'a str, u64), ReadError> {
    tok.next_token()
        .ok_or_else(|| ReadError::at_line(path, tok.line(), format!("file ends, expected {what}")))
}

fn int_token(tok: &mut Tokens<'_>, path: &Path, what: &str) -> Result<(usize, u64), ReadError> {
    let (t, l) = expect(tok, path, what)?;
    t.parse::<usize>().map(|v| (v, l)).map_err(|_| {
        ReadError::at_line(
            path,
            l,
            format!(
                "{what}: expected a non-negative integer, found '{}'",
                clip(t)
            ),
        )
    })
}

fn count(tok: &mut Tokens<'_>, path: &Path, what: &str) -> Result<usize, ReadError> {
    int_token(tok, path, &format!("the count after {what}")).map(|(v, _)| v)
}

/// Reads the values of one data array, `comps` per tuple, into a recycled point- or
/// cell-data array of `out` (`section`: whether the section is POINT_DATA, and its tuple
/// count), named `name`, its header at `line`. SCALARS/VECTORS/NORMALS/TENSORS and each
/// array of a FIELD land here alike.
fn read_array(
    tok: &mut Tokens<'_>,
    path: &Path,
    out: &mut VtkData,
    (is_point, n): (bool, usize),
    name: &str,
    comps: usize,
    line: u64,
) -> Result<(), ReadError> {
    let a = if is_point {
        out.push_point_array()
    } else {
        out.push_cell_array()
    };
    a.name.push_str(name);
    a.components = comps;
    a.line = line;
    read_numbers(tok, path, comps * n, &mut a.values, name, line)
}

/// Reads `n` finite numbers; the buffer grows as values arrive, never from the header count.
fn read_numbers(
    tok: &mut Tokens<'_>,
    path: &Path,
    n: usize,
    out: &mut Vec<f64>,
    what: &str,
    start_line: u64,
) -> Result<(), ReadError> {
    out.clear();
    let mut last = start_line;
    for i in 0..n {
        match tok.next_token() {
            Some((t, l)) => match parse_finite(t) {
                Some(v) => {
                    out.push(v);
                    last = l;
                }
                None => {
                    return Err(ReadError::at_line(
                        path,
                        l,
                        format!(
                            "{what}: value {} of {n} is '{}', expected a finite number",
                            i + 1,
                            clip(t)
                        ),
                    ))
                }
            },
            None => {
                return Err(ReadError::at_line(
                    path,
                    last,
                    format!("{what} (line {start_line}): file ends after {i} of {n} values"),
                ))
            }
        }
    }
    Ok(())
}
