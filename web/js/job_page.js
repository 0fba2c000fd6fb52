// One job's page (/jobs/ID): where it stands, the pressure and fluid
// volume against time (seed Figure 2b) with the breakdown marked, broken
// counts by mode, the energy terms, the cracks in 3D with a slider over the
// snapshots, the quality figures and warnings, and the result files. The
// history is read on open; while the job runs its event stream extends it.
import { api, isActive, streamUrl } from "./api.js";
import { h, fmt, badge, progressCell, brokenTotal, link } from "./dom.js";
import { Plot } from "./plots.js";
import { CrackView, MODE_COLORS } from "./crack_view.js";

const ENERGY_TERMS = ["kinetic", "strain", "external_work", "damping", "fracture", "contact"];

export function mount(root, id) {
  const base = `/api/v1/jobs/${id}`;
  const head = h("section", { id: "job-head" }), figures = h("dl", { id: "job-figures", class: "figures" });
  const plotsBox = h("div", { class: "plots" });
  const pBox = h("div", { id: "plot-pressure", class: "plot" }), bBox = h("div", { id: "plot-broken", class: "plot" });
  const eBox = h("div", { id: "plot-energy", class: "plot" });
  plotsBox.append(pBox, bBox, eBox);
  const viewBox = h("div", { id: "crack-view", class: "crack-view" });
  const slider = h("input", { type: "range", id: "snapshot-slider", min: 0, max: 0, value: 0, step: 1, "aria-label": "snapshot time" });
  const sliderLabel = h("span", { id: "snapshot-label", class: "muted" });
  const colorBy = h("select", { id: "color-by", "aria-label": "colour faces by" }, h("option", { value: "mode" }, "mode"), h("option", { value: "time" }, "time of breaking"));
  const legend = h("span", { class: "legend" }, ...Object.entries(MODE_COLORS).map(([m, c]) => h("span", {}, h("i", { style: `background:${c}` }), " " + (m === "mixed" ? "mixed" : "Mode " + m))));
  const quality = h("div", { id: "job-quality" }), files = h("div", { id: "job-files" });
  root.append(head,
    h("section", {}, h("h3", {}, "Where it stands"), figures),
    h("section", {}, h("h3", {}, "Pressure, broken elements and energy"), plotsBox),
    h("section", { id: "cracks" }, h("h3", {}, "Broken crack faces"),
      h("div", { class: "toolbar" }, h("label", {}, "colour by ", colorBy), legend,
        h("button", { type: "button", onclick: () => view.fit("cracks", true) }, "Fit cracks"),
        h("button", { type: "button", onclick: () => view.fit("model", true) }, "Fit model")),
      viewBox, h("div", { class: "toolbar" }, h("label", {}, "snapshot ", slider), sliderLabel)),
    h("section", {}, h("h3", {}, "Quality and warnings"), quality),
    h("section", {}, h("h3", {}, "Result files"), files));

  const pressure = new Plot(pBox, { title: "Cavity pressure and fluid volume", xLabel: "time (ms)", yLabel: "pressure (MPa)",
    series: [{ label: "pressure (MPa)" }, { label: "fluid volume (cm³)", scale: "V", dash: [6, 3] }], y2: { scale: "V", label: "volume (cm³)" } });
  const broken = new Plot(bBox, { title: "Broken crack elements", xLabel: "time (ms)", yLabel: "count",
    series: [{ label: "Mode I", color: MODE_COLORS.I }, { label: "Mode II", color: MODE_COLORS.II }, { label: "mixed", color: MODE_COLORS.mixed }] });
  const energy = new Plot(eBox, { title: "Energy", xLabel: "time (ms)", yLabel: "J", series: ENERGY_TERMS.map(label => ({ label })) });
  const view = new CrackView(viewBox);
  colorBy.onchange = () => view.setColorBy(colorBy.value);

  let job = null, stopped = false, source = null, outputInterval = null, lastHistoryIdx = -1, facesBusy = false, facesAgain = false;
  let snapshots = [0];
  const timers = [];

  function renderHead() {
    const f = job.fdem;
    head.replaceChildren(
      h("h2", {}, f.scene + " ", badge(job.status)),
      h("p", { class: "mono muted" }, "job " + job.jobID),
      h("div", { class: "toolbar" }, progressCell(job),
        isActive(job.status) ? h("button", { id: "cancel-job", onclick: async e => { e.target.disabled = true; await api(base, { method: "DELETE" }).catch(() => {}); refreshJob(); } }, "Cancel") : null,
        link(`/?from=${job.jobID}#submit`, "Edit and resubmit"),
        h("span", { class: "muted" }, `created ${fmt.when(job.created)} · started ${fmt.when(job.started)} · finished ${fmt.when(job.finished)}`)),
      job.message ? h("p", { class: job.status === "failed" ? "error" : "muted" }, job.message) : null);
  }
  function renderFigures() {
    const f = job.fdem, b = f.broken || {};
    const rows = [
      ["simulated time", `${fmt.ms(f.time)} of ${fmt.ms(f.end_time)}`], ["step", f.step ?? "-"],
      ["pressure", fmt.mpa(f.pressure)], ["breakdown pressure", f.breakdown_pressure != null ? `${fmt.mpa(f.breakdown_pressure)} at ${fmt.ms(f.breakdown_time)}` : "-"],
      ["first crack", f.first_crack_pressure != null ? `${fmt.mpa(f.first_crack_pressure)} at ${fmt.ms(f.first_crack_time)}` : "-"],
      ["broken", `${brokenTotal(f)} (I ${b.mode_I ?? 0}, II ${b.mode_II ?? 0}, mixed ${b.mixed ?? 0})`], ["wet crack elements", f.wet_crack_elements ?? "-"],
      ["fluid volume", f.volume != null ? (f.volume * 1e6).toFixed(4) + " cm³" : "-"],
      ["energy balance error", f.energy_balance_error != null ? f.energy_balance_error.toExponential(2) : "-"],
      ["time step", f.dt != null ? `${f.dt.toExponential(3)} s (${f.dt_limit})` : "-"],
      ["crack elements", f.insertion ? `${f.insertion.mode} insertion, ${f.insertion.crack_elements_live} exist` : "-"],
      ["wall time", fmt.duration(f.wall_seconds) + (job.status === "running" ? ` · ETA ${fmt.duration(f.eta_seconds)}` : "")]];
    figures.replaceChildren(...rows.flatMap(([k, v]) => [h("dt", {}, k), h("dd", {}, String(v))]));
    pressure.mark(f.breakdown_time != null ? f.breakdown_time * 1e3 : null, f.breakdown_pressure != null ? "breakdown " + fmt.mpa(f.breakdown_pressure) : "");
  }
  function renderQuality() {
    const q = job.fdem.quality, w = job.fdem.warnings || [];
    const flat = [];
    (function walk(o, p) { for (const [k, v] of Object.entries(o || {})) v && typeof v === "object" && !Array.isArray(v) ? walk(v, p + k + ".") : flat.push([p + k, v]); })(q, "");
    quality.replaceChildren(
      w.length ? h("ul", { class: "warnings", id: "job-warnings" }, ...w.map(t => h("li", {}, t))) : h("p", { class: "muted" }, "No warnings."),
      flat.length ? h("details", { id: "quality-figures" }, h("summary", {}, `the quality block: ${flat.length} figures (docs/results.md)`), h("table", { class: "quality" }, h("tbody", {}, ...flat.map(([k, v]) => h("tr", {}, h("th", {}, k), h("td", {}, Array.isArray(v) ? v.map(x => fmt.num(x)).join(", ") : fmt.num(v))))))) : h("p", { class: "muted" }, "Quality figures come once the model is built."));
  }
  async function refreshJob() {
    try { job = await api(base); } catch (e) { head.replaceChildren(h("h2", {}, "Job " + id), h("p", { class: "error" }, e.message)); return; }
    if (stopped) return;
    renderHead(); renderFigures(); renderQuality();
    if (!isActive(job.status)) showFiles();
    updateSnapshots(job.fdem.time, !isActive(job.status));
  }
  async function showFiles() {
    try {
      const r = await api(base + "/results");
      files.replaceChildren(h("table", { id: "files" }, h("tbody", {}, ...r.artifacts.map(a => h("tr", {},
        h("td", {}, h("a", { href: a.href, download: a.name }, a.name)), h("td", {}, fmt.bytes(a.size)), h("td", { class: "mono muted" }, a.sha256.slice(0, 16) + "…"))))));
    } catch (e) { files.replaceChildren(h("p", { class: "muted" }, "The files come when the job ends.")); }
  }

  // The history: everything on open, then (while running) what is new,
  // in pages of HISTORY_PAGE rows after the last row read.
  const HISTORY_PAGE = 20000;
  async function readHistory() {
    for (;;) {
      let page;
      try { page = await api(`${base}/history?limit=${HISTORY_PAGE}&after=${lastHistoryIdx}`); } catch (e) { return; }
      if (stopped) return;
      const d = page.data;
      for (let k = 0; k < d.time.length; k++) {
        const t = d.time[k] * 1e3;
        if (d.pressure[k] != null) pressure.push(t, d.pressure[k] / 1e6, d.volume[k] * 1e6);
        broken.push(t, d.broken_I[k], d.broken_II[k], d.broken_mixed[k]);
        energy.push(t, ...ENERGY_TERMS.map(c => d[c][k]));
        lastHistoryIdx = d.idx[k];
      }
      if (page.count < HISTORY_PAGE) return;
    }
  }
  // Broken faces after those the view has.
  async function readFaces() {
    if (facesBusy) { facesAgain = true; return; }
    facesBusy = true;
    try {
      for (;;) {
        const f = await api(`${base}/fractures?from=${view.count}`);
        if (stopped || !f.count) break;
        view.addFaces(f);
        if (view.count >= f.total) break;
      }
      updateSlider();
    } catch (e) { /* the next snapshot asks again */ }
    facesBusy = false;
    if (facesAgain) { facesAgain = false; readFaces(); }
  }
  async function readModel() {
    for (let tries = 0; !stopped && tries < 600; tries++) {
      try {
        const g = await api(base + "/geometry");
        if (g.built) { view.setModel(g); return; }
      } catch (e) { return; }
      await new Promise(r => timers.push(setTimeout(r, 1000)));
    }
  }
  // Snapshots every run.output_interval (and at the end): the slider's stops.
  function updateSnapshots(t, ended) {
    if (!outputInterval || t == null) return;
    const n = snapshots.length;
    while (snapshots.at(-1) + outputInterval <= t * (1 + 1e-9)) snapshots.push(snapshots.at(-1) + outputInterval);
    if (ended && t > snapshots.at(-1)) snapshots.push(t);
    if (snapshots.length !== n) { updateSlider(); readFaces(); }
  }
  function updateSlider() {
    const atEnd = +slider.value >= +slider.max;
    slider.max = snapshots.length - 1;
    if (atEnd) slider.value = slider.max;
    showSnapshot();
  }
  function showSnapshot() {
    const k = +slider.value, last = k >= snapshots.length - 1;
    const t = last && isActive(job?.status) ? Infinity : snapshots[k];
    view.showUntil(last && !isActive(job?.status) ? Infinity : t);
    sliderLabel.textContent = last ? `${fmt.ms(isFinite(t) ? t : job?.fdem.time)} (latest)` : fmt.ms(t);
    slider.dataset.time = snapshots[k];
  }
  slider.oninput = showSnapshot;

  function follow() {
    source = new EventSource(streamUrl(id));
    source.addEventListener("progress", e => {
      const d = JSON.parse(e.data), f = d.fdem;
      if (f.time != null) {
        if (f.pressure != null) pressure.push(f.time * 1e3, f.pressure / 1e6, f.volume * 1e6);
        if (f.broken) broken.push(f.time * 1e3, f.broken.mode_I, f.broken.mode_II, f.broken.mixed);
      }
      if (job && f.time >= (job.fdem.time ?? 0)) {
        job.progress = d.progress; job.status = "running";
        job.fdem = { ...job.fdem, ...f };
        renderHead(); renderFigures();
        updateSnapshots(f.time, false);
      }
    });
    source.addEventListener("fracture", () => readFaces());
    source.addEventListener("status", () => refreshJob());
    source.addEventListener("done", () => { source.close(); source = null; refreshJob().then(() => { readHistory(); readFaces(); }); });
    timers.push(setInterval(readHistory, 3000));
  }

  (async () => {
    await refreshJob();
    if (!job) return;
    api(base + "/scene").then(s => { outputInterval = s.run?.output_interval || (s.run?.end_time ? s.run.end_time / 20 : null); /* the schema's default */ updateSnapshots(job.fdem.time, !isActive(job.status)); }).catch(() => {});
    await readHistory();
    readModel();
    readFaces();
    if (isActive(job.status)) follow();
  })();

  return () => {
    stopped = true;
    if (source) source.close();
    timers.forEach(t => { clearTimeout(t); clearInterval(t); });
    pressure.destroy(); broken.destroy(); energy.destroy(); view.destroy();
  };
}
