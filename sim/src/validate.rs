//! The physical ranges of a scene's numbers, checked when the scene is read.
//!
//! Serde only checks types: `k_n = -1e4`, `mu = nan` or `radius = inf` parse, and the run
//! then produces NaN positions, a lost Coulomb limit or a meaningless stability limit
//! while it exits with success. So every number a scene holds is checked here, once,
//! before anything is built; [`Scene::from_toml`] turns a refusal into the file and the
//! line of the key (the spans of the TOML parser), [`crate::Simulation::new`] checks
//! scenes built in code the same way.

use crate::scene::Scene;
use std::fmt;

/// One step of the path to a value: a key, or an index into an array (0-based).
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    Key(&'static str),
    Index(usize),
}

/// A number outside its physical range, with the path to it.
#[derive(Debug, Clone, PartialEq)]
pub struct BadValue {
    pub path: Vec<Seg>,
    pub message: String,
}

impl fmt::Display for BadValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", dotted(&self.path))?;
        write!(f, " {}", self.message)
    }
}

/// `species[1].radius`, as a reader looks it up in the file.
pub fn dotted(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

use Seg::{Index as I, Key as K};

type Check = Result<(), BadValue>;

fn bad(path: &[Seg], message: String) -> BadValue {
    BadValue {
        path: path.to_vec(),
        message,
    }
}

/// `what` is the expectation, e.g. "a stiffness (N/m)".
fn positive(path: &[Seg], v: f64, what: &str) -> Check {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(bad(path, format!("= {v}: expected {what} > 0 and finite")))
    }
}

fn non_negative(path: &[Seg], v: f64, what: &str) -> Check {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(path, format!("= {v}: expected {what} >= 0 and finite")))
    }
}

fn finite(path: &[Seg], v: f64, what: &str) -> Check {
    if v.is_finite() {
        Ok(())
    } else {
        Err(bad(path, format!("= {v}: expected {what}, finite")))
    }
}

fn finite_all(path: &[Seg], v: &[f64], what: &str) -> Check {
    for (k, &c) in v.iter().enumerate() {
        finite(&[path, &[I(k)]].concat(), c, what)?;
    }
    Ok(())
}

fn finite_rows(path: &[Seg], rows: &[Vec<f64>], what: &str) -> Check {
    for (k, r) in rows.iter().enumerate() {
        finite_all(&[path, &[I(k)]].concat(), r, what)?;
    }
    Ok(())
}

/// A dashpot below 0 feeds energy in: a restitution above 1.
fn damping(path: &[Seg], v: f64) -> Check {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(bad(
            path,
            format!("= {v}: expected a damping rate (1/s) >= 0 and finite (below 0 the restitution exceeds 1)"),
        ))
    }
}

impl Scene {
    /// Checks every number of the scene against its physical range; the first one outside
    /// it is returned with its path.
    pub fn check(&self) -> Check {
        let h = &self.scene;
        if h.dimension != 2 && h.dimension != 3 {
            return Err(bad(
                &[K("scene"), K("dimension")],
                format!("= {}: expected 2 or 3", h.dimension),
            ));
        }
        if let Some(dt) = h.dt {
            positive(&[K("scene"), K("dt")], dt, "a time step (s)")?;
        }
        non_negative(&[K("scene"), K("t_end")], h.t_end, "a time (s)")?;
        positive(&[K("scene"), K("height")], h.height, "a disc thickness (m)")?;
        non_negative(
            &[K("scene"), K("skin")],
            h.skin,
            "a fraction of the smallest diameter",
        )?;
        let o = &self.output;
        non_negative(&[K("output"), K("every")], o.every, "a time (s)")?;
        non_negative(&[K("output"), K("start")], o.start, "a time (s)")?;
        if let Some(r) = o.restart_every {
            positive(&[K("output"), K("restart_every")], r, "a time (s)")?;
        }
        if let Some(d) = &self.domain {
            finite_all(&[K("domain"), K("lo")], &d.lo, "a coordinate (m)")?;
            finite_all(&[K("domain"), K("hi")], &d.hi, "a coordinate (m)")?;
            if d.lo.len() != d.hi.len() {
                return Err(bad(
                    &[K("domain"), K("hi")],
                    format!(
                        "has {} components: expected as many as domain.lo ({})",
                        d.hi.len(),
                        d.lo.len()
                    ),
                ));
            }
            for (k, (lo, hi)) in d.lo.iter().zip(&d.hi).enumerate() {
                if hi <= lo {
                    return Err(bad(
                        &[K("domain"), K("hi"), I(k)],
                        format!("= {hi}: expected more than domain.lo[{k}] = {lo}"),
                    ));
                }
            }
        }
        for (i, s) in self.species.iter().enumerate() {
            let p = [K("species"), I(i)];
            positive(&[&p[..], &[K("radius")]].concat(), s.radius, "a radius (m)")?;
            positive(
                &[&p[..], &[K("density")]].concat(),
                s.density,
                "a density (kg/m³)",
            )?;
        }
        self.check_particles()?;
        self.check_effects()
    }

    fn check_particles(&self) -> Check {
        let ps = &self.particles;
        for (i, l) in ps.lattice.iter().enumerate() {
            let p = |k: &'static str| vec![K("particles"), K("lattice"), I(i), K(k)];
            positive(&p("spacing"), l.spacing, "a distance (m)")?;
            for (k, &c) in l.cells.iter().enumerate() {
                if c == 0 {
                    return Err(bad(
                        &[&p("cells")[..], &[I(k)]].concat(),
                        "= 0: expected at least 1 cell".into(),
                    ));
                }
            }
            finite_all(&p("origin"), &l.origin, "a coordinate (m)")?;
            finite_all(&p("velocity"), &l.velocity, "a velocity (m/s)")?;
            finite_rows(
                &p("velocity_gradient"),
                &l.velocity_gradient,
                "a velocity gradient (1/s)",
            )?;
            finite_all(&p("spin"), &l.spin, "an angular velocity (1/s)")?;
        }
        for (i, a) in ps.annulus.iter().enumerate() {
            let p = |k: &'static str| vec![K("particles"), K("annulus"), I(i), K(k)];
            non_negative(&p("r_min"), a.r_min, "a radius (m)")?;
            positive(&p("r_max"), a.r_max, "a radius (m)")?;
            if a.r_max <= a.r_min {
                return Err(bad(
                    &p("r_max"),
                    format!("= {}: expected more than r_min = {}", a.r_max, a.r_min),
                ));
            }
            if let Some(s) = a.spacing {
                positive(&p("spacing"), s, "a distance (m)")?;
            }
        }
        for (i, r) in ps.ring.iter().enumerate() {
            let p = |k: &'static str| vec![K("particles"), K("ring"), I(i), K(k)];
            positive(&p("radius"), r.radius, "a radius (m)")?;
            finite(&p("phase"), r.phase, "an angle (rad)")?;
        }
        if let Some(e) = &ps.explicit {
            let p = |k: &'static str| vec![K("particles"), K("explicit"), K(k)];
            finite_rows(&p("x"), &e.x, "a position (m)")?;
            finite_rows(&p("v"), &e.v, "a velocity (m/s)")?;
            finite_rows(&p("omega"), &e.omega, "an angular velocity (1/s)")?;
        }
        Ok(())
    }

    fn check_effects(&self) -> Check {
        if let Some(n) = &self.normal {
            let p = |k: &'static str| vec![K("normal"), K(k)];
            if let Some(k) = n.k_n {
                positive(&p("k_n"), k, "a stiffness (N/m)")?;
            }
            if let Some(e) = n.youngs_modulus {
                positive(&p("youngs_modulus"), e, "a modulus (Pa)")?;
            }
            if let Some(nu) = n.poisson_ratio {
                if !(nu > -1.0 && nu <= 0.5) {
                    return Err(bad(
                        &p("poisson_ratio"),
                        format!("= {nu}: expected a Poisson ratio in (-1, 0.5]"),
                    ));
                }
            }
            damping(&p("gamma_n"), n.gamma_n)?;
        }
        if let Some(t) = &self.tangential {
            let p = |k: &'static str| vec![K("tangential"), K(k)];
            positive(&p("k_t"), t.k_t, "a stiffness (N/m)")?;
            damping(&p("gamma_t"), t.gamma_t)?;
            non_negative(&p("mu"), t.mu, "a friction coefficient")?;
        }
        if let Some(r) = &self.rolling {
            non_negative(
                &[K("rolling"), K("mu_r")],
                r.mu_r,
                "a rolling friction coefficient",
            )?;
        }
        if let Some(g) = &self.gravity {
            finite_all(&[K("gravity"), K("g")], &g.g, "an acceleration (m/s²)")?;
        }
        if let Some(w) = &self.walls {
            for (i, c) in w.cylinder.iter().enumerate() {
                let p = |k: &'static str| vec![K("walls"), K("cylinder"), I(i), K(k)];
                finite_all(&p("center"), &c.center, "a coordinate (m)")?;
                positive(&p("radius"), c.radius, "a radius (m)")?;
                finite(&p("omega"), c.omega, "an angular velocity (1/s)")?;
            }
            for (i, pl) in w.plane.iter().enumerate() {
                let p = |k: &'static str| vec![K("walls"), K("plane"), I(i), K(k)];
                finite_all(&p("point"), &pl.point, "a coordinate (m)")?;
                finite_all(&p("normal"), &pl.normal, "a direction")?;
                if pl.normal.iter().all(|&c| c == 0.0) {
                    return Err(bad(
                        &p("normal"),
                        "is zero: expected a direction towards the particles".into(),
                    ));
                }
                finite_all(&p("velocity"), &pl.velocity, "a velocity (m/s)")?;
            }
        }
        if let Some(g) = &self.glued {
            for (i, b) in g.body.iter().enumerate() {
                let p = |k: &'static str| vec![K("glued"), K("body"), I(i), K(k)];
                finite_all(&p("center"), &b.center, "a coordinate (m)")?;
                finite(&p("omega"), b.omega, "an angular velocity (1/s)")?;
                finite_all(&p("velocity"), &b.velocity, "a velocity (m/s)")?;
            }
        }
        if let Some(s) = &self.shrinking_ring {
            let p = |k: &'static str| vec![K("shrinking_ring"), K(k)];
            positive(&p("from"), s.from, "a radius (m)")?;
            positive(&p("to"), s.to, "a radius (m)")?;
            non_negative(&p("duration"), s.duration, "a time (s)")?;
        }
        if let Some(f) = &self.fixed {
            for (k, &id) in f.ids.iter().enumerate() {
                if id == 0 {
                    return Err(bad(
                        &[K("fixed"), K("ids"), I(k)],
                        "= 0: expected a particle id (1-based)".into(),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The line (1-based) of the value at `path` in `text`: the line of its key, or of the
/// array element; `None` where the file does not spell it (a default).
pub fn line_of(text: &str, path: &[Seg]) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut table: Option<&DeTable> = Some(root.get_ref());
    let mut array: Option<&[toml::Spanned<DeValue>]> = None;
    let mut span = None;
    for seg in path {
        let value = match seg {
            Seg::Key(k) => {
                let (key, value) = table?.iter().find(|(key, _)| key.get_ref() == k)?;
                span = Some(key.span().start);
                value
            }
            Seg::Index(i) => {
                let value = array?.get(*i)?;
                span = Some(value.span().start);
                value
            }
        };
        table = None;
        array = None;
        match value.get_ref() {
            DeValue::Table(t) => table = Some(t),
            DeValue::Array(a) => array = Some(a),
            _ => {}
        }
    }
    span.map(|s| text[..s.min(text.len())].matches('\n').count() + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_of_keys_array_tables_and_elements() {
        let text = "[scene]\nname = 'x'\n\n[[species]]\nname = 'a'\n\n[[species]]\nname = 'b'\nradius = 1\n\n[particles.explicit]\nx = [\n  [0.0, 0.0],\n  [1.0, 2.0],\n]\n";
        assert_eq!(line_of(text, &[K("species"), I(1), K("radius")]), Some(9));
        assert_eq!(
            line_of(text, &[K("particles"), K("explicit"), K("x"), I(1), I(0)]),
            Some(14)
        );
        assert_eq!(line_of(text, &[K("scene"), K("dt")]), None);
    }

    #[test]
    fn every_built_in_scene_is_in_range_and_so_is_its_toml() {
        for (name, _) in crate::builtin::SCENES {
            let s = crate::builtin::scene(name).unwrap();
            assert_eq!(s.check(), Ok(()), "{name}");
            Scene::from_toml(&s.to_toml(), name).unwrap();
        }
    }

    #[test]
    fn a_scene_built_in_code_is_checked_by_simulation_new() {
        let mut s = crate::builtin::scene("collision-head-on-2d").unwrap();
        s.normal.as_mut().unwrap().k_n = Some(-1.0);
        let e = crate::Simulation::new(&s).unwrap_err().to_string();
        assert_eq!(
            e,
            format!(
                "{}: normal.k_n = -1: expected a stiffness (N/m) > 0 and finite",
                s.scene.name
            )
        );
    }
}
