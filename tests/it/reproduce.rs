//! `granavg reproduce luding2001`: the whole chain on a short run of simulation B.
//!
//! The full reproduction (3 × 240 s) takes minutes and is not a test; this runs B for
//! 2.5 s (the outer ring has stopped shrinking at 2 s) and checks what a short run can
//! check against the paper: the particle counts and the global volume fraction, which
//! the paper gives and which do not depend on how long the cell was sheared.

use crate::support::{run, tempdir};

#[test]
fn a_short_run_of_b_gives_the_papers_counts_and_every_file() {
    let dir = tempdir("reproduce");
    let (work, out) = (dir.join("work"), dir.join("out"));
    let (w, o_dir) = (work.to_str().unwrap(), out.to_str().unwrap());
    // A short run of B; `extra` adds flags.
    let short_b = |extra: &[&str]| {
        let mut args = vec![
            "reproduce",
            "luding2001",
            "--runs",
            "B",
            "--t-end",
            "2.5",
            "--t-min",
            "2.2",
            "--t-max",
            "2.5",
            "--dump-every",
            "0.1",
            "--work",
            w,
            "--out",
            o_dir,
            "--quiet",
        ];
        args.extend_from_slice(extra);
        run(&args)
    };
    let o = short_b(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let b = &summary["B"];
    // The paper: N_small 2545, N_large 394, ν̄ = 0.8149 (glued disks counted half).
    assert_eq!(b["n_small"], 2545);
    assert_eq!(b["n_large"], 394);
    assert!(
        (b["nu_global"].as_f64().unwrap() - 0.8149).abs() < 5e-5,
        "{b}"
    );
    // The fit exists and its errors are positive and smaller than the values.
    for (k, e) in [("v0", "v0_err"), ("s", "s_err")] {
        let (v, err) = (b[k].as_f64().unwrap(), b[e].as_f64().unwrap());
        assert!(v > 0.0 && err > 0.0 && err < v, "{k} = {v} ± {err}");
    }
    for f in [
        "fig1_snapshot.svg",
        "fig2_volume_fraction.svg",
        "fig3_velocity.svg",
        "fig4_fabric.svg",
        "fig5_stress.svg",
        "fig_orientation.svg",
        "fig6_spin.svg",
        "fig7_bulk_stiffness.svg",
        "fig8_shear_stiffness.svg",
        "fig9_torque_resistance.svg",
    ] {
        let text = std::fs::read_to_string(out.join(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(
            text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
            "{f}"
        );
    }
    // Figure 1 draws every particle of the snapshot: free ones plus the 36 glued.
    let fig1 = std::fs::read_to_string(out.join("fig1_snapshot.svg")).unwrap();
    assert_eq!(fig1.matches("<circle").count(), 2545 + 394 + 36);
    let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
    assert!(
        readme.contains("Not the paper's protocol"),
        "a 2.5 s run must say so"
    );
    assert!(
        readme.contains("| B | 2545 / 2545 | 394 / 394 | 0.8149 / 0.8149 |"),
        "{readme}"
    );
    // The averages are those of `average` itself, with its fields.csv kept per run.
    assert!(work.join("couette-B/rings150/fields.csv").is_file());
    assert!(work.join("couette-B/rings300/fields.csv").is_file());

    // --reuse skips the complete simulation and gives the same summary.
    let again = short_b(&["--reuse"]);
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("reproduction.json")).unwrap())
            .unwrap();
    assert_eq!(meta["simulations_reused"], true);
    let summary2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, summary2);
}

#[test]
fn bad_arguments_are_one_line_errors() {
    // Flags granavg refuses are a bad command line: status 2.
    for (args, needle) in [
        (vec!["reproduce", "nature1999"], "unknown paper"),
        (
            vec!["reproduce", "--runs", "A,D"],
            "`D` is not one of A, B, C",
        ),
        (
            vec!["reproduce", "--t-end", "10", "--t-min", "20"],
            "averaging window",
        ),
        // Two simulations of one run would race into one folder (probe 15).
        (
            vec!["reproduce", "--runs", "A,b,a"],
            "--runs A,b,a: run A is named twice",
        ),
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(needle) && err.trim().lines().count() == 1,
            "{args:?}: {err}"
        );
    }
}
