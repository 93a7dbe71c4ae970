//! The LAMMPS-family readers against files the engines wrote (fixtures/), checked against
//! the engines' own numbers (expected.json: pressure tensors, counts, wall forces).

use crate::support::{nums, repo};
use granavg_model::{Contacts, Dimension, Matrix, Snapshot, Vector};
use granavg_readers::lammps::PAIR_GRAN_LOCAL_KEYWORDS;
use granavg_readers::{
    open_contacts, open_particles, ContactField, ContactFields, InputScript, ReadOptions,
    SnapshotStream,
};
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

/// Options that take the contact layout from the LAMMPS input script (`in.*`) in `d`.
fn by_input_script(d: &Path) -> ReadOptions {
    let script = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.file_name().unwrap().to_string_lossy().starts_with("in."))
        .unwrap();
    ReadOptions {
        input_script: Some(InputScript::read(&script).unwrap()),
        ..Default::default()
    }
}

/// `dump.particles` + `dump.contacts` of fixture `dir` read with `opts`: every snapshot the
/// engine logged, each with the engine's pressure tensor.
fn check_every_snapshot(dir: &str, opts: &ReadOptions) {
    let d = fixture(dir);
    let all = expected(dir)["snapshots"].as_array().unwrap().len();
    let n = check_against_engine(
        dir,
        &[d.join("dump.particles")],
        &[d.join("dump.contacts")],
        opts,
    );
    assert_eq!(n, all);
}

#[test]
fn lammps_pair_local_via_input_script_gives_the_engines_pressure() {
    for dir in ["lammps/periodic3d", "lammps/triclinic"] {
        let d = fixture(dir);
        let opts = by_input_script(&d);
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
        liggghts_keywords: Some(every_keyword()),
        ..Default::default()
    };
    let script = ReadOptions {
        input_script: Some(InputScript::read(d.join("in.periodic3d")).unwrap()),
        ..Default::default()
    };
    let inferred = ReadOptions::default();
    for opts in [&kw, &script, &inferred] {
        check_every_snapshot(dir, opts);
    }
    let all = expected(dir)["snapshots"].as_array().unwrap().len();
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
        let fb = nums(&w["wall_force_bottom"]);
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

#[test]
fn lammps_triclinic_wrapped_scaled_and_unwrapped_coordinates_agree() {
    // One LAMMPS run (fixtures/lammps/reader-cases/in.coords) dumped as x + image flags, as
    // xs + image flags (both with ITEM: TIME, the first with ITEM: UNITS) and as xu with
    // diameter: the unwrapped positions must be the same particle by particle.
    use granavg_readers::lammps::DumpCustomReader;
    use granavg_readers::{ParticleReader, Source};
    let d = fixture("lammps/reader-cases");
    let open = |name: &str| {
        DumpCustomReader::new(Source::open(d.join(name)).unwrap(), &ReadOptions::default())
    };
    let (mut rx, mut rs, mut ru) = (open("dump.x"), open("dump.xs"), open("dump.xu"));
    let (mut a, mut b, mut c) = (
        Snapshot::default(),
        Snapshot::default(),
        Snapshot::default(),
    );
    let mut n = 0;
    let mut crossed = 0;
    while rx.next(&mut a).unwrap() {
        assert!(rs.next(&mut b).unwrap() && ru.next(&mut c).unwrap());
        assert_eq!(rx.header().units.as_deref(), Some("si"));
        assert_eq!(
            (a.timestep, b.timestep, c.timestep),
            (n * 100, n * 100, n * 100)
        );
        // ITEM: TIME is timestep * dt (dt = 1e-5 s); dump.xu has no TIME item.
        assert!((a.time.unwrap() - n as f64 * 1e-3).abs() < 1e-15);
        assert_eq!(a.time, b.time);
        assert_eq!(c.time, None);
        // The box from the bounding box: prism 0 0.01 ... with tilts 0.003 -0.002 0.001.
        let bx = &a.sim_box;
        assert_eq!(bx.tilt, [0.003, -0.002, 0.001]);
        for k in 0..3 {
            assert!(
                bx.lo[k].abs() < 1e-17 && (bx.hi[k] - 0.01).abs() < 1e-17,
                "{bx:?}"
            );
        }
        assert_eq!(bx.periodic(), [true; 3]);
        assert_eq!(a.particles.len(), 12);
        for i in 0..12 {
            assert_eq!(a.particles.id[i], i as u64 + 1);
            for other in [&b, &c] {
                assert_eq!(other.particles.id[i], a.particles.id[i]);
                let dx = (other.particles.position[i] - a.particles.position[i]).norm();
                assert!(
                    dx < 1e-15,
                    "TIMESTEP {}: id {} differs by {dx} m",
                    a.timestep,
                    i + 1
                );
            }
            if a.particles.image.get().unwrap()[i] != [0, 0, 0] {
                crossed += 1;
            }
            assert_eq!(
                c.particles.radius.get().unwrap()[i],
                a.particles.radius.get().unwrap()[i]
            );
        }
        assert_eq!(a.dimension, Dimension::Three);
        n += 1;
    }
    assert_eq!(n, 4, "TIMESTEPs 0, 100, 200, 300");
    assert!(
        crossed > 10,
        "the run crosses the periodic boundaries ({crossed} images)"
    );
}

#[test]
fn unsorted_ids_with_gaps_and_empty_snapshots() {
    use granavg_readers::lammps::DumpCustomReader;
    use granavg_readers::{ParticleReader, Source};
    let text = "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 10\n0 10\n\
                ITEM: ATOMS x y z id diameter vx vy vz \n1 2 0 900   0.5 0 0 0 \n3 4 0 7 1.0 0 0 0\n5 6 0 42 2.0 1 0 0  \n\
                ITEM: TIMESTEP\n6\nITEM: NUMBER OF ATOMS\n0\nITEM: BOX BOUNDS ff ff ff\n0 10\n0 10\n0 10\nITEM: ATOMS x y z id diameter vx vy vz\n";
    let mut r = DumpCustomReader::new(
        Source::from_bytes("t", text.as_bytes().to_vec()),
        &ReadOptions::default(),
    );
    let mut s = Snapshot::default();
    assert!(r.next(&mut s).unwrap());
    assert_eq!(s.particles.id, [7, 42, 900]);
    assert_eq!(s.particles.radius.get().unwrap(), &[0.5, 1.0, 0.25]);
    assert_eq!(
        s.particles.position[2],
        granavg_model::Vector::new(1.0, 2.0, 0.0)
    );
    assert_eq!(s.dimension, Dimension::Two, "every z and vz is 0");
    assert!(s.particles.mass.get().is_none(), "absent, not zero");
    assert_eq!(r.columns()[4].meaning, "radius (diameter / 2)");
    assert!(r.next(&mut s).unwrap());
    assert_eq!((s.timestep, s.particles.len()), (6, 0));
    assert!(!r.next(&mut s).unwrap());
}

/// The particle and contact files are read at the same time (issue 8); the error reported
/// is still the one reading them in turn would meet first: the particle file's, then the
/// contact file's, each at its line.
#[test]
fn concurrent_reads_report_the_same_first_error() {
    let dir = crate::support::tempdir("concurrent-errors");
    let particles = |bad: bool| {
        let mut t = String::from(
            "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\nITEM: ATOMS id x y z radius\n",
        );
        t += "1 1 1 1 0.6\n2 2 1 1 0.6\n";
        t += if bad {
            "3 3 x 1 0.6\n"
        } else {
            "3 3 1 1 0.6\n"
        };
        t
    };
    let contacts = |bad: bool| {
        let mut t = String::from(
            "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\nITEM: ENTRIES c_1[1] c_1[2] c_1[3] c_1[4] c_1[5]\n",
        );
        t += "1 2 0.1 0 0\n";
        t += if bad {
            "2 3 0.1 zz 0\n"
        } else {
            "2 3 0.1 0 0\n"
        };
        t
    };
    let opts = ReadOptions {
        contact_columns: Some("id1=1,id2=2,force=3:5".into()),
        ..ReadOptions::default()
    };
    let run = |p: bool, c: bool| {
        let (pp, cp) = (
            dir.join(format!("p{p}.dump")),
            dir.join(format!("c{c}.dump")),
        );
        std::fs::write(&pp, particles(p)).unwrap();
        std::fs::write(&cp, contacts(c)).unwrap();
        let mut st = stream(&[pp], &[cp], &[], &opts);
        st.next(&mut Snapshot::default())
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    assert_eq!(run(false, false), Ok(()));
    let both = run(true, true).unwrap_err();
    assert!(both.contains("ptrue.dump:12:"), "{both}");
    let contact = run(false, true).unwrap_err();
    assert!(contact.contains("ctrue.dump:11:"), "{contact}");
}

/// A `wall/gran/local` file whose 35 columns are inferred reads the same wall contacts as
/// with the input script, whether given as walls (streamed in chunks from the start) or as
/// contacts (kept whole until its zero contact points show it is a wall file, then parsed
/// again as walls, and handed out as the snapshot's walls), and whose force sum is the one
/// LIGGGHTS reported on the wall.
#[test]
fn inferred_wall_files_read_the_same_as_with_the_script() {
    let d = fixture("liggghts/wall2d");
    let want = expected("liggghts/wall2d");
    let script = ReadOptions {
        input_script: Some(InputScript::read(d.join("in.wall2d")).unwrap()),
        ..Default::default()
    };
    let inferred = ReadOptions::default();
    let (p, w) = (d.join("dump.particles"), d.join("dump.walls"));
    let mut by_script = stream(
        std::slice::from_ref(&p),
        &[d.join("dump.contacts")],
        std::slice::from_ref(&w),
        &script,
    );
    let mut as_walls = stream(
        std::slice::from_ref(&p),
        &[d.join("dump.contacts")],
        std::slice::from_ref(&w),
        &inferred,
    );
    let mut as_contacts = stream(&[p], &[w], &[], &inferred);
    let (mut a, mut b, mut c) = (
        Snapshot::default(),
        Snapshot::default(),
        Snapshot::default(),
    );
    let mut k = 0;
    while by_script.next(&mut a).unwrap() {
        assert!(as_walls.next(&mut b).unwrap());
        assert!(as_contacts.next(&mut c).unwrap());
        assert!(
            !a.walls.is_empty(),
            "TIMESTEP {} has wall contacts",
            a.timestep
        );
        // Among the contacts, a wall file's rows are wall contacts all the same (probe 15:
        // they were the snapshot's pair contacts), and the snapshot has no pair data.
        assert!(c.contacts.is_empty() && !c.has_contacts);
        for other in [&b.walls, &c.walls] {
            assert_eq!(other.len(), a.walls.len());
            assert_eq!(other.id1, a.walls.id1);
            assert_eq!(
                other.partner, a.walls.partner,
                "wall indices, not particle ids"
            );
            assert_eq!(other.force.get(), a.walls.force.get());
            assert_eq!(other.contact_point.get(), a.walls.contact_point.get());
            assert_eq!(other.overlap.get(), a.walls.overlap.get());
            // And against LIGGGHTS itself: the bottom wall feels minus the rows' force sum.
            let sum = other
                .force
                .get()
                .unwrap()
                .iter()
                .fold(granavg_model::Vector::zeros(), |s, f| s + f);
            let fb = &want["snapshots"][k]["wall_force_bottom"];
            assert_eq!(want["snapshots"][k]["timestep"].as_u64(), Some(a.timestep));
            for ax in 0..3 {
                let f = fb[ax].as_f64().unwrap();
                assert!(
                    (sum[ax] + f).abs() <= 1e-9 * fb[1].as_f64().unwrap().abs(),
                    "TIMESTEP {} wall force {ax}: {} vs LIGGGHTS {f}",
                    a.timestep,
                    sum[ax]
                );
            }
        }
        k += 1;
    }
    assert!(k > 0);
    assert!(!as_walls.next(&mut b).unwrap() && !as_contacts.next(&mut c).unwrap());
}

/// Every snapshot of a stream, read whole.
fn read_all(st: &mut SnapshotStream) -> Result<Vec<Snapshot>, String> {
    let mut out = Vec::new();
    let mut snap = Snapshot::default();
    while st.next(&mut snap).map_err(|e| e.to_string())? {
        out.push(snap.clone());
    }
    Ok(out)
}

/// Every snapshot of a fixture folder's `dump.particles` with its `dump.contacts`.
fn read_fixture(d: &Path, opts: &ReadOptions) -> Vec<Snapshot> {
    read_all(&mut stream(
        &[d.join("dump.particles")],
        &[d.join("dump.contacts")],
        &[],
        opts,
    ))
    .unwrap()
}

/// Every `pair/gran/local` keyword, in LIGGGHTS' column order, as `--liggghts-keywords`
/// takes them.
fn every_keyword() -> String {
    PAIR_GRAN_LOCAL_KEYWORDS.replace(' ', ",")
}

/// Every column `part` holds is the one `full` holds, to the bit, and so are the ids.
fn assert_read_as_before(full: &Contacts, part: &Contacts) {
    assert_eq!(full.id1, part.id1);
    assert_eq!(full.partner, part.partner);
    fn vectors(c: &Contacts) -> [(&'static str, Option<&[Vector]>); 11] {
        [
            ("force", c.force.get()),
            ("fn", c.force_normal.get()),
            ("ft", c.force_tangential.get()),
            ("torque", c.torque.get()),
            ("cp", c.contact_point.get()),
            ("branch", c.branch.get()),
            ("history", c.history.get()),
            ("pos1", c.pos1.get()),
            ("pos2", c.pos2.get()),
            ("vel1", c.vel1.get()),
            ("vel2", c.vel2.get()),
        ]
    }
    for ((name, a), (_, b)) in vectors(full).into_iter().zip(vectors(part)) {
        if b.is_some() {
            assert_eq!(a, b, "{name}");
        }
    }
    for (name, a, b) in [
        ("delta", full.overlap.get(), part.overlap.get()),
        ("area", full.area.get(), part.area.get()),
    ] {
        if b.is_some() {
            assert_eq!(a, b, "{name}");
        }
    }
    if part.periodic.is_present() {
        assert_eq!(full.periodic.get(), part.periodic.get());
    }
}

/// With `force_parts_for_total_only` (what `average` sets without `--kt`), a given layout
/// with the total force and the contact point leaves fn and ft unparsed and reads every other
/// column as before, and LIGGGHTS' own pressure tensor still comes out. An inferred layout
/// (its confirmation compares force with fn + ft) and a layout without the total (the total
/// is then fn + ft) still read them.
#[test]
fn force_parts_are_skipped_where_only_the_total_is_wanted() {
    let dir = "liggghts/periodic3d";
    let d = fixture(dir);
    let keywords = every_keyword();
    let keywords = keywords.as_str();
    let opts = |keywords: Option<&str>, columns: Option<&str>, only_total| ReadOptions {
        liggghts_keywords: keywords.map(Into::into),
        contact_columns: columns.map(Into::into),
        force_parts_for_total_only: only_total,
        ..Default::default()
    };
    let given = opts(Some(keywords), None, true);
    check_every_snapshot(dir, &given);
    let read = |o: &ReadOptions| read_fixture(&d, o);
    let full = read(&opts(Some(keywords), None, false));
    let total = read(&given);
    let inferred = read(&opts(None, None, true));
    // The same columns by number, but without the total force.
    let parts_only = read(&opts(
        None,
        Some("id1=13,id2=14,periodic=15,fn=19:21,ft=22:24,history=28:30,delta=32,cp=33:35"),
        true,
    ));
    assert_eq!(full.len(), total.len());
    assert!(!full.is_empty());
    for (((a, b), c), p) in full.iter().zip(&total).zip(&inferred).zip(&parts_only) {
        let (a, b, c, p) = (&a.contacts, &b.contacts, &c.contacts, &p.contacts);
        assert!(a.force_normal.is_present() && a.force_tangential.is_present());
        assert!(!b.force_normal.is_present() && !b.force_tangential.is_present());
        for x in [c, p] {
            assert_eq!(x.force_normal.get(), a.force_normal.get());
            assert_eq!(x.force_tangential.get(), a.force_tangential.get());
        }
        assert!(!p.force.is_present());
        for i in 0..a.len() {
            assert_eq!(
                p.total_force(i),
                a.force_normal
                    .get()
                    .map(|f| f[i] + a.force_tangential.get().unwrap()[i])
            );
        }
        for c in [
            &b.force,
            &b.history,
            &b.contact_point,
            &b.branch,
            &b.pos1,
            &b.pos2,
            &b.vel1,
            &b.torque,
        ] {
            assert!(c.is_present());
        }
        assert!(b.overlap.is_present() && b.area.is_present() && b.periodic.is_present());
        assert_read_as_before(a, b);
    }
}

/// A caller that wants the branch vector but neither position (what `average` asks for)
/// gets the minimum image of x1 − x2 without the two position columns: the branch is, to
/// the bit, the one made from both columns, in LIGGGHTS' periodic box (where pos2 is a ghost
/// across the boundary) and with the positions declared in either order, and LIGGGHTS' own
/// pressure tensor still comes out.
#[test]
fn positions_become_the_branch_where_only_the_branch_is_wanted() {
    let dir = "liggghts/periodic3d";
    let d = fixture(dir);
    let keywords = every_keyword();
    let branch_only = ContactFields::of(&[
        ContactField::Id1,
        ContactField::Id2,
        ContactField::Periodic,
        ContactField::Force,
        ContactField::History,
        ContactField::Delta,
        ContactField::Cp,
        ContactField::Branch,
    ]);
    let opts = |columns: Option<&str>, fields| ReadOptions {
        liggghts_keywords: columns.is_none().then(|| keywords.clone()),
        contact_columns: columns.map(Into::into),
        contact_fields: fields,
        force_parts_for_total_only: true,
        ..Default::default()
    };
    check_every_snapshot(dir, &opts(None, branch_only));
    let read = |o: &ReadOptions| read_fixture(&d, o);
    // LIGGGHTS writes pos1 in columns 1-3 and pos2 in 4-6; declared the other way round,
    // the row gives the second position first.
    let swapped =
        "pos2=1:3,pos1=4:6,id1=13,id2=14,periodic=15,force=16:18,history=28:30,delta=32,cp=33:35";
    let mut crossed = 0;
    for columns in [None, Some(swapped)] {
        let full = read(&opts(columns, ContactFields::ALL));
        let part = read(&opts(columns, branch_only));
        assert_eq!(full.len(), part.len());
        assert!(!full.is_empty());
        for (a, b) in full.iter().zip(&part) {
            let (sb, a, b) = (&a.sim_box, &a.contacts, &b.contacts);
            assert!(a.pos1.is_present() && a.pos2.is_present());
            assert!(!b.pos1.is_present() && !b.pos2.is_present(), "{columns:?}");
            let (p1, p2) = (a.pos1.get().unwrap(), a.pos2.get().unwrap());
            let branch = b.branch.get().expect("the branch vector");
            for i in 0..a.len() {
                let raw = p1[i] - p2[i];
                assert_eq!(branch[i], sb.minimum_image(&raw), "{columns:?} row {i}");
                crossed += usize::from(branch[i] != raw);
            }
            assert_eq!(a.branch.get(), b.branch.get());
            assert_read_as_before(a, b);
        }
    }
    assert!(crossed > 0, "some contacts cross the periodic boundary");
}

#[test]
fn contact_fields_nobody_uses_are_skipped_and_the_rest_read_as_before() {
    let dir = "liggghts/periodic3d";
    let d = fixture(dir);
    let keywords = every_keyword();
    let keywords = keywords.as_str();
    // What `average` asks for: neither velocities nor the contact torque nor the area.
    let wanted = ContactFields::of(&[
        ContactField::Id1,
        ContactField::Id2,
        ContactField::Periodic,
        ContactField::Force,
        ContactField::History,
        ContactField::Cp,
    ]);
    let kw = |fields| ReadOptions {
        liggghts_keywords: Some(keywords.into()),
        contact_fields: fields,
        ..Default::default()
    };
    let inferred = ReadOptions {
        contact_fields: wanted,
        ..Default::default()
    };
    // Still LIGGGHTS' own pressure tensor, by keywords and by inference.
    for opts in [&kw(wanted), &inferred] {
        check_every_snapshot(dir, opts);
    }
    let read = |opts: &ReadOptions, contacts: &Path| {
        read_all(&mut stream(
            &[d.join("dump.particles")],
            &[contacts.to_path_buf()],
            &[],
            opts,
        ))
    };
    let full = read(&kw(ContactFields::ALL), &d.join("dump.contacts")).unwrap();
    let part = read(&kw(wanted), &d.join("dump.contacts")).unwrap();
    assert_eq!(full.len(), part.len());
    for (a, b) in full.iter().zip(&part) {
        let (a, b) = (&a.contacts, &b.contacts);
        assert!(a.vel1.is_present() && a.torque.is_present() && a.area.is_present());
        assert!(!b.vel1.is_present() && !b.vel2.is_present());
        assert!(!b.torque.is_present() && !b.area.is_present());
        // The reader's own needs (positions, parts of the force, overlap) stay read.
        assert!(b.pos1.is_present() && b.force_normal.is_present() && b.overlap.is_present());
        for c in [
            &b.force,
            &b.force_tangential,
            &b.history,
            &b.contact_point,
            &b.branch,
            &b.pos2,
        ] {
            assert!(c.is_present());
        }
        assert!(b.periodic.is_present());
        assert_read_as_before(a, b);
    }

    // A skipped column is not parsed: junk there is no error. A read column with junk, or a
    // row one column short, still is, naming the line.
    let text = std::fs::read_to_string(d.join("dump.contacts")).unwrap();
    let tmp = crate::support::tempdir("skipped-contact-columns");
    let edit = |col: usize, with: Option<&str>| {
        let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
        let mut toks: Vec<String> = lines[9].split(' ').map(str::to_owned).collect();
        match with {
            Some(w) => toks[col] = w.into(),
            None => {
                toks.remove(col);
            }
        }
        lines[9] = toks.join(" ");
        let p = tmp.join(format!("c{col}-{}", with.unwrap_or("short")));
        std::fs::write(&p, lines.join("\n") + "\n").unwrap();
        p
    };
    let junk_vel = edit(6, Some("junk"));
    let skipped = read(&kw(wanted), &junk_vel).unwrap();
    assert_eq!(skipped.len(), part.len());
    assert_eq!(
        skipped[0].contacts.force.get(),
        part[0].contacts.force.get()
    );
    let e = read(&kw(ContactFields::ALL), &junk_vel).unwrap_err();
    assert!(e.contains(":10:") && e.contains("junk"), "{e}");
    let e = read(&kw(wanted), &edit(15, Some("junk"))).unwrap_err();
    assert!(e.contains(":10:") && e.contains("junk"), "{e}");
    let e = read(&kw(wanted), &edit(6, None)).unwrap_err();
    assert!(e.contains(":10:") && e.contains("35"), "{e}");
}

/// `average` skips the particle force and torque columns, which no field reads: they are
/// absent, every other column reads as before to the bit, LIGGGHTS' own pressure tensor
/// still comes out, and junk in a skipped column is no error while junk in a read one is.
#[test]
fn particle_loads_are_skipped_when_asked_and_the_rest_read_as_before() {
    let keywords = every_keyword();
    let keywords = keywords.as_str();
    let opts = |skip| ReadOptions {
        liggghts_keywords: Some(keywords.into()),
        skip_particle_loads: skip,
        ..Default::default()
    };
    check_every_snapshot("liggghts/periodic3d", &opts(true));
    // fx fy fz and tqx tqy tqz both, in LIGGGHTS' and LAMMPS' own dumps.
    for dir in ["liggghts/columns", "lammps/columns"] {
        let path = fixture(dir).join("dump.particles");
        let read =
            |skip, path: &Path| read_all(&mut stream(&[path.to_path_buf()], &[], &[], &opts(skip)));
        let full = read(false, &path).unwrap();
        let part = read(true, &path).unwrap();
        assert_eq!(full.len(), part.len());
        for (a, b) in full.iter().zip(&part) {
            let (a, b) = (&a.particles, &b.particles);
            assert!(a.force.is_present() && a.torque.is_present(), "{dir}");
            assert!(!b.force.is_present() && !b.torque.is_present(), "{dir}");
            assert_eq!(a.id, b.id);
            assert_eq!(a.position, b.position);
            assert_eq!(a.velocity.get(), b.velocity.get());
            assert_eq!(a.omega.get(), b.omega.get());
            assert_eq!(a.radius.get(), b.radius.get());
            assert_eq!(a.mass.get(), b.mass.get());
            assert_eq!(a.kind.get(), b.kind.get());
        }
        // Row 1 is line 10; its columns: id type x y z vx vy vz fx fy fz ...
        let text = std::fs::read_to_string(&path).unwrap();
        let tmp = crate::support::tempdir(&format!("skipped-loads-{}", dir.replace('/', "-")));
        let edit = |col: usize| {
            let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
            let mut toks: Vec<String> = lines[9].split_whitespace().map(str::to_owned).collect();
            toks[col] = "junk".into();
            lines[9] = toks.join(" ");
            let p = tmp.join(format!("c{col}"));
            std::fs::write(&p, lines.join("\n") + "\n").unwrap();
            p
        };
        let junk_fx = edit(8);
        assert_eq!(
            read(true, &junk_fx).unwrap()[0].particles.velocity.get(),
            part[0].particles.velocity.get()
        );
        let e = read(false, &junk_fx).unwrap_err();
        assert!(e.contains(":10:") && e.contains("junk"), "{e}");
        let e = read(true, &edit(5)).unwrap_err();
        assert!(e.contains(":10:") && e.contains("junk"), "{e}");
    }
}

/// Files mapped into memory (as `average` maps files of 1 MiB and more; here every file, as
/// no fixture is that large) read as the same snapshots, to the bit, as files read into
/// buffers: LIGGGHTS' and LAMMPS' own pressure tensors, one file per snapshot (the reader
/// moves from one mapped file to the next), and the same first bad row.
#[test]
fn mapped_files_read_the_same_snapshots_and_errors_as_read_files() {
    let mapped = |o: &ReadOptions| ReadOptions {
        map_files_from: Some(0),
        ..o.clone()
    };
    let liggghts = ReadOptions {
        liggghts_keywords: Some(every_keyword()),
        ..Default::default()
    };
    let d = fixture("liggghts/periodic3d");
    let mut cases = vec![(
        "liggghts/periodic3d",
        d.join("dump.particles"),
        d.join("dump.contacts"),
        liggghts.clone(),
    )];
    for dir in ["lammps/periodic3d", "lammps/triclinic"] {
        let d = fixture(dir);
        let opts = by_input_script(&d);
        cases.push((dir, d.join("dump.particles"), d.join("dump.contacts"), opts));
    }
    for (dir, p, c, opts) in &cases {
        check_every_snapshot(dir, &mapped(opts));
        let read = |o: &ReadOptions| {
            read_all(&mut stream(
                std::slice::from_ref(p),
                std::slice::from_ref(c),
                &[],
                o,
            ))
        };
        assert_eq!(read(&mapped(opts)).unwrap(), read(opts).unwrap(), "{dir}");
    }
    let multi = d.join("multi");
    let all = expected("liggghts/periodic3d")["snapshots"]
        .as_array()
        .unwrap()
        .len();
    let n = check_against_engine(
        "liggghts/periodic3d",
        &[multi.join("particles.200"), multi.join("particles.1000")],
        &[multi.join("contacts.200"), multi.join("contacts.1000")],
        &mapped(&liggghts),
    );
    assert!(n >= 2 && n <= all);

    // A bad token deep in the second snapshot's contacts, and a file whose last line has no
    // newline: the same error, naming the same line, whether mapped or read.
    let tmp = crate::support::tempdir("mapped_bad_rows");
    let text = std::fs::read_to_string(d.join("dump.contacts")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let second = lines
        .iter()
        .enumerate()
        .filter(|(_, l)| l.starts_with("ITEM: ENTRIES"))
        .nth(1)
        .unwrap()
        .0;
    let bad_line = second + 40;
    let bad = lines[bad_line].replacen(' ', " 0.1.2 ", 1);
    lines[bad_line] = &bad;
    let bad_file = tmp.join("dump.contacts");
    std::fs::write(&bad_file, lines.join("\n")).unwrap();
    let first_error = |o: &ReadOptions| {
        read_all(&mut stream(
            &[d.join("dump.particles")],
            std::slice::from_ref(&bad_file),
            &[],
            o,
        ))
        .unwrap_err()
        .to_string()
    };
    let e = first_error(&mapped(&liggghts));
    assert_eq!(e, first_error(&liggghts));
    assert!(e.contains(&format!(":{}:", bad_line + 1)), "{e}");
    assert!(e.contains("0.1.2"), "{e}");
}

#[test]
fn info_names_what_the_gran_styles_pn_are() {
    let d = fixture("lammps/gran-styles/hooke-history");
    let out = crate::support::run(&[
        "info",
        "--json",
        "--input-script",
        &s(&d.join("in.hooke-history")),
        &s(&d.join("dump.contacts")),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cols = v["files"][0]["columns"].as_array().unwrap();
    let meaning = |k: usize| cols[k]["meaning"].as_str().unwrap().to_string();
    // c_pp[1] c_pp[2] c_pl[1..14] = id1 id2 dist fx fy fz p1 .. p10
    assert!(meaning(3).ends_with("(fn)") && meaning(6).ends_with("(ft)"));
    assert_eq!(
        meaning(10),
        "ignored: p5 of pair_style gran/hooke/history: normal relative velocity ((v1 - v2).n) n, x"
    );
    assert_eq!(
        meaning(15),
        "ignored: p10 of pair_style gran/hooke/history: tangential relative velocity (v1 - v2) - its normal part, z"
    );
    assert!(cols
        .iter()
        .all(|c| !c["meaning"].as_str().unwrap().contains("branch")));
}

#[test]
fn info_cross_checks_each_series_of_one_run_in_timestep_order() {
    // periodic3d's particle dump twice (one run dumped to two files), and once more split
    // into one file per snapshot given out of order: each is a series of its own, checked
    // against the contact dump of the same run.
    let d = fixture("lammps/periodic3d");
    let t = crate::support::tempdir("info_series");
    let text = std::fs::read_to_string(d.join("dump.particles")).unwrap();
    std::fs::write(t.join("dump.copy"), &text).unwrap();
    let mut split = Vec::new();
    for part in text.split("ITEM: TIMESTEP\n").filter(|p| !p.is_empty()) {
        let ts = part.lines().next().unwrap().to_string();
        let path = t.join(format!("dump.{ts}"));
        std::fs::write(&path, format!("ITEM: TIMESTEP\n{part}")).unwrap();
        split.push(s(&path));
    }
    assert_eq!(split.len(), 3);
    let script = s(&d.join("in.periodic3d"));
    let contacts = s(&d.join("dump.contacts"));
    let info = |files: &[String]| {
        let mut args = vec!["info", "--json", "--input-script", &script];
        args.extend(files.iter().map(String::as_str));
        crate::support::run(&args)
    };
    let mut files = vec![s(&d.join("dump.particles")), s(&t.join("dump.copy"))];
    files.extend([split[2].clone(), split[0].clone(), split[1].clone()]);
    files.push(contacts.clone());
    let out = info(&files);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let counts: Vec<usize> = v["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["snapshots"].as_array().unwrap().len())
        .collect();
    assert_eq!(counts, [3, 3, 1, 1, 1, 3]);

    // The check still runs on every series: a contact naming an unknown particle is an
    // error after the descriptions. Row 1 of TIMESTEP 200 is line 10 of the contact dump.
    let ctext = std::fs::read_to_string(&contacts).unwrap();
    let mut lines: Vec<String> = ctext.lines().map(str::to_string).collect();
    let rest = lines[9].split_once(' ').unwrap().1.to_string();
    lines[9] = format!("999 {rest}");
    let bad = t.join("contacts.bad");
    std::fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let out = info(&[
        split[1].clone(),
        split[0].clone(),
        split[2].clone(),
        s(&bad),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.trim_end().ends_with(&format!(
            "contacts.bad:10: contact names particle id 999, which the particle snapshot at TIMESTEP 200 ({}) does not have",
            split[0]
        )),
        "{err}"
    );
    assert_eq!(
        serde_json::from_slice::<serde_json::Value>(&out.stdout).unwrap()["files"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
}

/// `dump_modify ID label CONTACTS` (a documented `dump local` option): LAMMPS writes
/// `ITEM: NUMBER OF CONTACTS` and `ITEM: CONTACTS cols` for ENTRIES. Such a file (the
/// periodic3d fixture's contacts relabelled so) gives the fields of the ENTRIES file byte
/// for byte (whose σ is LAMMPS' pressure: `engine_fixtures`); an acceptance probe found it
/// refused as "not a contacts file of a known format".
#[test]
fn a_labelled_dump_local_reads_as_its_entries() {
    let d = repo().join("fixtures/lammps/periodic3d");
    let dir = crate::support::tempdir("lammps-label");
    let text = std::fs::read_to_string(d.join("dump.contacts")).unwrap();
    let labelled: String = text
        .lines()
        .map(|l| {
            if l == "ITEM: NUMBER OF ENTRIES" {
                "ITEM: NUMBER OF CONTACTS".to_string()
            } else if let Some(cols) = l.strip_prefix("ITEM: ENTRIES") {
                format!("ITEM: CONTACTS{cols}")
            } else {
                l.to_string()
            }
        })
        .map(|l| l + "\n")
        .collect();
    assert!(labelled.contains("ITEM: CONTACTS c_"));
    let lab = dir.join("dump.lab");
    std::fs::write(&lab, labelled).unwrap();
    let (p, s) = (d.join("dump.particles"), d.join("in.periodic3d"));
    let run = |c: &Path, name: &str| {
        let out = dir.join(name);
        crate::support::average_fields(
            &[
                p.to_str().unwrap(),
                "--contacts",
                c.to_str().unwrap(),
                "--input-script",
                s.to_str().unwrap(),
            ],
            &out,
        );
        std::fs::read(out.join("fields.csv")).unwrap()
    };
    assert!(run(&lab, "lab") == run(&d.join("dump.contacts"), "entries"));
}
