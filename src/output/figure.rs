//! The one SVG renderer: one or more panels side by side, each with several series (lines,
//! symbols, error bars), linear or logarithmic axes, and a legend. It draws the paper's
//! figures (`reproduce`) and the field profiles of `average --plots`.
//!
//! Logarithmic axes are drawn as linear axes of log10 of the data, with the tick labels
//! turned back into values: one chart type for every panel keeps this small, and points
//! that a log axis cannot show (zero, negative) are simply left out and counted.

use super::atomic_file::AtomicFile;
use plotters::prelude::*;
use std::path::Path;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    Points,
    LinePoints,
}

#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Half-widths of error bars, one per point (empty: none).
    pub errors: Vec<f64>,
    pub style: Style,
    /// Index into the palette.
    pub color: usize,
}

impl Series {
    pub fn new(
        label: impl Into<String>,
        points: Vec<(f64, f64)>,
        style: Style,
        color: usize,
    ) -> Series {
        Series {
            label: label.into(),
            points,
            errors: Vec::new(),
            style,
            color,
        }
    }

    pub fn with_errors(mut self, errors: Vec<f64>) -> Series {
        self.errors = errors;
        self
    }
}

#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    /// Fixed axis ranges (in data units); `None`: from the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// How ranges from the data are widened: by this fraction of their width on each side,
    /// and by at least half this much where all values are equal.
    pub pad: (f64, f64),
    pub series: Vec<Series>,
}

impl Panel {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Panel {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            pad: (0.04, 1e-12),
            ..Panel::default()
        }
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(60, 60, 60),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn axis(v: f64, log: bool) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    if log {
        (v > 0.0).then(|| v.log10())
    } else {
        Some(v)
    }
}

fn span(
    values: impl Iterator<Item = f64>,
    fixed: Option<(f64, f64)>,
    log: bool,
    (pad, tiny): (f64, f64),
) -> (f64, f64) {
    if let Some((a, b)) = fixed {
        if let (Some(a), Some(b)) = (axis(a, log), axis(b, log)) {
            return (a, b);
        }
    }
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

/// A tick label: three significant places or so, but at least as many as tell apart labels
/// `step` apart (a tenth of the axis, about the spacing plotters gives its labels), so that an
/// axis over [0, 0.0055] reads 0.0040, 0.0045 and not 0.004, 0.004.
fn tick(v: f64, log: bool, step: f64) -> String {
    let x = if log { 10f64.powf(v) } else { v };
    let a = x.abs();
    // Places after the point that a linear axis needs at this step (a log axis has labels
    // a power of ten or more apart in value: its default places do).
    let need = |places_of: f64| -> usize {
        if log || step.is_nan() || step <= 0.0 || step.is_infinite() {
            0
        } else {
            (places_of - step.log10().floor()).clamp(0.0, 15.0) as usize
        }
    };
    // A tick computed as a sum of steps can miss zero by a rounding error (5e-20).
    if x == 0.0 || (!log && a < 1e-9 * step) {
        "0".into()
    } else if !(1e-3..1e4).contains(&a) {
        format!("{x:.*e}", need(a.log10().floor()).max(1))
    } else {
        let default = if a >= 100.0 {
            0
        } else if a >= 1.0 {
            2
        } else {
            3
        };
        format!("{x:.*}", need(0.0).max(default))
    }
}

/// Renders the panels side by side into an SVG string.
pub fn render(panels: &[Panel], panel_size: (u32, u32)) -> Result<String, String> {
    let mut svg = String::new();
    {
        let width = panel_size.0 * panels.len().max(1) as u32;
        let root = SVGBackend::with_string(&mut svg, (width, panel_size.1)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(areas) {
            draw_panel(panel, &area)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

fn draw_panel(
    p: &Panel,
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<_>| e.to_string();
    let pts = |s: &Series| -> Vec<(f64, f64, f64, f64)> {
        // (x, y, y − err, y + err) on the axes' scale.
        s.points
            .iter()
            .enumerate()
            .filter_map(|(i, &(x, y))| {
                let (ax, ay) = (axis(x, p.x_log)?, axis(y, p.y_log)?);
                let err = s
                    .errors
                    .get(i)
                    .copied()
                    .filter(|v| v.is_finite())
                    .unwrap_or(0.0);
                let lo = axis(y - err, p.y_log).unwrap_or(ay);
                let hi = axis(y + err, p.y_log).unwrap_or(ay);
                Some((ax, ay, lo, hi))
            })
            .collect()
    };
    let all: Vec<Vec<(f64, f64, f64, f64)>> = p.series.iter().map(pts).collect();
    let (x0, x1) = span(all.iter().flatten().map(|q| q.0), p.x_range, p.x_log, p.pad);
    let (y0, y1) = span(
        all.iter().flatten().flat_map(|q| [q.2, q.3]),
        p.y_range,
        p.y_log,
        p.pad,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    let (xl, yl) = (p.x_log, p.y_log);
    let (xs, ys) = ((x1 - x0) / 10.0, (y1 - y0) / 10.0);
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&|v| tick(*v, xl, xs))
        .y_label_formatter(&|v| tick(*v, yl, ys))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(e)?;
    let inside = |q: &&(f64, f64, f64, f64)| q.0 >= x0 && q.0 <= x1 && q.1 >= y0 && q.1 <= y1;
    for (s, q) in p.series.iter().zip(&all) {
        let c = color(s.color);
        let q: Vec<_> = q.iter().filter(inside).copied().collect();
        let mut labelled = false;
        if matches!(s.style, Style::Line | Style::LinePoints) {
            let series = chart
                .draw_series(LineSeries::new(
                    q.iter().map(|v| (v.0, v.1)),
                    c.stroke_width(2),
                ))
                .map_err(e)?;
            if !s.label.is_empty() {
                series.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
                labelled = true;
            }
        }
        if matches!(s.style, Style::Points | Style::LinePoints) {
            let series = chart
                .draw_series(q.iter().map(|v| Circle::new((v.0, v.1), 2, c.filled())))
                .map_err(e)?;
            if !labelled && !s.label.is_empty() {
                series
                    .label(s.label.as_str())
                    .legend(move |(x, y)| Circle::new((x + 9, y), 3, c.filled()));
            }
        }
        chart
            .draw_series(
                q.iter()
                    .filter(|v| v.3 > v.2)
                    .map(|v| PathElement::new(vec![(v.0, v.2), (v.0, v.3)], c.mix(0.5))),
            )
            .map_err(e)?;
    }
    if p.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.3))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// Renders and writes `path` atomically.
pub fn write(path: &Path, panels: &[Panel], panel_size: (u32, u32)) -> Result<(), String> {
    let svg = render(panels, panel_size).map_err(|e| format!("{}: {e}", path.display()))?;
    AtomicFile::write_all(path, svg.as_bytes()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_axes_drop_non_positive_points_and_label_values() {
        let mut p = Panel::new("t", "x", "y");
        p.y_log = true;
        p.series.push(Series::new(
            "s",
            vec![(1.0, 0.1), (2.0, -1.0), (3.0, 10.0)],
            Style::Points,
            0,
        ));
        let svg = render(&[p], (400, 300)).unwrap();
        // Two of three symbols are drawn (the negative one cannot be on a log axis).
        assert_eq!(svg.matches("<circle").count(), 2 + 1 /* legend */);
        assert_eq!(tick(-1.0, true, 0.3), "0.100");
        assert_eq!(tick(2.0, true, 0.3), "100");
        assert_eq!(tick(0.5, false, 0.1), "0.500");
    }

    #[test]
    fn tick_labels_a_step_apart_differ() {
        // Labels 0.0005 apart on an axis over [0, 0.0055] (step 0.00055): 4 places.
        assert_eq!(tick(0.004, false, 0.00055), "0.0040");
        assert_eq!(tick(0.0045, false, 0.00055), "0.0045");
        // Coarse steps keep three significant places.
        assert_eq!(tick(0.25, false, 0.1), "0.250");
        assert_eq!(tick(12.5, false, 5.0), "12.50");
        assert_eq!(tick(250.0, false, 50.0), "250");
        // ... and fine ones get more: 1.2345 vs 1.2350, 100.5 vs 101.0.
        assert_eq!(tick(1.2345, false, 0.0005), "1.2345");
        assert_eq!(tick(100.5, false, 0.5), "100.5");
        // Scientific labels: a mantissa place per decade between value and step.
        assert_eq!(tick(4.5e-4, false, 5e-5), "4.5e-4");
        assert_eq!(tick(4.55e-4, false, 5e-6), "4.55e-4");
        assert_eq!(tick(2.0e5, false, 1e5), "2.0e5");
        assert_eq!(tick(5.4e-20, false, 0.00055), "0");
        // Every label of a real axis is distinct.
        let (lo, hi) = (-0.000_55_f64, 0.005_f64);
        let step = (hi - lo) / 10.0;
        let labels: Vec<String> = (0..12)
            .map(|k| tick(-0.0005 + 0.0005 * k as f64, false, step))
            .collect();
        let mut unique = labels.clone();
        unique.dedup();
        assert_eq!(unique.len(), labels.len(), "{labels:?}");
    }
}
