// The mechanism's sections as forms: motors (with their motor model), actuators, the actuation
// profile as a keyframe timeline, merges, material, crease defaults, objects, task and effects.
// Each change sends the whole section (set_section); the server keeps it and the problems list
// shows what `origami build` says about it. Uses editor.js's globals (command, doc, ed).
(function () {
"use strict";

const mech = { choices: null, tab: "motors" };
window.mechanism = mech;

// what is not a number goes to the server as typed, so the problems list says what is wrong with it
const asNumber = (t) => (t.trim() !== "" && Number.isFinite(Number(t)) ? Number(t) : t);
const vec = (text) => String(text).split(/[\s,;]+/).filter((s) => s !== "").map(asNumber);
const names = (text) => String(text).split(/[\s,;]+/).filter((s) => s !== "");

// field kinds: text, number, vec (numbers), names (key point names), select:CHOICES, bool (absent: on),
// bool:off (absent: off), contacts
const SPECS = {
  motors: {
    title: "Motors", list: true, what: "motor",
    template: (i) => ({ name: `motor${i + 1}`, pivot: [0, 0, 0], axis: [1, 0, 0], carries: [], range_deg: [-5, 90],
      model: "XL430-W250-T", kp: 2.0, kv: 0.02, horn_mass: 0.005, armature: 1e-5, force_limit: 0.0,
      profile_velocity_deg_s: 119.74817918234204, profile_acceleration_deg_s2: 0.0 }),
    fields: [["name", "text", "name"], ["pivot", "vec", "pivot x y z (m)"], ["axis", "vec", "axis x y z"],
      ["carries", "names", "carries key points"], ["range_deg", "vec", "range (deg)"],
      ["model", "select:motor_models", "motor model"], ["kp", "number", "kp (N m/rad, ideal)"],
      ["kv", "number", "kv (N m s/rad, ideal)"], ["force_limit", "number", "torque limit (N m, ideal; 0 none)"],
      ["horn_mass", "number", "horn mass (kg)"], ["armature", "number", "armature (kg m²)"],
      ["profile_velocity_deg_s", "number", "profile velocity (deg/s)"],
      ["profile_acceleration_deg_s2", "number", "profile acceleration (deg/s²)"]],
  },
  actuators: {
    title: "Actuators", list: true, what: "actuator",
    template: (i) => ({ name: `act${i + 1}`, key_point: "", axis: "z", range: [0, 0.05], kp: 5.0, kv: 0.05, force_limit: 0 }),
    fields: [["name", "text", "name"], ["key_point", "text", "key point"], ["axis", "select:axes", "axis"],
      ["range", "vec", "range (m)"], ["kp", "number", "kp (N/m)"], ["kv", "number", "kv (N s/m)"],
      ["force_limit", "number", "force limit (N; 0 none)"]],
  },
  objects: {
    title: "Objects", list: true, what: "object",
    template: (i) => ({ name: `sphere${i + 1}`, shape: "sphere", size: [0.01], mass: 0.001, position: [0, 0, 0.011],
      quaternion: [1, 0, 0, 0], friction: 0.8, free: true }),
    fields: [["name", "text", "name"], ["shape", "select:shapes", "shape"], ["size", "vec", "radius or half-extents (m)"],
      ["mass", "number", "mass (kg)"], ["position", "vec", "position x y z (m)"], ["quaternion", "vec", "quaternion w x y z"],
      ["friction", "number", "friction"], ["free", "bool", "free to move"]],
  },
  merge: { title: "Merges", groups: true },
  simulation: { title: "Simulation", mapping: true, fields: () => simulationFields() },
  profile: { title: "Profile", timeline: true },
  material: {
    title: "Material", mapping: true,
    fields: [["preset", "select:material_names", "preset"], ["areal_density", "number", "areal density (kg/m²)"],
      ["young", "number", "Young's modulus (Pa)"], ["poisson", "number", "Poisson's ratio"],
      ["thickness", "number", "thickness (m)"], ["loss_factor", "number", "loss factor"]],
  },
  creases: {
    title: "Creases", mapping: true,
    fields: [["stiffness", "number", "stiffness (N/rad per m)"], ["damping", "number", "damping (N s/rad per m)"],
      ["rest_angle_deg", "number", "rest angle (deg; empty: the start pose)"],
      ["elastic_limit_deg", "number", "elastic limit (deg; empty: never yields)"]],
  },
  task: {
    title: "Task", mapping: true,
    fields: [["kind", "select:task_kinds", "kind"], ["object", "text", "object watched"],
      ["seconds", "number", "seconds"], ["settled_start", "bool:off", "settle before the profile"]],
  },
  effects: {
    title: "Effects", mapping: true,
    fields: [["contacts", "contacts", "contacts (none ticked: inferred)"], ["gravity", "bool", "gravity"],
      ["friction", "bool", "friction"], ["bending", "bool", "bending"]],
  },
};
mech.specs = SPECS;

// the simulation section's keys, from the rules the file reader checks them by
function simulationFields() {
  return ((mech.choices || {}).simulation || []).map((r) => {
    const label = r.why ? `${r.key} (${r.why.split(";")[0]})` : r.key;
    if (r.kind === "choice") return [r.key, `select:sim.${r.key}`, label];
    if (r.kind === "flag") return [r.key, "select:flag", label];
    return [r.key, r.kind === "vector" ? "vec" : "number", label];
  });
}

function options(kind) {
  const c = mech.choices || {};
  if (kind === "flag") return ["", "true", "false"];
  if (kind.startsWith("sim.")) return [""].concat(((c.simulation || []).find((r) => `sim.${r.key}` === kind) || {}).choices || []);
  if (kind === "axes") return ["x", "y", "z"];
  if (kind === "shapes") return ["sphere", "box"];
  if (kind === "material_names") return [""].concat(Object.keys(c.materials || {}));
  return c[kind] || [];
}

function send(section, value) { return command("set_section", { section, value }); }

function input(kind, value, onCommit, id) {
  let el;
  if (kind.startsWith("select:")) {
    el = document.createElement("select");
    const opts = options(kind.slice(7));
    for (const o of opts.includes(value) || value === undefined ? opts : opts.concat([value])) {
      const op = document.createElement("option"); op.value = o; op.textContent = o === "" ? "(not set)" : o; el.appendChild(op);
    }
    el.value = value === undefined ? opts[0] : String(value);
    // a flag goes back as true/false, an empty choice as "not set"
    el.onchange = () => onCommit(el.value === "" ? null : kind === "select:flag" ? el.value === "true" : el.value);
  } else if (kind.startsWith("bool")) {
    // absent: the file's default, on unless the kind says "bool:off"
    el = document.createElement("input"); el.type = "checkbox"; el.checked = value === undefined ? kind !== "bool:off" : !!value;
    el.onchange = () => onCommit(el.checked);
  } else if (kind === "contacts") {
    el = document.createElement("span");
    for (const pair of options("contact_pairs")) {
      const box = document.createElement("input"); box.type = "checkbox"; box.dataset.pair = pair;
      box.checked = Array.isArray(value) && value.includes(pair);
      box.onchange = () => onCommit([...el.querySelectorAll("input:checked")].map((b) => b.dataset.pair));
      const label = document.createElement("label"); label.append(box, pair); el.appendChild(label);
    }
  } else {
    el = document.createElement("input");
    el.value = value === undefined || value === null ? "" : (Array.isArray(value) ? value.join(", ") : value);
    el.addEventListener("keydown", (e) => { if (e.key === "Enter") el.blur(); e.stopPropagation(); });
    el.onchange = () => {
      const t = el.value.trim();
      onCommit(kind === "number" ? (t === "" ? null : asNumber(t)) : kind === "vec" ? vec(t) : kind === "names" ? names(t) : t);
    };
  }
  el.id = id;
  return el;
}

function labelled(text, el) {
  const l = document.createElement("label"); l.className = "mech-field";
  const s = document.createElement("span"); s.textContent = text; l.append(s, el); return l;
}

function withField(obj, key, value) {
  const out = { ...obj };
  if (value === null || value === "" || (Array.isArray(value) && value.length === 0 && key === "contacts")) delete out[key];
  else out[key] = value;
  return out;
}

function renderList(box, section, spec) {
  const items = doc()[section] || [];
  items.forEach((item, i) => {
    const card = document.createElement("fieldset"); card.className = "mech-item";
    const legend = document.createElement("legend"); legend.textContent = `${spec.what} ${item.name || i}`; card.appendChild(legend);
    for (const [key, kind, text] of spec.fields) {
      card.appendChild(labelled(text, input(kind, item[key], (v) => {
        const next = items.slice(); next[i] = withField(item, key, v); send(section, next);
      }, `sec-${section}-${i}-${key}`)));
    }
    const del = document.createElement("button"); del.textContent = `Delete ${spec.what}`; del.id = `sec-${section}-${i}-delete`;
    del.onclick = () => send(section, items.filter((_, k) => k !== i));
    card.appendChild(del);
    box.appendChild(card);
  });
  const add = document.createElement("button"); add.textContent = `Add ${spec.what}`; add.id = `sec-${section}-add`;
  add.onclick = () => send(section, items.concat([spec.template(items.length)]));
  box.appendChild(add);
}

function renderMapping(box, section, spec) {
  const value = doc()[section] || {};
  for (const [key, kind, text] of (typeof spec.fields === "function" ? spec.fields() : spec.fields)) {
    box.appendChild(labelled(text, input(kind, value[key], (v) => {
      let next = withField(value, key, v);
      if (section === "material" && key === "preset" && v) {
        // a preset fills its values in; they stay editable
        next = { preset: v, ...mech.choices.materials[v] }; delete next.source;
      }
      if (section === "material" && key !== "preset") delete next.preset;
      send(section, next);
    }, `sec-${section}-${key}`)));
  }
  if (section === "material") {
    const src = value.preset && mech.choices.materials[value.preset];
    if (src) { const p = document.createElement("p"); p.className = "hint"; p.textContent = src.source; box.appendChild(p); }
  }
}

function renderGroups(box) {
  const groups = doc().merge || [];
  const p = document.createElement("p"); p.className = "hint";
  p.textContent = "Each group joins key points into one (e.g. the two ends of a closed loop).";
  box.appendChild(p);
  groups.forEach((g, i) => {
    const row = document.createElement("div");
    row.appendChild(labelled(`group ${i + 1}`, input("names", g, (v) => {
      const next = groups.slice(); next[i] = v; send("merge", next.filter((x) => x.length));
    }, `sec-merge-${i}`)));
    const del = document.createElement("button"); del.textContent = "Delete"; del.onclick = () => send("merge", groups.filter((_, k) => k !== i));
    row.appendChild(del); box.appendChild(row);
  });
  const add = document.createElement("button"); add.textContent = "Add merge group"; add.id = "sec-merge-add";
  add.onclick = () => send("merge", groups.concat([[]]));
  box.appendChild(add);
}

function controls() {
  const d = doc();
  return (d.actuators || []).map((a) => [a.name, "m"]).concat((d.motors || []).map((m) => [m.name, "deg"]));
}

function renderTimeline(box) {
  const frames = doc().profile || [];
  const ctl = controls();
  const presets = document.createElement("div");
  for (const name of (mech.choices || {}).profile_presets || []) {
    const b = document.createElement("button"); b.id = `profile-preset-${name}`;
    b.textContent = name === "catapult_throw" ? "Preset: catapult throw (75° at 2.09 rad/s)" : `Preset: ${name}`;
    b.onclick = () => command("profile_preset", { preset: name });
    presets.appendChild(b);
  }
  box.appendChild(presets);
  box.appendChild(timelinePlot(frames, ctl));
  const table = document.createElement("table"); table.className = "timeline";
  const head = table.insertRow();
  for (const h of ["t (s)"].concat(ctl.map(([n, u]) => `${n} (${u})`), [""])) { const th = document.createElement("th"); th.textContent = h; head.appendChild(th); }
  frames.forEach((f, i) => {
    const tr = table.insertRow();
    const commit = (next) => send("profile", frames.map((g, k) => (k === i ? next : g)));
    tr.insertCell().appendChild(input("number", f.t, (v) => commit({ ...f, t: v }), `sec-profile-${i}-t`));
    for (const [name] of ctl) {
      tr.insertCell().appendChild(input("number", (f.targets || {})[name], (v) => {
        const targets = { ...(f.targets || {}) };
        if (v === null) delete targets[name]; else targets[name] = v;
        commit({ ...f, targets });
      }, `sec-profile-${i}-${name}`));
    }
    const del = document.createElement("button"); del.textContent = "×"; del.title = "delete this keyframe";
    del.onclick = () => send("profile", frames.filter((_, k) => k !== i));
    tr.insertCell().appendChild(del);
  });
  box.appendChild(table);
  const add = document.createElement("button"); add.textContent = "Add keyframe"; add.id = "sec-profile-add";
  add.onclick = () => {
    const last = frames[frames.length - 1];
    const targets = last ? { ...last.targets } : Object.fromEntries(ctl.map(([n]) => [n, 0]));
    send("profile", frames.concat([{ t: last ? Math.round((last.t + 0.5) * 1000) / 1000 : 0, targets }]));
  };
  box.appendChild(add);
}

function timelinePlot(frames, ctl) {
  // each control's target over time: keyframes as dots, linear in between (as the profile plays)
  const NS = "http://www.w3.org/2000/svg", w = 400, h = 90;
  const svg = document.createElementNS(NS, "svg"); svg.setAttribute("width", w); svg.setAttribute("height", h);
  svg.setAttribute("class", "timeline-plot");
  if (!frames.length || !ctl.length) return svg;
  const tMax = Math.max(frames[frames.length - 1].t, 1e-3);
  const colours = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e"];
  ctl.forEach(([name], k) => {
    const vals = frames.map((f) => (f.targets || {})[name]).filter((v) => v !== undefined);
    const lo = Math.min(0, ...vals), hi = Math.max(1e-9, ...vals);
    const pts = frames.filter((f) => (f.targets || {})[name] !== undefined)
      .map((f) => [10 + (w - 20) * f.t / tMax, h - 10 - (h - 20) * (f.targets[name] - lo) / (hi - lo)]);
    const line = document.createElementNS(NS, "polyline");
    line.setAttribute("points", pts.map((p) => p.join(",")).join(" "));
    line.setAttribute("fill", "none"); line.setAttribute("stroke", colours[k % colours.length]); line.setAttribute("stroke-width", 2);
    svg.appendChild(line);
    for (const [x, y] of pts) {
      const dot = document.createElementNS(NS, "circle"); dot.setAttribute("cx", x); dot.setAttribute("cy", y);
      dot.setAttribute("r", 3.5); dot.setAttribute("fill", colours[k % colours.length]); svg.appendChild(dot);
    }
  });
  return svg;
}

mech.render = function () {
  const box = document.getElementById("mech-body");
  if (!box || !ed.view) return;
  const tabs = document.getElementById("mech-tabs");
  if (!tabs.childElementCount) {
    for (const [section, spec] of Object.entries(SPECS)) {
      const b = document.createElement("button"); b.textContent = spec.title; b.dataset.section = section;
      b.onclick = () => { mech.tab = section; mech.render(); };
      tabs.appendChild(b);
    }
  }
  tabs.querySelectorAll("button").forEach((b) => b.classList.toggle("on", b.dataset.section === mech.tab));
  // a field being typed in keeps its text: only redraw when focus is elsewhere
  if (box.contains(document.activeElement) && document.activeElement.tagName === "INPUT" &&
      document.activeElement.type !== "checkbox") return;
  box.innerHTML = "";
  const spec = SPECS[mech.tab];
  if (spec.list) renderList(box, mech.tab, spec);
  else if (spec.mapping) renderMapping(box, mech.tab, spec);
  else if (spec.groups) renderGroups(box);
  else if (spec.timeline) renderTimeline(box);
};

mech.load = async function () {
  mech.choices = await request("/api/choices", null, "GET");
  mech.render();
};
}());
