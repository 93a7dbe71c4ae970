//! The built-in scenes, written as the TOML a user would write (so each one is also an
//! example of the scene format).
//!
//! # The Couette cell (couette-A/B/C)
//!
//! Geometry (seed/NOTES.md): R_i = 0.10 m, R_o = 0.251115 m (NOTES: 0.2511, annulus
//! 0.16669 m²; the fifth digit is the one that puts all three ν̄ inside the paper's
//! rounding), discs of 7.42 and 8.99 mm.
//! The counts N_small/N_large are the *free* particles; 36 glued small discs come on top
//! of them, centred *on* the wall circles, so that exactly half of each lies inside the
//! cell, which is why the paper counts them with half their volume. They are spread
//! evenly along both walls by length: 10 on the inner wheel (every 36°, 63 mm apart) and
//! 26 on the outer ring (61 mm apart). A smooth frictional cylinder wall at each radius
//! keeps particles out of the gaps between glued discs. Then
//! ν̄ = (Σ_free π a² + ½ · 36 π a_small²) / π(R_o² − R_i²) = 0.8084 / 0.8149 / 0.8194
//! (see the test `couette_global_volume_fractions`).
//!
//! Contact parameters (the paper gives none): k_n = 1e4 N/m, k_t = 5e3 N/m, μ = 0.45,
//! LIGGGHTS damping γ_n = 200 1/s (normal restitution 0.60 between small discs),
//! γ_t = 100 1/s, rotation on, no gravity. Disc thickness h = 1 m and density
//! 1200 kg/m³ give m_small = 0.0519 kg: with these, the normal contact lasts
//! t_c = 5.1 ms and the stiffer tangential mode π/ω_t = 4.1 ms, so dt = 1e-4 s resolves
//! it with 41 steps, and Ω t_c = 5e-4 ≪ 1: the shear is quasi-static. 240 s are
//! 2.4e6 steps. In 2D only the ratio k_n/m sets the time scale and the geometry sets
//! the overlaps; stresses scale with k_n' = k_n/h, as in the paper's plots.

use crate::{Scene, SimError};

/// Names and one-line descriptions of the built-in scenes, in `--list` order.
pub const SCENES: &[(&str, &str)] = &[
    ("couette-A", "the paper's 2D Couette cell, run A: 2511 small + 400 large discs, nu = 0.8084, 240 s"),
    ("couette-B", "the paper's 2D Couette cell, run B: 2545 small + 394 large discs, nu = 0.8149, 240 s"),
    ("couette-C", "the paper's 2D Couette cell, run C: 2555 small + 399 large discs, nu = 0.8194, 240 s"),
    ("couette-quick", "a small 2D Couette cell (350 free discs and 15 glued to the walls, 2 s) that runs in seconds"),
    ("couette-bench", "benchmark: dense sheared packing of 2900 discs, 7.42/8.99 mm, k_n 1e4, k_t 5e3, mu 0.45, dt 2e-5"),
    ("lattice-hex-2d", "periodic hexagonal lattice of equal discs under a known overlap (1% of d), at rest"),
    ("lattice-fcc-3d", "periodic FCC lattice of equal spheres under a known overlap (1% of d), at rest"),
    ("rigid-rotation-2d", "a lattice of discs glued to one body turning at 0.5 1/s"),
    ("rigid-rotation-3d", "a lattice of spheres glued to one body turning at 0.5 1/s about z"),
    ("uniform-shear-2d", "non-touching discs in free flight with v_x = 0.2 y"),
    ("uniform-shear-3d", "non-touching spheres in free flight with v_x = 0.2 y"),
    ("collision-head-on-2d", "two discs colliding head-on, linear spring-dashpot"),
    ("collision-head-on-3d", "two spheres colliding head-on, linear spring-dashpot"),
    ("collision-oblique-2d", "two discs colliding obliquely with friction and rotation"),
    ("collision-oblique-3d", "two spheres colliding obliquely with friction and rotation"),
];

/// The Couette cell's contact model and material, shared by A, B, C, quick and bench.
const COUETTE_MATERIAL: &str = r#"
[[species]]
name = "small"
radius = 3.71e-3
density = 1200.0

[[species]]
name = "large"
radius = 4.495e-3
density = 1200.0

[normal]
model = "hooke"
k_n = 1.0e4
gamma_n = 200.0

[tangential]
k_t = 5.0e3
gamma_t = 100.0
mu = 0.45

[rotation]
"#;

/// The paper's inner radius, final outer radius and start radius of the outer ring.
pub const R_INNER: f64 = 0.10;
pub const R_OUTER: f64 = 0.251115;
const R_START: f64 = 0.30;
/// Glued small discs on the inner and the outer wall.
pub const GLUED_INNER: usize = 10;
pub const GLUED_OUTER: usize = 26;

#[allow(clippy::too_many_arguments)]
fn couette(
    name: &str,
    description: &str,
    n_small: usize,
    n_large: usize,
    r_i: f64,
    r_o: f64,
    r_start: f64,
    glued: (usize, usize),
    shrink: f64,
    t_end: f64,
    every: f64,
    start: f64,
    seed: u64,
) -> String {
    let a_s = 3.71e-3;
    format!(
        r#"[scene]
name = "{name}"
description = "{description}"
dimension = 2
dt = 1.0e-4
t_end = {t_end:?}
height = 1.0
seed = {seed}

[output]
every = {every:?}
start = {start:?}
{COUETTE_MATERIAL}
[[particles.annulus]]
r_min = {amin:?}
r_max = {amax:?}
counts = [["small", {n_small}], ["large", {n_large}]]

[[particles.ring]]
radius = {r_i:?}
count = {gi}
species = "small"
body = "inner"

[[particles.ring]]
radius = {r_start:?}
count = {go}
species = "small"
phase = {phase:?}
body = "outer"

[[walls.cylinder]]
name = "inner"
radius = {r_i:?}
side = "outside"
omega = 0.1

[[walls.cylinder]]
name = "outer"
radius = {r_start:?}
side = "inside"

[[glued.body]]
name = "inner"
omega = 0.1

[[glued.body]]
name = "outer"

[shrinking_ring]
wall = "outer"
from = {r_start:?}
to = {r_o:?}
duration = {shrink:?}
bodies = ["outer"]
"#,
        amin = r_i + a_s,
        amax = r_start - a_s,
        gi = glued.0,
        go = glued.1,
        phase = std::f64::consts::PI / glued.1 as f64,
    )
}

fn bench() -> String {
    format!(
        r#"[scene]
name = "couette-bench"
description = "dense sheared packing of 2900 discs between rings of 0.10 m and 0.26 m, inner one turning at 0.1 1/s"
dimension = 2
dt = 2.0e-5
t_end = 0.1
height = 1.0
seed = 7
{COUETTE_MATERIAL}
[[particles.annulus]]
r_min = 0.10
r_max = 0.26
spacing = 8.1e-3
counts = [["small", 1450], ["large", 1450]]

[[walls.cylinder]]
name = "inner"
radius = 0.10
side = "outside"
omega = 0.1

[[walls.cylinder]]
name = "outer"
radius = 0.26
side = "inside"
"#
    )
}

fn lattice_2d() -> String {
    // Discs of radius 5 mm, nearest neighbours 2a − δ apart with δ = 0.1 mm; 12 × 12
    // sites, so the periodic box is 12 s by 12 s √3/2 (an even number of rows).
    let a = 5e-3;
    let s = 2.0 * a - 1e-4;
    let lx = 12.0 * s;
    let ly = 12.0 * s * 3f64.sqrt() / 2.0;
    format!(
        r#"[scene]
name = "lattice-hex-2d"
description = "hexagonal lattice, overlap 1e-4 m between discs of radius 5e-3 m, periodic"
dimension = 2
t_end = 1.0e-4
height = 1.0

[output]
every = 1.0e-4

[domain]
lo = [0.0, 0.0]
hi = [{lx:?}, {ly:?}]
periodic = [true, true]

[[species]]
name = "disc"
radius = {a:?}
density = 1000.0

[[particles.lattice]]
kind = "hex"
spacing = {s:?}
cells = [12, 12]
origin = [{ox:?}, {oy:?}]
species = "disc"

[normal]
k_n = 1.0e4
"#,
        ox = 0.25 * s,
        oy = 0.25 * s,
    )
}

fn lattice_3d() -> String {
    let a = 5e-3;
    let s = 2.0 * a - 1e-4;
    let l = 4.0 * s * 2f64.sqrt();
    format!(
        r#"[scene]
name = "lattice-fcc-3d"
description = "FCC lattice, overlap 1e-4 m between spheres of radius 5e-3 m, periodic"
dimension = 3
t_end = 1.0e-4

[output]
every = 1.0e-4

[domain]
lo = [0.0, 0.0, 0.0]
hi = [{l:?}, {l:?}, {l:?}]
periodic = [true, true, true]

[[species]]
name = "sphere"
radius = {a:?}
density = 1000.0

[[particles.lattice]]
kind = "fcc"
spacing = {s:?}
cells = [4, 4, 4]
origin = [{o:?}, {o:?}, {o:?}]
species = "sphere"

[normal]
k_n = 1.0e4
"#,
        o = 0.25 * s,
    )
}

fn rigid(dim: u8) -> String {
    let (kind, cells, origin) = if dim == 2 {
        ("hex", "[10, 10]", "[-0.0675, -0.0585]")
    } else {
        ("cubic", "[6, 6, 6]", "[-0.0375, -0.0375, -0.0375]")
    };
    format!(
        r#"[scene]
name = "rigid-rotation-{dim}d"
description = "every particle glued to one body turning at 0.5 1/s about z"
dimension = {dim}
dt = 1.0e-3
t_end = 1.0

[output]
every = 0.1

[[species]]
name = "p"
radius = 5.0e-3
density = 1000.0

[[particles.lattice]]
kind = "{kind}"
spacing = 0.015
cells = {cells}
origin = {origin}
species = "p"
body = "rotor"

[[glued.body]]
name = "rotor"
omega = 0.5
"#
    )
}

fn shear(dim: u8) -> String {
    let (kind, cells, grad) = if dim == 2 {
        ("square", "[10, 10]", "[[0.0, 0.2], [0.0, 0.0]]")
    } else {
        (
            "cubic",
            "[6, 6, 6]",
            "[[0.0, 0.2, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]",
        )
    };
    format!(
        r#"[scene]
name = "uniform-shear-{dim}d"
description = "free flight with v_x = 0.2 (y - y0): an exactly uniform shear"
dimension = {dim}
dt = 1.0e-3
t_end = 1.0

[output]
every = 0.1

[[species]]
name = "p"
radius = 5.0e-3
density = 1000.0

[[particles.lattice]]
kind = "{kind}"
spacing = 0.015
cells = {cells}
species = "p"
velocity_gradient = {grad}
"#
    )
}

fn collision(dim: u8, oblique: bool) -> String {
    let z = |v: &str| {
        if dim == 3 {
            format!("{v}, 0.0")
        } else {
            v.to_string()
        }
    };
    let w = if dim == 3 { "[0.0, 0.0, 0.0]" } else { "[0.0]" };
    let (name, desc, extra, vy) = if oblique {
        (
            "oblique",
            "two equal particles, normal speed 0.2 m/s and tangential 0.1 m/s, friction and rotation",
            "\n[tangential]\nk_t = 2857.142857142857\nmu = 0.3\n\n[rotation]\n",
            0.05,
        )
    } else {
        (
            "head-on",
            "two equal particles approaching at 0.1 m/s each",
            "",
            0.0,
        )
    };
    format!(
        r#"[scene]
name = "collision-{name}-{dim}d"
description = "{desc}"
dimension = {dim}
dt = 1.0e-5
t_end = 0.02
height = 0.01

[output]
every = 1.0e-3

[[species]]
name = "p"
radius = 5.0e-3
density = 2000.0

[normal]
k_n = 1.0e4
gamma_n = 20.0
{extra}
[particles.explicit]
species = ["p", "p"]
x = [[{x1}], [{x2}]]
v = [[{v1}], [{v2}]]
omega = [{w}, {w}]
"#,
        x1 = z("-0.0055, 0.0"),
        x2 = z("0.0055, 0.0"),
        v1 = z(&format!("0.1, {vy:?}")),
        v2 = z(&format!("-0.1, {:?}", -vy)),
    )
}

/// The TOML text of a built-in scene.
pub fn text(name: &str) -> Option<String> {
    Some(match name {
        "couette-A" => couette(
            name,
            SCENES[0].1,
            2511,
            400,
            R_INNER,
            R_OUTER,
            R_START,
            (GLUED_INNER, GLUED_OUTER),
            2.0,
            240.0,
            1.0,
            180.0,
            1,
        ),
        "couette-B" => couette(
            name,
            SCENES[1].1,
            2545,
            394,
            R_INNER,
            R_OUTER,
            R_START,
            (GLUED_INNER, GLUED_OUTER),
            2.0,
            240.0,
            1.0,
            180.0,
            2,
        ),
        "couette-C" => couette(
            name,
            SCENES[2].1,
            2555,
            399,
            R_INNER,
            R_OUTER,
            R_START,
            (GLUED_INNER, GLUED_OUTER),
            2.0,
            240.0,
            1.0,
            180.0,
            3,
        ),
        "couette-quick" => couette(
            name,
            SCENES[3].1,
            300,
            50,
            0.05,
            0.09405,
            0.12,
            (5, 10),
            0.5,
            2.0,
            0.25,
            0.0,
            4,
        ),
        "couette-bench" => bench(),
        "lattice-hex-2d" => lattice_2d(),
        "lattice-fcc-3d" => lattice_3d(),
        "rigid-rotation-2d" => rigid(2),
        "rigid-rotation-3d" => rigid(3),
        "uniform-shear-2d" => shear(2),
        "uniform-shear-3d" => shear(3),
        "collision-head-on-2d" => collision(2, false),
        "collision-head-on-3d" => collision(3, false),
        "collision-oblique-2d" => collision(2, true),
        "collision-oblique-3d" => collision(3, true),
        _ => return None,
    })
}

/// A built-in scene by name.
pub fn scene(name: &str) -> Option<Scene> {
    text(name).map(|t| Scene::from_toml(&t, name).expect("built-in scenes parse"))
}

/// A built-in scene by name, or a scene file.
pub fn load(name_or_path: &str) -> Result<Scene, SimError> {
    if let Some(s) = scene(name_or_path) {
        return Ok(s);
    }
    let text = std::fs::read_to_string(name_or_path).map_err(|e| SimError::NoScene {
        name: name_or_path.to_string(),
        reason: match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            _ => e.to_string(),
        },
    })?;
    Scene::from_toml(&text, name_or_path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::setup::expand;
    use std::f64::consts::PI;

    #[test]
    fn every_builtin_parses_and_expands() {
        for (name, _) in SCENES {
            let s = scene(name).unwrap();
            assert_eq!(s.scene.name, *name);
            expand(&s).unwrap();
        }
    }

    #[test]
    fn couette_global_volume_fractions() {
        // ν̄ = (free area + ½ glued area) / π(R_o² − R_i²), glued discs counted half.
        for (name, nu) in [
            ("couette-A", 0.8084),
            ("couette-B", 0.8149),
            ("couette-C", 0.8194),
        ] {
            let s = scene(name).unwrap();
            let seeds = expand(&s).unwrap();
            let mut area = 0.0;
            let mut glued = 0;
            for p in &seeds {
                let a = s.species[p.species].radius;
                let w = if p.body.is_some() {
                    glued += 1;
                    0.5
                } else {
                    1.0
                };
                area += w * PI * a * a;
            }
            assert_eq!(glued, 36);
            let cell = PI * (R_OUTER * R_OUTER - R_INNER * R_INNER);
            let got = area / cell;
            assert!((got - nu).abs() < 5e-5, "{name}: ν̄ = {got}, paper {nu}");
            // The glued discs alone: the paper's ν̄_wall = 0.0047.
            let wall = 0.5 * 36.0 * PI * 3.71e-3f64.powi(2) / cell;
            assert!((wall - 0.0047).abs() < 5e-5, "{wall}");
        }
    }

    #[test]
    fn bench_has_the_contract_counts() {
        let s = scene("couette-bench").unwrap();
        let seeds = expand(&s).unwrap();
        assert_eq!(seeds.len(), 2900);
        let small = seeds
            .iter()
            .filter(|p| s.species[p.species].name == "small")
            .count();
        assert_eq!(small, 1450);
        assert_eq!(s.scene.dt, Some(2e-5));
    }
}
