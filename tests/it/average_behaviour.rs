//! `granavg average` as a user sees it, checked against hand calculations: a box that
//! changes between snapshots, the time window on the command line, the provenance in
//! fields.json, the summary and `--quiet`, and the unit of every column (by scaling).

use crate::engine_scenes::{hexagonal, Lcg};
use crate::support::{run, tempdir, warnings};
use granavg::engine::{AverageConfig, Averager, FieldTable};
use granavg::model::{Dimension, Real, SimBox, Snapshot, Vector};
use granavg::volumes::GeometrySpec;
use granavg_readers::lammps::DumpWriter;
use serde_json::Value;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

const A: Real = 0.02;

/// Two 2D snapshots of four disks (radius A, mass 1) on y = 0.5 in a non-periodic box that
/// shrinks along x from [0, 2] (TIMESTEP 0) to [0, 1.6] (TIMESTEP 100), the disks moving
/// with it: x = 0.3, 0.7, 1.3, 1.7, then 0.8 times that (0.24, 0.56, 1.04, 1.36).
fn shrinking_box(dir: &Path) -> PathBuf {
    let path = dir.join("dump.shrinking");
    let mut w = DumpWriter::new(std::fs::File::create(&path).unwrap());
    for (step, f) in [(0u64, 1.0), (100, 0.8)] {
        let mut s = Snapshot {
            timestep: step,
            dimension: Dimension::Two,
            sim_box: SimBox::orthogonal(
                Vector::new(0.0, 0.0, -0.5),
                Vector::new(2.0 * f, 1.0, 0.5),
                [false; 3],
            ),
            ..Snapshot::default()
        };
        s.particles.radius.start();
        s.particles.mass.start();
        s.particles.velocity.start();
        for (i, x) in [0.3, 0.7, 1.3, 1.7].iter().enumerate() {
            s.particles.id.push(i as u64 + 1);
            s.particles.position.push(Vector::new(x * f, 0.5, 0.0));
            s.particles.radius.push(A);
            s.particles.mass.push(1.0);
            s.particles.velocity.push(Vector::new(i as Real, 0.0, 0.0));
        }
        w.write(&s).unwrap();
    }
    w.finish().unwrap();
    path
}

/// Runs `average` on `dump` with `args`; returns fields.json.
fn average_json(dump: &Path, args: &[&str], out: &Path) -> Value {
    let mut all = vec!["average", dump.to_str().unwrap()];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", out.to_str().unwrap(), "--quiet"]);
    let o = run(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_str(&std::fs::read_to_string(out.join("fields.json")).unwrap()).unwrap()
}

fn column(json: &Value, name: &str) -> Vec<Real> {
    json["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[name].as_f64().unwrap_or(Real::NAN))
        .collect()
}

#[track_caller]
fn assert_close(got: &[Real], want: &[Real], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}");
    for (g, w) in got.iter().zip(want) {
        assert!(
            (g - w).abs() <= 1e-14 * w.abs().max(1e-3),
            "{what}: {got:?} vs {want:?}"
        );
    }
}

#[test]
fn a_shrinking_box_keeps_the_first_boxs_volumes_fixed_in_space() {
    let dir = tempdir("average_shrinking_box");
    let dump = shrinking_box(&dir);
    // Volumes of the first box: 4 bins of 0.5 × 1. TIMESTEP 0 has one disk per bin;
    // TIMESTEP 100 has disks in bins 0, 1, 2, 2 and none in bin 3 (it lies outside the
    // box then, and counts as empty). ν = (mean count) π A² / 0.5.
    let unit = PI * A * A / 0.5;
    let json = average_json(&dump, &["--bins", "4"], &dir.join("default"));
    assert_eq!(json["snapshots_used"], 2);
    assert_close(
        &column(&json, "nu"),
        &[unit, unit, 1.5 * unit, 0.5 * unit],
        "nu",
    );
    assert_eq!(column(&json, "x_hi"), [0.5, 1.0, 1.5, 2.0]);
    // Bin 2: the disk with v = 2 twice and the one with v = 3 once: v = 7/3.
    assert_close(&column(&json, "v_x")[2..3], &[7.0 / 3.0], "v_x");
    let w = warnings(&json);
    assert!(
        w.iter()
            .any(|w| w.contains("box changes (first at TIMESTEP 100)")
                && w.contains("fixed in space")
                && w.contains("first snapshot used")),
        "{w:?}"
    );
    // --box fixes the region explicitly: the first box itself gives the same numbers…
    let json = average_json(
        &dump,
        &["--bins", "4", "--box", "0,2,0,1"],
        &dir.join("box"),
    );
    assert_close(
        &column(&json, "nu"),
        &[unit, unit, 1.5 * unit, 0.5 * unit],
        "nu with --box",
    );
    let w = warnings(&json);
    assert!(
        w.iter()
            .any(|w| w.contains("box changes") && w.contains("those of --box")),
        "{w:?}"
    );
    // …and the last box, 4 bins of 0.4: TIMESTEP 0 puts disks in bins 0, 1, 3 (1.7 is
    // outside), TIMESTEP 100 in bins 0, 1, 2, 3. ν = (mean count) π A² / 0.4.
    let json = average_json(
        &dump,
        &["--bins", "4", "--box", "0,1.6,0,1"],
        &dir.join("last"),
    );
    let unit = PI * A * A / 0.4;
    assert_close(
        &column(&json, "nu"),
        &[unit, unit, 0.5 * unit, unit],
        "nu with the last box",
    );
    // A window that starts after the change: the volumes are those of the first snapshot
    // used (TIMESTEP 100, box [0, 1.6]: bins of 0.4, one disk in each), and the box does not
    // change among the snapshots used, so nothing is said about it.
    let json = average_json(
        &dump,
        &["--bins", "4", "--dt", "1", "--t-min", "50"],
        &dir.join("window"),
    );
    assert_eq!(json["snapshots_used"], 1);
    assert_close(&column(&json, "x_hi"), &[0.4, 0.8, 1.2, 1.6], "x_hi");
    assert_close(&column(&json, "nu"), &[unit; 4], "nu in the late window");
    let w = warnings(&json);
    assert!(w.iter().all(|w| !w.contains("box changes")), "{w:?}");
    // 2D rings depend on no part of the box: its change moves no volume and is not warned
    // about. Rings of 0.2 about (1, 0.5): the disks at distance 0.7, 0.3, 0.3, 0.7, then
    // 0.76, 0.44, 0.04, 0.36 from it land in rings 3, 1, 1, 3, then 3, 2, 0, 1.
    let json = average_json(
        &dump,
        &[
            "--geometry",
            "cylindrical",
            "--center",
            "1,0.5",
            "--r-max",
            "0.8",
            "--bins",
            "4",
            "--weight",
            "center",
        ],
        &dir.join("rings"),
    );
    let w = warnings(&json);
    assert!(w.iter().all(|w| !w.contains("box changes")), "{w:?}");
    let area = |i: usize| PI * (0.2 * (i + 1) as Real).powi(2) - PI * (0.2 * i as Real).powi(2);
    let counts = [0.5, 1.5, 0.5, 1.5];
    let nu = column(&json, "nu");
    for i in 0..4 {
        let want = counts[i] * PI * A * A / area(i);
        assert!(
            (nu[i] - want).abs() < 1e-14,
            "ring {i}: {} vs {want}",
            nu[i]
        );
    }
}

#[test]
fn time_window_and_every_on_the_command_line_and_provenance() {
    let dir = tempdir("average_window_cli");
    let dump = shrinking_box(&dir);
    let unit = PI * A * A / 0.5;
    // --dt turns TIMESTEPs 0 and 100 into times 0 and 0.1: --t-min 0.05 keeps TIMESTEP 100.
    let args = ["--bins", "4", "--dt", "1e-3", "--t-min", "0.05"];
    let out = dir.join("late");
    let json = average_json(&dump, &args, &out);
    assert_eq!(json["snapshots_used"], 1);
    assert_eq!(json["time_window"], serde_json::json!([0.1, 0.1]));
    assert_eq!(json["timestep_window"], serde_json::json!([100, 100]));
    // The volumes are those of the snapshot used: bins of 0.4 over [0, 1.6], one disk each.
    assert_close(&column(&json, "nu"), &[PI * A * A / 0.4; 4], "nu");
    // Provenance: the command as run, the input with its format and snapshots read.
    let cmd: Vec<&str> = json["command"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(cmd[1], "average");
    assert_eq!(cmd[2], dump.to_str().unwrap());
    assert_eq!(&cmd[3..9], &args);
    let inputs = json["inputs"].as_array().unwrap();
    assert_eq!(inputs.len(), 1);
    assert_eq!(inputs[0]["path"], dump.to_str().unwrap());
    assert_eq!(
        inputs[0]["paths"],
        serde_json::json!([dump.to_str().unwrap()])
    );
    assert_eq!(
        inputs[0]["snapshots"], 2,
        "both were read, one was in the window"
    );
    // The registered name of the format (readers::format::FORMATS).
    assert_eq!(inputs[0]["format"], "lammps-dump-custom");
    assert_eq!(json["geometry"]["kind"], "cartesian");
    assert_eq!(json["geometry"]["bins"], serde_json::json!([4]));
    assert_eq!(json["weight"], "slices");
    assert_eq!(json["dimension"], 2);
    assert_eq!(json["granavg"], env!("CARGO_PKG_VERSION"));
    // Every column written has a description and a unit.
    let columns = json["columns"].as_object().unwrap();
    let row = json["rows"][0].as_object().unwrap();
    assert_eq!(columns.len(), row.len());
    for (name, c) in columns {
        assert!(row.contains_key(name), "{name}");
        assert!(!c["unit"].as_str().unwrap().is_empty(), "{name}");
        assert!(!c["description"].as_str().unwrap().is_empty(), "{name}");
    }
    // --every 2 keeps the 1st snapshot of the window (TIMESTEP 0): one disk per bin.
    let json = average_json(&dump, &["--bins", "4", "--every", "2"], &dir.join("every"));
    assert_eq!(json["snapshots_used"], 1);
    assert_eq!(json["timestep_window"], serde_json::json!([0, 0]));
    assert_close(&column(&json, "nu"), &[unit; 4], "nu --every 2");
    // Without --dt the dump carries no times, so time_window is undefined; the TIMESTEPs
    // used are known all the same.
    let json = average_json(&dump, &["--bins", "4"], &dir.join("all"));
    assert_eq!(json["snapshots_used"], 2);
    assert_eq!(json["time_window"], serde_json::Value::Null);
    assert_eq!(json["timestep_window"], serde_json::json!([0, 100]));
    // --t-max 0.05 keeps TIMESTEP 0 only as well.
    let json = average_json(
        &dump,
        &["--bins", "4", "--dt", "1e-3", "--t-max", "0.05"],
        &dir.join("early"),
    );
    assert_eq!(json["time_window"], serde_json::json!([0.0, 0.0]));
    assert_close(&column(&json, "nu"), &[unit; 4], "nu --t-max");
}

#[test]
fn summary_on_stderr_unless_quiet() {
    let dir = tempdir("average_quiet");
    let dump = shrinking_box(&dir);
    let out = dir.join("out");
    let base = [
        "average",
        dump.to_str().unwrap(),
        "--bins",
        "4",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = run(&base);
    assert!(o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "averaged 2 snapshots into 4 volumes: {}",
            out.display()
        )),
        "{err}"
    );
    assert!(err.contains("warning: the box changes"), "{err}");
    assert!(o.stdout.is_empty());
    let mut quiet = base.to_vec();
    quiet.push("--quiet");
    let o = run(&quiet);
    assert!(o.status.success());
    assert!(o.stderr.is_empty() && o.stdout.is_empty(), "{:?}", o.stderr);
}

/// Exponents (length, mass, time) of a unit as fields.json writes it: the hand-made
/// table of what each unit string means in SI.
fn exponents(unit: &str) -> [i32; 3] {
    match unit {
        "1" | "rad" => [0, 0, 0],
        "m" => [1, 0, 0],
        "kg/m^3" => [-3, 1, 0],
        "m/s" => [1, 0, -1],
        "kg/(m^2 s)" => [-2, 1, -1],
        "J/m^3" | "Pa" => [-1, 1, -2],
        "rad/s" | "1/s" => [0, 0, -1],
        "N/m" => [0, 1, -2],
        other => panic!("unit {other:?} is not in the test's table"),
    }
}

/// A disordered 2D periodic lattice with velocities, spins and tangential history,
/// expressed in units scaled by (length L, mass M, time T), snapshot `k` of 4.
fn scene(k: u64, [l, m, t]: [Real; 3]) -> Snapshot {
    let mut lat = hexagonal(12, 8, 1.0, 0.02, 1.0e3);
    let s = &mut lat.snap;
    s.timestep = k;
    let mut rng = Lcg(11 + k);
    let n = s.particles.len();
    let nc = s.contacts.len();
    let force = m * l / (t * t);
    for f in s.contacts.force.get_mut().unwrap() {
        *f = (*f + Vector::new(rng.next() - 0.5, rng.next() - 0.5, 0.0)) * force;
    }
    for x in s.particles.position.iter_mut() {
        *x *= l;
    }
    for a in s.particles.radius.get_mut().unwrap() {
        *a *= l;
    }
    for p in s.particles.mass.get_mut().unwrap() {
        *p *= m;
    }
    s.sim_box.lo *= l;
    s.sim_box.hi *= l;
    let v: Vec<Vector> = (0..n)
        .map(|i| Vector::new(rng.next() + 0.01 * i as Real, rng.next(), 0.0) * (l / t))
        .collect();
    s.particles.velocity.start().extend(v);
    let w: Vec<Vector> = (0..n)
        .map(|_| Vector::new(0.0, 0.0, rng.next() / t))
        .collect();
    s.particles.omega.start().extend(w);
    let h: Vec<Vector> = (0..nc)
        .map(|_| Vector::new(rng.next(), rng.next(), 0.0) * (1e-3 * l))
        .collect();
    s.contacts.history.start().extend(h);
    lat.snap
}

fn scaled_table(scale: [Real; 3]) -> FieldTable {
    let first = scene(0, scale);
    let spec = GeometrySpec::cartesian(Some("3,2"), None).unwrap();
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.height = 0.5 * scale[0];
    let mut av = Averager::new(spec.build(&first.sim_box, Dimension::Two).unwrap(), cfg);
    for k in 0..4 {
        assert!(av.add_snapshot(&scene(k, scale)).unwrap());
    }
    av.finish()
}

#[test]
fn every_unit_is_the_one_the_formulas_give_under_a_change_of_units() {
    // The same scene in units where lengths are 2, masses 3 and times 5 times smaller:
    // every column with unit m^a kg^b s^c must come out 2^a 3^b 5^c times larger.
    let (l, m, t) = (2.0, 3.0, 5.0);
    let base = scaled_table([1.0, 1.0, 1.0]);
    let scaled = scaled_table([l, m, t]);
    assert_eq!(base.names(), scaled.names());
    let mut checked = 0;
    for (c, spec) in base.columns.iter().enumerate() {
        let [a, b, e] = exponents(&spec.unit);
        let factor = Real::powi(l, a) * Real::powi(m, b) * Real::powi(t, e);
        let size = base
            .rows
            .iter()
            .map(|r| r[c].abs())
            .filter(|x| x.is_finite())
            .fold(0.0, Real::max);
        for (r, (x, y)) in base.rows.iter().zip(&scaled.rows).enumerate() {
            let (x, y) = (x[c], y[c]);
            if x.is_nan() || y.is_nan() {
                assert!(
                    x.is_nan() && y.is_nan(),
                    "{} row {r}: {x} vs {y}",
                    spec.name
                );
                continue;
            }
            assert!(
                (y - factor * x).abs() <= 1e-9 * factor * size,
                "{} [{}] row {r}: {y:e} vs {factor} × {x:e}",
                spec.name,
                spec.unit
            );
            checked += (x != 0.0) as usize;
        }
    }
    // Nearly everything is finite and non-zero, so nearly every unit is really checked.
    let finite: Vec<&str> = base
        .columns
        .iter()
        .enumerate()
        .filter(|(c, _)| base.rows.iter().any(|r| r[*c].is_finite() && r[*c] != 0.0))
        .map(|(_, s)| s.name.as_str())
        .collect();
    for name in [
        "kappa_zx",
        "couple_zy",
        "torque_resistance",
        "eps_xy",
        "gradv_xy",
        "omega_star_z",
        "sigma_xy_sem",
        "ekin",
        "mom_y",
    ] {
        assert!(finite.contains(&name), "{name} is not checked");
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn progress_bar_on_a_terminal_and_none_with_quiet() {
    // indicatif draws only on a terminal: `script` (util-linux) gives the run a pseudo-terminal
    // and records what it shows.
    if crate::support::engine(&["script"]).is_none() {
        return;
    }
    let dir = tempdir("average_progress");
    let dump = shrinking_box(&dir);
    let shown = |quiet: bool| {
        let log = dir.join(if quiet { "quiet.log" } else { "bar.log" });
        let cmd = format!(
            "{} average {} --bins 4 --out {}{}",
            env!("CARGO_BIN_EXE_granavg"),
            dump.display(),
            dir.join("out").display(),
            if quiet { " --quiet" } else { "" }
        );
        let o = std::process::Command::new("script")
            .args(["-qec", &cmd, log.to_str().unwrap()])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(&log).unwrap()
    };
    let bar = shown(false);
    // The bar counts the snapshots averaged (indicatif may skip redraws, so any count), then
    // the summary.
    assert!(bar.contains(" snapshots averaged ("), "{bar}");
    assert!(bar.contains("averaged 2 snapshots into 4 volumes"), "{bar}");
    let quiet = shown(true);
    assert!(
        !quiet.contains("snapshots averaged") && !quiet.contains("averaged 2"),
        "{quiet}"
    );
}

#[test]
fn kt_on_the_command_line_gives_the_curvature_where_files_carry_no_history() {
    // A disk (radius a1 = 1, centre (5, 5)) touching two disks (radius a2 = 0.6) along +x and
    // +y at centre distance d = a1 + a2 − δ, in a 20 × 20 box (V = 400, H = 1). The force on
    // the central disk at each contact is −k δ n − k_t s t (t = ẑ × n): its tangential part
    // gives ξ = −F_t/k_t = s t. Contact file: id1 id2 fx fy fz, no history column.
    let (a1, a2, delta, s, k, kt) = (1.0, 0.6, 0.05, 0.002, 1.0e3, 400.0);
    let d = a1 + a2 - delta;
    let dir = tempdir("average_kt");
    let mut snap = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(
            Vector::new(0.0, 0.0, -0.5),
            Vector::new(20.0, 20.0, 0.5),
            [false; 3],
        ),
        ..Snapshot::default()
    };
    let c = Vector::new(5.0, 5.0, 0.0);
    snap.particles.id.extend([1, 2, 3]);
    snap.particles
        .position
        .extend([c, c + Vector::x() * d, c + Vector::y() * d]);
    snap.particles.radius.start().extend([a1, a2, a2]);
    snap.particles.mass.start().extend([1.0; 3]);
    let dump = dir.join("dump.p");
    let mut w = DumpWriter::new(std::fs::File::create(&dump).unwrap());
    w.write(&snap).unwrap();
    w.finish().unwrap();
    let mut contacts = String::from(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS ff ff ff\n0 20\n0 20\n-0.5 0.5\nITEM: ENTRIES c_c[1] c_c[2] c_c[3] c_c[4] c_c[5]\n",
    );
    for (id2, n) in [(2, Vector::x()), (3, Vector::y())] {
        let t = Vector::z().cross(&n);
        let f = -n * (k * delta) - t * (kt * s);
        contacts.push_str(&format!("1 {id2} {:e} {:e} {:e}\n", f.x, f.y, f.z));
    }
    let cfile = dir.join("dump.c");
    std::fs::write(&cfile, contacts).unwrap();
    let base = [
        "--contacts",
        cfile.to_str().unwrap(),
        "--contact-columns",
        "id1=1,id2=2,force=3:5",
        "--weight",
        "center",
    ];
    // Without history and without --kt, κ is NaN with a warning.
    let json = average_json(&dump, &base, &dir.join("no-kt"));
    assert!(json["rows"][0]["kappa_zx"].is_null());
    assert!(
        warnings(&json).iter().any(|w| w.contains("--kt")),
        "{:?}",
        warnings(&json)
    );
    // With --kt (the hand calculation of engine_lattice::couple_stress_and_curvature_of_unequal_disks):
    // l1 = a1 d/(a1 + a2), l2 = a2 d/(a1 + a2); κ_z· = (l1² − l2²) s/(a1² + a2²),
    // M_z· = k_t s (l1² − l2²)/V, |M|/|κ| = k_t (a1² + a2²)/V.
    let mut with = base.to_vec();
    with.extend_from_slice(&["--kt", "400"]);
    let json = average_json(&dump, &with, &dir.join("kt"));
    let row = &json["rows"][0];
    let (l1, l2) = (a1 * d / (a1 + a2), a2 * d / (a1 + a2));
    let kappa = (l1 * l1 - l2 * l2) * s / (a1 * a1 + a2 * a2);
    let couple = kt * s * (l1 * l1 - l2 * l2) / 400.0;
    for b in ["x", "y"] {
        let got = row[format!("kappa_z{b}")].as_f64().unwrap();
        assert!(
            (got - kappa).abs() <= 1e-12 * kappa,
            "kappa_z{b}: {got:e} vs {kappa:e}"
        );
        let got = row[format!("couple_z{b}")].as_f64().unwrap();
        assert!(
            (got - couple).abs() <= 1e-12 * couple,
            "couple_z{b}: {got:e} vs {couple:e}"
        );
    }
    let tr = row["torque_resistance"].as_f64().unwrap();
    let want = kt * (a1 * a1 + a2 * a2) / 400.0;
    assert!((tr - want).abs() <= 1e-12 * want, "{tr:e} vs {want:e}");
}
