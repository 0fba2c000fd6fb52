// The dashboard in a real browser: Debian's chromium driven by
// playwright-core (web/package.json) against a real fdemd, as a user would
// use it. Each check is a step below; screenshots go to ARTIFACTS.
//   node dashboard_test.mjs FDEMD SOURCE_DIR ARTIFACTS_DIR
import { spawn } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { createRequire } from "node:module";

const [fdemd, source, artifacts] = process.argv.slice(2);
const require = createRequire(path.join(source, "web", "package.json"));
const { chromium } = require("playwright-core");
fs.mkdirSync(artifacts, { recursive: true });
const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), "fdemd-dashboard-"));

let failures = 0;
function check(ok, what) {
  console.log((ok ? "ok   " : "FAIL ") + what);
  if (!ok) failures++;
}
const sleep = ms => new Promise(r => setTimeout(r, ms));
async function until(fn, what, timeoutMs = 120000) {
  const t0 = Date.now();
  for (;;) {
    const v = await fn().catch(() => null);
    if (v) return v;
    if (Date.now() - t0 > timeoutMs) throw new Error("timed out waiting for " + what);
    await sleep(250);
  }
}

// fdemd on a free port (it writes its URL into the data folder).
const daemon = spawn(fdemd, ["--listen", "127.0.0.1:0", "--data-dir", dataDir, "--workers", "2", "--threads-per-job", "1", "--share-dir", source],
  { stdio: ["ignore", fs.openSync(path.join(dataDir, "daemon.log"), "a"), fs.openSync(path.join(dataDir, "daemon.log"), "a")] });
const base = await until(async () => fs.readFileSync(path.join(dataDir, "fdemd.url"), "utf8").trim(), "fdemd to start", 20000);
const get = async p => (await fetch(base + p)).json();

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  args: ["--headless=new", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run"],
});
const page = await (await browser.newContext({ viewport: { width: 1280, height: 1000 } })).newPage();
const consoleErrors = [];
// Failed requests are listed by address (the browser's console line does not
// say which); the bad scene's 400 is the one expected.
page.on("console", m => { if (m.type() === "error" && !m.text().startsWith("Failed to load resource")) consoleErrors.push(m.text()); });
page.on("response", r => {
  if (r.status() >= 400 && !(r.status() === 400 && r.request().method() === "POST")) consoleErrors.push(`${r.status()} ${r.request().method()} ${r.url()}`);
});
page.on("pageerror", e => consoleErrors.push(e.message));
const shot = name => page.screenshot({ path: path.join(artifacts, name + ".png"), fullPage: true });
const attr = async (sel, name) => Number(await page.getAttribute(sel, name));

try {
  // 1. Submit the coarse example from the page; the progress bar moves and the pressure plot gains points.
  await page.goto(base + "/");
  await until(() => page.$eval("#health", e => e.textContent.includes("workers")), "the header's health line", 10000);
  await until(() => page.$('#example option[value="cavity_injection_coarse"]'), "the examples list", 10000);
  await page.selectOption("#example", "cavity_injection_coarse");
  await page.click("#load-example");
  await until(() => page.$eval("#scene-text", e => e.value.includes("cavity_injection_coarse")), "the example in the editor", 10000);
  await page.click("#submit-scene");
  await page.waitForURL(/\/jobs\/[0-9a-f-]{36}$/, { timeout: 10000 });
  const jobA = page.url().split("/").pop();
  check(true, "submitted from the page: job " + jobA);
  const p1 = await until(async () => (await attr("#plot-pressure", "data-points")) > 0 && attr("#plot-pressure", "data-points"), "pressure points");
  const bar1 = await until(async () => page.$eval("#job-head progress", e => e.value), "the progress bar to move");
  await until(async () => (await attr("#plot-pressure", "data-points")) > p1 + 5, "more pressure points");
  const bar2 = await until(async () => { const v = await page.$eval("#job-head progress", e => e.value); return v > bar1 && v; }, "the progress bar to move on");
  check(bar2 > bar1, `the progress bar moved (${bar1}% -> ${bar2}%)`);
  const p2 = await attr("#plot-pressure", "data-points");
  check(p2 > p1, `the pressure plot gained points (${p1} -> ${p2})`);
  await shot("1-job-running");

  // 2. The job's link survives a reload.
  await page.reload();
  await until(() => page.$eval("#job-head", (e, id) => e.textContent.includes(id), jobA), "the job page after a reload", 10000);
  const p3 = await until(async () => (await attr("#plot-pressure", "data-points")) > 0 && attr("#plot-pressure", "data-points"), "the history after a reload");
  check(p3 >= p2, `after a reload the same job, its history filled in (${p3} points)`);

  // 3. A scene with a bad field: the error shows at that field.
  await page.goto(base + "/");
  const example = await get("/api/v1/examples/cavity_injection_coarse");
  example.material.youngs_modulus = "ten gigapascal";
  const pasted = JSON.stringify(example, null, 2);
  await page.fill("#scene-text", pasted);
  await page.click("#submit-scene");
  const item = await until(() => page.$('#scene-errors li[data-pointer="/material/youngs_modulus"]'), "the error at /material/youngs_modulus", 10000);
  const line = Number(await item.getAttribute("data-line"));
  const expectLine = pasted.slice(0, pasted.indexOf('"ten gigapascal"')).split("\n").length;
  check(line === expectLine, `the error names /material/youngs_modulus at line ${line} (the field is on line ${expectLine})`);
  const selected = await page.$eval("#scene-text", e => e.value.slice(e.selectionStart, e.selectionEnd));
  check(selected === '"ten gigapascal"', `the field's text is selected in the editor (${selected})`);
  const marked = await page.$$eval(".gutter .bad", els => els.map(e => Number(e.textContent)));
  check(marked.includes(expectLine), `the gutter marks line ${expectLine} (${marked})`);
  check(page.url() === base + "/", "a rejected scene makes no job");
  await shot("2-bad-field");

  // 4. Cancel a job from the job table.
  const jobB = (await (await fetch(base + "/api/v1/jobs", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(await get("/api/v1/examples/cavity_injection_coarse")) })).json()).jobID;
  const cancel = await until(() => page.$(`tr[data-job="${jobB}"] button.cancel`), "the new job's Cancel button", 10000);
  await cancel.click();
  await until(() => page.$(`tr[data-job="${jobB}"][data-status="dismissed"]`), "the job dismissed in the table", 20000);
  check((await get("/api/v1/jobs/" + jobB)).status === "dismissed", "Cancel dismissed the job (the API agrees)");
  await page.selectOption("#status-filter", "dismissed");
  await until(async () => (await page.$$("#jobs tbody tr")).length === 1, "the status filter", 5000);
  check(!!(await page.$(`tr[data-job="${jobB}"]`)) && !(await page.$(`tr[data-job="${jobA}"]`)), "the status filter shows only dismissed jobs");
  await shot("3-cancelled");

  // 5. The 3D view after breakdown draws the broken faces.
  await until(async () => { const j = await get("/api/v1/jobs/" + jobA); return j.fdem.broken && j.fdem.broken.mode_I + j.fdem.broken.mode_II + j.fdem.broken.mixed > 60; }, "breakdown in job A", 400000);
  await page.goto(base + "/jobs/" + jobA);
  const faces = await until(async () => (await attr("#crack-view", "data-faces")) > 60 && attr("#crack-view", "data-faces"), "broken faces in the 3D view", 30000);
  await sleep(500);
  // Pixels of the faces' Mode I red in the WebGL canvas (drawn, not only counted;
// the normal build measured about 10,000 of them for 88 faces).
  const red = await page.$eval(".crack-canvas", c => {
    const g = document.createElement("canvas"); g.width = c.width; g.height = c.height;
    const x = g.getContext("2d"); x.drawImage(c, 0, 0);
    const d = x.getImageData(0, 0, g.width, g.height).data; let n = 0;
    for (let i = 0; i < d.length; i += 4) if (d[i] > d[i + 1] + 50 && d[i] > d[i + 2] + 50) n++; /* red, however lit */
    return n;
  });
  check(red > 2000, `the 3D view drew ${faces} faces (${red} red pixels)`);
  check(!(await page.$("#crack-view[data-error]")), "WebGL available");
  await page.$eval("#snapshot-slider", e => { e.value = 0; e.dispatchEvent(new Event("input")); });
  check((await attr("#crack-view", "data-faces")) === 0, "at the first snapshot (t = 0) no face is shown");
  await page.$eval("#snapshot-slider", e => { e.value = e.max; e.dispatchEvent(new Event("input")); });
  await page.selectOption("#color-by", "time");
  await shot("4-cracks-3d");

  // 6. Resubmit with a change, and compare the two jobs.
  await page.click("text=Edit and resubmit");
  await until(() => page.$eval("#scene-text", e => e.value.includes("tensile_strength")), "job A's scene in the editor", 10000);
  const edited = (await page.$eval("#scene-text", e => e.value)).replace(/"tensile_strength": [0-9.e+]+/, '"tensile_strength": 600000');
  await page.fill("#scene-text", edited);
  await page.click("#submit-scene");
  await page.waitForURL(/\/jobs\/[0-9a-f-]{36}$/, { timeout: 10000 });
  const jobC = page.url().split("/").pop();
  check(jobC !== jobA && (await get(`/api/v1/jobs/${jobC}/scene`)).material.tensile_strength === 600000, "resubmitted with the change");
  await until(async () => (await get(`/api/v1/jobs/${jobC}/history`)).count > 3, "job C's first rows", 60000);
  await page.goto(base + "/");
  for (const id of [jobA, jobC]) await (await until(() => page.$(`tr[data-job="${id}"] input[type=checkbox]`), "the compare box", 10000)).check();
  await page.click("#compare");
  await page.waitForURL(/\/compare\?jobs=/, { timeout: 10000 });
  await until(() => page.$('#plot-compare[data-series="2"]'), "two curves overlaid", 20000);
  const diffs = await page.$$eval("#diff-table tbody tr", rs => rs.map(r => r.dataset.pointer));
  check(diffs.includes("/material/tensile_strength"), `the differing parameters listed: ${diffs.join(", ")}`);
  await shot("5-compare");

  check(consoleErrors.length === 0, "no errors in the browser console" + (consoleErrors.length ? ": " + consoleErrors.join(" | ") : ""));
} catch (e) {
  console.log("FAIL " + e.message);
  failures++;
  await shot("failure").catch(() => {});
} finally {
  for (const j of (await get("/api/v1/jobs").catch(() => ({ jobs: [] }))).jobs)
    if (j.status === "running" || j.status === "accepted") await fetch(base + "/api/v1/jobs/" + j.jobID, { method: "DELETE" }).catch(() => {});
  await browser.close();
  daemon.kill("SIGTERM");
  await new Promise(r => daemon.on("exit", r));
  if (failures) console.log("daemon log:\n" + fs.readFileSync(path.join(dataDir, "daemon.log"), "utf8").slice(-3000));
  else fs.rmSync(dataDir, { recursive: true, force: true });
}
console.log(failures ? `${failures} check(s) failed; screenshots in ${artifacts}` : `all checks passed; screenshots in ${artifacts}`);
process.exit(failures ? 1 : 0);
