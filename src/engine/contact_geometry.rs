//! One contact as seen from one of its particles: normal, branch, force and overlap.

use super::config::{AverageConfig, Branch};
use super::imager::Imager;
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

/// What the contact lists of a snapshot let the engine compute.
pub struct ContactData<'a> {
    pub positions: &'a [Vector],
    pub radius: &'a (dyn Fn(usize) -> Real + Sync),
    pub index: &'a IdIndex,
    pub imager: Imager<'a>,
    pub config: &'a AverageConfig,
}

const NAN3: Vector = Vector::new(Real::NAN, Real::NAN, Real::NAN);

impl ContactData<'_> {
    /// Contact `i` of `list`, seen from its first particle (`second == false`) or its
    /// partner particle (`second == true`; only for particle–particle contacts).
    pub fn side(&self, list: &Contacts, i: usize, second: bool) -> ContactSide {
        let row1 = self.index.get(list.id1[i]).expect("validated contact id");
        let x1 = self.positions[row1];
        let a1 = (self.radius)(row1);
        let f1 = list.total_force(i).unwrap_or(NAN3);
        match list.partner[i] {
            Partner::Particle(id2) => {
                let row2 = self.index.get(id2).expect("validated contact id");
                let x2 = self.positions[row2];
                let a2 = (self.radius)(row2);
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
                let (xp, ap, n, f, sign) = if second {
                    (x2, a2, -n1, -f1, -1.0)
                } else {
                    (x1, a1, n1, f1, 1.0)
                };
                let l = match self.config.branch {
                    Branch::Radius => n * ap,
                    Branch::Contact => match list.contact_point.get() {
                        Some(cp) => self.imager.image(&(cp[i] - xp)),
                        None if second => -d12 * (a2 / (a1 + a2)),
                        None => d12 * (a1 / (a1 + a2)),
                    },
                };
                let xi = self.xi1(list, i, &f1, &n1) * sign;
                ContactSide { n, l, f, delta, xi }
            }
            Partner::Wall(_) => {
                debug_assert!(!second, "a wall contact has one particle");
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
                ContactSide {
                    n,
                    l,
                    f: f1,
                    delta,
                    xi: self.xi1(list, i, &f1, &n),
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
