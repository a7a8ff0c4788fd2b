//! Strain-log CSV (any bytes) through the `--gait-csv` reader and the tabulated history
//! (linear and cubic), checking minima and values.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    peristalsis_fuzz::strain_csv(data);
});
