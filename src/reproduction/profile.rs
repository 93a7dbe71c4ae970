//! A radial profile as `granavg average` wrote it: `fields.csv`, read back by column name.
//!
//! The reproduction reads the same file a user would load into pandas, so the figures
//! can only show what the tool writes.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The columns of one `fields.csv`, by name.
#[derive(Debug, Clone)]
pub struct Profile {
    pub path: PathBuf,
    columns: HashMap<String, Vec<f64>>,
    rows: usize,
}

impl Profile {
    /// Reads `path`; `NaN` cells (undefined values) stay NaN.
    pub fn read(path: &Path) -> Result<Profile, String> {
        let mut rdr =
            csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let names: Vec<String> = rdr
            .headers()
            .map_err(|e| format!("{}: {e}", path.display()))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for (i, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| format!("{}: {e}", path.display()))?;
            for (c, cell) in rec.iter().enumerate() {
                let v: f64 = cell.trim().parse().map_err(|_| {
                    format!(
                        "{}:{}: column {}: `{cell}` is not a number",
                        path.display(),
                        i + 2,
                        names[c]
                    )
                })?;
                cols[c].push(v);
            }
        }
        let rows = cols.first().map_or(0, Vec::len);
        Ok(Profile {
            path: path.to_path_buf(),
            columns: names.into_iter().zip(cols).collect(),
            rows,
        })
    }

    /// Builds a profile from columns (tests, derived profiles).
    pub fn from_columns(columns: Vec<(&str, Vec<f64>)>) -> Profile {
        let rows = columns.first().map_or(0, |c| c.1.len());
        Profile {
            path: PathBuf::new(),
            columns: columns
                .into_iter()
                .map(|(n, v)| (n.to_string(), v))
                .collect(),
            rows,
        }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    /// A column by name; an error naming the file where it is missing.
    pub fn col(&self, name: &str) -> Result<&[f64], String> {
        self.columns
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| format!("{}: no column `{name}`", self.path.display()))
    }
}
