#!/usr/bin/env bash
# Checkpoint and restart: a run killed with SIGKILL and resumed with
# `fdem run --resume` ends with the same bits as one never stopped: the same
# history.csv and events.csv bytes, the same summary figures, the same
# results.h5 data (h5diff).
# usage: resume_test.sh FDEM_BINARY SOURCE_DIR [EXTRA_SCENE_JSON [KILL_AFTER_SNAPSHOT]]
# EXTRA_SCENE_JSON is merged into the scene, objects key by key (say, '{"damping": {"viscous_inertia":
# "minimal"}}'); the run is killed once snapshot KILL_AFTER_SNAPSHOT (default 3, 0.6 ms) is written.
set -u
fdem=$1 src=$2 extra=${3:-"{}"} kill_at=$(printf "%06d" "${4:-3}")
tmp=$(mktemp -d) && trap 'rm -rf "$tmp"' EXIT
python3 - "$src/api/examples/cavity_injection_coarse.json" "$tmp/scene.json" "$extra" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["run"].update({"end_time": 2e-3, "output_interval": 2e-4})  # through breakdown, 11 checkpoints
def merge(a, b):
    for k, v in b.items():
        a[k] = merge(a.get(k, {}), v) if isinstance(v, dict) and isinstance(a.get(k), dict) else v
    return a
merge(s, json.loads(sys.argv[3]))
json.dump(s, open(sys.argv[2], "w"))
PY
fails=0
check() { local what=$1; shift; if "$@"; then echo "ok: $what"; else echo "FAILED: $what"; fails=$((fails + 1)); fi; }
"$fdem" run "$tmp/scene.json" --out "$tmp/a" --quiet >/dev/null
"$fdem" run "$tmp/scene.json" --out "$tmp/b" --quiet >/dev/null 2>&1 &
pid=$!
# Kill it after a few checkpoints (polling: a busy machine may be slow).
for i in $(seq 1 240); do grep -q "snapshots/$kill_at" "$tmp/b/results.xmf" 2>/dev/null && break; sleep 0.5; done
# A second process in the folder meanwhile is refused, before it touches an output (it
# would cut the CSV files back to its checkpoint under the running one: the comparisons below).
"$fdem" run --resume "$tmp/b" --wait 0 --quiet >/dev/null 2>"$tmp/second.err"
second=$?
check "a resume of a folder in use is refused (exit 4), naming the lock" \
  bash -c "test $second = 4 && grep -q 'another fdem process is writing this folder (it holds run.lock)' '$tmp/second.err'"
kill -KILL $pid 2>/dev/null
wait $pid 2>/dev/null
check "the killed run left a checkpoint" test -s "$tmp/b/checkpoint.bin"
check "and had not finished" bash -c "! test -f '$tmp/b/summary.json'"
"$fdem" run --resume "$tmp/b" --quiet >/dev/null
check "resume finishes" test -f "$tmp/b/summary.json"
check "history.csv is the same, byte for byte" cmp "$tmp/a/history.csv" "$tmp/b/history.csv"
check "events.csv is the same, byte for byte" cmp "$tmp/a/events.csv" "$tmp/b/events.csv"
check "the summaries agree" python3 -c "
import json; a=json.load(open('$tmp/a/summary.json')); b=json.load(open('$tmp/b/summary.json'))
keys=['steps','sim_time','energy','broken','breakdown_pressure','final_pressure','final_volume','energy_balance_error_max']
bad=[k for k in keys if a.get(k)!=b.get(k)]
assert not bad, bad"
check "results.h5 holds the same data (h5diff)" h5diff -q "$tmp/a/results.h5" "$tmp/b/results.h5"
# Resumed again at its end, the run does no step and keeps the summary it ended with (its times).
cp "$tmp/b/summary.json" "$tmp/summary_before.json"
check "a run resumed at its end succeeds and keeps its summary, byte for byte" bash -c \
  "'$fdem' run --resume '$tmp/b' --quiet >/dev/null && cmp -s '$tmp/summary_before.json' '$tmp/b/summary.json' &&
   cmp -s '$tmp/a/history.csv' '$tmp/b/history.csv' && h5diff -q '$tmp/a/results.h5' '$tmp/b/results.h5'"
other_scene_refused() {
  cp "$tmp/b/checkpoint.bin" "$tmp/a/checkpoint.bin"
  sed 's/"end_time": 0.002/"end_time": 0.003/' "$tmp/a/scene.json" >"$tmp/a/s2" && mv "$tmp/a/s2" "$tmp/a/scene.json"
  ! "$fdem" run --resume "$tmp/a" --quiet >/dev/null 2>"$tmp/err" && grep -q "another scene" "$tmp/err"
}
check "a checkpoint of another scene is refused" other_scene_refused
echo "resume_test: $fails failed"
test $fails -eq 0
