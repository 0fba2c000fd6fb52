// The API (api/openapi.yaml) as the pages use it: JSON in and out, the
// token (if fdemd has one) from localStorage, and errors that keep the
// server's problem document (its "errors" name the fields).
const params = new URLSearchParams(location.search);
if (params.get("token")) localStorage.setItem("fdem-token", params.get("token"));
const token = localStorage.getItem("fdem-token");

export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || "HTTP " + status);
    this.status = status;
    this.problem = problem;
  }
}

// Listeners told when the store is unavailable (503) or reachable again.
const storeListeners = [];
export function onStoreState(fn) { storeListeners.push(fn); }
function storeState(ok, why) { storeListeners.forEach(fn => fn(ok, why)); }

export async function api(path, opts = {}) {
  const headers = { ...(token ? { Authorization: "Bearer " + token } : {}), ...(opts.headers || {}) };
  let r;
  try {
    r = await fetch(path, { ...opts, headers });
  } catch (e) {
    storeState(false, "fdemd is not reachable");
    throw e;
  }
  const type = r.headers.get("Content-Type") || "";
  const body = type.includes("json") ? await r.json() : await r.text();
  if (r.status === 503 && body.type?.includes("store-unavailable")) storeState(false, body.detail);
  else storeState(true);
  if (!r.ok) throw new ApiError(r.status, typeof body === "object" ? body : { detail: body });
  return body;
}

export const postJson = (path, doc) =>
  api(path, { method: "POST", headers: { "Content-Type": "application/json" }, body: typeof doc === "string" ? doc : JSON.stringify(doc) });

// EventSource cannot send headers: the stream takes the token as a parameter.
export function streamUrl(id) {
  return `/api/v1/jobs/${id}/stream` + (token ? "?access_token=" + encodeURIComponent(token) : "");
}

export const isActive = status => status === "accepted" || status === "running";
