//! `granavg accuracy [--quick] --out DIR`: the error of each accuracy setting against an
//! exact answer, and its wall time; `accuracy.csv`, `accuracy.md` and `accuracy.svg`.
//!
//! The scene is a periodic hexagonal lattice of touching equal disks, shifted off the bin
//! planes. Bins span whole lattice periods in y (two rows, 2h = √3 d), so the exact ν of a
//! bin [x1, x2] × (whole periods) reduces to one dimension: Σ over the disks of one period
//! of the disk area between the lines x1 and x2, divided by 2h (x2 − x1). That area is the
//! closed-form circular-segment formula below, written independently of `granavg::volumes`.

use crate::cli::AccuracyArgs;
use anyhow::{Context, Result};
use granavg::engine::{AverageConfig, Averager};
use granavg::model::{Dimension, Real, SimBox, Snapshot, Vector};
use granavg::volumes::{CartesianGrid, WeightScheme};
use plotters::prelude::*;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

mod snapshots;
mod timestep;

/// Lattice columns: prime, so that bin widths L / n are rarely commensurate with d / 2.
const COLUMNS: usize = 47;
/// Lattice periods in y (two rows each); divisible by every y-bin multiple used below.
const PERIODS: usize = 60;
/// Disk radius.
const RADIUS: Real = 1.0;
/// Shift of the lattice off the bin planes, in units of d and h.
const SHIFT: (Real, Real) = (0.3, 0.2);

/// One measured setting.
pub struct Row {
    pub study: &'static str,
    pub setting: String,
    pub error: Real,
    pub seconds: Real,
}

/// The touching hexagonal lattice.
struct Lattice {
    snap: Snapshot,
    d: Real,
    h: Real,
    /// x of the centres of one y period (both rows), before periodic images.
    period_x: Vec<Real>,
}

fn lattice() -> Lattice {
    let d = 2.0 * RADIUS;
    let h = d * 3f64.sqrt() / 2.0;
    let ny = 2 * PERIODS;
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(
            Vector::zeros(),
            Vector::new(COLUMNS as Real * d, ny as Real * h, 1.0),
            [true, true, false],
        ),
        ..Snapshot::default()
    };
    s.particles.radius.start();
    s.particles.mass.start();
    let mut period_x = Vec::new();
    for j in 0..ny {
        for i in 0..COLUMNS {
            let x = (i as Real + 0.5 * (j % 2) as Real + SHIFT.0) * d;
            let y = (j as Real + SHIFT.1) * h;
            s.particles.id.push((j * COLUMNS + i + 1) as u64);
            s.particles.position.push(Vector::new(x, y, 0.0));
            s.particles.radius.push(RADIUS);
            s.particles.mass.push(1.0);
            if j < 2 {
                period_x.push(x);
            }
        }
    }
    Lattice {
        snap: s,
        d,
        h,
        period_x,
    }
}

/// Area of the disk (radius a, centre 0) left of the line x = u.
fn left_area(u: Real, a: Real) -> Real {
    let t = (u / a).clamp(-1.0, 1.0);
    a * a * (t * (1.0 - t * t).sqrt() + t.asin() + PI / 2.0)
}

/// Exact ν of the bin [x1, x2] × (whole y periods).
fn exact_nu(lat: &Lattice, x1: Real, x2: Real) -> Real {
    let len = lat.snap.sim_box.hi.x - lat.snap.sim_box.lo.x;
    let mut area = 0.0;
    for &c in &lat.period_x {
        for image in [-1.0, 0.0, 1.0] {
            let c = c + image * len;
            area += left_area(x2 - c, RADIUS) - left_area(x1 - c, RADIUS);
        }
    }
    area / (2.0 * lat.h * (x2 - x1))
}

/// RMS over the bins of ν − exact ν, for `bins` = [x bins, y bins] and `weight`, and the
/// mean wall time of one average over `reps` repetitions.
fn measure(
    lat: &Lattice,
    bins: [usize; 2],
    weight: WeightScheme,
    reps: usize,
) -> Result<(Real, Real)> {
    let len = lat.snap.sim_box.hi.x - lat.snap.sim_box.lo.x;
    let w = len / bins[0] as Real;
    let want: Vec<Real> = (0..bins[0])
        .map(|i| exact_nu(lat, i as Real * w, (i + 1) as Real * w))
        .collect();
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.weight = weight;
    let mut table = None;
    // One untimed pass first, so that page faults of the first allocations are not
    // charged to whichever setting happens to run first.
    let mut start = Instant::now();
    for rep in 0..=reps {
        if rep == 1 {
            start = Instant::now();
        }
        let grid = CartesianGrid::new(&lat.snap.sim_box, Dimension::Two, &bins, None)
            .context("accuracy: building the bins")?;
        let mut av = Averager::new(Box::new(grid), cfg.clone());
        av.add_snapshot(&lat.snap)
            .context("accuracy: averaging the lattice")?;
        table = Some(av.finish());
    }
    let seconds = start.elapsed().as_secs_f64() / reps as Real;
    let t = table.expect("reps >= 1");
    let nu = t.column("nu").context("accuracy: no nu column")?;
    let xc = t.column("x").context("accuracy: no x column")?;
    let mut sum = 0.0;
    for row in &t.rows {
        let i = ((row[xc] / w).floor() as usize).min(bins[0] - 1);
        sum += (row[nu] - want[i]).powi(2);
    }
    Ok(((sum / t.rows.len() as Real).sqrt(), seconds))
}

/// Runs every study; the rows and notes on what was simulated.
pub fn studies(quick: bool) -> Result<(Vec<Row>, Vec<String>)> {
    let lat = lattice();
    let reps = if quick { 3 } else { 20 };
    let mut rows = Vec::new();
    // Bins of about 1.3 d × √3 d: comparable to the particles, not commensurate in x.
    for (name, weight) in [
        ("center", WeightScheme::Center),
        ("slices", WeightScheme::Slices),
        ("exact", WeightScheme::Exact),
    ] {
        let (error, seconds) = measure(&lat, [36, PERIODS], weight, reps)?;
        rows.push(Row {
            study: "weight",
            setting: name.into(),
            error,
            seconds,
        });
    }
    // Bin size ≈ k d with the default (slices): x bins COLUMNS / k, y bins whole periods.
    for k in [1usize, 2, 4, 8] {
        let nx = (COLUMNS as Real / k as Real).round() as usize;
        let m = ((k as Real * lat.d / (2.0 * lat.h)).round() as usize).max(1);
        let (error, seconds) = measure(&lat, [nx, PERIODS / m], WeightScheme::Slices, reps)?;
        rows.push(Row {
            study: "volume-size",
            setting: format!("{k}d"),
            error,
            seconds,
        });
    }
    let (snap_rows, note) = snapshots::study(quick)?;
    rows.extend(snap_rows);
    rows.extend(timestep::study(quick)?);
    Ok((rows, vec![note]))
}

/// `granavg accuracy`.
pub fn run(args: &AccuracyArgs) -> Result<()> {
    let (rows, notes) = studies(args.quick)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("{}: cannot create the output folder", args.out.display()))?;
    let mut csv = String::from("study,setting,error,seconds\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{},{:e},{:e}",
            r.study, r.setting, r.error, r.seconds
        );
    }
    write(&args.out.join("accuracy.csv"), &csv)?;
    write(
        &args.out.join("accuracy.md"),
        &markdown(&rows, &notes, args.quick),
    )?;
    plot(&rows, &args.out.join("accuracy.svg"))?;
    if !args.quiet {
        eprint!("{}", markdown(&rows, &notes, args.quick));
    }
    Ok(())
}

/// Through a temporary name (and synced under `--sync`), as every output of granavg.
fn write(path: &Path, text: &str) -> Result<()> {
    Ok(granavg::output::AtomicFile::write_all(
        path,
        text.as_bytes(),
    )?)
}

fn markdown(rows: &[Row], notes: &[String], quick: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# granavg accuracy{}\n\n`weight`, `volume-size`: periodic hexagonal lattice of {} touching disks \
         (radius {RADIUS}), shifted off the bin planes; error = RMS over the bins of ν − exact ν, the \
         exact ν from the closed-form disk area between two lines (bins span whole lattice periods in y).\n\n\
         `snapshots`: Couette v_phi and sigma_rphi profiles (12 rings) over the first k snapshots; \
         error = RMS over the rings of the difference to the all-snapshot profile, and (`sem`) the RMS of \
         the engine's block standard error, both relative to the RMS of the all-snapshot profile.\n\n\
         `timestep`: dt = t_c/N; `restitution`: |e(dt) − e| for the analytic head-on linear \
         spring–dashpot collision; `oblique`: largest deviation of the final velocities and ω a from a \
         run at t_c/20000, relative to the impact speed.\n",
        if quick { " --quick" } else { "" },
        COLUMNS * 2 * PERIODS
    );
    s.push_str("| study | setting | error | seconds |\n|---|---|---|---|\n");
    for r in rows {
        let _ = writeln!(
            s,
            "| {} | {} | {:.3e} | {:.3e} |",
            r.study, r.setting, r.error, r.seconds
        );
    }
    s.push('\n');
    for n in notes {
        let _ = writeln!(s, "- {n}");
    }
    s
}

/// Error against time, log–log; zero errors are drawn at 1e-17 (below double rounding).
fn plot(rows: &[Row], path: &Path) -> Result<()> {
    let floor = 1e-17;
    let pts: Vec<(Real, Real)> = rows
        .iter()
        .map(|r| (r.seconds.max(1e-7), r.error.max(floor)))
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = (Real::MAX, Real::MIN, Real::MAX, Real::MIN);
    for &(x, y) in &pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let root = SVGBackend::new(path, (720, 480)).into_drawing_area();
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("granavg accuracy: error against time", ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(
                (x0 / 2.0..x1 * 2.0).log_scale(),
                (y0 / 10.0..y1 * 10.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc("seconds per average")
            .y_desc("error (see accuracy.md)")
            .draw()?;
        for (k, study) in ["weight", "volume-size", "snapshots", "timestep"]
            .iter()
            .enumerate()
        {
            let color = Palette99::pick(k).to_rgba();
            let series: Vec<(Real, Real)> = rows
                .iter()
                .zip(&pts)
                .filter(|(r, _)| r.study == *study)
                .map(|(_, &p)| p)
                .collect();
            chart
                .draw_series(series.iter().map(|&p| Circle::new(p, 5, color.filled())))?
                .label(*study)
                .legend(move |(x, y)| Circle::new((x, y), 5, color.filled()));
            for (r, &p) in rows.iter().zip(&pts).filter(|(r, _)| r.study == *study) {
                chart.draw_series(std::iter::once(Text::new(
                    r.setting.clone(),
                    (p.0 * 1.1, p.1),
                    ("sans-serif", 12),
                )))?;
            }
        }
        chart
            .configure_series_labels()
            .border_style(BLACK)
            .background_style(WHITE)
            .draw()?;
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| anyhow::anyhow!("{}: cannot draw the plot: {e}", path.display()))
}
