// simx view: draws /scene.json once and every frame of /stream on a canvas.
// World metres to canvas pixels: the scene's bounds fit the window with a
// 20 px margin, centred, y up (scripts/view-screenshot.sh uses the same rule).
"use strict";

const COLOURS = {
  unknown: [200, 200, 200], free: [255, 255, 255], occupied: [64, 64, 128],
  wall: "#6e6e6e", box: "#a0784a", cylinder: "#5a8fbf",
  robot: "#ff8c00", heading: "#000000", ray: "rgba(255,0,0,0.12)", hit: "#ff0000",
  path: "#00b050", target: "#ff00ff", roadmap: "#40c0ff",
};
const MARGIN = 20;
const canvas = document.getElementById("world");
const ctx = canvas.getContext("2d");
const state = { scene: null, frame: null, maps: {}, mapRevisions: {}, frames: 0, fps: 0, since: performance.now() };

function transform() {
  const s = state.scene, w = canvas.width, h = canvas.height;
  const bw = s.max[0] - s.min[0], bh = s.max[1] - s.min[1];
  const scale = Math.min((w - 2 * MARGIN) / bw, (h - 2 * MARGIN) / bh);
  const cx = (s.min[0] + s.max[0]) / 2, cy = (s.min[1] + s.max[1]) / 2;
  return { scale, px: (x) => w / 2 + (x - cx) * scale, py: (y) => h / 2 - (y - cy) * scale };
}

function drawShape(t, shape) {
  ctx.beginPath();
  if (shape.type === "circle") {
    ctx.arc(t.px(shape.center[0]), t.py(shape.center[1]), shape.radius * t.scale, 0, 2 * Math.PI);
  } else {
    const [hx, hy] = shape.half_extents, c = Math.cos(shape.yaw), s = Math.sin(shape.yaw);
    [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]].forEach(([lx, ly], i) => {
      const x = t.px(shape.center[0] + c * lx - s * ly), y = t.py(shape.center[1] + s * lx + c * ly);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.closePath();
  }
  ctx.fill();
}

function mapImage(m) {
  const img = new ImageData(m.cols, m.rows);
  const palette = [COLOURS.unknown, COLOURS.free, COLOURS.occupied];
  for (let r = 0; r < m.rows; r++) {
    for (let c = 0; c < m.cols; c++) {
      const code = m.cells[r * m.cols + c], o = ((m.rows - 1 - r) * m.cols + c) * 4, rgb = palette[code] || palette[0];
      img.data[o] = rgb[0]; img.data[o + 1] = rgb[1]; img.data[o + 2] = rgb[2]; img.data[o + 3] = 255;
    }
  }
  const off = document.createElement("canvas");
  off.width = m.cols; off.height = m.rows;
  off.getContext("2d").putImageData(img, 0, 0);
  return off;
}

// Decodes the map signal layout of view/src/map_signal.rs (version 1).
function decodeMap(buffer) {
  const v = new DataView(buffer);
  const magic = String.fromCharCode(v.getUint8(0), v.getUint8(1), v.getUint8(2), v.getUint8(3));
  if (magic !== "SXMP" || v.getUint16(4, true) !== 1) throw new Error("not a version 1 map picture");
  const cols = v.getUint32(8, true), rows = v.getUint32(12, true);
  const m = { cols, rows, origin: [v.getFloat32(16, true), v.getFloat32(20, true)], resolution: v.getFloat32(24, true) };
  const tx = v.getFloat32(28, true), ty = v.getFloat32(32, true);
  m.target = Number.isFinite(tx) && Number.isFinite(ty) ? [tx, ty] : null;
  const np = v.getUint32(36, true), ne = v.getUint32(40, true);
  const n = cols * rows, cells = new Uint8Array(n);
  for (let i = 0; i < n; i++) cells[i] = (v.getUint8(44 + (i >> 2)) >> (2 * (i & 3))) & 3;
  m.cells = cells;
  let o = 44 + Math.ceil(n / 4);
  const point = () => { const p = [v.getFloat32(o, true), v.getFloat32(o + 4, true)]; o += 8; return p; };
  m.path = Array.from({ length: np }, point);
  m.roadmap = Array.from({ length: ne }, () => [point(), point()]);
  m.image = mapImage(m);
  return m;
}

function drawMap(t, m) {
  ctx.imageSmoothingEnabled = false;
  const x = t.px(m.origin[0]), y = t.py(m.origin[1] + m.rows * m.resolution);
  ctx.drawImage(m.image, x, y, m.cols * m.resolution * t.scale, m.rows * m.resolution * t.scale);
}

function polyline(t, points, colour, width) {
  if (points.length < 2) return;
  ctx.strokeStyle = colour; ctx.lineWidth = width; ctx.beginPath();
  points.forEach(([x, y], i) => (i === 0 ? ctx.moveTo(t.px(x), t.py(y)) : ctx.lineTo(t.px(x), t.py(y))));
  ctx.stroke();
}

function drawPlans(t, m) {
  m.roadmap.forEach((edge) => polyline(t, edge, COLOURS.roadmap, 1));
  polyline(t, m.path, COLOURS.path, 2);
  if (m.target) {
    ctx.strokeStyle = COLOURS.target; ctx.lineWidth = 2; ctx.beginPath();
    ctx.arc(t.px(m.target[0]), t.py(m.target[1]), 6, 0, 2 * Math.PI); ctx.stroke();
  }
}

function drawScan(t, scan) {
  const ox = t.px(scan.origin[0]), oy = t.py(scan.origin[1]);
  ctx.strokeStyle = COLOURS.ray; ctx.lineWidth = 1; ctx.beginPath();
  scan.hits.forEach(([x, y]) => { ctx.moveTo(ox, oy); ctx.lineTo(t.px(x), t.py(y)); });
  ctx.stroke();
  ctx.fillStyle = COLOURS.hit;
  scan.hits.forEach(([x, y]) => ctx.fillRect(t.px(x) - 1.5, t.py(y) - 1.5, 3, 3));
}

// The footprint in orange, and a black triangle at its front (body −y).
function drawRobot(t, r) {
  const [hx, hy] = r.half_extents;
  ctx.fillStyle = COLOURS.robot;
  drawShape(t, { type: "rect", center: [r.x, r.y], half_extents: [hx, hy], yaw: r.yaw });
  const c = Math.cos(r.yaw), s = Math.sin(r.yaw);
  const world = (lx, ly) => [t.px(r.x + c * lx - s * ly), t.py(r.y + s * lx + c * ly)];
  ctx.fillStyle = COLOURS.heading; ctx.beginPath();
  [world(0, -hy), world(-hx * 0.5, -hy * 0.55), world(hx * 0.5, -hy * 0.55)].forEach(([x, y], i) => (i === 0 ? ctx.moveTo(x, y) : ctx.lineTo(x, y)));
  ctx.closePath(); ctx.fill();
}

function draw() {
  if (!state.scene) return;
  if (canvas.width !== window.innerWidth || canvas.height !== window.innerHeight) {
    canvas.width = window.innerWidth; canvas.height = window.innerHeight;
  }
  const t = transform(), s = state.scene;
  ctx.fillStyle = "#e8e8f0"; ctx.fillRect(0, 0, canvas.width, canvas.height);
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(t.px(s.min[0]), t.py(s.max[1]), (s.max[0] - s.min[0]) * t.scale, (s.max[1] - s.min[1]) * t.scale);
  Object.values(state.maps).forEach((m) => drawMap(t, m));
  s.obstacles.forEach((o) => { ctx.fillStyle = COLOURS[o.kind] || COLOURS.wall; o.shapes.forEach((sh) => drawShape(t, sh)); });
  Object.values(state.maps).forEach((m) => drawPlans(t, m));
  const f = state.frame;
  if (!f) return;
  f.robots.forEach((r) => r.scan && drawScan(t, r.scan));
  f.robots.forEach((r) => drawRobot(t, r));
}

function showStatus() {
  const f = state.frame, el = document.getElementById("status");
  if (!f) { el.textContent = state.scene ? state.scene.name + ": waiting for the simulation…" : "connecting…"; return; }
  el.textContent = `${state.scene.name}  t ${f.time.toFixed(2)} s  step ${f.step}  ×${f.real_time_factor.toFixed(1)} real time  ${f.pacing}\n` +
    `clients: ${f.clients.length ? f.clients.join(", ") : "none"}  view ${state.fps.toFixed(0)} fps`;
  const replay = document.getElementById("replay");
  replay.style.display = f.replay ? "block" : "none";
  if (f.replay) document.getElementById("replay-state").textContent = f.replay.paused ? "paused" : `×${f.replay.speed}`;
}

async function refreshMaps(revisions) {
  for (const [robot, rev] of Object.entries(revisions || {})) {
    if (state.mapRevisions[robot] === rev) continue;
    state.mapRevisions[robot] = rev;
    try {
      const res = await fetch("map/" + encodeURIComponent(robot));
      if (res.ok) state.maps[robot] = decodeMap(await res.arrayBuffer());
    } catch (e) { delete state.mapRevisions[robot]; }
  }
  for (const robot of Object.keys(state.maps)) if (!(robot in (revisions || {}))) delete state.maps[robot];
}

async function onFrame(frame) {
  state.frame = frame;
  state.frames++;
  const now = performance.now();
  if (now - state.since >= 1000) { state.fps = (state.frames * 1000) / (now - state.since); state.frames = 0; state.since = now; }
  await refreshMaps(frame.maps);
  requestAnimationFrame(() => { draw(); showStatus(); });
}

function control(body) {
  fetch("control", { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body) });
}

document.querySelectorAll("#replay button").forEach((b) => b.addEventListener("click", () => control({ command: b.dataset.command })));
document.getElementById("speed").addEventListener("change", (e) => {
  const v = Number(e.target.value);
  if (v > 0) control({ command: "speed", value: v });
});
window.addEventListener("resize", draw);

// `?once` (the screenshot test): draw the latest frame and stop, with no
// stream left open; otherwise follow /stream (EventSource reconnects by itself).
async function start() {
  state.scene = await (await fetch("scene.json")).json();
  showStatus(); draw();
  if (new URLSearchParams(location.search).has("once")) {
    const res = await fetch("frame.json");
    if (res.status === 200) await onFrame(await res.json());
    draw(); showStatus();
    document.title = "simx view ready";
    return;
  }
  const events = new EventSource("stream");
  events.onmessage = (e) => onFrame(JSON.parse(e.data));
  events.onerror = () => { document.getElementById("status").textContent = "reconnecting…"; };
}
start();
