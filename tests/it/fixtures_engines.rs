//! The engine fixtures under `fixtures/` are self-consistent with the engines' own numbers.
//!
//! Each test re-derives an engine number (pressure tensor, contact count, forces) from the dumped
//! text with a small independent calculation written here (plain string splitting, no granavg
//! code), and compares it with what the engine printed in `expected.json` or in its dumps. This
//! proves the fixtures right and pins the conventions the readers and the averaging rely on:
//! over a whole periodic box, granavg's σ_ab (force index first) is the engine's P_ba.

use std::io::Read;
use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::support::{nums, repo};

const EPS: f64 = f64::EPSILON;

fn fixture(rel: &str) -> PathBuf {
    repo().join("fixtures").join(rel)
}

/// One snapshot of a LAMMPS/LIGGGHTS text dump (`dump custom` or `dump local`).
struct Snap {
    timestep: u64,
    /// The BOX BOUNDS lines as written: (lo_bound, hi_bound, tilt) per axis, tilt 0 if orthogonal.
    bounds: [[f64; 3]; 3],
    triclinic: bool,
    columns: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Snap {
    /// Box lower corner, edge lengths and tilts (xy, xz, yz) from the bounding-box form.
    fn cell(&self) -> ([f64; 3], [f64; 3], [f64; 3]) {
        let [bx, by, bz] = self.bounds;
        let (xy, xz, yz) = (bx[2], by[2], bz[2]);
        let xlo = bx[0] - 0f64.min(xy).min(xz).min(xy + xz);
        let xhi = bx[1] - 0f64.max(xy).max(xz).max(xy + xz);
        let ylo = by[0] - 0f64.min(yz);
        let yhi = by[1] - 0f64.max(yz);
        (
            [xlo, ylo, bz[0]],
            [xhi - xlo, yhi - ylo, bz[1] - bz[0]],
            [xy, xz, yz],
        )
    }

    fn volume(&self) -> f64 {
        let (_, l, _) = self.cell();
        l[0] * l[1] * l[2]
    }

    /// Minimum image of a separation in this (possibly triclinic) periodic cell.
    fn min_image(&self, mut d: [f64; 3]) -> [f64; 3] {
        let (_, l, [xy, xz, yz]) = self.cell();
        let sz = (d[2] / l[2]).round();
        d[0] -= sz * xz;
        d[1] -= sz * yz;
        d[2] -= sz * l[2];
        let sy = (d[1] / l[1]).round();
        d[0] -= sy * xy;
        d[1] -= sy * l[1];
        d[0] -= (d[0] / l[0]).round() * l[0];
        d
    }

    fn col(&self, name: &str) -> usize {
        self.columns
            .iter()
            .position(|c| c == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.columns))
    }
}

fn read_text(path: &Path) -> String {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if path.extension().is_some_and(|e| e == "gz") {
        let mut s = String::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_string(&mut s)
            .unwrap();
        s
    } else {
        String::from_utf8(bytes).unwrap()
    }
}

fn parse_dump(path: &Path) -> Vec<Snap> {
    let text = read_text(path);
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        assert_eq!(lines[i], "ITEM: TIMESTEP", "{}:{}", path.display(), i + 1);
        let timestep = lines[i + 1].trim().parse().unwrap();
        assert!(lines[i + 2].starts_with("ITEM: NUMBER OF"));
        let n: usize = lines[i + 3].trim().parse().unwrap();
        assert!(lines[i + 4].starts_with("ITEM: BOX BOUNDS"));
        let triclinic = lines[i + 4].contains("xy");
        let mut bounds = [[0.0; 3]; 3];
        for (k, b) in bounds.iter_mut().enumerate() {
            for (j, v) in lines[i + 5 + k].split_whitespace().enumerate() {
                b[j] = v.parse().unwrap();
            }
        }
        let columns = lines[i + 8]
            .split_whitespace()
            .skip(2)
            .map(str::to_string)
            .collect::<Vec<_>>();
        let rows = lines[i + 9..i + 9 + n]
            .iter()
            .map(|l| {
                let r: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
                assert_eq!(r.len(), columns.len(), "{}: short row {l}", path.display());
                r
            })
            .collect();
        out.push(Snap {
            timestep,
            bounds,
            triclinic,
            columns,
            rows,
        });
        i += 9 + n;
    }
    out
}

fn expected(dir: &str) -> Value {
    let p = fixture(dir).join("expected.json");
    serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap()
}

const COMPONENTS: [(&str, usize, usize); 6] = [
    ("pxx", 0, 0),
    ("pyy", 1, 1),
    ("pzz", 2, 2),
    ("pxy", 0, 1),
    ("pxz", 0, 2),
    ("pyz", 1, 2),
];

/// Whole-box virial W_ab = (1/V) Σ d_a F_b from per-contact separations d = x1 − x2 and forces
/// F on particle 1, with the bound on its rounding error: a sum of n products carries at most
/// about n·ε·Σ|terms| (the engine summed the same terms in another order).
fn virial(contacts: &[([f64; 3], [f64; 3])], volume: f64) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
    let mut w = [[0.0; 3]; 3];
    let mut abs = [[0.0; 3]; 3];
    for (d, f) in contacts {
        for a in 0..3 {
            for b in 0..3 {
                w[a][b] += d[a] * f[b] / volume;
                abs[a][b] += (d[a] * f[b] / volume).abs();
            }
        }
    }
    let n = contacts.len() as f64;
    let tol = abs.map(|r| r.map(|s| 2.0 * (n + 4.0) * EPS * s));
    (w, tol)
}

/// Asserts the engine's printed `pressure_tensor` equals the virial of the contact rows, and that
/// the other half of the non-symmetric virial differs (so the index order is really pinned).
fn assert_virial_is_engine_pressure(snap_json: &Value, w: [[f64; 3]; 3], tol: [[f64; 3]; 3]) {
    let p = &snap_json["pressure_tensor"];
    let mut asymmetric = false;
    for (name, a, b) in COMPONENTS {
        let engine = p[name].as_f64().unwrap();
        // printed with 17 significant digits: the text itself is exact to 1 ulp
        let t = tol[a][b] + 2.0 * EPS * engine.abs();
        assert!(
            (w[a][b] - engine).abs() <= t,
            "timestep {}: {name} engine {engine} vs Σ d_a F_b / V = {} (tol {t})",
            snap_json["timestep"],
            w[a][b]
        );
        if a != b && (w[b][a] - engine).abs() > 1e3 * t {
            asymmetric = true;
        }
    }
    assert!(
        asymmetric,
        "the virial came out symmetric: the test could not tell P_ab from P_ba"
    );
}

fn snapshots(v: &Value) -> &Vec<Value> {
    v["snapshots"].as_array().unwrap()
}

// ---------------------------------------------------------------- LIGGGHTS

/// LIGGGHTS pair/gran/local with all 11 keywords: d = minimum image of pos1 − pos2 (cols 1–6),
/// F = force (cols 16–18).
fn liggghts_contacts(s: &Snap) -> Vec<([f64; 3], [f64; 3])> {
    assert_eq!(s.columns.len(), 35);
    s.rows
        .iter()
        .map(|r| {
            let d = s.min_image([r[0] - r[3], r[1] - r[4], r[2] - r[5]]);
            (d, [r[15], r[16], r[17]])
        })
        .collect()
}

fn check_liggghts_periodic3d(contacts: &str, particles: &str, expect_steps: &[u64]) {
    let e = expected("liggghts/periodic3d");
    let cs = parse_dump(&fixture(&format!("liggghts/periodic3d/{contacts}")));
    let ps = parse_dump(&fixture(&format!("liggghts/periodic3d/{particles}")));
    let steps: Vec<u64> = cs.iter().map(|s| s.timestep).collect();
    assert_eq!(steps, expect_steps);
    for (c, p) in cs.iter().zip(&ps) {
        let sj = snapshots(&e)
            .iter()
            .find(|s| s["timestep"] == c.timestep)
            .unwrap();
        assert_eq!(p.timestep, c.timestep);
        assert_eq!(p.rows.len() as u64, sj["n_atoms"].as_u64().unwrap());
        assert_eq!(c.rows.len() as u64, sj["n_contacts"].as_u64().unwrap());
        let vol = sj["volume"].as_f64().unwrap();
        assert!((c.volume() - vol).abs() <= 4.0 * EPS * vol);
        let (w, tol) = virial(&liggghts_contacts(c), vol);
        assert_virial_is_engine_pressure(sj, w, tol);
    }
}

#[test]
fn liggghts_periodic3d_virial_of_contacts_is_engine_pressure() {
    check_liggghts_periodic3d("dump.contacts", "dump.particles", &[200, 1000, 2600]);
}

#[test]
fn liggghts_periodic3d_gz_copy_is_the_same_data() {
    check_liggghts_periodic3d(
        "gz/dump.contacts.gz",
        "gz/dump.particles.gz",
        &[200, 1000, 2600],
    );
}

#[test]
fn liggghts_periodic3d_multi_files_hold_the_same_snapshots() {
    let single = parse_dump(&fixture("liggghts/periodic3d/dump.contacts"));
    for step in [200u64, 1000] {
        let path = fixture(&format!("liggghts/periodic3d/multi/contacts.{step}"));
        let m = parse_dump(&path);
        assert_eq!(m.len(), 1);
        assert_eq!(m[0].timestep, step, "{}", path.display());
        let s = single.iter().find(|s| s.timestep == step).unwrap();
        assert_eq!(m[0].rows, s.rows);
        let p = parse_dump(&fixture(&format!(
            "liggghts/periodic3d/multi/particles.{step}"
        )));
        assert_eq!(p[0].timestep, step);
    }
    // the name order of the multi-file variant is not the timestep order
    let mut names: Vec<String> = std::fs::read_dir(fixture("liggghts/periodic3d/multi"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("contacts."))
        .collect();
    names.sort();
    assert_eq!(names, ["contacts.1000", "contacts.200"]);
}

#[test]
fn liggghts_periodic3d_particle_forces_are_the_sum_of_the_contact_rows() {
    // f_p = Σ_c (+F on id1, −F on id2) − γ v_half, with v_half = v − (dt/2) f/m: fix viscous acts
    // during the step on the half-step velocity; dump custom writes the full-step one.
    let e = expected("liggghts/periodic3d");
    let gamma = e["model"]["viscous_gamma"].as_f64().unwrap();
    let dt = e["model"]["dt"].as_f64().unwrap();
    let cs = parse_dump(&fixture("liggghts/periodic3d/dump.contacts"));
    let ps = parse_dump(&fixture("liggghts/periodic3d/dump.particles"));
    for (c, p) in cs.iter().zip(&ps) {
        let (id, vx, fx, m) = (p.col("id"), p.col("vx"), p.col("fx"), p.col("mass"));
        let mut sum = std::collections::HashMap::new();
        let mut scale = std::collections::HashMap::new();
        for r in &c.rows {
            for (pid, sign) in [(r[12] as i64, 1.0), (r[13] as i64, -1.0)] {
                let e: &mut [f64; 3] = sum.entry(pid).or_default();
                let s: &mut f64 = scale.entry(pid).or_default();
                for k in 0..3 {
                    e[k] += sign * r[15 + k];
                    *s += r[15 + k].abs();
                }
            }
        }
        for r in &p.rows {
            let pid = r[id] as i64;
            let f = sum.get(&pid).copied().unwrap_or_default();
            for k in 0..3 {
                let vhalf = r[vx + k] - 0.5 * dt * r[fx + k] / r[m];
                let want = f[k] - gamma * vhalf;
                let tol = 64.0 * EPS * scale.get(&pid).copied().unwrap_or(0.0);
                assert!(
                    (want - r[fx + k]).abs() <= tol,
                    "timestep {} atom {pid} f{k}: dump {} vs contacts {want}",
                    p.timestep,
                    r[fx + k]
                );
            }
        }
    }
}

#[test]
fn liggghts_periodic3d_total_minus_virial_is_the_kinetic_tensor() {
    let e = expected("liggghts/periodic3d");
    let ps = parse_dump(&fixture("liggghts/periodic3d/dump.particles"));
    for p in &ps {
        let sj = snapshots(&e)
            .iter()
            .find(|s| s["timestep"] == p.timestep)
            .unwrap();
        let vol = sj["volume"].as_f64().unwrap();
        let (vx, m) = (p.col("vx"), p.col("mass"));
        for (name, a, b) in COMPONENTS {
            let k: f64 = p
                .rows
                .iter()
                .map(|r| r[m] * r[vx + a] * r[vx + b] / vol)
                .sum();
            let total = sj["pressure_tensor_total"][name].as_f64().unwrap();
            let vir = sj["pressure_tensor"][name].as_f64().unwrap();
            // the difference of two printed 17-digit numbers: its error is that of the larger one
            let tol = 4.0 * EPS * total.abs().max(vir.abs()) + 1e-9 * k.abs();
            assert!(
                ((total - vir) - k).abs() <= tol,
                "timestep {} {name}: total − virial = {} vs Σ m v v / V = {k}",
                p.timestep,
                total - vir
            );
        }
    }
}

#[test]
fn liggghts_columns_mean_what_columns_md_says() {
    // fixtures/liggghts/COLUMNS.md, checked on its own scene (k_t = 5000 N/m, no damping).
    let kt = 5000.0;
    let cs = parse_dump(&fixture("liggghts/columns/pair.all"));
    let ps = parse_dump(&fixture("liggghts/columns/dump.particles"));
    let (c, p) = (&cs[1], &ps[1]);
    assert_eq!((c.timestep, p.timestep), (5, 5));
    let atom = |pid: f64| p.rows.iter().find(|r| r[0] == pid).unwrap();
    let mut periodic_seen = false;
    for r in &c.rows {
        let (a1, a2) = (atom(r[12]), atom(r[13]));
        let (r1, r2) = (a1[17], a2[17]);
        let d = c.min_image([a2[2] - a1[2], a2[3] - a1[3], a2[4] - a1[4]]);
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let tight = |x: f64, y: f64, what: &str| {
            assert!(
                (x - y).abs() <= 1e-14 * y.abs().max(1e-3),
                "{what}: {x} vs {y}"
            )
        };
        // pos: both wrapped into the box, particle 1 first
        for k in 0..3 {
            tight(r[k], a1[2 + k], "pos1");
            tight(r[3 + k], a2[2 + k].rem_euclid(1.0), "pos2 (wrapped)");
        }
        // vel, force = the atom's own (one contact each here), fn + ft = force
        for k in 0..3 {
            tight(r[6 + k], a1[5 + k], "vel1");
            tight(r[15 + k], a1[8 + k], "force on particle 1");
            tight(r[18 + k] + r[21 + k], r[15 + k], "fn + ft");
            // ft = force − fn loses the digits of the normal force: compare on its scale
            let fscale = r[15].abs().max(r[16].abs()).max(r[17].abs());
            assert!(
                (kt * r[27 + k] + r[21 + k]).abs() <= 1e-14 * fscale,
                "ft = −k_t history"
            );
            tight(r[24 + k], a1[14 + k], "torque on particle 1");
        }
        tight(r[31], r1 + r2 - dist, "delta");
        let area = -std::f64::consts::FRAC_PI_4
            * (dist - r1 - r2)
            * (dist + r1 - r2)
            * (dist - r1 + r2)
            * (dist + r1 + r2)
            / (dist * dist);
        tight(r[30], area, "contactArea");
        for k in 0..3 {
            tight(r[32 + k], a1[2 + k] + d[k] * r1 / (r1 + r2), "contactPoint");
        }
        if r[14] == 1.0 {
            periodic_seen = true;
            assert!(r[12] > r[13], "periodic pair: id1 is the larger id");
            assert!(r[32] > 1.0, "the contact point is not wrapped");
        }
    }
    assert!(periodic_seen);
    // walls: contact point first, then the particle; mesh index, triangle, particle id
    let ws = parse_dump(&fixture("liggghts/columns/wall.all"));
    for r in &ws[1].rows {
        let a = atom(r[14]);
        for k in 0..3 {
            assert_eq!(r[3 + k], a[2 + k]);
            assert_eq!(r[15 + k], a[8 + k], "wall force on the particle");
            let fscale = r[15].abs().max(r[16].abs()).max(r[17].abs());
            assert!((r[21 + k] + kt * r[27 + k]).abs() <= 1e-14 * fscale);
            assert_eq!(r[32 + k], 0.0, "wall contactPoint is never filled");
        }
        let wall_z = if r[12] == 0.0 { 0.99 } else { 0.0 };
        assert_eq!(r[2], wall_z, "contact point lies on the mesh");
        assert!((r[31] - (a[17] - (a[4] - wall_z).abs())).abs() <= 1e-15);
    }
}

// ---------------------------------------------------------------- LAMMPS

/// LAMMPS `patom1 patom2 dist fx fy fz p1..p12`: F = (fx,fy,fz) + (p1,p2,p3), d = p10..p12.
fn lammps_contacts(s: &Snap) -> Vec<([f64; 3], [f64; 3])> {
    assert_eq!(s.columns.len(), 18);
    s.rows
        .iter()
        .map(|r| {
            (
                [r[15], r[16], r[17]],
                [r[3] + r[6], r[4] + r[7], r[5] + r[8]],
            )
        })
        .collect()
}

fn check_lammps(dir: &str, triclinic: bool) {
    let e = expected(dir);
    let mu = e["model"]["friction"].as_f64().unwrap();
    let cs = parse_dump(&fixture(&format!("{dir}/dump.contacts")));
    let ps = parse_dump(&fixture(&format!("{dir}/dump.particles")));
    assert_eq!(cs.len(), 3);
    for (c, p) in cs.iter().zip(&ps) {
        assert_eq!(p.triclinic, triclinic);
        let sj = snapshots(&e)
            .iter()
            .find(|s| s["timestep"] == c.timestep)
            .unwrap();
        assert_eq!(p.rows.len() as u64, sj["n_atoms"].as_u64().unwrap());
        assert_eq!(c.rows.len() as u64, sj["n_contacts"].as_u64().unwrap());
        let vol = sj["volume"].as_f64().unwrap();
        assert!((p.volume() - vol).abs() <= 8.0 * EPS * vol, "{dir} volume");
        let (w, tol) = virial(&lammps_contacts(c), vol);
        assert_virial_is_engine_pressure(sj, w, tol);
        // p10..p12 is the minimum image of x1 − x2, and every row touches (cutoff radius)
        let (id, x, rad) = (p.col("id"), p.col("x"), p.col("radius"));
        let atom = |pid: f64| p.rows.iter().find(|r| r[id] == pid).unwrap();
        for r in &c.rows {
            let (a1, a2) = (atom(r[0]), atom(r[1]));
            let d = p.min_image([a1[x] - a2[x], a1[x + 1] - a2[x + 1], a1[x + 2] - a2[x + 2]]);
            for k in 0..3 {
                assert!(
                    (d[k] - r[15 + k]).abs() <= 8.0 * EPS * 1e-2,
                    "{dir} branch {k}"
                );
            }
            assert!(r[2] < a1[rad] + a2[rad]);
            // fx fy fz is the normal part only: parallel to d
            let n = r[2];
            let fn_dot = (r[3] * d[0] + r[4] * d[1] + r[5] * d[2]) / n;
            let ft_dot = (r[6] * d[0] + r[7] * d[1] + r[8] * d[2]) / n;
            assert!(fn_dot > 0.0, "normal force is repulsive along x1 − x2");
            // LAMMPS re-projects the tangential spring onto the contact plane only when its normal
            // part exceeds EPSILON·μ|F_n| (EPSILON = 1e-10 in pair_granular), so p1..p3 is
            // tangential to that bound, not to rounding
            assert!(
                ft_dot.abs() <= 1e-10 * mu * fn_dot * (1.0 + 1e-9),
                "p1..p3 is tangential"
            );
        }
    }
}

#[test]
fn lammps_periodic3d_virial_of_contacts_is_engine_pressure() {
    check_lammps("lammps/periodic3d", false);
}

#[test]
fn lammps_triclinic_virial_of_contacts_is_engine_pressure() {
    check_lammps("lammps/triclinic", true);
}

// ---------------------------------------------------------------- LIGGGHTS 2D with walls

#[test]
fn liggghts_wall2d_pair_virial_wall_forces_and_force_balance() {
    let e = expected("liggghts/wall2d");
    let gamma = e["model"]["viscous_gamma"].as_f64().unwrap();
    let dt = e["model"]["dt"].as_f64().unwrap();
    let g = nums(&e["model"]["gravity"]);
    let cs = parse_dump(&fixture("liggghts/wall2d/dump.contacts"));
    let ws = parse_dump(&fixture("liggghts/wall2d/dump.walls"));
    let ps = parse_dump(&fixture("liggghts/wall2d/dump.particles"));
    assert_eq!(cs.len(), 2);
    for ((c, w), p) in cs.iter().zip(&ws).zip(&ps) {
        let sj = snapshots(&e)
            .iter()
            .find(|s| s["timestep"] == c.timestep)
            .unwrap();
        assert_eq!(c.rows.len() as u64, sj["n_contacts"].as_u64().unwrap());
        // 2D: the pressure "volume" is the area Lx·Ly
        let (_, l, _) = c.cell();
        let area = sj["volume"].as_f64().unwrap();
        assert!((l[0] * l[1] - area).abs() <= 4.0 * EPS * area);
        let (wv, tol) = virial(&liggghts_contacts(c), area);
        // in 2D the z components are 0 on both sides; only xx, yy, xy carry information
        assert_virial_is_engine_pressure(sj, wv, tol);
        // walls: the rows' forces are on the particles; the mesh feels minus their sum
        let bottom = nums(&sj["wall_force_bottom"]);
        for k in 0..3 {
            let sum: f64 = w.rows.iter().map(|r| r[15 + k]).sum();
            let scale: f64 = w.rows.iter().map(|r| r[15 + k].abs()).sum();
            assert!(
                (sum + bottom[k]).abs() <= 4.0 * w.rows.len() as f64 * EPS * scale,
                "wall force {k}: rows {sum} vs mesh {}",
                bottom[k]
            );
        }
        assert!(
            w.rows.iter().all(|r| r[12] == 0.0),
            "only the bottom mesh is touched"
        );
        // every disk: f = Σ pair + Σ wall + m g − γ v_half, and a true 2D state
        let (id, vx, fx, m, z) = (
            p.col("id"),
            p.col("vx"),
            p.col("fx"),
            p.col("mass"),
            p.col("z"),
        );
        let mut sum = std::collections::HashMap::<i64, [f64; 3]>::new();
        for r in &c.rows {
            for (pid, sign) in [(r[12] as i64, 1.0), (r[13] as i64, -1.0)] {
                let e = sum.entry(pid).or_default();
                for k in 0..3 {
                    e[k] += sign * r[15 + k];
                }
            }
        }
        for r in &w.rows {
            let e = sum.entry(r[14] as i64).or_default();
            for k in 0..3 {
                e[k] += r[15 + k];
            }
        }
        for r in &p.rows {
            assert_eq!(r[z], 0.0);
            let f = sum.get(&(r[id] as i64)).copied().unwrap_or_default();
            for k in 0..3 {
                let vhalf = r[vx + k] - 0.5 * dt * r[fx + k] / r[m];
                let want = f[k] + r[m] * g[k] - gamma * vhalf;
                assert!(
                    (want - r[fx + k]).abs() <= 1e-12,
                    "timestep {} atom {} f{k}: {} vs {want}",
                    p.timestep,
                    r[id],
                    r[fx + k]
                );
            }
        }
    }
}

// ---------------------------------------------------------------- LIGGGHTS collisions

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The contact law of LIGGGHTS 3.8.0 `hooke/stiffness tangential history` as written in
/// fixtures/liggghts/collision/README.md: force and torque on particle i.
struct Hooke {
    kn: f64,
    kt: f64,
    gamman: f64,
    gammat: f64,
    mu: f64,
}

struct Body {
    x: [f64; 3],
    v: [f64; 3],
    w: [f64; 3],
    r: f64,
    m: f64,
}

impl Hooke {
    fn on_i(&self, i: &Body, j: &Body, xi: [f64; 3]) -> ([f64; 3], [f64; 3]) {
        let d = [i.x[0] - j.x[0], i.x[1] - j.x[1], i.x[2] - j.x[2]];
        let dist = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let n = d.map(|c| c / dist);
        let delta = i.r + j.r - dist;
        let meff = i.m * j.m / (i.m + j.m);
        let vr = [0, 1, 2].map(|k| i.v[k] - j.v[k]);
        let vn = vr[0] * n[0] + vr[1] * n[1] + vr[2] * n[2];
        let (ci, cj) = (i.r - 0.5 * delta, j.r - 0.5 * delta);
        let wsum = [0, 1, 2].map(|k| ci * i.w[k] + cj * j.w[k]);
        let wxn = cross(wsum, n);
        let vtr = [0, 1, 2].map(|k| vr[k] - vn * n[k] - wxn[k]);
        let fnorm = self.kn * delta - meff * self.gamman * vn;
        let mut ft = xi.map(|h| -self.kt * h);
        let shear = self.kt * (xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]).sqrt();
        let limit = self.mu * fnorm.abs();
        // at the limit the stored history was rescaled to exactly μ|F_n| in the step: a tie
        if shear > limit * (1.0 - 1e-12) {
            ft = ft.map(|f| f * limit / shear);
        } else {
            for k in 0..3 {
                ft[k] -= meff * self.gammat * vtr[k];
            }
        }
        let f = [0, 1, 2].map(|k| fnorm * n[k] + ft[k]);
        let t = cross(n, ft).map(|c| -ci * c);
        (f, t)
    }
}

#[test]
fn liggghts_collisions_follow_the_documented_contact_law() {
    let e = expected("liggghts/collision");
    let m = &e["model"];
    let law = Hooke {
        kn: m["kn"].as_f64().unwrap(),
        kt: m["kt"].as_f64().unwrap(),
        gamman: m["gamman"].as_f64().unwrap(),
        gammat: m["gammat"].as_f64().unwrap(),
        mu: m["friction"].as_f64().unwrap(),
    };
    let dt = m["dt"].as_f64().unwrap();
    for case in ["headon", "oblique"] {
        let ps = parse_dump(&fixture(&format!("liggghts/collision/particles.{case}")));
        let cs = parse_dump(&fixture(&format!("liggghts/collision/contacts.{case}")));
        let mut rows = 0;
        let mut local_differs = 0.0f64;
        for (p, c) in ps.iter().zip(&cs) {
            assert_eq!(p.timestep, c.timestep);
            let body = |pid: f64, half: bool| {
                let q = p.rows.iter().find(|q| q[0] == pid).unwrap();
                let (r, mass) = (q[17], q[18]);
                let inertia = 0.4 * mass * r * r;
                let hv = if half { 0.5 * dt } else { 0.0 };
                Body {
                    x: [q[2], q[3], q[4]],
                    v: [0, 1, 2].map(|k| q[5 + k] - hv * q[8 + k] / mass),
                    w: [0, 1, 2].map(|k| q[11 + k] - hv * q[14 + k] / inertia),
                    r,
                    m: mass,
                }
            };
            for r in &c.rows {
                rows += 1;
                let xi = [r[27], r[28], r[29]];
                // the dump local row: the law with the full-step velocities
                let (f, t) = law.on_i(&body(r[12], false), &body(r[13], false), xi);
                // dump custom of particle i (its only contact): the law with half-step velocities
                let (fs, ts) = law.on_i(&body(r[12], true), &body(r[13], true), xi);
                let pi = p.rows.iter().find(|q| q[0] == r[12]).unwrap();
                for k in 0..3 {
                    assert!(
                        (f[k] - r[15 + k]).abs() <= 1e-15,
                        "{case} {}: F",
                        c.timestep
                    );
                    assert!(
                        (t[k] - r[24 + k]).abs() <= 1e-17,
                        "{case} {}: torque",
                        c.timestep
                    );
                    assert!(
                        (fs[k] - pi[8 + k]).abs() <= 1e-15,
                        "{case} {}: f",
                        c.timestep
                    );
                    assert!(
                        (ts[k] - pi[14 + k]).abs() <= 1e-17,
                        "{case} {}: tq",
                        c.timestep
                    );
                    local_differs = local_differs.max((r[15 + k] - pi[8 + k]).abs());
                }
            }
        }
        assert!(rows > 50, "{case}: the collision lasts {rows} dumped steps");
        // with damping the two dumps really differ: the half-step distinction is needed
        assert!(local_differs > 1e-6, "{case}: {local_differs}");
    }
    // head-on restitution against the linear spring-dashpot: e = exp(−πη/√(k_n/m_eff − η²)),
    // η = γ_n/2; contact onset and end fall between steps, an error of order η·dt
    let ps = parse_dump(&fixture("liggghts/collision/particles.headon"));
    let (first, last) = (&ps[0].rows, &ps[ps.len() - 1].rows);
    let e_measured = (last[1][5] - last[0][5]) / (first[0][5] - first[1][5]);
    let meff = first[0][18] * first[1][18] / (first[0][18] + first[1][18]);
    let eta = 0.5 * law.gamman;
    let e_exact = (-std::f64::consts::PI * eta / (law.kn / meff - eta * eta).sqrt()).exp();
    assert!(
        (e_measured - e_exact).abs() <= 2.0 * eta * dt,
        "restitution {e_measured} vs {e_exact}"
    );
}
