//! What a VTK file holds, independent of legacy or XML encoding.

use crate::error::ReadError;
use std::path::Path;

/// One named data array of a VTK file (point or cell data), as `f64` values.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VtkArray {
    pub name: String,
    /// Components per tuple (1 scalar, 3 vector, 9 tensor).
    pub components: usize,
    /// `components` values per tuple, tuple after tuple.
    pub values: Vec<f64>,
    /// Line where the array starts (legacy files), 0 where unknown.
    pub line: u64,
}

impl VtkArray {
    /// Number of tuples.
    pub fn tuples(&self) -> usize {
        self.values.len().checked_div(self.components).unwrap_or(0)
    }

    /// An error about this array: at its line in a legacy file, about the file as a whole in
    /// an XML one (whose lines granavg does not count).
    pub fn error(&self, path: &Path, message: impl Into<String>) -> ReadError {
        if self.line > 0 {
            ReadError::at_line(path, self.line, message)
        } else {
            ReadError::in_file(path, message)
        }
    }

    /// Tuple `i` as a 3-vector (first three components).
    pub fn vector(&self, i: usize) -> [f64; 3] {
        let v = &self.values[i * self.components..];
        [v[0], v[1], v[2]]
    }
}

/// Which kind of cells a file's connectivity describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CellKind {
    #[default]
    None,
    Vertices,
    Lines,
    Polygons,
    /// Unstructured-grid cells (with `cell_types`).
    Cells,
}

/// The points, cells and data arrays of one VTK dataset (one piece).
///
/// Every buffer is kept across [`VtkData::clear`], so a reader refilling it file after file
/// does not reallocate.
#[derive(Debug, Clone, Default)]
pub struct VtkData {
    /// `POLYDATA`, `UNSTRUCTURED_GRID`, `PolyData`, `UnstructuredGrid`, ...
    pub dataset: String,
    /// Three coordinates per point.
    pub points: Vec<f64>,
    /// Line of the POINTS keyword (legacy), 0 where unknown.
    pub points_line: u64,
    pub cell_kind: CellKind,
    /// Point indices of every cell, cell after cell.
    pub connectivity: Vec<usize>,
    /// End of each cell in `connectivity` (VTK XML `offsets`).
    pub offsets: Vec<usize>,
    /// Line of the cell section (legacy), 0 where unknown.
    pub cells_line: u64,
    pub point_data: Vec<VtkArray>,
    pub cell_data: Vec<VtkArray>,
    /// Arrays of `point_data`/`cell_data` beyond these counts are spare buffers.
    pub n_point_data: usize,
    pub n_cell_data: usize,
}

impl VtkData {
    /// An error about the points: at the line `after` lines below the POINTS keyword of a
    /// legacy file, or about the file as a whole in an XML one (whose lines granavg does
    /// not count; it said "line 0").
    pub fn points_error(&self, path: &Path, after: u64, message: impl Into<String>) -> ReadError {
        if self.points_line > 0 {
            ReadError::at_line(path, self.points_line + after, message)
        } else {
            ReadError::in_file(path, message)
        }
    }

    /// Empties everything, keeping buffers.
    pub fn clear(&mut self) {
        self.dataset.clear();
        self.points.clear();
        self.points_line = 0;
        self.cell_kind = CellKind::None;
        self.connectivity.clear();
        self.offsets.clear();
        self.cells_line = 0;
        self.n_point_data = 0;
        self.n_cell_data = 0;
    }

    /// Number of points.
    pub fn n_points(&self) -> usize {
        self.points.len() / 3
    }

    /// Number of cells.
    pub fn n_cells(&self) -> usize {
        self.offsets.len()
    }

    /// Point `i`.
    pub fn point(&self, i: usize) -> [f64; 3] {
        [
            self.points[3 * i],
            self.points[3 * i + 1],
            self.points[3 * i + 2],
        ]
    }

    /// The point indices of cell `c`.
    pub fn cell(&self, c: usize) -> &[usize] {
        let start = if c == 0 { 0 } else { self.offsets[c - 1] };
        &self.connectivity[start..self.offsets[c]]
    }

    /// The point-data arrays in use.
    pub fn point_arrays(&self) -> &[VtkArray] {
        &self.point_data[..self.n_point_data]
    }

    /// The cell-data arrays in use.
    pub fn cell_arrays(&self) -> &[VtkArray] {
        &self.cell_data[..self.n_cell_data]
    }

    /// The point-data array named `name`.
    pub fn point_array(&self, name: &str) -> Option<&VtkArray> {
        self.point_arrays().iter().find(|a| a.name == name)
    }

    /// The cell-data array named `name`.
    pub fn cell_array(&self, name: &str) -> Option<&VtkArray> {
        self.cell_arrays().iter().find(|a| a.name == name)
    }

    /// A fresh (or recycled) point-data array.
    pub(crate) fn push_point_array(&mut self) -> &mut VtkArray {
        push_array(&mut self.point_data, &mut self.n_point_data)
    }

    /// A fresh (or recycled) cell-data array.
    pub(crate) fn push_cell_array(&mut self) -> &mut VtkArray {
        push_array(&mut self.cell_data, &mut self.n_cell_data)
    }
}

fn push_array<'a>(arrays: &'a mut Vec<VtkArray>, n: &mut usize) -> &'a mut VtkArray {
    if *n == arrays.len() {
        arrays.push(VtkArray::default());
    }
    let a = &mut arrays[*n];
    *n += 1;
    a.name.clear();
    a.components = 1;
    a.values.clear();
    a.line = 0;
    a
}
