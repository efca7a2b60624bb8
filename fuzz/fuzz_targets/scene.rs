//! Scene text through the parser, the writer, lowering and code generation.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| marcher::testing::fuzz::scene_text(data));
