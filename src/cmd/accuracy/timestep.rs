//! The `timestep` study: the simulator's dt against the analytic linear spring–dashpot
//! collision (restitution coefficient e = exp(−η t_c)) and against a converged reference
//! run of an oblique, frictional impact (no closed form: sticking then sliding, rotation).
//!
//! dt is given as t_c / N, t_c the analytic contact duration, so the rows read the same
//! whatever the stiffness; the simulator's own default is t_c / 50 (undamped).

use super::Row;
use anyhow::{Context, Result};
use granavg::model::{Real, Snapshot, Vector};
use granavg_sim::builtin;
use granavg_sim::timestep::linear_collision;
use granavg_sim::{Scene, Simulation};
use std::time::Instant;

/// Contact onsets per dt measured: the pair starts `gap` apart so that it meets a fraction
/// (j + ½)/PHASES of a step after a step, j = 0 … PHASES − 1; errors are RMS over them (a
/// single onset phase gives an error that jumps about with dt).
const PHASES: usize = 8;

/// The built-in collision scene with its pair `gap` apart on either side, relative normal
/// velocity 0.2 m/s and for `oblique` 0.1 m/s tangential.
fn pair(oblique: bool, dt: Real, gap: Real) -> Result<Scene> {
    let name = if oblique {
        "collision-oblique-2d"
    } else {
        "collision-head-on-2d"
    };
    let mut s = builtin::scene(name).context("built-in collision scene missing")?;
    let a = s.species[0].radius;
    let e = s
        .particles
        .explicit
        .as_mut()
        .context("collision scene without explicit particles")?;
    e.x = vec![vec![-(a + gap), 0.0], vec![a + gap, 0.0]];
    let ut = if oblique { 0.1 } else { 0.0 };
    e.v = vec![vec![0.1, 0.5 * ut], vec![-0.1, -0.5 * ut]];
    s.scene.dt = Some(dt);
    Ok(s)
}

/// The analytic (t_c, e) of the scene's pair.
fn analytic(s: &Scene) -> Result<(Real, Real)> {
    let sim = Simulation::new(s)?;
    let mut snap = Snapshot::default();
    sim.snapshot(&mut snap);
    let m = snap.particles.mass.get().context("no masses")?[0];
    let nc = s.normal.as_ref().context("no [normal]")?;
    Ok(linear_collision(
        nc.k_n.context("no k_n")?,
        0.5 * m,
        nc.gamma_n,
    ))
}

/// Runs the scene until the pair has touched and separated again; the final velocities and
/// spins (ω a), and the wall time.
fn collide(s: &Scene) -> Result<(Vec<Real>, Real)> {
    let start = Instant::now();
    let mut sim = Simulation::new(s)?;
    let mut snap = Snapshot::default();
    let mut touched = false;
    loop {
        sim.advance(1);
        sim.snapshot(&mut snap);
        let touching = !snap.contacts.is_empty();
        if touched && !touching {
            break;
        }
        touched |= touching;
        anyhow::ensure!(sim.step() < 50_000_000, "the collision never ended");
    }
    let p = &snap.particles;
    let v = p.velocity.get().context("no velocities")?;
    let w = p.omega.get();
    let r = p.radius.get().context("no radii")?;
    let mut out = Vec::new();
    for k in 0..2 {
        out.extend_from_slice(&[v[k].x, v[k].y]);
        out.push(w.map_or(0.0, |w| w[k].z * r[k]));
    }
    Ok((out, start.elapsed().as_secs_f64()))
}

/// Steps per contact duration measured.
fn steps(quick: bool) -> &'static [u32] {
    if quick {
        &[5, 10, 20, 50, 100, 200, 500, 1000, 2000]
    } else {
        &[5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000]
    }
}

pub fn study(quick: bool) -> Result<Vec<Row>> {
    let (t_c, e) = analytic(&pair(false, 1e-7, 0.0)?)?;
    // Relative velocity after over before (0.2 m/s): v_x of 2 minus v_x of 1.
    let mut rows = sweep(quick, false, t_c, "restitution", |v| {
        (v[3] - v[0]) / 0.2 - e
    })?;
    // The reference: 20 000 steps per contact (velocity Verlet is second order, so its own
    // error is ~(50/20000)² ≈ 6e-6 of the default dt's). Its onset phase does not matter:
    // the pair flies freely before and after, so the outcome does not depend on the gap.
    let (t_c_o, _) = analytic(&pair(true, 1e-7, 0.0)?)?;
    let dt_ref = t_c_o / 20_000.0;
    let reference = collide(&pair(true, dt_ref, gap(dt_ref, 0))?)?.0;
    let speed = Vector::new(0.2, 0.1, 0.0).norm();
    // Largest deviation of any velocity or ω a, relative to the impact speed.
    rows.extend(sweep(quick, true, t_c_o, "oblique", |v| {
        v.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, Real::max)
            / speed
    })?);
    Ok(rows)
}

/// Each side closes at 0.1 m/s: a gap g meets g / 0.1 after the start, here (j + ½)/PHASES of
/// a step.
fn gap(dt: Real, j: usize) -> Real {
    (j as Real + 0.5) / PHASES as Real * 0.1 * dt
}

/// One row per step count n of [`steps`]: the RMS over the onset phases of `error` of the
/// velocities after a collision at dt = t_c/n, and the mean time a collision took.
fn sweep(
    quick: bool,
    oblique: bool,
    t_c: Real,
    label: &str,
    error: impl Fn(&[Real]) -> Real,
) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for &n in steps(quick) {
        let dt = t_c / n as Real;
        let (mut ss, mut seconds) = (0.0, 0.0);
        for j in 0..PHASES {
            let (v, s) = collide(&pair(oblique, dt, gap(dt, j))?)?;
            ss += error(&v).powi(2);
            seconds += s;
        }
        rows.push(Row {
            study: "timestep",
            setting: format!("{label} tc/{n}"),
            error: (ss / PHASES as Real).sqrt(),
            seconds: seconds / PHASES as Real,
        });
    }
    Ok(rows)
}
