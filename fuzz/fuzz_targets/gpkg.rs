//! Fuzz target `gpkg`: see [`atoll_fuzz::gpkg`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::gpkg(data));
