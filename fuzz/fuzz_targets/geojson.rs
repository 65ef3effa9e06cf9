//! Fuzz target `geojson`: see [`atoll_fuzz::geojson`].
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| atoll_fuzz::geojson(data));
