#!/bin/sh
# Before/after comparison of two builds of the `kernels` example, run alternately:
#   benches/ab.sh OLD_BINARY NEW_BINARY ROUNDS CASE...
# prints, per case, the fastest time of each binary over ROUNDS alternating runs and new/old.
set -eu
old=$1; new=$2; rounds=$3; shift 3
for case in "$@"; do
  o=inf; n=inf
  i=0
  while [ "$i" -lt "$rounds" ]; do
    to=$("$old" --rounds 2 "$case" | awk '{print $2}')
    tn=$("$new" --rounds 2 "$case" | awk '{print $2}')
    o=$(awk -v a="$o" -v b="$to" 'BEGIN{ if (a=="inf" || b+0 < a+0) print b; else print a }')
    n=$(awk -v a="$n" -v b="$tn" 'BEGIN{ if (a=="inf" || b+0 < a+0) print b; else print a }')
    i=$((i + 1))
  done
  awk -v c="$case" -v o="$o" -v n="$n" 'BEGIN{ printf "%-18s old %.4e s  new %.4e s  new/old %.3f\n", c, o, n, n/o }'
done
