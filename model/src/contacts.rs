//! Contacts as columns.

use crate::column::Column;
use crate::math::{Real, Vector};

/// The other side of a contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Partner {
    /// Another particle, by id.
    Particle(u64),
    /// A wall (mesh or primitive), by the index the file gives it (0 where it gives none).
    Wall(u32),
}

/// The contacts of one snapshot, one `Vec` per field.
///
/// Every vector quantity is as seen by particle `id1`: `force` is the force on `id1`,
/// `branch` is `x1 − x2` (minimum image), `history` is `id1`'s tangential spring.
/// Optional fields are [`Column`]s, absent where the file did not carry them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Contacts {
    pub id1: Vec<u64>,
    pub partner: Vec<Partner>,
    /// Total contact force on `id1`.
    pub force: Column<Vector>,
    /// Normal part of the force on `id1`.
    pub force_normal: Column<Vector>,
    /// Tangential part of the force on `id1`.
    pub force_tangential: Column<Vector>,
    /// Contact torque on `id1`, where the file gives it.
    pub torque: Column<Vector>,
    /// Contact point.
    pub contact_point: Column<Vector>,
    /// `x1 − x2`, the minimum-image centre-to-centre vector.
    pub branch: Column<Vector>,
    /// Overlap δ (positive when the particles overlap).
    pub overlap: Column<Real>,
    /// Tangential spring displacement of `id1` (LIGGGHTS `history`).
    pub history: Column<Vector>,
    /// Contact area.
    pub area: Column<Real>,
    /// Whether the contact crosses a periodic boundary.
    pub periodic: Column<bool>,
    /// Positions and velocities of both particles, where the file repeats them.
    pub pos1: Column<Vector>,
    pub pos2: Column<Vector>,
    pub vel1: Column<Vector>,
    pub vel2: Column<Vector>,
}

impl Contacts {
    /// Number of contacts.
    pub fn len(&self) -> usize {
        self.id1.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.id1.is_empty()
    }

    /// Empties every column, keeping buffers and presence.
    pub fn clear(&mut self) {
        self.id1.clear();
        self.partner.clear();
        for c in self.vector_columns_mut() {
            c.clear();
        }
        self.overlap.clear();
        self.area.clear();
        self.periodic.clear();
    }

    /// Marks every optional column absent, keeping buffers.
    pub fn set_all_absent(&mut self) {
        for c in self.vector_columns_mut() {
            c.set_absent();
        }
        self.overlap.set_absent();
        self.area.set_absent();
        self.periodic.set_absent();
    }

    fn vector_columns_mut(&mut self) -> [&mut Column<Vector>; 11] {
        [
            &mut self.force,
            &mut self.force_normal,
            &mut self.force_tangential,
            &mut self.torque,
            &mut self.contact_point,
            &mut self.branch,
            &mut self.history,
            &mut self.pos1,
            &mut self.pos2,
            &mut self.vel1,
            &mut self.vel2,
        ]
    }

    /// Appends `other`'s contacts (the next piece of one snapshot, written by another MPI
    /// rank); `Err` names the first field one of the two carries and the other not.
    pub fn append(&mut self, other: &Contacts) -> Result<(), &'static str> {
        self.id1.extend_from_slice(&other.id1);
        self.partner.extend_from_slice(&other.partner);
        let names = [
            "force", "fn", "ft", "torque", "cp", "branch", "history", "pos1", "pos2", "vel1",
            "vel2",
        ];
        let theirs = [
            &other.force,
            &other.force_normal,
            &other.force_tangential,
            &other.torque,
            &other.contact_point,
            &other.branch,
            &other.history,
            &other.pos1,
            &other.pos2,
            &other.vel1,
            &other.vel2,
        ];
        for ((mine, theirs), name) in self.vector_columns_mut().into_iter().zip(theirs).zip(names) {
            if !mine.append(theirs) {
                return Err(name);
            }
        }
        if !self.overlap.append(&other.overlap) {
            return Err("delta");
        }
        if !self.area.append(&other.area) {
            return Err("area");
        }
        if !self.periodic.append(&other.periodic) {
            return Err("periodic");
        }
        Ok(())
    }

    /// Keeps the contacts whose `keep` is true, in order, in every column.
    pub fn retain_rows(&mut self, keep: &[bool]) {
        crate::column::retain_rows(&mut self.id1, keep);
        crate::column::retain_rows(&mut self.partner, keep);
        for c in self.vector_columns_mut() {
            c.retain_rows(keep);
        }
        self.overlap.retain_rows(keep);
        self.area.retain_rows(keep);
        self.periodic.retain_rows(keep);
    }

    /// The total force on `id1` of contact `i`: the `force` column, or `fn + ft` where
    /// only the parts are given. `None` where neither is present.
    pub fn total_force(&self, i: usize) -> Option<Vector> {
        if let Some(f) = self.force.get() {
            return Some(f[i]);
        }
        match (self.force_normal.get(), self.force_tangential.get()) {
            (Some(n), Some(t)) => Some(n[i] + t[i]),
            _ => None,
        }
    }

    /// Checks that every present column has one value per contact; returns the name and
    /// length of the first that does not.
    pub fn check_lengths(&self) -> Result<(), (&'static str, usize)> {
        let n = self.id1.len();
        let vecs: [(&'static str, &Column<Vector>); 11] = [
            ("force", &self.force),
            ("fn", &self.force_normal),
            ("ft", &self.force_tangential),
            ("torque", &self.torque),
            ("cp", &self.contact_point),
            ("branch", &self.branch),
            ("history", &self.history),
            ("pos1", &self.pos1),
            ("pos2", &self.pos2),
            ("vel1", &self.vel1),
            ("vel2", &self.vel2),
        ];
        if self.partner.len() != n {
            return Err(("id2", self.partner.len()));
        }
        for (name, c) in vecs {
            if c.is_present() && c.len() != n {
                return Err((name, c.len()));
            }
        }
        for (name, present, len) in [
            ("delta", self.overlap.is_present(), self.overlap.len()),
            ("area", self.area.is_present(), self.area.len()),
            ("periodic", self.periodic.is_present(), self.periodic.len()),
        ] {
            if present && len != n {
                return Err((name, len));
            }
        }
        Ok(())
    }
}
