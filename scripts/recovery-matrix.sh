#!/usr/bin/env bash
# Run the diagnosis's whole recovery matrix (tests/suite/recovery_matrix.rs: every
# effect of the vocabulary at the stronger magnitudes, four kinds of physics
# outside the vocabulary and clean runs, each under five model forms of the
# simulator, two seeds) and copy its table into BENCHMARKS.md between the
# recovery-matrix markers.
set -euo pipefail
cd "$(dirname "$0")/.."
table=target/recovery-matrix.md
rm -f "$table"
RECOVERY_MATRIX_OUT="$PWD/$table" cargo test --release --quiet --test suite -- --ignored --exact recovery_matrix::recovery_matrix --nocapture >/dev/null
test -s "$table"
grep -q '<!-- recovery-matrix:begin -->' BENCHMARKS.md && grep -q '<!-- recovery-matrix:end -->' BENCHMARKS.md ||
    { echo "BENCHMARKS.md has no recovery-matrix markers" >&2; exit 1; }
tmp=$(mktemp BENCHMARKS.md.XXXXXX)
awk -v table="$table" '
    /<!-- recovery-matrix:begin -->/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
    /<!-- recovery-matrix:end -->/ { skip = 0 }
    !skip { print }
' BENCHMARKS.md > "$tmp"
mv "$tmp" BENCHMARKS.md
echo "BENCHMARKS.md: recovery matrix updated from $table"
