#!/usr/bin/env bash
# Plans every bundled scenario (except the scale benchmarks) with every scheme
# and prints the README's table of average power and gap to the lower bound
# (markdown). Usage: scripts/gap-table.sh [OUT_DIR]   (default: out/gaps)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/gaps}"
export OPENBLAS_NUM_THREADS=1
cargo build -q --release
bin=target/release/isac-planner
echo "| scenario | bound W | proposed | baseline1 | baseline2 | best |"
echo "|---|---|---|---|---|---|"
for sc in missions/*.toml; do
  name=$(basename "$sc" .toml)
  case "$name" in scale-*) continue ;; esac
  dir="$out/$name"
  mkdir -p "$dir"
  "$bin" -q plan "$sc" --out "$dir" --scheme all || true
  "$bin" -q plan "$sc" --out "$dir/best" --scheme best || true
  row="| $name |"
  bound=""
  for f in "$dir/plan-proposed.json" "$dir/plan-baseline1.json" "$dir/plan-baseline2.json" "$dir/best/plan.json"; do
    if [ -f "$f" ]; then
      cell=$(python3 -c "import json,sys; p=json.load(open(sys.argv[1])); print(f\"{p['average_power_w']:.3f} W ({100*p['gap_to_bound']:.2f} %)\")" "$f")
      bound=$(python3 -c "import json,sys; print(f\"{json.load(open(sys.argv[1]))['lower_bound_w']:.3f}\")" "$f")
    else
      cell="no plan"
    fi
    row="$row $cell |"
  done
  echo "| $name | $bound |${row#*|*|}"
done
