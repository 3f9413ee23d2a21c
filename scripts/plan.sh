#!/usr/bin/env bash
# The main job: plan a scenario (default: the bundled paper-fig3) into a directory.
#   scripts/plan.sh [SCENARIO.toml] [OUT_DIR] [extra isac-planner plan flags...]
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/ensure-deps.sh
scenario="${1:-missions/paper-fig3.toml}"
out="${2:-out}"
shift $(( $# > 2 ? 2 : $# ))
cargo run --release --quiet -- plan "$scenario" --out "$out" "$@"
cargo run --release --quiet -- evaluate "$out/plan.json" "$scenario"
