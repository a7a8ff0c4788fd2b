//! TOML scenarios (any bytes) through `peristalsis run`'s parsing, validation and a
//! size-capped computation (`peristalsis_fuzz::SMALL`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        peristalsis_fuzz::scenario(text, Some(&peristalsis_fuzz::SMALL));
    }
});
