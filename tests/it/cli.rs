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

/// An input that another program truncates while `average` has it mapped into memory
/// (a simulation started again into the same dump, say) ends the run with one error line
/// and status 1, never with "Bus error". Where the truncation comes first, the short file is
/// the error; where it comes after the file was read, the run succeeds. Which of the three
/// happens depends on timing, so the truncation is tried at several moments; every one must
/// end in a status, not a signal.
#[test]
fn an_input_truncated_while_mapped_is_one_error_line_not_a_signal() {
    use std::io::Write;
    let dir = crate::support::tempdir("cli_truncated_while_mapped");
    let rows = 400_000;
    let mut text = Vec::with_capacity(rows * 100);
    write!(
        text,
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{rows}\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z vx vy vz radius mass\n"
    )
    .unwrap();
    for i in 0..rows {
        let f = (i as f64 + 0.5) / rows as f64;
        writeln!(
            text,
            "{} 1 {f:.17} {:.17} {:.17} 0 0 0 0.0001 1e-9",
            i + 1,
            (f * 7.0).fract(),
            (f * 13.0).fract()
        )
        .unwrap();
    }
    let path = dir.join("dump.particles");
    // `granavg average` of the dump into `out`.
    let average = |out: &str| {
        let mut c = crate::support::granavg();
        c.args(["average", path.to_str().unwrap(), "--quiet", "--out"])
            .arg(dir.join(out));
        c
    };
    let mut seen = Vec::new();
    for delay_ms in [0u64, 5, 15, 30, 60, 120] {
        std::fs::write(&path, &text).unwrap();
        let child = average("out")
            .args(["--threads", "1"])
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay_ms));
        std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .unwrap()
            .set_len(1 << 20)
            .unwrap();
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        let code = o.status.code();
        assert!(
            code.is_some(),
            "after {delay_ms} ms: ended by a signal ({:?}): {err}",
            o.status
        );
        if code == Some(1) {
            assert_eq!(err.lines().count(), 1, "after {delay_ms} ms: {err}");
            let mapped = err.contains("truncated while it was being read");
            assert!(
                mapped || err.contains("dump.particles"),
                "after {delay_ms} ms: {err}"
            );
            seen.push(if mapped { "sigbus" } else { "short file" });
        } else {
            assert_eq!(code, Some(0), "after {delay_ms} ms: {err}");
            seen.push("read before");
        }
    }
    eprintln!("truncation outcomes by delay: {seen:?}");

    // Untouched, the 40 MB file (mapped) and the same file read with --no-mmap give the
    // same bytes.
    std::fs::write(&path, &text).unwrap();
    let csv = |extra: &[&str], out: &str| {
        let o = average(out)
            .args(["--bins", "3"])
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read(dir.join(out).join("fields.csv")).unwrap()
    };
    let mapped = csv(&[], "mapped");
    assert!(mapped.len() > 1000);
    assert_eq!(mapped, csv(&["--no-mmap"], "read"));
}
