// Several jobs side by side (/compare?jobs=ID,ID,...): their pressure
// curves overlaid, their breakdown and broken counts, and the scene
// parameters in which they differ (the scenes flattened to JSON pointers).
/* global uPlot */
import { api } from "./api.js";
import { h, fmt, badge, brokenTotal, link } from "./dom.js";
import { flatten } from "./json_locate.js";
import { color } from "./plots.js";

export function mount(root, list) {
  const ids = [...new Set(list.split(",").filter(s => /^[0-9a-f-]{36}$/.test(s)))];
  const plotBox = h("div", { id: "plot-compare", class: "plot" });
  const table = h("div", { id: "compare-jobs" }), diff = h("div", { id: "compare-diff" });
  root.append(h("section", {}, h("h2", {}, `Comparing ${ids.length} jobs`),
    ids.length < 2 ? h("p", { class: "muted" }, "Choose two or more jobs on the Jobs page (the boxes in the first column).") : null,
    table, plotBox), h("section", {}, h("h3", {}, "Scene parameters that differ"), diff));
  let plot = null, stopped = false, timer = null;

  // Read again every 5 s while any of the jobs runs.
  async function load() {
    const jobs = await Promise.all(ids.map(async id => {
      const base = `/api/v1/jobs/${id}`;
      try {
        const [job, scene] = await Promise.all([api(base), api(base + "/scene")]);
        const hist = { time: [], pressure: [] };
        for (let after = -1; ;) { // in pages (GET /history: limit and after)
          const page = await api(`${base}/history?limit=20000&after=${after}`);
          hist.time.push(...page.data.time); hist.pressure.push(...page.data.pressure);
          if (page.count < 20000) break;
          after = page.data.idx.at(-1);
        }
        return { id, job, hist, scene };
      } catch (e) { return { id, error: e.message }; }
    }));
    if (stopped) return;
    const ok = jobs.filter(j => !j.error);
    table.replaceChildren(h("table", {}, h("thead", {}, h("tr", {}, ...["", "job", "scene", "status", "breakdown", "at", "broken", "pressure (latest)"].map(t => h("th", {}, t)))),
      h("tbody", {}, ...jobs.map((j, k) => j.error
        ? h("tr", {}, h("td", {}), h("td", { class: "mono" }, j.id.slice(0, 8)), h("td", { colspan: 6, class: "error" }, j.error))
        : h("tr", { "data-job": j.id }, h("td", {}, h("i", { class: "swatch", style: `background:${color(ok.indexOf(j))}` })),
            h("td", { class: "mono" }, link("/jobs/" + j.id, j.id.slice(0, 8))), h("td", {}, j.job.fdem.scene), h("td", {}, badge(j.job.status)),
            h("td", {}, fmt.mpa(j.job.fdem.breakdown_pressure)), h("td", {}, fmt.ms(j.job.fdem.breakdown_time)), h("td", {}, String(brokenTotal(j.job.fdem))),
            h("td", {}, fmt.mpa(j.job.fdem.pressure)))))));
    if (plot) { plot.destroy(); plot = null; }
    if (ok.length) {
      const aligned = uPlot.join(ok.map(j => [j.hist.time.map(t => t * 1e3), j.hist.pressure.map(p => (p == null ? null : p / 1e6))]));
      plot = new uPlot({ title: "Cavity pressure", width: Math.max(320, plotBox.clientWidth || 640), height: 300, scales: { x: { time: false } },
        axes: [{ label: "time (ms)" }, { label: "pressure (MPa)", size: 60 }],
        series: [{ label: "time (ms)" }, ...ok.map((j, k) => ({ label: `${j.id.slice(0, 8)} ${j.job.fdem.scene}`, stroke: color(k), width: 1.5, spanGaps: true, points: { show: false } }))] },
        aligned, plotBox);
      plotBox.dataset.series = ok.length;
    }
    const flat = ok.map(j => flatten(j.scene));
    const pointers = [...new Set(flat.flatMap(f => [...f.keys()]))].filter(p => p !== "/description").sort();
    const differing = pointers.filter(p => new Set(flat.map(f => JSON.stringify(f.get(p)))).size > 1);
    diff.replaceChildren(differing.length
      ? h("table", { id: "diff-table" }, h("thead", {}, h("tr", {}, h("th", {}, "parameter"), ...ok.map(j => h("th", { class: "mono" }, j.id.slice(0, 8))))),
          h("tbody", {}, ...differing.map(p => h("tr", { "data-pointer": p }, h("td", {}, h("code", {}, p)), ...flat.map(f => h("td", {}, f.has(p) ? String(f.get(p)) : "(default)"))))))
      : h("p", { class: "muted" }, ok.length > 1 ? "The scenes are the same." : ""));
    if (!stopped && ok.some(j => j.job.status === "accepted" || j.job.status === "running")) timer = setTimeout(load, 5000);
  }
  load();
  return () => { stopped = true; clearTimeout(timer); if (plot) plot.destroy(); };
}
