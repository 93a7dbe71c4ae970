//! What `average` refuses or warns about rather than write a wrong number, and rings in
//! periodic boxes (acceptance probe 11): each case on a hand-made file whose answer is worked
//! out in the test.

use crate::support::{
    average_error, average_fields, error_line, one_usage_error, tempdir, warnings,
};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

/// One particle of a hand-made dump: id, position, velocity, radius, mass.
struct P {
    id: u64,
    x: [f64; 3],
    v: [f64; 3],
    r: f64,
    m: f64,
}

fn p(id: u64, x: [f64; 3], r: f64, m: f64) -> P {
    P {
        id,
        x,
        v: [0.0; 3],
        r,
        m,
    }
}

/// A LAMMPS `dump custom` of one snapshot at TIMESTEP 100.
fn dump(path: &Path, flags: &str, bounds: [[f64; 2]; 3], ps: &[P]) -> PathBuf {
    let mut s = format!(
        "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ATOMS\n{}\nITEM: BOX BOUNDS {flags}\n",
        ps.len()
    );
    for [lo, hi] in bounds {
        s += &format!("{lo:?} {hi:?}\n");
    }
    s += "ITEM: ATOMS id type x y z vx vy vz radius mass\n";
    for q in ps {
        s += &format!(
            "{} 1 {:?} {:?} {:?} {:?} {:?} {:?} {:?} {:?}\n",
            q.id, q.x[0], q.x[1], q.x[2], q.v[0], q.v[1], q.v[2], q.r, q.m
        );
    }
    std::fs::write(path, s).unwrap();
    path.to_path_buf()
}

/// A `dump local` of pair rows `id1 id2` then the given columns, at TIMESTEP 100.
fn pairs(path: &Path, columns: &str, rows: &[&str]) -> PathBuf {
    let mut s = format!(
        "ITEM: TIMESTEP\n100\nITEM: NUMBER OF ENTRIES\n{}\nITEM: BOX BOUNDS ff ff ff\n0 4\n0 4\n0 4\nITEM: ENTRIES {columns}\n",
        rows.len()
    );
    for r in rows {
        s += r;
        s += "\n";
    }
    std::fs::write(path, s).unwrap();
    path.to_path_buf()
}

const CUBE: [[f64; 2]; 3] = [[0.0, 4.0], [0.0, 4.0], [0.0, 4.0]];

fn two_spheres(dir: &Path) -> PathBuf {
    dump(
        &dir.join("two.dump"),
        "ff ff ff",
        CUBE,
        &[
            p(1, [1.0, 1.0, 1.0], 0.5, 0.5),
            p(2, [1.9, 1.0, 1.0], 0.5, 0.5),
        ],
    )
}

/// An input that sits in the output folder under an output's name was deleted before its
/// first byte was read (the earlier outputs are put aside first). Now the run is refused
/// with status 2 and the input is untouched, also where it is the same file under another
/// name (a hard link).
#[test]
fn an_input_among_the_outputs_is_refused_and_kept() {
    let dir = tempdir("guards-input-in-out");
    let input = two_spheres(&dir);
    let text = std::fs::read(&input).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    let named = out.join("fields.csv");
    std::fs::copy(&input, &named).unwrap();
    let (n, o) = (named.to_str().unwrap(), out.to_str().unwrap());
    let e = one_usage_error(&["average", n, "--out", o, "--allow-missing-contacts"]);
    assert_eq!(
        e,
        format!("--out {o}: {n} is an input of this run (given as {n}), and the run replaces its outputs there; give another --out, or move the input (see granavg --help)")
    );
    assert_eq!(std::fs::read(&named).unwrap(), text);
    // The same file under another name: fields.json is a hard link to the input.
    std::fs::remove_file(&named).unwrap();
    std::fs::hard_link(&input, out.join("fields.json")).unwrap();
    let i = input.to_str().unwrap();
    let e = one_usage_error(&["average", i, "--out", o, "--allow-missing-contacts"]);
    assert!(e.contains("fields.json is an input of this run"), "{e}");
    assert_eq!(std::fs::read(&input).unwrap(), text);
}

/// A contact of a particle with itself adds a force without its reaction (σ_xx was 0
/// where it is 0.140625 without the row): an error at its line, and no outputs.
#[test]
fn a_particle_in_contact_with_itself_is_an_error_at_its_line() {
    let dir = tempdir("guards-self-contact");
    let d = two_spheres(&dir);
    let c = pairs(
        &dir.join("self.contacts"),
        "c_p[1] c_p[2] c_f[1] c_f[2] c_f[3]",
        &["1 2 -10 0 0", "2 2 -10 0 0"],
    );
    let out = dir.join("out");
    let e = average_error(
        &[
            d.to_str().unwrap(),
            "--contacts",
            c.to_str().unwrap(),
            "--contact-columns",
            "id1=1,id2=2,force=3:5",
        ],
        &out,
        1,
    );
    assert_eq!(
        e,
        format!(
            "{}:11: contact joins particle id 2 with itself (expected two different particles; a contact of a particle with its own periodic image, in a box narrower than its diameter, is not averaged by granavg)",
            c.display()
        )
    );
    assert!(!out.join("fields.csv").exists() && !out.join("fields.json").exists());
}

/// A field beyond the range of a double is undefined: NaN with a warning naming it, never
/// `inf`. Forces of 1e300 on overlaps of 1e-12 make σ of order 1e298 (a double) and ε of
/// order 1e-12, so the bulk stiffness tr σ / tr ε is beyond 1.8e308; masses of 1e300 moving
/// at 1e10 make the momentum sums overflow themselves.
#[test]
fn fields_beyond_a_double_are_nan_with_a_warning() {
    let dir = tempdir("guards-overflow");
    // Three partners along x, y and z (a fabric that can be inverted), each 1e-12 deep.
    let t = 1.0 - 1e-12;
    let d = dump(
        &dir.join("star.dump"),
        "ff ff ff",
        CUBE,
        &[
            p(1, [2.0, 2.0, 2.0], 0.5, 0.5),
            p(2, [2.0 + t, 2.0, 2.0], 0.5, 0.5),
            p(3, [2.0, 2.0 + t, 2.0], 0.5, 0.5),
            p(4, [2.0, 2.0, 2.0 + t], 0.5, 0.5),
        ],
    );
    let c = pairs(
        &dir.join("big.contacts"),
        "c_p[1] c_p[2] c_f[1] c_f[2] c_f[3]",
        &["1 2 -1e300 0 0", "1 3 0 -1e300 0", "1 4 0 0 -1e300"],
    );
    let out = dir.join("out");
    let (rows, json) = average_fields(
        &[
            d.to_str().unwrap(),
            "--contacts",
            c.to_str().unwrap(),
            "--contact-columns",
            "id1=1,id2=2,force=3:5",
            "--bins",
            "1",
        ],
        &out,
    );
    // σ_xx = −(1/V) Σ f_x l_x over both sides: 2 × 1e300 × 0.5 / 64.
    assert!((rows[0]["sigma_xx"] / (1e300 / 64.0) - 1.0).abs() < 1e-9);
    assert!(
        rows[0]["bulk_stiffness"].is_nan(),
        "{}",
        rows[0]["bulk_stiffness"]
    );
    let csv = std::fs::read_to_string(out.join("fields.csv")).unwrap();
    assert!(!csv.contains("inf"), "{csv}");
    let w = warnings(&json);
    assert!(
        w.iter().any(
            |w| w.contains("bulk_stiffness (1 volume(s), first volume 0)")
                && w.contains("beyond the range of a double")
        ),
        "{w:?}"
    );
    assert!(
        !w.iter()
            .any(|w| w.contains("sums over the particles or contacts overflowed")),
        "{w:?}"
    );
    // Σ m v = 2 × 1e300 × 1e10 overflows: the sums are said to, and mom_x is NaN.
    let mut heavy = [
        p(1, [1.0, 1.0, 1.0], 0.5, 1e300),
        p(2, [3.0, 1.0, 1.0], 0.5, 1e300),
    ];
    for q in &mut heavy {
        q.v = [1e10, 0.0, 0.0];
    }
    let h = dump(&dir.join("heavy.dump"), "ff ff ff", CUBE, &heavy);
    let (rows, json) = average_fields(
        &[
            h.to_str().unwrap(),
            "--allow-missing-contacts",
            "--bins",
            "1",
        ],
        &dir.join("out-heavy"),
    );
    assert!(rows[0]["mom_x"].is_nan());
    // ρ = 2e300 / 64 is still a double.
    assert!((rows[0]["rho"] / (2e300 / 64.0) - 1.0).abs() < 1e-15);
    let w = warnings(&json);
    assert!(
        w.iter().any(|w| w.starts_with(
            "snapshot at TIMESTEP 100: sums over the particles or contacts overflowed"
        )),
        "{w:?}"
    );
}

/// More volumes than 32-bit indices hold, or than the machine's memory (about 4 kB each),
/// is a bad command line, not an aborted allocation with a backtrace.
#[test]
fn more_volumes_than_can_be_held_is_a_usage_error() {
    let dir = tempdir("guards-bins");
    let d = two_spheres(&dir);
    let (d, o) = (d.to_str().unwrap(), dir.join("out"));
    let with = |bins: &str| average_error(&[d, "--allow-missing-contacts", "--bins", bins], &o, 2);
    assert_eq!(
        with("100000,100000,100"),
        "--bins 100000,100000,100: 1000000000000 volumes; granavg numbers them in 32 bits (at most 4294967295); give fewer bins (see granavg --help)"
    );
    // 1e9 volumes × 4096 bytes = 4096 GB, more than any machine the tests run on.
    let e = with("1000,1000,1000");
    assert!(
        e.starts_with("--bins 1000,1000,1000: 1000000000 volumes need about 4096.000 GB of memory (about 4096 bytes each), more than the ")
            && e.ends_with(" GB this machine has available now; give fewer bins (see granavg --help)"),
        "{e}"
    );
    assert!(
        !dir.join("out").exists(),
        "refused before the folder is made"
    );
}

/// `--density`, `--radius` and `--kt` only multiply or divide: zero, negative or
/// non-finite values gave negative densities, ε of the wrong sign or NaN fields.
#[test]
fn non_positive_density_radius_and_kt_are_usage_errors() {
    let dir = tempdir("guards-flags");
    let d = two_spheres(&dir);
    let o = dir.join("out");
    for flag in ["--density", "--radius", "--kt"] {
        for value in ["-1000", "0", "NaN", "inf"] {
            let arg = format!("{flag}={value}");
            let e = average_error(
                &[d.to_str().unwrap(), "--allow-missing-contacts", &arg],
                &o,
                2,
            );
            let shown = value.parse::<f64>().unwrap();
            assert_eq!(
                e,
                format!("{flag} {shown}: expected a positive finite number (see granavg --help)")
            );
        }
    }
    // A negative value without `=` reaches that message too, not clap's.
    let e = average_error(&[d.to_str().unwrap(), "--density", "-1"], &o, 2);
    assert_eq!(
        e,
        "--density -1: expected a positive finite number (see granavg --help)"
    );
}

/// A box whose bounds are inverted is an error at its line, with or without `--box`
/// (the message named no file, and `--box` hid it).
#[test]
fn an_inverted_box_is_an_error_at_its_line() {
    let dir = tempdir("guards-inverted-box");
    let d = dump(
        &dir.join("inv.dump"),
        "pp pp pp",
        [[0.0, -1.0], [0.0, 4.0], [0.0, 4.0]],
        &[p(1, [1.0, 1.0, 1.0], 0.5, 0.5)],
    );
    let want = format!(
        "{}:6: BOX BOUNDS along x: lo 0 is above hi -1, expected lo <= hi",
        d.display()
    );
    let o = dir.join("out");
    let d = d.to_str().unwrap();
    let base = [d, "--allow-missing-contacts"];
    assert_eq!(average_error(&base, &o, 1), want);
    let boxed = [d, "--allow-missing-contacts", "--box=0,4,0,4,0,4"];
    assert_eq!(average_error(&boxed, &o, 1), want);
    assert_eq!(error_line(&["info", d], 1), want);
}

/// A particle's mass may be zero (warned), never negative.
#[test]
fn a_negative_mass_is_an_error_naming_the_particle() {
    let dir = tempdir("guards-mass");
    let d = dump(
        &dir.join("m.dump"),
        "ff ff ff",
        CUBE,
        &[
            p(1, [1.0, 1.0, 1.0], 0.5, 0.5),
            p(7, [3.0, 1.0, 1.0], 0.5, -0.5),
        ],
    );
    let e = average_error(
        &[d.to_str().unwrap(), "--allow-missing-contacts"],
        &dir.join("out"),
        1,
    );
    assert_eq!(
        e,
        format!(
            "{}: snapshot at TIMESTEP 100: particle id 7 has mass -0.5 (need a mass of zero or more)",
            d.display()
        )
    );
}

/// Area of the part of a disk of radius `a`, centre at distance `d` from the origin,
/// inside the circle of radius `r` about the origin (two circles' lens).
fn disk_inside_circle(a: f64, d: f64, r: f64) -> f64 {
    if r <= 0.0 {
        return 0.0;
    }
    if d + a <= r {
        return PI * a * a;
    }
    if d >= r + a {
        return 0.0;
    }
    if d + r <= a {
        return PI * r * r;
    }
    // The lens: each circle's sector less its triangle, by the law of cosines.
    let alpha = ((d * d + a * a - r * r) / (2.0 * d * a))
        .clamp(-1.0, 1.0)
        .acos();
    let beta = ((d * d + r * r - a * a) / (2.0 * d * r))
        .clamp(-1.0, 1.0)
        .acos();
    a * a * (alpha - alpha.sin() * alpha.cos()) + r * r * (beta - beta.sin() * beta.cos())
}

/// Rings in a box periodic in x and y hold every image of a particle that reaches them:
/// rings up to 0.8 about (0.15, 0.9) in a unit box (past half the period, where a
/// particle has several images in the rings). ν of ring k is Σ over the particles and
/// their images (shifts −2..2 in each axis) of the disk's area between the ring's circles,
/// over the ring's area; with centre weights, the images' centres counted in the ring.
/// Before, only the stored positions were used: ν a third too low past the box's edge.
#[test]
fn rings_in_a_periodic_box_hold_every_image() {
    let dir = tempdir("guards-periodic-rings");
    // Disks of radius 0.04 at scattered places (a fixed linear congruential sequence).
    let mut seed: u64 = 12345;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let a = 0.04;
    let ps: Vec<P> = (1..=40)
        .map(|id| p(id, [next(), next(), 0.0], a, 1.0))
        .collect();
    let d = dump(
        &dir.join("disks.dump"),
        "pp pp pp",
        [[0.0, 1.0], [0.0, 1.0], [-0.5, 0.5]],
        &ps,
    );
    let (cx, cy, r_max, n) = (0.15, 0.9, 0.8, 8);
    let dr = r_max / n as f64;
    for weight in ["exact", "center"] {
        let out = dir.join(format!("out-{weight}"));
        let (rows, json) = average_fields(
            &[
                d.to_str().unwrap(),
                "--allow-missing-contacts",
                "--geometry",
                "cylindrical",
                "--center",
                "0.15,0.9",
                "--r-max",
                "0.8",
                "--bins",
                "8",
                "--weight",
                weight,
            ],
            &out,
        );
        assert_eq!(json["dimension"], 2);
        for (k, row) in rows.iter().enumerate() {
            let (lo, hi) = (k as f64 * dr, (k + 1) as f64 * dr);
            let mut area = 0.0;
            for q in &ps {
                for i in -2..=2 {
                    for j in -2..=2 {
                        let dx = q.x[0] + i as f64 - cx;
                        let dy = q.x[1] + j as f64 - cy;
                        let dist = dx.hypot(dy);
                        area += if weight == "exact" {
                            disk_inside_circle(a, dist, hi) - disk_inside_circle(a, dist, lo)
                        } else if dist >= lo && (dist < hi || (k + 1 == n && dist <= hi)) {
                            PI * a * a
                        } else {
                            0.0
                        };
                    }
                }
            }
            let want = area / (PI * (hi * hi - lo * lo));
            assert!(
                (row["nu"] - want).abs() <= 1e-12 * want.max(1e-3),
                "{weight} ring {k}: nu {} vs {want}",
                row["nu"]
            );
        }
    }
}

/// Rings that reach past a closed side of the box hold empty space there: said in a
/// warning, with the radius from which it happens.
#[test]
fn rings_past_a_closed_side_of_the_box_are_warned_about() {
    let dir = tempdir("guards-rings-outside");
    let d = dump(
        &dir.join("box.dump"),
        "ff ff pp",
        [[0.0, 1.0], [0.0, 2.0], [-0.5, 0.5]],
        &[p(1, [0.5, 0.5, 0.0], 0.1, 1.0)],
    );
    let args = |r_max: &'static str| {
        vec![
            d.to_str().unwrap().to_string(),
            "--allow-missing-contacts".into(),
            "--geometry".into(),
            "cylindrical".into(),
            "--center".into(),
            "0.5,0.8".into(),
            "--r-max".into(),
            r_max.into(),
        ]
    };
    let said = |r_max: &'static str, name: &str| {
        let a = args(r_max);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        let (_, json) = average_fields(&a, &dir.join(name));
        warnings(&json)
            .into_iter()
            .filter(|w| w.starts_with("the rings reach past the box"))
            .collect::<Vec<_>>()
    };
    // The nearest closed side is x = 0 and x = 1, 0.5 from the axis.
    let w = said("0.6", "past");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(w[0].starts_with("the rings reach past the box: beyond r = 0.5 from the axis"));
    assert!(said("0.5", "within").is_empty());
}

/// An axis outside the box is said as such (probe 15: "beyond r = -0.973 ... partly
/// outside"), and 3D rings over a bed in a box much taller than the bed say that every
/// density is the bed's scaled by its share of the box's height (probe 15: ν 0.02–0.05 for
/// a bed's 0.3–0.55, without a word).
#[test]
fn rings_over_a_low_bed_or_with_the_axis_outside_say_so() {
    let dir = tempdir("guards-rings-bed");
    // Two spheres of radius 0.1 resting on the floor of a box 1 high: z = 0 to 0.2 filled.
    let d = dump(
        &dir.join("bed.dump"),
        "ff ff ff",
        [[0.0, 1.0], [0.0, 1.0], [0.0, 1.0]],
        &[
            p(1, [0.5, 0.5, 0.1], 0.1, 1.0),
            p(2, [0.7, 0.5, 0.1], 0.1, 1.0),
        ],
    );
    let d = d.to_str().unwrap();
    let rings = |center: &str, out: &str| {
        let (rows, json) = average_fields(
            &[
                d,
                "--allow-missing-contacts",
                "--geometry",
                "cylindrical",
                "--center",
                center,
                "--r-max",
                "0.4",
                "--bins",
                "1",
                "--weight",
                "exact",
            ],
            &dir.join(out),
        );
        (rows.into_iter().next().unwrap(), warnings(&json))
    };
    let (row, w) = rings("0.5,0.5", "bed");
    // The documented measure: pi r_max^2 x the whole height 1 (formulas.md).
    let nu = 2.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-3 / (std::f64::consts::PI * 0.16 * 1.0);
    assert!((row["nu"] - nu).abs() <= 1e-14 * nu, "{} {nu}", row["nu"]);
    let bed: Vec<&String> = w
        .iter()
        .filter(|w| w.contains("the particles fill z"))
        .collect();
    assert_eq!(bed.len(), 1, "{w:?}");
    assert!(
        bed[0].starts_with("snapshot at TIMESTEP 100: the particles fill z = 0 to 0.2, 20 % of the height the rings span (the box's, z = 0 to 1)")
            && bed[0].contains("the bed's x 0.200"),
        "{}",
        bed[0]
    );
    let (_, w) = rings("2,0.5", "axis_out");
    assert!(
        w.iter()
            .any(|w| w
                .starts_with("the rings' axis (2, 0.5) lies outside the box's non-periodic sides")),
        "{w:?}"
    );
    assert!(!w.iter().any(|w| w.contains("beyond r = -")), "{w:?}");
}

/// A contact between particles far apart is no elastic contact: a warning names the
/// particle and how far beyond its surface the contact lies. Centres 2 apart, radii 0.5:
/// the gap is 1, two radii (the contact point, halfway, lies one radius off).
#[test]
fn a_contact_far_off_its_particles_is_warned_about() {
    let dir = tempdir("guards-apart");
    let d = dump(
        &dir.join("apart.dump"),
        "ff ff ff",
        CUBE,
        &[
            p(1, [1.0, 1.0, 1.0], 0.5, 0.5),
            p(2, [3.0, 1.0, 1.0], 0.5, 0.5),
            p(3, [1.0, 3.0, 1.0], 0.5, 0.5),
            p(4, [1.0, 3.99, 1.0], 0.5, 0.5),
        ],
    );
    let cols = "c_p[1] c_p[2] c_f[1] c_f[2] c_f[3]";
    let run_with = |rows: &[&str], name: &str| {
        let c = pairs(&dir.join(format!("{name}.contacts")), cols, rows);
        let (_, json) = average_fields(
            &[
                d.to_str().unwrap(),
                "--contacts",
                c.to_str().unwrap(),
                "--contact-columns",
                "id1=1,id2=2,force=3:5",
                "--bins",
                "1",
            ],
            &dir.join(name),
        );
        warnings(&json)
            .into_iter()
            .filter(|w| w.contains("beyond its surface"))
            .collect::<Vec<_>>()
    };
    let w = run_with(&["3 4 0 -1 0", "1 2 -1 0 0"], "far");
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("snapshot at TIMESTEP 100: a contact of particle id 1 lies 2.000 radii beyond its surface"),
        "{}",
        w[0]
    );
    // Particles 3 and 4 overlap by 0.01: no warning.
    assert!(run_with(&["3 4 0 -1 0"], "near").is_empty());
}

/// Snapshots `--every` skips need no contacts, as those outside the time window need none
/// (MercuryDPM writes `.fstat` frames less often than `.data` ones; an acceptance probe found
/// `--every 2` failing on a skipped snapshot). Four particle snapshots, contacts for the
/// first and third only: `--every 2` uses exactly those two; without it the second is an
/// error, as before.
#[test]
fn snapshots_every_skips_need_no_contacts() {
    let dir = tempdir("guards-every");
    let mut particles = String::new();
    let mut contacts = String::new();
    for step in 0..4u64 {
        particles += &format!(
            "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 4\n0 4\n0 4\nITEM: ATOMS id type x y z vx vy vz radius mass\n1 1 1 1 1 0 0 0 0.5 0.5\n2 1 1.9 1 1 0 0 0 0.5 0.5\n"
        );
        if step % 2 == 0 {
            // −10 N along x on particle 1: σ_xx = −(1/64)(−10 × 0.45 + 10 × (−0.45)) = 9/64.
            contacts += &format!(
                "ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n1\nITEM: BOX BOUNDS ff ff ff\n0 4\n0 4\n0 4\nITEM: ENTRIES c_p[1] c_p[2] c_f[1] c_f[2] c_f[3]\n1 2 -10 0 0\n"
            );
        }
    }
    let p = dir.join("dump.particles");
    let c = dir.join("dump.contacts");
    std::fs::write(&p, particles).unwrap();
    std::fs::write(&c, contacts).unwrap();
    let base = [
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--contact-columns",
        "id1=1,id2=2,force=3:5",
        "--bins",
        "1",
    ];
    let mut every = base.to_vec();
    every.extend(["--every", "2", "--series"]);
    let out = dir.join("out");
    let (rows, json) = average_fields(&every, &out);
    assert_eq!(json["snapshots_used"], 2);
    assert!((rows[0]["sigma_xx"] - 9.0 / 64.0).abs() < 1e-15);
    let steps: Vec<f64> = crate::support::series_csv(&out)
        .iter()
        .map(|r| r["timestep"])
        .collect();
    assert_eq!(steps, [0.0, 2.0]);
    let e = average_error(&base, &dir.join("out-all"), 1);
    assert_eq!(
        e,
        format!("{}: TIMESTEP 1: particle snapshot at TIMESTEP 1 has no contact snapshot of the same TIMESTEP (give --allow-missing-contacts to accept this)", p.display())
    );
}

/// Keeps the columns `keep` (1-based) of every row of a LIGGGHTS `dump local` with all 35
/// columns, and names them `c_k[1..]` in its ENTRIES line.
fn cut_columns(from: &Path, to: &Path, keep: &[usize]) {
    let text = std::fs::read_to_string(from).unwrap();
    let mut out = String::new();
    let mut rows = false;
    for line in text.lines() {
        if line.starts_with("ITEM: ENTRIES") {
            out += "ITEM: ENTRIES";
            for k in 1..=keep.len() {
                out += &format!(" c_k[{k}]");
            }
            out += "\n";
            rows = true;
        } else if line.starts_with("ITEM:") {
            rows = false;
            out += line;
            out += "\n";
        } else if rows {
            let v: Vec<&str> = line.split_whitespace().collect();
            let kept: Vec<&str> = keep.iter().map(|&k| v[k - 1]).collect();
            out += &kept.join(" ");
            out += "\n";
        } else {
            out += line;
            out += "\n";
        }
    }
    std::fs::write(to, out).unwrap();
}

/// Wall contacts without their contact point (LIGGGHTS `pos`) and without the normal force
/// take their normal along the total force, which friction tilts (an acceptance probe: σ_zx
/// 10 % off): said in a warning. Wall contacts given without the pair contacts leave the
/// contact fields NaN, and the warning says why.
#[test]
fn walls_without_their_contact_point_or_pairs_are_warned_about() {
    let fx = crate::support::repo().join("fixtures/liggghts/walls");
    let dir = tempdir("guards-walls");
    // id (13–15), force (16–18), delta (32).
    let keep = [13, 14, 15, 16, 17, 18, 32];
    let (c, w) = (dir.join("dump.contacts"), dir.join("dump.walls"));
    cut_columns(&fx.join("dump.contacts"), &c, &keep);
    cut_columns(&fx.join("dump.walls"), &w, &keep);
    let p = fx.join("dump.particles");
    let said = |args: &[&str], name: &str, what: &str| {
        let mut a = vec![p.to_str().unwrap()];
        a.extend_from_slice(args);
        a.extend(["--bins", "1"]);
        let (_, json) = average_fields(&a, &dir.join(name));
        warnings(&json)
            .into_iter()
            .filter(|x| x.contains(what))
            .collect::<Vec<_>>()
    };
    let tilted = "carry no contact point and no normal force, so their normal is taken along the total force";
    let cut = [
        "--contacts",
        c.to_str().unwrap(),
        "--walls",
        w.to_str().unwrap(),
        "--liggghts-keywords",
        "id,force,delta",
    ];
    assert_eq!(said(&cut, "cut", tilted).len(), 1);
    // With every column the contact point is there: no such warning.
    let (fc, fw) = (fx.join("dump.contacts"), fx.join("dump.walls"));
    let full = [
        "--contacts",
        fc.to_str().unwrap(),
        "--walls",
        fw.to_str().unwrap(),
    ];
    assert!(said(&full, "full", tilted).is_empty());
    let walls_only = &full[2..];
    assert_eq!(
        said(
            walls_only,
            "walls-only",
            "has wall contacts but no particle-particle contact data (give the pair contacts with --contacts)"
        )
        .len(),
        1
    );
}

/// Rigid clumps (LIGGGHTS `fix multisphere`, LAMMPS `fix rigid/small`): their members are
/// listed as spheres, and averaged as such ρ was twice the bodies' (LIGGGHTS writes the
/// body mass on every member: 6.069659e-06 kg in `log.ms`, where one member sphere is
/// 3.59e-06 kg), ν 18.5 % high (overlapping members) and σ 14 % below LAMMPS' pressure
/// (an acceptance probe). Where the input script shows them the run is refused at the fix's
/// line, as YADE clumps are; a dump with a `mol` column and no script is averaged as
/// spheres, with a warning.
#[test]
fn rigid_clumps_in_the_input_script_are_refused() {
    let repo = crate::support::repo();
    let dir = tempdir("guards-clumps");
    let ms = repo.join("fixtures/liggghts/multisphere");
    let (dump, script) = (ms.join("dump.particles"), ms.join("in.ms"));
    let e = average_error(
        &[
            dump.to_str().unwrap(),
            "--input-script",
            script.to_str().unwrap(),
        ],
        &dir.join("ms"),
        1,
    );
    assert!(
        e.starts_with(&format!(
            "{}:24: fix ms all multisphere: the particles of group all are rigid clumps",
            script.display()
        )),
        "{e}"
    );
    assert!(e.ends_with("clumps are not supported"), "{e}");
    assert!(!dir.join("ms/fields.csv").exists());
    // The log's body mass is what every member carries in the dump.
    let log = std::fs::read_to_string(ms.join("log.ms")).unwrap();
    assert!(log.contains("mass = 6.069659e-06"));
    let text = std::fs::read_to_string(&dump).unwrap();
    let row = text.lines().nth(9).unwrap();
    let mass: f64 = row.split_whitespace().nth(12).unwrap().parse().unwrap();
    assert!((mass - 6.069659e-06).abs() < 1e-12, "{row}");

    let rig = repo.join("fixtures/lammps/rigid-small");
    let (dump, script) = (rig.join("dump.particles"), rig.join("in.rig"));
    let d = dump.to_str().unwrap();
    let e = average_error(
        &[d, "--input-script", script.to_str().unwrap()],
        &dir.join("rig"),
        1,
    );
    assert!(
        e.starts_with(&format!(
            "{}:17: fix rig all rigid/small: the particles of group all are rigid clumps",
            script.display()
        )),
        "{e}"
    );
    // Without the script: 128 member spheres of r = 0.7 mm in a 6.4 mm cube, each counted
    // whole, and a warning naming the mol column.
    let (rows, json) = average_fields(&[d], &dir.join("spheres"));
    let want = 128.0 * 4.0 / 3.0 * PI * 0.0007f64.powi(3) / 0.0064f64.powi(3);
    assert!(
        (rows[0]["nu"] - want).abs() <= 1e-12 * want,
        "nu {} vs {want}",
        rows[0]["nu"]
    );
    let w = warnings(&json);
    assert!(
        w.iter().any(
            |w| w.contains("column 2 (mol) gives the particles molecule ids")
                && w.contains("give --input-script")
        ),
        "{w:?}"
    );
}

/// `--dimension 2` forced on a 3D packing (`fixtures/lammps/periodic3d`, 48 spheres spread
/// over the 7.5 mm cube) averages disks of the spheres' radii in the xy plane: ν = Σ π a² /
/// (L_x L_y) of each snapshot, 3.1 here, which is what was asked, but no longer without a
/// word (an acceptance probe found ν = 3.12 silently). Flat data forced to 2D are not warned.
#[test]
fn dimension_2_forced_on_3d_data_is_warned_about() {
    let repo = crate::support::repo();
    let dir = tempdir("guards-forced-2d");
    let dump = repo.join("fixtures/lammps/periodic3d/dump.particles");
    let text = std::fs::read_to_string(&dump).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    // The first snapshot alone, ν by hand from its rows.
    let n: usize = lines[3].parse().unwrap();
    let side = |l: &str| -> f64 {
        let b: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
        b[1] - b[0]
    };
    let area = side(lines[5]) * side(lines[6]);
    let nu: f64 = lines[9..9 + n]
        .iter()
        .map(|l| {
            let r: f64 = l.split_whitespace().nth(17).unwrap().parse().unwrap();
            PI * r * r / area
        })
        .sum();
    let first = dir.join("dump.first");
    std::fs::write(&first, lines[..9 + n].join("\n") + "\n").unwrap();
    let f = first.to_str().unwrap();
    let (rows, json) = average_fields(&[f, "--dimension", "2"], &dir.join("o"));
    assert!(
        (rows[0]["nu"] - nu).abs() <= 1e-14 * nu,
        "nu {} vs {nu}",
        rows[0]["nu"]
    );
    assert!(nu > 3.0);
    let w = warnings(&json);
    assert!(
        w.iter().any(|w| w.contains(
            "snapshot at TIMESTEP 200: --dimension 2, but the particle centres spread over z = "
        ) && w.contains("3D data averaged as disks in the xy plane")),
        "{w:?}"
    );
    let flat = repo.join("fixtures/lammps/2d/dump.particles");
    let (_, json) = average_fields(
        &[flat.to_str().unwrap(), "--dimension", "2"],
        &dir.join("flat"),
    );
    assert!(
        !warnings(&json)
            .iter()
            .any(|w| w.contains("--dimension 2, but")),
        "{:?}",
        json["warnings"]
    );
}

/// `--allow-missing-contacts` with one contact snapshot missing (the periodic3d fixture's
/// contacts without TIMESTEP 1000): the particle fields average all three snapshots, the
/// contact fields of the run are NaN (a time mean takes every snapshot's sums), and the
/// warnings say so of the run, not only of the snapshot (an acceptance probe read them as
/// if only that snapshot were affected). series.csv keeps each snapshot's own σ, equal to
/// that snapshot averaged alone with its contacts.
#[test]
fn a_missing_contact_snapshot_makes_the_runs_contact_fields_nan_and_says_so() {
    let repo = crate::support::repo();
    let dir = tempdir("guards-missing-contacts");
    let fx = repo.join("fixtures/lammps/periodic3d");
    let (particles, script) = (fx.join("dump.particles"), fx.join("in.periodic3d"));
    let text = std::fs::read_to_string(fx.join("dump.contacts")).unwrap();
    let snaps: Vec<&str> = text.split_inclusive('\n').collect();
    // Cut the file at its TIMESTEP lines, and leave out the second snapshot.
    let starts: Vec<usize> = (0..snaps.len())
        .filter(|&i| snaps[i] == "ITEM: TIMESTEP\n")
        .collect();
    assert_eq!(starts.len(), 3);
    assert_eq!(snaps[starts[1] + 1], "1000\n");
    let kept = snaps[..starts[1]].concat() + &snaps[starts[2]..].concat();
    let c2of3 = dir.join("dump.c2of3");
    std::fs::write(&c2of3, kept).unwrap();
    let (p, s, c) = (
        particles.to_str().unwrap(),
        script.to_str().unwrap(),
        c2of3.to_str().unwrap(),
    );
    let out = dir.join("am");
    let (rows, json) = average_fields(
        &[
            p,
            "--contacts",
            c,
            "--input-script",
            s,
            "--allow-missing-contacts",
            "--series",
        ],
        &out,
    );
    let (all, _) = average_fields(
        &[
            p,
            "--contacts",
            fx.join("dump.contacts").to_str().unwrap(),
            "--input-script",
            s,
        ],
        &dir.join("all"),
    );
    assert_eq!(
        rows[0]["nu"], all[0]["nu"],
        "the particle fields take every snapshot"
    );
    assert!(
        rows[0]["sigma_xx"].is_nan()
            && rows[0]["fabric_xx"].is_nan()
            && rows[0]["contacts"].is_nan()
    );
    let series = crate::support::series_csv(&out);
    assert_eq!(series.len(), 3);
    // Each snapshot with contacts: LAMMPS' own pressure tensor of that step (expected.json).
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fx.join("expected.json")).unwrap()).unwrap();
    for k in [0, 2] {
        let e = &expected["snapshots"][k];
        assert_eq!(series[k]["timestep"], e["timestep"].as_f64().unwrap());
        let pt = &e["pressure_tensor"];
        let p = ["pxx", "pyy", "pzz", "pxy", "pxz", "pyz"].map(|c| pt[c].as_f64().unwrap());
        crate::support::assert_sigma_is_pressure(&series[k], p, 1e-11, "a snapshot with contacts");
    }
    assert!(series[1]["sigma_xx"].is_nan());
    let w = warnings(&json);
    assert!(
        w.iter().any(|w| w.contains("particle snapshot at TIMESTEP 1000 has no contact snapshot of the same TIMESTEP: averaged without them (--allow-missing-contacts): its contact contribution is missing, so the contact fields of the time average are NaN")),
        "{w:?}"
    );
    assert!(
        w.iter().any(|w| w
            .contains("snapshot at TIMESTEP 1000 has no contact data: its fabric, sigma")
            && w.contains(
                "and so are those of the time average over the snapshots used (fields.csv)"
            )),
        "{w:?}"
    );
}

/// Times that go backwards (TIMESTEP 200 timed 200 × --dt = 0.001, then TIMESTEP 1000 and
/// 2600 with their own `ITEM: TIME` 0.0001 and 0.0009, as `dump_modify time yes` switched on
/// in an appended restart writes them): a warning naming the file and the snapshot, and the
/// time_window [least, greatest] = [0.0001, 0.001], not [0.001, 0.0009] (an acceptance probe).
#[test]
fn times_that_go_backwards_are_warned_about() {
    let dir = tempdir("guards-backwards");
    let snap = |time: Option<f64>, step: u64| {
        let head = time.map_or(String::new(), |t| format!("ITEM: TIME\n{t}\n"));
        format!("{head}ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\nITEM: ATOMS id type x y z radius mass\n1 1 0.5 0.5 0.5 0.1 1\n")
    };
    let path = dir.join("dump.mixed");
    std::fs::write(
        &path,
        snap(None, 200) + &snap(Some(0.0001), 1000) + &snap(Some(0.0009), 2600),
    )
    .unwrap();
    let p = path.to_str().unwrap();
    let (_, json) = average_fields(&[p, "--dt", "5e-6"], &dir.join("o"));
    let w = warnings(&json);
    assert!(
        w.iter().any(|w| w.starts_with(&format!("{p}: snapshot at TIMESTEP 1000 has time 0.0001, before the time 0.001 of the snapshot before it (TIMESTEP 200): times go backwards"))),
        "{w:?}"
    );
    let window: Vec<f64> = json["time_window"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    assert_eq!(window, [0.0001, 200.0 * 5e-6]);
    assert_eq!(json["snapshots_used"], 3);
}

/// The SVGs in `dir/plots`, sorted.
fn plot_names(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir.join("plots")) else {
        return Vec::new();
    };
    let mut v: Vec<String> = entries
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    v.sort();
    v
}

/// An earlier run's plots were left in `plots/`: a 3D run's `sigma_zz.svg` stayed beside a
/// later 2D run's plots, and a run without `--plots` kept them all, each looking like a plot
/// of that run. Now every run starts without them, as it does without the earlier
/// `fields.*`; a file of the user's own in `plots/` is kept, and with it the folder.
#[test]
fn an_earlier_runs_plots_do_not_outlive_it() {
    let dir = tempdir("guards-stale-plots");
    let three = two_spheres(&dir);
    let two = dump(
        &dir.join("two-2d.dump"),
        "ff ff ff",
        CUBE,
        &[
            p(1, [1.0, 1.0, 0.0], 0.5, 0.5),
            p(2, [1.9, 1.0, 0.0], 0.5, 0.5),
        ],
    );
    let out = dir.join("out");
    let (three, two) = (three.to_str().unwrap(), two.to_str().unwrap());
    let base = ["--allow-missing-contacts", "--bins", "2,1,1"];
    let with = |input: &str, plots: bool| {
        let mut a = vec![input];
        a.extend_from_slice(&base);
        if plots {
            a.push("--plots");
        }
        average_fields(&a, &out)
    };
    with(three, true);
    let first = plot_names(&out);
    assert!(first.contains(&"sigma_zz.svg".to_string()), "{first:?}");
    with(two, true);
    let second = plot_names(&out);
    assert!(second.contains(&"sigma_xx.svg".to_string()), "{second:?}");
    assert!(!second.contains(&"sigma_zz.svg".to_string()), "{second:?}");
    // One plot per field of the 2D run's columns, and nothing else.
    let (_, json) = with(two, true);
    let columns = json["columns"].as_object().unwrap();
    for name in &second {
        let stem = name.strip_suffix(".svg").unwrap();
        assert!(columns.contains_key(stem), "{name} is no column of the run");
    }
    std::fs::write(out.join("plots/notes.txt"), "mine").unwrap();
    // A figure of the user's, an svg granavg did not write (probe 15: deleted), stays
    // through runs with and without --plots, and one named as a plot of the run too.
    let mine = "<svg xmlns=\"http://www.w3.org/2000/svg\"><circle r=\"1\"/></svg>\n";
    std::fs::write(out.join("plots/figure3.svg"), mine).unwrap();
    std::fs::write(out.join("plots/nu.svg"), mine).unwrap();
    with(two, false);
    assert_eq!(plot_names(&out), ["figure3.svg", "nu.svg"]);
    assert_eq!(std::fs::read(out.join("plots/notes.txt")).unwrap(), b"mine");
    with(two, true);
    assert_eq!(
        std::fs::read_to_string(out.join("plots/figure3.svg")).unwrap(),
        mine
    );
    assert_ne!(
        std::fs::read_to_string(out.join("plots/nu.svg")).unwrap(),
        mine,
        "the run's own plot"
    );
    std::fs::remove_file(out.join("plots/figure3.svg")).unwrap();
    with(two, false);
    assert_eq!(plot_names(&out), Vec::<String>::new());
    std::fs::remove_file(out.join("plots/notes.txt")).unwrap();
    with(two, true);
    with(two, false);
    assert!(
        !out.join("plots").exists(),
        "an empty plots/ folder was left"
    );
}

/// A contact file given under the flag of the other kind (probe 15: a pair file under
/// `--walls` gave σ 23–61 % off and no word; one file under both flags a fabric 50 % high):
/// refused in one line where the script says what it holds, and the same file under both
/// flags refused. A wall file among `--contacts` is read as walls (the script says so), the
/// same as under `--walls` (it was taken for the packing's contacts), and the script's wall
/// warning does not ask for `--walls` then.
#[test]
fn contact_files_under_the_flag_of_the_other_kind_are_refused() {
    let d = crate::support::repo().join("fixtures/liggghts/silo");
    let f = |n: &str| d.join(n).display().to_string();
    let (p, c, w, s) = (
        f("dump.particles"),
        f("dump.contacts"),
        f("dump.walls"),
        f("in.silo"),
    );
    let dir = tempdir("guards-kinds");
    let out = dir.join("out");
    let e = average_error(
        &[&p, "--contacts", &c, "--walls", &c, "--input-script", &s],
        &out,
        2,
    );
    assert!(
        e.starts_with(&format!("{c} is given with both --contacts and --walls")),
        "{e}"
    );
    // Swapped: the wall file among --contacts beside a --walls file.
    let e = average_error(
        &[&p, "--contacts", &w, "--walls", &c, "--input-script", &s],
        &out,
        1,
    );
    assert!(
        e.starts_with(&format!("{w}: given with --contacts, holds wall contacts")),
        "{e}"
    );
    let e = average_error(&[&p, "--walls", &c, "--input-script", &s], &out, 1);
    assert!(
        e.starts_with(&format!(
            "{c}:9: these are the columns of a compute of particle pairs in {s}"
        )),
        "{e}"
    );
    assert!(
        e.ends_with("given with --walls: give it with --contacts"),
        "{e}"
    );
    assert!(!out.join("fields.json").exists());
    let run = |flag: &str, name: &str| {
        let (rows, json) = average_fields(
            // From TIMESTEP 8000 (t = 0.16 s), the first whose wall file has rows (a
            // snapshot without any is one without contact data, said first).
            &[
                &p,
                flag,
                &w,
                "--input-script",
                &s,
                "--bins",
                "1",
                "--t-min",
                "0.16",
            ],
            &dir.join(name),
        );
        (rows.into_iter().next().unwrap(), warnings(&json))
    };
    // Wall contacts alone: the walls' share of the stress only, which granavg does not
    // call σ (NaN, said), whichever flag brought them.
    let (as_walls, wa) = run("--walls", "walls");
    let (among, ww) = run("--contacts", "among");
    for k in ["sigma_xx", "sigma_zz", "sigma_xz", "fabric_zz", "contacts"] {
        assert!(among[k].is_nan() && as_walls[k].is_nan(), "{k}");
    }
    for w in [&wa, &ww] {
        assert!(
            w.iter()
                .any(|w| w.contains("has wall contacts but no particle-particle contact data")),
            "{w:?}"
        );
        assert!(!w.iter().any(|w| w.contains("fix wall/gran")), "{w:?}");
    }
    assert_eq!(among["nu"], as_walls["nu"]);
}
