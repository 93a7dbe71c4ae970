//! The simulation box: bounds, periodicity and triclinic tilt.

use crate::math::{Dimension, Real, Vector};

/// LAMMPS-style boundary style of one side of one axis (`p f s m`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Boundary {
    /// `p`: periodic.
    Periodic,
    /// `f`: fixed, non-periodic.
    Fixed,
    /// `s`: shrink-wrapped.
    Shrink,
    /// `m`: shrink-wrapped with a minimum.
    ShrinkMin,
}

impl Boundary {
    /// From a LAMMPS flag letter.
    pub fn from_flag(c: char) -> Option<Self> {
        match c {
            'p' => Some(Boundary::Periodic),
            'f' => Some(Boundary::Fixed),
            's' => Some(Boundary::Shrink),
            'm' => Some(Boundary::ShrinkMin),
            _ => None,
        }
    }

    /// The LAMMPS flag letter.
    pub fn flag(self) -> char {
        match self {
            Boundary::Periodic => 'p',
            Boundary::Fixed => 'f',
            Boundary::Shrink => 's',
            Boundary::ShrinkMin => 'm',
        }
    }
}

/// The simulation box of one snapshot.
///
/// The box is the parallelepiped spanned from `lo` by the edge vectors
/// `a = (Lx, 0, 0)`, `b = (xy, Ly, 0)`, `c = (xz, yz, Lz)` (LAMMPS' restricted triclinic
/// form; `tilt = [xy, xz, yz]`, all zero for an orthogonal box). `lo`/`hi` are the box
/// itself, not LAMMPS' bounding box of a tilted box: see [`SimBox::from_bounding_box`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimBox {
    pub lo: Vector,
    pub hi: Vector,
    /// `[xy, xz, yz]`.
    pub tilt: [Real; 3],
    /// Boundary style of the low and high side of each axis.
    pub boundary: [[Boundary; 2]; 3],
}

impl Default for SimBox {
    fn default() -> Self {
        SimBox::orthogonal(Vector::zeros(), Vector::zeros(), [false; 3])
    }
}

impl SimBox {
    /// An orthogonal box, periodic along the axes flagged `true`, fixed elsewhere.
    pub fn orthogonal(lo: Vector, hi: Vector, periodic: [bool; 3]) -> Self {
        let b = |p: bool| {
            if p {
                [Boundary::Periodic; 2]
            } else {
                [Boundary::Fixed; 2]
            }
        };
        SimBox {
            lo,
            hi,
            tilt: [0.0; 3],
            boundary: [b(periodic[0]), b(periodic[1]), b(periodic[2])],
        }
    }

    /// The box from LAMMPS' `ITEM: BOX BOUNDS xy xz yz` lines, which give the bounding
    /// box of the tilted box, not the box: `xlo = xlo_bound − min(0, xy, xz, xy + xz)`,
    /// `xhi = xhi_bound − max(0, xy, xz, xy + xz)`, `ylo = ylo_bound − min(0, yz)`,
    /// `yhi = yhi_bound − max(0, yz)`.
    pub fn from_bounding_box(
        lo_bound: Vector,
        hi_bound: Vector,
        tilt: [Real; 3],
        boundary: [[Boundary; 2]; 3],
    ) -> Self {
        let [xy, xz, yz] = tilt;
        let xmin = 0.0_f64.min(xy).min(xz).min(xy + xz);
        let xmax = 0.0_f64.max(xy).max(xz).max(xy + xz);
        let lo = Vector::new(lo_bound.x - xmin, lo_bound.y - 0.0_f64.min(yz), lo_bound.z);
        let hi = Vector::new(hi_bound.x - xmax, hi_bound.y - 0.0_f64.max(yz), hi_bound.z);
        SimBox {
            lo,
            hi,
            tilt,
            boundary,
        }
    }

    /// The bounding box LAMMPS writes for this box (inverse of [`Self::from_bounding_box`]).
    pub fn bounding_box(&self) -> (Vector, Vector) {
        let [xy, xz, yz] = self.tilt;
        let xmin = 0.0_f64.min(xy).min(xz).min(xy + xz);
        let xmax = 0.0_f64.max(xy).max(xz).max(xy + xz);
        (
            Vector::new(self.lo.x + xmin, self.lo.y + 0.0_f64.min(yz), self.lo.z),
            Vector::new(self.hi.x + xmax, self.hi.y + 0.0_f64.max(yz), self.hi.z),
        )
    }

    /// The boundary flags as a LAMMPS `BOX BOUNDS` line writes them: `pp ff sm`.
    pub fn boundary_flags(&self) -> String {
        let f: Vec<String> = self
            .boundary
            .iter()
            .map(|s| format!("{}{}", s[0].flag(), s[1].flag()))
            .collect();
        f.join(" ")
    }

    /// The letters of the axes that `axes` marks (`xz`; empty for none).
    pub fn axis_letters(axes: [bool; 3]) -> String {
        "xyz"
            .chars()
            .zip(axes)
            .filter_map(|(c, p)| p.then_some(c))
            .collect()
    }

    /// Whether any tilt factor is non-zero.
    pub fn is_triclinic(&self) -> bool {
        self.tilt.iter().any(|&t| t != 0.0)
    }

    /// Periodicity of each axis.
    pub fn periodic(&self) -> [bool; 3] {
        [0, 1, 2].map(|k| self.boundary[k][0] == Boundary::Periodic)
    }

    /// Sets the periodicity of the axes flagged `true` (others keep their style).
    pub fn set_periodic(&mut self, axes: [bool; 3]) {
        for (k, &p) in axes.iter().enumerate() {
            if p {
                self.boundary[k] = [Boundary::Periodic; 2];
            }
        }
    }

    /// Edge lengths `Lx, Ly, Lz` (of the untilted edges).
    pub fn lengths(&self) -> Vector {
        self.hi - self.lo
    }

    /// The cell matrix whose columns are the edge vectors a, b, c.
    pub fn cell(&self) -> nalgebra::Matrix3<Real> {
        let l = self.lengths();
        let [xy, xz, yz] = self.tilt;
        nalgebra::Matrix3::new(l.x, xy, xz, 0.0, l.y, yz, 0.0, 0.0, l.z)
    }

    /// Box volume in 3D, box area in 2D (the xy face).
    pub fn measure(&self, dim: Dimension) -> Real {
        let l = self.lengths();
        match dim {
            Dimension::Two => l.x * l.y,
            Dimension::Three => l.x * l.y * l.z,
        }
    }

    /// Fractional coordinates of a position (0..1 inside the box).
    pub fn to_fractional(&self, x: &Vector) -> Vector {
        let l = self.lengths();
        let [xy, xz, yz] = self.tilt;
        let d = x - self.lo;
        let sz = d.z / l.z;
        let sy = (d.y - yz * sz) / l.y;
        let sx = (d.x - xy * sy - xz * sz) / l.x;
        Vector::new(sx, sy, sz)
    }

    /// Position of fractional coordinates.
    pub fn from_fractional(&self, s: &Vector) -> Vector {
        self.lo + self.cell() * s
    }

    /// The periodic image of a separation `d` that is shortest along every periodic axis
    /// (in fractional coordinates, so it is exact for tilted boxes whose tilt is at most
    /// half an edge, as LAMMPS requires).
    pub fn minimum_image(&self, d: &Vector) -> Vector {
        let per = self.periodic();
        if !per.iter().any(|&p| p) {
            return *d;
        }
        let l = self.lengths();
        let [xy, xz, yz] = self.tilt;
        let mut d = *d;
        // z first, then y, then x: each shift along c or b moves the lower components too.
        if per[2] && l.z > 0.0 {
            let n = (d.z / l.z).round();
            d.z -= n * l.z;
            d.y -= n * yz;
            d.x -= n * xz;
        }
        if per[1] && l.y > 0.0 {
            let n = (d.y / l.y).round();
            d.y -= n * l.y;
            d.x -= n * xy;
        }
        if per[0] && l.x > 0.0 {
            let n = (d.x / l.x).round();
            d.x -= n * l.x;
        }
        d
    }

    /// Wraps a position into the box along the periodic axes.
    pub fn wrap(&self, x: &Vector) -> Vector {
        let per = self.periodic();
        let mut s = self.to_fractional(x);
        for k in 0..3 {
            if per[k] {
                s[k] -= s[k].floor();
            }
        }
        self.from_fractional(&s)
    }

    /// Unwrapped position of a wrapped position with image flags.
    pub fn unwrap(&self, x: &Vector, image: [i32; 3]) -> Vector {
        x + self.cell() * Vector::new(image[0] as Real, image[1] as Real, image[2] as Real)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounding_box_round_trip() {
        let b = SimBox {
            lo: Vector::new(0.0, 0.0, 0.0),
            hi: Vector::new(10.0, 8.0, 6.0),
            tilt: [2.0, -1.0, 0.5],
            boundary: [[Boundary::Periodic; 2]; 3],
        };
        let (lo, hi) = b.bounding_box();
        // xlo_bound = xlo + min(0, 2, -1, 1) = -1; xhi_bound = 10 + max(0, 2, -1, 1) = 12.
        assert_eq!(lo, Vector::new(-1.0, 0.0, 0.0));
        assert_eq!(hi, Vector::new(12.0, 8.5, 6.0));
        let back = SimBox::from_bounding_box(lo, hi, b.tilt, b.boundary);
        assert_eq!(back, b);
    }

    #[test]
    fn minimum_image_triclinic() {
        let b = SimBox {
            lo: Vector::zeros(),
            hi: Vector::new(10.0, 10.0, 10.0),
            tilt: [3.0, 0.0, 0.0],
            boundary: [[Boundary::Periodic; 2]; 3],
        };
        // A separation of one b edge plus a little is the little.
        let d = Vector::new(3.0 + 0.1, 10.0 + 0.2, 0.3);
        let m = b.minimum_image(&d);
        assert!((m - Vector::new(0.1, 0.2, 0.3)).norm() < 1e-12);
        let x = Vector::new(1.0, 2.0, 3.0);
        let s = b.to_fractional(&x);
        assert!((b.from_fractional(&s) - x).norm() < 1e-12);
    }

    #[test]
    fn non_periodic_axes_are_left_alone() {
        let b = SimBox::orthogonal(
            Vector::zeros(),
            Vector::new(1.0, 1.0, 1.0),
            [true, false, false],
        );
        let m = b.minimum_image(&Vector::new(0.9, 0.9, 0.9));
        assert!((m - Vector::new(-0.1, 0.9, 0.9)).norm() < 1e-12);
        let w = b.wrap(&Vector::new(1.25, 1.25, -0.5));
        assert!((w - Vector::new(0.25, 1.25, -0.5)).norm() < 1e-12);
    }
}
