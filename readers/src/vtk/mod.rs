//! VTK files: legacy ASCII and XML, into one [`VtkData`]; and LIGGGHTS' VTK dumps.

pub mod data;
pub mod legacy;
pub mod liggghts;
pub mod liggghts_contacts;
pub(crate) mod tokens;
pub mod xml;

pub use data::{CellKind, VtkArray, VtkData};
pub use legacy::parse_legacy;
pub use xml::parse_xml;

use crate::error::ReadError;
use std::path::Path;

/// Reads a VTK file, legacy or XML (decided from its first bytes, not its name).
pub fn read_vtk(path: &Path, bytes: &mut Vec<u8>, out: &mut VtkData) -> Result<(), ReadError> {
    bytes.clear();
    use std::io::Read;
    // Through `Source`, so that a gzipped companion (a YADE periCell `.vtk.gz`) is read
    // as its text, like the file it belongs to.
    std::fs::metadata(path).map_err(|e| ReadError::in_file(path, format!("cannot read: {e}")))?;
    crate::source::Source::open(path)?
        .into_reader()
        .read_to_end(bytes)
        .map_err(|e| ReadError::in_file(path, format!("cannot read: {e}")))?;
    parse_vtk(path, bytes, out)
}

/// Parses VTK bytes, legacy or XML.
pub fn parse_vtk(path: &Path, bytes: &[u8], out: &mut VtkData) -> Result<(), ReadError> {
    let head = &bytes[..bytes.len().min(64)];
    if head.starts_with(b"# vtk") {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            ReadError::in_file(
                path,
                format!(
                    "legacy VTK is not text (invalid UTF-8 at byte {})",
                    e.valid_up_to()
                ),
            )
        })?;
        parse_legacy(path, text, out)
    } else if head.trim_ascii_start().starts_with(b"<") {
        parse_xml(path, bytes, out)
    } else {
        Err(ReadError::at_line(
            path,
            1,
            "not a VTK file (expected '# vtk DataFile' or an XML <VTKFile>)",
        ))
    }
}
