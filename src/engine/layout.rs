//! Where each sum sits in a volume's row of sums.
//!
//! Every entry is Σ_p w_p V^p Q^p of Eq. (1) (before division by V), for one volume and
//! one snapshot, with vectors as 3 and tensors as 9 numbers (row-major, 3×3 also in 2D).
//! The last entries are the weighted centroid offset from the volume's centre, used to
//! place the volume for the velocity gradient.

/// Σ w V^p (→ ν).
pub const NU: usize = 0;
/// Σ w m (→ ϱ).
pub const MASS: usize = 1;
/// Σ w V^p v (→ ν v).
pub const FLUX: usize = 2;
/// Σ w m v (→ ϱ v).
pub const MOM: usize = 5;
/// Σ w ½ m v² (→ kinetic energy density).
pub const EKIN: usize = 8;
/// Σ w m v v (→ dynamic stress).
pub const SIGDYN: usize = 9;
/// Σ w V^p Σ_c n n (→ fabric).
pub const FABRIC: usize = 18;
/// −Σ w Σ_c f l (→ static stress).
pub const SIGMA: usize = 27;
/// Σ w (V^p / a²) Σ_c Δ l (→ ε · F).
pub const EPS: usize = 36;
/// Σ w V^p ω (→ spin density).
pub const SPIN: usize = 45;
/// −Σ w Σ_c (l × f) l (→ couple stress).
pub const COUPLE: usize = 48;
/// Σ w (V^p / a²) Σ_c (l × Δ) l (→ κ · F).
pub const KAPPA: usize = 57;
/// Σ w C^p (→ contacts).
pub const CONTACTS: usize = 66;
/// Entries per particle.
pub const PARTICLE_WIDTH: usize = 67;
/// Σ w V^p (x_p − centre), in the volume's coordinates.
pub const CENTROID: usize = 67;
/// Entries per volume.
pub const WIDTH: usize = 70;
