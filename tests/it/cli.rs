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
