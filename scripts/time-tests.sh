#!/usr/bin/env bash
# Where the test suite's time goes: build every test binary once, run the
# whole suite as `cargo test` runs it (timed), then each binary's tests
# again module by module (the integration suite is one binary,
# tests/suite/, whose first path component is the file), slowest first.
#   scripts/time-tests.sh [OUT]   (OUT: the table, default target/test-times.txt)
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-target/test-times.txt}"
bins=$(mktemp)
trap 'rm -f "$bins" "$out.tmp"' EXIT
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
s=$(date +%s)
rc=0
cargo test -q > /dev/null 2>&1 || rc=$?
echo "cargo test (all binaries, as CI runs them): $(( $(date +%s) - s )) s, rc=$rc"
python3 - "$bins" "$out.tmp" <<'PY'
import subprocess, sys, time, collections
bins, out = sys.argv[1], sys.argv[2]
rows = []
for line in open(bins):
    name, exe = line.split(maxsplit=1)
    exe = exe.strip()
    listed = subprocess.run([exe, "--list", "--format", "terse"], capture_output=True, text=True).stdout
    groups = collections.OrderedDict()
    for l in listed.splitlines():
        if not l.endswith(": test"):
            continue
        test = l[: -len(": test")]
        key = test.split("::")[0] if name == "suite" else name
        groups.setdefault(key, []).append(test)
    for key, tests in groups.items():
        t = time.time()
        rc = subprocess.run([exe, "-q", "--exact", *tests], capture_output=True).returncode
        rows.append((time.time() - t, f"{name}:{key}" if name == "suite" else name, rc))
with open(out, "w") as f:
    for secs, key, rc in sorted(rows, reverse=True):
        f.write(f"{secs:8.1f} s  {key:<36} rc={rc}\n")
PY
mv "$out.tmp" "$out"
cat "$out"
echo "total: $(( $(date +%s) - start )) s"
