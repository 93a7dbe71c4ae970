//! `yade.export.text` / `textExt` files: `#format <name>` on the first line, `#` comment
//! lines, then one sphere per line, tab-separated, numbers written with `%g` (6 significant
//! digits). Positions are YADE's `state.pos`, not wrapped into a periodic cell; the files carry
//! no cell, no time and no interactions.

use crate::error::ReadError;
use crate::vtk::tokens::parse_finite;
use granavg_model::{Dimension, Snapshot, Vector};
use std::path::Path;

#[derive(Clone, Copy, PartialEq)]
enum Col {
    Id,
    X,
    Y,
    Z,
    R,
    Mat,
    Mass,
    V(usize),
    W(usize),
    Ignore,
}

/// Reads a YADE text export into `snap.particles` (buffers reused; sorted by id). Formats:
/// `x_y_z_r`, `x_y_z_r_matId` (matId → type), `id_x_y_z_r_matId`, and `x_y_z_r_attrs` whose
/// last comment line `# x y z r <names>` names the columns (`id`, `mass`, `vx vy vz`,
/// `wx wy wz` are understood, others ignored). YADE writes that line only from the user's
/// `comment=`; without it the columns after x y z r have no names and are ignored. Without an id column, ids are the row order
/// (YADE's body ids only when every body is a sphere).
pub fn read_text(path: &Path, text: &str, snap: &mut Snapshot) -> Result<(), ReadError> {
    let p = &mut snap.particles;
    p.clear();
    p.set_all_absent();
    snap.dimension = Dimension::Three;
    let mut lines = text.lines().enumerate();
    let (_, first) = lines.next().unwrap_or((0, ""));
    let format = first
        .strip_prefix("#format ")
        .map(str::trim)
        .ok_or_else(|| {
            ReadError::at_line(
                path,
                1,
                format!("expected '#format <name>', found '{}'", clip(first)),
            )
        })?;
    let mut cols: Vec<Col> = match format {
        "x_y_z_r" => vec![Col::X, Col::Y, Col::Z, Col::R],
        "x_y_z_r_matId" => vec![Col::X, Col::Y, Col::Z, Col::R, Col::Mat],
        "id_x_y_z_r_matId" => vec![Col::Id, Col::X, Col::Y, Col::Z, Col::R, Col::Mat],
        "x_y_z_r_attrs" => vec![Col::X, Col::Y, Col::Z, Col::R],
        other => {
            return Err(ReadError::at_line(
                path,
                1,
                format!("format '{other}' is not supported (expected x_y_z_r, x_y_z_r_matId, id_x_y_z_r_matId or x_y_z_r_attrs)"),
            ))
        }
    };
    let mut header_line = 0u64;
    let mut n_rows = 0u64;
    for (i, line) in lines {
        let lno = i as u64 + 1;
        let t = line.trim();
        if t.is_empty() {
            continue;
        }
        if let Some(c) = t.strip_prefix('#') {
            if format == "x_y_z_r_attrs" {
                let names: Vec<&str> = c.split_ascii_whitespace().collect();
                if names.len() >= 4 && names[..4] == ["x", "y", "z", "r"] {
                    header_line = lno;
                    cols = names.iter().map(|n| col_of(n)).collect();
                }
            }
            continue;
        }
        if n_rows == 0 {
            let has = |c: Col| cols.contains(&c);
            if has(Col::Mat) {
                p.kind.start();
            }
            if has(Col::Mass) {
                p.mass.start();
            }
            if (0..3).all(|k| has(Col::V(k))) {
                p.velocity.start();
            }
            if (0..3).all(|k| has(Col::W(k))) {
                p.omega.start();
            }
            p.radius.start();
        }
        let mut x = [0.0; 3];
        let (mut v, mut w) = ([0.0; 3], [0.0; 3]);
        let mut id = n_rows;
        let mut seen = 0usize;
        let unnamed = format == "x_y_z_r_attrs" && header_line == 0;
        for (k, tok) in t.split_ascii_whitespace().enumerate() {
            let Some(&col) = cols.get(k).or(unnamed.then_some(&Col::Ignore)) else {
                return Err(ReadError::at_line(
                    path,
                    lno,
                    format!("row has more than the {} columns of {format}", cols.len()),
                ));
            };
            seen += 1;
            let val = parse_finite(tok).ok_or_else(|| {
                ReadError::at_line(
                    path,
                    lno,
                    format!(
                        "column {} is '{}', expected a finite number",
                        k + 1,
                        clip(tok)
                    ),
                )
            })?;
            let int = |what: &str| -> Result<u64, ReadError> {
                if val < 0.0 || val.fract() != 0.0 || val > 9.0e15 {
                    Err(ReadError::at_line(
                        path,
                        lno,
                        format!(
                            "column {} ({what}) is {tok}, expected a non-negative integer",
                            k + 1
                        ),
                    ))
                } else {
                    Ok(val as u64)
                }
            };
            match col {
                Col::Id => id = int("id")?,
                Col::X => x[0] = val,
                Col::Y => x[1] = val,
                Col::Z => x[2] = val,
                Col::R => {
                    if val <= 0.0 {
                        return Err(ReadError::at_line(
                            path,
                            lno,
                            format!("radius {tok} is not positive"),
                        ));
                    }
                    p.radius.push(val)
                }
                Col::Mat => {
                    let m = int("matId")?;
                    p.kind.push(u32::try_from(m).map_err(|_| {
                        ReadError::at_line(path, lno, format!("matId {tok} is too large"))
                    })?)
                }
                Col::Mass => p.mass.push(val),
                Col::V(c) => v[c] = val,
                Col::W(c) => w[c] = val,
                Col::Ignore => {}
            }
        }
        if seen < cols.len() || (seen > cols.len() && !unnamed) {
            return Err(ReadError::at_line(
                path,
                lno,
                format!("row has {seen} columns, {format} has {}", cols.len()),
            ));
        }
        p.id.push(id);
        p.position.push(Vector::from(x));
        if p.velocity.is_present() {
            p.velocity.push(Vector::from(v));
        }
        if p.omega.is_present() {
            p.omega.push(Vector::from(w));
        }
        n_rows += 1;
    }
    let _ = header_line;
    if n_rows == 0 {
        p.radius.start();
    }
    p.sort_by_id(&mut Vec::new());
    if let Some(id) = p.repeated_id() {
        return Err(ReadError::in_file(
            path,
            format!("duplicate particle id {id}"),
        ));
    }
    Ok(())
}

fn col_of(name: &str) -> Col {
    match name {
        "x" => Col::X,
        "y" => Col::Y,
        "z" => Col::Z,
        "r" => Col::R,
        "id" => Col::Id,
        "matId" => Col::Mat,
        "mass" => Col::Mass,
        "vx" => Col::V(0),
        "vy" => Col::V(1),
        "vz" => Col::V(2),
        "wx" => Col::W(0),
        "wy" => Col::W(1),
        "wz" => Col::W(2),
        _ => Col::Ignore,
    }
}

fn clip(s: &str) -> String {
    s.chars().take(40).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attrs_format_names_its_columns() {
        let t = "#format x_y_z_r_attrs\n# x y z r id vx vy vz\n1\t2\t3\t0.5\t7\t0.1\t0.2\t0.3\n";
        let mut s = Snapshot::default();
        read_text(Path::new("a.txt"), t, &mut s).unwrap();
        assert_eq!(s.particles.id, vec![7]);
        assert_eq!(
            s.particles.velocity.get().unwrap()[0],
            Vector::new(0.1, 0.2, 0.3)
        );
        assert!(s.particles.omega.get().is_none());
    }

    #[test]
    fn attrs_format_without_its_names_line_reads_x_y_z_r() {
        // The head of yade.export.textExt(format="x_y_z_r_attrs", attrs=["b.state.mass",
        // "b.state.vel", "b.id"]) without comment= (YADE 2023.02a): no names line.
        let t = "#format x_y_z_r_attrs\n0.000797399\t0.00344351\t0.00112631\t0.000718033\t4.03176e-06\t-9.3805e-05\t-1.61829e-05\t-1.37074e-05\t0\n0.00459127\t0.000550233\t0.00120934\t0.000714098\t3.96585e-06\t8.7293e-06\t2.67025e-05\t2.36616e-07\t1\n";
        let mut s = Snapshot::default();
        read_text(Path::new("a.txt"), t, &mut s).unwrap();
        assert_eq!(s.particles.id, vec![0, 1]);
        assert_eq!(
            s.particles.radius.get().unwrap(),
            &[0.000718033, 0.000714098]
        );
        assert_eq!(
            s.particles.position[1],
            Vector::new(0.00459127, 0.000550233, 0.00120934)
        );
        assert!(s.particles.mass.get().is_none() && s.particles.velocity.get().is_none());
    }
}
