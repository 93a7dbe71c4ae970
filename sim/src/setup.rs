//! Expands a scene's particle generators into one list, in the model's three-component
//! vectors (z = 0 and ω = (0, 0, ω_z) in 2D).

use crate::scene::{Annulus, Lattice, Ring, Scene};
use crate::SimError;
use granavg_model::{Real, Vector};
use std::f64::consts::PI;

/// One particle before the simulation starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Seed {
    pub species: usize,
    pub x: Vector,
    pub v: Vector,
    pub omega: Vector,
    /// Index into the scene's glued bodies, or `None` for a free particle.
    pub body: Option<usize>,
}

/// A deterministic generator (splitmix64), so a scene is the same on every machine.
#[derive(Debug, Clone)]
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }
    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

fn vec_of(v: &[f64], what: &str, scene: &str) -> Result<Vector, SimError> {
    match v.len() {
        0 => Ok(Vector::zeros()),
        1 => Ok(Vector::new(0.0, 0.0, v[0])),
        2 => Ok(Vector::new(v[0], v[1], 0.0)),
        3 => Ok(Vector::new(v[0], v[1], v[2])),
        n => Err(SimError::invalid(
            scene,
            format!("{what} has {n} components (expected 2 or 3)"),
        )),
    }
}

/// The scene's particles, generators expanded.
pub fn expand(scene: &Scene) -> Result<Vec<Seed>, SimError> {
    let name = scene.scene.name.as_str();
    let species_of = |s: &str| -> Result<usize, SimError> {
        scene
            .species
            .iter()
            .position(|sp| sp.name == s)
            .ok_or_else(|| SimError::invalid(name, format!("unknown species `{s}`")))
    };
    let body_of = |b: &Option<String>| -> Result<Option<usize>, SimError> {
        match b.as_deref() {
            None | Some("") => Ok(None),
            Some(n) => scene
                .glued
                .as_ref()
                .and_then(|g| g.body.iter().position(|x| x.name == n))
                .map(Some)
                .ok_or_else(|| {
                    SimError::invalid(
                        name,
                        format!("unknown glued body `{n}` (add it to [[glued.body]])"),
                    )
                }),
        }
    };
    let mut out = Vec::new();
    for l in &scene.particles.lattice {
        lattice(
            l,
            scene,
            species_of(&l.species)?,
            body_of(&l.body)?,
            &mut out,
        )?;
    }
    let mut rng = SplitMix(scene.scene.seed ^ 0x5EED);
    for a in &scene.particles.annulus {
        annulus(a, scene, &species_of, &mut rng, &mut out)?;
    }
    for r in &scene.particles.ring {
        ring(r, species_of(&r.species)?, body_of(&r.body)?, &mut out);
    }
    if let Some(e) = &scene.particles.explicit {
        let n = e.x.len();
        if e.species.len() != n {
            return Err(SimError::invalid(
                name,
                format!(
                    "particles.explicit: {} species for {n} positions",
                    e.species.len()
                ),
            ));
        }
        for k in 0..n {
            let body = match e.body.get(k) {
                Some(b) => body_of(&Some(b.clone()))?,
                None => None,
            };
            out.push(Seed {
                species: species_of(&e.species[k])?,
                x: vec_of(&e.x[k], "particles.explicit.x", name)?,
                v: vec_of(
                    e.v.get(k).map(|v| v.as_slice()).unwrap_or(&[]),
                    "particles.explicit.v",
                    name,
                )?,
                omega: vec_of(
                    e.omega.get(k).map(|v| v.as_slice()).unwrap_or(&[]),
                    "particles.explicit.omega",
                    name,
                )?,
                body,
            });
        }
    }
    if out.is_empty() {
        return Err(SimError::invalid(name, "the scene has no particles"));
    }
    Ok(out)
}

fn lattice(
    l: &Lattice,
    scene: &Scene,
    species: usize,
    body: Option<usize>,
    out: &mut Vec<Seed>,
) -> Result<(), SimError> {
    let name = scene.scene.name.as_str();
    let o = vec_of(&l.origin, "lattice.origin", name)?;
    let v0 = vec_of(&l.velocity, "lattice.velocity", name)?;
    let spin = vec_of(&l.spin, "lattice.spin", name)?;
    let mut grad = nalgebra::Matrix3::<Real>::zeros();
    for (a, row) in l.velocity_gradient.iter().enumerate().take(3) {
        for (b, &g) in row.iter().enumerate().take(3) {
            grad[(a, b)] = g;
        }
    }
    let s = l.spacing;
    let c = |k: usize| l.cells.get(k).copied().unwrap_or(1);
    let mut sites = Vec::new();
    match l.kind.as_str() {
        "hex" => {
            // Rows of spacing s·√3/2, every other row shifted by s/2.
            for j in 0..c(1) {
                for i in 0..c(0) {
                    let shift = if j % 2 == 1 { 0.5 * s } else { 0.0 };
                    sites.push(Vector::new(
                        i as Real * s + shift,
                        j as Real * s * 3f64.sqrt() / 2.0,
                        0.0,
                    ));
                }
            }
        }
        "square" => {
            for j in 0..c(1) {
                for i in 0..c(0) {
                    sites.push(Vector::new(i as Real * s, j as Real * s, 0.0));
                }
            }
        }
        "cubic" => {
            for k in 0..c(2) {
                for j in 0..c(1) {
                    for i in 0..c(0) {
                        sites.push(Vector::new(i as Real, j as Real, k as Real) * s);
                    }
                }
            }
        }
        "fcc" => {
            let a = s * 2f64.sqrt();
            let basis = [
                Vector::new(0.0, 0.0, 0.0),
                Vector::new(0.5, 0.5, 0.0),
                Vector::new(0.5, 0.0, 0.5),
                Vector::new(0.0, 0.5, 0.5),
            ];
            for k in 0..c(2) {
                for j in 0..c(1) {
                    for i in 0..c(0) {
                        for b in &basis {
                            sites.push((Vector::new(i as Real, j as Real, k as Real) + b) * a);
                        }
                    }
                }
            }
        }
        other => {
            return Err(SimError::invalid(
                name,
                format!("unknown lattice kind `{other}` (hex, square, fcc, cubic)"),
            ))
        }
    }
    for p in sites {
        out.push(Seed {
            species,
            x: o + p,
            v: v0 + grad * p,
            omega: spin,
            body,
        });
    }
    Ok(())
}

/// Fills an annulus at random without overlaps: hexagonal sites a little wider than the
/// largest particle, shuffled, and each species drawn at random onto them.
fn annulus(
    a: &Annulus,
    scene: &Scene,
    species_of: &dyn Fn(&str) -> Result<usize, SimError>,
    rng: &mut SplitMix,
    out: &mut Vec<Seed>,
) -> Result<(), SimError> {
    let name = scene.scene.name.as_str();
    let mut kinds = Vec::new();
    for (s, n) in &a.counts {
        let k = species_of(s)?;
        kinds.extend(std::iter::repeat(k).take(*n));
    }
    let rmax = kinds
        .iter()
        .map(|&k| scene.species[k].radius)
        .fold(0.0, f64::max);
    let s = a.spacing.unwrap_or(2.0 * rmax * 1.02);
    // Sites keep this far from both rims.
    let margin = if a.spacing.is_some() {
        0.5 * s
    } else {
        rmax * 1.02
    };
    let h = s * 3f64.sqrt() / 2.0;
    let mut sites = Vec::new();
    let nr = (a.r_max / h).ceil() as i64 + 1;
    let nc = (a.r_max / s).ceil() as i64 + 1;
    for j in -nr..=nr {
        for i in -nc..=nc {
            let x = i as Real * s + if j.rem_euclid(2) == 1 { 0.5 * s } else { 0.0 };
            let y = j as Real * h;
            let r = (x * x + y * y).sqrt();
            if r >= a.r_min + margin && r <= a.r_max - margin {
                sites.push(Vector::new(x, y, 0.0));
            }
        }
    }
    if sites.len() < kinds.len() {
        return Err(SimError::invalid(
            name,
            format!(
                "annulus {}..{} m holds {} sites for {} particles; enlarge r_max",
                a.r_min,
                a.r_max,
                sites.len(),
                kinds.len()
            ),
        ));
    }
    // Fisher–Yates on both: which sites, and which species goes where.
    for i in (1..sites.len()).rev() {
        sites.swap(i, rng.below(i + 1));
    }
    for i in (1..kinds.len()).rev() {
        kinds.swap(i, rng.below(i + 1));
    }
    for (k, x) in kinds.into_iter().zip(sites) {
        out.push(Seed {
            species: k,
            x,
            v: Vector::zeros(),
            omega: Vector::zeros(),
            body: None,
        });
    }
    Ok(())
}

fn ring(r: &Ring, species: usize, body: Option<usize>, out: &mut Vec<Seed>) {
    for k in 0..r.count {
        let phi = r.phase + 2.0 * PI * k as Real / r.count as Real;
        out.push(Seed {
            species,
            x: Vector::new(r.radius * phi.cos(), r.radius * phi.sin(), 0.0),
            v: Vector::zeros(),
            omega: Vector::zeros(),
            body,
        });
    }
}
