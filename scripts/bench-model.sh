#!/usr/bin/env bash
# The batched model beside the C++ anchor, in one window (issue 23): builds
# the anchor as ../shared/anchors/README.md says (strict and AVX-512), then
# alternates it with `cargo bench --bench model` on the same job (10⁶ N = 2
# states, 7 inputs to 3 outputs), ROUNDS times (default 3). The machine is
# shared: only ratios measured side by side mean anything, so run it when
# `uptime` shows the load you want to report, and report it.
#
#   scripts/bench-model.sh            # ANCHORS=dir to find closed_form.cpp elsewhere
set -euo pipefail
cd "$(dirname "$0")/.."
anchors=${ANCHORS:-../shared/anchors}
[ -f "$anchors/closed_form.cpp" ] || anchors=/work/shared/anchors
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
g++ -std=c++17 -O3 -march=native -o "$tmp/closed_form_strict" "$anchors/closed_form.cpp"
g++ -std=c++17 -O3 -march=native -ffast-math -fopenmp-simd -fdisable-tree-sincos -mprefer-vector-width=512 \
    -o "$tmp/closed_form_avx512" "$anchors/closed_form.cpp" 2>/dev/null
cargo bench --bench model --no-run --quiet
uptime
for round in $(seq "${ROUNDS:-3}"); do
    echo "== round $round"
    "$tmp/closed_form_strict" 1000000 7 | grep batch | sed 's/^/strict C++ /'
    "$tmp/closed_form_avx512" 1000000 7 | grep batch | sed 's/^/AVX-512 C++/'
    cargo bench --quiet --bench model -- 'batch_forward_n2/anchor_job_1M' 2>&1 | grep -E '^batch|time:'
done
uptime
