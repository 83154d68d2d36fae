// torchlight studio: paint the light you want per mesh face, locate luminaires, edit them and see.
// The server holds the scene and keeps what this page paints, shows and chooses (a reload loses nothing);
// this page holds the paint (level, minimum, maximum per face, lux, NaN = not given) and sends it as one
// binary message (TLPAINT1), exactly what `locate` gets.
import * as THREE from "three";
import * as view from "./view.js";
import { History, snapshotEdit } from "./history.js";
import { diverging, drawLegend, scaleTop, turbo } from "./colours.js";
import { decodePaint, emptyPaint, encodePaint, faceOf, isPainted, paintedCount, paintedValue,
         setFaceTo } from "./paint.js";

const $ = (id) => document.getElementById(id);
const UNPAINTED = [0.62, 0.62, 0.60];
const MOUNT_TINT = [0.55, 0.75, 0.95];
const MESSAGE_SECONDS = 10;  // a message stays this long (or until the next action)

// Everything the page knows, on window.studio for the console (and the browser test).
const S = window.studio = {
  ready: false, summary: null, F: 0, ...emptyPaint(0), mountState: new Map(), lights: [], achieved: null, corners: null,
  report: null, deviation: null, locateError: null, received: null, view: "painted", tool: "brush", job: null, selected: -1,
  vmax: null, requests: 0,
};
const history = new History(() => {
  $("undo").disabled = !history.done.length;
  $("redo").disabled = !history.undone.length;
});
S.history = () => history.kinds();
let centroid = null, faceNormal = null;

// Messages show over the view, where the eye is (not at the bottom of the panel).
let messageTimer = null;
function message(text) {
  const box = $("message");
  box.textContent = text || "";
  box.hidden = !text;
  clearTimeout(messageTimer);
  if (text) messageTimer = setTimeout(() => message(""), 1000 * MESSAGE_SECONDS);
}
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
const json = (body) => ({ method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
// Calls of `work` run one at a time; those made meanwhile run it once more, after (the latest state wins).
function latest(work) {
  let busy = false, again = false;
  return async function run() {
    if (busy) { again = true; return; }
    busy = true;
    try { await work(); } catch (error) { message(error.message); } finally {
      busy = false;
      if (again) { again = false; run(); }
    }
  };
}

// -- the scene, and what the server kept of this scene's session ------------------------------------------
async function loadScene() {
  S.ready = false;
  const summary = await (await call("/api/scene")).json();
  const buffer = await (await call("/api/scene/mesh")).arrayBuffer();
  const head = new DataView(buffer);
  if (new TextDecoder().decode(new Uint8Array(buffer, 0, 8)) !== "TLMESH01") throw new Error("the server sent no TLMESH01 mesh");
  const V = head.getUint32(8, true), F = head.getUint32(12, true);
  const vertices = new Float32Array(buffer.slice(16, 16 + 12 * V));
  const faces = new Uint32Array(buffer.slice(16 + 12 * V, 16 + 12 * V + 12 * F));
  ({ centroid, faceNormal } = view.setMesh(vertices, faces));
  Object.assign(S, { summary, F, ...emptyPaint(F), lights: [], achieved: null, corners: null, report: null, deviation: null,
                     locateError: null, received: null, selected: -1 });
  history.clear();
  clearDesign();
  newMount(summary);
  $("scene-name").textContent = `${summary.source}: ${F} faces, ${summary.planes} planes`;
  const part = $("part");
  part.innerHTML = '<option value="">(fill a named part)</option>';
  for (const name of Object.keys(summary.parts || {})) part.add(new Option(name, name));
  view.placeCamera(summary.bounds);
  showMidair();
  await resume();
  refresh();
  S.ready = true;
}
// A page opened (or reloaded) takes up the paint, lights and mount the server kept, and a running locate.
async function resume() {
  const painted = await call("/api/paint");
  if (painted.status === 200) Object.assign(S, decodePaint(await painted.arrayBuffer(), S.F));
  const session = await (await call("/api/session")).json();
  S.lights = session.lights;
  if (session.mount) {
    S.mountState = new Map([...session.mount.planes.map((p) => [p, "default"]), ...session.mount.whole.map((p) => [p, "whole"])]);
  }
  if (S.lights.length) achievedNow();
  if (session.job) adopt(session.job);
}
function showMidair() {
  const heights = view.showMidair(S.summary);
  $("midair-list").textContent = heights.length ? "mid-air: " + heights.map((h) => h.toFixed(2) + " m").join(", ") : "";
}

// -- what is shown: colours, legend, markers, the lights table, the numbers ---------------------------------
function cornerValue(f, k) {  // the achieved light at face f's corner k: its (vertex, plane) pair's, else the face's
  return S.corners ? S.corners[S.summary.corner_point[3 * f + k]] : S.achieved[f];
}
function refresh() {
  if (!view.meshObject || !S.summary) return;
  S.vmax = scaleTop(S);
  const top = S.vmax || 1, showMount = $("show-mount").checked;
  const achieved = S.view === "achieved" && S.achieved, difference = S.view === "difference" && S.achieved;
  view.setColours(S.F, (f, k) => {
    if (achieved) return turbo(cornerValue(f, k) / top);
    if (difference) return isPainted(S, f) && S.deviation ? diverging((S.deviation[f] ?? 0) / 0.5) : UNPAINTED;
    if (!isPainted(S, f)) return showMount && onMountFace(f) ? MOUNT_TINT : UNPAINTED;
    const rgb = turbo(paintedValue(S, f) / top);
    if (isNaN(S.level[f]) && !isNaN(S.lower[f]) && isNaN(S.upper[f])) return rgb.map((v) => 0.6 * v + 0.4);  // at least: lighter
    if (isNaN(S.level[f]) && isNaN(S.lower[f])) return rgb.map((v) => 0.6 * v);  // at most: darker
    return rgb;
  });
  drawLegend(S, difference);
  view.drawMarkers(S.lights, S.selected);
  drawTable();
  drawBars();
  $("paint-count").textContent = `${paintedCount(S)} faces painted`;
  $("mount-count").textContent = `mount: ${mountChanged() ? S.mountState.size + " planes (chosen here)" : S.summary.mount}`;
  $("error-line").textContent = errorLine();
  view.render();
}
// The one line of numbers: the lights shown now and their report's error (no second, older figure).
function errorLine() {
  const n = S.lights.length, lm = Math.round(S.lights.reduce((sum, light) => sum + light.power, 0));
  if (!n && !S.report) return "";
  const lights = `${n} light${n === 1 ? "" : "s"}, ${lm} lm`;
  if (!S.report) return `${lights} · nothing painted: no error to judge`;
  return `${lights} · painted-area error ${(100 * S.report.error).toFixed(1)} % (relative RMSE), ` +
    `${(100 * S.report.within).toFixed(0)} % of the painted area within ±20 %`;
}
function drawBars() {
  const bars = $("bars");
  bars.innerHTML = "";
  if (!S.report) return;
  const pc = (x) => `${(100 * x).toFixed(0)}%`;
  for (const r of S.report.regions) {
    const div = document.createElement("div");
    div.className = "bar";
    div.innerHTML = `<div></div><div class="track"><div class="within" style="width:${pc(r.within)}"></div>` +
      `<div class="below" style="width:${pc(r.below)}"></div><div class="above" style="width:${pc(r.above)}"></div></div>`;
    div.firstChild.textContent = `${r.name}: mean ${r.mean.toFixed(0)} lx, U0 ${r.u0.toFixed(2)}, ${pc(r.within)} within ±20 %`;
    bars.appendChild(div);
  }
}
function drawTable() {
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
      if (!(v > 0) || !Number.isFinite(v)) {  // refused: the box shows the power the light keeps
        message(`a light's power must be a positive number of lumens; light ${k + 1} keeps ${Math.round(light.power)} lm`);
        power.value = Math.round(light.power);
        return;
      }
      editLights("power", () => {  // (a design's output and watts were those of its own power)
        S.lights[k].power = v;
        for (const stale of ["output", "watts", "maintained_power"]) delete S.lights[k][stale];
      });
    });
    row.insertCell().appendChild(power);
    const del = document.createElement("button");
    del.textContent = "×"; del.title = "delete this light";
    del.addEventListener("click", () => editLights("delete light", () => { S.lights.splice(k, 1); S.selected = -1; }));
    row.insertCell().appendChild(del);
  });
}

// Edits ask for the achieved view (the server keeps the lights for a page opened later).
const achievedNow = latest(async () => {
  const light = $("total").checked ? "total=true" : "bounces=0";  // the finished room's light, or direct
  const answer = await (await call(`/api/achieved?${light}`, json({ lights: S.lights }))).json();
  S.achieved = Float32Array.from(answer.achieved);
  S.corners = Float32Array.from(answer.corners);
  S.report = answer.report || null;
  S.deviation = answer.deviation || null;  // per face, relative to what it asks (the intent's, on the server)
  if (S.view === "painted") setView("achieved"); else refresh();
});

// -- edits, each one entry of the history -----------------------------------------------------------------
function setLights(lights) { S.lights = lights; S.selected = Math.min(S.selected, lights.length - 1); achievedNow(); refresh(); }
function pushLights(kind, before) { history.push(snapshotEdit(kind, before, structuredClone(S.lights), setLights)); }
function editLights(kind, change) {
  const before = structuredClone(S.lights);
  change();
  pushLights(kind, before);
  achievedNow();
  refresh();
}

let stroke = null;  // Map face -> [old, new] paint ([level, lower, upper, region]) of the stroke under way
function setFace(f, quad) {
  if (!stroke.has(f)) stroke.set(f, [faceOf(S, f), null]);
  setFaceTo(S, f, quad);
  stroke.get(f)[1] = quad;
}
function brushQuad() {
  if (S.tool === "erase") return [NaN, NaN, NaN, -1];
  const v = Number($("level").value);
  if (!(v >= 0)) throw new Error("the level must be a number of lux >= 0");
  const mode = $("mode").value;
  return mode === "level" ? [v, NaN, NaN, -1] : mode === "min" ? [NaN, v, NaN, -1] : [NaN, NaN, v, -1];
}
function brushAt(hit) {  // faces of the hit plane within the radius of the hit point (three-mesh-bvh shapecast)
  const r = Number($("radius").value), plane = S.summary.face_plane[hit.faceIndex], quad = brushQuad();
  const sphere = new THREE.Sphere(hit.point, r), closest = new THREE.Vector3();
  view.meshObject.geometry.boundsTree.shapecast({
    intersectsBounds: (box) => sphere.intersectsBox(box),
    intersectsTriangle: (tri, f) => {
      if (S.summary.face_plane[f] === plane && tri.closestPointToPoint(sphere.center, closest).distanceTo(sphere.center) <= r) setFace(f, quad);
    },
  });
  setFace(hit.faceIndex, quad);
}
function fillFaces(faces) {
  stroke = new Map();
  const quad = brushQuad();
  for (const f of faces) setFace(f, quad);
  endStroke();
}
function endStroke() {
  if (stroke && stroke.size) {
    const done = stroke;
    const apply = (which) => { for (const [f, pair] of done) setFaceTo(S, f, pair[which]); sendPaint(); refresh(); };
    history.push({ kind: "paint", undo: () => apply(0), redo: () => apply(1) });
    sendPaint();
  }
  stroke = null;
  refresh();
}
// What edits' reports judge against, and what a page opened later takes up.
const sendPaint = latest(async () => {
  await call("/api/paint", { method: "PUT", body: encodePaint(S) });
  if (S.lights.length) achievedNow();
});

// The mount: per plane "default" (the CLI's rules there: a wall from 1.8 m; all of a plane they give none)
// or "whole"; planes not in the map carry no light.
function newMount(summary) {
  S.defaultPlanes = new Set(summary.mount_planes);
  S.mountFaces = new Set(summary.mount_faces);
  S.mountState = new Map(summary.mount_planes.map((p) => [p, "default"]));
}
function onMountFace(f) {
  const p = S.summary.face_plane[f], how = S.mountState.get(p);
  return how === "whole" || (how === "default" && (!S.defaultPlanes.has(p) || S.mountFaces.has(f)));
}
function mountChanged() {
  return S.mountState.size !== S.defaultPlanes.size || [...S.mountState].some(([p, how]) => how !== "default" || !S.defaultPlanes.has(p));
}
function mountChoice() {  // what the server gets: null for the default
  if (!mountChanged()) return null;
  const planes = [...S.mountState].filter(([, how]) => how === "default").map(([p]) => p);
  return { planes, whole: [...S.mountState].filter(([, how]) => how === "whole").map(([p]) => p) };
}
// A click on a mount face takes its plane off; on a face that is not (yet) one, puts the plane back as the
// rules have it, or, where it is on already (below a wall's band), makes all of it a mount.
function toggleMount(f) {
  const p = S.summary.face_plane[f], before = new Map(S.mountState);
  if (onMountFace(f)) S.mountState.delete(p);
  else S.mountState.set(p, !S.mountState.has(p) && S.defaultPlanes.has(p) ? "default" : "whole");
  history.push(snapshotEdit("mount", before, new Map(S.mountState), setMount));
  sendMount();
  refresh();
}
function setMount(state) { S.mountState = state; sendMount(); refresh(); }
const sendMount = latest(async () => {
  await call("/api/mount", { ...json(mountChoice() || {}), method: "PUT" });
});

// -- the pointer ----------------------------------------------------------------------------------------------
function onMount(hit) {  // the plane a light may sit on at this hit, or null
  if (hit.object !== view.meshObject) return S.mountState.has(hit.object.userData.plane) ? hit.object.userData.plane : null;
  return onMountFace(hit.faceIndex) ? S.summary.face_plane[hit.faceIndex] : null;
}
// Where a light may go under the pointer: the first mount surface hit from the front, else the first hit
// from behind (the page hides the surfaces facing away from the camera: a ceiling seen from above).
function mountHitAt(x, y) {
  const mesh = view.meshObject, raycaster = view.raycaster;
  mesh.material.side = THREE.DoubleSide;
  raycaster.firstHitOnly = false;
  let hits;
  try { hits = view.hitsAt(x, y, [mesh, ...view.midairGroup.children]); } finally { mesh.material.side = THREE.FrontSide; raycaster.firstHitOnly = true; }
  const usable = hits.filter((h) => onMount(h) !== null);
  const facing = (h) => h.object !== mesh || new THREE.Vector3().fromArray(faceNormal, 3 * h.faceIndex).dot(raycaster.ray.direction) < 0;
  return usable.find(facing) || usable[0] || null;
}
// Dragging keeps a light on its own plane: the pointer's ray meets that plane, on a mount face of it.
function dragHitAt(x, y, light) {
  view.hitsAt(x, y, []);  // aims the ray
  const plane = new THREE.Plane().setFromNormalAndCoplanarPoint(new THREE.Vector3(...light.normal), new THREE.Vector3(...light.position));
  const point = view.raycaster.ray.intersectPlane(plane, new THREE.Vector3());
  if (!point || light.plane >= S.summary.mesh_planes) return point;
  const sphere = new THREE.Sphere(point, 0.01), closest = new THREE.Vector3();
  let found = false;
  view.meshObject.geometry.boundsTree.shapecast({
    intersectsBounds: (box) => sphere.intersectsBox(box),
    intersectsTriangle: (tri, f) => {
      if (!found && S.summary.face_plane[f] === light.plane && onMountFace(f) &&
          tri.closestPointToPoint(point, closest).distanceTo(point) <= sphere.radius) found = true;
    },
  });
  return found ? point : null;
}
function lightAt(hit, plane) {
  const n = hit.object === view.meshObject ? Array.from(faceNormal.subarray(3 * hit.faceIndex, 3 * hit.faceIndex + 3)) : [0, 0, -1];
  return { position: [hit.point.x, hit.point.y, hit.point.z], normal: n, plane };
}
const isField = (element) => element && (element.tagName === "INPUT" || element.tagName === "SELECT");

let drag = null;  // the light being dragged: { k, before (the lights), moved }
const canvas = view.renderer.domElement;
canvas.addEventListener("pointerdown", (event) => {
  if (event.button !== 0 || !view.meshObject) return;
  if (isField(document.activeElement)) document.activeElement.blur();  // keys (Ctrl+Z) are the studio's again
  message("");
  const x = event.clientX, y = event.clientY;
  try {
    if (S.tool === "move" || S.tool === "add") {
      const k = view.markerAt(S.lights, x, y);
      if (k >= 0) {
        S.selected = k; drag = { k, before: structuredClone(S.lights), moved: false };
        refresh(); canvas.setPointerCapture(event.pointerId); return;
      }
      if (S.tool === "add") {
        const hit = mountHitAt(x, y), plane = hit && onMount(hit);
        if (!hit) { message("a light goes on a mount surface (tinted blue; toggle with the Mount tool)"); return; }
        const powers = S.lights.map((l) => l.power).sort((a, b) => a - b);
        editLights("add light", () => {
          S.lights.push({ ...lightAt(hit, plane), power: powers.length ? powers[powers.length >> 1] : 1000, size: 0.2 });
          S.selected = S.lights.length - 1;
        });
      }
      return;
    }
    const hit = view.hitAt(x, y, [view.meshObject]);
    if (!hit) return;
    const f = hit.faceIndex, plane = S.summary.face_plane[f];
    if (S.tool === "brush" || S.tool === "erase") {
      stroke = new Map(); brushAt(hit); refresh(); canvas.setPointerCapture(event.pointerId);
    } else if (S.tool === "fill") {
      fillFaces(S.summary.face_plane.flatMap((p, k) => (p === plane ? [k] : [])));
    } else if (S.tool === "pick") {
      if (!isPainted(S, f)) { message("that face is unpainted"); return; }
      $("mode").value = !isNaN(S.level[f]) ? "level" : !isNaN(S.lower[f]) ? "min" : "max";
      $("level").value = paintedValue(S, f);
      setTool("brush");
    } else if (S.tool === "mount") {
      toggleMount(f);
    }
  } catch (error) { message(error.message); stroke = null; }
});
canvas.addEventListener("pointermove", (event) => {
  const x = event.clientX, y = event.clientY;
  if (drag) {
    const light = S.lights[drag.k], point = dragHitAt(x, y, light);
    if (point) { light.position = point.toArray(); drag.moved = true; view.drawMarkers(S.lights, S.selected); view.render(); achievedNow(); }
    return;
  }
  const hit = (S.tool === "brush" || S.tool === "erase") && view.meshObject ? view.hitAt(x, y, [view.meshObject]) : null;
  if (hit) view.showBrush(hit.point, Array.from(faceNormal.subarray(3 * hit.faceIndex, 3 * hit.faceIndex + 3)), Number($("radius").value));
  else view.hideBrush();
  if (stroke && hit) { try { brushAt(hit); refresh(); } catch (error) { message(error.message); } }
});
canvas.addEventListener("pointerup", () => {
  if (stroke) endStroke();
  if (drag) {
    if (drag.moved) { pushLights("move light", drag.before); refresh(); }
    drag = null;
  }
});
canvas.addEventListener("pointerleave", () => view.hideBrush());

// -- controls -----------------------------------------------------------------------------------------------
function setTool(tool) {
  S.tool = tool;
  if (tool !== "brush" && tool !== "erase") view.hideBrush();
  document.querySelectorAll("[data-tool]").forEach((b) => b.classList.toggle("active", b.dataset.tool === tool));
}
function setView(name) {
  S.view = name;
  document.querySelectorAll("[data-view]").forEach((b) => b.classList.toggle("active", b.dataset.view === name));
  refresh();
}
document.querySelectorAll("[data-tool]").forEach((b) => b.addEventListener("click", () => setTool(b.dataset.tool)));
document.querySelectorAll("[data-view]").forEach((b) => b.addEventListener("click", () => setView(b.dataset.view)));
$("radius").addEventListener("input", () => { $("radius-value").textContent = $("radius").value; });
$("undo").addEventListener("click", () => history.undo());
$("redo").addEventListener("click", () => history.redo());
$("clear").addEventListener("click", () => {
  stroke = new Map();
  for (let f = 0; f < S.F; f++) if (isPainted(S, f)) setFace(f, [NaN, NaN, NaN, -1]);
  endStroke();
});
$("part").addEventListener("change", () => {
  const name = $("part").value;
  if (name) { try { fillFaces(S.summary.parts[name]); } catch (error) { message(error.message); } }
  $("part").value = "";
});
$("show-mount").addEventListener("change", refresh);
$("total").addEventListener("change", () => { if (S.lights.length) achievedNow(); });
// Capture: the studio's history takes Ctrl+Z and Ctrl+Y before a focused field's own undo can.
document.addEventListener("keydown", (event) => {
  const ctrl = event.ctrlKey || event.metaKey, key = event.key.toLowerCase();
  if (ctrl && (key === "z" || key === "y")) {
    event.preventDefault();
    if (isField(document.activeElement)) document.activeElement.blur();  // a change typed there is an edit first
    if (key === "y" || event.shiftKey) history.redo(); else history.undo();
    return;
  }
  if (isField(event.target) || ctrl || event.altKey) return;
  const tool = { b: "brush", e: "erase", i: "pick", f: "fill", m: "mount", v: "move", a: "add" }[key];
  if (tool) setTool(tool);
}, true);

async function setMidair(heights, stacks) {
  try {
    S.summary = await (await call("/api/midair", json({ heights, stacks }))).json();
    newMount(S.summary);
    showMidair(); refresh();
  } catch (error) { message(error.message); }
}
$("add-midair").addEventListener("click", () => setMidair([...S.summary.midair, Number($("midair-height").value)], S.summary.stacks));
$("add-stack").addEventListener("click", () => setMidair(S.summary.midair, [...S.summary.stacks, [1.8, 2.6, 0.2]]));
$("clear-midair").addEventListener("click", () => setMidair([], []));

// -- locate: a job on the server, watched over a WebSocket --------------------------------------------------
$("locate").addEventListener("click", async () => {
  message("");
  if (!paintedCount(S)) { message("paint some surfaces first"); return; }
  const query = new URLSearchParams({ seed: $("seed").value || "0" }), mount = mountChoice();
  if ($("power").value) query.set("power", $("power").value);
  if (mount && !mount.planes.length && !mount.whole.length) { message("no mount surface: toggle one with the Mount tool"); return; }
  if (mount) { query.set("mount", mount.planes.join(",")); query.set("whole", mount.whole.join(",")); }
  try {
    adopt(await (await call(`/api/jobs?${query}`, { method: "POST", body: encodePaint(S) })).json());
  } catch (error) { message(error.message); }
});
$("cancel").addEventListener("click", async () => {
  if (!S.job) return;
  if (S.socket && S.socket.readyState === WebSocket.OPEN) S.socket.send("cancel");
  else { try { await call(`/api/jobs/${S.job}`, { method: "DELETE" }); } catch (error) { message(error.message); } }
});
function adopt(state) {  // a running job, this page's or one a page before it started: watched, cancellable
  S.job = state.id;
  $("locate").disabled = true; $("cancel").disabled = false;
  jobState(state);
  watch(state.id);
}
function jobState(state) {  // a watched job's state: the progress bar, and the result at its end
  if (state.warning || state.id !== S.job) return;
  $("progress").value = state.fraction ?? 0;
  const seconds = `${(state.elapsed ?? 0).toFixed(1)} s`;
  $("status").textContent = `${state.stage} · ${Math.round(100 * (state.fraction ?? 0))} % · ${seconds}`;
  if (state.status === "running") return;
  $("locate").disabled = false; $("cancel").disabled = true; S.job = null;
  if (state.status === "done") finished(state.result, seconds);
  else if (state.status === "cancelled") { $("status").textContent = `cancelled after ${seconds}`; $("progress").value = 0; }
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
function finished(result, seconds) {  // the lights found replace those shown: one edit, undone by Ctrl+Z
  const before = structuredClone(S.lights);
  Object.assign(S, { lights: result.lights, achieved: Float32Array.from(result.achieved), corners: Float32Array.from(result.corners),
                     report: result.report, locateError: result.error, received: result.painted_faces, selected: -1 });
  pushLights("locate", before);
  $("status").textContent = `located in ${seconds} · mount: ${result.mount}`;
  setView("achieved");
}

// -- a design for requirements: the compliance table, the watts and the plan --------------------------------
function clearDesign() {  // a new scene: no design, no plan, no spec file chosen
  S.design = null;
  $("compliance").hidden = true;
  $("compliance").tBodies[0].innerHTML = "";
  $("plan-link").hidden = true;
  $("plan").removeAttribute("src");
  $("design-file").value = "";
  $("design-summary").textContent = "a design meets requirements (Ēm, U0 per region) with the fewest luminaires";
}
function showDesign(answer) {
  S.design = answer;
  const body = $("compliance").tBodies[0];
  body.innerHTML = "";
  for (const row of answer.compliance) {
    const tr = body.insertRow();
    tr.className = row.pass ? "pass" : "fail";
    for (const text of [row.region, row.text, row.achieved == null ? "–" : Number(row.achieved).toPrecision(3),
                        row.pass ? "pass" : "FAIL"]) tr.insertCell().textContent = text;
  }
  $("compliance").hidden = false;
  const met = answer.compliance.filter((row) => row.pass).length;
  const perArea = answer.watts_per_m2 == null ? "" : `, ${answer.watts_per_m2.toFixed(2)} W/m² of ${answer.floor_m2.toFixed(0)} m² floor`;
  const watts = answer.total_watts == null ? "watts unknown" : `${Math.round(answer.total_watts)} W${perArea}`;
  $("design-summary").textContent = `${answer.luminaires} luminaires${answer.product ? " of " + answer.product : ""}, ` +
    `${watts} · ${met} of ${answer.compliance.length} requirements met (maintained, MF ${answer.maintenance_factor})` +
    (answer.poor ? ` · ${answer.poor}` : "");
  const url = `/api/design/plan.png?at=${Date.now()}`;
  $("plan").src = url;
  $("plan-link").href = url;
  $("plan-link").hidden = false;
}
$("design").addEventListener("click", async () => {
  let spec = $("design-spec").value;
  const file = $("design-file").files[0];  // (read now: the spec as it is when Design is pressed)
  if (file) {
    try { spec = JSON.parse(await file.text()); } catch (error) { message(`${file.name}: not valid JSON (${error.message})`); return; }
  }
  const maintenance = Number($("maintenance").value);
  $("design").disabled = true;
  $("design-summary").textContent = "designing…";
  try {
    const answer = await (await call("/api/design", json({ spec, maintenance }))).json();
    showDesign(answer);
    const before = structuredClone(S.lights);
    Object.assign(S, { lights: answer.lights, achieved: Float32Array.from(answer.achieved),
                       corners: Float32Array.from(answer.corners), report: null, deviation: null, selected: -1 });
    pushLights("design", before);
    $("total").checked = true;  // edits after it are shown in the light it was designed in
    setView("achieved");
  } catch (error) {
    message(error.message);
    $("design-summary").textContent = "";
  } finally { $("design").disabled = false; }
});

// -- files --------------------------------------------------------------------------------------------------
function download(name, text, type = "application/json") {  // text: a string or a Blob
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name; a.click();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
$("save-spec").addEventListener("click", async () => {
  try { download("paint.json", JSON.stringify(await (await call("/api/spec/save", { method: "POST", body: encodePaint(S) })).json(), null, 2)); }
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
    try { download(name, await (await call(`/api/export/${route}`, json({ lights: S.lights }))).blob(), type); }
    catch (error) { message(error.message); }
  });
}
// A spec's paint is one edit; its faces keep its rules' names (appended: older edits keep theirs).
$("load-spec").addEventListener("change", async (event) => {
  const file = event.target.files[0];
  if (!file) return;
  try {
    const buffer = await (await call("/api/spec/load", { method: "POST", headers: { "Content-Type": "application/json" },
      body: await file.text() })).arrayBuffer();
    const paint = decodePaint(buffer, S.F), offset = S.names.length;
    S.names = [...S.names, ...paint.names];
    stroke = new Map();
    for (let f = 0; f < S.F; f++) {
      setFace(f, [paint.level[f], paint.lower[f], paint.upper[f], paint.region[f] >= 0 ? paint.region[f] + offset : -1]);
    }
    endStroke();
  } catch (error) { message(`${file.name}: ${error.message}`); }
  event.target.value = "";
});

// Drop a mesh onto the view to open it.
const container = view.container;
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

// For the console and the browser test: where things are drawn and what the page holds.
Object.assign(S, {
  screenOf: view.screenOf, markerCount: view.markerCount, brushOutline: view.brushOutline, colourAt: view.colourAt,
  cameraState: view.cameraState, paintedFaces: () => paintedCount(S),
  paintMessage: () => encodePaint(S), isMountFace: onMountFace, mountChoice, markerAt: (x, y) => view.markerAt(S.lights, x, y),
  faceGeometry: () => ({ centroid: Array.from(centroid), normal: Array.from(faceNormal) }),
  faceAt: (x, y) => { const hit = view.meshObject && view.hitAt(x, y, [view.meshObject]); return hit ? hit.faceIndex : -1; },
});

view.resize();
loadScene().catch((error) => message(error.message));
