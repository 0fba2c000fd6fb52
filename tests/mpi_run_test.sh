#!/usr/bin/env bash
# One simulation over MPI ranks (docs/scaling.md): an elastic cavity (pressure on its wall, in-situ
# stress, gravity, a fixed face and a moving one; 60,039 tets, 11,748 nodes: 23 node blocks) run
# alone and with mpiexec on 2, 3 and 4 ranks (oversubscribed) gives the same history, byte for byte,
# and the same snapshot positions and velocities, bit for bit; a run on 2 ranks killed mid-run and
# resumed on 3 ends with the history of the run never stopped. A breakable bar pulled apart
# (tests/breakable_bar.json: crack elements, 2,600 breaks, contact) gives the same history and
# fracture events, byte for byte, on 1, 2 and 3 ranks. The coarse seed case to 1 ms (the fluid
# injected, its first 28 breaks) gives the same history and events on 1, 2 and 4 ranks, and killed
# on 2 at 0.5 ms and resumed on 3; with adaptive insertion the same on 1-4 ranks, and killed on 2
# and resumed on 3.
# usage: mpi_run_test.sh FDEM_BINARY SOURCE_DIR MPIEXEC
set -u
fdem=$1 src=$2 mpiexec=$3
out=${KEEP:-$(mktemp -d)}; [ -n "${KEEP:-}" ] || trap 'rm -rf "$out"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1
fails=0
check() { local what=$1; shift; if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; fails=$((fails + 1)); fi; }
# kill_and_resume SCENE DIR SNAPSHOT LABEL: run SCENE on 2 ranks into DIR, kill every rank once
# the results list SNAPSHOT, resume on 3 ranks.
kill_and_resume() {
  setsid "$mpiexec" --oversubscribe -n 2 "$fdem" run "$1" --out "$2" --quiet --threads 1 >/dev/null 2>&1 &
  local pid=$!
  for _ in $(seq 1 600); do grep -q "snapshots/$3" "$2/results.xmf" 2>/dev/null && break; sleep 0.1; done
  kill -KILL -- -$pid 2>/dev/null
  wait $pid 2>/dev/null
  check "$4the 2-rank run was killed before its end" test ! -s "$2/summary.json"
  "$mpiexec" --oversubscribe -n 3 "$fdem" run --resume "$2" --quiet --threads 1 >/dev/null 2>"$2.resume.err"
  check "$4resumed on 3 ranks, it ends" test $? -eq 0
}
# Meshed once (each rank would mesh it again: the same mesh, but slower on oversubscribed cores).
cat >"$out/gen.json" <<EOF
{"name": "elastic_cavity",
 "geometry": {"type": "box_with_cavity", "size": [0.2, 0.2, 0.2], "cavity": {"shape": "sphere", "radius": 0.03}},
 "mesh": {"size_near": 0.004, "size_far": 0.01, "grading_end": 0.06},
 "material": {"density": 2300, "youngs_modulus": 10e9, "poissons_ratio": 0.27}, "run": {"end_time": 1e-5}}
EOF
"$fdem" mesh "$out/gen.json" --write "$out/cavity.msh" >/dev/null
for end in 4e-5 1e-4; do
  cat >"$out/elastic_$end.json" <<EOF
{"name": "elastic_cavity",
 "geometry": {"type": "msh_file", "path": "$out/cavity.msh"},
 "material": {"density": 2300, "youngs_modulus": 10e9, "poissons_ratio": 0.27, "damping_ratio": 0.2},
 "in_situ_stress": {"principal_stresses": [-1e6, -2e6, -1.5e6]},
 "boundary_conditions": [
   {"type": "pressure", "surface": "cavity", "value": {"times": [0, 2e-5], "values": [0, 3e6]}},
   {"type": "fixed", "surface": "box_zmin"},
   {"type": "velocity", "surface": "box_xmax", "component": "x", "value": {"times": [0, 1e-5], "values": [0, 0.02]}}],
 "gravity": [0, 0, -9.81],
 "run": {"end_time": $end, "history_interval": 2e-6, "output_interval": 1e-5}}
EOF
done
short=$out/elastic_4e-5.json long=$out/elastic_1e-4.json
"$fdem" run "$short" --out "$out/one" --quiet --threads 1 >/dev/null
for np in 2 3 4; do
  "$mpiexec" --oversubscribe -n $np "$fdem" run "$short" --out "$out/np$np" --quiet --threads 1 >/dev/null 2>"$out/np$np.err"
  check "$np ranks: the run ends (exit 0)" test $? -eq 0
  check "$np ranks: the history is the one-process run's, byte for byte" cmp -s "$out/one/history.csv" "$out/np$np/history.csv"
  for field in positions velocity; do
    check "$np ranks: the last snapshot's $field, bit for bit" \
      h5diff -d 0 "$out/one/results.h5" "$out/np$np/results.h5" "/snapshots/000004/$field"
  done
  check "$np ranks: the summary says so" python3 -c "import json,sys; assert json.load(open('$out/np$np/summary.json'))['ranks'] == $np"
done

# Killed on 2 ranks after a few snapshots, resumed on 3.
"$fdem" run "$long" --out "$out/long_one" --quiet --threads 1 >/dev/null
kill_and_resume "$long" "$out/killed" 000003 ""
check "the resumed history is the uninterrupted one's, byte for byte" cmp -s "$out/long_one/history.csv" "$out/killed/history.csv"
check "and so are the final positions" h5diff -d 0 "$out/long_one/results.h5" "$out/killed/results.h5" /snapshots/000010/positions

# Crack elements, their breaks and contact.
bar=$src/tests/breakable_bar.json
"$fdem" run "$bar" --out "$out/bar_one" --quiet --threads 1 >/dev/null
check "the bar breaks (over 1,000 fracture events)" test "$(wc -l <"$out/bar_one/events.csv")" -gt 1000
for np in 2 3; do # 4 ranks: test_rank_plan_np4's breakable bar
  "$mpiexec" --oversubscribe -n $np "$fdem" run "$bar" --out "$out/bar_np$np" --quiet --threads 1 >/dev/null 2>"$out/bar_np$np.err"
  check "bar, $np ranks: the run ends (exit 0)" test $? -eq 0
  for f in history events; do
    check "bar, $np ranks: $f.csv is the one-process run's, byte for byte" cmp -s "$out/bar_one/$f.csv" "$out/bar_np$np/$f.csv"
  done
  check "bar, $np ranks: the last snapshot's crack damage, bit for bit" \
    h5diff -d 0 "$out/bar_one/results.h5" "$out/bar_np$np/results.h5" /snapshots/000006/crack_damage
done

# The fluid: the coarse seed case to 1 ms.
python3 -c "
import json, sys
d = json.load(open('$src/api/examples/cavity_injection_coarse.json'))
d['run'].update(end_time=1e-3, output_interval=2.5e-4)
json.dump(d, open('$out/seed.json', 'w'))
d['breakable']['insertion'] = 'adaptive'
json.dump(d, open('$out/seed_adaptive.json', 'w'))"
"$fdem" run "$out/seed.json" --out "$out/seed_one" --quiet --threads 1 >/dev/null
check "the seed case breaks by 1 ms" test "$(wc -l <"$out/seed_one/events.csv")" -gt 10
for np in 2 4; do # 3 ranks: the resumed run below
  "$mpiexec" --oversubscribe -n $np "$fdem" run "$out/seed.json" --out "$out/seed_np$np" --quiet --threads 1 >/dev/null \
    2>"$out/seed_np$np.err"
  check "seed case, $np ranks: the run ends (exit 0)" test $? -eq 0
  for f in history events; do
    check "seed case, $np ranks: $f.csv is the one-process run's, byte for byte" \
      cmp -s "$out/seed_one/$f.csv" "$out/seed_np$np/$f.csv"
  done
  # The cut it ran on, for ParaView: every tet's and node's rank, each of the $np ranks owning tets.
  h5dump -y -w 0 -d /tet_rank -o "$out/seed_np$np.tet_rank" "$out/seed_np$np/partition.h5" >/dev/null 2>&1
  check "seed case, $np ranks: partition.h5 gives tets to all $np ranks" \
    test "$(tr -s ', ' '\n\n' <"$out/seed_np$np.tet_rank" 2>/dev/null | grep -v '^$' | sort -u | tr '\n' ' ')" = "$(seq -s ' ' 0 $((np - 1))) "
  check "seed case, $np ranks: partition.xmf names it, and the summary points to it" python3 -c "
import json
assert 'partition.h5:/node_rank' in open('$out/seed_np$np/partition.xmf').read()
assert json.load(open('$out/seed_np$np/summary.json'))['partition'] == 'partition.xmf'
assert 'partition' not in json.load(open('$out/seed_one/summary.json'))"
done
kill_and_resume "$out/seed.json" "$out/seed_killed" 000002 "seed case: "
for f in history events; do
  check "seed case: the resumed $f.csv is the uninterrupted one's, byte for byte" \
    cmp -s "$out/seed_one/$f.csv" "$out/seed_killed/$f.csv"
done

# Adaptive insertion: the faces checked by the owners of their vertices, inserted alike on every rank.
"$fdem" run "$out/seed_adaptive.json" --out "$out/adaptive_one" --quiet --threads 1 >/dev/null
check "adaptive: the seed case breaks by 1 ms" test "$(wc -l <"$out/adaptive_one/events.csv")" -gt 10
check "adaptive: faces were inserted" python3 -c "
import json; assert json.load(open('$out/adaptive_one/summary.json'))['insertion']['inserted'] > 100"
for np in 2 3 4; do
  "$mpiexec" --oversubscribe -n $np "$fdem" run "$out/seed_adaptive.json" --out "$out/adaptive_np$np" --quiet --threads 1 \
    >/dev/null 2>"$out/adaptive_np$np.err"
  check "adaptive, $np ranks: the run ends (exit 0)" test $? -eq 0
  for f in history events; do
    check "adaptive, $np ranks: $f.csv is the one-process run's, byte for byte" \
      cmp -s "$out/adaptive_one/$f.csv" "$out/adaptive_np$np/$f.csv"
  done
done
kill_and_resume "$out/seed_adaptive.json" "$out/adaptive_killed" 000002 "adaptive: "
for f in history events; do
  check "adaptive: the resumed $f.csv is the uninterrupted one's, byte for byte" \
    cmp -s "$out/adaptive_one/$f.csv" "$out/adaptive_killed/$f.csv"
done

# fdem bench over ranks: one row per thread count, its ranks column, no gather split (a process's alone).
"$mpiexec" --oversubscribe -n 2 "$fdem" bench "$short" --steps 4 --rounds 2 --threads 1 --insertion initial \
  >"$out/bench.txt" 2>"$out/bench.err"
check "bench on 2 ranks ends (exit 0)" test $? -eq 0
check "bench on 2 ranks: one row from rank 0, ranks 2" python3 -c "
import json
t = open('$out/bench.txt').read()
lines = t.splitlines()
assert lines[0].endswith(',insertion,ranks') and lines[1].endswith(',initial,2') and lines[2] == '{', t[:400]
r = json.loads(t[t.index('{'):])['rows']
assert len(r) == 1 and r[0]['ranks'] == 2 and r[0]['step_ms'] > 0 and 'node_phase_split' not in r[0], r
"
echo "mpi_run_test: $fails failed"
test $fails -eq 0
