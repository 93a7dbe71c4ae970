//! Open, changing scenes from a real engine: LIGGGHTS' silo of `fixtures/liggghts/silo/`,
//! filled by `fix insert/pack` while it discharges through its outlet out of an `f f f` box
//! (the particle count rises and falls, ids have gaps, the first snapshots hold no contact),
//! in two `run`s appending to the same dumps, with mesh walls. Every number is compared with
//! the engine's own thermo output in `expected.json` or with a sum written out here.

use crate::support::{average_fields, num, repo, tempdir, warnings, CsvRow};
use std::f64::consts::PI;
use std::path::PathBuf;

/// The warning about particles outside the averaging volumes, if fields.json has one.
fn outside_warning(json: &serde_json::Value) -> Option<String> {
    warnings(json)
        .into_iter()
        .find(|w| w.contains("outside the averaging volumes"))
}

fn silo() -> PathBuf {
    repo().join("fixtures/liggghts/silo")
}

fn expected() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(silo().join("expected.json")).unwrap()).unwrap()
}

fn file(name: &str) -> String {
    silo().join(name).to_string_lossy().into_owned()
}

/// A region holding every particle of every snapshot: the box, reaching 2 cm lower (lost
/// particles leave through z = −0.03 and are gone by the next step).
const ENCLOSING: &str = "-0.03,0.03,-0.03,0.03,-0.05,0.15";
const ENCLOSING_VOLUME: f64 = 0.06 * 0.06 * 0.2;

/// σ_ab V (granavg, one volume of measure `v`) = P_ba V_box (the engine's virial pressure of
/// snapshot `s` times its box volume), to 1e-14 of the largest component.
fn assert_virial_volume(row: &CsvRow, v: f64, s: &serde_json::Value, t: u64) {
    let p: Vec<f64> = s["pressure_virial"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    let vol = num(&s["volume"]);
    let scale = p.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300) * vol;
    for (k, name) in [
        "sigma_xx", "sigma_yy", "sigma_zz", "sigma_yx", "sigma_zx", "sigma_zy",
    ]
    .iter()
    .enumerate()
    {
        let d = (row[*name] * v - p[k] * vol).abs();
        assert!(
            d < 1e-14 * scale + 1e-300,
            "t {t}: {name} {} vs {}",
            row[*name] * v,
            p[k] * vol
        );
    }
}

/// The one row of `average --bins 1` over the snapshot(s) of TIMESTEPs `t0..=t1`.
fn whole(extra: &[&str], t0: u64, t1: u64, name: &str) -> (CsvRow, serde_json::Value) {
    let (t0, t1) = (t0.to_string(), t1.to_string());
    let mut args = vec![
        file("dump.particles"),
        "--contacts".into(),
        file("dump.contacts"),
        "--bins".into(),
        "1".into(),
        "--dt".into(),
        "1".into(),
        "--t-min".into(),
        t0,
        "--t-max".into(),
        t1,
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (rows, json) = average_fields(&args, &tempdir(name));
    assert_eq!(rows.len(), 1);
    (rows.into_iter().next().unwrap(), json)
}

/// The rows of a LIGGGHTS `dump local` by TIMESTEP.
fn local_rows(path: &str) -> Vec<(u64, Vec<Vec<f64>>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let mut out = Vec::new();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let t = lines.next().unwrap().trim().parse().unwrap();
            lines.next();
            let n: usize = lines.next().unwrap().trim().parse().unwrap();
            for _ in 0..4 {
                lines.next(); // BOX BOUNDS and its three lines
            }
            let head = lines.next().unwrap();
            assert!(head.starts_with("ITEM: ENTRIES"), "{head}");
            let rows = (0..n)
                .map(|_| {
                    let l = lines.next().unwrap();
                    l.split_whitespace().map(|x| x.parse().unwrap()).collect()
                })
                .collect();
            out.push((t, rows));
        }
    }
    out
}

#[test]
fn silo_filling_and_discharging_matches_the_engine_at_every_snapshot_and_on_average() {
    let e = expected();
    let snaps = e["snapshots"].as_array().unwrap();
    assert_eq!(snaps.len(), 10);
    let v = ENCLOSING_VOLUME;
    let vp = 4.0 / 3.0 * PI * 0.002f64.powi(3);
    let (mut mass_sum, mut ke_sum) = (0.0, 0.0);
    let mut counts = Vec::new();
    for s in snaps {
        let t = s["timestep"].as_u64().unwrap();
        let (row, json) = whole(&["--box", ENCLOSING], t, t, &format!("silo-{t}"));
        let atoms = s["atoms"].as_u64().unwrap() as f64;
        counts.push(atoms as u64);
        let (mass, ke) = (num(&s["mass"]), num(&s["ke"]));
        mass_sum += mass;
        ke_sum += ke;
        // every particle counted once, wherever it is: N, Σm and Σ½mv² are the engine's
        assert!(
            (row["nu"] * v / vp - atoms).abs() < 1e-12 * atoms.max(1.0),
            "t {t}: N"
        );
        if atoms == 0.0 {
            assert_eq!(row["nu"], 0.0);
            continue;
        }
        assert!(
            (row["rho"] * v - mass).abs() < 1e-14 * mass,
            "t {t}: mass {} vs {mass}",
            row["rho"] * v
        );
        assert!(
            (row["ekin"] * v - ke).abs() < 1e-14 * ke,
            "t {t}: ke {} vs {ke}",
            row["ekin"] * v
        );
        // σ_ab V = P_ba V_box (pair contacts only; the engine's virial leaves the walls out)
        assert_virial_volume(&row, v, s, t);
        assert!(
            outside_warning(&json).is_none(),
            "t {t}: {:?}",
            warnings(&json)
        );
    }
    // the scene really changes: filling, discharging, zero particles and zero contacts
    assert_eq!(counts, [0, 110, 217, 208, 301, 405, 383, 456, 544, 503]);
    // the time average over snapshots of different counts is the mean of the engine's totals
    let n = snaps.len() as f64;
    let (row, _) = whole(&["--box", ENCLOSING], 0, 36000, "silo-all");
    assert!((row["rho"] * v - mass_sum / n).abs() < 1e-14 * mass_sum / n);
    assert!((row["ekin"] * v - ke_sum / n).abs() < 1e-14 * ke_sum / n);
}

#[test]
fn particles_outside_the_averaging_region_are_warned_about_with_their_share() {
    // The dump's own box ends at z = −0.03, where discharged particles fall out of it: the
    // part of a particle below counts in no cell. Per snapshot that part is the engine's mass
    // minus granavg's (all particles have one radius, so volume and mass shares agree).
    let e = expected();
    let v_box = 0.06 * 0.06 * 0.18;
    let mut worst = (0.0, 0);
    let mut with_loss = Vec::new();
    let (mut lost, mut total) = (0.0, 0.0);
    for s in e["snapshots"].as_array().unwrap() {
        let t = s["timestep"].as_u64().unwrap();
        let mass = num(&s["mass"]);
        if mass == 0.0 {
            continue;
        }
        let (row, json) = whole(&[], t, t, &format!("silo-box-{t}"));
        let share = (mass - row["rho"] * v_box) / mass;
        let said = outside_warning(&json).is_some();
        assert_eq!(
            said,
            share > 1e-12,
            "t {t}: share {share}, {:?}",
            warnings(&json)
        );
        if said {
            with_loss.push(t);
        }
        if share > worst.0 {
            worst = (share, t);
        }
        lost += share * mass;
        total += mass;
    }
    assert_eq!(with_loss, [20000, 28000, 32000, 36000]);
    let (_, json) = whole(&[], 0, 36000, "silo-box-all");
    let w = outside_warning(&json).expect("the outside-volumes warning");
    let expect = format!(
        "particles lie outside the averaging volumes in 4 of 10 snapshots (first at TIMESTEP 20000): {:.3e} of the particle volume over all snapshots used, at most {:.3e} at TIMESTEP {} (",
        lost / total, worst.0, worst.1
    );
    assert!(w.starts_with(&expect), "{w}\nexpected: {expect}");
}

#[test]
fn silo_mesh_walls_balance_the_engines_wall_force_and_add_their_stress() {
    // Σ of the wall rows per mesh is minus the engine's force on that mesh (mesh/surface/stress)
    let e = expected();
    let snaps = e["snapshots"].as_array().unwrap();
    let walls = local_rows(&file("dump.walls"));
    assert_eq!(walls.len(), snaps.len());
    let mut wall_sigma = [[0.0; 3]; 3];
    for ((t, rows), s) in walls.iter().zip(snaps) {
        assert_eq!(*t, s["timestep"].as_u64().unwrap());
        for (mesh, key) in [(0.0, "force_on_sides"), (1.0, "force_on_bottom")] {
            let f: Vec<f64> = s[key].as_array().unwrap().iter().map(num).collect();
            for a in 0..3 {
                let sum: f64 = rows
                    .iter()
                    .filter(|r| r[12] == mesh)
                    .map(|r| r[15 + a])
                    .sum();
                assert!(
                    (sum + f[a]).abs() < 1e-12,
                    "t {t} {key}[{a}]: {sum} vs {}",
                    f[a]
                );
            }
        }
        // −Σ f_a (x_c − x_p)_b: x_c columns 1–3, the particle centre 4–6, the force 16–18
        for r in rows {
            for a in 0..3 {
                for b in 0..3 {
                    wall_sigma[a][b] -= r[15 + a] * (r[b] - r[3 + b]) / ENCLOSING_VOLUME;
                }
            }
        }
    }
    assert_eq!(walls.iter().map(|(_, r)| r.len()).sum::<usize>(), 87);
    let n = snaps.len() as f64;
    let (without, _) = whole(&["--box", ENCLOSING], 0, 36000, "silo-nowalls");
    let (with, _) = whole(
        &["--box", ENCLOSING, "--walls", &file("dump.walls")],
        0,
        36000,
        "silo-walls",
    );
    let scale = wall_sigma
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        / n;
    for (a, ca) in ["x", "y", "z"].iter().enumerate() {
        for (b, cb) in ["x", "y", "z"].iter().enumerate() {
            let name = format!("sigma_{ca}{cb}");
            let d = with[&name] - without[&name];
            let want = wall_sigma[a][b] / n;
            assert!((d - want).abs() < 1e-12 * scale, "{name}: {d} vs {want}");
        }
    }
    // the wall's share is not small: the bottom carries the packing's weight
    assert!(wall_sigma[2][2] / n > 0.1 * with["sigma_zz"]);
}

#[test]
fn a_restart_appended_to_the_dump_repeats_its_timestep_and_is_refused_not_counted_twice() {
    // `read_restart` + `dump_modify append yes` writes the restart's step again (LAMMPS 29 Sep
    // 2021 did so at step 16000 of a `fix pour` scene): here the silo's last snapshot, 36000,
    // is appended once more, as such a continuation would.
    let dir = tempdir("silo-restart");
    let text = std::fs::read_to_string(silo().join("dump.particles")).unwrap();
    let at = text.rfind("ITEM: TIMESTEP").unwrap();
    let line = text[..at].lines().count() + 1 + text[at..].lines().count();
    let path = dir.join("dump.particles");
    std::fs::write(&path, format!("{text}{}", &text[at..])).unwrap();
    let p = path.to_string_lossy().into_owned();
    let err = crate::support::one_error_line(&[
        "average",
        &p,
        "--quiet",
        "--out",
        &dir.join("out").to_string_lossy(),
    ]);
    assert_eq!(
        err,
        format!("{p}:{line}: TIMESTEP 36000 appears twice (before in {p}): a run continued from a restart with `dump_modify append yes` writes its first step again; remove one of the two snapshots (granavg does not count a TIMESTEP twice, nor choose between them)")
    );
    assert!(!dir.join("out/fields.csv").exists());
}

fn pour(name: &str) -> String {
    repo()
        .join("fixtures/lammps/pour-shrinkwrap")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// The one row of `average --bins 1` over the LAMMPS pour between TIMESTEPs `t0` and `t1`.
fn pour_whole(extra: &[&str], t0: u64, t1: u64, name: &str) -> (CsvRow, serde_json::Value) {
    let (t0, t1) = (t0.to_string(), t1.to_string());
    let (p, c, s) = (
        pour("dump.particles"),
        pour("dump.contacts"),
        pour("in.pour"),
    );
    let mut args = vec![
        p.as_str(),
        "--contacts",
        &c,
        "--input-script",
        &s,
        "--bins",
        "1",
        "--dt",
        "1",
        "--t-min",
        &t0,
        "--t-max",
        &t1,
    ];
    args.extend_from_slice(extra);
    let (rows, json) = average_fields(&args, &tempdir(name));
    (rows.into_iter().next().unwrap(), json)
}

#[test]
fn a_shrink_wrapped_lammps_box_matches_the_engine_and_its_own_box_cuts_particles_with_a_warning() {
    // `boundary s s s`: the box of every snapshot is wrapped around the particle centres, so
    // its volume changes at every snapshot and the outer particles stick half out of it.
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(pour("expected.json")).unwrap()).unwrap();
    let snaps = e["snapshots"].as_array().unwrap();
    let v = 0.07 * 0.07 * 0.14;
    let vp = 4.0 / 3.0 * PI * 0.002f64.powi(3);
    let volumes: Vec<f64> = snaps.iter().map(|s| num(&s["volume"])).collect();
    assert!(volumes.windows(2).all(|w| w[0] != w[1]), "{volumes:?}");
    for s in &snaps[1..] {
        let t = s["timestep"].as_u64().unwrap();
        let box_ = ["--box", "-0.035,0.035,-0.035,0.035,-0.01,0.13"];
        let (row, json) = pour_whole(&box_, t, t, &format!("pour-{t}"));
        assert!(
            (row["nu"] * v / vp - 150.0).abs() < 1e-12 * 150.0,
            "t {t}: N"
        );
        let (mass, ke) = (num(&s["mass"]), num(&s["ke"]));
        assert!((row["rho"] * v - mass).abs() < 1e-14 * mass, "t {t}: mass");
        assert!((row["ekin"] * v - ke).abs() < 1e-14 * ke, "t {t}: ke");
        // σ_ab V = P_ba V_box(t): the engine's virial pressure over its own shrink-wrapped box
        assert_virial_volume(&row, v, s, t);
        assert!(outside_warning(&json).is_none());
    }
    // The default region is the first snapshot's box: from TIMESTEP 4000 on, that box is
    // wrapped around the centres and later ones grow past it. Every particle has the mass
    // m = ρ V_p, so the share of particle volume outside, over the 7 snapshots, is
    // 1 − ρ̄ V_4000 / (150 m) with ρ̄ granavg's mean density over the cells of the 4000 box.
    let b = snaps[2]["box"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect::<Vec<_>>();
    assert_eq!(snaps[2]["timestep"], 4000);
    let v4000 = (b[1] - b[0]) * (b[3] - b[2]) * (b[5] - b[4]);
    let (row, json) = pour_whole(&[], 4000, 16000, "pour-own-box");
    let share = 1.0 - row["rho"] * v4000 / num(&snaps[2]["mass"]);
    assert!(share > 0.1, "{share}");
    let w = outside_warning(&json).expect("the outside-volumes warning");
    let expect = format!(
        "particles lie outside the averaging volumes in 7 of 7 snapshots (first at TIMESTEP 4000): {share:.3e} of the particle volume over all snapshots used"
    );
    assert!(w.starts_with(&expect), "{w}\nexpected: {expect}");
}

#[test]
fn info_says_when_a_timestep_appears_twice() {
    let dir = tempdir("silo-restart-info");
    let text = std::fs::read_to_string(silo().join("dump.particles")).unwrap();
    let at = text.rfind("ITEM: TIMESTEP").unwrap();
    let path = dir.join("dump.particles");
    std::fs::write(&path, format!("{text}{}", &text[at..])).unwrap();
    let p = path.to_string_lossy().into_owned();
    let out = crate::support::run(&["info", &p]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.trim_end(),
        format!("warning: {p}: TIMESTEP 36000 appears twice (snapshots 10 and 11): `average` refuses this; remove one of the two snapshots")
    );
    // and the file as written by the engine has no such warning
    let out = crate::support::run(&["info", &file("dump.particles")]);
    assert!(out.status.success() && out.stderr.is_empty());
}

/// A region the user chose (`--box`, or rings) leaves out what it leaves out: no warning
/// there, where the snapshot's own box at the same TIMESTEP warns (the test above).
#[test]
fn a_chosen_region_is_not_warned_about() {
    // The lower half of the silo's box only: most particles lie above it.
    let (_, json) = whole(
        &["--box", "-0.03,0.03,-0.03,0.03,-0.03,0.06"],
        36000,
        36000,
        "silo-chosen-box",
    );
    assert!(outside_warning(&json).is_none(), "{:?}", warnings(&json));
    let (_, json) = whole(&[], 36000, 36000, "silo-own-box-36000");
    assert!(outside_warning(&json).is_some());
}

/// LAMMPS `boundary p p fs`: 300 spheres (d = 2 mm) poured by `fix pour` onto a `wall/gran`
/// floor in a box periodic in x and y (`fixtures/lammps/pour-ppfs/`, three snapshots of the
/// settling bed, whose shrink-wrapped top falls from 8.10 to 6.38 mm). The z cells stay
/// fixed in space at the first snapshot's extent while nothing periodic changes: ν of six z
/// slabs with `--weight center` is, per snapshot, the volume of the spheres whose centre is
/// in the slab over the slab's measure, averaged over the snapshots, all from the dump's
/// rows here. (Cells that followed the top gave 0.1987 for 0.5014 in the second slab and ν
/// = 0.10 in the top one, above the bed of the later snapshots: an acceptance probe.)
#[test]
fn a_pour_into_a_periodic_box_with_a_shrink_wrapped_top_keeps_its_z_slabs_in_space() {
    let dir = repo().join("fixtures/lammps/pour-ppfs");
    let dump = dir.join("dump.particles");
    let text = std::fs::read_to_string(&dump).unwrap();
    // Per snapshot: its box (lo, hi) and its rows (x, y, z, r).
    type Bounds = ([f64; 3], [f64; 3]);
    let mut snaps: Vec<(Bounds, Vec<[f64; 4]>)> = Vec::new();
    let lines: Vec<&str> = text.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        assert_eq!(lines[i], "ITEM: TIMESTEP");
        let n: usize = lines[i + 3].parse().unwrap();
        assert_eq!(lines[i + 4], "ITEM: BOX BOUNDS pp pp fs");
        let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
        for k in 0..3 {
            let b: Vec<f64> = lines[i + 5 + k]
                .split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect();
            (lo[k], hi[k]) = (b[0], b[1]);
        }
        assert!(lines[i + 8]
            .starts_with("ITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius mass"));
        let rows = lines[i + 9..i + 9 + n]
            .iter()
            .map(|l| {
                let v: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
                [v[2], v[3], v[4], v[11]]
            })
            .collect();
        snaps.push(((lo, hi), rows));
        i += 9 + n;
    }
    assert_eq!(snaps.len(), 3);
    let (lo0, hi0) = snaps[0].0;
    assert!(snaps[2].0 .1[2] < 0.8 * hi0[2], "the top falls");
    let dz = (hi0[2] - lo0[2]) / 6.0;
    let measure = (hi0[0] - lo0[0]) * (hi0[1] - lo0[1]) * dz;
    let mut want = [0.0; 6];
    for (_, rows) in &snaps {
        for [_, _, z, r] in rows {
            let k = ((z - lo0[2]) / dz).floor();
            if (0.0..6.0).contains(&k) {
                want[k as usize] += 4.0 / 3.0 * PI * r * r * r / measure / 3.0;
            }
        }
    }
    let d = tempdir("pour-ppfs");
    let dump = dump.to_string_lossy().into_owned();
    let (rows, json) = average_fields(
        &[&dump, "--bins", "1,1,6", "--weight", "center"],
        &d.join("o"),
    );
    let got: Vec<f64> = rows.iter().map(|r| r["nu"]).collect();
    for k in 0..6 {
        assert!(
            (got[k] - want[k]).abs() <= 1e-12,
            "slab {k}: nu {} vs {} by hand ({got:?} vs {want:?})",
            got[k],
            want[k]
        );
    }
    // The bed's top slab is nearly empty (the probe's hand value 0.0026; followed: 0.0999).
    assert!(got[5] < 0.01, "{got:?}");
    let w = warnings(&json);
    assert!(
        w.iter().any(|w| w.starts_with(
            "the box changes (first at TIMESTEP 13500): the volumes stay fixed in space"
        )),
        "{w:?}"
    );
}
