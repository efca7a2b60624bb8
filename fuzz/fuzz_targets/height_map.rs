//! Height-map image bytes through the decoder.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| marcher::testing::fuzz::height_map(data));
