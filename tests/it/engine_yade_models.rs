//! YADE 2023.02a scenes beyond frictional spheres (fixtures/yade/models/, made by
//! make_models.py): Hertz-Mindlin, cohesive contacts that carry moments and tension, and
//! clumps, against YADE's own numbers in each case's expected.json.

use crate::support::{average_fields, num, one_error_line, repo, tempdir, warnings, CsvRow};
use std::path::{Path, PathBuf};

fn case(name: &str) -> PathBuf {
    repo().join("fixtures/yade/models").join(name)
}

fn file_with(dir: &Path, prefix: &str) -> String {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with(prefix))
        .collect();
    assert_eq!(v.len(), 1, "one file {prefix}* in {}", dir.display());
    v.pop().unwrap().to_string_lossy().into_owned()
}

fn expected(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap()
}

fn vec3(v: &serde_json::Value) -> [f64; 3] {
    [num(&v[0]), num(&v[1]), num(&v[2])]
}

fn norm(v: [f64; 3]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// `granavg average --bins 1` over the whole cell of the VTKExporter files.
fn average_exported(dir: &Path, name: &str) -> (CsvRow, serde_json::Value) {
    let out = tempdir(name);
    let (rows, json) = average_fields(
        &[
            &file_with(dir, "exp-spheres"),
            "--contacts",
            &file_with(dir, "exp-intrs"),
            "--bins",
            "1",
        ],
        &out,
    );
    assert_eq!(rows.len(), 1);
    (rows.into_iter().next().unwrap(), json)
}

/// σ over the whole cell against −getStress(), each component within the rounding bound of
/// the `%g` files (6 significant digits, relative 5e-6 per number), written out from YADE's
/// full-precision contacts: a force is normalForce + shearForce, each rounded, so
/// |Δf_a| ≤ 5e-6 (|fn| + |ft|) ≤ 5e-6 √2 |f| (fn ⊥ ft); a branch component is the difference
/// of two wrapped positions inside the cell, |Δd_b| ≤ 2 · 5e-6 · (the cell's extent along b);
/// the cell file's volume adds 3 × 5e-6 of σ_ab.
fn check_sigma_is_minus_get_stress(name: &str) -> (CsvRow, serde_json::Value) {
    let dir = case(name);
    let e = expected(&dir);
    let (row, json) = average_exported(&dir, name);
    let v = num(&e["cell_volume"]);
    let h = &e["hSize"];
    let extent = [
        num(&h[0][0]) + num(&h[0][1]).abs() + num(&h[0][2]).abs(),
        num(&h[1][1]) + num(&h[1][2]).abs(),
        num(&h[2][2]),
    ];
    let eps = 5e-6;
    let g = &e["getStress"];
    for a in 0..3 {
        for b in 0..3 {
            let want = -num(&g[a][b]);
            let mut bound = 3.0 * eps * want.abs();
            for c in e["contacts"].as_array().unwrap() {
                let (f, d) = (vec3(&c["force_on_id2"]), vec3(&c["x2_minus_x1"]));
                bound +=
                    eps * (2f64.sqrt() * norm(f) * d[b].abs() + 2.0 * f[a].abs() * extent[b]) / v;
            }
            let col = format!("sigma_{}{}", AXES[a], AXES[b]);
            let s = row[&col];
            assert!(
                (s - want).abs() <= bound,
                "{name}: {col} = {s} vs -getStress = {want}: |diff| {} > rounding bound {bound}",
                (s - want).abs()
            );
        }
    }
    // Whole-cell sums of the spheres: Σ m (mass %g), ν = 1 − porosity() (radii %g, cubed),
    // Σ ½ m v² (mass and the three velocities %g); the cell file's volume is %g in its
    // three edges (3 × 5e-6).
    let vol = 3.0 * eps;
    let close = |got: f64, want: f64, rel: f64, what: &str| {
        assert!(
            (got - want).abs() <= rel * want.abs(),
            "{name}: {what} {got} vs YADE {want}: relative {} > {rel}",
            ((got - want) / want).abs()
        );
    };
    close(
        row["rho"] * v,
        num(&e["sum_sphere_mass"]),
        eps + vol,
        "rho V",
    );
    close(row["nu"], 1.0 - num(&e["porosity"]), 3.0 * eps + vol, "nu");
    close(
        row["ekin"] * v,
        num(&e["sum_sphere_half_m_v2"]),
        3.0 * eps + vol,
        "ekin V",
    );
    (row, json)
}

#[test]
fn hertz_mindlin_sigma_is_minus_get_stress_and_no_moment_warning() {
    let (_, json) = check_sigma_is_minus_get_stress("mindlin");
    // Plain Hertz-Mindlin applies no moments at the contacts and the file exports none.
    assert!(
        !warnings(&json)
            .iter()
            .any(|w| w.contains("contact moments")),
        "{:?}",
        warnings(&json)
    );
}

#[test]
fn cohesive_moment_law_sigma_in_tension_and_the_moments_are_warned_about() {
    let dir = case("cohesive");
    let e = expected(&dir);
    // The state the test is about: the stretched cell holds tensile (cohesive) contacts and
    // YADE's mean stress is tensile (getStress, tension positive, has a positive trace).
    assert!(e["n_tensile"].as_u64().unwrap() > 0);
    let g = &e["getStress"];
    assert!(num(&g[0][0]) + num(&g[1][1]) + num(&g[2][2]) > 0.0);
    assert!(num(&e["max_contact_moment"]) > 0.0);
    let (row, json) = check_sigma_is_minus_get_stress("cohesive");
    assert!(row["sigma_xx"] + row["sigma_yy"] + row["sigma_zz"] < 0.0);
    // Law2_ScGeom6D_CohFrictPhys_CohesionMoment transmits bending and twisting moments,
    // exported as moment_twist and moment_bending: the couple stress leaves them out, and
    // says so, as it does for LAMMPS' rolling/twisting torques.
    let w = warnings(&json);
    let hit: Vec<&String> = w.iter().filter(|w| w.contains("contact moments")).collect();
    assert_eq!(hit.len(), 1, "{w:?}");
    assert!(
        hit[0].contains("exp-intrs-")
            && hit[0].contains("moment_twist, moment_bending")
            && hit[0].contains("couple stress"),
        "{}",
        hit[0]
    );
}

#[test]
fn clumps_are_refused_because_yade_takes_branches_to_the_clump_centres() {
    let dir = case("clumps");
    let e = expected(&dir);
    let v = num(&e["cell_volume"]);
    // What YADE does with clumps (the reason for the refusal), from its full-precision numbers:
    // getStress() is −(1/V) Σ f2 ⊗ (X2 − X1) with X the CLUMPS' centres (to 1e-12 of its
    // size), not the members' (x2 − x1, the sum a reader of the members' spheres gets),
    // which is off by more than 5 % of the mean stress.
    let g = &e["getStress"];
    let c = &e["stress_from_clump_centres"];
    let scale = (num(&g[0][0]) + num(&g[1][1]) + num(&g[2][2])).abs() / 3.0;
    let mut members = [[0.0; 3]; 3];
    for k in e["contacts"].as_array().unwrap() {
        let (f, d) = (vec3(&k["force_on_id2"]), vec3(&k["x2_minus_x1"]));
        for a in 0..3 {
            for b in 0..3 {
                members[a][b] -= f[a] * d[b] / v;
            }
        }
    }
    let mut worst = 0.0f64;
    for a in 0..3 {
        for b in 0..3 {
            assert!((num(&g[a][b]) - num(&c[a][b])).abs() <= 1e-12 * scale);
            worst = worst.max((num(&g[a][b]) - members[a][b]).abs());
        }
    }
    assert!(worst > 0.05 * scale, "{worst} vs {scale}");
    // The members' masses and volumes add up to more than the clumps' (the overlap of the two
    // members of each clump, counted twice; YADE's porosity() counts it twice too).
    assert!(num(&e["sum_sphere_mass"]) > 1.1 * num(&e["sum_clump_mass"]));
    assert!(num(&e["sum_sphere_volume"]) > 1.1 * num(&e["sum_clump_volume"]));
    assert_eq!(e["intra_clump_interactions"].as_u64(), Some(0));
    // A spheres file that carries the clump ids (VTKExporter what=dict(clumpId="b.clumpId"),
    // VTKRecorder's "clumpId" recorder) is refused with one line that names the file and says why.
    let out = tempdir("yade-clumps");
    let out = out.to_string_lossy();
    for spheres in [
        file_with(&dir, "exp-spheres"),
        file_with(&dir, "rec-spheres"),
    ] {
        let contacts = file_with(
            &dir,
            if spheres.ends_with(".vtk") {
                "exp-intrs"
            } else {
                "rec-intrs"
            },
        );
        let err = one_error_line(&[
            "average",
            &spheres,
            "--contacts",
            &contacts,
            "--quiet",
            "--out",
            &out,
        ]);
        assert!(err.starts_with(&spheres), "{err}");
        assert!(
            err.contains("clumpId") && err.contains("clump") && err.contains("not supported"),
            "{err}"
        );
        assert!(!Path::new(&*out).join("fields.csv").exists());
    }
}

#[test]
fn a_recorder_without_pericell_is_told_to_record_it() {
    // VTKRecorder(recorders=["spheres", ...]) without "pericell" in a periodic run: the `intr`
    // file's extra points of the interactions that cross the cell cannot be matched without
    // the cell, and the error says what to record.
    let dir = case("mindlin");
    let tmp = tempdir("yade-no-pericell");
    let mut copies = Vec::new();
    for prefix in ["rec-spheres", "rec-intrs"] {
        let from = PathBuf::from(file_with(&dir, prefix));
        let to = tmp.join(from.file_name().unwrap());
        std::fs::copy(&from, &to).unwrap();
        copies.push(to.to_string_lossy().into_owned());
    }
    let out = tmp.join("out").to_string_lossy().into_owned();
    let err = one_error_line(&[
        "average",
        &copies[0],
        "--contacts",
        &copies[1],
        "--quiet",
        "--out",
        &out,
    ]);
    assert!(err.starts_with(&copies[1]), "{err}");
    assert!(
        err.contains("no periodic cell") && err.contains("pericell"),
        "{err}"
    );
}
