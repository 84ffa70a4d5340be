// The freefall rig's operator console: live data and commands over one WebSocket to the console server.
"use strict";

const WINDOW = 30.0;  // s of the rig's clock shown in the plots
const STYLES = [  // one per gear, in gear order: colour and dash, so left and right stay apart in grey too
  { colour: "#4ea1ff", dash: [] },
  { colour: "#ffb000", dash: [8, 4] },
  { colour: "#39d98a", dash: [2, 3] },
];
let vocabulary = null;
let socket = null;
let history = [];  // {time, gears: [...]} of the last WINDOW seconds
let session = null;
let nextId = 1;
const $ = (id) => document.getElementById(id);

function send(command) {
  if (!socket || socket.readyState !== WebSocket.OPEN) { showAck(false, "not connected"); return; }
  command.id = nextId++;
  socket.send(JSON.stringify(command));
}

function showAck(ok, text) {
  const el = $("ack");
  el.textContent = text;
  el.className = "ack " + (ok ? "good" : "bad");
}

function build(v) {
  vocabulary = v;
  const lights = $("lights"); lights.innerHTML = "";
  const pull = $("pull-one"); pull.innerHTML = "";
  const legend = $("legend"); legend.innerHTML = "";
  const gearSelect = $("fault-gear"); gearSelect.innerHTML = "";
  gearSelect.add(new Option("(whole rig)", ""));
  v.gears.forEach((g, i) => {
    const light = document.createElement("div");
    light.className = "light OFF"; light.id = "light-" + g.id; light.dataset.state = "OFF"; light.textContent = g.label;
    lights.appendChild(light);
    const button = document.createElement("button");
    button.textContent = "release " + g.label; button.id = "pull-" + g.id;
    button.onclick = () => send({ op: "release", gears: [g.id] });
    pull.appendChild(button);
    const key = document.createElement("span");
    key.textContent = (STYLES[i % 3].dash.length ? (STYLES[i % 3].dash[0] > 4 ? "- - " : "... ") : "--- ") + g.label;
    key.style.color = STYLES[i % 3].colour;
    legend.appendChild(key);
    gearSelect.add(new Option(g.label, g.id));
  });
  if (v.gears.length) gearSelect.value = v.gears[0].id;
  const form = $("flight"); form.innerHTML = "";
  v.flight.forEach((f) => {
    const unit = f.angle ? "deg" : f.unit;
    const low = f.angle ? f.low * 180 / Math.PI : f.low, high = f.angle ? f.high * 180 / Math.PI : f.high;
    const label = document.createElement("label");
    label.textContent = `${f.label} (${unit})`;
    const input = document.createElement("input");
    input.type = "number"; input.step = "any"; input.id = "flight-" + f.name;
    input.min = low.toFixed(2); input.max = high.toFixed(2); input.title = `allowed ${low.toFixed(2)} .. ${high.toFixed(2)} ${unit}`;
    label.appendChild(input);
    form.appendChild(label);
  });
  const codes = $("fault-code"); codes.innerHTML = "";
  v.faults.filter((f) => f.target !== "CLEAR").forEach((f) => codes.add(new Option(f.name, String(f.code))));
  codes.onchange = describeFault;
  describeFault();
}

function describeFault() {
  const fault = vocabulary.faults.find((f) => String(f.code) === $("fault-code").value);
  if (!fault) return;
  const m = fault.magnitude;
  $("fault-help").textContent = fault.effect + (m ? ` - magnitude: ${m.meaning}, ${m.low} .. ${m.high}` : "");
  $("fault-magnitude").disabled = !m;
  if (m) $("fault-magnitude").value = String(m.high < 1.5 ? m.high / 2 : Math.max(m.low, 1) * 2);
  $("fault-gear").disabled = fault.target === "RESERVOIR";
}

function flightFieldsFromForm() {
  const fields = {};
  vocabulary.flight.forEach((f) => {
    const text = $("flight-" + f.name).value;
    if (text === "") return;
    const value = Number(text);
    fields[f.name] = f.angle ? value * Math.PI / 180 : value;
  });
  return fields;
}

function fillFlight(flight, force) {
  vocabulary.flight.forEach((f) => {
    const input = $("flight-" + f.name);
    if (document.activeElement === input || (!force && input.value !== "")) return;
    const value = flight[f.name];
    input.value = (f.angle ? value * 180 / Math.PI : value).toFixed(f.angle ? 1 : 2);
  });
}

function update(snapshot) {
  const state = snapshot.state;
  if (state) {
    // realtime mode stamps are the wall clock, fast and lockstep modes the sim's time from 0
    const clock = state.time > 1e8 ? new Date(state.time * 1000).toLocaleTimeString() : `t = ${state.time.toFixed(2)} s`;
    $("clock").textContent = clock + (state.age > 2 ? " (no data)" : "");
    if (state.session !== session || (history.length && state.time < history[history.length - 1].time)) {
      history = []; session = state.session; fillFlight(state.flight, true);
    }
    if (!history.length || state.time > history[history.length - 1].time) history.push({ time: state.time, gears: state.gears });
    while (history.length && history[0].time < state.time - WINDOW) history.shift();
    $("faults").textContent = state.faults.length ? state.faults.join(", ") : "none";
    $("faults").dataset.faults = state.faults.join(",");
    fillFlight(state.flight, false);
  }
  const indication = snapshot.indication;
  if (indication && vocabulary) {
    vocabulary.gears.forEach((g, i) => {
      const light = $("light-" + g.id), colour = indication.lights[i] || "OFF";
      light.className = "light " + colour; light.dataset.state = colour;
    });
    const list = $("messages"); list.innerHTML = "";
    indication.messages.forEach((m) => { const li = document.createElement("li"); li.textContent = m; list.appendChild(li); });
  }
  const report = snapshot.report, verdict = $("verdict");
  if (!report) { verdict.textContent = "-"; verdict.className = "verdict none"; $("summary").textContent = "no extension judged yet"; }
  else if (!report.current) { verdict.textContent = "IN PROGRESS"; verdict.className = "verdict running"; $("summary").textContent = "last: " + report.summary; }
  else {
    const word = report.passed ? "PASS" : (report.outcome === "JUDGED" ? "FAIL" : report.outcome);
    verdict.textContent = word; verdict.className = "verdict " + (report.passed ? "PASS" : "FAIL"); $("summary").textContent = report.summary;
  }
  const body = $("events").querySelector("tbody"); body.innerHTML = "";
  snapshot.events.slice(-6).reverse().forEach((e) => {
    const row = body.insertRow();
    [e.gear_id, e.extension_time.toFixed(3), e.kinetic_energy_at_lock.toFixed(2), e.time_ok && e.energy_ok ? "ok" : "FAIL"]
      .forEach((text) => { row.insertCell().textContent = text; });
    row.title = e.detail;
  });
  $("recording").textContent = snapshot.recording ? "recording to " + snapshot.recording : "";
  // commands sent before the sim listens would be lost: the controls wait for it
  document.querySelectorAll("#pull-all, #pull-one button, #flight-apply, #fault-inject, #fault-clear")
    .forEach((b) => { b.disabled = !snapshot.sim_listening; b.title = snapshot.sim_listening ? "" : "the sim is not listening"; });
  drawAll();
}

function draw(canvas, value) {
  const ctx = canvas.getContext("2d"), w = canvas.width, h = canvas.height, pad = 34;
  ctx.clearRect(0, 0, w, h);
  ctx.fillStyle = "#8a949f"; ctx.font = "11px sans-serif"; ctx.fillText(canvas.dataset.title, pad, 12);
  if (history.length < 2) return;
  const t1 = history[history.length - 1].time, t0 = Math.max(history[0].time, t1 - WINDOW);
  let low = Infinity, high = -Infinity;
  history.forEach((s) => s.gears.forEach((g) => { const v = value(g); low = Math.min(low, v); high = Math.max(high, v); }));
  if (high - low < 1e-9) { high += 1; low -= 1; }
  const x = (t) => pad + (w - pad - 6) * (t - t0) / Math.max(t1 - t0, 1e-9), y = (v) => h - 14 - (h - 30) * (v - low) / (high - low);
  ctx.strokeStyle = "#333b44"; ctx.setLineDash([]); ctx.beginPath(); ctx.moveTo(pad, y(low)); ctx.lineTo(w - 6, y(low)); ctx.stroke();
  ctx.fillText(high.toPrecision(3), 2, y(high) + 4); ctx.fillText(low.toPrecision(3), 2, y(low));
  ctx.fillText(`${(t0 - t1).toFixed(1)} s`, pad, h - 2); ctx.fillText("now", w - 30, h - 2);
  history[0].gears.forEach((_, i) => {
    ctx.strokeStyle = STYLES[i % 3].colour; ctx.setLineDash(STYLES[i % 3].dash); ctx.lineWidth = 1.6; ctx.beginPath();
    history.forEach((s, k) => { const px = x(s.time), py = y(value(s.gears[i])); if (k) ctx.lineTo(px, py); else ctx.moveTo(px, py); });
    ctx.stroke();
  });
}

function drawAll() {
  draw($("plot-angle"), (g) => g.angle * 180 / Math.PI);
  draw($("plot-omega"), (g) => g.angular_velocity);
  draw($("plot-energy"), (g) => g.kinetic_energy);
  draw($("plot-pressure"), (g) => g.retract_chamber_pressure / 1e5);
}

function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onopen = () => { $("link").textContent = "connected"; $("link").className = "link up"; };
  socket.onclose = () => { $("link").textContent = "disconnected - retrying"; $("link").className = "link down"; setTimeout(connect, 1000); };
  socket.onmessage = (event) => {
    const message = JSON.parse(event.data);
    if (message.type === "vocabulary") build(message);
    else if (message.type === "snapshot") update(message);
    else if (message.type === "ack") showAck(message.ok, message.text);
  };
}

$("pull-all").onclick = () => send({ op: "release", gears: [] });
$("flight-apply").onclick = () => send({ op: "flight", fields: flightFieldsFromForm() });
$("fault-inject").onclick = () => {
  const fault = vocabulary.faults.find((f) => String(f.code) === $("fault-code").value);
  send({ op: "fault", gear: fault.target === "RESERVOIR" ? "" : $("fault-gear").value, code: fault.code,
         magnitude: fault.magnitude ? Number($("fault-magnitude").value) : 0 });
};
$("fault-clear").onclick = () => send({ op: "fault", gear: "", code: 0, magnitude: 0 });
$("reset").onclick = () => send({ op: "reset" });
$("record-start").onclick = () => send({ op: "record", start: true });
$("record-stop").onclick = () => send({ op: "record", start: false });
connect();
