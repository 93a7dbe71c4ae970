//! Writers of LIGGGHTS `dump custom` particle files and `dump local` contact files of
//! `compute pair/gran/local` / `wall/gran/local` with every keyword (35 columns).
//!
//! Numbers are written in Rust's shortest round-trip form (`{:e}`), so reading a file
//! back gives bit-identical `f64`s.

use granavg_model::{Contacts, IdIndex, Partner, SimBox, Snapshot, Vector};
use std::fmt::Write as _;
use std::io::{self, Write};

/// The keywords the contact writer uses, in the order LIGGGHTS writes their columns.
pub const PAIR_GRAN_LOCAL_KEYWORDS: &str =
    "pos vel id force force_normal force_tangential torque history contactArea delta contactPoint";

/// Hands the rows buffered so far to `out` once they pass 64 KiB, so that no buffer holds
/// a whole snapshot's text.
fn spill<W: Write>(out: &mut W, b: &mut String) -> io::Result<()> {
    if b.len() > 1 << 16 {
        out.write_all(b.as_bytes())?;
        b.clear();
    }
    Ok(())
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn write_box_header(buf: &mut String, b: &SimBox) {
    let flags = b.boundary_flags();
    let (lo, hi) = if b.is_triclinic() {
        b.bounding_box()
    } else {
        (b.lo, b.hi)
    };
    if b.is_triclinic() {
        let _ = writeln!(buf, "ITEM: BOX BOUNDS xy xz yz {}", flags);
        for k in 0..3 {
            let _ = writeln!(buf, "{:e} {:e} {:e}", lo[k], hi[k], b.tilt[k]);
        }
    } else {
        let _ = writeln!(buf, "ITEM: BOX BOUNDS {}", flags);
        for k in 0..3 {
            let _ = writeln!(buf, "{:e} {:e}", lo[k], hi[k]);
        }
    }
}

#[inline]
fn num(buf: &mut String, v: f64) {
    let _ = write!(buf, " {v:e}");
}

#[inline]
fn vec3(buf: &mut String, v: &Vector) {
    num(buf, v.x);
    num(buf, v.y);
    num(buf, v.z);
}

/// Writes particle snapshots as a LIGGGHTS/LAMMPS `dump custom` text file.
///
/// Columns: `id`, then `type`, `xu yu zu` and `ix iy iz` where the snapshot has image
/// flags (positions are unwrapped in the model), otherwise `x y z`; then whichever of
/// `vx vy vz omegax omegay omegaz fx fy fz tqx tqy tqz radius mass` are present. One
/// file may take many snapshots; [`DumpWriter::write`] appends one. A snapshot's time is
/// written as LAMMPS' `dump_modify time yes` does (`ITEM: TIME` before `ITEM: TIMESTEP`),
/// unless [`DumpWriter::without_times`].
pub struct DumpWriter<W: Write> {
    out: W,
    buf: String,
    times: bool,
}

impl<W: Write> DumpWriter<W> {
    pub fn new(out: W) -> Self {
        DumpWriter {
            out,
            buf: String::with_capacity(1 << 16),
            times: true,
        }
    }

    /// Leaves out `ITEM: TIME`, which LIGGGHTS 3.8 never writes and its `read_dump` cannot
    /// read (it stops the run without a message): the times are then TIMESTEP × the run's
    /// `timestep`, as LIGGGHTS' own dumps have them.
    pub fn without_times(mut self) -> Self {
        self.times = false;
        self
    }

    /// The column names written for `snap`.
    pub fn columns(snap: &Snapshot) -> Vec<&'static str> {
        let p = &snap.particles;
        let mut c = vec!["id"];
        if p.kind.is_present() {
            c.push("type");
        }
        if p.image.is_present() {
            c.extend(["xu", "yu", "zu", "ix", "iy", "iz"]);
        } else {
            c.extend(["x", "y", "z"]);
        }
        if p.velocity.is_present() {
            c.extend(["vx", "vy", "vz"]);
        }
        if p.omega.is_present() {
            c.extend(["omegax", "omegay", "omegaz"]);
        }
        if p.force.is_present() {
            c.extend(["fx", "fy", "fz"]);
        }
        if p.torque.is_present() {
            c.extend(["tqx", "tqy", "tqz"]);
        }
        if p.radius.is_present() {
            c.push("radius");
        }
        if p.mass.is_present() {
            c.push("mass");
        }
        c
    }

    /// Appends one snapshot.
    pub fn write(&mut self, snap: &Snapshot) -> io::Result<()> {
        let p = &snap.particles;
        p.check_lengths().map_err(|(c, n)| {
            invalid(format!(
                "particle column {c} has {n} values for {} particles",
                p.len()
            ))
        })?;
        let b = &mut self.buf;
        b.clear();
        if let Some(t) = snap.time.filter(|_| self.times) {
            let _ = writeln!(b, "ITEM: TIME\n{t:e}");
        }
        let _ = writeln!(
            b,
            "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}",
            snap.timestep,
            p.len()
        );
        write_box_header(b, &snap.sim_box);
        let _ = writeln!(b, "ITEM: ATOMS {}", Self::columns(snap).join(" "));
        for i in 0..p.len() {
            let _ = write!(b, "{}", p.id[i]);
            if let Some(k) = p.kind.get() {
                let _ = write!(b, " {}", k[i]);
            }
            vec3(b, &p.position[i]);
            if let Some(im) = p.image.get() {
                let _ = write!(b, " {} {} {}", im[i][0], im[i][1], im[i][2]);
            }
            for c in [&p.velocity, &p.omega, &p.force, &p.torque] {
                if let Some(v) = c.get() {
                    vec3(b, &v[i]);
                }
            }
            for c in [&p.radius, &p.mass] {
                if let Some(v) = c.get() {
                    num(b, v[i]);
                }
            }
            b.push('\n');
            spill(&mut self.out, b)?;
        }
        self.out.write_all(b.as_bytes())
    }

    /// Flushes and returns the output.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Writes contact snapshots as the `dump local` of a LIGGGHTS `compute pair/gran/local`
/// (or `wall/gran/local`) with every keyword of [`PAIR_GRAN_LOCAL_KEYWORDS`]: 35
/// columns, in LIGGGHTS' order.
///
/// The contacts need `force` (or `fn` and `ft`), `fn`, `ft`, `torque`, `history`, `area`,
/// `delta` and `cp`; positions, velocities and the periodic flag are taken from the
/// snapshot's particles where the contacts lack them (positions wrapped into the box, as
/// LIGGGHTS writes them). Wall files write the wall point (`cp`) first, the particle
/// second, ids as `wall 0 particle`, zeros for LIGGGHTS' unused contactPoint, and need
/// `vel2` (the wall's velocity) or write the wall as resting only if `vel2` is given.
pub struct ContactDumpWriter<W: Write> {
    out: W,
    compute: String,
    wall: bool,
    buf: String,
    index: IdIndex,
    times: bool,
}

impl<W: Write> ContactDumpWriter<W> {
    /// A writer of the `dump local` of compute `compute` (e.g. `cpgl`); `wall` for
    /// `wall/gran/local` files (it then writes `snap.walls`).
    pub fn new(out: W, compute: &str, wall: bool) -> Self {
        ContactDumpWriter {
            out,
            compute: compute.to_string(),
            wall,
            buf: String::with_capacity(1 << 16),
            index: IdIndex::default(),
            times: true,
        }
    }

    /// Leaves out `ITEM: TIME`, as [`DumpWriter::without_times`].
    pub fn without_times(mut self) -> Self {
        self.times = false;
        self
    }

    /// The input-script lines a LIGGGHTS run would need to write these files: the
    /// compute, a `dump custom` of the particles with `particle_columns` (those of
    /// [`DumpWriter::columns`] for the snapshots written) and the `dump local` of the
    /// contacts.
    pub fn input_script_fragment(
        compute: &str,
        wall: bool,
        every: u64,
        particle_file: &str,
        particle_columns: &[&str],
        contact_file: &str,
    ) -> String {
        let cols: Vec<String> = (1..=35).map(|k| format!("c_{compute}[{k}]")).collect();
        format!(
            "compute {compute} all {} {PAIR_GRAN_LOCAL_KEYWORDS}\n\
             dump dp all custom {every} {particle_file} {}\n\
             dump d{compute} all local {every} {contact_file} {}\n",
            if wall {
                "wall/gran/local"
            } else {
                "pair/gran/local"
            },
            particle_columns.join(" "),
            cols.join(" ")
        )
    }

    /// Appends the contacts (or, for a wall writer, the walls) of `snap`.
    pub fn write(&mut self, snap: &Snapshot) -> io::Result<()> {
        let c: &Contacts = if self.wall {
            &snap.walls
        } else {
            &snap.contacts
        };
        c.check_lengths().map_err(|(n, k)| {
            invalid(format!(
                "contact column {n} has {k} values for {} contacts",
                c.len()
            ))
        })?;
        let need = |name: &str, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(invalid(format!(
                    "contact column {name} is absent: the {} writer needs it",
                    if self.wall {
                        "wall/gran/local"
                    } else {
                        "pair/gran/local"
                    }
                )))
            }
        };
        let has_force = c.force.is_present()
            || (c.force_normal.is_present() && c.force_tangential.is_present());
        need("force", has_force)?;
        need("fn", c.force_normal.is_present())?;
        need("ft", c.force_tangential.is_present())?;
        need("torque", c.torque.is_present())?;
        need("history", c.history.is_present())?;
        need("area", c.area.is_present())?;
        need("delta", c.overlap.is_present())?;
        need("cp", c.contact_point.is_present())?;
        if self.wall {
            need("vel2 (the wall's velocity)", c.vel2.is_present())?;
        }
        let p = &snap.particles;
        let from_particles = !c.pos1.is_present()
            || !c.vel1.is_present()
            || (!self.wall
                && (!c.pos2.is_present() || !c.vel2.is_present() || !c.periodic.is_present()));
        if from_particles {
            self.index
                .rebuild(&p.id)
                .map_err(|id| invalid(format!("duplicate particle id {id}")))?;
        }
        let sb = &snap.sim_box;
        let b = &mut self.buf;
        b.clear();
        if let Some(t) = snap.time.filter(|_| self.times) {
            let _ = writeln!(b, "ITEM: TIME\n{t:e}");
        }
        let _ = writeln!(
            b,
            "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ENTRIES\n{}",
            snap.timestep,
            c.len()
        );
        write_box_header(b, sb);
        b.push_str("ITEM: ENTRIES");
        for k in 1..=35 {
            let _ = write!(b, " c_{}[{k}]", self.compute);
        }
        b.push('\n');
        let row = |id: u64| -> io::Result<usize> {
            self.index.get(id).ok_or_else(|| {
                invalid(format!(
                    "contact names particle id {id}, which the snapshot does not have"
                ))
            })
        };
        let vel_of = |i: usize| -> io::Result<Vector> {
            p.velocity.get().map(|v| v[i]).ok_or_else(|| {
                invalid("contacts lack vel1/vel2 and the particles have no velocity".into())
            })
        };
        for i in 0..c.len() {
            let id1 = c.id1[i];
            let pos1 = match c.pos1.get() {
                Some(v) => v[i],
                None => sb.wrap(&p.position[row(id1)?]),
            };
            let vel1 = match c.vel1.get() {
                Some(v) => v[i],
                None => vel_of(row(id1)?)?,
            };
            let force = c.total_force(i).unwrap_or_else(Vector::zeros);
            if self.wall {
                let wid = match c.partner[i] {
                    Partner::Wall(w) => w as u64,
                    Partner::Particle(id) => {
                        return Err(invalid(format!(
                            "wall contact {i} has particle {id} as partner"
                        )))
                    }
                };
                let cp = c.contact_point.get().map_or(Vector::zeros(), |v| v[i]);
                let vel2 = c.vel2.get().map_or(Vector::zeros(), |v| v[i]);
                b.push_str(&format!("{:e} {:e} {:e}", cp.x, cp.y, cp.z));
                vec3(b, &pos1);
                vec3(b, &vel2);
                vec3(b, &vel1);
                let _ = write!(b, " {wid} 0 {id1}");
            } else {
                let Partner::Particle(id2) = c.partner[i] else {
                    return Err(invalid(format!(
                        "contact {i} has a wall as partner: write it with a wall writer"
                    )));
                };
                let (pos2, vel2, periodic) = {
                    let pos2 = match c.pos2.get() {
                        Some(v) => v[i],
                        None => sb.wrap(&p.position[row(id2)?]),
                    };
                    let vel2 = match c.vel2.get() {
                        Some(v) => v[i],
                        None => vel_of(row(id2)?)?,
                    };
                    let periodic = match c.periodic.get() {
                        Some(v) => v[i],
                        None => {
                            let d = pos1 - pos2;
                            (sb.minimum_image(&d) - d).norm() > 0.0
                        }
                    };
                    (pos2, vel2, periodic)
                };
                b.push_str(&format!("{:e} {:e} {:e}", pos1.x, pos1.y, pos1.z));
                vec3(b, &pos2);
                vec3(b, &vel1);
                vec3(b, &vel2);
                let _ = write!(b, " {id1} {id2} {}", periodic as u8);
            }
            vec3(b, &force);
            for col in [&c.force_normal, &c.force_tangential, &c.torque, &c.history] {
                vec3(b, &col.get().map_or(Vector::zeros(), |v| v[i]));
            }
            num(b, c.area.get().map_or(0.0, |v| v[i]));
            num(b, c.overlap.get().map_or(0.0, |v| v[i]));
            if self.wall {
                b.push_str(" 0 0 0");
            } else {
                vec3(b, &c.contact_point.get().map_or(Vector::zeros(), |v| v[i]));
            }
            b.push('\n');
            spill(&mut self.out, b)?;
        }
        self.out.write_all(b.as_bytes())
    }

    /// Flushes and returns the output.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lammps::{DumpCustomReader, DumpLocalReader};
    use crate::read_options::ReadOptions;
    use crate::reader::{ContactReader, ContactSnapshot, ParticleReader};
    use crate::source::Source;
    use granavg_model::{Boundary, Dimension};

    /// Awkward values: shortest forms, subnormals, signs, many digits.
    fn value(i: usize, k: usize) -> f64 {
        let base = [
            0.1,
            -1.0 / 3.0,
            2.5e-300,
            1e300,
            -0.0,
            7.0,
            5e-324,
            123_456.789_012_345_67,
        ];
        base[(i * 3 + k) % base.len()] * (1.0 + i as f64 * 1e-7)
    }

    fn snapshot(n: usize) -> Snapshot {
        let mut s = Snapshot {
            timestep: 4200,
            time: Some(0.042),
            ..Default::default()
        };
        s.sim_box = SimBox {
            lo: Vector::new(-0.1, 0.0, 1.0 / 3.0),
            hi: Vector::new(0.7, 2.0, 5.0),
            tilt: [0.0; 3],
            boundary: [
                [Boundary::Periodic; 2],
                [Boundary::Fixed, Boundary::Shrink],
                [Boundary::ShrinkMin; 2],
            ],
        };
        let p = &mut s.particles;
        p.kind.start();
        p.radius.start();
        p.mass.start();
        p.velocity.start();
        p.omega.start();
        p.force.start();
        p.torque.start();
        p.image.start();
        for i in 0..n {
            p.id.push(i as u64 * 7 + 1);
            p.kind.push(i as u32 % 3 + 1);
            let v = |o: usize| Vector::new(value(i, o), value(i, o + 1), value(i, o + 2));
            p.position.push(v(0));
            p.velocity.push(v(1));
            p.omega.push(v(2));
            p.force.push(v(3));
            p.torque.push(v(4));
            p.radius.push(value(i, 5).abs() + 1e-3);
            p.mass.push(value(i, 6).abs());
            p.image.push([i as i32 - 2, 0, -(i as i32)]);
        }
        s
    }

    #[test]
    fn particle_round_trip_is_bit_identical() {
        let snap = snapshot(50);
        let mut w = DumpWriter::new(Vec::new());
        w.write(&snap).unwrap();
        let mut second = snap.clone();
        second.timestep = 4300;
        second.time = None;
        second.particles.image.set_absent();
        w.write(&second).unwrap();
        let bytes = w.finish().unwrap();
        let mut r =
            DumpCustomReader::new(Source::from_bytes("mem", bytes), &ReadOptions::default());
        let mut back = Snapshot::default();
        assert!(r.next(&mut back).unwrap());
        // Bit-identical: compare the bits, so -0.0 and subnormals count.
        let bits = |s: &Snapshot| -> Vec<u64> {
            let p = &s.particles;
            let mut out: Vec<u64> = p.id.clone();
            for v in p
                .position
                .iter()
                .chain(p.velocity.get().unwrap())
                .chain(p.omega.get().unwrap())
                .chain(p.force.get().unwrap())
                .chain(p.torque.get().unwrap())
            {
                out.extend(v.iter().map(|x| x.to_bits()));
            }
            out.extend(
                p.radius
                    .get()
                    .unwrap()
                    .iter()
                    .chain(p.mass.get().unwrap())
                    .map(|x| x.to_bits()),
            );
            out
        };
        assert_eq!(bits(&back), bits(&snap));
        assert_eq!(back.particles, snap.particles);
        assert_eq!(back.sim_box, snap.sim_box);
        assert_eq!((back.timestep, back.time), (4200, Some(0.042)));
        assert_eq!(back.dimension, Dimension::Three);
        assert!(r.next(&mut back).unwrap());
        assert_eq!(back.timestep, 4300);
        assert_eq!(back.time, None);
        assert!(back.particles.image.get().is_none());
        assert_eq!(back.particles, second.particles);
        assert!(!r.next(&mut back).unwrap());
    }

    #[test]
    fn contact_round_trip_is_bit_identical() {
        let mut snap = snapshot(6);
        snap.particles.image.set_absent();
        let c = &mut snap.contacts;
        for col in [
            &mut c.force,
            &mut c.force_normal,
            &mut c.force_tangential,
            &mut c.torque,
            &mut c.history,
            &mut c.contact_point,
        ] {
            col.start();
        }
        c.area.start();
        c.overlap.start();
        for i in 0..5 {
            c.id1.push(snap.particles.id[i]);
            c.partner.push(Partner::Particle(snap.particles.id[i + 1]));
            let v = |o: usize| Vector::new(value(i, o), value(i, o + 1), value(i, o + 2));
            c.force_normal.push(v(0));
            c.force_tangential.push(v(1));
            c.force.push(v(0) + v(1));
            c.torque.push(v(2));
            c.history.push(v(3));
            c.contact_point.push(v(4));
            c.area.push(value(i, 5));
            c.overlap.push(value(i, 6));
        }
        let mut w = ContactDumpWriter::new(Vec::new(), "cpgl", false);
        w.write(&snap).unwrap();
        let bytes = w.finish().unwrap();
        let opts = ReadOptions {
            liggghts_keywords: Some(PAIR_GRAN_LOCAL_KEYWORDS.into()),
            ..Default::default()
        };
        let mut r = DumpLocalReader::new(Source::from_bytes("mem", bytes), &opts, false);
        let mut f = ContactSnapshot::default();
        assert!(r.next(&mut f).unwrap());
        let (a, b) = (&f.contacts, &snap.contacts);
        assert_eq!(a.id1, b.id1);
        assert_eq!(a.partner, b.partner);
        for (x, y) in [
            (&a.force, &b.force),
            (&a.force_normal, &b.force_normal),
            (&a.force_tangential, &b.force_tangential),
            (&a.torque, &b.torque),
            (&a.history, &b.history),
            (&a.contact_point, &b.contact_point),
        ] {
            let bits = |c: &granavg_model::Column<Vector>| {
                c.get()
                    .unwrap()
                    .iter()
                    .flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(x), bits(y));
        }
        assert_eq!(a.area, b.area);
        assert_eq!(a.overlap, b.overlap);
        // Positions and velocities came from the particles, wrapped into the box.
        let p1 = a.pos1.get().unwrap()[0];
        assert_eq!(p1, snap.sim_box.wrap(&snap.particles.position[0]));
        assert_eq!(
            a.vel2.get().unwrap()[0],
            snap.particles.velocity.get().unwrap()[1]
        );
        assert_eq!(f.sim_box.as_ref(), Some(&snap.sim_box));
        // The input-script fragment describes the same columns.
        let frag = ContactDumpWriter::<Vec<u8>>::input_script_fragment(
            "cpgl",
            false,
            100,
            "dump.*",
            &DumpWriter::<Vec<u8>>::columns(&snap),
            "contacts.*",
        );
        // The dump line names the very columns of the particle file's header.
        let mut text = Vec::new();
        let mut w = DumpWriter::new(&mut text);
        w.write(&snap).unwrap();
        w.finish().unwrap();
        let text = String::from_utf8(text).unwrap();
        let header = text.lines().find(|l| l.starts_with("ITEM: ATOMS")).unwrap();
        let dump_line = frag.lines().find(|l| l.starts_with("dump dp ")).unwrap();
        assert_eq!(
            dump_line.split_whitespace().skip(6).collect::<Vec<_>>(),
            header.split_whitespace().skip(2).collect::<Vec<_>>()
        );
        let script = crate::input_script::InputScript::parse("in.frag", &frag);
        let header: Vec<String> = (1..=35).map(|k| format!("c_cpgl[{k}]")).collect();
        let from_script = script.layout_for_header(&header).unwrap().unwrap();
        assert_eq!(from_script.columns, r.layout().columns);
    }
}
