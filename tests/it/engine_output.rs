//! Output files read back by independent readers, and the averaging's own invariants
//! (thread-count independence, block standard errors).

use crate::engine_scenes::*;
use crate::support::tempdir;
use granavg::engine::{AverageConfig, Averager};
use granavg::model::{Dimension, Real, SimBox, Snapshot, Vector};
use granavg::output::csv_writer::write_csv;
use granavg::output::json_writer::{write_json, Provenance};

#[test]
fn csv_and_json_round_trip_with_nan() {
    let lat = hexagonal(6, 4, 1.0, 0.02, 1.0e3);
    let t = average(
        whole_box(&lat.snap),
        AverageConfig::new(Dimension::Two),
        &[&lat.snap],
    );
    let dir = tempdir("engine_output_csv");
    let csv_path = dir.join("fields.csv");
    write_csv(&t, &csv_path).unwrap();
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(header, t.names());
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.unwrap()).collect();
    assert_eq!(rows.len(), 1);
    for (c, cell) in rows[0].iter().enumerate() {
        let x: Real = cell.parse().unwrap();
        let want = t.rows[0][c];
        assert!(
            x == want || (x.is_nan() && want.is_nan()),
            "{}: {cell} vs {want}",
            header[c]
        );
    }
    let json_path = dir.join("fields.json");
    write_json(&t, &Provenance::default(), &json_path).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_path).unwrap()).unwrap();
    let row = &v["rows"][0];
    assert_eq!(row["nu"].as_f64().unwrap(), t.get(0, "nu").unwrap());
    assert!(row["kappa_zx"].is_null(), "NaN is null in JSON");
    assert_eq!(v["columns"]["sigma_xy"]["unit"], "Pa");
    assert!(v["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w.as_str().unwrap().contains("kappa")));
    // No temporary files are left behind.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "{names:?}");
}

/// A disordered periodic 2D packing: perturbed forces and velocities so that every field
/// has non-trivial digits.
fn disordered() -> Snapshot {
    let mut lat = hexagonal(80, 60, 1.0, 0.02, 1.0e3);
    let mut rng = Lcg(42);
    let s = &mut lat.snap;
    for f in s.contacts.force.get_mut().unwrap() {
        *f += Vector::new(rng.next() - 0.5, rng.next() - 0.5, 0.0);
    }
    let n = s.particles.len();
    s.particles
        .velocity
        .start()
        .extend((0..n).map(|_| Vector::new(rng.next(), rng.next(), 0.0)));
    s.particles
        .omega
        .start()
        .extend((0..n).map(|_| Vector::new(0.0, 0.0, rng.next())));
    let nc = s.contacts.len();
    s.contacts
        .history
        .start()
        .extend((0..nc).map(|_| Vector::new(rng.next() * 1e-3, rng.next() * 1e-3, 0.0)));
    lat.snap
}

#[test]
fn results_are_bit_identical_for_every_thread_count() {
    let s = disordered();
    assert!(s.particles.len() > 2 * 2048, "several work chunks");
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let grid = TestGrid {
                lo: s.sim_box.lo,
                hi: s.sim_box.hi,
                n: [5, 4, 1],
                dim: Dimension::Two,
            };
            average(
                Box::new(grid),
                AverageConfig::new(Dimension::Two),
                &[&s, &s],
            )
        })
    };
    let one = run(1);
    for threads in [2, 3] {
        let other = run(threads);
        for (a, b) in one.rows.iter().zip(&other.rows) {
            for (x, y) in a.iter().zip(b) {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
    }
    // The fields are really there (not all NaN).
    assert!(one.get(3, "kappa_zx").unwrap().is_finite());
    assert!(one.get(3, "eps_xy").unwrap().is_finite());
}

#[test]
fn standard_errors_come_from_blocks() {
    // One particle whose mass is t in snapshot t = 0..63. With 32 blocks kept, 64
    // snapshots end as 16 blocks of 4: block means of m are 4k + 1.5 (k = 0..15),
    // Σ (4k + 1.5 − 31.5)² = 16 Σ (k − 7.5)² = 16·340, sem = sqrt(5440 / (16·15)) / V.
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::new(2.0, 2.0, 1.0), [false; 3]),
        ..Snapshot::default()
    };
    s.particles.id.push(1);
    s.particles.position.push(Vector::new(1.0, 1.0, 0.0));
    s.particles.radius.start().push(0.1);
    s.particles.mass.start().push(0.0);
    let mut av = Averager::new(whole_box(&s), AverageConfig::new(Dimension::Two));
    for t in 0..64 {
        s.timestep = t;
        s.particles.mass.get_mut().unwrap()[0] = t as Real;
        assert!(av.add_snapshot(&s).unwrap());
    }
    let t = av.finish();
    let v = 4.0;
    close(t.get(0, "rho").unwrap(), 31.5 / v, 1e-15, "rho");
    close(
        t.get(0, "rho_sem").unwrap(),
        (5440.0f64 / 240.0).sqrt() / v,
        1e-14,
        "rho_sem",
    );
    // ν is the same in every snapshot: its error is rounding only.
    assert!(t.get(0, "nu_sem").unwrap() <= 1e-15 * t.get(0, "nu").unwrap());
    assert_eq!(t.meta.blocks, 16);
    assert_eq!(t.meta.block_len, 4);
}

#[test]
fn time_window_and_every() {
    let lat = hexagonal(6, 4, 1.0, 0.02, 1.0e3);
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.window.t_min = Some(0.2);
    cfg.window.t_max = Some(0.8);
    cfg.window.dt = Some(1e-3);
    cfg.window.every = 2;
    let mut av = Averager::new(whole_box(&lat.snap), cfg);
    let mut s = lat.snap.clone();
    let mut used = Vec::new();
    for step in (0..=1000).step_by(100) {
        s.timestep = step;
        if av.add_snapshot(&s).unwrap() {
            used.push(step);
        }
    }
    // In the window (inclusive): 200..=800, 7 snapshots; every 2nd of them.
    assert_eq!(used, vec![200, 400, 600, 800]);
    let t = av.finish();
    assert_eq!(t.meta.snapshots_used, 4);
    assert_eq!(t.meta.time_window, Some([0.2, 0.8]));
    // A window without any time to compare with is an error naming the snapshot.
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.window.t_min = Some(0.0);
    let mut av = Averager::new(whole_box(&lat.snap), cfg);
    let err = av.add_snapshot(&s).unwrap_err().to_string();
    assert!(
        err.contains("TIMESTEP 1000") && err.contains("--dt"),
        "{err}"
    );
}

#[test]
fn vtk_outputs_read_back_by_vtkio() {
    use granavg::output::vtk_writer::write_vtk;
    use vtkio::model::{Attribute, DataSet, IOBuffer, Piece};
    let lat = hexagonal(6, 4, 1.0, 0.02, 1.0e3);
    let s = &lat.snap;
    let grid = TestGrid {
        lo: s.sim_box.lo,
        hi: s.sim_box.hi,
        n: [3, 2, 1],
        dim: Dimension::Two,
    };
    let t = average(Box::new(grid), AverageConfig::new(Dimension::Two), &[s]);
    let dir = tempdir("engine_output_vtk");
    let path = write_vtk(&t, &dir).unwrap();
    assert_eq!(path.file_name().unwrap(), "fields.vtr");
    let vtk = vtkio::Vtk::import(&path).unwrap();
    let DataSet::RectilinearGrid { pieces, .. } = vtk.data else {
        panic!("not a rectilinear grid")
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    let nu = p
        .data
        .cell
        .iter()
        .find_map(|a| match a {
            Attribute::DataArray(d) if d.name == "nu" => Some(d.data.clone()),
            _ => None,
        })
        .unwrap_or_else(|| {
            panic!(
                "nu array: {:?}",
                p.data
                    .cell
                    .iter()
                    .map(|a| a.name().to_string())
                    .take(12)
                    .collect::<Vec<_>>()
            )
        });
    let IOBuffer::F64(nu) = nu else {
        panic!("f64 data")
    };
    assert_eq!(nu.len(), 6);
    // Cell (i, j) of the grid is x-fastest; the test grid numbers its volumes the same way.
    for (v, x) in nu.iter().enumerate() {
        assert_eq!(*x, t.get(v, "nu").unwrap());
    }
    // Rings become polygon cells of an unstructured grid.
    let rings = TestRings {
        center: [3.0, 1.5],
        r_min: 0.5,
        r_max: 1.5,
        n: 4,
    };
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.coordinates = granavg::engine::Coordinates::Cylindrical { center: [3.0, 1.5] };
    let t = average(Box::new(rings), cfg, &[s]);
    let path = write_vtk(&t, &dir).unwrap();
    let vtk = vtkio::Vtk::import(&path).unwrap();
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("not unstructured")
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    assert_eq!(p.cells.types.len(), 4);
    assert_eq!(p.data.cell.len(), t.columns.len());
}

#[test]
fn plots_are_svg_for_every_field() {
    use granavg::output::plots::write_plots;
    let lat = hexagonal(6, 4, 1.0, 0.02, 1.0e3);
    let s = &lat.snap;
    let grid = TestGrid {
        lo: s.sim_box.lo,
        hi: s.sim_box.hi,
        n: [3, 1, 1],
        dim: Dimension::Two,
    };
    let t = average(Box::new(grid), AverageConfig::new(Dimension::Two), &[s]);
    let dir = tempdir("engine_output_plots");
    let n = write_plots(&t, &dir).unwrap();
    assert_eq!(n, t.fields);
    let svg = std::fs::read_to_string(dir.join("sigma_xx.svg")).unwrap();
    assert!(
        svg.starts_with("<svg") && svg.contains("sigma_xx"),
        "{}",
        &svg[..200.min(svg.len())]
    );
}

#[test]
fn csv_is_read_by_pandas() {
    if !crate::support::python(&["pandas"]) {
        return;
    }
    let lat = hexagonal(6, 4, 1.0, 0.02, 1.0e3);
    let t = average(
        whole_box(&lat.snap),
        AverageConfig::new(Dimension::Two),
        &[&lat.snap],
    );
    let dir = tempdir("engine_output_pandas");
    let path = dir.join("fields.csv");
    write_csv(&t, &path).unwrap();
    let script = format!(
        "import pandas as pd, math\nd = pd.read_csv({:?})\nprint(repr(float(d['sigma_xx'][0])), math.isnan(d['kappa_zx'][0]), len(d.columns))",
        path.to_str().unwrap()
    );
    let out = std::process::Command::new("python3")
        .args(["-c", &script])
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let parts: Vec<&str> = text.split_whitespace().collect();
    assert_eq!(
        parts.len(),
        3,
        "{text} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        parts[0].parse::<Real>().unwrap(),
        t.get(0, "sigma_xx").unwrap()
    );
    assert_eq!(parts[1], "True");
    assert_eq!(parts[2].parse::<usize>().unwrap(), t.columns.len());
}

/// The contract's column names, for a frame with axes `ax` in dimension `d`.
fn contract_columns(ax: [&str; 3], d: usize) -> Vec<String> {
    let comps = &ax[..d];
    let ang: Vec<&str> = if d == 2 { vec![ax[2]] } else { ax.to_vec() };
    let mut v: Vec<String> = vec!["nu".into(), "rho".into()];
    let vec_of = |v: &mut Vec<String>, n: &str, which: &[&str]| {
        v.extend(which.iter().map(|a| format!("{n}_{a}")))
    };
    let ten = |v: &mut Vec<String>, n: &str, rows: &[&str]| {
        for a in rows {
            for b in comps {
                v.push(format!("{n}_{a}{b}"));
            }
        }
    };
    vec_of(&mut v, "flux", comps);
    vec_of(&mut v, "v", comps);
    vec_of(&mut v, "mom", comps);
    v.push("ekin".into());
    for n in ["sigdyn", "sigma", "fabric", "eps"] {
        ten(&mut v, n, comps);
    }
    vec_of(&mut v, "spin", &ang);
    vec_of(&mut v, "omega", &ang);
    ten(&mut v, "couple", &ang);
    ten(&mut v, "kappa", &ang);
    for n in ["gradv", "D", "W"] {
        ten(&mut v, n, comps);
    }
    vec_of(&mut v, "omega_c", &ang);
    vec_of(&mut v, "omega_star", &ang);
    for t in ["fabric", "sigma", "eps"] {
        for s in ["tr", "dev", "angle"] {
            v.push(format!("{t}_{s}"));
        }
    }
    for n in [
        "bulk_stiffness",
        "shear_stiffness",
        "torque_resistance",
        "contacts",
    ] {
        v.push(n.into());
    }
    v
}

#[test]
fn every_contract_column_is_written_with_its_sem() {
    let lat = hexagonal(6, 4, 1.0, 0.02, 1.0e3);
    let s2 = &lat.snap;
    let fcc3 = fcc(2, 1.0, 0.02, 1.0e3);
    let s3 = &fcc3.snap;
    let rings = || TestRings {
        center: [3.0, 1.5],
        r_min: 0.5,
        r_max: 1.5,
        n: 2,
    };
    let cyl = granavg::engine::Coordinates::Cylindrical { center: [3.0, 1.5] };
    let cases: Vec<(granavg::engine::FieldTable, [&str; 3], usize, &[&str])> = vec![
        (
            average(whole_box(s2), AverageConfig::new(Dimension::Two), &[s2]),
            ["x", "y", "z"],
            2,
            &["bin", "x_lo", "x_hi", "x", "y_lo", "y_hi", "y"],
        ),
        (
            average(whole_box(s3), AverageConfig::new(Dimension::Three), &[s3]),
            ["x", "y", "z"],
            3,
            &["bin", "z_lo", "z_hi", "z"],
        ),
        (
            average(Box::new(rings()), config(Dimension::Two, cyl), &[s2]),
            ["r", "phi", "z"],
            2,
            &["bin", "r_lo", "r_hi", "r"],
        ),
    ];
    for (t, ax, d, leading) in cases {
        let names = t.names();
        for l in leading {
            assert!(names.contains(l), "{l} missing from {names:?}");
        }
        let want = contract_columns(ax, d);
        for c in &want {
            assert!(names.contains(&c.as_str()), "{c} missing ({d}D, {ax:?})");
            let sem = format!("{c}_sem");
            assert!(names.contains(&sem.as_str()), "{sem} missing");
        }
        // Nothing beyond the contract's columns, their errors and the geometry.
        assert_eq!(names.len(), t.leading + 2 * want.len(), "{names:?}");
        // Units are given for every column.
        assert!(t.columns.iter().all(|c| !c.unit.is_empty()));
    }
}
