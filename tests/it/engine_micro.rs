//! granavg's micro-structural fields (fabric, contacts, ν, per-particle stress, stiffness,
//! spin) against YADE's own functions: fixtures/yade/micro/ (make_micro.py, YADE 2023.02a),
//! where expected.json holds `utils.fabricTensor()`, `avgNumInteractions()`, `porosity()`,
//! `bodyStressTensors()`, `getStress()`, `getStressAndTangent()` and the body states, all
//! with repr() (17 digits). Each state is also written by make_micro.py as LAMMPS-style text
//! with repr() (`lmp-particles.N`, `lmp-contacts.N`: YADE's positions, forces, contact points
//! and overlaps), so the relations are checked to the rounding of doubles, and by
//! VTKExporter (`exp-*.vtk`, %g: 6 digits), checked to the bound that rounding allows.

// Index loops over tensor components a, b read like the formulas they check.
#![allow(clippy::needless_range_loop)]

use crate::support::{average_fields, repo, tempdir, CsvRow};
use serde_json::Value;
use std::f64::consts::PI;
use std::path::PathBuf;

type M3 = [[f64; 3]; 3];
type V3 = [f64; 3];

/// `lmp-contacts` columns: force on id1 (= −YADE's force on body 2), YADE's
/// `geom.contactPoint`, the branch x1 − x2 with the cell shift, `penetrationDepth`.
const COLS: &str = "id1=1,id2=2,force=3:5,cp=6:8,branch=9:11,delta=12";
/// The same without the contact point: granavg then splits the overlap in proportion to the
/// radii (docs/formulas.md, "Branch vector").
const COLS_NO_CP: &str = "id1=1,id2=2,force=3:5,branch=9:11,delta=12";

fn dir(case: &str) -> PathBuf {
    repo().join("fixtures/yade/micro").join(case)
}

/// expected.json: one entry per dumped state (only the first carries the body table).
fn states(case: &str) -> Vec<Value> {
    let p = dir(case).join("expected.json");
    let j: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    j.as_array().unwrap().clone()
}

fn m3(v: &Value) -> M3 {
    std::array::from_fn(|r| std::array::from_fn(|c| v[r][c].as_f64().unwrap()))
}

fn v3(v: &Value) -> V3 {
    std::array::from_fn(|k| v[k].as_f64().unwrap())
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

fn iter(state: &Value) -> u64 {
    state["iter"].as_u64().unwrap()
}

fn max_abs(m: &M3) -> f64 {
    m.iter().flatten().fold(0.0, |a, x| a.max(x.abs()))
}

const AX: [&str; 3] = ["x", "y", "z"];

/// A body of the first state: radius, wrapped position, velocity, spin, mass, number of real
/// interactions and `bodyStressTensors()` entry, as YADE gave them.
struct Body {
    radius: f64,
    pos: V3,
    vel: V3,
    ang_vel: V3,
    mass: f64,
    n_intrs: f64,
    stress: M3,
}

fn bodies(state: &Value) -> Vec<(u64, Body)> {
    state["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            (
                b["id"].as_u64().unwrap(),
                Body {
                    radius: f(&b["radius"]),
                    pos: v3(&b["pos_wrapped"]),
                    vel: v3(&b["vel"]),
                    ang_vel: v3(&b["angVel"]),
                    mass: f(&b["mass"]),
                    n_intrs: b["n_interactions"].as_u64().unwrap() as f64,
                    stress: m3(&b["bodyStressTensor"]),
                },
            )
        })
        .collect()
}

fn sphere_volume(a: f64) -> f64 {
    4.0 / 3.0 * PI * a.powi(3)
}

/// One row of `lmp-contacts`: ids, force on id1, contact point, x1 − x2, overlap.
struct Row {
    id1: u64,
    id2: u64,
    f1: V3,
    cp: V3,
    b: V3,
    delta: f64,
}

fn contact_rows(case: &str, it: u64) -> Vec<Row> {
    let text = std::fs::read_to_string(dir(case).join(format!("lmp-contacts.{it}"))).unwrap();
    text.lines()
        .skip(9)
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            let t = |k: usize| [v[k], v[k + 1], v[k + 2]];
            Row {
                id1: v[0] as u64,
                id2: v[1] as u64,
                f1: t(2),
                cp: t(5),
                b: t(8),
                delta: v[11],
            }
        })
        .collect()
}

fn norm(v: &V3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// `granavg average` on the 17-digit files of state `it`, with `cols` and `extra` flags.
fn average_lmp(case: &str, it: u64, cols: &str, extra: &[&str], tag: &str) -> Vec<CsvRow> {
    let d = dir(case);
    let p = d.join(format!("lmp-particles.{it}"));
    let c = d.join(format!("lmp-contacts.{it}"));
    let mut args = vec![
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--contact-columns",
        cols,
    ];
    args.extend_from_slice(extra);
    let out = tempdir(&format!("micro-{case}-{it}-{tag}"));
    average_fields(&args, &out).0
}

/// `granavg average` on VTKExporter's files of state `it`.
fn average_vtk(case: &str, it: u64, extra: &[&str], tag: &str) -> Vec<CsvRow> {
    let d = dir(case);
    let s = d.join(format!("exp-spheres-{it:08}.vtk"));
    let c = d.join(format!("exp-intrs-{it:08}.vtk"));
    let mut args = vec![s.to_str().unwrap(), "--contacts", c.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = tempdir(&format!("micro-vtk-{case}-{it}-{tag}"));
    average_fields(&args, &out).0
}

fn tensor(row: &CsvRow, name: &str) -> M3 {
    std::array::from_fn(|a| std::array::from_fn(|b| row[&format!("{name}_{}{}", AX[a], AX[b])]))
}

/// The cell of a 2×2×2 grid over the orthogonal periodic box `h` that holds centre `x`, in
/// granavg's index order i + 2(j + 2k) (docs/formulas.md, "Volumes"; cells half-open).
fn cell_of(x: &V3, h: &M3) -> usize {
    let k: Vec<usize> = (0..3)
        .map(|a| {
            let s = x[a] / h[a][a];
            assert!((0.0..1.0).contains(&s), "a wrapped position");
            // A centre this close to a cell face could fall either way under the files' rounding.
            assert!((s - 0.5).abs() > 1e-4 && s > 1e-4 && s < 1.0 - 1e-4, "{s}");
            (2.0 * s) as usize
        })
        .collect();
    k[0] + 2 * (k[1] + 2 * k[2])
}

// ---- fabric ----

/// YADE's `fabricTensor()` is F^Y = (1/N_c) Σ_c n n over the real interactions (each once);
/// granavg's is F = (1/V) Σ_p V_p Σ_{c of p} n n, every contact at both its particles, so
/// over one volume holding the periodic box
///
///   F = (1/V) Σ_c (V_1 + V_2) n n,   tr F = (1/V) Σ_p V_p Z_p,
///
/// and for equal radii F = (V_p/V) 2 N_c F^Y = ν Z F^Y with Z = 2 N_c/N =
/// `avgNumInteractions()` and ν = 1 − `porosity()`. The first form is checked on every
/// state (after the contact rows are shown to be the ones `fabricTensor()` summed: their
/// (1/N_c) Σ n n is F^Y), the trace with YADE's own per-body counts, the last on the lattice.
#[test]
fn whole_box_fabric_is_yades_fabric_tensor_weighted_by_particle_volumes() {
    for case in ["fcc", "poly", "sheared"] {
        let all = states(case);
        let radius: std::collections::HashMap<u64, f64> = bodies(&all[0])
            .into_iter()
            .map(|(id, b)| (id, b.radius))
            .collect();
        for (k, st) in all.iter().enumerate() {
            let it = iter(st);
            let v = f(&st["cell_volume"]);
            let rows = contact_rows(case, it);
            assert_eq!(
                rows.len() as u64,
                st["n_real_interactions"].as_u64().unwrap()
            );
            let (mut fy, mut fw) = ([[0.0; 3]; 3], [[0.0; 3]; 3]);
            for r in &rows {
                let n = r.b.map(|x| x / norm(&r.b));
                let w = sphere_volume(radius[&r.id1]) + sphere_volume(radius[&r.id2]);
                for a in 0..3 {
                    for b in 0..3 {
                        fy[a][b] += n[a] * n[b] / rows.len() as f64;
                        fw[a][b] += w * n[a] * n[b] / v;
                    }
                }
            }
            let yade = m3(&st["fabricTensor"]);
            for a in 0..3 {
                for b in 0..3 {
                    // Sums of ≤ 650 products of unit vectors: rounding ~1e-16 each.
                    assert!(
                        (fy[a][b] - yade[a][b]).abs() <= 1e-14,
                        "{case} {it}: (1/Nc) sum n n = {} vs fabricTensor {}",
                        fy[a][b],
                        yade[a][b]
                    );
                }
            }
            let row = &average_lmp(case, it, COLS, &["--bins", "1"], "box")[0];
            let got = tensor(row, "fabric");
            let scale = max_abs(&fw);
            for a in 0..3 {
                for b in 0..3 {
                    // The same sum in another order, n from the same 17-digit branch.
                    assert!(
                        (got[a][b] - fw[a][b]).abs() <= 1e-12 * scale,
                        "{case} {it}: fabric_{}{} = {} vs (1/V) sum (V1+V2) n n = {}",
                        AX[a],
                        AX[b],
                        got[a][b],
                        fw[a][b]
                    );
                }
            }
            if k == 0 {
                let tr: f64 = bodies(st)
                    .iter()
                    .map(|(_, b)| sphere_volume(b.radius) * b.n_intrs)
                    .sum::<f64>()
                    / v;
                assert!(
                    (row["fabric_tr"] - tr).abs() <= 1e-12 * tr,
                    "{case}: fabric_tr {} vs sum V_p Z_p / V {tr}",
                    row["fabric_tr"]
                );
            }
            if case == "fcc" {
                let nu = 1.0 - f(&st["porosity"]);
                let z = f(&st["avgNumInteractions"]);
                assert_eq!(z, 12.0, "every lattice sphere has its 12 neighbours");
                for a in 0..3 {
                    for b in 0..3 {
                        assert!(
                            (got[a][b] - nu * z * yade[a][b]).abs() <= 1e-12,
                            "fcc: fabric = nu Z F_yade"
                        );
                    }
                }
            }
        }
    }
}

// ---- contacts, coordination, nu ----

/// `contacts` is Σ_p w_p C_p (Table 2): over the whole box 2 N_c = Z N with Z =
/// `avgNumInteractions()`; with `--weight center` in 2×2×2 cells, the sum of YADE's own
/// per-body interaction counts over the bodies whose centre is in the cell. Integers: exact.
/// ν = Σ V_p / V = 1 − `porosity()`.
#[test]
fn contacts_count_and_nu_are_yades_coordination_and_porosity() {
    for case in ["fcc", "poly", "sheared"] {
        let all = states(case);
        for st in &all {
            let it = iter(st);
            let n = st["n_spheres"].as_u64().unwrap() as f64;
            let row = &average_lmp(case, it, COLS, &["--bins", "1"], "box")[0];
            let z = f(&st["avgNumInteractions"]);
            assert_eq!(row["contacts"], 2.0 * f(&st["n_real_interactions"]));
            // Z = 2C/N is a quotient YADE rounds once.
            assert!(
                (row["contacts"] / n - z).abs() <= 4.0 * f64::EPSILON * z,
                "{case} {it}: contacts/N = {} vs avgNumInteractions {z}",
                row["contacts"] / n
            );
            let nu = 1.0 - f(&st["porosity"]);
            // porosity() = (V − ΣV_s)/V: 1 − it loses the digits of the porosity's rounding.
            assert!(
                (row["nu"] - nu).abs() <= 1e-14,
                "{case} {it}: nu {} vs 1 - porosity {nu}",
                row["nu"]
            );
        }
    }
    for case in ["fcc", "poly"] {
        let st = &states(case)[0];
        let h = m3(&st["hSize"]);
        let mut per_cell = [0.0; 8];
        for (_, b) in bodies(st) {
            per_cell[cell_of(&b.pos, &h)] += b.n_intrs;
        }
        let rows = average_lmp(
            case,
            iter(st),
            COLS,
            &["--bins", "2,2,2", "--weight", "center"],
            "cells",
        );
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r["contacts"], per_cell[i], "{case}: cell {i}");
        }
    }
}

// ---- per-particle stress ----

/// granavg's cell stress with `--weight center`, V_c σ_c = −Σ_{p in c} Σ_{c of p} f ⊗ l with
/// l = x_c − x_p, against YADE's `bodyStressTensors()`, σ^Y_p = (1/V_p) Σ f ⊗ (x_c − x_p),
/// f the force on p and x_c `geom.contactPoint` (make_micro.py checks this reading against
/// its own sum: equal to 1e-15 relative), tension positive, force index first:
///
///   σ_c = −(1/V_c) Σ_{p in c} V_p σ^Y_p,   V_c = V/8.
///
/// With the contact point in the file (YADE's, mid-overlap: x_c = x1 + (a1 − δ/2) n) that
/// holds; without it granavg puts x_c at x1 + a1/(a1 + a2) (x2 − x1), shifted along n by
/// s = δ (a2 − a1)/(2(a1 + a2)) n, which moves −f1 ⊗ s into the cell of particle 1 and
/// +f1 ⊗ s into that of particle 2: the cells differ by exactly that, the whole box not.
#[test]
fn center_weight_cell_stress_is_the_sum_of_yades_body_stress_tensors() {
    let case = "poly";
    let st = &states(case)[0];
    let it = iter(st);
    let h = m3(&st["hSize"]);
    let vc = f(&st["cell_volume"]) / 8.0;
    let body: std::collections::HashMap<u64, Body> = bodies(st).into_iter().collect();
    let mut expect = [[[0.0; 3]; 3]; 8];
    let mut scale = [0.0f64; 8];
    for b in body.values() {
        let c = cell_of(&b.pos, &h);
        let vp = sphere_volume(b.radius);
        for a in 0..3 {
            for k in 0..3 {
                expect[c][a][k] -= vp * b.stress[a][k] / vc;
                scale[c] = scale[c].max((vp * b.stress[a][k] / vc).abs());
            }
        }
    }
    let args = ["--bins", "2,2,2", "--weight", "center"];
    let got = average_lmp(case, it, COLS, &args, "cells-cp");
    for (c, r) in got.iter().enumerate() {
        let s = tensor(r, "sigma");
        for a in 0..3 {
            for k in 0..3 {
                // Branches x_c − x_p are differences of coordinates ~10 times larger than
                // themselves, formed by YADE and granavg in different orders: 1e-12.
                assert!(
                    (s[a][k] - expect[c][a][k]).abs() <= 1e-12 * scale[c],
                    "cell {c}: sigma_{}{} = {} vs -(1/Vc) sum V_p bodyStress = {}",
                    AX[a],
                    AX[k],
                    s[a][k],
                    expect[c][a][k]
                );
            }
        }
    }
    // Without the contact point: the hand-calculated shift of each contact point.
    let mut shifted = expect;
    let mut moved = 0.0f64;
    for r in contact_rows(case, it) {
        let (b1, b2) = (&body[&r.id1], &body[&r.id2]);
        let d = norm(&r.b);
        // n from 1 to 2; b = x1 − x2.
        let s = (r.delta * (b2.radius - b1.radius) / (2.0 * (b1.radius + b2.radius))) / d;
        let sv = r.b.map(|x| -x * s);
        let (c1, c2) = (cell_of(&b1.pos, &h), cell_of(&b2.pos, &h));
        for a in 0..3 {
            for k in 0..3 {
                let t = r.f1[a] * sv[k] / vc;
                shifted[c1][a][k] -= t;
                shifted[c2][a][k] += t;
                if c1 != c2 {
                    moved = moved.max(t.abs());
                }
            }
        }
    }
    let got = average_lmp(case, it, COLS_NO_CP, &args, "cells-nocp");
    let mut worst_diff = 0.0f64;
    for (c, r) in got.iter().enumerate() {
        let s = tensor(r, "sigma");
        for a in 0..3 {
            for k in 0..3 {
                assert!(
                    (s[a][k] - shifted[c][a][k]).abs() <= 1e-12 * scale[c],
                    "no cp, cell {c}: sigma_{}{} = {} vs shifted sum {}",
                    AX[a],
                    AX[k],
                    s[a][k],
                    shifted[c][a][k]
                );
                worst_diff = worst_diff.max((s[a][k] - expect[c][a][k]).abs() / scale[c]);
            }
        }
    }
    // The convention matters here (radii 0.6–1.4 mm): far beyond the tolerance above.
    assert!(worst_diff > 1e-6 && moved > 0.0, "{worst_diff}");
}

/// The same from VTKExporter's files (`contactPoint` exported), to what 6 digits allow: each
/// force component is rounded in its normal and shear parts (relative 5e-6 each), and each
/// branch x_c − x_p is the difference of two rounded coordinates (5e-6 of each), plus the
/// rounded period where the minimum image crosses the cell. The bound is summed term by term
/// from the 17-digit rows.
#[test]
fn center_weight_cell_stress_from_vtkexporter_files_to_six_digits() {
    let case = "poly";
    let st = &states(case)[0];
    let it = iter(st);
    let h = m3(&st["hSize"]);
    let vc = f(&st["cell_volume"]) / 8.0;
    let body: std::collections::HashMap<u64, Body> = bodies(st).into_iter().collect();
    let mut expect = [[[0.0; 3]; 3]; 8];
    for b in body.values() {
        let c = cell_of(&b.pos, &h);
        for a in 0..3 {
            for k in 0..3 {
                expect[c][a][k] -= sphere_volume(b.radius) * b.stress[a][k] / vc;
            }
        }
    }
    let e = 5e-6;
    let period: f64 = (0..3).map(|a| h[a][a]).sum();
    let mut bound = [0.0f64; 8];
    for r in contact_rows(case, it) {
        for id in [r.id1, r.id2] {
            let b = &body[&id];
            let l: f64 = (0..3).map(|k| (r.cp[k] - b.pos[k]).abs()).sum();
            let fa: f64 = r.f1.iter().map(|x| x.abs()).sum();
            let cp: f64 = r.cp.iter().map(|x| x.abs()).sum();
            let xp: f64 = b.pos.iter().map(|x| x.abs()).sum();
            // The period's rounding enters only where the minimum image wraps x_c − x_p.
            let wraps = (0..3).any(|k| (r.cp[k] - b.pos[k]).abs() > 0.5 * h[k][k]);
            let shift = if wraps { period } else { 0.0 };
            bound[cell_of(&b.pos, &h)] += e * fa * (2.0 * l + cp + xp + shift) / vc;
        }
    }
    let got = average_vtk(
        case,
        it,
        &["--bins", "2,2,2", "--weight", "center"],
        "cells",
    );
    for (c, r) in got.iter().enumerate() {
        let s = tensor(r, "sigma");
        for a in 0..3 {
            for k in 0..3 {
                assert!(
                    (s[a][k] - expect[c][a][k]).abs() <= bound[c],
                    "vtk cell {c}: sigma_{}{} = {} vs {} (bound {})",
                    AX[a],
                    AX[k],
                    s[a][k],
                    expect[c][a][k],
                    bound[c]
                );
            }
        }
        // The bound is ~1e-3 of the cell's stress (the errors found: ~1e-5).
        assert!(
            bound[c] < 2e-3 * max_abs(&expect[c]),
            "a bound that says something"
        );
    }
    // Counts, the trace of the fabric (tr n n = 1 whatever the rounding) and ν: exact, and
    // to the %g radii (r³: 1.5e-5) and cell (three lengths: 1.5e-5).
    let row = &average_vtk(case, it, &["--bins", "1"], "box")[0];
    assert_eq!(row["contacts"], 2.0 * f(&st["n_real_interactions"]));
    let v = f(&st["cell_volume"]);
    let tr: f64 = body
        .values()
        .map(|b| sphere_volume(b.radius) * b.n_intrs)
        .sum::<f64>()
        / v;
    assert!(
        (row["fabric_tr"] / tr - 1.0).abs() <= 3e-5,
        "{}",
        row["fabric_tr"]
    );
    let nu = 1.0 - f(&st["porosity"]);
    assert!(
        (row["nu"] / nu - 1.0).abs() <= 3e-5,
        "{} vs {nu}",
        row["nu"]
    );
}

// ---- whole-box stress per state ----

/// σ_ab = −getStress()_ab over one volume holding the box, for each state alone: the
/// polydisperse packing, the lattice, and three states of the sheared (tilting, triclinic)
/// cell; then the three sheared states averaged together, where the cells follow the tilting
/// box: the mean of the three getStress().
#[test]
fn whole_box_stress_of_every_state_is_minus_getstress() {
    for case in ["fcc", "poly", "sheared"] {
        let all = states(case);
        let mut mean = [[0.0; 3]; 3];
        for st in &all {
            let it = iter(st);
            let g = m3(&st["getStress"]);
            let row = &average_lmp(case, it, COLS, &["--bins", "1"], "box")[0];
            let s = tensor(row, "sigma");
            // Sums of a few hundred f ⊗ l, differently ordered, l from 17-digit branches;
            // the volume from the box bounds (17 digits): 1e-12 of the largest entry.
            for a in 0..3 {
                for b in 0..3 {
                    assert!(
                        (s[a][b] + g[a][b]).abs() <= 1e-12 * max_abs(&g),
                        "{case} {it}: sigma_{}{} = {} vs -getStress {}",
                        AX[a],
                        AX[b],
                        s[a][b],
                        -g[a][b]
                    );
                    mean[a][b] -= g[a][b] / all.len() as f64;
                }
            }
        }
        if all.len() > 1 {
            let d = dir(case);
            let mut args: Vec<String> = Vec::new();
            let mut contacts: Vec<String> = Vec::new();
            for st in &all {
                let it = iter(st);
                args.push(d.join(format!("lmp-particles.{it}")).display().to_string());
                contacts.push(d.join(format!("lmp-contacts.{it}")).display().to_string());
            }
            args.push("--contacts".into());
            args.extend(contacts);
            args.extend([
                "--contact-columns".into(),
                COLS.into(),
                "--bins".into(),
                "1".into(),
            ]);
            let refs: Vec<&str> = args.iter().map(String::as_str).collect();
            let out = tempdir(&format!("micro-{case}-mean"));
            let (rows, json) = average_fields(&refs, &out);
            assert_eq!(json["snapshots_used"], all.len());
            let s = tensor(&rows[0], "sigma");
            for a in 0..3 {
                for b in 0..3 {
                    assert!(
                        (s[a][b] - mean[a][b]).abs() <= 1e-12 * max_abs(&mean),
                        "{case}: mean sigma_{}{} = {} vs mean -getStress {}",
                        AX[a],
                        AX[b],
                        s[a][b],
                        mean[a][b]
                    );
                }
            }
            // The cell tilts between the states (xy from 0.19 to 0.32 mm).
            let xy: Vec<f64> = all.iter().map(|st| f(&st["hSize"][0][1])).collect();
            assert!(xy[2] > 1.5 * xy[0], "{xy:?}");
        }
    }
}

// ---- stiffness ----

/// On the FCC lattice of equal spheres (radius a, centre distance d = 2a − δ, every contact
/// pushing k_n δ along n, no shear force yet) YADE's `getStressAndTangent()` tangent is
/// S_ijkl = (1/V) Σ_c k_n n_i l_j n_k l_l (the k_t t t term vanishes with the shear forces:
/// YADE takes t from them), l = d n the centre-to-centre branch. Its bulk part is exact for
/// any strain e I applied affinely: dσ_ii = Σ_k S_iikk e, since each overlap grows by e d.
/// granavg's `bulk_stiffness` is a secant ratio of its own ε: σ = (1/V) Σ_c k_n δ d n n
/// (compression positive), ε = (1/V) Σ_p (V_p/a²) Σ_c δ n (d/2) n · F⁻¹ = δ d/(2a²) I
/// (docs/formulas.md: Δ = δ n, |l| = d/2), so with the same linear law
///
///   bulk_stiffness = tr σ / tr ε = (k_n N_c δ d / V) / (3 δ d/(2a²)) = 2a² k_n N_c / (3V)
///                  = (2a²/d²) · (1/3) Σ_{i,k} S_iikk       [(1/3)Σ S_iikk = k_n N_c d²/(3V)]
///                  = k_n tr F / (4π a)                      (the paper's mean field).
///
/// The factor 2a²/d² (≈ ½) is granavg's ε being the paper's Δ l / a² with the whole overlap
/// given to each particle: twice the affine strain δ/d. YADE returns the 6×6 Voigt matrix
/// (xx yy zz yz xz xy) with only its upper triangle filled, so Σ_{i,k} S_iikk =
/// T11 + T22 + T33 + 2 (T12 + T13 + T23). The deviatoric part has no counterpart here: σ and
/// ε are isotropic, so `shear_stiffness` is 0/0, NaN.
#[test]
fn fcc_bulk_stiffness_is_yades_tangent_bulk_part_times_2a2_over_d2() {
    let st = &states("fcc")[0];
    let t: Vec<Vec<f64>> = st["getStressAndTangent_tangent"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(f).collect())
        .collect();
    for (i, r) in t.iter().enumerate() {
        assert!(r[..i].iter().all(|&x| x == 0.0), "upper triangle only");
    }
    let sum_iikk = t[0][0] + t[1][1] + t[2][2] + 2.0 * (t[0][1] + t[0][2] + t[1][2]);
    let a = bodies(st)[0].1.radius;
    // L = 3 cells of side d √2.
    let d = f(&st["hSize"][0][0]) / (3.0 * 2f64.sqrt());
    let delta = 2.0 * a - d;
    let kn = f(&st["kn_ks"][0][0]);
    let row = &average_lmp("fcc", iter(st), COLS, &["--bins", "1"], "box")[0];
    let bulk = row["bulk_stiffness"];
    let expect = 2.0 * a * a / (d * d) * sum_iikk / 3.0;
    // The tangent (6 terms of 648 contacts) and σ, ε are sums of doubles: 1e-12.
    assert!(
        (bulk - expect).abs() <= 1e-12 * expect,
        "bulk_stiffness {bulk} vs (2a²/d²)(1/3) sum S_iikk = {expect}"
    );
    let mean_field = kn * row["fabric_tr"] / (4.0 * PI * a);
    assert!((bulk - mean_field).abs() <= 1e-12 * bulk, "{mean_field}");
    let eps = delta * d / (2.0 * a * a);
    for k in 0..3 {
        let e = row[&format!("eps_{}{}", AX[k], AX[k])];
        assert!(
            (e - eps).abs() <= 1e-12 * eps,
            "eps {e} vs delta d/(2a²) {eps}"
        );
    }
    assert!(row["shear_stiffness"].is_nan());
}

// ---- spin and momentum ----

/// Table 1 and 3 particle sums against YADE's body states (`state.angVel`, `state.vel`,
/// `state.mass`, radius), whole box and `--weight center` cells: spin = Σ V_p ω_p / V,
/// ω = Σ V_p ω_p / Σ V_p, ϱ = Σ m / V, momentum Σ m v / V, ekin Σ ½ m v² / V.
#[test]
fn spin_and_momentum_are_yades_body_states() {
    let case = "poly";
    let st = &states(case)[0];
    let it = iter(st);
    let h = m3(&st["hSize"]);
    let v = f(&st["cell_volume"]);
    let b = bodies(st);
    assert!(b.iter().any(|(_, b)| norm(&b.ang_vel) > 1.0), "bodies spin");
    #[derive(Default, Clone, Copy)]
    struct Sums {
        vol: f64,
        spin: V3,
        spin_abs: f64,
        mass: f64,
        mom: V3,
        mom_abs: f64,
        ekin: f64,
    }
    let add = |s: &mut Sums, b: &Body| {
        let vp = sphere_volume(b.radius);
        s.vol += vp;
        s.mass += b.mass;
        s.ekin += 0.5 * b.mass * b.vel.iter().map(|x| x * x).sum::<f64>();
        for k in 0..3 {
            s.spin[k] += vp * b.ang_vel[k];
            s.mom[k] += b.mass * b.vel[k];
        }
        s.spin_abs += vp * norm(&b.ang_vel);
        s.mom_abs += b.mass * norm(&b.vel);
    };
    let mut whole = Sums::default();
    let mut cells = [Sums::default(); 8];
    for (_, body) in &b {
        add(&mut whole, body);
        add(&mut cells[cell_of(&body.pos, &h)], body);
    }
    let check = |row: &CsvRow, s: &Sums, vol: f64, what: &str| {
        // Sums of a few hundred products, ordered differently: 1e-13 of the sum of
        // magnitudes (the spins cancel to a few percent of it).
        for k in 0..3 {
            let ax = AX[k];
            let e = 1e-13 * s.spin_abs / vol;
            assert!(
                (row[&format!("spin_{ax}")] - s.spin[k] / vol).abs() <= e,
                "{what}: spin_{ax}"
            );
            assert!(
                (row[&format!("omega_{ax}")] - s.spin[k] / s.vol).abs() <= e * vol / s.vol,
                "{what}: omega_{ax}"
            );
            assert!(
                (row[&format!("mom_{ax}")] - s.mom[k] / vol).abs() <= 1e-13 * s.mom_abs / vol,
                "{what}: mom_{ax}"
            );
        }
        assert!(
            (row["rho"] - s.mass / vol).abs() <= 1e-13 * row["rho"],
            "{what}: rho"
        );
        assert!(
            (row["ekin"] - s.ekin / vol).abs() <= 1e-13 * row["ekin"],
            "{what}: ekin"
        );
    };
    let row = &average_lmp(case, it, COLS, &["--bins", "1"], "box")[0];
    check(row, &whole, v, "whole box");
    let rows = average_lmp(
        case,
        it,
        COLS,
        &["--bins", "2,2,2", "--weight", "center"],
        "cells",
    );
    for (c, r) in rows.iter().enumerate() {
        check(r, &cells[c], v / 8.0, &format!("cell {c}"));
    }
    // VTKExporter's angVel is %g (5e-6 relative), radii too (r³: 1.5e-5), and the cell's
    // three lengths (1/V: 1.5e-5): 3.5e-5 of the sum of magnitudes.
    let row = &average_vtk(case, it, &["--bins", "1"], "box")[0];
    for k in 0..3 {
        let ax = AX[k];
        let e = 3.5e-5 * whole.spin_abs / v;
        assert!(
            (row[&format!("spin_{ax}")] - whole.spin[k] / v).abs() <= e,
            "vtk spin_{ax}"
        );
    }
}

// ---- MercuryDPM ----

/// MercuryDPM's 2D polydisperse insertion self-test (../shared/fixtures-public/mercurydpm/):
/// at t = 0.1, 0.3 and 0.5 granavg's whole-domain `contacts`, `fabric`, `sigma` and `nu`
/// against a calculation straight from the text of the `.fstat` rows and the `.data`
/// particles (no granavg reader): every `.fstat` row is one side of a contact (pairs are
/// written twice, walls once), so Σ_p w_p C_p = Σ_rows w_i; F = (1/A) Σ_rows w_i π r_i² n n;
/// σ = −(1/A) Σ_rows w_i f_i ⊗ (c − x_i) with f_i = fn n + ft t for a particle partner and
/// −(fn n + ft t) for a wall (MercuryDPM writes the wall directions flipped,
/// docs/formats-yade-mercury.md), c the row's contact point, w_i the part of disk i inside the domain;
/// ν = the disks' area inside the unit domain / A. A = 1 × 1 and the disk height H = 1 (the default).
#[test]
fn mercury_2d_whole_domain_fields_from_the_fstat_rows() {
    let Some(shared) = crate::support::shared() else {
        eprintln!("skipped: ../shared is absent (MercuryDPM reference outputs live there)");
        return;
    };
    let m = shared.join("fixtures-public/mercurydpm");
    let data = m.join("PolydisperseInsertionBoundarySelfTest.data");
    let fstat = m.join("PolydisperseInsertionBoundarySelfTest.fstat");
    let data_text = std::fs::read_to_string(&data).unwrap();
    let fstat_text = std::fs::read_to_string(&fstat).unwrap();
    let nums = |l: &str| -> Vec<f64> { l.split_whitespace().map(|x| x.parse().unwrap()).collect() };
    for t in [0.1, 0.3, 0.5] {
        // (x, y, r) of the .data snapshot at t: header `N t xmin ymin xmax ymax`.
        let mut lines = data_text.lines();
        let particles: Vec<[f64; 3]> = loop {
            let h = nums(lines.next().expect("a .data snapshot at t"));
            let n = h[0] as usize;
            let rows: Vec<Vec<f64>> = (0..n).map(|_| nums(lines.next().unwrap())).collect();
            if (h[1] - t).abs() < 1e-12 {
                assert_eq!(&h[2..], &[0.0, 0.0, 1.0, 1.0]);
                break rows.iter().map(|r| [r[0], r[1], r[4]]).collect();
            }
        };
        // The .fstat rows of t: after `# t 1` and two more comment lines.
        let head = format!("# {t} 1");
        let start = fstat_text.lines().position(|l| l.trim() == head).unwrap() + 3;
        let rows: Vec<Vec<f64>> = fstat_text
            .lines()
            .skip(start)
            .take_while(|l| !l.starts_with('#'))
            .map(nums)
            .collect();
        assert!(rows.len() > 20, "t = {t}: {} rows", rows.len());
        // Disks pressed into the floor stick out of the domain: each counts with the part of
        // it inside (Eq. 1), the disk less the circular segment beyond the face at distance
        // g < a from the centre (negative for a centre outside: at t = 0.3 one disk is
        // leaving through x = 0), a² acos(g/a) − g √(a² − g²) (never two faces for one disk
        // here: checked), and so do its contacts.
        let w: Vec<f64> = particles
            .iter()
            .map(|&[x, y, a]| {
                let gaps = [x, 1.0 - x, y, 1.0 - y];
                let cut: Vec<f64> = gaps.into_iter().filter(|&g| g < a).collect();
                assert!(cut.len() <= 1);
                let seg: f64 = cut
                    .iter()
                    .map(|&g| {
                        a * a * (g / a).max(-1.0).acos() - g * (a * a - g * g).max(0.0).sqrt()
                    })
                    .sum();
                1.0 - seg / (PI * a * a)
            })
            .collect();
        assert!(
            w.iter().any(|&w| w < 0.99),
            "some disks are cut by the floor"
        );
        let nu: f64 = particles
            .iter()
            .zip(&w)
            .map(|(p, w)| w * PI * p[2] * p[2])
            .sum();
        let mut contacts = 0.0;
        let (mut fab, mut sig, mut mag) = ([[0.0; 2]; 2], [[0.0; 2]; 2], 0.0f64);
        for r in &rows {
            let (i, j) = (r[1] as usize, r[2]);
            let [x, y, a] = particles[i];
            let (n, tt) = ([r[10], r[11]], [r[13], r[14]]);
            let s = if j < 0.0 { -1.0 } else { 1.0 };
            let f = [
                s * (r[8] * n[0] + r[9] * tt[0]),
                s * (r[8] * n[1] + r[9] * tt[1]),
            ];
            let l = [r[3] - x, r[4] - y];
            let wi = w[i];
            contacts += wi;
            for p in 0..2 {
                for q in 0..2 {
                    fab[p][q] += wi * PI * a * a * n[p] * n[q];
                    sig[p][q] -= wi * f[p] * l[q];
                }
            }
            mag += wi * (f[0].hypot(f[1])) * l[0].hypot(l[1]);
        }
        let out = tempdir(&format!("micro-mercury-{t}"));
        let ts = format!("{t}");
        let (csv, json) = average_fields(
            &[
                data.to_str().unwrap(),
                "--contacts",
                fstat.to_str().unwrap(),
                "--allow-missing-contacts",
                "--bins",
                "1",
                "--box=0,1,0,1",
                "--t-min",
                &ts,
                "--t-max",
                &ts,
            ],
            &out,
        );
        assert_eq!(json["snapshots_used"], 1);
        let row = &csv[0];
        assert!(
            (row["contacts"] - contacts).abs() <= 1e-12 * contacts,
            "t = {t}: contacts {} vs {contacts} (of {} rows)",
            row["contacts"],
            rows.len()
        );
        // The .fstat prints 10 significant digits (n, c, forces); granavg takes the pair
        // normals from the .data positions (15 digits), which agree with the file's to 1e-8.
        for (p, a) in ["x", "y"].iter().enumerate() {
            for (q, b) in ["x", "y"].iter().enumerate() {
                let got = row[&format!("fabric_{a}{b}")];
                assert!(
                    (got - fab[p][q]).abs() <= 1e-8 * (fab[0][0] + fab[1][1]),
                    "t = {t}: fabric_{a}{b} {got} vs {}",
                    fab[p][q]
                );
                let got = row[&format!("sigma_{a}{b}")];
                assert!(
                    (got - sig[p][q]).abs() <= 1e-8 * mag,
                    "t = {t}: sigma_{a}{b} {got} vs {}",
                    sig[p][q]
                );
            }
        }
        assert!(
            (row["nu"] - nu).abs() <= 1e-12 * nu,
            "t = {t}: nu {}",
            row["nu"]
        );
    }
}
