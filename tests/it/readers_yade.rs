//! YADE's files (fixtures/yade/, made by fixtures/yade/make_packing.py with YADE 2023.02a)
//! read into the model and checked against YADE's own numbers in expected.json.

use granavg_model::{Contacts, Matrix, Snapshot, Vector};
use granavg_readers::vtk::{read_vtk, VtkData};
use granavg_readers::yade::{
    cell_from_vtk, interactions_from_exporter, interactions_from_recorder, read_text,
    spheres_from_vtk, ImageMatcher, YadeNames,
};
use std::path::{Path, PathBuf};

fn case(name: &str) -> PathBuf {
    crate::support::repo().join("fixtures/yade").join(name)
}

fn file_with(dir: &Path, prefix: &str) -> PathBuf {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with(prefix))
        .collect();
    v.sort();
    assert_eq!(v.len(), 1, "one file {prefix}* in {}", dir.display());
    v.pop().unwrap()
}

struct Expected {
    stress: Matrix,
    volume: f64,
    n_real: usize,
    n_spheres: usize,
    /// (id1, id2) → (force on id2, x2 − x1), full precision.
    contacts: Vec<(u64, u64, Vector, Vector)>,
}

fn expected(dir: &Path) -> Expected {
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    let s = &j["getStress"];
    let stress = Matrix::from_fn(|r, c| s[r][c].as_f64().unwrap());
    let vec3 = |v: &serde_json::Value| Vector::from_fn(|k, _| v[k].as_f64().unwrap());
    let contacts = j["contacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["id1"].as_u64().unwrap(),
                c["id2"].as_u64().unwrap(),
                vec3(&c["force_on_id2"]),
                vec3(&c["x2_minus_x1"]),
            )
        })
        .collect();
    Expected {
        stress,
        volume: j["cell_volume"].as_f64().unwrap(),
        n_real: j["n_real_interactions"].as_u64().unwrap() as usize,
        n_spheres: j["n_spheres"].as_u64().unwrap() as usize,
        contacts,
    }
}

/// Reads cell, spheres and interactions of one writer.
fn read_state(
    dir: &Path,
    cell: &str,
    spheres: &str,
    intrs: &str,
    recorder: bool,
) -> (Snapshot, Vec<String>) {
    let mut bytes = Vec::new();
    let mut data = VtkData::default();
    let names = YadeNames::default();
    let mut snap = Snapshot::default();
    let p = file_with(dir, cell);
    read_vtk(&p, &mut bytes, &mut data).unwrap();
    snap.sim_box = cell_from_vtk(&p, &data).unwrap();
    let p = file_with(dir, spheres);
    read_vtk(&p, &mut bytes, &mut data).unwrap();
    spheres_from_vtk(&p, &data, &names, &mut snap).unwrap();
    let p = file_with(dir, intrs);
    read_vtk(&p, &mut bytes, &mut data).unwrap();
    let mut warnings = Vec::new();
    let mut m = ImageMatcher::default();
    let mut contacts = Contacts::default();
    if recorder {
        interactions_from_recorder(
            &p,
            &data,
            &names,
            &snap,
            &mut m,
            &mut contacts,
            &mut warnings,
        )
        .unwrap();
    } else {
        interactions_from_exporter(
            &p,
            &data,
            &names,
            &snap,
            &mut m,
            &mut contacts,
            &mut warnings,
        )
        .unwrap();
    }
    snap.contacts = contacts;
    snap.has_contacts = true;
    (snap, warnings)
}

/// σ_ab = (1/V) Σ_c f1_a (x1 − x2)_b: the contract's −(1/V) Σ_p Σ_c f_a l_b summed over both
/// particles of each contact (l = x_c − x_p), which no longer needs the contact point.
fn virial(c: &Contacts, v: f64, force: impl Fn(usize) -> Vector) -> Matrix {
    let b = c.branch.get().unwrap();
    let mut s = Matrix::zeros();
    for (i, l) in b.iter().enumerate() {
        s += force(i) * l.transpose();
    }
    s / v
}

/// The largest error %g rounding (6 significant digits, relative error ≤ 5e-6 per written
/// number) can put into σ: each force component and each of the two positions and the cell
/// shift in each branch component.
fn rounding_bound(snap: &Snapshot, v: f64) -> Matrix {
    let c = &snap.contacts;
    let (b, p1, p2) = (
        c.branch.get().unwrap(),
        c.pos1.get().unwrap(),
        c.pos2.get().unwrap(),
    );
    let e = 5e-6;
    let mut s = Matrix::zeros();
    for i in 0..c.len() {
        let f = c.total_force(i).unwrap();
        let fa = f.abs();
        let shift = (b[i] - (p1[i] - p2[i])).abs();
        let dl = (p1[i].abs() + p2[i].abs() + shift) * e;
        // The normal and tangential parts are rounded separately.
        let df = (c.force_normal.get().unwrap()[i].abs()
            + c.force_tangential.get().unwrap()[i].abs())
            * e;
        s += df * b[i].abs().transpose() + fa * dl.transpose();
    }
    s / v
}

fn check_exporter_virial(name: &str) -> (Matrix, Matrix, Matrix) {
    let dir = case(name);
    let ex = expected(&dir);
    let (snap, warnings) = read_state(&dir, "exp-periCell", "exp-spheres", "exp-intrs", false);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(snap.particles.len(), ex.n_spheres);
    assert_eq!(
        snap.contacts.len(),
        ex.n_real,
        "one contact per real interaction"
    );
    let v = snap.sim_box.measure(granavg_model::Dimension::Three);
    // The cell file is written with %g: its volume agrees to 3 × 5e-6.
    assert!(
        (v - ex.volume).abs() <= 1.5e-5 * ex.volume,
        "{v} vs {}",
        ex.volume
    );
    let sigma = virial(&snap.contacts, ex.volume, |i| {
        snap.contacts.total_force(i).unwrap()
    });
    let bound = rounding_bound(&snap, ex.volume);
    for a in 0..3 {
        for b in 0..3 {
            let err = (sigma[(a, b)] + ex.stress[(a, b)]).abs();
            assert!(
                err <= bound[(a, b)],
                "{name}: sigma_{a}{b} = {} vs -getStress = {}, |diff| {err} > rounding bound {}",
                sigma[(a, b)],
                -ex.stress[(a, b)],
                bound[(a, b)]
            );
        }
    }
    // Contact by contact: ids, branch and force against YADE's full-precision numbers.
    let c = &snap.contacts;
    for i in 0..c.len() {
        let granavg_model::Partner::Particle(id2) = c.partner[i] else {
            panic!()
        };
        let (_, _, f2, d) = ex
            .contacts
            .iter()
            .find(|e| e.0 == c.id1[i] && e.1 == id2)
            .unwrap_or_else(|| panic!("contact {}-{id2} is one of YADE's", c.id1[i]));
        let l = c.branch.get().unwrap()[i];
        assert!(
            (l + d).norm() <= 1e-5 * snap.sim_box.lengths().norm(),
            "branch = x1 - x2"
        );
        assert!(
            (c.total_force(i).unwrap() + f2).norm() <= 1e-5 * f2.norm(),
            "force on id1 = -force on id2"
        );
    }
    (sigma, ex.stress, bound)
}

#[test]
fn vtkexporter_iso_whole_cell_virial_equals_minus_getstress() {
    check_exporter_virial("iso");
}

#[test]
fn vtkexporter_sheared_cell_pins_the_index_order_of_getstress() {
    let (sigma, stress, bound) = check_exporter_virial("sheared");
    // getStress is far from symmetric here (29.7 vs 18.9): comparing with the transpose
    // fails, so the first index of getStress is the force index.
    let err_t = (sigma[(0, 1)] + stress[(1, 0)]).abs();
    assert!(err_t > 100.0 * bound[(0, 1)], "{err_t}");
    assert!((stress[(0, 1)] - stress[(1, 0)]).abs() > 5.0);
}

#[test]
fn vtkrecorder_intrs_are_realigned_and_carry_the_normal_virial() {
    for name in ["iso", "sheared"] {
        let dir = case(name);
        let ex = expected(&dir);
        let (snap, warnings) = read_state(&dir, "rec-pericell", "rec-spheres", "rec-intrs", true);
        assert_eq!(snap.contacts.len(), ex.n_real, "{name}");
        assert!(
            warnings
                .iter()
                .any(|w| w.contains("absForceT") && w.contains("sign is lost")),
            "{warnings:?}"
        );
        assert!(snap.contacts.force_tangential.get().is_none());
        assert!(
            snap.contacts.total_force(0).is_none(),
            "total force absent, NaN downstream"
        );
        // Normal part of σ = −getStress from YADE's own per-contact numbers: (1/V) Σ (f2·n) n ⊗ (x2 − x1).
        let mut expect = Matrix::zeros();
        for (_, _, f2, d) in &ex.contacts {
            let n = d.normalize();
            expect += (f2.dot(&n) * n) * d.transpose();
        }
        expect /= ex.volume;
        let fnorm = snap.contacts.force_normal.get().unwrap();
        let sigma_n = virial(&snap.contacts, ex.volume, |i| fnorm[i]);
        // Points are Float32 (relative 6e-8); forceN is Float64: 1e-6 of the largest entry.
        let scale = expect.abs().max();
        for a in 0..3 {
            for b in 0..3 {
                assert!(
                    (sigma_n[(a, b)] - expect[(a, b)]).abs() <= 1e-6 * scale,
                    "{name}: normal sigma_{a}{b} {} vs {}",
                    sigma_n[(a, b)],
                    expect[(a, b)]
                );
            }
        }
    }
}

#[test]
fn vtkrecorder_binary_zlib_equals_ascii() {
    for name in ["iso", "sheared"] {
        let dir = case(name);
        let (a, _) = read_state(&dir, "rec-pericell", "rec-spheres", "rec-intrs", true);
        let (b, _) = read_state(&dir, "rec-pericell", "recbin-spheres", "recbin-intrs", true);
        assert_eq!(a.particles, b.particles, "{name}");
        assert_eq!(a.contacts, b.contacts, "{name}");
    }
}

#[test]
fn vtkrecorder_spheres_agree_with_vtkio() {
    let dir = case("iso");
    let p = file_with(&dir, "rec-spheres");
    let mut bytes = Vec::new();
    let mut data = VtkData::default();
    read_vtk(&p, &mut bytes, &mut data).unwrap();
    let vtk = vtkio::Vtk::import(&p).expect("vtkio reads the spheres file");
    let vtkio::model::DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!()
    };
    let vtkio::model::Piece::Inline(piece) = &pieces[0] else {
        panic!()
    };
    let pts: Vec<f64> = piece.points.clone().cast_into::<f64>().unwrap();
    assert_eq!(pts, data.points);
    let radii = piece
        .data
        .point
        .iter()
        .find_map(|a| match a {
            vtkio::model::Attribute::DataArray(d) if d.name == "radii" => {
                d.data.clone().cast_into::<f64>()
            }
            _ => None,
        })
        .unwrap();
    assert_eq!(radii, data.point_array("radii").unwrap().values);
}

#[test]
fn text_exports_match_the_vtk_spheres() {
    let dir = case("iso");
    let ex = expected(&dir);
    let (vtk, _) = read_state(&dir, "exp-periCell", "exp-spheres", "exp-intrs", false);
    for f in ["text-x_y_z_r.txt", "text-id_x_y_z_r_matId.txt"] {
        let p = dir.join(f);
        let mut s = Snapshot::default();
        read_text(&p, &std::fs::read_to_string(&p).unwrap(), &mut s).unwrap();
        assert_eq!(s.particles.len(), ex.n_spheres, "{f}");
        assert_eq!(s.particles.id, (0..ex.n_spheres as u64).collect::<Vec<_>>());
        assert_eq!(s.particles.radius.get(), vtk.particles.radius.get(), "{f}");
        // text writes state.pos unwrapped, VTKExporter wraps it: equal up to the cell.
        let l = vtk.sim_box.lengths();
        for (x, y) in s.particles.position.iter().zip(&vtk.particles.position) {
            let d = vtk.sim_box.minimum_image(&(x - y));
            assert!(d.norm() <= 1e-5 * l.norm(), "{f}: {x} vs {y}");
        }
        assert_eq!(s.particles.kind.is_present(), f.contains("matId"));
    }
}

// ---- bad input: one exact error line each ----

fn legacy_err(text: &str) -> String {
    let mut d = VtkData::default();
    granavg_readers::vtk::parse_legacy(Path::new("bad.vtk"), text, &mut d)
        .unwrap_err()
        .to_string()
}

const SPHERES: &str = "# vtk DataFile Version 3.0.\ncomment\nASCII\n\nDATASET POLYDATA\nPOINTS 2 double\n0 0 0\n1 0 0\n\nPOINT_DATA 2\nSCALARS radius double 1\nLOOKUP_TABLE default\n0.5\n0.5\n";

#[test]
fn legacy_vtk_bad_input_errors() {
    assert_eq!(
        legacy_err(&SPHERES.replace("1 0 0\n", "1 0\n")),
        "bad.vtk:10: POINTS: value 6 of 6 is 'POINT_DATA', expected a finite number"
    );
    assert_eq!(
        legacy_err(&SPHERES[..SPHERES.len() - 4]),
        "bad.vtk:13: radius (line 11): file ends after 1 of 2 values"
    );
    assert_eq!(
        legacy_err(&SPHERES.replace("\n0.5\n0.5", "\n0.5\nabc")),
        "bad.vtk:14: radius: value 2 of 2 is 'abc', expected a finite number"
    );
    assert_eq!(
        legacy_err(&SPHERES.replace("\n0.5\n0.5", "\n0.5\nnan")),
        "bad.vtk:14: radius: value 2 of 2 is 'nan', expected a finite number"
    );
    assert_eq!(
        legacy_err("hello\n"),
        "bad.vtk:1: expected '# vtk DataFile Version ...', found 'hello'"
    );
    assert_eq!(
        legacy_err(&SPHERES.replace("POINT_DATA 2", "POINT_DATA 3")),
        "bad.vtk:10: POINT_DATA 3 does not match the 2 points"
    );
    assert_eq!(
        legacy_err(&format!("{SPHERES}LINES 1 3\n2 0 7\n")),
        "bad.vtk:16: LINES cell 0 names point 7, but there are 2 points"
    );
}

/// Reads the legacy interactions `intrs` against the spheres of `SPHERES`.
fn exporter_rows(intrs: &str) -> (Result<usize, String>, Contacts, Vec<String>) {
    let mut d = VtkData::default();
    let mut s = Snapshot::default();
    granavg_readers::vtk::parse_legacy(Path::new("s.vtk"), SPHERES, &mut d).unwrap();
    spheres_from_vtk(Path::new("s.vtk"), &d, &YadeNames::default(), &mut s).unwrap();
    let mut di = VtkData::default();
    granavg_readers::vtk::parse_legacy(Path::new("i.vtk"), intrs, &mut di).unwrap();
    let mut c = Contacts::default();
    let mut w = Vec::new();
    let r = interactions_from_exporter(
        Path::new("i.vtk"),
        &di,
        &YadeNames::default(),
        &s,
        &mut ImageMatcher::default(),
        &mut c,
        &mut w,
    )
    .map_err(|e| e.to_string());
    (r, c, w)
}

const INTRS_HEAD: &str = "# vtk DataFile Version 3.0.\ncomment\nASCII\n\nDATASET POLYDATA\n";

#[test]
fn exporter_interaction_naming_no_sphere_is_an_error() {
    let intrs = format!("{INTRS_HEAD}POINTS 2 double\n0.3 0.1 0\n0.9 0.3 0\nLINES 1 3\n2 0 1\n");
    assert_eq!(
        exporter_rows(&intrs).0.unwrap_err(),
        "i.vtk:7: interaction 0: neither endpoint, (0.3, 0.1, 0) nor (0.9, 0.3, 0), is a sphere centre or a periodic image of one (expected the spheres file of the same state; the spheres have no periodic cell, so no image could be tried: an interaction across the cell needs the periCell file of the same state beside the spheres file)"
    );
}

/// A sphere–wall row, by hand: sphere id 0 (radius 0.5) at the origin on a floor below it,
/// the wall's own position (5, 5, −0.5) the other endpoint. The floor pushes the sphere up
/// by 2 N at the contact point (0, 0, −0.5), YADE's vectors being the force on body 2.
#[test]
fn exporter_sphere_wall_rows_are_wall_contacts_of_the_sphere() {
    let arrays = |f: &str| {
        format!("\nCELL_DATA 1\nVECTORS normalForce double\n{f}\nVECTORS shearForce double\n0 0 0\nVECTORS contactPoint double\n0 0 -0.5\n")
    };
    // The sphere is body 2 (as YADE's dispatcher orders wall and sphere) or body 1.
    for (points, force_on_body2) in [
        ("5 5 -0.5\n0 0 0\n", "0 0 2"),
        ("0 0 0\n5 5 -0.5\n", "0 0 -2"),
    ] {
        let intrs = format!(
            "{INTRS_HEAD}POINTS 2 double\n{points}LINES 1 3\n2 0 1\n{}",
            arrays(force_on_body2)
        );
        let (r, c, w) = exporter_rows(&intrs);
        assert_eq!(r, Ok(0), "{points}");
        assert!(w.is_empty(), "{w:?}");
        assert_eq!(c.id1, vec![0]);
        assert_eq!(c.partner, vec![granavg_model::Partner::Wall(0)]);
        assert_eq!(
            c.total_force(0),
            Some(Vector::new(0.0, 0.0, 2.0)),
            "{points}"
        );
        assert_eq!(
            c.contact_point.get().unwrap()[0],
            Vector::new(0.0, 0.0, -0.5)
        );
        // No penetrationDepth array: r − |cp − x|, 0 here (the sphere just touches the plane).
        assert_eq!(c.overlap.get().unwrap()[0], 0.0);
    }
    // Without the contact point the row cannot be placed: left out, with one warning.
    let intrs = format!(
        "{INTRS_HEAD}POINTS 4 double\n5 5 -0.5\n0 0 0\n5 5 -0.5\n1 0 0\nLINES 2 6\n2 0 1\n2 2 3\n\nCELL_DATA 2\nVECTORS normalForce double\n0 0 2\n0 0 2\n"
    );
    let (r, c, w) = exporter_rows(&intrs);
    assert_eq!(r, Ok(2));
    assert!(c.is_empty() && c.force_normal.get() == Some(&[][..]));
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with(
            "i.vtk: 2 of 2 interactions join a sphere to a body that is not in the spheres file"
        ),
        "{}",
        w[0]
    );
}

fn walls_case() -> (PathBuf, serde_json::Value) {
    let dir = case("walls");
    let j =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    (dir, j)
}

/// `granavg average --bins 1 --box <expected.json's box>` on the walls fixture with
/// interactions file `intrs`: the row of fields.csv by column name, and fields.json.
fn average_walls(intrs: &str) -> (crate::support::CsvRow, serde_json::Value) {
    let (dir, j) = walls_case();
    let b: Vec<String> = j["box"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.to_string())
        .collect();
    let out = crate::support::tempdir(&format!("yade-walls-{intrs}"));
    let (rows, json) = crate::support::average_fields(
        &[
            file_with(&dir, "exp-spheres").to_str().unwrap(),
            "--contacts",
            file_with(&dir, intrs).to_str().unwrap(),
            "--bins",
            "1",
            &format!("--box={}", b.join(",")),
        ],
        &out,
    );
    (rows.into_iter().next().unwrap(), json)
}

fn assert_sigma(row: &std::collections::HashMap<String, f64>, ex: &serde_json::Value, what: &str) {
    let m = Matrix::from_fn(|r, c| ex[r][c].as_f64().unwrap());
    let scale = m.abs().max();
    for (a, x) in ["x", "y", "z"].iter().enumerate() {
        for (b, y) in ["x", "y", "z"].iter().enumerate() {
            let s = row[&format!("sigma_{x}{y}")];
            // The files hold %g numbers: 6 digits of forces and contact points.
            assert!(
                (s - m[(a, b)]).abs() <= 1e-5 * scale,
                "{what}: sigma_{x}{y} = {s}, YADE's sum {}",
                m[(a, b)]
            );
        }
    }
}

/// VTKExporter's default `ids='all'` writes sphere–wall and sphere–facet interactions too.
/// With the contact point exported they are wall contacts: σ over a box holding every sphere
/// is YADE's own sum (make_walls.py, full precision) of f_sphere ⊗ (x_sphere − cp) over all
/// contacts, both sides of each sphere pair. (YADE's getStress() sums f2 ⊗ (x1 − x2) with the
/// bodies' own positions, walls included: that depends on where a wall was placed, so it is
/// no stress of the spheres; expected.json keeps both, equal, to show what getStress takes.)
#[test]
fn vtkexporter_walls_and_facets_are_wall_contacts_and_give_yades_sum() {
    let (_, j) = walls_case();
    assert_eq!(j["getStress_volume_1"], j["sum_f2_x1_minus_x2"]);
    let (row, json) = average_walls("exp-intrs");
    assert_sigma(&row, &j["sigma_box"], "with contact points");
    let n = &j["counts"];
    let (ss, sw) = (
        n["sphere-sphere"].as_u64().unwrap() as f64,
        (n["sphere-wall"].as_u64().unwrap() + n["sphere-facet"].as_u64().unwrap()) as f64,
    );
    assert!(sw > 0.0 && j["counts"]["sphere-facet"].as_u64().unwrap() > 0);
    assert_eq!(row["contacts"], 2.0 * ss + sw);
    let nu = j["sum_sphere_volume"].as_f64().unwrap() / j["box_volume"].as_f64().unwrap();
    assert!(
        (row["nu"] / nu - 1.0).abs() < 2e-5,
        "nu {} vs {nu}",
        row["nu"]
    );
    let warnings = json["warnings"].as_array().unwrap();
    assert!(
        !warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("left out")),
        "{warnings:?}"
    );
}

/// The same interactions exported without the contact point: the sphere–wall rows are left
/// out, fields.json says so once and how many, and σ is the sphere pairs' part alone.
#[test]
fn vtkexporter_walls_without_contact_point_are_left_out_with_one_warning() {
    let (_, j) = walls_case();
    let (row, json) = average_walls("nocp-intrs");
    assert_sigma(
        &row,
        &j["sigma_box_sphere_sphere_only"],
        "sphere pairs only",
    );
    let left =
        j["n_real_interactions"].as_u64().unwrap() - j["counts"]["sphere-sphere"].as_u64().unwrap();
    let said: Vec<&str> = json["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .filter(|w| w.contains("left out"))
        .collect();
    assert_eq!(said.len(), 1, "{said:?}");
    assert!(
        said[0].contains(&format!(
            "{left} of {} interactions",
            j["n_real_interactions"]
        )),
        "{}",
        said[0]
    );
}

/// `info` with the spheres file counts what `average` reads: sphere pairs, sphere–wall
/// contacts and the rows left out.
#[test]
fn info_splits_yade_interactions_into_pairs_and_walls() {
    let (dir, j) = walls_case();
    let n = &j["counts"];
    let ss = n["sphere-sphere"].as_u64().unwrap();
    let sw = n["sphere-wall"].as_u64().unwrap() + n["sphere-facet"].as_u64().unwrap();
    for (intrs, text, count, walls, left) in [
        (
            "exp-intrs",
            format!(
                "{} contacts ({ss} particle–particle, {sw} particle–wall)\n",
                ss + sw
            ),
            ss + sw,
            sw,
            0,
        ),
        (
            "nocp-intrs",
            format!(
                "{ss} contacts ({ss} particle–particle, 0 particle–wall; {sw} rows left out)\n"
            ),
            ss,
            0,
            sw,
        ),
    ] {
        let spheres = file_with(&dir, "exp-spheres");
        let intrs = file_with(&dir, intrs);
        let o = crate::support::run(&["info", spheres.to_str().unwrap(), intrs.to_str().unwrap()]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(out.contains(&text), "{out}");
        assert_eq!(
            String::from_utf8_lossy(&o.stderr)
                .matches("left out")
                .count(),
            (left > 0) as usize
        );
        let o = crate::support::run(&[
            "info",
            "--json",
            spheres.to_str().unwrap(),
            intrs.to_str().unwrap(),
        ]);
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let s = &v["files"][1]["snapshots"][0];
        assert_eq!(
            (
                s["count"].as_u64(),
                s["particle_particle"].as_u64(),
                s["particle_wall"].as_u64(),
                s["left_out"].as_u64()
            ),
            (Some(count), Some(ss), Some(walls), Some(left))
        );
    }
}

#[test]
fn spheres_without_radius_or_with_duplicate_ids_are_errors() {
    let mut d = VtkData::default();
    let mut s = Snapshot::default();
    let t = SPHERES.replace("SCALARS radius", "SCALARS size");
    granavg_readers::vtk::parse_legacy(Path::new("s.vtk"), &t, &mut d).unwrap();
    assert_eq!(
        spheres_from_vtk(Path::new("s.vtk"), &d, &YadeNames::default(), &mut s)
            .unwrap_err()
            .to_string(),
        "s.vtk: no sphere radius array (expected one of radius, radii)"
    );
    let t = format!("{SPHERES}SCALARS id double 1\nLOOKUP_TABLE default\n4\n4\n");
    granavg_readers::vtk::parse_legacy(Path::new("s.vtk"), &t, &mut d).unwrap();
    assert_eq!(
        spheres_from_vtk(Path::new("s.vtk"), &d, &YadeNames::default(), &mut s)
            .unwrap_err()
            .to_string(),
        "s.vtk: duplicate sphere id 4"
    );
}

#[test]
fn text_bad_input_errors() {
    let err = |t: &str| {
        let mut s = Snapshot::default();
        read_text(Path::new("t.txt"), t, &mut s)
            .unwrap_err()
            .to_string()
    };
    assert_eq!(
        err("#format x_y_z_r\n1\t2\t3\t0.5\n1\t2\t3\n"),
        "t.txt:3: row has 3 columns, x_y_z_r has 4"
    );
    assert_eq!(
        err("#format x_y_z_r\n1\t2\tx\t0.5\n"),
        "t.txt:2: column 3 is 'x', expected a finite number"
    );
    assert_eq!(
        err("#format x_y_z_r\n1\t2\t3\tinf\n"),
        "t.txt:2: column 4 is 'inf', expected a finite number"
    );
    assert_eq!(
        err("#format id_x_y_z_r_matId\n3\t0\t0\t0\t1\t0\n3\t1\t0\t0\t1\t0\n"),
        "t.txt: duplicate particle id 3"
    );
    assert_eq!(err("#format liggghts_in\n"), "t.txt:1: format 'liggghts_in' is not supported (expected x_y_z_r, x_y_z_r_matId, id_x_y_z_r_matId or x_y_z_r_attrs)");
    assert_eq!(
        err("0 0 0 1\n"),
        "t.txt:1: expected '#format <name>', found '0 0 0 1'"
    );
}

/// Also with the contract's own example of `--contact-columns` for VTK inputs, which names
/// the arrays (`fn=normalForce,ft=shearForce`, YADE's names, so the same numbers).
#[test]
fn granavg_average_on_yade_files_gives_minus_getstress() {
    let named = ["--contact-columns", "fn=normalForce,ft=shearForce"];
    for (name, extra) in [("iso", &[][..]), ("sheared", &[][..]), ("iso", &named[..])] {
        let dir = case(name);
        let ex = expected(&dir);
        let (snap, _) = read_state(&dir, "exp-periCell", "exp-spheres", "exp-intrs", false);
        let out = crate::support::tempdir(&format!("yade-average-{name}-{}", extra.len()));
        let mut args = vec![
            file_with(&dir, "exp-spheres").to_str().unwrap().to_string(),
            "--contacts".into(),
            file_with(&dir, "exp-intrs").to_str().unwrap().to_string(),
            "--bins".into(),
            "1".into(),
        ];
        args.extend(extra.iter().map(|s| s.to_string()));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (rows, _) = crate::support::average_fields(&args, &out);
        let col = |n: &str| rows[0][n];
        // The engine divides by the volume of the %g cell file (relative error ≤ 1.5e-5).
        let bound = rounding_bound(&snap, ex.volume);
        let scale = ex.stress.abs().max();
        for (a, x) in ["x", "y", "z"].iter().enumerate() {
            for (b, y) in ["x", "y", "z"].iter().enumerate() {
                let s = col(&format!("sigma_{x}{y}"));
                let err = (s + ex.stress[(a, b)]).abs();
                assert!(
                    err <= bound[(a, b)] + 1.5e-5 * scale,
                    "{name}: sigma_{x}{y} = {s}, -getStress = {}",
                    -ex.stress[(a, b)]
                );
            }
        }
        // Counted at both particles of every real interaction.
        assert_eq!(col("contacts"), 2.0 * ex.n_real as f64, "{name}");
    }
}

#[test]
fn info_counts_yade_interactions_before_matching() {
    for (name, n) in [("iso", 114), ("sheared", 43)] {
        let dir = case(name);
        for prefix in ["exp-intrs", "rec-intrs", "recbin-intrs"] {
            let o = crate::support::run(&["info", file_with(&dir, prefix).to_str().unwrap()]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let out = String::from_utf8_lossy(&o.stdout);
            assert!(out.contains("yade-vtk-intrs (contacts)"), "{out}");
            assert!(
                out.contains(&format!(" {n} contacts")),
                "{name} {prefix}: {out}"
            );
        }
    }
}

/// A text export of a periodic run holds YADE's unwrapped `state.pos` and no cell (the iso
/// fixture: y from −1.7 mm, in a cell from 0 to 7.94 mm). With `--periodic xyz --box <cell>`
/// the box is the cell and positions are wrapped into it: ν = Σ 4/3 π r³ / O.cell.volume,
/// by hand from the file's radii and YADE's cell volume, and as the VTK files (which carry
/// the cell) give it. Without `--box` that cannot be done: an error naming the file and what
/// to pass, not the spheres' bounding box taken as the period.
#[test]
fn periodic_text_export_is_wrapped_into_the_box_given_as_cell() {
    let dir = case("iso");
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    let h = |k: usize| j["hSize"][k][k].as_f64().unwrap();
    let text = dir.join("text-x_y_z_r.txt");
    let body = std::fs::read_to_string(&text).unwrap();
    let rows: Vec<Vec<f64>> = body
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(
        rows.iter().any(|r| r[1] < 0.0),
        "the fixture holds unwrapped positions"
    );
    let vs: f64 = rows
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r[3].powi(3))
        .sum();
    let nu = vs / j["cell_volume"].as_f64().unwrap();
    let cell = format!("--box=0,{},0,{},0,{}", h(0), h(1), h(2));
    let out = crate::support::tempdir("yade-text-periodic");
    let args = [
        text.to_str().unwrap(),
        "--bins",
        "1",
        "--periodic",
        "xyz",
        &cell,
    ];
    let got = crate::support::average_fields(&args, &out).0[0]["nu"];
    assert!((got / nu - 1.0).abs() < 1e-12, "nu {got} vs {nu}");
    let vtk_out = crate::support::tempdir("yade-text-periodic-vtk");
    let vtk = file_with(&dir, "exp-spheres");
    let got = crate::support::average_fields(&[vtk.to_str().unwrap(), "--bins", "1"], &vtk_out).0
        [0]["nu"];
    // The cell file holds %g numbers.
    assert!((got / nu - 1.0).abs() < 2e-5, "nu {got} vs {nu}");
    let e = crate::support::one_error_line(&[
        "average",
        text.to_str().unwrap(),
        "--bins",
        "1",
        "--periodic",
        "xyz",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        e.starts_with(&format!("{}: a YADE text export holds unwrapped positions and no periodic cell, so --periodic xyz needs the cell along xyz as --box", text.display())),
        "{e}"
    );
    // A --box of 4 numbers gives x and y only.
    let e = crate::support::one_error_line(&[
        "average",
        text.to_str().unwrap(),
        "--periodic",
        "xyz",
        "--box=0,1,0,1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(e.contains("needs the cell along z"), "{e}");
}

/// Text snapshots take their TIMESTEP from the last digits of the name, as YADE's VTK files
/// do, and are ordered by it; several without digits are an error naming the file.
#[test]
fn text_exports_take_the_timestep_from_the_name() {
    let src = case("iso").join("text-id_x_y_z_r_matId.txt");
    let dir = crate::support::tempdir("yade-text-timesteps");
    for n in ["text.1000.txt", "text.200.txt", "a.txt", "b.txt"] {
        std::fs::copy(&src, dir.join(n)).unwrap();
    }
    let (a, b) = (dir.join("text.1000.txt"), dir.join("text.200.txt"));
    let o = crate::support::run(&["info", "--json", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let steps: Vec<u64> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["snapshots"][0]["timestep"].as_u64().unwrap())
        .collect();
    assert_eq!(steps, [1000, 200]);
    let out = dir.join("out");
    let o = crate::support::run(&[
        "average",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--bins",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fields.json")).unwrap()).unwrap();
    assert_eq!(j["snapshots_used"], 2);
    let e = crate::support::one_error_line(&[
        "average",
        dir.join("a.txt").to_str().unwrap(),
        dir.join("b.txt").to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        e,
        format!("{}: no TIMESTEP in the file name, and 2 files were given: YADE's files carry none inside, granavg takes it from the last digits of the name (write them as e.g. 'text.%d.txt' % O.iter)", dir.join("a.txt").display())
    );
}

/// `info` describes every file it is given, of whatever format: the text export, the VTK
/// spheres and interactions of one YADE state, and a LAMMPS dump, in one call (it refused
/// files of a format other than the first's).
#[test]
fn info_describes_files_of_different_formats_in_one_call() {
    let dir = case("iso");
    let lammps = crate::support::repo().join("fixtures/lammps/periodic3d");
    let dump = std::fs::read_dir(&lammps)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("dump.particles")
        })
        .expect("a LAMMPS particle dump in fixtures/lammps/periodic3d");
    // The interactions pair with the VTK spheres (same TIMESTEP): the text export, at
    // TIMESTEP 0 and before them, must not be taken for the same series.
    let files = [
        file_with(&dir, "text-id_x_y_z_r_matId"),
        file_with(&dir, "exp-spheres"),
        file_with(&dir, "exp-intrs"),
        dump,
    ];
    let mut args = vec!["info".to_string(), "--json".to_string()];
    args.extend(files.iter().map(|p| p.to_string_lossy().into_owned()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = crate::support::run(&refs);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let formats: Vec<&str> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["format"].as_str().unwrap())
        .collect();
    assert_eq!(formats.len(), 4, "{formats:?}");
    assert_eq!(formats[0], "yade-text", "{formats:?}");
    assert!(formats[1].starts_with("yade-vtk"), "{formats:?}");
    assert!(formats[2].starts_with("yade-vtk"), "{formats:?}");
    assert_eq!(formats[3], "lammps-dump-custom", "{formats:?}");
}

/// A VTKRecorder cell (XML `.vtu`) that granavg's box cannot hold (lower triangular: a has a
/// y part) is one error line about the file; XML files have no line numbers here, and the
/// message said "line 0".
#[test]
fn an_xml_cell_error_names_no_line_zero() {
    let iso = case("iso");
    let d = crate::support::tempdir("yade-xml-cell");
    let spheres = d.join("rec-spheres.33076.vtu");
    std::fs::copy(file_with(&iso, "rec-spheres"), &spheres).unwrap();
    let cell = std::fs::read_to_string(file_with(&iso, "rec-pericell")).unwrap();
    // H·(0,0,1), H·(0,1,1), H·(1,1,1), H·(1,0,1), then the same at z = 0, with
    // a = (0.008, 0.001, 0), b = (0, 0.008, 0), c = (0, 0, 0.008).
    let corner =
        |i: f64, j: f64, k: f64| format!("{} {} {}", 0.008 * i, 0.001 * i + 0.008 * j, 0.008 * k);
    let points: Vec<String> = [
        (0., 0., 1.),
        (0., 1., 1.),
        (1., 1., 1.),
        (1., 0., 1.),
        (0., 0., 0.),
        (0., 1., 0.),
        (1., 1., 0.),
        (1., 0., 0.),
    ]
    .iter()
    .map(|&(i, j, k)| corner(i, j, k))
    .collect();
    let start = cell.find("RangeMax=\"").unwrap();
    let open = start + cell[start..].find('>').unwrap() + 1;
    let close = open + cell[open..].find("<InformationKey").unwrap();
    let lower = format!(
        "{}\n{}\n{}",
        &cell[..open],
        points.join(" "),
        &cell[close..]
    );
    std::fs::write(d.join("rec-pericell.33076.vtu"), lower).unwrap();
    let out = d.join("out");
    let err = crate::support::one_error_line(&[
        "average",
        spheres.to_str().unwrap(),
        "--bins",
        "1",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        err,
        format!(
            "{}: cell vectors a = (0.008, 0.001, 0), b = (0, 0.008, 0) are not upper triangular (a = (Lx, 0, 0), b = (xy, Ly, 0)), which granavg's box needs",
            d.join("rec-pericell.33076.vtu").display()
        )
    );
}

/// `--contact-columns` with array names: an array the file lacks is one error line naming
/// the file; a name given to a text `dump local` says that it takes column numbers; names
/// and numbers mixed are refused before any file is read.
#[test]
fn contact_columns_that_name_arrays_are_checked_where_they_apply() {
    let dir = case("iso");
    let spheres = file_with(&dir, "exp-spheres");
    let intrs = file_with(&dir, "exp-intrs");
    let out = crate::support::tempdir("yade-named-columns").join("o");
    // The one error line of `average particles --contacts contacts --contact-columns spec`,
    // which fails with status `code` (2 where the spec alone is wrong).
    let refused_with = |particles: &Path, contacts: &Path, spec: &str, code: i32| {
        crate::support::error_line(
            &[
                "average",
                particles.to_str().unwrap(),
                "--contacts",
                contacts.to_str().unwrap(),
                "--contact-columns",
                spec,
                "--out",
                out.to_str().unwrap(),
            ],
            code,
        )
    };
    let refused =
        |particles: &Path, contacts: &Path, spec: &str| refused_with(particles, contacts, spec, 1);
    let e = refused(&spheres, &intrs, "fn=noSuchArray,ft=shearForce");
    assert!(e.contains("exp-intrs-00033076.vtk"), "{e}");
    assert!(e.contains("noSuchArray"), "{e}");
    let lammps = crate::support::repo().join("fixtures/lammps/periodic3d");
    let e = refused(
        &lammps.join("dump.particles"),
        &lammps.join("dump.contacts"),
        "fn=normalForce,ft=shearForce",
    );
    assert!(
        e.contains("`fn=normalForce`: `normalForce` names a data array, which VTK contact files have; this file's columns are 1-based numbers"),
        "{e}"
    );
    let e = refused_with(&spheres, &intrs, "fn=normalForce,ft=7:9", 2);
    assert_eq!(e, "--contact-columns: `ft=7:9`: give either array names (VTK inputs: fn=normalForce) or column numbers (dump local: fn=19:21), not both (see granavg --help)");
}

/// A VTKExporter spheres file whose periCell file is not beside it: `--periodic` and `--box`
/// give the cell, as for a text export (an acceptance probe found them ignored: the box was
/// the spheres' bounding box, ν 12 % off, and the interactions across the cell matched no
/// sphere). Over the cell from `--box`, σ = −getStress() and ν = Σ V_p / V_cell.
#[test]
fn a_spheres_file_without_its_cell_takes_the_cell_from_periodic_and_box() {
    let dir = case("iso");
    let tmp = crate::support::tempdir("yade-no-cell");
    for prefix in ["exp-spheres", "exp-intrs"] {
        let f = file_with(&dir, prefix);
        std::fs::copy(&f, tmp.join(f.file_name().unwrap())).unwrap();
    }
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    let h: Vec<f64> = (0..3).map(|k| j["hSize"][k][k].as_f64().unwrap()).collect();
    let cell = format!("--box=0,{},0,{},0,{}", h[0], h[1], h[2]);
    let (s, c) = (file_with(&tmp, "exp-spheres"), file_with(&tmp, "exp-intrs"));
    let (s, c) = (s.to_str().unwrap(), c.to_str().unwrap());
    let out = tmp.join("out");
    let (rows, _) = crate::support::average_fields(
        &[
            s,
            "--contacts",
            c,
            "--periodic",
            "xyz",
            &cell,
            "--bins",
            "1",
        ],
        &out,
    );
    let row = &rows[0];
    let text = std::fs::read_to_string(dir.join("text-x_y_z_r.txt")).unwrap();
    let vs: f64 = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().nth(3).unwrap().parse::<f64>().unwrap())
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let nu = vs / j["cell_volume"].as_f64().unwrap();
    // The VTK spheres file holds the radii to 6 digits.
    assert!(
        (row["nu"] / nu - 1.0).abs() < 2e-5,
        "nu {} vs {nu}",
        row["nu"]
    );
    let g = &j["getStress"];
    let scale = (0..3)
        .map(|a| g[a][a].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    for (a, x) in ["x", "y", "z"].iter().enumerate() {
        for (b, y) in ["x", "y", "z"].iter().enumerate() {
            let (got, want) = (row[&format!("sigma_{x}{y}")], -g[a][b].as_f64().unwrap());
            assert!(
                (got - want).abs() <= 1e-5 * scale,
                "sigma_{x}{y} = {got}, -getStress {want}"
            );
        }
    }
    // Without the flags the interactions across the cell cannot be placed: one error line
    // that says the periCell file is missing.
    let err = crate::support::one_error_line(&[
        "average",
        s,
        "--contacts",
        c,
        "--bins",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(err.contains("needs the periCell file"), "{err}");
}
