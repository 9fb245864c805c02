#!/usr/bin/env bash
# The thrust model (issue 18) fitted on two days of ../shared/spot/logs and
# checked, unchanged, on the third, run by run. The session folders are
# copied into temporary folders (the folder walker does not follow
# symlinks). Usage: scripts/thrust-days.sh [LOGS] [OUT]
set -euo pipefail
logs=${1:-../shared/spot/logs}
out=${2:-$(mktemp -d)}
bin=${SPACEARM:-target/release/spacearm}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
days=(2023_3_25 2023_3_26 2023_4_7)
for i in 0 1 2; do
  held=${days[$i]}
  fit="$tmp/fit_$held" check="$tmp/check_$held"
  mkdir -p "$fit" "$check"
  for d in "${days[@]}"; do
    if [ "$d" = "$held" ]; then dest=$check; else dest=$fit; fi
    cp -r "$logs"/ExperimentData_RED_"$d"_* "$dest"/
  done
  "$bin" diagnose "$fit" --check-on "$check" --params params/spot/red.toml \
    --columns params/columns/spot-red.toml --out "$out/held_$held" --quiet
  echo "== fitted without $held, checked on $held: $out/held_$held"
done
