#!/usr/bin/env bash
# Regenerate the bundled recordings in data/ (byte-identical for the same
# spacearm version: the simulator is deterministic). tests/suite/bundled_data.rs
# runs the same `simulate` lines and compares the bytes.
#
#   data/1dof, data/2dof, data/thruster   10 runs each, with the effects the
#                                         thesis suspected (params/effects/thesis-suspected.toml)
#   data/clean/{1dof,2dof,thruster}       the same maneuvers and sensor noise, no effect
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/spacearm

# spacearm never replaces a folder of recordings, so the old data is removed
# here, by this script, before the runs are written again.
rm -rf data/1dof data/2dof data/thruster data/clean
mkdir -p data/clean

"$bin" simulate --experiment 1dof --runs 10 --seed 101 --effects params/effects/thesis-suspected.toml --out data/1dof --quiet
"$bin" simulate --experiment 2dof --runs 10 --seed 201 --effects params/effects/thesis-suspected.toml --out data/2dof --quiet
"$bin" simulate --experiment thruster --runs 10 --seed 301 --effects params/effects/thesis-suspected.toml --out data/thruster --quiet
"$bin" simulate --experiment 1dof --runs 10 --seed 101 --out data/clean/1dof --quiet
"$bin" simulate --experiment 2dof --runs 10 --seed 201 --out data/clean/2dof --quiet
"$bin" simulate --experiment thruster --runs 10 --seed 301 --out data/clean/thruster --quiet
echo "data/ regenerated"
