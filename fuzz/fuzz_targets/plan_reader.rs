//! libFuzzer target (scripts/fuzz.sh): `checks/plan_reader.rs` on every input.
#![no_main]

#[path = "../checks/plan_reader.rs"]
mod checks;

libfuzzer_sys::fuzz_target!(|data: &[u8]| checks::check(data));
