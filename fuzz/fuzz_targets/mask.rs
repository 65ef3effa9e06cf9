//! Fuzz target `mask`: see [`atoll_fuzz::mask`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::mask(data));
