//! `granavg simulate` on the command line.

use crate::support::{run, tempdir};

#[test]
fn list_names_every_contract_scene() {
    let out = run(&["simulate", "--list"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for name in [
        "couette-A",
        "couette-B",
        "couette-C",
        "couette-quick",
        "couette-bench",
    ] {
        assert!(
            text.lines()
                .any(|l| l.split_whitespace().next() == Some(name) && l.len() > name.len() + 10),
            "{name} missing from --list:\n{text}"
        );
    }
}

#[test]
fn simulate_writes_liggghts_files_and_ends_with_the_rate() {
    let dir = tempdir("sim_cli_quick");
    let out = run(&[
        "simulate",
        "couette-quick",
        "--out",
        dir.to_str().unwrap(),
        "--steps",
        "2500",
        "--threads",
        "2",
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let last = text.lines().last().unwrap();
    let rate: f64 = last
        .strip_prefix("particle-steps/s: ")
        .unwrap()
        .parse()
        .unwrap();
    assert!(rate > 0.0);
    for f in [
        "dump.0",
        "contacts.2500",
        "walls.2500",
        "dump.2500",
        "scene.toml",
        "in.granavg",
        "restart.bin",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let c = std::fs::read_to_string(dir.join("contacts.2500")).unwrap();
    let header = c.lines().find(|l| l.starts_with("ITEM: ENTRIES")).unwrap();
    assert_eq!(header.split_whitespace().count(), 2 + 35);
    let row = c.lines().last().unwrap();
    assert_eq!(row.split_whitespace().count(), 35);
    // The input-script fragment's particle dump names the columns the dumps really have.
    let frag = std::fs::read_to_string(dir.join("in.granavg")).unwrap();
    let dump_line = frag.lines().find(|l| l.starts_with("dump dp ")).unwrap();
    let d = std::fs::read_to_string(dir.join("dump.2500")).unwrap();
    let atoms = d.lines().find(|l| l.starts_with("ITEM: ATOMS")).unwrap();
    assert_eq!(
        dump_line.split_whitespace().skip(6).collect::<Vec<_>>(),
        atoms.split_whitespace().skip(2).collect::<Vec<_>>(),
        "{dump_line}"
    );
    // The resolved scene runs as a scene file and continues from the restart.
    let again = tempdir("sim_cli_resume");
    let out = run(&[
        "simulate",
        dir.join("scene.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--restart",
        dir.join("restart.bin").to_str().unwrap(),
        "--steps",
        "10",
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(again.join("dump.2510").is_file());
    // A restart of another scene is refused, naming the file.
    let out = run(&[
        "simulate",
        "couette-bench",
        "--out",
        again.to_str().unwrap(),
        "--restart",
        dir.join("restart.bin").to_str().unwrap(),
        "--quiet",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("restart.bin"),
        "{err}"
    );
    let out = run(&[
        "simulate",
        "couette-quick",
        "--out",
        again.to_str().unwrap(),
        "--restart",
        dir.join("restart.bin").to_str().unwrap(),
        "--steps",
        "10",
        "--quiet",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(again.join("dump.2510").is_file());
}

#[test]
fn an_unknown_scene_is_one_line_with_status_1() {
    let err = crate::support::one_error_line(&["simulate", "no-such-scene", "--out", "/tmp/x"]);
    assert!(err.starts_with("no-such-scene:"), "{err}");
}

/// `--sync` makes `simulate` wait for the disk and changes no byte of what it writes: the
/// same files, with the same bytes, as a run without it, and no temporary name left.
#[test]
fn simulate_with_sync_writes_the_same_files() {
    let files = |sync: bool| {
        let dir = tempdir(if sync {
            "sim_cli_sync"
        } else {
            "sim_cli_nosync"
        });
        let mut args = vec!["simulate", "couette-quick", "--out", dir.to_str().unwrap()];
        args.extend(["--steps", "500", "--threads", "1", "--quiet"]);
        if sync {
            args.push("--sync");
        }
        let out = run(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
            .into_iter()
            .map(|n| {
                let bytes = std::fs::read(dir.join(&n)).unwrap();
                (n, bytes)
            })
            .collect::<Vec<_>>()
    };
    let plain = files(false);
    assert!(
        plain.iter().any(|(n, _)| n == "dump.500"),
        "{:?}",
        plain.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(plain.iter().all(|(n, _)| !n.ends_with(".partial")));
    assert!(plain == files(true), "simulate --sync");
}
