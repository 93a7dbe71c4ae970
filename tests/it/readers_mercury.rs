//! MercuryDPM's own self-test outputs (../shared/fixtures-public/mercurydpm/, not copied into
//! the project) read into the model and checked against each other: every `.fstat` contact
//! against the particles of the `.data` snapshot at the same time.

use granavg_model::{Dimension, Partner, Snapshot, Vector};
use granavg_readers::mercury::{
    attach_fstat, FstatSnapshot, MercuryDataReader, MercuryFstatReader,
};
use std::io::Cursor;
use std::path::{Path, PathBuf};

fn mercury(name: &str) -> Option<PathBuf> {
    match crate::support::shared() {
        Some(s) => Some(s.join("fixtures-public/mercurydpm").join(name)),
        None => {
            eprintln!("skipped: ../shared is absent (MercuryDPM reference outputs live there)");
            None
        }
    }
}

fn all_data(path: &Path) -> Vec<Snapshot> {
    let mut r = MercuryDataReader::open(path).unwrap();
    let mut out = Vec::new();
    let mut s = Snapshot::default();
    while r.next(&mut s).unwrap() {
        out.push(s.clone());
    }
    out
}

fn all_fstat(path: &Path) -> Vec<FstatSnapshot> {
    let mut r = MercuryFstatReader::open(path).unwrap();
    let mut out = Vec::new();
    let mut f = FstatSnapshot::default();
    while r.next(&mut f).unwrap() {
        out.push(f.clone());
    }
    out
}

#[test]
fn data_2d_and_3d_snapshots() {
    let Some(p) = mercury("PolydisperseInsertionBoundarySelfTest.data") else {
        return;
    };
    let d = all_data(&p);
    // SOURCE.txt: 51 snapshots, every 0.01; the header of each gives N.
    assert_eq!(d.len(), 51);
    assert!(d.iter().all(|s| s.dimension == Dimension::Two));
    assert_eq!(d[2].time, Some(0.02));
    let s = &d[2];
    assert_eq!(s.particles.len(), 61);
    assert_eq!(
        s.particles.position[19],
        Vector::new(0.38393233120203, 0.194451459412077, 0.0)
    );
    assert_eq!(s.particles.radius.get().unwrap()[35], 0.03622260978);
    assert_eq!(
        s.particles.kind.get().unwrap()[35],
        1,
        "info is the species index"
    );
    assert_eq!(s.sim_box.hi, Vector::new(1.0, 1.0, 0.0));
    // Timesteps order like the times.
    assert!(d.windows(2).all(|w| w[0].timestep < w[1].timestep));

    let Some(p) = mercury("TimeDependentPeriodicBoundary3DSelfTest.data") else {
        return;
    };
    let d = all_data(&p);
    assert_eq!(d.len(), 251, "SOURCE.txt: 251 frames of one particle");
    assert!(d
        .iter()
        .all(|s| s.dimension == Dimension::Three && s.particles.len() == 1));
    assert_eq!(d[0].sim_box.lo, Vector::new(0.0, -1.0, 0.0));
    assert_eq!(
        d[0].particles.velocity.get().unwrap()[0],
        Vector::new(0.2085727355, 0.07836005876, -0.1704504994)
    );

    let Some(p) = mercury("chute_demo_no_restart.data") else {
        return;
    };
    let d = all_data(&p);
    assert!(!d.is_empty() && d.iter().all(|s| s.dimension == Dimension::Three));
    assert_eq!(d[1].particles.len(), 12);
}

#[test]
fn fstat_contacts_agree_with_the_data_particles() {
    let Some(pd) = mercury("PolydisperseInsertionBoundarySelfTest.data") else {
        return;
    };
    let Some(pf) = mercury("PolydisperseInsertionBoundarySelfTest.fstat") else {
        return;
    };
    let data = all_data(&pd);
    let fstat = all_fstat(&pf);
    assert_eq!(fstat.len(), 26, "SOURCE.txt: 26 snapshots, every 0.02");
    let rows: usize = fstat.iter().map(|f| f.rows).sum();
    assert_eq!(rows, 1463, "SOURCE.txt: 1463 contact rows");
    let mut checked = 0;
    let mut wall_rows = 0;
    let mut repulsive = 0;
    for f in &fstat {
        assert_eq!(f.marker, 1);
        // Each particle–particle contact is written twice, each wall contact (negative j,
        // e.g. `27 -3` in the file) once: rows = 2 × contacts + walls.
        assert_eq!(f.unmirrored, 0);
        assert_eq!(
            f.rows,
            2 * f.contacts.len() + f.walls.len(),
            "t = {}",
            f.time
        );
        wall_rows += f.walls.len();
        // Paired by time with the .data snapshot.
        let s = data
            .iter()
            .find(|s| s.timestep == f.timestep)
            .expect("a .data snapshot at the same time");
        let mut f = f.clone();
        attach_fstat(s, &mut f).unwrap();
        let c = &f.contacts;
        let r = s.particles.radius.get().unwrap();
        for k in 0..c.len() {
            let Partner::Particle(j) = c.partner[k] else {
                panic!()
            };
            let (i, j) = (c.id1[k] as usize, j as usize);
            let l = c.branch.get().unwrap()[k];
            let delta = c.overlap.get().unwrap()[k];
            // The file prints about 10 significant digits.
            assert!((delta - (r[i] + r[j] - l.norm())).abs() <= 1e-9, "overlap");
            // The normal force lies along the line of centres. A damped contact that is
            // separating can pull (f_n < 0: MercuryDPM does not clamp it, e.g. contact 19–35 at
            // t = 0.04), so only most contacts push i away from j.
            let fnv = c.force_normal.get().unwrap()[k];
            assert!(
                fnv.cross(&l).norm() <= 1e-8 * fnv.norm() * l.norm(),
                "normal force along the line of centres"
            );
            if fnv.dot(&l) > 0.0 {
                repulsive += 1;
            }
            let cp = c.contact_point.get().unwrap()[k];
            let expect = s.particles.position[i] - (r[i] - delta / 2.0) * l.normalize();
            assert!((cp - expect).norm() <= 1e-9, "contact point");
            checked += 1;
        }
    }
    assert!(wall_rows > 0, "the file has wall rows (j = -3, -4)");
    assert!(
        repulsive * 10 > checked * 9,
        "{repulsive} of {checked} contacts push"
    );
    assert_eq!(checked * 2 + wall_rows, 1463);
}

#[test]
fn fstat_walls_are_negative_indices_and_push_particles_off_the_walls() {
    let Some(p) = mercury("hopper_3d_demo.fstat") else {
        return;
    };
    let f = all_fstat(&p);
    // Two header blocks: t = 0 with no rows, then t = 2.0004 with all 446.
    assert_eq!(f.len(), 2);
    assert_eq!(f[0].rows, 0);
    let f = &f[1];
    assert_eq!(
        f.marker, 0,
        "an older file: columns 4-6 are the centre, not kept as contact point"
    );
    assert!(f.contacts.contact_point.get().is_none());
    assert_eq!(f.rows, 446, "SOURCE.txt: 446 rows");
    assert_eq!(f.rows, 2 * f.contacts.len() - f.unmirrored + f.walls.len());
    assert!(!f.walls.is_empty());
    assert!(f
        .walls
        .partner
        .iter()
        .all(|p| matches!(p, Partner::Wall(_))));
    // Row "2.0004 4 -2 ...": particle 4 on wall 1 (−2 = −1 − 1).
    assert_eq!((f.walls.id1[0], f.walls.partner[0]), (4, Partner::Wall(1)));
    // The hopper's walls carry the particles' weight (gravity along −z): the wall forces on
    // the particles point up, which fixes the sign flip MercuryDPM applies to wall normals.
    let up: f64 = (0..f.walls.len())
        .map(|k| f.walls.force.get().unwrap()[k].z)
        .sum();
    assert!(up > 0.0, "{up}");
    // Newton's third law within each pair does not survive deduplication, but every kept
    // particle–particle normal force is repulsive along the file's normal.
    assert!((0..f.contacts.len()).all(|k| f.contacts.overlap.get().unwrap()[k] > 0.0));
}

#[test]
fn fstat_without_contacts_has_headers_only() {
    let Some(p) = mercury("TimeDependentPeriodicBoundary3DSelfTest.fstat") else {
        return;
    };
    let f = all_fstat(&p);
    assert!(!f.is_empty());
    assert!(f.iter().all(|f| f.rows == 0 && f.contacts.is_empty()));
    assert_eq!(f[0].hi, Vector::new(3.0, 1.0, 1.0));
}

/// MercuryDPM's 2D `.data` (format 8) holds −ω_z: `outputXBallsDataParticle` writes
/// `-getAngularVelocity().Z` and `readNextDataFile` sets `-angularVelocity` back (MercuryDPM
/// at the commit of SOURCE.txt). Its 3D rows (format 14) hold ω as it is. A disk turning
/// anticlockwise (ω_z = +2) is therefore written `-2` in 2D and `2` in 3D; both must read
/// as ω_z = +2. (The public 2D self-test has no rotation, every ω there being −0.)
#[test]
fn data_2d_angular_velocity_is_written_negated() {
    let read = |text: &str| {
        let mut r =
            MercuryDataReader::new(Path::new("m.data"), Cursor::new(text.as_bytes().to_vec()));
        let mut s = Snapshot::default();
        assert!(r.next(&mut s).unwrap());
        s.particles.omega.get().unwrap()[0]
    };
    // 2D: N t xmin ymin xmax ymax; x y vx vy r alpha omega info.
    assert_eq!(
        read("1 0 0 0 1 1\n0.5 0.5 0 0 0.1 0.3 -2 0\n"),
        Vector::new(0.0, 0.0, 2.0)
    );
    // 3D: N t xmin ymin zmin xmax ymax zmax; x y z vx vy vz r α β γ ωx ωy ωz info.
    assert_eq!(
        read("1 0 0 0 0 1 1 1\n0.5 0.5 0.5 0 0 0 0.1 0 0 0.3 0 0 2 0\n"),
        Vector::new(0.0, 0.0, 2.0)
    );
}

// ---- bad input: one exact error line each ----

fn data_err(text: &str) -> String {
    let mut r = MercuryDataReader::new(Path::new("m.data"), Cursor::new(text.as_bytes().to_vec()));
    let mut s = Snapshot::default();
    loop {
        match r.next(&mut s) {
            Ok(true) => continue,
            Ok(false) => panic!("no error"),
            Err(e) => return e.to_string(),
        }
    }
}

#[test]
fn data_bad_input_errors() {
    // Cut inside the last number (its newline gone): still a number, so only the missing
    // newline tells; MercuryDPM ends every line with one.
    assert_eq!(
        data_err("1 0 0 0 1 1\n0.1 0.2 0 0 0.05 0 0 0.5"),
        "m.data:2: the file ends inside this line (no newline after it): it looks truncated; engines end every line with a newline, so add one if the line is complete"
    );
    assert_eq!(
        data_err("2 0 0 0 1 1\n0.1 0.2 0 0 0.05 0 0 0\n"),
        "m.data:2: file ends after 1 of the 2 particles of the snapshot at t = 0 (header line 1)"
    );
    assert_eq!(
        data_err("1 0 0 0 1 1\n0.1 0.2 0 0 0.05 0 0\n"),
        "m.data:2: particle row has 7 values, expected 8 (2D: x y vx vy r alpha omega info)"
    );
    assert_eq!(
        data_err("1 0 0 0 1 1\n0.1 abc 0 0 0.05 0 0 0\n"),
        "m.data:2: column 2 is 'abc', expected a finite number"
    );
    assert_eq!(
        data_err("1 0 0 0 1 1\n0.1 0.2 nan 0 0.05 0 0 0\n"),
        "m.data:2: column 3 is 'nan', expected a finite number"
    );
    assert_eq!(
        data_err("1 0 0 0 0 1 1 1\n1 2 3\n"),
        "m.data:2: particle row has 3 values, expected 14 (3D: x y z vx vy vz r alpha beta gamma omegax omegay omegaz info)"
    );
    assert_eq!(
        data_err("1 0 0 0 1\n"),
        "m.data:1: header has 5 values, expected 8 (3D: N t xmin ymin zmin xmax ymax zmax) or 6 (2D: N t xmin ymin xmax ymax)"
    );
    // An absurd count allocates nothing: the file simply ends.
    assert_eq!(
        data_err("99999999999999 0 0 0 1 1\n"),
        "m.data:1: file ends after 0 of the 99999999999999 particles of the snapshot at t = 0 (header line 1)"
    );
}

#[test]
fn fstat_bad_input_errors() {
    let err = |text: &str| {
        let mut r =
            MercuryFstatReader::new(Path::new("m.fstat"), Cursor::new(text.as_bytes().to_vec()));
        let mut f = FstatSnapshot::default();
        r.next(&mut f).unwrap_err().to_string()
    };
    let head = "# 0.5 1\n# 0 0 0 1 1 1\n# 0.1 0.1 0 0 0 0\n";
    assert_eq!(
        err(&format!("{head}0.5 0 1 0.5 0.5 0 0.01 0 1 0 1 0 0 0 0\n")),
        "m.fstat:4: contact row has 15 values, expected 16 (t i j cx cy cz delta deltat fn ft nx ny nz tx ty tz)"
    );
    assert_eq!(
        err(&format!("{head}0.5 0 x 0.5 0.5 0 0.01 0 1 0 1 0 0 0 0 0\n")),
        "m.fstat:4: column 3 is 'x', expected a finite number"
    );
    assert_eq!(
        err("# 0.5 1\n# 0 0 0 1 1 1\n"),
        "m.fstat:2: file ends inside a snapshot header (expected header line 3 of 3)"
    );
    assert_eq!(
        err("0.5 1\n"),
        "m.fstat:1: expected header line 1 of 3, starting with '#'"
    );
    // A contact naming a particle the .data snapshot lacks.
    let text = format!("{head}0.5 0 7 0.5 0.5 0 0.01 0 1 0 1 0 0 0 0 0\n");
    let mut r = MercuryFstatReader::new(Path::new("m.fstat"), Cursor::new(text.into_bytes()));
    let mut f = FstatSnapshot::default();
    assert!(r.next(&mut f).unwrap());
    let mut d = MercuryDataReader::new(
        Path::new("m.data"),
        Cursor::new(b"2 0.5 0 0 1 1\n0.1 0.2 0 0 0.05 0 0 0\n0.3 0.2 0 0 0.05 0 0 0\n".to_vec()),
    );
    let mut s = Snapshot::default();
    assert!(d.next(&mut s).unwrap());
    assert_eq!(
        attach_fstat(&s, &mut f).unwrap_err().to_string(),
        "m.fstat:4: contact names particle 7, but the .data snapshot at t = 0.5 has 2 particles"
    );
}

// ---- the `.restart` file beside the `.data` file: masses and periodic axes ----

/// One `BaseParticle` line of a MercuryDPM `.restart` file, read by hand: (x, y, vx, vy,
/// species, invMass).
fn restart_particles(path: &Path) -> Vec<[f64; 6]> {
    let text = std::fs::read_to_string(path).unwrap();
    let at = |w: &[&str], key: &str, k: usize| -> f64 {
        let i = w.iter().position(|x| *x == key).unwrap();
        w[i + 1 + k].parse().unwrap()
    };
    text.lines()
        .filter(|l| l.starts_with("BaseParticle "))
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            [
                at(&w, "position", 0),
                at(&w, "position", 1),
                at(&w, "velocity", 0),
                at(&w, "velocity", 1),
                at(&w, "indSpecies", 0),
                at(&w, "invMass", 0),
            ]
        })
        .collect()
}

/// The 2D self-test's `.restart` holds the state at its last output, t = 0.5: 127 disks of
/// species 0 (density 8) and 1 (density 1), each with MercuryDPM's own `invMass`. granavg,
/// given only the `.data` file, must give every disk of the t = 0.5 snapshot the mass
/// 1/invMass. The `.data` radii have 10 significant digits (the `.restart`'s 15), so
/// m = ϱ 4/3 π r³ agrees to 3 · 5e-11: 1e-9 allows for it. Species 1 is 8 times lighter than
/// species 0 at one radius, so a mix-up of the species fails by far.
#[test]
fn restart_densities_give_each_particle_the_mass_mercurydpm_gave_it() {
    let Some(data) = mercury("PolydisperseInsertionBoundarySelfTest.data") else {
        return;
    };
    let restart = restart_particles(&data.with_extension("restart"));
    assert_eq!(restart.len(), 127);
    assert!(restart.iter().any(|p| p[4] == 0.0) && restart.iter().any(|p| p[4] == 1.0));
    let opts = granavg_readers::ReadOptions::default();
    let set = granavg_readers::FileSet::from_paths(vec![data.clone()], &opts, None).unwrap();
    let mut r = set.particles(&opts).unwrap();
    let mut snap = Snapshot::default();
    let mut last = None;
    while r.next(&mut snap).unwrap() {
        assert!(snap.particles.mass.is_present() || snap.particles.is_empty());
        if snap.time == Some(0.5) {
            last = Some(snap.clone());
        }
    }
    let last = last.expect("a snapshot at t = 0.5");
    let p = &last.particles;
    assert_eq!(p.len(), 127);
    let masses = p.mass.get().unwrap();
    for q in &restart {
        let row = (0..p.len())
            .find(|&i| {
                (p.position[i].x - q[0]).abs() < 1e-9 && (p.position[i].y - q[1]).abs() < 1e-9
            })
            .expect("every restart particle is in the last snapshot");
        assert_eq!(
            p.kind.get().unwrap()[row] as f64,
            q[4],
            "species of row {row}"
        );
        let rel = masses[row] * q[5] - 1.0;
        assert!(
            rel.abs() < 1e-9,
            "row {row}: mass {} vs 1/invMass {}",
            masses[row],
            1.0 / q[5]
        );
    }
}

/// The same run averaged over the whole unit domain at t = 0.5 with centre weights (every
/// centre is inside): ρ = Σ m / (1 × 1 × H), H = 1, and ϱv = Σ m v / A, from the `.restart`'s
/// own invMass and velocities. Tolerance 1e-9: the `.data` radii's 10 digits, as above, and
/// its 10-digit velocities (against the `.restart`'s 15) over Σ m |v|.
#[test]
fn restart_masses_give_mercurydpms_density_and_momentum_and_density_flag_is_warned_unused() {
    let Some(data) = mercury("PolydisperseInsertionBoundarySelfTest.data") else {
        return;
    };
    let restart = restart_particles(&data.with_extension("restart"));
    let mass: f64 = restart.iter().map(|q| 1.0 / q[5]).sum();
    let mom = [2, 3].map(|k| restart.iter().map(|q| q[k] / q[5]).sum::<f64>());
    let scale: f64 = restart.iter().map(|q| q[2].hypot(q[3]) / q[5]).sum();
    let fstat = data.with_extension("fstat");
    for density in [None, Some("5")] {
        let out = crate::support::tempdir(&format!("mercury-restart-{}", density.is_some()));
        let mut args = vec![
            data.to_str().unwrap(),
            "--contacts",
            fstat.to_str().unwrap(),
            "--allow-missing-contacts",
            "--bins",
            "1",
            "--weight",
            "center",
            "--t-min",
            "0.5",
        ];
        if let Some(d) = density {
            args.extend(["--density", d]);
        }
        let (csv, json) = crate::support::average_fields(&args, &out);
        let row = &csv[0];
        assert!(
            (row["rho"] / mass - 1.0).abs() < 1e-9,
            "rho {} vs {mass}",
            row["rho"]
        );
        for (k, a) in ["x", "y"].iter().enumerate() {
            let got = row[&format!("mom_{a}")];
            assert!(
                (got - mom[k]).abs() < 1e-9 * scale,
                "mom_{a} {got} vs {}",
                mom[k]
            );
        }
        let warned = crate::support::warnings(&json)
            .iter()
            .any(|w| w.starts_with("--density 5 is not used"));
        assert_eq!(warned, density.is_some(), "{}", json["warnings"]);
    }
}

/// The 3D self-test's `.restart` has plain `PeriodicBoundary`s normal to x (0..3) and z
/// (0..1) and a `TimeDependentPeriodicBoundary` normal to y, which shifts its images: x and
/// z become periodic, y does not, and a warning names the boundary's line (17). `--periodic`
/// still decides where it is given.
#[test]
fn restart_periodic_boundaries_make_their_axes_periodic() {
    let Some(data) = mercury("TimeDependentPeriodicBoundary3DSelfTest.data") else {
        return;
    };
    let d = data.to_str().unwrap();
    let o = crate::support::run(&["info", "--json", d]);
    assert!(o.status.success());
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["files"][0]["periodic"], "xz");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("TimeDependentPeriodicBoundary3DSelfTest.restart:17: TimeDependentPeriodicBoundary is a periodic boundary granavg cannot image"),
        "{err}"
    );
    let o = crate::support::run(&["info", "--json", "--periodic", "y", d]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["files"][0]["periodic"], "y");
    // Without the restart file (a copy of the .data alone): no axis is periodic.
    let dir = crate::support::tempdir("mercury-no-restart");
    let copy = dir.join("TimeDependentPeriodicBoundary3DSelfTest.data");
    std::fs::copy(&data, &copy).unwrap();
    let o = crate::support::run(&["info", "--json", copy.to_str().unwrap()]);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(j["files"][0].get("periodic").is_none(), "{}", j["files"][0]);
}

/// A damaged or mismatched `.restart` is one error line naming it (or the `.data` row of a
/// species it lacks); the `.restart` itself given as particles says where it goes.
#[test]
fn restart_errors_name_the_file_and_line() {
    let Some(data) = mercury("PolydisperseInsertionBoundarySelfTest.data") else {
        return;
    };
    let restart = std::fs::read_to_string(data.with_extension("restart")).unwrap();
    let dir = crate::support::tempdir("mercury-bad-restart");
    let copy = dir.join("run.data");
    std::fs::copy(&data, &copy).unwrap();
    let c = copy.to_str().unwrap();
    let o = dir.join("out");
    let o = o.to_str().unwrap();
    std::fs::write(
        dir.join("run.restart"),
        restart.replace("id 1 density 1 ", "id 1 density one "),
    )
    .unwrap();
    let e = crate::support::one_error_line(&["average", c, "--out", o, "--quiet"]);
    assert!(
        e.ends_with("run.restart:13: density is 'one', expected a finite number"),
        "{e}"
    );
    // Species 1 removed: the first disk of species 1 is named by its .data line.
    let only0: String = restart
        .lines()
        .filter(|l| !l.starts_with("LinearViscoelasticSpecies id 1 "))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.join("run.restart"), only0).unwrap();
    let e = crate::support::one_error_line(&["average", c, "--out", o, "--quiet"]);
    let text = std::fs::read_to_string(&data).unwrap();
    let line = text
        .lines()
        .position(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            w.len() == 8 && w[7] == "1"
        })
        .unwrap()
        + 1;
    assert!(
        e.contains(&format!("run.data:{line}: info (species) is 1, which ")),
        "{e}"
    );
    assert!(
        e.ends_with("does not define (species 0): give --density"),
        "{e}"
    );
    let e = crate::support::one_error_line(&[
        "average",
        data.with_extension("restart").to_str().unwrap(),
        "--out",
        o,
    ]);
    assert!(e.ends_with("a MercuryDPM restart file: granavg reads its species' densities and periodic boundaries by itself beside the .data file of the same name (give the .data file)"), "{e}");
}
