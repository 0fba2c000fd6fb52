// fdem dashboard: the job table (polled), and for the selected job a live
// pressure plot fed by its event stream. No dependencies; the API is
// api/openapi.yaml. With a token, open /?token=TOKEN once (kept in localStorage).
"use strict";
const params = new URLSearchParams(location.search);
if (params.get("token")) localStorage.setItem("fdem-token", params.get("token"));
const token = localStorage.getItem("fdem-token");
const auth = token ? { Authorization: "Bearer " + token } : {};
let selected = null, source = null, series = { t: [], p: [] };

async function api(path, opts = {}) {
  const r = await fetch(path, { ...opts, headers: { ...auth, ...(opts.headers || {}) } });
  const body = r.headers.get("Content-Type")?.includes("json") ? await r.json() : await r.text();
  if (!r.ok) throw new Error(body.detail || body.title || r.status);
  return body;
}

function cell(text) { const td = document.createElement("td"); td.textContent = text; return td; }

async function refreshJobs() {
  try {
    const h = await api("/api/v1/health");
    document.getElementById("health").textContent =
      `workers ${h.workers.busy}/${h.workers.total} busy, queue ${h.queue.length}, v${h.version}`;
    const { jobs } = await api("/api/v1/jobs?limit=50");
    const body = document.querySelector("#jobs tbody");
    body.replaceChildren(...jobs.map(j => {
      const tr = document.createElement("tr");
      if (j.jobID === selected) tr.className = "selected";
      tr.append(cell(j.jobID.slice(0, 8)), cell(j.fdem.scene));
      const st = cell(""), badge = document.createElement("span");
      badge.className = "badge " + j.status; badge.textContent = j.status; st.append(badge);
      const pr = cell(""), bar = document.createElement("progress");
      bar.max = 100; bar.value = j.progress; pr.append(bar, " " + j.progress + "%");
      tr.append(st, pr, cell(j.created.replace("T", " ").slice(0, 19)), cell(j.message));
      const act = cell("");
      if (j.status === "accepted" || j.status === "running") {
        const b = document.createElement("button"); b.textContent = "Cancel";
        b.onclick = e => { e.stopPropagation(); api("/api/v1/jobs/" + j.jobID, { method: "DELETE" }).then(refreshJobs); };
        act.append(b);
      }
      tr.append(act);
      tr.onclick = () => select(j.jobID);
      return tr;
    }));
  } catch (e) {
    document.getElementById("health").textContent = "not reachable: " + e.message;
  }
}

function draw() {
  const c = document.getElementById("plot"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const { t, p } = series, L = 60, B = 30, W = c.width - L - 10, H = c.height - B - 10;
  const tmax = Math.max(1e-12, ...t), pmax = Math.max(1, ...p);
  g.strokeStyle = "#999"; g.strokeRect(L, 10, W, H);
  g.fillStyle = "#222"; g.font = "12px sans-serif";
  g.fillText((pmax / 1e6).toFixed(2) + " MPa", 2, 18); g.fillText("0", L - 12, 10 + H);
  g.fillText((tmax * 1e3).toFixed(2) + " ms", L + W - 50, c.height - 8);
  g.fillText("cavity pressure vs simulated time", L + 10, 26);
  g.strokeStyle = "#1f77b4"; g.beginPath();
  t.forEach((ti, i) => {
    const x = L + W * ti / tmax, y = 10 + H * (1 - p[i] / pmax);
    i ? g.lineTo(x, y) : g.moveTo(x, y);
  });
  g.stroke();
}

function figures(f, progress) {
  const mpa = v => v == null ? "-" : (v / 1e6).toFixed(3) + " MPa";
  const broken = f.broken ? f.broken.mode_I + f.broken.mode_II + f.broken.mixed : 0;
  document.getElementById("detail-figures").textContent =
    `${progress}%  t = ${((f.time || 0) * 1e3).toFixed(3)} ms  pressure ${mpa(f.pressure)}  ` +
    `breakdown ${mpa(f.breakdown_pressure)}  broken ${broken}  ` +
    `energy error ${f.energy_balance_error?.toExponential(1) ?? "-"}  ETA ${f.eta_seconds?.toFixed(0) ?? "-"} s`;
}

async function select(id) {
  selected = id;
  if (source) source.close();
  document.getElementById("detail").hidden = false;
  document.getElementById("detail-title").textContent = "job " + id;
  document.getElementById("artifacts").replaceChildren();
  const h = await api(`/api/v1/jobs/${id}/history?every=1`);
  series = { t: h.data.time.slice(), p: h.data.pressure.slice() };
  draw();
  const q = token ? "?access_token=" + encodeURIComponent(token) : "";
  source = new EventSource(`/api/v1/jobs/${id}/stream${q}`);
  source.addEventListener("progress", e => {
    const d = JSON.parse(e.data), f = d.fdem;
    if (f.time != null && f.pressure != null && (!series.t.length || f.time > series.t.at(-1))) {
      series.t.push(f.time); series.p.push(f.pressure); draw();
    }
    figures(f, d.progress);
  });
  source.addEventListener("done", () => { source.close(); refreshJobs(); showResults(id); });
  refreshJobs();
  showResults(id);
}

async function showResults(id) {
  try {
    const r = await api(`/api/v1/jobs/${id}/results`);
    document.getElementById("artifacts").replaceChildren(...r.artifacts.map(a => {
      const li = document.createElement("li"), link = document.createElement("a");
      link.href = a.href; link.textContent = a.name; li.append(link, ` ${a.size} bytes, sha256 ${a.sha256.slice(0, 12)}...`);
      return li;
    }));
  } catch (e) { /* not finished yet */ }
}

async function init() {
  const { examples } = await api("/api/v1/examples").catch(() => ({ examples: [] }));
  document.getElementById("example").replaceChildren(...examples.map(e => new Option(e.name, e.name)));
  document.getElementById("submit").onsubmit = async e => {
    e.preventDefault();
    const scene = await api("/api/v1/examples/" + document.getElementById("example").value);
    const job = await api("/api/v1/jobs", { method: "POST", headers: { "Content-Type": "application/json" },
                                            body: JSON.stringify(scene) });
    select(job.jobID);
  };
  refreshJobs();
  setInterval(refreshJobs, 2000);
}
init();
