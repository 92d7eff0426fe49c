// The dashboard page: server-sent events from /api/events, drawn into the page. No library,
// no network beyond this host. A lost connection or no event for 1 s shows NO DATA.
// Every age in the page is measured on performance.now(), the browser's monotonic clock: a step
// of the wall clock (NTP, a manual change) can neither hold an OK nor cause one.
// Every value from the ROS graph or the file system reaches the page as text (textContent,
// created elements), never as markup: the Content-Security-Policy forbids inline script too.
"use strict";

const SILENCE_MS = 1000;
const HISTORY_S = 30;
const RETRY_MS = 1000;
const POLL_MS = 250;                        // the fallback's period (within the 1 s silence rule)
const PAIRS = ["12", "13", "14", "23", "24", "34"];
let history = [];          // [t_ms (performance.now), det_ratio, omega_ratio]
let lastEvent = -Infinity; // performance.now() of the newest event or poll answer

function monoNow() { return performance.now(); }   // monotonic ms, never the wall clock
let lastSnapshot = null;

function $(id) { return document.getElementById(id); }

function fixed(value, digits) {
  return value === null || value === undefined || !Number.isFinite(Number(value)) ? "-" :
    Number(value).toFixed(digits);
}

function el(tag, text, className) {
  const e = document.createElement(tag);
  if (text !== undefined) e.textContent = String(text);
  if (className) e.className = className;
  return e;
}

function row(...cells) {
  // [tag, text] or [tag, text, "cut"]: a cut cell shows what fits, the whole text on hover
  const tr = document.createElement("tr");
  for (const [tag, text, cls] of cells) {
    const cell = el(tag, text, cls);
    if (cls === "cut") cell.title = String(text);
    tr.appendChild(cell);
  }
  return tr;
}

let shownState = null;     // the state drawn now
let changedAt = null;      // performance.now() of the last change of the drawn state
let changedWall = "";      // the browser's time of day of it (display only, never an age)
let changedFrom = "";
window.dashboardAlerts = 0;  // changes to STOP signalled (flash, optional sound)

function showState(state) {
  const light = $("light");
  $("state").textContent = state;
  light.className = "light " + ({"OK": "ok", "WARN": "warn", "STOP": "stop"}[state] || "nodata");
  if (state !== shownState) {
    const before = shownState;
    shownState = state;
    changedAt = monoNow();
    changedWall = new Date().toLocaleTimeString();
    changedFrom = before === null ? "" : ` from ${before}`;
    showAge();
    if (state === "STOP" && before !== null) alertStop();
  }
}

function alertStop() {
  // a change to STOP draws attention: the page flashes (3 times, 1 Hz: below the 3 Hz
  // seizure threshold), and beeps when the operator ticked "sound"
  window.dashboardAlerts += 1;
  document.body.classList.remove("flash");
  void document.body.offsetWidth;               // restart the animation
  document.body.classList.add("flash");
  setTimeout(() => document.body.classList.remove("flash"), 3000);
  if ($("sound").checked) beep();
}

let audio = null;
function beep() {
  try {
    audio = audio || new AudioContext();
    const osc = audio.createOscillator(), gain = audio.createGain();
    osc.frequency.value = 880;
    gain.gain.value = 0.2;
    osc.connect(gain).connect(audio.destination);
    osc.start();
    osc.stop(audio.currentTime + 0.4);
    window.dashboardBeeps = (window.dashboardBeeps || 0) + 1;
  } catch (err) { /* no audio device: the flash still shows */ }
}

function showAge() {
  if (changedAt === null) return;
  const ago = (monoNow() - changedAt) / 1000;
  $("last-change").textContent = `last change: ${changedWall}, to ${shownState}${changedFrom}, ` +
    `${ago < 60 ? ago.toFixed(0) + " s" : (ago / 60).toFixed(0) + " min"} ago`;
}
setInterval(showAge, 1000);

function blank() {
  // no number may outlive its data: a stale value on screen could be read as current
  for (const id of ["det-jd", "omega-min", "dominant-pair", "speed-scale", "time-to-limit", "age"]) {
    $(id).textContent = "-";
  }
  $("det-limit").textContent = "";
  $("omega-limit").textContent = "";
  $("bars").replaceChildren();
  $("inputs").replaceChildren(row(["td", "no current data"]));
}

function noData(why) {
  showState("NO DATA");
  $("reason").textContent = why;
  $("way-out").textContent = "";
  blank();
}

function bar(label, value, limit, scale, digits) {
  const v = value === null || value === undefined ? null : Number(value);
  const width = v === null || !Number.isFinite(v) ? 0 : Math.max(0, Math.min(v / scale, 1)) * 100;
  const cls = v === null || v < limit ? "low" : (v < limit * 1.2 ? "near" : "");
  const box = el("div", undefined, "bar"), track = el("div", undefined, "track");
  const fill = el("div", undefined, "fill " + cls), mark = el("div", undefined, "limit");
  fill.style.width = `${width}%`;                 // CSSOM: allowed under style-src 'self'
  mark.style.left = `${Math.max(0, Math.min(limit / scale, 1)) * 100}%`;
  track.append(fill, mark);
  box.append(el("span", label), track, el("span", fixed(v, digits)));
  return box;
}

function render(s) {
  lastSnapshot = s;
  showState(s.state);
  if (s.state === "NO DATA") {
    $("reason").textContent = s.reason_text || "no status from the monitor";
  } else if (s.state === "WARN" && (s.reason_text || "NONE") === "NONE") {
    $("reason").textContent = "near the limits (within the warning margin): slow down";
  } else if (s.state === "OK") {
    $("reason").textContent = "clear of the limits";
  } else {
    $("reason").textContent = s.reason_text || "";
  }
  showRecorder(s.recorder, s.recorder_alarm);
  showSources(s.sources);
  if (s.state === "NO DATA") {
    $("way-out").textContent = "";
    blank();
    return;                                        // nothing of a stale status is drawn
  }
  $("way-out").textContent = s.stop ? (s.way_out || "") : "";
  $("det-jd").textContent = s.det_jd === null ? "-" : fixed(Math.abs(s.det_jd), 4);
  $("omega-min").textContent = fixed(s.omega_min_deg, 2);
  $("det-limit").textContent = s.det_jd_limit ? `limit ${fixed(s.det_jd_limit, 4)}` : "";
  $("omega-limit").textContent = s.omega_limit_deg ? `limit ${fixed(s.omega_limit_deg, 2)} deg` : "";
  $("dominant-pair").textContent = s.dominant_pair || "-";
  $("speed-scale").textContent = fixed(s.speed_scale, 2);
  const ttl = s.time_to_limit_s;
  $("time-to-limit").textContent = ttl === "inf" || ttl > 60 ? "not approaching" :
    (ttl === null || ttl === undefined ? "-" : `${fixed(ttl, 2)} s`);
  $("age").textContent = s.age_s === null || s.age_s === undefined ? "-" : `${fixed(s.age_s, 3)} s`;
  const omegaLimit = Number(s.omega_limit_deg) || 1.8, detLimit = Number(s.det_jd_limit) || 0.015;
  const bars = [bar("|det_jd|", s.det_jd === null ? null : Math.abs(s.det_jd), detLimit, detLimit * 4, 4)];
  (s.omega_deg || []).slice(0, 6).forEach((v, k) => {
    const own = (s.omega_limits_deg || [])[k];   // per-pair limit; 0 = pair not judged
    const lim = own === null || own === undefined ? omegaLimit : Number(own);
    bars.push(bar(lim === 0 ? `Omega ${PAIRS[k]} (not judged)` : `Omega ${PAIRS[k]}`, v, lim, 90, 2));
  });
  $("bars").replaceChildren(...bars);
  const inputs = Object.entries(s.inputs || {}).map(([k, v]) => row(["th", k, "cut"], ["td", v, "cut"]));
  $("inputs").replaceChildren(...(inputs.length ? inputs : [row(["td", "no diagnostics yet"])]));
  const now = monoNow();
  if (s.history) {
    history = s.history.map(([dt, d, o]) => [now + dt * 1000, ratio(d, detLimit), ratio(o, omegaLimit)]);
  } else {
    history.push([now, ratio(s.det_jd, detLimit), ratio(s.omega_min_deg, omegaLimit)]);
  }
  history = history.filter(([t]) => now - t <= HISTORY_S * 1000);
  draw();
}

function showRecorder(r, alarm) {
  // a LOST incident stays on the page until acknowledged, whatever arrives after it
  const box = $("recorder");
  const ack = $("recorder-ack");
  if (alarm) {
    box.textContent = `incident recorder: ${alarm.message} (${alarm.count} report(s); kept until acknowledged)` +
      (r ? `; now: ${r.level}: ${r.message}` : "");
    box.className = "recorder-problem";
    ack.hidden = false;
  } else if (!r) {
    box.textContent = "";
    box.className = "";
    ack.hidden = true;
  } else {
    box.textContent = `incident recorder: ${r.level}: ${r.message}`;
    box.className = r.level === "OK" ? "" : "recorder-problem";
    ack.hidden = true;
  }
}

function showSources(sources) {
  // who says what: the node behind each line, marked when it changed or is not alone
  const box = $("sources");
  const lines = [];
  for (const [what, src] of Object.entries(sources || {})) {
    const p = el("p", `${what}: ${src.from || "?"}`);
    if (src.marked) {
      p.appendChild(el("span", ` (${src.marked})`, "marked"));
    }
    lines.push(p);
  }
  box.replaceChildren(...lines);
}

function ratio(value, limit) { return value === null ? null : Math.abs(value) / limit; }

function draw() {
  const c = $("plot"), g = c.getContext("2d"), w = c.width, h = c.height, now = monoNow();
  g.clearRect(0, 0, w, h);
  const top = 3;                                 // y axis: index / limit, 0..3
  const y = (v) => h - Math.min(v, top) / top * h;
  g.strokeStyle = "#c0161b"; g.lineWidth = 1.5;  // the limit line (ratio 1)
  g.beginPath(); g.moveTo(0, y(1)); g.lineTo(w, y(1)); g.stroke();
  g.fillStyle = "#666"; g.fillText("limit", 4, y(1) - 4);
  for (const [k, color] of [[1, "#1f5fbf"], [2, "#b5520c"]]) {
    g.strokeStyle = color; g.lineWidth = 2; g.beginPath();
    let pen = false;
    for (const p of history) {
      const x = w - (now - p[0]) / (HISTORY_S * 1000) * w;
      if (p[k] === null) { pen = false; continue; }
      if (pen) g.lineTo(x, y(p[k])); else g.moveTo(x, y(p[k]));
      pen = true;
    }
    g.stroke();
  }
}

let polling = null;                       // the fallback while no event stream is open

async function poll() {
  // Without an event stream (every stream slot taken, e.g. by other local clients) the page
  // still shows the API's state: one short GET of /api/status at a time, at the push rate.
  try {
    const r = await fetch("/api/status", {cache: "no-store"});
    if (!r.ok) throw new Error(`HTTP ${r.status}`);
    const snapshot = await r.json();
    if (polling === null) return;           // the stream came back meanwhile
    lastEvent = monoNow();
    render(snapshot);
    $("connection").textContent = "connected (polling: no event stream free)";
  } catch (err) {
    if (polling === null) return;
    connectionLost();                       // no answer from the fallback either
  }
}

function connectionLost() {
  $("connection").textContent = "connection lost";
  noData("connection to the dashboard lost");
}

function startPolling() {
  if (polling === null) polling = setInterval(poll, POLL_MS);
}

function stopPolling() {
  if (polling !== null) clearInterval(polling);
  polling = null;
}

function connect() {
  const events = new EventSource("/api/events");
  window.dashboardEvents = events;          // (tests close it to check the silence rule)
  events.onopen = () => { stopPolling(); $("connection").textContent = "connected"; };
  events.onmessage = (e) => { stopPolling(); lastEvent = monoNow(); render(JSON.parse(e.data)); };
  events.onerror = () => {
    // a retry refused while the fallback polls is no new loss: the polls' own answers (or
    // their failure, or the silence rule) say what the page shows, without a NO DATA flash
    // at every retry
    if (polling === null) connectionLost();
    if (events.readyState === EventSource.CLOSED && window.dashboardEvents === events) {
      // a refusal (503 beyond the server's client cap) is not retried by EventSource itself
      startPolling();
      setTimeout(connect, RETRY_MS + Math.random() * RETRY_MS);
    }
  };
}

function checkSilence() {
  // !(age <= limit): also NO DATA if the age were ever NaN
  if (!(monoNow() - lastEvent <= SILENCE_MS)) noData("no update from the dashboard for over 1 s");
}
setInterval(checkSilence, 250);

async function loadIncidents() {
  try {
    const r = await fetch("/api/incidents");
    const list = (await r.json()).incidents;
    if (!list.length) {
      $("incidents").replaceChildren(row(["td", "none"]));
      return;
    }
    const rows = [row(["th", "time"], ["th", "reason"], ["th", "size"], ["th", ""])];
    for (const i of list) {
      const reason = i.recorded === false ? `${i.reason} (not written by the recorder)` : i.reason;
      const tr = row(["td", i.time, "cut"], ["td", reason, "cut"],
        ["td", `${(Number(i.size_bytes) / 1024).toFixed(0)} KiB`, "cut"]);
      const cell = el("td"), link = el("a", "download");
      link.href = "/api/incidents/" + encodeURIComponent(String(i.name)) + ".zip";
      link.title = String(i.name);
      cell.appendChild(link);
      tr.appendChild(cell);
      rows.push(tr);
    }
    $("incidents").replaceChildren(...rows);
  } catch (err) { /* the status view matters more; retried below */ }
}

$("recorder-ack").onclick = async () => {
  const token = window.prompt("Acknowledge the lost incident: token (from the dashboard's token file):");
  if (!token) return;
  const r = await fetch("/api/recorder/ack", {method: "POST", headers: {"Authorization": "Bearer " + token}});
  const body = await r.json();
  $("reset-result").textContent = r.status === 200 ? body.message : `refused (${r.status}): ${body.message}`;
};

$("reset").onclick = async () => {
  const token = window.prompt("Reset token (from the dashboard's token file):");
  if (!token) return;
  const r = await fetch("/api/reset", {method: "POST", headers: {"Authorization": "Bearer " + token}});
  const body = await r.json();
  $("reset-result").textContent = r.status === 200 ? body.message : `refused (${r.status}): ${body.message}`;
};

connect();
loadIncidents();
setInterval(loadIncidents, 5000);
