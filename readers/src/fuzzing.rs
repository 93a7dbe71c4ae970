//! Entry points for fuzzing and robustness tests: run a reader over arbitrary bytes to the
//! end. They must return (an error is fine) and never panic.

use crate::error::ReadError;
use crate::format::{Format, Open};
use crate::read_options::ReadOptions;
use crate::reader::ContactSnapshot;
use crate::source::Source;
use granavg_model::Snapshot;

/// Reads every snapshot of `bytes` as `format`; returns the number of rows read.
pub fn read_all(
    format: &Format,
    bytes: &[u8],
    opts: &ReadOptions,
    wall: bool,
) -> Result<usize, ReadError> {
    let src = Source::from_bytes("fuzz", bytes.to_vec());
    let mut rows = 0;
    match format.open {
        Open::Particles(open) => {
            let mut r = open(src, opts)?;
            let mut snap = Snapshot::default();
            while r.next(&mut snap)? {
                rows += snap.particles.len();
                let _ = r.columns();
            }
        }
        Open::Contacts(open) => {
            let mut r = open(src, opts, wall)?;
            let mut frame = ContactSnapshot::default();
            while r.next(&mut frame)? {
                rows += frame.contacts.len();
                let _ = r.columns();
            }
        }
    }
    Ok(rows)
}

/// The `dump custom` reader on `bytes`, with automatic and forced dimensions.
pub fn dump_custom(bytes: &[u8]) {
    for dimension in [None, Some(granavg_model::Dimension::Two)] {
        let opts = ReadOptions {
            dimension,
            periodic: Some([true, false, true]),
            ..Default::default()
        };
        let _ = read_all(&crate::lammps::DUMP_CUSTOM, bytes, &opts, false);
    }
}

/// The `dump local` reader on `bytes`, with inference, keywords and explicit columns, as a
/// pair file and as a wall file.
pub fn dump_local(bytes: &[u8]) {
    let variants = [
        ReadOptions::default(),
        ReadOptions {
            liggghts_keywords: Some(crate::lammps::PAIR_GRAN_LOCAL_KEYWORDS.into()),
            ..Default::default()
        },
        ReadOptions {
            contact_columns: Some("id1=1,id2=2,fn=3:5,branch=6:8,delta=9".into()),
            ..Default::default()
        },
        // the columns of fields nobody asked for skipped unparsed
        ReadOptions {
            liggghts_keywords: Some(crate::lammps::PAIR_GRAN_LOCAL_KEYWORDS.into()),
            contact_fields: crate::ContactFields::of(&[crate::ContactField::History]),
            ..Default::default()
        },
    ];
    for opts in &variants {
        for wall in [false, true] {
            let _ = read_all(&crate::lammps::DUMP_LOCAL, bytes, opts, wall);
        }
    }
}
