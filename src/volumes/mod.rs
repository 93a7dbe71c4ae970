//! Averaging volumes and the weights that share a particle among them.
//!
//! The engine asks a [`Volumes`] implementation, once per particle, for the volumes the
//! particle overlaps and the fraction of the particle's volume (area in 2D) inside each.
//! The weights of one particle sum to the fraction of it inside the averaging region; in
//! periodic boxes the parts sticking out wrap around to the other side.

// `!(a < b)` is deliberate throughout: it also rejects NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod cartesian_grid;
pub mod cylindrical_rings;
pub mod disk_geometry;
pub mod geometry_spec;
pub mod slab_fraction;
pub mod sphere_geometry;
pub mod tanh_sinh;
pub mod volumes_error;

pub use cartesian_grid::CartesianGrid;
pub use cylindrical_rings::CylindricalRings;
pub use geometry_spec::GeometrySpec;
pub use volumes_error::VolumesError;

use granavg_model::{Dimension, Matrix, Real, SimBox, Vector};

/// How a particle is shared among volumes (contract `--weight`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum WeightScheme {
    /// The whole particle goes to the volume holding its centre.
    Center,
    /// The paper's straight cuts: the fraction of the disk/sphere between planes.
    Slices,
    /// The exact intersection of the disk/sphere with the cell or ring.
    Exact,
}

/// A set of averaging volumes.
pub trait Volumes: Send + Sync {
    /// Number of volumes.
    fn len(&self) -> usize;

    /// Whether there are no volumes.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Measure of volume `v`: its volume in 3D, its area in 2D (the engine multiplies by
    /// the disk height itself).
    fn measure(&self, v: usize) -> Real;

    /// Appends `(volume index, weight)` for every volume that particle (centre `x`,
    /// radius `a`) overlaps, where weight is the fraction of the particle's volume (area
    /// in 2D) inside that volume, under `scheme`. `out` is cleared first. Indices are
    /// ascending and unique, so accumulation order is deterministic.
    fn weights(
        &self,
        x: &Vector,
        a: Real,
        dim: Dimension,
        scheme: WeightScheme,
        out: &mut Vec<(u32, Real)>,
    );

    /// The rotation from the global frame to the frame in which components are written
    /// at position `x`: identity for Cartesian volumes, the local (r, φ, z) frame for
    /// cylindrical rings (rows are the unit vectors e_r, e_φ, e_z).
    fn frame(&self, x: &Vector) -> Matrix;

    /// The positions at which a particle at `x` (radius `a`) of a snapshot in `sim_box` is
    /// shared among the volumes: `x` itself, but for volumes that take periodic images
    /// themselves (rings in a box periodic along x or y, Cartesian cells of a `--box` that
    /// does not wrap a periodic axis: every image of the particle that reaches them). The engine
    /// asks [`Volumes::weights`] and [`Volumes::frame`] at each; `out` is cleared first and
    /// never left empty.
    fn images(&self, x: &Vector, _a: Real, _sim_box: &SimBox, out: &mut Vec<Vector>) {
        out.clear();
        out.push(*x);
    }

    /// Names of the frame's axes: `["x","y","z"]` or `["r","phi","z"]`.
    fn axis_names(&self) -> [&'static str; 3];

    /// Leading columns of volume `v`'s row: `(name, value)` pairs such as
    /// `x_lo, x_hi, x` (per binned axis) or `r_lo, r_hi, r`.
    fn describe(&self, v: usize) -> Vec<(String, Real)>;

    /// Index of volume `v`'s neighbours along binned axis `axis` (for the velocity
    /// gradient): `(previous, next)`, `None` at the edge of a non-periodic range.
    fn neighbours(&self, v: usize, axis: usize) -> (Option<usize>, Option<usize>);

    /// Centre coordinate of volume `v` along `axis` of its own frame (x, y, z or r, φ, z).
    fn centre(&self, v: usize, axis: usize) -> Real;

    /// The binned axes (in the frame's numbering) — e.g. `[0]` for rings, `[0, 1]` for a
    /// 2D Cartesian grid with one bin in z.
    fn binned_axes(&self) -> Vec<usize>;

    /// The corners of volume `v` where it is a quadrilateral (2D: 4 corners in the plane
    /// z = 0, anticlockwise) or a parallelepiped (3D: 8 corners, the low face s_z = lo
    /// anticlockwise, then the high face), in the order of VTK's quad and hexahedron
    /// cells; `None` for volumes with curved sides (rings).
    fn corners(&self, _v: usize) -> Option<Vec<Vector>> {
        None
    }
}
