// The 3D view: renderer, camera and orbit controls, the mesh as one triangle soup (a colour per corner),
// the light markers and their picking, the brush outline, the mid-air planes.
import * as THREE from "three";
import { OrbitControls } from "three/addons/controls/OrbitControls.js";
import { acceleratedRaycast, computeBoundsTree, disposeBoundsTree } from "three-mesh-bvh";

THREE.Mesh.prototype.raycast = acceleratedRaycast;
THREE.BufferGeometry.prototype.computeBoundsTree = computeBoundsTree;
THREE.BufferGeometry.prototype.disposeBoundsTree = disposeBoundsTree;

const MARKER_OFFSET = 0.03;  // m: a marker floats this far in front of its surface
const PICK_MARGIN = 4;  // px around a marker's footprint that still picks it
const PICK_MIN = 8;  // px from a marker's centre that picks it however small it is drawn

export const container = document.getElementById("view");
export const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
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
// The left button is the tool's; the right one orbits, the middle one pans, the wheel zooms (the hint says so).
controls.mouseButtons = { LEFT: null, MIDDLE: THREE.MOUSE.PAN, RIGHT: THREE.MOUSE.ROTATE };
export const midairGroup = new THREE.Group();
const markers = new THREE.Group();
scene3.add(midairGroup, markers);
export let meshObject = null;

// The brush's outline: a circle on the surface under the pointer, of the brush's radius.
const ring = new THREE.LineLoop(
  new THREE.BufferGeometry().setFromPoints(Array.from({ length: 64 }, (_, k) =>
    new THREE.Vector3(Math.cos(2 * Math.PI * k / 64), Math.sin(2 * Math.PI * k / 64), 0))),
  new THREE.LineBasicMaterial({ color: 0x1a1a1a, depthTest: false, transparent: true, opacity: 0.8 }));
ring.visible = false;
ring.renderOrder = 2;
scene3.add(ring);

// Drawn once a frame however many changes ask for it (a drag asks on every pointer move).
let frame = null;
export function render() {
  if (frame === null) frame = requestAnimationFrame(() => { frame = null; renderer.render(scene3, camera); });
}
export function resize() {
  const w = container.clientWidth, h = container.clientHeight;
  renderer.setSize(w, h);
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  render();
}
window.addEventListener("resize", resize);
controls.addEventListener("change", render);

// The mesh from the server's arrays: a triangle soup in face order, so face f's corners are 3f..3f+2.
export function setMesh(vertices, faces) {
  const F = faces.length / 3, positions = new Float32Array(9 * F);
  const centroid = new Float32Array(3 * F), faceNormal = new Float32Array(3 * F);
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
  return { centroid, faceNormal };
}

// Colours: corner (f, k) of the soup takes colour(f, k) ([r, g, b] in 0..1).
export function setColours(F, colour) {
  const array = meshObject.geometry.attributes.color.array;
  for (let f = 0; f < F; f++) for (let k = 0; k < 3; k++) array.set(colour(f, k), 9 * f + 3 * k);
  meshObject.geometry.attributes.color.needsUpdate = true;
}
export function colourAt(f, k) { return Array.from(meshObject.geometry.attributes.color.array.slice(9 * f + 3 * k, 9 * f + 3 * k + 3)); }

export function placeCamera(bounds) {
  const lo = new THREE.Vector3(...bounds[0]), hi = new THREE.Vector3(...bounds[1]);
  const centre = lo.clone().add(hi).multiplyScalar(0.5), size = hi.clone().sub(lo);
  const reach = Math.max(size.x, size.y, size.z);
  controls.target.copy(centre);
  camera.position.set(centre.x - 0.35 * reach, centre.y - 0.95 * reach, centre.z + 1.1 * reach);
  camera.far = 20 * reach;
  controls.update();
  resize();
}

export function showMidair(summary) {
  midairGroup.clear();
  const [lo, hi] = summary.bounds;
  const heights = summary.plane_heights.slice(summary.mesh_planes);
  heights.forEach((h, k) => {
    const quad = new THREE.Mesh(new THREE.PlaneGeometry(hi[0] - lo[0], hi[1] - lo[1]),
      new THREE.MeshBasicMaterial({ color: 0x5a8fd8, transparent: true, opacity: 0.12, side: THREE.DoubleSide, depthWrite: false }));
    quad.position.set((lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2] + h);
    quad.userData.plane = summary.mesh_planes + k;
    midairGroup.add(quad);
  });
  return heights;
}

// -- rays from the pointer -----------------------------------------------------------------------------------
export const raycaster = new THREE.Raycaster();
raycaster.firstHitOnly = true;
const pointer = new THREE.Vector2();
export function hitsAt(x, y, objects) {  // what the ray through page pixel (x, y) meets, nearest first
  const rect = renderer.domElement.getBoundingClientRect();
  pointer.set(((x - rect.left) / rect.width) * 2 - 1, -((y - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(pointer, camera);
  return raycaster.intersectObjects(objects, true);
}
export function hitAt(x, y, objects) { return hitsAt(x, y, objects)[0] || null; }
export function screenOf(p) {  // a point (m) in page pixels
  const v = new THREE.Vector3(...p).project(camera), rect = renderer.domElement.getBoundingClientRect();
  return [rect.left + (v.x + 1) / 2 * rect.width, rect.top + (1 - v.y) / 2 * rect.height];
}

// -- light markers -------------------------------------------------------------------------------------------
function markerFrame(light) {  // centre, the two axes of its square (m), its half size
  const n = new THREE.Vector3(...light.normal);
  const q = new THREE.Quaternion().setFromUnitVectors(new THREE.Vector3(0, 0, 1), n);
  return { centre: new THREE.Vector3(...light.position).addScaledVector(n, MARKER_OFFSET), q,
           u: new THREE.Vector3(1, 0, 0).applyQuaternion(q), v: new THREE.Vector3(0, 1, 0).applyQuaternion(q),
           half: Math.max(light.size, 0.25) / 2 };
}
export function drawMarkers(lights, selected) {
  markers.clear();
  lights.forEach((light, k) => {
    const frame = markerFrame(light), size = 2 * frame.half;
    const marker = new THREE.Mesh(new THREE.BoxGeometry(size, size, 0.06),
      new THREE.MeshBasicMaterial({ color: k === selected ? 0xff4081 : 0xffd400 }));
    marker.add(new THREE.LineSegments(new THREE.EdgesGeometry(marker.geometry), new THREE.LineBasicMaterial({ color: 0x222222 })));
    marker.position.copy(frame.centre);
    marker.quaternion.copy(frame.q);
    markers.add(marker);
  });
}
export function markerCount() { return markers.children.length; }

// The light whose marker is drawn under page pixel (x, y), or -1: the marker's square as projected on the
// screen (a few pixels around it), nearest the camera first, not hidden behind a surface.
export function markerAt(lights, x, y) {
  const surface = meshObject ? hitAt(x, y, [meshObject]) : null;
  let best = -1, bestDepth = Infinity;
  lights.forEach((light, k) => {
    const { centre, u, v, half } = markerFrame(light);
    const corners = [[-1, -1], [1, -1], [1, 1], [-1, 1]].map(([a, b]) =>
      screenOf(centre.clone().addScaledVector(u, a * half).addScaledVector(v, b * half).toArray()));
    const middle = screenOf(centre.toArray());
    const inside = insideQuad(corners, x, y) || edgeDistance(corners, x, y) <= PICK_MARGIN ||
      Math.hypot(middle[0] - x, middle[1] - y) <= PICK_MIN;
    const depth = centre.distanceTo(camera.position);
    const ahead = centre.clone().project(camera).z < 1;
    if (inside && ahead && depth < bestDepth && !(surface && surface.distance < depth - 0.1)) { best = k; bestDepth = depth; }
  });
  return best;
}
function insideQuad(p, x, y) {  // a convex polygon, either winding
  let sign = 0;
  for (let i = 0; i < p.length; i++) {
    const [ax, ay] = p[i], [bx, by] = p[(i + 1) % p.length];
    const cross = (bx - ax) * (y - ay) - (by - ay) * (x - ax);
    if (cross !== 0) { if (sign && Math.sign(cross) !== sign) return false; sign = Math.sign(cross); }
  }
  return true;
}
function edgeDistance(p, x, y) {
  let best = Infinity;
  for (let i = 0; i < p.length; i++) {
    const [ax, ay] = p[i], [bx, by] = p[(i + 1) % p.length];
    const dx = bx - ax, dy = by - ay, t = Math.max(0, Math.min(1, ((x - ax) * dx + (y - ay) * dy) / Math.max(dx * dx + dy * dy, 1e-12)));
    best = Math.min(best, Math.hypot(ax + t * dx - x, ay + t * dy - y));
  }
  return best;
}

// -- the brush outline ---------------------------------------------------------------------------------------
export function showBrush(point, normal, radius) {
  const n = new THREE.Vector3(...normal);
  ring.position.copy(point).addScaledVector(n, 0.005);
  ring.quaternion.setFromUnitVectors(new THREE.Vector3(0, 0, 1), n);
  ring.scale.setScalar(radius);
  ring.visible = true;
  render();
}
export function hideBrush() { if (ring.visible) { ring.visible = false; render(); } }
export function brushOutline() { return { visible: ring.visible, centre: ring.position.toArray(), radius: ring.scale.x }; }
export function cameraState() { return { position: camera.position.toArray(), target: controls.target.toArray() }; }
