//! `fields.json`: provenance, units of every column, warnings and the rows (NaN → null).

use super::atomic_file::AtomicFile;
use super::error::OutputError;
use crate::engine::FieldTable;
use serde_json::{json, Map, Value};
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

/// The JSON document of `table`.
pub fn to_json(table: &FieldTable, prov: &Provenance) -> Value {
    let mut columns = Map::new();
    for c in &table.columns {
        columns.insert(
            c.name.clone(),
            json!({"description": c.description, "unit": c.unit}),
        );
    }
    let rows: Vec<Value> = table
        .rows
        .iter()
        .map(|row| {
            let mut m = Map::new();
            for (c, &x) in table.columns.iter().zip(row) {
                m.insert(c.name.clone(), number(x));
            }
            Value::Object(m)
        })
        .collect();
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
        "rows": rows,
    })
}

/// Writes `table` as JSON to `path` (atomically).
pub fn write_json(table: &FieldTable, prov: &Provenance, path: &Path) -> Result<(), OutputError> {
    let text = serde_json::to_string_pretty(&to_json(table, prov))
        .map_err(|e| OutputError::format(path, e.to_string()))?;
    AtomicFile::write_all(path, text.as_bytes())
}
