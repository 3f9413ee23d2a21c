#!/usr/bin/env bash
# Every test: installs what it needs (OpenBLAS, the sitl/.venv Python
# environment with pymavlink), checks the formatting, then the Rust suite
# (the library's unit tests, the one integration-test binary tests/it that
# drives the built binary and the fake autopilot, and the benches' smoke
# runs), schemathesis against `serve`'s OpenAPI document, and the fake
# autopilot's own pytest suite, and a 20-second fuzz run of every fuzz target.
#
# `cargo clippy --all-targets -- -D warnings` is not run here: it needs its
# own (check-mode) build of every dependency, which took longer than the
# whole test run on this 2-core machine. Run it before committing.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-deps.sh
sitl/setup.sh
export OPENBLAS_NUM_THREADS=1
cargo fmt --all -- --check
# --tests: the library's unit tests and tests/it (the binary has none);
# --benches: the benches built in the test profile and run without --bench
# (a smoke run each), sharing the tests' build.
cargo test --tests --benches
# schemathesis against the service's OpenAPI document (its own virtualenv in
# target/; ~35 s to install on a fresh machine, ~12 s to run).
scripts/api-check.sh
sitl/.venv/bin/python -m pytest sitl -q
# Fuzzing (issue 18): every target of fuzz/ for FUZZ_SECONDS (default 20)
# each, two at a time, on the committed corpus; the instrumented build
# reuses the dependencies above (about two minutes). FUZZ_SECONDS=0 skips it
# (the committed corpus was replayed above by tests/it/fuzz_corpus.rs).
if [ "${FUZZ_SECONDS:-20}" != 0 ]; then
    scripts/fuzz.sh "${FUZZ_SECONDS:-20}"
fi
