//! Fuzz target `shapefile`: see [`atoll_fuzz::shapefile`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::shapefile(data));
