//! Helpers shared by the integration tests.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// The granavg binary under test.
pub fn granavg() -> Command {
    Command::new(env!("CARGO_BIN_EXE_granavg"))
}

/// Runs granavg with `args`.
pub fn run(args: &[&str]) -> Output {
    granavg().args(args).output().expect("granavg runs")
}

/// Runs granavg with `args`, which must fail with status 1 (bad input, a failed run) and one
/// stderr line (no panic); returns that line.
pub fn one_error_line(args: &[&str]) -> String {
    error_line(args, 1)
}

/// Runs granavg with `args`, a bad command line (a flag value refused before any file is
/// read), which must fail with status 2 and one stderr line; returns that line.
pub fn one_usage_error(args: &[&str]) -> String {
    error_line(args, 2)
}

/// The one stderr line of a run of `args` that fails with status `code`.
pub fn error_line(args: &[&str], code: i32) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(code), "{args:?}: stderr: {err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err.trim_end().to_string()
}

/// Runs `granavg average ARGS --out OUT`, which must fail with status `code` and one stderr
/// line (see [`error_line`]); returns that line.
pub fn average_error(args: &[&str], out: &std::path::Path, code: i32) -> String {
    let out_s = out.to_string_lossy();
    let mut all = vec!["average"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", &out_s]);
    error_line(&all, code)
}

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `../shared`, where the public reference outputs live, if present.
pub fn shared() -> Option<PathBuf> {
    let p = repo().join("../shared");
    p.is_dir().then_some(p)
}

/// Whether tests run under CI, where a missing engine is a failure, not a skip.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// Finds an engine executable; under CI a missing one fails the test, elsewhere the
/// test is skipped with a printed reason (returns `None`).
pub fn engine(names: &[&str]) -> Option<PathBuf> {
    for n in names {
        if let Some(p) = which(n) {
            return Some(p);
        }
    }
    if in_ci() {
        panic!("engine {names:?} is not installed, but CI=true requires it (.ci/run installs it)");
    }
    eprintln!("skipped: engine {names:?} is not installed");
    None
}

fn which(name: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
}

/// A fresh temporary folder under the target directory.
pub fn tempdir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Whether `python3` imports every module of `modules`; under CI a missing one fails the
/// test (`.ci/run` installs them), elsewhere the test is skipped with a printed reason.
pub fn python(modules: &[&str]) -> bool {
    let ok = Command::new("python3")
        .args(["-c", &format!("import {}", modules.join(", "))])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        if in_ci() {
            panic!(
                "python3 cannot import {modules:?}, but CI=true requires it (.ci/run installs it)"
            );
        }
        eprintln!("skipped: python3 cannot import {modules:?}");
    }
    ok
}

/// The `warnings` of a fields.json, as strings.
pub fn warnings(json: &serde_json::Value) -> Vec<String> {
    json["warnings"]
        .as_array()
        .expect("fields.json has a warnings list")
        .iter()
        .map(|w| w.as_str().expect("a warning is a string").to_string())
        .collect()
}

/// A JSON number (of an engine's expected.json, say).
pub fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().expect("a number")
}

/// A JSON array of numbers (an engine's vector in expected.json, say).
pub fn nums(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("an array of numbers")
        .iter()
        .map(num)
        .collect()
}

/// Each particle's position by its id.
pub fn positions_by_id(
    s: &granavg_model::Snapshot,
) -> std::collections::HashMap<u64, granavg_model::Vector> {
    let p = &s.particles;
    p.id.iter()
        .copied()
        .zip(p.position.iter().copied())
        .collect()
}

/// The σ columns that equal an engine's pressure tensor over one volume holding its whole
/// periodic box, in the order LAMMPS and LIGGGHTS print the tensor (pxx pyy pzz pxy pxz pyz):
/// σ_ab = P_ba, since P_xy = Σ Δx F_y / V and granavg puts the force index first.
pub const SIGMA_AS_PRESSURE: [&str; 6] = [
    "sigma_xx", "sigma_yy", "sigma_zz", "sigma_yx", "sigma_zx", "sigma_zy",
];

/// Asserts σ of `row` = the pressure tensor `p` (pxx pyy pzz pxy pxz pyz) to `tol` of its
/// largest component.
#[track_caller]
pub fn assert_sigma_is_pressure(row: &CsvRow, p: [f64; 6], tol: f64, what: &str) {
    let scale = p.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (col, want) in SIGMA_AS_PRESSURE.iter().zip(p) {
        let err = (row[*col] - want).abs();
        assert!(
            err <= tol * scale,
            "{what}: {col} = {} but the engine's pressure gives {want} (error {err:e} of {scale})",
            row[*col]
        );
    }
}

/// One row of fields.csv by column name (`NaN` read as NaN).
pub type CsvRow = std::collections::HashMap<String, f64>;

/// The rows of `dir/fields.csv`, by column name.
pub fn fields_csv(dir: &std::path::Path) -> Vec<CsvRow> {
    csv_rows(&dir.join("fields.csv"))
}

/// The rows of `dir/series.csv` (`average --series`), by column name.
pub fn series_csv(dir: &std::path::Path) -> Vec<CsvRow> {
    csv_rows(&dir.join("series.csv"))
}

/// The rows of a CSV file of numbers with a header, by column name.
pub fn csv_rows(path: &std::path::Path) -> Vec<CsvRow> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            head.iter()
                .map(|h| h.to_string())
                .zip(l.split(',').map(|v| v.parse().unwrap_or(f64::NAN)))
                .collect()
        })
        .collect()
}

/// Runs `granavg average ARGS --quiet --out OUT`, which must succeed; returns the rows of
/// fields.csv and fields.json.
pub fn average_fields(args: &[&str], out: &std::path::Path) -> (Vec<CsvRow>, serde_json::Value) {
    let out_s = out.to_string_lossy();
    let mut all = vec!["average"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--quiet", "--out", &out_s]);
    let o = run(&all);
    assert!(
        o.status.success(),
        "granavg {all:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json =
        serde_json::from_str(&std::fs::read_to_string(out.join("fields.json")).unwrap()).unwrap();
    (fields_csv(out), json)
}
