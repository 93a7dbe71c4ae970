//! The simulator against LIGGGHTS 3.8.0 on the committed two-sphere fixtures
//! (`fixtures/liggghts/collision/`, made by `in.collision` there): same contact law
//! (hooke/stiffness, tangential history, m_eff-scaled damping), same integrator
//! (nve/sphere), same initial state, so the trajectories must agree to rounding.

use granavg_model::{Snapshot, Vector};
use granavg_sim::{Scene, Simulation};
use std::path::{Path, PathBuf};

fn fixture_dir() -> PathBuf {
    crate::support::repo().join("fixtures/liggghts/collision")
}

/// Rows of every `dump custom` frame: (timestep, [id, values by column name]).
fn read_dump(path: &Path) -> Vec<(u64, Vec<std::collections::HashMap<String, f64>>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = Vec::new();
    let mut lines = text.lines().peekable();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step: u64 = lines.next().unwrap().trim().parse().unwrap();
            lines.next();
            let n: usize = lines.next().unwrap().trim().parse().unwrap();
            for _ in 0..4 {
                lines.next();
            }
            let header = lines.next().unwrap();
            let cols: Vec<&str> = header.split_whitespace().skip(2).collect();
            let mut rows = Vec::new();
            for _ in 0..n {
                let vals: Vec<f64> = lines
                    .next()
                    .unwrap()
                    .split_whitespace()
                    .map(|v| v.parse().unwrap())
                    .collect();
                rows.push(cols.iter().map(|c| c.to_string()).zip(vals).collect());
            }
            out.push((step, rows));
        }
    }
    out
}

/// Rows of every `dump local` frame.
fn read_local(path: &Path) -> Vec<(u64, Vec<Vec<f64>>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out = Vec::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let step: u64 = lines.next().unwrap().trim().parse().unwrap();
            lines.next();
            let n: usize = lines.next().unwrap().trim().parse().unwrap();
            for _ in 0..5 {
                lines.next();
            }
            let rows = (0..n)
                .map(|_| {
                    lines
                        .next()
                        .unwrap()
                        .split_whitespace()
                        .map(|v| v.parse().unwrap())
                        .collect()
                })
                .collect();
            out.push((step, rows));
        }
    }
    out
}

/// One sphere of a case: radius, position, velocity, spin (density 2500 kg/m³).
#[derive(Clone, Copy)]
struct Part {
    r: f64,
    x: [f64; 3],
    v: [f64; 3],
    w: [f64; 3],
}

/// The committed fixtures' initial states, from their data files (README.md there).
fn fixture_parts(case: &str) -> Vec<Part> {
    match case {
        "headon" => vec![
            Part {
                r: 0.005,
                x: [-0.00505, 0.0, 0.0],
                v: [0.5, 0.0, 0.0],
                w: [0.0; 3],
            },
            Part {
                r: 0.005,
                x: [0.00505, 0.0, 0.0],
                v: [-0.5, 0.0, 0.0],
                w: [0.0; 3],
            },
        ],
        _ => vec![
            Part {
                r: 0.005,
                x: [-0.0038, -0.004, 0.0],
                v: [0.5, 0.0, 0.0],
                w: [0.0, 0.0, 30.0],
            },
            Part {
                r: 0.006,
                x: [0.0038, 0.004, 0.001],
                v: [-0.5, 0.1, 0.0],
                w: [0.0; 3],
            },
        ],
    }
}

/// The scene of `in.collision`'s settings (k_n 1e4, k_t 5e3, γ_n 1000, γ_t 500, μ 0.45,
/// dt 1e-6, 1500 steps, no gravity, no walls) for the given spheres.
fn scene_of(case: &str, parts: &[Part]) -> Scene {
    let mut radii: Vec<f64> = parts.iter().map(|p| p.r).collect();
    radii.sort_by(f64::total_cmp);
    radii.dedup();
    let mut species = String::new();
    for (k, r) in radii.iter().enumerate() {
        species += &format!("[[species]]\nname = \"s{k}\"\nradius = {r:?}\ndensity = 2500.0\n\n");
    }
    let list = |f: &dyn Fn(&Part) -> String| parts.iter().map(f).collect::<Vec<_>>().join(", ");
    let names = list(&|p| format!("\"s{}\"", radii.iter().position(|r| *r == p.r).unwrap()));
    let xs = list(&|p| format!("{:?}", p.x));
    let vs = list(&|p| format!("{:?}", p.v));
    let ws = list(&|p| format!("{:?}", p.w));
    let text = format!(
        r#"[scene]
name = "liggghts-{case}"
dimension = 3
dt = 1.0e-6
t_end = 1.5e-3

[output]
every = 1.0e-5

{species}
[normal]
k_n = 1.0e4
gamma_n = 1000.0

[tangential]
k_t = 5.0e3
gamma_t = 500.0
mu = 0.45

[rotation]

[particles.explicit]
species = [{names}]
x = [{xs}]
v = [{vs}]
omega = [{ws}]
"#
    );
    Scene::from_toml(&text, case).unwrap()
}

fn vec_of(row: &std::collections::HashMap<String, f64>, a: &str, b: &str, c: &str) -> Vector {
    Vector::new(row[a], row[b], row[c])
}

/// Worst differences against LIGGGHTS over a run.
#[derive(Debug, Default)]
struct Worst {
    /// x, v, ω, f, τ of every particle at every dump.
    particle: [f64; 5],
    /// ξ and δ of every contact at every dump.
    spring: [f64; 2],
    /// |ΔF| of the `dump local` contact forces against the law at the full step.
    contact_force: f64,
    contact_frames: usize,
    contact_rows: usize,
}

/// What LIGGGHTS writes in a `dump local` row for the pair (a, b): it evaluates the contact
/// law again when it writes, with the full-step v and ω of the dump and the stored spring ξ
/// (not advanced again), where the step itself used the half-step velocities. The simulator's
/// own law, from its own snapshot, with dt = 0 does the same (the spring is only projected).
fn full_step_force(s: &Snapshot, a: u64, b: u64, xi_a: Vector) -> Vector {
    use granavg_sim::contact_law::{ContactInput, ContactLaw, CundallStrack, Hooke, Law, Spin};
    let p = &s.particles;
    let at = |id: u64| p.id.iter().position(|&i| i == id).unwrap();
    let (i, j) = (at(a), at(b));
    let (ri, rj) = (p.radius.get().unwrap()[i], p.radius.get().unwrap()[j]);
    let (mi, mj) = (p.mass.get().unwrap()[i], p.mass.get().unwrap()[j]);
    let del = p.position[i] - p.position[j];
    let r = del.norm();
    let c = ContactInput::<granavg_model::math::Dim3> {
        en: del / r,
        delta: ri + rj - r,
        vr: p.velocity.get().unwrap()[i] - p.velocity.get().unwrap()[j],
        wi: p.omega.get().unwrap()[i],
        wj: p.omega.get().unwrap()[j],
        ri,
        rj,
        meff: mi * mj / (mi + mj),
        reff: ri * rj / (ri + rj),
    };
    let law = Law {
        normal: Hooke {
            k_n: 1.0e4,
            gamma_n: 1000.0,
        },
        tangential: CundallStrack {
            k_t: 5.0e3,
            gamma_t: 500.0,
            mu: 0.45,
        },
        spin: Spin,
    };
    let mut xi = xi_a;
    law.eval(&c, &mut xi, 0.0).force
}

/// Runs the simulator along LIGGGHTS' dumps of `case` in `dir`.
fn compare_with(dir: &Path, case: &str, parts: &[Part]) -> Worst {
    let frames = read_dump(&dir.join(format!("particles.{case}")));
    let locals = read_local(&dir.join(format!("contacts.{case}")));
    let mut sim = Simulation::new(&scene_of(case, parts)).unwrap();
    let mut snap = Snapshot::default();
    let mut worst = Worst::default();
    for (step, rows) in &frames {
        sim.advance(step - sim.step());
        sim.snapshot(&mut snap);
        let p = &snap.particles;
        assert_eq!(p.id.len(), rows.len(), "{case} step {step}: particle count");
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(p.id[i], row["id"] as u64);
            let dx = (p.position[i] - vec_of(row, "x", "y", "z")).norm();
            let dv = (p.velocity.get().unwrap()[i] - vec_of(row, "vx", "vy", "vz")).norm();
            let dw = (p.omega.get().unwrap()[i] - vec_of(row, "omegax", "omegay", "omegaz")).norm();
            let df = (p.force.get().unwrap()[i] - vec_of(row, "fx", "fy", "fz")).norm();
            let dt = (p.torque.get().unwrap()[i] - vec_of(row, "tqx", "tqy", "tqz")).norm();
            for (k, d) in [dx, dv, dw, df, dt].into_iter().enumerate() {
                worst.particle[k] = worst.particle[k].max(d);
            }
        }
        // Every contact LIGGGHTS dumped, found by its pair of ids (either may be id1).
        let local = &locals.iter().find(|(s, _)| s == step).unwrap().1;
        let c = &snap.contacts;
        assert_eq!(local.len(), c.len(), "{case} step {step}: contact count");
        for row in local {
            let (a, b) = (row[12] as u64, row[13] as u64);
            let k = (0..c.len())
                .find(|&k| {
                    let j = match c.partner[k] {
                        granavg_model::Partner::Particle(j) => j,
                        granavg_model::Partner::Wall(_) => 0,
                    };
                    let i = c.id1[k];
                    (i, j) == (a, b) || (i, j) == (b, a)
                })
                .unwrap_or_else(|| panic!("{case} step {step}: no contact {a}-{b}"));
            let sign = if c.id1[k] == a { 1.0 } else { -1.0 };
            let xi = Vector::new(row[27], row[28], row[29]);
            let force = Vector::new(row[15], row[16], row[17]);
            worst.spring[0] = worst.spring[0].max((c.history.get().unwrap()[k] * sign - xi).norm());
            worst.spring[1] = worst.spring[1].max((c.overlap.get().unwrap()[k] - row[31]).abs());
            let recomputed = full_step_force(&snap, a, b, c.history.get().unwrap()[k] * sign);
            worst.contact_force = worst.contact_force.max((recomputed - force).norm());
            worst.contact_rows += 1;
        }
        worst.contact_frames += usize::from(!local.is_empty());
    }
    worst
}

// Stated tolerance: both integrate the same law in the same order; what differs is rounding
// (m_eff = 1/(1/m₁+1/m₂) here, m₁m₂/(m₁+m₂) there; sums of several contacts in another
// order), i.e. a few ulp that the 1500 steps carry along: 1e-12 m, 1e-9 m/s, 1e-7 1/s,
// 1e-8 N, 1e-10 N m; springs and overlaps 1e-15 m. The per-particle forces of `dump custom`
// are the sums of the contact forces of the step, so they check the simulator's contact
// forces (each of the cluster's outer spheres touches only the middle one: its force is that
// contact's force).
const TOL: [f64; 5] = [1e-12, 1e-9, 1e-7, 1e-8, 1e-10];

fn assert_within(case: &str, w: &Worst, min_frames: usize) {
    eprintln!("{case}: worst |Δ| against LIGGGHTS: {w:?}");
    assert!(
        w.contact_frames >= min_frames,
        "{case}: only {} contact frames",
        w.contact_frames
    );
    for (d, tol) in w.particle.iter().zip(TOL) {
        assert!(
            *d < tol,
            "{case}: worst differences x v ω f τ = {:?}",
            w.particle
        );
    }
    assert!(
        w.spring[0] < 1e-15 && w.spring[1] < 1e-15,
        "{case}: ξ, δ differ by {:?}",
        w.spring
    );
    assert!(
        w.contact_force < 1e-9,
        "{case}: dump local contact force differs by {} N",
        w.contact_force
    );
}

#[test]
fn two_sphere_collisions_follow_liggghts() {
    let dir = fixture_dir();
    if !dir.join("particles.headon").is_file() {
        eprintln!("skipped: fixtures/liggghts/collision is not there");
        return;
    }
    for case in ["headon", "oblique"] {
        let w = compare_with(&dir, case, &fixture_parts(case));
        assert_within(case, &w, 50);
    }
}

/// Four spheres of two sizes meeting at once, with friction and spin: contacts of one
/// particle summed together, sticking and sliding, several contacts at a time.
fn cluster_parts() -> Vec<Part> {
    vec![
        Part {
            r: 0.005,
            x: [0.0, 0.0, 0.0],
            v: [0.0; 3],
            w: [0.0; 3],
        },
        Part {
            r: 0.005,
            x: [-0.01008, 0.0005, 0.0],
            v: [0.4, 0.0, 0.0],
            w: [0.0, 0.0, 20.0],
        },
        Part {
            r: 0.006,
            x: [0.0008, 0.01108, 0.0006],
            v: [0.0, -0.35, 0.0],
            w: [5.0, 0.0, 0.0],
        },
        Part {
            r: 0.005,
            x: [0.0101, -0.0012, -0.0004],
            v: [-0.3, 0.05, 0.0],
            w: [0.0; 3],
        },
    ]
}

/// LIGGGHTS' data file for the spheres (diameter, density 2500, position; velocities).
fn data_file(parts: &[Part]) -> String {
    let mut s = format!(
        "LIGGGHTS data file written by granavg's tests\n\n{} atoms\n1 atom types\n\n-0.05 0.05 xlo xhi\n-0.05 0.05 ylo yhi\n-0.05 0.05 zlo zhi\n\nAtoms\n\n",
        parts.len()
    );
    for (k, p) in parts.iter().enumerate() {
        s += &format!(
            "{} 1 {:?} 2500 {:?} {:?} {:?}\n",
            k + 1,
            2.0 * p.r,
            p.x[0],
            p.x[1],
            p.x[2]
        );
    }
    s += "\nVelocities\n\n";
    for (k, p) in parts.iter().enumerate() {
        s += &format!(
            "{} {:?} {:?} {:?} {:?} {:?} {:?}\n",
            k + 1,
            p.v[0],
            p.v[1],
            p.v[2],
            p.w[0],
            p.w[1],
            p.w[2]
        );
    }
    s
}

#[test]
fn live_liggghts_runs_match_the_simulator() {
    let Some(liggghts) = crate::support::engine(&["liggghts"]) else {
        return;
    };
    let dir = crate::support::tempdir("sim-liggghts-live");
    std::fs::copy(fixture_dir().join("in.collision"), dir.join("in.collision")).unwrap();
    let cases = [
        ("headon", fixture_parts("headon")),
        ("oblique", fixture_parts("oblique")),
        ("cluster", cluster_parts()),
    ];
    for (case, parts) in &cases {
        std::fs::write(dir.join(format!("data.{case}")), data_file(parts)).unwrap();
        let out = std::process::Command::new(&liggghts)
            .current_dir(&dir)
            .args([
                "-var",
                "case",
                case,
                "-in",
                "in.collision",
                "-echo",
                "none",
                "-log",
                &format!("log.{case}"),
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "liggghts {case}: {}",
            String::from_utf8_lossy(&out.stdout)
                .lines()
                .rev()
                .take(5)
                .collect::<Vec<_>>()
                .join(" | ")
        );
        let w = compare_with(&dir, case, parts);
        assert_within(case, &w, 50);
        // The cluster's spheres really meet several at a time.
        if *case == "cluster" {
            assert!(w.contact_rows > 2 * w.contact_frames, "{case}: {w:?}");
        }
    }
}

/// The particle rows of a `dump custom` file's one snapshot, by id: column name → value.
fn rows_by_id(
    path: &Path,
) -> std::collections::BTreeMap<u64, std::collections::HashMap<String, f64>> {
    let frames = read_dump(path);
    assert_eq!(frames.len(), 1, "{}", path.display());
    frames[0]
        .1
        .iter()
        .map(|r| (r["id"] as u64, r.clone()))
        .collect()
}

/// What `simulate` writes is what LIGGGHTS 3.8 reads: its `read_dump` takes the particle
/// dump (it stopped the run without a message while the dumps began with LAMMPS'
/// `ITEM: TIME`, acceptance probe 14), the input-script fragment runs as it is (its wall
/// compute without a wall fix stopped it too), and every value read back, written again by
/// LIGGGHTS at 17 digits, is the simulator's to the bit.
#[test]
fn liggghts_reads_the_simulators_dumps_and_runs_its_fragment() {
    let Some(liggghts) = crate::support::engine(&["liggghts"]) else {
        return;
    };
    let dir = crate::support::tempdir("sim-liggghts-read-dump");
    let run = dir.join("run");
    let o = crate::support::run(&[
        "simulate",
        "lattice-fcc-3d",
        "--steps",
        "3",
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dump = std::fs::read_to_string(run.join("dump.3")).unwrap();
    assert!(dump.starts_with("ITEM: TIMESTEP\n3\n"), "{}", &dump[..40]);
    assert!(
        !run.join("walls.3").exists(),
        "walls files for a scene without walls"
    );
    let fragment = std::fs::read_to_string(run.join("in.granavg")).unwrap();
    assert!(!fragment.contains("wall/gran/local"), "{fragment}");
    std::fs::write(
        dir.join("in.read"),
        "atom_style granular\natom_modify map array\nboundary p p p\nnewton off\n\
         communicate single vel yes\nunits si\nregion b block 0 1 0 1 0 1 units box\n\
         create_box 1 b\nneighbor 0.001 bin\n\
         fix m all property/global youngsModulus peratomtype 5e6\n\
         fix p all property/global poissonsRatio peratomtype 0.3\n\
         fix c all property/global coefficientRestitution peratomtypepair 1 0.9\n\
         fix f all property/global coefficientFriction peratomtypepair 1 0.4\n\
         pair_style gran model hertz tangential history\npair_coeff * *\n\
         include run/in.granavg\nfix integr all nve/sphere\n\
         read_dump run/dump.3 3 x y z vx vy vz radius box yes add yes\n\
         set group all density 2500\n\
         dump back all custom 1 back.dump id x y z vx vy vz radius\n\
         dump_modify back format \"%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\"\nrun 0\n",
    )
    .unwrap();
    let out = std::process::Command::new(&liggghts)
        .current_dir(&dir)
        .args(["-in", "in.read", "-echo", "none", "-log", "log.read"])
        .output()
        .unwrap();
    let log = std::fs::read_to_string(dir.join("log.read")).unwrap_or_default();
    assert!(
        out.status.success(),
        "liggghts: {}",
        log.lines().rev().take(5).collect::<Vec<_>>().join(" | ")
    );
    assert!(log.contains("256 atoms added"), "{log}");
    let ours = rows_by_id(&run.join("dump.3"));
    let back = rows_by_id(&dir.join("back.dump"));
    assert_eq!(ours.len(), 256);
    assert_eq!(back.len(), ours.len());
    for (id, b) in &back {
        let a = &ours[id];
        // Image flags are 0 after 3 steps at rest: LIGGGHTS' wrapped x is the unwrapped xu.
        assert_eq!(a["ix"] + a["iy"] + a["iz"], 0.0);
        for (theirs, mine) in [
            ("x", "xu"),
            ("y", "yu"),
            ("z", "zu"),
            ("vx", "vx"),
            ("vy", "vy"),
            ("vz", "vz"),
            ("radius", "radius"),
        ] {
            assert_eq!(b[theirs].to_bits(), a[mine].to_bits(), "id {id} {theirs}");
        }
    }
}
