// torchlight studio: paint the light you want per mesh face, locate luminaires, edit them and see.
// The server holds the scene; this page holds the paint (level, minimum, maximum per face, lux, NaN = not
// given) and sends it as one binary message (TLPAINT1), exactly what `locate` gets.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { acceleratedRaycast, computeBoundsTree, disposeBoundsTree } from "three-mesh-bvh";

THREE.Mesh.prototype.raycast = acceleratedRaycast;
THREE.BufferGeometry.prototype.computeBoundsTree = computeBoundsTree;
THREE.BufferGeometry.prototype.disposeBoundsTree = disposeBoundsTree;

const $ = (id) => document.getElementById(id);
const UNPAINTED = [0.62, 0.62, 0.60];
const MOUNT_TINT = [0.55, 0.75, 0.95];

// Everything the page knows, on window.studio for the console (and the browser test).
const S = window.studio = {
  ready: false, summary: null, F: 0, level: null, lower: null, upper: null, mount: new Set(), mountChanged: false,
  lights: [], achieved: null, report: null, locateError: null, received: null, view: "painted", tool: "brush",
  undo: [], redo: [], job: null, selected: -1, vmax: 1000, requests: 0,
};

// -- three.js: renderer, camera, the mesh as one triangle soup with a colour per face ------------------
const container = $("view");
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
container.appendChild(renderer.domElement);
const scene3 = new THREE.Scene();
scene3.background = new THREE.Color(0xe8e8e4);
scene3.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 0.9);
sun.position.set(0.4, -0.7, 1);
scene3.add(sun);
const camera = new THREE.PerspectiveCamera(50, 1, 0.05, 500);
camera.up.set(0, 0, 1);
const controls = new OrbitControls(camera, renderer.domElement);
// The left button is the tool's; the right one orbits, the middle one pans, the wheel zooms.
controls.mouseButtons = { LEFT: null, MIDDLE: THREE.MOUSE.PAN, RIGHT: THREE.MOUSE.ROTATE };
let meshObject = null, centroid = null, faceNormal = null, midairGroup = new THREE.Group(), markers = new THREE.Group();
scene3.add(midairGroup, markers);

function resize() {
  const w = container.clientWidth, h = container.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  render();
}
window.addEventListener("resize", resize);
function render() { renderer.render(scene3, camera); }
controls.addEventListener("change", render);

function message(text) { $("message").textContent = text || ""; }
async function call(url, options = {}) {
  // One line on failure: the server's detail, or what went wrong on the way.
  S.requests++;
  const response = await fetch(url, options);
  if (!response.ok) {
    let detail = `${response.status} ${response.statusText}`;
    try { detail = (await response.json()).detail || detail; } catch (e) { /* not JSON */ }
    throw new Error(detail);
  }
  return response;
}

async function loadScene() {
  S.ready = false;
  const summary = await (await call("/api/scene")).json();
  const buffer = await (await call("/api/scene/mesh")).arrayBuffer();
  const head = new DataView(buffer);
  const magic = new TextDecoder().decode(new Uint8Array(buffer, 0, 8));
  if (magic !== "TLMESH01") throw new Error("the server sent no TLMESH01 mesh");
  const V = head.getUint32(8, true), F = head.getUint32(12, true);
  const vertices = new Float32Array(buffer.slice(16, 16 + 12 * V));
  const faces = new Uint32Array(buffer.slice(16 + 12 * V, 16 + 12 * V + 12 * F));
  const positions = new Float32Array(9 * F);
  centroid = new Float32Array(3 * F);
  faceNormal = new Float32Array(3 * F);
  const a = new THREE.Vector3(), b = new THREE.Vector3(), c = new THREE.Vector3();
  for (let f = 0; f < F; f++) {
    for (let k = 0; k < 3; k++) for (let j = 0; j < 3; j++) positions[9 * f + 3 * k + j] = vertices[3 * faces[3 * f + k] + j];
    a.fromArray(positions, 9 * f); b.fromArray(positions, 9 * f + 3); c.fromArray(positions, 9 * f + 6);
    for (let j = 0; j < 3; j++) centroid[3 * f + j] = (a.getComponent(j) + b.getComponent(j) + c.getComponent(j)) / 3;
    b.sub(a); c.sub(a); b.cross(c).normalize();
    faceNormal.set([b.x, b.y, b.z], 3 * f);
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(positions, 3));
  geometry.setAttribute("color", new THREE.BufferAttribute(new Float32Array(9 * F), 3));
  geometry.computeVertexNormals();
  // Indirect: the BVH keeps its own triangle order, so face indices stay the mesh's (the paint's order).
  geometry.computeBoundsTree({ indirect: true });
  if (meshObject) { scene3.remove(meshObject); meshObject.geometry.disposeBoundsTree(); meshObject.geometry.dispose(); }
  // Front faces only: a room's shell faces inwards, so the walls between the camera and the room vanish.
  meshObject = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.FrontSide }));
  scene3.add(meshObject);
  Object.assign(S, { summary, F, level: nanArray(F), lower: nanArray(F), upper: nanArray(F), lights: [], achieved: null,
                     report: null, locateError: null, received: null, undo: [], redo: [], selected: -1 });
  S.mount = new Set(summary.mount_planes);
  S.mountFaces = new Set(summary.mount_faces);
  S.mountChanged = false;
  $("scene-name").textContent = `${summary.source}: ${F} faces, ${summary.planes} planes`;
  const part = $("part");
  part.innerHTML = '<option value="">(fill a named part)</option>';
  for (const name of Object.keys(summary.parts || {})) part.add(new Option(name, name));
  placeCamera(summary.bounds);
  showMidair();
  refresh();
  S.ready = true;
}

function nanArray(n) { return new Float32Array(n).fill(NaN); }

function placeCamera(bounds) {
  const lo = new THREE.Vector3(...bounds[0]), hi = new THREE.Vector3(...bounds[1]);
  const centre = lo.clone().add(hi).multiplyScalar(0.5), size = hi.clone().sub(lo);
  const reach = Math.max(size.x, size.y, size.z);
  controls.target.copy(centre);
  camera.position.set(centre.x - 0.35 * reach, centre.y - 0.95 * reach, centre.z + 1.1 * reach);
  camera.far = 20 * reach;
  controls.update();
  resize();
}

function showMidair() {
  midairGroup.clear();
  const s = S.summary, [lo, hi] = s.bounds;
  const heights = s.plane_heights.slice(s.mesh_planes);
  heights.forEach((h, k) => {
    const plane = s.mesh_planes + k;
    const quad = new THREE.Mesh(new THREE.PlaneGeometry(hi[0] - lo[0], hi[1] - lo[1]),
      new THREE.MeshBasicMaterial({ color: 0x5a8fd8, transparent: true, opacity: 0.12, side: THREE.DoubleSide, depthWrite: false }));
    quad.position.set((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] + h);
    quad.userData.plane = plane;
    midairGroup.add(quad);
  });
  $("midair-list").textContent = heights.length ? "mid-air: " + heights.map((h) => h.toFixed(2) + " m").join(", ") : "";
}

// -- colours -------------------------------------------------------------------------------------------
function turbo(x) {  // Google's Turbo colour map, polynomial fit; x in [0, 1]
  x = Math.min(1, Math.max(0, x));
  const r = 0.13572138 + x * (4.61539260 + x * (-42.66032258 + x * (132.13108234 + x * (-152.94239396 + x * 59.28637943))));
  const g = 0.09140261 + x * (2.19418839 + x * (4.84296658 + x * (-14.18503333 + x * (4.27729857 + x * 2.82956604))));
  const b = 0.10667330 + x * (12.64194608 + x * (-60.58204836 + x * (110.36276771 + x * (-89.90310912 + x * 27.34824973))));
  return [r, g, b].map((v) => Math.min(1, Math.max(0, v)));
}
function diverging(x) {  // -1 (too dark: blue) .. 0 (white) .. +1 (too bright: red)
  x = Math.min(1, Math.max(-1, x));
  return x < 0 ? [1 + 0.78 * x, 1 + 0.6 * x, 1 + 0.16 * x] : [1 - 0.16 * x, 1 - 0.72 * x, 1 - 0.72 * x];
}
function paintedValue(f) {  // what a face asks for (the report's reference): its level, else minimum, else maximum
  const l = S.level[f], lo = S.lower[f], hi = S.upper[f];
  return !isNaN(l) ? l : !isNaN(lo) ? lo : hi;
}
function isPainted(f) { return !(isNaN(S.level[f]) && isNaN(S.lower[f]) && isNaN(S.upper[f])); }
function penalty(f, e) {  // the intent's penalty (torchlight.intent.Intent.penalty), lux²
  const l = S.level[f], lo = S.lower[f], hi = S.upper[f];
  return (isNaN(l) ? 0 : (l - e) ** 2) + (isNaN(lo) ? 0 : Math.max(lo - e, 0) ** 2) + (isNaN(hi) ? 0 : Math.max(e - hi, 0) ** 2);
}
function deviation(f, e) {  // signed, relative to what is asked: 0 where the paint is met
  const l = S.level[f], lo = S.lower[f], hi = S.upper[f], ref = paintedValue(f);
  let d = 0;
  if (!isNaN(l)) d = e - l;
  if (!isNaN(lo) && e < lo) d = e - lo;
  if (!isNaN(hi) && e > hi) d = e - hi;
  return d / Math.max(ref, 1e-9);
}
// The painted-area relative RMSE of the achieved view against the painted one, per face: the report's error
// as the page sees it (sqrt(sum area * penalty / sum area * reference^2)).
S.pageError = function () {
  if (!S.achieved) return null;
  let num = 0, den = 0;
  for (let f = 0; f < S.F; f++) {
    if (!isPainted(f)) continue;
    const area = S.summary.face_area[f];
    num += area * penalty(f, S.achieved[f]);
    den += area * paintedValue(f) ** 2;
  }
  return Math.sqrt(num / Math.max(den, 1e-30));
};
// Where a point (m) is on the canvas, in page pixels; the faces' centroids and normals; the markers shown.
S.screenOf = function (p) {
  const v = new THREE.Vector3(...p).project(camera), rect = renderer.domElement.getBoundingClientRect();
  return [rect.left + (v.x + 1) / 2 * rect.width, rect.top + (1 - v.y) / 2 * rect.height];
};
S.faceGeometry = function () { return { centroid: Array.from(centroid), normal: Array.from(faceNormal) }; };
S.markerCount = function () { return markers.children.length; };
S.faceAt = function (x, y) { const hit = meshObject && hitAt({ clientX: x, clientY: y }, [meshObject]); return hit ? hit.faceIndex : -1; };
S.paintedFaces = function () { let n = 0; for (let f = 0; f < S.F; f++) n += isPainted(f); return n; };

function niceMax(x) {
  if (!(x > 0)) return 100;
  const p = 10 ** Math.floor(Math.log10(x)), m = x / p;
  return (m <= 1 ? 1 : m <= 2 ? 2 : m <= 2.5 ? 2.5 : m <= 5 ? 5 : 10) * p;
}

function refresh() {  // face colours for the current view, the legend, the counts
  if (!meshObject) return;
  const color = meshObject.geometry.attributes.color.array;
  let top = 0;
  for (let f = 0; f < S.F; f++) if (isPainted(f)) top = Math.max(top, paintedValue(f));
  if (S.achieved) {  // one scale for both views: what is painted, and most of what the painted faces get
    const lit = Array.from(S.achieved).filter((_, f) => top === 0 || isPainted(f)).sort((a, b) => a - b);
    if (lit.length) top = Math.max(top, lit[Math.floor(0.99 * (lit.length - 1))]);
  }
  S.vmax = niceMax(top);
  const showMount = $("show-mount").checked;
  for (let f = 0; f < S.F; f++) {
    let rgb;
    if (S.view === "achieved" && S.achieved) rgb = turbo(S.achieved[f] / S.vmax);
    else if (S.view === "difference" && S.achieved) rgb = isPainted(f) ? diverging(deviation(f, S.achieved[f]) / 0.5) : UNPAINTED;
    else if (isPainted(f)) {
      rgb = turbo(paintedValue(f) / S.vmax);
      if (isNaN(S.level[f]) && !isNaN(S.lower[f]) && isNaN(S.upper[f])) rgb = rgb.map((v) => 0.6 * v + 0.4);  // at least: lighter
      else if (isNaN(S.level[f]) && isNaN(S.lower[f])) rgb = rgb.map((v) => 0.6 * v);  // at most: darker
    } else rgb = showMount && onMountFace(f) ? MOUNT_TINT : UNPAINTED;
    for (let k = 0; k < 3; k++) color.set(rgb, 9 * f + 3 * k);
  }
  meshObject.geometry.attributes.color.needsUpdate = true;
  drawLegend();
  drawMarkers();
  drawBars();
  $("paint-count").textContent = `${S.paintedFaces()} faces painted`;
  $("mount-count").textContent = `mount: ${S.mountChanged ? S.mount.size + " planes (chosen here)" : S.summary.mount} `;
  const err = S.pageError();
  $("error-line").textContent = S.report ? `painted-area error ${(100 * S.report.error).toFixed(1)} % (relative RMSE), ` +
    `${(100 * S.report.within).toFixed(0)} % of the painted area within ±20 %; ${S.lights.length} lights, ` +
    `${Math.round(S.report.total_power)} lm` : err !== null ? `error ${(100 * err).toFixed(1)} %` : "";
  render();
}

function drawLegend() {
  const canvas = $("legend"), g = canvas.getContext("2d"), w = canvas.width;
  g.clearRect(0, 0, w, canvas.height);
  const diff = S.view === "difference" && S.achieved;
  for (let x = 0; x < w; x++) {
    const rgb = diff ? diverging(2 * x / (w - 1) - 1) : turbo(x / (w - 1));
    g.fillStyle = `rgb(${rgb.map((v) => Math.round(255 * v)).join(",")})`;
    g.fillRect(x, 0, 1, 18);
  }
  g.fillStyle = "#333";
  g.font = "11px system-ui";
  const labels = diff ? ["-50 % (too dark)", "met", "+50 % (too bright)"] : ["0 lx", `${S.vmax / 2} lx`, `${S.vmax} lx`];
  g.textAlign = "left"; g.fillText(labels[0], 0, 32);
  g.textAlign = "center"; g.fillText(labels[1], w / 2, 32);
  g.textAlign = "right"; g.fillText(labels[2], w, 32);
}

function drawBars() {
  const bars = $("bars");
  bars.innerHTML = "";
  if (!S.report) return;
  for (const r of S.report.regions) {
    const div = document.createElement("div");
    div.className = "bar";
    const pc = (x) => `${(100 * x).toFixed(0)}%`;
    div.innerHTML = `<div>${r.name}: mean ${r.mean.toFixed(0)} lx, U0 ${r.u0.toFixed(2)}, ${pc(r.within)} within ±20 %</div>` +
      `<div class="track"><div class="within" style="width:${pc(r.within)}"></div>` +
      `<div class="below" style="width:${pc(r.below)}"></div><div class="above" style="width:${pc(r.above)}"></div></div>`;
    bars.appendChild(div);
  }
}

// -- lights: markers and the table ------------------------------------------------------------------------
function drawMarkers() {
  markers.clear();
  S.lights.forEach((light, k) => {
    const size = Math.max(light.size, 0.25);
    const marker = new THREE.Mesh(new THREE.BoxGeometry(size, size, 0.06),
      new THREE.MeshBasicMaterial({ color: k === S.selected ? 0xff4081 : 0xffd400 }));
    const edge = new THREE.LineSegments(new THREE.EdgesGeometry(marker.geometry), new THREE.LineBasicMaterial({ color: 0x222222 }));
    marker.add(edge);
    const n = new THREE.Vector3(...light.normal);
    marker.position.set(...light.position).addScaledVector(n, 0.03);
    marker.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), n);
    marker.userData.light = k;
    markers.add(marker);
  });
  const body = $("lights").tBodies[0];
  body.innerHTML = "";
  S.lights.forEach((light, k) => {
    const row = body.insertRow();
    if (k === S.selected) row.className = "selected";
    row.insertCell().textContent = k + 1;
    for (const x of light.position) row.insertCell().textContent = x.toFixed(2);
    const power = document.createElement("input");
    Object.assign(power, { type: "number", min: "1", step: "50", value: Math.round(light.power) });
    power.addEventListener("change", () => {
      const v = Number(power.value);
      if (!(v > 0)) { message("a light's power must be a positive number of lumens"); return; }
      light.power = v; achievedNow();
    });
    row.insertCell().appendChild(power);
    const del = document.createElement("button");
    del.textContent = "×"; del.title = "delete this light";
    del.addEventListener("click", () => { S.lights.splice(k, 1); S.selected = -1; achievedNow(); });
    row.insertCell().appendChild(del);
  });
}

// Edits ask for the achieved view; one request at a time, the latest edit wins.
let achievedBusy = false, achievedAgain = false;
async function achievedNow() {
  if (achievedBusy) { achievedAgain = true; return; }
  achievedBusy = true;
  try {
    const bounces = $("bounces").checked ? 3 : 0;
    const answer = await (await call(`/api/achieved?bounces=${bounces}`, {
      method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify({ lights: S.lights }) })).json();
    S.achieved = Float32Array.from(answer.achieved);
    S.report = answer.report || null;
    if (S.view === "painted") setView("achieved"); else refresh();
    message("");
  } catch (error) { message(error.message); } finally {
    achievedBusy = false;
    if (achievedAgain) { achievedAgain = false; achievedNow(); }
  }
}

// -- painting ---------------------------------------------------------------------------------------------
const raycaster = new THREE.Raycaster();
raycaster.firstHitOnly = true;
const pointer = new THREE.Vector2();
function hitsAt(event, objects) {  // what the pointer's ray meets, nearest first
  const rect = renderer.domElement.getBoundingClientRect();
  pointer.set(((event.clientX - rect.left) / rect.width) * 2 - 1, -((event.clientY - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(pointer, camera);
  return raycaster.intersectObjects(objects, true);
}
function hitAt(event, objects) { return hitsAt(event, objects)[0] || null; }

let stroke = null;  // Map face -> [old triple, new triple] of the stroke under way
function setFace(f, triple) {
  if (!stroke.has(f)) stroke.set(f, [[S.level[f], S.lower[f], S.upper[f]], null]);
  [S.level[f], S.lower[f], S.upper[f]] = triple;
  stroke.get(f)[1] = triple;
}
function brushTriple() {
  if (S.tool === "erase") return [NaN, NaN, NaN];
  const v = Number($("level").value);
  if (!(v >= 0)) throw new Error("the level must be a number of lux >= 0");
  const mode = $("mode").value;
  return mode === "level" ? [v, NaN, NaN] : mode === "min" ? [NaN, v, NaN] : [NaN, NaN, v];
}
function brushAt(hit) {  // faces of the hit plane within the radius of the hit point (three-mesh-bvh shapecast)
  const r = Number($("radius").value), plane = S.summary.face_plane[hit.faceIndex], triple = brushTriple();
  const sphere = new THREE.Sphere(hit.point, r), closest = new THREE.Vector3();
  meshObject.geometry.boundsTree.shapecast({
    intersectsBounds: (box) => sphere.intersectsBox(box),
    intersectsTriangle: (tri, f) => {
      if (S.summary.face_plane[f] === plane && tri.closestPointToPoint(sphere.center, closest).distanceTo(sphere.center) <= r) setFace(f, triple);
    },
  });
  setFace(hit.faceIndex, triple);
}
function fillFaces(faces) {
  stroke = new Map();
  const triple = brushTriple();
  for (const f of faces) setFace(f, triple);
  endStroke();
}
function endStroke() {
  if (stroke && stroke.size) { S.undo.push(stroke); S.redo = []; sendPaint(); }
  stroke = null;
  refresh();
}
function replay(from, to, which) {
  const s = from.pop();
  if (!s) return;
  for (const [f, pair] of s) [S.level[f], S.lower[f], S.upper[f]] = pair[which];
  to.push(s);
  sendPaint();
  refresh();
}

function paintMessage() {  // TLPAINT1, uint32 F, float32 level[F], lower[F], upper[F]
  const F = S.F, buffer = new ArrayBuffer(12 + 12 * F), view = new DataView(buffer);
  new Uint8Array(buffer, 0, 8).set(new TextEncoder().encode("TLPAINT1"));
  view.setUint32(8, F, true);
  new Float32Array(buffer, 12, 3 * F).set([...S.level, ...S.lower, ...S.upper]);
  return buffer;
}
S.paintMessage = paintMessage;
let paintTimer = null;
function sendPaint() {  // what edits' reports judge against (debounced)
  clearTimeout(paintTimer);
  paintTimer = setTimeout(async () => {
    try { await call("/api/paint", { method: "PUT", body: paintMessage() }); if (S.lights.length) achievedNow(); }
    catch (error) { message(error.message); }
  }, 150);
}

let dragging = -1;
function mountTargets() { return [meshObject, ...midairGroup.children]; }
// The mount: the CLI's rules as the server applied them (faces with a mount texel) until a plane is
// toggled here; then whole planes.
function onMountFace(f) { return S.mountChanged ? S.mount.has(S.summary.face_plane[f]) : S.mountFaces.has(f); }
function onMount(hit) {  // the plane a light may sit on at this hit, or null
  if (hit.object !== meshObject) return S.mount.has(hit.object.userData.plane) ? hit.object.userData.plane : null;
  return onMountFace(hit.faceIndex) ? S.summary.face_plane[hit.faceIndex] : null;
}
// Where a light may go under the pointer: the first mount surface hit from the front, else the first hit
// from behind (the page hides the surfaces facing away from the camera: a ceiling seen from above).
function mountHitAt(event) {
  meshObject.material.side = THREE.DoubleSide;
  raycaster.firstHitOnly = false;
  let hits;
  try { hits = hitsAt(event, mountTargets()); } finally { meshObject.material.side = THREE.FrontSide; raycaster.firstHitOnly = true; }
  const usable = hits.filter((h) => onMount(h) !== null);
  const facing = (h) => h.object !== meshObject ||
    new THREE.Vector3().fromArray(faceNormal, 3 * h.faceIndex).dot(raycaster.ray.direction) < 0;
  return usable.find(facing) || usable[0] || null;
}
// Dragging keeps a light on its own plane: the pointer's ray meets that plane, on a mount face of it.
function dragHitAt(event, light) {
  hitsAt(event, []);  // aims the ray
  const n = new THREE.Vector3(...light.normal), plane = new THREE.Plane().setFromNormalAndCoplanarPoint(n, new THREE.Vector3(...light.position));
  const point = raycaster.ray.intersectPlane(plane, new THREE.Vector3());
  if (!point) return null;
  if (light.plane >= S.summary.mesh_planes) return { point, object: midairGroup, plane: light.plane, normal: light.normal };
  const sphere = new THREE.Sphere(point, 0.01), closest = new THREE.Vector3();
  let found = null;
  meshObject.geometry.boundsTree.shapecast({
    intersectsBounds: (box) => sphere.intersectsBox(box),
    intersectsTriangle: (tri, f) => {
      if (found === null && S.summary.face_plane[f] === light.plane && onMountFace(f) &&
          tri.closestPointToPoint(point, closest).distanceTo(point) <= sphere.radius) found = f;
    },
  });
  return found === null ? null : { point, object: meshObject, faceIndex: found, plane: light.plane };
}
function lightAt(hit, plane) {
  const n = hit.object === meshObject ? Array.from(faceNormal.subarray(3 * hit.faceIndex, 3 * hit.faceIndex + 3)) : [0, 0, -1];
  return { position: [hit.point.x, hit.point.y, hit.point.z], normal: n, plane };
}

renderer.domElement.addEventListener("pointerdown", (event) => {
  if (event.button !== 0 || !meshObject) return;
  message("");
  try {
    if (S.tool === "move" || S.tool === "add") {
      const onMarker = hitAt(event, markers.children);
      if (onMarker) {
        let o = onMarker.object; while (o && o.userData.light === undefined) o = o.parent;
        S.selected = dragging = o.userData.light; refresh(); renderer.domElement.setPointerCapture(event.pointerId); return;
      }
      if (S.tool === "add") {
        const hit = mountHitAt(event), plane = hit && onMount(hit);
        if (!hit) { message("a light goes on a mount surface (tinted blue; toggle with the Mount tool)"); return; }
        const powers = S.lights.map((l) => l.power).sort((a, b) => a - b);
        S.lights.push({ ...lightAt(hit, plane), power: powers.length ? powers[powers.length >> 1] : 1000, size: 0.2 });
        S.selected = S.lights.length - 1;
        achievedNow();
      }
      return;
    }
    const hit = hitAt(event, [meshObject]);
    if (!hit) return;
    const f = hit.faceIndex, plane = S.summary.face_plane[f];
    if (S.tool === "brush" || S.tool === "erase") {
      stroke = new Map(); brushAt(hit); refresh(); renderer.domElement.setPointerCapture(event.pointerId);
    } else if (S.tool === "fill") {
      fillFaces(S.summary.face_plane.flatMap((p, k) => (p === plane ? [k] : [])));
    } else if (S.tool === "pick") {
      if (!isPainted(f)) { message("that face is unpainted"); return; }
      const [l, lo, hi] = [S.level[f], S.lower[f], S.upper[f]];
      $("mode").value = !isNaN(l) ? "level" : !isNaN(lo) ? "min" : "max";
      $("level").value = paintedValue(f);
      setTool("brush");
    } else if (S.tool === "mount") {
      if (S.mount.has(plane)) S.mount.delete(plane); else S.mount.add(plane);
      S.mountChanged = true; refresh();
    }
  } catch (error) { message(error.message); stroke = null; }
});
renderer.domElement.addEventListener("pointermove", (event) => {
  if (stroke) {
    const hit = hitAt(event, [meshObject]);
    if (hit) { try { brushAt(hit); refresh(); } catch (error) { message(error.message); } }
  } else if (dragging >= 0) {
    const light = S.lights[dragging], hit = dragHitAt(event, light);
    if (hit) {
      light.position = [hit.point.x, hit.point.y, hit.point.z];
      drawMarkers(); render(); achievedNow();
    }
  }
});
renderer.domElement.addEventListener("pointerup", () => {
  if (stroke) endStroke();
  if (dragging >= 0) { dragging = -1; achievedNow(); }
});

// -- controls -----------------------------------------------------------------------------------------------
function setTool(tool) {
  S.tool = tool;
  document.querySelectorAll("[data-tool]").forEach((b) => b.classList.toggle("active", b.dataset.tool === tool));
}
function setView(view) {
  S.view = view;
  document.querySelectorAll("[data-view]").forEach((b) => b.classList.toggle("active", b.dataset.view === view));
  refresh();
}
document.querySelectorAll("[data-tool]").forEach((b) => b.addEventListener("click", () => setTool(b.dataset.tool)));
document.querySelectorAll("[data-view]").forEach((b) => b.addEventListener("click", () => setView(b.dataset.view)));
$("radius").addEventListener("input", () => { $("radius-value").textContent = $("radius").value; });
$("undo").addEventListener("click", () => replay(S.undo, S.redo, 0));
$("redo").addEventListener("click", () => replay(S.redo, S.undo, 1));
$("clear").addEventListener("click", () => {
  const faces = []; for (let f = 0; f < S.F; f++) if (isPainted(f)) faces.push(f);
  stroke = new Map(); for (const f of faces) setFace(f, [NaN, NaN, NaN]); endStroke();
});
$("part").addEventListener("change", () => {
  const name = $("part").value;
  if (name) { try { fillFaces(S.summary.parts[name]); } catch (error) { message(error.message); } }
  $("part").value = "";
});
$("show-mount").addEventListener("change", refresh);
$("bounces").addEventListener("change", () => { if (S.lights.length) achievedNow(); });
document.addEventListener("keydown", (event) => {
  if (event.target.tagName === "INPUT" || event.target.tagName === "SELECT") return;
  if ((event.ctrlKey || event.metaKey) && event.key === "z") replay(S.undo, S.redo, 0);
  else if ((event.ctrlKey || event.metaKey) && event.key === "y") replay(S.redo, S.undo, 1);
  else {
    const tool = { b: "brush", e: "erase", i: "pick", f: "fill", m: "mount", v: "move", a: "add" }[event.key];
    if (tool) setTool(tool);
  }
});

async function setMidair(heights, stacks) {
  try {
    S.summary = await (await call("/api/midair", { method: "POST", headers: { "Content-Type": "application/json" },
      body: JSON.stringify({ heights, stacks }) })).json();
    S.mount = new Set(S.summary.mount_planes); S.mountFaces = new Set(S.summary.mount_faces); S.mountChanged = false;
    showMidair(); refresh();
  } catch (error) { message(error.message); }
}
$("add-midair").addEventListener("click", () => setMidair([...S.summary.midair, Number($("midair-height").value)], S.summary.stacks));
$("add-stack").addEventListener("click", () => setMidair(S.summary.midair, [...S.summary.stacks, [1.8, 2.6, 0.2]]));
$("clear-midair").addEventListener("click", () => setMidair([], []));

// -- locate: a job on the server, watched over a WebSocket --------------------------------------------------
$("locate").addEventListener("click", async () => {
  message("");
  if (!S.paintedFaces()) { message("paint some surfaces first"); return; }
  const query = new URLSearchParams({ seed: $("seed").value || "0" });
  if ($("power").value) query.set("power", $("power").value);
  if (S.mountChanged) query.set("mount", [...S.mount].join(","));
  try {
    const job = await (await call(`/api/jobs?${query}`, { method: "POST", body: paintMessage() })).json();
    S.job = job.id;
    $("locate").disabled = true; $("cancel").disabled = false;
    watch(job.id);
  } catch (error) { message(error.message); $("locate").disabled = false; $("cancel").disabled = true; }
});
$("cancel").addEventListener("click", async () => {
  if (!S.job) return;
  if (S.socket && S.socket.readyState === WebSocket.OPEN) S.socket.send("cancel");
  else { try { await call(`/api/jobs/${S.job}`, { method: "DELETE" }); } catch (error) { message(error.message); } }
});

function jobState(state) {  // a watched job's state: the progress bar, and the result at its end
  if (state.warning || state.id !== S.job) return;
  $("progress").value = state.fraction ?? 0;
  $("status").textContent = `${state.stage} · ${Math.round(100 * (state.fraction ?? 0))} % · ${(state.elapsed ?? 0).toFixed(1)} s`;
  if (state.status === "running") return;
  $("locate").disabled = false; $("cancel").disabled = true; S.job = null;
  if (state.status === "done") finished(state.result);
  else if (state.status === "cancelled") { $("status").textContent = "cancelled"; $("progress").value = 0; }
  else { $("status").textContent = "failed"; message(state.error); }
}
function watch(id) {  // over a WebSocket; should that fail, by asking every quarter second
  let polling = false;
  const poll = async () => {
    if (polling) return;
    polling = true;
    while (S.job === id) {
      try { jobState(await (await call(`/api/jobs/${id}`)).json()); } catch (error) { message(error.message); return; }
      await new Promise((done) => setTimeout(done, 250));
    }
  };
  const socket = S.socket = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/api/jobs/${id}/watch`);
  socket.onmessage = (event) => jobState(JSON.parse(event.data));
  socket.onerror = socket.onclose = () => { if (S.job === id) poll(); };
}

function finished(result) {
  S.lights = result.lights; S.achieved = Float32Array.from(result.achieved); S.report = result.report;
  S.locateError = result.error; S.received = result.painted_faces; S.selected = -1;
  $("status").textContent = `${result.lights.length} lights · error ${(100 * result.error).toFixed(1)} % at the fit texels · ` +
    `mount: ${result.mount}`;
  setView("achieved");
}

// -- files --------------------------------------------------------------------------------------------------
function download(name, text, type = "application/json") {  // text: a string or a Blob
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name; a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
$("save-spec").addEventListener("click", async () => {
  try { download("paint.json", JSON.stringify(await (await call("/api/spec/save", { method: "POST", body: paintMessage() })).json(), null, 2)); }
  catch (error) { message(error.message); }
});
$("save-lights").addEventListener("click", () => download("lights.json", JSON.stringify({ lights: S.lights }, null, 2)));
$("save-report").addEventListener("click", () => {
  if (!S.report) { message("no report yet: locate or add lights first"); return; }
  download("report.json", JSON.stringify(S.report, null, 2));
});
// The server's exports of the scene with the lights as they are now.
for (const [button, route, name, type] of [["save-rad", "radiance", "scene.rad", "text/plain"],
                                            ["save-glb", "gltf", "scene.glb", "model/gltf-binary"]]) {
  $(button).addEventListener("click", async () => {
    try {
      const blob = await (await call(`/api/export/${route}`, { method: "POST", headers: { "Content-Type": "application/json" },
        body: JSON.stringify({ lights: S.lights }) })).blob();
      download(name, blob, type);
    } catch (error) { message(error.message); }
  });
}
$("load-spec").addEventListener("change", async (event) => {
  const file = event.target.files[0];
  if (!file) return;
  try {
    const buffer = await (await call("/api/spec/load", { method: "POST", headers: { "Content-Type": "application/json" },
      body: await file.text() })).arrayBuffer();
    const values = new Float32Array(buffer, 12, 3 * S.F);
    stroke = new Map();
    for (let f = 0; f < S.F; f++) setFace(f, [values[f], values[S.F + f], values[2 * S.F + f]]);
    endStroke();
  } catch (error) { message(`${file.name}: ${error.message}`); }
  event.target.value = "";
});

// Drop a mesh onto the view to open it.
container.addEventListener("dragover", (event) => { event.preventDefault(); container.classList.add("dropping"); });
container.addEventListener("dragleave", () => container.classList.remove("dropping"));
container.addEventListener("drop", async (event) => {
  event.preventDefault();
  container.classList.remove("dropping");
  const file = event.dataTransfer.files[0];
  if (!file) return;
  $("status").textContent = `opening ${file.name}…`;
  try {
    await call(`/api/scene?name=${encodeURIComponent(file.name)}`, { method: "POST", body: file });
    await loadScene();
    $("status").textContent = `opened ${file.name}`;
  } catch (error) { message(error.message); $("status").textContent = ""; }
});

resize();
loadScene().catch((error) => message(error.message));
