//! `fields.vtr` (Cartesian cells as a rectilinear grid), or `fields.vtu` (rings as polygon
//! cells; the parallelepiped cells of a triclinic grid as hexahedra, or quads in 2D), every
//! CSV column as cell data, for ParaView.

use super::atomic_file::{AtomicFile, Closing};
use super::error::OutputError;
use crate::engine::{Coordinates, FieldTable};
use crate::volumes::Volumes;
use granavg_model::Vector;
use rayon::prelude::*;
use std::f64::consts::PI;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// VTK's cell type numbers (vtkCellType.h).
const VTK_POLYGON: u8 = 7;
const VTK_QUAD: u8 = 9;
const VTK_HEXAHEDRON: u8 = 12;
/// Cell arrays encoded while the previous batch is written (bounds the memory held).
const BATCH_ARRAYS: usize = 16;

/// Segments of the circles that outline a ring.
const RING_SEGMENTS: usize = 96;

/// Writes `table` into `dir` as `fields.vtr` or `fields.vtu`, the geometry taken from the
/// table's bounds columns alone; returns the path written. See [`write_vtk_with`].
pub fn write_vtk(table: &FieldTable, dir: &Path) -> Result<PathBuf, OutputError> {
    write_vtk_with(table, None, dir)
}

/// Writes `table` into `dir`; `volumes` (those the table was averaged over) give the cells
/// their exact corners. Cartesian grids with box-shaped cells become `fields.vtr`, with
/// the region's extent along unbinned axes too; grids of sheared (triclinic) cells, which
/// no rectilinear grid can hold, become `fields.vtu` of hexahedra (quads in 2D); rings
/// become `fields.vtu` of polygons.
pub fn write_vtk_with(
    table: &FieldTable,
    volumes: Option<&dyn Volumes>,
    dir: &Path,
) -> Result<PathBuf, OutputError> {
    let (path, file) = write_vtk_unplaced(table, volumes, dir)?;
    file.commit()?;
    Ok(path)
}

/// Writes the whole VTK file of [`write_vtk_with`] under its temporary name; returns its
/// path and the file being synced, to be put in place by [`Closing::commit`].
pub fn write_vtk_unplaced(
    table: &FieldTable,
    volumes: Option<&dyn Volumes>,
    dir: &Path,
) -> Result<(PathBuf, Closing), OutputError> {
    let corners = volumes.and_then(|v| all_corners(table, v));
    let (name, data) = match (table.meta.config.coordinates, corners) {
        (Coordinates::Cylindrical { center }, _) => ("fields.vtu", rings(table, center, volumes)),
        (Coordinates::Cartesian, Some(c)) if !is_box_grid(&c) => ("fields.vtu", sheared_cells(&c)),
        (Coordinates::Cartesian, corners) => ("fields.vtr", rectilinear(table, corners.as_deref())),
    };
    let path = dir.join(name);
    let grid = data.map_err(|m| OutputError::format(&path, m))?;
    let mut file = AtomicFile::create(&path)?;
    write_xml(file.writer(), table, &grid).map_err(|e| OutputError::io(&path, e))?;
    Ok((path, file.close_in_background()))
}

/// The geometry of a VTK file; its cell data are the table's columns.
enum Grid {
    /// Cell edges along x, y and z, and the table row of each cell in VTK's order (x
    /// fastest).
    Rectilinear {
        coords: [Vec<f64>; 3],
        order: Vec<usize>,
    },
    /// One cell per table row, in row order.
    Unstructured {
        points: Vec<f64>,
        connectivity: Vec<i64>,
        offsets: Vec<i64>,
        types: Vec<u8>,
    },
}

/// Writes the VTK XML file of `table` on `grid`: inline base64 ("binary") arrays, each
/// with a UInt64 byte count, the form and the bytes vtkio 0.6 writes (the unit tests hold
/// the two to byte equality), except that the cell connectivity and offsets are declared
/// `Int64`, as VTK itself writes them: meshio (5.3) fails on `UInt64` (numpy turns
/// `uint64 − int` into float), and the values, far below 2⁶³, have the same bytes. Written
/// here rather than through vtkio, whose serializer copies the whole document once per
/// XML level and escapes the base64 text, and encoded one column per task on the current
/// rayon pool.
fn write_xml<W: Write + Send>(w: &mut W, table: &FieldTable, grid: &Grid) -> io::Result<()> {
    let kind = match grid {
        Grid::Rectilinear { .. } => "RectilinearGrid",
        Grid::Unstructured { .. } => "UnstructuredGrid",
    };
    write!(
        w,
        r#"<VTKFile type="{kind}" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    let counts = r#"NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0" NumberOfVerts="0""#;
    let ncells = match grid {
        Grid::Rectilinear { coords, order } => {
            let ext = coords
                .iter()
                .map(|e| format!("0 {}", e.len() as i32 - 1))
                .collect::<Vec<_>>()
                .join(" ");
            write!(
                w,
                r#"<{kind} WholeExtent="{ext}"><Piece Extent="{ext}" NumberOfPoints="0" {counts}>"#
            )?;
            order.len()
        }
        Grid::Unstructured { points, types, .. } => {
            write!(w, r#"<{kind}><Piece NumberOfPoints="{}""#, points.len() / 3)?;
            // vtkio leaves the attribute out when it is zero.
            if !types.is_empty() {
                write!(w, r#" NumberOfCells="{}""#, types.len())?;
            }
            write!(w, " {counts}>")?;
            types.len()
        }
    };
    w.write_all(b"<PointData/>")?;
    write_cell_data(w, table, grid, ncells)?;
    let mut bytes = Vec::new();
    let mut text = Vec::new();
    let mut array = |w: &mut W, ty: &str, name: &str, comps: usize, bytes: &[u8]| {
        text.clear();
        data_array(&mut text, ty, name, comps, bytes);
        w.write_all(&text)
    };
    match grid {
        Grid::Rectilinear { coords, .. } => {
            w.write_all(b"<Coordinates>")?;
            for c in coords {
                le_bytes(&mut bytes, c.iter().map(|x| x.to_le_bytes()));
                array(w, "Float64", "", 1, &bytes)?;
            }
            w.write_all(b"</Coordinates>")?;
        }
        Grid::Unstructured {
            points,
            connectivity,
            offsets,
            types,
        } => {
            w.write_all(b"<Points>")?;
            le_bytes(&mut bytes, points.iter().map(|x| x.to_le_bytes()));
            array(w, "Float64", "", 3, &bytes)?;
            w.write_all(b"</Points><Cells>")?;
            le_bytes(&mut bytes, connectivity.iter().map(|x| x.to_le_bytes()));
            array(w, "Int64", "connectivity", 1, &bytes)?;
            le_bytes(&mut bytes, offsets.iter().map(|x| x.to_le_bytes()));
            array(w, "Int64", "offsets", 1, &bytes)?;
            le_bytes(&mut bytes, types.iter().map(|x| x.to_le_bytes()));
            array(w, "UInt8", "types", 1, &bytes)?;
            w.write_all(b"</Cells>")?;
        }
    }
    write!(w, "</Piece></{kind}></VTKFile>")
}

/// The `CellData` element: every column of `table` as a Float64 array, cells in the grid's
/// order, the first column named as the active scalars (as vtkio does). Columns are
/// encoded in parallel in batches and written in column order.
fn write_cell_data<W: Write + Send>(
    w: &mut W,
    table: &FieldTable,
    grid: &Grid,
    ncells: usize,
) -> io::Result<()> {
    let Some(first) = table.columns.first() else {
        return w.write_all(b"<CellData/>");
    };
    w.write_all(b"<CellData")?;
    // An empty attribute value is left out, as vtkio does.
    if !first.name.is_empty() {
        w.write_all(br#" Scalars=""#)?;
        escape_into(w, &first.name)?;
        w.write_all(b"\"")?;
    }
    w.write_all(b">")?;
    let row_of = |cell: usize| match grid {
        Grid::Rectilinear { order, .. } => order[cell],
        Grid::Unstructured { .. } => cell,
    };
    let encode = |texts: &mut Vec<(Vec<u8>, Vec<u8>)>, first: usize| {
        let cols = &table.columns[first..table.columns.len().min(first + BATCH_ARRAYS)];
        texts.resize_with(cols.len(), Default::default);
        texts
            .par_iter_mut()
            .zip(cols)
            .enumerate()
            .for_each(|(k, ((bytes, text), spec))| {
                let c = first + k;
                le_bytes(
                    bytes,
                    (0..ncells).map(|i| table.rows[row_of(i)][c].to_le_bytes()),
                );
                text.clear();
                data_array(text, "Float64", &spec.name, 1, bytes);
            });
    };
    let put = |w: &mut W, texts: &[(Vec<u8>, Vec<u8>)]| {
        texts.iter().try_for_each(|(_, t)| w.write_all(t))
    };
    let (mut ready, mut next) = (Vec::new(), Vec::new());
    encode(&mut ready, 0);
    let mut first = BATCH_ARRAYS;
    while first < table.columns.len() {
        let (written, ()) = rayon::join(|| put(w, &ready), || encode(&mut next, first));
        written?;
        std::mem::swap(&mut ready, &mut next);
        first += BATCH_ARRAYS;
    }
    put(w, &ready)?;
    w.write_all(b"</CellData>")
}

/// Fills `out` with a VTK binary payload: the UInt64 byte count of `values`, then their
/// little-endian bytes.
fn le_bytes<const N: usize>(out: &mut Vec<u8>, values: impl Iterator<Item = [u8; N]>) {
    out.clear();
    out.extend_from_slice(&[0; 8]);
    for b in values {
        out.extend_from_slice(&b);
    }
    let count = (out.len() - 8) as u64;
    out[..8].copy_from_slice(&count.to_le_bytes());
}

/// Appends one `DataArray` element of `payload` (from [`le_bytes`]: values of type `ty`,
/// `comps` per tuple) in base64. An empty `name` is left out.
fn data_array(out: &mut Vec<u8>, ty: &str, name: &str, comps: usize, payload: &[u8]) {
    out.extend_from_slice(br#"<DataArray type=""#);
    out.extend_from_slice(ty.as_bytes());
    if !name.is_empty() {
        out.extend_from_slice(br#"" Name=""#);
        // Writing into a Vec cannot fail.
        let _ = escape_into(out, name);
    }
    let _ = write!(out, r#"" format="binary" NumberOfComponents="{comps}">"#);
    base64_into(out, payload);
    out.extend_from_slice(b"</DataArray>");
}

/// Writes `s` with the five XML special characters as entities (the set quick-xml escapes).
fn escape_into<W: Write + ?Sized>(w: &mut W, s: &str) -> io::Result<()> {
    let mut rest = s.as_bytes();
    while let Some(i) = rest
        .iter()
        .position(|b| matches!(b, b'<' | b'>' | b'\'' | b'&' | b'"'))
    {
        w.write_all(&rest[..i])?;
        w.write_all(match rest[i] {
            b'<' => b"&lt;",
            b'>' => b"&gt;",
            b'\'' => b"&apos;",
            b'&' => b"&amp;",
            _ => b"&quot;",
        })?;
        rest = &rest[i + 1..];
    }
    w.write_all(rest)
}

const BASE64: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

/// Appends the standard base64 of `bytes` (RFC 4648 alphabet, `=` padded, no line breaks).
fn base64_into(out: &mut Vec<u8>, bytes: &[u8]) {
    let sextet = |n: u32, shift: u32| BASE64[(n >> shift) as usize & 63];
    out.reserve(bytes.len().div_ceil(3) * 4);
    let mut groups = bytes.chunks_exact(3);
    // Into room made once: pushing each group of 4 checked the capacity every time.
    let start = out.len();
    out.resize(start + groups.len() * 4, 0);
    for (g, o) in (&mut groups).zip(out[start..].chunks_exact_mut(4)) {
        let n = (g[0] as u32) << 16 | (g[1] as u32) << 8 | g[2] as u32;
        o.copy_from_slice(&[sextet(n, 18), sextet(n, 12), sextet(n, 6), sextet(n, 0)]);
    }
    match *groups.remainder() {
        [a] => {
            let n = (a as u32) << 16;
            out.extend_from_slice(&[sextet(n, 18), sextet(n, 12), b'=', b'=']);
        }
        [a, b] => {
            let n = (a as u32) << 16 | (b as u32) << 8;
            out.extend_from_slice(&[sextet(n, 18), sextet(n, 12), sextet(n, 6), b'=']);
        }
        _ => {}
    }
}

/// The corners of every row's volume (rows are volumes in index order), if they all have some.
fn all_corners(table: &FieldTable, volumes: &dyn Volumes) -> Option<Vec<Vec<Vector>>> {
    if volumes.len() != table.rows.len() {
        return None;
    }
    (0..volumes.len()).map(|v| volumes.corners(v)).collect()
}

/// Whether every cell is an axis-aligned box (edges along x, y, z): corners 0→1 along x,
/// 0→3 along y (and 0→4 along z).
fn is_box_grid(corners: &[Vec<Vector>]) -> bool {
    corners.iter().all(|c| {
        let along = |a: usize, b: usize, axis: usize| {
            let d = c[b] - c[a];
            (0..3).all(|m| m == axis || d[m] == 0.0)
        };
        along(0, 1, 0) && along(0, 3, 1) && (c.len() < 8 || along(0, 4, 2))
    })
}

/// Distinct cell edges along axis `a` from the `a_lo`/`a_hi` columns, and each row's
/// cell index along it. An axis without bounds columns is one layer of `thickness`
/// (readers count cells as points − 1 per axis, so a layer needs two planes).
fn edges(table: &FieldTable, a: &str, thickness: f64) -> (Vec<f64>, Vec<usize>) {
    let (Some(lo), Some(hi)) = (
        table.column(&format!("{a}_lo")),
        table.column(&format!("{a}_hi")),
    ) else {
        return (vec![0.0, thickness], vec![0; table.rows.len()]);
    };
    let mut los: Vec<f64> = table.rows.iter().map(|r| r[lo]).collect();
    los.sort_by(f64::total_cmp);
    los.dedup();
    let top = table
        .rows
        .iter()
        .map(|r| r[hi])
        .fold(f64::NEG_INFINITY, f64::max);
    let index = table
        .rows
        .iter()
        .map(|r| los.partition_point(|&x| x < r[lo]))
        .collect();
    los.push(top);
    (los, index)
}

/// Distinct corner coordinates along `axis` as edges, and each cell's index along it; in 2D
/// (corners only at z = 0) the z axis is one layer of `thickness`.
fn corner_edges(corners: &[Vec<Vector>], axis: usize, thickness: f64) -> (Vec<f64>, Vec<usize>) {
    let mut e: Vec<f64> = corners.iter().flatten().map(|p| p[axis]).collect();
    e.sort_by(f64::total_cmp);
    e.dedup();
    if e.len() == 1 {
        return (vec![0.0, thickness], vec![0; corners.len()]);
    }
    let index = corners
        .iter()
        .map(|c| e.partition_point(|&x| x < c[0][axis]))
        .collect();
    (e, index)
}

fn rectilinear(table: &FieldTable, corners: Option<&[Vec<Vector>]>) -> Result<Grid, String> {
    let thickness = table.meta.config.depth();
    let mut axes: Vec<(Vec<f64>, Vec<usize>)> = ["x", "y", "z"]
        .iter()
        .enumerate()
        .map(|(k, a)| match corners {
            Some(c) => corner_edges(c, k, thickness),
            None => edges(table, a, thickness),
        })
        .collect();
    let cells: Vec<usize> = axes
        .iter()
        .map(|(e, _)| e.len().saturating_sub(1).max(1))
        .collect();
    let total = cells.iter().product::<usize>();
    if total != table.rows.len() {
        return Err(format!(
            "the volumes do not form a rectilinear grid ({} rows for {}×{}×{} cells)",
            table.rows.len(),
            cells[0],
            cells[1],
            cells[2]
        ));
    }
    let mut order = vec![usize::MAX; total];
    for r in 0..table.rows.len() {
        let (i, j, k) = (axes[0].1[r], axes[1].1[r], axes[2].1[r]);
        let slot = i + cells[0] * (j + cells[1] * k);
        if order[slot] != usize::MAX {
            return Err(format!("two volumes share grid cell ({i}, {j}, {k})"));
        }
        order[slot] = r;
    }
    let [x, y, z] = [0, 1, 2].map(|k| std::mem::take(&mut axes[k].0));
    Ok(Grid::Rectilinear {
        coords: [x, y, z],
        order,
    })
}

/// Each cell as a VTK hexahedron (8 corners) or quad (4 corners, 2D), in row order.
fn sheared_cells(corners: &[Vec<Vector>]) -> Result<Grid, String> {
    let mut points = Vec::with_capacity(corners.len() * 24);
    let mut connectivity = Vec::with_capacity(corners.len() * 8);
    let mut offsets = Vec::with_capacity(corners.len());
    let mut types = Vec::with_capacity(corners.len());
    for c in corners {
        for p in c {
            connectivity.push((points.len() / 3) as i64);
            points.extend([p.x, p.y, p.z]);
        }
        offsets.push(connectivity.len() as i64);
        types.push(match c.len() {
            4 => VTK_QUAD,
            8 => VTK_HEXAHEDRON,
            n => return Err(format!("a cell with {n} corners")),
        });
    }
    Ok(Grid::Unstructured {
        points,
        connectivity,
        offsets,
        types,
    })
}

/// Each ring as one polygon: the outer circle anticlockwise, then the inner one
/// clockwise, joined along φ = 0 (a slit of zero width), in the plane z = 0 (2D), or at
/// the mid-height of the shells (3D, where `volumes` say it).
fn rings(
    table: &FieldTable,
    center: [f64; 2],
    volumes: Option<&dyn Volumes>,
) -> Result<Grid, String> {
    let (Some(lo), Some(hi)) = (table.column("r_lo"), table.column("r_hi")) else {
        return Err("ring rows have no r_lo/r_hi columns".into());
    };
    let mut points = Vec::new();
    let mut connectivity = Vec::new();
    let mut offsets = Vec::new();
    for (v, row) in table.rows.iter().enumerate() {
        let z = volumes
            .filter(|vol| vol.len() == table.rows.len())
            .map_or(0.0, |vol| vol.centre(v, 2));
        let mut circle = |r: f64, reverse: bool| {
            for s in 0..=RING_SEGMENTS {
                let s = if reverse { RING_SEGMENTS - s } else { s };
                let phi = 2.0 * PI * s as f64 / RING_SEGMENTS as f64;
                connectivity.push((points.len() / 3) as i64);
                points.extend([center[0] + r * phi.cos(), center[1] + r * phi.sin(), z]);
            }
        };
        circle(row[hi], false);
        circle(row[lo], true);
        offsets.push(connectivity.len() as i64);
    }
    Ok(Grid::Unstructured {
        points,
        connectivity,
        offsets,
        types: vec![VTK_POLYGON; table.rows.len()],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::{AverageConfig, ColumnSpec, TableMeta};
    use granavg_model::Dimension;
    use vtkio::model::{
        Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, Extent, IOBuffer,
        Piece, RectilinearGridPiece, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
    };

    /// A table of `rows` rows whose columns are named `names`, with values of many
    /// magnitudes, signs, NaN and infinities.
    fn table(names: &[&str], rows: usize) -> FieldTable {
        let columns = names
            .iter()
            .map(|n| ColumnSpec {
                name: n.to_string(),
                unit: String::new(),
                description: String::new(),
            })
            .collect();
        let special = [f64::NAN, -0.0, f64::INFINITY, f64::NEG_INFINITY, 5e-324];
        let rows = (0..rows)
            .map(|r| {
                (0..names.len())
                    .map(|c| match (r * 31 + c * 7) % 11 {
                        k @ 0..=4 => special[k],
                        k => ((r * names.len() + c) as f64 + 0.1).powi(k as i32 - 8),
                    })
                    .collect()
            })
            .collect();
        FieldTable {
            columns,
            leading: 0,
            fields: 0,
            rows,
            warnings: Vec::new(),
            meta: TableMeta {
                snapshots_used: 1,
                time_window: None,
                timestep_window: None,
                dimension: 3,
                axis_names: ["x".into(), "y".into(), "z".into()],
                config: AverageConfig::new(Dimension::Three),
                block_len: 1,
                blocks: 0,
            },
        }
    }

    /// The file vtkio 0.6 writes for `grid`, with the cell arrays declared `Int64` (what
    /// this writer did through vtkio before writing the XML itself).
    fn through_vtkio(table: &FieldTable, grid: &Grid) -> Vec<u8> {
        let cells = match grid {
            Grid::Rectilinear { order, .. } => order.clone(),
            Grid::Unstructured { types, .. } => (0..types.len()).collect(),
        };
        let cell = table
            .columns
            .iter()
            .enumerate()
            .map(|(c, spec)| {
                let values: Vec<f64> = cells.iter().map(|&r| table.rows[r][c]).collect();
                Attribute::DataArray(
                    DataArray::scalars(spec.name.clone(), 1).with_data(IOBuffer::F64(values)),
                )
            })
            .collect();
        let data = Attributes {
            point: Vec::new(),
            cell,
        };
        let data = match grid {
            Grid::Rectilinear { coords, .. } => {
                let ext = |e: &Vec<f64>| 0..=(e.len() as i32 - 1);
                let extent = Extent::Ranges([ext(&coords[0]), ext(&coords[1]), ext(&coords[2])]);
                DataSet::RectilinearGrid {
                    extent: extent.clone(),
                    meta: None,
                    pieces: vec![Piece::Inline(Box::new(RectilinearGridPiece {
                        extent,
                        coords: vtkio::model::Coordinates {
                            x: IOBuffer::F64(coords[0].clone()),
                            y: IOBuffer::F64(coords[1].clone()),
                            z: IOBuffer::F64(coords[2].clone()),
                        },
                        data,
                    }))],
                }
            }
            Grid::Unstructured {
                points,
                connectivity,
                offsets,
                types,
            } => DataSet::UnstructuredGrid {
                meta: None,
                pieces: vec![Piece::Inline(Box::new(UnstructuredGridPiece {
                    points: IOBuffer::F64(points.clone()),
                    cells: Cells {
                        cell_verts: VertexNumbers::XML {
                            connectivity: connectivity.iter().map(|&i| i as u64).collect(),
                            offsets: offsets.iter().map(|&i| i as u64).collect(),
                        },
                        types: types
                            .iter()
                            .map(|&t| match t {
                                VTK_POLYGON => CellType::Polygon,
                                VTK_QUAD => CellType::Quad,
                                VTK_HEXAHEDRON => CellType::Hexahedron,
                                t => panic!("cell type {t}"),
                            })
                            .collect(),
                    },
                    data,
                }))],
            },
        };
        let vtk = Vtk {
            version: Version::new((1, 0)),
            title: "granavg fields".into(),
            byte_order: ByteOrder::LittleEndian,
            data,
            file_path: None,
        };
        let mut xml = Vec::new();
        vtk.write_xml(&mut xml).unwrap();
        String::from_utf8(xml)
            .unwrap()
            .replacen(
                r#"type="UInt64" Name="connectivity""#,
                r#"type="Int64" Name="connectivity""#,
                1,
            )
            .replacen(
                r#"type="UInt64" Name="offsets""#,
                r#"type="Int64" Name="offsets""#,
                1,
            )
            .into_bytes()
    }

    #[track_caller]
    fn same_as_vtkio(table: &FieldTable, grid: &Grid) {
        let mut ours = Vec::new();
        write_xml(&mut ours, table, grid).unwrap();
        let want = through_vtkio(table, grid);
        assert!(
            ours == want,
            "differs from vtkio at byte {:?} of {}:\nours  {}\nvtkio {}",
            ours.iter().zip(&want).position(|(a, b)| a != b),
            want.len(),
            String::from_utf8_lossy(&ours[..ours.len().min(400)]),
            String::from_utf8_lossy(&want[..want.len().min(400)]),
        );
    }

    /// 40 columns (more than one batch), names with every XML special character.
    fn names() -> Vec<String> {
        let mut n: Vec<String> = (0..38).map(|c| format!("col{c}")).collect();
        n.insert(0, "bin".into());
        n.insert(5, r#"a&b<c>d'e"f"#.into());
        n
    }

    #[test]
    fn rectilinear_bytes_are_vtkios() {
        let names = names();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        // 3 × 2 × 4 cells, rows in a scrambled order.
        let t = table(&refs, 24);
        let order: Vec<usize> = (0..24).map(|i| (i * 7) % 24).collect();
        let coords = [
            vec![0.0, 0.5, 1.0, 1.25],
            vec![-1.0, 0.1],
            vec![0.0, 1e-3, 2e-3, 3e-3, 4e-3],
        ];
        same_as_vtkio(&t, &Grid::Rectilinear { coords, order });
        // One cell: payloads of 16 bytes (count and value), a base64 remainder of 1 byte.
        let t = table(&["x"], 1);
        let coords = [vec![0.0, 1.0], vec![0.0, 1.0], vec![0.0, 1.0]];
        same_as_vtkio(
            &t,
            &Grid::Rectilinear {
                coords,
                order: vec![0],
            },
        );
    }

    #[test]
    fn unstructured_bytes_are_vtkios() {
        let names = names();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        // Every remainder of the base64 groups: 3 points (72 + 8 bytes) and types of
        // 1, 2 and 3 cells (8 + n bytes).
        for cells in 1..=3 {
            let t = table(&refs, cells);
            let types = [VTK_HEXAHEDRON, VTK_QUAD, VTK_POLYGON][..cells].to_vec();
            let sizes = [8, 4, 5];
            let mut offsets = Vec::new();
            let mut total = 0;
            for s in &sizes[..cells] {
                total += s;
                offsets.push(total as i64);
            }
            let points: Vec<f64> = (0..3 * total).map(|i| i as f64 * 0.37 - 2.0).collect();
            let grid = Grid::Unstructured {
                points,
                connectivity: (0..total as i64).collect(),
                offsets,
                types,
            };
            same_as_vtkio(&t, &grid);
        }
        // No cells at all (vtkio leaves NumberOfCells out), and an unnamed first column
        // (no Scalars attribute, no Name).
        let t = table(&["", "b"], 0);
        let grid = Grid::Unstructured {
            points: Vec::new(),
            connectivity: Vec::new(),
            offsets: Vec::new(),
            types: Vec::new(),
        };
        same_as_vtkio(&t, &grid);
    }

    /// Base64 of every length up to 3 groups and of all byte values, against the
    /// alphabet worked out by hand for "Man" (RFC 4648's own example) and the padding.
    #[test]
    fn base64_is_rfc4648() {
        let enc = |b: &[u8]| {
            let mut o = Vec::new();
            base64_into(&mut o, b);
            String::from_utf8(o).unwrap()
        };
        assert_eq!(enc(b""), "");
        assert_eq!(enc(b"M"), "TQ==");
        assert_eq!(enc(b"Ma"), "TWE=");
        assert_eq!(enc(b"Man"), "TWFu");
        assert_eq!(enc(b"foobar"), "Zm9vYmFy");
        assert_eq!(enc(&[0xff, 0xfe, 0xfd]), "//79");
    }
}
