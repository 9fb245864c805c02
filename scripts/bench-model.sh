#!/usr/bin/env bash
# The batched model beside the C++ anchor, in one window (issue 23): builds
# the anchor as ../shared/anchors/README.md says (strict and AVX-512), then
# alternates it with examples/batch_forward.rs (the same job, timed the
# anchor's way: 10⁶ N = 2 states, 7 inputs to 3 outputs, 7 repetitions,
# median and minimum; and the thread's CPU time) ROUNDS times (default 3).
# The machine is shared: only ratios measured side by side mean anything,
# so report the load (`uptime`, printed before and after) with them. Where
# `perf` runs, each round also gives both batches' CPU time per sample
# (cpu-clock samples in the batch functions, libmvec's sin and cos counted
# with the anchor's: 22 calls of 10⁶ states each), which leaves out the time
# spent waiting for a core. The criterion bench of the same job is
# `cargo bench --bench model`.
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
cargo build --release --quiet --example batch_forward
uptime
cpu_ns() { # perf data, symbol pattern: CPU ns per sample over 22e6 samples
    perf report -i "$1" --no-children --sort symbol --stdio -F period,symbol 2>/dev/null |
        grep -E "$2" | awk '{s += $1} END {printf "%.2f", s / 22e6}'
}
for round in $(seq "${ROUNDS:-3}"); do
    echo "== round $round"
    "$tmp/closed_form_strict" 1000000 7 | grep batch | sed 's/^/strict C++ /'
    "$tmp/closed_form_avx512" 1000000 7 | grep batch | sed 's/^/AVX-512 C++/'
    target/release/examples/batch_forward 1000000 7 | grep -v '^batched'
    if command -v perf >/dev/null; then
        perf record -q -e cpu-clock -F 20000 -o "$tmp/a.data" "$tmp/closed_form_avx512" 1000000 21 >/dev/null 2>&1
        perf record -q -e cpu-clock -F 20000 -o "$tmp/b.data" target/release/examples/batch_forward 1000000 21 >/dev/null 2>&1
        echo "CPU time per sample (perf): AVX-512 C++ $(cpu_ns "$tmp/a.data" '\] (batch|_ZGVeN8v_(sin|cos)[^ ]*) ') ns," \
            "batched model AVX-512 $(cpu_ns "$tmp/b.data" 'dispatch::avx512 ') ns"
    fi
done
uptime
