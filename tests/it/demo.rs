//! `granavg demo`: the embedded default runs the whole chain and writes fields and plots.

use crate::support::{run, tempdir};

#[test]
fn demo_simulates_averages_and_plots() {
    let dir = tempdir("demo");
    let out = run(&["demo", "--out", dir.to_str().unwrap(), "--quiet"]);
    assert!(
        out.status.success(),
        "demo failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fields = dir.join("fields");
    for f in ["fields.csv", "fields.json", "fields.vtu"] {
        assert!(fields.join(f).is_file(), "{f} missing");
    }
    let plots: Vec<_> = std::fs::read_dir(fields.join("plots")).unwrap().collect();
    assert!(!plots.is_empty(), "no plots written");
    assert!(dir.join("sim").join("scene.toml").is_file());

    let mut rdr = csv::Reader::from_path(fields.join("fields.csv")).unwrap();
    let head = rdr.headers().unwrap().clone();
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    };
    let (r, nu, vphi) = (col("r"), col("nu"), col("v_phi"));
    let rows: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 12, "12 rings");
    let num = |row: &csv::StringRecord, c: usize| row[c].parse::<f64>().unwrap();
    // Rings ascend in r.
    assert!(rows.windows(2).all(|w| num(&w[0], r) < num(&w[1], r)));
    // A dense packing fills the middle of the gap: 0.5 < ν < π/(2√3), the densest disk packing.
    for row in &rows[2..10] {
        let v = num(row, nu);
        assert!(
            v > 0.5 && v < std::f64::consts::PI / (2.0 * 3f64.sqrt()),
            "ν = {v}"
        );
    }
    // The inner wall turns counter-clockwise and the outer one is fixed: material next to the
    // inner wall moves faster (v_φ > 0) than next to the outer wall.
    let (inner, outer) = (num(&rows[0], vphi), num(&rows[11], vphi));
    assert!(
        inner > 0.0 && inner > outer,
        "v_phi inner {inner}, outer {outer}"
    );
}
