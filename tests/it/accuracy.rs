//! `granavg accuracy --quick`: files, columns, and the exactness the scene guarantees.

use crate::support::{run, tempdir};

#[test]
fn quick_accuracy_writes_its_files_and_exact_is_exact() {
    let dir = tempdir("accuracy_quick");
    let out = run(&[
        "accuracy",
        "--quick",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["accuracy.csv", "accuracy.md", "accuracy.svg"] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("accuracy.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("study,setting,error,seconds"));
    let rows: Vec<(String, String, f64, f64)> = lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            assert_eq!(c.len(), 4, "{l}");
            (
                c[0].into(),
                c[1].into(),
                c[2].parse().unwrap(),
                c[3].parse().unwrap(),
            )
        })
        .collect();
    let weight: Vec<&(String, String, f64, f64)> =
        rows.iter().filter(|r| r.0 == "weight").collect();
    let settings: Vec<&str> = weight.iter().map(|r| r.1.as_str()).collect();
    assert_eq!(settings, ["center", "slices", "exact"]);
    let err = |s: &str| weight.iter().find(|r| r.1 == s).unwrap().2;
    // The bins span whole lattice periods in y, so the exact ν of a bin is the 1D
    // disk-segment integral; the exact weight reproduces it to rounding.
    assert!(err("exact") < 1e-9, "exact: {}", err("exact"));
    assert!(
        err("slices") <= err("center"),
        "{} > {}",
        err("slices"),
        err("center")
    );
    // Centre weights on w = 47 d / 36 ≈ 1.31 d wide bins: seen along y the centres sit
    // every d/2, so a bin holds 2 or 3 disks per y period (2h = √3 d) and ν is
    // n π a² / (2h w) = 0.69 or 1.04 around the exact 0.91: an RMS of ~0.17, far above
    // rounding.
    assert!(err("center") > 0.05, "center: {}", err("center"));
    assert!(rows.iter().all(|r| r.3 > 0.0 && r.2.is_finite()));
    assert!(rows.iter().filter(|r| r.0 == "volume-size").count() == 4);
    // timestep: |e(dt) − e| against the analytic linear spring–dashpot restitution. Velocity
    // Verlet with a velocity-dependent force and a contact that starts between steps
    // converges at first order at small dt: t_c/1000 is within 1e-5 of the analytic e, and
    // coarser steps are worse.
    let ts = |s: &str| {
        rows.iter()
            .find(|r| r.0 == "timestep" && r.1 == s)
            .unwrap_or_else(|| panic!("{s} missing"))
            .2
    };
    assert!(
        ts("restitution tc/1000") < 1e-5,
        "{}",
        ts("restitution tc/1000")
    );
    assert!(
        ts("restitution tc/50") < 1e-3,
        "{}",
        ts("restitution tc/50")
    );
    assert!(ts("restitution tc/5") > 10.0 * ts("restitution tc/50"));
    assert!(ts("oblique tc/1000") < ts("oblique tc/10"));
    // snapshots: a profile error and its SEM for each k, both finite and below 1 (relative).
    let snaps: Vec<_> = rows.iter().filter(|r| r.0 == "snapshots").collect();
    assert!(snaps.len() >= 8 && snaps.iter().all(|r| r.2 > 0.0 && r.2 < 1.0));
}
