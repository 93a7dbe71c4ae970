//! One contact as seen from one of its particles: normal, branch, force and overlap.

use super::config::{AverageConfig, Branch};
use super::imager::Imager;
use super::prefetch::prefetch;
use granavg_model::{Contacts, IdIndex, Partner, Real, Vector};

/// Contact `c` as seen from particle `p`, in the global frame.
#[derive(Debug, Clone, Copy)]
pub struct ContactSide {
    /// Unit normal from p towards the contact.
    pub n: Vector,
    /// Branch vector l^pc.
    pub l: Vector,
    /// Force on p.
    pub f: Vector,
    /// Overlap δ (positive when overlapping).
    pub delta: Real,
    /// Elastic tangential displacement of p (NaN where unknown), signed so that the
    /// force on p is −k_n δ n − k_t ξ.
    pub xi: Vector,
}

/// Row of a wall contact's missing partner.
pub const NO_ROW: u32 = u32::MAX;

/// Which side of a resolved contact a particle sees (the discriminants are the codes the
/// engine packs into its contact entries).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Side {
    /// The first particle of a particle–particle contact.
    First = 0,
    /// The partner particle of a particle–particle contact.
    Second = 1,
    /// The only particle of a wall contact.
    Wall = 2,
}

/// One contact resolved once for both of its sides: what [`ContactPair::side`] needs to
/// give either side without recomputing anything shared. The second side's vectors are
/// the first side's negated (exact), so both sides come out bit for bit as if each had
/// been computed on its own. The particle rows are kept apart ([`ContactData::rows`]
/// gives them, before the pair), so that listing each particle's contacts reads 8 bytes
/// per contact instead of striding through these 128.
///
/// Aligned to a cache line: the per-particle pass finds the partner sides of its contacts
/// anywhere in the resolved contacts, and waits for each line it reads there; at the
/// allocator's 16-byte alignment three pairs in four spanned three lines, now every pair
/// spans two.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
pub struct ContactPair {
    /// Normal from the first particle.
    n1: Vector,
    /// Force on the first particle.
    f1: Vector,
    delta: Real,
    /// ξ of the first particle (for a wall, ξ of its only side).
    xi1: Vector,
    /// Branch vectors of the first and the partner side.
    l1: Vector,
    l2: Vector,
}

impl ContactPair {
    /// The contact seen from `side` (a wall contact has only [`Side::Wall`], a
    /// particle–particle contact [`Side::First`] and [`Side::Second`]).
    #[inline]
    pub fn side(&self, side: Side) -> ContactSide {
        match side {
            Side::Wall => ContactSide {
                n: self.n1,
                l: self.l1,
                f: self.f1,
                delta: self.delta,
                xi: self.xi1,
            },
            Side::Second => ContactSide {
                n: -self.n1,
                l: self.l2,
                f: -self.f1,
                delta: self.delta,
                xi: self.xi1 * -1.0,
            },
            Side::First => ContactSide {
                n: self.n1,
                l: self.l1,
                f: self.f1,
                delta: self.delta,
                xi: self.xi1 * 1.0,
            },
        }
    }
}

/// What the contact lists of a snapshot let the engine compute.
pub struct ContactData<'a> {
    pub positions: &'a [Vector],
    /// Per-row radii, or `None` where every particle has `default_radius`.
    pub radii: Option<&'a [Real]>,
    pub default_radius: Real,
    pub index: &'a IdIndex,
    pub imager: Imager<'a>,
    pub config: &'a AverageConfig,
}

const NAN3: Vector = Vector::new(Real::NAN, Real::NAN, Real::NAN);

impl ContactData<'_> {
    #[inline]
    fn radius(&self, row: usize) -> Real {
        self.radii.map_or(self.default_radius, |r| r[row])
    }

    /// Asks for what [`ContactData::resolve_at`] reads of the particles at `rows`.
    #[inline]
    pub fn prefetch_rows(&self, rows: [u32; 2]) {
        for r in rows {
            if let Some(x) = self.positions.get(r as usize) {
                prefetch(x);
                if let Some(a) = self.radii.and_then(|a| a.get(r as usize)) {
                    prefetch(a);
                }
            }
        }
    }

    /// The rows of the particles of contact `i` of `list` (the second [`NO_ROW`] for a
    /// wall).
    #[inline]
    pub fn rows(&self, list: &Contacts, i: usize) -> [u32; 2] {
        let row1 = self.index.get(list.id1[i]).expect("validated contact id");
        let row2 = match list.partner[i] {
            Partner::Particle(id2) => self.index.get(id2).expect("validated contact id") as u32,
            Partner::Wall(_) => NO_ROW,
        };
        [row1 as u32, row2]
    }

    /// Contact `i` of `list`, both sides, its particles at `rows` (from
    /// [`ContactData::rows`]).
    #[inline]
    pub fn resolve_at(&self, list: &Contacts, i: usize, rows: [u32; 2]) -> ContactPair {
        let row1 = rows[0] as usize;
        let x1 = self.positions[row1];
        let a1 = self.radius(row1);
        let f1 = list.total_force(i).unwrap_or(NAN3);
        match list.partner[i] {
            Partner::Particle(_) => {
                let row2 = rows[1] as usize;
                let x2 = self.positions[row2];
                let a2 = self.radius(row2);
                let d12 = match list.branch.get() {
                    Some(b) => -b[i],
                    None => self.imager.image(&(x2 - x1)),
                };
                let dist = d12.norm();
                let n1 = d12 / dist;
                let delta = match list.overlap.get() {
                    Some(o) => o[i],
                    None => a1 + a2 - dist,
                };
                let (l1, l2) = match self.config.branch {
                    Branch::Radius => (n1 * a1, -n1 * a2),
                    Branch::Contact => match list.contact_point.get() {
                        Some(cp) => (
                            self.imager.image(&(cp[i] - x1)),
                            self.imager.image(&(cp[i] - x2)),
                        ),
                        None => (d12 * (a1 / (a1 + a2)), -d12 * (a2 / (a1 + a2))),
                    },
                };
                ContactPair {
                    n1,
                    f1,
                    delta,
                    xi1: self.xi1(list, i, &f1, &n1),
                    l1,
                    l2,
                }
            }
            Partner::Wall(_) => {
                let (n, l_contact, delta) = match list.contact_point.get() {
                    Some(cp) => {
                        let l = self.imager.image(&(cp[i] - x1));
                        let dist = l.norm();
                        let delta = match list.overlap.get() {
                            Some(o) => o[i],
                            None => a1 - dist,
                        };
                        (l / dist, l, delta)
                    }
                    None => {
                        // The repulsive normal force points from the contact to the centre.
                        let fn_ = match list.force_normal.get() {
                            Some(fnv) => fnv[i],
                            None => f1,
                        };
                        let n = -fn_ / fn_.norm();
                        let delta = list.overlap.get().map_or(Real::NAN, |o| o[i]);
                        // A rigid wall takes none of the overlap: the contact point is on its surface.
                        (n, n * (a1 - delta), delta)
                    }
                };
                let l = match self.config.branch {
                    Branch::Radius => n * a1,
                    Branch::Contact => l_contact,
                };
                ContactPair {
                    n1: n,
                    f1,
                    delta,
                    xi1: self.xi1(list, i, &f1, &n),
                    l1: l,
                    l2: NAN3,
                }
            }
        }
    }

    /// ξ of the first particle: −F_t/k_t where `--kt` is given, else the history column.
    fn xi1(&self, list: &Contacts, i: usize, f1: &Vector, n1: &Vector) -> Vector {
        if let Some(kt) = self.config.kt {
            let ft = match list.force_tangential.get() {
                Some(ft) => ft[i],
                None => f1 - n1 * f1.dot(n1),
            };
            return -ft / kt;
        }
        match list.history.get() {
            Some(h) => h[i],
            None => NAN3,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::{align_of, offset_of, size_of};

    /// A pair is two whole 64-byte lines, so that the per-particle pass's prefetch of a
    /// pair asks for two lines, not three, only while the layout is this one.
    #[test]
    fn a_pair_is_two_whole_cache_lines() {
        assert_eq!(size_of::<ContactPair>(), 128);
        assert_eq!(align_of::<ContactPair>(), 64);
        assert_eq!(offset_of!(ContactPair, n1), 0);
        assert_eq!(offset_of!(ContactPair, l2) + 16, 120);
        let pairs = vec![
            ContactPair {
                n1: NAN3,
                f1: NAN3,
                delta: 0.0,
                xi1: NAN3,
                l1: NAN3,
                l2: NAN3,
            };
            3
        ];
        for p in &pairs {
            assert_eq!(std::ptr::from_ref(p) as usize % 64, 0);
        }
    }
}
