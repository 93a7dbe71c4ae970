//! A periodic box that changes between snapshots (LAMMPS `fix deform`, a YADE
//! `PeriTriaxController`): the Cartesian cells follow it, so each snapshot is averaged over
//! the same fractions of its own box and per its own cell measure. Checked by hand on a
//! growing cube, and against YADE's own `getStress()` on a deforming periodic packing.

use crate::support::{average_fields, num, repo, series_csv, tempdir, CsvRow};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// A LAMMPS `dump custom` snapshot: a cube of side `l` (`bounds`: `pp pp pp` or `ff ff ff`)
/// with the particles `(id, x, y, z)`, radius `a`, mass 1.
fn snapshot(step: u64, l: f64, bounds: &str, a: f64, rows: &[(u64, f64, f64, f64)]) -> String {
    let mut s = format!(
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {bounds}\n0 {l}\n0 {l}\n0 {l}\nITEM: ATOMS id type x y z radius mass\n",
        rows.len()
    );
    for (id, x, y, z) in rows {
        s.push_str(&format!("{id} 1 {x} {y} {z} {a} 1\n"));
    }
    s
}

/// The two snapshots of the tests below: one sphere of radius `a` at `(L/4, L/2, L/2)` in a
/// cube of side L, then at `second` in a cube of side 2L, both with `bounds`.
fn grow_cube(dir: &Path, bounds: &str, a: f64, second: (f64, f64, f64)) -> [PathBuf; 2] {
    let l = 1.0;
    let p1 = dir.join("dump.0");
    let p2 = dir.join("dump.100");
    let first = snapshot(0, l, bounds, a, &[(1, 0.25 * l, 0.5 * l, 0.5 * l)]);
    std::fs::write(&p1, first).unwrap();
    let (x, y, z) = second;
    std::fs::write(&p2, snapshot(100, 2.0 * l, bounds, a, &[(1, x, y, z)])).unwrap();
    [p1, p2]
}

/// `average` on `files` with `extra`: the rows of fields.csv and fields.json.
fn average(files: &[PathBuf], extra: &[&str], out: &Path) -> (Vec<CsvRow>, serde_json::Value) {
    let files: Vec<String> = files
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    let mut args: Vec<&str> = files.iter().map(String::as_str).collect();
    args.extend_from_slice(extra);
    average_fields(&args, out)
}

/// Two snapshots of one sphere (radius a) at the same fractions (1/4, 1/2, 1/2) of a cube
/// that doubles its side from L to 2L. Its volume fraction is V_p/L³, then V_p/(8 L³):
/// the mean is (9/16) V_p/L³. In two cells along x it stays in the first one, whose mean
/// ν is twice that. The first cells kept fixed would have wrapped the second position
/// (x = L/2) into the second cell instead, and counted V_p/L³ twice over one box.
#[test]
fn the_cells_follow_a_periodic_box_that_grows() {
    let d = tempdir("deforming-grow");
    let (l, a) = (1.0, 0.05);
    let vp = 4.0 / 3.0 * PI * a * a * a;
    let files = grow_cube(&d, "pp pp pp", a, (0.5 * l, l, l));
    let center = ["--weight", "center"];
    let (rows, json) = average(
        &files,
        &[&["--bins", "1"][..], &center].concat(),
        &d.join("one"),
    );
    let col = |n: &str| rows[0][n];
    let want = 9.0 / 16.0 * vp / (l * l * l);
    assert!(
        (col("nu") - want).abs() <= 1e-15 * want,
        "nu {} vs {want}",
        col("nu")
    );
    // ϱ with unit masses: (1/L³ + 1/(8 L³))/2.
    assert!(
        (col("rho") - 9.0 / 16.0).abs() <= 1e-15,
        "rho {}",
        col("rho")
    );
    let warned = json["warnings"].as_array().unwrap().iter().any(|w| {
        w.as_str()
            .unwrap()
            .starts_with("the periodic box changes (first at TIMESTEP 100): the cells follow it")
    });
    assert!(warned, "{}", json["warnings"]);

    let (rows, _) = average(
        &files,
        &[&["--bins", "2,1,1"][..], &center].concat(),
        &d.join("two"),
    );
    let (first, second) = (rows[0]["nu"], rows[1]["nu"]);
    assert!(
        (first - 2.0 * want).abs() <= 1e-15 * want,
        "first cell {first} vs {}",
        2.0 * want
    );
    assert_eq!(second, 0.0);
}

/// `--series` on the growing cube: each snapshot is averaged over its own cells, so the rows
/// of series.csv give the cell bounds of that snapshot's box (x from 0 to L/2, then to L in
/// the box of side 2L) and its own ν: V_p/(L³/2), then V_p/(8 L³/2); their mean is
/// fields.csv's 9/8 V_p/L³.
#[test]
fn a_series_follows_the_growing_cube_snapshot_by_snapshot() {
    let d = tempdir("deforming-grow-series");
    let (l, a) = (1.0, 0.05);
    let vp = 4.0 / 3.0 * PI * a * a * a;
    let files = grow_cube(&d, "pp pp pp", a, (0.5 * l, l, l));
    let out = d.join("out");
    let (rows, _) = average(
        &files,
        &["--bins", "2,1,1", "--weight", "center", "--series"],
        &out,
    );
    let series = series_csv(&out);
    assert_eq!(series.len(), 4, "two snapshots × two cells");
    let cell0 = |k: usize| &series[2 * k];
    for (k, (step, side)) in [(0.0, l), (100.0, 2.0 * l)].into_iter().enumerate() {
        let r = cell0(k);
        assert_eq!(
            (r["snapshot"], r["timestep"], r["bin"]),
            (k as f64, step, 0.0)
        );
        assert_eq!((r["x_lo"], r["x_hi"]), (0.0, side / 2.0), "snapshot {k}");
        let nu = vp / (side * side * side / 2.0);
        assert!(
            (r["nu"] - nu).abs() <= 1e-15 * nu,
            "snapshot {k}: nu {} vs {nu}",
            r["nu"]
        );
        assert_eq!(series[2 * k + 1]["nu"], 0.0);
    }
    let mean = (cell0(0)["nu"] + cell0(1)["nu"]) / 2.0;
    assert!((mean - rows[0]["nu"]).abs() <= 1e-15 * mean);
    assert!((rows[0]["nu"] - 9.0 / 8.0 * vp).abs() <= 1e-15 * vp);
}

/// Without a periodic axis the box is no material cell (a shrink-wrapped or growing open
/// box): the cells stay fixed in space, as before, and the warning says so.
#[test]
fn the_cells_stay_fixed_where_the_changing_box_is_not_periodic() {
    let d = tempdir("deforming-open");
    let (l, a) = (1.0, 0.05);
    let vp = 4.0 / 3.0 * PI * a * a * a;
    let files = grow_cube(&d, "ff ff ff", a, (0.5 * l, 1.5 * l, 1.5 * l));
    let (rows, json) = average(
        &files,
        &["--bins", "1", "--weight", "center"],
        &d.join("one"),
    );
    let col = |n: &str| rows[0][n];
    // The first box holds the sphere at TIMESTEP 0 only (at TIMESTEP 100 it lies at
    // y = z = 1.5 L, beyond the first box).
    let want = 0.5 * vp / (l * l * l);
    assert!(
        (col("nu") - want).abs() <= 1e-15 * want,
        "nu {} vs {want}",
        col("nu")
    );
    let warned = json["warnings"].as_array().unwrap().iter().any(|w| {
        w.as_str()
            .unwrap()
            .starts_with("the box changes (first at TIMESTEP 100): the volumes stay fixed")
    });
    assert!(warned, "{}", json["warnings"]);
}

/// YADE's own numbers: a cohesive periodic packing whose cell expands (`velGrad` 3·I), and a
/// frictional one whose cell shears and tilts in xy, xz and yz, three snapshots each
/// (fixtures/yade/deforming/). Over one volume holding the cell, σ = −getStress averaged
/// over the snapshots, and ν = the mean of Σ V_p / V_cell; the files carry 6 digits
/// (VTKExporter's `%g`), the bound of the single-snapshot test (1.5e-5 of the largest
/// component). With the first cell kept, the errors were 1e-3 and 3e-4.
#[test]
fn a_deforming_yade_cell_averages_to_the_mean_of_getstress() {
    for case in ["peri_coh", "peri_tilt"] {
        let dir = repo().join("fixtures/yade/deforming").join(case);
        let ex: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap())
                .unwrap();
        let ex = ex.as_array().unwrap();
        assert_eq!(ex.len(), 3, "{case}: three snapshots");
        let files = |prefix: &str| -> Vec<PathBuf> {
            let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(prefix))
                .collect();
            v.sort();
            v
        };
        let spheres = files("exp-spheres-");
        let intrs = files("exp-intrs-");
        assert_eq!((spheres.len(), intrs.len()), (3, 3), "{case}");
        let mut extra: Vec<String> = vec!["--contacts".into()];
        extra.extend(intrs.iter().map(|p| p.to_string_lossy().into_owned()));
        extra.extend(["--bins".into(), "1".into(), "--series".into()]);
        let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
        let out = tempdir(&format!("deforming-{case}"));
        let (rows, _) = average(&spheres, &extra, &out);
        let col = |n: &str| rows[0][n];
        let mean = |f: &dyn Fn(&serde_json::Value) -> f64| ex.iter().map(f).sum::<f64>() / 3.0;
        let g = |s: &serde_json::Value, a: usize, b: usize| s["getStress"][a][b].as_f64().unwrap();
        let scale = (0..3)
            .map(|a| mean(&|s| g(s, a, a)).abs())
            .fold(0.0, f64::max);
        for (a, x) in ["x", "y", "z"].iter().enumerate() {
            for (b, y) in ["x", "y", "z"].iter().enumerate() {
                let want = -mean(&|s| g(s, a, b));
                let got = col(&format!("sigma_{x}{y}"));
                assert!(
                    (got - want).abs() <= 1.5e-5 * scale,
                    "{case}: sigma_{x}{y} = {got}, mean -getStress = {want}"
                );
            }
        }
        // `contacts` is a count (two ends per sphere-sphere interaction), which no cell
        // measure divides: the mean of YADE's counts, not rescaled with the cell (an
        // acceptance probe found 257.76 for 258 here).
        let ends = mean(&|s| 2.0 * num(&s["n_sphere_sphere"]));
        assert!(
            (col("contacts") - ends).abs() <= 1e-12 * ends,
            "{case}: contacts {} vs {ends}",
            col("contacts")
        );
        let nu_of = |s: &serde_json::Value| num(&s["sum_sphere_volume"]) / num(&s["cell_volume"]);
        let nu = mean(&nu_of);
        assert!(
            (col("nu") - nu).abs() <= 1.5e-5 * nu,
            "{case}: nu {} vs {nu}",
            col("nu")
        );
        // series.csv: each iteration on its own, over its own cell, is −getStress of that
        // iteration, and ν its Σ V_p / V_cell.
        let series = series_csv(&out);
        assert_eq!(series.len(), 3, "{case}: one row per snapshot");
        for (row, s) in series.iter().zip(ex) {
            let it = num(&s["iter"]);
            assert_eq!(
                row["timestep"], it,
                "{case}: the iteration from the file name"
            );
            let scale = (0..3).map(|a| g(s, a, a).abs()).fold(0.0, f64::max);
            for (a, x) in ["x", "y", "z"].iter().enumerate() {
                for (b, y) in ["x", "y", "z"].iter().enumerate() {
                    let (got, want) = (row[&format!("sigma_{x}{y}")], -g(s, a, b));
                    assert!(
                        (got - want).abs() <= 1.5e-5 * scale,
                        "{case}, iteration {it}: sigma_{x}{y} = {got}, -getStress = {want}"
                    );
                }
            }
            let nu = nu_of(s);
            assert!((row["nu"] - nu).abs() <= 1.5e-5 * nu, "{case}, {it}: nu");
        }
    }
}

/// A `pp pp mm` snapshot: box [0, lx] × [0, 1] × [0, lz], one sphere of radius 0.01 and
/// mass 1 at `(x, 0.5, 0.3)`.
fn shrink_wrapped_snapshot(step: u64, lx: f64, lz: f64, x: f64) -> String {
    format!(
        "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp mm\n0 {lx}\n0 1\n0 {lz}\nITEM: ATOMS id type x y z vx vy vz radius mass\n1 1 {x} 0.5 0.3 0 0 0 0.01 1\n"
    )
}

/// A box periodic in x and y and shrink-wrapped in z (`boundary p p m`, a pour): the top
/// moves with the particles, it is no material cell, so the z cells stay where the first
/// snapshot put them while the periodic x follows the box. One resting sphere at z = 0.3,
/// the top rising from 1 to 2 and the periodic x side from 1 to 2 (the sphere at the same
/// fraction 1/4): with `--bins 2,1,4 --weight center` it is in cell (0, 0, 1), z ∈ [0.25,
/// 0.5), in both snapshots, of measure 0.5 · 1 · 0.25 then 1 · 1 · 0.25 (x followed), so
/// ν there is (V_p/0.125 + V_p/0.25)/2 = 6 V_p and 0 in every other cell. Cells that
/// followed z too put the sphere at the fraction 0.15 of the second box, in z cell 0 (an
/// acceptance probe found a settled pour's ν(z) off by 2.5 this way).
#[test]
fn a_shrink_wrapped_axis_stays_fixed_in_space_while_the_periodic_ones_follow() {
    let d = tempdir("deforming-shrink");
    let vp = 4.0 / 3.0 * PI * 0.01f64.powi(3);
    let both = d.join("dump.both");
    std::fs::write(
        &both,
        shrink_wrapped_snapshot(0, 1.0, 1.0, 0.25) + &shrink_wrapped_snapshot(100, 2.0, 2.0, 0.5),
    )
    .unwrap();
    let bins = ["--bins", "2,1,4", "--weight", "center", "--series"];
    let out = d.join("both");
    let (rows, json) = average(&[both], &bins, &out);
    assert_eq!(rows.len(), 8);
    for (i, row) in rows.iter().enumerate() {
        let want = if i == 2 { 6.0 * vp } else { 0.0 };
        assert!(
            (row["nu"] - want).abs() <= 1e-15 * 6.0 * vp,
            "cell {i}: nu {} vs {want}",
            row["nu"]
        );
    }
    // The z bounds written are the first box's quarters.
    assert_eq!((rows[2]["z_lo"], rows[2]["z_hi"]), (0.25, 0.5));
    // Each snapshot alone: V_p/0.125, then V_p/0.25, in the same cell.
    let series = series_csv(&out);
    let cell2: Vec<f64> = series
        .iter()
        .filter(|r| r["bin"] == 2.0)
        .map(|r| r["nu"])
        .collect();
    assert_eq!(cell2.len(), 2);
    assert!((cell2[0] - 8.0 * vp).abs() <= 1e-15 * 8.0 * vp, "{cell2:?}");
    assert!((cell2[1] - 4.0 * vp).abs() <= 1e-15 * 4.0 * vp, "{cell2:?}");
    let w = crate::support::warnings(&json);
    assert!(
        w.iter().any(|w| w
            .starts_with("the periodic box changes (first at TIMESTEP 100): the cells follow it")
            && w.contains("along the shrink-wrapped z the cells stay fixed in space")),
        "{w:?}"
    );

    // Only the shrink-wrapped top moves (the probe's `pp pp mm` case): nothing follows,
    // the sphere stays in z cell [0.25, 0.5) of the first box, ν = V_p/0.25 there.
    let top = d.join("dump.top");
    std::fs::write(
        &top,
        shrink_wrapped_snapshot(0, 1.0, 1.0, 0.25) + &shrink_wrapped_snapshot(100, 1.0, 2.0, 0.25),
    )
    .unwrap();
    let (rows, json) = average(
        &[top],
        &["--bins", "1,1,4", "--weight", "center"],
        &d.join("top"),
    );
    let nu: Vec<f64> = rows.iter().map(|r| r["nu"]).collect();
    assert_eq!(nu.len(), 4);
    assert_eq!(nu[0], 0.0, "{nu:?}");
    assert!((nu[1] - 4.0 * vp).abs() <= 1e-15 * 4.0 * vp, "{nu:?}");
    assert_eq!((nu[2], nu[3]), (0.0, 0.0), "{nu:?}");
    let w = crate::support::warnings(&json);
    assert!(
        w.iter().any(|w| w.starts_with(
            "the box changes (first at TIMESTEP 100): the volumes stay fixed in space"
        )),
        "{w:?}"
    );
}
