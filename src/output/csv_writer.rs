//! `fields.csv`: a header of column names, one row per volume, `NaN` where undefined.

use super::atomic_file::AtomicFile;
use super::error::OutputError;
use crate::engine::FieldTable;
use std::path::Path;

/// Writes `table` as CSV to `path` (atomically).
pub fn write_csv(table: &FieldTable, path: &Path) -> Result<(), OutputError> {
    let mut file = AtomicFile::create(path)?;
    {
        let mut w = csv::Writer::from_writer(file.writer());
        let err = |e: csv::Error| OutputError::format(path, e.to_string());
        w.write_record(table.columns.iter().map(|c| c.name.as_str()))
            .map_err(err)?;
        let mut cells: Vec<String> = Vec::with_capacity(table.columns.len());
        for row in &table.rows {
            cells.clear();
            // `{}` prints the shortest text that reads back to the same f64.
            cells.extend(row.iter().map(|x| format!("{x}")));
            w.write_record(&cells).map_err(err)?;
        }
        w.flush().map_err(|e| OutputError::io(path, e))?;
    }
    file.commit()
}
