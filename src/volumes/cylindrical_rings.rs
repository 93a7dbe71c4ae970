//! Cylindrical rings about an axis along z: annuli for 2D data, cylindrical shells over
//! the whole height of the box for 3D data.
//!
//! Rings have equal widths between `r_min` and `r_max`. Components are written in the
//! local (e_r, e_φ, e_z) frame at the particle centre (contract). On the axis itself
//! (distance exactly 0) the frame is defined as e_r = x̂, e_φ = ŷ, so that it is
//! deterministic and never NaN.
//!
//! Weights:
//! - `center`: rings are half-open `[R_lo, R_hi)`, the last one closed at `r_max`.
//! - `slices`: the paper's straight cuts: planes perpendicular to e_r at the particle
//!   centre, at radial distances R_lo and R_hi from the axis. A particle that reaches past
//!   the axis (d < a) is cut on both sides: the points at radial coordinate −ρ on the far
//!   side are at distance ρ from the axis, so the slab between −R_hi and −R_lo is added.
//!   The weights then still sum to the fraction inside `[r_min, r_max]`.
//!   Straight cuts assume the ring is locally straight over the particle: next to the axis
//!   (ring radius ≲ a) they over-weight the innermost rings (ν above 1), so particles
//!   closer to the axis than 3 a get the `exact` weights under `slices` too.
//! - `exact`: the disk ∩ annulus area from circle–circle lens areas (2D); in 3D its
//!   quadrature over z (see [`sphere_geometry::ball_cylinder_volume`]); each ring's share is
//!   the difference of the shares inside its outer and inner circle (cylinder), computed once
//!   per boundary, so the shares telescope.
//!
//! In z the shells are unbounded: the parts of a particle above or below the box are
//! counted (they belong to the box in a periodic z, and are walls otherwise).
//!
//! In a box periodic along x or y the rings are drawn in the periodic tiling: a particle
//! is shared among them at every one of its images that reaches a ring
//! ([`Volumes::images`]), each with its own weights and local frame, so that rings reaching
//! past the box's edge hold the images that are there, once each. (An acceptance probe found
//! ν a third too low in rings past the edge of a periodic box, when only the stored
//! positions were used.)

use super::{disk_geometry, slab_fraction, sphere_geometry, Volumes, VolumesError, WeightScheme};
use granavg_model::{Boundary, Dimension, Matrix, Real, SimBox, Vector};
use std::f64::consts::PI;

/// Distance from the axis, in radii, below which `slices` uses the exact weights: there
/// the rings are curved on the scale of the particle and straight cuts over-weight the
/// innermost rings (a disk centred on the axis gave ν = 3.1 in a ring of width 0.4 a).
const NEAR_AXIS: Real = 3.0;

/// The periodic lattice of a box in the xy plane: the edge vectors a = (Lx, 0) and
/// b = (xy, Ly) along the axes that are periodic, and the box (made closed along z, which
/// the rings do not bin) whose minimum image rounds an offset into the cell.
#[derive(Debug, Clone)]
struct PlaneLattice {
    cell: SimBox,
    a: Option<[Real; 2]>,
    b: Option<[Real; 2]>,
}

impl PlaneLattice {
    fn of(sim_box: &SimBox) -> Option<PlaneLattice> {
        let per = sim_box.periodic();
        let l = sim_box.lengths();
        let a = (per[0] && l.x > 0.0).then_some([l.x, 0.0]);
        let b = (per[1] && l.y > 0.0).then_some([sim_box.tilt[0], l.y]);
        let mut cell = sim_box.clone();
        cell.boundary[2] = [Boundary::Fixed; 2];
        (a.is_some() || b.is_some()).then_some(PlaneLattice { cell, a, b })
    }

    /// Lattice vectors i a + j b for |i| ≤ `ka`, |j| ≤ `kb` (j outer), only 0 along an axis
    /// that is not periodic.
    fn shifts(&self, ka: i64, kb: i64) -> impl Iterator<Item = [Real; 2]> + '_ {
        let range = |v: Option<[Real; 2]>, k: i64| if v.is_some() { -k..=k } else { 0..=0 };
        let (a, b) = (self.a.unwrap_or([0.0; 2]), self.b.unwrap_or([0.0; 2]));
        range(self.b, kb).flat_map(move |j| {
            range(self.a, ka).map(move |i| {
                let (i, j) = (i as Real, j as Real);
                [i * a[0] + j * b[0], i * a[1] + j * b[1]]
            })
        })
    }

    /// The image of offset `d` nearest the origin: the box's minimum image, then the nearest
    /// of that image and its eight neighbours (the minimum image rounds in fractional
    /// coordinates, which is not the nearest in a tilted cell). The first of equals wins, so
    /// the choice is deterministic.
    fn nearest(&self, d: [Real; 2]) -> [Real; 2] {
        let m = self.cell.minimum_image(&Vector::new(d[0], d[1], 0.0));
        let mut best = [m.x, m.y];
        let mut best_d = m.x.hypot(m.y);
        for s in self.shifts(1, 1) {
            let c = [m.x + s[0], m.y + s[1]];
            let dc = c[0].hypot(c[1]);
            if dc < best_d {
                best = c;
                best_d = dc;
            }
        }
        best
    }
}

/// Rings of equal width about an axis along z.
#[derive(Debug, Clone)]
pub struct CylindricalRings {
    center: [Real; 2],
    r_min: Real,
    r_max: Real,
    n: usize,
    dr: Real,
    /// Height of the shells (the box's z extent) in 3D; 1 in 2D.
    height: Real,
    z_mid: Real,
    dim: Dimension,
    /// The box's periodic lattice in the xy plane, where it has one.
    lattice: Option<PlaneLattice>,
}

impl CylindricalRings {
    /// `rings` rings between `r_min` and `r_max` about the axis through `center`.
    pub fn new(
        sim_box: &SimBox,
        dim: Dimension,
        center: [Real; 2],
        r_min: Real,
        r_max: Real,
        rings: usize,
    ) -> Result<Self, VolumesError> {
        if !(r_min >= 0.0 && r_min < r_max && r_max.is_finite()) || rings == 0 {
            return Err(VolumesError::EmptyRange {
                what: "--r-min/--r-max",
                axis: "r",
                lo: r_min,
                hi: r_max,
            });
        }
        let (height, z_mid) = match dim {
            Dimension::Two => (1.0, 0.0),
            Dimension::Three => {
                let (lo, hi) = (sim_box.lo.z, sim_box.hi.z);
                if !(lo < hi) || !(hi - lo).is_finite() {
                    return Err(VolumesError::EmptyRange {
                        what: "the box",
                        axis: "z",
                        lo,
                        hi,
                    });
                }
                (hi - lo, 0.5 * (lo + hi))
            }
        };
        Ok(CylindricalRings {
            center,
            r_min,
            r_max,
            n: rings,
            dr: (r_max - r_min) / rings as Real,
            height,
            z_mid,
            dim,
            lattice: PlaneLattice::of(sim_box),
        })
    }

    /// Inner and outer radius of ring `v`.
    pub fn bounds(&self, v: usize) -> (Real, Real) {
        let lo = self.r_min + v as Real * self.dr;
        let hi = if v + 1 == self.n {
            self.r_max
        } else {
            self.r_min + (v + 1) as Real * self.dr
        };
        (lo, hi)
    }

    /// Offset of `x` from the axis in the xy plane (of `x` itself: images are the
    /// engine's, through [`Volumes::images`]).
    fn offset(&self, x: &Vector) -> [Real; 2] {
        [x.x - self.center[0], x.y - self.center[1]]
    }

    /// Distance of `x` from the axis.
    fn distance(&self, x: &Vector) -> Real {
        let [dx, dy] = self.offset(x);
        dx.hypot(dy)
    }

    /// Ring index of radius `r` (clamped into `0..n`).
    fn ring_of(&self, r: Real) -> usize {
        let i = ((r - self.r_min) / self.dr).floor();
        if i < 0.0 {
            0
        } else {
            (i as usize).min(self.n - 1)
        }
    }
}

impl Volumes for CylindricalRings {
    fn len(&self) -> usize {
        self.n
    }

    fn measure(&self, v: usize) -> Real {
        let (lo, hi) = self.bounds(v);
        PI * (hi - lo) * (hi + lo) * self.height
    }

    fn weights(
        &self,
        x: &Vector,
        a: Real,
        dim: Dimension,
        scheme: WeightScheme,
        out: &mut Vec<(u32, Real)>,
    ) {
        out.clear();
        if !(x.x.is_finite() && x.y.is_finite() && a.is_finite()) {
            return;
        }
        let d = self.distance(x);
        if scheme == WeightScheme::Center || a <= 0.0 {
            if d >= self.r_min && d <= self.r_max {
                out.push((self.ring_of(d) as u32, 1.0));
            }
            return;
        }
        // Radii the particle covers; past the axis it folds back onto [0, a − d].
        let r_lo = (d - a).max(0.0);
        let r_hi = d + a;
        if r_hi < self.r_min || r_lo > self.r_max {
            return;
        }
        let first = self.ring_of(r_lo);
        let last = self.ring_of(r_hi);
        if scheme == WeightScheme::Slices && d >= NEAR_AXIS * a {
            for v in first..=last {
                let (lo, hi) = self.bounds(v);
                let near = slab_fraction::slab_fraction(dim, (lo - d) / a, (hi - d) / a);
                let far = if d < a {
                    slab_fraction::slab_fraction(dim, (-hi - d) / a, (-lo - d) / a)
                } else {
                    0.0
                };
                let w = (near + far).min(1.0);
                if w > 0.0 {
                    out.push((v as u32, w));
                }
            }
            return;
        }
        // Exact: the part inside the circle (cylinder) of each boundary radius, once per
        // boundary; a ring's share is the difference of its two boundaries', so the
        // shares telescope to the part inside [r_min, r_max].
        let vol = match dim {
            Dimension::Two => PI * a * a,
            Dimension::Three => 4.0 / 3.0 * PI * a * a * a,
        };
        let inside = |r: Real| -> Real {
            let m = match dim {
                Dimension::Two => disk_geometry::lens_area(a, r, d),
                Dimension::Three => sphere_geometry::ball_cylinder_volume(a, d, r),
            };
            (m / vol).clamp(0.0, 1.0)
        };
        let mut below = inside(self.bounds(first).0);
        for v in first..=last {
            let above = inside(self.bounds(v).1);
            let w = above - below;
            below = above;
            if w > 0.0 {
                out.push((v as u32, w));
            }
        }
    }

    /// Rows e_r, e_φ, e_z at `x`; on the axis e_r = x̂.
    fn frame(&self, x: &Vector) -> Matrix {
        let [dx, dy] = self.offset(x);
        let d = dx.hypot(dy);
        let (c, s) = if d > 0.0 && d.is_finite() {
            (dx / d, dy / d)
        } else {
            (1.0, 0.0)
        };
        Matrix::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
    }

    /// Every image of the particle within r_max + a of the axis, the one nearest the axis
    /// first (the only one while r_max + a stays within half the box's shortest period);
    /// the nearest alone where none reaches, so that the engine still counts the particle
    /// as outside the rings.
    fn images(&self, x: &Vector, a: Real, _sim_box: &SimBox, out: &mut Vec<Vector>) {
        out.clear();
        let Some(l) = &self.lattice else {
            out.push(*x);
            return;
        };
        if !(x.x.is_finite() && x.y.is_finite()) {
            out.push(*x);
            return;
        }
        let d0 = l.nearest(self.offset(x));
        let at = |d: [Real; 2]| Vector::new(self.center[0] + d[0], self.center[1] + d[1], x.z);
        out.push(at(d0));
        let reach = self.r_max + a.max(0.0);
        // Steps along b cover the reach in y; steps along a the reach in x plus the tilt
        // those steps bring.
        let steps = |len: Real, extra: Real| ((reach + extra) / len).ceil() as i64 + 1;
        let kb = l.b.map_or(0, |b| steps(b[1], 0.0));
        let ka = l.a.map_or(0, |a| {
            let tilt = l.b.map_or(0.0, |b| kb as Real * b[0].abs());
            steps(a[0], tilt)
        });
        for s in l.shifts(ka, kb) {
            if s == [0.0; 2] {
                continue;
            }
            let d = [d0[0] + s[0], d0[1] + s[1]];
            if d[0].hypot(d[1]) <= reach {
                out.push(at(d));
            }
        }
    }

    fn axis_names(&self) -> [&'static str; 3] {
        ["r", "phi", "z"]
    }

    fn describe(&self, v: usize) -> Vec<(String, Real)> {
        let (lo, hi) = self.bounds(v);
        vec![
            ("r_lo".to_string(), lo),
            ("r_hi".to_string(), hi),
            ("r".to_string(), 0.5 * (lo + hi)),
        ]
    }

    fn neighbours(&self, v: usize, axis: usize) -> (Option<usize>, Option<usize>) {
        if axis != 0 {
            return (None, None);
        }
        ((v > 0).then(|| v - 1), (v + 1 < self.n).then_some(v + 1))
    }

    fn centre(&self, v: usize, axis: usize) -> Real {
        match axis {
            0 => {
                let (lo, hi) = self.bounds(v);
                0.5 * (lo + hi)
            }
            2 if self.dim == Dimension::Three => self.z_mid,
            _ => 0.0,
        }
    }

    fn binned_axes(&self) -> Vec<usize> {
        vec![0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rings(dim: Dimension, r_min: Real, r_max: Real, n: usize) -> CylindricalRings {
        let b = SimBox::orthogonal(
            Vector::new(-1.0, -1.0, 0.0),
            Vector::new(1.0, 1.0, 0.5),
            [false; 3],
        );
        CylindricalRings::new(&b, dim, [0.25, -0.5], r_min, r_max, n).unwrap()
    }

    fn weights(
        g: &CylindricalRings,
        x: [Real; 3],
        a: Real,
        dim: Dimension,
        s: WeightScheme,
    ) -> Vec<(u32, Real)> {
        let mut out = Vec::new();
        g.weights(&Vector::from(x), a, dim, s, &mut out);
        out
    }

    #[test]
    fn frame_is_local_and_defined_on_the_axis() {
        let g = rings(Dimension::Two, 0.0, 1.0, 4);
        let f = g.frame(&Vector::new(0.25, 0.5, 0.0));
        // e_r = ŷ, e_φ = −x̂ at a point straight above the axis.
        assert!((f.row(0) - Vector::new(0.0, 1.0, 0.0).transpose()).norm() < 1e-15);
        assert!((f.row(1) - Vector::new(-1.0, 0.0, 0.0).transpose()).norm() < 1e-15);
        assert_eq!(g.frame(&Vector::new(0.25, -0.5, 0.3)), Matrix::identity());
    }

    #[test]
    fn particle_on_the_axis_is_whole_and_finite() {
        for dim in [Dimension::Two, Dimension::Three] {
            let g = rings(dim, 0.0, 1.0, 10);
            for s in [
                WeightScheme::Center,
                WeightScheme::Slices,
                WeightScheme::Exact,
            ] {
                let w = weights(&g, [0.25, -0.5, 0.1], 0.35, dim, s);
                assert!(w.iter().all(|e| e.1.is_finite() && e.1 > 0.0));
                let t: Real = w.iter().map(|e| e.1).sum();
                assert!((t - 1.0).abs() < 1e-13, "{dim:?} {s:?} {t}");
            }
            // Exact, centred on the axis: ring 0 holds the disk/sphere part with r < 0.1.
            let w = weights(&g, [0.25, -0.5, 0.1], 0.35, dim, WeightScheme::Exact);
            let want = match dim {
                // Disk: (0.1/0.35)².
                Dimension::Two => (0.1f64 / 0.35).powi(2),
                // Ball ∩ cylinder r < ρ₀: π ρ₀² 2z₀ + the two caps above z₀, over (4/3)π a³.
                Dimension::Three => {
                    let (a, r): (Real, Real) = (0.35, 0.1);
                    let z0 = (a * a - r * r).sqrt();
                    let h = a - z0;
                    (r * r * 2.0 * z0 + 2.0 * h * h * (3.0 * a - h) / 3.0) / (4.0 / 3.0 * a.powi(3))
                }
            };
            assert!(
                (w[0].1 - want).abs() < 1e-13,
                "{dim:?} {} vs {want}",
                w[0].1
            );
        }
    }

    #[test]
    fn center_ties_and_edges() {
        let g = rings(Dimension::Two, 0.1, 0.5, 4);
        let c = |r: Real| {
            weights(
                &g,
                [0.25 + r, -0.5, 0.0],
                0.01,
                Dimension::Two,
                WeightScheme::Center,
            )
        };
        assert_eq!(c(0.2), vec![(1, 1.0)]);
        assert_eq!(c(0.5), vec![(3, 1.0)]);
        assert!(c(0.05).is_empty() && c(0.51).is_empty());
        assert_eq!(
            g.describe(1),
            vec![
                ("r_lo".into(), 0.2),
                ("r_hi".into(), 0.30000000000000004),
                ("r".into(), 0.25)
            ]
        );
        assert!((g.measure(0) - PI * (0.04 - 0.01)).abs() < 1e-15);
        assert_eq!(g.neighbours(0, 0), (None, Some(1)));
        assert_eq!(g.neighbours(3, 0), (Some(2), None));
    }
}
