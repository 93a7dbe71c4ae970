#![no_main]
//! `cargo fuzz run vtk` (from fuzz/); corpus in fuzz/corpus/vtk/, replayed by
//! tests/it/fuzz_corpus.rs.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granavg_readers::fuzz_entries::vtk(data);
});
