#!/usr/bin/env bash
# RUSTC_WORKSPACE_WRAPPER for the fuzz build (scripts/fuzz.sh): cargo calls it
# as `fuzz-rustc.sh RUSTC ARGS...` for the workspace's own crates only (this
# project and fuzz/), never for a dependency. It adds libFuzzer's coverage
# instrumentation (the flags cargo-fuzz passes with `--sanitizer none`, all
# stable rustc options) to those crates, except build scripts (they run at
# build time and have no libFuzzer to link). Dependencies stay as the test
# build compiled them, so the fuzz build reuses them from target/.
set -euo pipefail
rustc="$1"
shift
case " $* " in
*" --crate-name build_script_build "*) exec "$rustc" "$@" ;;
esac
exec "$rustc" "$@" \
    -Cpasses=sancov-module \
    -Cllvm-args=-sanitizer-coverage-level=4 \
    -Cllvm-args=-sanitizer-coverage-inline-8bit-counters \
    -Cllvm-args=-sanitizer-coverage-pc-table \
    -Cllvm-args=-sanitizer-coverage-trace-compares \
    --cfg fuzzing
