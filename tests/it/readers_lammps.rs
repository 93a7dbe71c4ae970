//! The LAMMPS-family readers against files the engines wrote (fixtures/), checked against
//! the engines' own numbers (expected.json: pressure tensors, counts, wall forces).

use crate::support::repo;
use granavg_model::{Dimension, Matrix, Snapshot};
use granavg_readers::{open_contacts, open_particles, InputScript, ReadOptions, SnapshotStream};
use std::path::{Path, PathBuf};

fn fixture(rel: &str) -> PathBuf {
    repo().join("fixtures").join(rel)
}

fn s(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

fn expected(dir: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(fixture(dir).join("expected.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// P_ab = (1/V) Σ_c (x1 − x2)_a F1_b, the virial LAMMPS and LIGGGHTS print.
fn virial(snap: &Snapshot, volume: f64) -> Matrix {
    let c = &snap.contacts;
    let b = c.branch.get().expect("branch vectors");
    let mut p = Matrix::zeros();
    for (i, l) in b.iter().enumerate() {
        p += l * c.total_force(i).expect("force").transpose();
    }
    p / volume
}

fn assert_pressure(p: &Matrix, want: &serde_json::Value, what: &str) {
    let get = |k: &str| want[k].as_f64().unwrap();
    let pairs = [
        ("pxx", 0, 0),
        ("pyy", 1, 1),
        ("pzz", 2, 2),
        ("pxy", 0, 1),
        ("pxz", 0, 2),
        ("pyz", 1, 2),
    ];
    let scale = pairs
        .iter()
        .map(|(k, _, _)| get(k).abs())
        .fold(0.0, f64::max);
    for (k, a, b) in pairs {
        // The files carry 17 digits: the sums agree to rounding.
        assert!(
            (p[(a, b)] - get(k)).abs() <= 1e-10 * scale,
            "{what}: {k} = {} from the files, {} from the engine",
            p[(a, b)],
            get(k)
        );
    }
}

fn stream(
    particles: &[PathBuf],
    contacts: &[PathBuf],
    walls: &[PathBuf],
    opts: &ReadOptions,
) -> SnapshotStream {
    let pats = |v: &[PathBuf]| v.iter().map(|p| s(p)).collect::<Vec<_>>();
    let p = open_particles(&pats(particles), opts).unwrap();
    let c = (!contacts.is_empty()).then(|| open_contacts(&pats(contacts), opts, false).unwrap());
    let w = (!walls.is_empty()).then(|| open_contacts(&pats(walls), opts, true).unwrap());
    SnapshotStream::new(p, c, w, false)
}

/// Reads every snapshot and checks counts and the virial against expected.json.
fn check_against_engine(
    dir: &str,
    particles: &[PathBuf],
    contacts: &[PathBuf],
    opts: &ReadOptions,
) -> usize {
    let want = expected(dir);
    let snaps = want["snapshots"].as_array().unwrap();
    let mut st = stream(particles, contacts, &[], opts);
    let mut snap = Snapshot::default();
    let mut k = 0;
    let mut last = None;
    while st.next(&mut snap).unwrap() {
        assert!(last < Some(snap.timestep), "snapshots in TIMESTEP order");
        last = Some(snap.timestep);
        let w = snaps
            .iter()
            .find(|w| w["timestep"].as_u64() == Some(snap.timestep))
            .expect("a snapshot the engine logged");
        assert_eq!(snap.particles.len() as u64, w["n_atoms"].as_u64().unwrap());
        assert_eq!(
            snap.contacts.len() as u64,
            w["n_contacts"].as_u64().unwrap()
        );
        assert!(snap.has_contacts);
        let v = w["volume"].as_f64().unwrap();
        assert!((snap.sim_box.measure(snap.dimension) - v).abs() < 1e-12 * v);
        assert_pressure(
            &virial(&snap, v),
            &w["pressure_tensor"],
            &format!("{dir} TIMESTEP {}", snap.timestep),
        );
        k += 1;
    }
    k
}

#[test]
fn lammps_pair_local_via_input_script_gives_the_engines_pressure() {
    for dir in ["lammps/periodic3d", "lammps/triclinic"] {
        let d = fixture(dir);
        let script = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.file_name().unwrap().to_string_lossy().starts_with("in."))
            .unwrap();
        let opts = ReadOptions {
            input_script: Some(InputScript::read(&script).unwrap()),
            ..Default::default()
        };
        let n = check_against_engine(
            dir,
            &[d.join("dump.particles")],
            &[d.join("dump.contacts")],
            &opts,
        );
        assert_eq!(n, expected(dir)["snapshots"].as_array().unwrap().len());
    }
}

#[test]
fn lammps_branch_column_is_the_minimum_image_of_the_positions() {
    // The file's p10-p12 against x1 - x2 of the particle dump (unwrapped with ix iy iz),
    // reduced by minimum image: both sources must agree, in the tilted box too.
    for dir in ["lammps/periodic3d", "lammps/triclinic"] {
        let d = fixture(dir);
        let script = d.join(if dir.ends_with("triclinic") {
            "in.triclinic"
        } else {
            "in.periodic3d"
        });
        let opts = ReadOptions {
            input_script: Some(InputScript::read(&script).unwrap()),
            ..Default::default()
        };
        let mut st = stream(
            &[d.join("dump.particles")],
            &[d.join("dump.contacts")],
            &[],
            &opts,
        );
        let mut snap = Snapshot::default();
        assert!(st.next(&mut snap).unwrap());
        assert_eq!(snap.sim_box.is_triclinic(), dir.ends_with("triclinic"));
        let c = &snap.contacts;
        let b = c.branch.get().unwrap();
        let mut worst: f64 = 0.0;
        for ((&id1, partner), bi) in c.id1.iter().zip(&c.partner).zip(b) {
            let granavg_model::Partner::Particle(id2) = *partner else {
                panic!("pair/local rows are particle pairs")
            };
            let x1 = snap.particles.position[st.index().get(id1).unwrap()];
            let x2 = snap.particles.position[st.index().get(id2).unwrap()];
            worst = worst.max((snap.sim_box.minimum_image(&(x1 - x2)) - bi).norm());
        }
        assert!(worst < 1e-15, "{dir}: branch differs by {worst} m");
    }
}

#[test]
fn liggghts_pair_gran_local_by_keywords_script_or_inference() {
    let dir = "liggghts/periodic3d";
    let d = fixture(dir);
    let kw = ReadOptions {
        liggghts_keywords: Some("pos,vel,id,force,force_normal,force_tangential,torque,history,contactArea,delta,contactPoint".into()),
        ..Default::default()
    };
    let script = ReadOptions {
        input_script: Some(InputScript::read(d.join("in.periodic3d")).unwrap()),
        ..Default::default()
    };
    let inferred = ReadOptions::default();
    let all = expected(dir)["snapshots"].as_array().unwrap().len();
    for opts in [&kw, &script, &inferred] {
        let n = check_against_engine(
            dir,
            &[d.join("dump.particles")],
            &[d.join("dump.contacts")],
            opts,
        );
        assert_eq!(n, all);
    }
    // gzip and one-file-per-snapshot variants hold the same snapshots; the multi-file names
    // sort `1000` before `200` as text, so this also checks the TIMESTEP order.
    let n = check_against_engine(
        dir,
        &[d.join("gz/dump.particles.gz")],
        &[d.join("gz/dump.contacts.gz")],
        &kw,
    );
    assert_eq!(n, all);
    let n = check_against_engine(
        dir,
        &[d.join("multi/particles.*")],
        &[d.join("multi/contacts.*")],
        &kw,
    );
    assert_eq!(n, 2, "multi/ holds TIMESTEPs 200 and 1000");
}

#[test]
fn liggghts_2d_with_wall_contacts() {
    let dir = "liggghts/wall2d";
    let d = fixture(dir);
    let want = expected(dir);
    let opts = ReadOptions {
        input_script: Some(InputScript::read(d.join("in.wall2d")).unwrap()),
        ..Default::default()
    };
    let mut st = stream(
        &[d.join("dump.particles")],
        &[d.join("dump.contacts")],
        &[d.join("dump.walls")],
        &opts,
    );
    let mut snap = Snapshot::default();
    let mut k = 0;
    while st.next(&mut snap).unwrap() {
        let w = &want["snapshots"][k];
        assert_eq!(snap.timestep, w["timestep"].as_u64().unwrap());
        assert_eq!(snap.dimension, Dimension::Two, "every z and vz is 0");
        assert_eq!(snap.particles.len() as u64, w["n_atoms"].as_u64().unwrap());
        assert_eq!(
            snap.contacts.len() as u64,
            w["n_contacts"].as_u64().unwrap()
        );
        let area = w["volume"].as_f64().unwrap();
        assert!((snap.sim_box.measure(Dimension::Two) - area).abs() < 1e-12 * area);
        assert_pressure(&virial(&snap, area), &w["pressure_tensor"], "wall2d pairs");
        // The wall rows: force on the particle; the bottom mesh (index 0) feels minus their sum.
        let walls = &snap.walls;
        assert!(!walls.is_empty());
        let mut sum = granavg_model::Vector::zeros();
        for i in 0..walls.len() {
            assert_eq!(walls.partner[i], granavg_model::Partner::Wall(0));
            sum += walls.force.get().unwrap()[i];
        }
        let fb: Vec<f64> = w["wall_force_bottom"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        for a in 0..3 {
            assert!(
                (sum[a] + fb[a]).abs() <= 1e-9 * fb[1].abs(),
                "wall force {a}: {} vs {}",
                sum[a],
                fb[a]
            );
        }
        // The wall point is the contact point, and it lies on the plane y = 0.
        for cp in walls.contact_point.get().unwrap() {
            assert!(cp.y.abs() < 1e-12);
        }
        k += 1;
    }
    assert_eq!(k, want["snapshots"].as_array().unwrap().len());
}
