#![no_main]
//! `cargo fuzz run yade_text` (from fuzz/); corpus in fuzz/corpus/yade_text/, replayed by
//! tests/it/fuzz_corpus.rs.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granavg_readers::fuzz_entries::yade_text(data);
});
