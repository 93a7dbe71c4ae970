//! The simulator against LIGGGHTS 3.8.0 on the committed two-sphere fixtures
//! (`fixtures/liggghts/collision/`, made by `in.collision` there): same contact law
//! (hooke/stiffness, tangential history, m_eff-scaled damping), same integrator
//! (nve/sphere), same initial state, so the trajectories must agree to rounding.

use granavg_model::{Snapshot, Vector};
use granavg_sim::{Scene, Simulation};
use std::path::PathBuf;

fn fixture_dir() -> PathBuf {
    crate::support::repo().join("fixtures/liggghts/collision")
}

/// Rows of every `dump custom` frame: (timestep, [id, values by column name]).
fn read_dump(path: &PathBuf) -> Vec<(u64, Vec<std::collections::HashMap<String, f64>>)> {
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
fn read_local(path: &PathBuf) -> Vec<(u64, Vec<Vec<f64>>)> {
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

/// The fixture's scene, from its data file's numbers (README.md there).
fn scene(case: &str) -> Scene {
    let (r1, x1, v1, w1, r2, x2, v2) = match case {
        "headon" => (
            0.005,
            [-0.00505, 0.0, 0.0],
            [0.5, 0.0, 0.0],
            [0.0, 0.0, 0.0],
            0.005,
            [0.00505, 0.0, 0.0],
            [-0.5, 0.0, 0.0],
        ),
        _ => (
            0.005,
            [-0.0038, -0.004, 0.0],
            [0.5, 0.0, 0.0],
            [0.0, 0.0, 30.0],
            0.006,
            [0.0038, 0.004, 0.001],
            [-0.5, 0.1, 0.0],
        ),
    };
    let text = format!(
        r#"[scene]
name = "liggghts-{case}"
dimension = 3
dt = 1.0e-6
t_end = 1.5e-3

[output]
every = 1.0e-5

[[species]]
name = "a"
radius = {r1:?}
density = 2500.0

[[species]]
name = "b"
radius = {r2:?}
density = 2500.0

[normal]
k_n = 1.0e4
gamma_n = 1000.0

[tangential]
k_t = 5.0e3
gamma_t = 500.0
mu = 0.45

[rotation]

[particles.explicit]
species = ["a", "b"]
x = [{x1:?}, {x2:?}]
v = [{v1:?}, {v2:?}]
omega = [{w1:?}, [0.0, 0.0, 0.0]]
"#
    );
    Scene::from_toml(&text, case).unwrap()
}

fn vec_of(row: &std::collections::HashMap<String, f64>, a: &str, b: &str, c: &str) -> Vector {
    Vector::new(row[a], row[b], row[c])
}

#[test]
fn two_sphere_collisions_follow_liggghts() {
    let dir = fixture_dir();
    if !dir.join("particles.headon").is_file() {
        eprintln!("skipped: fixtures/liggghts/collision is not there");
        return;
    }
    for case in ["headon", "oblique"] {
        let frames = read_dump(&dir.join(format!("particles.{case}")));
        let locals = read_local(&dir.join(format!("contacts.{case}")));
        let mut sim = Simulation::new(&scene(case)).unwrap();
        let mut snap = Snapshot::default();
        let mut worst = [0.0f64; 5];
        let mut compared_contacts = 0;
        for (step, rows) in &frames {
            sim.advance(step - sim.step());
            sim.snapshot(&mut snap);
            let p = &snap.particles;
            for (i, row) in rows.iter().enumerate() {
                assert_eq!(p.id[i], row["id"] as u64);
                let dx = (p.position[i] - vec_of(row, "x", "y", "z")).norm();
                let dv = (p.velocity.get().unwrap()[i] - vec_of(row, "vx", "vy", "vz")).norm();
                let dw =
                    (p.omega.get().unwrap()[i] - vec_of(row, "omegax", "omegay", "omegaz")).norm();
                let df = (p.force.get().unwrap()[i] - vec_of(row, "fx", "fy", "fz")).norm();
                let dt = (p.torque.get().unwrap()[i] - vec_of(row, "tqx", "tqy", "tqz")).norm();
                for (k, d) in [dx, dv, dw, df, dt].into_iter().enumerate() {
                    worst[k] = worst[k].max(d);
                }
            }
            // The spring ξ and the overlap of the contact, as LIGGGHTS dumped them.
            let local = &locals.iter().find(|(s, _)| s == step).unwrap().1;
            assert_eq!(
                local.len(),
                snap.contacts.len(),
                "{case} step {step}: contact count"
            );
            if let Some(row) = local.first() {
                let c = &snap.contacts;
                assert_eq!(c.id1[0], row[12] as u64);
                let xi = Vector::new(row[27], row[28], row[29]);
                let d_xi = (c.history.get().unwrap()[0] - xi).norm();
                let d_delta = (c.overlap.get().unwrap()[0] - row[31]).abs();
                assert!(d_xi < 1e-15, "{case} step {step}: ξ differs by {d_xi}");
                assert!(
                    d_delta < 1e-15,
                    "{case} step {step}: δ differs by {d_delta}"
                );
                compared_contacts += 1;
            }
        }
        assert!(
            compared_contacts > 50,
            "{case}: only {compared_contacts} contact frames"
        );
        // Stated tolerance: both integrate the same law in the same order; what differs is
        // rounding (m_eff = 1/(1/m₁+1/m₂) here, m₁m₂/(m₁+m₂) there), i.e. a few ulp that
        // the 1500 steps carry along: 1e-12 m, 1e-9 m/s, 1e-7 1/s, 1e-8 N, 1e-10 N m.
        let tol = [1e-12, 1e-9, 1e-7, 1e-8, 1e-10];
        for k in 0..5 {
            assert!(
                worst[k] < tol[k],
                "{case}: worst differences x v ω f τ = {worst:?}"
            );
        }
        eprintln!("{case}: worst |Δ| of x v ω f τ against LIGGGHTS = {worst:?}");
    }
}
