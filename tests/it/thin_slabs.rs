//! Periodic boxes thinner than two contact distances (quasi-2D slabs, L_z = 1.3 d): a pair
//! can touch through two images at once, and the engines write a row for each. granavg must
//! take each row's image from what the row says (its contact point, overlap or force), not
//! the nearest image (acceptance probe 14: σ_zz −90 % from a LAMMPS `gran/hooke/history`
//! file, ε_zz 0.006 for 0.140 from LIGGGHTS). Engine outputs in `fixtures/*/thin-slab/`.

use crate::support::{average_fields, repo, tempdir, warnings, CsvRow};
use std::f64::consts::PI;

const THROUGH: &str = "pairs touch through another periodic image than the nearest";

fn lammps(file: &str) -> String {
    repo()
        .join("fixtures/lammps/thin-slab")
        .join(file)
        .display()
        .to_string()
}

/// The LAMMPS `granular` slab averaged over the whole box with the given contact columns.
fn slab(columns: &str, out: &str) -> (CsvRow, serde_json::Value) {
    let (p, c) = (lammps("slab.particles"), lammps("slab.contacts"));
    let args = [
        p.as_str(),
        "--contacts",
        c.as_str(),
        "--contact-columns",
        columns,
        "--kt",
        "500",
        "--bins",
        "1",
    ];
    let (rows, json) = average_fields(&args, &tempdir(out));
    (rows.into_iter().next().unwrap(), json)
}

/// Without the branch column, every field is what LAMMPS' own branch vectors (p10–p12 of
/// `pair granular`, the separation of the image that touches) give: the image of each row
/// is the one its force pushes particle 1 away from.
#[test]
fn lammps_rows_without_a_branch_take_the_image_their_force_shows() {
    let (truth, tj) = slab("id1=1,id2=2,force=3:5,branch=9:11", "thin_lammps_branch");
    let (got, gj) = slab("id1=1,id2=2,force=3:5", "thin_lammps_force");
    assert!(!warnings(&tj).iter().any(|w| w.contains(THROUGH)));
    let w = warnings(&gj);
    assert!(
        w.iter()
            .any(|w| w.contains(THROUGH) && w.contains("first at TIMESTEP 25000")),
        "{w:?}"
    );
    // Forces alone told (no contact point, no overlap): the warning says a cohesive law
    // would be told wrong (probe 14b).
    assert!(
        w.iter()
            .any(|w| w.contains(THROUGH) && w.contains("wrong for a cohesive contact")),
        "{w:?}"
    );
    for t in ["sigma", "fabric", "eps"] {
        let scale = (truth[&format!("{t}_xx")].abs())
            .max(truth[&format!("{t}_yy")].abs())
            .max(truth[&format!("{t}_zz")].abs());
        for ab in ["xx", "xy", "xz", "yx", "yy", "yz", "zx", "zy", "zz"] {
            let k = format!("{t}_{ab}");
            assert!(
                (got[&k] - truth[&k]).abs() <= 1e-12 * scale,
                "{k}: {} without the branch, {} with LAMMPS' own",
                got[&k],
                truth[&k]
            );
        }
    }
    // The slab's rows really cross: σ_zz from the nearest images was a tenth of this.
    assert!(truth["sigma_zz"] > 5e4, "{}", truth["sigma_zz"]);
}

/// `pair_style gran/hooke/history` gives no branch at all. Its σ is LAMMPS' own pressure
/// (`compute pressure NULL virial`, log.gh) to the 0.5 % by which LAMMPS' rows and its
/// pressure differ in this slab (measured on the granular run, whose rows carry their
/// branch: rows 93 466, pressure 92 969 Pa); from the nearest images σ_zz was 11 130 Pa
/// against 106 901.
#[test]
fn lammps_gran_hooke_history_stress_in_the_slab_is_its_pressure() {
    let (p, c, s) = (
        lammps("gh.particles"),
        lammps("gh.contacts"),
        lammps("in.gh"),
    );
    let args = [
        p.as_str(),
        "--contacts",
        c.as_str(),
        "--input-script",
        s.as_str(),
        "--bins",
        "1",
    ];
    let (rows, _) = average_fields(&args, &tempdir("thin_lammps_gh"));
    let f = &rows[0];
    let log = std::fs::read_to_string(lammps("log.gh")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let head = lines
        .iter()
        .rposition(|l| l.trim_start().starts_with("Step"))
        .unwrap();
    let v: Vec<f64> = lines[head + 1]
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    // Step Atoms pxx pyy pzz pxy pxz pyz
    for (k, col) in [(2, "sigma_xx"), (3, "sigma_yy"), (4, "sigma_zz")] {
        assert!(
            (f[col] - v[k]).abs() <= 5e-3 * v[k].abs(),
            "{col} {} against LAMMPS {}",
            f[col],
            v[k]
        );
    }
}

/// LIGGGHTS' rows carry the contact point: with it, the fabric over the whole box is the
/// one of the rows' own normal forces, worked out here: F = (1/V) Σ_rows (V_1 + V_2) n n with
/// n along `force_normal` (columns 19–21) and V_p = 4/3 π a_p³.
#[test]
fn liggghts_fabric_in_the_slab_is_that_of_its_normal_forces() {
    let d = repo().join("fixtures/liggghts/thin-slab");
    let (p, c) = (d.join("ligslab.particles"), d.join("ligslab.contacts"));
    let keywords = std::fs::read_to_string(repo().join("bench/keywords")).unwrap();
    let args = [
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--liggghts-keywords",
        keywords.trim(),
        "--bins",
        "1",
        // The last of the two snapshots (TIMESTEP 0 is before the compression).
        "--t-min",
        "25000",
        "--dt",
        "1",
    ];
    let (rows, json) = average_fields(&args, &tempdir("thin_liggghts"));
    let f = &rows[0];
    let w = warnings(&json);
    assert!(
        w.iter()
            .any(|w| w.contains(THROUGH) && w.contains("(100 of 301 rows)")),
        "{w:?}"
    );
    // Its contact points told, not its forces.
    assert!(!w.iter().any(|w| w.contains("wrong for a cohesive contact")));
    // The particles' radii by id, and the box volume.
    let text = std::fs::read_to_string(&p).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let at = |item: &str| lines.iter().rposition(|l| l.starts_with(item)).unwrap() + 1;
    let n: usize = lines[at("ITEM: NUMBER OF ATOMS")].trim().parse().unwrap();
    let b = at("ITEM: BOX BOUNDS");
    let volume: f64 = (0..3)
        .map(|k| {
            let v: Vec<f64> = lines[b + k]
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            v[1] - v[0]
        })
        .product();
    let head = at("ITEM: ATOMS");
    let cols: Vec<&str> = lines[head - 1].split_whitespace().skip(2).collect();
    let (id, rad) = (
        cols.iter().position(|c| *c == "id").unwrap(),
        cols.iter().position(|c| *c == "radius").unwrap(),
    );
    let radius: std::collections::HashMap<u64, f64> = lines[head..head + n]
        .iter()
        .map(|l| {
            let v: Vec<&str> = l.split_whitespace().collect();
            (v[id].parse().unwrap(), v[rad].parse().unwrap())
        })
        .collect();
    let text = std::fs::read_to_string(&c).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let head = lines
        .iter()
        .rposition(|l| l.starts_with("ITEM: ENTRIES"))
        .unwrap()
        + 1;
    let mut fabric = [[0.0; 3]; 3];
    let mut count = 0;
    for l in &lines[head..] {
        let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        let (i1, i2) = (v[12] as u64, v[13] as u64);
        let fnv = [v[18], v[19], v[20]];
        let norm = (fnv[0] * fnv[0] + fnv[1] * fnv[1] + fnv[2] * fnv[2]).sqrt();
        let vol = |id: u64| 4.0 / 3.0 * PI * radius[&id].powi(3);
        let both = vol(i1) + vol(i2);
        for a in 0..3 {
            for bb in 0..3 {
                fabric[a][bb] += both * fnv[a] * fnv[bb] / (norm * norm) / volume;
            }
        }
        count += 1;
    }
    assert_eq!(count, 301);
    let axes = ["x", "y", "z"];
    for a in 0..3 {
        for bb in 0..3 {
            let k = format!("fabric_{}{}", axes[a], axes[bb]);
            // force_normal is k δ n to the rounding of LIGGGHTS' own normal.
            assert!(
                (f[&k] - fabric[a][bb]).abs() <= 1e-9 * fabric[2][2],
                "{k}: {} against the normal forces' {}",
                f[&k],
                fabric[a][bb]
            );
        }
    }
}
