//! `series.csv` (`average --series`): the fields of every snapshot used, each averaged on
//! its own, one row per snapshot and volume, written while the run goes on.
//!
//! The long layout (a `snapshot`, `timestep` and `time` column before the columns of
//! fields.csv) is what pandas, MATLAB's `readtable` and ParaView's CSV reader take without
//! reshaping: `df.groupby("bin")`, `df[df.timestep == t]`.

use super::atomic_file::{AtomicFile, Closing};
use super::csv_writer::write_value;
use super::error::OutputError;
use super::parallel_rows::write_rows;
use crate::engine::FieldTable;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Distinct warnings of single snapshots that are kept (each with the first TIMESTEP that
/// gave it and how many did); the rest are counted in one more warning.
const MAX_WARNINGS: usize = 20;

/// Writes series.csv snapshot by snapshot; it is renamed into place by [`Closing::commit`]
/// once the run has succeeded, with the other outputs.
pub struct SeriesWriter {
    path: PathBuf,
    file: AtomicFile,
    /// The number of columns of fields.csv that series.csv repeats (all but the `_sem`
    /// columns), set by the first snapshot.
    width: Option<usize>,
    snapshots: u64,
    /// (warning with its own TIMESTEP replaced by [`OWN_TIMESTEP`], first TIMESTEP, count).
    warnings: Vec<(String, u64, u64)>,
    left_out: u64,
}

/// What stands for a snapshot's own TIMESTEP in the text of its warnings while they are
/// compared, so that "contacts at TIMESTEP 10 carry no history" and the same at TIMESTEP 20
/// are one warning.
const OWN_TIMESTEP: &str = "TIMESTEP \u{1}";

impl SeriesWriter {
    /// Starts `path` under a temporary name.
    pub fn create(path: &Path) -> Result<SeriesWriter, OutputError> {
        Ok(SeriesWriter {
            path: path.to_path_buf(),
            file: AtomicFile::create(path)?,
            width: None,
            snapshots: 0,
            warnings: Vec::new(),
            left_out: 0,
        })
    }

    /// Appends the rows of `table`, the fields of the snapshot at `timestep` (`time`, where
    /// known) averaged alone; the header goes first, with the first snapshot.
    pub fn append(
        &mut self,
        timestep: u64,
        time: Option<f64>,
        table: &FieldTable,
    ) -> Result<(), OutputError> {
        let path = &self.path;
        let width = table.leading + table.fields;
        let io = |e: std::io::Error| OutputError::io(path, e);
        match self.width {
            None => {
                let mut header = csv::Writer::from_writer(Vec::new());
                header
                    .write_record(
                        ["snapshot", "timestep", "time"]
                            .into_iter()
                            .chain(table.columns[..width].iter().map(|c| c.name.as_str())),
                    )
                    .map_err(|e| OutputError::format(path, e.to_string()))?;
                let header = header
                    .into_inner()
                    .map_err(|e| OutputError::format(path, e.to_string()))?;
                self.file.writer().write_all(&header).map_err(io)?;
                self.width = Some(width);
            }
            Some(w) if w != width => {
                return Err(OutputError::format(
                    path,
                    format!(
                        "TIMESTEP {timestep} has {width} columns where the first snapshot had {w}"
                    ),
                ))
            }
            Some(_) => {}
        }
        let mut lead = Vec::with_capacity(48);
        // Counts and TIMESTEPs as the integers they are: through a double, TIMESTEP
        // 9007199254740993 (above 2^53) was written 9007199254740992.
        lead.extend_from_slice(self.snapshots.to_string().as_bytes());
        lead.push(b',');
        lead.extend_from_slice(timestep.to_string().as_bytes());
        lead.push(b',');
        write_value(&mut lead, time.unwrap_or(f64::NAN));
        write_rows(self.file.writer(), &table.rows, |_, row, out| {
            out.extend_from_slice(&lead);
            for x in &row[..width] {
                out.push(b',');
                write_value(out, *x);
            }
            out.push(b'\n');
        })
        .map_err(io)?;
        for w in &table.warnings {
            self.note(timestep, w);
        }
        self.snapshots += 1;
        Ok(())
    }

    fn note(&mut self, timestep: u64, warning: &str) {
        let key = own_timestep_replaced(warning, timestep);
        if let Some(seen) = self.warnings.iter_mut().find(|w| w.0 == key) {
            seen.2 += 1;
        } else if self.warnings.len() < MAX_WARNINGS {
            self.warnings.push((key, timestep, 1));
        } else {
            self.left_out += 1;
        }
    }

    /// Snapshots written so far.
    pub fn snapshots(&self) -> u64 {
        self.snapshots
    }

    /// The warnings of the single snapshots, for fields.json: each distinct one once, with
    /// the first TIMESTEP that gave it and how many snapshots did, but for those that say
    /// what one of the run's own warnings (`known`) says already.
    pub fn warnings(&self, known: &[String]) -> Vec<String> {
        let mut out: Vec<String> = self
            .warnings
            .iter()
            .filter_map(|(key, first, n)| {
                let text = key.replace(OWN_TIMESTEP, &format!("TIMESTEP {first}"));
                if known.contains(&text) {
                    return None;
                }
                let from = match n {
                    1 => format!("TIMESTEP {first}"),
                    n => format!("{n} snapshots from TIMESTEP {first}"),
                };
                Some(format!("series.csv, {from}: {text}"))
            })
            .collect();
        if self.left_out > 0 {
            out.push(format!(
                "series.csv: {} more warnings of single snapshots (beyond {MAX_WARNINGS} distinct ones) left out",
                self.left_out
            ));
        }
        out
    }

    /// Finishes the file under its temporary name; [`Closing::commit`] puts it in place.
    pub fn close(self) -> Closing {
        self.file.close_in_background()
    }
}

/// `warning` with each `TIMESTEP {timestep}` (the whole number) as [`OWN_TIMESTEP`].
fn own_timestep_replaced(warning: &str, timestep: u64) -> String {
    let own = format!("TIMESTEP {timestep}");
    let mut out = String::with_capacity(warning.len());
    let mut rest = warning;
    while let Some(i) = rest.find(&own) {
        let after = &rest[i + own.len()..];
        out.push_str(&rest[..i]);
        if after.starts_with(|c: char| c.is_ascii_digit()) {
            out.push_str(&own);
        } else {
            out.push_str(OWN_TIMESTEP);
        }
        rest = after;
    }
    out.push_str(rest);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_snapshots_own_timestep_is_replaced() {
        assert_eq!(
            own_timestep_replaced("at TIMESTEP 10, not TIMESTEP 100 or TIMESTEP 1", 10),
            format!("at {OWN_TIMESTEP}, not TIMESTEP 100 or TIMESTEP 1")
        );
        assert_eq!(
            own_timestep_replaced("TIMESTEP 7", 7),
            OWN_TIMESTEP.to_string()
        );
    }
}
