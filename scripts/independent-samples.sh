#!/usr/bin/env bash
# Diagnose every folder of the two independent simulators' sets
# (../shared/samples and ../shared/samples2, or SPACEARM_SHARED/samples*)
# blind and score it against its truth.json (tests/suite/independent_samples.rs,
# which also runs in the default suite); the per-folder table is written to
# target/independent-samples.md and printed, also when the test fails.
set -euo pipefail
cd "$(dirname "$0")/.."
out=target/independent-samples.md
rm -f "$out"
status=0
SPACEARM_REQUIRE_SHARED=1 INDEPENDENT_SAMPLES_OUT="$PWD/$out" cargo test --release --quiet --test suite -- --exact independent_samples::every_independent_folder_is_diagnosed_right >/dev/null 2>target/independent-samples.err || status=$?
if [ -s "$out" ]; then cat "$out"; else cat target/independent-samples.err >&2; fi
exit "$status"
