#![no_main]
//! `cargo fuzz run mercury_fstat` (from fuzz/); corpus in fuzz/corpus/mercury_fstat/, replayed by
//! tests/it/fuzz_corpus.rs.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granavg_readers::fuzz_entries::mercury_fstat(data);
});
