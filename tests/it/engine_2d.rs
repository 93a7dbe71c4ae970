//! LAMMPS in 2D (`fixtures/lammps/2d/`): granavg's whole-box fields against LAMMPS' own
//! pressure tensors (virial, kinetic, both), its `fix ave/time` means over the dumped steps,
//! the standard errors by hand from the per-step pressures, and ν, ρ, spin and couple stress
//! by hand from the dumps (2D masses with and without `set density/disc`).

use crate::support::{average_fields, repo, series_csv, tempdir, CsvRow};
use std::collections::HashMap;
use std::path::PathBuf;

fn dir() -> PathBuf {
    repo().join("fixtures/lammps/2d")
}

/// The thermo rows of the dumped run (the last `Step` block of log.2d), by column name.
fn thermo() -> Vec<HashMap<String, f64>> {
    let log = std::fs::read_to_string(dir().join("log.2d")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let head = lines.iter().rposition(|l| l.starts_with("Step")).unwrap();
    let names: Vec<&str> = lines[head].split_whitespace().collect();
    let rows: Vec<HashMap<String, f64>> = lines[head + 1..]
        .iter()
        .map_while(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .map(|x| x.parse().ok())
                .collect::<Option<_>>()?;
            (v.len() == names.len()).then(|| names.iter().map(|n| n.to_string()).zip(v).collect())
        })
        .collect();
    assert_eq!(rows.len(), 11, "steps 0, 100, ..., 1000");
    rows
}

/// The values of the one row of a `fix ave/time` file (after the TimeStep column).
fn ave_time(name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir().join(name)).unwrap();
    let row = text.lines().find(|l| !l.starts_with('#')).unwrap();
    let v: Vec<f64> = row.split_whitespace().map(|x| x.parse().unwrap()).collect();
    assert_eq!(v[0], 1000.0);
    v[1..].to_vec()
}

/// Mean of thermo column `col` over the rows at `steps`.
fn mean(th: &[HashMap<String, f64>], col: &str, steps: &[u64]) -> f64 {
    let x: Vec<f64> = rows_at(th, steps).map(|r| r[col]).collect();
    x.iter().sum::<f64>() / x.len() as f64
}

/// The standard error of the mean of `col` over `steps`, sqrt(Σ (x − x̄)² / (n (n − 1))): what
/// docs/formulas.md gives with one snapshot per block (fewer than 32 snapshots).
fn sem(th: &[HashMap<String, f64>], col: &str, steps: &[u64]) -> f64 {
    let x: Vec<f64> = rows_at(th, steps).map(|r| r[col]).collect();
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n * (n - 1.0))).sqrt()
}

fn rows_at<'a>(
    th: &'a [HashMap<String, f64>],
    steps: &'a [u64],
) -> impl Iterator<Item = &'a HashMap<String, f64>> {
    th.iter().filter(|r| steps.contains(&(r["Step"] as u64)))
}

fn close(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        (got - want).abs() <= rel * want.abs(),
        "{what}: granavg {got:e}, LAMMPS / by hand {want:e} (rel {:.1e})",
        (got - want).abs() / want.abs()
    );
}

/// `granavg average` on the fixture's dumps (`particles` from `sub`), one volume over the box.
fn whole_box(sub: &str, extra: &[&str], out: &str) -> (CsvRow, serde_json::Value) {
    let d = dir();
    let p = d.join(sub).join("dump.particles");
    let c = d.join("dump.contacts");
    let s = d.join("in.2d");
    let (p, c, s) = (
        p.to_str().unwrap(),
        c.to_str().unwrap(),
        s.to_str().unwrap(),
    );
    let mut args = vec![p, "--contacts", c, "--input-script", s, "--bins", "1"];
    args.extend_from_slice(extra);
    let (rows, json) = average_fields(&args, &tempdir(out));
    (rows.into_iter().next().unwrap(), json)
}

/// LAMMPS' elapsed time at a dumped step: in.2d runs 20000 + 5000 + 200 steps of 1e-5 s,
/// then `reset_timestep 0` and the dumped run; LAMMPS' time goes on across the reset (as
/// its dump TIME does, fixtures/lammps/reset-timestep). The steps before are read from
/// log.2d's "for N steps" lines, all but the last run's.
fn time_of_dumped_step(step: u64) -> f64 {
    let log = std::fs::read_to_string(dir().join("log.2d")).unwrap();
    let runs: Vec<u64> = log
        .lines()
        .filter(|l| l.starts_with("Loop time of"))
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            let at = w.iter().position(|x| *x == "for").unwrap();
            w[at + 1].parse().unwrap()
        })
        .collect();
    assert_eq!(runs, [20000, 5000, 200, 1000], "the runs of log.2d");
    let before: u64 = runs[..runs.len() - 1].iter().sum();
    before as f64 * 1e-5 + step as f64 * 1e-5
}

const ALL: [u64; 11] = [0, 100, 200, 300, 400, 500, 600, 700, 800, 900, 1000];

/// LAMMPS' 2D pressure is (1/area) Σ (virial + m v v); granavg's 2D volume is area × H, H = 1
/// by default: σ_ab = P_ba (virial), sigdyn = P (ke), their sum the full pressure, ekin = KE /
/// area. `--dimension auto` finds 2D from z = vz = 0.
#[test]
fn whole_box_stress_is_lammps_2d_pressure_per_area() {
    let th = thermo();
    let (f, json) = whole_box("", &[], "e2d_whole");
    assert_eq!(json["dimension"], 2);
    assert_eq!(json["snapshots_used"], 11);
    for (g, e) in [
        ("xx", 1),
        ("yy", 2),
        ("yx", 4), // pxy = σ_yx (force index first)
    ] {
        let (s, d) = (format!("sigma_{g}"), format!("sigdyn_{g}"));
        let (pv, pk, pf) = (
            format!("c_pv[{e}]"),
            format!("c_pk[{e}]"),
            format!("c_pf[{e}]"),
        );
        close(&s, f[&s], mean(&th, &pv, &ALL), 1e-13);
        close(&d, f[&d], mean(&th, &pk, &ALL), 1e-13);
        close(
            &format!("{s} + {d}"),
            f[&s] + f[&d],
            mean(&th, &pf, &ALL),
            1e-13,
        );
    }
    let area = th[0]["Volume"];
    close("ekin", f["ekin"], mean(&th, "KinEng", &ALL) / area, 1e-13);
}

/// `--t-min`/`--t-max`/`--dt`/`--every` select the steps LAMMPS' `fix ave/time` averaged, and
/// the time-averaged whole-box σ is LAMMPS' own average over them; the standard errors are
/// those of the per-step pressures (one snapshot per block).
#[test]
fn time_windows_are_lammps_fix_ave_time_and_sems_are_those_of_the_steps() {
    let th = thermo();
    let all = ave_time("ave.all"); // pv 1 2 4, pk 1 2 4 over 100..1000
    let (f, json) = whole_box("", &["--dt", "1", "--t-min", "100"], "e2d_w");
    assert_eq!(json["snapshots_used"], 10);
    for (i, c) in [
        "sigma_xx",
        "sigma_yy",
        "sigma_yx",
        "sigdyn_xx",
        "sigdyn_yy",
        "sigdyn_yx",
    ]
    .iter()
    .enumerate()
    {
        close(c, f[*c], all[i], 1e-13);
    }
    let steps = &ALL[1..];
    for (c, e) in [
        ("sigma_xx", "c_pv[1]"),
        ("sigma_yy", "c_pv[2]"),
        ("sigma_yx", "c_pv[4]"),
        ("sigdyn_xx", "c_pk[1]"),
    ] {
        close(
            &format!("{c}_sem"),
            f[&format!("{c}_sem")],
            sem(&th, e, steps),
            1e-10,
        );
    }
    let every2 = ave_time("ave.every2"); // 200, 400, ..., 1000
    let (f, json) = whole_box(
        "",
        &["--dt", "1", "--t-min", "200", "--every", "2"],
        "e2d_e2",
    );
    assert_eq!(json["snapshots_used"], 5);
    for (i, c) in ["sigma_xx", "sigma_yy", "sigma_yx"].iter().enumerate() {
        close(c, f[*c], every2[i], 1e-13);
    }
    let steps = [200, 400, 600, 800, 1000];
    close(
        "every 2: sigma_xx_sem",
        f["sigma_xx_sem"],
        sem(&th, "c_pv[1]", &steps),
        1e-10,
    );
    // Times from --dt 1e-5: [0.002, 0.006] is steps 200..600, both ends included.
    let (f, _) = whole_box(
        "",
        &["--dt", "1e-5", "--t-min", "0.002", "--t-max", "0.006"],
        "e2d_t",
    );
    let steps = [200, 300, 400, 500, 600];
    close(
        "t in [2e-3, 6e-3]: sigma_xx",
        f["sigma_xx"],
        mean(&th, "c_pv[1]", &steps),
        1e-13,
    );
}

/// `--series`: each row of series.csv is one dumped step averaged alone, and over one volume
/// holding the periodic box it is LAMMPS' own pressure at that step (virial and kinetic);
/// the time window and `--every` pick the same steps as for fields.csv, `time` is TIMESTEP ×
/// the input script's `timestep`, and the mean of the rows is fields.csv's value (ν, σ: sums over snapshots of
/// one fixed volume).
#[test]
fn series_rows_are_lammps_pressures_of_each_dumped_step() {
    let th = thermo();
    let out = "e2d_series";
    let (f, json) = whole_box("", &["--series"], out);
    // whole_box's folder (tempdir would empty it).
    let rows = series_csv(&PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(out));
    assert_eq!(rows.len(), 11, "one row per snapshot (one volume)");
    assert_eq!(json["series"]["path"], "series.csv");
    assert_eq!(json["series"]["snapshots"], 11);
    for (k, (row, step)) in rows.iter().zip(ALL).enumerate() {
        assert_eq!((row["snapshot"], row["timestep"]), (k as f64, step as f64));
        // No --dt and no time in the files: the times are LAMMPS' own elapsed time, which
        // goes on across the script's reset_timestep (fixtures/lammps/reset-timestep).
        close(
            &format!("step {step}: time"),
            row["time"],
            time_of_dumped_step(step),
            1e-15,
        );
        let at = th.iter().find(|r| r["Step"] == step as f64).unwrap();
        for (g, e) in [("xx", 1), ("yy", 2), ("yx", 4)] {
            let (s, d) = (format!("sigma_{g}"), format!("sigdyn_{g}"));
            close(
                &format!("step {step}: {s}"),
                row[&s],
                at[&format!("c_pv[{e}]")],
                1e-13,
            );
            close(
                &format!("step {step}: {d}"),
                row[&d],
                at[&format!("c_pk[{e}]")],
                1e-13,
            );
        }
        assert!(
            !row.contains_key("sigma_xx_sem"),
            "no standard errors per snapshot"
        );
    }
    for c in ["nu", "rho", "sigma_xx", "sigma_yx", "fabric_xx", "ekin"] {
        let mean = rows.iter().map(|r| r[c]).sum::<f64>() / 11.0;
        close(&format!("mean of series {c}"), mean, f[c], 1e-13);
    }
    let out = "e2d_series_window";
    let (_, json) = whole_box(
        "",
        &[
            "--series", "--dt", "1e-5", "--t-min", "0.002", "--every", "2",
        ],
        out,
    );
    // whole_box's folder (tempdir would empty it).
    let rows = series_csv(&PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(out));
    assert_eq!(json["series"]["snapshots"], 5);
    let steps = [200u64, 400, 600, 800, 1000];
    for (row, step) in rows.iter().zip(steps) {
        assert_eq!(row["timestep"], step as f64);
        close("time", row["time"], step as f64 * 1e-5, 1e-15);
        let at = th.iter().find(|r| r["Step"] == step as f64).unwrap();
        close("sigma_yy", row["sigma_yy"], at["c_pv[2]"], 1e-13);
    }
    assert_eq!(rows.len(), 5);
}

/// A window's ends hold the steps they name, although TIMESTEP × dt is a binary product:
/// 900 × 1e-5 is 0.009000000000000001, above `--t-max 0.009`, and step 900 was left out
/// (alone, the window was empty and the run an error) until the ends got a tolerance of
/// 1e-12 of the time.
#[test]
fn window_ends_hold_the_steps_they_name_despite_binary_rounding() {
    assert!(
        std::hint::black_box(900.0) * 1e-5 > 0.009,
        "the product this test is about"
    );
    let th = thermo();
    let (f, json) = whole_box(
        "",
        &["--dt", "1e-5", "--t-min", "0.009", "--t-max", "0.009"],
        "e2d_edge_one",
    );
    assert_eq!(json["snapshots_used"], 1);
    close(
        "sigma_xx at step 900",
        f["sigma_xx"],
        mean(&th, "c_pv[1]", &[900]),
        1e-13,
    );
    let (f, json) = whole_box(
        "",
        &["--dt", "1e-5", "--t-min", "0.007", "--t-max", "0.009"],
        "e2d_edge_three",
    );
    assert_eq!(json["snapshots_used"], 3);
    close(
        "sigma_xx over 700..900",
        f["sigma_xx"],
        mean(&th, "c_pv[1]", &[700, 800, 900]),
        1e-13,
    );
}

/// One snapshot block of a dump: the column names and rows.
struct Block {
    cols: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Block {
    fn col(&self, name: &str) -> Vec<f64> {
        let i = self.cols.iter().position(|c| c == name).unwrap();
        self.rows.iter().map(|r| r[i]).collect()
    }
}

fn dump(path: PathBuf) -> Vec<Block> {
    let text = std::fs::read_to_string(path).unwrap();
    let l: Vec<&str> = text.lines().collect();
    let mut out = vec![];
    let mut i = 0;
    while i < l.len() {
        let n: usize = l[i + 3].trim().parse().unwrap();
        let cols = l[i + 8]
            .split_whitespace()
            .skip(2)
            .map(str::to_string)
            .collect();
        let rows = l[i + 9..i + 9 + n]
            .iter()
            .map(|r| r.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .collect();
        out.push(Block { cols, rows });
        i += 9 + n;
    }
    out
}

const AREA: f64 = 0.0136 * 0.0136;
const PI: f64 = std::f64::consts::PI;

/// ν = Σ π a² / area whatever the masses; ρ from the file's masses: LAMMPS' `density/disc`
/// gives m = π a² ρ (ρ = 2500 ν), read_data's 2D default m = 4/3 π a³ ρ (a sphere's);
/// `--height` divides σ and ρ by H and leaves ν and ε.
#[test]
fn nu_rho_and_the_masses_of_lammps_2d_disks() {
    let snaps = dump(dir().join("dump.particles"));
    let nu: f64 = snaps
        .iter()
        .map(|b| b.col("radius").iter().map(|a| PI * a * a).sum::<f64>() / AREA)
        .sum::<f64>()
        / snaps.len() as f64;
    let (f, _) = whole_box("", &[], "e2d_nu");
    close("nu", f["nu"], nu, 1e-14);
    // density/disc: every mass is π a² 2500
    for b in &snaps {
        for (m, a) in b.col("mass").iter().zip(b.col("radius")) {
            close("density/disc mass", *m, PI * a * a * 2500.0, 1e-15);
        }
    }
    close("rho (density/disc)", f["rho"], 2500.0 * nu, 1e-14);
    let sphere = dump(dir().join("sphere/dump.particles"));
    let rho_sphere: f64 = sphere
        .iter()
        .map(|b| {
            b.col("radius")
                .iter()
                .map(|a| 4.0 / 3.0 * PI * a.powi(3) * 2500.0)
                .sum::<f64>()
                / AREA
        })
        .sum::<f64>()
        / sphere.len() as f64;
    let (fs, _) = whole_box("sphere", &[], "e2d_sphere");
    close(
        "rho (read_data sphere masses)",
        fs["rho"],
        rho_sphere,
        1e-14,
    );
    close("nu (sphere masses)", fs["nu"], nu, 1e-14);
    let (fh, _) = whole_box("", &["--height", "2"], "e2d_h2");
    close(
        "--height 2: sigma_xx",
        fh["sigma_xx"],
        f["sigma_xx"] / 2.0,
        1e-15,
    );
    close("--height 2: rho", fh["rho"], f["rho"] / 2.0, 1e-15);
    close("--height 2: nu", fh["nu"], f["nu"], 1e-15);
    close("--height 2: eps_xx", fh["eps_xx"], f["eps_xx"], 1e-14);
}

/// Spin density Σ π a² ω_z / area; couple stress M_zB = −(1/A) Σ_p Σ_c (l × f)_z l_B by hand
/// from `pair/local` (l from the centre to the contact point that splits the centre line as
/// a1 : a2, f = fn + ft). The reading of the columns is checked first: with LAMMPS' own lever
/// arm a − δ/2 and rolling torques ±R_eff n × f_r, the contacts give every dumped `tqz`.
/// The rolling torques are not in M, and granavg says so.
#[test]
fn spin_and_couple_stress_of_lammps_2d_disks_with_rolling_resistance() {
    let parts = dump(dir().join("dump.particles"));
    let conts = dump(dir().join("dump.contacts"));
    let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
    let (mut spin, mut m) = (0.0, [0.0; 2]);
    for (p, c) in parts.iter().zip(&conts) {
        let ids = p.col("id");
        let at = |id: f64| ids.iter().position(|&i| i == id).unwrap();
        let (a, w, tq) = (p.col("radius"), p.col("omegaz"), p.col("tqz"));
        spin += a.iter().zip(&w).map(|(a, w)| PI * a * a * w).sum::<f64>() / AREA;
        let mut torque = vec![0.0; a.len()];
        let col = |k: usize| c.col(&format!("c_pl[{k}]"));
        let (dist, fnx, fny, ftx, fty) = (col(1), col(2), col(3), col(5), col(6));
        let (frx, fry, bx, by) = (col(9), col(10), col(14), col(15));
        let (id1, id2) = (c.col("c_pp[1]"), c.col("c_pp[2]"));
        for r in 0..dist.len() {
            let (i, j) = (at(id1[r]), at(id2[r]));
            let b = [bx[r], by[r]]; // x1 − x2
            let n = [b[0] / dist[r], b[1] / dist[r]];
            let delta = a[i] + a[j] - dist[r];
            let ft = [ftx[r], fty[r]];
            let f = [fnx[r] + ftx[r], fny[r] + fty[r]];
            let reff = a[i] * a[j] / (a[i] + a[j]);
            let roll = reff * cross(n, [frx[r], fry[r]]);
            let (di, dj) = (a[i] - delta / 2.0, a[j] - delta / 2.0);
            torque[i] += cross([-di * n[0], -di * n[1]], ft) + roll;
            torque[j] += cross([dj * n[0], dj * n[1]], [-ft[0], -ft[1]]) - roll;
            let s = a[i] / (a[i] + a[j]);
            let li = [-s * b[0], -s * b[1]];
            let lj = [(1.0 - s) * b[0], (1.0 - s) * b[1]];
            let (ti, tj) = (cross(li, f), cross(lj, [-f[0], -f[1]]));
            for k in 0..2 {
                m[k] -= (ti * li[k] + tj * lj[k]) / AREA;
            }
        }
        let big = tq.iter().fold(0.0f64, |x, t| x.max(t.abs()));
        for (got, want) in torque.iter().zip(&tq) {
            assert!(
                (got - want).abs() <= 1e-13 * big,
                "tqz {want:e}: from the contacts {got:e}"
            );
        }
    }
    let n = parts.len() as f64;
    let (f, json) = whole_box("", &[], "e2d_spin");
    close("spin_z", f["spin_z"], spin / n, 1e-13);
    close("couple_zx", f["couple_zx"], m[0] / n, 1e-12);
    close("couple_zy", f["couple_zy"], m[1] / n, 1e-12);
    let warned = json["warnings"].as_array().unwrap().iter().any(|w| {
        let w = w.as_str().unwrap();
        w.contains("in.2d:20: pair_coeff sets rolling sds") && w.contains("not in them")
    });
    assert!(warned, "{}", json["warnings"]);
}

/// A 2D LAMMPS run whose z range is not symmetric about 0 (`fixtures/lammps/2d-scaled`, zlo
/// −0.001, zhi 0.002), dumped as `xs ys zs` and as `dump atom` with LAMMPS' default `%g`:
/// zs = 0.333333 maps to z = −1e-9, not 0, and `--dimension auto` took the run as 3D (ν 0.447
/// for 0.867, σ_xx 13 706 for 41.1: an acceptance probe). Taken as 2D now, the fields are
/// those of the same run's `x y z` dump at `%.17g` to the six digits `%g` keeps of xs, ys.
#[test]
fn scaled_coordinates_of_a_2d_run_printed_with_g_are_2d() {
    let d = repo().join("fixtures/lammps/2d-scaled");
    let out = tempdir("2d-scaled");
    let file = |n: &str| d.join(n).to_string_lossy().into_owned();
    let (full, json) = average_fields(&[&file("dump.particles")], &out.join("x"));
    assert_eq!(json["dimension"], 2);
    let (scaled, json) = average_fields(&[&file("dump.xs")], &out.join("xs"));
    assert_eq!(json["dimension"], 2, "{:?}", json["warnings"]);
    // (Sums of positive terms: the momentum of a resting packing cancels to its digits.)
    for col in ["nu", "rho", "ekin", "sigdyn_xx"] {
        let (a, b) = (scaled[0][col], full[0][col]);
        assert!(
            (a - b).abs() <= 1e-5 * b.abs(),
            "{col}: {a} from xs ys zs, {b} from x y z"
        );
    }
    // The mapped z is 0, not −1e-9: the rows' x and y come from the same map.
    assert_eq!(
        scaled[0]["nu"], full[0]["nu"],
        "nu needs only the radii and the box"
    );
    let (_, json) = average_fields(
        &[
            &file("dump.atom"),
            "--radius",
            "0.0004",
            "--density",
            "2500",
        ],
        &out.join("atom"),
    );
    assert_eq!(json["dimension"], 2);
    // A 3D file with every zs the same but off z = 0 by more than its digits stays 3D.
    let text = std::fs::read_to_string(d.join("dump.xs"))
        .unwrap()
        .replace(" 0.333333 ", " 0.3333 ");
    let moved = out.join("dump.moved");
    std::fs::write(&moved, text).unwrap();
    let (_, json) = average_fields(&[moved.to_str().unwrap()], &out.join("moved"));
    assert_eq!(json["dimension"], 3);
}

/// `--series` with rings reaching past the periodic square (13.6 mm, rings to 12 mm about its
/// centre): each row of series.csv is its step averaged alone, periodic images included, as
/// fields.csv averages it. The series' rings were built without the images (acceptance
/// probe 14): the last step's outer rings held ν 0.569, 0.100, 0.000 in series.csv against
/// 0.864, 0.845, 0.871 averaged alone. Checked against two independent runs: every step
/// averaged alone over a one-step window, and fields.csv, whose ν (fixed rings) is the mean
/// of the steps'.
#[test]
fn series_rings_in_the_periodic_square_hold_the_images_as_the_run_does() {
    let d = dir();
    let (p, c, s) = (
        d.join("dump.particles"),
        d.join("dump.contacts"),
        d.join("in.2d"),
    );
    let (p, c, s) = (
        p.to_str().unwrap(),
        c.to_str().unwrap(),
        s.to_str().unwrap(),
    );
    let rings = [
        "--geometry",
        "cylindrical",
        "--center",
        "0.0068,0.0068",
        "--r-max",
        "0.012",
        "--bins",
        "6",
        "--weight",
        "exact",
    ];
    let mut args = vec![p, "--contacts", c, "--input-script", s, "--series"];
    args.extend_from_slice(&rings);
    let out = tempdir("e2d_series_rings");
    let (fields, _) = average_fields(&args, &out);
    let series = series_csv(&out);
    assert_eq!(series.len(), 11 * 6);
    for (k, f) in fields.iter().enumerate() {
        let nus: Vec<f64> = series
            .iter()
            .filter(|r| r["bin"] == k as f64)
            .map(|r| r["nu"])
            .collect();
        close(
            &format!("ring {k}: mean of the series' nu"),
            nus.iter().sum::<f64>() / nus.len() as f64,
            f["nu"],
            1e-12,
        );
    }
    for step in [0u64, 1000] {
        // The step alone: a window of its own time (LAMMPS' time: the steps before the
        // reset_timestep, then TIMESTEP x the script's 1e-5).
        let t = format!("{}", time_of_dumped_step(step));
        let mut alone = vec![p, "--contacts", c, "--input-script", s, "--t-min", &t];
        alone.extend_from_slice(&["--t-max", &t]);
        alone.extend_from_slice(&rings);
        let (one, json) = average_fields(&alone, &tempdir("e2d_series_rings_alone"));
        assert_eq!(json["snapshots_used"], 1);
        for (k, want) in one.iter().enumerate() {
            let row = series
                .iter()
                .find(|r| r["timestep"] == step as f64 && r["bin"] == k as f64)
                .unwrap();
            for col in ["nu", "sigma_rr", "sigma_phiphi", "fabric_rr"] {
                close(
                    &format!("step {step} ring {k}: {col}"),
                    row[col],
                    want[col],
                    1e-12,
                );
            }
        }
    }
}
