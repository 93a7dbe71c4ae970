//! `cargo +nightly fuzz run scene_toml` (from fuzz/); corpus in fuzz/corpus/scene_toml/,
//! replayed by tests/it/fuzz_corpus.rs.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granavg_sim::fuzz_entry::scene_toml(data);
});
