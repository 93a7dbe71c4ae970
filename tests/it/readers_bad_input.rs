//! Bad input through `granavg info`: one exact error line naming file, line and what was
//! expected, and exit status 1. Nothing panics.

use crate::support::{run, tempdir};
use std::path::{Path, PathBuf};

const HEAD: &str = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z radius \n";
const ROWS: &str = "3 1 0.5 0.5 0.5 0.1\n1 1 0.1 0.2 0.3 0.1  \n2 1 0.2 0.2 0.3 0.1\n";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `granavg info` on `files`; returns the one stderr line, checking status 1.
fn fails(files: &[&Path], extra: &[&str]) -> String {
    let mut args: Vec<String> = vec!["info".into()];
    args.extend(extra.iter().map(|s| s.to_string()));
    args.extend(files.iter().map(|p| p.to_string_lossy().into_owned()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    crate::support::one_error_line(&refs)
}

#[test]
fn a_good_file_reads_and_is_described() {
    let d = tempdir("bad-input-good");
    let p = write(&d, "dump.good", &format!("{HEAD}{ROWS}"));
    let out = run(&["info", "--json", &p.to_string_lossy()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let f = &v["files"][0];
    assert_eq!(f["format"], "lammps-dump-custom");
    assert_eq!(f["kind"], "particles");
    assert_eq!(f["snapshots"][0]["count"], 3);
    assert_eq!(f["snapshots"][0]["timestep"], 0);
    assert!(f["snapshots"][0]["time"].is_null());
    assert_eq!(f["columns"][2]["name"], "x");
    assert_eq!(f["columns"][2]["index"], 3);
    assert_eq!(f["columns"][2]["meaning"], "position x (as written)");
}

#[test]
fn truncated_file() {
    let d = tempdir("bad-input-truncated");
    let p = write(
        &d,
        "dump.trunc",
        &format!("{HEAD}3 1 0.5 0.5 0.5 0.1\n1 1 0.1 0.2 0.3 0.1\n"),
    );
    assert_eq!(
        fails(&[&p], &[]),
        format!(
            "{}:12: file ends after 2 of the 3 rows of TIMESTEP 0 (snapshot from line 1)",
            p.display()
        )
    );
    let p = write(
        &d,
        "dump.header",
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n3\nITEM: BOX BOUNDS pp pp ff\n0 1\n",
    );
    assert_eq!(
        fails(&[&p], &[]),
        format!(
            "{}:7: file ends where a BOX BOUNDS line was expected",
            p.display()
        )
    );
}

/// A file cut inside its last number, before the newline: the shorter number still
/// parses (`0.1` cut to `0.`), so the only mark of the cut is the missing newline, which
/// LAMMPS and LIGGGHTS never leave out. `info` and `average` refuse it at that line,
/// whether the file is read through the buffer (small) or mapped (large); a line of
/// blanks after the last newline is no line.
#[test]
fn a_last_line_without_its_newline_is_a_cut_file() {
    let d = tempdir("bad-input-cut");
    let want = |p: &Path, line: usize| {
        format!(
            "{}:{line}: the file ends inside this line (no newline after it): it looks truncated; engines end every line with a newline, so add one if the line is complete",
            p.display()
        )
    };
    let text = format!("{HEAD}{ROWS}");
    let cut = write(&d, "dump.cut", &text[..text.len() - 2]);
    assert!(cut.metadata().unwrap().len() < granavg_readers::source::MAP_MIN_BYTES);
    assert_eq!(fails(&[&cut], &[]), want(&cut, 12));
    let blank_tail = write(&d, "dump.blank", &format!("{text}  "));
    let out = run(&["info", &blank_tail.to_string_lossy()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Large enough to be mapped by `average`: rows of one particle each, far apart.
    let n = 60_000;
    let mut big = format!(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n0 {n}\n0 1\n0 1\nITEM: ATOMS id type x y z radius mass \n"
    );
    for i in 0..n {
        big.push_str(&format!(
            "{} 1 {i}.5 0.5 0.5 0.1 7.6340701482231949e-06\n",
            i + 1
        ));
    }
    assert!(big.len() as u64 > granavg_readers::source::MAP_MIN_BYTES);
    let cut = write(&d, "dump.bigcut", &big[..big.len() - 6]);
    let out_dir = d.join("out");
    let err = crate::support::one_error_line(&[
        "average",
        &cut.to_string_lossy(),
        "--bins",
        "1",
        "--quiet",
        "--out",
        &out_dir.to_string_lossy(),
    ]);
    assert_eq!(err, want(&cut, 9 + n));
    assert!(!out_dir.join("fields.csv").exists() && !out_dir.join("fields.json").exists());
}

/// A gzip dump cut short: its stream ends inside a deflate block. The bytes decompressed
/// before the cut still tell the format, and the error names the line where the stream
/// failed and says the file looks cut short (it named no line).
#[test]
fn a_gzip_dump_cut_short_names_the_line() {
    let d = tempdir("bad-input-gzcut");
    let n = 20_000;
    let mut text = format!(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{n}\nITEM: BOX BOUNDS pp pp pp\n0 {n}\n0 1\n0 1\nITEM: ATOMS id type x y z radius \n"
    );
    for i in 0..n {
        // Digits that do not repeat, so the compressed stream is long enough to cut.
        text.push_str(&format!(
            "{} 1 {}.{:07} 0.5 0.5 0.1\n",
            i + 1,
            i,
            (i * 7919) % 10_000_000
        ));
    }
    let gz = gzip(text.as_bytes());
    let p = d.join("dump.0.gz");
    std::fs::write(&p, &gz[..gz.len() / 2]).unwrap();
    let err = fails(&[&p], &[]);
    let prefix = format!("{}:", p.display());
    let rest = err.strip_prefix(&prefix).unwrap_or_else(|| panic!("{err}"));
    let (line, message) = rest.split_once(": ").unwrap();
    let line: usize = line.parse().unwrap_or_else(|_| panic!("no line in {err}"));
    assert!(line > 9 && line <= 9 + n, "{err}");
    assert_eq!(
        message,
        "read failed: incomplete deflate stream (the compressed file looks cut short)"
    );
}

/// Particle snapshots at TIMESTEPs 0, 100 and 200, contacts at 100 and 200 only (as
/// MercuryDPM writes no `.fstat` frame for its first `.data` one): without a time window
/// the first snapshot's missing contacts are an error; with `--t-min 100` (and `--dt 1`)
/// that snapshot is not averaged and needs none, and the run equals the one that
/// `--allow-missing-contacts` gives. A window that still holds TIMESTEP 0 still fails.
#[test]
fn snapshots_outside_the_time_window_need_no_contacts() {
    let d = tempdir("bad-input-window");
    let rows = "1 1 0.3 0.5 0.5 0.1\n2 1 0.49 0.5 0.5 0.1\n3 1 0.8 0.5 0.5 0.1\n";
    let particles =
        |step: u64| HEAD.replace("TIMESTEP\n0\n", &format!("TIMESTEP\n{step}\n")) + rows;
    let p = write(&d, "dump.p", &[0, 100, 200].map(particles).concat());
    let contacts = |step: u64| {
        LOCAL_HEAD
            .replace("TIMESTEP\n0\n", &format!("TIMESTEP\n{step}\n"))
            .replace("ENTRIES\n2\n", "ENTRIES\n1\n")
            + "1 2 0.1 0 0\n"
    };
    let c = write(&d, "dump.c", &[100, 200].map(contacts).concat());
    let run_avg = |extra: &[&str], out: &str| {
        let out = d.join(out);
        let (p, c, o) = (
            p.to_string_lossy(),
            c.to_string_lossy(),
            out.to_string_lossy(),
        );
        let mut args = vec!["average", &p, "--contacts", &c, "--contact-columns"];
        args.extend([
            "id1=1,id2=2,force=3:5",
            "--bins",
            "1",
            "--quiet",
            "--out",
            &o,
        ]);
        args.extend(extra);
        (run(&args), out)
    };
    let (o, _) = run_avg(&[], "all");
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("particle snapshot at TIMESTEP 0 has no contact snapshot of the same TIMESTEP"));
    let (o, windowed) = run_avg(&["--dt", "1", "--t-min", "100"], "window");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (o, allowed) = run_avg(
        &["--dt", "1", "--t-min", "100", "--allow-missing-contacts"],
        "allowed",
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = |dir: &Path| std::fs::read(dir.join("fields.csv")).unwrap();
    assert_eq!(csv(&windowed), csv(&allowed));
    let (o, _) = run_avg(&["--dt", "1", "--t-max", "100"], "early");
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn short_row() {
    let d = tempdir("bad-input-short");
    let p = write(
        &d,
        "dump.short",
        &format!("{HEAD}3 1 0.5 0.5 0.5 0.1\n1 1 0.1 0.2\n2 1 0.2 0.2 0.3 0.1\n"),
    );
    assert_eq!(
        fails(&[&p], &[]),
        format!(
            "{}:11: row has 4 values, expected 6 (id type x y z radius)",
            p.display()
        )
    );
}

#[test]
fn non_numeric_and_nan_values() {
    let d = tempdir("bad-input-nan");
    let p = write(
        &d,
        "dump.text",
        &format!("{HEAD}3 1 0.5 0.5 0.5 0.1\n1 1 0.1 abc 0.3 0.1\n2 1 0.2 0.2 0.3 0.1\n"),
    );
    assert_eq!(
        fails(&[&p], &[]),
        format!(
            "{}:11: column 4 (y) holds `abc`, expected a number",
            p.display()
        )
    );
    let p = write(
        &d,
        "dump.nan",
        &format!("{HEAD}3 1 0.5 0.5 0.5 0.1\n1 1 0.1 0.2 0.3 0.1\n2 1 0.2 0.2 nan 0.1\n"),
    );
    assert_eq!(
        fails(&[&p], &[]),
        format!("{}:12: column 5 (z) holds `nan`, expected a finite number (NaN and infinity are not data)", p.display())
    );
    let p = write(
        &d,
        "dump.id",
        &format!("{HEAD}3 1 0.5 0.5 0.5 0.1\n1.5 1 0.1 0.2 0.3 0.1\n2 1 0.2 0.2 0.3 0.1\n"),
    );
    assert_eq!(
        fails(&[&p], &[]),
        format!(
            "{}:11: column 1 (id) holds `1.5`, expected an integer",
            p.display()
        )
    );
}

#[test]
fn duplicate_particle_ids() {
    let d = tempdir("bad-input-dup");
    let p = write(
        &d,
        "dump.dup",
        &format!("{HEAD}3 1 0.5 0.5 0.5 0.1\n1 1 0.1 0.2 0.3 0.1\n3 1 0.2 0.2 0.3 0.1\n"),
    );
    assert_eq!(
        fails(&[&p], &[]),
        format!(
            "{}:12: duplicate particle id 3 in TIMESTEP 0 (first at line 10)",
            p.display()
        )
    );
}

#[test]
fn absurd_number_of_atoms_is_an_error_not_an_allocation() {
    let d = tempdir("bad-input-absurd");
    let head = HEAD.replace("ATOMS\n3\n", "ATOMS\n999999999999999999\n");
    let p = write(&d, "dump.absurd", &format!("{head}{ROWS}"));
    assert_eq!(
        fails(&[&p], &[]),
        format!("{}:13: file ends after 3 of the 999999999999999999 rows of TIMESTEP 0 (snapshot from line 1)", p.display())
    );
    let head = HEAD.replace("ATOMS\n3\n", "ATOMS\n99999999999999999999999\n");
    let p = write(&d, "dump.overflow", &format!("{head}{ROWS}"));
    assert_eq!(
        fails(&[&p], &[]),
        format!(
            "{}:4: NUMBER OF ATOMS `99999999999999999999999` is not a non-negative integer",
            p.display()
        )
    );
}

const LOCAL_HEAD: &str = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS pp pp ff\n0 1\n0 1\n0 1\nITEM: ENTRIES c_c[1] c_c[2] c_c[3] c_c[4] c_c[5]\n";

#[test]
fn contacts_naming_unknown_particles() {
    let d = tempdir("bad-input-unknown");
    let p = write(&d, "dump.p", &format!("{HEAD}{ROWS}"));
    let c = write(
        &d,
        "dump.c",
        &format!("{LOCAL_HEAD}1 3 0.1 0 0\n2 99 0.1 0 0\n"),
    );
    assert_eq!(
        fails(&[&p, &c], &["--contact-columns", "id1=1,id2=2"]),
        format!(
            "{}:11: contact names particle id 99, which the particle snapshot at TIMESTEP 0 ({}) does not have",
            c.display(),
            p.display()
        )
    );
    // Many rows, checked in parallel: still the first bad row in file order, and of a row
    // with two unknown ids, the first id.
    let mut rows = String::new();
    for k in 0..20_000 {
        rows += match k {
            12_345 => "77 98 0.1 0 0\n",
            12_346 | 19_000 => "1 96 0.1 0 0\n",
            _ => "1 3 0.1 0 0\n",
        };
    }
    let head = LOCAL_HEAD.replace("ENTRIES\n2\n", "ENTRIES\n20000\n");
    let c = write(&d, "dump.many", &format!("{head}{rows}"));
    assert_eq!(
        fails(&[&p, &c], &["--contact-columns", "id1=1,id2=2"]),
        format!(
            "{}:{}: contact names particle id 77, which the particle snapshot at TIMESTEP 0 ({}) does not have",
            c.display(),
            9 + 12_345 + 1,
            p.display()
        )
    );
}

#[test]
fn particle_and_contact_boxes_disagree() {
    let d = tempdir("bad-input-box");
    let p = write(&d, "dump.p", &format!("{HEAD}{ROWS}"));
    let c = write(
        &d,
        "dump.c",
        &format!(
            "{}1 3 0.1 0 0\n2 1 0.1 0 0\n",
            LOCAL_HEAD.replace("0 1\nITEM: ENTRIES", "0 2\nITEM: ENTRIES")
        ),
    );
    assert_eq!(
        fails(&[&p, &c], &["--contact-columns", "id1=1,id2=2"]),
        format!(
            "{}:5: box [0 1] x [0 1] x [0 2] differs from the box [0 1] x [0 1] x [0 1] of {} at TIMESTEP 0",
            c.display(),
            p.display()
        )
    );
}

#[test]
fn contact_columns_that_cannot_be_told_are_refused_naming_the_options() {
    let d = tempdir("bad-input-ambiguous");
    let c = write(
        &d,
        "dump.c",
        &format!("{LOCAL_HEAD}1 3 0.1 0 0\n2 1 0.1 0 0\n"),
    );
    assert_eq!(
        fails(&[&c], &[]),
        format!(
            "{}:9: cannot tell what the 5 columns `c_c[1] c_c[2] c_c[3] c_c[4] c_c[5]` mean: give --liggghts-keywords (the keywords of compute pair/gran/local), --input-script, or --contact-columns",
            c.display()
        )
    );
    assert_eq!(
        fails(&[&c], &["--liggghts-keywords", "id,force"]),
        format!(
            "{}:9: --liggghts-keywords give 6 columns, the file has 5: the keywords differ from those the file was written with (or the history has another size): give --contact-columns",
            c.display()
        )
    );
}

#[test]
fn unknown_format_and_missing_files() {
    let d = tempdir("bad-input-format");
    let p = write(&d, "notes.txt", "hello\n");
    assert!(fails(&[&p], &[]).starts_with(&format!(
        "{}: not a file of a known format (known formats: lammps-dump-custom, lammps-dump-local",
        p.display()
    )));
    let missing = d.join("dump.*");
    assert_eq!(
        fails(&[&missing], &[]),
        format!("{}: no file matches this pattern", missing.display())
    );
}

/// A contact dump among the particle files (as `granavg average 'multi/*'` gives it), or a
/// particle dump given as contacts, is named for what it is and told where it goes.
#[test]
fn a_file_in_the_wrong_place_is_told_where_it_goes() {
    let multi = crate::support::repo().join("fixtures/liggghts/periodic3d/multi");
    let (particles, contacts) = (multi.join("particles.1000"), multi.join("contacts.1000"));
    let out = tempdir("bad-input-wrong-place").join("out");
    let average = |files: &[&Path], contact: &Path| {
        let mut args: Vec<String> = vec!["average".into(), "--quiet".into()];
        args.extend(files.iter().map(|p| p.to_string_lossy().into_owned()));
        args.extend(["--contacts".into(), contact.to_string_lossy().into_owned()]);
        args.extend(["--out".into(), out.to_string_lossy().into_owned()]);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        crate::support::one_error_line(&refs)
    };
    assert_eq!(
        average(&[&particles, &contacts], &contacts),
        format!(
            "{}: a contacts file (lammps-dump-local), not a particles file: give contact files with --contacts (particle-wall contacts with --walls)",
            contacts.display()
        )
    );
    assert_eq!(
        average(&[&particles], &particles),
        format!(
            "{}: a particles file (lammps-dump-custom), not a contacts file: particle files are the positional arguments",
            particles.display()
        )
    );
    assert!(!out.join("fields.csv").exists(), "no output after an error");
}

/// A particle file whose snapshots are out of TIMESTEP order, beside contacts in order: the
/// pairing fails before the particle reader's own order check, so its error names the
/// particle snapshot read next (an acceptance probe found it blaming the contact file alone).
#[test]
fn a_particle_file_out_of_order_is_named_by_the_pairing_error() {
    use crate::support::{one_error_line, repo};
    let dir = repo().join("fixtures/lammps/2d");
    let text = std::fs::read_to_string(dir.join("dump.particles")).unwrap();
    let blocks: Vec<&str> = text
        .split("ITEM: TIMESTEP\n")
        .filter(|b| !b.is_empty())
        .collect();
    assert_eq!(blocks.len(), 11);
    let mut order = blocks.clone();
    order.swap(0, 1);
    let swapped: String = order
        .iter()
        .map(|b| format!("ITEM: TIMESTEP\n{b}"))
        .collect();
    let d = tempdir("bad-input-particles-out-of-order");
    let f = d.join("dump.swapped");
    std::fs::write(&f, swapped).unwrap();
    let c = dir.join("dump.contacts");
    let s = dir.join("in.2d");
    let out = d.join("out");
    let err = one_error_line(&[
        "average",
        f.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--input-script",
        s.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("contact snapshot at TIMESTEP 0 has no particle snapshot of the same TIMESTEP (the particle snapshot read next is TIMESTEP 100 of ")
            && err.contains("dump.swapped)"),
        "{err}"
    );
}

/// A dump that an editor saved with a UTF-8 byte order mark before `ITEM: TIMESTEP`: one
/// error line that names the mark (an acceptance probe found only "not a file of a known
/// format"), and the same file without it reads.
#[test]
fn a_byte_order_mark_is_named() {
    use crate::support::{one_error_line, repo};
    let d = tempdir("bad-input-bom");
    let text = std::fs::read(repo().join("fixtures/lammps/reader-cases/dump.xu")).unwrap();
    let f = d.join("dump.bom");
    std::fs::write(&f, [&b"\xEF\xBB\xBF"[..], &text].concat()).unwrap();
    let out = d.join("out");
    let err = one_error_line(&[
        "average",
        f.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        err.contains("dump.bom: not a particles file of a known format")
            && err.ends_with("the file starts with a UTF-8 byte order mark (bytes EF BB BF), which no engine writes: remove it"),
        "{err}"
    );
    std::fs::write(&f, &text).unwrap();
    assert!(run(&[
        "average",
        f.to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap()
    ])
    .status
    .success());
}

/// LIGGGHTS' `fix ave/euler` VTK output (cell centres with a `radius` array) passed for YADE
/// spheres: `average` made particles of the cells. It is now named for what it is, by `info`
/// and `average`, in one line with status 1.
#[test]
fn a_liggghts_ave_euler_file_is_named_not_read_as_spheres() {
    use crate::support::{one_error_line, repo};
    let f = repo().join("fixtures/liggghts/ave-euler/euler400.vtk");
    let f = f.to_str().unwrap();
    let out = tempdir("bad-input-ave-euler");
    let want = "euler400.vtk: a LIGGGHTS fix ave/euler cell file (cell averages at the cell centres: v_avg, volumefraction, radius, pressure), not particles or contacts: give the particle dumps (dump custom) and the contact dumps (pair/gran/local) instead";
    for args in [
        vec!["info", "--json", f],
        vec!["average", f, "--quiet", "--out", out.to_str().unwrap()],
    ] {
        let err = one_error_line(&args);
        assert!(err.ends_with(want), "{args:?}: {err}");
    }
    assert!(!out.join("fields.json").exists());
}

/// Files the engines write beside their data (YADE's periodic cell, LIGGGHTS' bounding box of a
/// custom/vtk dump, an STL wall) are named for what they are, with what to give instead.
#[test]
fn companion_files_are_named_for_what_they_are() {
    let repo = crate::support::repo().join("fixtures");
    for (file, says) in [
        ("yade/iso/exp-periCell-00033076.vtk", "a YADE periodic cell file: granavg reads it by itself beside the spheres file of the same number (give the spheres file)"),
        ("yade/iso/rec-pericell.33076.vtu", "a YADE periodic cell file: granavg reads it by itself beside the spheres file of the same number (give the spheres file)"),
        ("liggghts_vtk/particles_boundingBox_2001.vtk", "a LIGGGHTS bounding box file: granavg reads it by itself beside the custom/vtk particle file of the same number (give the particle file)"),
        ("liggghts/wall2d/bottom.stl", "an STL mesh (a wall), not particles or contacts: give the wall contacts (wall/gran/local) with --walls"),
    ] {
        let p = repo.join(file);
        assert_eq!(fails(&[&p], &[]), format!("{}: {says}", p.display()));
    }
}

/// `bytes` gzipped.
fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    e.write_all(bytes).unwrap();
    e.finish().unwrap()
}

/// Gzips `from` into `to` (a `.gz` name).
fn gzip_file(from: &Path, to: &Path) {
    std::fs::write(to, gzip(&std::fs::read(from).unwrap())).unwrap();
}

/// The files a format reads beside the one named (YADE's periCell file, MercuryDPM's
/// `.restart`) are found and read gzipped or not, whichever way the named file is: the
/// fields are byte-identical to those of the plain files. (An acceptance probe found the
/// periCell `.vtk.gz` read as if plain, the plain one not found beside gzipped spheres, and a
/// `.data.gz` without its restart: masses lost, ρ NaN.)
#[test]
fn companions_of_gzipped_files_are_found_and_read() {
    let iso = crate::support::repo().join("fixtures/yade/iso");
    let name = |prefix: &str| {
        std::fs::read_dir(&iso)
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| {
                let n = p.file_name().unwrap().to_string_lossy().into_owned();
                n.starts_with(prefix) && n.ends_with(".vtk")
            })
            .unwrap()
    };
    let files = ["exp-spheres-", "exp-intrs-", "exp-periCell-"].map(name);
    let csv = |dir: &Path, s: &Path, c: &Path| {
        let out = dir.join("out");
        crate::support::average_fields(
            &[
                s.to_str().unwrap(),
                "--contacts",
                c.to_str().unwrap(),
                "--bins",
                "1",
            ],
            &out,
        );
        std::fs::read(out.join("fields.csv")).unwrap()
    };
    let want = csv(
        &crate::support::tempdir("gz-companions-plain"),
        &files[0],
        &files[1],
    );
    // All three gzipped; then the spheres and interactions only, the cell plain beside them.
    for (tag, cell_gz) in [("all", true), ("cell-plain", false)] {
        let dir = crate::support::tempdir(&format!("gz-companions-{tag}"));
        let mut gz = Vec::new();
        for (k, f) in files.iter().enumerate() {
            let n = f.file_name().unwrap().to_string_lossy().into_owned();
            if k < 2 || cell_gz {
                let to = dir.join(format!("{n}.gz"));
                gzip_file(f, &to);
                gz.push(to);
            } else {
                std::fs::copy(f, dir.join(&n)).unwrap();
            }
        }
        assert_eq!(csv(&dir, &gz[0], &gz[1]), want, "YADE, {tag}");
    }
    // MercuryDPM: a .data.gz with its .restart beside it (plain, then gzipped).
    let Some(src) = crate::support::shared() else {
        eprintln!("skipped the MercuryDPM part: ../shared is absent");
        return;
    };
    let m = src.join("fixtures-public/mercurydpm");
    let b = "PolydisperseInsertionBoundarySelfTest";
    let dir = crate::support::tempdir("gz-companions-mercury");
    for ext in ["data", "fstat", "restart"] {
        std::fs::copy(m.join(format!("{b}.{ext}")), dir.join(format!("{b}.{ext}"))).unwrap();
    }
    let avg = |data: &str, out: &str| {
        let out = dir.join(out);
        let d = dir.join(data);
        let f = dir.join(format!("{b}.fstat"));
        let (rows, _) = crate::support::average_fields(
            &[
                d.to_str().unwrap(),
                "--contacts",
                f.to_str().unwrap(),
                "--allow-missing-contacts",
                "--bins",
                "1",
            ],
            &out,
        );
        assert!(
            rows[0]["rho"].is_finite(),
            "{data}: masses from the restart"
        );
        std::fs::read(out.join("fields.csv")).unwrap()
    };
    let plain = avg(&format!("{b}.data"), "plain");
    gzip_file(
        &dir.join(format!("{b}.data")),
        &dir.join(format!("{b}.data.gz")),
    );
    assert_eq!(
        avg(&format!("{b}.data.gz"), "gz"),
        plain,
        "MercuryDPM .data.gz"
    );
    let r = dir.join(format!("{b}.restart"));
    gzip_file(&r, &dir.join(format!("{b}.restart.gz")));
    std::fs::remove_file(&r).unwrap();
    assert_eq!(
        avg(&format!("{b}.data.gz"), "gz-restart"),
        plain,
        "MercuryDPM .data.gz beside .restart.gz"
    );
}

/// Files that are no dump granavg reads get words for what they are (an acceptance probe
/// found every headerless text told to give the file of rank 0 of a per-processor dump
/// local): a dump written with `dump_modify header no`, LAMMPS `dump xyz` and `dump yaml`,
/// and a zstd-, bzip2- or xz-compressed dump (`dump custom/zstd`, magic bytes 28 b5 2f fd;
/// `BZh9`; fd 37 7a 58 5a 00).
#[test]
fn files_that_are_no_dump_say_what_they_are() {
    let dir = crate::support::tempdir("bad-input-not-dumps");
    let cases: [(&str, &[u8], &str); 6] = [
        ("dump.h", b"1 1 0.002 0.002 0.002 0.01 0 0 0.001 1.0472e-05\n", "holds rows without a header: granavg needs the ITEM: lines (TIMESTEP, BOX BOUNDS, the column names), which `dump_modify header no` leaves out"),
        ("dump.xyz", b"48\nAtoms. Timestep: 200\n1 0.00574611 0.00574994 0.00518738\n", "is a LAMMPS `dump xyz` file"),
        ("dump.yaml", b"---\ncreator: LAMMPS\ntimestep: 0\n", "is a YAML document (LAMMPS `dump yaml`?)"),
        ("dump.zst", &[0x28, 0xb5, 0x2f, 0xfd, 0x24, 0x00, 0x01, 0x00], "it is zstd-compressed"),
        // Probe 15: these two were "not a file of a known format" only.
        ("dump.bz2", b"BZh91AY&SY\x8b\x1c", "it is bzip2-compressed"),
        ("dump.xz", &[0xfd, b'7', b'z', b'X', b'Z', 0x00, 0x00, 0x04], "it is xz-compressed"),
    ];
    for (name, bytes, says) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let p = path.to_str().unwrap();
        let e = crate::support::one_error_line(&["info", p]);
        assert!(
            e.starts_with(&format!("{p}: ")) && e.contains(says),
            "{name}: {e}"
        );
        assert!(!e.contains("rank 0"), "{name}: {e}");
    }
    // LAMMPS' own binary dump (fixtures/lammps/binary, `dump custom` to a *.bin name).
    let bin = crate::support::repo().join("fixtures/lammps/binary/dump.bin");
    let p = bin.to_str().unwrap();
    let e = crate::support::one_error_line(&["average", p, "--out", dir.to_str().unwrap()]);
    assert!(
        e.starts_with(&format!("{p}: not a particles file of a known format"))
            && e.contains("it looks like a LAMMPS binary dump")
            && e.contains("tools/binary2txt"),
        "{e}"
    );
}

/// A dump local whose columns the given input script does not name (LAMMPS' `dump_modify
/// colname` writes `id1 id2 dist ...` instead of `c_ID[k]`): the error no longer tells the
/// user to give the `--input-script` already given (an acceptance probe), and the columns
/// named by `--contact-columns` then give the fields of the `c_ID[k]` file byte for byte.
#[test]
fn renamed_columns_beside_an_input_script_get_a_hint_that_helps() {
    let d = crate::support::repo().join("fixtures/lammps/periodic3d");
    let dir = tempdir("bad-input-colname");
    let names = "id1 id2 dist fnx fny fnz ftx fty ftz ft fvx fvy fvz fwx fwy fwz bx by bz";
    let names = names.split(' ').collect::<Vec<_>>()[..18].join(" ");
    let text = std::fs::read_to_string(d.join("dump.contacts")).unwrap();
    let renamed: String = text
        .lines()
        .map(|l| {
            if l.starts_with("ITEM: ENTRIES") {
                format!("ITEM: ENTRIES {names}\n")
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let c = dir.join("dump.c.colname");
    std::fs::write(&c, renamed).unwrap();
    let (p, s, cs) = (
        d.join("dump.particles"),
        d.join("in.periodic3d"),
        c.to_str().unwrap(),
    );
    let (p, s) = (p.to_str().unwrap(), s.to_str().unwrap());
    let e = crate::support::average_error(
        &[p, "--contacts", cs, "--input-script", s],
        &dir.join("o"),
        1,
    );
    assert_eq!(
        e,
        format!("{cs}:9: cannot tell what the 18 columns `id1 id2 .. by` mean: the input script {s} names none of them (the dump's columns are not c_ID[k] of its computes, as after `dump_modify colname`): give --contact-columns, or --liggghts-keywords")
    );
    let cols = "id1=1,id2=2,fn=4:6,ft=7:9,branch=16:18";
    let (_, _) = crate::support::average_fields(
        &[p, "--contacts", cs, "--contact-columns", cols],
        &dir.join("cols"),
    );
    let c0 = d.join("dump.contacts");
    crate::support::average_fields(
        &[p, "--contacts", c0.to_str().unwrap(), "--input-script", s],
        &dir.join("script"),
    );
    let read = |n: &str| std::fs::read(dir.join(n).join("fields.csv")).unwrap();
    assert!(read("cols") == read("script"));
}

/// Two dumps of one run with other columns (`x y z ix iy iz` and `x y z`) given together:
/// one clear sentence that names both files and says that one is a second dump of the run
/// (an acceptance probe got "has image where it lacks it, or the other way round, more than").
#[test]
fn two_dumps_of_one_run_with_other_columns_are_one_clear_error() {
    let dir = tempdir("bad-input-two-dumps");
    let head =
        "ITEM: TIMESTEP\n200\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n";
    let a = dir.join("dump.x");
    std::fs::write(
        &a,
        format!(
            "{head}ITEM: ATOMS id type x y z ix iy iz radius mass\n1 1 0.5 0.5 0.5 0 0 0 0.1 1\n"
        ),
    )
    .unwrap();
    let b = dir.join("dump.xu");
    std::fs::write(
        &b,
        format!("{head}ITEM: ATOMS id type x y z radius mass\n1 1 0.5 0.5 0.5 0.1 1\n"),
    )
    .unwrap();
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let e = crate::support::average_error(&[a, b], &dir.join("o"), 1);
    assert_eq!(
        e,
        format!("{b}: TIMESTEP 200: has image where {a} of the same TIMESTEP has none, or the other way round: files of one TIMESTEP are read as the pieces of one snapshot (one file per MPI rank), which have the same columns; two files with the same particles are two dumps of one run: give one of them")
    );
}

/// Runs granavg with `args`, killed after `secs`: (status, stderr), or None where it hung.
fn run_within(args: &[&str], stdin: std::process::Stdio, secs: u64) -> Option<(i32, String)> {
    let mut child = crate::support::granavg()
        .args(args)
        .stdin(stdin)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while start.elapsed().as_secs() < secs {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return Some((status.code().unwrap_or(-1), err));
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// An input that is a stream gives its bytes once, and granavg opens every input more than
/// once (its first bytes tell the format): `info` of a pipe said 0 snapshots with status 0,
/// `average /dev/stdin` "no snapshot", and a FIFO whose writer had gone hung the second
/// open forever (acceptance probe 14). Now each is one line naming it, status 1, and no
/// output.
#[cfg(unix)]
#[test]
fn pipes_and_fifos_are_refused_in_one_line() {
    let dir = tempdir("bad_input_fifo");
    let fifo = dir.join("dump.fifo");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    assert!(made.is_ok_and(|s| s.success()), "mkfifo");
    let out = dir.join("out");
    let (f, o) = (fifo.to_str().unwrap(), out.to_str().unwrap());
    let expect = |got: Option<(i32, String)>, name: &str| {
        let (code, err) = got.unwrap_or_else(|| panic!("{name}: granavg hung"));
        assert_eq!(code, 1, "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with(&format!("{name}: is a pipe, not a file: ")),
            "{err}"
        );
    };
    // No writer: opening the FIFO itself would block.
    expect(
        run_within(&["average", f, "--out", o], std::process::Stdio::null(), 20),
        f,
    );
    expect(run_within(&["info", f], std::process::Stdio::null(), 20), f);
    assert!(!out.join("fields.json").exists());
    // The FIFO as the input script, and matched by a quoted glob (probe 14b: the one hung,
    // the other was left out without a word and the run said "no file matches").
    let dump = crate::support::repo().join("fixtures/liggghts/periodic3d/dump.particles");
    let d = dump.to_str().unwrap();
    expect(
        run_within(
            &["average", d, "--input-script", f, "--out", o],
            std::process::Stdio::null(),
            20,
        ),
        f,
    );
    let glob = dir.join("dump.*");
    expect(
        run_within(
            &["average", glob.to_str().unwrap(), "--out", o],
            std::process::Stdio::null(),
            20,
        ),
        f,
    );
    assert!(!out.join("fields.json").exists());
    // Standard input as a pipe, the way `cat dump | granavg average /dev/stdin` gives it.
    let dump = crate::support::repo().join("fixtures/liggghts/periodic3d/dump.particles");
    let file = std::fs::File::open(dump).unwrap();
    let got = run_within(
        &["average", "/dev/stdin", "--out", o],
        std::process::Stdio::from(file),
        20,
    );
    // A file on standard input is a file: read as any other.
    let (code, err) = got.expect("granavg hung on a file as standard input");
    assert_eq!(code, 0, "{err}");
    let (mut child_in, pipe_out) = {
        let c = std::process::Command::new("cat")
            .arg(crate::support::repo().join("fixtures/liggghts/periodic3d/dump.particles"))
            .stdout(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut c = c;
        let out = c.stdout.take().unwrap();
        (c, out)
    };
    expect(
        run_within(
            &["average", "/dev/stdin", "--out", o],
            std::process::Stdio::from(pipe_out),
            20,
        ),
        "/dev/stdin",
    );
    let _ = child_in.kill();
    let _ = child_in.wait();
}
