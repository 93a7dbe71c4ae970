//! Cartesian bins in 1, 2 or 3 dimensions over a region of the box.
//!
//! The grid works in the fractional coordinates s = H⁻¹(x − o) of its region: `o` is the
//! region's low corner and the columns of H its edge vectors. For an orthogonal region H
//! is diagonal and the cells are boxes; for a triclinic periodic box taken whole (the
//! default region) H is the box's cell matrix and the cells are the parallelepipeds
//! between the lattice planes s_k = i/n_k. Cell indices are `i + n_x (j + n_y k)`.
//!
//! Periodicity: an axis wraps when the box is periodic along it and the region spans the
//! box along it (the default region, or `--box` bounds equal to the box's within
//! [`SPAN_TOLERANCE`] of its period; a `--box` on a triclinic box never wraps). Parts of a
//! particle sticking out of a wrapping region come back on the other side. Along a periodic
//! axis that the region does not span, the particle's periodic images that reach the
//! region are shared among the cells as well ([`Volumes::images`]): the space the region
//! covers holds the material of every period, also where the region reaches past the box's
//! planes or, in a tilted box, past its parallelepiped. Along a non-periodic axis the parts
//! outside the region are lost, so the weights sum to the fraction of the particle (and its
//! images) inside the region.
//!
//! Ties (`center`): cells are half-open `[lo, hi)` along every axis, except that the last
//! cell of a non-periodic axis also holds its upper boundary; a centre outside a
//! non-periodic region gets no weight.
//!
//! 2D data is never binned in z and ignores the region's z extent.

use super::{slab_fraction, sphere_geometry, Volumes, VolumesError, WeightScheme};
use crate::volumes::disk_geometry;
use granavg_model::{Dimension, Matrix, Real, SimBox, Vector};

/// Bins over a (possibly periodic, possibly triclinic) region.
#[derive(Debug, Clone)]
pub struct CartesianGrid {
    /// Low corner of the region.
    origin: Vector,
    /// Edge vectors of the region as columns (upper triangular).
    cell: Matrix,
    /// `cell⁻¹`.
    inv: Matrix,
    /// |row k of `inv`|: fractional units per unit of length normal to the planes s_k.
    gnorm: [Real; 3],
    n: [usize; 3],
    /// `1 / n` per axis: cell k's planes are at s = k / n, computed as k · (1/n) the same
    /// way everywhere so that neighbouring cells share their plane exactly.
    inv_n: [Real; 3],
    periodic: [bool; 3],
    /// Periodic axes of the box that the region does not wrap: the particle's images along
    /// them are taken (see the module's comment).
    image_axes: [bool; 3],
    dim: Dimension,
}

/// How close (as a fraction of the box's length along an axis) `--box` bounds must be to the
/// box's own to span it: a region a millionth of a period off the box is the box. A cell
/// deformed by `fix deform` ends at 7.4999999999999990e-03 where the user types 0.0075, and
/// taken literally the region would stop wrapping 1e-18 m beyond the box.
pub const SPAN_TOLERANCE: Real = 1e-6;

/// Whether `region` bounds `lo`, `hi` along an axis are the box's `blo`, `bhi`.
fn spans(lo: Real, hi: Real, blo: Real, bhi: Real) -> bool {
    let tol = SPAN_TOLERANCE * (bhi - blo).abs();
    (lo - blo).abs() <= tol && (hi - bhi).abs() <= tol
}

/// ⌊x⌋ as an integer without a libm call (x86-64's baseline has no rounding
/// instruction); saturates like `as` for huge values, NaN gives 0.
#[inline]
fn floor_i64(x: Real) -> i64 {
    let t = x as i64;
    t - ((t as Real) > x) as i64
}

const AXES: [&str; 3] = ["x", "y", "z"];

impl CartesianGrid {
    /// Bins `bins` (x, y, z counts; missing ones are 1) over `region`
    /// (`[xlo, xhi, ylo, yhi]` or with `zlo, zhi`; `None`: the box, triclinic included).
    pub fn new(
        sim_box: &SimBox,
        dim: Dimension,
        bins: &[usize],
        region: Option<&[Real]>,
    ) -> Result<Self, VolumesError> {
        let mut n = [1usize; 3];
        for (k, &b) in bins.iter().enumerate().take(3) {
            n[k] = b.max(1);
        }
        if dim == Dimension::Two && n[2] > 1 {
            return Err(VolumesError::TooManyAxes {
                bins: bins
                    .iter()
                    .map(|b| b.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
            });
        }
        let count = n.iter().map(|&k| k as u128).product::<u128>();
        if count > u32::MAX as u128 {
            return Err(VolumesError::TooManyVolumes {
                bins: bins
                    .iter()
                    .map(|b| b.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
                count,
                max: u32::MAX,
            });
        }
        let axes = dim.count();
        let box_per = sim_box.periodic();
        let mut lo = sim_box.lo;
        let mut hi = sim_box.hi;
        let periodic = Self::wrapped_axes(sim_box, dim, region);
        let mut image_axes = [false; 3];
        let mut tilt = sim_box.tilt;
        if let Some(r) = region {
            for k in 0..(r.len() / 2).min(3) {
                if periodic[k] {
                    // A region that is the box (within the tolerance) is the box exactly.
                    continue;
                }
                lo[k] = r[2 * k];
                hi[k] = r[2 * k + 1];
            }
            image_axes = [0, 1, 2].map(|k| box_per[k] && !periodic[k]);
            tilt = [0.0; 3];
        }
        if dim == Dimension::Two {
            // The z extent of 2D data means nothing (often 0 or ±0.5): a unit dummy.
            lo.z = 0.0;
            hi.z = 1.0;
            image_axes[2] = false;
            tilt[1] = 0.0;
            tilt[2] = 0.0;
        }
        for k in 0..axes {
            if !(lo[k] < hi[k]) || !(hi[k] - lo[k]).is_finite() {
                return Err(VolumesError::EmptyRange {
                    what: if region.is_some() { "--box" } else { "the box" },
                    axis: AXES[k],
                    lo: lo[k],
                    hi: hi[k],
                });
            }
        }
        let l = hi - lo;
        let [xy, xz, yz] = tilt;
        let cell = Matrix::new(l.x, xy, xz, 0.0, l.y, yz, 0.0, 0.0, l.z);
        // Upper triangular with a positive diagonal: always invertible.
        let inv = cell.try_inverse().ok_or(VolumesError::EmptyRange {
            what: "the box",
            axis: "x",
            lo: lo.x,
            hi: hi.x,
        })?;
        let gnorm = [0, 1, 2].map(|k| inv.row(k).norm());
        Ok(CartesianGrid {
            origin: lo,
            cell,
            inv,
            gnorm,
            n,
            inv_n: n.map(|k| 1.0 / k as Real),
            periodic,
            image_axes,
            dim,
        })
    }

    /// The axes along which the cells of `region` (`None`: the box) over `sim_box` wrap:
    /// the box's periodic axes that the region spans (within [`SPAN_TOLERANCE`]); none for a
    /// region in a triclinic box, and never z for 2D data.
    pub fn wrapped_axes(sim_box: &SimBox, dim: Dimension, region: Option<&[Real]>) -> [bool; 3] {
        let box_per = sim_box.periodic();
        let mut periodic = match region {
            None => box_per,
            Some(r) => [0, 1, 2].map(|k| {
                box_per[k]
                    && !sim_box.is_triclinic()
                    && match r.get(2 * k..2 * k + 2) {
                        Some(&[lo, hi]) => spans(lo, hi, sim_box.lo[k], sim_box.hi[k]),
                        // An axis the region leaves out is the box's.
                        _ => true,
                    }
            }),
        };
        if dim == Dimension::Two {
            periodic[2] = false;
        }
        periodic
    }

    /// Bins per axis.
    pub fn bins(&self) -> [usize; 3] {
        self.n
    }

    /// Whether each axis wraps.
    pub fn periodic(&self) -> [bool; 3] {
        self.periodic
    }

    /// Whether the cells are parallelepipeds (bins in fractional coordinates of a
    /// triclinic box).
    pub fn is_triclinic(&self) -> bool {
        self.cell[(0, 1)] != 0.0 || self.cell[(0, 2)] != 0.0 || self.cell[(1, 2)] != 0.0
    }

    fn index(&self, v: usize) -> [usize; 3] {
        let i = v % self.n[0];
        let j = (v / self.n[0]) % self.n[1];
        let k = v / (self.n[0] * self.n[1]);
        [i, j, k]
    }

    fn flat(&self, ijk: [usize; 3]) -> u32 {
        (ijk[0] + self.n[0] * (ijk[1] + self.n[1] * ijk[2])) as u32
    }

    /// Number of axes binned for data of dimension `dim`.
    fn axes(&self, dim: Dimension) -> usize {
        if self.dim == Dimension::Two || dim == Dimension::Two {
            2
        } else {
            3
        }
    }

    /// Fractional coordinates of `x`, wrapped into `[0, 1)` along periodic axes.
    fn fractional(&self, x: &Vector) -> Vector {
        let mut s = self.inv * (x - self.origin);
        for k in 0..3 {
            if self.periodic[k] {
                s[k] -= if s[k].abs() < 1e15 {
                    floor_i64(s[k]) as Real
                } else {
                    s[k].floor()
                };
                if s[k] >= 1.0 {
                    // −tiny − (−1) rounds to 1.
                    s[k] = 0.0;
                }
            }
        }
        s
    }

    fn center_weight(&self, s: &Vector, axes: usize, out: &mut Vec<(u32, Real)>) {
        let mut ijk = [0usize; 3];
        for k in 0..axes {
            if !(0.0..=1.0).contains(&s[k]) {
                return;
            }
            ijk[k] = (floor_i64(s[k] * self.n[k] as Real) as usize).min(self.n[k] - 1);
        }
        out.push((self.flat(ijk), 1.0));
    }

    /// The raw (unwrapped) cell indices along axis `k` that a particle of fractional
    /// half-extent `e` at `s` can touch: `(first, count)`; count 0 when it misses.
    fn range(&self, k: usize, s: Real, e: Real) -> (i64, usize) {
        let n = self.n[k] as Real;
        let lo = floor_i64((s - e) * n);
        let hi = floor_i64((s + e) * n);
        let (lo, hi) = if self.periodic[k] {
            (lo, hi)
        } else {
            (lo.max(0), hi.min(self.n[k] as i64 - 1))
        };
        if hi < lo {
            (0, 0)
        } else {
            (lo, (hi - lo) as usize + 1)
        }
    }

    /// Fraction of the particle between the planes of raw cell `i` along axis `k`
    /// (`inv_e` = 1 / the particle's fractional half-extent along k).
    #[inline]
    fn axis_fraction(&self, dim: Dimension, k: usize, i: i64, s: Real, inv_e: Real) -> Real {
        let lo = (i as Real * self.inv_n[k] - s) * inv_e;
        let hi = ((i + 1) as Real * self.inv_n[k] - s) * inv_e;
        slab_fraction::slab_fraction(dim, lo, hi)
    }

    fn wrap(&self, k: usize, i: i64) -> usize {
        i.rem_euclid(self.n[k] as i64) as usize
    }

    /// `slices`: per-axis slab fractions (periodic images of one cell merged), then their
    /// products. `out` holds the per-axis lists first and the products after them.
    fn slices(&self, s: &Vector, a: Real, dim: Dimension, axes: usize, out: &mut Vec<(u32, Real)>) {
        let mut lists = [(0usize, 1usize); 3];
        let mut wrapped = false;
        for k in 0..3 {
            if k >= axes {
                lists[k] = (out.len(), 1);
                out.push((0, 1.0));
                continue;
            }
            let e = a * self.gnorm[k];
            let (first, count) = self.range(k, s[k], e);
            let start = out.len();
            let nk = self.n[k];
            let inv_e = 1.0 / e;
            for m in 0..count {
                let i = first + m as i64;
                let f = self.axis_fraction(dim, k, i, s[k], inv_e);
                if m < nk {
                    out.push((self.wrap(k, i) as u32, f));
                } else {
                    // A particle longer than the periodic box: fold onto its first image.
                    out[start + m % nk].1 += f;
                }
            }
            if self.periodic[k] && count > 0 && (first < 0 || first + count as i64 > nk as i64) {
                wrapped = true;
            }
            lists[k] = (start, count.min(nk));
        }
        let scratch = out.len();
        for kz in lists[2].0..lists[2].0 + lists[2].1 {
            let (iz, fz) = out[kz];
            for jy in lists[1].0..lists[1].0 + lists[1].1 {
                let (iy, fy) = out[jy];
                let fyz = fy * fz;
                for ix in lists[0].0..lists[0].0 + lists[0].1 {
                    let (i, fx) = out[ix];
                    let w = fx * fyz;
                    if w > 0.0 {
                        let v = self.flat([i as usize, iy as usize, iz as usize]);
                        // Folded periodic images can add up to 1 + ulp.
                        out.push((v, w.min(1.0)));
                    }
                }
            }
        }
        out.drain(..scratch);
        if wrapped {
            out.sort_unstable_by_key(|e| e.0);
        }
    }

    /// `exact`: the cell's planes cut the particle along at most one axis → that axis'
    /// slab fraction (exact); otherwise the closed-form disk ∩ polygon area (2D) or the
    /// quadrature of it over z (3D).
    fn exact(&self, s: &Vector, a: Real, dim: Dimension, axes: usize, out: &mut Vec<(u32, Real)>) {
        let mut lists = [(0i64, 1usize, 0usize); 3];
        let mut wrapped = false;
        for k in 0..3 {
            if k >= axes {
                lists[k] = (0, 1, out.len());
                out.push((0, 1.0));
                continue;
            }
            let e = a * self.gnorm[k];
            let (first, count) = self.range(k, s[k], e);
            let start = out.len();
            let inv_e = 1.0 / e;
            for m in 0..count {
                let i = first + m as i64;
                let f = self.axis_fraction(dim, k, i, s[k], inv_e);
                out.push((self.wrap(k, i) as u32, f));
            }
            if self.periodic[k]
                && count > 0
                && (first < 0 || first + count as i64 > self.n[k] as i64)
            {
                wrapped = true;
            }
            lists[k] = (first, count, start);
        }
        let scratch = out.len();
        let vol = match dim {
            Dimension::Two => std::f64::consts::PI * a * a,
            Dimension::Three => 4.0 / 3.0 * std::f64::consts::PI * a * a * a,
        };
        for mz in 0..lists[2].1 {
            let (iz, fz) = out[lists[2].2 + mz];
            for my in 0..lists[1].1 {
                let (iy, fy) = out[lists[1].2 + my];
                for mx in 0..lists[0].1 {
                    let (ix, fx) = out[lists[0].2 + mx];
                    if fx <= 0.0 || fy <= 0.0 || fz <= 0.0 {
                        continue;
                    }
                    let cuts = (fx < 1.0) as u8 + (fy < 1.0) as u8 + (fz < 1.0) as u8;
                    let w = if cuts <= 1 {
                        fx * fy * fz
                    } else {
                        let raw = [
                            lists[0].0 + mx as i64,
                            lists[1].0 + my as i64,
                            lists[2].0 + mz as i64,
                        ];
                        self.cell_intersection(s, a, dim, raw) / vol
                    };
                    if w > 0.0 {
                        let v = self.flat([ix as usize, iy as usize, iz as usize]);
                        out.push((v, w.min(1.0)));
                    }
                }
            }
        }
        out.drain(..scratch);
        if wrapped {
            out.sort_unstable_by_key(|e| e.0);
            merge_duplicates(out);
        }
    }

    /// Area (2D) or volume (3D) of raw cell `raw` ∩ the particle, in coordinates local
    /// to the particle centre.
    fn cell_intersection(&self, s: &Vector, a: Real, dim: Dimension, raw: [i64; 3]) -> Real {
        let h = &self.cell;
        // Fractional offsets of the cell's low corner from the particle centre.
        let plane = |k: usize, i: i64| i as Real * self.inv_n[k] - s[k];
        let (sx0, sx1) = (plane(0, raw[0]), plane(0, raw[0] + 1));
        let (sy0, sy1) = (plane(1, raw[1]), plane(1, raw[1] + 1));
        let p = |sx: Real, sy: Real| [h[(0, 0)] * sx + h[(0, 1)] * sy, h[(1, 1)] * sy];
        let poly = [p(sx0, sy0), p(sx1, sy0), p(sx1, sy1), p(sx0, sy1)];
        match dim {
            Dimension::Two => disk_geometry::disk_polygon_area(a, &poly),
            Dimension::Three => {
                let lz = h[(2, 2)];
                let (z0, z1) = if self.axes(dim) == 3 {
                    (plane(2, raw[2]) * lz, plane(2, raw[2] + 1) * lz)
                } else {
                    (-a, a)
                };
                let q = [h[(0, 2)] / lz, h[(1, 2)] / lz];
                sphere_geometry::ball_prism_volume(a, &poly, q, z0, z1)
            }
        }
    }
}

/// Sums neighbouring entries with equal indices (`out` sorted by index).
fn merge_duplicates(out: &mut Vec<(u32, Real)>) {
    let mut w = 0;
    for r in 0..out.len() {
        if w > 0 && out[w - 1].0 == out[r].0 {
            // Periodic images of one cell: their sum can round to 1 + ulp.
            out[w - 1].1 = (out[w - 1].1 + out[r].1).min(1.0);
        } else {
            out[w] = out[r];
            w += 1;
        }
    }
    out.truncate(w);
}

impl Volumes for CartesianGrid {
    fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    fn measure(&self, _v: usize) -> Real {
        let c = &self.cell;
        match self.dim {
            Dimension::Two => c[(0, 0)] * c[(1, 1)] / (self.n[0] * self.n[1]) as Real,
            Dimension::Three => {
                c[(0, 0)] * c[(1, 1)] * c[(2, 2)] / (self.n[0] * self.n[1] * self.n[2]) as Real
            }
        }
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
        if !(x.iter().all(|c| c.is_finite()) && a.is_finite()) {
            return;
        }
        let axes = self.axes(dim);
        let s = self.fractional(x);
        if scheme == WeightScheme::Center || a <= 0.0 {
            self.center_weight(&s, axes, out);
            return;
        }
        match scheme {
            WeightScheme::Slices => self.slices(&s, a, dim, axes, out),
            _ => self.exact(&s, a, dim, axes, out),
        }
    }

    fn frame(&self, _x: &Vector) -> Matrix {
        Matrix::identity()
    }

    /// `x`, then every periodic image of it, along the box's periodic axes that the region
    /// does not wrap, whose sphere (disk) reaches the region, in a fixed order (z outer, x
    /// inner). The lattice is that of the snapshot's own box, so a cell that deforms under a
    /// fixed `--box` moves its images with it.
    fn images(&self, x: &Vector, a: Real, sim_box: &SimBox, out: &mut Vec<Vector>) {
        out.clear();
        out.push(*x);
        let per = sim_box.periodic();
        let axes = [0, 1, 2].map(|k| self.image_axes[k] && per[k]);
        if !(axes.iter().any(|&p| p) && x.iter().all(|c| c.is_finite()) && a.is_finite()) {
            return;
        }
        let cell = sim_box.cell();
        let Some(inv) = cell.try_inverse() else {
            return;
        };
        let a = a.max(0.0);
        let lo = self.origin;
        let hi = self.origin + Vector::new(self.cell[(0, 0)], self.cell[(1, 1)], self.cell[(2, 2)]);
        let flat = self.dim == Dimension::Two;
        // The region's extent in the box's fractional coordinates (linear in the position, so
        // each term takes its least and greatest over the region's range on its axis), against
        // the particle's centre and fractional half-extent: the shifts whose image can reach.
        let s = inv * (x - sim_box.lo);
        let (dlo, dhi) = (lo - sim_box.lo, hi - sim_box.lo);
        let mut range = [(0i64, 0i64); 3];
        for k in 0..3 {
            if !axes[k] {
                continue;
            }
            let (mut smin, mut smax) = (0.0, 0.0);
            for j in 0..3 {
                let (a, b) = (inv[(k, j)] * dlo[j], inv[(k, j)] * dhi[j]);
                smin += a.min(b);
                smax += a.max(b);
            }
            let e = a * inv.row(k).norm();
            range[k] = (
                (smin - s[k] - e).ceil() as i64,
                (smax - s[k] + e).floor() as i64,
            );
        }
        for nz in range[2].0..=range[2].1 {
            for ny in range[1].0..=range[1].1 {
                for nx in range[0].0..=range[0].1 {
                    if (nx, ny, nz) == (0, 0, 0) {
                        continue;
                    }
                    let img = x + cell * Vector::new(nx as Real, ny as Real, nz as Real);
                    // The squared distance from the image's centre to the region.
                    let gap2: Real = (0..if flat { 2 } else { 3 })
                        .map(|k| (lo[k] - img[k]).max(img[k] - hi[k]).max(0.0).powi(2))
                        .sum();
                    if gap2 <= a * a {
                        out.push(img);
                    }
                }
            }
        }
    }

    fn axis_names(&self) -> [&'static str; 3] {
        AXES
    }

    /// `x_lo x_hi x` per binned axis (all axes of the data when none is binned). For a
    /// triclinic grid the bounds are those of the cell's centre line along the axis.
    fn describe(&self, v: usize) -> Vec<(String, Real)> {
        let mut axes = self.binned_axes();
        if axes.is_empty() {
            axes = (0..self.dim.count()).collect();
        }
        let ijk = self.index(v);
        let mut cols = Vec::with_capacity(3 * axes.len());
        for k in axes {
            let mut lo = Vector::from_fn(|m, _| (ijk[m] as Real + 0.5) / self.n[m] as Real);
            let mut hi = lo;
            lo[k] = ijk[k] as Real / self.n[k] as Real;
            hi[k] = (ijk[k] + 1) as Real / self.n[k] as Real;
            let xl = self.origin + self.cell * lo;
            let xh = self.origin + self.cell * hi;
            cols.push((format!("{}_lo", AXES[k]), xl[k]));
            cols.push((format!("{}_hi", AXES[k]), xh[k]));
            cols.push((AXES[k].to_string(), self.centre(v, k)));
        }
        cols
    }

    fn neighbours(&self, v: usize, axis: usize) -> (Option<usize>, Option<usize>) {
        let ijk = self.index(v);
        let n = self.n[axis];
        if axis >= 3 || n == 1 {
            return (None, None);
        }
        let step = |i: usize| {
            let mut m = ijk;
            m[axis] = i;
            self.flat(m) as usize
        };
        let i = ijk[axis];
        if self.periodic[axis] {
            (Some(step((i + n - 1) % n)), Some(step((i + 1) % n)))
        } else {
            (
                (i > 0).then(|| step(i - 1)),
                (i + 1 < n).then(|| step(i + 1)),
            )
        }
    }

    fn centre(&self, v: usize, axis: usize) -> Real {
        let ijk = self.index(v);
        let s = Vector::from_fn(|m, _| (ijk[m] as Real + 0.5) / self.n[m] as Real);
        (self.origin + self.cell * s)[axis]
    }

    fn binned_axes(&self) -> Vec<usize> {
        (0..3).filter(|&k| self.n[k] > 1).collect()
    }

    fn corners(&self, v: usize) -> Option<Vec<Vector>> {
        let ijk = self.index(v);
        // The same fractions as `describe`, so corners and bounds columns agree exactly.
        let at = |di: usize, dj: usize, dk: usize| {
            let s = Vector::new(
                (ijk[0] + di) as Real / self.n[0] as Real,
                (ijk[1] + dj) as Real / self.n[1] as Real,
                (ijk[2] + dk) as Real / self.n[2] as Real,
            );
            self.origin + self.cell * s
        };
        let face = [(0, 0), (1, 0), (1, 1), (0, 1)];
        Some(match self.dim {
            Dimension::Two => face
                .iter()
                .map(|&(i, j)| {
                    let mut p = at(i, j, 0);
                    p.z = 0.0;
                    p
                })
                .collect(),
            Dimension::Three => [0, 1]
                .iter()
                .flat_map(|&k| face.iter().map(move |&(i, j)| (i, j, k)))
                .map(|(i, j, k)| at(i, j, k))
                .collect(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volumes::slab_fraction::cap_fraction;
    use granavg_model::Boundary;

    fn grid(
        dim: Dimension,
        lo: [Real; 3],
        hi: [Real; 3],
        per: [bool; 3],
        bins: &[usize],
    ) -> CartesianGrid {
        let b = SimBox::orthogonal(Vector::from(lo), Vector::from(hi), per);
        CartesianGrid::new(&b, dim, bins, None).unwrap()
    }

    fn weights(
        g: &CartesianGrid,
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
    fn disk_half_in_a_bin() {
        let g = grid(Dimension::Two, [0.0; 3], [2.0, 1.0, 0.0], [false; 3], &[2]);
        for s in [WeightScheme::Slices, WeightScheme::Exact] {
            let w = weights(&g, [1.0, 0.5, 0.0], 0.2, Dimension::Two, s);
            assert_eq!(w.len(), 2);
            assert_eq!(w[0].0, 0);
            assert!((w[0].1 - 0.5).abs() < 1e-15 && (w[1].1 - 0.5).abs() < 1e-15);
        }
        // Centre exactly on the boundary: the upper bin (half-open cells).
        assert_eq!(
            weights(
                &g,
                [1.0, 0.5, 0.0],
                0.2,
                Dimension::Two,
                WeightScheme::Center
            ),
            vec![(1, 1.0)]
        );
        // On the region's upper boundary: the last bin; beyond it: nothing.
        assert_eq!(
            weights(
                &g,
                [2.0, 0.5, 0.0],
                0.2,
                Dimension::Two,
                WeightScheme::Center
            ),
            vec![(1, 1.0)]
        );
        assert!(weights(
            &g,
            [2.1, 0.5, 0.0],
            0.2,
            Dimension::Two,
            WeightScheme::Center
        )
        .is_empty());
        // Half outside a non-periodic region: half the weight is lost.
        let w = weights(
            &g,
            [0.0, 0.5, 0.0],
            0.2,
            Dimension::Two,
            WeightScheme::Slices,
        );
        assert_eq!(w.len(), 1);
        assert!((w[0].1 - 0.5).abs() < 1e-15);
    }

    #[test]
    fn periodic_wrap_is_the_cap_on_the_other_side() {
        let g = grid(Dimension::Three, [0.0; 3], [1.0; 3], [true; 3], &[10]);
        for s in [WeightScheme::Slices, WeightScheme::Exact] {
            let w = weights(&g, [0.05, 0.5, 0.5], 0.1, Dimension::Three, s);
            // The cap of height a/2 beyond x = 0 lands in bin 9 (5/32), the one beyond
            // x = 0.1 in bin 1 (5/32 too); bin 0 keeps 1 − 10/32.
            assert_eq!(w.iter().map(|e| e.0).collect::<Vec<_>>(), vec![0, 1, 9]);
            assert!((w[2].1 - 5.0 / 32.0).abs() < 1e-13, "{w:?}");
            assert!((w[1].1 - 5.0 / 32.0).abs() < 1e-13, "{w:?}");
            assert!((w[0].1 - 22.0 / 32.0).abs() < 1e-13, "{w:?}");
        }
        // Centre outside the box on a periodic axis wraps: x = −0.01 → bin 9.
        assert_eq!(
            weights(
                &g,
                [-0.01, 0.5, 0.5],
                0.1,
                Dimension::Three,
                WeightScheme::Center
            ),
            vec![(9, 1.0)]
        );
    }

    #[test]
    fn particles_larger_than_the_periodic_box_are_conserved() {
        let g = grid(
            Dimension::Two,
            [0.0; 3],
            [1.0, 1.0, 0.0],
            [true, true, false],
            &[3, 2],
        );
        for s in [WeightScheme::Slices, WeightScheme::Exact] {
            let w = weights(&g, [0.3, 0.1, 0.0], 1.7, Dimension::Two, s);
            let idx: Vec<u32> = w.iter().map(|e| e.0).collect();
            assert_eq!(idx, vec![0, 1, 2, 3, 4, 5]);
            let total: Real = w.iter().map(|e| e.1).sum();
            assert!((total - 1.0).abs() < 1e-13, "{s:?} {total}");
        }
    }

    #[test]
    fn exact_corner_of_four_cells() {
        let g = grid(
            Dimension::Three,
            [0.0; 3],
            [2.0, 2.0, 2.0],
            [false; 3],
            &[2, 2, 2],
        );
        let w = weights(
            &g,
            [1.0, 1.0, 1.0],
            0.3,
            Dimension::Three,
            WeightScheme::Exact,
        );
        assert_eq!(w.len(), 8);
        for (_, x) in &w {
            assert!((x - 0.125).abs() < 1e-13);
        }
        // Slices agree here (the planes through the centre make every product 1/8).
        let s = weights(
            &g,
            [1.0, 1.0, 1.0],
            0.3,
            Dimension::Three,
            WeightScheme::Slices,
        );
        assert_eq!(s.len(), 8);
        // Off the corner slices is only an approximation: the product of slab
        // fractions differs from the exact octant share.
        let e = weights(
            &g,
            [1.1, 0.95, 1.0],
            0.3,
            Dimension::Three,
            WeightScheme::Exact,
        );
        let s = weights(
            &g,
            [1.1, 0.95, 1.0],
            0.3,
            Dimension::Three,
            WeightScheme::Slices,
        );
        let te: Real = e.iter().map(|x| x.1).sum();
        let ts: Real = s.iter().map(|x| x.1).sum();
        assert!((te - 1.0).abs() < 1e-13 && (ts - 1.0).abs() < 1e-14);
        assert!((e[0].1 - s[0].1).abs() > 1e-4);
    }

    #[test]
    fn triclinic_bins_in_fractional_coordinates() {
        let b = SimBox {
            lo: Vector::zeros(),
            hi: Vector::new(4.0, 4.0, 4.0),
            tilt: [1.0, 0.5, -0.5],
            boundary: [[Boundary::Periodic; 2]; 3],
        };
        let g = CartesianGrid::new(&b, Dimension::Three, &[4, 4, 4], None).unwrap();
        assert!(g.is_triclinic());
        // Volume: det H / 64 = 1.
        assert!((g.measure(0) - 1.0).abs() < 1e-15);
        // A point at fractional (0.6, 0.3, 0.9): cell (2, 1, 3).
        let x = b.from_fractional(&Vector::new(0.6, 0.3, 0.9));
        assert_eq!(
            weights(&g, x.into(), 0.1, Dimension::Three, WeightScheme::Center),
            vec![(2 + 4 * (1 + 4 * 3), 1.0)]
        );
        for s in [WeightScheme::Slices, WeightScheme::Exact] {
            for p in [[0.0, 0.0, 0.0], [0.99, 0.5, 0.01], [0.25, 0.75, 0.5]] {
                let x = b.from_fractional(&Vector::from(p));
                let w = weights(&g, x.into(), 0.45, Dimension::Three, s);
                let t: Real = w.iter().map(|e| e.1).sum();
                assert!((t - 1.0).abs() < 1e-12, "{s:?} {p:?} {t}");
            }
        }
        // Only the z planes cut (sphere well inside the cell sideways): a slab, as in
        // an orthogonal box; the plane z = 1 lies 0.05 below the centre.
        let x = b.from_fractional(&Vector::new(0.625, 0.625, 0.2625));
        let w = weights(&g, x.into(), 0.1, Dimension::Three, WeightScheme::Exact);
        assert!(
            (w[0].1 - cap_fraction(Dimension::Three, 0.5)).abs() < 1e-13,
            "{w:?}"
        );
    }

    #[test]
    fn describe_and_neighbours() {
        let g = grid(
            Dimension::Two,
            [0.0; 3],
            [2.0, 1.0, 0.0],
            [true, false, false],
            &[4, 2],
        );
        assert_eq!(g.len(), 8);
        assert_eq!(g.binned_axes(), vec![0, 1]);
        let d = g.describe(5);
        let names: Vec<&str> = d.iter().map(|c| c.0.as_str()).collect();
        assert_eq!(names, ["x_lo", "x_hi", "x", "y_lo", "y_hi", "y"]);
        assert_eq!(
            d.iter().map(|c| c.1).collect::<Vec<_>>(),
            [0.5, 1.0, 0.75, 0.5, 1.0, 0.75]
        );
        assert_eq!(g.neighbours(4, 0), (Some(7), Some(5)));
        assert_eq!(g.neighbours(4, 1), (Some(0), None));
        assert!((g.measure(0) - 0.25).abs() < 1e-15);
    }
}
