// armctl panel: the arm's live state over one WebSocket, drawn in four
// views, a servo table and plots; jog, targets and STOP sent back. No
// framework: the server sends what to draw, the page draws it.
"use strict";

const token = new URLSearchParams(location.search).get("token") || "";
const $ = (id) => document.getElementById(id);
const COLORS = ["#4fc3f7", "#81c784", "#ffb74d", "#e57373", "#ba68c8", "#fff176", "#4db6ac", "#f06292", "#a1887f"];
const HISTORY_S = 30;

let hello = null;   // what the server said of the arm once
let state = null;   // the latest state
let preview = null; // a target's preview, until moved or cancelled
let history = [];   // [t_s, positions_deg[], currents_ma[]] for the plots
let socket = null;
let orbit = { yaw: 0.6, pitch: 0.35, drag: null };
let dragging = new Set(); // sliders the user holds

function send(message) {
  if (socket && socket.readyState === WebSocket.OPEN) {
    socket.send(JSON.stringify(message));
  }
}

function say(text, bad) {
  const p = $("said");
  p.textContent = text;
  p.className = bad ? "bad" : "";
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  socket = new WebSocket(`${scheme}://${location.host}/ws?token=${encodeURIComponent(token)}`);
  socket.onopen = () => { $("link").textContent = "live"; $("link").className = "badge ok"; };
  socket.onclose = () => {
    $("link").textContent = "disconnected";
    $("link").className = "badge fault";
  };
  socket.onmessage = (event) => {
    const m = JSON.parse(event.data);
    if (m.type === "hello") { hello = m; setUp(); }
    else if (m.type === "state") { onState(m); }
    else if (m.type === "preview") { onPreview(m); }
    else if (m.type === "said") { say(m.text, !m.ok); }
    else if (m.type === "control") { showControl(m); }
    else if (m.type === "files") { showFiles(m); }
    else if (m.type === "calibration") { showMeasured(m); }
    else if (m.type === "scan") { table($("scan-table"), ["id", "model", "firmware", "in the config"], m.rows); }
  };
}

function showControl(m) {
  const c = $("control");
  c.textContent = m.control ? "you control the arm" : `watching: ${m.why}`;
  c.className = m.control ? "badge ok" : "badge";
  for (const el of document.querySelectorAll("#jog input, #nudge button, #turn button, #grip, #target-go, .torque, .clear-fault, #record, #replay, #calib button, #scan, #setup-next")) {
    el.disabled = !m.control || (el.id === "target-go" && !preview);
  }
}

function setUp() {
  $("arm-name").textContent = `armctl · ${hello.arm}`;
  document.title = `armctl panel · ${hello.arm}`;
  if (hello.mode === "setup") {
    // Only the set-up: there is no arm to draw or drive yet.
    $("setup").hidden = false;
    $("views").hidden = true;
    $("side").hidden = true;
    $("setup-steps").innerHTML = hello.steps
      .map((t) => `<li>${t.dof}: ${t.model}, to become id ${t.id} at ${t.baud} baud</li>`)
      .join("");
    showControl(hello);
    return;
  }
  const body = document.querySelector("#servos tbody");
  body.innerHTML = "";
  for (const s of hello.servos) {
    const tr = document.createElement("tr");
    tr.id = `servo-${s.id}`;
    tr.innerHTML = `<td>${s.id}</td><td>${s.dof}</td><td>${s.model}</td><td class="pos"></td><td class="temp"></td>` +
      `<td class="volt"></td><td class="cur"></td><td class="err"></td>` +
      `<td><button class="torque" data-id="${s.id}"></button> <button class="clear-fault" data-id="${s.id}" hidden>clear fault</button></td>`;
    body.appendChild(tr);
  }
  for (const b of body.querySelectorAll(".torque")) {
    b.onclick = () => send({ cmd: "torque", id: Number(b.dataset.id), on: b.dataset.on !== "true" });
  }
  for (const b of body.querySelectorAll(".clear-fault")) {
    b.onclick = () => send({ cmd: "clear_fault", id: Number(b.dataset.id) });
  }
  const jog = $("jog");
  jog.innerHTML = "";
  for (const d of hello.dofs) {
    const row = document.createElement("div");
    row.className = "dof";
    row.innerHTML = `<label for="jog-${d.name}">${d.name}</label>` +
      `<input id="jog-${d.name}" type="range" min="${d.min_deg}" max="${d.max_deg}" step="0.1" value="${d.home_deg}">` +
      `<span class="val"></span>`;
    const input = row.querySelector("input");
    let last = 0;
    input.addEventListener("pointerdown", () => dragging.add(d.name));
    input.addEventListener("pointerup", () => dragging.delete(d.name));
    input.addEventListener("input", () => {
      const now = performance.now();
      if (now - last > 40) { last = now; send({ cmd: "jog", dof: d.name, deg: Number(input.value) }); }
    });
    input.addEventListener("change", () => send({ cmd: "jog", dof: d.name, deg: Number(input.value) }));
    jog.appendChild(row);
  }
  $("gripper").hidden = !hello.gripper;
  $("turn").hidden = hello.orientation === "none";
  $("calib-dof").innerHTML = hello.dofs.map((d) => `<option>${d.name}</option>`).join("");
  send({ cmd: "files" });
  $("grip").onchange = () => send({ cmd: "grip", fraction: Number($("grip").value) });
  showControl(hello);
}

function showSetup(m) {
  const s = m.setup;
  const next = s.steps[s.next];
  $("setup-step").textContent = next
    ? `Step ${s.next + 1} of ${s.steps.length}: connect the servo for ${next.dof} (${next.model}, to become id ${next.id})${s.next === 0 ? " with no other servo on the line" : `, keeping the ${s.next === 1 ? "one" : s.next} set up before connected`}, then press Set up.`
    : `All ${s.steps.length} servos are set up: restart the panel without --setup to drive the arm.`;
  $("setup-scanning").textContent = s.scanning == null ? "" : `Looking for the new servo at ${s.scanning} baud…`;
  $("setup-log").textContent = s.log.join("\n");
  $("setup-next").disabled = !next || s.scanning != null || $("control").className !== "badge ok";
}

function onState(m) {
  state = m;
  if (m.setup) { showSetup(m); return; }
  const f = $("fault");
  f.hidden = !m.fault;
  f.textContent = m.fault || "";
  showTakes(m);
  showCalibration(m);
  history.push([m.t_s, m.servos.map((s) => s.position_deg), m.servos.map((s) => s.current_ma)]);
  while (history.length && history[0][0] < m.t_s - HISTORY_S) history.shift();
  for (const s of m.servos) {
    const tr = $(`servo-${s.id}`);
    if (!tr) continue;
    const cell = (cls, v, digits, warn, bad) => {
      const td = tr.querySelector(`.${cls}`);
      td.textContent = v === null || v === undefined ? "–" : v.toFixed(digits);
      td.className = `${cls}${bad ? " bad" : warn ? " warn" : ""}`;
    };
    cell("pos", s.position_deg, 1, s.at_limit, false);
    cell("temp", s.temperature_c, 0, s.temperature_c >= 60, s.temperature_c >= 70);
    cell("volt", s.voltage_v, 1, s.voltage_low, false);
    cell("cur", s.current_ma, 0, false, false);
    const err = tr.querySelector(".err");
    err.textContent = s.error || "";
    err.className = s.error ? "err bad" : "err";
    const t = tr.querySelector(".torque");
    t.textContent = s.torque ? "on" : "off";
    t.dataset.on = String(s.torque);
    tr.querySelector(".clear-fault").hidden = !s.error;
  }
  if (hello) {
    for (const d of hello.dofs) {
      const angle = m.angles_deg[d.name];
      const input = $(`jog-${d.name}`);
      if (input && angle !== undefined) {
        if (!dragging.has(d.name) && document.activeElement !== input) input.value = angle;
        input.parentElement.querySelector(".val").textContent = `${angle.toFixed(1)}°`;
      }
    }
  }
  draw();
}

function showFiles(m) {
  const select = $("take-files");
  select.innerHTML = "";
  for (const f of m.files) {
    const o = document.createElement("option");
    o.textContent = f;
    select.appendChild(o);
  }
  select.title = `in ${m.folder}`;
}

let lastNotice = null;
function showTakes(m) {
  const rec = m.recording;
  $("record-stop").disabled = !rec;
  $("take-status").textContent = rec
    ? `● ${rec.file}: ${rec.frames} frames, ${rec.seconds.toFixed(1)} s`
    : m.replaying ? `▶ ${m.replaying}` : "";
  if (m.notice && m.notice !== lastNotice) {
    lastNotice = m.notice;
    say(m.notice, false);
    send({ cmd: "files" });
  }
}

// The calibration's steps, each saying what to do; what a step will
// write is shown before Write.
const CALIB_TEXT = {
  none: "Calibration measures the servos with the arm limp. Go limp first: the arm falls where gravity takes it, so hold it.",
  limp: "The arm is limp. For the zero, put it in its home pose, then Read zero. For the ranges, Sweep, move every joint through its whole travel, then Done.",
  sweeping: "Move each joint through its whole travel: min and max follow live. Then Done sweeping.",
  measured: "Check what will be written (below), then Write, or Cancel to leave the calibration as it was.",
  written: "Written. Restart the panel to drive with the new calibration (it drives no more until then).",
};
let calibStep = null;
function showCalibration(m) {
  const step = m.recalibrated && (!m.calibration || m.calibration.step === "limp") ? "written" : (m.calibration ? m.calibration.step : "none");
  const controls = $("control").className === "badge ok";
  if (step !== calibStep) {
    calibStep = step;
    $("calib-step").textContent = CALIB_TEXT[step];
    if (step !== "measured" && step !== "sweeping") { $("calib-table").innerHTML = ""; $("calib-notes").textContent = ""; }
  }
  const on = (id, yes) => { $(id).disabled = !controls || !yes; };
  on("calib-limp", step === "none" || step === "written");
  on("calib-zero", step === "limp" || step === "written");
  on("calib-range", step === "limp" || step === "written");
  on("calib-range-done", step === "sweeping");
  on("calib-write", step === "measured");
  on("calib-cancel", step !== "none");
  on("calib-check", step === "none");
  on("calib-reverse", step === "none");
  if (step === "sweeping") table($("calib-table"), ["DOF", "now", "min", "max"], m.calibration.rows);
}

function table(el, columns, rows) {
  el.innerHTML = "";
  const head = el.insertRow();
  for (const c of columns) { const th = document.createElement("th"); th.textContent = c; head.appendChild(th); }
  for (const r of rows) { const tr = el.insertRow(); for (const v of r) tr.insertCell().textContent = v; }
}

function showMeasured(m) {
  table($("calib-table"), m.columns, m.rows);
  $("calib-notes").textContent = `The ${m.step} step will write this to ${m.file}.` + (m.notes.length ? " " + m.notes.join(" ") : "");
}

function onPreview(m) {
  preview = m;
  $("target-text").textContent = m.reached
    ? `target (${m.target.map((v) => v.toFixed(3)).join(", ")}) m: reachable`
    : `target (${m.target.map((v) => v.toFixed(3)).join(", ")}) m: ${m.error_mm.toFixed(1)} mm short (the closest pose)`;
  $("target-go").disabled = $("control").className !== "badge ok";
  $("target-cancel").disabled = false;
  draw();
}

// ---- drawing ----

const views = {
  front: { canvas: "view-front", h: 1, v: 2, label: ["+y", "+z"] },
  side: { canvas: "view-side", h: 0, v: 2, label: ["+x", "+z"] },
  top: { canvas: "view-top", h: 0, v: 1, label: ["+x", "+y"] },
};

function scaleOf(canvas) {
  const r = hello ? hello.reach_m * 1.15 : 0.5;
  return Math.min(canvas.width, canvas.height) / (2 * r);
}

// World point → canvas pixel for an orthographic view.
function project(view, canvas, p) {
  const k = scaleOf(canvas);
  if (view === "orbit") {
    const cy = Math.cos(orbit.yaw), sy = Math.sin(orbit.yaw);
    const x1 = cy * p[0] - sy * p[1], y1 = sy * p[0] + cy * p[1];
    const cp = Math.cos(orbit.pitch), sp = Math.sin(orbit.pitch);
    const up = cp * p[2] - sp * x1;
    return [canvas.width / 2 + k * y1, canvas.height * 0.7 - k * up];
  }
  const v = views[view];
  const vertical = v.v === 2 ? canvas.height * 0.75 : canvas.height / 2;
  return [canvas.width / 2 + k * p[v.h], vertical - k * p[v.v]];
}

// Canvas pixel → world coordinates (the two the view shows).
function unproject(view, canvas, x, y) {
  const k = scaleOf(canvas);
  const v = views[view];
  const vertical = v.v === 2 ? canvas.height * 0.75 : canvas.height / 2;
  return { [v.h]: (x - canvas.width / 2) / k, [v.v]: (vertical - y) / k };
}

function line(ctx, a, b) { ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke(); }

function drawArm(ctx, view, canvas, points, color, width) {
  ctx.strokeStyle = color;
  ctx.lineWidth = width;
  for (const [a, b] of hello.bones) line(ctx, project(view, canvas, points[a]), project(view, canvas, points[b]));
  ctx.fillStyle = color;
  for (const p of points) {
    const q = project(view, canvas, p);
    ctx.fillRect(q[0] - 2, q[1] - 2, 4, 4);
  }
}

function drawZones(ctx, view, canvas) {
  ctx.strokeStyle = "rgba(224,80,80,0.8)";
  ctx.fillStyle = "rgba(224,80,80,0.12)";
  ctx.lineWidth = 1;
  const z = hello.zones;
  // Seen from above, the floor is everywhere: drawn in the other views.
  if (z.floor_z_m !== null && view !== "top") {
    const r = hello.reach_m * 1.2;
    const corners = [[-r, -r], [r, -r], [r, r], [-r, r]].map(([x, y]) => project(view, canvas, [x, y, z.floor_z_m]));
    ctx.beginPath();
    corners.forEach((c, i) => (i ? ctx.lineTo(c[0], c[1]) : ctx.moveTo(c[0], c[1])));
    ctx.closePath();
    ctx.stroke();
  }
  for (const b of z.boxes) {
    const c = [];
    for (const x of [b.min[0], b.max[0]]) for (const y of [b.min[1], b.max[1]]) for (const zz of [b.min[2], b.max[2]]) c.push(project(view, canvas, [x, y, zz]));
    for (const [i, j] of [[0, 1], [2, 3], [4, 5], [6, 7], [0, 2], [1, 3], [4, 6], [5, 7], [0, 4], [1, 5], [2, 6], [3, 7]]) line(ctx, c[i], c[j]);
  }
}

function drawView(view) {
  const canvas = $(view === "orbit" ? "view-orbit" : views[view].canvas);
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  if (!hello || !state) return;
  // The base's axes.
  const o = project(view, canvas, [0, 0, 0]);
  ctx.lineWidth = 1;
  [[0.05, 0, 0, "#e57373"], [0, 0.05, 0, "#81c784"], [0, 0, 0.05, "#64b5f6"]].forEach(([x, y, z, c]) => {
    ctx.strokeStyle = c;
    line(ctx, o, project(view, canvas, [x, y, z]));
  });
  drawZones(ctx, view, canvas);
  if (preview) drawArm(ctx, view, canvas, preview.points, "rgba(255,255,255,0.35)", 2);
  drawArm(ctx, view, canvas, state.points, "#4fc3f7", 3);
  // The tool frame.
  const t = state.tool;
  const tp = project(view, canvas, t.position);
  t.axes.forEach((axis, i) => {
    ctx.strokeStyle = ["#e57373", "#81c784", "#64b5f6"][i];
    ctx.lineWidth = 2;
    line(ctx, tp, project(view, canvas, t.position.map((v, j) => v + 0.04 * axis[j])));
  });
  const target = preview ? preview.target : state.target;
  if (target) {
    const q = project(view, canvas, target);
    ctx.strokeStyle = "#fff176";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(q[0], q[1], 6, 0, 2 * Math.PI);
    ctx.stroke();
  }
  if (view !== "orbit") {
    ctx.fillStyle = "#8a929c";
    ctx.fillText(views[view].label[0], canvas.width - 22, canvas.height - 6);
    ctx.fillText(views[view].label[1], 6, 12);
  }
}

function drawPlot(id, pick, unit) {
  const canvas = $(id);
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  if (history.length < 2) return;
  const now = history[history.length - 1][0];
  let lo = Infinity, hi = -Infinity;
  for (const h of history) for (const v of pick(h)) if (v !== null) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (!isFinite(lo)) return;
  if (hi - lo < 1) { hi += 0.5; lo -= 0.5; }
  const x = (t) => canvas.width * (1 - (now - t) / HISTORY_S);
  const y = (v) => canvas.height - 4 - (canvas.height - 8) * (v - lo) / (hi - lo);
  const n = pick(history[0]).length;
  for (let i = 0; i < n; i++) {
    ctx.strokeStyle = COLORS[i % COLORS.length];
    ctx.lineWidth = 1;
    ctx.beginPath();
    let started = false;
    for (const h of history) {
      const v = pick(h)[i];
      if (v === null || v === undefined) continue;
      if (started) ctx.lineTo(x(h[0]), y(v)); else { ctx.moveTo(x(h[0]), y(v)); started = true; }
    }
    ctx.stroke();
  }
  ctx.fillStyle = "#8a929c";
  ctx.fillText(`${hi.toFixed(0)} ${unit}`, 4, 12);
  ctx.fillText(`${lo.toFixed(0)} ${unit}`, 4, canvas.height - 6);
}

let drawPending = false;
function draw() {
  if (drawPending) return;
  drawPending = true;
  requestAnimationFrame(() => {
    drawPending = false;
    for (const v of ["front", "side", "top", "orbit"]) drawView(v);
    drawPlot("plot-position", (h) => h[1], "°");
    drawPlot("plot-current", (h) => h[2], "mA");
  });
}

// ---- input ----

for (const view of Object.keys(views)) {
  const canvas = $(views[view].canvas);
  canvas.addEventListener("click", (e) => {
    if (!state) return;
    const r = canvas.getBoundingClientRect();
    const picked = unproject(view, canvas, e.clientX - r.left, e.clientY - r.top);
    const target = state.tool.position.map((v, i) => (picked[i] !== undefined ? picked[i] : v));
    send({ cmd: "preview", target });
  });
}

const orbitCanvas = $("view-orbit");
orbitCanvas.addEventListener("pointerdown", (e) => { orbit.drag = [e.clientX, e.clientY]; orbitCanvas.setPointerCapture(e.pointerId); });
orbitCanvas.addEventListener("pointermove", (e) => {
  if (!orbit.drag) return;
  orbit.yaw += (e.clientX - orbit.drag[0]) * 0.01;
  orbit.pitch = Math.max(-1.5, Math.min(1.5, orbit.pitch + (e.clientY - orbit.drag[1]) * 0.01));
  orbit.drag = [e.clientX, e.clientY];
  draw();
});
orbitCanvas.addEventListener("pointerup", () => { orbit.drag = null; });

$("target-go").onclick = () => {
  if (preview) send({ cmd: "reach", target: preview.target });
  preview = null;
  $("target-go").disabled = true;
  $("target-cancel").disabled = true;
  $("target-text").textContent = "Moving to the target.";
};
$("target-cancel").onclick = () => {
  preview = null;
  $("target-go").disabled = true;
  $("target-cancel").disabled = true;
  $("target-text").textContent = "Click a view to set a target.";
  draw();
};

for (const b of document.querySelectorAll("#nudge button")) {
  b.onclick = () => {
    const mm = Number($("nudge-mm").value) || 10;
    const delta = [0, 0, 0];
    delta[Number(b.dataset.axis)] = Number(b.dataset.sign) * mm / 1000;
    send({ cmd: "nudge", delta_m: delta });
  };
}
for (const b of document.querySelectorAll("#turn button")) {
  b.onclick = () => {
    const deg = Number($("turn-deg").value) || 10;
    const turn = [0, 0, 0];
    turn[Number(b.dataset.axis)] = Number(b.dataset.sign) * deg;
    send({ cmd: "nudge", delta_m: [0, 0, 0], turn_deg: turn });
  };
}

$("record").onclick = () => send({ cmd: "record", file: $("take-name").value.trim() });
$("record-stop").onclick = () => { send({ cmd: "record_stop" }); setTimeout(() => send({ cmd: "files" }), 300); };
$("replay").onclick = () => {
  const file = $("take-files").value;
  if (file) send({ cmd: "replay", file, speed: Number($("take-speed").value) || 1 });
};
$("take-refresh").onclick = () => send({ cmd: "files" });

$("scan").onclick = () => send({ cmd: "scan" });
$("setup-next").onclick = () => send({ cmd: "setup_next" });
$("calib-limp").onclick = () => { $("calib-limp-yes").hidden = false; };
$("calib-limp-yes").onclick = () => { $("calib-limp-yes").hidden = true; send({ cmd: "calibrate_limp" }); };
$("calib-zero").onclick = () => send({ cmd: "calibrate_zero" });
$("calib-range").onclick = () => send({ cmd: "calibrate_range" });
$("calib-range-done").onclick = () => send({ cmd: "calibrate_range_done" });
$("calib-write").onclick = () => send({ cmd: "calibrate_write" });
$("calib-cancel").onclick = () => send({ cmd: "calibrate_cancel" });
$("calib-check").onclick = () => send({ cmd: "calibrate_check", dof: $("calib-dof").value });
$("calib-reverse").onclick = () => send({ cmd: "calibrate_reverse", dof: $("calib-dof").value });

function stop() { send({ cmd: "stop" }); say("stop sent"); }
$("stop").onclick = stop;
document.addEventListener("keydown", (e) => {
  if (e.code === "Space" && !(e.target instanceof HTMLInputElement && e.target.type !== "range")) {
    e.preventDefault();
    stop();
  }
});

connect();
