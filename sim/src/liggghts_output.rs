//! Output in LIGGGHTS' own formats: `dump custom` particle files, `dump local` files of
//! `compute pair/gran/local` (particle pairs) and `compute wall/gran/local` (walls) with
//! the keywords `pos vel id force force_normal force_tangential torque history
//! contactArea delta contactPoint` (35 columns), and the input-script fragment that
//! names those computes, so that readers treat our files exactly like LIGGGHTS'.
//!
//! Pair rows (as LIGGGHTS writes them): x1 y1 z1 x2 y2 z2, v1 (3), v2 (3), id1 id2
//! periodic, force on id1 (3), its normal part (3, projected on x2 − x1), tangential
//! part (3), torque on id1 (3), history = ξ of id1 (3), contact area, δ, contact point
//! (3). Wall rows follow LIGGGHTS' wall/gran/local layout (fixtures/liggghts/COLUMNS.md):
//! contact point on the wall (3), particle position (3), wall velocity (3), particle
//! velocity (3), wall index, 0, particle id, then force … δ as for pairs, all as seen by
//! the particle, and a contactPoint of zeros (LIGGGHTS never fills it for walls).
//!
//! Numbers are written in Rust's shortest round-trip form, so reading a file back gives
//! the in-memory snapshot's values bit for bit.

use granavg_model::{Boundary, Contacts, Partner, Snapshot, Vector};
use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The keywords of the contact computes, in LIGGGHTS' column order.
pub const KEYWORDS: &str =
    "pos vel id force force_normal force_tangential torque history contactArea delta contactPoint";

/// File names inside the output folder.
pub fn particle_file(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("dump.{step}"))
}
pub fn contact_file(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("contacts.{step}"))
}
pub fn wall_file(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("walls.{step}"))
}

/// The input-script fragment that would make LIGGGHTS write these files.
pub fn input_fragment(every: u64) -> String {
    // LIGGGHTS 3.8 refuses `c_ID[*]` in `dump local`: every column is listed.
    let cols = |id: &str| (1..=35).map(|k| format!("c_{id}[{k}]")).collect::<Vec<_>>().join(" ");
    format!(
        "# The computes and dumps granavg-sim's output corresponds to (LIGGGHTS 3.8 syntax).\n\
         compute cpgl all pair/gran/local {KEYWORDS}\n\
         compute cwgl all wall/gran/local {KEYWORDS}\n\
         dump dp all custom {every} dump.* id type x y z vx vy vz fx fy fz omegax omegay omegaz tqx tqy tqz radius mass\n\
         dump dc all local {every} contacts.* {}\n\
         dump dw all local {every} walls.* {}\n",
        cols("cpgl"),
        cols("cwgl")
    )
}

fn bounds(s: &Snapshot, out: &mut String) {
    let style = |b: [Boundary; 2]| match b[0] {
        Boundary::Periodic => "pp",
        _ => "ff",
    };
    let b = &s.sim_box;
    let _ = writeln!(
        out,
        "ITEM: BOX BOUNDS {} {} {}",
        style(b.boundary[0]),
        style(b.boundary[1]),
        style(b.boundary[2])
    );
    for k in 0..3 {
        let _ = writeln!(out, "{:e} {:e}", b.lo[k], b.hi[k]);
    }
}

fn head(s: &Snapshot, what: &str, n: usize, out: &mut String) {
    if let Some(t) = s.time {
        let _ = writeln!(out, "ITEM: TIME\n{t:e}");
    }
    let _ = writeln!(out, "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF {what}\n{n}", s.timestep);
    bounds(s, out);
}

fn v3(out: &mut String, v: &Vector) {
    let _ = write!(out, " {:e} {:e} {:e}", v.x, v.y, v.z);
}

/// The particle dump (`dump custom`), plus a `fixed` column (1 for glued/fixed).
pub fn particles_text(s: &Snapshot, out: &mut String) {
    out.clear();
    let p = &s.particles;
    head(s, "ATOMS", p.len(), out);
    let image = p.image.get();
    out.push_str("ITEM: ATOMS id type x y z");
    if image.is_some() {
        out.push_str(" ix iy iz");
    }
    out.push_str(" vx vy vz fx fy fz omegax omegay omegaz tqx tqy tqz radius mass fixed\n");
    let zero = Vector::zeros();
    for i in 0..p.len() {
        let _ = write!(out, "{} {}", p.id[i], p.kind.get().map(|k| k[i]).unwrap_or(1));
        v3(out, &p.position[i]);
        if let Some(im) = image {
            let _ = write!(out, " {} {} {}", im[i][0], im[i][1], im[i][2]);
        }
        let get = |c: Option<&[Vector]>| c.map(|c| c[i]).unwrap_or(zero);
        v3(out, &get(p.velocity.get()));
        v3(out, &get(p.force.get()));
        v3(out, &get(p.omega.get()));
        v3(out, &get(p.torque.get()));
        let _ = writeln!(
            out,
            " {:e} {:e} {}",
            p.radius.get().map(|r| r[i]).unwrap_or(0.0),
            p.mass.get().map(|r| r[i]).unwrap_or(0.0),
            p.fixed.get().map(|f| f[i] as u8).unwrap_or(0)
        );
    }
}

fn local_text(s: &Snapshot, c: &Contacts, compute: &str, wall: bool, out: &mut String) {
    out.clear();
    head(s, "ENTRIES", c.len(), out);
    out.push_str("ITEM: ENTRIES");
    for k in 1..=35 {
        let _ = write!(out, " c_{compute}[{k}]");
    }
    out.push('\n');
    let zero = Vector::zeros();
    let col = |c: &granavg_model::Column<Vector>, i: usize| c.get().map(|v| v[i]).unwrap_or(zero);
    let sc = |c: &granavg_model::Column<f64>, i: usize| c.get().map(|v| v[i]).unwrap_or(0.0);
    for i in 0..c.len() {
        let mut cp = col(&c.contact_point, i);
        if wall {
            let w = match c.partner[i] {
                Partner::Wall(w) => w as u64,
                Partner::Particle(p) => p,
            };
            v3(out, &cp);
            v3(out, &col(&c.pos1, i));
            v3(out, &col(&c.vel2, i));
            v3(out, &col(&c.vel1, i));
            let _ = write!(out, " {w} 0 {}", c.id1[i]);
            // LIGGGHTS leaves contactPoint of wall rows at zero; the point is in 1–3.
            cp = zero;
        } else {
            let id2 = match c.partner[i] {
                Partner::Particle(p) => p,
                Partner::Wall(w) => w as u64,
            };
            v3(out, &col(&c.pos1, i));
            v3(out, &col(&c.pos2, i));
            v3(out, &col(&c.vel1, i));
            v3(out, &col(&c.vel2, i));
            let per = c.periodic.get().map(|p| p[i] as u8).unwrap_or(0);
            let _ = write!(out, " {} {id2} {per}", c.id1[i]);
        }
        v3(out, &col(&c.force, i));
        v3(out, &col(&c.force_normal, i));
        v3(out, &col(&c.force_tangential, i));
        v3(out, &col(&c.torque, i));
        v3(out, &col(&c.history, i));
        let _ = write!(out, " {:e} {:e}", sc(&c.area, i), sc(&c.overlap, i));
        v3(out, &cp);
        out.push('\n');
    }
}

/// The pair contacts as `dump local` of `compute pair/gran/local`.
pub fn contacts_text(s: &Snapshot, out: &mut String) {
    local_text(s, &s.contacts, "cpgl", false, out)
}

/// The wall contacts as `dump local` of `compute wall/gran/local`.
pub fn walls_text(s: &Snapshot, out: &mut String) {
    local_text(s, &s.walls, "cwgl", true, out)
}

/// Writes the three files of one snapshot into `dir`, reusing `buf`.
pub fn write_snapshot(dir: &Path, s: &Snapshot, buf: &mut String) -> std::io::Result<()> {
    particles_text(s, buf);
    write_file(&particle_file(dir, s.timestep), buf)?;
    contacts_text(s, buf);
    write_file(&contact_file(dir, s.timestep), buf)?;
    walls_text(s, buf);
    write_file(&wall_file(dir, s.timestep), buf)
}

/// Writes through a temporary name and renames, so no half-written file looks complete.
pub fn write_file(path: &Path, text: &str) -> std::io::Result<()> {
    write_bytes(path, text.as_bytes())
}

pub fn write_bytes(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("partial");
    {
        let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
        f.write_all(bytes)?;
        f.flush()?;
    }
    std::fs::rename(&tmp, path)
}
