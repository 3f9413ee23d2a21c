//! libFuzzer target (scripts/fuzz.sh): `checks/scenario.rs` on every input.
#![no_main]

#[path = "../checks/scenario.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::check(data));
