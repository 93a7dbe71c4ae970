//! The paper's figure 1: a snapshot of the cell, each disk shaded by its contact
//! potential energy (light: large, dark: small).
//!
//! A contact stores ½ k_n δ² + ½ k_t |ξ|² (the linear springs of the scene, ξ the
//! tangential spring from the `history` columns); each of the two particles gets half of
//! a particle–particle contact, a particle gets all of a wall contact. The shade is
//! linear in log10 of the energy over the 2nd–98th percentile, because contact energies
//! span decades and the paper's picture shows force chains, not just the strongest few.

use crate::model::{IdIndex, Partner, Snapshot};
use crate::output::AtomicFile;
use std::fmt::Write as _;
use std::path::Path;

/// The contact potential energy of every particle of `snap`, in its particle order; an
/// error naming the id where the snapshot's ids repeat.
pub fn contact_energy(snap: &Snapshot, k_n: f64, k_t: f64) -> Result<Vec<f64>, String> {
    let mut index = IdIndex::default();
    index
        .rebuild(&snap.particles.id)
        .map_err(|id| format!("particle id {id} appears twice"))?;
    let mut e = vec![0.0; snap.particles.len()];
    for (contacts, wall_file) in [(&snap.contacts, false), (&snap.walls, true)] {
        let (Some(delta), hist) = (contacts.overlap.get(), contacts.history.get()) else {
            continue;
        };
        for c in 0..contacts.len() {
            let xi2 = hist.map_or(0.0, |h| h[c].norm_squared());
            let energy = 0.5 * k_n * delta[c] * delta[c] + 0.5 * k_t * xi2;
            let Some(i) = index.get(contacts.id1[c]) else {
                continue;
            };
            match contacts.partner[c] {
                Partner::Particle(j) if !wall_file => {
                    e[i] += 0.5 * energy;
                    if let Some(j) = index.get(j) {
                        e[j] += 0.5 * energy;
                    }
                }
                _ => e[i] += energy,
            }
        }
    }
    Ok(e)
}

/// The grey level (0 black … 255 white) of each energy: light for large.
pub fn shades(energy: &[f64]) -> Vec<u8> {
    let mut logs: Vec<f64> = energy
        .iter()
        .filter(|&&e| e > 0.0)
        .map(|e| e.log10())
        .collect();
    logs.sort_by(f64::total_cmp);
    if logs.is_empty() {
        return vec![40; energy.len()];
    }
    let q = |f: f64| logs[((logs.len() - 1) as f64 * f).round() as usize];
    let (lo, hi) = (q(0.02), q(0.98));
    energy
        .iter()
        .map(|&e| {
            if e <= 0.0 {
                return 40;
            }
            let t = if hi > lo {
                ((e.log10() - lo) / (hi - lo)).clamp(0.0, 1.0)
            } else {
                1.0
            };
            (60.0 + 195.0 * t).round() as u8
        })
        .collect()
}

/// Writes the picture of `snap` (2D, x–y plane) to `path` as SVG, `size` pixels wide.
pub fn write(
    path: &Path,
    snap: &Snapshot,
    energy: &[f64],
    title: &str,
    size: u32,
) -> Result<(), String> {
    let p = &snap.particles;
    let radius = p
        .radius
        .get()
        .ok_or_else(|| format!("{}: the snapshot has no radii", path.display()))?;
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, r) in p.position.iter().zip(radius) {
        x0 = x0.min(x.x - r);
        x1 = x1.max(x.x + r);
        y0 = y0.min(x.y - r);
        y1 = y1.max(x.y + r);
    }
    if !(x1 > x0 && y1 > y0) {
        return Err(format!(
            "{}: the snapshot has no particles to draw",
            path.display()
        ));
    }
    let scale = size as f64 / (x1 - x0).max(y1 - y0);
    let (w, h) = ((x1 - x0) * scale, (y1 - y0) * scale);
    let grey = shades(energy);
    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{:.0}" viewBox="0 0 {w:.1} {:.1}">"#,
        h + 30.0,
        h + 30.0
    );
    let _ = writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="20" font-family="sans-serif" font-size="15" text-anchor="middle">{title}</text>"#,
        w / 2.0
    );
    for ((x, r), g) in p.position.iter().zip(radius).zip(&grey) {
        // SVG's y axis points down; flip so the picture is the usual x–y view.
        let _ = writeln!(
            svg,
            r#"<circle cx="{:.2}" cy="{:.2}" r="{:.2}" fill="rgb({g},{g},{g})"/>"#,
            (x.x - x0) * scale,
            30.0 + (y1 - x.y) * scale,
            r * scale
        );
    }
    svg.push_str("</svg>\n");
    AtomicFile::write_all(path, svg.as_bytes()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Column, Vector};

    #[test]
    fn energy_is_split_between_particles_and_kept_whole_for_walls() {
        let mut s = Snapshot::default();
        s.particles.id = vec![7, 9];
        s.particles.position = vec![Vector::zeros(), Vector::new(1.0, 0.0, 0.0)];
        s.contacts.id1 = vec![7];
        s.contacts.partner = vec![Partner::Particle(9)];
        s.contacts.overlap = Column::from_vec(vec![0.01]);
        s.contacts.history = Column::from_vec(vec![Vector::new(0.0, 0.002, 0.0)]);
        s.walls.id1 = vec![9];
        s.walls.partner = vec![Partner::Wall(0)];
        s.walls.overlap = Column::from_vec(vec![0.02]);
        let e = contact_energy(&s, 1e4, 5e3).unwrap();
        // Pair: ½·1e4·1e-4 + ½·5e3·4e-6 = 0.5 + 0.01 = 0.51, half each.
        // Wall: ½·1e4·4e-4 = 2.0, all to particle 9.
        assert!((e[0] - 0.255).abs() < 1e-15, "{e:?}");
        assert!((e[1] - 2.255).abs() < 1e-15, "{e:?}");
        let g = shades(&[0.0, 1e-6, 1e-3, 1.0]);
        assert_eq!(g[0], 40);
        assert!(g[1] < g[2] && g[2] < g[3], "{g:?}");
    }
}
