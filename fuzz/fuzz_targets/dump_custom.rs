//! `cargo +nightly fuzz run dump_custom`: the LAMMPS/LIGGGHTS `dump custom` reader on
//! arbitrary bytes must return, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    granavg_readers::fuzzing::dump_custom(data);
});
