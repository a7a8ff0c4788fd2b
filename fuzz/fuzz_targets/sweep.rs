//! Sweep files (any bytes) through `peristalsis sweep`'s parsing, checks and grid expansion;
//! no point is run.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        peristalsis_fuzz::sweep(text);
    }
});
