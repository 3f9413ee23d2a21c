#!/usr/bin/env bash
# Builds the fuzz targets of fuzz/ with libFuzzer's coverage instrumentation
# and runs each for SECONDS (default 20), two at a time (issue 18):
#   scripts/fuzz.sh [SECONDS] [TARGET...]
# No cargo-fuzz and no nightly: fuzz/ is a member of the project's workspace,
# built with the dev profile in target/, and scripts/fuzz-rustc.sh (as
# RUSTC_WORKSPACE_WRAPPER) adds the coverage flags cargo-fuzz passes with
# `--sanitizer none` to this project's own crates only, so the dependencies
# the test build compiled are reused (about two minutes of build after
# `cargo test`). The binaries are target/debug/TARGET (libFuzzer's own
# command line: `target/debug/scenario -help=1`).
# Each run reads the committed seeds in fuzz/corpus/TARGET and keeps what it
# finds in fuzz/work/TARGET (ignored by git), so the committed corpus stays
# the seeds; a crash is written to fuzz/artifacts/TARGET/ and fails the
# script, with the log's end on stderr. Executions per second are printed.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
secs="${1:-20}"
shift || true
if [ "$#" -gt 0 ]; then
    targets=("$@")
else
    mapfile -t targets < <(sed -n 's/^name = "\(.*\)"$/\1/p' fuzz/Cargo.toml | grep -v '^isac-planner-fuzz$')
fi
RUSTC_WORKSPACE_WRAPPER="$root/scripts/fuzz-rustc.sh" \
    cargo build --quiet -p isac-planner-fuzz --bins

run_one() {
    local t="$1"
    mkdir -p "fuzz/work/$t" "fuzz/artifacts/$t"
    if ! "target/debug/$t" "fuzz/work/$t" "fuzz/corpus/$t" \
        -max_total_time="$secs" -print_final_stats=1 -max_len=131072 \
        -artifact_prefix="fuzz/artifacts/$t/" >"fuzz/work/$t.log" 2>&1; then
        tail -n 40 "fuzz/work/$t.log" >&2
        echo "fuzz: $t failed; the input is in fuzz/artifacts/$t/, the log in fuzz/work/$t.log" >&2
        return 1
    fi
    local execs rate
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "fuzz/work/$t.log")
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "fuzz/work/$t.log")
    echo "fuzz: $t clean for ${secs} s: ${execs} executions, ${rate} per second"
}

failed=0
pids=()
for t in "${targets[@]}"; do
    run_one "$t" &
    pids+=("$!")
    if [ "${#pids[@]}" -ge 2 ]; then
        wait "${pids[0]}" || failed=1
        pids=("${pids[@]:1}")
    fi
done
for p in "${pids[@]}"; do
    wait "$p" || failed=1
done
exit "$failed"
