//! Finds which sphere a point is, up to a periodic image.
//!
//! YADE's interaction files carry no ids (VTKExporter) or only some (VTKRecorder writes extra
//! points for interactions that cross the periodic cell), so their endpoints are matched to
//! sphere centres: a point is sphere `s` when `p − x_s` is a whole number of cell vectors
//! (`H k`, `k` integer; `k = 0` without periodicity), to within a tolerance that covers the
//! files' rounding.

use granavg_model::{Matrix, Vector};

/// A grid over the spheres' wrapped fractional coordinates (or, without periodicity, over
/// their bounding box), rebuilt per snapshot with its buffers kept.
#[derive(Debug, Default, Clone)]
pub struct ImageMatcher {
    /// Cell matrix (columns a, b, c) and its inverse.
    h: Matrix,
    h_inv: Matrix,
    origin: Vector,
    periodic: [bool; 3],
    nb: [usize; 3],
    /// Wrapped fractional coordinates of each sphere.
    frac: Vec<Vector>,
    /// Sphere rows sorted by bin, and where each bin starts.
    order: Vec<u32>,
    starts: Vec<u32>,
    tol: f64,
}

/// A matched point: the sphere row and the image `k` with `p = x_row + H k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Match {
    pub row: usize,
    pub image: [i64; 3],
}

impl ImageMatcher {
    /// Builds the grid for sphere centres `x`. `cell` is `(origin, H, periodic axes)`; without
    /// one, the bounding box of the centres is used and nothing wraps. `tol` is the largest
    /// distance at which a point still counts as a centre.
    pub fn rebuild(&mut self, x: &[Vector], cell: Option<(Vector, Matrix, [bool; 3])>, tol: f64) {
        let (origin, h, periodic) = cell.unwrap_or_else(|| {
            let mut lo = Vector::repeat(f64::INFINITY);
            let mut hi = Vector::repeat(f64::NEG_INFINITY);
            for p in x {
                lo = lo.inf(p);
                hi = hi.sup(p);
            }
            if x.is_empty() {
                lo = Vector::zeros();
                hi = Vector::zeros();
            }
            let pad = Vector::repeat(tol.max(1e-300));
            let lo = lo - pad;
            let size = hi + pad - lo;
            (lo, Matrix::from_diagonal(&size), [false; 3])
        });
        self.origin = origin;
        self.h = h;
        self.h_inv = h.try_inverse().unwrap_or_else(Matrix::identity);
        self.periodic = periodic;
        self.tol = tol;
        // About one sphere per bin, at least one bin, bins no thinner than the tolerance.
        let per_axis = ((x.len() as f64).cbrt().floor() as usize).clamp(1, 256);
        for k in 0..3 {
            let edge = h.column(k).norm();
            let max_bins = if tol > 0.0 {
                (edge / (2.0 * tol)).floor() as usize
            } else {
                per_axis
            };
            self.nb[k] = per_axis.min(max_bins.max(1));
        }
        self.frac.clear();
        for p in x {
            let mut s = self.h_inv * (p - self.origin);
            for k in 0..3 {
                if self.periodic[k] {
                    s[k] -= s[k].floor();
                }
            }
            self.frac.push(s);
        }
        let nbins = self.nb[0] * self.nb[1] * self.nb[2];
        self.starts.clear();
        self.starts.resize(nbins + 1, 0);
        for s in &self.frac {
            let b = self.bin_of(s);
            self.starts[b + 1] += 1;
        }
        for b in 0..nbins {
            self.starts[b + 1] += self.starts[b];
        }
        self.order.clear();
        self.order.resize(x.len(), 0);
        let mut fill: Vec<u32> = self.starts[..nbins].to_vec();
        for (row, s) in self.frac.iter().enumerate() {
            let b = self.bin_of(s);
            self.order[fill[b] as usize] = row as u32;
            fill[b] += 1;
        }
    }

    fn bin_index(&self, s: &Vector) -> [i64; 3] {
        [0, 1, 2].map(|k| {
            let v = (s[k] * self.nb[k] as f64).floor();
            if v.is_finite() {
                (v as i64).clamp(0, self.nb[k] as i64 - 1)
            } else {
                0
            }
        })
    }

    fn bin_of(&self, s: &Vector) -> usize {
        let b = self.bin_index(s);
        (b[0] as usize * self.nb[1] + b[1] as usize) * self.nb[2] + b[2] as usize
    }

    /// The sphere whose centre `p` is (up to an image), the nearest within the tolerance.
    pub fn find(&self, p: &Vector) -> Option<Match> {
        if self.frac.is_empty() || !p.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut s = self.h_inv * (p - self.origin);
        let mut shift = [0i64; 3];
        for k in 0..3 {
            if self.periodic[k] {
                let f = s[k].floor();
                if f.abs() > 1e15 {
                    return None;
                }
                shift[k] = f as i64;
                s[k] -= f;
            }
        }
        let b = self.bin_index(&s);
        let mut best: Option<(f64, usize)> = None;
        let range = |k: usize| -> Vec<i64> {
            let n = self.nb[k] as i64;
            let mut v: Vec<i64> = (-1..=1)
                .map(|d| b[k] + d)
                .filter_map(|i| {
                    if self.periodic[k] {
                        Some(i.rem_euclid(n))
                    } else if (0..n).contains(&i) {
                        Some(i)
                    } else {
                        None
                    }
                })
                .collect();
            v.sort_unstable();
            v.dedup();
            v
        };
        let (rx, ry, rz) = (range(0), range(1), range(2));
        for &ix in &rx {
            for &iy in &ry {
                for &iz in &rz {
                    let bin = (ix as usize * self.nb[1] + iy as usize) * self.nb[2] + iz as usize;
                    for &row in
                        &self.order[self.starts[bin] as usize..self.starts[bin + 1] as usize]
                    {
                        let mut d = s - self.frac[row as usize];
                        for k in 0..3 {
                            if self.periodic[k] {
                                d[k] -= d[k].round();
                            }
                        }
                        let dist = (self.h * d).norm();
                        if dist <= self.tol && best.is_none_or_gt(dist) {
                            best = Some((dist, row as usize));
                        }
                    }
                }
            }
        }
        let (_, row) = best?;
        // The whole image: from the wrap of p and the wrap of the sphere, plus the round-off.
        let mut d = s - self.frac[row];
        let mut image = shift;
        for k in 0..3 {
            if self.periodic[k] {
                let r = d[k].round();
                d[k] -= r;
                image[k] += r as i64;
            }
        }
        Some(Match { row, image })
    }

    /// The cell matrix `H`.
    pub fn cell(&self) -> &Matrix {
        &self.h
    }
}

trait BestExt {
    fn is_none_or_gt(&self, d: f64) -> bool;
}

impl BestExt for Option<(f64, usize)> {
    fn is_none_or_gt(&self, d: f64) -> bool {
        self.map_or(true, |(b, _)| d < b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_images_in_a_tilted_cell() {
        let h = Matrix::new(2.0, 0.5, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0);
        let x = vec![
            Vector::new(0.1, 0.1, 0.1),
            Vector::new(1.0, 1.0, 1.0),
            Vector::new(1.9, 0.2, 1.5),
        ];
        let mut m = ImageMatcher::default();
        m.rebuild(&x, Some((Vector::zeros(), h, [true; 3])), 1e-6);
        // Sphere 2 shifted by a + 2b − c, with a little round-off.
        let p = x[2] + h * Vector::new(1.0, 2.0, -1.0) + Vector::repeat(1e-8);
        assert_eq!(
            m.find(&p),
            Some(Match {
                row: 2,
                image: [1, 2, -1]
            })
        );
        assert_eq!(
            m.find(&x[0]),
            Some(Match {
                row: 0,
                image: [0, 0, 0]
            })
        );
        assert_eq!(m.find(&Vector::new(0.6, 0.6, 0.6)), None);
        // Without a cell nothing wraps.
        m.rebuild(&x, None, 1e-6);
        assert_eq!(
            m.find(&x[1]),
            Some(Match {
                row: 1,
                image: [0, 0, 0]
            })
        );
        assert_eq!(m.find(&(x[1] + h * Vector::new(1.0, 0.0, 0.0))), None);
    }
}
