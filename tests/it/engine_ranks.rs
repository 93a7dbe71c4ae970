//! LAMMPS on 1, 2 and 4 MPI ranks (fixtures/lammps/ranks): contacts across processor
//! boundaries are written once with their whole force, whatever the rank count and `newton`;
//! per-processor files (`dump ... %`, `dump_modify nfile 2`) are pieces of one snapshot,
//! merged by TIMESTEP, and a TIMESTEP given twice is still refused.

use crate::support::{
    assert_sigma_is_pressure, average_fields, one_error_line, repo, run, tempdir, CsvRow,
};
use std::path::PathBuf;

fn ranks() -> PathBuf {
    repo().join("fixtures/lammps/ranks")
}

fn path(rel: &str) -> String {
    ranks().join(rel).display().to_string()
}

/// The thermo line of `step` in a run's `log.lammps`: `Step Atoms Volume v_nc c_pv[1..6]`
/// (`compute pressure NULL virial`, `thermo_modify format float %.17g`).
fn thermo(run: &str, step: u64) -> [f64; 10] {
    let log = std::fs::read_to_string(ranks().join(run).join("log.lammps")).unwrap();
    let mut header = false;
    let mut found = None;
    for line in log.lines() {
        if line.starts_with("Step Atoms Volume v_nc c_pv[1]") {
            header = true;
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .filter_map(|t| t.parse().ok())
            .collect();
        if header && v.len() == 10 && v[0] == step as f64 {
            found = Some(std::array::from_fn(|k| v[k]));
        }
    }
    found.unwrap_or_else(|| panic!("{run}: no thermo line for step {step}"))
}

/// Whole-box fields of one run's single-file dumps, both snapshots (500, 1500) averaged.
fn whole_box(run: &str, extra: &[&str]) -> CsvRow {
    let style = run.split('-').next().unwrap();
    let (p, c) = (
        path(&format!("{run}/dump.one.gz")),
        path(&format!("{run}/cdump.one.gz")),
    );
    let mut args = vec!["--bins", "1"];
    args.extend_from_slice(extra);
    average_run(&p, &c, style, &args, &format!("ranks-{run}"))
        .0
        .remove(0)
}

/// `average` of the particles `p` and contacts `c` of a run of the `style` input script
/// (`granular`, `hooke`), with `args`, into the folder `name`.
fn average_run(
    p: &str,
    c: &str,
    style: &str,
    args: &[&str],
    name: &str,
) -> (Vec<CsvRow>, serde_json::Value, PathBuf) {
    let out = tempdir(name);
    let s = path(&format!("in.{style}"));
    let mut all = vec![p, "--contacts", c, "--input-script", &s];
    all.extend_from_slice(args);
    let (rows, json) = average_fields(&all, &out);
    (rows, json, out)
}

/// σ over the whole periodic box against the mean of the engine's virial pressure at the two
/// dumped steps: σ_aa = P_aa, σ_yx = pxy, σ_zx = pxz, σ_zy = pyz.
fn assert_virial(row: &CsvRow, run: &str) {
    let (a, b) = (thermo(run, 500), thermo(run, 1500));
    // The files carry 17 digits (%.17g); summing ~310 contacts loses a few more: 1e-12
    // of the largest component (seen: 2e-15).
    let mean: [f64; 6] = std::array::from_fn(|k| (a[4 + k] + b[4 + k]) / 2.0);
    assert_sigma_is_pressure(row, mean, 1e-12, run);
    // `contacts` counts each contact once for each of its two particles: 2 × ½ Σ
    // contact/atom, so a contact written twice (or by neither rank) shows.
    assert_eq!(row["contacts"], a[3] + b[3], "{run}: contacts");
}

#[test]
fn every_rank_count_and_newton_setting_writes_each_contact_once_with_its_whole_force() {
    for style in ["granular", "hooke"] {
        for newton in ["off", "on"] {
            for np in [1, 2, 4] {
                let run = format!("{style}-newton-{newton}-np{np}");
                assert_virial(&whole_box(&run, &[]), &run);
            }
        }
    }
}

/// The fields of `particles` + `contacts` of granular-newton-off-np4 in 2 × 2 × 2 bins.
fn binned(particles: &str, contacts: &str, name: &str) -> String {
    fields_in_8_bins(
        &path(&format!("granular-newton-off-np4/{particles}")),
        &path(&format!("granular-newton-off-np4/{contacts}")),
        &format!("ranks-binned-{name}"),
    )
}

/// fields.csv of `p` + `c` (the `granular` input script's columns) in 2 × 2 × 2 bins.
fn fields_in_8_bins(p: &str, c: &str, name: &str) -> String {
    let out = average_run(p, c, "granular", &["--bins", "2,2,2"], name).2;
    std::fs::read_to_string(out.join("fields.csv")).unwrap()
}

#[test]
fn per_processor_files_are_merged_into_the_snapshots_of_the_single_file() {
    // The same dumps of the same run, written once as one file and as one file per rank
    // (`dump.*.%`, whose dump local files of ranks 1–3 have no header) and as two files
    // (`nfile 2`): the particles, each with its rank's rows, are the same.
    let one = binned("dump.one.gz", "cdump.one.gz", "one");
    assert_eq!(binned("ranks/dump.*.*", "ranks/cdump.*.*", "ranks"), one);
    assert_eq!(binned("nfile2/dump.*.*", "nfile2/cdump.*.*", "nfile2"), one);
    // And over the whole box, the engine's virial.
    let run = "granular-newton-off-np4";
    let (rows, json, _) = average_run(
        &path(&format!("{run}/ranks/dump.*.*")),
        &path(&format!("{run}/ranks/cdump.*.*")),
        "granular",
        &["--bins", "1"],
        "ranks-whole-pieces",
    );
    assert_virial(&rows[0], run);
    assert_eq!(json["snapshots_used"], 2);
}

#[test]
fn rows_in_rank_order_average_as_rows_sorted_by_id() {
    // Without `dump_modify sort id` LAMMPS writes the rows rank by rank, in an order that
    // changes between snapshots: the first ids of the two snapshots of `dump.one` differ
    // from 1 and from each other's order. The same rows sorted by id give the same fields.
    let text = String::from_utf8(
        std::process::Command::new("gzip")
            .args(["-dc", &path("granular-newton-off-np4/dump.one.gz")])
            .output()
            .unwrap()
            .stdout,
    )
    .unwrap();
    let mut sorted = String::new();
    let mut rows: Vec<&str> = Vec::new();
    let mut unsorted = 0;
    let flush = |rows: &mut Vec<&str>, sorted: &mut String, unsorted: &mut usize| {
        let id = |r: &&str| r.split(' ').next().unwrap().parse::<u64>().unwrap();
        if rows.windows(2).any(|w| id(&w[0]) > id(&w[1])) {
            *unsorted += 1;
        }
        rows.sort_by_key(id);
        for r in rows.drain(..) {
            sorted.push_str(r);
            sorted.push('\n');
        }
    };
    let mut in_atoms = false;
    for line in text.lines() {
        if line.starts_with("ITEM:") {
            flush(&mut rows, &mut sorted, &mut unsorted);
            in_atoms = line.starts_with("ITEM: ATOMS");
            sorted.push_str(line);
            sorted.push('\n');
        } else if in_atoms {
            rows.push(line);
        } else {
            sorted.push_str(line);
            sorted.push('\n');
        }
    }
    flush(&mut rows, &mut sorted, &mut unsorted);
    assert_eq!(unsorted, 2, "both snapshots are in rank order");
    let dir = tempdir("ranks-sorted-input");
    std::fs::write(dir.join("dump.sorted"), sorted).unwrap();
    let by_id = fields_in_8_bins(
        &dir.join("dump.sorted").display().to_string(),
        &path("granular-newton-off-np4/cdump.one.gz"),
        "ranks-sorted",
    );
    assert_eq!(by_id, binned("dump.one.gz", "cdump.one.gz", "rank-order"));
}

#[test]
fn a_timestep_given_twice_is_refused_even_beside_per_processor_pieces() {
    let d = ranks().join("granular-newton-off-np4");
    let s = path("in.granular");
    // The single file and the per-rank files hold the same particles at TIMESTEP 500.
    let (one, pieces) = (
        d.join("dump.one.gz").display().to_string(),
        d.join("ranks/dump.*.*").display().to_string(),
    );
    let c = d.join("ranks/cdump.*.*").display().to_string();
    let e = one_error_line(&[
        "average",
        &one,
        &pieces,
        "--contacts",
        &c,
        "--input-script",
        &s,
        "--out",
        &tempdir("ranks-twice").display().to_string(),
    ]);
    assert!(
        e.contains("TIMESTEP 500: this TIMESTEP appears twice (also in"),
        "{e}"
    );
    assert!(e.contains("particle id 1 in both"), "{e}");
    // Two contact files with a header of one TIMESTEP: rank 0 of `%` and file 0 of nfile 2.
    let p = d.join("ranks/dump.*.*").display().to_string();
    let c2 = d.join("nfile2/cdump.500.n0").display().to_string();
    let e = one_error_line(&[
        "average",
        &p,
        "--contacts",
        &c,
        &c2,
        "--input-script",
        &s,
        "--out",
        &tempdir("ranks-twice-c").display().to_string(),
    ]);
    assert!(
        e.contains("cdump.500.0: TIMESTEP 500: this TIMESTEP appears twice (also in")
            || e.contains("cdump.500.n0: TIMESTEP 500: this TIMESTEP appears twice (also in"),
        "{e}"
    );
    // A rank's rows without rank 0's file, which has their header.
    let bare = d.join("ranks/cdump.500.2").display().to_string();
    let e = one_error_line(&["info", &bare]);
    assert!(
        e.starts_with(&format!("{bare}: holds rows without a header")),
        "{e}"
    );
}

#[test]
fn a_per_processor_dump_local_of_several_snapshots_is_refused() {
    // `dump local cdump.%` (no `*`): rank 0's file holds every snapshot's header, the others
    // only rows, which cannot be split into snapshots. Made from the fixture's files as
    // LAMMPS writes them: rank 0's two snapshots in one file, rank 1's rows in another.
    let d = ranks().join("granular-newton-off-np4/ranks");
    let dir = tempdir("ranks-multi-snapshot-local");
    let read = |n: &str| std::fs::read(d.join(n)).unwrap();
    std::fs::write(
        dir.join("cdump.0"),
        [read("cdump.500.0"), read("cdump.1500.0")].concat(),
    )
    .unwrap();
    std::fs::write(
        dir.join("cdump.1"),
        [read("cdump.500.1"), read("cdump.1500.1")].concat(),
    )
    .unwrap();
    let c = dir.join("cdump.*").display().to_string();
    let e = one_error_line(&["info", &c, "--input-script", &path("in.granular")]);
    assert!(
        e.contains("cdump.0: TIMESTEP 1500: holds more than one snapshot"),
        "{e}"
    );
    assert!(e.contains("put `*` in the dump file name"), "{e}");
}

#[test]
fn info_counts_the_rows_of_each_rank_file() {
    let d = ranks().join("granular-newton-off-np4/ranks");
    let o = run(&[
        "info",
        "--json",
        &d.join("cdump.500.*").display().to_string(),
        &d.join("dump.500.*").display().to_string(),
        "--input-script",
        &path("in.granular"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut contacts = 0;
    let mut particles = 0;
    for f in json["files"].as_array().unwrap() {
        let path = f["path"].as_str().unwrap();
        let name = path.rsplit('/').next().unwrap();
        // Each file's own rows: LAMMPS writes `NUMBER OF ENTRIES` of rank 0's rows only, and
        // the other ranks' files have no header (their row count is their line count).
        let lines = std::fs::read_to_string(path).unwrap().lines().count() as u64;
        let head = if name == "cdump.500.0" || name.starts_with("dump.") {
            9
        } else {
            0
        };
        let count = f["snapshots"][0]["count"].as_u64().unwrap();
        assert_eq!(count, lines - head, "{name}");
        assert_eq!(f["snapshots"][0]["timestep"], 500, "{name}");
        if name.starts_with("cdump") {
            assert_eq!(f["kind"], "contacts", "{name}");
            contacts += count;
        } else {
            particles += count;
        }
    }
    // Σ over the ranks: ½ Σ contact/atom of the engine (v_nc at step 500), and every atom.
    let t = thermo("granular-newton-off-np4", 500);
    assert_eq!(contacts as f64, t[3]);
    assert_eq!(particles as f64, t[1]);
}

#[test]
fn liggghts_rank_files_merge_into_snapshots_whose_stress_is_the_virial() {
    // LIGGGHTS 3.8 on 2 ranks (fixtures/liggghts/ranks): the contacts of rank 1 are bare
    // rows; the 35 columns are inferred (all eleven keywords) and confirmed on the rows.
    let d = repo().join("fixtures/liggghts/ranks");
    let log = std::fs::read_to_string(d.join("log.liggghts")).unwrap();
    for t in [200u64, 1000] {
        // `step atoms ke vol v_nc c_pv[1..6] c_pf[1..6]`
        let v: Vec<f64> = log
            .lines()
            .map(|l| {
                l.split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect::<Vec<f64>>()
            })
            .rfind(|v| v.len() == 17 && v[0] == t as f64)
            .unwrap();
        let out = tempdir(&format!("ranks-liggghts-{t}"));
        let (p, c) = (
            d.join(format!("multi/particles.{t}.*"))
                .display()
                .to_string(),
            d.join(format!("multi/contacts.{t}.*"))
                .display()
                .to_string(),
        );
        let row = average_fields(&[&p, "--contacts", &c, "--bins", "1"], &out)
            .0
            .remove(0);
        // 17-digit files (%.17g), 141 contacts: 1e-12 of the largest component.
        let p: [f64; 6] = std::array::from_fn(|k| v[5 + k]);
        assert_sigma_is_pressure(&row, p, 1e-12, &format!("LIGGGHTS TIMESTEP {t}"));
        assert_eq!(row["contacts"], 2.0 * v[4], "TIMESTEP {t}: contacts");
    }
}

/// A rank's contact file left out of one snapshot: no file says how many ranks wrote, so the
/// snapshot is averaged without that rank's contacts, but with a warning that names the
/// snapshot's group (3 files where the first snapshot has 4). With every file there is no
/// such warning.
#[test]
fn a_snapshot_with_fewer_rank_files_than_the_first_is_warned_about() {
    let src = crate::support::repo().join("fixtures/lammps/ranks/granular-newton-off-np4/ranks");
    let dir = tempdir("ranks-missing-piece");
    for e in std::fs::read_dir(&src).unwrap() {
        let e = e.unwrap();
        if e.file_name() != "cdump.1500.2" {
            std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
        }
    }
    let warned = |d: &std::path::Path, name: &str| -> Vec<String> {
        let (p, c) = (d.join("dump.*.*"), d.join("cdump.*.*"));
        let (p, c) = (p.to_str().unwrap(), c.to_str().unwrap());
        let (_, json, _) = average_run(p, c, "granular", &["--bins", "1"], name);
        crate::support::warnings(&json)
            .into_iter()
            .filter(|w| w.contains("per-processor file"))
            .collect()
    };
    let w = warned(&dir, "ranks-missing-piece-out");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("cdump.1500.0: 3 per-processor files for this snapshot where"),
        "{}",
        w[0]
    );
    assert!(w[0].contains("cdump.500.0 has 4"), "{}", w[0]);
    assert!(warned(&src, "ranks-all-pieces-out").is_empty());
}
