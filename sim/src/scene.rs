//! The scene: what to simulate, as read from (and written back to) TOML.
//!
//! Every physics effect is an optional section; a section that is absent is an effect
//! that is not simulated. Which section names exist is decided by
//! [`crate::effect_registry::EFFECTS`], not here: this file only holds the data.

use serde::{Deserialize, Serialize};

/// A whole scene. See `docs/scenes.md` for every key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    pub scene: Header,
    #[serde(default)]
    pub output: Output,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<Domain>,
    pub species: Vec<Species>,
    #[serde(default)]
    pub particles: ParticleSources,
    // ---- effects (registered by name in effect_registry.rs) ----
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<NormalContact>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tangential: Option<TangentialContact>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotation: Option<Rotation>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling: Option<Rolling>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity: Option<Gravity>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub walls: Option<Walls>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub glued: Option<Glued>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shrinking_ring: Option<ShrinkingRing>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fixed: Option<Fixed>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Header {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// 2 (disks) or 3 (spheres).
    pub dimension: u8,
    /// Time step (s); chosen from the stiffest contact when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Simulated time to stop at (s).
    pub t_end: f64,
    /// 2D: disk thickness (m), so that mass = density · π a² · height.
    #[serde(default = "one")]
    pub height: f64,
    /// Seed of the deterministic generators.
    #[serde(default)]
    pub seed: u64,
    /// Neighbour-list skin as a fraction of the smallest diameter.
    #[serde(default = "default_skin")]
    pub skin: f64,
}

fn one() -> f64 {
    1.0
}
fn default_skin() -> f64 {
    0.1
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Simulated time between snapshots (s); 0 writes none but the last.
    #[serde(default)]
    pub every: f64,
    /// First snapshot time (s).
    #[serde(default)]
    pub start: f64,
    /// Simulated time between restart files (s); the end of the run always writes one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart_every: Option<f64>,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            every: 0.0,
            start: 0.0,
            restart_every: None,
        }
    }
}

/// An orthogonal box; axes flagged periodic wrap.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    #[serde(default)]
    pub periodic: Vec<bool>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Species {
    pub name: String,
    pub radius: f64,
    /// kg/m³ (in 2D the disk volume is π a² · height).
    pub density: f64,
}

/// Where particles come from: generators and explicit lists, expanded in this order:
/// lattices, annuli, rings, then the explicit list.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSources {
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lattice: Vec<Lattice>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub annulus: Vec<Annulus>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ring: Vec<Ring>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub explicit: Option<Explicit>,
}

/// A lattice of equal particles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lattice {
    /// `hex` (2D), `square` (2D), `fcc` (3D), `cubic` (3D).
    pub kind: String,
    /// Nearest-neighbour distance (m).
    pub spacing: f64,
    /// Cells per axis (hex: columns and rows; fcc: cubic cells of 4 particles).
    pub cells: Vec<usize>,
    #[serde(default)]
    pub origin: Vec<f64>,
    pub species: String,
    /// Uniform velocity added to every particle.
    #[serde(default)]
    pub velocity: Vec<f64>,
    /// Affine velocity field v_a = Σ_b L_ab (x_b − origin_b), row-major.
    #[serde(default)]
    pub velocity_gradient: Vec<Vec<f64>>,
    /// Spin given to every particle (ω_z in 2D).
    #[serde(default)]
    pub spin: Vec<f64>,
    /// Name of a glued body the lattice belongs to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
}

/// Random, non-overlapping fill of an annulus (centred at the origin, in the xy plane).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Annulus {
    pub r_min: f64,
    pub r_max: f64,
    /// How many of each species, by name.
    pub counts: Vec<(String, usize)>,
    /// Site spacing (m); default 1.02 × the largest diameter, so that nothing overlaps.
    /// A smaller spacing starts a dense packing with overlaps that relax.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub spacing: Option<f64>,
}

/// Particles evenly spaced on a circle (glued to a body when `body` is given).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ring {
    pub radius: f64,
    pub count: usize,
    pub species: String,
    /// Angle of the first particle (rad).
    #[serde(default)]
    pub phase: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
}

/// Explicit particles, column by column (every vector has `dimension` components).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Explicit {
    pub species: Vec<String>,
    pub x: Vec<Vec<f64>>,
    #[serde(default)]
    pub v: Vec<Vec<f64>>,
    /// ω (one value in 2D, three in 3D).
    #[serde(default)]
    pub omega: Vec<Vec<f64>>,
    /// Glued body of each particle, "" for a free one.
    #[serde(default)]
    pub body: Vec<String>,
}

// ------------------------------------------------------------------ effects

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NormalContact {
    /// `hooke` (linear spring–dashpot) or `hertz`.
    #[serde(default = "hooke")]
    pub model: String,
    /// hooke: normal stiffness k_n (N/m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_n: Option<f64>,
    /// hertz: Young's modulus (Pa) and Poisson ratio.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson_ratio: Option<f64>,
    /// LIGGGHTS `gamman` (1/s): the dashpot is m_eff · gamma_n.
    #[serde(default)]
    pub gamma_n: f64,
}

fn hooke() -> String {
    "hooke".into()
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TangentialContact {
    /// Tangential stiffness k_t (N/m).
    pub k_t: f64,
    /// LIGGGHTS `gammat` (1/s): the dashpot is m_eff · gamma_t, acting while sticking.
    #[serde(default)]
    pub gamma_t: f64,
    /// Coulomb friction coefficient.
    pub mu: f64,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotation {}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rolling {
    /// Rolling friction coefficient (constant directional torque μ_r R* |F_n|).
    pub mu_r: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gravity {
    pub g: Vec<f64>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Walls {
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cylinder: Vec<CylinderWall>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub plane: Vec<PlaneWall>,
}

/// A cylinder with its axis along z through `center` (xy).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderWall {
    pub name: String,
    #[serde(default)]
    pub center: Vec<f64>,
    pub radius: f64,
    /// `outside`: particles live at r > radius (an inner wheel); `inside`: r < radius.
    pub side: String,
    /// Rotation rate about +z (1/s), counter-clockwise positive.
    #[serde(default)]
    pub omega: f64,
}

/// A plane through `point` with unit `normal` pointing into the particles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneWall {
    pub name: String,
    pub point: Vec<f64>,
    pub normal: Vec<f64>,
    #[serde(default)]
    pub velocity: Vec<f64>,
}

/// Rigid bodies of glued particles with prescribed motion.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Glued {
    pub body: Vec<Body>,
}

/// x(t) = center + V t + s(t) R_z(Ω t) (x₀ − center), with s the ring's scale where
/// a shrinking ring carries the body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    pub name: String,
    #[serde(default)]
    pub center: Vec<f64>,
    /// Rotation rate about +z (1/s).
    #[serde(default)]
    pub omega: f64,
    #[serde(default)]
    pub velocity: Vec<f64>,
}

/// A cylinder wall whose radius goes linearly from `from` to `to` within `duration`,
/// then stays; glued bodies listed in `bodies` scale radially with it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShrinkingRing {
    pub wall: String,
    pub from: f64,
    pub to: f64,
    pub duration: f64,
    #[serde(default)]
    pub bodies: Vec<String>,
}

/// Particles held fixed in place (their contacts count like any other).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fixed {
    /// 1-based particle ids.
    #[serde(default)]
    pub ids: Vec<u64>,
    /// Every particle of these species.
    #[serde(default)]
    pub species: Vec<String>,
}

impl Scene {
    /// The Couette cell's inner wheel: the first cylinder that the shrinking ring does not
    /// move (`None` without a shrinking ring or such a cylinder).
    pub fn inner_cylinder(&self) -> Option<&CylinderWall> {
        let ring = self.shrinking_ring.as_ref()?;
        self.walls
            .as_ref()?
            .cylinder
            .iter()
            .find(|c| c.name != ring.wall)
    }

    /// Parses TOML; `file` names the source in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Scene, crate::SimError> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1)
                .unwrap_or(0);
            crate::SimError::Scene {
                file: file.to_string(),
                line,
                message: e.message().to_string(),
            }
        })?;
        crate::effect_registry::check_sections(text, file)?;
        scene.check().map_err(|bad| crate::SimError::BadValue {
            file: file.to_string(),
            line: crate::validate::line_of(text, &bad.path),
            message: bad.to_string(),
        })?;
        Ok(scene)
    }

    /// The scene as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene always serialises")
    }
}
