#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine: installs what is missing,
# builds, starts the fdemd daemon (default data folder ~/.local/share/fdemd,
# http://127.0.0.1:8080), submits the shipped coarse seed case, follows its
# progress stream to the end and prints the summary. The daemon keeps running
# for the dashboard and further jobs; the last lines say how to stop it.
#   FDEMD_LISTEN, FDEMD_DATA_DIR   override the address and the data folder
#   FDEM_DEMO_EXAMPLE              another shipped example (api/examples/NAME.json)
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
./deploy/build.sh build

listen=${FDEMD_LISTEN:-127.0.0.1:8080}
data=${FDEMD_DATA_DIR:-$HOME/.local/share/fdemd}
example=${FDEM_DEMO_EXAMPLE:-cavity_injection_coarse}
url="http://$listen"

if curl -sf "$url/api/v1/health" >/dev/null 2>&1; then
  echo "== fdemd already serving at $url"
else
  mkdir -p "$data"
  echo "== starting fdemd at $url (data: $data, log: $data/fdemd.log)"
  nohup ./build/bin/fdemd --listen "$listen" --data-dir "$data" >>"$data/fdemd.log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do
    curl -sf "$url/api/v1/health" >/dev/null 2>&1 && break
    kill -0 "$pid" 2>/dev/null || { echo "fdemd did not start:"; tail -5 "$data/fdemd.log"; exit 1; }
    sleep 0.1
  done
fi
curl -sf "$url/api/v1/health"; echo

echo "== submitting api/examples/$example.json"
job=$(curl -sf "$url/api/v1/examples/$example" |
      curl -sf -X POST -H 'Content-Type: application/json' --data-binary @- "$url/api/v1/jobs" |
      python3 -c 'import json,sys; print(json.load(sys.stdin)["jobID"])')
echo "job $job: $url/api/v1/jobs/$job  (in a browser: $url/jobs/$job)"

echo "== progress ($url/api/v1/jobs/$job/stream)"
curl -sN "$url/api/v1/jobs/$job/stream" | python3 -u -c '
import json, sys
event, shown = None, -1
for line in sys.stdin:
    line = line.rstrip("\n")
    if line.startswith("event: "):
        event = line[7:]
    elif line.startswith("data: "):
        d = json.loads(line[6:])
        if event == "progress" and d["progress"] // 5 != shown:  # a line per 5 %
            shown = d["progress"] // 5
            f = d["fdem"]
            eta = f.get("eta_seconds")
            print("  %3d%%  t = %.3f ms  p = %.3f MPa  broken %4d  eta %s s" % (d["progress"], 1e3 * f["time"],
                  1e-6 * f.get("pressure", 0), sum(f["broken"].values()), "%.0f" % eta if eta is not None else "?"))
        elif event in ("status", "done"):
            print("  %s: %s" % (d["status"], d.get("message", "")))
'

echo "== results ($url/api/v1/jobs/$job/results)"
curl -sf "$url/api/v1/jobs/$job/results" | python3 -c '
import json, sys
r = json.load(sys.stdin)
s = r["summary"]
print("status %s: %d steps, %.1f s wall" % (s["status"], s["steps"], s["wall_time"]))
if s.get("breakdown_pressure") is not None:
    print("breakdown pressure %.3f MPa at %.3f ms; final pressure %.3f MPa" % (1e-6 * s["breakdown_pressure"],
          1e3 * s["breakdown_time"], 1e-6 * s["final_pressure"]))
print("broken crack elements:", s["broken"], "; energy balance error %.1e" % s["energy_balance_error"])
for a in r["artifacts"]:
    print("  %-13s %9d bytes  %s" % (a["name"], a["size"], a["href"]))
'
echo "files: $data/jobs/$job/ (open results.xmf in ParaView)"
echo "dashboard: $url/    stop the daemon: kill \$(pgrep -f 'fdemd --listen $listen')"
