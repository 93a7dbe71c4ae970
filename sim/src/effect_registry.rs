//! The one table of effects, LAMMPS-style: a scene names effects by section, and only
//! the named ones are simulated.
//!
//! The table decides which section names are effects (everything else in a scene is
//! structure: `scene`, `output`, `domain`, `species`, `particles`). The simulator reads
//! [`EffectSet::of`] once, when it builds the stepper, and monomorphises the pair kernel
//! over the contact effects present, so an absent effect leaves no branch and no state in
//! the inner loop.

use crate::scene::Scene;
use crate::SimError;

/// One registered effect.
pub struct Effect {
    /// The TOML section that switches it on.
    pub name: &'static str,
    /// One line for `docs/scenes.md` and error messages.
    pub summary: &'static str,
    /// Whether a scene names it.
    pub named: fn(&Scene) -> bool,
}

/// Every effect the simulator knows.
pub const EFFECTS: &[Effect] = &[
    Effect {
        name: "normal",
        summary: "normal contact: linear spring–dashpot (`hooke`) or `hertz`, LIGGGHTS hooke/stiffness damping",
        named: |s| s.normal.is_some(),
    },
    Effect {
        name: "tangential",
        summary: "Cundall–Strack tangential spring with Coulomb friction (LIGGGHTS `tangential history`)",
        named: |s| s.tangential.is_some(),
    },
    Effect {
        name: "rotation",
        summary: "particle rotation: contacts exert torques and particles spin",
        named: |s| s.rotation.is_some(),
    },
    Effect {
        name: "rolling",
        summary: "rolling resistance: constant directional torque μ_r R* |F_n| (needs rotation)",
        named: |s| s.rolling.is_some(),
    },
    Effect {
        name: "gravity",
        summary: "uniform gravity on free particles",
        named: |s| s.gravity.is_some(),
    },
    Effect {
        name: "walls",
        summary: "primitive walls: z-cylinders (turning) and planes (moving), same contact law",
        named: |s| s.walls.is_some(),
    },
    Effect {
        name: "glued",
        summary: "rigid bodies of glued particles that move or rotate (walls of particles)",
        named: |s| s.glued.is_some(),
    },
    Effect {
        name: "shrinking_ring",
        summary: "a cylinder wall shrinking linearly to its final radius, carrying glued bodies",
        named: |s| s.shrinking_ring.is_some(),
    },
    Effect {
        name: "fixed",
        summary: "particles held fixed in place",
        named: |s| s.fixed.is_some(),
    },
];

const STRUCTURE: &[&str] = &["scene", "output", "domain", "species", "particles"];

/// The effects a scene names, as flags read once at build time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct EffectSet {
    pub normal: bool,
    pub tangential: bool,
    pub rotation: bool,
    pub rolling: bool,
    pub gravity: bool,
    pub walls: bool,
    pub glued: bool,
    pub shrinking_ring: bool,
    pub fixed: bool,
}

impl EffectSet {
    /// Reads the table for `scene`.
    pub fn of(scene: &Scene) -> EffectSet {
        let on = |n: &str| EFFECTS.iter().any(|e| e.name == n && (e.named)(scene));
        EffectSet {
            normal: on("normal"),
            tangential: on("tangential"),
            rotation: on("rotation"),
            rolling: on("rolling"),
            gravity: on("gravity"),
            walls: on("walls"),
            glued: on("glued"),
            shrinking_ring: on("shrinking_ring"),
            fixed: on("fixed"),
        }
    }

    /// The names of the effects switched on, in table order.
    pub fn names(&self, scene: &Scene) -> Vec<&'static str> {
        EFFECTS
            .iter()
            .filter(|e| (e.named)(scene))
            .map(|e| e.name)
            .collect()
    }
}

/// Rejects a top-level section that is neither structure nor a registered effect, with
/// the line it is on.
pub fn check_sections(text: &str, file: &str) -> Result<(), SimError> {
    for (n, line) in text.lines().enumerate() {
        let t = line.trim();
        if !t.starts_with('[') {
            continue;
        }
        let name = t
            .trim_start_matches('[')
            .split([']', '.'])
            .next()
            .unwrap_or("")
            .trim()
            .trim_matches('"');
        if STRUCTURE.contains(&name) || EFFECTS.iter().any(|e| e.name == name) {
            continue;
        }
        let known: Vec<&str> = EFFECTS.iter().map(|e| e.name).collect();
        return Err(SimError::Scene {
            file: file.to_string(),
            line: n + 1,
            message: format!(
                "unknown section `[{name}]`; effects are {}, structure is {}",
                known.join(", "),
                STRUCTURE.join(", ")
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_effect_is_named_with_its_line() {
        let e = check_sections("[scene]\nname='x'\n\n[magnetism]\nB=1\n", "s.toml").unwrap_err();
        let m = e.to_string();
        assert!(
            m.starts_with("s.toml:4: unknown section `[magnetism]`"),
            "{m}"
        );
        check_sections("[[walls.cylinder]]\n[normal]\n[[species]]\n", "s.toml").unwrap();
    }

    #[test]
    fn names_are_unique() {
        for (i, a) in EFFECTS.iter().enumerate() {
            for b in &EFFECTS[i + 1..] {
                assert_ne!(a.name, b.name);
            }
        }
    }
}
