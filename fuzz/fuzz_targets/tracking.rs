//! Fuzz target `tracking`: see [`atoll_fuzz::tracking`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::tracking(data));
