// Small DOM and formatting helpers shared by the pages.

// h("td", {class: "x", onclick: f}, child, "text", ...): an element.
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v == null || v === false) continue;
    if (k.startsWith("on")) el.addEventListener(k.slice(2), v);
    else if (k === "class") el.className = v;
    else if (k in el && typeof v !== "string") el[k] = v;
    else el.setAttribute(k, v === true ? "" : v);
  }
  el.append(...children.flat().filter(c => c != null && c !== false));
  return el;
}

export const fmt = {
  mpa: v => (v == null || !isFinite(v) ? "-" : (v / 1e6).toFixed(3) + " MPa"),
  ms: v => (v == null || !isFinite(v) ? "-" : (v * 1e3).toFixed(3) + " ms"),
  num: (v, digits = 3) => (v == null ? "-" : typeof v === "number" ? (Math.abs(v) >= 1e5 || (v !== 0 && Math.abs(v) < 1e-3) ? v.toExponential(digits - 1) : +v.toPrecision(digits) + "") : String(v)),
  bytes: n => (n < 1024 ? n + " B" : n < 1048576 ? (n / 1024).toFixed(1) + " KiB" : (n / 1048576).toFixed(1) + " MiB"),
  duration: s => {
    if (s == null || !isFinite(s)) return "-";
    s = Math.round(s);
    return s < 60 ? s + " s" : s < 3600 ? Math.floor(s / 60) + " min " + (s % 60) + " s" : Math.floor(s / 3600) + " h " + Math.floor((s % 3600) / 60) + " min";
  },
  when: iso => (iso ? iso.replace("T", " ").replace(/\.\d+/, "").replace("Z", "") : "-"),
};

export function badge(status) { return h("span", { class: "badge " + status }, status); }

// A progress bar with its percentage and, while running, the ETA.
export function progressCell(job) {
  const eta = job.status === "running" ? job.fdem?.eta_seconds : null;
  return h("span", { class: "progress" },
    h("progress", { max: 100, value: job.progress, "aria-label": "progress" }),
    ` ${job.progress}%`, eta != null ? h("span", { class: "eta" }, ` ETA ${fmt.duration(eta)}`) : null);
}

export function brokenTotal(f) { return f?.broken ? f.broken.mode_I + f.broken.mode_II + f.broken.mixed : 0; }

// Client-side navigation: pages are /, /jobs/ID and /compare?jobs=...;
// fdemd serves index.html for each, so a link survives a reload.
export function navigate(url) {
  history.pushState(null, "", url);
  window.dispatchEvent(new Event("fdem:navigate"));
}

export function link(href, ...children) {
  return h("a", { href, onclick: e => { if (!e.ctrlKey && !e.metaKey && e.button === 0) { e.preventDefault(); navigate(href); } } }, ...children);
}
