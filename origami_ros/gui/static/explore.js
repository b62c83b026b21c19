// Designs explored from the page (sliders over a registry design, evaluate, a coarse sweep as a
// heatmap whose cells load their design) and the start page (built-in examples and library
// folders, with thumbnails). Uses editor.js's globals (request, command, handle, fitView).
(function () {
"use strict";

const explore = { family: null, values: {}, sweep: null, sweepTimer: null };
window.explore = explore;

function designControls(choices) {
  const box = document.getElementById("design-sliders");
  box.innerHTML = "";
  const families = Object.keys(choices.designs || {});
  const pick = document.getElementById("design-family");
  pick.innerHTML = "";
  for (const f of families) { const o = document.createElement("option"); o.value = f; o.textContent = f; pick.appendChild(o); }
  explore.family = explore.family || families[0];
  pick.value = explore.family;
  pick.onchange = () => { explore.family = pick.value; explore.values = {}; designControls(choices); };
  if (!explore.family) return;
  for (const p of choices.designs[explore.family].parameters) {
    if (explore.values[p.name] === undefined) explore.values[p.name] = p.default;
    const [lo, hi] = p.bounds;
    const row = document.createElement("div"); row.className = "design-row";
    const label = document.createElement("label"); label.title = p.description;
    const slider = document.createElement("input");
    Object.assign(slider, { type: "range", min: lo, max: hi, step: (hi - lo) / 200, value: explore.values[p.name], id: `design-${p.name}` });
    const box2 = document.createElement("input");
    Object.assign(box2, { value: explore.values[p.name], size: 7, id: `design-${p.name}-value` });
    const set = (v) => { explore.values[p.name] = v; slider.value = v; box2.value = v; };
    slider.oninput = () => { box2.value = slider.value; };
    slider.onchange = () => { set(Number(slider.value)); loadDesign(); };
    box2.addEventListener("keydown", (e) => { if (e.key === "Enter") box2.blur(); e.stopPropagation(); });
    box2.onchange = () => { set(Number(box2.value)); loadDesign(); };
    label.append(`${p.name} (${p.unit}) `, slider, box2);
    row.appendChild(label); box.appendChild(row);
  }
}

async function loadDesign() {
  await command("load_design", { family: explore.family, values: explore.values }, () => fitView());
}
explore.loadDesign = loadDesign;

async function evaluateDesign() {
  const out_el = document.getElementById("design-result");
  out_el.textContent = "evaluating (the throw is simulated on the server)…";
  const out = await request("/api/evaluate", { family: explore.family, values: explore.values,
                                               preset: document.getElementById("design-preset").value });
  if (!out.ok) { out_el.textContent = out.error; return out; }
  const e = out.evaluation;
  out_el.dataset.distance = e.distance_m;
  out_el.textContent = `distance ${e.distance_m.toFixed(4)} m` + (e.error ? ` (failed: ${e.error})` : "") +
    `; stable ${e.stable ? "yes" : "no"}, launched ${e.launched ? "yes" : "no"}, preset ${e.preset}, ` +
    `${e.wall_time_s.toFixed(2)} s`;
  return out;
}

async function startSweep() {
  const side = Number(document.getElementById("sweep-side").value) || 4;
  const out = await request("/api/sweep", { family: explore.family, side, preset: document.getElementById("design-preset").value });
  if (!out.ok) { handle(out); return; }
  clearInterval(explore.sweepTimer);
  explore.sweepTimer = setInterval(pollSweep, 300);
}

async function pollSweep() {
  const out = await fetch("/api/sweep").then((r) => r.json());
  if (!out.ok) return;
  explore.sweep = out;
  const bar = document.getElementById("sweep-progress");
  bar.max = out.total; bar.value = out.evaluated;
  document.getElementById("sweep-count").textContent = `${out.evaluated} of ${out.total}` + (out.error ? ` ${out.error}` : "");
  drawHeatmap(out);
  if (out.done) { clearInterval(explore.sweepTimer); document.body.dataset.sweepDone = String(out.sweep); }
}

function drawHeatmap(state) {
  // rows: the first parameter, columns: the second; colour: distance, from white (0) to dark red
  const NS = "http://www.w3.org/2000/svg", svg = document.getElementById("heatmap");
  svg.innerHTML = "";
  const [a, b] = state.axes, cw = 260 / b.values.length, ch = 160 / a.values.length;
  const best = Math.max(1e-9, ...state.cells.map((c) => c.distance_m || 0));
  for (const c of state.cells) {
    const r = document.createElementNS(NS, "rect");
    const t = (c.distance_m || 0) / best;
    Object.entries({ x: 40 + c.j * cw, y: 10 + (a.values.length - 1 - c.i) * ch, width: cw - 1, height: ch - 1,
      fill: `hsl(0, ${20 + 70 * t}%, ${95 - 55 * t}%)`, class: "cell", "data-i": c.i, "data-j": c.j }).forEach(([k, v]) => r.setAttribute(k, v));
    const title = document.createElementNS(NS, "title");
    title.textContent = `${a.name} ${c.design[a.name].toPrecision(4)}, ${b.name} ${c.design[b.name].toPrecision(4)}: ` +
      `${(c.distance_m || 0).toFixed(3)} m${c.error ? ` (${c.error})` : ""}`;
    r.appendChild(title);
    r.onclick = () => {
      explore.values = { ...c.design };
      designControls(mechanism.choices);
      loadDesign();
      document.getElementById("design-result").textContent = `loaded the cell's design: ${title.textContent}`;
    };
    svg.appendChild(r);
  }
  const label = (x, y, text, anchor = "start") => {
    const t = document.createElementNS(NS, "text"); t.setAttribute("x", x); t.setAttribute("y", y);
    t.setAttribute("font-size", 10); t.setAttribute("text-anchor", anchor); t.textContent = text; svg.appendChild(t);
  };
  label(40, 184, `${b.name} ${b.values[0].toPrecision(3)} … ${b.values[b.values.length - 1].toPrecision(3)} →`);
  label(2, 20, `${a.name}`); label(2, 32, `↑ ${a.values[a.values.length - 1].toPrecision(4)}`);
  label(2, 168, `${a.values[0].toPrecision(4)}`);
  label(300, 184, `best ${best.toFixed(3)} m`, "end");
}

// ---------------------------------------------------------------- start page
async function startPage() {
  const page = document.getElementById("start-page"), list = document.getElementById("start-list");
  const out = await fetch("/api/library").then((r) => r.json());
  list.innerHTML = "";
  let source = null;
  for (const e of out.entries || []) {
    if (e.source !== source) {
      source = e.source;
      const h = document.createElement("h3"); h.textContent = source === "example" ? "Built-in examples" : `Library: ${source}`;
      list.appendChild(h);
    }
    const card = document.createElement("button"); card.className = "start-card"; card.dataset.entry = e.id;
    const NS = "http://www.w3.org/2000/svg", thumb = document.createElementNS(NS, "svg");
    thumb.setAttribute("viewBox", "-0.05 -0.05 1.1 1.1"); thumb.setAttribute("width", 110); thumb.setAttribute("height", 110);
    card.appendChild(thumb);
    const name = document.createElement("div"); name.textContent = e.name; card.appendChild(name);
    card.onclick = async () => {
      const res = await request("/api/open_library", { id: e.id });
      handle(res);
      if (res.ok) { page.hidden = true; fitView(); }
    };
    list.appendChild(card);
    fetch(`/api/thumbnail?id=${encodeURIComponent(e.id)}`).then((r) => r.json()).then((t) => {
      drawThumb(thumb, t.lines || []);
      if (t.problem) {
        // what opening it would say, so a folded form or a broken file is known before the click
        const why = document.createElement("div"); why.className = "hint start-problem"; why.textContent = t.problem;
        card.appendChild(why); card.title = t.problem;
      }
    });
  }
  page.hidden = false;
}

function drawThumb(svg, lines) {
  const NS = "http://www.w3.org/2000/svg";
  const colour = { boundary: "#000", mountain: "#d62728", valley: "#1f77b4", unassigned: "#999" };
  const width = lines.length > 500 ? 0.003 : 0.012;
  for (const [x0, y0, x1, y1, style] of lines) {
    const l = document.createElementNS(NS, "line");
    Object.entries({ x1: x0, y1: 1 - y0, x2: x1, y2: 1 - y1, stroke: colour[style] || "#999", "stroke-width": width })
      .forEach(([k, v]) => l.setAttribute(k, v));
    svg.appendChild(l);
  }
  svg.dataset.lines = lines.length;
}

// the sliders follow the design the open pattern was generated at (its metadata says), so
// opening the shipped catapult puts them where its file is
explore.sync = function (d) {
  const design = ((d || {}).metadata || {}).design;
  const family = ((mechanism.choices || {}).designs || {})[explore.family];
  if (!design || !family) return;
  for (const p of family.parameters) {
    const v = design[p.name];
    if (typeof v !== "number" || v === explore.values[p.name]) continue;
    explore.values[p.name] = v;
    const slider = document.getElementById(`design-${p.name}`), box = document.getElementById(`design-${p.name}-value`);
    if (slider) slider.value = v;
    if (box && document.activeElement !== box) box.value = v;
  }
};
explore.startPage = startPage;
explore.init = function (choices) {
  designControls(choices);
  document.getElementById("design-evaluate").onclick = evaluateDesign;
  document.getElementById("design-load").onclick = loadDesign;
  document.getElementById("sweep-start").onclick = startSweep;
  document.getElementById("btn-start-page").onclick = startPage;
  document.getElementById("start-blank").onclick = () => { document.getElementById("start-page").hidden = true; };
};
explore.evaluate = evaluateDesign;
}());
