//! Output in LIGGGHTS' own formats, through the writers of `granavg-readers`
//! (`readers::lammps::dump_writer`): `dump custom` particle files, and the `dump local`
//! files of `compute pair/gran/local` (particle pairs) and `compute wall/gran/local`
//! (walls) with the keywords `pos vel id force force_normal force_tangential torque
//! history contactArea delta contactPoint` (35 columns, in the order of
//! fixtures/liggghts/COLUMNS.md), plus the input-script fragment naming those computes.
//!
//! Numbers are written in their shortest round-trip form, so reading a file back gives
//! the in-memory snapshot's values bit for bit.

use granavg_model::Snapshot;
use granavg_readers::lammps::{ContactDumpWriter, DumpWriter, PAIR_GRAN_LOCAL_KEYWORDS};
use granavg_readers::placed_file;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The keywords of the contact computes, in LIGGGHTS' column order.
pub const KEYWORDS: &str = PAIR_GRAN_LOCAL_KEYWORDS;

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

/// The input-script fragment that would make LIGGGHTS write these files; the particle
/// dump line names `particle_columns`, the columns of the dumps written. Its `timestep`
/// line (`dt`, in its shortest round-trip text) is what gives the dumps their times, as in
/// LIGGGHTS, whose dumps carry none: `average --input-script` reads it.
///
/// The wall compute and its dump come only with `walls` (a scene with walls): LIGGGHTS
/// refuses a `compute wall/gran/local` without a granular wall fix.
pub fn input_fragment(every: u64, dt: f64, particle_columns: &[&str], walls: bool) -> String {
    let wall_lines = if walls {
        // Acceptance probe 14b ran the fragment of a Couette scene in LIGGGHTS, which refused
        // the wall compute: the scene's walls are analytic, LIGGGHTS' `primitive` walls, and
        // LIGGGHTS dumps mesh walls only. The line stays, as what the walls.* columns are.
        "# The walls here are analytic (LIGGGHTS' primitive walls); LIGGGHTS writes compute\n\
         # wall/gran/local for mesh walls only, so a LIGGGHTS run of this scene needs mesh walls\n\
         # for these two lines. The fragment goes after the pair style and the wall fixes.\n"
            .to_string()
            + &ContactDumpWriter::<Vec<u8>>::input_script_fragment(
                "cwgl",
                true,
                every,
                "dump.*",
                particle_columns,
                "walls.*",
            )
            .lines()
            .filter(|l| !l.starts_with("dump dp "))
            .map(|l| format!("{l}\n"))
            .collect::<String>()
    } else {
        String::new()
    };
    format!(
        "# The computes and dumps that granavg-sim's output corresponds to (LIGGGHTS 3.8).\ntimestep {dt:e}\n{}{wall_lines}",
        ContactDumpWriter::<Vec<u8>>::input_script_fragment(
            "cpgl",
            false,
            every,
            "dump.*",
            particle_columns,
            "contacts.*"
        ),
    )
}

/// The particle dump text of one snapshot.
pub fn particles_text(s: &Snapshot, out: &mut Vec<u8>) -> std::io::Result<()> {
    out.clear();
    let mut w = DumpWriter::new(out).without_times();
    w.write(s)?;
    w.finish().map(|_| ())
}

/// The pair-contact dump text of one snapshot.
pub fn contacts_text(s: &Snapshot, out: &mut Vec<u8>) -> std::io::Result<()> {
    out.clear();
    let mut w = ContactDumpWriter::new(out, "cpgl", false).without_times();
    w.write(s)?;
    w.finish().map(|_| ())
}

/// The wall-contact dump text of one snapshot.
pub fn walls_text(s: &Snapshot, out: &mut Vec<u8>) -> std::io::Result<()> {
    out.clear();
    let mut w = ContactDumpWriter::new(out, "cwgl", true).without_times();
    w.write(s)?;
    w.finish().map(|_| ())
}

/// Writes the files of one snapshot into `dir`, reusing `buf`: particles, pair contacts,
/// and with `walls` (a scene with walls) the wall contacts.
pub fn write_snapshot(
    dir: &Path,
    s: &Snapshot,
    buf: &mut Vec<u8>,
    walls: bool,
) -> std::io::Result<()> {
    particles_text(s, buf)?;
    write_bytes(&particle_file(dir, s.timestep), buf)?;
    contacts_text(s, buf)?;
    write_bytes(&contact_file(dir, s.timestep), buf)?;
    if walls {
        walls_text(s, buf)?;
        write_bytes(&wall_file(dir, s.timestep), buf)?;
    }
    Ok(())
}

/// Writes through a temporary name and renames, so no half-written file looks complete.
pub fn write_file(path: &Path, text: &str) -> std::io::Result<()> {
    write_bytes(path, text.as_bytes())
}

/// See [`write_file`]; placed (and with `--sync` synced) as every file granavg writes:
/// [`granavg_readers::placed_file`].
pub fn write_bytes(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension("partial");
    let mut f = std::io::BufWriter::new(std::fs::File::create(&tmp)?);
    f.write_all(bytes)?;
    placed_file::finish(f)?;
    placed_file::place(&tmp, path).map_err(|(_, e)| e)
}
