//! `plots/<field>.svg`: the profile of every field against the first binned coordinate
//! (r for rings, as in the paper's figures), with ±1 standard error bars.

use super::atomic_file::AtomicFile;
use super::error::OutputError;
use crate::engine::FieldTable;
use plotters::prelude::*;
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

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    padded_range(values, 0.05, 1e-300)
}

/// The span of `values` widened by `pad` of its width on each side (by half its magnitude,
/// at least `tiny`, where all values are equal); (0, 1) where there is no finite value.
pub(crate) fn padded_range(values: impl Iterator<Item = f64>, pad: f64, tiny: f64) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        pad * (hi - lo)
    } else {
        0.5 * lo.abs().max(tiny)
    };
    (lo - pad, hi + pad)
}

fn render(
    points: &[(f64, f64, f64)],
    xname: &str,
    name: &str,
    unit: &str,
) -> Result<String, String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (640, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1) = range(points.iter().map(|p| p.0));
        let (y0, y1) = range(points.iter().flat_map(|p| [p.1 - p.2, p.1 + p.2]));
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{name} [{unit}]"), ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(xname)
            .y_desc(format!("{name} [{unit}]"))
            .draw()
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(LineSeries::new(points.iter().map(|p| (p.0, p.1)), &BLUE))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|p| Circle::new((p.0, p.1), 2, BLUE.filled())),
            )
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(
                points
                    .iter()
                    .filter(|p| p.2 > 0.0)
                    .map(|p| PathElement::new(vec![(p.0, p.1 - p.2), (p.0, p.1 + p.2)], BLACK)),
            )
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
