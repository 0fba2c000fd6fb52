// The home page: every job, live (polled), with a filter by status, cancel,
// a link to each job's page, and a selection to compare; below, the editor
// for a new job.
import { api, isActive } from "./api.js";
import { h, fmt, badge, progressCell, link, navigate } from "./dom.js";
import { sceneEditor } from "./scene_editor.js";

const STATES = ["accepted", "running", "successful", "failed", "dismissed"];

export function mount(root) {
  const chosen = new Set();
  const filter = h("select", { id: "status-filter", "aria-label": "filter by status", onchange: refresh },
    h("option", { value: "" }, "all"), ...STATES.map(s => h("option", { value: s }, s)));
  const compareBtn = h("button", { id: "compare", disabled: true, onclick: () => navigate("/compare?jobs=" + [...chosen].join(",")) }, "Compare selected");
  const tbody = h("tbody");
  const note = h("p", { class: "muted", id: "jobs-note" });
  const params = new URLSearchParams(location.search);
  const editor = sceneEditor(params.get("from"));
  root.append(
    h("section", { id: "jobs-section" },
      h("div", { class: "toolbar" }, h("h2", {}, "Jobs"), h("label", {}, "status ", filter), compareBtn),
      h("table", { id: "jobs" },
        h("thead", {}, h("tr", {}, ...["", "job", "scene", "status", "progress", "created", "started", "finished", "message", ""].map(t => h("th", {}, t)))),
        tbody),
      note),
    h("section", { id: "submit" }, h("h2", {}, "New job"), editor.element));
  if (location.hash === "#submit") document.getElementById("submit").scrollIntoView();

  function row(j) {
    const box = h("input", { type: "checkbox", "aria-label": "compare " + j.jobID, checked: chosen.has(j.jobID),
      onchange: e => { e.target.checked ? chosen.add(j.jobID) : chosen.delete(j.jobID); compareBtn.disabled = chosen.size < 2; } });
    const cancel = isActive(j.status)
      ? h("button", { class: "cancel", onclick: async e => {
          e.target.disabled = true;
          try { await api("/api/v1/jobs/" + j.jobID, { method: "DELETE" }); } catch (err) { note.textContent = "cancel: " + err.message; }
          refresh();
        } }, "Cancel")
      : null;
    return h("tr", { "data-job": j.jobID, "data-status": j.status },
      h("td", {}, box), h("td", { class: "mono" }, link("/jobs/" + j.jobID, j.jobID.slice(0, 8))), h("td", {}, j.fdem.scene),
      h("td", {}, badge(j.status)), h("td", {}, progressCell(j)), h("td", {}, fmt.when(j.created)),
      h("td", {}, fmt.when(j.started)), h("td", {}, fmt.when(j.finished)), h("td", { class: "message" }, j.message), h("td", {}, cancel));
  }

  let stopped = false;
  async function refresh() {
    try {
      const q = filter.value ? "&status=" + filter.value : "";
      const { jobs } = await api("/api/v1/jobs?limit=200" + q);
      if (stopped) return;
      tbody.replaceChildren(...jobs.map(row));
      note.textContent = jobs.length ? "" : "No jobs" + (filter.value ? " with status " + filter.value : " yet") + ".";
    } catch (e) {
      note.textContent = "The job list could not be read: " + e.message;
    }
  }
  refresh();
  const timer = setInterval(refresh, 2000);
  return () => { stopped = true; clearInterval(timer); };
}
