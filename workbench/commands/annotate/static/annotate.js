// workbench annotate: place and correct landmarks in every view (plain JS, no build step).
// Image pixels put (0, 0) at the centre of the top-left pixel: screen = (u + 0.5) * scale + offset.
"use strict";

const S = {
  names: [], views: [], calibrated: false, view: 0, point: 0,
  marks: {},        // camera -> {name: [x, y]}
  errors: {},       // camera -> {name: px} after the last re-triangulation
  curves: {},       // camera -> [[x, y], ...] epipolar curves of the current point in the current view
  frames: {},       // camera -> {scale, ox, oy}
  images: {},       // camera -> HTMLImageElement
  labels: true, chartWhole: false, dirty: false, drag: null, pan: null,
};
const CURVE_COLORS = ["#37c8ff", "#ff6bd5", "#8cff5a", "#ffb347", "#b59cff", "#ff5a5a"];
const HIT_PX = 9;
const $ = (id) => document.getElementById(id);
const canvas = $("canvas");
const ctx = canvas.getContext("2d");

// ------------------------------------------------------------------ start
async function start() {
  const st = await (await fetch("api/state")).json();
  S.names = st.names; S.views = st.views; S.calibrated = st.calibrated;
  for (const v of S.views) {
    S.marks[v.name] = Object.assign({}, v.points);
    if (v.image) {
      const img = new Image();
      img.onload = () => { if (currentView() === v) draw(); };
      img.src = v.image;
      S.images[v.name] = img;
    }
  }
  $("notes").textContent = st.notes.join("\n");
  $("calib").textContent = S.calibrated
    ? "calibrated: dashed, the current point's epipolar lines from the other views; each point's colour, its error after " +
      "re-triangulating every view's marks (blue up to 2 px, yellow up to 5 px, red beyond)"
    : "not calibrated: no epipolar lines or errors (give --run RUN_DIR of a calibrated run)";
  buildTabs(); buildPoints();
  const svg = await (await fetch("chart.svg")).text();
  $("chart").innerHTML = svg;
  $("chart").addEventListener("click", (e) => {
    const name = e.target.closest("[data-name]")?.dataset.name;
    if (name) selectPoint(S.names.indexOf(name));
  });
  resize();
  selectView(0);
  retriangulate();
  window.annotate = api;   // for tests and the console: see api below
  document.body.dataset.ready = "1";
}

const currentView = () => S.views[S.view];
const currentName = () => S.names[S.point];

function buildTabs() {
  const nav = $("views");
  nav.innerHTML = "";
  S.views.forEach((v, i) => {
    const b = document.createElement("button");
    b.dataset.view = v.name;
    b.title = `points from ${v.source}`;
    b.addEventListener("click", () => selectView(i));
    nav.appendChild(b);
  });
  updateTabs();
}

function updateTabs() {
  [...$("views").children].forEach((b, i) => {
    const v = S.views[i];
    b.className = i === S.view ? "active" : "";
    b.innerHTML = `${i + 1} ${escapeHtml(v.name)}<span class="count">${Object.keys(S.marks[v.name]).length}/${S.names.length}</span>`;
  });
}

function buildPoints() {
  const box = $("points");
  box.innerHTML = "";
  S.names.forEach((n, i) => {
    const s = document.createElement("span");
    s.textContent = n.startsWith("ear_") ? n.slice(4) : n;
    s.dataset.name = n;
    s.addEventListener("click", () => selectPoint(i));
    box.appendChild(s);
  });
}

// ------------------------------------------------------------------ selection
function selectView(i) {
  S.view = (i + S.views.length) % S.views.length;
  const v = currentView();
  if (!S.frames[v.name]) S.frames[v.name] = fitFrame(v);
  $("source").textContent = `${v.name}: points from ${v.source}; saves to ${v.file}` +
    (v.declared ? "" : " (rig.yaml does not name this file yet)");
  updateTabs(); refreshSide(); fetchCurves(); draw();
}

function selectPoint(i) {
  if (i < 0) return;
  S.point = (i + S.names.length) % S.names.length;
  refreshSide(); fetchCurves(); draw();
}

function nextUnset() {
  const m = S.marks[currentView().name];
  for (let k = 1; k <= S.names.length; k++) {
    const i = (S.point + k) % S.names.length;
    if (!(S.names[i] in m)) return selectPoint(i);
  }
  status("every point of this view is set", "ok");
}

function refreshSide() {
  const v = currentView(), m = S.marks[v.name], name = currentName();
  const err = (S.errors[v.name] || {})[name];
  $("cur-name").textContent = name;
  $("cur-state").className = name in m ? "" : "unset";
  $("cur-state").textContent = name in m
    ? `at ${m[name][0].toFixed(1)}, ${m[name][1].toFixed(1)} px` + (err !== undefined ? `, error ${err.toFixed(2)} px` : "")
    : "unset: click on the photo to place it";
  const unset = S.names.filter((n) => !(n in m));
  $("points-head").textContent = `${S.names.length - unset.length} set, ${unset.length} unset in ${v.name}` +
    (unset.length ? ` (dashed: unset)` : "");
  for (const s of $("points").children) {
    const n = s.dataset.name, e = (S.errors[v.name] || {})[n];
    s.className = [n in m ? "" : "unset", n === name ? "current" : "", e > 5 ? "bad" : e > 2 ? "warn" : ""].join(" ").trim();
    s.title = n + (n in m ? "" : " (unset)") + (e !== undefined ? `: ${e.toFixed(2)} px` : "");
  }
  for (const el of $("chart").querySelectorAll("[data-name]")) {
    el.classList.toggle("current", el.dataset.name === name);
    if (el.classList.contains("lm")) el.classList.toggle("unset", !(el.dataset.name in m));
  }
  showWorst(v);
  zoomChart();
  updateTabs();
}

function showWorst(v) {
  const errs = Object.entries(S.errors[v.name] || {}).sort((a, b) => b[1] - a[1]);
  const box = $("worst");
  if (!S.calibrated || !errs.length) { box.textContent = ""; return; }
  const rms = Math.sqrt(errs.reduce((s, [, e]) => s + e * e, 0) / errs.length);
  box.innerHTML = `<b>errors in ${escapeHtml(v.name)}</b> (px, RMS ${rms.toFixed(2)}), largest: ` +
    errs.slice(0, 8).map(([n, e]) => `<a data-name="${escapeHtml(n)}" class="${e > 5 ? "bad" : ""}">${escapeHtml(n)} ${e.toFixed(1)}</a>`).join("");
  for (const a of box.querySelectorAll("a")) a.addEventListener("click", () => selectPoint(S.names.indexOf(a.dataset.name)));
}

function zoomChart() {
  const svg = $("chart").querySelector("svg");
  if (!svg) return;
  const full = [0, 0, svg.width.baseVal.value, svg.height.baseVal.value];
  const dot = svg.querySelector(`circle.lm[data-name="${CSS.escape(currentName())}"]`);
  if (S.chartWhole || !dot) {
    svg.setAttribute("viewBox", full.join(" "));
  } else {
    const w = 330, h = 230, x = dot.cx.baseVal.value, y = dot.cy.baseVal.value;
    svg.setAttribute("viewBox", `${x - w / 2} ${y - h / 2} ${w} ${h}`);
  }
  $("chart-zoom").textContent = S.chartWhole ? "around the point" : "whole chart";
}

// ------------------------------------------------------------------ view transform
function fitFrame(v) {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  const scale = Math.min(w / v.width, h / v.height) * 0.98;
  return { scale, ox: (w - v.width * scale) / 2, oy: (h - v.height * scale) / 2 };
}
const frame = () => S.frames[currentView().name];
function toScreen(u, v) { const f = frame(); return [(u + 0.5) * f.scale + f.ox, (v + 0.5) * f.scale + f.oy]; }
function toImage(x, y) { const f = frame(); return [(x - f.ox) / f.scale - 0.5, (y - f.oy) / f.scale - 0.5]; }
function mouse(e) { const r = canvas.getBoundingClientRect(); return [e.clientX - r.left, e.clientY - r.top]; }

function resize() {
  const dpr = window.devicePixelRatio || 1;
  canvas.width = Math.round(canvas.clientWidth * dpr);
  canvas.height = Math.round(canvas.clientHeight * dpr);
  draw();
}

// ------------------------------------------------------------------ drawing
function draw() {
  if (!S.views.length || !S.frames[currentView().name]) return;
  const v = currentView(), f = frame(), dpr = window.devicePixelRatio || 1;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, canvas.clientWidth, canvas.clientHeight);
  const img = S.images[v.name];
  ctx.imageSmoothingEnabled = f.scale < 2;
  if (img && img.complete && img.naturalWidth) ctx.drawImage(img, f.ox, f.oy, v.width * f.scale, v.height * f.scale);
  else { ctx.fillStyle = "#444a53"; ctx.fillRect(f.ox, f.oy, v.width * f.scale, v.height * f.scale); }
  drawCurves();
  drawPoints(v);
}

function drawCurves() {
  let k = 0;
  for (const [cam, pts] of Object.entries(S.curves)) {
    if (pts.length < 2) continue;
    const color = CURVE_COLORS[k++ % CURVE_COLORS.length];
    ctx.strokeStyle = color; ctx.lineWidth = 1.5; ctx.setLineDash([6, 4]);
    ctx.beginPath();
    pts.forEach((p, i) => { const [x, y] = toScreen(p[0], p[1]); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
    ctx.stroke(); ctx.setLineDash([]);
    const mid = pts[Math.floor(pts.length / 2)], [x, y] = toScreen(mid[0], mid[1]);
    ctx.fillStyle = color; ctx.font = "12px sans-serif"; ctx.fillText(`from ${cam}`, x + 6, y - 6);
  }
}

function drawPoints(v) {
  const m = S.marks[v.name], errs = S.errors[v.name] || {}, cur = currentName();
  ctx.font = "11px sans-serif";
  for (const [n, p] of Object.entries(m)) {
    if (n === cur) continue;
    const [x, y] = toScreen(p[0], p[1]), e = errs[n];
    ctx.fillStyle = e > 5 ? "#ff4a3a" : e > 2 ? "#ffc53a" : "#4aa3ff";
    ctx.strokeStyle = "#0b1a2e"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.arc(x, y, 3.5, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
    if (S.labels) { ctx.fillStyle = "#e8eef7"; ctx.fillText(n.startsWith("ear_") ? n.slice(4) : n, x + 5, y - 4); }
  }
  if (cur in m) {
    const [x, y] = toScreen(m[cur][0], m[cur][1]), e = errs[cur];
    ctx.strokeStyle = "#ffb000"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(x, y, 8, 0, 2 * Math.PI); ctx.stroke();
    ctx.beginPath(); ctx.moveTo(x - 12, y); ctx.lineTo(x - 4, y); ctx.moveTo(x + 4, y); ctx.lineTo(x + 12, y);
    ctx.moveTo(x, y - 12); ctx.lineTo(x, y - 4); ctx.moveTo(x, y + 4); ctx.lineTo(x, y + 12); ctx.stroke();
    ctx.fillStyle = "#ffb000"; ctx.font = "bold 13px sans-serif";
    ctx.fillText(cur + (e !== undefined ? `  ${e.toFixed(1)} px` : ""), x + 11, y - 9);
  }
}

// ------------------------------------------------------------------ mouse
function hit(x, y) {
  const m = S.marks[currentView().name], cur = currentName();
  let best = null, bestD = HIT_PX;
  for (const [n, p] of Object.entries(m)) {
    const [sx, sy] = toScreen(p[0], p[1]);
    const d = Math.hypot(sx - x, sy - y) - (n === cur ? 3 : 0);   // the current point wins ties
    if (d < bestD) { best = n; bestD = d; }
  }
  return best;
}

canvas.addEventListener("mousedown", (e) => {
  if (e.button !== 0) return;
  const [x, y] = mouse(e), name = hit(x, y);
  if (name) {
    const p = S.marks[currentView().name][name], [u, v] = toImage(x, y);
    S.drag = { name, du: p[0] - u, dv: p[1] - v, moved: false };
    if (name !== currentName()) selectPoint(S.names.indexOf(name));
  } else {
    const f = frame();
    S.pan = { x, y, ox: f.ox, oy: f.oy, moved: false };
  }
  e.preventDefault();
});

window.addEventListener("mousemove", (e) => {
  if (!S.drag && !S.pan) return;
  const [x, y] = mouse(e), v = currentView();
  if (S.drag) {
    const [u, w] = toImage(x, y);
    S.marks[v.name][S.drag.name] = [clamp(u + S.drag.du, -0.5, v.width - 0.5), clamp(w + S.drag.dv, -0.5, v.height - 0.5)];
    S.drag.moved = true;
  } else {
    const f = frame();
    f.ox = S.pan.ox + x - S.pan.x; f.oy = S.pan.oy + y - S.pan.y;
    S.pan.moved = S.pan.moved || Math.hypot(x - S.pan.x, y - S.pan.y) > 3;
  }
  draw();
});

window.addEventListener("mouseup", (e) => {
  if (S.drag) {
    if (S.drag.moved) changed();
    S.drag = null;
  } else if (S.pan) {
    const wasClick = !S.pan.moved;
    S.pan = null;
    if (wasClick && e.target === canvas) place(...mouse(e));
  }
});

function place(x, y) {
  const v = currentView(), name = currentName(), [u, w] = toImage(x, y);
  if (name in S.marks[v.name]) return;
  if (u < -0.5 || w < -0.5 || u > v.width - 0.5 || w > v.height - 0.5) return status("outside the photo: not placed", "error");
  S.marks[v.name][name] = [u, w];
  changed();
}

canvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  const [x, y] = mouse(e), f = frame(), k = Math.exp(-e.deltaY * 0.0015);
  const scale = clamp(f.scale * k, 0.01, 64), r = scale / f.scale;
  f.ox = x - (x - f.ox) * r; f.oy = y - (y - f.oy) * r; f.scale = scale;
  draw();
}, { passive: false });

// ------------------------------------------------------------------ keys
document.addEventListener("keydown", (e) => {
  const key = e.key;
  if ((e.ctrlKey || e.metaKey) && key.toLowerCase() === "s") { e.preventDefault(); save(); return; }
  if (e.ctrlKey || e.metaKey || e.altKey) return;
  if (key === "Tab") { e.preventDefault(); selectPoint(S.point + (e.shiftKey ? -1 : 1)); }
  else if (key === "n" || key === "ArrowRight") selectPoint(S.point + 1);
  else if (key === "p" || key === "ArrowLeft") selectPoint(S.point - 1);
  else if (key === "u") nextUnset();
  else if (key === "Delete" || key === "Backspace") { e.preventDefault(); unsee(); }
  else if (key === "[") selectView(S.view - 1);
  else if (key === "]") selectView(S.view + 1);
  else if (/^[1-9]$/.test(key) && +key <= S.views.length) selectView(+key - 1);
  else if (key === "f") { S.frames[currentView().name] = fitFrame(currentView()); draw(); }
  else if (key === "l") { S.labels = !S.labels; draw(); }
});

function unsee() {
  const m = S.marks[currentView().name], name = currentName();
  if (!(name in m)) return;
  delete m[name];
  changed();
}

// ------------------------------------------------------------------ server calls
function changed() {
  S.dirty = true;
  status("unsaved changes (Ctrl+S saves)", "");
  refreshSide(); draw(); retriangulate();
}

async function post(url, body) {
  const r = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  return { ok: r.ok, doc: await r.json() };
}

let triSeq = 0;
async function retriangulate() {
  if (!S.calibrated) return;
  const seq = ++triSeq, { doc } = await post("api/triangulate", { marks: S.marks });
  if (seq !== triSeq) return;   // a newer request is on its way
  S.errors = doc.errors || {};
  if (doc.message) status(doc.message, "error");
  refreshSide(); draw();
}

let curveSeq = 0;
async function fetchCurves() {
  S.curves = {};
  if (!S.calibrated) return;
  const name = currentName(), target = currentView().name, marks = {};
  for (const v of S.views) if (v.name !== target && name in S.marks[v.name]) marks[v.name] = S.marks[v.name][name];
  if (!Object.keys(marks).length) return draw();
  const seq = ++curveSeq, { doc } = await post("api/epipolar", { target, marks });
  if (seq !== curveSeq) return;
  S.curves = doc.curves || {};
  draw();
}

async function save() {
  status("saving ...", "");
  const { ok, doc } = await post("api/save", { marks: S.marks });
  if (!ok) { status(`not saved: ${doc.error}`, "error"); return false; }
  S.dirty = false;
  const what = doc.written.length ? `saved ${doc.written.length} file(s): ${doc.written.join(", ")}` : "saved: nothing changed";
  status([what, ...doc.notes].join("; "), doc.notes.length ? "" : "ok");
  if (doc.notes.length) $("notes").textContent = doc.notes.join("\n");
  return true;
}

function status(text, cls) { const s = $("status"); s.textContent = text; s.className = cls || ""; s.title = text; }
function clamp(x, lo, hi) { return Math.min(hi, Math.max(lo, x)); }
function escapeHtml(t) { return t.replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`); }

// The page's state for tests and the browser console: positions in image pixels and on screen.
const api = {
  toScreen: (u, v) => { const [x, y] = toScreen(u, v), r = canvas.getBoundingClientRect(); return [x + r.left, y + r.top]; },
  toImage: (x, y) => { const r = canvas.getBoundingClientRect(); return toImage(x - r.left, y - r.top); },
  marks: () => JSON.parse(JSON.stringify(S.marks)),
  errors: () => JSON.parse(JSON.stringify(S.errors)),
  curves: () => JSON.parse(JSON.stringify(S.curves)),
  state: () => ({ view: currentView().name, point: currentName(), dirty: S.dirty, scale: frame().scale }),
  selectView: (name) => selectView(S.views.findIndex((v) => v.name === name)),
  selectPoint: (name) => selectPoint(S.names.indexOf(name)),
  save,
};

window.addEventListener("resize", () => resize());
window.addEventListener("beforeunload", (e) => { if (S.dirty) { e.preventDefault(); e.returnValue = ""; } });
start().catch((err) => { status(`could not start: ${err}`, "error"); throw err; });
