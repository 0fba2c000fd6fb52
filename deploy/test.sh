#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine: installs what is
# missing, builds the normal tree (warnings as errors), an ASan+UBSan tree, a
# clang libFuzzer tree and a ThreadSanitizer tree of the daemon; fuzzes the
# scene loader for 30 s, runs the quick tests under ASan+UBSan, the daemon's
# tests under TSan, and every test in the normal tree but those labelled
# heavy (its summary last).
set -uo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh || exit 1
jobs=$(nproc 2>/dev/null || echo 2)
status=0

echo "== build (RelWithDebInfo, -Werror)"
./deploy/build.sh build -DFDEM_WERROR=ON || exit 1
echo "== build (ASan + UBSan)"
# Optimized: the sanitizers still see every access, and the suite stays fast.
./deploy/build.sh build-asan -DFDEM_WERROR=ON -DFDEM_SANITIZE=ON -DCMAKE_BUILD_TYPE=RelWithDebInfo || exit 1

echo "== build (clang libFuzzer target)"
# (No MPI in the fuzz and TSan trees: neither runs ranks, and Open MPI's own threads are not ours to check.)
CC=clang FDEM_BUILD_TARGET=fuzz_scene ./deploy/build.sh build-fuzz -DFDEM_FUZZ=ON -DFDEM_OPENMP=OFF -DFDEM_MPI=OFF -DFDEM_WERROR=ON || exit 1

echo "== fuzzing the scene loader for 30 s (seeds: the shipped scenes)"
corpus=$(mktemp -d)
cp api/examples/*.json tests/server/tiny_injection.json "$corpus"/
build-fuzz/tests/fuzz_scene -max_total_time=30 -max_len=16384 -timeout=10 -print_final_stats=0 "$corpus" \
  >build-fuzz/fuzz.log 2>&1 || { tail -40 build-fuzz/fuzz.log; echo "fuzz: the scene loader failed" >&2; status=1; }
grep -E "^Done" build-fuzz/fuzz.log || true
rm -rf "$corpus"

# ctest runs $jobs tests at once: one OpenMP thread each, or small steps
# spend their time at barriers of oversubscribed cores. (Tests that compare
# thread counts set their own.)
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive

echo "== tests under ASan + UBSan"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:strict_string_checks=1
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-asan --output-on-failure -j "$jobs" -LE slow || status=1
unset ASAN_OPTIONS LSAN_OPTIONS UBSAN_OPTIONS

echo "== build (ThreadSanitizer: the daemon and the CLI, OpenMP off)"
FDEM_BUILD_TARGET="fdemd fdem_cli" ./deploy/build.sh build-tsan -DFDEM_TSAN=ON -DFDEM_OPENMP=OFF -DFDEM_MPI=OFF -DFDEM_WERROR=ON || exit 1
echo "== server tests under ThreadSanitizer"
export TSAN_OPTIONS="suppressions=$PWD/tests/tsan.supp halt_on_error=0 report_signal_unsafe=0"
ctest --test-dir build-tsan --output-on-failure -j "$jobs" -R '^fdemd_(lifecycle|errors|concurrency)$' || status=1
unset TSAN_OPTIONS

echo "== tests (all but the label heavy: ctest --test-dir build -L heavy runs those)"
ctest --test-dir build --output-on-failure -j "$jobs" -LE heavy || status=1
exit $status
