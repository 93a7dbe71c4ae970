//! From time-averaged sums to the fields of every volume (the second pass of the
//! formalism: F⁻¹, the velocity gradient across volumes, invariants).

use super::config::{AverageConfig, Coordinates};
use super::layout::*;
use super::tensor::{inverse_spd_of, sym_eigen, Eigen};
use crate::volumes::Volumes;
use granavg_model::{Dimension, Matrix, Real, Vector};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Every field of one volume, components in the volume's frame.
#[derive(Debug, Clone)]
pub struct VolumeFields {
    pub nu: Real,
    pub rho: Real,
    pub flux: Vector,
    pub v: Vector,
    pub mom: Vector,
    pub ekin: Real,
    pub sigdyn: Matrix,
    pub sigma: Matrix,
    pub fabric: Matrix,
    pub eps: Matrix,
    pub spin: Vector,
    pub omega: Vector,
    pub couple: Matrix,
    pub kappa: Matrix,
    pub gradv: Matrix,
    pub d: Matrix,
    pub w: Matrix,
    pub omega_c: Vector,
    pub omega_star: Vector,
    pub contacts: Real,
    /// Whether F could be inverted (false also where F is NaN).
    pub fabric_invertible: bool,
    /// [`sym_eigen`] of fabric, sigma and eps, computed once here: the invariant and
    /// stiffness columns need them ten times per volume.
    pub fabric_eigen: Eigen,
    pub sigma_eigen: Eigen,
    pub eps_eigen: Eigen,
}

/// Turns mean sums into fields; shared by the mean and every block.
pub struct Deriver<'a> {
    pub volumes: &'a dyn Volumes,
    pub config: &'a AverageConfig,
    pub centres: &'a [Vector],
    pub box_lengths: Option<Vector>,
    pub periodic: [bool; 3],
}

fn vec_at(s: &[Real], at: usize) -> Vector {
    Vector::new(s[at], s[at + 1], s[at + 2])
}

fn mat_at(s: &[Real], at: usize) -> Matrix {
    Matrix::from_row_slice(&s[at..at + 9])
}

impl Deriver<'_> {
    /// The fields of every volume from `sums` (volumes × [`WIDTH`], time means).
    pub fn derive(&self, sums: &[Real]) -> Vec<VolumeFields> {
        let n = self.volumes.len();
        let d = self.config.dimension.count();
        let depth = self.config.depth();
        // Every volume on its own: in parallel, collected in volume order.
        let mut out: Vec<VolumeFields> = (0..n)
            .into_par_iter()
            .map(|v| {
                let s = &sums[v * WIDTH..(v + 1) * WIDTH];
                let vol = self.volumes.measure(v) * depth;
                let per = |x: Real| if vol > 0.0 { x / vol } else { Real::NAN };
                let nu_sum = s[NU];
                // 0/0 is NaN: an empty volume has no velocity.
                let by_nu = |x: Vector| x / nu_sum;
                let fabric = mat_at(s, FABRIC).map(per);
                let fabric_eigen = sym_eigen(&fabric, d);
                let inv = inverse_spd_of(&fabric, &fabric_eigen, d);
                let nan = Matrix::repeat(Real::NAN);
                let (eps, kappa) = match inv {
                    Some(fi) => (mat_at(s, EPS).map(per) * fi, mat_at(s, KAPPA).map(per) * fi),
                    None => (nan, nan),
                };
                let sigma = mat_at(s, SIGMA).map(per);
                VolumeFields {
                    nu: per(nu_sum),
                    rho: per(s[MASS]),
                    flux: vec_at(s, FLUX).map(per),
                    v: by_nu(vec_at(s, FLUX)),
                    mom: vec_at(s, MOM).map(per),
                    ekin: per(s[EKIN]),
                    sigdyn: mat_at(s, SIGDYN).map(per),
                    sigma,
                    fabric,
                    eps,
                    spin: vec_at(s, SPIN).map(per),
                    omega: by_nu(vec_at(s, SPIN)),
                    couple: mat_at(s, COUPLE).map(per),
                    kappa,
                    gradv: nan,
                    d: nan,
                    w: nan,
                    omega_c: Vector::repeat(Real::NAN),
                    omega_star: Vector::repeat(Real::NAN),
                    contacts: s[CONTACTS],
                    fabric_invertible: inv.is_some(),
                    fabric_eigen,
                    sigma_eigen: sym_eigen(&sigma, d),
                    eps_eigen: sym_eigen(&eps, d),
                }
            })
            .collect();
        let coords: Vec<Vector> = (0..n)
            .into_par_iter()
            .map(|v| {
                let s = &sums[v * WIDTH..(v + 1) * WIDTH];
                let c = vec_at(s, CENTROID) / s[NU];
                let mut x = self.centres[v];
                for a in 0..3 {
                    if c[a].is_finite() {
                        x[a] += c[a];
                    }
                }
                x
            })
            .collect();
        let binned = self.volumes.binned_axes();
        let grads: Vec<Matrix> = (0..n)
            .into_par_iter()
            .map(|v| {
                if binned.is_empty() {
                    Matrix::repeat(Real::NAN)
                } else {
                    self.gradient(v, &binned, &coords, &out)
                }
            })
            .collect();
        for (f, g) in out.iter_mut().zip(grads) {
            f.gradv = g;
            f.d = (g + g.transpose()) * 0.5;
            f.w = (g - g.transpose()) * 0.5;
            f.omega_c = match self.config.dimension {
                Dimension::Two => Vector::new(0.0, 0.0, f.w[(0, 1)]),
                Dimension::Three => Vector::new(f.w[(1, 2)], f.w[(2, 0)], f.w[(0, 1)]),
            };
            f.omega_star = f.omega - f.omega_c;
        }
        out
    }

    /// Period of coordinate `a` where the volumes wrap around along it.
    fn period(&self, a: usize) -> Option<Real> {
        match (self.config.coordinates, a) {
            (Coordinates::Cylindrical { .. }, 1) => Some(2.0 * PI),
            (Coordinates::Cylindrical { .. }, 0) => None,
            _ => self.box_lengths.filter(|_| self.periodic[a]).map(|l| l[a]),
        }
    }

    /// Coordinate derivatives ∂v_B/∂q_a (a over `binned`, B over all components) at
    /// volume v, by least squares over its neighbours along every binned axis:
    /// Σ_u (Δv_u − Gᵀ Δq_u)² is minimal, with Δq the offset between weighted centroids.
    /// This is exact for linear fields however the particles sit in the volumes (the
    /// centroids of neighbours along x need not share their y), and equals the central
    /// difference on a regular grid. NaN where the neighbours do not span the axes.
    fn coordinate_gradient(
        &self,
        v: usize,
        binned: &[usize],
        coords: &[Vector],
        fields: &[VolumeFields],
    ) -> Matrix {
        let mut a = Matrix::zeros();
        let mut b = Matrix::zeros();
        for &axis in binned {
            let (prev, next) = self.volumes.neighbours(v, axis);
            for u in [prev, next].into_iter().flatten() {
                let mut dq = Vector::zeros();
                for (k, &ax) in binned.iter().enumerate() {
                    let mut h = coords[u][ax] - coords[v][ax];
                    if let Some(p) = self.period(ax) {
                        h -= (h / p).round() * p;
                    }
                    dq[k] = h;
                }
                let dv = fields[u].v - fields[v].v;
                a += dq * dq.transpose();
                b += dq * dv.transpose();
            }
        }
        let m = binned.len();
        for k in m..3 {
            a[(k, k)] = 1.0;
        }
        let nan = Matrix::repeat(Real::NAN);
        let (l, _) = super::tensor::sym_eigen(&a, 3);
        if l[0].is_nan() || l[0] <= 0.0 || l[0] < l[2] * 1e-12 {
            return nan;
        }
        let Some(inv) = a.try_inverse() else {
            return nan;
        };
        let gq = inv * b; // row k: ∂v/∂q_binned[k]
        let mut g = Matrix::zeros();
        for (k, &ax) in binned.iter().enumerate() {
            for c in 0..3 {
                g[(ax, c)] = gq[(k, c)];
            }
        }
        g
    }

    /// gradv_AB = ∂v_B/∂x_A in physical components. Along axes that are not binned
    /// the fields are taken as homogeneous (zero derivative): that is what averaging
    /// over that direction assumes.
    fn gradient(
        &self,
        v: usize,
        binned: &[usize],
        coords: &[Vector],
        fields: &[VolumeFields],
    ) -> Matrix {
        let d = self.config.dimension.count();
        let dq = self.coordinate_gradient(v, binned, coords, fields);
        let mut g = Matrix::zeros();
        match self.config.coordinates {
            Coordinates::Cartesian => {
                for a in 0..d {
                    for b in 0..d {
                        g[(a, b)] = dq[(a, b)];
                    }
                }
            }
            Coordinates::Cylindrical { .. } => {
                let r = coords[v][0];
                let (vr, vphi) = (fields[v].v[0], fields[v].v[1]);
                for b in 0..d {
                    g[(0, b)] = dq[(0, b)];
                }
                // (∇v)_φB = (1/r) ∂v_B/∂φ plus the turning of the local basis along φ.
                g[(1, 0)] = dq[(1, 0)] / r - vphi / r;
                g[(1, 1)] = dq[(1, 1)] / r + vr / r;
                if d == 3 {
                    g[(1, 2)] = dq[(1, 2)] / r;
                    for b in 0..3 {
                        g[(2, b)] = dq[(2, b)];
                    }
                }
            }
        }
        g
    }
}
