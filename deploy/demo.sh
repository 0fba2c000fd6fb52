#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine: installs what is missing,
# builds, and runs the shipped coarse seed case with the command-line tool.
# (When the fdemd daemon lands, this starts it with a default data directory
# and submits the example instead.)
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
./deploy/build.sh build
scene=api/examples/cavity_injection_coarse.json
out=${FDEM_DEMO_OUT:-out/demo}
echo "== fdem mesh $scene"
./build/bin/fdem mesh "$scene"
echo "== fdem run $scene --out $out"
./build/bin/fdem run "$scene" --out "$out"
echo "== results: $out/history.csv, $out/summary.json"
