//! `plots/<field>.svg`: the profile of every field against the first binned coordinate
//! (r for rings, as in the paper's figures), with ±1 standard error bars.

use super::atomic_file::AtomicFile;
use super::error::OutputError;
use super::figure::{self, Panel, Series, Style};
use crate::engine::FieldTable;
use std::path::Path;

/// The abscissa: the centre column of the first binned axis (`r`, `x`, `y` or `z`), or
/// the bin index where the table has none.
fn abscissa(table: &FieldTable) -> (String, Vec<f64>) {
    let axes = &table.meta.axis_names;
    for a in axes {
        if let (Some(lo), Some(c)) = (table.column(&format!("{a}_lo")), table.column(a)) {
            let distinct = {
                let mut v: Vec<f64> = table.rows.iter().map(|r| r[lo]).collect();
                v.sort_by(f64::total_cmp);
                v.dedup();
                v.len()
            };
            if distinct > 1 {
                return (a.clone(), table.rows.iter().map(|r| r[c]).collect());
            }
        }
    }
    ("bin".into(), table.rows.iter().map(|r| r[0]).collect())
}

/// Writes one SVG per field column into `dir` (created); returns how many.
pub fn write_plots(table: &FieldTable, dir: &Path) -> Result<usize, OutputError> {
    std::fs::create_dir_all(dir).map_err(|e| OutputError::io(dir, e))?;
    let (xname, xs) = abscissa(table);
    let mut written = 0;
    for c in table.leading..table.leading + table.fields {
        let spec = &table.columns[c];
        let sem = c + table.fields;
        let points: Vec<(f64, f64, f64)> = xs
            .iter()
            .zip(&table.rows)
            .filter(|(x, r)| x.is_finite() && r[c].is_finite())
            .map(|(&x, r)| (x, r[c], if r[sem].is_finite() { r[sem] } else { 0.0 }))
            .collect();
        let path = dir.join(format!("{}.svg", spec.name));
        let svg = render(&points, &xname, &spec.name, &spec.unit)
            .map_err(|e| OutputError::format(&path, e))?;
        AtomicFile::write_all(&path, svg.as_bytes())?;
        written += 1;
    }
    Ok(written)
}

/// The profile of one field: a line through its values with ±1 standard error bars.
fn render(
    points: &[(f64, f64, f64)],
    xname: &str,
    name: &str,
    unit: &str,
) -> Result<String, String> {
    let title = format!("{name} [{unit}]");
    let mut panel = Panel::new(&title, xname, &title);
    // A constant profile of tiny values (or of zeros) still gets an axis around it.
    panel.pad = (0.05, 1e-300);
    panel.series.push(
        Series::new(
            "",
            points.iter().map(|p| (p.0, p.1)).collect(),
            Style::LinePoints,
            0,
        )
        .with_errors(points.iter().map(|p| p.2).collect()),
    );
    let mut svg = figure::render(&[panel], (640, 420))?;
    // After the root element, where XML allows a comment: what tells a later run's
    // `StaleOutputs` that the file is granavg's to replace, not a figure of the user's.
    svg.push_str(PLOT_MARK);
    Ok(svg)
}

/// The last line of every plot granavg writes (see [`is_granavg_plot`]).
pub const PLOT_MARK: &str = "\n<!-- written by granavg average --plots -->\n";

/// Whether the file at `path` ends with [`PLOT_MARK`]: a plot of an earlier run (probe 15:
/// every `.svg` in `plots/` was taken for one, and a user's figures there were deleted).
pub fn is_granavg_plot(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    let n = PLOT_MARK.len() as u64;
    if f.seek(SeekFrom::End(-(n as i64))).is_err() {
        return false;
    }
    let mut tail = Vec::with_capacity(PLOT_MARK.len());
    f.take(n).read_to_end(&mut tail).is_ok() && tail == PLOT_MARK.as_bytes()
}
