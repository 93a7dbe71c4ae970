//! The output files read back by independent readers (pandas, meshio, VTK's own Python
//! library, vtkio) and compared, number by number, with the table in memory and with cell
//! geometry worked out by hand. Python readers skip locally when missing and fail under
//! CI=true (`.ci/run` installs them).

use crate::engine_scenes::{config, hexagonal, Lattice};
use crate::support::{python, repo, run, tempdir};
use granavg::engine::{AverageConfig, Averager, Coordinates, FieldTable};
use granavg::model::{Dimension, Real, SimBox, Snapshot, Vector};
use granavg::output::csv_writer::write_csv;
use granavg::output::vtk_writer::write_vtk_with;
use granavg::volumes::GeometrySpec;
use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// pandas: every column of fields.csv, `col <name> <values...>` (repr round-trips).
const PY_PANDAS: &str = r#"
import sys, pandas as pd
d = pd.read_csv(sys.argv[1], float_precision="round_trip")
for c in d.columns:
    print("col", c, *[repr(float(x)) for x in d[c]])
"#;

/// meshio on a .vtu: cell blocks, every cell array, and every cell's points.
const PY_MESHIO: &str = r#"
import sys, meshio
m = meshio.read(sys.argv[1])
for b in m.cells:
    print("block", b.type, len(b.data))
for name, arrays in m.cell_data.items():
    vals = [float(x) for a in arrays for x in a.reshape(-1)]
    print("data", name, *[repr(x) for x in vals])
for b in m.cells:
    for cell in b.data:
        print("cell", *[repr(float(x)) for i in cell for x in m.points[i]])
"#;

/// VTK's own XML readers (what ParaView uses): edges of a .vtr, every cell array, and
/// each cell's bounds as VTK computes them.
const PY_VTK: &str = r#"
import sys
from vtkmodules.vtkIOXML import vtkXMLRectilinearGridReader, vtkXMLUnstructuredGridReader
from vtkmodules.util.numpy_support import vtk_to_numpy
path = sys.argv[1]
r = vtkXMLRectilinearGridReader() if path.endswith(".vtr") else vtkXMLUnstructuredGridReader()
r.SetFileName(path)
r.Update()
g = r.GetOutput()
if path.endswith(".vtr"):
    for a, arr in zip("xyz", [g.GetXCoordinates(), g.GetYCoordinates(), g.GetZCoordinates()]):
        print("edges", a, *[repr(float(x)) for x in vtk_to_numpy(arr)])
cd = g.GetCellData()
for i in range(cd.GetNumberOfArrays()):
    a = cd.GetArray(i)
    print("data", a.GetName(), *[repr(float(x)) for x in vtk_to_numpy(a).reshape(-1)])
for i in range(g.GetNumberOfCells()):
    print("bounds", *[repr(x) for x in g.GetCell(i).GetBounds()], g.GetCellType(i))
"#;

/// Runs a reader script on `path`; returns its lines split into words.
fn read_with(script: &str, path: &Path) -> Vec<Vec<String>> {
    let out = std::process::Command::new("python3")
        .args(["-c", script, path.to_str().unwrap()])
        .output()
        .expect("python3 runs");
    assert!(
        out.status.success(),
        "python reader failed on {}: {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.split_whitespace().map(String::from).collect())
        .collect()
}

/// `tag name v1 v2 ...` lines as name → values.
fn arrays(lines: &[Vec<String>], tag: &str) -> HashMap<String, Vec<Real>> {
    lines
        .iter()
        .filter(|l| l[0] == tag)
        .map(|l| {
            let v = l[2..].iter().map(|x| x.parse::<Real>().unwrap()).collect();
            (l[1].clone(), v)
        })
        .collect()
}

/// `tag v1 v2 ...` lines as rows of numbers.
fn rows(lines: &[Vec<String>], tag: &str) -> Vec<Vec<Real>> {
    lines
        .iter()
        .filter(|l| l[0] == tag)
        .map(|l| l[1..].iter().map(|x| x.parse::<Real>().unwrap()).collect())
        .collect()
}

/// Every column of `table` equals the array a reader returned under its name, bit for
/// bit, with NaN where the table has NaN (cells in row order).
#[track_caller]
fn same_columns(table: &FieldTable, got: &HashMap<String, Vec<Real>>, reader: &str) {
    assert_eq!(got.len(), table.columns.len(), "{reader}: number of arrays");
    let mut nans = 0;
    for (c, spec) in table.columns.iter().enumerate() {
        let v = got
            .get(&spec.name)
            .unwrap_or_else(|| panic!("{reader}: no array {}", spec.name));
        assert_eq!(v.len(), table.rows.len(), "{reader}: {}", spec.name);
        for (r, x) in v.iter().enumerate() {
            let want = table.rows[r][c];
            assert!(
                x.to_bits() == want.to_bits() || (x.is_nan() && want.is_nan()),
                "{reader}: {} row {r}: {x:e} vs {want:e}",
                spec.name
            );
            nans += want.is_nan() as usize;
        }
    }
    assert!(
        nans > 0,
        "the table has NaN cells, so their reading is checked"
    );
}

/// Averages one snapshot over real volumes built from `spec`; writes fields.csv and the
/// VTK file into a fresh folder. Returns the table, the folder and the VTK path.
fn write_all(
    name: &str,
    snap: &Snapshot,
    spec: GeometrySpec,
    cfg: AverageConfig,
) -> (FieldTable, PathBuf, PathBuf) {
    let volumes = spec.build(&snap.sim_box, snap.dimension).unwrap();
    let mut av = Averager::new(spec.build(&snap.sim_box, snap.dimension).unwrap(), cfg);
    assert!(av.add_snapshot(snap).unwrap());
    let table = av.finish();
    let dir = tempdir(name);
    write_csv(&table, &dir.join("fields.csv")).unwrap();
    let vtk = write_vtk_with(&table, Some(volumes.as_ref()), &dir).unwrap();
    (table, dir, vtk)
}

/// A hexagonal lattice with spins, so that every contact-free column is finite.
fn lattice() -> Lattice {
    let mut lat = hexagonal(12, 8, 1.0, 0.02, 1.0e3);
    let n = lat.snap.particles.len();
    lat.snap
        .particles
        .omega
        .start()
        .extend((0..n).map(|i| Vector::new(0.0, 0.0, 0.1 * i as Real)));
    lat.snap
        .particles
        .velocity
        .start()
        .extend((0..n).map(|i| Vector::new(1.0, -0.5 * i as Real, 0.0)));
    lat
}

#[test]
fn csv_is_read_by_pandas_exactly() {
    if !python(&["pandas"]) {
        return;
    }
    let lat = lattice();
    let (t, dir, _) = write_all(
        "output_readers_pandas",
        &lat.snap,
        GeometrySpec::cartesian(Some("4,2"), None).unwrap(),
        AverageConfig::new(Dimension::Two),
    );
    let got = arrays(&read_with(PY_PANDAS, &dir.join("fields.csv")), "col");
    same_columns(&t, &got, "pandas");
}

#[test]
fn rings_vtu_is_read_by_meshio_and_vtk_with_the_csv_numbers_and_ring_outlines() {
    if !python(&["meshio", "pandas", "vtkmodules"]) {
        return;
    }
    let lat = lattice();
    // In a closed box (in the periodic one the rings would hold the lattice's images) the
    // outer rings reach past the lattice's corners, so some are empty (NaN velocity).
    let mut closed = lat.snap.clone();
    closed.sim_box.boundary = [[granavg::model::Boundary::Fixed; 2]; 3];
    let s = &closed;
    let l = s.sim_box.lengths();
    let center = [0.5 * l.x, 0.5 * l.y];
    let (r_min, r_max, n) = (1.0, 1.5 * l.x, 9);
    let spec = GeometrySpec::Cylindrical {
        center,
        r_min,
        r_max,
        rings: n,
    };
    let (t, dir, vtk) = write_all(
        "output_readers_rings",
        s,
        spec,
        config(Dimension::Two, Coordinates::Cylindrical { center }),
    );
    assert_eq!(vtk.file_name().unwrap(), "fields.vtu");
    assert!(t.get(n - 1, "v_r").unwrap().is_nan(), "an empty outer ring");
    let lines = read_with(PY_MESHIO, &vtk);
    same_columns(&t, &arrays(&lines, "data"), "meshio");
    same_columns(
        &t,
        &arrays(&read_with(PY_PANDAS, &dir.join("fields.csv")), "col"),
        "pandas",
    );
    let blocks: Vec<&Vec<String>> = lines.iter().filter(|l| l[0] == "block").collect();
    let cells: usize = blocks.iter().map(|b| b[2].parse::<usize>().unwrap()).sum();
    assert_eq!(cells, n);
    assert!(
        blocks.iter().all(|b| b[1].starts_with("polygon")),
        "{blocks:?}"
    );
    // Each ring cell is outlined by circles of radius r_lo and r_hi about the centre,
    // with r_lo = r_min + i Δr by hand, in the plane z = 0.
    let dr = (r_max - r_min) / n as Real;
    for (i, pts) in rows(&lines, "cell").iter().enumerate() {
        let radii: Vec<Real> = pts
            .chunks(3)
            .map(|p| {
                assert_eq!(p[2], 0.0);
                (p[0] - center[0]).hypot(p[1] - center[1])
            })
            .collect();
        let lo = radii.iter().cloned().fold(Real::INFINITY, Real::min);
        let hi = radii.iter().cloned().fold(0.0, Real::max);
        let (want_lo, want_hi) = (r_min + i as Real * dr, r_min + (i + 1) as Real * dr);
        assert!(
            (lo - want_lo).abs() < 1e-12 * want_hi,
            "ring {i}: {lo} vs {want_lo}"
        );
        assert!(
            (hi - want_hi).abs() < 1e-12 * want_hi,
            "ring {i}: {hi} vs {want_hi}"
        );
        assert_eq!(t.get(i, "r_lo").unwrap(), r_min + i as Real * dr);
        // Every point is on one of the two circles.
        assert!(radii
            .iter()
            .all(|r| (r - lo).abs() < 1e-12 * hi || (r - hi).abs() < 1e-12 * hi));
    }
    // VTK itself reads the polygons (type 7) with the same arrays and extents.
    let vl = read_with(PY_VTK, &vtk);
    same_columns(&t, &arrays(&vl, "data"), "vtk");
    for (i, b) in rows(&vl, "bounds").iter().enumerate() {
        assert_eq!(b[6], 7.0, "VTK_POLYGON");
        let r_hi = t.get(i, "r_hi").unwrap();
        assert!((b[0] - (center[0] - r_hi)).abs() < 1e-12 * r_hi, "{b:?}");
        assert!((b[1] - (center[0] + r_hi)).abs() < 1e-12 * r_hi, "{b:?}");
    }
}

#[test]
fn vtr_is_read_by_vtk_with_the_csv_numbers_and_bin_bounds() {
    if !python(&["vtkmodules", "pandas"]) {
        return;
    }
    // 3D: an FCC-free scene is enough; spheres on a cubic grid in a periodic box
    // 0.8 × 0.6 × 0.5, binned 4 × 1 × 5 (y unbinned: its cells still span the box).
    let mut s = Snapshot {
        dimension: Dimension::Three,
        sim_box: SimBox::orthogonal(
            Vector::new(-0.4, 0.1, 0.0),
            Vector::new(0.4, 0.7, 0.5),
            [true; 3],
        ),
        ..Snapshot::default()
    };
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    for i in 0..8 {
        for k in 0..3 {
            s.particles.id.push(s.particles.id.len() as u64 + 1);
            let x = Vector::new(-0.35 + 0.1 * i as Real, 0.4, 0.05 + 0.1 * k as Real);
            s.particles.position.push(x);
            s.particles.radius.push(0.03);
            s.particles.mass.push(1.0);
            s.particles.velocity.push(Vector::new(0.0, x.x, 0.0));
        }
    }
    let (t, dir, vtk) = write_all(
        "output_readers_vtr",
        &s,
        GeometrySpec::cartesian(Some("4,1,5"), None).unwrap(),
        AverageConfig::new(Dimension::Three),
    );
    assert_eq!(vtk.file_name().unwrap(), "fields.vtr");
    // z layers 0.3..0.5 hold no particle centre; with slices the top layers are empty.
    assert!(t.get(4 * 4, "v_y").unwrap().is_nan());
    let lines = read_with(PY_VTK, &vtk);
    same_columns(&t, &arrays(&lines, "data"), "vtk");
    same_columns(
        &t,
        &arrays(&read_with(PY_PANDAS, &dir.join("fields.csv")), "col"),
        "pandas",
    );
    let e = arrays(&lines, "edges");
    let near = |a: &[Real], b: &[Real]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-15)
    };
    assert!(near(&e["x"], &[-0.4, -0.2, 0.0, 0.2, 0.4]), "{:?}", e["x"]);
    assert!(near(&e["y"], &[0.1, 0.7]), "{:?}", e["y"]);
    assert!(
        near(&e["z"], &[0.0, 0.1, 0.2, 0.3, 0.4, 0.5]),
        "{:?}",
        e["z"]
    );
    // Cell c of VTK (x fastest) is bin c of the table, whose bounds it has.
    for (c, b) in rows(&lines, "bounds").iter().enumerate() {
        assert_eq!(b[6], 11.0, "VTK_VOXEL");
        assert_eq!(
            [b[0], b[1]],
            [t.get(c, "x_lo").unwrap(), t.get(c, "x_hi").unwrap()]
        );
        assert_eq!(
            [b[4], b[5]],
            [t.get(c, "z_lo").unwrap(), t.get(c, "z_hi").unwrap()]
        );
        assert_eq!(t.get(c, "bin").unwrap(), c as Real);
    }
}

/// The LAMMPS triclinic fixture's box: bounds `0 0.01 0.0015 / 0 0.0087 0.001 /
/// 0 0.0075 0.0012` (bounding box and tilts xy, xz, yz). With positive tilts the box is
/// xlo = 0, xhi = 0.01 − (xy + xz) = 0.0075, yhi = 0.0087 − yz = 0.0075, zhi = 0.0075, so
/// its edges are a = (0.0075, 0, 0), b = (0.0015, 0.0075, 0), c = (0.001, 0.0012, 0.0075).
fn triclinic_corner(s: [Real; 3]) -> [Real; 3] {
    let (l, xy, xz, yz) = (0.0075, 0.0015, 0.001, 0.0012);
    [
        l * s[0] + xy * s[1] + xz * s[2],
        l * s[1] + yz * s[2],
        l * s[2],
    ]
}

#[test]
fn a_triclinic_grid_is_written_as_hexahedra_read_by_meshio_vtk_and_vtkio() {
    let d = repo().join("fixtures/lammps/triclinic");
    let out = tempdir("output_readers_triclinic");
    let o = run(&[
        "average",
        d.join("dump.particles").to_str().unwrap(),
        "--bins",
        "3,2,2",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("fields.json").exists());
    assert!(
        !out.join("fields.vtr").exists(),
        "no rectilinear grid holds sheared cells"
    );
    let vtu = out.join("fields.vtu");
    // vtkio: 12 hexahedra, 8 points each, at the corners worked out by hand.
    use vtkio::model::{CellType, DataSet, IOBuffer, Piece, VertexNumbers};
    let vtk = vtkio::Vtk::import(&vtu).unwrap();
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("not unstructured")
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    assert_eq!(p.cells.types, vec![CellType::Hexahedron; 12]);
    let IOBuffer::F64(points) = &p.points else {
        panic!("f64 points")
    };
    let VertexNumbers::XML { connectivity, .. } = &p.cells.cell_verts else {
        panic!("xml cells")
    };
    let order = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]];
    let want_cells: Vec<Vec<[Real; 3]>> = (0..12)
        .map(|v| {
            let (i, j, k) = (v % 3, (v / 3) % 2, v / 6);
            (0..8)
                .map(|c| {
                    let o = order[c % 4];
                    triclinic_corner([
                        (i + o[0]) as Real / 3.0,
                        (j + o[1]) as Real / 2.0,
                        (k + c / 4) as Real / 2.0,
                    ])
                })
                .collect()
        })
        .collect();
    for (v, want) in want_cells.iter().enumerate() {
        for (c, w) in want.iter().enumerate() {
            let q = connectivity[8 * v + c] as usize;
            for m in 0..3 {
                assert!(
                    (points[3 * q + m] - w[m]).abs() < 1e-17,
                    "cell {v} corner {c}: {:?} vs {w:?}",
                    &points[3 * q..3 * q + 3]
                );
            }
        }
    }
    let csv = std::fs::read_to_string(out.join("fields.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |row: usize, name: &str| -> Real {
        let c = header.iter().position(|h| *h == name).unwrap();
        csv.lines()
            .nth(row + 1)
            .unwrap()
            .split(',')
            .nth(c)
            .unwrap()
            .parse()
            .unwrap()
    };
    // The centre columns are the cells' centroids (mean of the 8 corners).
    for (v, want) in want_cells.iter().enumerate() {
        for (m, a) in ["x", "y", "z"].iter().enumerate() {
            let mean = want.iter().map(|w| w[m]).sum::<Real>() / 8.0;
            assert!((col(v, a) - mean).abs() < 1e-17, "cell {v} {a}");
        }
    }
    if !python(&["meshio", "vtkmodules", "pandas"]) {
        return;
    }
    let table = arrays(&read_with(PY_PANDAS, &out.join("fields.csv")), "col");
    let lines = read_with(PY_MESHIO, &vtu);
    assert_eq!(
        lines.iter().find(|l| l[0] == "block").unwrap()[1..],
        ["hexahedron".to_string(), "12".to_string()]
    );
    let data = arrays(&lines, "data");
    assert_eq!(data.len(), table.len());
    for (name, v) in &table {
        let got = &data[name];
        assert!(
            got.iter()
                .zip(v)
                .all(|(a, b)| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())),
            "{name}: {got:?} vs {v:?}"
        );
    }
    assert!(
        table["kappa_xx"].iter().all(|x| x.is_nan()),
        "no contacts: NaN"
    );
    // The cells tile the box: their volumes, |det| of the edges from corner 0, are
    // det H / 12 each.
    let cells = rows(&lines, "cell");
    assert_eq!(cells.len(), 12);
    for (v, pts) in cells.iter().enumerate() {
        let p = |c: usize| Vector::new(pts[3 * c], pts[3 * c + 1], pts[3 * c + 2]);
        let vol = (p(1) - p(0)).cross(&(p(3) - p(0))).dot(&(p(4) - p(0)));
        let want = 0.0075f64.powi(3) / 12.0;
        assert!(
            (vol - want).abs() < 1e-12 * want,
            "cell {v}: {vol:e} vs {want:e}"
        );
    }
    // VTK's own reader agrees and calls them hexahedra (type 12).
    let vl = read_with(PY_VTK, &vtu);
    assert!(rows(&vl, "bounds").iter().all(|b| b[6] == 12.0));
    assert_eq!(arrays(&vl, "data")["nu"], table["nu"]);
}

#[test]
fn a_2d_triclinic_grid_is_written_as_quads() {
    use vtkio::model::{CellType, DataSet, IOBuffer, Piece};
    // A 2D box 2 × 1 tilted by xy = 0.5, binned 2 × 2: cell (i, j) has corners
    // (i + 0.5 j', j')... with x = 1·(i + di) + 0.5·(j + dj)/2, y = (j + dj)/2.
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::new(2.0, 1.0, 1.0), [true; 3]),
        ..Snapshot::default()
    };
    s.sim_box.tilt = [0.5, 0.0, 0.0];
    s.particles.id.push(1);
    s.particles.position.push(Vector::new(0.6, 0.3, 0.0));
    s.particles.radius.start().push(0.05);
    s.particles.mass.start().push(1.0);
    let (t, _, vtk) = write_all(
        "output_readers_triclinic_2d",
        &s,
        GeometrySpec::cartesian(Some("2,2"), None).unwrap(),
        AverageConfig::new(Dimension::Two),
    );
    assert_eq!(vtk.file_name().unwrap(), "fields.vtu");
    let v = vtkio::Vtk::import(&vtk).unwrap();
    let DataSet::UnstructuredGrid { pieces, .. } = v.data else {
        panic!("not unstructured")
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    assert_eq!(p.cells.types, vec![CellType::Quad; 4]);
    let IOBuffer::F64(points) = &p.points else {
        panic!("f64 points")
    };
    let order = [(0, 0), (1, 0), (1, 1), (0, 1)];
    for c in 0..4 {
        let (i, j) = (c % 2, c / 2);
        for (q, (di, dj)) in order.iter().enumerate() {
            let sy = (j + dj) as Real / 2.0;
            let want = [(i + di) as Real + 0.5 * sy, sy, 0.0];
            assert_eq!(
                &points[12 * c + 3 * q..12 * c + 3 * q + 3],
                &want,
                "cell {c}"
            );
        }
    }
    // The particle (centre s = (0.05, 0.3) + ... ) sits in cell 0: ν there, 0 elsewhere.
    let nu0 = std::f64::consts::PI * 0.05 * 0.05 / 0.5;
    assert!((t.get(0, "nu").unwrap() - nu0).abs() < 1e-15);
    assert_eq!(t.get(3, "nu").unwrap(), 0.0);
}

#[test]
fn rings_of_3d_data_are_drawn_at_the_mid_height_of_their_shells() {
    use vtkio::model::{CellType, DataSet, IOBuffer, Piece};
    // A 3D box with z from 10 to 11: the shells span it, so their outlines lie at z = 10.5.
    let mut s = Snapshot {
        dimension: Dimension::Three,
        sim_box: SimBox::orthogonal(
            Vector::new(-1.0, -1.0, 10.0),
            Vector::new(1.0, 1.0, 11.0),
            [false; 3],
        ),
        ..Snapshot::default()
    };
    s.particles.id.push(1);
    s.particles.position.push(Vector::new(0.5, 0.0, 10.5));
    s.particles.radius.start().push(0.05);
    s.particles.mass.start().push(1.0);
    let center = [0.0, 0.0];
    let spec = GeometrySpec::Cylindrical {
        center,
        r_min: 0.2,
        r_max: 0.8,
        rings: 3,
    };
    let (t, _, vtk) = write_all(
        "output_readers_rings_3d",
        &s,
        spec,
        config(Dimension::Three, Coordinates::Cylindrical { center }),
    );
    let v = vtkio::Vtk::import(&vtk).unwrap();
    let DataSet::UnstructuredGrid { pieces, .. } = v.data else {
        panic!("not unstructured")
    };
    let Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    assert_eq!(p.cells.types, vec![CellType::Polygon; 3]);
    let IOBuffer::F64(points) = &p.points else {
        panic!("f64 points")
    };
    assert!(points.chunks(3).all(|q| q[2] == 10.5));
    // The sphere (centre r = 0.5, radius 0.05) lies in ring 1 (0.4 ≤ r < 0.6): ν there is
    // its volume over the shell's, π (0.6² − 0.4²) × 1.
    let want = 4.0 / 3.0 * PI * 0.05f64.powi(3) / (PI * (0.36 - 0.16));
    assert!((t.get(1, "nu").unwrap() - want).abs() < 1e-12 * want);
}
