#!/bin/bash
# The must-show cells of docs/noisy-data.md over several records: for each (samples, σ) and
# seed, simulate the paper's system with output noise, run `sweep --t-max 50` with default
# options, and compare the learned T = 50 policy on the true system with the bounds.
#   SEEDS="2 3 4 5 6 7 8 9 10 11" docs/scripts/noisy_cells.sh   (after cargo build --release -p ddgame-cli)
set -u
B=${DDGAME:-./target/release/ddgame}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
for cell in "2000 1e-3 2e-7 8e-4" "2000 1e-2 3e-5 1.3e-2" "10000 1e-2 3e-6 4e-3" "10000 0.1 5e-4 4e-2" "500 1e-2 1e-4 1.2e-2"; do
  set -- $cell
  for seed in ${SEEDS:-1}; do
    $B simulate testdata/paper/system.json --lengths "$1" --seed "$seed" --range 5 \
      --initial-state=-1,-1,-1 --keep-initial-inputs --output-noise "$2" -o "$tmp/cell.json" 2>/dev/null
    if ! $B sweep "$tmp/cell.json" --t-max 50 > "$tmp/sweep.json"; then
      echo "N=$1 σ=$2 seed=$seed: sweep failed"; continue
    fi
    python3 - "$tmp/sweep.json" "$@" "$seed" <<'PY'
import json, sys
path, n, sigma, gap_bound, cost_bound, seed = sys.argv[1:]
d = json.load(open(path))
h = d["true_system"]["horizons"][49]
gap = max(h["relative_regret"])
cost = max(abs(a - b) / abs(b) for a, b in zip(h["cost"], d["known_cost"]))
ok = gap <= float(gap_bound) and cost <= float(cost_bound)
print(f"N={n} σ={sigma} seed={seed}: gap {gap:.2e} (≤ {gap_bound}) cost error {cost:.2e} (≤ {cost_bound}) {'met' if ok else 'MISSED'}")
PY
  done
done
