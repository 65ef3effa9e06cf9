//! Fuzz target `manifest`: see [`atoll_fuzz::manifest`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::manifest(data));
