//! The `snapshots` study: how many snapshots a Couette profile needs, against the
//! statistical error the engine reports.
//!
//! A small Couette cell (the built-in `couette-quick` with its inner wall turning at 3 1/s,
//! snapshots every 0.02 s from t = 2 s to 10 s, or 40 s without `--quick`) is simulated in
//! memory. The v_φ and σ_rφ profiles in
//! 12 rings averaged over the first k snapshots are compared with those over all N, and
//! with the block standard error (`<column>_sem`) the engine reports for the k snapshots.
//! Errors are RMS over the rings, relative to the RMS of the all-N profile, so that both
//! quantities share one axis.

use super::Row;
use anyhow::{Context, Result};
use granavg::engine::{AverageConfig, Averager, Coordinates, FieldTable};
use granavg::model::{Dimension, Real, Snapshot};
use granavg::volumes::CylindricalRings;
use granavg_sim::{builtin, Simulation};
use std::time::Instant;

/// Rings, as in `granavg demo`.
const RINGS: usize = 12;
/// Angular velocity of the inner wall and its glued discs (1/s).
const OMEGA: Real = 3.0;
/// Start of the averaging window (s): the ring has stopped shrinking at 0.5 s, and the
/// shear flow has settled by 2 s.
const T0: Real = 2.0;
/// Simulated time between snapshots (s).
const EVERY: Real = 0.02;
/// Profiles compared.
const COLUMNS: [&str; 2] = ["v_phi", "sigma_rphi"];

/// The simulated snapshots of the sheared state and the ring range.
struct Run {
    snaps: Vec<Snapshot>,
    r_min: Real,
    r_max: Real,
    sim_seconds: Real,
    t0: Real,
    t_end: Real,
    every: Real,
}

/// Simulates couette-quick to `t_end`, keeping snapshots from `t0` on.
fn simulate(t0: Real, t_end: Real, every: Real) -> Result<Run> {
    let mut scene = builtin::scene("couette-quick").context("couette-quick missing")?;
    let ring = scene
        .shrinking_ring
        .clone()
        .context("couette-quick has no shrinking ring")?;
    let r_min = scene
        .inner_cylinder()
        .map(|c| c.radius)
        .context("couette-quick has no inner wall")?;
    // Thirty times couette-quick's 0.1 1/s: the quick scene at 0.1 1/s sees under one
    // strain unit in 8 s, and its profiles drift instead of fluctuating about a steady state.
    let omega = OMEGA;
    if let Some(w) = scene.walls.as_mut() {
        for c in w.cylinder.iter_mut().filter(|c| c.name != ring.wall) {
            c.omega = omega;
        }
    }
    if let Some(g) = scene.glued.as_mut() {
        for b in g.body.iter_mut().filter(|b| b.name == "inner") {
            b.omega = omega;
        }
    }
    scene.scene.t_end = t_end;
    scene.output.every = every;
    scene.output.start = t0;
    let start = Instant::now();
    let mut sim = Simulation::new(&scene)?;
    let end = sim.step_of(t_end);
    let mut snap = Snapshot::default();
    let mut snaps = Vec::new();
    while sim.next_snapshot(end, &mut snap) {
        if snap.time.unwrap_or(0.0) >= t0 - 0.5 * every {
            snaps.push(snap.clone());
        }
    }
    Ok(Run {
        snaps,
        r_min,
        r_max: ring.to,
        sim_seconds: start.elapsed().as_secs_f64(),
        t0,
        every,
        t_end,
    })
}

fn average(run: &Run, k: usize) -> Result<FieldTable> {
    let first = run.snaps.first().context("no snapshot simulated")?;
    let rings = CylindricalRings::new(
        &first.sim_box,
        Dimension::Two,
        [0.0, 0.0],
        run.r_min,
        run.r_max,
        RINGS,
    )?;
    let mut cfg = AverageConfig::new(Dimension::Two);
    cfg.coordinates = Coordinates::Cylindrical { center: [0.0, 0.0] };
    let mut av = Averager::new(Box::new(rings), cfg);
    for s in &run.snaps[..k] {
        av.add_snapshot(s)?;
    }
    Ok(av.finish())
}

fn profile(t: &FieldTable, name: &str) -> Result<Vec<Real>> {
    let c = t
        .column(name)
        .with_context(|| format!("no {name} column"))?;
    Ok(t.rows.iter().map(|r| r[c]).collect())
}

fn rms(v: impl Iterator<Item = Real>) -> Real {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    (s / n.max(1) as Real).sqrt()
}

/// The rows, and a note on the simulation (snapshots, simulated and wall time).
pub fn study(quick: bool) -> Result<(Vec<Row>, String)> {
    let run = simulate(T0, if quick { 10.0 } else { 40.0 }, EVERY)?;
    let n = run.snaps.len();
    anyhow::ensure!(n >= 16, "only {n} snapshots simulated");
    let full = average(&run, n)?;
    let mut rows = Vec::new();
    let mut k = 4;
    while k <= n / 2 {
        let start = Instant::now();
        let t = average(&run, k)?;
        let seconds = start.elapsed().as_secs_f64();
        for name in COLUMNS {
            let want = profile(&full, name)?;
            let got = profile(&t, name)?;
            let sem = profile(&t, &format!("{name}_sem"))?;
            let scale = rms(want.iter().copied());
            let err = rms(got.iter().zip(&want).map(|(a, b)| a - b)) / scale;
            rows.push(Row {
                study: "snapshots",
                setting: format!("{name} k={k}"),
                error: err,
                seconds,
            });
            rows.push(Row {
                study: "snapshots",
                setting: format!("{name} k={k} sem"),
                error: rms(sem.into_iter()) / scale,
                seconds,
            });
        }
        k *= 2;
    }
    let note = format!(
        "snapshots: couette-quick simulated in memory to t = {t_end} s, {n} snapshots every {every} s from t = {t0} s, {sim:.1} s wall",
        t_end = run.t_end,
        t0 = run.t0,
        sim = run.sim_seconds,
        every = run.every
    );
    Ok((rows, note))
}
