// The crease-pattern editor page. All pattern logic (edits, validation, panel detection,
// simulation) runs on the server (origami_ros.gui.session); this file draws and sends commands.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const HIT_PX = 9;           // how near (px) a click must be to pick a key point
const LINE_HIT_PX = 6;      // ... or a line

const ed = {
  view: null,               // the server's view: doc, problems, regions, can_undo, ...
  tool: "select",
  selection: null,          // {type: "kp"|"line"|"panel"|"object", id}
  lineStart: null,          // key point name the next line starts from
  drag: null,               // {type, id, startPx, moved, world}
  pan: null,
  cursor: null,             // world point under the mouse
  probe: null,              // region a panel click would make
  clickError: null,         // {x, y, text}: a refused click, shown where it happened
  focusProblem: null,
  scale: 2000,              // px per metre
  ox: 120, oy: 520,         // screen position of the world origin
  pending: 0,               // requests in flight (tests wait for 0)
  queue: Promise.resolve(),
};
window.editor = ed;
window.editorRequest = (url, body) => request(url, body);

const $ = (id) => document.getElementById(id);
const svg = $("canvas");

// ---------------------------------------------------------------- coordinates
function toScreen(x, y) { return [ed.ox + x * ed.scale, ed.oy - y * ed.scale]; }
function toWorld(px, py) { return [(px - ed.ox) / ed.scale, (ed.oy - py) / ed.scale]; }
function snapStep() { return parseFloat($("snap").value) || 0; }
function snapValue(v) {
  const s = snapStep();
  if (!s) return Math.round(v * 1e6) / 1e6;
  const digits = Math.max(0, Math.ceil(-Math.log10(s)) + 1);
  return parseFloat((Math.round(v / s) * s).toFixed(digits));
}
function eventPx(e) { const r = svg.getBoundingClientRect(); return [e.clientX - r.left, e.clientY - r.top]; }
// page coordinates of a world point: what a test clicks
ed.worldToPage = function (x, y) {
  const r = svg.getBoundingClientRect(); const [px, py] = toScreen(x, y);
  return [r.left + px, r.top + py];
};
ed.idle = () => ed.pending === 0;

// ---------------------------------------------------------------- server calls
function request(url, body, method = "POST") {
  ed.pending += 1;
  const run = async () => {
    try {
      const response = await fetch(url, method === "GET" ? {} :
        { method, headers: { "Content-Type": "application/json" }, body: JSON.stringify(body || {}) });
      const type = response.headers.get("Content-Type") || "";
      return type.includes("json") ? await response.json() : { ok: response.ok, text: await response.text() };
    } catch (err) {
      return { ok: false, error: `the editor's server did not answer (${err}); is 'origami gui' still running?` };
    } finally {
      ed.pending -= 1;
    }
  };
  const result = ed.queue.then(run);
  ed.queue = result.catch(() => null);
  return result;
}

async function command(op, args = {}, after = null) {
  const out = await request("/api/command", { op, args });
  handle(out, after);
  return out;
}

function handle(out, after = null) {
  if (out.view) setView(out.view);
  if (out.ok) { status(out.notice || "done"); if (after) after(out); }
  else status(out.error || "failed", true);
}

function status(text, isError = false) {
  const el = $("status");
  el.textContent = text;
  el.className = isError ? "error" : "";
}

function setView(view) {
  ed.view = view;
  const doc = view.doc;
  if (ed.selection && !itemExists(ed.selection)) ed.selection = null;
  if (ed.lineStart && !kpByName(ed.lineStart)) ed.lineStart = null;
  if (document.activeElement !== $("pattern-name")) $("pattern-name").value = doc.name || "";
  if (document.activeElement !== $("file-path") && (view.path || ed.lastPath)) $("file-path").value = view.path || "";
  ed.lastPath = view.path;
  $("btn-undo").disabled = !view.can_undo;
  $("btn-redo").disabled = !view.can_redo;
  render();
  if (window.mechanism) mechanism.render();
  if (window.explore && explore.sync) explore.sync(doc);
}

// ---------------------------------------------------------------- lookups
const doc = () => (ed.view ? ed.view.doc : { key_points: [], lines: [], panels: [] });
function kpByName(name) { return (doc().key_points || []).find((k) => k.name === name); }
function objByName(name) { return (doc().objects || []).find((o) => o.name === name); }
function itemExists(sel) {
  const d = doc();
  if (sel.type === "kp") return !!kpByName(sel.id);
  if (sel.type === "line") return sel.id < (d.lines || []).length;
  if (sel.type === "panel") return (d.panels || []).some((p) => p.name === sel.id);
  if (sel.type === "object") return !!objByName(sel.id);
  return false;
}
function actuatedNames() { return new Set((doc().actuators || []).map((a) => a.key_point)); }
function motorOf(name) { const m = (doc().motors || []).find((x) => (x.carries || []).includes(name)); return m ? m.name : null; }
function lineStyle(ln) { return ln.kind === "boundary" ? "boundary" : (ln.assignment || "unassigned"); }

function pick(px, py) {
  const d = doc();
  for (const kp of d.key_points || []) {
    const [sx, sy] = toScreen(kp.x, kp.y);
    if (Math.hypot(sx - px, sy - py) <= HIT_PX) return { type: "kp", id: kp.name };
  }
  for (const ob of d.objects || []) {
    const [sx, sy] = toScreen(ob.position[0], ob.position[1]);
    const r = Math.max(HIT_PX, ob.size[0] * ed.scale);
    if (Math.hypot(sx - px, sy - py) <= r) return { type: "object", id: ob.name };
  }
  let best = null;
  (d.lines || []).forEach((ln, i) => {
    const a = kpByName(ln.from), b = kpByName(ln.to);
    if (!a || !b) return;
    const dist = segDist([px, py], toScreen(a.x, a.y), toScreen(b.x, b.y));
    if (dist <= LINE_HIT_PX && (!best || dist < best.dist)) best = { type: "line", id: i, dist };
  });
  if (best) return { type: "line", id: best.id };
  const [wx, wy] = toWorld(px, py);
  const regions = ed.view ? ed.view.regions : {};
  let smallest = null;
  for (const [name, region] of Object.entries(regions || {})) {
    if (region && inPolygon([wx, wy], region.points) && (!smallest || region.area < smallest.area))
      smallest = { name, area: region.area };
  }
  return smallest ? { type: "panel", id: smallest.name } : null;
}

function segDist(p, a, b) {
  const abx = b[0] - a[0], aby = b[1] - a[1];
  const t = Math.max(0, Math.min(1, ((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / Math.max(abx * abx + aby * aby, 1e-12)));
  return Math.hypot(p[0] - (a[0] + t * abx), p[1] - (a[1] + t * aby));
}
function inPolygon(p, poly) {
  let inside = false;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
    const [xi, yi] = poly[i], [xj, yj] = poly[j];
    if ((yi > p[1]) !== (yj > p[1]) && p[0] < xi + (p[1] - yi) * (xj - xi) / (yj - yi)) inside = !inside;
  }
  return inside;
}

// ---------------------------------------------------------------- drawing
function el(name, attrs = {}, parent = null, text = null) {
  const node = document.createElementNS(SVG_NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text !== null) node.textContent = text;
  if (parent) parent.appendChild(node);
  return node;
}

function drawGrid(g) {
  const w = svg.clientWidth || 800, h = svg.clientHeight || 600;
  const [x0, y1] = toWorld(0, 0), [x1, y0] = toWorld(w, h);
  let minor = snapStep() || 0.01;
  while (minor * ed.scale < 8) minor *= 10;
  const major = minor * 10;
  for (const [step, cls] of [[minor, "grid-minor"], [major, "grid-major"]]) {
    for (let k = Math.ceil(x0 / step); k * step <= x1; k++) {
      const [sx] = toScreen(k * step, 0);
      el("line", { x1: sx, y1: 0, x2: sx, y2: h, class: k === 0 ? "grid-axis" : cls }, g);
      if (cls === "grid-major") el("text", { x: sx + 2, y: 12, class: "grid-label" }, g, `${+(k * step).toFixed(4)} m`);
    }
    for (let k = Math.ceil(y0 / step); k * step <= y1; k++) {
      const [, sy] = toScreen(0, k * step);
      el("line", { x1: 0, y1: sy, x2: w, y2: sy, class: k === 0 ? "grid-axis" : cls }, g);
      if (cls === "grid-major") el("text", { x: 2, y: sy - 2, class: "grid-label" }, g, `${+(k * step).toFixed(4)} m`);
    }
  }
}

function problemItems() {
  // what the problems name, for highlighting: {lines: Set, kps: Set, panels: Set, objects: Set}
  const out = { lines: new Map(), kps: new Map(), panels: new Map(), objects: new Map(), at: [] };
  const problems = ed.view ? ed.view.problems : [];
  problems.forEach((p, i) => {
    if (ed.focusProblem !== null && ed.focusProblem !== i) return;
    p.lines.forEach((l) => out.lines.has(l) || out.lines.set(l, p));
    p.key_points.forEach((k) => out.kps.has(k) || out.kps.set(k, p));
    p.panels.forEach((k) => out.panels.has(k) || out.panels.set(k, p));
    p.objects.forEach((k) => out.objects.has(k) || out.objects.set(k, p));
    (p.actuators || []).forEach((a) => {
      const act = (doc().actuators || []).find((x) => x.name === a);
      if (act && !out.kps.has(act.key_point)) out.kps.set(act.key_point, p);
    });
    if (p.at) out.at.push([p.at, p]);
  });
  return out;
}

function errorLabel(g, sx, sy, text) {
  const group = el("g", { class: "err-label", transform: `translate(${sx + 8},${sy - 10})` }, g);
  const shown = text.length > 110 ? text.slice(0, 107) + "…" : text;
  const t = el("text", { x: 4, y: 12 }, group, shown);
  const width = Math.min(shown.length * 6.2 + 8, 760);
  group.insertBefore(el("rect", { x: 0, y: 0, width, height: 17, rx: 3 }), t);
}

function render() {
  while (svg.firstChild) svg.removeChild(svg.firstChild);
  const d = doc();
  const grid = el("g", {}, svg), panels = el("g", {}, svg), lines = el("g", {}, svg);
  const objects = el("g", {}, svg), kps = el("g", {}, svg), overlay = el("g", {}, svg);
  drawGrid(grid);
  const bad = problemItems();
  const sel = ed.selection;
  const labelled = new Set();
  const label = (p, sx, sy) => { if (!labelled.has(p.text)) { labelled.add(p.text); errorLabel(overlay, sx, sy, p.what); } };

  // panels: their detected regions, and their seeds
  for (const p of d.panels || []) {
    const region = (ed.view.regions || {})[p.name];
    const isSel = sel && sel.type === "panel" && sel.id === p.name;
    let cx = null, cy = null;
    if (region) {
      const pts = region.points.map(([x, y]) => toScreen(x, y).join(",")).join(" ");
      el("polygon", { points: pts, class: "panel" + (isSel ? " selected" : ""), "data-panel": p.name }, panels);
      if (bad.panels.has(p.name)) el("polygon", { points: pts, class: "err-fill" }, overlay);
      cx = region.points.reduce((s, q) => s + q[0], 0) / region.points.length;
      cy = region.points.reduce((s, q) => s + q[1], 0) / region.points.length;
    }
    const [ax, ay] = p.seed ? p.seed : [cx, cy];
    if (ax === null) continue;
    const [sx, sy] = toScreen(ax, ay);
    el("path", { d: `M${sx - 5},${sy}h10M${sx},${sy - 5}v10`, class: "seed" }, panels);
    el("text", { x: sx, y: sy - 8, class: "panel-label" }, panels, p.name);
    if (bad.panels.has(p.name)) {
      if (!region) el("circle", { cx: sx, cy: sy, r: 9, class: "err-halo" }, overlay);
      label(bad.panels.get(p.name), sx, sy + 14);
    }
  }
  if (ed.tool === "panel" && ed.probe && ed.probe.ok) {
    el("polygon", { points: ed.probe.points.map(([x, y]) => toScreen(x, y).join(",")).join(" "), class: "probe" }, panels);
  }

  // lines
  (d.lines || []).forEach((ln, i) => {
    const a = kpByName(ln.from), b = kpByName(ln.to);
    if (!a || !b) return;
    const [x1, y1] = toScreen(a.x, a.y), [x2, y2] = toScreen(b.x, b.y);
    const isSel = sel && sel.type === "line" && sel.id === i;
    if (isSel) el("line", { x1, y1, x2, y2, class: "sel-halo" }, lines);
    if (bad.lines.has(i)) {
      el("line", { x1, y1, x2, y2, class: "err-halo" }, overlay);
      label(bad.lines.get(i), (x1 + x2) / 2, (y1 + y2) / 2);
    }
    el("line", { x1, y1, x2, y2, class: `line ${lineStyle(ln)}` + (isSel ? " selected" : ""), "data-line": i }, lines);
  });
  for (const [at, p] of bad.at) {
    const [sx, sy] = toScreen(at[0], at[1]);
    el("path", { d: `M${sx - 7},${sy - 7}L${sx + 7},${sy + 7}M${sx - 7},${sy + 7}L${sx + 7},${sy - 7}`, class: "err-mark" }, overlay);
  }

  // objects
  for (const ob of d.objects || []) {
    const [sx, sy] = toScreen(ob.position[0], ob.position[1]);
    const isSel = sel && sel.type === "object" && sel.id === ob.name;
    if (ob.shape === "sphere") {
      const r = Math.max(4, ob.size[0] * ed.scale);
      el("circle", { cx: sx, cy: sy, r, class: "object", "data-object": ob.name }, objects);
      if (isSel) el("circle", { cx: sx, cy: sy, r: r + 3, class: "sel-halo" }, objects);
    } else {
      const hw = Math.max(4, ob.size[0] * ed.scale), hh = Math.max(4, ob.size[1] * ed.scale);
      el("rect", { x: sx - hw, y: sy - hh, width: 2 * hw, height: 2 * hh, class: "object", "data-object": ob.name }, objects);
      if (isSel) el("rect", { x: sx - hw - 3, y: sy - hh - 3, width: 2 * hw + 6, height: 2 * hh + 6, class: "sel-halo" }, objects);
    }
    el("text", { x: sx + 6, y: sy + 4, class: "object-label" }, objects, `${ob.name} (${ob.shape})`);
    if (bad.objects.has(ob.name)) {
      el("circle", { cx: sx, cy: sy, r: 12, class: "err-halo" }, overlay);
      label(bad.objects.get(ob.name), sx, sy + 16);
    }
  }

  // key points
  const actuated = actuatedNames();
  for (const kp of d.key_points || []) {
    let [sx, sy] = toScreen(kp.x, kp.y);
    if (ed.drag && ed.drag.moved && ed.drag.type === "kp" && ed.drag.id === kp.name) [sx, sy] = toScreen(...ed.drag.world);
    const isSel = (sel && sel.type === "kp" && sel.id === kp.name) || ed.lineStart === kp.name;
    if (isSel) el("circle", { cx: sx, cy: sy, r: 11, class: "sel-halo" }, kps);
    const motor = motorOf(kp.name);
    const cls = "kp" + (actuated.has(kp.name) || motor ? " actuated" : "") + (kp.axes.length === 0 && !motor ? " fixed" : "");
    el("circle", { cx: sx, cy: sy, r: 6, class: cls, "data-kp": kp.name }, kps);
    el("text", { x: sx + 8, y: sy - 7, class: "kp-label" }, kps, kp.name);
    el("text", { x: sx + 8, y: sy + 13, class: "kp-axes" }, kps, motor ? `on motor ${motor}` : (kp.axes.length ? kp.axes.join("") : "fixed"));
    if (bad.kps.has(kp.name)) {
      el("circle", { cx: sx, cy: sy, r: 11, class: "err-halo" }, overlay);
      label(bad.kps.get(kp.name), sx, sy + 18);
    }
  }
  // objects being dragged
  if (ed.drag && ed.drag.moved && ed.drag.type === "object") {
    const [sx, sy] = toScreen(...ed.drag.world);
    el("circle", { cx: sx, cy: sy, r: 6, class: "rubber", fill: "none" }, overlay);
  }
  // the line being drawn
  if (ed.tool === "line" && ed.lineStart && ed.cursor) {
    const a = kpByName(ed.lineStart);
    if (a) {
      const [x1, y1] = toScreen(a.x, a.y), [x2, y2] = toScreen(...ed.cursor);
      el("line", { x1, y1, x2, y2, class: "rubber" }, overlay);
    }
  }
  if (ed.clickError) {
    const [sx, sy] = toScreen(ed.clickError.x, ed.clickError.y);
    el("circle", { cx: sx, cy: sy, r: 8, class: "err-halo", id: "click-error-mark" }, overlay);
    errorLabel(overlay, sx, sy, ed.clickError.text);
  }
  renderProblems();
  renderInspector();
}

function renderProblems() {
  const ul = $("problems");
  ul.innerHTML = "";
  const problems = ed.view ? ed.view.problems : [];
  $("problem-count").textContent = problems.length ? `(${problems.length})` : "";
  if (!problems.length) {
    const li = document.createElement("li");
    li.className = "ok";
    li.textContent = "No problems: the pattern builds.";
    ul.appendChild(li);
  }
  problems.forEach((p, i) => {
    const li = document.createElement("li");
    li.className = "problem";
    li.textContent = p.text;
    li.title = "click to show only this problem on the canvas";
    li.onclick = () => { ed.focusProblem = ed.focusProblem === i ? null : i; render(); };
    if (ed.focusProblem === i) li.style.fontWeight = "bold";
    ul.appendChild(li);
  });
}

// ---------------------------------------------------------------- inspector
function field(labelText, value, onCommit, attrs = {}) {
  const label = document.createElement("label");
  label.textContent = labelText + " ";
  const input = document.createElement("input");
  input.value = value === null || value === undefined ? "" : String(value);
  for (const [k, v] of Object.entries(attrs)) input.setAttribute(k, v);
  input.addEventListener("keydown", (e) => { if (e.key === "Enter") input.blur(); e.stopPropagation(); });
  input.addEventListener("change", () => onCommit(input.value.trim()));
  label.appendChild(input);
  return label;
}
function button(text, onClick, attrs = {}) {
  const b = document.createElement("button");
  b.textContent = text;
  for (const [k, v] of Object.entries(attrs)) b.setAttribute(k, v);
  b.onclick = onClick;
  return b;
}
function row(parent, ...children) {
  const div = document.createElement("div");
  div.className = "row";
  children.forEach((c) => div.appendChild(typeof c === "string" ? document.createTextNode(c) : c));
  parent.appendChild(div);
  return div;
}
const num = (s) => (s === "" ? null : Number(s));

function renderInspector() {
  const box = $("inspector");
  // a redraw while a field is being typed in (a hover probe's answer arriving, say) would replace the
  // field and lose the typing: the field's own commit redraws it
  const typing = document.activeElement;
  if (box.contains(typing) && typing.tagName === "INPUT" && typing.type !== "checkbox" && ed.inspected === ed.selection) return;
  ed.inspected = ed.selection;
  box.innerHTML = "";
  const sel = ed.selection;
  if (!sel) { box.innerHTML = '<p class="hint">Nothing selected. Pick the select tool and click an item.</p>'; return; }
  const d = doc();
  if (sel.type === "kp") {
    const kp = kpByName(sel.id);
    const z = kp.position ? kp.position[2] : (kp.z || 0);
    row(box, "Key point ",
      field("name", kp.name, (v) => command("rename_key_point", { name: kp.name, new_name: v },
        () => { ed.selection = { type: "kp", id: v }; render(); }), { "data-field": "kp-name", class: "wide" }));
    row(box, field("x", kp.x, (v) => command("move_key_point", { name: kp.name, x: num(v), y: kp.y }), { "data-field": "kp-x" }),
      field("y", kp.y, (v) => command("move_key_point", { name: kp.name, x: kp.x, y: num(v) }), { "data-field": "kp-y" }),
      field("z", z, (v) => command("set_key_point", { name: kp.name, z: num(v) ?? 0 }), { "data-field": "kp-z" }),
      field("mass (kg, empty: from panel areas)", kp.mass ?? "", (v) => command("set_key_point", { name: kp.name, mass: v === "" ? null : num(v) }), { "data-field": "kp-mass" }));
    row(box, field("start position x, y, z (m; empty: flat)", kp.position ? kp.position.join(", ") : "", (v) => {
      const p = v === "" ? null : v.split(/[\s,;]+/).filter((t) => t !== "").map(Number);
      command("set_key_point_position", { name: kp.name, position: p });
    }, { "data-field": "kp-position", class: "wide" }));
    for (const a of kp.axes) {
      const lim = (kp.limits || {})[a];
      row(box, field(`stop along ${a}: lower, upper travel (m; empty: none)`, lim ? lim.join(", ") : "", (v) => {
        const p = v === "" ? null : v.split(/[\s,;]+/).filter((t) => t !== "").map(Number);
        command("set_key_point_limits", { name: kp.name, axis: a, limits: p });
      }, { "data-field": `kp-limit-${a}`, class: "wide" }));
    }
    if ((d.motors || []).length) {
      // fixing a key point to a motor's horn by picking the motor (instead of typing its name into carries)
      const pickMotor = document.createElement("select");
      pickMotor.setAttribute("data-field", "kp-carrier");
      for (const name of [""].concat(d.motors.map((m) => m.name))) {
        const o = document.createElement("option"); o.value = name; o.textContent = name || "(no motor)"; pickMotor.appendChild(o);
      }
      pickMotor.value = motorOf(kp.name) || "";
      pickMotor.onchange = () => command("set_carrier", { name: kp.name, motor: pickMotor.value || null });
      row(box, "carried by ", pickMotor);
    }
    const axesRow = row(box, "Allowed axes: ");
    for (const a of ["x", "y", "z"]) {
      const label = document.createElement("label");
      const cb = document.createElement("input");
      cb.type = "checkbox"; cb.checked = kp.axes.includes(a); cb.setAttribute("data-axis", a);
      cb.onchange = () => {
        const axes = ["x", "y", "z"].filter((b) => (b === a ? cb.checked : kp.axes.includes(b)));
        command("set_axes", { name: kp.name, axes });
      };
      label.appendChild(cb); label.appendChild(document.createTextNode(" " + a));
      axesRow.appendChild(label);
    }
    if (!kp.axes.length) axesRow.appendChild(document.createTextNode(" (none: fixed to the world)"));
    for (const act of (d.actuators || []).filter((x) => x.key_point === kp.name)) {
      const div = document.createElement("div");
      div.className = "actuator";
      div.setAttribute("data-actuator", act.name);
      row(div, `Actuator along ${act.axis}: `,
        field("name", act.name, (v) => command("update_actuator", { name: act.name, new_name: v }), { "data-field": "act-name", class: "wide" }),
        button("Remove", () => command("delete_actuator", { name: act.name }), { "data-action": "act-delete" }));
      row(div, field("range from (m)", act.range[0], (v) => command("update_actuator", { name: act.name, range: [num(v), act.range[1]] }), { "data-field": "act-lo" }),
        field("to (m)", act.range[1], (v) => command("update_actuator", { name: act.name, range: [act.range[0], num(v)] }), { "data-field": "act-hi" }));
      row(div, field("kp (N/m)", act.kp, (v) => command("update_actuator", { name: act.name, kp: num(v) }), { "data-field": "act-kp" }),
        field("kv (N s/m)", act.kv, (v) => command("update_actuator", { name: act.name, kv: num(v) }), { "data-field": "act-kv" }),
        field("force limit (N, 0: none)", act.force_limit ?? 0, (v) => command("update_actuator", { name: act.name, force_limit: num(v) }), { "data-field": "act-force" }));
      box.appendChild(div);
    }
    const actRow = row(box, "Actuate along: ");
    for (const a of ["x", "y", "z"])
      actRow.appendChild(button(a, () => command("add_actuator", { key_point: kp.name, axis: a }), { "data-action": `actuate-${a}` }));
    row(box, button("Delete key point (and its lines)", () => command("delete_key_point", { name: kp.name }), { "data-action": "delete" }));
  } else if (sel.type === "line") {
    const ln = d.lines[sel.id];
    row(box, `Line lines[${sel.id}]: ${ln.from} – ${ln.to}`);
    const styles = row(box, "Kind: ");
    for (const s of ["boundary", "mountain", "valley", "unassigned"]) {
      const b = button(s === "boundary" ? "boundary" : `${s} crease`, () => command("set_line", { index: sel.id, style: s }), { "data-style": s });
      if (lineStyle(ln) === s) b.className = "on";
      styles.appendChild(b);
    }
    if (ln.kind === "crease") {
      const mech = (key, label) => field(label, ln[key] ?? "", (v) => command("set_line_mechanics", { index: sel.id, [key]: v === "" ? null : num(v) }),
        { "data-field": `line-${key}` });
      row(box, mech("stiffness", "stiffness (N/rad per m)"), mech("damping", "damping (N s/rad per m)"));
      row(box, mech("rest_angle_deg", "rest angle (deg)"), mech("target_angle_deg", "target angle (deg)"));
      row(box).innerHTML = '<span class="hint">Empty: the pattern\'s crease defaults (Mechanism → Creases).</span>';
    }
    row(box, button("Delete line", () => command("delete_line", { index: sel.id }), { "data-action": "delete" }));
    row(box).innerHTML = '<span class="hint">Keys: M mountain, A valley, N boundary, U unassigned.</span>';
  } else if (sel.type === "panel") {
    const p = d.panels.find((q) => q.name === sel.id);
    const region = (ed.view.regions || {})[p.name];
    row(box, "Panel ", field("name", p.name, (v) => command("rename_panel", { name: p.name, new_name: v },
      () => { ed.selection = { type: "panel", id: v }; render(); }), { "data-field": "panel-name", class: "wide" }));
    row(box, p.seed ? `seed (${p.seed[0]}, ${p.seed[1]})` : `key points ${p.key_points.join(", ")}`);
    row(box, region ? `region: ${region.key_points.join(", ")} (${(region.area * 1e4).toFixed(2)} cm²)` : "no closed region");
    row(box, button("Delete panel", () => command("delete_panel", { name: p.name }), { "data-action": "delete" }));
  } else if (sel.type === "object") {
    const ob = objByName(sel.id);
    row(box, `${ob.shape} `, field("name", ob.name, (v) => command("update_object", { name: ob.name, new_name: v },
      () => { ed.selection = { type: "object", id: v }; render(); }), { "data-field": "obj-name", class: "wide" }));
    const sizeRow = row(box, ob.shape === "sphere" ? "radius (m) " : "half-extents (m) ");
    ob.size.forEach((s, i) => sizeRow.appendChild(field("", s, (v) => {
      const size = ob.size.slice(); size[i] = num(v); command("update_object", { name: ob.name, size });
    }, { "data-field": `obj-size-${i}` })));
    const posRow = row(box, "position (m) ");
    ob.position.forEach((s, i) => posRow.appendChild(field("xyz"[i], s, (v) => {
      const position = ob.position.slice(); position[i] = num(v); command("update_object", { name: ob.name, position });
    }, { "data-field": `obj-pos-${i}` })));
    row(box, field("mass (kg)", ob.mass, (v) => command("update_object", { name: ob.name, mass: num(v) }), { "data-field": "obj-mass" }),
      field("friction", ob.friction, (v) => command("update_object", { name: ob.name, friction: num(v) }), { "data-field": "obj-friction" }));
    row(box, button("Delete object", () => command("delete_object", { name: ob.name }), { "data-action": "delete" }));
  }
}

function drawLegend() {
  const g = $("legend");
  const item = (y, draw, text) => { draw(y); el("text", { x: 48, y: y + 4, "font-size": 12 }, g, text); };
  item(12, (y) => el("circle", { cx: 20, cy: y, r: 6, class: "kp" }, g), "key point (purple)");
  item(32, (y) => el("circle", { cx: 20, cy: y, r: 6, class: "kp actuated" }, g), "actuated key point (yellow)");
  item(52, (y) => el("circle", { cx: 20, cy: y, r: 6, class: "kp fixed" }, g), "fixed key point (no axes)");
  item(72, (y) => el("line", { x1: 6, y1: y, x2: 38, y2: y, class: "line boundary" }, g), "boundary line (black)");
  item(92, (y) => el("line", { x1: 6, y1: y, x2: 38, y2: y, class: "line mountain" }, g), "mountain crease (red, solid)");
  item(112, (y) => el("line", { x1: 6, y1: y, x2: 38, y2: y, class: "line valley" }, g), "valley crease (red, dashed)");
  item(132, (y) => el("line", { x1: 6, y1: y, x2: 38, y2: y, class: "line unassigned" }, g), "unassigned crease (dotted)");
  item(152, (y) => el("rect", { x: 8, y: y - 7, width: 28, height: 14, class: "panel" }, g), "panel (+ its seed)");
  item(174, (y) => el("line", { x1: 6, y1: y, x2: 38, y2: y, class: "err-halo" }, g), "problem: named item");
}

// ---------------------------------------------------------------- canvas input
function setTool(tool) {
  ed.tool = tool; ed.lineStart = null; ed.probe = null; ed.clickError = null;
  document.querySelectorAll("button[data-tool]").forEach((b) => b.classList.toggle("active", b.dataset.tool === tool));
  render();
}
function currentLineStyle() { return document.querySelector('input[name="line-style"]:checked').value; }

function panelSeed(wx, wy) {
  // the snapped point, unless snapping would put the seed on a line: then the click to 0.1 mm
  const sx = snapValue(wx), sy = snapValue(wy);
  const d = doc();
  const [px, py] = toScreen(sx, sy);
  const onLine = (d.lines || []).some((ln) => {
    const a = kpByName(ln.from), b = kpByName(ln.to);
    return a && b && segDist([px, py], toScreen(a.x, a.y), toScreen(b.x, b.y)) < 2;
  });
  return onLine ? [Math.round(wx * 1e4) / 1e4, Math.round(wy * 1e4) / 1e4] : [sx, sy];
}

svg.addEventListener("mousedown", (e) => {
  if (e.button !== 0) return;
  const [px, py] = eventPx(e);
  const [wx, wy] = toWorld(px, py);
  const hit = pick(px, py);
  ed.clickError = null;
  if (ed.tool === "select") {
    ed.selection = hit;
    if (hit && (hit.type === "kp" || hit.type === "object")) ed.drag = { type: hit.type, id: hit.id, startPx: [px, py], moved: false, world: [wx, wy] };
    else if (!hit) ed.pan = { startPx: [px, py], ox: ed.ox, oy: ed.oy };
    render();
  } else if (ed.tool === "keypoint") {
    if (hit && hit.type === "kp") { ed.selection = hit; render(); return; }
    const x = snapValue(wx), y = snapValue(wy);
    command("add_key_point", { x, y }, () => {
      const kps = doc().key_points; ed.selection = { type: "kp", id: kps[kps.length - 1].name }; render();
    });
  } else if (ed.tool === "line") {
    if (!hit || hit.type !== "kp") {
      status("Lines join existing key points: click a key point (add one with the Key point tool).", true);
      return;
    }
    if (!ed.lineStart) { ed.lineStart = hit.id; render(); status(`line from ${hit.id}: click the key point it goes to (Esc ends)`); return; }
    if (ed.lineStart === hit.id) { ed.lineStart = null; render(); return; }
    const start = ed.lineStart;
    command("add_line", { start, end: hit.id, style: currentLineStyle() }, () => { ed.lineStart = hit.id; render(); });
  } else if (ed.tool === "panel") {
    const [x, y] = panelSeed(wx, wy);
    command("add_panel", { x, y }, () => {
      const ps = doc().panels; ed.selection = { type: "panel", id: ps[ps.length - 1].name }; ed.probe = null; render();
    }).then((out) => { if (!out.ok) { ed.clickError = { x, y, text: out.error }; render(); } });
  } else if (ed.tool === "sphere" || ed.tool === "box") {
    command("add_object", { shape: ed.tool, x: snapValue(wx), y: snapValue(wy) }, () => {
      const obs = doc().objects; ed.selection = { type: "object", id: obs[obs.length - 1].name }; render();
    });
  }
});

let probeTimer = null, probeAt = null;
svg.addEventListener("mousemove", (e) => {
  const [px, py] = eventPx(e);
  const [wx, wy] = toWorld(px, py);
  ed.cursor = [snapValue(wx), snapValue(wy)];
  $("cursor-pos").textContent = `x ${ed.cursor[0]} m, y ${ed.cursor[1]} m`;
  if (ed.drag) {
    if (Math.hypot(px - ed.drag.startPx[0], py - ed.drag.startPx[1]) > 3) ed.drag.moved = true;
    ed.drag.world = [snapValue(wx), snapValue(wy)];
    render();
  } else if (ed.pan) {
    ed.ox = ed.pan.ox + px - ed.pan.startPx[0]; ed.oy = ed.pan.oy + py - ed.pan.startPx[1];
    render();
  } else if (ed.tool === "line" && ed.lineStart) {
    render();
  } else if (ed.tool === "panel") {
    clearTimeout(probeTimer);
    probeTimer = setTimeout(async () => {
      const [x, y] = panelSeed(wx, wy);
      if (probeAt && probeAt[0] === x && probeAt[1] === y) return;
      probeAt = [x, y];
      const out = await request("/api/probe", { x, y });
      ed.probe = out; render();
    }, 120);
  }
});

window.addEventListener("mouseup", () => {
  if (ed.drag) {
    const drag = ed.drag;
    ed.drag = null;
    if (drag.moved) {
      const [x, y] = drag.world;
      command(drag.type === "kp" ? "move_key_point" : "move_object", { name: drag.id, x, y }).then(() => render());
    } else render();
  }
  ed.pan = null;
});

svg.addEventListener("wheel", (e) => {
  e.preventDefault();
  const [px, py] = eventPx(e);
  const [wx, wy] = toWorld(px, py);
  ed.scale = Math.min(1e5, Math.max(50, ed.scale * (e.deltaY < 0 ? 1.15 : 1 / 1.15)));
  ed.ox = px - wx * ed.scale; ed.oy = py + wy * ed.scale;
  render();
}, { passive: false });

function fitView() {
  const d = doc();
  const pts = (d.key_points || []).map((k) => [k.x, k.y]).concat((d.objects || []).map((o) => o.position.slice(0, 2)));
  if (!pts.length) { ed.scale = 2000; ed.ox = 120; ed.oy = (svg.clientHeight || 600) - 80; render(); return; }
  const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  const w = svg.clientWidth || 800, h = svg.clientHeight || 600;
  ed.scale = Math.min(1e5, Math.max(50, 0.75 * Math.min(w / Math.max(x1 - x0, 1e-3), h / Math.max(y1 - y0, 1e-3))));
  ed.ox = w / 2 - ed.scale * (x0 + x1) / 2; ed.oy = h / 2 + ed.scale * (y0 + y1) / 2;
  render();
}
ed.fitView = fitView;

function deleteSelection() {
  const sel = ed.selection;
  if (!sel) return;
  const ops = { kp: ["delete_key_point", { name: sel.id }], line: ["delete_line", { index: sel.id }],
    panel: ["delete_panel", { name: sel.id }], object: ["delete_object", { name: sel.id }] };
  const [op, args] = ops[sel.type];
  ed.selection = null;
  command(op, args);
}

document.addEventListener("keydown", (e) => {
  if (e.target.tagName === "INPUT" || e.target.tagName === "SELECT") return;
  const key = e.key.toLowerCase();
  if ((e.ctrlKey || e.metaKey) && key === "z") { e.preventDefault(); command(e.shiftKey ? "redo" : "undo"); return; }
  if ((e.ctrlKey || e.metaKey) && key === "y") { e.preventDefault(); command("redo"); return; }
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  if (key === "escape") { ed.lineStart = null; ed.clickError = null; ed.selection = null; render(); return; }
  if (key === "delete" || key === "backspace") { e.preventDefault(); deleteSelection(); return; }
  if (ed.selection && ed.selection.type === "line" && "manu".includes(key)) {
    const style = { m: "mountain", a: "valley", n: "boundary", u: "unassigned" }[key];
    command("set_line", { index: ed.selection.id, style });
    return;
  }
  const tools = { v: "select", k: "keypoint", l: "line", p: "panel", s: "sphere", b: "box" };
  if (tools[key]) setTool(tools[key]);
  if (key === "f") fitView();
});

// ---------------------------------------------------------------- files
function download(name, text, type) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a); a.click(); a.remove();
}

async function openPath(path) {
  const out = await request("/api/open", { path });
  ed.selection = null; ed.clickError = null;
    handle(out);
  if (out.ok) fitView();
}

function bindFiles() {
  $("btn-new").onclick = () => { ed.selection = null; command("new", {}, () => fitView()); };
  $("btn-undo").onclick = () => command("undo");
  $("btn-redo").onclick = () => command("redo");
  $("btn-fit").onclick = () => fitView();
  $("pattern-name").addEventListener("keydown", (e) => { if (e.key === "Enter") e.target.blur(); });
  $("pattern-name").addEventListener("change", (e) => command("set_name", { name: e.target.value.trim() }));
  $("btn-open").onclick = () => openPath($("file-path").value.trim());
  $("example").onchange = (e) => { if (e.target.value) { openPath(e.target.value); e.target.value = ""; } };
  $("btn-save").onclick = async () => handle(await request("/api/save", { path: $("file-path").value.trim() }));
  $("btn-download").onclick = async () => {
    const out = await request("/api/yaml", null, "GET");
    if (out.text !== undefined && out.ok !== false) download(`${doc().name || "pattern"}.yaml`, out.text, "application/x-yaml");
    else handle(out);
  };
  $("upload").onchange = async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    const out = await request("/api/open_text", { filename: file.name, text: await file.text() });
    e.target.value = "";
    handle(out);
    if (out.ok) fitView();
  };
  $("btn-mjcf").onclick = async () => {
    const path = $("mjcf-path").value.trim();
    if (path) { handle(await request("/api/export_mjcf", { path })); return; }
    const out = await request("/api/mjcf", {});
    if (out.ok) { download(`${doc().name || "pattern"}.xml`, out.xml, "application/xml"); status("MJCF downloaded"); }
    else handle(out);
  };
}

// ---------------------------------------------------------------- start
async function start() {
  document.querySelectorAll("button[data-tool]").forEach((b) => { b.onclick = () => setTool(b.dataset.tool); });
  bindFiles(); drawLegend();
  await mechanism.load();
  explore.init(mechanism.choices);
  const examples = await request("/api/examples", null, "GET");
  for (const name of examples.examples || []) {
    const option = document.createElement("option"); option.value = name; option.textContent = name;
    $("example").appendChild(option);
  }
  const view = await request("/api/state", null, "GET");
  setView(view);
  setTool("select");
  if ((view.doc.key_points || []).length) fitView();
  else { ed.oy = (svg.clientHeight || 600) - 80; render(); }
  window.addEventListener("resize", render);
  if (!(view.doc.key_points || []).length && !location.hash.includes("edit")) await explore.startPage();
  document.body.dataset.ready = "1";
  status("Ready. Pick a tool on the left; problems show in orange where they are.");
}
// after mechanism.js, explore.js and the 3D view (a module, deferred) have run
document.addEventListener("DOMContentLoaded", start);
