//! The dumps' times from the input script where the files carry none: TIMESTEP × the
//! script's `timestep`, counted as the engine counts its own time. LAMMPS keeps its elapsed
//! time across `reset_timestep`, LIGGGHTS starts it again (acceptance probe 14b found
//! TIMESTEP × dt taken after a LAMMPS reset, 0.004 s early here, without a word). The truths
//! are the engines' own: LAMMPS' `ITEM: TIME` of the same snapshots, LIGGGHTS' thermo `Time`.
//! Engine runs in `fixtures/{lammps,liggghts}/reset-timestep/`.

use crate::support::{average_error, average_fields, repo, series_csv, tempdir, warnings};
use std::path::{Path, PathBuf};

fn fixture(engine: &str, file: &str) -> PathBuf {
    repo()
        .join("fixtures")
        .join(engine)
        .join("reset-timestep")
        .join(file)
}

/// (TIMESTEP, ITEM: TIME) of each snapshot of a dump that carries its times.
fn dump_times(path: &Path) -> Vec<(u64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let after = |i: usize| lines[i + 1].trim().to_string();
    let mut out = Vec::new();
    for (i, l) in lines.iter().enumerate() {
        if *l == "ITEM: TIME" {
            let time: f64 = after(i).parse().unwrap();
            assert_eq!(lines[i + 2], "ITEM: TIMESTEP");
            out.push((after(i + 2).parse().unwrap(), time));
        }
    }
    out
}

/// (Step, Time) of the thermo lines of the last run of a log with `thermo_style custom step
/// time`.
fn last_run_times(log: &Path) -> Vec<(u64, f64)> {
    let text = std::fs::read_to_string(log).unwrap();
    let start = text.rfind("Step").unwrap();
    text[start..]
        .lines()
        .skip(1)
        .map_while(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            match (w.len(), w.first().and_then(|s| s.parse::<u64>().ok())) {
                (2, Some(step)) => Some((step, w[1].parse().unwrap())),
                _ => None,
            }
        })
        .collect()
}

/// `granavg average DUMP --input-script SCRIPT --series`: (timestep, time) of each row,
/// and fields.json.
fn series_times(
    dump: &Path,
    script: &Path,
    extra: &[&str],
    out: &str,
) -> (Vec<(u64, f64)>, serde_json::Value) {
    let dir = tempdir(out);
    let (d, s) = (dump.to_str().unwrap(), script.to_str().unwrap());
    let mut args = vec![d, "--input-script", s, "--bins", "1", "--series"];
    args.extend_from_slice(extra);
    let (_, json) = average_fields(&args, &dir);
    let rows = series_csv(&dir)
        .iter()
        .map(|r| (r["timestep"] as u64, r["time"]))
        .collect();
    (rows, json)
}

/// The warnings that speak of the script or of `--dt` (the others say which fields are NaN
/// for two spheres without contacts in one volume).
fn script_warnings(json: &serde_json::Value, script: &Path) -> Vec<String> {
    let name = script.file_name().unwrap().to_str().unwrap();
    warnings(json)
        .into_iter()
        .filter(|w| w.contains(name) || w.contains("--dt"))
        .collect()
}

fn assert_times(got: &[(u64, f64)], truth: &[(u64, f64)], what: &str) {
    assert_eq!(got.len(), truth.len(), "{what}: {got:?} for {truth:?}");
    for ((s, t), (s0, t0)) in got.iter().zip(truth) {
        assert_eq!(s, s0, "{what}");
        // The engines print the time to 16-17 digits.
        assert!(
            (t - t0).abs() <= 1e-15 * t0.abs(),
            "{what}: TIMESTEP {s}: time {t}, the engine's {t0}"
        );
    }
}

#[test]
fn after_a_lammps_reset_timestep_the_times_are_lammps_own() {
    let truth = dump_times(&fixture("lammps", "dump.timed"));
    // 200 steps of 2e-5 s before the reset: LAMMPS' TIME at TIMESTEP 0 after it is 0.004.
    assert_eq!(truth.len(), 4);
    assert_eq!(truth[0], (0, 0.004));
    let (rows, json) = series_times(
        &fixture("lammps", "dump.untimed"),
        &fixture("lammps", "in.reset"),
        &[],
        "times_lammps_reset",
    );
    assert_times(&rows, &truth, "LAMMPS after reset_timestep");
    let w = script_warnings(&json, &fixture("lammps", "in.reset"));
    assert!(w.is_empty(), "{w:?}");
    // The window takes those times: [0.005, 0.006] is TIMESTEPs 50 and 100 (TIMESTEP x dt
    // alone would put them at 0.001 and 0.002, outside it).
    let (rows, json) = series_times(
        &fixture("lammps", "dump.untimed"),
        &fixture("lammps", "in.reset"),
        &["--t-min", "0.005", "--t-max", "0.006"],
        "times_lammps_reset_window",
    );
    assert_eq!(json["snapshots_used"], 2);
    assert_times(&rows, &truth[1..3], "LAMMPS window after reset_timestep");
    // `--dt` is TIMESTEP x dt as given, with no origin of its own.
    let (rows, _) = series_times(
        &fixture("lammps", "dump.untimed"),
        &fixture("lammps", "in.reset"),
        &["--dt", "2e-5"],
        "times_lammps_reset_dt",
    );
    let plain: Vec<(u64, f64)> = truth.iter().map(|(s, _)| (*s, *s as f64 * 2e-5)).collect();
    assert_times(&rows[1..], &plain[1..], "--dt");
    assert_eq!(rows[0], (0, 0.0));
}

#[test]
fn after_a_liggghts_reset_timestep_the_times_start_again_as_liggghts_does() {
    let truth: Vec<(u64, f64)> = last_run_times(&fixture("liggghts", "log.reset"));
    assert_eq!(
        truth.iter().map(|t| t.0).collect::<Vec<_>>(),
        [0, 50, 100, 150]
    );
    assert_eq!(truth[0].1, 0.0, "LIGGGHTS' time starts again");
    let (rows, json) = series_times(
        &fixture("liggghts", "dump.untimed"),
        &fixture("liggghts", "in.reset"),
        &[],
        "times_liggghts_reset",
    );
    assert_eq!(rows[0], (0, 0.0));
    assert_times(&rows[1..], &truth[1..], "LIGGGHTS after reset_timestep");
    let w = script_warnings(&json, &fixture("liggghts", "in.reset"));
    assert!(w.is_empty(), "{w:?}");
}

/// The script's `timestep` in a file it includes, found beside the script (probe 14b: the
/// dumps were taken to have no times); an include granavg cannot read is named.
#[test]
fn a_timestep_in_an_included_file_gives_the_times() {
    let truth = dump_times(&fixture("lammps", "dump.timed"));
    let dir = tempdir("times_include");
    let script = std::fs::read_to_string(fixture("lammps", "in.reset")).unwrap();
    assert!(script.contains("\ntimestep 2e-5\n"));
    std::fs::write(
        dir.join("in.main"),
        script.replace(
            "\ntimestep 2e-5\n",
            "\ninclude in.settings\ninclude in.gone\n",
        ),
    )
    .unwrap();
    std::fs::write(dir.join("in.settings"), "# settings\ntimestep 2e-5\n").unwrap();
    let (rows, json) = series_times(
        &fixture("lammps", "dump.untimed"),
        &dir.join("in.main"),
        &[],
        "times_include_out",
    );
    assert_times(&rows, &truth, "timestep in an included file");
    let w = script_warnings(&json, &dir.join("in.main"));
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with(&format!(
            "{}:14: include in.gone: not read (no file {}",
            dir.join("in.main").display(),
            dir.join("in.gone").display()
        )),
        "{}",
        w[0]
    );
}

/// Where the script gives no times, a window that needs them fails with the reason in its
/// one line (probe 14b: the reason was a warning, which a failed run does not show), and
/// where the dumps carry their own times the reason is not said at all.
#[test]
fn a_script_without_times_says_why_where_times_are_needed_only() {
    let dir = tempdir("times_variable");
    let script = std::fs::read_to_string(fixture("lammps", "in.reset")).unwrap();
    let script = script.replace(
        "\ntimestep 2e-5\n",
        // An expression, which granavg does not evaluate (one number it does, below).
        "\nvariable d equal 4e-5/2\ntimestep ${d}\n",
    );
    let path = dir.join("in.var");
    std::fs::write(&path, script).unwrap();
    let (untimed, timed) = (
        fixture("lammps", "dump.untimed"),
        fixture("lammps", "dump.timed"),
    );
    let s = path.to_str().unwrap();
    let e = average_error(
        &[
            untimed.to_str().unwrap(),
            "--input-script",
            s,
            "--t-min",
            "0.005",
        ],
        &dir.join("out"),
        1,
    );
    assert!(
        e.contains("snapshot at TIMESTEP 0: no time in the file"),
        "{e}"
    );
    assert!(
        e.contains(&format!("({s}:14: timestep ${{d}} is no positive number")),
        "{e}"
    );
    // Without a window the run goes on without times, and says why.
    let (rows, json) = series_times(&untimed, &path, &[], "times_variable_untimed");
    assert!(rows.iter().all(|r| r.1.is_nan()), "{rows:?}");
    let w = script_warnings(&json, &path);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with(&format!("{s}:14: timestep ${{d}} is no positive number")),
        "{w:?}"
    );
    // The same script with dumps that carry ITEM: TIME: their times, and no word of the
    // script's.
    let (rows, json) = series_times(&timed, &path, &["--t-min", "0.005"], "times_variable_timed");
    let truth = dump_times(&timed);
    assert_times(&rows, &truth[1..], "dump times");
    let w = script_warnings(&json, &path);
    assert!(w.is_empty(), "{w:?}");
}

/// `info --input-script` gives the snapshots the times `average` gives them (probe 15: its
/// help promised them and it gave none), and says where they come from.
#[test]
fn info_gives_the_scripts_times_as_average_does() {
    let truth = dump_times(&fixture("lammps", "dump.timed"));
    let (d, s) = (
        fixture("lammps", "dump.untimed"),
        fixture("lammps", "in.reset"),
    );
    let o = crate::support::run(&[
        "info",
        "--json",
        d.to_str().unwrap(),
        "--input-script",
        s.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let got: Vec<(u64, f64)> = json["files"][0]["snapshots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (s["timestep"].as_u64().unwrap(), s["time"].as_f64().unwrap()))
        .collect();
    assert_times(&got, &truth, "info");
    let from = json["times_from"].as_str().unwrap();
    assert!(
        from.starts_with(&format!(
            "TIMESTEP x the timestep 0.00002 of {}:13, from the time 0.004 at TIMESTEP 0",
            s.display()
        )),
        "{from}"
    );
    // Without the script: no times.
    let o = crate::support::run(&["info", "--json", d.to_str().unwrap()]);
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json["files"][0]["snapshots"][0]["time"].is_null());
    assert!(json.get("times_from").is_none());
}

/// A script in other units than SI: the run's numbers are its own, and fields.json's SI
/// unit strings would mislabel them, so a warning names the `units` line (probe 15).
#[test]
fn a_script_in_cgs_units_is_warned_about() {
    let dir = tempdir("times_cgs");
    let script = std::fs::read_to_string(fixture("lammps", "in.reset")).unwrap();
    assert!(script.contains("\nunits si\n"));
    let path = dir.join("in.cgs");
    std::fs::write(&path, script.replace("\nunits si\n", "\nunits cgs\n")).unwrap();
    let (_, json) = series_times(
        &fixture("lammps", "dump.untimed"),
        &path,
        &[],
        "times_cgs_out",
    );
    let w = script_warnings(&json, &path);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with(&format!(
            "{}:2: units cgs: granavg converts no units",
            path.display()
        )),
        "{}",
        w[0]
    );
    assert_eq!(
        json["columns"]["sigma_xx"]["unit"], "Pa",
        "the labels stay SI's"
    );
}

/// `variable dt equal 2e-5` and `timestep ${dt}`, the common idiom (probe 15: no times):
/// the times are those of the literal `timestep 2e-5`, LAMMPS' own.
#[test]
fn a_timestep_from_a_variable_of_one_number_gives_the_times() {
    let truth = dump_times(&fixture("lammps", "dump.timed"));
    let dir = tempdir("times_variable_number");
    let script = std::fs::read_to_string(fixture("lammps", "in.reset")).unwrap();
    let path = dir.join("in.varnum");
    std::fs::write(
        &path,
        script.replace(
            "\ntimestep 2e-5\n",
            "\nvariable dt equal 2e-5\ntimestep ${dt}\n",
        ),
    )
    .unwrap();
    let (rows, json) = series_times(
        &fixture("lammps", "dump.untimed"),
        &path,
        &[],
        "times_varnum",
    );
    assert_times(&rows, &truth, "timestep ${dt}");
    let w = script_warnings(&json, &path);
    assert!(w.is_empty(), "{w:?}");
}
