//! LIGGGHTS 3.8.0 contact models beyond `hooke` + `tangential history`, on the small
//! polydisperse periodic packing of `fixtures/liggghts/models/` (55 spheres of radii 0.8, 1.0
//! and 1.2 mm, two types of densities 2500 and 4000 kg/m³, pulled apart until cohesion holds
//! most contacts in tension): `hertz` with `cohesion sjkr` and `sjkr2`, `rolling_friction cdt`,
//! `epsd` and `epsd2`, and the same scene dumped with LIGGGHTS' default `%g`. Every number is
//! compared with the engine's own thermo output (`expected.json`: `compute pressure` virial,
//! the sum of `compute stress/atom`, the sum of the masses) or with a sum written out here from
//! the dumps.

use crate::support::{
    assert_sigma_is_pressure, average_fields, num, one_error_line, repo, run, tempdir, warnings,
    CsvRow, SIGMA_AS_PRESSURE,
};
use std::f64::consts::PI;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

fn dir(variant: &str) -> PathBuf {
    repo().join("fixtures/liggghts/models").join(variant)
}

fn file(variant: &str, name: &str) -> String {
    dir(variant).join(name).to_string_lossy().into_owned()
}

/// The engine's numbers of the snapshot at TIMESTEP `t`.
fn snapshot(variant: &str, t: u64) -> serde_json::Value {
    let e: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir(variant).join("expected.json")).unwrap())
            .unwrap();
    e["snapshots"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["timestep"] == t)
        .unwrap()
        .clone()
}

/// The one row of `average --bins 1` over the snapshot of TIMESTEP `t`, with `extra` options
/// and the contacts of `contacts` (default: the variant's dump.contacts).
fn whole(variant: &str, contacts: Option<&str>, extra: &[&str], t: u64) -> (CsvRow, Vec<String>) {
    let t = t.to_string();
    let c = contacts.map_or_else(|| file(variant, "dump.contacts"), str::to_string);
    let p = file(variant, "dump.particles");
    let mut args = vec![
        p.as_str(),
        "--contacts",
        c.as_str(),
        "--bins",
        "1",
        "--dt",
        "1",
        "--t-min",
        &t,
        "--t-max",
        &t,
    ];
    args.extend_from_slice(extra);
    // Tests run in parallel: every call gets its own output folder.
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let name = format!(
        "lig-models-{variant}-{t}-{}",
        CALLS.fetch_add(1, Ordering::Relaxed)
    );
    let (rows, json) = average_fields(&args, &tempdir(&name));
    (rows.into_iter().next().unwrap(), warnings(&json))
}

/// The virial pressure tensor of an expected.json snapshot, pxx pyy pzz pxy pxz pyz.
fn pressure(s: &serde_json::Value) -> [f64; 6] {
    let p = &s["pressure_tensor"];
    ["pxx", "pyy", "pzz", "pxy", "pxz", "pyz"].map(|k| num(&p[k]))
}

/// σ_ab of one volume holding the whole periodic box = the engine's virial P_ba, to `tol`
/// of the largest component.
fn assert_virial(row: &CsvRow, s: &serde_json::Value, tol: f64, what: &str) {
    assert_sigma_is_pressure(row, pressure(s), tol, what);
}

/// The data rows of the first snapshot of a dump, split into numbers, and the box edges.
fn first_rows(path: &str) -> (Vec<Vec<f64>>, [f64; 3]) {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let n: usize = lines[3].trim().parse().unwrap();
    let mut edge = [0.0; 3];
    for (k, e) in edge.iter_mut().enumerate() {
        let b: Vec<f64> = lines[5 + k]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        *e = b[1] - b[0];
    }
    let rows = lines[9..9 + n]
        .iter()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    (rows, edge)
}

/// x₂ − x₁ of a pair/gran/local row by minimum image (pos columns 1–6).
fn separation(r: &[f64], edge: &[f64; 3]) -> [f64; 3] {
    let mut d = [0.0; 3];
    for k in 0..3 {
        let x = r[3 + k] - r[k];
        d[k] = x - edge[k] * (x / edge[k]).round();
    }
    d
}

// Hertz with sjkr/sjkr2 cohesion: most contacts pull (normal force on particle 1 towards
// particle 2), a few overlaps are below 1e-6 m, and the contact rows still give the virial
// to the last bits (134/126/194 terms of %.17g numbers: 1e-14 of the largest component is
// summation rounding). The sum of `compute stress/atom` is −V (σ + sigdyn) to the same.
#[test]
fn cohesive_hertz_contacts_give_the_liggghts_virial_and_stress_atom_sum() {
    for (variant, steps) in [("sjkr", &[0u64, 100][..]), ("sjkr2", &[0][..])] {
        let (rows, edge) = first_rows(&file(variant, "dump.contacts"));
        // Hand count from the file: fn · (x2 − x1) > 0 is a tensile contact; delta > 0 on
        // every row (LIGGGHTS writes a pair/gran/local row only where the spheres overlap).
        let tensile = rows
            .iter()
            .filter(|r| {
                let d = separation(r, &edge);
                (0..3).map(|k| r[18 + k] * d[k]).sum::<f64>() > 0.0
            })
            .count();
        assert!(
            tensile * 2 > rows.len(),
            "{variant}: {tensile} of {} tensile",
            rows.len()
        );
        assert!(rows.iter().all(|r| r[31] > 0.0), "{variant}: delta <= 0");
        for &t in steps {
            let s = snapshot(variant, t);
            let (row, _) = whole(variant, None, &[], t);
            assert_virial(&row, &s, 1e-14, &format!("{variant} t {t}"));
            // Each contact counted at both its particles; LIGGGHTS' contact/atom sum / 2.
            assert_eq!(
                row["contacts"],
                2.0 * num(&s["n_contacts"]),
                "{variant}: contacts"
            );
            assert_eq!(rows.len() as f64, num(&snapshot(variant, 0)["n_contacts"]));
            let v = num(&s["volume"]);
            let sa = &s["stress_atom_sum"];
            let scale = ["pxx", "pyy", "pzz"]
                .iter()
                .fold(0.0f64, |m, k| m.max(num(&sa[*k]).abs()));
            // stress/atom is −(m v v + ½ Σ virial) per atom, symmetric in LIGGGHTS 3.8 only on
            // the diagonal terms checked here.
            for (c, k) in [("xx", "pxx"), ("yy", "pyy"), ("zz", "pzz")] {
                let got = -(row[&format!("sigma_{c}")] + row[&format!("sigdyn_{c}")]) * v;
                let want = num(&sa[k]);
                assert!(
                    (got - want).abs() <= 1e-13 * scale,
                    "{variant} t {t}: -(sigma+sigdyn)_{c} V = {got}, Σ stress/atom = {want}"
                );
            }
        }
    }
}

// rolling_friction cdt, epsd, epsd2 (with sjkr): σ is the virial whatever the rolling model
// (the rolling torques are moments, not forces), and the input script's rolling_friction
// gives the couple-stress warning. epsd and epsd2 keep a rolling spring torque in the
// history: 38 columns, each way of saying what they mean.
#[test]
fn rolling_friction_models_leave_sigma_the_virial_and_are_warned_about() {
    let keywords = "pos,vel,id,force,force_normal,force_tangential,torque,history,contactArea,delta,contactPoint";
    for variant in ["cdt", "epsd", "epsd2"] {
        let s = snapshot(variant, 0);
        let script = file(variant, "in.liggghts");
        let (row, warnings) = whole(variant, None, &["--input-script", &script], 0);
        assert_virial(&row, &s, 1e-14, &format!("{variant} --input-script"));
        let needle = format!("pair_style sets rolling_friction {variant}");
        assert!(
            warnings
                .iter()
                .any(|w| w.contains(&needle) && w.contains("couple stress")),
            "{variant}: {warnings:?}"
        );
        for extra in [&[][..], &["--liggghts-keywords", keywords][..]] {
            let (row, warnings) = whole(variant, None, extra, 0);
            assert_virial(&row, &s, 1e-14, &format!("{variant} {extra:?}"));
            assert!(!warnings.iter().any(|w| w.contains("rolling")));
        }
    }
}

// A dump listing only c_cpgl[1..35] of an epsd compute (38 columns) ends at delta: read with
// the input script, columns 31–33 are the rolling spring and 35 the overlap (before the
// history width came from the pair_style, cp = columns 33–35 gave sigma_xx = −97.5 Pa where
// LIGGGHTS' virial is 831.3 Pa). Without contact points, the branch splits the overlap in
// proportion to the radii, which is LIGGGHTS' own point: still the virial.
#[test]
fn the_first_35_columns_of_an_epsd_compute_are_read_with_its_history_width() {
    let text = std::fs::read_to_string(file("epsd", "dump.contacts")).unwrap();
    let cut: String = text
        .lines()
        .map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            let keep = match w.len() {
                38 => 35,
                40 if l.starts_with("ITEM: ENTRIES") => 37,
                n => n,
            };
            let line = if keep == w.len() {
                l.to_string()
            } else {
                w[..keep].join(" ")
            };
            line + "\n"
        })
        .collect();
    let dir = tempdir("lig-models-epsd35");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("contacts35");
    std::fs::write(&path, cut).unwrap();
    let script = file("epsd", "in.liggghts");
    let (row, _) = whole(
        "epsd",
        Some(path.to_str().unwrap()),
        &["--input-script", &script],
        0,
    );
    assert_virial(&row, &snapshot("epsd", 0), 1e-14, "epsd, 35 of 38 columns");
}

// Three radii, two types with densities 2500 and 4000 kg/m³: LIGGGHTS' own masses (the dump's
// mass column, %.17g) are (4/3)π r³ ρ_type, and granavg's ϱ = Σ m / V with Σ m the engine's
// `reduce sum` of the masses, ν = Σ (4/3)π r³ / V from the radii, by hand.
#[test]
fn polydisperse_two_density_masses_and_volume_fraction_are_liggghts_own() {
    let (rows, edge) = first_rows(&file("sjkr", "dump.particles"));
    // id type x y z ix iy iz vx vy vz fx fy fz omegax omegay omegaz tqx tqy tqz radius mass
    let mut radii: Vec<u64> = Vec::new();
    let mut vol = 0.0;
    for r in &rows {
        let (ty, a, m) = (r[1], r[20], r[21]);
        let rho = if ty == 1.0 { 2500.0 } else { 4000.0 };
        let want = 4.0 / 3.0 * PI * a.powi(3) * rho;
        assert!((m - want).abs() <= 4e-16 * want, "mass {m} vs {want}");
        vol += 4.0 / 3.0 * PI * a.powi(3);
        let um = (a * 1e7).round() as u64;
        if !radii.contains(&um) {
            radii.push(um);
        }
    }
    radii.sort();
    assert_eq!(radii, [8000, 10000, 12000]);
    let s = snapshot("sjkr", 0);
    let v = num(&s["volume"]);
    assert!((edge.iter().product::<f64>() - v).abs() <= 1e-15 * v);
    let (row, _) = whole("sjkr", None, &[], 0);
    let rho = num(&s["mass_sum"]) / v;
    assert!(
        (row["rho"] - rho).abs() <= 1e-14 * rho,
        "rho {} vs {rho}",
        row["rho"]
    );
    assert!(
        (row["nu"] - vol / v).abs() <= 1e-14,
        "nu {} vs {}",
        row["nu"],
        vol / v
    );
}

// LIGGGHTS' default %g output (6 significant digits; ids and types of dump custom as %d): read
// without options. σ differs from the full-precision virial by no more than the rounding of
// each factor allows: |δσ| ≤ Σ |F||l| (2 · 5e-6 + rounding of the positions) / V, with the
// bound summed here from the file; the positions are rounded to 5e-6 of the box corner
// distance at most (|x| < 7.2e-3 m).
#[test]
fn default_g_output_reads_and_sigma_is_the_virial_to_six_digits() {
    let (rows, edge) = first_rows(&file("g", "dump.contacts"));
    let s = snapshot("g", 0);
    let v = num(&s["volume"]);
    let mut bound = 0.0;
    for r in &rows {
        let d = separation(r, &edge);
        let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let f = (r[15] * r[15] + r[16] * r[16] + r[17] * r[17]).sqrt();
        // relative rounding of F (5e-6 per component), of the branch (5e-6 of each position,
        // up to |x| ≤ 7.2e-3 m, over a branch of length l), and of the radii split.
        bound += f * l * (5e-6 * 3f64.sqrt() + 2.0 * 5e-6 * 7.2e-3 * 3f64.sqrt() / l + 5e-6);
    }
    bound /= v;
    let (row, _) = whole("g", None, &[], 0);
    for (sig, want) in SIGMA_AS_PRESSURE.iter().zip(pressure(&s)) {
        let got = row[*sig];
        assert!(
            (got - want).abs() <= bound,
            "{sig} = {got}, LIGGGHTS' pressure = {want}: beyond the %g bound {bound}"
        );
    }
    // And the bound is a real one: the full-precision run is 1e-14, the %g one not.
    let full = whole("sjkr", None, &[], 0).0;
    let worst = SIGMA_AS_PRESSURE
        .iter()
        .map(|sig| (row[*sig] - full[*sig]).abs())
        .fold(0.0, f64::max);
    assert!(worst > 1e-9 * bound, "%g identical to %.17g?");
}

// Ids above 999999 in a %g dump local come out as `1e+06`, `1.00003e+06`: the particle they
// name is lost. Made from the %g fixture by adding 999990 to every id (dump custom writes ids
// with %d, dump local with %g as LIGGGHTS does): one error line naming the file, the line and
// the column, not a silent pairing with the wrong particle (σ_zz was −334 Pa for −544 Pa
// with --input-script).
#[test]
fn ids_beyond_999999_written_by_g_are_refused_with_the_line() {
    let dir = tempdir("lig-models-bigids");
    std::fs::create_dir_all(&dir).unwrap();
    let shift = |path: &str, cols: &[usize], g: bool| -> String {
        let text = std::fs::read_to_string(path).unwrap();
        let mut atoms = false;
        let mut out = String::new();
        for l in text.lines() {
            let mut w: Vec<String> = l.split_whitespace().map(str::to_string).collect();
            if l.starts_with("ITEM:") {
                atoms = l.starts_with("ITEM: ATOMS") || l.starts_with("ITEM: ENTRIES");
            } else if atoms {
                for &c in cols {
                    let id = w[c].parse::<f64>().unwrap() as u64 + 999_990;
                    // C's %g of an integer: six significant digits, exponent form from 1e6.
                    w[c] = if g && id >= 1_000_000 {
                        let m = id as f64 / 1e6;
                        let s = format!("{m:.5}");
                        format!("{}e+06", s.trim_end_matches('0').trim_end_matches('.'))
                    } else {
                        id.to_string()
                    };
                }
            }
            out.push_str(&w.join(" "));
            out.push('\n');
        }
        out
    };
    let parts = dir.join("particles");
    let conts = dir.join("contacts");
    std::fs::write(&parts, shift(&file("g", "dump.particles"), &[0], false)).unwrap();
    std::fs::write(&conts, shift(&file("g", "dump.contacts"), &[12, 13], true)).unwrap();
    let out = dir.join("out");
    let script = file("g", "in.liggghts");
    for extra in [&[][..], &["--input-script", &script][..]] {
        let mut args = vec![
            "average",
            parts.to_str().unwrap(),
            "--contacts",
            conts.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let e = one_error_line(&args);
        assert!(
            e.contains("contacts:") && e.contains("column 1") && e.contains("e+06"),
            "{e}"
        );
        assert!(e.contains("%g") && e.contains("full precision"), "{e}");
        assert!(!out.join("fields.json").exists());
    }
    // The particle file alone, whose ids are %d, is fine.
    let o = run(&["info", parts.to_str().unwrap()]);
    assert!(o.status.success());
}

fn walls(name: &str) -> String {
    repo()
        .join("fixtures/liggghts/walls")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// The thermo line of `log.walls` at TIMESTEP 1, the step after the last run's setup: Step
/// Atoms KinEng Volume pv[1..6] lidmesh[1..3], printed with %.17g. (At TIMESTEP 0, the setup,
/// mesh/surface/stress reports twice the force of the wall rows: see the fixture README.)
fn walls_thermo() -> Vec<f64> {
    let log = std::fs::read_to_string(walls("log.walls")).unwrap();
    let line = log
        .lines()
        .rev()
        .find(|l| l.split_whitespace().next() == Some("1") && l.split_whitespace().count() == 13)
        .unwrap();
    line.split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect()
}

// A primitive floor (`fix wall/gran ... primitive type 1 zplane 0`) and a mesh lid moving
// down (`fix move/mesh`): with the input script, granavg says which walls' contacts are not
// in the fields: both without --walls; the primitive one (which LIGGGHTS cannot dump) with
// the lid's wall/gran/local file. The pair contacts alone give the virial (LIGGGHTS leaves
// wall forces out of its pressure), and the lid's wall rows sum to minus the force
// mesh/surface/stress reports on the mesh (1e-12 of it: %.17g rows, 30 terms).
#[test]
fn granular_walls_in_the_input_script_are_warned_about_and_the_lid_rows_are_its_force() {
    let t = walls_thermo();
    let (p, dc, dw, script) = (
        walls("dump.particles"),
        walls("dump.contacts"),
        walls("dump.walls"),
        walls("in.walls"),
    );
    // --weight center: 12 spheres reach below the floor plane z = 0, the box face; their
    // centres, which the virial counts, are inside.
    let base = [
        p.as_str(),
        "--contacts",
        dc.as_str(),
        "--bins",
        "1",
        "--weight",
        "center",
        "--dt",
        "1",
        "--t-min",
        "1",
        "--t-max",
        "1",
    ];
    let run_with = |extra: &[&str], name: &str| {
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let (rows, json) = average_fields(&args, &tempdir(name));
        (rows.into_iter().next().unwrap(), warnings(&json))
    };
    let wall_warning = |w: &[String]| {
        w.iter()
            .find(|w| w.contains("fix wall/gran"))
            .cloned()
            .unwrap_or_default()
    };
    let (row, w) = run_with(&["--input-script", &script], "lig-walls-none");
    let ww = wall_warning(&w);
    assert!(
        ww.contains("floor (primitive") && ww.contains("lid (mesh") && ww.contains("--walls"),
        "{w:?}"
    );
    // σ from pair contacts over the box volume = the virial (box 6 x 6 x 12 mm = t[3]).
    let scale = t[4..7].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (sig, k) in [
        ("sigma_xx", 4),
        ("sigma_yy", 5),
        ("sigma_zz", 6),
        ("sigma_yx", 7),
    ] {
        assert!(
            (row[sig] - t[k]).abs() <= 1e-14 * scale,
            "{sig} {} vs {}",
            row[sig],
            t[k]
        );
    }
    let (_, w) = run_with(
        &["--input-script", &script, "--walls", &dw],
        "lig-walls-lid",
    );
    let ww = wall_warning(&w);
    assert!(
        ww.contains("floor (primitive") && !ww.contains("lid"),
        "{w:?}"
    );
    assert!(ww.contains("cannot dump primitive"), "{ww}");
    // Without an input script nothing is known about walls: no warning.
    let (_, w) = run_with(&[], "lig-walls-noscript");
    assert!(wall_warning(&w).is_empty());
    // The lid's rows (force on the particle, columns 16-18) against mesh/surface/stress.
    let text = std::fs::read_to_string(&dw).unwrap();
    let step1 = text.split("ITEM: TIMESTEP\n").nth(2).unwrap();
    let lines: Vec<&str> = step1.lines().collect();
    assert_eq!(lines[0], "1");
    let n: usize = lines[2].trim().parse().unwrap();
    let rows: Vec<Vec<f64>> = lines[8..8 + n]
        .iter()
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 5);
    for k in 0..3 {
        let sum: f64 = rows.iter().map(|r| r[15 + k]).sum();
        assert!(
            (sum + t[10 + k]).abs() <= 1e-12 * t[12].abs(),
            "{k}: {sum} vs {}",
            t[10 + k]
        );
    }
}

/// `rolling_friction epsd` on the `fix wall/gran` lines: LIGGGHTS' `wall/gran/local` then
/// writes 38 columns (the rolling spring's three history values), and with the input script
/// granavg refused the file as one of 35 columns (acceptance probe 14): the wall fixes'
/// history was not read. Now the wall contacts' part of σ is worked out here from the rows:
/// σ_wall = −(1/V) Σ_rows f ⊗ (x_c − x_p), with f = columns 16–18 (the force on the
/// particle), x_c = columns 1–3 (the wall point) and x_p = columns 4–6, over the one volume
/// of the box with centre weights.
#[test]
fn epsd_wall_contacts_are_read_with_the_input_script() {
    let d = crate::support::repo().join("fixtures/liggghts/walls-epsd");
    let s = |n: &str| d.join(n).display().to_string();
    let base = [
        s("dump.particles"),
        "--contacts".into(),
        s("dump.contacts"),
        "--input-script".into(),
        s("in.epsd"),
        "--bins".into(),
        "1".into(),
        "--weight".into(),
        "center".into(),
    ];
    let run = |walls: bool, out: &str| {
        let mut a: Vec<&str> = base.iter().map(String::as_str).collect();
        let w = s("dump.walls");
        if walls {
            a.extend(["--walls", w.as_str()]);
        }
        average_fields(&a, &crate::support::tempdir(out))
            .0
            .remove(0)
    };
    let with = run(true, "epsd_walls_with");
    let without = run(false, "epsd_walls_without");
    // The box: 6 x 6 x 12 mm (in.epsd's region).
    let volume = 0.006 * 0.006 * 0.012;
    let text = std::fs::read_to_string(d.join("dump.walls")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let head = lines
        .iter()
        .position(|l| l.starts_with("ITEM: ENTRIES"))
        .unwrap();
    assert_eq!(lines[head].split_whitespace().count() - 2, 38);
    let mut sigma = [[0.0; 3]; 3];
    for l in &lines[head + 1..] {
        let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
        for a in 0..3 {
            for b in 0..3 {
                sigma[a][b] -= v[15 + a] * (v[b] - v[3 + b]) / volume;
            }
        }
    }
    let axes = ["x", "y", "z"];
    for a in 0..3 {
        for b in 0..3 {
            let k = format!("sigma_{}{}", axes[a], axes[b]);
            let part = with[&k] - without[&k];
            assert!(
                (part - sigma[a][b]).abs() <= 1e-9 * sigma[2][2].abs(),
                "{k}: the walls' part {part}, by hand {}",
                sigma[a][b]
            );
        }
    }
    assert!(sigma[2][2] > 1000.0, "the lid presses: {}", sigma[2][2]);
}

/// LIGGGHTS' per-atom `density` column instead of `mass` (acceptance probe 15: ignored, and
/// `--density`, the cure the warning offered, gave one density to a mixture of 2500 and
/// 7800 kg/m³): the masses are LIGGGHTS' own, 4/3 π r³ ρ, in `dump custom` and in
/// `custom/vtk`. The truth is the `mass` dump LIGGGHTS wrote of the same steps
/// (fixtures/liggghts/density).
#[test]
fn a_density_column_gives_liggghts_own_masses() {
    let d = repo().join("fixtures/liggghts/density");
    let f = |n: &str| d.join(n).display().to_string();
    let run = |input: &str, extra: &[&str], out: &str| {
        let mut args = vec![input, "--bins", "1"];
        args.extend_from_slice(extra);
        let (rows, json) = average_fields(&args, &tempdir(out));
        (rows.into_iter().next().unwrap(), json)
    };
    let (truth, _) = run(&f("dump.mass"), &[], "density_mass");
    let vtk = f("particles_[0-9]*.vtk");
    // custom/vtk writes 6 significant digits (`-0.03962` for the dump's
    // -0.039620000000000002): the velocities' fields agree to those; radii and densities are
    // written exactly there, so rho and nu to the last digit.
    for (input, out, vel_tol) in [
        (f("dump.density"), "density_dump", 1e-15),
        (vtk, "density_vtk", 5e-6),
    ] {
        let (got, json) = run(&input, &[], out);
        assert_eq!(json["snapshots_used"], 3, "{input}");
        for (c, tol) in [
            ("rho", 1e-15),
            ("nu", 1e-15),
            ("mom_x", vel_tol),
            ("mom_z", vel_tol),
            ("ekin", vel_tol),
            ("sigdyn_zz", vel_tol),
        ] {
            let (g, t) = (got[c], truth[c]);
            assert!(
                t != 0.0 && (g - t).abs() <= tol * t.abs(),
                "{input}: {c} {g}, from LIGGGHTS' masses {t}"
            );
        }
        assert!(
            !warnings(&json).iter().any(|w| w.contains("no masses")),
            "{:?}",
            warnings(&json)
        );
    }
    // Two materials really: rho is not that of one density alone.
    let (one, json) = run(
        &f("dump.density"),
        &["--density", "2500", "--radius", "0.001"],
        "density_one",
    );
    assert_eq!(one["rho"], truth["rho"], "the column wins over --density");
    assert_eq!(one["nu"], truth["nu"], "the column wins over --radius");
    // Both flags said to be unused (probe 15: --radius was dropped without a word).
    for flag in ["--density 2500 is not used", "--radius 0.001 is not used"] {
        assert!(
            warnings(&json).iter().any(|w| w.starts_with(flag)),
            "{flag}: {:?}",
            warnings(&json)
        );
    }
    let text = std::fs::read_to_string(d.join("dump.density")).unwrap();
    let kinds: std::collections::BTreeSet<&str> = text
        .lines()
        .filter(|l| l.ends_with(" 2500 ") || l.ends_with(" 7800 "))
        .map(|l| l.rsplit(' ').nth(1).unwrap())
        .collect();
    assert_eq!(kinds.into_iter().collect::<Vec<_>>(), ["2500", "7800"]);
}

/// LIGGGHTS' `heatFlux` keyword of `compute pair/gran/local` (with `fix heat/gran`): one
/// column after contactPoint, read as no field (probe 15: the script's compute was refused
/// as an unknown keyword). The whole-box σ is LIGGGHTS' own pressure at TIMESTEP 200
/// (log.heat), through the script and through `--liggghts-keywords` (fixtures/liggghts/heatflux:
/// 27 spheres, restitution 1, so the rows are the step's forces).
#[test]
fn a_heat_flux_column_is_read_as_liggghts_writes_it() {
    let d = repo().join("fixtures/liggghts/heatflux");
    let f = |n: &str| d.join(n).display().to_string();
    let log = std::fs::read_to_string(d.join("log.heat")).unwrap();
    let at: Vec<f64> = log
        .lines()
        .find(|l| l.split_whitespace().next() == Some("200"))
        .unwrap()
        .split_whitespace()
        .skip(2)
        .map(|v| v.parse().unwrap())
        .collect();
    let p: [f64; 6] = at.try_into().unwrap();
    assert!(p[3].abs() > 0.1, "a sheared step: pxy {}", p[3]);
    let keywords = "pos,vel,id,force,force_normal,force_tangential,torque,history,contactArea,delta,contactPoint,heatFlux";
    for (how, extra) in [
        ("script", ["--input-script", &f("in.heat")]),
        ("keywords", ["--liggghts-keywords", keywords]),
    ] {
        let mut args = vec![f("dump.p"), "--contacts".into(), f("dump.c")];
        args.extend(extra.iter().map(|s| s.to_string()));
        args.extend(["--bins", "1", "--dt", "1", "--t-min", "200"].map(String::from));
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let (rows, json) = average_fields(&a, &tempdir(&format!("heatflux_{how}")));
        assert_eq!(json["snapshots_used"], 1);
        let r = &rows[0];
        assert_sigma_is_pressure(r, p, 1e-14, how);
        // The shear components to their own digits, not only to the pressure's scale.
        for (col, want) in [("sigma_yx", p[3]), ("sigma_zx", p[4]), ("sigma_zy", p[5])] {
            assert!(
                (r[col] - want).abs() <= 1e-12 * want.abs(),
                "{how}: {col} {} for LIGGGHTS' {want}",
                r[col]
            );
        }
    }
    let o = run(&["info", &f("dump.c"), "--input-script", &f("in.heat")]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.lines()
            .any(|l| l.contains("c_cpgl[36]") && l.contains("heat flux (fix heat/gran): not used")),
        "{text}"
    );
}
