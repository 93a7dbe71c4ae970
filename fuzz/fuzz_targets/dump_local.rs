//! `cargo +nightly fuzz run dump_local`: the `dump local` contact reader on arbitrary
//! bytes, with every way of learning its columns, must return, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granavg_readers::fuzzing::dump_local(data);
});
