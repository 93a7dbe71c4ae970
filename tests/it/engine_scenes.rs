//! In-memory scenes with known fields, and minimal test-only volumes (centre weights),
//! so that the engine is checked independently of the real volume implementations.

#![allow(dead_code)]

use crate::support::positions_by_id;
use granavg::engine::{AverageConfig, Averager, Coordinates, FieldTable};
use granavg::model::{Dimension, Matrix, Partner, Real, SimBox, Snapshot, Vector};
use granavg::volumes::{Volumes, WeightScheme};
use std::collections::HashMap;
use std::f64::consts::PI;

/// A rectangular grid of cells; a particle belongs wholly to the cell of its centre.
pub struct TestGrid {
    pub lo: Vector,
    pub hi: Vector,
    pub n: [usize; 3],
    pub dim: Dimension,
}

impl TestGrid {
    pub fn whole(lo: Vector, hi: Vector, dim: Dimension) -> Self {
        TestGrid {
            lo,
            hi,
            n: [1, 1, 1],
            dim,
        }
    }
    fn width(&self, a: usize) -> Real {
        (self.hi[a] - self.lo[a]) / self.n[a] as Real
    }
    fn ijk(&self, v: usize) -> [usize; 3] {
        [
            v % self.n[0],
            (v / self.n[0]) % self.n[1],
            v / (self.n[0] * self.n[1]),
        ]
    }
}

impl Volumes for TestGrid {
    fn len(&self) -> usize {
        self.n.iter().product()
    }
    fn measure(&self, _v: usize) -> Real {
        (0..self.dim.count()).map(|a| self.width(a)).product()
    }
    fn weights(
        &self,
        x: &Vector,
        _a: Real,
        dim: Dimension,
        _s: WeightScheme,
        out: &mut Vec<(u32, Real)>,
    ) {
        out.clear();
        let mut idx = [0usize; 3];
        for a in 0..dim.count() {
            let f = (x[a] - self.lo[a]) / self.width(a);
            if !(0.0..self.n[a] as Real).contains(&f) {
                return;
            }
            idx[a] = f as usize;
        }
        out.push((
            (idx[0] + self.n[0] * (idx[1] + self.n[1] * idx[2])) as u32,
            1.0,
        ));
    }
    fn frame(&self, _x: &Vector) -> Matrix {
        Matrix::identity()
    }
    fn axis_names(&self) -> [&'static str; 3] {
        ["x", "y", "z"]
    }
    fn describe(&self, v: usize) -> Vec<(String, Real)> {
        let ijk = self.ijk(v);
        let mut out = Vec::new();
        for (a, name) in ["x", "y", "z"].iter().enumerate().take(self.dim.count()) {
            let lo = self.lo[a] + ijk[a] as Real * self.width(a);
            out.push((format!("{name}_lo"), lo));
            out.push((format!("{name}_hi"), lo + self.width(a)));
            out.push((name.to_string(), lo + 0.5 * self.width(a)));
        }
        out
    }
    fn neighbours(&self, v: usize, axis: usize) -> (Option<usize>, Option<usize>) {
        let ijk = self.ijk(v);
        let stride = [1, self.n[0], self.n[0] * self.n[1]][axis];
        let prev = (ijk[axis] > 0).then(|| v - stride);
        let next = (ijk[axis] + 1 < self.n[axis]).then(|| v + stride);
        (prev, next)
    }
    fn centre(&self, v: usize, axis: usize) -> Real {
        self.lo[axis] + (self.ijk(v)[axis] as Real + 0.5) * self.width(axis)
    }
    fn binned_axes(&self) -> Vec<usize> {
        (0..self.dim.count()).filter(|&a| self.n[a] > 1).collect()
    }
}

/// Rings about `center`; a particle belongs wholly to the ring of its centre.
pub struct TestRings {
    pub center: [Real; 2],
    pub r_min: Real,
    pub r_max: Real,
    pub n: usize,
}

impl TestRings {
    fn width(&self) -> Real {
        (self.r_max - self.r_min) / self.n as Real
    }
}

impl Volumes for TestRings {
    fn len(&self) -> usize {
        self.n
    }
    fn measure(&self, v: usize) -> Real {
        let lo = self.r_min + v as Real * self.width();
        let hi = lo + self.width();
        PI * (hi * hi - lo * lo)
    }
    fn weights(
        &self,
        x: &Vector,
        _a: Real,
        _d: Dimension,
        _s: WeightScheme,
        out: &mut Vec<(u32, Real)>,
    ) {
        out.clear();
        let r = (x.x - self.center[0]).hypot(x.y - self.center[1]);
        let f = (r - self.r_min) / self.width();
        if (0.0..self.n as Real).contains(&f) {
            out.push((f as u32, 1.0));
        }
    }
    fn frame(&self, x: &Vector) -> Matrix {
        let phi = (x.y - self.center[1]).atan2(x.x - self.center[0]);
        let (s, c) = phi.sin_cos();
        Matrix::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
    }
    fn axis_names(&self) -> [&'static str; 3] {
        ["r", "phi", "z"]
    }
    fn describe(&self, v: usize) -> Vec<(String, Real)> {
        let lo = self.r_min + v as Real * self.width();
        vec![
            ("r_lo".into(), lo),
            ("r_hi".into(), lo + self.width()),
            ("r".into(), lo + 0.5 * self.width()),
        ]
    }
    fn neighbours(&self, v: usize, axis: usize) -> (Option<usize>, Option<usize>) {
        if axis != 0 {
            return (None, None);
        }
        ((v > 0).then(|| v - 1), (v + 1 < self.n).then(|| v + 1))
    }
    fn centre(&self, v: usize, axis: usize) -> Real {
        match axis {
            0 => self.r_min + (v as Real + 0.5) * self.width(),
            _ => 0.0,
        }
    }
    fn binned_axes(&self) -> Vec<usize> {
        vec![0]
    }
}

/// A lattice of equal particles under uniform overlap, with its contact list.
pub struct Lattice {
    pub snap: Snapshot,
    pub a: Real,
    pub delta: Real,
    pub k: Real,
    pub volume: Real,
    pub contacts_per_particle: usize,
}

/// A periodic 2D hexagonal lattice of `nx × ny` disks (ny even), radius `a`, overlap
/// `delta`, normal forces f = −k δ n on each particle of every contact.
pub fn hexagonal(nx: usize, ny: usize, a: Real, delta: Real, k: Real) -> Lattice {
    assert!(ny % 2 == 0);
    let d = 2.0 * a - delta;
    let h = d * 3f64.sqrt() / 2.0;
    let mut s = Snapshot {
        dimension: Dimension::Two,
        sim_box: SimBox::orthogonal(
            Vector::zeros(),
            Vector::new(nx as Real * d, ny as Real * h, 1.0),
            [true, true, false],
        ),
        ..Snapshot::default()
    };
    let id = |i: usize, j: usize| (j % ny * nx + i % nx) as u64 + 1;
    s.particles.radius.start();
    s.particles.mass.start();
    for j in 0..ny {
        for i in 0..nx {
            s.particles.id.push(id(i, j));
            let x = (i as Real + 0.5 * (j % 2) as Real) * d;
            s.particles
                .position
                .push(Vector::new(x, j as Real * h, 0.0));
            s.particles.radius.push(a);
            s.particles.mass.push(1.0);
        }
    }
    s.contacts.force.start();
    for j in 0..ny {
        for i in 0..nx {
            let odd = j % 2;
            for (ii, jj) in [(i + 1, j), (i + odd, j + 1), (i + nx - 1 + odd, j + 1)] {
                s.contacts.id1.push(id(i, j));
                s.contacts.partner.push(Partner::Particle(id(ii, jj)));
            }
        }
    }
    fill_forces(&mut s, k, delta);
    Lattice {
        volume: s.sim_box.measure(Dimension::Two),
        snap: s,
        a,
        delta,
        k,
        contacts_per_particle: 6,
    }
}

/// A periodic FCC lattice of `n³` cubic cells (4 spheres each).
pub fn fcc(n: usize, a: Real, delta: Real, k: Real) -> Lattice {
    let d = 2.0 * a - delta;
    let half = d / 2f64.sqrt(); // half the cubic cell edge
    let m = 2 * n; // half-cells per edge
    let mut s = Snapshot {
        dimension: Dimension::Three,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::repeat(m as Real * half), [true; 3]),
        ..Snapshot::default()
    };
    s.particles.radius.start();
    s.particles.mass.start();
    let mut ids = HashMap::new();
    for p in 0..m {
        for q in 0..m {
            for r in 0..m {
                if (p + q + r) % 2 == 0 {
                    let id = ids.len() as u64 + 1;
                    ids.insert((p, q, r), id);
                    s.particles.id.push(id);
                    s.particles
                        .position
                        .push(Vector::new(p as Real, q as Real, r as Real) * half);
                    s.particles.radius.push(a);
                    s.particles.mass.push(1.0);
                }
            }
        }
    }
    s.contacts.force.start();
    let fwd: [(usize, usize, usize); 6] = [
        (1, 1, 0),
        (1, m - 1, 0),
        (1, 0, 1),
        (1, 0, m - 1),
        (0, 1, 1),
        (0, 1, m - 1),
    ];
    let mut keys: Vec<_> = ids.keys().copied().collect();
    keys.sort();
    for (p, q, r) in keys {
        for (dp, dq, dr) in fwd {
            s.contacts.id1.push(ids[&(p, q, r)]);
            let other = ids[&((p + dp) % m, (q + dq) % m, (r + dr) % m)];
            s.contacts.partner.push(Partner::Particle(other));
        }
    }
    fill_forces(&mut s, k, delta);
    Lattice {
        volume: s.sim_box.measure(Dimension::Three),
        snap: s,
        a,
        delta,
        k,
        contacts_per_particle: 12,
    }
}

/// f = −k δ n on id1, n from id1 towards its partner (minimum image).
fn fill_forces(s: &mut Snapshot, k: Real, delta: Real) {
    let pos = positions_by_id(s);
    let forces: Vec<Vector> = (0..s.contacts.len())
        .map(|i| {
            let Partner::Particle(id2) = s.contacts.partner[i] else {
                unreachable!()
            };
            let d = s
                .sim_box
                .minimum_image(&(pos[&id2] - pos[&s.contacts.id1[i]]));
            -(d / d.norm()) * (k * delta)
        })
        .collect();
    s.contacts.force.buffer_mut().extend(forces);
    s.has_contacts = true;
}

/// Averages `snaps` over `volumes`.
pub fn average(
    volumes: Box<dyn Volumes>,
    config: AverageConfig,
    snaps: &[&Snapshot],
) -> FieldTable {
    let mut av = Averager::new(volumes, config);
    for s in snaps {
        av.add_snapshot(s).expect("snapshot averages");
    }
    av.finish()
}

/// The whole box of `s` as one volume.
pub fn whole_box(s: &Snapshot) -> Box<dyn Volumes> {
    Box::new(TestGrid::whole(s.sim_box.lo, s.sim_box.hi, s.dimension))
}

/// Asserts |got − want| ≤ tol · max(1, |want|).
#[track_caller]
pub fn close(got: Real, want: Real, tol: Real, what: &str) {
    assert!(
        (got - want).abs() <= tol * want.abs().max(1.0),
        "{what}: got {got:e}, want {want:e}"
    );
}

/// A deterministic pseudo-random sequence in [0, 1).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn next(&mut self) -> Real {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as Real / (1u64 << 53) as Real
    }
}

/// Config with the coordinates for `volumes`.
pub fn config(dim: Dimension, coords: Coordinates) -> AverageConfig {
    let mut c = AverageConfig::new(dim);
    c.coordinates = coords;
    c
}
