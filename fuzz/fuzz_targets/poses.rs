//! Fuzz target `poses`: see [`atoll_fuzz::poses`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::poses(data));
