#!/usr/bin/env bash
# Where the test suite's time goes: build every test binary once, then run
# each alone and print its wall time, slowest first.
#   scripts/time-tests.sh [OUT]   (OUT: the table, default target/test-times.txt)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/test-times.txt}"
bins=$(mktemp)
start=$(date +%s)
cargo test --no-run --message-format=json 2>/dev/null | python3 -c '
import sys, json
for l in sys.stdin:
    try:
        m = json.loads(l)
    except ValueError:
        continue
    if m.get("reason") == "compiler-artifact" and m.get("executable") and m["profile"]["test"]:
        print(m["target"]["name"], m["executable"])
' > "$bins"
echo "build: $(( $(date +%s) - start )) s"
: > "$out.tmp"
while read -r name exe; do
  s=$(date +%s.%N)
  rc=0
  "$exe" -q > /dev/null 2>&1 || rc=$?
  e=$(date +%s.%N)
  printf "%8.1f s  %-28s rc=%s\n" "$(echo "$e - $s" | bc)" "$name" "$rc" >> "$out.tmp"
done < "$bins"
sort -rn "$out.tmp" > "$out"
rm -f "$out.tmp" "$bins"
cat "$out"
echo "total: $(( $(date +%s) - start )) s"
