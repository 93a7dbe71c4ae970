//! Per-cell fields against the engines' own per-cell numbers: LAMMPS' `compute stress/atom`,
//! `ke/atom`, masses and momenta summed per `compute chunk/atom` bin by `fix ave/chunk`
//! (`fixtures/lammps/chunks/`), and LIGGGHTS' `fix ave/euler` cells
//! (`fixtures/liggghts/ave-euler/`). Every volume is compared, not only their sum.

use crate::support::{average_fields, repo, tempdir, CsvRow};
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

/// `compute pair/local fx fy fz p1 p2 p3 p10 p11 p12` behind `property/local patom1 patom2`.
const LAMMPS_COLUMNS: &str = "id1=1,id2=2,fn=3:5,ft=6:8,branch=9:11";

/// Both sides are sums of the same few dozen doubles, read from `%.17g` text (exact), only in a
/// different order: they agree to rounding, ~1e-15. 1e-12 leaves room and still catches any
/// wrong term (the smallest real difference probed below, a transposed stress, is 1e-3).
const REL: f64 = 1e-12;

fn chunks(kind: &str) -> PathBuf {
    if kind == "triclinic" {
        return repo().join("fixtures/lammps/chunks-triclinic");
    }
    repo().join("fixtures/lammps/chunks").join(kind)
}

/// One `fix ave/chunk` output: per timestep, the rows by column name (`Chunk`, `Coord1`, ...).
fn ave_chunk(path: &Path) -> BTreeMap<u64, Vec<HashMap<String, f64>>> {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let head: Vec<&str> = lines[2]
        .trim_start_matches('#')
        .split_whitespace()
        .collect();
    let mut out = BTreeMap::new();
    let mut i = 3;
    while i < lines.len() {
        let t: Vec<&str> = lines[i].split_whitespace().collect();
        let n: usize = t[1].parse().unwrap();
        let rows = lines[i + 1..i + 1 + n]
            .iter()
            .map(|l| {
                head.iter()
                    .map(|h| h.to_string())
                    .zip(l.split_whitespace().map(|v| v.parse::<f64>().unwrap()))
                    .collect()
            })
            .collect();
        out.insert(t[0].parse().unwrap(), rows);
        i += n + 1;
    }
    out
}

/// The snapshots of a LAMMPS text dump (particles or `dump local`): per timestep the column
/// names of its `ITEM: ATOMS`/`ITEM: ENTRIES` line and the rows.
type Frame = (Vec<String>, Vec<Vec<f64>>);
fn dump_frames(path: &Path) -> BTreeMap<u64, Frame> {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = BTreeMap::new();
    let mut i = 0;
    while i < lines.len() {
        assert_eq!(lines[i], "ITEM: TIMESTEP");
        let ts: u64 = lines[i + 1].trim().parse().unwrap();
        let n: usize = lines[i + 3].trim().parse().unwrap();
        let head = lines[i + 8].split_whitespace().skip(2).map(String::from);
        let rows = lines[i + 9..i + 9 + n]
            .iter()
            .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
            .collect();
        out.insert(ts, (head.collect(), rows));
        i += 9 + n;
    }
    out
}

/// The side of the cubic box that starts at 0, from the y line of the particle dump's first
/// BOX BOUNDS (in a triclinic dump the x line is the bounding box of the tilted cell).
fn box_side(dump: &Path) -> f64 {
    let text = std::fs::read_to_string(dump).unwrap();
    let line = text.lines().nth(6).unwrap();
    let t: Vec<f64> = line
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(t[0], 0.0, "{line}");
    t[1]
}

/// `granavg average` of one fixture folder with `args`, the snapshot at `ts` alone (or all of
/// them with `None`).
fn granavg_chunks(kind: &str, ts: Option<u64>, args: &[&str], tag: &str) -> Vec<CsvRow> {
    let d = chunks(kind);
    let (p, c) = (d.join("dump.particles"), d.join("dump.contacts"));
    let mut all = vec![
        p.to_str().unwrap(),
        "--contacts",
        c.to_str().unwrap(),
        "--contact-columns",
        LAMMPS_COLUMNS,
        "--weight",
        "center",
    ];
    all.extend_from_slice(args);
    let t = ts.map(|t| t.to_string());
    if let Some(t) = &t {
        all.extend_from_slice(&["--dt", "1", "--t-min", t, "--t-max", t]);
    }
    let out = tempdir(&format!(
        "engine_spatial_{kind}_{tag}_{}",
        t.as_deref().unwrap_or("all")
    ));
    let (rows, json) = average_fields(&all, &out);
    let n = if ts.is_some() { 1 } else { 2 };
    assert_eq!(json["snapshots_used"], n);
    rows
}

fn close(what: &str, got: f64, want: f64, scale: f64) {
    assert!(
        (got - want).abs() <= REL * scale,
        "{what}: granavg {got} but the engine's {want} (tolerance {})",
        REL * scale
    );
}

/// The granavg row of the Cartesian cell whose centre, in units of the box side `l`, is the
/// LAMMPS bin centre (`units reduced`: Coord1..3 are box fractions) along `axes`.
fn cell_of<'a>(
    rows: &'a [CsvRow],
    chunk: &HashMap<String, f64>,
    axes: &[&str],
    l: f64,
) -> &'a CsvRow {
    let found: Vec<&CsvRow> = rows
        .iter()
        .filter(|r| {
            axes.iter()
                .enumerate()
                .all(|(k, a)| (r[*a] / l - chunk[&format!("Coord{}", k + 1)]).abs() < 1e-9)
        })
        .collect();
    assert_eq!(
        found.len(),
        1,
        "one granavg cell at the LAMMPS bin {chunk:?}"
    );
    found[0]
}

/// The per-bin relations that hold for any radii: mass, kinetic energy, momentum, velocity and
/// the kinetic part of `stress/atom`, with `vol` the bin's volume.
fn check_particle_sums(what: &str, g: &CsvRow, b: &HashMap<String, f64>, vol: f64) {
    let m = b["v_m"];
    assert!(
        m > 0.0 && b["v_one"] >= 1.0,
        "{what}: an empty bin tests nothing"
    );
    close(
        &format!("{what} rho = sum m / V"),
        g["rho"],
        m / vol,
        m / vol,
    );
    // LAMMPS' own density/mass is the same sum over its bin volume
    close(
        &format!("{what} rho = density/mass"),
        g["rho"],
        b["density/mass"],
        m / vol,
    );
    let ekin = b["c_ke"] / vol;
    close(&format!("{what} ekin"), g["ekin"], ekin, ekin);
    // |sum m v_a| <= sqrt(2 sum m * sum ke): the scale of a momentum that cancels in the sum
    let mom_scale = (2.0 * m / vol * ekin).sqrt();
    let speed = (2.0 * b["c_ke"] / m).sqrt();
    for a in ["x", "y", "z"] {
        let mv = b[&format!("v_mv{a}")];
        close(
            &format!("{what} mom_{a}"),
            g[&format!("mom_{a}")],
            mv / vol,
            mom_scale,
        );
        close(
            &format!("{what} v_{a} = sum m v / sum m"),
            g[&format!("v_{a}")],
            mv / m,
            speed,
        );
    }
    // -m v_a v_b per atom, stress/atom's order xx yy zz xy xz yz; symmetric
    for (k, col) in ["xx", "yy", "zz", "xy", "xz", "yz"].iter().enumerate() {
        let want = -b[&format!("c_sk[{}]", k + 1)] / vol;
        close(
            &format!("{what} sigdyn_{col}"),
            g[&format!("sigdyn_{col}")],
            want,
            2.0 * ekin,
        );
    }
}

/// granavg σ_ab (force index first) against −Σ stress/atom(virial) / V: LAMMPS' xy is
/// Σ ½ (x_i − x_j)_x F_i,y, so its xy, xz, yz are σ_yx, σ_zx, σ_zy. `delta` is added to
/// the LAMMPS side (the split correction of unequal radii). Returns max |σ_xy − σ_yx| / tol,
/// how far the test is from being fooled by a transposed tensor.
fn check_virial(
    what: &str,
    g: &CsvRow,
    b: &HashMap<String, f64>,
    vol: f64,
    delta: &[[f64; 3]; 3],
) -> f64 {
    let s = |k: usize| -b[&format!("c_sv[{k}]")] / vol;
    let scale = (1..=3).map(|k| s(k).abs()).fold(0.0, f64::max);
    let mut asym: f64 = 0.0;
    for (k, col, (i, j)) in [
        (1, "sigma_xx", (0, 0)),
        (2, "sigma_yy", (1, 1)),
        (3, "sigma_zz", (2, 2)),
        (4, "sigma_yx", (1, 0)),
        (5, "sigma_zx", (2, 0)),
        (6, "sigma_zy", (2, 1)),
    ] {
        close(&format!("{what} {col}"), g[col], s(k) + delta[i][j], scale);
        let t = format!("sigma_{}{}", &col[7..8], &col[6..7]);
        asym = asym.max((g[col] - g[&t]).abs() / (REL * scale));
    }
    asym
}

const NO_DELTA: [[f64; 3]; 3] = [[0.0; 3]; 3];

#[test]
fn lammps_bins_of_equal_spheres_hold_granavgs_fields_cell_by_cell() {
    let d = chunks("mono");
    let l = box_side(&d.join("dump.particles"));
    let b3 = ave_chunk(&d.join("ave.b3"));
    let b1 = ave_chunk(&d.join("ave.b1"));
    let a = 0.001;
    for ts in [400, 800] {
        // 2 x 4 x 2 cells, bin/3d x 0.5 y 0.25 z 0.5 (reduced)
        let rows = granavg_chunks("mono", Some(ts), &["--bins", "2,4,2"], "b3");
        assert_eq!(rows.len(), 16);
        let vol = l * l * l / 16.0;
        let mut asym: f64 = 0.0;
        for b in &b3[&ts] {
            let g = cell_of(&rows, b, &["x", "y", "z"], l);
            let what = format!("mono step {ts} bin/3d chunk {}", b["Chunk"]);
            check_particle_sums(&what, g, b, vol);
            asym = asym.max(check_virial(&what, g, b, vol, &NO_DELTA));
            // equal spheres: nu counts them
            let nu = b["v_one"] * 4.0 / 3.0 * std::f64::consts::PI * a * a * a / vol;
            close(&format!("{what} nu"), g["nu"], nu, nu);
            // LAMMPS' `vx` with norm none is the plain sum of vx (not mass weighted); for
            // one mass it is the count times granavg's v_x
            let speed = (2.0 * b["c_ke"] / b["v_m"]).sqrt();
            close(
                &format!("{what} vx"),
                g["v_x"] * b["v_one"],
                b["vx"],
                b["v_one"] * speed,
            );
        }
        // frictional contacts make the virial non-symmetric by far more than the tolerance,
        // so the pairing σ_yx = xy (not σ_xy) is really tested
        assert!(
            asym > 1e6,
            "the virial is too symmetric to tell σ_xy from σ_yx: {asym}"
        );

        // 8 slabs along y, bin/1d y 0.125 (reduced): the shear profile
        let rows = granavg_chunks("mono", Some(ts), &["--bins", "1,8,1"], "b1");
        let vol = l * l * l / 8.0;
        for b in &b1[&ts] {
            let g = cell_of(&rows, b, &["y"], l);
            let what = format!("mono step {ts} bin/1d chunk {}", b["Chunk"]);
            check_particle_sums(&what, g, b, vol);
            check_virial(&what, g, b, vol, &NO_DELTA);
        }
    }
}

#[test]
fn lammps_time_average_of_two_steps_is_granavgs_average_of_the_two_snapshots() {
    // fix ave/chunk 400 2 800 ... norm none: the mean of the sums of steps 400 and 800; granavg
    // averages the sums too, and v = <sum m v> / <sum m> is the ratio of the two means
    let d = chunks("mono");
    let l = box_side(&d.join("dump.particles"));
    let bt = ave_chunk(&d.join("avetime.b3"));
    let rows = granavg_chunks("mono", None, &["--bins", "2,4,2"], "time");
    let vol = l * l * l / 16.0;
    for b in &bt[&800] {
        let g = cell_of(&rows, b, &["x", "y", "z"], l);
        let what = format!("mono steps 400+800 chunk {}", b["Chunk"]);
        check_particle_sums(&what, g, b, vol);
        check_virial(&what, g, b, vol, &NO_DELTA);
    }
}

/// Per bin of `rows` (granavg's 2 x 4 x 2 cells, by index), what granavg's split of each contact
/// between its two spheres (l = x_c − x_p, x_c dividing the centre line as a1 : a2) adds to
/// LAMMPS' half-and-half split, divided by the bin volume: particle 1 gets a1/(a1+a2) of
/// F1 ⊗ (x1 − x2) where LAMMPS gives it 1/2, particle 2 gets a2/(a1+a2).
fn split_difference(kind: &str, ts: u64, l: f64, vol: f64) -> Vec<[[f64; 3]; 3]> {
    let d = chunks(kind);
    let (ph, prows) = dump_frames(&d.join("dump.particles")).remove(&ts).unwrap();
    let col = |n: &str| ph.iter().position(|h| h == n).unwrap();
    let (id, rad, x) = (col("id"), col("radius"), col("x"));
    let bin = |p: &[f64]| {
        let n = [2.0, 4.0, 2.0];
        let i: Vec<usize> = (0..3)
            .map(|k| {
                let s = p[x + k] / l;
                ((s - s.floor()) * n[k]).floor() as usize
            })
            .collect();
        i[0] + 2 * (i[1] + 4 * i[2])
    };
    let by_id: HashMap<u64, (f64, usize)> = prows
        .iter()
        .map(|p| (p[id] as u64, (p[rad], bin(p))))
        .collect();
    let (_, crows) = dump_frames(&d.join("dump.contacts")).remove(&ts).unwrap();
    let mut delta = vec![[[0.0; 3]; 3]; 16];
    for c in &crows {
        let (a1, b1) = by_id[&(c[0] as u64)];
        let (a2, b2) = by_id[&(c[1] as u64)];
        let f = [c[2] + c[5], c[3] + c[6], c[4] + c[7]];
        let dx = [c[8], c[9], c[10]];
        for (bin, w) in [(b1, a1 / (a1 + a2)), (b2, a2 / (a1 + a2))] {
            for i in 0..3 {
                for j in 0..3 {
                    delta[bin][i][j] += (w - 0.5) * f[i] * dx[j] / vol;
                }
            }
        }
    }
    delta
}

#[test]
fn lammps_bins_of_unequal_spheres_differ_from_granavg_by_the_split_of_each_contact() {
    // LAMMPS gives each atom of a pair half of the pair's virial; granavg gives each particle
    // −f ⊗ (x_c − x_p), a share a_p/(a1+a2). Per bin the two differ by the hand-summed
    // difference of shares; the sum over all bins (every contact whole) does not differ.
    let d = chunks("poly");
    let l = box_side(&d.join("dump.particles"));
    let b3 = ave_chunk(&d.join("ave.b3"));
    let vol = l * l * l / 16.0;
    for ts in [400, 800] {
        let rows = granavg_chunks("poly", Some(ts), &["--bins", "2,4,2"], "b3");
        let delta = split_difference("poly", ts, l, vol);
        let mut biggest: f64 = 0.0;
        let (mut sum_g, mut sum_l, mut scale) = ([0.0; 3], [0.0; 3], 0.0_f64);
        for b in &b3[&ts] {
            let g = cell_of(&rows, b, &["x", "y", "z"], l);
            let k = g["bin"] as usize;
            let what = format!("poly step {ts} chunk {}", b["Chunk"]);
            check_particle_sums(&what, g, b, vol);
            check_virial(&what, g, b, vol, &delta[k]);
            let s = (1..=3)
                .map(|j| b[&format!("c_sv[{j}]")].abs() / vol)
                .fold(0.0, f64::max);
            biggest = biggest.max(delta[k][0][0].abs().max(delta[k][1][1].abs()) / (REL * s));
            for (j, c) in ["sigma_xx", "sigma_yy", "sigma_zz"].iter().enumerate() {
                sum_g[j] += g[*c];
                sum_l[j] += -b[&format!("c_sv[{}]", j + 1)] / vol;
            }
            scale = scale.max(s);
        }
        // the correction is real (a few % of the stress), not rounding
        assert!(
            biggest > 1e8,
            "the split difference is only {biggest} tolerances"
        );
        for j in 0..3 {
            close(
                &format!("poly step {ts} sum over bins {j}{j}"),
                sum_g[j],
                sum_l[j],
                16.0 * scale,
            );
        }
    }
}

#[test]
fn lammps_cylinder_bins_hold_granavgs_ring_invariants() {
    // bin/cylinder z lower 1.0 0.5 0.5 0.0 0.45 5 units reduced discard yes: 5 rings about
    // the box axis out to 0.45 L, over the whole box height. granavg writes ring tensors in
    // each particle's own (r, phi, z) frame; LAMMPS sums Cartesian ones. A rotation about z
    // leaves the trace and the zz component of every particle's tensor unchanged, so those
    // are compared (and the scalars and z components).
    let d = chunks("mono");
    let l = box_side(&d.join("dump.particles"));
    let bc = ave_chunk(&d.join("ave.bc"));
    let (c, rmax) = (0.5 * l, 0.45 * l);
    let (center, r_max) = (format!("{c},{c}"), format!("{rmax}"));
    let args = [
        "--geometry",
        "cylindrical",
        "--center",
        &center,
        "--r-min",
        "0",
        "--r-max",
        &r_max,
        "--bins",
        "5",
    ];
    let a = 0.001;
    for ts in [400, 800] {
        let rows = granavg_chunks("mono", Some(ts), &args, "rings");
        assert_eq!(rows.len(), 5);
        for b in &bc[&ts] {
            let k = b["Chunk"] as usize - 1;
            let g = &rows[k];
            let what = format!("mono step {ts} ring {}", k + 1);
            let dr = rmax / 5.0;
            close(&format!("{what} centre radius"), g["r"], b["Coord1"], rmax);
            let vol = std::f64::consts::PI * (g["r_hi"].powi(2) - g["r_lo"].powi(2)) * l;
            close(
                &format!("{what} volume"),
                vol,
                std::f64::consts::PI * dr * dr * (2 * k + 1) as f64 * l,
                vol,
            );
            let m = b["v_m"];
            close(&format!("{what} rho"), g["rho"], m / vol, m / vol);
            close(
                &format!("{what} rho = density/mass"),
                g["rho"],
                b["density/mass"],
                m / vol,
            );
            let nu = b["v_one"] * 4.0 / 3.0 * std::f64::consts::PI * a * a * a / vol;
            close(&format!("{what} nu"), g["nu"], nu, nu);
            let ekin = b["c_ke"] / vol;
            close(&format!("{what} ekin"), g["ekin"], ekin, ekin);
            let mom_scale = (2.0 * m / vol * ekin).sqrt();
            close(
                &format!("{what} mom_z"),
                g["mom_z"],
                b["v_mvz"] / vol,
                mom_scale,
            );
            let sv = |j: usize| -b[&format!("c_sv[{j}]")] / vol;
            let sk = |j: usize| -b[&format!("c_sk[{j}]")] / vol;
            let scale = (1..=3).map(|j| sv(j).abs()).fold(0.0, f64::max);
            let tr = g["sigma_rr"] + g["sigma_phiphi"] + g["sigma_zz"];
            close(
                &format!("{what} tr sigma"),
                tr,
                sv(1) + sv(2) + sv(3),
                scale,
            );
            close(
                &format!("{what} sigma_tr"),
                g["sigma_tr"],
                sv(1) + sv(2) + sv(3),
                scale,
            );
            close(&format!("{what} sigma_zz"), g["sigma_zz"], sv(3), scale);
            let trk = g["sigdyn_rr"] + g["sigdyn_phiphi"] + g["sigdyn_zz"];
            close(
                &format!("{what} tr sigdyn"),
                trk,
                sk(1) + sk(2) + sk(3),
                2.0 * ekin,
            );
            close(
                &format!("{what} sigdyn_zz"),
                g["sigdyn_zz"],
                sk(3),
                2.0 * ekin,
            );
        }
    }
}

/// The `EULER step cell x y z volfrac vx vy vz` lines the input prints from fix ave/euler's
/// array (variables, `%.15g`), and the cell pressures of `euler<step>.vtk` (`%f`).
fn ave_euler(dir: &Path) -> BTreeMap<u64, Vec<(Vec<f64>, f64)>> {
    let log = std::fs::read_to_string(dir.join("log.ave-euler")).unwrap();
    let mut cells: BTreeMap<u64, Vec<Vec<f64>>> = BTreeMap::new();
    for l in log.lines().filter(|l| l.starts_with("EULER ")) {
        let t: Vec<f64> = l
            .split_whitespace()
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect();
        let v = cells.entry(t[0] as u64).or_default();
        assert_eq!(t[1] as usize, v.len() + 1, "cells in order: {l}");
        v.push(t[2..].to_vec());
    }
    cells
        .into_iter()
        .map(|(ts, v)| {
            let vtk = std::fs::read_to_string(dir.join(format!("euler{ts}.vtk"))).unwrap();
            let tail = vtk
                .split("SCALARS pressure float 1\nLOOKUP_TABLE default\n")
                .nth(1)
                .unwrap();
            let p: Vec<f64> = tail
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            assert_eq!(p.len(), v.len());
            (ts, v.into_iter().zip(p).collect())
        })
        .collect()
}

#[test]
fn liggghts_ave_euler_cells_are_granavgs_centre_weighted_cells() {
    // fix ave/euler bins particles by centre into cells of its own size (int(L / (3 · 2 mm)) = 2
    // per axis), writes the volume fraction 4/3 π Σ r³ / V_cell, the mass-weighted velocity
    // Σ m v / Σ m and the pressure −⅓ tr of (1/V) Σ [stress/atom(pair) − m (v − v̄)(v − v̄)]:
    // the contact virial plus the velocity fluctuation about the cell mean. In granavg's
    // columns p = ⅓ (tr σ + 2 ekin − |mom|²/ρ).
    let dir = repo().join("fixtures/liggghts/ave-euler");
    let euler = ave_euler(&dir);
    assert_eq!(euler.keys().copied().collect::<Vec<_>>(), [400, 800]);
    let (p, c) = (dir.join("dump.particles"), dir.join("dump.contacts"));
    for (ts, cells) in euler {
        let t = ts.to_string();
        let out = tempdir(&format!("engine_spatial_ave_euler_{ts}"));
        let args = [
            p.to_str().unwrap(),
            "--contacts",
            c.to_str().unwrap(),
            "--liggghts-keywords",
            "pos,id,force",
            "--weight",
            "center",
            "--bins",
            "2,2,2",
            "--dt",
            "1",
            "--t-min",
            &t,
            "--t-max",
            &t,
        ];
        let (rows, json) = average_fields(&args, &out);
        assert_eq!(json["snapshots_used"], 1);
        assert_eq!(rows.len(), cells.len());
        let mut kinetic: f64 = 0.0;
        for (k, (e, pressure)) in cells.iter().enumerate() {
            let g = &rows[k];
            let what = format!("step {ts} cell {}", k + 1);
            // %.15g: 15 significant digits, a relative 5e-15 at most
            let rel = 1e-13;
            for (j, a) in ["x", "y", "z"].iter().enumerate() {
                assert!(
                    (g[*a] - e[j]).abs() <= rel * e[j].abs(),
                    "{what}: centre {a} {} vs {}",
                    g[*a],
                    e[j]
                );
            }
            assert!(
                (g["nu"] - e[3]).abs() <= rel * e[3],
                "{what}: nu {} vs {}",
                g["nu"],
                e[3]
            );
            let speed = (2.0 * g["ekin"] / g["rho"]).sqrt();
            for (j, a) in ["x", "y", "z"].iter().enumerate() {
                let v = g[&format!("v_{a}")];
                assert!(
                    (v - e[4 + j]).abs() <= rel * speed,
                    "{what}: v_{a} {v} vs {}",
                    e[4 + j]
                );
            }
            let mom2 = g["mom_x"].powi(2) + g["mom_y"].powi(2) + g["mom_z"].powi(2);
            let fluct = 2.0 * g["ekin"] - mom2 / g["rho"];
            let want = (g["sigma_tr"] + fluct) / 3.0;
            // %f: six decimals, ±5e-7 Pa, on top of the rounding of the sums
            let tol = 5e-7 + REL * want.abs();
            assert!(
                (want - pressure).abs() <= tol,
                "{what}: pressure {want} vs the engine's {pressure}"
            );
            kinetic = kinetic.max(fluct / 3.0 / tol);
        }
        // the fluctuation term is far above the print resolution, so it is really tested
        assert!(
            kinetic > 1e3,
            "step {ts}: kinetic part only {kinetic} tolerances"
        );
    }
}

/// The granavg row of the cell holding the LAMMPS bin whose centre is at the box fractions
/// Coord1..3 (`units reduced`, lattice coordinates in a triclinic box) of an `n` grid.
fn cell_at_fractions<'a>(
    rows: &'a [CsvRow],
    chunk: &HashMap<String, f64>,
    n: [usize; 3],
) -> &'a CsvRow {
    let i: Vec<usize> = (0..3)
        .map(|k| (chunk[&format!("Coord{}", k + 1)] * n[k] as f64).floor() as usize)
        .collect();
    let index = i[0] + n[0] * (i[1] + n[1] * i[2]);
    let g = &rows[index];
    assert_eq!(g["bin"] as usize, index);
    g
}

#[test]
fn lammps_bins_of_a_sheared_triclinic_box_hold_granavgs_fields_cell_by_cell() {
    // fix deform xy erate ... remap v: the cell tilts (xy = 8e-5 m at step 400, 1.6e-4 m at
    // 800). LAMMPS bins in lattice coordinates (units reduced), as granavg's cells of a
    // triclinic box; over both snapshots granavg's cells follow the box, as LAMMPS' bins do.
    let d = chunks("triclinic");
    let l = box_side(&d.join("dump.particles"));
    let b3 = ave_chunk(&d.join("ave.b3"));
    let b1 = ave_chunk(&d.join("ave.b1"));
    let vol = l * l * l / 16.0;
    let frames = dump_frames(&d.join("dump.particles"));
    for ts in [400, 800] {
        // the tilt decides the bin of some particles: binned along x without it, they would
        // sit in the other half of the box
        let text = std::fs::read_to_string(d.join("dump.particles")).unwrap();
        let block = text
            .split("ITEM: TIMESTEP\n")
            .find(|b| b.starts_with(&format!("{ts}\n")))
            .unwrap();
        let xy: f64 = block
            .lines()
            .nth(4)
            .unwrap()
            .split_whitespace()
            .nth(2)
            .unwrap()
            .parse()
            .unwrap();
        let (head, rows) = &frames[&ts];
        let (x, y) = (
            head.iter().position(|h| h == "x").unwrap(),
            head.iter().position(|h| h == "y").unwrap(),
        );
        let half = |s: f64| ((s - s.floor()) * 2.0).floor();
        let moved = rows
            .iter()
            .filter(|p| half(p[x] / l) != half((p[x] - xy * p[y] / l) / l))
            .count();
        assert!(
            moved >= 1,
            "step {ts}: the tilt {xy} moves no particle to another bin"
        );

        let rows = granavg_chunks("triclinic", Some(ts), &["--bins", "2,4,2"], "b3");
        for b in &b3[&ts] {
            let g = cell_at_fractions(&rows, b, [2, 4, 2]);
            let what = format!("triclinic step {ts} bin/3d chunk {}", b["Chunk"]);
            check_particle_sums(&what, g, b, vol);
            check_virial(&what, g, b, vol, &NO_DELTA);
        }
        let rows = granavg_chunks("triclinic", Some(ts), &["--bins", "1,8,1"], "b1");
        for b in &b1[&ts] {
            let k = (b["Coord1"] * 8.0).floor() as usize;
            let what = format!("triclinic step {ts} bin/1d chunk {}", b["Chunk"]);
            check_particle_sums(&what, &rows[k], b, 2.0 * vol);
            check_virial(&what, &rows[k], b, 2.0 * vol, &NO_DELTA);
        }
    }
    let bt = ave_chunk(&d.join("avetime.b3"));
    let rows = granavg_chunks("triclinic", None, &["--bins", "2,4,2"], "time");
    for b in &bt[&800] {
        let g = cell_at_fractions(&rows, b, [2, 4, 2]);
        let what = format!("triclinic steps 400+800 chunk {}", b["Chunk"]);
        check_particle_sums(&what, g, b, vol);
        check_virial(&what, g, b, vol, &NO_DELTA);
    }
}
