//! `fields.json`: provenance, units of every column, warnings and the rows (NaN → null).

use super::atomic_file::AtomicFile;
use super::error::OutputError;
use crate::engine::FieldTable;
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::Path;

/// One input file, as the contract's `inputs` lists it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InputInfo {
    pub path: String,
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
    json!({
        "granavg": env!("CARGO_PKG_VERSION"),
        "command": prov.command,
        "inputs": prov.inputs,
        "time_window": table.meta.time_window.map(|[a, b]| vec![number(a), number(b)]),
        "snapshots_used": table.meta.snapshots_used,
        "geometry": prov.geometry,
        "weight": cfg.weight,
        "dimension": table.meta.dimension,
        "branch": cfg.branch,
        "height": number(cfg.height),
        "standard_errors": {"blocks": table.meta.blocks, "snapshots_per_block": table.meta.block_len},
        "columns": columns,
        "warnings": table.warnings,
    })
}

/// Writes `table` as JSON to `path` (atomically): the head pretty-printed, then the rows
/// streamed one per line. Building the rows as a `serde_json::Value` tree first cost as much
/// as parsing the contact file (docs/performance.md); the bytes of every value are the same,
/// serde_json's shortest round-trip form, NaN as `null`.
pub fn write_json(table: &FieldTable, prov: &Provenance, path: &Path) -> Result<(), OutputError> {
    let head = serde_json::to_string_pretty(&head_json(table, prov))
        .map_err(|e| OutputError::format(path, e.to_string()))?;
    // The head is an object: drop its closing brace and go on with "rows".
    let open = head
        .trim_end()
        .strip_suffix('}')
        .ok_or_else(|| OutputError::format(path, "the JSON head is not an object"))?
        .trim_end();
    let keys: Vec<String> = table
        .columns
        .iter()
        .map(|c| serde_json::to_string(&c.name).unwrap_or_else(|_| format!("\"{}\"", c.name)))
        .collect();
    let mut file = AtomicFile::create(path)?;
    let io = |e: std::io::Error| OutputError::io(path, e);
    {
        let w = file.writer();
        w.write_all(open.as_bytes()).map_err(io)?;
        w.write_all(b",\n  \"rows\": [").map_err(io)?;
        let mut line = String::with_capacity(64 * keys.len());
        for (i, row) in table.rows.iter().enumerate() {
            line.clear();
            line.push_str(if i == 0 { "\n    {" } else { ",\n    {" });
            for (k, (key, &x)) in keys.iter().zip(row).enumerate() {
                if k > 0 {
                    line.push_str(", ");
                }
                line.push_str(key);
                line.push_str(": ");
                match serde_json::Number::from_f64(x) {
                    Some(n) => line.push_str(&n.to_string()),
                    None => line.push_str("null"),
                }
            }
            line.push('}');
            w.write_all(line.as_bytes()).map_err(io)?;
        }
        w.write_all(if table.rows.is_empty() {
            b"]\n}\n"
        } else {
            b"\n  ]\n}\n"
        })
        .map_err(io)?;
    }
    file.commit()
}
