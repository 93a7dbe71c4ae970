//! A Cartesian `--box` that does not wrap a periodic axis (acceptance probe 13, D1): the
//! particles' periodic images that reach it are counted, also past the box's planes and in a
//! tilted box; a `--box` equal to the box but for rounding wraps as the box does. Each case is
//! one hand-placed sphere or disk whose share of the region is worked out here.

use crate::support::{average_error, average_fields, tempdir, warnings};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// A one-snapshot LAMMPS `dump custom` of particles `(id, x, y, z, radius)` of mass 1 at rest;
/// `bounds` are the three lines after `BOX BOUNDS {flags}` (a triclinic box's with its tilts).
fn dump(path: &Path, flags: &str, bounds: &str, ps: &[(u64, [f64; 3], f64)]) -> PathBuf {
    let mut s = format!(
        "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {flags}\n{bounds}\nITEM: ATOMS id type x y z vx vy vz radius mass\n",
        ps.len()
    );
    for (id, x, r) in ps {
        s += &format!("{id} 1 {:?} {:?} {:?} 0 0 0 {r:?} 1\n", x[0], x[1], x[2]);
    }
    std::fs::write(path, s).unwrap();
    path.to_path_buf()
}

/// ν of the one volume of `--bins 1` over `region` with weights `weight`, and its warnings.
fn nu_warned(file: &Path, region: &str, weight: &str, out: &Path) -> (f64, Vec<String>) {
    let (rows, json) = average_fields(
        &[
            file.to_str().unwrap(),
            "--box",
            region,
            "--bins",
            "1",
            "--weight",
            weight,
        ],
        out,
    );
    (rows[0]["nu"], warnings(&json))
}

/// ν as [`nu_warned`] gives it.
fn nu(file: &Path, region: &str, weight: &str, out: &Path) -> f64 {
    nu_warned(file, region, weight, out).0
}

/// The volume of the cap of height `h` of a sphere of radius `r`.
fn cap(r: f64, h: f64) -> f64 {
    PI * h * h * (3.0 * r - h) / 3.0
}

/// A sphere r = 0.1 at x = 0.95 in the periodic unit cube: the cap beyond x = 1 lies at
/// x ∈ [0, 0.05], so a region [0, 0.5] holds that cap (before: 0, "no particle"), [0.5, 1] the
/// rest, and [−0.2, 0.5] the whole image at x = −0.05 (before: 0); a region past the box says so.
#[test]
fn images_of_a_periodic_box_fill_a_region_that_does_not_span_it() {
    let dir = tempdir("box-images-cube");
    let f = dump(
        &dir.join("dump.p"),
        "pp pp pp",
        "0 1\n0 1\n0 1",
        &[(1, [0.95, 0.5, 0.5], 0.1)],
    );
    let (r, h) = (0.1, 0.05);
    let v = 4.0 / 3.0 * PI * r * r * r;
    for weight in ["exact", "slices"] {
        let out = dir.join(format!("o-{weight}"));
        let low = nu(&f, "0,0.5,0,1,0,1", weight, &out);
        assert!((low - cap(r, h) / 0.5).abs() < 1e-12, "{weight}: {low}");
        let high = nu(&f, "0.5,1,0,1,0,1", weight, &out);
        assert!(
            (high - (v - cap(r, h)) / 0.5).abs() < 1e-12,
            "{weight}: {high}"
        );
        // Conservation: the two halves hold the sphere once.
        assert!((0.5 * (low + high) - v).abs() < 1e-14, "{weight}");
    }
    for weight in ["exact", "slices", "center"] {
        let out = dir.join(format!("p-{weight}"));
        let (past, w) = nu_warned(&f, "-0.2,0.5,0,1,0,1", weight, &out);
        assert!((past - v / 0.7).abs() < 1e-12, "{weight}: {past}");
        assert!(
            w.iter().any(|w| w.starts_with(
                "--box reaches past the periodic box along x (-0.2 to 0.5, the box 0 to 1)"
            )),
            "{w:?}"
        );
    }
}

/// A `--box` that is the box but for rounding (1 + 2.2e-16, as a deformed cell's bound is
/// where the user types the round number) wraps as the box does: the same bytes as the run
/// over the box itself. A millionth of a period off is the box; a hundred thousandth is not,
/// and then the image beyond the plane is counted instead (the same ν to the sliver).
#[test]
fn a_box_equal_to_the_periodic_box_but_for_rounding_wraps_as_the_box() {
    let dir = tempdir("box-images-ulp");
    let f = dump(
        &dir.join("dump.p"),
        "pp pp pp",
        "0 1\n0 1\n0 1",
        &[(1, [0.95, 0.5, 0.5], 0.1), (2, [0.02, 0.3, 0.97], 0.05)],
    );
    let run = |extra: &[&str], name: &str| {
        let out = dir.join(name);
        let mut args = vec![f.to_str().unwrap(), "--bins", "4,2,3", "--weight", "exact"];
        args.extend_from_slice(extra);
        average_fields(&args, &out);
        std::fs::read_to_string(out.join("fields.csv")).unwrap()
    };
    let whole = run(&[], "whole");
    let near = run(
        &["--box", "0,1.0000000000000002,0,0.9999999,0,1.0000001"],
        "near",
    );
    assert_eq!(whole, near);
    let (rows, _) = average_fields(
        &[
            f.to_str().unwrap(),
            "--box",
            "0,1.00001,0,1,0,1",
            "--bins",
            "1",
            "--weight",
            "exact",
        ],
        &dir.join("off"),
    );
    // Both spheres once, and twice the slab of each between x = 1 and 1.00001 (the sphere
    // there and its image one period down both reach it): ∫ π (r² − u²) du over the slab, u
    // the distance from the centre (1 − 0.95 for the first, 1 − 1.02 for the second's image).
    let slab = |r: f64, u0: f64, u1: f64| {
        let f = |u: f64| PI * (r * r * u - u * u * u / 3.0);
        f(u1) - f(u0)
    };
    let v = 4.0 / 3.0 * PI * (0.1f64.powi(3) + 0.05f64.powi(3));
    let want = (v + slab(0.1, 0.05, 0.05001) + slab(0.05, -0.02, -0.01999)) / 1.00001;
    assert!(
        (rows[0]["nu"] - want).abs() < 1e-12,
        "{} vs {want}",
        rows[0]["nu"]
    );
}

/// A tilted periodic box (xy = 0.5): the sphere at (0.3, 0.95) reaches past the top face, and
/// its image one period down, at (0.3 − 0.5, −0.05), lies wholly inside the orthogonal region
/// [−0.4, 0] × [−0.2, 0.2] × [0, 1], outside the box's own parallelepiped (before: 0).
#[test]
fn an_orthogonal_box_in_a_tilted_periodic_box_counts_the_images_across_the_tilted_faces() {
    let dir = tempdir("box-images-tilted");
    let f = dump(
        &dir.join("dump.p"),
        "xy xz yz pp pp pp",
        "0 1.5 0.5\n0 1 0\n0 1 0",
        &[(1, [0.3, 0.95, 0.5], 0.1)],
    );
    let v = 4.0 / 3.0 * PI * 0.001;
    for weight in ["exact", "slices", "center"] {
        let got = nu(&f, "-0.4,0,-0.2,0.2,0,1", weight, &dir.join(weight));
        assert!((got - v / 0.16).abs() < 1e-12, "{weight}: {got}");
    }
}

/// A disk r = 0.1 at x = 0.95 in a periodic unit square: the region [0, 0.5] × [0, 1] holds the
/// segment of height 0.05 beyond x = 1, area r² acos((r − h)/r) − (r − h)√(2rh − h²).
#[test]
fn a_disk_across_the_periodic_plane_of_a_2d_box_is_counted_on_the_other_side() {
    let dir = tempdir("box-images-2d");
    let f = dump(
        &dir.join("dump.p"),
        "pp pp pp",
        "0 1\n0 1\n-0.5 0.5",
        &[(1, [0.95, 0.5, 0.0], 0.1)],
    );
    let (r, h) = (0.1f64, 0.05f64);
    let segment = r * r * ((r - h) / r).acos() - (r - h) * (2.0 * r * h - h * h).sqrt();
    let got = nu(&f, "0,0.5,0,1", "exact", &dir.join("o"));
    assert!(
        (got - segment / 0.5).abs() < 1e-12,
        "{got} vs {}",
        segment / 0.5
    );
}

/// A `--box` thousands of periods past the box (here 20 m for a 1 m box, as a region in the
/// wrong units) would count every particle once per period: refused with the periods named.
#[test]
fn a_box_many_periods_past_the_periodic_box_is_refused() {
    let dir = tempdir("box-images-far");
    let f = dump(
        &dir.join("dump.p"),
        "pp pp pp",
        "0 1\n0 1\n0 1",
        &[(1, [0.5, 0.5, 0.5], 0.1)],
    );
    let err = average_error(
        &[f.to_str().unwrap(), "--box", "20,21,0,1,0,1"],
        &dir.join("o"),
        1,
    );
    assert!(
        err.contains("--box reaches 2.000e1 periods of the periodic box past it along x"),
        "{err}"
    );
    assert!(!dir.join("o").join("fields.csv").exists());
}

/// A `--box` that spans the periodic box along x wraps with the first box's period; a later
/// snapshot whose box has grown along x no longer fits it: refused, naming the snapshot,
/// rather than wrapped with the old period.
#[test]
fn a_box_that_wraps_a_box_that_changes_along_that_axis_is_refused() {
    let dir = tempdir("box-images-grows");
    let mut s = String::new();
    for (t, hi) in [(100, 1.0), (200, 1.1)] {
        s += &format!(
            "ITEM: TIMESTEP\n{t}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 {hi:?}\n0 1\n0 1\nITEM: ATOMS id type x y z vx vy vz radius mass\n1 1 0.5 0.5 0.5 0 0 0 0.1 1\n"
        );
    }
    let f = dir.join("dump.p");
    std::fs::write(&f, s).unwrap();
    let err = average_error(
        &[f.to_str().unwrap(), "--box", "0,1,0,0.5,0,1"],
        &dir.join("o"),
        1,
    );
    assert!(
        err.contains("snapshot at TIMESTEP 200")
            && err.contains("--box spans the periodic box along x in the first snapshot averaged"),
        "{err}"
    );
}

/// Rings in a box periodic along z with an xz tilt (probe 13, D3): the part of a sphere above
/// the top face belongs at the bottom shifted by the tilt, in other rings, which the rings'
/// xy images do not follow: refused with one line.
#[test]
fn rings_in_a_box_with_a_tilted_z_period_are_refused() {
    let dir = tempdir("rings-tilted-z");
    let f = dump(
        &dir.join("dump.p"),
        "xy xz yz pp pp pp",
        "-0.2 1 0\n0 1 -0.2\n0 1 0",
        &[(1, [0.5, 0.5, 0.95], 0.1)],
    );
    let err = average_error(
        &[
            f.to_str().unwrap(),
            "--geometry",
            "cylindrical",
            "--center",
            "0.5,0.5",
            "--r-max",
            "0.4",
        ],
        &dir.join("o"),
        1,
    );
    assert!(
        err.contains("rings in a box periodic along z with an xz or yz tilt (-0.2, 0)"),
        "{err}"
    );
}

/// The whole-box row of `args` plus `--bins 1 --weight exact`, for the LAMMPS fixture `name`
/// (its particles, contacts and input script).
fn fixture_row(name: &str, extra: &[&str], out: &Path) -> crate::support::CsvRow {
    let d = crate::support::repo().join("fixtures/lammps").join(name);
    let (p, c, s) = (
        d.join("dump.particles"),
        d.join("dump.contacts"),
        d.join(format!("in.{name}")),
    );
    let mut args = vec![
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--input-script",
        s.to_str().unwrap(),
        "--bins",
        "1",
        "--weight",
        "exact",
    ];
    args.extend_from_slice(extra);
    let (rows, _) = average_fields(&args, out);
    rows.into_iter().next().unwrap()
}

const DENSITIES: [&str; 7] = [
    "nu",
    "rho",
    "sigma_xx",
    "sigma_yz",
    "fabric_xx",
    "ekin",
    "contacts",
];

/// LAMMPS' periodic packing (48 spheres, 3 snapshots): the halves x < L/2 and x > L/2 hold every
/// sphere once between them, images across x = 0 and x = L included, so each density of the
/// whole box is the mean of the halves' and its contact count their sum (before: the parts
/// beyond the planes were lost, ν 0.5787 in the lower half against 0.6253 by Monte Carlo).
#[test]
fn the_halves_of_a_lammps_periodic_box_add_up_to_the_box() {
    let dir = tempdir("box-images-halves");
    let whole = fixture_row("periodic3d", &[], &dir.join("whole"));
    let low = fixture_row(
        "periodic3d",
        &["--box", "0,0.00375,0,0.0075,0,0.0075"],
        &dir.join("low"),
    );
    let high = fixture_row(
        "periodic3d",
        &["--box", "0.00375,0.0075,0,0.0075,0,0.0075"],
        &dir.join("high"),
    );
    for c in DENSITIES {
        // `contacts` counts the contacts in a volume (shared by weight), not a density.
        let mean = if c == "contacts" {
            low[c] + high[c]
        } else {
            0.5 * (low[c] + high[c])
        };
        assert!(
            (mean - whole[c]).abs() <= 1e-12 * whole[c].abs().max(1e-300),
            "{c}: halves {} {} (mean {mean}), box {}",
            low[c],
            high[c],
            whole[c]
        );
    }
}

/// LAMMPS' tilted periodic box (xy 1.5e-3, xz 1e-3, yz 1.2e-3, edges 7.5e-3): the orthogonal
/// region [0, 7.5e-3]³ is a fundamental domain of its lattice (shift by c into the z range, by
/// b into the y range, by a into the x range: one image of every point), though it leaves the
/// parallelepiped; so every density over it is the whole cell's (before: ν 23 % low).
#[test]
fn an_orthogonal_fundamental_domain_of_a_tilted_lammps_box_is_the_box() {
    let dir = tempdir("box-images-domain");
    let whole = fixture_row("triclinic", &[], &dir.join("whole"));
    let domain = fixture_row(
        "triclinic",
        &["--box", "0,0.0075,0,0.0075,0,0.0075"],
        &dir.join("domain"),
    );
    for c in DENSITIES {
        assert!(
            (domain[c] - whole[c]).abs() <= 1e-12 * whole[c].abs().max(1e-300),
            "{c}: domain {}, box {}",
            domain[c],
            whole[c]
        );
    }
}
