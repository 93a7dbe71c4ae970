//! `fields.vtr` (Cartesian cells as a rectilinear grid), or `fields.vtu` (rings as polygon
//! cells; the parallelepiped cells of a triclinic grid as hexahedra, or quads in 2D), every
//! CSV column as cell data, for ParaView.

use super::atomic_file::AtomicFile;
use super::error::OutputError;
use crate::engine::{Coordinates, FieldTable};
use crate::volumes::Volumes;
use granavg_model::Vector;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, Attributes, ByteOrder, CellType, Cells, DataArray, DataSet, Extent, IOBuffer, Piece,
    RectilinearGridPiece, UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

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
    let corners = volumes.and_then(|v| all_corners(table, v));
    let (name, data) = match (table.meta.config.coordinates, corners) {
        (Coordinates::Cylindrical { center }, _) => ("fields.vtu", rings(table, center, volumes)),
        (Coordinates::Cartesian, Some(c)) if !is_box_grid(&c) => {
            ("fields.vtu", sheared_cells(table, &c))
        }
        (Coordinates::Cartesian, corners) => ("fields.vtr", rectilinear(table, corners.as_deref())),
    };
    let path = dir.join(name);
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: "granavg fields".into(),
        byte_order: ByteOrder::LittleEndian,
        data: data.map_err(|m| OutputError::format(&path, m))?,
        file_path: None,
    };
    let mut xml = Vec::new();
    vtk.write_xml(&mut xml)
        .map_err(|e| OutputError::format(&path, e.to_string()))?;
    AtomicFile::write_all(&path, &signed_cell_arrays(xml))?;
    Ok(path)
}

/// vtkio declares the cell connectivity and offsets `UInt64`; VTK itself writes `Int64`,
/// and meshio (5.3) fails on `UInt64` (numpy turns `uint64 − int` into float). The values
/// are far below 2⁶³, so their bytes are the same as `Int64`: only the declared type changes.
fn signed_cell_arrays(xml: Vec<u8>) -> Vec<u8> {
    match String::from_utf8(xml) {
        Ok(text) => text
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
            .into_bytes(),
        Err(e) => e.into_bytes(),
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

/// Every column as one cell array, cells in the order `order` (row index per cell).
fn cell_data(table: &FieldTable, order: &[usize]) -> Attributes {
    let cell = table
        .columns
        .iter()
        .enumerate()
        .map(|(c, spec)| {
            let values: Vec<f64> = order.iter().map(|&r| table.rows[r][c]).collect();
            Attribute::DataArray(
                DataArray::scalars(spec.name.clone(), 1).with_data(IOBuffer::F64(values)),
            )
        })
        .collect();
    Attributes {
        point: Vec::new(),
        cell,
    }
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

fn rectilinear(table: &FieldTable, corners: Option<&[Vec<Vector>]>) -> Result<DataSet, String> {
    let thickness = table.meta.config.depth();
    let axes: Vec<(Vec<f64>, Vec<usize>)> = ["x", "y", "z"]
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
    let ext = |e: &Vec<f64>| 0..=(e.len() as i32 - 1);
    let extent = Extent::Ranges([ext(&axes[0].0), ext(&axes[1].0), ext(&axes[2].0)]);
    let coords = vtkio::model::Coordinates {
        x: IOBuffer::F64(axes[0].0.clone()),
        y: IOBuffer::F64(axes[1].0.clone()),
        z: IOBuffer::F64(axes[2].0.clone()),
    };
    Ok(DataSet::RectilinearGrid {
        extent: extent.clone(),
        meta: None,
        pieces: vec![Piece::Inline(Box::new(RectilinearGridPiece {
            extent,
            coords,
            data: cell_data(table, &order),
        }))],
    })
}

/// Each cell as a VTK hexahedron (8 corners) or quad (4 corners, 2D), in row order.
fn sheared_cells(table: &FieldTable, corners: &[Vec<Vector>]) -> Result<DataSet, String> {
    let mut points = Vec::with_capacity(corners.len() * 24);
    let mut connectivity = Vec::with_capacity(corners.len() * 8);
    let mut offsets = Vec::with_capacity(corners.len());
    let mut types = Vec::with_capacity(corners.len());
    for c in corners {
        for p in c {
            connectivity.push((points.len() / 3) as u64);
            points.extend([p.x, p.y, p.z]);
        }
        offsets.push(connectivity.len() as u64);
        types.push(match c.len() {
            4 => CellType::Quad,
            8 => CellType::Hexahedron,
            n => return Err(format!("a cell with {n} corners")),
        });
    }
    Ok(unstructured(table, points, connectivity, offsets, types))
}

/// Each ring as one polygon: the outer circle anticlockwise, then the inner one
/// clockwise, joined along φ = 0 (a slit of zero width), in the plane z = 0 (2D), or at
/// the mid-height of the shells (3D, where `volumes` say it).
fn rings(
    table: &FieldTable,
    center: [f64; 2],
    volumes: Option<&dyn Volumes>,
) -> Result<DataSet, String> {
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
                connectivity.push((points.len() / 3) as u64);
                points.extend([center[0] + r * phi.cos(), center[1] + r * phi.sin(), z]);
            }
        };
        circle(row[hi], false);
        circle(row[lo], true);
        offsets.push(connectivity.len() as u64);
    }
    let types = vec![CellType::Polygon; table.rows.len()];
    Ok(unstructured(table, points, connectivity, offsets, types))
}

/// An unstructured grid of one cell per row, in row order, every column as cell data.
fn unstructured(
    table: &FieldTable,
    points: Vec<f64>,
    connectivity: Vec<u64>,
    offsets: Vec<u64>,
    types: Vec<CellType>,
) -> DataSet {
    let order: Vec<usize> = (0..table.rows.len()).collect();
    DataSet::UnstructuredGrid {
        meta: None,
        pieces: vec![Piece::Inline(Box::new(UnstructuredGridPiece {
            points: IOBuffer::F64(points),
            cells: Cells {
                cell_verts: VertexNumbers::XML {
                    connectivity,
                    offsets,
                },
                types,
            },
            data: cell_data(table, &order),
        }))],
    }
}
