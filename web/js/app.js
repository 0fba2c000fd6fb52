// fdem dashboard: the header (health), and the page for the URL:
//   /                 jobs (live) and a new job's editor
//   /jobs/ID          one job: plots, cracks in 3D, quality, files
//   /compare?jobs=... pressure curves of several jobs and their scenes' differences
// Each page is a module with mount(root) returning an unmount function.
import { api, onStoreState } from "./api.js";
import { navigate } from "./dom.js";
import * as home from "./home_page.js";
import * as job from "./job_page.js";
import * as compare from "./compare_page.js";

const root = document.getElementById("view");
let unmount = null;

function route() {
  if (unmount) unmount();
  root.replaceChildren();
  const m = /^\/jobs\/([0-9a-f-]{36})\/?$/.exec(location.pathname);
  if (m) unmount = job.mount(root, m[1]);
  else if (location.pathname === "/compare") unmount = compare.mount(root, new URLSearchParams(location.search).get("jobs") || "");
  else unmount = home.mount(root);
}

// Links marked data-nav in the static header navigate without a reload.
document.querySelectorAll("a[data-nav]").forEach(a => a.addEventListener("click", e => {
  e.preventDefault();
  navigate(a.getAttribute("href"));
}));
window.addEventListener("popstate", route);
window.addEventListener("fdem:navigate", route);

// The header: version, workers busy/total, the queue; a banner while the
// store (SQLite) cannot be reached or the daemon is stopping.
const banner = document.getElementById("banner");
let storeProblem = null;
onStoreState((ok, why) => { storeProblem = ok ? null : why; showBanner(); });
let healthProblem = null;
function showBanner() {
  const text = storeProblem ? "Job store degraded: " + storeProblem : healthProblem;
  banner.hidden = !text;
  banner.textContent = text || "";
}
async function health() {
  const el = document.getElementById("health");
  try {
    const h = await api("/api/v1/health");
    el.textContent = `v${h.version} · workers ${h.workers.busy}/${h.workers.total} busy · queue ${h.queue.length}/${h.queue.max}`;
    el.dataset.busy = h.workers.busy;
    healthProblem = h.store && h.store !== "ok" ? "Job store degraded: " + h.store : h.status !== "ok" ? `fdemd is ${h.status}` : null;
  } catch (e) {
    el.textContent = "fdemd not reachable";
    healthProblem = "fdemd is not reachable: " + e.message;
  }
  showBanner();
}
health();
setInterval(health, 3000);
route();
