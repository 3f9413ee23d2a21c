#!/usr/bin/env bash
# Every test: installs what it needs (OpenBLAS, the sitl/.venv Python
# environment with pymavlink), checks the formatting, then the Rust suite
# (the library's unit tests, the one integration-test binary tests/it that
# drives the built binary and the fake autopilot, and the benches' smoke
# runs), schemathesis against `serve`'s OpenAPI document, and the fake
# autopilot's own pytest suite, and the page's browser tests.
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
# The page in Debian's chromium (playwright-core from web/'s lock file):
# paper-fig3 planned, uploaded and flown on the page, a target dragged and
# replanned (~1 min with the install of chromium and npm ci; README, "The page").
scripts/browser-test.sh
# The fuzz targets' checks already ran above on the committed corpus
# (tests/it/fuzz_corpus.rs). Fuzzing itself needs cargo-fuzz and a second,
# instrumented build of every dependency, far more than this script's
# 15-minute budget on a fresh 2-core machine (README, "Fuzzing"): opt in
# with FUZZ_SECONDS=20 scripts/test.sh.
if [ -n "${FUZZ_SECONDS:-}" ]; then
    scripts/fuzz.sh "$FUZZ_SECONDS"
fi
