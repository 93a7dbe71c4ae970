//! Minimum images, fast for the common case of a separation already shorter than half
//! the box.

use granavg_model::{SimBox, Vector};

/// Minimum-image separations in one snapshot's box.
#[derive(Debug, Clone, Copy)]
pub struct Imager<'a> {
    sim_box: &'a SimBox,
    half: Vector,
    length: Vector,
    periodic: [bool; 3],
    orthogonal: bool,
}

impl<'a> Imager<'a> {
    pub fn new(sim_box: &'a SimBox) -> Self {
        let length = sim_box.lengths();
        Imager {
            sim_box,
            half: length * 0.5,
            length,
            periodic: sim_box.periodic(),
            orthogonal: !sim_box.is_triclinic(),
        }
    }

    /// The periodic image of `d` that is shortest along every periodic axis
    /// (`SimBox::minimum_image`, without rounding where no axis needs it).
    #[inline]
    pub fn image(&self, d: &Vector) -> Vector {
        if !self.orthogonal {
            return self.sim_box.minimum_image(d);
        }
        let mut d = *d;
        for a in 0..3 {
            if self.periodic[a] && d[a].abs() > self.half[a] && self.length[a] > 0.0 {
                d[a] -= (d[a] / self.length[a]).round() * self.length[a];
            }
        }
        d
    }

    /// `x` wrapped into the box along the periodic axes (`SimBox::wrap`, without
    /// arithmetic for a position already inside).
    #[inline]
    pub fn wrap(&self, x: &Vector) -> Vector {
        if !self.orthogonal {
            return self.sim_box.wrap(x);
        }
        let mut x = *x;
        for a in 0..3 {
            let lo = self.sim_box.lo[a];
            if self.periodic[a]
                && self.length[a] > 0.0
                && !(x[a] >= lo && x[a] < lo + self.length[a])
            {
                x[a] -= ((x[a] - lo) / self.length[a]).floor() * self.length[a];
            }
        }
        x
    }

    /// The box.
    pub fn sim_box(&self) -> &SimBox {
        self.sim_box
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_box() {
        let b = SimBox::orthogonal(
            Vector::zeros(),
            Vector::new(2.0, 3.0, 4.0),
            [true, false, true],
        );
        let im = Imager::new(&b);
        for d in [
            Vector::new(0.3, 2.9, -1.9),
            Vector::new(1.7, -2.9, 2.1),
            Vector::new(-5.1, 0.0, 7.9),
            Vector::new(1.0, 1.5, 2.0),
        ] {
            let want = b.minimum_image(&d);
            let got = im.image(&d);
            for a in 0..3 {
                assert!(
                    (got[a] - want[a]).abs() < 1e-15
                        || (got[a].abs() - want[a].abs()).abs() < 1e-15,
                    "{d:?}"
                );
            }
        }
        assert_eq!(im.sim_box().measure(granavg_model::Dimension::Three), 24.0);
        let inside = im.wrap(&Vector::new(2.5, 7.0, -0.5));
        assert!((inside - b.wrap(&Vector::new(2.5, 7.0, -0.5))).norm() < 1e-15);
    }
}
