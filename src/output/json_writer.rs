//! `fields.json`: provenance, units of every column, warnings and the rows (NaN → null).

use super::atomic_file::{AtomicFile, Closing};
use super::error::OutputError;
use super::parallel_rows::write_rows;
use crate::engine::FieldTable;
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::Path;

/// One input file, as the contract's `inputs` lists it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InputInfo {
    /// The files of the input, separated by spaces (the contract's field; ambiguous where a
    /// name holds a space, so `paths` lists them one by one).
    pub path: String,
    pub paths: Vec<String>,
    pub format: String,
    pub snapshots: u64,
}

/// Where a table came from.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Provenance {
    pub command: Vec<String>,
    pub inputs: Vec<InputInfo>,
    /// The geometry as the command line set it up.
    pub geometry: Value,
    /// `{"path": "series.csv", "snapshots": n}` where `--series` wrote one.
    pub series: Option<Value>,
}

fn number(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// The JSON document of `table` without its rows, which [`write_json`] streams after it.
pub fn head_json(table: &FieldTable, prov: &Provenance) -> Value {
    let mut columns = Map::new();
    for c in &table.columns {
        columns.insert(
            c.name.clone(),
            json!({"description": c.description, "unit": c.unit}),
        );
    }
    let cfg = &table.meta.config;
    let mut head = json!({
        "granavg": env!("CARGO_PKG_VERSION"),
        "command": prov.command,
        "inputs": prov.inputs,
        "time_window": table.meta.time_window.map(|[a, b]| vec![number(a), number(b)]),
        "timestep_window": table.meta.timestep_window,
        "snapshots_used": table.meta.snapshots_used,
        "geometry": prov.geometry,
        "weight": cfg.weight,
        "dimension": table.meta.dimension,
        "branch": cfg.branch,
        "height": number(cfg.height),
        "standard_errors": {"blocks": table.meta.blocks, "snapshots_per_block": table.meta.block_len},
        "columns": columns,
        "warnings": table.warnings,
    });
    if let (Some(series), Some(head)) = (&prov.series, head.as_object_mut()) {
        head.insert("series".into(), series.clone());
    }
    head
}

/// Appends `x` as serde_json writes an f64 (shortest round trip; NaN and ±∞ as `null`),
/// without an allocation per value.
///
/// serde_json's `serialize_f64` is zmij's `format_finite` for finite values and `null`
/// otherwise (the test below holds the two to byte equality); called directly, without
/// serde_json's serializer around each value.
fn write_number(out: &mut Vec<u8>, x: f64) {
    if x.is_finite() {
        out.extend_from_slice(zmij::Buffer::new().format_finite(x).as_bytes());
    } else {
        out.extend_from_slice(b"null");
    }
}

/// Writes `table` as JSON to `path` (atomically): the head pretty-printed, then the rows
/// streamed one per line, formatted in chunks on all threads of the current rayon pool.
/// Building the rows as a `serde_json::Value` tree first cost as much as parsing the contact
/// file (docs/performance.md); the bytes of every value are the same, serde_json's shortest
/// round-trip form, NaN as `null`.
pub fn write_json(table: &FieldTable, prov: &Provenance, path: &Path) -> Result<(), OutputError> {
    write_json_unplaced(table, prov, path)?.commit()
}

/// Writes the whole of `path`'s JSON (see [`write_json`]) under its temporary name and
/// returns it being synced, to be put in place by [`Closing::commit`] once every other output
/// is: `average` formats fields.json alongside the others but renames it last, so that
/// its presence still marks a complete output.
pub fn write_json_unplaced(
    table: &FieldTable,
    prov: &Provenance,
    path: &Path,
) -> Result<Closing, OutputError> {
    let head = serde_json::to_string_pretty(&head_json(table, prov))
        .map_err(|e| OutputError::format(path, e.to_string()))?;
    // The head is an object: drop its closing brace and go on with "rows".
    let open = head
        .trim_end()
        .strip_suffix('}')
        .ok_or_else(|| OutputError::format(path, "the JSON head is not an object"))?
        .trim_end();
    // What goes before each value, separator and key: one copy per value.
    let keys: Vec<Vec<u8>> = table
        .columns
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let sep = if k > 0 { ", " } else { "" };
            format!("{sep}{}: ", Value::String(c.name.clone())).into_bytes()
        })
        .collect();
    let mut file = AtomicFile::create(path)?;
    let io = |e: std::io::Error| OutputError::io(path, e);
    {
        let w = file.writer();
        w.write_all(open.as_bytes()).map_err(io)?;
        w.write_all(b",\n  \"rows\": [").map_err(io)?;
        write_rows(w, &table.rows, |i, row, line| {
            line.extend_from_slice(if i == 0 { b"\n    {" } else { b",\n    {" });
            for (key, &x) in keys.iter().zip(row) {
                line.extend_from_slice(key);
                write_number(line, x);
            }
            line.push(b'}');
        })
        .map_err(io)?;
        w.write_all(if table.rows.is_empty() {
            b"]\n}\n"
        } else {
            b"\n  ]\n}\n"
        })
        .map_err(io)?;
    }
    Ok(file.close_in_background())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The streamed numbers are the bytes serde_json gives the same values in a tree.
    #[test]
    fn streamed_numbers_are_serde_jsons_own() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -2.5,
            0.1,
            1e-300,
            5e-324,
            1.7976931348623157e308,
            123456789.125,
            123.0,
            1e-7,
            1e16,
            -2.5e-5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            let mut out = Vec::new();
            write_number(&mut out, x);
            assert_eq!(
                String::from_utf8(out).unwrap(),
                number(x).to_string(),
                "{x}"
            );
        }
    }
}
