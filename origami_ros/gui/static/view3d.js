// The live 3D view: a run simulated on the server streams in as numbers (flex vertex positions,
// per-triangle strain, object and motor horn poses; origami_ros.gui.scene) and plays here in WebGL.
// Orbit (left drag), zoom (wheel) and pan (right drag) with three.js's OrbitControls.
import * as THREE from "three";
import { OrbitControls } from "/static/three/OrbitControls.js";

const $ = (id) => document.getElementById(id);
const POLL_MS = 100;
const PANEL_COLOUR = new THREE.Color(0xf2b8a8);

const v3 = {
  run: null,           // id of the run being fetched
  topology: null,
  frames: [],
  done: false,
  result: null,
  index: 0,
  playing: false,
  playStart: 0,        // performance.now() when frame ``playFrom`` was shown
  playFrom: 0,
  colour: "strain",    // "strain" or "panels"
  strainScale: 0.01,   // strain shown fully red (1 %)
  renders: 0,          // frames drawn, for the FPS read-out
  fps: 0,
  dirty: true,
};
window.view3d = v3;

const canvas = $("view3d");
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf4f6fa);
const camera = new THREE.PerspectiveCamera(40, 1, 0.001, 50);
camera.up.set(0, 0, 1);
camera.position.set(0.35, -0.45, 0.35);
const controls = new OrbitControls(camera, canvas);
controls.addEventListener("change", () => { v3.dirty = true; });
scene.add(new THREE.HemisphereLight(0xffffff, 0x8890a0, 2.2));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(0.5, -0.3, 1.0);
scene.add(sun);
const grid = new THREE.GridHelper(1.0, 20, 0x9aa0aa, 0xd0d4da);
grid.rotation.x = Math.PI / 2;  // three's grid lies in x-z; the world's ground is z = 0
scene.add(grid);
const content = new THREE.Group();
scene.add(content);
let sheet = null, objects = [], horns = [];
v3.webgl = !!renderer.getContext();

function resize() {
  const w = canvas.clientWidth || 400, h = canvas.clientHeight || 300;
  if (canvas.width !== w || canvas.height !== h) {
    renderer.setSize(w, h, false);
    camera.aspect = w / h; camera.updateProjectionMatrix(); v3.dirty = true;
  }
}

function strainColour(s, out) {
  // Origami Simulator's heat map: blue at no strain through to red at the scale's top
  const t = Math.min(1, Math.max(0, s / v3.strainScale));
  out.setHSL(0.66 * (1 - t), 0.85, 0.5);
  return out;
}

function clearContent() {
  for (const child of [...content.children]) {
    content.remove(child);
    child.traverse((o) => { if (o.geometry) o.geometry.dispose(); });
  }
  sheet = null; objects = []; horns = [];
}

function build(topology) {
  clearContent();
  const tris = topology.triangles.length / 3;
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(tris * 9), 3));
  geometry.setAttribute("color", new THREE.BufferAttribute(new Float32Array(tris * 9), 3));
  sheet = new THREE.Mesh(geometry, new THREE.MeshLambertMaterial({ vertexColors: true, side: THREE.DoubleSide }));
  content.add(sheet);
  for (const o of topology.objects) {
    const g = o.shape === "sphere" ? new THREE.SphereGeometry(o.size[0], 24, 16)
      : new THREE.BoxGeometry(2 * o.size[0], 2 * o.size[1], 2 * o.size[2]);
    const mesh = new THREE.Mesh(g, new THREE.MeshLambertMaterial({ color: 0x4a6ebe }));
    content.add(mesh); objects.push(mesh);
  }
  for (const m of topology.motors) {
    // the motor's body along its axis at the pivot, and its horn, which turns with the joint (drawn
    // only: sizes about a Dynamixel XL430's 28.5 x 34 mm face; the model's horn is in the MJCF)
    const body = new THREE.Mesh(new THREE.CylinderGeometry(0.012, 0.012, 0.034, 20),
      new THREE.MeshLambertMaterial({ color: 0x555a66 }));
    body.position.set(...m.pivot);
    body.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), new THREE.Vector3(...m.axis).normalize());
    content.add(body);
    const horn = new THREE.Mesh(new THREE.BoxGeometry(0.02, 0.006, 0.006), new THREE.MeshLambertMaterial({ color: 0x222222 }));
    content.add(horn); horns.push(horn);
  }
  grid.visible = topology.ground;
}

function fitCamera(frame) {
  const box = new THREE.Box3();
  const v = frame.vertices;
  for (let i = 0; i < v.length; i += 3) box.expandByPoint(new THREE.Vector3(v[i], v[i + 1], v[i + 2]));
  if (box.isEmpty()) return;
  const centre = box.getCenter(new THREE.Vector3());
  const size = Math.max(box.getSize(new THREE.Vector3()).length(), 0.05);
  controls.target.copy(centre);
  camera.position.copy(centre).add(new THREE.Vector3(0.9, -1.3, 0.9).multiplyScalar(size));
  camera.near = size / 100; camera.far = size * 50; camera.updateProjectionMatrix();
  grid.scale.setScalar(Math.max(0.2, 2 * size));
  controls.update(); v3.dirty = true;
}

function show(i) {
  if (!v3.frames.length || !sheet) return;
  v3.index = Math.max(0, Math.min(i, v3.frames.length - 1));
  const frame = v3.frames[v3.index];
  const tri = v3.topology.triangles, pos = sheet.geometry.attributes.position.array;
  const col = sheet.geometry.attributes.color.array, v = frame.vertices, c = new THREE.Color();
  for (let t = 0; t < tri.length / 3; t++) {
    if (v3.colour === "strain") strainColour(frame.strain[t] || 0, c); else c.copy(PANEL_COLOUR);
    for (let k = 0; k < 3; k++) {
      const vi = tri[3 * t + k], o = 9 * t + 3 * k;
      pos[o] = v[3 * vi]; pos[o + 1] = v[3 * vi + 1]; pos[o + 2] = v[3 * vi + 2];
      col[o] = c.r; col[o + 1] = c.g; col[o + 2] = c.b;
    }
  }
  sheet.geometry.attributes.position.needsUpdate = true;
  sheet.geometry.attributes.color.needsUpdate = true;
  sheet.geometry.computeVertexNormals();
  sheet.geometry.computeBoundingSphere();
  frame.objects.forEach((p, k) => { objects[k].position.set(p[0], p[1], p[2]); objects[k].quaternion.set(p[4], p[5], p[6], p[3]); });
  frame.horns.forEach((p, k) => { horns[k].position.set(p[0], p[1], p[2]); horns[k].quaternion.set(p[4], p[5], p[6], p[3]); });
  $("run-scrub").value = v3.index;
  $("run-time").textContent = `t = ${frame.t.toFixed(3)} s  (frame ${v3.index + 1} of ${v3.frames.length}${v3.done ? "" : ", streaming"})`;
  v3.dirty = true;
}

function setPlaying(on) {
  v3.playing = on && v3.frames.length > 0;
  if (v3.playing && v3.index >= v3.frames.length - 1 && v3.done) v3.index = 0;
  v3.playFrom = v3.index; v3.playStart = performance.now();
  $("run-play").textContent = v3.playing ? "Pause" : "Play";
  // the frame-rate read-out goes at once, not at the next second's tick: a later change of the
  // text could reflow the page, resize the canvas and redraw a paused view
  if (!v3.playing) $("run-fps").textContent = "";
  document.body.dataset.playing = v3.playing ? "1" : "0";
}

function tick(now) {
  resize();
  if (v3.benchmarking) { requestAnimationFrame(tick); return; }
  if (v3.playing && v3.frames.length) {
    // real time: the frame whose simulated time has elapsed since play began; wait at the newest
    // frame while the server is still producing them
    const start = v3.frames[v3.playFrom].t, want = start + (now - v3.playStart) / 1000;
    let i = v3.index;
    while (i + 1 < v3.frames.length && v3.frames[i + 1].t <= want) i++;
    if (i !== v3.index) show(i);
    if (v3.done && i >= v3.frames.length - 1) setPlaying(false);
  }
  if (v3.dirty) {
    renderer.render(scene, camera);
    v3.dirty = false; v3.renders++;
  }
  requestAnimationFrame(tick);
}

// FPS: frames drawn per second over the last second (it counts only frames that changed)
setInterval(() => { v3.fps = v3.renders; v3.renders = 0; $("run-fps").textContent = v3.playing ? `${v3.fps} fps` : ""; }, 1000);

async function poll(runId) {
  while (v3.run === runId) {
    const out = await fetch(`/api/run?run=${runId}&since=${v3.frames.length}`).then((r) => r.json());
    if (v3.run !== runId) return;
    if (!out.ok) { verdict(out.error || "the run is gone", false); return; }
    if (out.topology) { v3.topology = out.topology; build(out.topology); }
    const first = v3.frames.length === 0;
    v3.frames.push(...out.frames);
    $("run-scrub").max = Math.max(0, v3.frames.length - 1);
    $("run-scrub").disabled = v3.frames.length === 0;
    if (first && v3.frames.length) {
      // the camera frames a new sheet, and stays where the user put it for another run of the same one
      const sheetId = `${v3.topology.pattern}:${v3.topology.vertex_count}`;
      if (v3.framed !== sheetId) { fitCamera(v3.frames[0]); v3.framed = sheetId; }
      show(0); setPlaying(true);
    }
    if (out.done) {
      v3.done = true; v3.result = out;
      document.body.dataset.runFrames = v3.frames.length;
      if (out.error) verdict(out.error, false);
      else verdict(`guard: ${out.verdict}; largest edge strain ${out.max_strain_percent.toFixed(3)} %`, out.stable);
      $("run-summary").textContent = out.summary || "";
      if (v3.colour === "strain") legend();
      if (!v3.playing) show(v3.index);
      document.body.dataset.runDone = String(runId);
      return;
    }
    await new Promise((r) => setTimeout(r, POLL_MS));
  }
}

function verdict(text, ok) {
  const el = $("run-verdict");
  el.textContent = text; el.className = ok ? "verdict ok" : "verdict bad";
}

function legend() {
  // the scale: from no strain to the largest of the run (at least 1e-6, the stream's resolution),
  // labelled in percent, so a barely strained sheet still shows where its strain sits
  let top = 0;
  for (const f of v3.frames) for (const s of f.strain) top = Math.max(top, s);
  v3.strainScale = Math.max(top, 1e-6);
  const g = $("strain-legend");
  g.innerHTML = "";
  const steps = 5;
  for (let k = 0; k <= steps; k++) {
    const s = v3.strainScale * k / steps, c = strainColour(s, new THREE.Color());
    const item = document.createElement("span");
    item.className = "legend-step";
    item.style.background = `#${c.getHexString()}`;
    item.textContent = k === 0 ? "0 %" : `${Number((100 * s).toPrecision(2))} %`;
    g.appendChild(item);
  }
  g.hidden = false;
  if (v3.frames.length) show(v3.index);
}

async function startRun(url, body) {
  setPlaying(false);
  v3.run = null; v3.frames = []; v3.done = false; v3.result = null; v3.index = 0;
  delete document.body.dataset.runDone;
  verdict("simulating on the server…", true);
  $("run-summary").textContent = "";
  const out = await window.editorRequest(url, body);
  if (!out.ok) { verdict(out.error || "the run did not start", false); return out; }
  v3.run = out.run;
  if (out.note) $("run-summary").textContent = out.note;
  poll(out.run);
  return out;
}

v3.simulate = () => startRun("/api/run", { seconds: Number($("run-seconds").value) || null,
                                           preset: $("run-preset").value || null });
v3.fold = (percent) => startRun("/api/fold", { percent });
v3.play = setPlaying;
// Frames per second the view can draw: for ``ms`` it shows the run's frames in a loop, one per
// animation frame (each a full update of the sheet's vertices and colours plus a render).
v3.benchmark = (ms) => new Promise((resolve) => {
  setPlaying(false);
  v3.benchmarking = true;
  let n = 0;
  const t0 = performance.now();
  const loop = (now) => {
    show((v3.index + 1) % v3.frames.length);
    renderer.render(scene, camera);
    n++;
    if (now - t0 < ms) requestAnimationFrame(loop);
    else { v3.benchmarking = false; resolve({ fps: (n * 1000) / (now - t0), frames: n, triangles: v3.topology.triangles.length / 3 }); }
  };
  requestAnimationFrame(loop);
});
v3.step = (n) => { setPlaying(false); show(v3.index + n); };
// the canvas shrunk to 96 x 72 as one string of RGBA bytes: cheap to read, so a test can compare
// what is on screen many times a second
const probe = document.createElement("canvas");
probe.width = 96; probe.height = 72;
v3.pixels = () => {
  const g = probe.getContext("2d", { willReadFrequently: true });
  g.drawImage(canvas, 0, 0, probe.width, probe.height);
  return Array.from(g.getImageData(0, 0, probe.width, probe.height).data).join(",");
};
// the colour drawn for triangle t, as "#rrggbb"
v3.triangleColour = (t) => {
  const col = sheet.geometry.attributes.color.array;
  return `#${new THREE.Color(col[9 * t], col[9 * t + 1], col[9 * t + 2]).getHexString()}`;
};
v3.currentVertices = () => (v3.frames.length ? v3.frames[v3.index].vertices : []);
v3.setColour = (mode) => { v3.colour = mode; $("strain-legend").hidden = mode !== "strain"; if (mode === "strain") legend(); else show(v3.index); };

$("run-start").onclick = () => v3.simulate();
$("run-play").onclick = () => setPlaying(!v3.playing);
$("run-step").onclick = () => v3.step(1);
$("run-back").onclick = () => v3.step(-1);
$("run-scrub").oninput = (e) => { setPlaying(false); show(Number(e.target.value)); };
$("run-stop").onclick = () => window.editorRequest("/api/stop", {});
$("fold-slider").onchange = (e) => { $("fold-value").textContent = `${e.target.value} %`; v3.fold(Number(e.target.value)); };
$("fold-slider").oninput = (e) => { $("fold-value").textContent = `${e.target.value} %`; };
$("colour-mode").onchange = (e) => v3.setColour(e.target.value);
requestAnimationFrame(tick);
document.body.dataset.view3d = v3.webgl ? "webgl" : "none";
