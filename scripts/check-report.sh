#!/usr/bin/env bash
# Check the report in a real browser: render index.html in headless Chromium
# at 1400 px and at 600 px wide, save screenshots, and fail if an image is
# broken, the page scrolls sideways, or the findings are not on the first
# screen.
#
#   scripts/check-report.sh [PAGE] [SHOTS]
#
# PAGE defaults to out/index.html (made by `spacearm reproduce` first if it
# is missing); the screenshots go to SHOTS (default target/check-report):
# first-screen-1400.png, first-screen-600.png, full-1400.jpg, full-600.jpg.
# It prints each width's page height and where the findings start.
#
# Needs Chromium (Debian: apt-get install -y chromium; or CHROMIUM=/path)
# and Node.js with npm: playwright-core drives that Chromium and is
# installed once into a cache folder ($SPACEARM_CACHE, default
# ~/.cache/spacearm), never into the repository. Not run by CI.
set -euo pipefail
cd "$(dirname "$0")/.."
page=${1:-out/index.html}
shots=${2:-target/check-report}
if [ ! -f "$page" ]; then
    cargo run --release --quiet -- reproduce --quiet --out "$(dirname "$page")"
fi
chromium=${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}
if [ -z "$chromium" ]; then
    echo "check-report: Chromium not found; install it (Debian: apt-get install -y chromium) or set CHROMIUM" >&2
    exit 2
fi
command -v node >/dev/null || { echo "check-report: Node.js (node, npm) is needed" >&2; exit 2; }
cache=${SPACEARM_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/spacearm}/check-report
if [ ! -f "$cache/node_modules/playwright-core/package.json" ]; then
    mkdir -p "$cache"
    echo "check-report: installing playwright-core into $cache" >&2
    PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm install --prefix "$cache" --no-save --no-audit --no-fund \
        --loglevel=error playwright-core@1.66.0 >&2
fi
mkdir -p "$shots"
node scripts/check-report.cjs "$chromium" "$page" "$shots" "$cache"
