//! libFuzzer target (scripts/fuzz.sh): `checks/mission_files.rs` on every input.
#![no_main]

#[path = "../checks/mission_files.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::check(data));
