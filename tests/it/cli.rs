//! The command line surface of the contract.

use crate::support::run;
use granavg_readers::lammps::PAIR_GRAN_LOCAL_KEYWORDS;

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
        .arg(PAIR_GRAN_LOCAL_KEYWORDS.replace(' ', ","))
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

/// A time window that can select nothing is one error line and status 1, never a run that
/// writes complete-looking all-NaN fields: `--t-min` after `--t-max`, a window past every
/// snapshot (the error says where the snapshots are), a zero, negative or NaN `--dt`, a NaN
/// bound.
#[test]
fn time_window_mistakes_are_one_error_line_and_leave_no_output() {
    use crate::support::{error_line, repo, tempdir};
    let d = repo().join("fixtures/lammps/2d");
    let (p, c, s) = (
        d.join("dump.particles"),
        d.join("dump.contacts"),
        d.join("in.2d"),
    );
    let out = tempdir("cli-time-window");
    let o = out.to_str().unwrap();
    let base = [
        "average",
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--input-script",
        s.to_str().unwrap(),
        "--quiet",
        "--out",
        o,
    ];
    // Status 2 where the flags alone are wrong (a bad command line), 1 where they select
    // nothing of these files.
    let cases: [(&[&str], &str, i32); 7] = [
        (
            &["--dt", "1", "--t-min", "800", "--t-max", "200"],
            "--t-min 800 is after --t-max 200: the time window holds no time (expected --t-min <= --t-max)",
            2,
        ),
        (
            &["--dt", "1", "--t-min", "5000"],
            "dump.particles: no snapshot in the time window [5000, inf]: the 11 snapshots run from TIMESTEP 0 (t = 0) to TIMESTEP 1000 (t = 1000) (expected --t-min/--t-max/--dt to select at least one)",
            1,
        ),
        (
            &["--dt", "1", "--t-min", "150", "--t-max", "190"],
            "no snapshot in the time window [150, 190]",
            1,
        ),
        (&["--dt", "0", "--t-min", "1"], "--dt 0: expected a positive finite timestep length", 2),
        (&["--dt=-1e-5"], "--dt -0.00001: expected a positive finite timestep length", 2),
        (&["--dt", "-1e-5"], "--dt -0.00001: expected a positive finite timestep length", 2),
        (&["--dt", "1", "--t-min=nan"], "--t-min NaN: expected a finite time", 2),
    ];
    for (extra, want, code) in cases {
        let _ = std::fs::remove_dir_all(&out);
        let mut args = base.to_vec();
        args.extend_from_slice(extra);
        let err = error_line(&args, code);
        assert!(err.contains(want), "{extra:?}: {err}");
        assert!(
            !out.join("fields.json").exists(),
            "{extra:?}: fields.json written"
        );
        assert!(
            !out.join("fields.csv").exists(),
            "{extra:?}: fields.csv written"
        );
    }
}

/// A `--box` where no particle is: the run succeeds (an empty region is data, not an error),
/// its densities are 0 and its ratios NaN, and the warning says so and asks whether the
/// region is where the particles are (it used to say "every field there is NaN" above rows of
/// zeros). The box is the 2D fixture's with fixed sides: in its own periodic box the region
/// would hold the particles' images (`cartesian_box_images`).
#[test]
fn a_region_without_particles_is_zero_density_with_a_warning_that_says_so() {
    use crate::support::{average_fields, repo, tempdir};
    let d = repo().join("fixtures/lammps/2d");
    let dir = tempdir("cli-empty-region-in");
    let text = std::fs::read_to_string(d.join("dump.particles")).unwrap();
    assert!(text.contains("BOX BOUNDS pp pp pp"));
    let p = dir.join("dump.particles");
    std::fs::write(
        &p,
        text.replace("BOX BOUNDS pp pp pp", "BOX BOUNDS ff ff ff"),
    )
    .unwrap();
    let (c, s) = (d.join("dump.contacts"), d.join("in.2d"));
    let (rows, json) = average_fields(
        &[
            p.to_str().unwrap(),
            "--contacts",
            c.to_str().unwrap(),
            "--input-script",
            s.to_str().unwrap(),
            "--box",
            "1,2,1,2",
        ],
        &tempdir("cli-empty-region"),
    );
    let r = &rows[0];
    for z in ["nu", "rho", "sigma_xx", "fabric_xx", "ekin", "contacts"] {
        assert_eq!(r[z], 0.0, "{z}");
    }
    for n in ["v_x", "omega_z", "eps_xx", "sigma_angle"] {
        assert!(r[n].is_nan(), "{n}");
    }
    let w: Vec<&str> = json["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        w.iter().any(|w| w
            .starts_with("volume 0: no particle in any snapshot: the densities there")
            && w.contains("are 0, the ratios")
            && w.contains("no volume holds any particle")),
        "{w:?}"
    );
    assert!(
        !w.iter().any(|w| w.contains("every field there is NaN")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.starts_with("--box reaches past the box's fixed sides along x")),
        "{w:?}"
    );
}

/// `--sync` (before or after the verb) waits for the disk and changes no byte: the same
/// fields.csv, fields.vtr and fields.json rows as a run without it, and in each folder the
/// three files alone, no temporary name left.
#[test]
fn sync_changes_no_byte_of_the_outputs() {
    let d = crate::support::repo().join("fixtures/liggghts/periodic3d");
    let dir = crate::support::tempdir("cli-sync");
    let average = |before: &[&str], after: &[&str], out: &str| {
        let o = crate::support::granavg()
            .args(before)
            .args(["average", "--quiet", "--bins", "2", "--liggghts-keywords"])
            .arg(PAIR_GRAN_LOCAL_KEYWORDS.replace(' ', ","))
            .arg(d.join("dump.particles"))
            .arg("--contacts")
            .arg(d.join("dump.contacts"))
            .args(after)
            .arg("--out")
            .arg(dir.join(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let mut names: Vec<String> = std::fs::read_dir(dir.join(out))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["fields.csv", "fields.json", "fields.vtr"], "{out}");
        let read = |name: &str| std::fs::read(dir.join(out).join(name)).unwrap();
        let json: serde_json::Value = serde_json::from_slice(&read("fields.json")).unwrap();
        (read("fields.csv"), read("fields.vtr"), json["rows"].clone())
    };
    let plain = average(&[], &[], "plain");
    assert!(
        plain.2.as_array().is_some_and(|r| r.len() == 2),
        "two volumes"
    );
    assert!(
        plain == average(&[], &["--sync"], "after"),
        "average --sync"
    );
    assert!(
        plain == average(&["--sync"], &[], "before"),
        "granavg --sync average"
    );
}

/// `--dt` turns TIMESTEPs into times only where the files carry none: with LAMMPS'
/// `dump_modify time yes` (`ITEM: TIME`) it is not used, and a warning says so; the times
/// in fields.json stay the file's (0 to 0.003 over TIMESTEPs 0 to 300, not 0 to 300).
#[test]
fn dt_beside_the_files_own_times_is_warned_about() {
    use crate::support::{average_fields, repo, tempdir, warnings};
    let d = repo().join("fixtures/lammps/reader-cases");
    for (file, own) in [("dump.x", true), ("dump.xu", false)] {
        let path = d.join(file);
        let (_, json) = average_fields(
            &[path.to_str().unwrap(), "--dt", "1", "--bins", "1"],
            &tempdir(&format!("cli-dt-{file}")),
        );
        let warned = warnings(&json)
            .iter()
            .any(|w| w.starts_with("--dt 1 is not used where a snapshot carries its own time (the first at TIMESTEP 0)"));
        assert_eq!(warned, own, "{file}: {:?}", json["warnings"]);
        let end = json["time_window"][1].as_f64().unwrap();
        let want = if own { 3e-3 } else { 300.0 };
        assert!((end - want).abs() <= 1e-12 * want, "{file}: {end}");
    }
}

/// `info` on a particle file and a contact file whose columns nothing explains: the error is
/// the one stderr line (status 1), and in text the particle file is still described; `--json`
/// writes nothing rather than a report that lacks a file.
#[test]
fn info_describes_the_files_it_can_beside_one_it_cannot() {
    let d = crate::support::repo().join("fixtures/lammps/periodic3d");
    let (p, c) = (d.join("dump.particles"), d.join("dump.contacts"));
    let (p, c) = (p.to_str().unwrap(), c.to_str().unwrap());
    let o = run(&["info", c, p]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("dump.contacts:9: cannot tell what the 18 columns"),
        "{err}"
    );
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("dump.particles: lammps-dump-custom (particles), 3 snapshots")
            && !text.contains("dump.contacts:"),
        "{text}"
    );
    let o = run(&["info", "--json", c, p]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// Three cells along x of a closed box, particles (v_x = 1, then 2) in the first two: the
/// first cell's gradient is the one-sided difference (2 − 1)/(1.5 − 0.5) = 1; the middle
/// cell's neighbour on the right is empty, so its gradient is NaN, and a warning says why
/// (before, only the empty cell was explained).
#[test]
fn a_gradient_left_undefined_by_an_empty_neighbour_is_explained() {
    use crate::support::{average_fields, tempdir, warnings};
    let d = tempdir("cli-gradient-empty-neighbour");
    let dump = d.join("dump.0");
    std::fs::write(
        &dump,
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 3\n0 1\n-0.5 0.5\nITEM: ATOMS id type x y z vx vy vz radius mass\n1 1 0.5 0.5 0 1 0 0 0.1 1\n2 1 1.5 0.5 0 2 0 0 0.1 1\n",
    )
    .unwrap();
    let (rows, json) = average_fields(
        &[
            dump.to_str().unwrap(),
            "--bins",
            "3,1",
            "--weight",
            "center",
        ],
        &d.join("out"),
    );
    assert!(
        (rows[0]["gradv_xx"] - 1.0).abs() <= 1e-15,
        "{}",
        rows[0]["gradv_xx"]
    );
    assert!(rows[1]["gradv_xx"].is_nan() && rows[2]["gradv_xx"].is_nan());
    let w = warnings(&json);
    assert!(
        w.iter()
            .any(|w| w.starts_with("volume 1: a neighbour along a binned axis holds no particle")),
        "{w:?}"
    );
    assert!(
        w.iter()
            .any(|w| w.starts_with("volume 2: no particle in any snapshot")),
        "{w:?}"
    );
}

/// `info` describes each glob's files in TIMESTEP order, as `average` takes them
/// (`dump.2500` before `dump.10000`), not in the order of their names.
#[test]
fn info_lists_a_globs_files_in_timestep_order() {
    let dir = crate::support::tempdir("info-timestep-order");
    for t in [10000, 2500, 300] {
        std::fs::write(
            dir.join(format!("dump.{t}")),
            format!("ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 4\n0 4\n0 4\nITEM: ATOMS id type x y z radius\n1 1 1 1 1 0.5\n"),
        )
        .unwrap();
    }
    let glob = format!("{}/dump.*", dir.display());
    let out = crate::support::run(&["info", "--json", &glob]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let steps: Vec<u64> = json["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["snapshots"][0]["timestep"].as_u64().unwrap())
        .collect();
    assert_eq!(steps, [300, 2500, 10000]);
}
