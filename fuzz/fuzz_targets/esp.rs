//! Fuzz target `esp`: see [`atoll_fuzz::esp`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::esp(data));
