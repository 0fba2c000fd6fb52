// Where each value of a JSON text is: a map from JSON pointer (RFC 6901) to
// the value's [start, end) offsets, so a server error that names a field
// by its pointer can be shown at that field in the editor. A syntax error
// comes back with its offset instead.

export function locate(text) {
  const spans = new Map();
  let i = 0;
  const fail = msg => { throw { offset: i, message: msg }; };
  const ws = () => { while (i < text.length && " \t\r\n".includes(text[i])) i++; };
  const escapeToken = k => k.replace(/~/g, "~0").replace(/\//g, "~1");
  function string() {
    if (text[i] !== '"') fail("a string was expected");
    const start = i++;
    while (i < text.length && text[i] !== '"') i += text[i] === "\\" ? 2 : 1;
    if (i >= text.length) fail("the string is not closed");
    i++;
    return JSON.parse(text.slice(start, i));
  }
  function value(ptr) {
    ws();
    const start = i, c = text[i];
    if (c === "{") {
      i++; ws();
      if (text[i] === "}") i++;
      else for (;;) {
        ws();
        const key = string();
        ws();
        if (text[i++] !== ":") { i--; fail("':' was expected after the key"); }
        value(ptr + "/" + escapeToken(key));
        ws();
        if (text[i] === ",") { i++; continue; }
        if (text[i] === "}") { i++; break; }
        fail("',' or '}' was expected");
      }
    } else if (c === "[") {
      i++; ws();
      if (text[i] === "]") i++;
      else for (let k = 0; ; k++) {
        value(ptr + "/" + k);
        ws();
        if (text[i] === ",") { i++; continue; }
        if (text[i] === "]") { i++; break; }
        fail("',' or ']' was expected");
      }
    } else if (c === '"') string();
    else {
      const m = /^(-?\d+(\.\d+)?([eE][+-]?\d+)?|true|false|null)/.exec(text.slice(i, i + 64));
      if (!m) fail("a value was expected");
      i += m[0].length;
    }
    spans.set(ptr, [start, i]);
  }
  try {
    value("");
    ws();
    if (i < text.length) fail("unexpected text after the document");
  } catch (e) {
    if (e.offset === undefined) throw e;
    return { error: e };
  }
  return { spans };
}

// The span of `pointer`, or of its nearest ancestor that exists (a missing
// field is reported at the object that should hold it).
export function spanOf(spans, pointer) {
  for (let p = pointer; ; p = p.slice(0, p.lastIndexOf("/"))) {
    if (spans.has(p)) return { span: spans.get(p), pointer: p };
    if (!p) return null;
  }
}

export function lineOf(text, offset) {
  let line = 1;
  for (let k = 0; k < offset && k < text.length; k++) if (text[k] === "\n") line++;
  return line;
}

// Every leaf of a document as pointer -> value (for comparing scenes).
export function flatten(doc, prefix = "", out = new Map()) {
  if (doc !== null && typeof doc === "object") {
    const keys = Array.isArray(doc) ? doc.map((_, k) => k) : Object.keys(doc);
    if (!keys.length) out.set(prefix, JSON.stringify(doc));
    for (const k of keys) flatten(doc[k], prefix + "/" + String(k).replace(/~/g, "~0").replace(/\//g, "~1"), out);
  } else out.set(prefix, doc);
  return out;
}
