#!/usr/bin/env bash
# docs/tutorial.md cannot go stale: runs its ```sh blocks, in order, in one
# bash with `set -euo pipefail` (```text blocks are skipped: ParaView,
# systemd, docker), against the build tree's programs, a temporary data
# folder and a free port, then checks what the tour should have produced.
# usage: tutorial_test.sh FDEMD FDEM SOURCE_DIR
set -euo pipefail
fdemd=$(realpath "$1") fdem=$(realpath "$2") src=$(realpath "$3")
doc=$src/docs/tutorial.md
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

script=$tmp/tutorial.sh
{
  echo 'set -euo pipefail'
  # Whatever happens, no daemon is left behind.
  echo 'trap '\''[ -z "${FDEMD_PID:-}" ] || kill "$FDEMD_PID" 2>/dev/null || true'\'' EXIT'
  awk -v doc="docs/tutorial.md" '
    /^```sh[ \t]*$/ { inside = 1; n++; printf "echo \"== block %d (%s:%d)\"\n", n, doc, NR; next }
    inside && /^```[ \t]*$/ { inside = 0; next }
    inside { print }
    END { if (inside) { print "unterminated ```sh block" > "/dev/stderr"; exit 1 } }' "$doc"
  # The checks, in the same shell: they see the tutorial's variables.
  cat <<'EOF'
echo "== checks"
fail() { echo "tutorial_test: FAILED: $*" >&2; exit 1; }
[ -n "${JOB:-}" ] && [ -n "${JOB2:-}" ] || fail "the tutorial did not set JOB and JOB2"
# The stream ended with a done event saying successful.
python3 - "$DL/stream.txt" <<'PY' || fail "the stream did not end with done: successful"
import json, sys
events = []
event = None
for line in open(sys.argv[1]):
    line = line.rstrip("\n")
    if line.startswith("event: "):
        event = line[7:]
    elif line.startswith("data: "):
        events.append((event, json.loads(line[6:])))
assert events, "no events"
kinds = [e for e, _ in events]
assert kinds[-1] == "done" and kinds.count("done") == 1, kinds[-5:]
assert events[-1][1]["status"] == "successful", events[-1]
assert "progress" in kinds and "fracture" in kinds, set(kinds)
print("stream: %d events, last done: successful" % len(events))
PY
# The results list said successful, and every downloaded file matches its sha256 and size there.
python3 - "$DL" <<'PY' || fail "results list or downloads"
import hashlib, json, os, sys
dl = sys.argv[1]
r = json.load(open(dl + "/results.json"))
assert r["status"] == "successful", r["status"]
assert r["summary"]["status"] == "successful", r["summary"]["status"]
names = {a["name"]: a for a in r["artifacts"]}
assert {"results.h5", "results.xmf", "summary.json", "history.csv", "events.csv", "scene.json"} <= set(names), names
for f in ("results.h5", "results.xmf", "summary.json"):
    data = open(os.path.join(dl, "job", f), "rb").read()
    assert hashlib.sha256(data).hexdigest() == names[f]["sha256"], f
    assert len(data) == names[f]["size"], f
print("results: successful; results.h5, results.xmf, summary.json match their sha256 and size")
PY
# The CSV history has the header and a row per history row of the JSON answer.
head -n 1 "$DL/history.csv" | grep -q 'pressure' || fail "history.csv has no header"
[ "$(wc -l <"$DL/history.csv")" -gt 10 ] || fail "history.csv is short"
# The daemon stopped cleanly; started again on the same data it has both jobs as they ended.
grep -q ' stopped' "$DATA/fdemd.log" || fail "fdemd did not log stopped"
rm -f "$DATA/fdemd.url"
"$FDEMD" --listen 127.0.0.1:0 --data-dir "$DATA" --workers 1 2>>"$DATA/fdemd.log" &
FDEMD_PID=$!
for i in $(seq 100); do [ -s "$DATA/fdemd.url" ] && break; sleep 0.1; done
URL=$(cat "$DATA/fdemd.url")
[ "$(status "$JOB")" = successful ] || fail "job $JOB is $(status "$JOB") after a restart"
[ "$(status "$JOB2")" = dismissed ] || fail "job $JOB2 is $(status "$JOB2") after a restart"
kill -TERM "$FDEMD_PID"
wait "$FDEMD_PID"
FDEMD_PID=
echo "restart: $JOB successful, $JOB2 dismissed"
EOF
} >"$script"

blocks=$(grep -c '^echo "== block' "$script" || true)
[ "$blocks" -ge 10 ] || { echo "tutorial_test: only $blocks sh blocks found in $doc" >&2; exit 1; }
echo "tutorial_test: $blocks sh blocks from docs/tutorial.md"

cd "$src"
if ! FDEMD=$fdemd FDEM=$fdem DATA=$tmp/data DL=$tmp/files PORT=0 bash "$script"; then
  echo "---- fdemd log (last 30 lines)"
  tail -n 30 "$tmp/data/fdemd.log" 2>/dev/null || true
  echo "tutorial_test: FAILED" >&2
  exit 1
fi
echo "tutorial_test: ok"
