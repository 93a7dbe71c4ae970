//! The entry point of the `scene_toml` fuzz target (`fuzz/fuzz_targets/scene_toml.rs`) and of
//! the test that replays its corpus: arbitrary bytes as a scene file. Errors are fine; a panic
//! is a bug.

use crate::{setup, Scene, Simulation};

/// Particles above which a fuzzed scene is only parsed, not built: building is linear in
/// the particle count and a fuzzer would otherwise spend its time filling memory.
const BUILD_LIMIT: usize = 2000;

/// Parses `bytes` as a scene; a scene that parses must write back to TOML that parses to the
/// same TOML; a small one is then expanded and built into a [`Simulation`] (which checks dt,
/// walls, species, ...), and a few steps are run.
pub fn scene_toml(bytes: &[u8]) {
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let Ok(scene) = Scene::from_toml(text, "fuzz.toml") else {
        return;
    };
    let written = scene.to_toml();
    let again = Scene::from_toml(&written, "fuzz-written.toml").unwrap_or_else(|e| {
        panic!("a parsed scene writes TOML that does not parse: {e}\n{written}")
    });
    assert_eq!(written, again.to_toml(), "to_toml is not a fixed point");
    if estimated_particles(&scene) > BUILD_LIMIT {
        return;
    }
    if setup::expand(&scene).is_err() {
        return;
    }
    if let Ok(mut sim) = Simulation::new(&scene) {
        sim.advance(3);
    }
}

/// An upper bound of the particles the generators would make, saturating.
fn estimated_particles(scene: &Scene) -> usize {
    let p = &scene.particles;
    let mut n: usize = 0;
    for l in &p.lattice {
        let cells = l
            .cells
            .iter()
            .take(3)
            .fold(1usize, |a, &c| a.saturating_mul(c.max(1)));
        n = n.saturating_add(cells.saturating_mul(4));
    }
    for a in &p.annulus {
        for (_, c) in &a.counts {
            n = n.saturating_add(*c);
        }
    }
    for r in &p.ring {
        n = n.saturating_add(r.count);
    }
    if let Some(e) = &p.explicit {
        n = n.saturating_add(e.x.len());
    }
    n
}
