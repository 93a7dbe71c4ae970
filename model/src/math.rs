//! Dimension aliases, in the spirit of rapier's `math` module.
//!
//! The model stores every vector with three components whatever the dimension of the
//! data: a 2D snapshot keeps `z = 0` and `ω = (0, 0, ω_z)`. That keeps one storage layout
//! and one reader per format, while [`Dimension`] tells the engine which components are
//! meaningful. Code that is written once for both dimensions (the simulator, the
//! geometry kernels) is generic over [`Dim`], whose two implementors [`Dim2`] and
//! [`Dim3`] supply the statically sized types.

use nalgebra::{SMatrix, SVector, Vector2, Vector3};

/// The floating point type of all physical quantities.
pub type Real = f64;
/// A position, velocity, force, ... as stored in the model (always three components).
pub type Vector = Vector3<Real>;
/// A second-order tensor as stored in the model (always 3×3).
pub type Matrix = nalgebra::Matrix3<Real>;

/// Whether a snapshot is two- or three-dimensional.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Dimension {
    Two,
    Three,
}

impl Dimension {
    /// Number of spatial components (2 or 3).
    pub fn count(self) -> usize {
        match self {
            Dimension::Two => 2,
            Dimension::Three => 3,
        }
    }

    /// From 2 or 3; anything else is `None`.
    pub fn from_count(n: usize) -> Option<Self> {
        match n {
            2 => Some(Dimension::Two),
            3 => Some(Dimension::Three),
            _ => None,
        }
    }
}

/// Compile-time dimension, for code written once for 2D and 3D.
pub trait Dim: Copy + Clone + Send + Sync + std::fmt::Debug + 'static {
    /// Number of spatial components.
    const D: usize;
    /// The runtime tag of this dimension.
    const DIMENSION: Dimension;
    /// A statically sized spatial vector.
    type Vect: Copy + Clone + Send + Sync + std::fmt::Debug + PartialEq + Arith;
    /// Angular quantities: a scalar about z in 2D, a vector in 3D.
    type AngVect: Copy + Clone + Send + Sync + std::fmt::Debug + PartialEq + Arith;

    /// The model's three-component form of a spatial vector (z = 0 in 2D).
    fn to_model(v: &Self::Vect) -> Vector;
    /// The spatial vector of a model vector (z dropped in 2D).
    fn from_model(v: &Vector) -> Self::Vect;
    /// The model's three-component form of an angular vector ((0, 0, ω) in 2D).
    fn ang_to_model(w: &Self::AngVect) -> Vector;
    /// The angular vector of a model vector (only z kept in 2D).
    fn ang_from_model(w: &Vector) -> Self::AngVect;
    /// `a × b` (a scalar about z in 2D).
    fn cross(a: &Self::Vect, b: &Self::Vect) -> Self::AngVect;
    /// `w × v` for an angular vector and a spatial vector.
    fn ang_cross(w: &Self::AngVect, v: &Self::Vect) -> Self::Vect;
    /// Volume of a particle of radius `a`: the sphere, or the disk area times `height`.
    fn particle_volume(a: Real, height: Real) -> Real;
}

/// The linear-space operations that code generic over [`Dim`] needs on its vectors
/// (spatial and angular alike), so that one kernel serves disks and spheres.
pub trait Arith:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::Mul<Real, Output = Self>
    + std::ops::AddAssign
    + std::ops::SubAssign
{
    /// The zero vector.
    fn zero() -> Self;
    /// The Euclidean inner product.
    fn dot(&self, other: &Self) -> Real;
    /// The squared Euclidean norm.
    #[inline]
    fn norm_sq(&self) -> Real {
        self.dot(self)
    }
}

impl Arith for Real {
    #[inline]
    fn zero() -> Self {
        0.0
    }
    #[inline]
    fn dot(&self, other: &Self) -> Real {
        self * other
    }
}

impl Arith for Vector2<Real> {
    #[inline]
    fn zero() -> Self {
        Vector2::zeros()
    }
    #[inline]
    fn dot(&self, other: &Self) -> Real {
        self.x * other.x + self.y * other.y
    }
}

impl Arith for Vector3<Real> {
    #[inline]
    fn zero() -> Self {
        Vector3::zeros()
    }
    #[inline]
    fn dot(&self, other: &Self) -> Real {
        self.x * other.x + self.y * other.y + self.z * other.z
    }
}

/// Two dimensions: disks.
#[derive(Debug, Clone, Copy)]
pub struct Dim2;
/// Three dimensions: spheres.
#[derive(Debug, Clone, Copy)]
pub struct Dim3;

impl Dim for Dim2 {
    const D: usize = 2;
    const DIMENSION: Dimension = Dimension::Two;
    type Vect = Vector2<Real>;
    type AngVect = Real;

    #[inline]
    fn to_model(v: &Self::Vect) -> Vector {
        Vector::new(v.x, v.y, 0.0)
    }
    #[inline]
    fn from_model(v: &Vector) -> Self::Vect {
        Vector2::new(v.x, v.y)
    }
    #[inline]
    fn ang_to_model(w: &Self::AngVect) -> Vector {
        Vector::new(0.0, 0.0, *w)
    }
    #[inline]
    fn ang_from_model(w: &Vector) -> Self::AngVect {
        w.z
    }
    #[inline]
    fn cross(a: &Self::Vect, b: &Self::Vect) -> Self::AngVect {
        a.x * b.y - a.y * b.x
    }
    #[inline]
    fn ang_cross(w: &Self::AngVect, v: &Self::Vect) -> Self::Vect {
        Vector2::new(-w * v.y, w * v.x)
    }
    #[inline]
    fn particle_volume(a: Real, height: Real) -> Real {
        std::f64::consts::PI * a * a * height
    }
}

impl Dim for Dim3 {
    const D: usize = 3;
    const DIMENSION: Dimension = Dimension::Three;
    type Vect = Vector3<Real>;
    type AngVect = Vector3<Real>;

    #[inline]
    fn to_model(v: &Self::Vect) -> Vector {
        *v
    }
    #[inline]
    fn from_model(v: &Vector) -> Self::Vect {
        *v
    }
    #[inline]
    fn ang_to_model(w: &Self::AngVect) -> Vector {
        *w
    }
    #[inline]
    fn ang_from_model(w: &Vector) -> Self::AngVect {
        *w
    }
    #[inline]
    fn cross(a: &Self::Vect, b: &Self::Vect) -> Self::AngVect {
        a.cross(b)
    }
    #[inline]
    fn ang_cross(w: &Self::AngVect, v: &Self::Vect) -> Self::Vect {
        w.cross(v)
    }
    #[inline]
    fn particle_volume(a: Real, _height: Real) -> Real {
        4.0 / 3.0 * std::f64::consts::PI * a * a * a
    }
}

/// A statically sized square matrix of a compile-time dimension.
pub type DimMatrix<const D: usize> = SMatrix<Real, D, D>;
/// A statically sized vector of a compile-time dimension.
pub type DimVector<const D: usize> = SVector<Real, D>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_products_agree_between_dimensions() {
        let a2 = Vector2::new(1.0, 2.0);
        let b2 = Vector2::new(-3.0, 0.5);
        let c2 = Dim2::cross(&a2, &b2);
        let c3 = Dim3::cross(&Dim2::to_model(&a2), &Dim2::to_model(&b2));
        assert_eq!(Dim2::ang_to_model(&c2), c3);
        // w × v in 2D is the in-plane part of the 3D product.
        let w = 0.7;
        let v = Dim2::ang_cross(&w, &a2);
        let v3 = Dim3::ang_cross(&Dim2::ang_to_model(&w), &Dim2::to_model(&a2));
        assert_eq!(Dim2::to_model(&v), v3);
    }

    #[test]
    fn arith_matches_nalgebra() {
        let a = Vector3::new(1.0, -2.0, 0.5);
        let b = Vector3::new(0.25, 4.0, -8.0);
        assert_eq!(Arith::dot(&a, &b), 0.25 - 8.0 - 4.0);
        assert_eq!(Arith::norm_sq(&Vector2::new(3.0, 4.0)), 25.0);
        assert_eq!(<Real as Arith>::zero() + 2.0_f64.dot(&3.0), 6.0);
    }

    #[test]
    fn particle_volumes() {
        assert!((Dim2::particle_volume(2.0, 0.5) - std::f64::consts::PI * 2.0).abs() < 1e-15);
        assert!((Dim3::particle_volume(1.0, 9.0) - 4.0 / 3.0 * std::f64::consts::PI).abs() < 1e-15);
    }
}
