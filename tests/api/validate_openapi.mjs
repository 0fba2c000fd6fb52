// api/openapi.yaml against the OpenAPI specification, with a standard
// validator: @apidevtools/swagger-parser (web/package.json, devDependency).
// It parses the YAML, resolves every $ref (the scene schema is the relative
// file scene.schema.json beside the document), validates the document
// against the OpenAPI 3.x schema of its version, and applies the spec's rules
// (unique operationIds, path parameters declared, ...).
//   node validate_openapi.mjs [SOURCE_DIR | OPENAPI_FILE]
// SOURCE_DIR defaults to the repository of this script; a file argument
// validates that file instead (its relative $refs resolve beside it).
// Exits 0 when valid, 1 with the validator's message when not.
import fs from "node:fs";
import path from "node:path";
import { createRequire } from "node:module";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const arg = process.argv[2];
let source = path.resolve(here, "..", "..");
let file = path.join(source, "api", "openapi.yaml");
if (arg && fs.statSync(arg).isDirectory()) {
  source = path.resolve(arg);
  file = path.join(source, "api", "openapi.yaml");
} else if (arg) {
  file = path.resolve(arg);
}

const require = createRequire(path.join(source, "web", "package.json"));
const SwaggerParser = require("@apidevtools/swagger-parser");

// Only local files: a $ref to a URL is an error here (the test must not
// depend on the network, and the document's readers may have none).
const options = { resolve: { http: false, external: true }, dereference: { circular: true } };

try {
  const api = await SwaggerParser.validate(file, options);
  const ops = Object.values(api.paths).reduce(
    (n, item) => n + ["get", "put", "post", "delete", "patch", "head", "options"].filter(m => item[m]).length, 0);
  // The scene schema must really have come in through the relative $ref.
  const body = api.paths["/api/v1/jobs"]?.post?.requestBody?.content?.["application/json"]?.schema;
  if (!body || body.title !== "fdem scene" || !body.properties) {
    throw new Error("POST /api/v1/jobs: the request body's schema is not the scene schema (scene.schema.json)");
  }
  console.log(`ok: ${path.relative(process.cwd(), file) || file} is a valid OpenAPI ${api.openapi} document ` +
    `(${Object.keys(api.paths).length} paths, ${ops} operations; scene schema resolved)`);
} catch (err) {
  console.error(`FAIL: ${file} is not a valid OpenAPI document:\n${err.message || err}`);
  if (err.details) console.error(JSON.stringify(err.details, null, 2).slice(0, 8000));
  process.exit(1);
}
