//! Flags that the geometry or the data's dimension does not use are said to have no effect
//! (acceptance probe 13, D11), as an unused `--dt` or `--density` is: the fields are those of
//! the same run without them. A `--periodic` that replaces what the file says is said too (D12).

use crate::support::{average_fields, repo, tempdir, warnings};

/// The 2D LAMMPS fixture's particles with `extra`: its fields.csv text and warnings.
fn run(fixture: &str, extra: &[&str], name: &str) -> (String, Vec<String>) {
    let p = repo()
        .join("fixtures/lammps")
        .join(fixture)
        .join("dump.particles");
    let out = tempdir(name);
    let mut args = vec![p.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (_, json) = average_fields(&args, &out);
    (
        std::fs::read_to_string(out.join("fields.csv")).unwrap(),
        warnings(&json),
    )
}

#[test]
fn flags_of_the_other_geometry_or_dimension_are_said_to_have_no_effect() {
    let rings = [
        "--geometry",
        "cylindrical",
        "--center",
        "0.0068,0.0068",
        "--r-max",
        "0.005",
    ];
    let cases: [(&str, Vec<&str>, Vec<&str>, &str); 4] = [
        (
            "2d",
            [&rings[..], &["--box", "0,0.001,0,0.001"]].concat(),
            rings.to_vec(),
            "--box is not used by cylindrical rings",
        ),
        (
            "2d",
            vec!["--center", "0.0068,0.0068", "--r-max", "0.005"],
            vec![],
            "--center, --r-max are not used by Cartesian cells (give --geometry cylindrical for rings)",
        ),
        (
            "periodic3d",
            vec!["--height", "0.5"],
            vec![],
            "--height 0.5 is not used for 3D data",
        ),
        (
            "2d",
            vec!["--box", "0,0.0136,0,0.0136,-1,1"],
            vec!["--box", "0,0.0136,0,0.0136"],
            "--box's z range is not used for 2D data",
        ),
    ];
    for (k, (fixture, with, without, said)) in cases.iter().enumerate() {
        let (a, wa) = run(fixture, with, &format!("flags-unused-{k}-with"));
        let (b, wb) = run(fixture, without, &format!("flags-unused-{k}-without"));
        assert_eq!(a, b, "{with:?}: the fields change");
        assert!(wa.iter().any(|w| w.starts_with(said)), "{with:?}: {wa:?}");
        assert!(
            !wb.iter()
                .any(|w| w.contains("not used by") || w.contains("is not used for")),
            "{without:?}: {wb:?}"
        );
    }
}

/// `--periodic` over a LAMMPS box that declares its own boundaries (probe 13, D12): the file's
/// `ff ff ff` is replaced, as asked (a sphere r = 0.1 at x = 0.95 of the unit box then counts
/// whole, ν = 4/3 π r³, where the fixed box loses its cap beyond x = 1), and said once.
#[test]
fn periodic_over_a_box_that_says_otherwise_is_said() {
    let dir = tempdir("periodic-over-ff");
    let f = dir.join("dump.f");
    std::fs::write(&f, "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z vx vy vz radius mass\n1 1 0.95 0.5 0.5 0 0 0 0.1 1\n").unwrap();
    let base = [f.to_str().unwrap(), "--bins", "1", "--weight", "exact"];
    let (rows, json) = average_fields(&[&base[..], &["--periodic", "x"]].concat(), &dir.join("p"));
    let v = 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
    assert!((rows[0]["nu"] - v).abs() < 1e-15, "{}", rows[0]["nu"]);
    let w = warnings(&json);
    assert!(
        w.iter().any(|w| w.ends_with(
            "dump.f: --periodic makes x the periodic axes where the file's BOX BOUNDS say ff ff ff (periodic: none)"
        )),
        "{w:?}"
    );
    let (rows, json) = average_fields(&base, &dir.join("f"));
    let h = 0.05;
    let cap = std::f64::consts::PI * h * h * (3.0 * 0.1 - h) / 3.0;
    assert!(
        (rows[0]["nu"] - (v - cap)).abs() < 1e-15,
        "{}",
        rows[0]["nu"]
    );
    assert!(!warnings(&json).iter().any(|w| w.contains("--periodic")));
}

/// Particles without any contact file: the contact fields are NaN, said of the run (not of
/// its first snapshot, with advice on time windows that cannot help).
#[test]
fn a_run_without_contact_files_says_so() {
    let p = repo().join("fixtures/lammps/periodic3d/dump.particles");
    let (rows, json) = average_fields(
        &[p.to_str().unwrap(), "--bins", "1"],
        &tempdir("no-contact-files"),
    );
    for c in ["sigma_xx", "fabric_xx", "contacts"] {
        assert!(rows[0][c].is_nan(), "{c}");
    }
    assert!(rows[0]["nu"] > 0.6, "{}", rows[0]["nu"]);
    let w = warnings(&json);
    assert!(
        w.iter().any(|w| w == "no contact file was given (--contacts): fabric, sigma, eps, couple, kappa, stiffnesses and contacts are NaN"),
        "{w:?}"
    );
    assert!(
        !w.iter().any(|w| w.contains("has no contact data")),
        "{w:?}"
    );
}
