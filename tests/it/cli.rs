//! The command line surface of the contract.

use crate::support::run;

#[test]
fn help_lists_all_five_verbs() {
    let out = run(&["--help"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for verb in ["average", "simulate", "info", "accuracy", "demo"] {
        assert!(
            text.lines().any(|l| l.trim_start().starts_with(verb)),
            "--help lacks {verb}:\n{text}"
        );
    }
}

#[test]
fn bad_command_line_is_one_line_and_status_2() {
    let out = run(&["average", "--weight", "bogus", "dump.1"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("bogus"), "{err}");
}

#[test]
fn average_accepts_every_contract_flag() {
    // Parsing must accept the whole flag set; the run itself fails for the missing file.
    let out = run(&[
        "average",
        "--contacts",
        "c.1",
        "--walls",
        "w.1",
        "--allow-missing-contacts",
        "--format",
        "liggghts",
        "--contact-columns",
        "id1=13,id2=14",
        "--liggghts-keywords",
        "pos,vel,id,force",
        "--input-script",
        "in.x",
        "--geometry",
        "cylindrical",
        "--bins",
        "10",
        "--box",
        "-1,1,-1,1",
        "--periodic",
        "xy",
        "--center",
        "0,0",
        "--r-min",
        "0.1",
        "--r-max",
        "0.2",
        "--weight",
        "exact",
        "--t-min",
        "0",
        "--t-max",
        "1",
        "--dt",
        "1e-5",
        "--every",
        "2",
        "--branch",
        "radius",
        "--dimension",
        "2",
        "--height",
        "1",
        "--density",
        "2500",
        "--out",
        "o",
        "--plots",
        "--threads",
        "1",
        "--quiet",
        "--",
        "dump.1",
    ]);
    assert_ne!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn granavg_profile_prints_the_phases_of_a_run() {
    // GRANAVG_PROFILE=1: one stderr line of wall times whose phases, run one after the other,
    // add up to no more than the total.
    let d = crate::support::repo().join("fixtures/liggghts/periodic3d");
    let out_dir = crate::support::tempdir("cli-profile");
    let out = crate::support::granavg()
        .env("GRANAVG_PROFILE", "1")
        .args(["average", "--quiet", "--bins", "2", "--liggghts-keywords"])
        .arg("pos,vel,id,force,force_normal,force_tangential,torque,history,contactArea,delta,contactPoint")
        .arg(d.join("dump.particles"))
        .arg("--contacts")
        .arg(d.join("dump.contacts"))
        .arg("--out")
        .arg(&out_dir)
        .output()
        .unwrap();
    assert!(out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    let line = err
        .lines()
        .find(|l| l.starts_with("phases: first read "))
        .unwrap_or_else(|| panic!("no phases line: {err}"));
    let secs = |after: &str| -> f64 {
        let k = line
            .find(after)
            .unwrap_or_else(|| panic!("{after} in {line}"))
            + after.len();
        line[k..].split(' ').next().unwrap().parse().unwrap()
    };
    let (first, together, finish, outputs, total) = (
        secs("first read "),
        secs("together "),
        secs("finish "),
        secs("outputs "),
        secs("total "),
    );
    assert!(line.contains("; 3 snapshots:"), "{line}");
    assert!(
        first + together + finish + outputs <= total + 5e-4,
        "{line}"
    );
    assert!(secs("add_snapshot ") <= together + 1e-4, "{line}");
}
