// The broken crack faces in 3D (seed Figure 3) with three.js (npm, served
// as /vendor/three): the cavity drawn translucent, the model's box as
// edges, each broken face coloured by its mode or by when it broke;
// rotate, zoom and pan with the mouse (OrbitControls). A slider goes over
// the snapshot times: events arrive in time order, so the faces broken by a
// time are a prefix and the slider only moves the draw range.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { h } from "./dom.js";

export const MODE_COLORS = { I: "#d62728", II: "#1f77b4", mixed: "#2ca02c" };
const MAX_FACES_START = 4096;

// A blue-to-yellow ramp (viridis-like) for the time of breaking.
function ramp(s) {
  const stops = [[0.267, 0.005, 0.329], [0.229, 0.322, 0.546], [0.128, 0.567, 0.551], [0.369, 0.789, 0.383], [0.993, 0.906, 0.144]];
  const x = Math.min(1, Math.max(0, s)) * (stops.length - 1), k = Math.min(stops.length - 2, Math.floor(x)), f = x - k;
  return stops[k].map((c, i) => c + f * (stops[k + 1][i] - c));
}

export class CrackView {
  constructor(container) {
    this.container = container;
    this.times = []; this.modes = []; this.faces = new Float32Array(0); this.count = 0;
    this.colorBy = "mode"; this.fitWhat = "cracks"; this.until = Infinity; this.center = new THREE.Vector3();
    const canvas = h("canvas", { class: "crack-canvas", "aria-label": "broken crack faces in 3D" });
    this.status = h("p", { class: "muted crack-status" });
    container.append(canvas, this.status);
    try {
      this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    } catch (e) {
      this.status.textContent = "The 3D view needs WebGL, which this browser does not offer: " + e.message;
      container.dataset.error = "webgl";
      return;
    }
    this.renderer.setPixelRatio(devicePixelRatio);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color("#f7f7f7");
    this.camera = new THREE.PerspectiveCamera(35, 1, 1e-4, 100);
    this.scene.add(new THREE.AmbientLight(0xffffff, 0.55));
    this.light = new THREE.DirectionalLight(0xffffff, 0.9);
    this.camera.add(this.light);
    this.scene.add(this.camera);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.addEventListener("change", () => this.render());
    this.controls.addEventListener("start", () => { this.userMoved = true; }); // from then on the camera is the user's
    this.crackGeometry = new THREE.BufferGeometry();
    this.allocate(MAX_FACES_START);
    this.cracks = new THREE.Mesh(this.crackGeometry, new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide }));
    this.scene.add(this.cracks);
    this.resize = new ResizeObserver(() => this.fitCanvas());
    this.resize.observe(container);
    this.fitCanvas();
  }
  allocate(n) {
    this.capacity = n;
    const pos = new Float32Array(9 * n), col = new Float32Array(9 * n);
    if (this.count) { pos.set(this.crackGeometry.attributes.position.array.subarray(0, 9 * this.count)); }
    this.crackGeometry.setAttribute("position", new THREE.BufferAttribute(pos, 3));
    this.crackGeometry.setAttribute("color", new THREE.BufferAttribute(col, 3));
    this.crackGeometry.setAttribute("normal", new THREE.BufferAttribute(new Float32Array(9 * n), 3));
  }
  // The model: its box and the cavity's triangles (GET /jobs/ID/geometry).
  setModel(g) {
    if (!this.renderer || !g.built) return;
    const [x0, y0, z0, x1, y1, z1] = g.bounds;
    const box = new THREE.Box3(new THREE.Vector3(x0, y0, z0), new THREE.Vector3(x1, y1, z1));
    this.scene.add(new THREE.Box3Helper(box, 0x888888));
    this.modelSize = box.getSize(new THREE.Vector3()).length();
    box.getCenter(this.center);
    if (g.cavity && g.cavity.triangles > 0) {
      const geo = new THREE.BufferGeometry();
      geo.setAttribute("position", new THREE.BufferAttribute(new Float32Array(g.cavity.positions), 3));
      geo.computeVertexNormals();
      const mat = new THREE.MeshLambertMaterial({ color: 0x9aa4ad, transparent: true, opacity: 0.45, side: THREE.DoubleSide, depthWrite: false });
      this.cavity = new THREE.Mesh(geo, mat);
      this.scene.add(this.cavity);
      geo.computeBoundingSphere();
      this.focus = geo.boundingSphere.clone();
    }
    this.fit();
  }
  // Appends broken faces (GET /jobs/ID/fractures: columnar, in event order).
  addFaces(f) {
    if (!this.renderer || f.first !== this.count) return this.count; // out of order: the caller asks again from count
    if (this.count + f.count > this.capacity) this.allocate(Math.max(2 * this.capacity, this.count + f.count));
    const pos = this.crackGeometry.attributes.position.array, nrm = this.crackGeometry.attributes.normal.array;
    pos.set(f.faces, 9 * this.count);
    for (let k = this.count; k < this.count + f.count; k++) { // one flat normal per face
      const p = pos.subarray(9 * k, 9 * k + 9);
      const ux = p[3] - p[0], uy = p[4] - p[1], uz = p[5] - p[2], vx = p[6] - p[0], vy = p[7] - p[1], vz = p[8] - p[2];
      let nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = ux * vy - uy * vx;
      const len = Math.hypot(nx, ny, nz) || 1;
      for (let c = 0; c < 3; c++) nrm.set([nx / len, ny / len, nz / len], 9 * k + 3 * c);
    }
    this.times.push(...f.time); this.modes.push(...f.mode);
    this.count += f.count;
    this.crackGeometry.attributes.position.needsUpdate = true;
    this.crackGeometry.attributes.normal.needsUpdate = true;
    // Over the faces that exist (the buffer's tail is unused capacity).
    const box = new THREE.Box3().setFromArray(pos.subarray(0, 9 * this.count));
    this.crackGeometry.boundingSphere = box.getBoundingSphere(new THREE.Sphere());
    this.recolor();
    if (!this.userMoved) this.fit(this.fitWhat);
    return this.count;
  }
  setColorBy(what) { this.colorBy = what; this.recolor(); }
  recolor() {
    if (!this.renderer) return;
    const col = this.crackGeometry.attributes.color.array, t0 = this.times[0] ?? 0, t1 = this.times[this.count - 1] ?? 1;
    const c = new THREE.Color();
    for (let k = 0; k < this.count; k++) {
      const rgb = this.colorBy === "mode" ? c.set(MODE_COLORS[this.modes[k]] || "#555").toArray() : ramp(t1 > t0 ? (this.times[k] - t0) / (t1 - t0) : 1);
      for (let v = 0; v < 3; v++) col.set(rgb, 9 * k + 3 * v);
    }
    this.crackGeometry.attributes.color.needsUpdate = true;
    this.showUntil(this.until);
  }
  // Faces broken at or before t (Infinity: all).
  showUntil(t) {
    this.until = t;
    let n = this.count;
    if (isFinite(t)) { n = 0; while (n < this.count && this.times[n] <= t) n++; }
    this.crackGeometry.setDrawRange(0, 3 * n);
    this.container.dataset.faces = n;
    this.container.dataset.total = this.count;
    this.status.textContent = `${n} of ${this.count} broken faces shown` + (isFinite(t) ? ` (broken by ${(t * 1e3).toFixed(3)} ms)` : "");
    this.render();
  }
  fit(what = "cracks", byUser = false) {
    if (!this.renderer) return;
    if (byUser) this.userMoved = false, this.fitWhat = what; // a Fit button hands the camera back to the view
    const model = new THREE.Sphere(this.center.clone(), (this.modelSize || 1) / 2);
    let sphere = this.focus ? this.focus.clone() : model;
    if (what === "model") sphere = model;
    else if (this.count && this.crackGeometry.boundingSphere) {
      const cracks = this.crackGeometry.boundingSphere.clone();
      sphere = this.focus ? cracks.union(this.focus) : cracks;
    }
    const d = sphere.radius / Math.sin((this.camera.fov * Math.PI) / 360);
    this.camera.position.copy(sphere.center).add(new THREE.Vector3(0.9, -1.2, 0.8).normalize().multiplyScalar(d));
    this.camera.up.set(0, 0, 1);
    this.camera.near = d / 100; this.camera.far = d * 100;
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(sphere.center);
    this.controls.update();
    this.render();
  }
  fitCanvas() {
    const w = Math.max(300, this.container.clientWidth), hgt = Math.round(Math.min(560, w * 0.62));
    this.renderer.setSize(w, hgt, true);
    this.camera.aspect = w / hgt;
    this.camera.updateProjectionMatrix();
    this.render();
  }
  render() { if (this.renderer) this.renderer.render(this.scene, this.camera); }
  destroy() { if (this.renderer) { this.resize.disconnect(); this.controls.dispose(); this.renderer.dispose(); } }
}
