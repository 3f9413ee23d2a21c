#!/usr/bin/env bash
# Every test: installs what it needs (OpenBLAS, the sitl/.venv Python
# environment with pymavlink), then the Rust suite (unit + integration tests
# that drive the built binary and the fake autopilot) and the fake
# autopilot's own pytest suite.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-deps.sh
sitl/setup.sh
export OPENBLAS_NUM_THREADS=1
cargo fmt --all -- --check
cargo test --all-targets
sitl/.venv/bin/python -m pytest sitl -q
