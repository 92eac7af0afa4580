#!/bin/bash
# Time and peak memory of the whole commands `check`, `sweep --t-max 50` and
# `report --t-max 50` on the paper's system simulated at 10³ … 10⁶ samples (exact data and
# output noise σ = 0.01), one run each, as a Markdown table.
#   docs/scripts/long_records.sh   (after cargo build --release -p ddgame-cli; needs GNU time)
#   SAMPLES="1000 10000" NOISE="0" docs/scripts/long_records.sh
set -u
B=${DDGAME:-./target/release/ddgame}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
echo "| samples | noise | command | time (s) | peak RSS (MB) |"
echo "| --- | --- | --- | --- | --- |"
for n in ${SAMPLES:-1000 10000 100000 1000000}; do
  for sigma in ${NOISE:-0 0.01}; do
    $B simulate testdata/paper/problem.json --lengths "$n" --output-noise "$sigma" -o "$tmp/p.json"
    for cmd in "check" "sweep --t-max 50" "report --t-max 50 --out-dir $tmp/out"; do
      if /usr/bin/time -f "%e %M" -o "$tmp/time" $B $cmd "$tmp/p.json" > /dev/null 2> "$tmp/err"; then
        read -r secs kb < "$tmp/time"
        echo "| $n | $sigma | \`${cmd%% --out-dir*}\` | $secs | $((kb / 1024)) |"
      else
        echo "| $n | $sigma | \`${cmd%% --out-dir*}\` | failed: $(head -c 120 "$tmp/err") | |"
      fi
    done
  done
done
