//! Shipped scenarios with their sizes drawn from the whole range a user can type, computed
//! without caps: run with `-timeout=` so that a slow run is a finding (FUZZING.md).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    peristalsis_fuzz::scenario_wide(data);
});
