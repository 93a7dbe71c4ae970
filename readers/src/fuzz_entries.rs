//! Entry points for the fuzz targets (`fuzz/fuzz_targets/`) and the tests that replay their
//! corpus: each parses arbitrary bytes with one reader and throws the result away. Errors are
//! fine; a panic is a bug.

use crate::mercury::{
    attach_fstat, FstatSnapshot, MercuryDataReader, MercuryFstatReader, MercuryRestart,
};
use crate::vtk::{liggghts::particles_from_liggghts_vtk, parse_vtk, VtkData};
use crate::yade::{
    cell_from_vtk, interactions_from_exporter, interactions_from_recorder, read_text,
    spheres_from_vtk, ImageMatcher, YadeNames,
};
use granavg_model::{Contacts, Snapshot};
use std::io::Cursor;
use std::path::Path;

/// MercuryDPM `.data`: every snapshot; and the same bytes as a `.restart` head, whose
/// masses are then asked for.
pub fn mercury_data(bytes: &[u8]) {
    if let Ok(r) = MercuryRestart::read(Path::new("fuzz.restart"), Cursor::new(bytes)) {
        for k in 0..4 {
            let _ = r.mass(k, 0.5);
        }
        let _ = r.species_list();
    }
    let mut r = MercuryDataReader::new(Path::new("fuzz.data"), Cursor::new(bytes));
    let mut s = Snapshot::default();
    let mut guard = 0;
    while let Ok(true) = r.next(&mut s) {
        guard += 1;
        if guard > 10_000 {
            break;
        }
    }
}

/// MercuryDPM `.fstat`: every snapshot, each attached to a small fixed particle set.
pub fn mercury_fstat(bytes: &[u8]) {
    let mut r = MercuryFstatReader::new(Path::new("fuzz.fstat"), Cursor::new(bytes));
    let mut f = FstatSnapshot::default();
    let mut d = MercuryDataReader::new(
        Path::new("fuzz.data"),
        Cursor::new(&b"2 0 0 0 1 1\n0.1 0.2 0 0 0.05 0 0 0\n0.3 0.2 0 0 0.05 0 0 0\n"[..]),
    );
    let mut s = Snapshot::default();
    let _ = d.next(&mut s);
    let mut guard = 0;
    while let Ok(true) = r.next(&mut f) {
        let _ = attach_fstat(&s, &mut f);
        guard += 1;
        if guard > 10_000 {
            break;
        }
    }
}

/// `yade.export.text`.
pub fn yade_text(bytes: &[u8]) {
    if let Ok(t) = std::str::from_utf8(bytes) {
        let _ = read_text(Path::new("fuzz.txt"), t, &mut Snapshot::default());
    }
}

/// Legacy or XML VTK, then every interpretation granavg has for it: YADE spheres (and the
/// file's own points as interactions against them), YADE cell, LIGGGHTS custom/vtk and
/// local/gran/vtk.
pub fn vtk(bytes: &[u8]) {
    let path = Path::new("fuzz.vtk");
    let mut d = VtkData::default();
    if parse_vtk(path, bytes, &mut d).is_err() {
        return;
    }
    let names = YadeNames::default();
    let mut s = Snapshot::default();
    let _ = particles_from_liggghts_vtk(path, &d, &mut s);
    let _ = crate::vtk::liggghts_contacts::contacts_from(
        path,
        &d,
        &mut crate::reader::ContactSnapshot::default(),
    );
    if let Ok(b) = cell_from_vtk(path, &d) {
        s.sim_box = b;
    }
    if spheres_from_vtk(path, &d, &names, &mut s).is_ok() {
        let mut m = ImageMatcher::default();
        let mut c = Contacts::default();
        let _ = interactions_from_exporter(path, &d, &names, &s, &mut m, &mut c, &mut Vec::new());
        let _ = interactions_from_recorder(path, &d, &names, &s, &mut m, &mut c, &mut Vec::new());
    }
}
