//! LAMMPS and LIGGGHTS text dumps: `dump custom` particles, `dump local` contacts, and a
//! writer of both.

pub mod dump_custom;
pub mod dump_header;
pub mod dump_local;
pub mod dump_writer;
pub mod text;

pub use dump_custom::DumpCustomReader;
pub use dump_local::DumpLocalReader;
pub use dump_writer::{ContactDumpWriter, DumpWriter, PAIR_GRAN_LOCAL_KEYWORDS};

use crate::format::{Engine, Format, Head, Kind, Open};

fn sniff_custom(h: &Head) -> bool {
    dump_header::sniff(h.bytes, dump_header::DumpKind::Atoms)
}
fn sniff_local(h: &Head) -> bool {
    dump_header::sniff(h.bytes, dump_header::DumpKind::Entries)
}
fn first_timestep(h: &Head) -> Option<u64> {
    dump_header::first_timestep(h.bytes)
}

/// LAMMPS/LIGGGHTS text `dump custom` (plain or gzip).
pub const DUMP_CUSTOM: Format = Format {
    name: "lammps-dump-custom",
    engines: &[Engine::Lammps, Engine::Liggghts],
    kind: Kind::Particles,
    description: "LAMMPS/LIGGGHTS text dump custom (ITEM: ATOMS)",
    sniff: sniff_custom,
    first_timestep,
    open: Open::Particles(DumpCustomReader::open),
};

/// LAMMPS/LIGGGHTS `dump local` of contacts (plain or gzip).
pub const DUMP_LOCAL: Format = Format {
    name: "lammps-dump-local",
    engines: &[Engine::Lammps, Engine::Liggghts],
    kind: Kind::Contacts,
    description: "LAMMPS/LIGGGHTS dump local of pair/gran/local, wall/gran/local or pair/local + property/local (ITEM: ENTRIES)",
    sniff: sniff_local,
    first_timestep,
    open: Open::Contacts(DumpLocalReader::open),
};
