//! Whole periodic box, one volume: `granavg average`'s static stress equals the engine's
//! own pressure tensor (σ_ab = P_ba), on the committed fixtures and on a LIGGGHTS run
//! made during the test.

use crate::support::{engine, repo, run, tempdir};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

const LIGGGHTS_KEYWORDS: &str =
    "pos,vel,id,force,force_normal,force_tangential,torque,history,contactArea,delta,contactPoint";

/// Runs `granavg average` with `args` into `out` and returns the first row of fields.json.
fn average_row(args: &[&str], out: &Path) -> (Value, Value) {
    let mut all: Vec<&str> = vec!["average"];
    all.extend_from_slice(args);
    let out_s = out.to_str().unwrap();
    all.extend_from_slice(&["--out", out_s, "--quiet"]);
    let o = run(&all);
    assert!(
        o.status.success(),
        "granavg {all:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fields.json")).unwrap()).unwrap();
    (json["rows"][0].clone(), json)
}

/// σ against the engine's pressure tensor `p` (keys pxx … pyz): σ_ab = P_ba, and LAMMPS'
/// pxy is Σ (x1 − x2)_x F1_y / V, which is σ_yx.
fn check_stress(row: &Value, p: &Value, what: &str) {
    let scale = ["pxx", "pyy", "pzz"]
        .iter()
        .map(|k| p[k].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    for (col, key) in [
        ("sigma_xx", "pxx"),
        ("sigma_yy", "pyy"),
        ("sigma_zz", "pzz"),
        ("sigma_yx", "pxy"),
        ("sigma_zx", "pxz"),
        ("sigma_zy", "pyz"),
    ] {
        let got = row[col]
            .as_f64()
            .unwrap_or_else(|| panic!("{what}: {col} is {}", row[col]));
        let want = p[key].as_f64().unwrap();
        // The files carry %.17g: the sums agree to rounding of ~100 terms.
        assert!(
            (got - want).abs() <= 1e-11 * scale,
            "{what}: {col} = {got} but the engine's {key} = {want}"
        );
    }
}

fn fixture_snapshots(rel: &str) -> Vec<Value> {
    let path = repo().join("fixtures").join(rel).join("expected.json");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    v["snapshots"].as_array().unwrap().clone()
}

/// Averages each snapshot of fixture `name` (its `dump.particles` and `dump.contacts`)
/// alone over one volume holding the box, with `columns` saying what the contact columns
/// are, and checks σ against the pressure tensor the engine printed at that step; returns
/// the row of fields.json and the fixture's record of each snapshot.
fn each_snapshot_alone(name: &str, columns: &[&str]) -> Vec<(Value, Value)> {
    let dir = repo().join("fixtures").join(name);
    let (p, c) = (dir.join("dump.particles"), dir.join("dump.contacts"));
    fixture_snapshots(name)
        .into_iter()
        .map(|snap| {
            let ts = snap["timestep"].as_u64().unwrap().to_string();
            let out = tempdir(&format!("engine_fixture_{}_{ts}", name.replace('/', "_")));
            let mut args = vec![p.to_str().unwrap(), "--contacts", c.to_str().unwrap()];
            args.extend_from_slice(columns);
            args.extend_from_slice(&["--bins", "1", "--dt", "1", "--t-min", &ts, "--t-max", &ts]);
            let (row, json) = average_row(&args, &out);
            assert_eq!(json["snapshots_used"], 1);
            check_stress(&row, &snap["pressure_tensor"], &format!("{name} at {ts}"));
            (row, snap)
        })
        .collect()
}

#[test]
fn liggghts_periodic_box_stress_is_the_pressure_tensor() {
    let columns = ["--liggghts-keywords", LIGGGHTS_KEYWORDS];
    for (row, snap) in each_snapshot_alone("liggghts/periodic3d", &columns) {
        // Every contact counts for both of its particles.
        let n = snap["n_contacts"].as_f64().unwrap();
        assert!(
            (row["contacts"].as_f64().unwrap() - 2.0 * n).abs() < 1e-9,
            "{}",
            row["contacts"]
        );
    }
}

#[test]
fn lammps_periodic_and_triclinic_box_stress_is_the_pressure_tensor() {
    let columns = [
        "--contact-columns",
        "id1=1,id2=2,fn=4:6,ft=7:9,branch=16:18",
    ];
    for case in ["periodic3d", "triclinic"] {
        assert!(!each_snapshot_alone(&format!("lammps/{case}"), &columns).is_empty());
    }
}

/// LAMMPS' `compute pair/local` without `cutoff radius` (fixtures/lammps/neighbour-pairs/)
/// writes a row for every pair of the neighbour list: 190 rows a step, of which 137 touch.
/// The rows of pairs apart (zero force, centres at least r1 + r2 apart) are no contacts:
/// each snapshot's `contacts` is twice LAMMPS' own count (`compute contact/atom`), σ its
/// pressure tensor, and every field is the one of the same run's `cutoff radius` dump, to
/// the byte. Counted as contacts, they had made the fabric (and ε, and the count) wrong.
#[test]
fn lammps_neighbour_pairs_that_do_not_touch_are_no_contacts() {
    let d = repo().join("fixtures/lammps");
    let particles = d.join("periodic3d/dump.particles");
    let script = d.join("neighbour-pairs/in.neighbour-pairs");
    let run_on = |contacts: &Path, name: &str| {
        let out = tempdir(name);
        let (_, json) = average_row(
            &[
                particles.to_str().unwrap(),
                "--contacts",
                contacts.to_str().unwrap(),
                "--input-script",
                script.to_str().unwrap(),
                "--bins",
                "1",
                "--series",
            ],
            &out,
        );
        (out, json)
    };
    let (all, json) = run_on(&d.join("neighbour-pairs/dump.all-pairs"), "np_all_pairs");
    let (cut, _) = run_on(&d.join("periodic3d/dump.contacts"), "np_cutoff_radius");
    let series = crate::support::series_csv(&all);
    let snaps = fixture_snapshots("lammps/periodic3d");
    assert_eq!(series.len(), snaps.len());
    for (row, snap) in series.iter().zip(&snaps) {
        assert_eq!(row["timestep"], snap["timestep"].as_f64().unwrap());
        let n = snap["n_contacts"].as_f64().unwrap();
        assert_eq!(row["contacts"], 2.0 * n, "LAMMPS counts {n} contacts");
        let row: Value = row
            .iter()
            .map(|(k, v)| (k.clone(), Value::from(*v)))
            .collect::<serde_json::Map<_, _>>()
            .into();
        check_stress(&row, &snap["pressure_tensor"], "all pairs, one snapshot");
    }
    for name in ["fields.csv", "series.csv"] {
        let read = |dir: &Path| std::fs::read(dir.join(name)).unwrap();
        assert!(
            read(&all) == read(&cut),
            "{name} differs from the cutoff radius run"
        );
    }
    let warned = crate::support::warnings(&json).iter().any(|w| {
        w.contains("dump.all-pairs: rows of pairs that do not touch")
            && w.contains("(53 of 190 rows")
    });
    assert!(warned, "{:?}", json["warnings"]);
}

/// LAMMPS `pair granular jkr` (`fixtures/lammps/jkr/`, the triclinic packing pulled apart):
/// `compute pair/local ... cutoff radius` writes, among 126 rows a step, 5 whose values are
/// all zero (force and the branch p10..p12 alike) for pairs whose `dist` is below r1 + r2.
/// They are left out with one counted warning: the fields equal those of the same step's
/// other dump (the computes without `cutoff radius`, which has no such row) byte for byte,
/// `contacts` is twice the rows that are left, and tr F = (1/V) Σ_rows (V1 + V2) from the
/// rows and radii here. Kept, they made the fabric, ε and stiffnesses NaN (a zero branch
/// between centres 2 mm apart) and warned of an overlap of 2.2 radii.
#[test]
fn lammps_jkr_rows_of_zeros_are_no_contacts() {
    let d = repo().join("fixtures/lammps/jkr");
    let (x, script) = (d.join("dump.x"), d.join("in.jkr"));
    let run_on = |contacts: &str| {
        let out = tempdir(&format!("jkr_{contacts}"));
        let (row, json) = average_row(
            &[
                x.to_str().unwrap(),
                "--contacts",
                d.join(contacts).to_str().unwrap(),
                "--input-script",
                script.to_str().unwrap(),
            ],
            &out,
        );
        (out, row, json)
    };
    let (c, row, json) = run_on("dump.c");
    let (cn, _, _) = run_on("dump.cn");
    assert!(
        std::fs::read(c.join("fields.csv")).unwrap()
            == std::fs::read(cn.join("fields.csv")).unwrap(),
        "fields.csv differs from the dump without empty rows"
    );
    // By hand from the files: radii by id, the box volume, the rows that are not all zero.
    let xs = std::fs::read_to_string(&x).unwrap();
    let lines: Vec<&str> = xs.lines().collect();
    let mut radius = std::collections::HashMap::new();
    for l in &lines[9..57] {
        let v: Vec<&str> = l.split_whitespace().collect();
        radius.insert(v[0].to_string(), v[11].parse::<f64>().unwrap());
    }
    let bounds: Vec<Vec<f64>> = lines[5..8]
        .iter()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    let [xy, xz, yz] = [bounds[0][2], bounds[1][2], bounds[2][2]];
    let lx = (bounds[0][1] - 0f64.max(xy).max(xz).max(xy + xz))
        - (bounds[0][0] - 0f64.min(xy).min(xz).min(xy + xz));
    let ly = (bounds[1][1] - 0f64.max(yz)) - (bounds[1][0] - 0f64.min(yz));
    let volume = lx * ly * (bounds[2][1] - bounds[2][0]);
    let text = std::fs::read_to_string(d.join("dump.c")).unwrap();
    let (mut rows, mut empty, mut trace, mut snaps) = (0usize, 0usize, 0.0, 0usize);
    let mut body = false;
    for l in text.lines() {
        if l.starts_with("ITEM:") {
            body = l.starts_with("ITEM: ENTRIES");
            snaps += usize::from(body);
            continue;
        }
        if !body {
            continue;
        }
        let v: Vec<&str> = l.split_whitespace().collect();
        rows += 1;
        if v[3..].iter().all(|w| w.parse::<f64>().unwrap() == 0.0) {
            empty += 1;
            continue;
        }
        let vol = |id: &str| 4.0 / 3.0 * std::f64::consts::PI * radius[id].powi(3);
        trace += (vol(v[0]) + vol(v[1])) / volume;
    }
    assert_eq!((snaps, rows, empty), (3, 378, 15));
    let num = |k: &str| row[k].as_f64().unwrap_or(f64::NAN);
    assert_eq!(num("contacts"), 2.0 * (rows - empty) as f64 / 3.0);
    let want = trace / 3.0;
    assert!(
        (num("fabric_tr") - want).abs() <= 1e-12 * want,
        "tr F {} vs {want}",
        num("fabric_tr")
    );
    assert!(num("eps_tr").is_finite() && num("bulk_stiffness").is_finite());
    let w = crate::support::warnings(&json);
    assert!(
        w.iter().any(|w| w.contains("dump.c: 15 contact rows (of 378 from TIMESTEP 0 on) have no force and a branch vector of (0, 0, 0)")),
        "{w:?}"
    );
    assert!(!w.iter().any(|w| w.contains("overlaps by")), "{w:?}");
    // The script's JKR model (its line 11): the rows do not carry every JKR force, which is
    // said (the rows' σ_zz is 1173 Pa where LAMMPS' pressure is 714, fixtures/lammps/jkr).
    assert!(
        w.iter().any(|w| w.ends_with("in.jkr:11: the JKR normal model: LAMMPS' compute pair/local does not carry every JKR contact force (rows of zeros for some overlapping pairs, none for the necks in tension past touching), so sigma and the fields from the contacts may differ from LAMMPS' own pressure; compare the whole-box sigma with its compute pressure")),
        "{w:?}"
    );
}

/// The all-zero rows' warning counts the rows of every snapshot from the first with such rows
/// on, also of those without any: the first snapshot of the JKR run's `dump.c` (126 rows, 5
/// all zero), then the other two of `dump.cn` (121 rows each, none): 5 of 368.
#[test]
fn the_all_zero_rows_warning_counts_the_rows_of_the_later_snapshots_too() {
    let d = repo().join("fixtures/lammps/jkr");
    let c = std::fs::read_to_string(d.join("dump.c")).unwrap();
    let cn = std::fs::read_to_string(d.join("dump.cn")).unwrap();
    let lines: Vec<&str> = c.lines().collect();
    let rest: Vec<&str> = cn.lines().collect();
    let mixed = [&lines[..135], &rest[130..]].concat().join("\n") + "\n";
    let dir = tempdir("jkr_mixed");
    let contacts = dir.join("dump.mixed");
    std::fs::write(&contacts, mixed).unwrap();
    let (_, json) = average_row(
        &[
            d.join("dump.x").to_str().unwrap(),
            "--contacts",
            contacts.to_str().unwrap(),
            "--input-script",
            d.join("in.jkr").to_str().unwrap(),
        ],
        &dir.join("out"),
    );
    let w = crate::support::warnings(&json);
    assert!(
        w.iter()
            .any(|w| w
                .contains("dump.mixed: 5 contact rows (of 368 from TIMESTEP 0 on) have no force")),
        "{w:?}"
    );
}

#[test]
fn lammps_gran_pair_styles_by_input_script_stress_is_the_pressure_tensor() {
    // `compute pair/local dist fx fy fz p1 ... p10` under the gran/* styles: p1-p3 are the
    // tangential force and p5-p10 relative velocities, no branch vector (which the
    // `pair_style granular` reading of p10 took for one). Only the script says which.
    for case in ["hooke-history", "hooke", "hertz-history"] {
        let name = format!("lammps/gran-styles/{case}");
        let script = repo()
            .join("fixtures")
            .join(&name)
            .join(format!("in.{case}"));
        let columns = ["--input-script", script.to_str().unwrap()];
        for (row, snap) in each_snapshot_alone(&name, &columns) {
            let n = snap["n_contacts"].as_f64().unwrap();
            assert!(n > 100.0, "{case}: a jammed packing, {n} contacts");
            assert!((row["contacts"].as_f64().unwrap() - 2.0 * n).abs() < 1e-9);
        }
    }
}

/// A small periodic frictional packing, compressed and relaxed, dumped at step 400 with
/// the pressure tensor printed at the same step.
const LIVE_SCENE: &str = r#"
atom_style granular
atom_modify map array
boundary p p p
newton off
communicate single vel yes
units si
region box block 0 0.01 0 0.01 0 0.01 units box
create_box 1 box
neighbor 0.0004 bin
neigh_modify delay 0
fix m1 all property/global kn peratomtypepair 1 2000
fix m2 all property/global kt peratomtypepair 1 1000
fix m3 all property/global gamman peratomtypepair 1 0
fix m4 all property/global gammat peratomtypepair 1 0
fix m5 all property/global coefficientFriction peratomtypepair 1 0.4
pair_style gran model hooke/stiffness tangential history
pair_coeff * *
timestep 5e-6
fix pts1 all particletemplate/sphere 15485863 atom_type 1 density constant 2500 radius constant 0.001
fix pts2 all particletemplate/sphere 15485867 atom_type 1 density constant 2500 radius constant 0.0013
fix pdd all particledistribution/discrete 32452843 2 pts1 0.5 pts2 0.5
fix ins all insert/pack seed 32452867 distributiontemplate pdd insert_every once overlapcheck yes all_in yes particles_in_region 40 region box
fix integr all nve/sphere
fix visc all viscous 0.002
compute cpgl all pair/gran/local pos vel id force force_normal force_tangential torque history contactArea delta contactPoint
compute pv all pressure thermo_temp virial
thermo_style custom step atoms c_pv[1] c_pv[2] c_pv[3] c_pv[4] c_pv[5] c_pv[6]
thermo_modify format float %.17g norm no
thermo 1000
run 1
unfix ins
fix comp all deform 1 x final 0 0.0068 y final 0 0.0068 z final 0 0.0068 remap x
run 8000
unfix comp
run 4000
reset_timestep 0
variable snap equal "(step<400)*400 + (step>=400)*1000000000"
dump dp all custom 1 dump.particles id type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz radius mass
dump_modify dp every v_snap format "%d %d %.17g %.17g %.17g %d %d %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
dump dc all local 1 dump.contacts c_cpgl[1] c_cpgl[2] c_cpgl[3] c_cpgl[4] c_cpgl[5] c_cpgl[6] c_cpgl[7] c_cpgl[8] c_cpgl[9] c_cpgl[10] c_cpgl[11] c_cpgl[12] c_cpgl[13] c_cpgl[14] c_cpgl[15] c_cpgl[16] c_cpgl[17] c_cpgl[18] c_cpgl[19] c_cpgl[20] c_cpgl[21] c_cpgl[22] c_cpgl[23] c_cpgl[24] c_cpgl[25] c_cpgl[26] c_cpgl[27] c_cpgl[28] c_cpgl[29] c_cpgl[30] c_cpgl[31] c_cpgl[32] c_cpgl[33] c_cpgl[34] c_cpgl[35]
dump_modify dc every v_snap format "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g"
thermo 400
run 400
"#;

/// The pv[1..6] thermo values LIGGGHTS printed at `step`.
fn thermo_pressure(log: &str, step: u64) -> Value {
    let mut header: Option<Vec<String>> = None;
    let mut found = None;
    for line in log.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        if t.first() == Some(&"Step") {
            header = Some(t.iter().map(|s| s.to_string()).collect());
        } else if let (Some(h), Some(first)) = (&header, t.first()) {
            if first.parse::<u64>().ok() == Some(step) && t.len() == h.len() {
                found = Some((
                    h.clone(),
                    t.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
                ));
            }
        }
    }
    let (h, v) = found.unwrap_or_else(|| panic!("no thermo line for step {step} in the log"));
    // LIGGGHTS heads the column of c_pv[1] as `pv[1]`.
    let get = |name: &str| -> f64 {
        let short = name.trim_start_matches("c_");
        let i = h
            .iter()
            .position(|x| x == name || x == short)
            .unwrap_or_else(|| panic!("no {name} in {h:?}"));
        v[i].parse().unwrap()
    };
    serde_json::json!({
        "pxx": get("c_pv[1]"), "pyy": get("c_pv[2]"), "pzz": get("c_pv[3]"),
        "pxy": get("c_pv[4]"), "pxz": get("c_pv[5]"), "pyz": get("c_pv[6]"),
    })
}

#[test]
fn live_liggghts_run_stress_is_its_pressure_tensor() {
    let Some(liggghts) = engine(&["liggghts"]) else {
        return;
    };
    let dir = tempdir("engine_live_liggghts");
    std::fs::write(dir.join("in.live"), LIVE_SCENE).unwrap();
    let o = Command::new(liggghts)
        .args(["-in", "in.live", "-echo", "none", "-log", "log.live"])
        .current_dir(&dir)
        .output()
        .expect("liggghts runs");
    let log = std::fs::read_to_string(dir.join("log.live")).unwrap_or_default();
    assert!(
        o.status.success(),
        "liggghts failed: {}",
        &log[log.len().saturating_sub(2000)..]
    );
    let p = thermo_pressure(&log, 400);
    let (row, json) = average_row(
        &[
            dir.join("dump.particles").to_str().unwrap(),
            "--contacts",
            dir.join("dump.contacts").to_str().unwrap(),
            "--input-script",
            dir.join("in.live").to_str().unwrap(),
            "--bins",
            "1",
        ],
        &dir.join("out"),
    );
    assert_eq!(json["snapshots_used"], 1);
    assert!(
        p["pxx"].as_f64().unwrap() > 0.0,
        "the packing is compressed: {p}"
    );
    check_stress(&row, &p, "live LIGGGHTS");
}

#[test]
fn liggghts_2d_with_walls_pairs_give_the_pressure_tensor_and_walls_add_their_contacts() {
    let dir = repo().join("fixtures/liggghts/wall2d");
    let p = dir.join("dump.particles");
    let c = dir.join("dump.contacts");
    let w = dir.join("dump.walls");
    let snaps = fixture_snapshots("liggghts/wall2d");
    let snap = &snaps[0];
    let ts = snap["timestep"].as_u64().unwrap().to_string();
    // Disks resting on the bottom wall overlap it, so part of them lies below y = 0, outside
    // the box: slices would weigh them less than 1. Centre weights count every disk whole.
    let base = [
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--liggghts-keywords",
        LIGGGHTS_KEYWORDS,
        "--weight",
        "center",
        "--bins",
        "1",
        "--dt",
        "1",
        "--t-min",
        &ts,
        "--t-max",
        &ts,
    ];
    // The engine's virial holds the particle pairs only (walls are fixes without virial);
    // its 2D pressure is per unit height, as granavg's σ with the default --height 1.
    let (row, json) = average_row(&base, &tempdir("engine_fixture_wall2d_pairs"));
    assert_eq!(json["dimension"], 2);
    let pt = &snap["pressure_tensor"];
    let scale = pt["pyy"].as_f64().unwrap().abs();
    for (col, key) in [
        ("sigma_xx", "pxx"),
        ("sigma_yy", "pyy"),
        ("sigma_yx", "pxy"),
    ] {
        let (got, want) = (row[col].as_f64().unwrap(), pt[key].as_f64().unwrap());
        assert!(
            (got - want).abs() <= 1e-11 * scale,
            "{col} = {got}, engine {key} = {want}"
        );
    }
    assert!(row.get("sigma_zz").is_none(), "2D has no z columns");
    let pairs = snap["n_contacts"].as_f64().unwrap();
    assert!((row["contacts"].as_f64().unwrap() - 2.0 * pairs).abs() < 1e-9);
    // With the wall file, every wall contact counts once more, for its particle only.
    let wall_rows = std::fs::read_to_string(&w)
        .unwrap()
        .split("ITEM: TIMESTEP")
        .find(|b| b.lines().nth(1).map(str::trim) == Some(ts.as_str()))
        .map(|b| b.lines().nth(3).unwrap().trim().parse::<f64>().unwrap())
        .unwrap();
    let mut with_walls: Vec<&str> = base.to_vec();
    with_walls.extend_from_slice(&["--walls", w.to_str().unwrap()]);
    let (row_w, _) = average_row(&with_walls, &tempdir("engine_fixture_wall2d_walls"));
    assert!((row_w["contacts"].as_f64().unwrap() - (2.0 * pairs + wall_rows)).abs() < 1e-9);
    // The bottom wall pushes up: the wall contacts add compression along y.
    assert!(row_w["sigma_yy"].as_f64().unwrap() > row["sigma_yy"].as_f64().unwrap());
}

#[test]
fn rings_end_to_end_write_vtu_and_plots() {
    let dir = repo().join("fixtures/liggghts/periodic3d");
    let out = tempdir("engine_cli_rings");
    let (row, json) = average_row(
        &[
            dir.join("dump.particles").to_str().unwrap(),
            "--contacts",
            dir.join("dump.contacts").to_str().unwrap(),
            "--liggghts-keywords",
            LIGGGHTS_KEYWORDS,
            "--geometry",
            "cylindrical",
            "--center",
            "0.00375,0.00375",
            "--r-max",
            "0.00375",
            "--bins",
            "3",
            "--weight",
            "exact",
            "--plots",
            "--threads",
            "2",
        ],
        &out,
    );
    assert_eq!(json["snapshots_used"], 3);
    assert_eq!(json["rows"].as_array().unwrap().len(), 3);
    assert!(row["r_lo"].as_f64().is_some() && row["sigma_rphi"].as_f64().is_some());
    assert_eq!(json["columns"]["sigma_rr"]["unit"], "Pa");
    assert!(out.join("fields.vtu").is_file() && out.join("fields.csv").is_file());
    assert!(out.join("plots/nu.svg").is_file());
    let vtk = vtkio::Vtk::import(out.join("fields.vtu")).unwrap();
    assert!(matches!(
        vtk.data,
        vtkio::model::DataSet::UnstructuredGrid { .. }
    ));
    // One thread gives the same bytes.
    let out1 = tempdir("engine_cli_rings_1");
    let args1 = [
        dir.join("dump.particles").to_str().unwrap().to_string(),
        "--contacts".into(),
        dir.join("dump.contacts").to_str().unwrap().to_string(),
        "--liggghts-keywords".into(),
        LIGGGHTS_KEYWORDS.into(),
        "--geometry".into(),
        "cylindrical".into(),
        "--center".into(),
        "0.00375,0.00375".into(),
        "--r-max".into(),
        "0.00375".into(),
        "--bins".into(),
        "3".into(),
        "--weight".into(),
        "exact".into(),
        "--threads".into(),
        "1".into(),
    ];
    let refs: Vec<&str> = args1.iter().map(String::as_str).collect();
    average_row(&refs, &out1);
    assert_eq!(
        std::fs::read(out.join("fields.csv")).unwrap(),
        std::fs::read(out1.join("fields.csv")).unwrap()
    );
}

#[test]
fn a_failed_run_leaves_no_complete_looking_output() {
    let out = tempdir("engine_cli_failure");
    std::fs::write(out.join("fields.json"), "{}").unwrap();
    let bad = out.join("dump.bad");
    std::fs::write(&bad, "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z radius\n1 0.5 0.5 0.5 0.1\n").unwrap();
    let err = crate::support::one_error_line(&[
        "average",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(err.contains("dump.bad"), "{err}");
    assert!(!out.join("fields.json").exists() && !out.join("fields.csv").exists());
    // The earlier fields.json was moved aside and deleted, not left under a hidden name.
    assert_eq!(names_in(&out), ["dump.bad"]);
}

/// `--series` writes series.csv as the snapshots go: a run that fails at a later snapshot
/// leaves neither it nor its temporary name, and a later run without `--series` removes the
/// series.csv of an earlier one, which would otherwise seem to belong to it.
#[test]
fn a_series_goes_with_its_run() {
    let out = tempdir("engine_cli_series_failure");
    let snap = |step: u64, x: &str| {
        format!("ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id x y z radius\n1 {x} 0.5 0.5 0.1\n")
    };
    let dump = out.join("dump.all");
    std::fs::write(&dump, snap(0, "0.5") + &snap(100, "0.5x")).unwrap();
    let err = crate::support::one_error_line(&[
        "average",
        dump.to_str().unwrap(),
        "--series",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(err.contains("dump.all") && err.contains("0.5x"), "{err}");
    assert_eq!(names_in(&out), ["dump.all"]);

    std::fs::write(&dump, snap(0, "0.5") + &snap(100, "0.25")).unwrap();
    let args = |series: bool| {
        let mut a = vec![
            "average",
            dump.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend(["--quiet", "--bins", "2,1,1", "--weight", "center"]);
        if series {
            a.push("--series");
        }
        crate::support::run(&a)
    };
    assert!(args(true).status.success());
    let series = crate::support::series_csv(&out);
    // The sphere in cell 1, then in cell 0: ν = V_p / (1/2) where it is.
    let vp = 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
    let nu: Vec<f64> = series.iter().map(|r| r["nu"]).collect();
    assert_eq!(nu.len(), 4);
    for (got, want) in nu.iter().zip([0.0, 2.0 * vp, 2.0 * vp, 0.0]) {
        assert!((got - want).abs() <= 1e-15, "{nu:?}");
    }
    assert!(args(false).status.success());
    assert_eq!(
        names_in(&out),
        ["dump.all", "fields.csv", "fields.json", "fields.vtr"]
    );
}

/// The names in `dir`, sorted.
fn names_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

#[test]
fn a_folder_in_the_way_of_an_output_is_one_error_before_any_work() {
    let out = tempdir("engine_cli_folder_in_the_way");
    std::fs::create_dir_all(out.join("fields.vtr")).unwrap();
    std::fs::write(out.join("fields.csv"), "old").unwrap();
    let err = crate::support::one_error_line(&[
        "average",
        "no-such-dump",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(err.contains("fields.vtr: cannot replace it"), "{err}");
    // The earlier fields.csv, moved aside before the folder was met, is gone all the same.
    assert_eq!(names_in(&out), ["fields.vtr"]);
}

#[test]
fn a_moving_box_is_warned_about() {
    use granavg::model::{Dimension, SimBox, Snapshot, Vector};
    use granavg_readers::lammps::DumpWriter;
    let dir = tempdir("engine_cli_moving_box");
    let path = dir.join("dump.moving");
    let mut w = DumpWriter::new(std::fs::File::create(&path).unwrap());
    for (step, l) in [(0u64, 1.0), (100, 1.1)] {
        let mut s = Snapshot {
            timestep: step,
            dimension: Dimension::Three,
            sim_box: SimBox::orthogonal(Vector::zeros(), Vector::repeat(l), [true; 3]),
            ..Snapshot::default()
        };
        s.particles.id.push(1);
        s.particles.position.push(Vector::repeat(0.5));
        s.particles.radius.start().push(0.1);
        s.particles.mass.start().push(1.0);
        s.particles
            .velocity
            .start()
            .push(Vector::new(0.1, 0.2, 0.3));
        w.write(&s).unwrap();
    }
    w.finish().unwrap();
    let (row, json) = average_row(&[path.to_str().unwrap(), "--bins", "1"], &dir.join("out"));
    assert_eq!(json["snapshots_used"], 2);
    let warnings: Vec<&str> = json["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("box changes") && w.contains("TIMESTEP 100")),
        "{warnings:?}"
    );
    // Without contact files the contact fields are NaN (null), with a warning.
    assert!(row["sigma_xx"].is_null());
    assert!(
        warnings
            .iter()
            .any(|w| w.starts_with("no contact file was given (--contacts)")),
        "{warnings:?}"
    );
    assert_eq!(row["v_x"].as_f64().unwrap(), 0.1);
}
