//! The public face of the simulator: build a [`Simulation`] from a [`Scene`], step it,
//! take [`Snapshot`]s of it in memory, save and resume it.

use crate::contact_law::{
    ContactLaw, CundallStrack, Frictionless, Hertz, Hooke, Law, NoContact, NoSpin, Spin,
    SpinRolling,
};
use crate::effect_registry::EffectSet;
use crate::restart::{ByteReader, ByteWriter};
use crate::scene::{Explicit, ParticleSources, Scene};
use crate::setup::{expand, Seed};
use crate::stepper::{BodyMotion, Init, PairOut, RingMotion, Stepper, WallGeom, FREE};
use crate::timestep::{Criterion, Pairing};
use crate::SimError;
use granavg_model::math::{Arith, Dim, Dim2, Dim3};
use granavg_model::{Boundary, Dimension, Partner, Real, SimBox, Snapshot, Vector};
use std::f64::consts::PI;

/// Totals of a closed system, for balance checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance {
    /// Translational + rotational kinetic energy of free particles.
    pub kinetic: Real,
    /// ½ k_n δ² + ½ k_t |ξ|² over touching pairs and wall contacts (Hooke only).
    pub elastic: Real,
    /// Σ m v of free particles (model vector).
    pub momentum: Vector,
    /// Σ (x × m v + I ω) of free particles.
    pub angular_momentum: Vector,
}

/// What any stepper can do, whatever its dimension and contact law.
trait Engine: Send {
    fn advance(&mut self, n: u64);
    fn step(&self) -> u64;
    fn dt(&self) -> Real;
    fn n(&self) -> usize;
    fn rebuilds(&self) -> u64;
    fn fill(&self, s: &mut Snapshot, kinds: &[u32]);
    fn save(&self, w: &mut ByteWriter);
    fn load(&mut self, r: &mut ByteReader) -> Result<(), String>;
    fn balance(&self, k_n: Real, k_t: Real) -> Balance;
    fn phase_seconds(&self) -> [f64; 4];
    fn pair_count(&self) -> usize;
    fn set_team_patience(&mut self, spin: std::time::Duration, yield_for: std::time::Duration);
    /// The lowest id whose position, velocity or spin is not finite, what of it, and how
    /// many other particles are not finite.
    fn non_finite(&self) -> Option<(u64, &'static str, usize)>;
}

/// A scene being simulated.
pub struct Simulation {
    scene: Scene,
    resolved: Scene,
    engine: Box<dyn Engine>,
    criterion: Option<Criterion>,
    warnings: Vec<String>,
    kinds: Vec<u32>,
    k_n: Real,
    k_t: Real,
    /// The initial state has not been handed out by `next_snapshot` yet.
    initial_pending: bool,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scene", &self.scene.scene.name)
            .field("step", &self.engine.step())
            .finish()
    }
}

impl Simulation {
    /// Builds a simulation; refuses a dt beyond the stability limit and warns (see
    /// [`Simulation::warnings`]) above the safe one.
    pub fn new(scene: &Scene) -> Result<Simulation, SimError> {
        let name = scene.scene.name.clone();
        // Scenes built in code (and built-ins) get the checks a scene file gets when read.
        scene
            .check()
            .map_err(|bad| SimError::invalid(&name, bad.to_string()))?;
        let fx = EffectSet::of(scene);
        let dim = match scene.scene.dimension {
            2 => Dimension::Two,
            3 => Dimension::Three,
            d => {
                return Err(SimError::invalid(
                    &name,
                    format!("scene.dimension = {d} (expected 2 or 3)"),
                ))
            }
        };
        if fx.tangential && !fx.normal {
            return Err(SimError::invalid(&name, "[tangential] needs [normal]"));
        }
        if fx.rolling && !fx.rotation {
            return Err(SimError::invalid(&name, "[rolling] needs [rotation]"));
        }
        if (fx.walls || fx.shrinking_ring) && !fx.normal {
            return Err(SimError::invalid(
                &name,
                "[walls] need a contact law ([normal])",
            ));
        }
        let mut seeds = expand(scene)?;
        let mut bodies: Vec<BodyMotion> = Vec::new();
        if let Some(g) = &scene.glued {
            for b in &g.body {
                bodies.push(BodyMotion {
                    center: v3(&b.center),
                    omega: b.omega,
                    velocity: v3(&b.velocity),
                    ring: None,
                });
            }
        }
        if let Some(fixd) = &scene.fixed {
            let fixed_body = bodies.len();
            bodies.push(BodyMotion {
                center: Vector::zeros(),
                omega: 0.0,
                velocity: Vector::zeros(),
                ring: None,
            });
            for (k, s) in seeds.iter_mut().enumerate() {
                let by_id = fixd.ids.contains(&(k as u64 + 1));
                let by_species = fixd
                    .species
                    .iter()
                    .any(|n| scene.species[s.species].name == *n);
                if by_id || by_species {
                    s.body = Some(fixed_body);
                    s.v = Vector::zeros();
                    s.omega = Vector::zeros();
                }
            }
        }
        let mut walls = Vec::new();
        let mut wall_names = Vec::new();
        if let Some(w) = &scene.walls {
            for c in &w.cylinder {
                let outside = match c.side.as_str() {
                    "outside" => true,
                    "inside" => false,
                    o => {
                        return Err(SimError::invalid(
                            &name,
                            format!(
                                "walls.cylinder `{}`: side = `{o}` (expected outside or inside)",
                                c.name
                            ),
                        ))
                    }
                };
                walls.push(WallGeom::Cylinder {
                    center: v3(&c.center),
                    radius: c.radius,
                    outside,
                    omega: c.omega,
                    ring: None,
                });
                wall_names.push(c.name.clone());
            }
            for p in &w.plane {
                let n = v3(&p.normal);
                if n.norm() == 0.0 {
                    return Err(SimError::invalid(
                        &name,
                        format!("walls.plane `{}` has a zero normal", p.name),
                    ));
                }
                walls.push(WallGeom::Plane {
                    point: v3(&p.point),
                    normal: n.normalize(),
                    velocity: v3(&p.velocity),
                });
                wall_names.push(p.name.clone());
            }
        }
        let mut rings = Vec::new();
        if let Some(sr) = &scene.shrinking_ring {
            let k = wall_names
                .iter()
                .position(|n| *n == sr.wall)
                .ok_or_else(|| {
                    SimError::invalid(
                        &name,
                        format!("shrinking_ring.wall `{}` is not a cylinder wall", sr.wall),
                    )
                })?;
            match &mut walls[k] {
                WallGeom::Cylinder { ring, .. } => *ring = Some(0),
                _ => {
                    return Err(SimError::invalid(
                        &name,
                        "shrinking_ring.wall must be a cylinder",
                    ))
                }
            }
            rings.push(RingMotion {
                from: sr.from,
                to: sr.to,
                duration: sr.duration,
            });
            for b in &sr.bodies {
                let g = scene
                    .glued
                    .as_ref()
                    .and_then(|g| g.body.iter().position(|x| x.name == *b));
                match g {
                    Some(i) => bodies[i].ring = Some(0),
                    None => {
                        return Err(SimError::invalid(
                            &name,
                            format!("shrinking_ring.bodies: unknown body `{b}`"),
                        ))
                    }
                }
            }
        }
        // Masses.
        let h = scene.scene.height;
        let mass_of = |sp: usize| -> Real {
            let s = &scene.species[sp];
            match dim {
                Dimension::Two => s.density * PI * s.radius * s.radius * h,
                Dimension::Three => s.density * 4.0 / 3.0 * PI * s.radius.powi(3),
            }
        };
        for s in &scene.species {
            if s.radius.is_nan() || s.density.is_nan() || s.radius <= 0.0 || s.density <= 0.0 {
                return Err(SimError::invalid(
                    &name,
                    format!("species `{}` needs radius > 0 and density > 0", s.name),
                ));
            }
        }
        for (k, s) in scene.species.iter().enumerate() {
            let m = mass_of(k);
            if !(m.is_finite() && m > 0.0) {
                return Err(SimError::invalid(
                    &name,
                    format!(
                        "species `{}`: mass = {m:e} kg from radius {} m and density {} kg/m³ (expected > 0 and finite)",
                        s.name, s.radius, s.density
                    ),
                ));
            }
        }
        // The time step, from the stiffest pairing.
        let kappa = if fx.rotation {
            if dim == Dimension::Two {
                0.5
            } else {
                0.4
            }
        } else {
            0.0
        };
        let (k_n, gamma_n, hertz) = match &scene.normal {
            None => (0.0, 0.0, None),
            Some(nc) => match nc.model.as_str() {
                "hooke" => {
                    let k = nc
                        .k_n
                        .ok_or_else(|| SimError::invalid(&name, "[normal] hooke needs k_n"))?;
                    (k, nc.gamma_n, None)
                }
                "hertz" => {
                    let e = nc.youngs_modulus.ok_or_else(|| {
                        SimError::invalid(&name, "[normal] hertz needs youngs_modulus")
                    })?;
                    let nu = nc.poisson_ratio.unwrap_or(0.3);
                    let e_star = e / (2.0 * (1.0 - nu * nu));
                    (0.0, nc.gamma_n, Some(e_star))
                }
                o => {
                    return Err(SimError::invalid(
                        &name,
                        format!("[normal] model = `{o}` (expected hooke or hertz)"),
                    ))
                }
            },
        };
        let k_t = scene.tangential.as_ref().map(|t| t.k_t).unwrap_or(0.0);
        let used: Vec<usize> = {
            let mut u: Vec<usize> = seeds.iter().map(|s| s.species).collect();
            u.sort_unstable();
            u.dedup();
            u
        };
        let mut pairings = Vec::new();
        if fx.normal {
            for (a, &sa) in used.iter().enumerate() {
                for &sb in &used[a..] {
                    let (ma, mb) = (mass_of(sa), mass_of(sb));
                    let (ra, rb) = (scene.species[sa].radius, scene.species[sb].radius);
                    let reff = ra * rb / (ra + rb);
                    let k = match hertz {
                        Some(es) => Hertz {
                            e_star: es,
                            gamma_n,
                        }
                        .stiffness_at(reff, 0.05 * ra.min(rb)),
                        None => k_n,
                    };
                    pairings.push(Pairing {
                        meff: ma * mb / (ma + mb),
                        k_n: k,
                        gamma_n,
                        k_t,
                        kappa,
                    });
                    if !walls.is_empty() || !bodies.is_empty() {
                        for (m, r) in [(ma, ra), (mb, rb)] {
                            let k = match hertz {
                                Some(es) => Hertz {
                                    e_star: es,
                                    gamma_n,
                                }
                                .stiffness_at(r, 0.05 * r),
                                None => k_n,
                            };
                            pairings.push(Pairing {
                                meff: m,
                                k_n: k,
                                gamma_n,
                                k_t,
                                kappa,
                            });
                        }
                    }
                }
            }
        }
        let mut soft_warning = None;
        // Soft contacts: two particles meeting head-on at twice the largest initial speed
        // (particles, walls, glued bodies) overlap at most 2 v √(m_eff/k_n) (undamped
        // linear spring); beyond half the smaller radius they may pass through each other.
        if fx.normal && hertz.is_none() && k_n > 0.0 {
            let mut v_max = seeds.iter().map(|s| s.v.norm()).fold(0.0, Real::max);
            if let Some(w) = &scene.walls {
                for c in &w.cylinder {
                    v_max = v_max.max(c.omega.abs() * c.radius);
                }
            }
            for b in &bodies {
                let reach = seeds
                    .iter()
                    .map(|s| (s.x - b.center).norm())
                    .fold(0.0, Real::max);
                v_max = v_max.max(b.velocity.norm() + b.omega.abs() * reach);
            }
            let mut worst: Option<(Real, Real, String, String)> = None;
            for (a, &sa) in used.iter().enumerate() {
                for &sb in &used[a..] {
                    let (ma, mb) = (mass_of(sa), mass_of(sb));
                    let meff = ma * mb / (ma + mb);
                    let r = scene.species[sa].radius.min(scene.species[sb].radius);
                    let delta = 2.0 * v_max * (meff / k_n).sqrt();
                    if delta > 0.5 * r && worst.as_ref().map_or(true, |w| delta / r > w.0 / w.1) {
                        worst = Some((
                            delta,
                            r,
                            scene.species[sa].name.clone(),
                            scene.species[sb].name.clone(),
                        ));
                    }
                }
            }
            if let Some((delta, r, sa, sb)) = worst {
                soft_warning = Some(format!(
                    "{name}: contacts are very soft: at the largest initial speed ({v_max:e} m/s, met head-on) a {sa}–{sb} pair would overlap by {delta:e} m, {:.2} of the smaller radius {r:e} m; particles may pass through each other (raise k_n)",
                    delta / r
                ));
            }
        }
        let criterion = Criterion::from_pairings(&pairings);
        let mut warnings = Vec::new();
        warnings.extend(soft_warning);
        let dt = match (scene.scene.dt, criterion) {
            (Some(dt), Some(c)) => {
                if dt.is_nan() || dt <= 0.0 {
                    return Err(SimError::invalid(&name, "scene.dt must be positive"));
                }
                if dt > c.limit {
                    return Err(SimError::UnstableDt {
                        scene: name,
                        dt,
                        limit: c.limit,
                        safe: c.safe,
                    });
                }
                if dt > c.warn {
                    warnings.push(format!(
                        "{name}: dt = {dt:e} s is unsafe: the stiffest contact lasts t_c = {:e} s, so a collision takes only {:.1} steps (safe: dt ≤ t_c/{} = {:e} s)",
                        c.t_c,
                        c.t_c / dt,
                        crate::timestep::WARN_STEPS_PER_CONTACT,
                        c.warn
                    ));
                }
                dt
            }
            (Some(dt), None) => dt,
            (None, Some(c)) => c.safe,
            (None, None) => {
                return Err(SimError::invalid(
                    &name,
                    "nothing interacts, so scene.dt must be given",
                ))
            }
        };
        // A step count that does not fit in the 53 bits of a time is no run anyone waits for,
        // and `step_of` would saturate.
        let steps = scene.scene.t_end / dt;
        if steps > MAX_STEPS {
            return Err(SimError::invalid(
                &name,
                format!(
                    "scene.t_end = {} s is {steps:e} steps of dt = {dt:e} s (expected at most {MAX_STEPS:e})",
                    scene.scene.t_end
                ),
            ));
        }
        let smallest = seeds
            .iter()
            .map(|s| scene.species[s.species].radius)
            .fold(f64::INFINITY, f64::min);
        let skin = scene.scene.skin * 2.0 * smallest;
        let (periodic, lo, hi) = match &scene.domain {
            Some(d) => {
                let mut p = [false; 3];
                for (k, &b) in d.periodic.iter().enumerate().take(3) {
                    p[k] = b;
                }
                (p, v3(&d.lo), v3(&d.hi))
            }
            None => ([false; 3], Vector::zeros(), Vector::zeros()),
        };
        if periodic.iter().any(|&p| p) {
            let rmax = seeds
                .iter()
                .map(|s| scene.species[s.species].radius)
                .fold(0.0, f64::max);
            for k in 0..3 {
                if periodic[k] && hi[k] - lo[k] < 3.0 * (2.0 * rmax + skin) {
                    return Err(SimError::invalid(
                        &name,
                        format!(
                            "periodic axis {k} is shorter than three neighbour cells ({} m)",
                            3.0 * (2.0 * rmax + skin)
                        ),
                    ));
                }
            }
        }
        let gravity = scene.gravity.as_ref().map(|g| v3(&g.g));
        let kinds: Vec<u32> = seeds.iter().map(|s| s.species as u32 + 1).collect();
        let build = BuildArgs {
            seeds: &seeds,
            scene,
            mass_of: &mass_of,
            bodies,
            rings,
            walls,
            gravity,
            periodic,
            lo,
            hi,
            dt,
            skin,
        };
        let mu = scene.tangential.as_ref().map(|t| t.mu).unwrap_or(0.0);
        let gamma_t = scene.tangential.as_ref().map(|t| t.gamma_t).unwrap_or(0.0);
        let cs = CundallStrack { k_t, gamma_t, mu };
        let mu_r = scene.rolling.as_ref().map(|r| r.mu_r).unwrap_or(0.0);
        let engine: Box<dyn Engine> = match dim {
            Dimension::Two => dispatch::<Dim2>(&fx, hertz, k_n, gamma_n, cs, mu_r, build),
            Dimension::Three => dispatch::<Dim3>(&fx, hertz, k_n, gamma_n, cs, mu_r, build),
        };
        let mut resolved = scene.clone();
        resolved.scene.dt = Some(dt);
        resolved.particles = ParticleSources {
            explicit: Some(explicit_of(&seeds, scene)),
            ..Default::default()
        };
        // Fixed particles are resolved into the body list of the explicit particles.
        if scene.fixed.is_some() {
            let g = resolved.glued.get_or_insert_with(Default::default);
            g.body.push(crate::scene::Body {
                name: "fixed".into(),
                center: vec![],
                omega: 0.0,
                velocity: vec![],
            });
            resolved.fixed = None;
        }
        Ok(Simulation {
            scene: scene.clone(),
            resolved,
            engine,
            criterion,
            warnings,
            kinds,
            k_n,
            k_t,
            initial_pending: true,
        })
    }

    /// The scene as given.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }
    /// The scene with every generator expanded and dt fixed: running it again gives the
    /// same run.
    pub fn resolved_scene(&self) -> &Scene {
        &self.resolved
    }
    /// The time-step criterion of the scene's stiffest contact (None without contacts).
    pub fn criterion(&self) -> Option<Criterion> {
        self.criterion
    }
    /// Warnings about the scene (an unsafe dt).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    pub fn dt(&self) -> Real {
        self.engine.dt()
    }
    pub fn step(&self) -> u64 {
        self.engine.step()
    }
    pub fn time(&self) -> Real {
        self.engine.step() as Real * self.engine.dt()
    }
    pub fn particle_count(&self) -> usize {
        self.engine.n()
    }
    /// Neighbour-list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.engine.rebuilds()
    }
    /// Wall-clock seconds spent so far in: integration, neighbour-list rebuilds, pair
    /// forces, and the per-particle gather (walls, gravity).
    pub fn phase_seconds(&self) -> [f64; 4] {
        self.engine.phase_seconds()
    }
    /// Pairs in the neighbour list (touching or within the skin).
    pub fn pair_count(&self) -> usize {
        self.engine.pair_count()
    }
    /// How long the threads of the stepper's team spin, then yield, at their barrier
    /// before they sleep (tests: no patience makes the team hand over to the rayon passes
    /// and back; the bits do not change).
    #[doc(hidden)]
    pub fn set_team_patience(&mut self, spin: std::time::Duration, yield_for: std::time::Duration) {
        self.engine.set_team_patience(spin, yield_for)
    }
    /// Advances n steps.
    pub fn advance(&mut self, n: u64) {
        self.engine.advance(n)
    }

    /// The first particle (lowest id) whose position, velocity or spin is not finite.
    pub fn non_finite(&self) -> Option<(u64, &'static str)> {
        self.engine.non_finite().map(|(id, what, _)| (id, what))
    }

    /// Advances n steps like [`Simulation::advance`], then checks that every particle's
    /// state is finite. Where one is not, the n steps are replayed one by one from the
    /// state before them (bit-identically, as a restart is), and the error names the first
    /// step and particle that went non-finite; the simulation is left at the end of the n
    /// steps. The check is one pass over the particles per call, so call it with blocks
    /// of many steps.
    pub fn advance_checked(&mut self, n: u64) -> Result<(), SimError> {
        let mut before = ByteWriter::new();
        self.engine.save(&mut before);
        self.engine.advance(n);
        if self.engine.non_finite().is_none() {
            return Ok(());
        }
        let before = before.finish();
        let mut replay = Simulation::new(&self.scene)?;
        replay
            .engine
            .load(&mut ByteReader::new(&before))
            .map_err(|m| SimError::invalid(&self.scene.scene.name, m))?;
        let found = loop {
            replay.engine.advance(1);
            if let Some(bad) = replay.engine.non_finite() {
                break Some((replay.step(), bad));
            }
            if replay.step() >= self.step() {
                break None;
            }
        };
        // The replay agrees with the run; if it somehow did not, the end of the block is
        // still a step at which the state is not finite.
        let (step, (id, what, others)) = match found {
            Some(f) => f,
            None => (
                self.step(),
                self.engine.non_finite().expect("checked above"),
            ),
        };
        Err(SimError::NonFinite {
            scene: self.scene.scene.name.clone(),
            step,
            time: step as Real * self.dt(),
            id,
            what,
            others,
        })
    }
    /// The step count at which time t is reached (rounded to the nearest step).
    pub fn step_of(&self, t: Real) -> u64 {
        (t / self.engine.dt()).round().max(0.0) as u64
    }
    /// Fills `s` with the current state, reusing its buffers: particles (with a `fixed`
    /// flag for glued and fixed ones), every touching pair in `contacts` and every
    /// particle–wall contact in `walls`, with the values the LIGGGHTS files carry.
    pub fn snapshot(&self, s: &mut Snapshot) {
        self.engine.fill(s, &self.kinds)
    }
    /// Energies and momenta of the free particles.
    pub fn balance(&self) -> Balance {
        self.engine.balance(self.k_n, self.k_t)
    }

    /// Runs to step `end`, calling `each` with a snapshot at every output time of the
    /// scene (`output.start + k · output.every`, the initial state included when that is
    /// an output time) and at `end`: the snapshots the files of `granavg simulate` hold.
    /// `each` returns false to stop.
    pub fn run<F>(&mut self, end: u64, snap: &mut Snapshot, mut each: F)
    where
        F: FnMut(&Simulation, &Snapshot) -> bool,
    {
        while self.next_snapshot(end, snap) {
            if !each(self, snap) {
                return;
            }
        }
    }

    /// A lending iterator over the output times: fills `snap` with the next snapshot and
    /// returns true, false once `end` has been reached. The first call on a new
    /// simulation yields the initial state (t = 0) when that is an output time, as the
    /// files have it (`dump.0`); every later call advances to the next output step (or
    /// `end`) first.
    ///
    /// ```no_run
    /// # let scene = granavg_sim::builtin::scene("couette-quick").unwrap();
    /// # let mut sim = granavg_sim::Simulation::new(&scene).unwrap();
    /// let end = sim.step_of(scene.scene.t_end);
    /// let mut snap = granavg_model::Snapshot::default();
    /// while sim.next_snapshot(end, &mut snap) {
    ///     // average `snap` here, exactly as if it had been read from the files
    /// }
    /// ```
    pub fn next_snapshot(&mut self, end: u64, snap: &mut Snapshot) -> bool {
        if std::mem::take(&mut self.initial_pending) && self.step() == 0 && self.is_output_step(0) {
            self.snapshot(snap);
            return true;
        }
        if self.step() >= end {
            return false;
        }
        let next = self.next_output(end);
        self.advance(next - self.step());
        self.snapshot(snap);
        true
    }

    /// The next output step after the current one, at most `end`.
    pub fn next_output(&self, end: u64) -> u64 {
        let o = &self.scene.output;
        let now = self.step();
        if o.every <= 0.0 {
            return end;
        }
        let first = self.step_of(o.start);
        let every = self.step_of(o.every).max(1);
        let next = if now < first {
            first
        } else {
            first + ((now - first) / every + 1) * every
        };
        next.min(end).max(now + 1)
    }

    /// Whether `step` is an output step of the scene.
    pub fn is_output_step(&self, step: u64) -> bool {
        let o = &self.scene.output;
        if o.every <= 0.0 {
            return false;
        }
        let first = self.step_of(o.start);
        let every = self.step_of(o.every).max(1);
        step >= first && (step - first) % every == 0
    }

    /// The state, as bytes that [`Simulation::resume`] continues from bit-identically.
    pub fn save(&self) -> Vec<u8> {
        let mut w = ByteWriter::new();
        w.bytes(crate::restart::MAGIC);
        w.bytes(self.resolved.to_toml().as_bytes());
        self.engine.save(&mut w);
        w.finish()
    }

    /// Continues from a restart made by [`Simulation::save`] of the same scene.
    pub fn resume(
        scene: &Scene,
        bytes: &[u8],
        path: &std::path::Path,
    ) -> Result<Simulation, SimError> {
        let err = |m: String| SimError::Restart {
            path: path.to_path_buf(),
            message: m,
        };
        let mut sim = Simulation::new(scene)?;
        let mut r = ByteReader::new(bytes);
        let magic = r.bytes().map_err(err)?;
        if magic != crate::restart::MAGIC {
            return Err(err("not a granavg-sim restart file".into()));
        }
        let toml = r.bytes().map_err(err)?;
        if toml != sim.resolved.to_toml().as_bytes() {
            return Err(err(format!(
                "written for a different scene than `{}` (or different scene parameters)",
                scene.scene.name
            )));
        }
        sim.engine.load(&mut r).map_err(err)?;
        sim.initial_pending = false;
        Ok(sim)
    }
}

/// The most steps a scene may ask for: 2^53, beyond which step counts and times part.
const MAX_STEPS: f64 = 9_007_199_254_740_992.0;

fn v3(v: &[f64]) -> Vector {
    Vector::new(
        v.first().copied().unwrap_or(0.0),
        v.get(1).copied().unwrap_or(0.0),
        v.get(2).copied().unwrap_or(0.0),
    )
}

fn explicit_of(seeds: &[Seed], scene: &Scene) -> Explicit {
    let d = scene.scene.dimension as usize;
    let mut e = Explicit::default();
    for s in seeds {
        e.species.push(scene.species[s.species].name.clone());
        e.x.push(s.x.iter().take(d).copied().collect());
        e.v.push(s.v.iter().take(d).copied().collect());
        e.omega.push(if d == 2 {
            vec![s.omega.z]
        } else {
            s.omega.iter().copied().collect()
        });
        e.body.push(match s.body {
            None => String::new(),
            Some(b) => scene
                .glued
                .as_ref()
                .and_then(|g| g.body.get(b))
                .map(|b| b.name.clone())
                .unwrap_or_else(|| "fixed".into()),
        });
    }
    e
}

struct BuildArgs<'a> {
    seeds: &'a [Seed],
    scene: &'a Scene,
    mass_of: &'a dyn Fn(usize) -> Real,
    bodies: Vec<BodyMotion>,
    rings: Vec<RingMotion>,
    walls: Vec<WallGeom>,
    gravity: Option<Vector>,
    periodic: [bool; 3],
    lo: Vector,
    hi: Vector,
    dt: Real,
    skin: Real,
}

impl Hertz {
    fn stiffness_at(&self, reff: Real, delta: Real) -> Real {
        crate::contact_law::NormalLaw::stiffness(self, reff, delta)
    }
}

/// Picks the one monomorphised stepper for the effects the scene names.
fn dispatch<D: Dim>(
    fx: &EffectSet,
    hertz: Option<Real>,
    k_n: Real,
    gamma_n: Real,
    cs: CundallStrack,
    mu_r: Real,
    b: BuildArgs<'_>,
) -> Box<dyn Engine> {
    macro_rules! spin {
        ($n:expr, $t:expr) => {
            if fx.rolling {
                make::<D, _>(
                    Law {
                        normal: $n,
                        tangential: $t,
                        spin: SpinRolling { mu_r },
                    },
                    b,
                )
            } else if fx.rotation {
                make::<D, _>(
                    Law {
                        normal: $n,
                        tangential: $t,
                        spin: Spin,
                    },
                    b,
                )
            } else {
                make::<D, _>(
                    Law {
                        normal: $n,
                        tangential: $t,
                        spin: NoSpin,
                    },
                    b,
                )
            }
        };
    }
    macro_rules! tang {
        ($n:expr) => {
            if fx.tangential {
                spin!($n, cs)
            } else {
                spin!($n, Frictionless)
            }
        };
    }
    if !fx.normal {
        return make::<D, _>(NoContact, b);
    }
    match hertz {
        Some(e_star) => tang!(Hertz { e_star, gamma_n }),
        None => tang!(Hooke { k_n, gamma_n }),
    }
}

fn make<D: Dim, L: ContactLaw<D>>(law: L, b: BuildArgs<'_>) -> Box<dyn Engine> {
    let n = b.seeds.len();
    let mut body = Vec::with_capacity(n);
    for s in b.seeds {
        body.push(s.body.map(|x| x as u32).unwrap_or(FREE));
    }
    let init = Init::<D> {
        id: (1..=n as u64).collect(),
        species: b.seeds.iter().map(|s| s.species as u32).collect(),
        body,
        x: b.seeds.iter().map(|s| D::from_model(&s.x)).collect(),
        v: b.seeds.iter().map(|s| D::from_model(&s.v)).collect(),
        w: b.seeds
            .iter()
            .map(|s| D::ang_from_model(&s.omega))
            .collect(),
        radius: b
            .seeds
            .iter()
            .map(|s| b.scene.species[s.species].radius)
            .collect(),
        mass: b.seeds.iter().map(|s| (b.mass_of)(s.species)).collect(),
        bodies: b.bodies,
        rings: b.rings,
        walls: b.walls,
        gravity: b.gravity.map(|g| D::from_model(&g)),
        periodic: b.periodic,
        lo: b.lo,
        hi: b.hi,
        dt: b.dt,
        skin: b.skin,
    };
    Box::new(Stepper::new(law, init))
}

impl<D: Dim, L: ContactLaw<D>> Engine for Stepper<D, L> {
    fn advance(&mut self, n: u64) {
        Stepper::advance(self, n)
    }
    fn step(&self) -> u64 {
        self.step
    }
    fn dt(&self) -> Real {
        self.dt
    }
    fn n(&self) -> usize {
        Stepper::n(self)
    }
    fn rebuilds(&self) -> u64 {
        self.rebuilds
    }
    fn phase_seconds(&self) -> [f64; 4] {
        self.phase_seconds
    }
    fn pair_count(&self) -> usize {
        Stepper::pair_count(self)
    }
    fn set_team_patience(&mut self, spin: std::time::Duration, yield_for: std::time::Duration) {
        self.team_patience = crate::team::Patience { spin, yield_for };
    }
    fn non_finite(&self) -> Option<(u64, &'static str, usize)> {
        let finite = |v: &Vector| v.iter().all(|c| c.is_finite());
        let mut first = None;
        let mut count = 0;
        for &pos in &self.pos_of_id {
            let i = pos as usize;
            let what = if !finite(&D::to_model(&self.x[i])) {
                "position"
            } else if !finite(&D::to_model(&self.v[i])) {
                "velocity"
            } else if !finite(&D::ang_to_model(&self.w[i])) {
                "angular velocity"
            } else {
                continue;
            };
            count += 1;
            first.get_or_insert((self.id[i], what));
        }
        first.map(|(id, what)| (id, what, count - 1))
    }

    fn fill(&self, s: &mut Snapshot, kinds: &[u32]) {
        s.clear();
        s.timestep = self.step;
        s.time = Some(self.time());
        s.dimension = D::DIMENSION;
        s.sim_box = self.sim_box();
        let p = &mut s.particles;
        p.set_all_absent();
        p.kind.start();
        p.radius.start();
        p.mass.start();
        p.velocity.start();
        p.omega.start();
        p.force.start();
        p.torque.start();
        p.fixed.start();
        let periodic = self.periodic.iter().any(|&b| b);
        if periodic {
            p.image.start();
        }
        // Rows in id order, whatever order the stepper keeps the particles in.
        for (k, &pos) in self.pos_of_id.iter().enumerate() {
            let i = pos as usize;
            p.id.push(self.id[i]);
            // The model keeps unwrapped positions where there are image flags.
            let unwrap = if periodic {
                self.unwrap_offset(i)
            } else {
                Vector::zeros()
            };
            p.position.push(D::to_model(&self.x[i]) + unwrap);
            p.kind.push(kinds[k]);
            p.radius.push(self.radius[i]);
            p.mass.push(self.mass[i]);
            p.velocity.push(D::to_model(&self.v[i]));
            p.omega.push(D::ang_to_model(&self.w[i]));
            p.force.push(D::to_model(&self.f[i]));
            p.torque.push(D::ang_to_model(&self.tq[i]));
            p.fixed.push(self.body[i] != FREE);
            if periodic {
                p.image.push(self.image[i]);
            }
        }
        s.has_contacts = true;
        // Touching pairs, id1 < id2, sorted by (id1, id2).
        let mut rows: Vec<(u64, u64, u32, u32)> = Vec::new();
        for (b, k) in self.pair_slots() {
            let blk = &self.blocks[b];
            let pr = blk.pairs[k];
            let (i, j) = (pr.i as usize, pr.j as usize);
            let mut del = self.x[i] - self.x[j];
            if periodic {
                del += blk.shift[k];
            }
            if del.norm_sq() >= pr.radsum * pr.radsum {
                continue;
            }
            let (a, c) = (self.id[i], self.id[j]);
            rows.push((a.min(c), a.max(c), b as u32, k as u32));
        }
        rows.sort_unstable();
        let c = &mut s.contacts;
        start_contact_columns(c);
        for &(_, _, b, k) in &rows {
            let blk = &self.blocks[b as usize];
            let k = k as usize;
            let pr = blk.pairs[k];
            let o = &blk.pout[k];
            let mut shift = if periodic {
                D::to_model(&blk.shift[k])
            } else {
                Vector::zeros()
            };
            let mut force = D::to_model(&o.force);
            let mut torque = D::ang_to_model(&o.torque_i);
            let mut hist = if L::HISTORY {
                D::to_model(&blk.hist[k])
            } else {
                Vector::zeros()
            };
            let (mut i, mut j) = (pr.i as usize, pr.j as usize);
            if self.id[i] > self.id[j] {
                // Seen from the other particle: every vector of the pair turns round.
                std::mem::swap(&mut i, &mut j);
                shift = -shift;
                force = -force;
                torque = D::ang_to_model(&o.torque_j);
                hist = -hist;
            }
            let xi = D::to_model(&self.x[i]);
            let del = xi - D::to_model(&self.x[j]) + shift;
            let (ri, rj) = (self.radius[i], self.radius[j]);
            let r = del.norm();
            // The image of j that touches i.
            let xj = xi - del;
            // LIGGGHTS projects the force on (x_j − x_i)/|x_j − x_i|.
            let normal = -del / r;
            let fnv = normal * force.dot(&normal);
            c.id1.push(self.id[i]);
            c.partner.push(Partner::Particle(self.id[j]));
            // LIGGGHTS writes both positions wrapped into the box, the contact point from
            // the image of j next to i.
            c.pos1.push(xi);
            c.pos2.push(D::to_model(&self.x[j]));
            c.vel1.push(D::to_model(&self.v[i]));
            c.vel2.push(D::to_model(&self.v[j]));
            c.periodic.push(periodic && shift != Vector::zeros());
            c.force.push(force);
            c.force_normal.push(fnv);
            c.force_tangential.push(force - fnv);
            c.torque.push(torque);
            c.history.push(hist);
            let rsq = r * r;
            c.area.push(
                -PI / 4.0 * ((r - ri - rj) * (r + ri - rj) * (r - ri + rj) * (r + ri + rj)) / rsq,
            );
            c.overlap.push(ri + rj - r);
            c.contact_point.push((xi * rj + xj * ri) / (ri + rj));
        }
        let w = &mut s.walls;
        start_contact_columns(w);
        let nw = self.walls.len();
        let t = self.time();
        for &pos in &self.pos_of_id {
            let i = pos as usize;
            if self.body[i] != FREE {
                continue;
            }
            let xi = D::to_model(&self.x[i]);
            for (k, wall) in self.walls.iter().enumerate() {
                let Some((delta, en, vw)) =
                    crate::stepper::wall_geometry(wall, &self.rings, t, &xi, self.radius[i])
                else {
                    continue;
                };
                let o = &self.wall_out[i * nw + k];
                let force = D::to_model(&o.force);
                let fnv = en * force.dot(&en);
                let cp = xi - en * (self.radius[i] - delta);
                w.id1.push(self.id[i]);
                w.partner.push(Partner::Wall(k as u32));
                w.pos1.push(xi);
                w.pos2.push(cp);
                w.vel1.push(D::to_model(&self.v[i]));
                w.vel2.push(vw);
                w.periodic.push(false);
                w.force.push(force);
                w.force_normal.push(fnv);
                w.force_tangential.push(force - fnv);
                w.torque.push(D::ang_to_model(&o.torque_i));
                w.history.push(if L::HISTORY {
                    D::to_model(&self.wall_hist[i * nw + k])
                } else {
                    Vector::zeros()
                });
                let dist = self.radius[i] - delta;
                w.area
                    .push((self.radius[i] * self.radius[i] - dist * dist) * PI);
                w.overlap.push(delta);
                w.contact_point.push(cp);
            }
        }
    }

    // Layout (restart v1): step, n, rebuilds; x, v, f, x_ref, ω, τ, image flags, all in the
    // stepper's particle order; the pair list (i, j in that order), its image shifts,
    // springs and forces; wall forces and springs. Then what v1 files written before the
    // particles were sorted lack: the ids in the stepper's order and the step of the last
    // list build. A file without them is in id order, and its list is rebuilt on loading.
    fn save(&self, w: &mut ByteWriter) {
        w.u64(self.step);
        w.u64(self.n() as u64);
        w.u64(self.rebuilds);
        for v in [&self.x, &self.v, &self.f] {
            for x in v.iter() {
                w.vec(&D::to_model(x));
            }
        }
        for x in self.x_ref() {
            w.vec(&D::to_model(x));
        }
        for v in [&self.w, &self.tq] {
            for x in v.iter() {
                w.vec(&D::ang_to_model(x));
            }
        }
        for im in &self.image {
            for &k in im {
                w.u64(k as i64 as u64);
            }
        }
        w.u64(self.pair_count() as u64);
        for (b, k) in self.pair_slots() {
            let p = &self.blocks[b].pairs[k];
            w.u64(p.i as u64);
            w.u64(p.j as u64);
        }
        for (b, k) in self.pair_slots() {
            if let Some(x) = self.blocks[b].shift.get(k) {
                w.vec(&D::to_model(x));
            }
        }
        if L::HISTORY {
            for (b, k) in self.pair_slots() {
                w.vec(&D::to_model(&self.blocks[b].hist[k]));
            }
        }
        let outs = self
            .pair_slots()
            .map(|(b, k)| &self.blocks[b].pout[k])
            .chain(self.wall_out.iter());
        for o in outs {
            w.vec(&D::to_model(&o.force));
            w.vec(&D::ang_to_model(&o.torque_i));
            w.vec(&D::ang_to_model(&o.torque_j));
        }
        for x in &self.wall_hist {
            w.vec(&D::to_model(x));
        }
        for &id in &self.id {
            w.u64(id);
        }
        w.u64(self.ref_step());
    }

    fn load(&mut self, r: &mut ByteReader) -> Result<(), String> {
        self.step = r.u64()?;
        let n = r.u64()? as usize;
        if n != self.n() {
            return Err(format!("holds {n} particles, the scene has {}", self.n()));
        }
        self.rebuilds = r.u64()?;
        let vecs = |out: &mut Vec<D::Vect>, r: &mut ByteReader| -> Result<(), String> {
            for x in out.iter_mut() {
                *x = D::from_model(&r.vec()?);
            }
            Ok(())
        };
        vecs(&mut self.x, r)?;
        vecs(&mut self.v, r)?;
        vecs(&mut self.f, r)?;
        let mut xr = self.x.clone();
        vecs(&mut xr, r)?;
        self.set_x_ref(xr);
        for out in [&mut self.w, &mut self.tq] {
            for x in out.iter_mut() {
                *x = D::ang_from_model(&r.vec()?);
            }
        }
        for im in self.image.iter_mut() {
            for k in im.iter_mut() {
                *k = r.u64()? as i64 as i32;
            }
        }
        let np = r.u64()? as usize;
        let mut pairs = Vec::with_capacity(np.min(1 << 24));
        for _ in 0..np {
            let (i, j) = (r.u64()?, r.u64()?);
            if i as usize >= n || j as usize >= n || i >= j {
                return Err("pair list names a particle beyond the scene".into());
            }
            pairs.push((i as u32, j as u32));
        }
        if pairs.windows(2).any(|p| p[0] >= p[1]) {
            return Err("pair list is not sorted".into());
        }
        let read_vecs = |r: &mut ByteReader| -> Result<Vec<D::Vect>, String> {
            (0..np)
                .map(|_| r.vec().map(|v| D::from_model(&v)))
                .collect()
        };
        let shift = if self.periodic.iter().any(|&p| p) {
            read_vecs(r)?
        } else {
            Vec::new()
        };
        let hist = if L::HISTORY {
            read_vecs(r)?
        } else {
            Vec::new()
        };
        let read_out = |r: &mut ByteReader| -> Result<PairOut<D>, String> {
            Ok(PairOut {
                force: D::from_model(&r.vec()?),
                torque_i: D::ang_from_model(&r.vec()?),
                torque_j: D::ang_from_model(&r.vec()?),
            })
        };
        let pout = (0..np)
            .map(|_| read_out(r))
            .collect::<Result<Vec<_>, _>>()?;
        for k in 0..self.wall_out.len() {
            self.wall_out[k] = read_out(r)?;
        }
        for k in 0..self.wall_hist.len() {
            self.wall_hist[k] = D::from_model(&r.vec()?);
        }
        let sorted = !r.at_end();
        let (ids, ref_step) = if sorted {
            let ids = (0..n).map(|_| r.u64()).collect::<Result<Vec<_>, _>>()?;
            (ids, r.u64()?)
        } else {
            ((1..=n as u64).collect(), self.step)
        };
        if !r.at_end() {
            return Err("trailing bytes after the state".into());
        }
        self.order_constants(&ids)?;
        self.set_pairs(&pairs, &shift, &hist, &pout, ref_step);
        if !sorted {
            self.rebuild();
        }
        Ok(())
    }

    fn balance(&self, k_n: Real, k_t: Real) -> Balance {
        let mut kinetic = 0.0;
        let mut momentum = Vector::zeros();
        let mut angular = Vector::zeros();
        let kappa = if D::D == 2 { 0.5 } else { 0.4 };
        for &pos in &self.pos_of_id {
            let i = pos as usize;
            if self.body[i] != FREE {
                continue;
            }
            let m = self.mass[i];
            let v = D::to_model(&self.v[i]);
            let x = D::to_model(&self.x[i]) + self.unwrap_offset(i);
            let w = D::ang_to_model(&self.w[i]);
            let inertia = kappa * m * self.radius[i] * self.radius[i];
            kinetic += 0.5 * m * v.norm_squared() + 0.5 * inertia * w.norm_squared();
            momentum += v * m;
            angular += x.cross(&(v * m)) + w * inertia;
        }
        let mut elastic = 0.0;
        for (b, k) in self.pair_slots() {
            let blk = &self.blocks[b];
            let p = blk.pairs[k];
            let (i, j) = (p.i as usize, p.j as usize);
            let mut del = self.x[i] - self.x[j];
            if !blk.shift.is_empty() {
                del += blk.shift[k];
            }
            let d = p.radsum - del.norm_sq().sqrt();
            if d > 0.0 {
                elastic += 0.5 * k_n * d * d;
                if L::HISTORY {
                    elastic += 0.5 * k_t * blk.hist[k].norm_sq();
                }
            }
        }
        let t = self.time();
        for i in 0..self.n() {
            for (k, wall) in self.walls.iter().enumerate() {
                if let Some((d, _, _)) = crate::stepper::wall_geometry(
                    wall,
                    &self.rings,
                    t,
                    &D::to_model(&self.x[i]),
                    self.radius[i],
                ) {
                    elastic += 0.5 * k_n * d * d;
                    if L::HISTORY {
                        elastic += 0.5 * k_t * self.wall_hist[i * self.walls.len() + k].norm_sq();
                    }
                }
            }
        }
        Balance {
            kinetic,
            elastic,
            momentum,
            angular_momentum: angular,
        }
    }
}

fn start_contact_columns(c: &mut granavg_model::Contacts) {
    c.set_all_absent();
    c.pos1.start();
    c.pos2.start();
    c.vel1.start();
    c.vel2.start();
    c.periodic.start();
    c.force.start();
    c.force_normal.start();
    c.force_tangential.start();
    c.torque.start();
    c.history.start();
    c.area.start();
    c.overlap.start();
    c.contact_point.start();
}

impl<D: Dim, L: ContactLaw<D>> Stepper<D, L> {
    /// The box the particle dumps report: the periodic box, or a box around everything.
    fn sim_box(&self) -> SimBox {
        let mut lo = Vector::repeat(f64::INFINITY);
        let mut hi = Vector::repeat(f64::NEG_INFINITY);
        for (x, r) in self.x.iter().zip(&self.radius) {
            let p = D::to_model(x);
            lo = lo.inf(&(p - Vector::repeat(*r)));
            hi = hi.sup(&(p + Vector::repeat(*r)));
        }
        for w in &self.walls {
            if let WallGeom::Cylinder {
                center,
                radius,
                ring,
                ..
            } = w
            {
                let rad = match ring {
                    Some(k) => self.rings[*k].at(self.time()).0,
                    None => *radius,
                };
                lo = lo.inf(&(center - Vector::new(rad, rad, 0.0)));
                hi = hi.sup(&(center + Vector::new(rad, rad, 0.0)));
            }
        }
        let mut periodic = self.periodic;
        for k in 0..3 {
            if self.periodic[k] {
                lo[k] = self.lo[k];
                hi[k] = self.hi[k];
            }
        }
        if D::D == 2 {
            // LAMMPS requires a periodic z in 2D; the discs sit at z = 0 in a unit slab.
            lo.z = -0.5;
            hi.z = 0.5;
            periodic[2] = true;
        }
        let mut b = SimBox::orthogonal(lo, hi, periodic);
        for k in 0..3 {
            if !periodic[k] {
                b.boundary[k] = [Boundary::Fixed; 2];
            }
        }
        b
    }

    fn unwrap_offset(&self, i: usize) -> Vector {
        let l = self.hi - self.lo;
        Vector::new(
            self.image[i][0] as Real * l.x,
            self.image[i][1] as Real * l.y,
            self.image[i][2] as Real * l.z,
        )
    }
}

#[allow(dead_code)]
fn _assert_arith<T: Arith>() {}
