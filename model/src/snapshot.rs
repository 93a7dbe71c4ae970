//! One snapshot: box, particles and contacts at one timestep.

use crate::contacts::{Contacts, Partner};
use crate::error::ModelError;
use crate::id_index::IdIndex;
use crate::math::{Dimension, Real};
use crate::particles::Particles;
use crate::sim_box::SimBox;

/// The state of a simulation at one timestep.
///
/// A reader refills one `Snapshot` in place for every timestep of a stream (see
/// [`Snapshot::clear`]), so memory does not grow with the number of snapshots.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    pub timestep: u64,
    /// Simulated time, where the file carries it (`ITEM: TIME`, MercuryDPM headers).
    pub time: Option<Real>,
    pub sim_box: SimBox,
    pub dimension: Dimension,
    pub particles: Particles,
    /// Particle–particle contacts (and particle–wall contacts where a file mixes them).
    pub contacts: Contacts,
    /// Particle–wall contacts from separate wall files (partner is always a wall).
    pub walls: Contacts,
    /// Whether contact data was read for this snapshot at all (absent ≠ no contacts).
    pub has_contacts: bool,
}

impl Default for Snapshot {
    fn default() -> Self {
        Snapshot {
            timestep: 0,
            time: None,
            sim_box: SimBox::default(),
            dimension: Dimension::Three,
            particles: Particles::default(),
            contacts: Contacts::default(),
            walls: Contacts::default(),
            has_contacts: false,
        }
    }
}

impl Snapshot {
    /// Empties the snapshot for refilling, keeping every buffer.
    pub fn clear(&mut self) {
        self.timestep = 0;
        self.time = None;
        self.particles.clear();
        self.contacts.clear();
        self.walls.clear();
        self.has_contacts = false;
    }

    /// Checks column lengths, unique ids and that contacts name known particles, and
    /// leaves `index` mapping ids to rows.
    pub fn validate(&self, index: &mut IdIndex) -> Result<(), ModelError> {
        let n = self.particles.len();
        self.particles.check_lengths().map_err(|(column, got)| {
            ModelError::ParticleColumnLength {
                column,
                got,
                expected: n,
            }
        })?;
        index
            .rebuild(&self.particles.id)
            .map_err(ModelError::DuplicateId)?;
        for c in [&self.contacts, &self.walls] {
            c.check_lengths()
                .map_err(|(column, got)| ModelError::ContactColumnLength {
                    column,
                    got,
                    expected: c.len(),
                })?;
            for (i, (&id1, partner)) in c.id1.iter().zip(&c.partner).enumerate() {
                if index.get(id1).is_none() {
                    return Err(ModelError::UnknownParticle { index: i, id: id1 });
                }
                if let Partner::Particle(id2) = *partner {
                    if index.get(id2).is_none() {
                        return Err(ModelError::UnknownParticle { index: i, id: id2 });
                    }
                }
            }
        }
        Ok(())
    }
}

/// The time of TIMESTEP `timestep` at step length `dt`: TIMESTEP × dt, or, where the count
/// started again at TIMESTEP `s0` while the time went on from `t0` (a LAMMPS
/// `reset_timestep`), t0 + (TIMESTEP − s0) × dt, as LAMMPS computes its own.
pub fn step_time(timestep: u64, dt: Real, origin: Option<(Real, u64)>) -> Real {
    match origin {
        None => timestep as Real * dt,
        Some((t0, s0)) => t0 + (timestep as Real - s0 as Real) * dt,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vector;

    fn fill(s: &mut Snapshot, n: usize, dim: Dimension, with_omega: bool) {
        s.clear();
        s.dimension = dim;
        s.particles.radius.start();
        if with_omega {
            s.particles.omega.start();
        } else {
            s.particles.omega.set_absent();
        }
        for i in 0..n {
            s.particles.id.push(i as u64 + 1);
            let z = if dim == Dimension::Two { 0.0 } else { i as f64 };
            s.particles.position.push(Vector::new(i as f64, 0.0, z));
            s.particles.radius.push(0.5);
            if with_omega {
                s.particles.omega.push(Vector::new(0.0, 0.0, 1.0));
            }
        }
    }

    #[test]
    fn two_and_three_dimensional_snapshots_validate() {
        let mut ix = IdIndex::default();
        for dim in [Dimension::Two, Dimension::Three] {
            let mut s = Snapshot::default();
            fill(&mut s, 3, dim, true);
            s.contacts.id1.push(1);
            s.contacts.partner.push(Partner::Particle(2));
            s.contacts.force.start().push(Vector::new(1.0, 0.0, 0.0));
            s.has_contacts = true;
            s.validate(&mut ix).unwrap();
            assert_eq!(
                s.dimension.count(),
                if dim == Dimension::Two { 2 } else { 3 }
            );
            assert_eq!(s.contacts.total_force(0), Some(Vector::new(1.0, 0.0, 0.0)));
            // An unknown partner is caught.
            s.contacts.partner[0] = Partner::Particle(9);
            assert_eq!(
                s.validate(&mut ix),
                Err(ModelError::UnknownParticle { index: 0, id: 9 })
            );
        }
    }

    #[test]
    fn absent_optional_data_stays_absent() {
        let mut s = Snapshot::default();
        fill(&mut s, 4, Dimension::Three, false);
        assert!(s.particles.omega.get().is_none());
        assert!(s.particles.mass.get().is_none());
        assert!(s.particles.radius.get().is_some());
        assert!(s.contacts.total_force(0).is_none());
        // Only the parts given: total force is their sum.
        s.contacts.id1.push(1);
        s.contacts.partner.push(Partner::Wall(0));
        s.contacts
            .force_normal
            .start()
            .push(Vector::new(0.0, 2.0, 0.0));
        assert_eq!(s.contacts.total_force(0), None);
        s.contacts
            .force_tangential
            .start()
            .push(Vector::new(1.0, 0.0, 0.0));
        assert_eq!(s.contacts.total_force(0), Some(Vector::new(1.0, 2.0, 0.0)));
    }

    #[test]
    fn buffers_are_reused_across_snapshots() {
        let mut s = Snapshot::default();
        fill(&mut s, 1000, Dimension::Three, true);
        let caps = (
            s.particles.id.capacity(),
            s.particles.position.capacity(),
            s.particles.omega.capacity(),
        );
        let ptr = s.particles.position.as_ptr();
        for _ in 0..5 {
            fill(&mut s, 900, Dimension::Three, true);
        }
        assert_eq!(
            caps,
            (
                s.particles.id.capacity(),
                s.particles.position.capacity(),
                s.particles.omega.capacity()
            )
        );
        assert_eq!(ptr, s.particles.position.as_ptr());
        // Dropping a column and bringing it back does not reallocate either.
        fill(&mut s, 900, Dimension::Three, false);
        assert!(s.particles.omega.get().is_none());
        fill(&mut s, 900, Dimension::Three, true);
        assert_eq!(s.particles.omega.capacity(), caps.2);
    }

    #[test]
    fn duplicate_ids_are_rejected() {
        let mut s = Snapshot::default();
        fill(&mut s, 3, Dimension::Two, false);
        s.particles.id[2] = 1;
        assert_eq!(
            s.validate(&mut IdIndex::default()),
            Err(ModelError::DuplicateId(1))
        );
    }

    #[test]
    fn sort_by_id_moves_every_column() {
        let mut s = Snapshot::default();
        fill(&mut s, 3, Dimension::Three, true);
        s.particles.id = vec![30, 10, 20];
        s.particles
            .radius
            .get_mut()
            .unwrap()
            .copy_from_slice(&[3.0, 1.0, 2.0]);
        s.particles.sort_by_id(&mut Vec::new());
        assert_eq!(s.particles.id, vec![10, 20, 30]);
        assert_eq!(s.particles.radius.get().unwrap(), &[1.0, 2.0, 3.0]);
        assert_eq!(s.particles.position[0], Vector::new(1.0, 0.0, 1.0));
    }
}
