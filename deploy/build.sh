#!/usr/bin/env bash
# Configures and builds one build tree. usage: deploy/build.sh [DIR] [cmake options...]
# DIR defaults to build/. Quiet when up to date.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build}
shift || true
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >"$dir.configure.log" 2>&1 ||
  { cat "$dir.configure.log"; echo "build: cmake configure failed" >&2; exit 1; }
# FDEM_BUILD_TARGET: build only these targets (space-separated; the fuzz and TSan trees need few).
# The build's own status, not grep's (grep fails when it filters every line).
status=0
cmake --build "$dir" -j "$jobs" ${FDEM_BUILD_TARGET:+--target $FDEM_BUILD_TARGET} -- --no-print-directory -s >"$dir.build.log" 2>&1 || status=$?
grep -v '^\[' "$dir.build.log" || true
test "$status" -eq 0 || { echo "build: compilation failed in $dir" >&2; exit 1; }
