// The editor of a new job's scene: a shipped example or another job's scene
// (resubmit with changes) loaded into a text area, or any scene pasted.
// The server validates it; each error it returns names its field by a
// JSON pointer, and is shown at that field: the line is marked in the
// gutter, the field's text selected, the error listed with its line.
import { api, postJson, ApiError } from "./api.js";
import { h, navigate } from "./dom.js";
import { locate, spanOf, lineOf } from "./json_locate.js";

export function sceneEditor(fromJob) {
  const examples = h("select", { id: "example", "aria-label": "example scene" });
  const text = h("textarea", { id: "scene-text", spellcheck: false, rows: 28, "aria-label": "scene JSON",
    placeholder: "Paste a scene (api/scene.schema.json) or load an example", oninput: () => { clearMarks(); lines(); } });
  const gutter = h("pre", { class: "gutter", "aria-hidden": "true" });
  const errors = h("ul", { id: "scene-errors", class: "errors" });
  const status = h("p", { id: "submit-status", class: "muted" });
  text.addEventListener("scroll", () => { gutter.scrollTop = text.scrollTop; });
  let marked = new Map(); // line -> message

  function lines() {
    const n = text.value.split("\n").length;
    gutter.replaceChildren(...Array.from({ length: n }, (_, k) =>
      marked.has(k + 1) ? [h("span", { class: "bad", title: marked.get(k + 1) }, String(k + 1)), "\n"] : String(k + 1) + "\n").flat());
    gutter.scrollTop = text.scrollTop;
  }
  function clearMarks() { if (marked.size) { marked = new Map(); errors.replaceChildren(); } }
  function load(doc, what) {
    text.value = JSON.stringify(doc, null, 2);
    clearMarks(); lines();
    status.textContent = what;
  }
  // Selects the field's text and scrolls it into view.
  function showField(span) {
    text.focus();
    text.setSelectionRange(span[0], span[1]);
    const line = lineOf(text.value, span[0]);
    text.scrollTop = Math.max(0, (line - 4) * parseFloat(getComputedStyle(text).lineHeight || "16"));
  }
  function showErrors(list) {
    const found = locate(text.value);
    marked = new Map();
    errors.replaceChildren(...list.map(e => {
      const at = found.spans ? spanOf(found.spans, e.pointer || "") : null;
      const line = at ? lineOf(text.value, at.span[0]) : null;
      if (line) marked.set(line, (marked.has(line) ? marked.get(line) + "; " : "") + e.message);
      const where = (e.pointer || "/") + (at && at.pointer !== e.pointer ? ` (missing; at ${at.pointer || "/"})` : "");
      return h("li", { "data-pointer": e.pointer || "", "data-line": line ?? "", onclick: () => at && showField(at.span) },
        h("code", {}, where), line ? h("span", { class: "muted" }, ` line ${line}`) : null, ": " + e.message);
    }));
    lines();
    const first = list.length && found.spans ? spanOf(found.spans, list[0].pointer || "") : null;
    if (first) showField(first.span);
  }

  async function submit(e) {
    e.preventDefault();
    const found = locate(text.value);
    if (found.error) { // not JSON at all: say where, before asking the server
      const line = lineOf(text.value, found.error.offset);
      marked = new Map([[line, found.error.message]]);
      errors.replaceChildren(h("li", { "data-pointer": "", "data-line": line }, `line ${line}: not valid JSON: ${found.error.message}`));
      lines();
      showField([found.error.offset, found.error.offset + 1]);
      return;
    }
    status.textContent = "submitting...";
    try {
      const job = await postJson("/api/v1/jobs", text.value);
      status.textContent = "accepted: " + job.jobID;
      navigate("/jobs/" + job.jobID);
    } catch (err) {
      status.textContent = err instanceof ApiError ? `${err.problem.title || "Rejected"}: ${err.message}` : "failed: " + err.message;
      if (err instanceof ApiError) showErrors(err.problem.errors || [{ pointer: "", message: err.message }]);
    }
  }

  const element = h("form", { id: "scene-form", onsubmit: submit },
    h("div", { class: "toolbar" },
      h("label", {}, "example ", examples),
      h("button", { type: "button", id: "load-example", onclick: async () => {
        const name = examples.value;
        if (name) load(await api("/api/v1/examples/" + name), `example ${name}: edit it, or submit as it is`);
      } }, "Load"),
      h("button", { type: "submit", id: "submit-scene" }, "Submit")),
    h("div", { class: "editor" }, gutter, text), errors, status);

  api("/api/v1/examples").then(({ examples: list }) => {
    examples.replaceChildren(...list.map(x => h("option", { value: x.name }, x.name)));
    const coarse = list.find(x => x.name === "cavity_injection_coarse");
    if (coarse) examples.value = coarse.name;
  }).catch(() => {});
  if (fromJob) api(`/api/v1/jobs/${fromJob}/scene`).then(doc => load(doc, `the scene of job ${fromJob.slice(0, 8)}: change it and submit`))
    .catch(e => { status.textContent = "that job's scene could not be read: " + e.message; });
  lines();
  return { element };
}
