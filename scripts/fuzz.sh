#!/usr/bin/env bash
# Coverage-guided fuzzing of spacearm's input parsers (cargo-fuzz/libFuzzer):
# the run reader, the column-map parser, the vehicle-params parser and the
# effects parser, one target after another, one process each (a 2-core
# machine: no -jobs/-workers), then the corpus sizes.
#
#   scripts/fuzz.sh [SECONDS] [TARGET...]     # default 600 s each, all four
#
# Needs a nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# Each target starts from fuzz/seeds/<target> (committed) and keeps what it
# finds in fuzz/corpus/<target> (not committed); crashes land in
# fuzz/artifacts/<target>, the libFuzzer log in fuzz/logs/<target>.log.
# fuzz/dicts/<target>.dict, where there is one, is passed as -dict (the
# format's keys and names, and edge numbers) unless FUZZ_NO_DICT=1. A
# second run goes on from the corpus the first one left; delete
# fuzz/corpus to start from the seeds.
# A crash, timeout (10 s per input) or allocation over 2 GiB fails the
# target; the others still run, and the script exits 1 at the end.
# FUZZ_NICE (default 10) is the niceness the fuzzer runs at.
set -uo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-600}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(reader columns params effects)
nice_level=${FUZZ_NICE:-10}

mkdir -p fuzz/logs
nice -n "$nice_level" cargo +nightly fuzz build || exit 1

failed=()
for t in "${targets[@]}"; do
    mkdir -p "fuzz/corpus/$t" "fuzz/artifacts/$t"
    dict=()
    [ "${FUZZ_NO_DICT:-0}" != 1 ] && [ -f "fuzz/dicts/$t.dict" ] && dict=(-dict="fuzz/dicts/$t.dict")
    echo "== $t: fuzzing for ${seconds} s"
    nice -n "$nice_level" cargo +nightly fuzz run "$t" "fuzz/corpus/$t" "fuzz/seeds/$t" -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
        -print_final_stats=1 "${dict[@]}" >"fuzz/logs/$t.log" 2>&1
    rc=$?
    [ $rc -eq 0 ] || failed+=("$t")
done

echo
printf '%-8s %6s %12s %10s %8s %8s %s\n' target rc executions exec/s files bytes "last line"
for t in "${targets[@]}"; do
    log="fuzz/logs/$t.log"
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
    files=$(find "fuzz/corpus/$t" -type f | wc -l)
    bytes=$(du -sb "fuzz/corpus/$t" | cut -f1)
    last=$(grep -E '^#[0-9]+' "$log" | tail -1 | tr -s '\t ' ' ')
    rc=ok
    for f in "${failed[@]}"; do [ "$f" = "$t" ] && rc=FAILED; done
    printf '%-8s %6s %12s %10s %8s %8s %s\n' "$t" "$rc" "${execs:-?}" "${rate:-?}" "$files" "$bytes" "$last"
done

if [ ${#failed[@]} -gt 0 ]; then
    echo "failed: ${failed[*]} (inputs in fuzz/artifacts/<target>, logs in fuzz/logs)" >&2
    exit 1
fi
