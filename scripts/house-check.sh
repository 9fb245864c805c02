#!/bin/sh
# The house check of issue 22: files over 800 lines, functions over 150 lines,
# import cycles between modules (top-level and inside each module).
# Usage: scripts/house-check.sh [src-dir]
cd "$(dirname "$0")/.." && exec python3 scripts/house_check.py "${1:-src}"
