//! The shared bench scene: a jittered cubic packing with contacts, every column filled.

use granavg::model::{Dimension, Partner, Real, SimBox, Snapshot, Vector};

/// A jittered cubic lattice of `m³` spheres (radius 0.52, spacing 1) in a periodic box,
/// with a contact to each of the three forward neighbours.
pub fn scene(m: usize) -> Snapshot {
    let l = m as Real;
    let mut s = Snapshot {
        dimension: Dimension::Three,
        sim_box: SimBox::orthogonal(Vector::zeros(), Vector::repeat(l), [true; 3]),
        has_contacts: true,
        ..Snapshot::default()
    };
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = || {
        h ^= h << 13;
        h ^= h >> 7;
        h ^= h << 17;
        (h % 1_000_000) as Real / 1e6 - 0.5
    };
    let id = |i: usize, j: usize, k: usize| ((i % m) * m * m + (j % m) * m + k % m) as u64 + 1;
    s.particles.radius.start();
    s.particles.mass.start();
    s.particles.velocity.start();
    s.particles.omega.start();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                s.particles.id.push(id(i, j, k));
                let x = Vector::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5)
                    + Vector::new(rnd(), rnd(), rnd()) * 0.02;
                s.particles.position.push(x);
                s.particles.radius.push(0.52);
                s.particles.mass.push(1.0);
                s.particles.velocity.push(Vector::new(rnd(), rnd(), rnd()));
                s.particles.omega.push(Vector::new(rnd(), rnd(), rnd()));
            }
        }
    }
    s.contacts.force.start();
    s.contacts.history.start();
    s.contacts.force_normal.start();
    s.contacts.force_tangential.start();
    s.contacts.torque.start();
    s.contacts.area.start();
    s.contacts.overlap.start();
    s.contacts.contact_point.start();
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                for (a, b, c) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                    s.contacts.id1.push(id(i, j, k));
                    s.contacts
                        .partner
                        .push(Partner::Particle(id(i + a, j + b, k + c)));
                    let n = Vector::new(a as Real, b as Real, c as Real);
                    let ft = Vector::new(rnd(), rnd(), rnd()) * 0.01;
                    let ft = ft - n * ft.dot(&n);
                    let x1 = s.particles.position[id(i, j, k) as usize - 1];
                    s.contacts.force.push(-n * 0.04 + ft);
                    s.contacts.force_normal.push(-n * 0.04);
                    s.contacts.force_tangential.push(ft);
                    s.contacts.torque.push(n.cross(&ft) * 0.5);
                    s.contacts
                        .history
                        .push(Vector::new(rnd(), rnd(), rnd()) * 1e-3);
                    s.contacts.area.push(0.01);
                    s.contacts.overlap.push(0.04);
                    s.contacts
                        .contact_point
                        .push(s.sim_box.wrap(&(x1 + n * 0.5)));
                }
            }
        }
    }
    s
}
