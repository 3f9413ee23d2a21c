#!/usr/bin/env bash
# Runs every cargo-fuzz target in fuzz/ for SECONDS each (default 20):
#   scripts/fuzz.sh [SECONDS]
# Installs cargo-fuzz from crates.io when it is missing. Works on the
# stable toolchain: `--sanitizer none` needs no sanitizer runtime (and makes
# cargo-fuzz pass no -Z flag); RUSTC_BOOTSTRAP=1 is set as in every run
# measured (README, "Fuzzing"). The first build takes long (every
# dependency again, instrumented). One target by hand:
#   cd fuzz && RUSTC_BOOTSTRAP=1 cargo fuzz run --sanitizer none scenario
# Each run reads the committed seeds in fuzz/corpus/TARGET and keeps what
# it finds in fuzz/work/TARGET (ignored by git), so the committed corpus
# stays the seeds; a crash is written to fuzz/artifacts/TARGET and fails
# the script.
set -euo pipefail
cd "$(dirname "$0")/../fuzz"
secs="${1:-20}"
if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi
export RUSTC_BOOTSTRAP=1
targets=$(cargo fuzz list)
cargo fuzz build --sanitizer none
for t in $targets; do
    mkdir -p "work/$t"
    echo "fuzz: $t for ${secs} s"
    if ! cargo fuzz run --sanitizer none "$t" "work/$t" "corpus/$t" -- \
        -max_total_time="$secs" -print_final_stats=1 -max_len=131072 >"work/$t.log" 2>&1; then
        tail -n 40 "work/$t.log" >&2
        echo "fuzz: $t failed; the input is in fuzz/artifacts/$t, the log in fuzz/work/$t.log" >&2
        exit 1
    fi
    grep -E "^stat::(number_of_executed_units|average_exec_per_sec)|^#[0-9]+ +DONE" "work/$t.log" || true
done
