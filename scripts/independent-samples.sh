#!/usr/bin/env bash
# Diagnose every folder of the two independent simulators' sets
# (../shared/samples and ../shared/samples2) blind and score it against its
# truth.json (tests/independent_samples.rs); the table is written to
# target/independent-samples.md.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/independent-samples.md
rm -f "$out"
INDEPENDENT_SAMPLES_OUT="$PWD/$out" cargo test --release --quiet --test independent_samples -- --ignored --exact independent_samples --nocapture >/dev/null
test -s "$out"
cat "$out"
