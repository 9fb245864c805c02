#!/usr/bin/env bash
# Run the whole recovery matrix for recordings without torque
# (tests/suite/spot_matrix.rs: SPOT folders simulated with known truth, every class
# of issue 17 on TUNING and UNTOUCHED seeds, judged by the torque-free
# diagnosis and the thrust check) and copy its table into BENCHMARKS.md
# between the spot-matrix markers. SPOT_MATRIX_ONLY=text keeps the classes
# whose name contains text (the table then covers only those).
set -euo pipefail
cd "$(dirname "$0")/.."
table=target/spot-matrix.md
rm -f "$table"
SPOT_MATRIX_OUT="$PWD/$table" cargo test --release --quiet --test suite -- --ignored --exact spot_matrix::spot_matrix --nocapture >/dev/null
test -s "$table"
grep -q '<!-- spot-matrix:begin -->' BENCHMARKS.md && grep -q '<!-- spot-matrix:end -->' BENCHMARKS.md ||
    { echo "BENCHMARKS.md has no spot-matrix markers" >&2; exit 1; }
tmp=$(mktemp BENCHMARKS.md.XXXXXX)
awk -v table="$table" '
    /<!-- spot-matrix:begin -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
    /<!-- spot-matrix:end -->/ { skip = 0 }
    !skip { print }
' BENCHMARKS.md > "$tmp"
mv "$tmp" BENCHMARKS.md
echo "BENCHMARKS.md: SPOT matrix updated from $table"
