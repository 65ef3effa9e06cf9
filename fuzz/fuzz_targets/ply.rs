//! Fuzz target `ply`: see [`atoll_fuzz::ply`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::ply(data));
