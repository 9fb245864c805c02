#!/usr/bin/env bash
# Speed of the thrust model (issue 18): "the whole shared set is read,
# diagnosed and checked in <= 5 s". For each day of ../shared/spot/logs held
# out, the wall time of one `spacearm diagnose FIT --check-on CHECK` (the
# other two days fitted, the held-out day checked, reports and figures
# written), best of REPEAT passes; the copying of the sessions is not timed.
# Usage: scripts/thrust-bench.sh [LOGS] [REPEAT]
set -euo pipefail
logs=${1:-../shared/spot/logs}
repeat=${2:-3}
bin=${SPACEARM:-target/release/spacearm}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
days=(2023_3_25 2023_3_26 2023_4_7)
total=0
for held in "${days[@]}"; do
  fit="$tmp/fit_$held" check="$tmp/check_$held"
  mkdir -p "$fit" "$check"
  for d in "${days[@]}"; do
    if [ "$d" = "$held" ]; then dest=$check; else dest=$fit; fi
    cp -r "$logs"/ExperimentData_RED_"$d"_* "$dest"/
  done
  best=
  for _ in $(seq "$repeat"); do
    rm -rf "$tmp/out"
    t0=$(date +%s.%N)
    "$bin" diagnose "$fit" --check-on "$check" --params params/spot/red.toml \
      --columns params/columns/spot-red.toml --out "$tmp/out" --quiet 2>/dev/null
    t1=$(date +%s.%N)
    dt=$(echo "$t1 - $t0" | bc -l)
    if [ -z "$best" ] || (( $(echo "$dt < $best" | bc -l) )); then best=$dt; fi
  done
  printf 'held out %-10s fit + check: %.2f s (best of %s)\n' "$held" "$best" "$repeat"
  total=$(echo "$total + $best" | bc -l)
done
printf 'all three splits: %.2f s\n' "$total"
