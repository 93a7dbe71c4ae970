//! Particles as columns.

use crate::column::Column;
use crate::math::{Real, Vector};

/// The particles of one snapshot, one `Vec` per field.
///
/// `id` and `position` are always present. Every other field is a [`Column`] that is
/// absent where the file lacked it: a reader never fills in a zero for missing data.
/// [`Particles::clear`] empties every column but keeps its buffer, so a reader can refill
/// the same value snapshot after snapshot.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Particles {
    pub id: Vec<u64>,
    /// Unwrapped where the file gave image flags or unwrapped coordinates; otherwise as
    /// written (inside the box for periodic axes).
    pub position: Vec<Vector>,
    pub kind: Column<u32>,
    pub radius: Column<Real>,
    pub mass: Column<Real>,
    pub velocity: Column<Vector>,
    pub omega: Column<Vector>,
    pub force: Column<Vector>,
    pub torque: Column<Vector>,
    pub image: Column<[i32; 3]>,
    /// Glued to a wall or held fixed by the simulation: its contacts count, its motion is
    /// prescribed.
    pub fixed: Column<bool>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.id.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Empties every column, keeping buffers and which optional columns are present.
    pub fn clear(&mut self) {
        self.id.clear();
        self.position.clear();
        self.kind.clear();
        self.radius.clear();
        self.mass.clear();
        self.velocity.clear();
        self.omega.clear();
        self.force.clear();
        self.torque.clear();
        self.image.clear();
        self.fixed.clear();
    }

    /// Marks every optional column absent, keeping buffers.
    pub fn set_all_absent(&mut self) {
        self.kind.set_absent();
        self.radius.set_absent();
        self.mass.set_absent();
        self.velocity.set_absent();
        self.omega.set_absent();
        self.force.set_absent();
        self.torque.set_absent();
        self.image.set_absent();
        self.fixed.set_absent();
    }

    /// Checks that every present column has one value per particle; returns the name and
    /// length of the first that does not.
    pub fn check_lengths(&self) -> Result<(), (&'static str, usize)> {
        let n = self.id.len();
        let ok = |present: bool, len: usize| !present || len == n;
        let cols: [(&'static str, bool, usize); 10] = [
            ("position", true, self.position.len()),
            ("type", self.kind.is_present(), self.kind.len()),
            ("radius", self.radius.is_present(), self.radius.len()),
            ("mass", self.mass.is_present(), self.mass.len()),
            ("velocity", self.velocity.is_present(), self.velocity.len()),
            ("omega", self.omega.is_present(), self.omega.len()),
            ("force", self.force.is_present(), self.force.len()),
            ("torque", self.torque.is_present(), self.torque.len()),
            ("image", self.image.is_present(), self.image.len()),
            ("fixed", self.fixed.is_present(), self.fixed.len()),
        ];
        for (name, present, len) in cols {
            if !ok(present, len) {
                return Err((name, len));
            }
        }
        Ok(())
    }

    /// Appends `other`'s particles (the next piece of one snapshot, written by another MPI
    /// rank), unsorted; `Err` names the first field one of the two carries and the other not.
    pub fn append(&mut self, other: &Particles) -> Result<(), &'static str> {
        self.id.extend_from_slice(&other.id);
        self.position.extend_from_slice(&other.position);
        if !self.kind.append(&other.kind) {
            return Err("type");
        }
        if !self.radius.append(&other.radius) {
            return Err("radius");
        }
        if !self.mass.append(&other.mass) {
            return Err("mass");
        }
        if !self.velocity.append(&other.velocity) {
            return Err("velocity");
        }
        if !self.omega.append(&other.omega) {
            return Err("omega");
        }
        if !self.force.append(&other.force) {
            return Err("force");
        }
        if !self.torque.append(&other.torque) {
            return Err("torque");
        }
        if !self.image.append(&other.image) {
            return Err("image");
        }
        if !self.fixed.append(&other.fixed) {
            return Err("fixed");
        }
        Ok(())
    }

    /// Sorts every column by particle id (the order readers hand out), reusing `perm`.
    /// Returns whether rows moved; then `perm[k]` is the row that sorted row `k` came from.
    pub fn sort_by_id(&mut self, perm: &mut Vec<usize>) -> bool {
        if self.id.windows(2).all(|w| w[0] <= w[1]) {
            return false;
        }
        perm.clear();
        perm.extend(0..self.id.len());
        perm.sort_unstable_by_key(|&i| self.id[i]);
        let p = perm.as_slice();
        let mut ids = Vec::new();
        permute_vec(&mut self.id, p, &mut ids);
        let mut vs = Vec::new();
        permute_vec(&mut self.position, p, &mut vs);
        self.velocity.permute(p, &mut vs);
        self.omega.permute(p, &mut vs);
        self.force.permute(p, &mut vs);
        self.torque.permute(p, &mut vs);
        let mut rs = Vec::new();
        self.radius.permute(p, &mut rs);
        self.mass.permute(p, &mut rs);
        self.kind.permute(p, &mut Vec::new());
        self.image.permute(p, &mut Vec::new());
        self.fixed.permute(p, &mut Vec::new());
        true
    }

    /// The first id that stands in two rows next to each other: after [`Self::sort_by_id`],
    /// the smallest id given to more than one particle.
    pub fn repeated_id(&self) -> Option<u64> {
        self.id.windows(2).find(|w| w[0] == w[1]).map(|w| w[0])
    }
}

fn permute_vec<T: Clone>(v: &mut Vec<T>, perm: &[usize], scratch: &mut Vec<T>) {
    scratch.clear();
    scratch.extend(perm.iter().map(|&i| v[i].clone()));
    std::mem::swap(v, scratch);
}
