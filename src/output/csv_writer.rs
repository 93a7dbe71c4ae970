//! `fields.csv`: a header of column names, one row per volume, `NaN` where undefined.

use super::atomic_file::{AtomicFile, Closing};
use super::error::OutputError;
use super::parallel_rows::write_rows;
use crate::engine::FieldTable;
use std::io::Write;
use std::path::Path;

/// Writes `table` as CSV to `path` (atomically). The header goes through the csv crate,
/// which quotes a name where CSV needs it; the rows are numbers only, which never need
/// quoting, so they are formatted straight into per-chunk buffers on all threads of the
/// current rayon pool.
pub fn write_csv(table: &FieldTable, path: &Path) -> Result<(), OutputError> {
    write_csv_unplaced(table, path)?.commit()
}

/// Writes the whole of `path`'s CSV (see [`write_csv`]) under its temporary name and
/// returns it being synced, to be put in place by [`Closing::commit`].
pub fn write_csv_unplaced(table: &FieldTable, path: &Path) -> Result<Closing, OutputError> {
    let mut header = csv::Writer::from_writer(Vec::new());
    header
        .write_record(table.columns.iter().map(|c| c.name.as_str()))
        .map_err(|e| OutputError::format(path, e.to_string()))?;
    let header = header
        .into_inner()
        .map_err(|e| OutputError::format(path, e.to_string()))?;
    let mut file = AtomicFile::create(path)?;
    let io = |e: std::io::Error| OutputError::io(path, e);
    let w = file.writer();
    w.write_all(&header).map_err(io)?;
    write_rows(w, &table.rows, |_, row, out| write_row(row, out)).map_err(io)?;
    Ok(file.close_in_background())
}

/// Appends one row: each value in its shortest round-trip text (see [`write_value`]),
/// separated by commas, ended by `\n`.
fn write_row(row: &[f64], out: &mut Vec<u8>) {
    for (k, x) in row.iter().enumerate() {
        if k > 0 {
            out.push(b',');
        }
        write_value(out, *x);
    }
    out.push(b'\n');
}

/// Appends `x` as fields.json writes it (serde_json's shortest round-trip text, an exponent
/// below 1e-5 and from 1e16 on), but for an integral value, whose `.0` is left off (`3`,
/// `-0`), and an undefined value, which is `NaN` (`inf`, `-inf` for the infinities no field
/// should hold).
///
/// Until session 12 the digits were laid out as Rust's `{}` does, without an exponent:
/// the same values, but 1e-20 took 22 characters, 1e-300 took 302, and the re-layout cost
/// more than finding the digits.
pub fn write_value(out: &mut Vec<u8>, x: f64) {
    if !x.is_finite() {
        out.extend_from_slice(match (x.is_nan(), x > 0.0) {
            (true, _) => b"NaN".as_slice(),
            (false, true) => b"inf",
            (false, false) => b"-inf",
        });
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(x).as_bytes();
    out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
}
