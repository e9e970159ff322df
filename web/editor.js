// The page of `probedeform edit`: the input's preview points, each probe as a gizmo with its
// rest and posed frames and its radius, a panel, a timeline, undo/redo and save. The rig is
// held as the JSON object read from the file and changed in place, so keys the editor does
// not know (notes, weights.curve, attributes, ...) are saved as they were. Every evaluation
// (posed frames between keys, the deformation, the weights) is the server's, the same code
// as `probedeform deform`.
import * as THREE from 'three';
import { OrbitControls } from './OrbitControls.js';
import { TransformControls } from './TransformControls.js';

const $ = (id) => document.getElementById(id);
const status = (text) => { $('status').textContent = text; };

async function request(path, body) {
  const response = await fetch('api/' + path, body === undefined ? {} : { method: 'POST', body });
  if (!response.ok) throw new Error(await response.text());
  return response;
}
const floats = async (response) => new Float32Array(await response.arrayBuffer());
const rounded = (x) => Number(x.toPrecision(12));

// The input's triangles as indices into the preview's points, or none: api/faces is empty
// where the input is not a whole mesh, and a server without it answers 404. An answer that
// is not whole triangles of the points is not drawn, and `problem` says why.
async function triangles(count) {
  const none = (problem) => ({ indices: new Uint32Array(0), problem });
  const response = await fetch('api/faces');
  if (response.status === 404) return none('');
  if (!response.ok) return none(`api/faces: ${response.status} ${await response.text()}`);
  const bytes = await response.arrayBuffer();
  const indices = new Uint32Array(bytes, 0, Math.floor(bytes.byteLength / 4));
  if (bytes.byteLength % 12 !== 0 || indices.some((i) => i >= count)) {
    return none(`api/faces: ${bytes.byteLength} bytes are not triangles of the ${count.toLocaleString()} points`);
  }
  return { indices, problem: '' };
}

// ---- state -------------------------------------------------------------------------
const scene = await (await request('scene')).json();
let rig = JSON.parse(scene.rig);
const rest = await floats(await request('points'));
const { indices: faces, problem: facesProblem } = await triangles(rest.length / 3);
let deformed = rest.slice();
let frames = [];  // the server's [{name, rest, posed}] at the current frame
let frame = 1;
let selected = 0;
const history = [JSON.stringify(rig)];
let historyAt = 0;

$('subset').textContent = scene.shown === scene.points
  ? `${scene.points.toLocaleString()} points (all of them)`
  : `showing ${scene.shown.toLocaleString()} of ${scene.points.toLocaleString()} points ` +
    `(a stratified subset, preview budget 2,000,000)`;
if (facesProblem) $('subset').textContent += `; no surface: ${facesProblem}`;
document.title = `probedeform edit ${scene.rig_path}`;

// ---- three.js scene ------------------------------------------------------------------
const view = $('view');
const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
view.appendChild(renderer.domElement);
const world = new THREE.Scene();
world.background = new THREE.Color(0x20242a);
const camera = new THREE.PerspectiveCamera(40, 1, 0.001, 1e6);
camera.up.set(0, 0, 1);
const orbit = new OrbitControls(camera, renderer.domElement);

// The preview's points, and where the input is a mesh the same positions and colours as a
// shaded surface, its normals computed again from each preview it shows. Neither is culled: the
// deformed shape may leave the bounds of the rest shape.
const geometry = new THREE.BufferGeometry();
const positions = new THREE.BufferAttribute(deformed.slice(), 3);
geometry.setAttribute('position', positions);
const colours = new Float32Array(rest.length).fill(0.8);
geometry.setAttribute('color', new THREE.BufferAttribute(colours, 3));
geometry.computeBoundingSphere();
const { center, radius: sceneRadius } = geometry.boundingSphere;
const cloud = new THREE.Points(geometry, new THREE.PointsMaterial({
  size: Math.max(1, 3 - Math.log10(Math.max(1, scene.shown)) / 3), sizeAttenuation: false, vertexColors: true,
}));
cloud.frustumCulled = false;
world.add(cloud);
const surfaceGeometry = new THREE.BufferGeometry();
surfaceGeometry.setAttribute('position', positions);
surfaceGeometry.setAttribute('color', geometry.attributes.color);
surfaceGeometry.setAttribute('normal', new THREE.BufferAttribute(new Float32Array(faces.length ? rest.length : 0), 3));
surfaceGeometry.setIndex(new THREE.BufferAttribute(faces, 1));
// The vertex normals: each vertex's sum of its triangles' normals (their lengths twice the
// areas), made unit: what three's computeVertexNormals gives, in a loop over the arrays
// (about 7 times faster than it on 2M triangles).
function computeNormals() {
  const p = positions.array, n = surfaceGeometry.attributes.normal.array;
  n.fill(0);
  for (let t = 0; t < faces.length; t += 3) {
    const a = 3 * faces[t], b = 3 * faces[t + 1], c = 3 * faces[t + 2];
    const ux = p[c] - p[b], uy = p[c + 1] - p[b + 1], uz = p[c + 2] - p[b + 2];
    const vx = p[a] - p[b], vy = p[a + 1] - p[b + 1], vz = p[a + 2] - p[b + 2];
    const x = uy * vz - uz * vy, y = uz * vx - ux * vz, z = ux * vy - uy * vx;
    n[a] += x; n[a + 1] += y; n[a + 2] += z;
    n[b] += x; n[b + 1] += y; n[b + 2] += z;
    n[c] += x; n[c + 1] += y; n[c + 2] += z;
  }
  for (let v = 0; v < n.length; v += 3) {
    const length = Math.sqrt(n[v] * n[v] + n[v + 1] * n[v + 1] + n[v + 2] * n[v + 2]);
    const scale = length > 0 ? 1 / length : 0;
    n[v] *= scale; n[v + 1] *= scale; n[v + 2] *= scale;
  }
  surfaceGeometry.attributes.normal.needsUpdate = true;
}
const surface = new THREE.Mesh(surfaceGeometry, new THREE.MeshStandardMaterial({
  vertexColors: true, roughness: 0.75, metalness: 0, side: THREE.DoubleSide,
}));
surface.frustumCulled = false;
world.add(surface);
// Light for the surface (the points are unlit): a sky above the scene's z and a lamp at the camera.
world.add(new THREE.HemisphereLight(0xffffff, 0x303640, 1.0));
const lamp = new THREE.DirectionalLight(0xffffff, 1.5);
lamp.position.set(0.3, 0.5, 0);
lamp.target.position.set(0, 0, -1);
camera.add(lamp, lamp.target);
world.add(camera);
function showSurface(shown) {
  surface.visible = shown && faces.length > 0;
  cloud.visible = !surface.visible;
  if (surface.visible) computeNormals();
}
$('display-row').hidden = faces.length === 0;
showSurface(faces.length > 0);

// A preview's positions into both (the normals while the surface is shown).
function showPositions() {
  positions.array.set(deformed);
  positions.needsUpdate = true;
  if (surface.visible) computeNormals();
}
camera.position.copy(center).add(new THREE.Vector3(1.6, -3.4, 1.4).multiplyScalar(sceneRadius));
orbit.target.copy(center);
orbit.update();

const probeGroup = new THREE.Group();
world.add(probeGroup);
const handle = new THREE.Object3D();  // what the gizmo moves: the selected probe's change
let base = null;  // the pose the handle was placed from: {quaternion, rotate}, or null
world.add(handle);
const gizmo = new TransformControls(camera, renderer.domElement);
gizmo.setSpace('world');
gizmo.attach(handle);
world.add(gizmo);

function resize() {
  const { clientWidth: w, clientHeight: h } = view;
  renderer.setSize(w, h);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();
renderer.setAnimationLoop(() => renderer.render(world, camera));

const matrixOf = (m) => new THREE.Matrix4().set(...m);  // row-major, as the rig writes it
const centreOf = (m) => new THREE.Vector3(m[3], m[7], m[11]);
const axisColours = [0xff3030, 0x30e030, 0x4070ff];

// Each probe's rest frame (thin, dim) and posed frame (bright), as in the paper's Figure 1,
// and its radius as a sphere around the posed centre.
function drawProbes() {
  probeGroup.clear();
  frames.forEach((f, i) => {
    const probe = rig.probes[i];
    const r = probe.radius ?? 1;
    for (const [matrix, dim] of [[f.rest, true], [f.posed, false]]) {
      const c = centreOf(matrix);
      for (let a = 0; a < 3; ++a) {
        const restArm = new THREE.Vector3(f.rest[a], f.rest[4 + a], f.rest[8 + a]);
        const arm = new THREE.Vector3(matrix[a], matrix[4 + a], matrix[8 + a]).multiplyScalar(0.5 * r / restArm.length());
        const line = new THREE.BufferGeometry().setFromPoints([c, c.clone().add(arm)]);
        const colour = new THREE.Color(axisColours[a]);
        if (dim) colour.lerp(new THREE.Color(0x20242a), 0.55);
        probeGroup.add(new THREE.Line(line, new THREE.LineBasicMaterial({ color: colour })));
      }
    }
    const sphere = new THREE.Mesh(new THREE.SphereGeometry(r, 16, 12), new THREE.MeshBasicMaterial({
      color: i === selected ? 0xffcc44 : 0x8890a0, wireframe: true, transparent: true, opacity: i === selected ? 0.35 : 0.12,
    }));
    sphere.position.copy(centreOf(f.posed));
    probeGroup.add(sphere);
  });
}

// ---- the pose in effect at the current frame ---------------------------------------
const keyAt = (probe, f) => (probe.keys || []).find((k) => k.frame === f);
function specAt(probe, f) {
  if (probe.keys) return keyAt(probe, f)?.pose ?? null;  // null: between keys, interpolated
  return probe.pose ?? {};
}

// The handle from a pose written as scale, rotate, translate; else (a matrix, or between
// keys) from the server's posed frame: A = M M0^-1 taken apart.
function placeHandle() {
  const probe = rig.probes[selected], f = frames[selected];
  if (!probe || !f) return;
  const spec = specAt(probe, frame);
  if (spec && !spec.matrix) {
    const t = spec.translate ?? [0, 0, 0];
    handle.position.copy(centreOf(f.rest)).add(new THREE.Vector3(...t));
    const rotate = spec.rotate ?? { axis: [0, 0, 1], degrees: 0 };
    handle.quaternion.setFromAxisAngle(new THREE.Vector3(...rotate.axis).normalize(), rotate.degrees * Math.PI / 180);
    handle.scale.set(...(spec.scale ?? [1, 1, 1]));
    base = { quaternion: handle.quaternion.clone(), rotate };
  } else {
    base = null;
    const a = matrixOf(f.posed).multiply(matrixOf(f.rest).invert());
    const ignored = new THREE.Vector3();
    a.decompose(ignored, handle.quaternion, handle.scale);
    handle.position.copy(centreOf(f.posed));
  }
}

// A unit quaternion as the rotation by `degrees` in [0, 180] about `axis`.
function axisAngle(quaternion) {
  const q = quaternion.clone().normalize();
  if (q.w < 0) q.set(-q.x, -q.y, -q.z, -q.w);
  const half = Math.acos(Math.min(1, q.w)), s = Math.sin(half);
  return { axis: s > 1e-9 ? [q.x / s, q.y / s, q.z / s] : [0, 0, 1], degrees: (2 * half * 180) / Math.PI };
}

// The handle's rotation as the rig writes it, keeping the branch of the pose it started from
// (a key of 720 degrees turned 30 more about its own axis is 750, not 30): unchanged, it is
// the pose's own; turned about the pose's axis, the turn is added to its degrees; turned
// about another axis, the principal rotation with the pose's whole turns added.
function handleRotation() {
  const now = axisAngle(handle.quaternion);
  if (!base) return now;
  const turn = axisAngle(handle.quaternion.clone().multiply(base.quaternion.clone().invert()));
  if (turn.degrees < 1e-9) return base.rotate;
  const axis = new THREE.Vector3(...base.rotate.axis).normalize(), turnAxis = new THREE.Vector3(...turn.axis);
  if (axis.clone().cross(turnAxis).length() < 1e-6) {
    return { axis: base.rotate.axis, degrees: base.rotate.degrees + Math.sign(axis.dot(turnAxis)) * turn.degrees };
  }
  return { axis: now.axis, degrees: now.degrees + 360 * Math.trunc(base.rotate.degrees / 360) };
}

// The handle as the rig's pose: scale along the rest axes, then rotate (world axis), then
// translate, about the probe's rest centre (docs/rig.md).
function handlePose() {
  const c = centreOf(frames[selected].rest);
  const rotate = handleRotation();
  return {
    translate: handle.position.clone().sub(c).toArray().map(rounded),
    rotate: { axis: rotate.axis.map(rounded), degrees: rounded(rotate.degrees) },
    scale: handle.scale.toArray().map(rounded),
  };
}

function setKey(probe, f, pose) {
  if (!probe.keys) {
    const before = probe.pose ?? {};
    delete probe.pose;
    probe.keys = f === 1 ? [] : [{ frame: 1, pose: before }];
  }
  const key = keyAt(probe, f);
  if (key) key.pose = pose;
  else probe.keys.push({ frame: f, pose });
  probe.keys.sort((a, b) => a.frame - b.frame);
}

function deleteKey(probe, f) {
  if (!probe.keys || !keyAt(probe, f)) return false;
  if (probe.keys.length === 1) {
    probe.pose = probe.keys[0].pose;
    delete probe.keys;
  } else {
    probe.keys = probe.keys.filter((k) => k.frame !== f);
  }
  return true;
}

// What the gizmo does on every move.
function onHandleMoved() {
  const probe = rig.probes[selected];
  const pose = handlePose();
  if (probe.keys) setKey(probe, frame, pose);
  else probe.pose = pose;
  refreshTimeline();
  requestPreview();
}
gizmo.addEventListener('objectChange', onHandleMoved);
gizmo.addEventListener('dragging-changed', (event) => {
  orbit.enabled = !event.value;
  if (!event.value) commit();
});

// ---- preview -----------------------------------------------------------------------
let dirty = false, running = false, idleWaiters = [];
function requestPreview() {
  dirty = true;
  if (!running) pump();
}
async function pump() {
  running = true;
  while (dirty) {
    dirty = false;
    const body = JSON.stringify(rig), f = frame, colour = $('colour').value;
    try {
      const [positions, probeFrames, weights] = await Promise.all([
        request(`preview?frame=${f}`, body).then(floats),
        request(`frames?frame=${f}`, body).then((r) => r.json()),
        colour.startsWith('weight:') ? request(`weights?frame=${f}&probe=${colour.slice(7)}`, body).then(floats) : null,
      ]);
      deformed = positions;
      showPositions();
      frames = probeFrames;
      paint(colour, weights);
      drawProbes();
      if (!gizmo.dragging) placeHandle();
      status('');
    } catch (error) {
      status(String(error.message ?? error));
    }
  }
  running = false;
  idleWaiters.splice(0).forEach((resolve) => resolve());
}
const idle = () => (running || dirty ? new Promise((resolve) => idleWaiters.push(resolve)) : Promise.resolve());

// Blue (0) to red (the largest value) for a weight or a displacement.
function paint(colour, weights) {
  const n = rest.length / 3;
  let values = null;
  if (colour === 'displacement') {
    values = new Float32Array(n);
    for (let i = 0; i < n; ++i) {
      values[i] = Math.hypot(deformed[3 * i] - rest[3 * i], deformed[3 * i + 1] - rest[3 * i + 1],
        deformed[3 * i + 2] - rest[3 * i + 2]);
    }
  } else if (weights) {
    values = weights;
  }
  let top = 0;
  if (values) for (const v of values) top = Math.max(top, v);
  for (let i = 0; i < n; ++i) {
    const u = values && top > 0 ? values[i] / top : -1;
    const c = u < 0 ? [0.8, 0.8, 0.8] : [0.15 + 0.85 * u, 0.25 + 0.5 * (1 - Math.abs(2 * u - 1)), 1 - 0.85 * u];
    colours.set(c, 3 * i);
  }
  geometry.attributes.color.needsUpdate = true;
}

// ---- panel, timeline, undo ---------------------------------------------------------
const fields = ['radius', 'strength', 'constraint_radius'];
function refreshPanel() {
  const probeSelect = $('probe'), colourSelect = $('colour');
  probeSelect.replaceChildren(...rig.probes.map((p, i) => new Option(p.name ?? `probe${i}`, i)));
  probeSelect.value = selected;
  const keep = colourSelect.value;
  colourSelect.replaceChildren(new Option('none', 'none'), new Option('displacement', 'displacement'),
    ...rig.probes.map((p, i) => new Option(`weight of ${p.name ?? `probe${i}`}`, `weight:${i}`)));
  colourSelect.value = [...colourSelect.options].some((o) => o.value === keep) ? keep : 'none';
  const probe = rig.probes[selected];
  $('name').value = probe.name ?? '';
  for (const field of fields) $(field).value = probe[field] ?? "";
  $("radius").placeholder = "1";
  $("strength").placeholder = "1";
  $("constraint_radius").placeholder = "radius / 2";
  $('blend').value = rig.blend ?? 'lie';
  $('weights').value = rig.weights?.mode ?? 'inverse';
}

function refreshTimeline() {
  const slider = $('frame');
  let last = 48;
  for (const probe of rig.probes) for (const k of probe.keys || []) last = Math.max(last, Math.ceil(k.frame));
  slider.max = last;
  $('frame-label').textContent = `frame ${frame}`;
  const span = last - Number(slider.min);
  $('ticks').replaceChildren(...(rig.probes[selected].keys || []).map((k) => {
    const tick = document.createElement('span');
    tick.style.left = `${(100 * (k.frame - 1)) / span}%`;
    return tick;
  }));
}

function commit() {
  const text = JSON.stringify(rig);
  if (text === history[historyAt]) return;
  history.splice(historyAt + 1);
  history.push(text);
  historyAt = history.length - 1;
}
function travel(step) {
  const to = historyAt + step;
  if (to < 0 || to >= history.length) return;
  historyAt = to;
  rig = JSON.parse(history[to]);
  selected = Math.min(selected, rig.probes.length - 1);
  refreshPanel();
  refreshTimeline();
  requestPreview();
}

$('probe').addEventListener('change', (e) => {
  selected = Number(e.target.value);
  refreshPanel();
  refreshTimeline();
  placeHandle();
  drawProbes();
});
$('name').addEventListener('change', (e) => {
  rig.probes[selected].name = e.target.value;
  commit();
  refreshPanel();
  requestPreview();
});
for (const field of fields) {
  $(field).addEventListener('change', (e) => {
    const value = Number(e.target.value);
    if (e.target.value === '' || !Number.isFinite(value)) return status(`${field}: expected a number`);
    rig.probes[selected][field] = value;
    commit();
    requestPreview();
  });
}
$('blend').addEventListener('change', (e) => { rig.blend = e.target.value; commit(); requestPreview(); });
$('weights').addEventListener('change', (e) => {
  rig.weights = rig.weights ?? {};
  rig.weights.mode = e.target.value;
  commit();
  requestPreview();
});
$('mode').addEventListener('change', (e) => gizmo.setMode(e.target.value));
$('display').addEventListener('change', (e) => showSurface(e.target.value === 'mesh'));
$('colour').addEventListener('change', requestPreview);
$('frame').addEventListener('input', (e) => {
  frame = Number(e.target.value);
  refreshTimeline();
  requestPreview();
});
$('set-key').addEventListener('click', () => {
  setKey(rig.probes[selected], frame, handlePose());
  commit();
  refreshTimeline();
  requestPreview();
});
$('delete-key').addEventListener('click', () => {
  if (!deleteKey(rig.probes[selected], frame)) return status(`no key at frame ${frame}`);
  commit();
  refreshTimeline();
  requestPreview();
});
$('undo').addEventListener('click', () => travel(-1));
$('redo').addEventListener('click', () => travel(1));
window.addEventListener('keydown', (e) => {
  if (!(e.ctrlKey || e.metaKey) || e.key.toLowerCase() !== 'z') return;
  e.preventDefault();
  travel(e.shiftKey ? 1 : -1);
});

async function save() {
  const response = await request('save', JSON.stringify(rig, null, 2) + '\n');
  status(`saved ${(await response.json()).saved}`);
}
$('save').addEventListener('click', () => save().catch((error) => status(String(error.message ?? error))));

refreshPanel();
refreshTimeline();
requestPreview();
await idle();
placeHandle();

// What the browser test drives (the same paths as the controls) and reads.
window.editor = {
  idle,
  rig: () => JSON.parse(JSON.stringify(rig)),
  preview: () => Array.from(deformed),
  // What is drawn: points or the surface, its triangles, positions and normals.
  surface: () => ({
    shown: surface.visible ? 'mesh' : 'points', triangles: faces.length / 3,
    positions: Array.from(positions.array), normals: Array.from(surfaceGeometry.attributes.normal.array),
  }),
  select(i) { $('probe').value = i; $('probe').dispatchEvent(new Event('change')); },
  setFrame(f) { $('frame').value = f; $('frame').dispatchEvent(new Event('input')); },
  save,
  // Read-only geometry for the test's mouse drags, in the page's CSS pixels: where a world
  // point is drawn, the ray under a pixel (as the gizmo casts it), and the gizmo as drawn
  // (its centre, the radius of its rotate rings: the picker's torus of 0.5 at its scale;
  // the camera's position and direction; the ring under the pointer, whether it drags).
  screenPointOf(xyz) {
    camera.updateMatrixWorld();
    const rect = renderer.domElement.getBoundingClientRect();
    const p = new THREE.Vector3(...xyz).project(camera);
    return [rect.left + ((p.x + 1) / 2) * rect.width, rect.top + ((1 - p.y) / 2) * rect.height];
  },
  rayAt(x, y) {
    camera.updateMatrixWorld();
    const rect = renderer.domElement.getBoundingClientRect();
    const caster = new THREE.Raycaster();
    caster.setFromCamera(new THREE.Vector2(((x - rect.left) / rect.width) * 2 - 1,
      -((y - rect.top) / rect.height) * 2 + 1), camera);
    return { origin: caster.ray.origin.toArray(), direction: caster.ray.direction.toArray() };
  },
  gizmoGeometry() {
    const ring = gizmo._gizmo.picker.rotate.getObjectByName('Y');
    return {
      centre: handle.getWorldPosition(new THREE.Vector3()).toArray(), ringRadius: 0.5 * ring.scale.x,
      camera: camera.getWorldPosition(new THREE.Vector3()).toArray(),
      forward: camera.getWorldDirection(new THREE.Vector3()).toArray(), mode: gizmo.mode, axis: gizmo.axis,
      dragging: gizmo.dragging,
    };
  },
};
document.body.dataset.ready = 'true';
