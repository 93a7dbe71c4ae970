//! The exact bytes of the output files: fields.csv holds serde_json's shortest round-trip
//! text of every value (an integral one without its `.0`), and no output file depends on
//! the thread count.

use crate::engine_scenes::{average, config, hexagonal};
use crate::support::{repo, run, tempdir};
use granavg::engine::Coordinates;
use granavg::model::Dimension;
use granavg::output::csv_writer::write_csv;
use granavg::volumes::GeometrySpec;
use std::path::Path;

/// More rows than one formatting batch (2048), on 1 and 3 threads: the file is the
/// header line, then per row each value as serde_json writes it, `.0` left off an integral
/// one (`NaN` for an undefined value, as the contract says), joined by commas, ended by
/// `\n`; and each reads back to the same bits.
#[test]
fn csv_bytes_are_serde_json_shortest_round_trip_text_per_value() {
    let lat = hexagonal(20, 20, 1.0, 0.02, 1.0e3);
    let s = &lat.snap;
    let spec = GeometrySpec::cartesian(Some("60,50"), None).unwrap();
    let t = average(
        spec.build(&s.sim_box, s.dimension).unwrap(),
        config(Dimension::Two, Coordinates::Cartesian),
        &[s],
    );
    assert_eq!(t.rows.len(), 3000);
    let mut want = String::new();
    for (k, c) in t.columns.iter().enumerate() {
        assert!(
            !c.name.contains([',', '"', '\n', '\r']),
            "{} needs quoting",
            c.name
        );
        want += if k > 0 { "," } else { "" };
        want += &c.name;
    }
    want += "\n";
    let mut nans = 0;
    for row in &t.rows {
        let cells: Vec<String> = row.iter().map(|&x| csv_text(x)).collect();
        nans += row.iter().filter(|x| x.is_nan()).count();
        want += &cells.join(",");
        want += "\n";
    }
    assert!(nans > 0 && want.contains(",NaN,"), "empty cells are NaN");
    let dir = tempdir("output_bytes_csv");
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let path = dir.join(format!("fields{threads}.csv"));
        pool.install(|| write_csv(&t, &path)).unwrap();
        let got = std::fs::read_to_string(&path).unwrap();
        if got != want {
            let line = got
                .lines()
                .zip(want.lines())
                .position(|(a, b)| a != b)
                .unwrap_or(got.lines().count().min(want.lines().count()));
            panic!(
                "{threads} threads: line {line} differs:\n{:?}\n{:?}",
                got.lines().nth(line),
                want.lines().nth(line)
            );
        }
    }
}

/// The CSV text of `x` from serde_json's own formatting of an f64.
fn csv_text(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    let s = serde_json::to_string(&x).unwrap();
    let s = s.strip_suffix(".0").map(str::to_string).unwrap_or(s);
    assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
    // Shortest: as many significant digits as std's own shortest `{:e}` (serde_json's text
    // comes from zmij, as granavg's does; std's from its own algorithm).
    assert_eq!(
        significant_digits(&s),
        significant_digits(&format!("{x:e}")),
        "{s}"
    );
    s
}

/// The digits of a number's text from its first non-zero one to its last non-zero one.
fn significant_digits(text: &str) -> usize {
    let mantissa = text.split(['e', 'E']).next().unwrap();
    let digits: String = mantissa.chars().filter(char::is_ascii_digit).collect();
    let digits = digits.trim_start_matches('0').trim_end_matches('0');
    digits.len().max(1)
}

/// Values whose text has an exponent, a `-0`, or an integer, written as serde_json writes
/// them and read back to the same bits.
#[test]
fn csv_numbers_take_an_exponent_where_json_does() {
    use granavg::output::csv_writer::write_value;
    for (x, want) in [
        (1e-6, "1e-6"),
        (1.5e-7, "1.5e-7"),
        (0.000025, "0.000025"),
        (1e16, "1e+16"),
        (1e15, "1000000000000000"),
        (5e-324, "5e-324"),
        (-0.0, "-0"),
        (3.0, "3"),
        (-1175.5197579968924, "-1175.5197579968924"),
        (f64::NAN, "NaN"),
    ] {
        let mut out = Vec::new();
        write_value(&mut out, x);
        assert_eq!(std::str::from_utf8(&out).unwrap(), want);
        assert_eq!(csv_text(x), want);
    }
}

/// Runs `granavg average <args> --threads <n>` into a fresh folder.
fn average_into(args: &[&str], threads: &str, out: &Path) {
    let mut all = vec!["average"];
    all.extend_from_slice(args);
    all.extend_from_slice(&[
        "--threads",
        threads,
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    let o = run(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// fields.json from `"inputs"` on: everything but the command line (which names the
/// thread count and the output folder).
fn json_after_command(dir: &Path) -> Vec<u8> {
    let j = std::fs::read(dir.join("fields.json")).unwrap();
    let at = j
        .windows(8)
        .position(|w| w == b"\"inputs\"")
        .expect("fields.json has inputs");
    j[at..].to_vec()
}

/// The four outputs are the same bytes on 1 and 2 threads (and 3), for a Cartesian grid
/// of more cells than one formatting batch (fields.vtr) and for rings (fields.vtu).
#[test]
fn every_output_is_the_same_bytes_whatever_the_thread_count() {
    let dir = repo().join("fixtures/liggghts/periodic3d");
    let (p, c) = (dir.join("dump.particles"), dir.join("dump.contacts"));
    let keywords =
        "pos,vel,id,force,force_normal,force_tangential,torque,history,contactArea,delta,contactPoint";
    let common = [
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--liggghts-keywords",
        keywords,
    ];
    let cartesian = ["--bins", "14,14,14"];
    let rings = [
        "--geometry",
        "cylindrical",
        "--center",
        "0.00375,0.00375",
        "--r-max",
        "0.00375",
        "--bins",
        "40",
    ];
    for (name, extra, vtk) in [
        ("cartesian", &cartesian[..], "fields.vtr"),
        ("rings", &rings[..], "fields.vtu"),
    ] {
        let args: Vec<&str> = common.iter().chain(extra).copied().collect();
        let one = tempdir(&format!("output_bytes_{name}_1"));
        average_into(&args, "1", &one);
        for threads in ["2", "3"] {
            let other = tempdir(&format!("output_bytes_{name}_{threads}"));
            average_into(&args, threads, &other);
            for file in ["fields.csv", vtk] {
                let (a, b) = (
                    std::fs::read(one.join(file)).unwrap(),
                    std::fs::read(other.join(file)).unwrap(),
                );
                assert!(a == b, "{name}: {file} differs on {threads} threads");
            }
            assert!(
                json_after_command(&one) == json_after_command(&other),
                "{name}: fields.json differs on {threads} threads"
            );
        }
        let rows = std::fs::read_to_string(one.join("fields.csv"))
            .unwrap()
            .lines()
            .count();
        assert!(rows > 1, "{name}: {rows} lines");
    }
}

/// series.csv writes the snapshot counter and the TIMESTEP as the integers they are: two
/// snapshots at TIMESTEP 2^53 + 1 and 2^53 + 2 (probe 13, D7: through a double the first came
/// out as 9007199254740992).
#[test]
fn series_timesteps_above_two_to_the_53_keep_every_digit() {
    let dir = tempdir("series-big-timesteps");
    let mut s = String::new();
    for t in ["9007199254740993", "9007199254740994"] {
        s += &format!("ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 0.01\n0 0.01\n0 0.01\nITEM: ATOMS id type x y z vx vy vz radius mass\n1 1 0.005 0.005 0.005 1.0 0 0 0.001 1e-5\n");
    }
    let f = dir.join("dump.big");
    std::fs::write(&f, s).unwrap();
    let out = dir.join("o");
    let o = run(&[
        "average",
        f.to_str().unwrap(),
        "--bins",
        "1",
        "--series",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let lead: Vec<String> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').take(2).collect::<Vec<_>>().join(","))
        .collect();
    assert_eq!(lead, ["0,9007199254740993", "1,9007199254740994"]);
}
