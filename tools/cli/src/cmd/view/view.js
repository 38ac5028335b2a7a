// gpsdr view: draws the server-sent events of /events (docs/VIEW.md). No libraries.
"use strict";

// As the server (hub.rs, Thinned): past this many points each new one takes the place of
// one in the older half, every second one in turn: the whole drive, the older the coarser,
// the count (and the memory) constant however long the drive.
const MAX_POINTS = 2400;
const MODE_COLOUR = {
  "gps+dr": "#1f77b4", "dead reckoning": "#d62728", "gps only": "#2ca02c",
  "initialising": "#999999", "unknown": "#cccccc",
};
const CLASS_COLOUR = {
  "stop": "#7f7f7f", "straight": "#17becf", "turn": "#ff7f0e", "transition": "#bcbd22",
  "gps blocked": "#9467bd", "gps low speed": "#8c564b", "unknown": "#cccccc",
};

const state = { points: [], thinAt: 1, roads: [], pose: null, status: null, frames: 0, dropped: 0, dirty: true };
const $ = (id) => document.getElementById(id);
const fix = (v, d, unit) => (v === null || v === undefined) ? "unknown" : v.toFixed(d) + (unit || "");

function text(id, s) { const e = $(id); if (e.textContent !== s) e.textContent = s; }

function connect() {
  const es = new EventSource("/events");
  es.onopen = () => { text("link", "connected"); $("link").className = "good"; };
  es.onerror = () => { text("link", "disconnected, retrying"); $("link").className = "bad"; };
  es.addEventListener("hello", (e) => {
    const d = JSON.parse(e.data);
    state.points = d.points;
    state.thinAt = 1;
    const s = d.source;
    if (s.kind === "drive folder") text("status-note", "no status message: a drive folder has no daemon (its ages are unknown)");
    text("source", s.kind === "bus" ? "bus: " + s.pose
      : s.kind + ": " + s.dir + " at " + (s.speed > 0 ? s.speed + "× real time" : "full speed"));
    state.dirty = true;
  });
  es.addEventListener("pose", (e) => {
    const p = JSON.parse(e.data);
    state.pose = p;
    state.frames += 1;
    state.points.push([p.t_s, p.east_m, p.north_m, p["class"], p.mode]);
    if (state.points.length > MAX_POINTS) {
      if (state.thinAt >= state.points.length / 2) state.thinAt = 1;
      state.points.splice(state.thinAt, 1);
      state.thinAt += 1;
    }
    state.dirty = true;
  });
  es.addEventListener("roads", (e) => { state.roads = JSON.parse(e.data).lines; state.dirty = true; });
  es.addEventListener("status", (e) => { state.status = JSON.parse(e.data); state.dirty = true; });
  es.addEventListener("client", (e) => { state.dropped = JSON.parse(e.data).dropped_frames; state.dirty = true; });
  es.addEventListener("end", (e) => {
    const d = JSON.parse(e.data);
    text("link", "replay done: " + d.poses + " poses");
    $("link").className = "";
  });
}

function fitCanvas(c) {
  const r = window.devicePixelRatio || 1;
  const w = Math.round(c.clientWidth * r), h = Math.round(c.clientHeight * r);
  if (c.width !== w || c.height !== h) { c.width = w; c.height = h; }
  return r;
}

// 1, 2 or 5 times a power of ten, close to (and not above) `m`.
function niceLength(m) {
  const p = Math.pow(10, Math.floor(Math.log10(m)));
  for (const k of [5, 2, 1]) if (k * p <= m) return k * p;
  return p;
}

function drawTrack() {
  const c = $("track"), r = fitCanvas(c), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const pts = state.points.filter((q) => q[1] !== null);
  if (pts.length === 0) {
    g.fillStyle = "#777"; g.font = 14 * r + "px sans-serif";
    g.fillText("no position yet", 20 * r, 30 * r);
    return;
  }
  const p = state.pose;
  const ell = p && p.ellipse && p.east_m !== null ? p.ellipse : null;
  let [minE, maxE, minN, maxN] = [Infinity, -Infinity, Infinity, -Infinity];
  for (const q of pts) {
    minE = Math.min(minE, q[1]); maxE = Math.max(maxE, q[1]);
    minN = Math.min(minN, q[2]); maxN = Math.max(maxN, q[2]);
  }
  if (ell) {
    const a = ell.major_1sigma_m;
    minE = Math.min(minE, p.east_m - a); maxE = Math.max(maxE, p.east_m + a);
    minN = Math.min(minN, p.north_m - a); maxN = Math.max(maxN, p.north_m + a);
  }
  const pad = 50 * r;
  const span = Math.max(maxE - minE, maxN - minN, 20);
  const scale = Math.min((c.width - 2 * pad) / Math.max(maxE - minE, 1e-9),
    (c.height - 2 * pad) / Math.max(maxN - minN, 1e-9), (Math.min(c.width, c.height) - 2 * pad) / span);
  const cx = (minE + maxE) / 2, cy = (minN + maxN) / 2;
  const X = (e) => c.width / 2 + (e - cx) * scale;
  const Y = (n) => c.height / 2 - (n - cy) * scale;

  // Roads under the track (the view is fitted to the track, not to them).
  g.strokeStyle = "#d8d8d8"; g.lineWidth = 4 * r; g.lineJoin = "round"; g.lineCap = "round";
  for (const l of state.roads) {
    g.beginPath();
    l.forEach((q, i) => (i ? g.lineTo(X(q[0]), Y(q[1])) : g.moveTo(X(q[0]), Y(q[1]))));
    g.stroke();
  }
  // One path per run of the same mode.
  g.lineWidth = 2 * r; g.lineJoin = "round";
  for (let i = 1; i < pts.length;) {
    const mode = pts[i][4];
    g.strokeStyle = MODE_COLOUR[mode] || "#ccc";
    g.beginPath(); g.moveTo(X(pts[i - 1][1]), Y(pts[i - 1][2]));
    for (; i < pts.length && pts[i][4] === mode; i++) g.lineTo(X(pts[i][1]), Y(pts[i][2]));
    g.stroke();
  }
  if (p && p.east_m !== null) {
    const x = X(p.east_m), y = Y(p.north_m);
    if (ell) {
      g.fillStyle = "rgba(214, 39, 40, 0.15)"; g.strokeStyle = "rgba(214, 39, 40, 0.8)"; g.lineWidth = 1 * r;
      g.beginPath();
      g.ellipse(x, y, Math.max(ell.major_1sigma_m * scale, 3 * r), Math.max(ell.minor_1sigma_m * scale, 3 * r),
        (ell.major_azimuth_deg - 90) * Math.PI / 180, 0, 2 * Math.PI);
      g.fill(); g.stroke();
    }
    if (p.heading_deg !== null) {
      const a = (p.heading_deg - 90) * Math.PI / 180, len = 40 * r;
      const s = p.heading_1sigma_deg !== null ? Math.min(p.heading_1sigma_deg, 90) * Math.PI / 180 : 0;
      if (s > 0) {
        g.fillStyle = "rgba(0, 0, 0, 0.12)";
        g.beginPath(); g.moveTo(x, y); g.arc(x, y, len, a - s, a + s); g.closePath(); g.fill();
      }
      g.strokeStyle = "#000"; g.lineWidth = 2 * r;
      g.beginPath(); g.moveTo(x, y); g.lineTo(x + len * Math.cos(a), y + len * Math.sin(a)); g.stroke();
    }
    g.fillStyle = "#000"; g.beginPath(); g.arc(x, y, 4 * r, 0, 2 * Math.PI); g.fill();
  }
  // Scale bar, bottom left; north is up.
  const m = niceLength((c.width / 5) / scale), w = m * scale, bx = pad, by = c.height - pad / 2;
  g.strokeStyle = "#000"; g.lineWidth = 2 * r;
  g.beginPath(); g.moveTo(bx, by - 5 * r); g.lineTo(bx, by); g.lineTo(bx + w, by); g.lineTo(bx + w, by - 5 * r); g.stroke();
  g.fillStyle = "#000"; g.font = 12 * r + "px sans-serif";
  g.fillText(m >= 1000 ? m / 1000 + " km" : m + " m", bx + w + 6 * r, by);
  g.fillText("N ↑", c.width - pad - 20 * r, pad);
}

function drawTimeline() {
  const c = $("timeline"), r = fitCanvas(c), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const pts = state.points;
  const left = 60 * r, right = c.width - 10 * r, rowH = (c.height - 24 * r) / 2;
  g.fillStyle = "#000"; g.font = 12 * r + "px sans-serif";
  g.fillText("class", 6 * r, rowH * 0.6 + 4 * r);
  g.fillText("mode", 6 * r, rowH * 1.6 + 4 * r);
  if (pts.length < 1) return;
  const t0 = pts[0][0], t1 = Math.max(pts[pts.length - 1][0], t0 + 1);
  const X = (t) => left + (t - t0) / (t1 - t0) * (right - left);
  // One rectangle per run of equal values.
  for (const [row, col, colours] of [[0, 3, CLASS_COLOUR], [1, 4, MODE_COLOUR]]) {
    let start = 0;
    for (let i = 1; i <= pts.length; i++) {
      if (i === pts.length || pts[i][col] !== pts[start][col]) {
        const xa = X(pts[start][0]), xb = i === pts.length ? X(pts[i - 1][0]) + r : X(pts[i][0]);
        g.fillStyle = colours[pts[start][col]] || "#ccc";
        g.fillRect(xa, row * rowH + 2 * r, Math.max(xb - xa, r), rowH - 4 * r);
        start = i;
      }
    }
  }
  g.fillStyle = "#000";
  g.fillText(t0.toFixed(0) + " s", left, c.height - 6 * r);
  const end = t1.toFixed(0) + " s";
  g.fillText(end, right - g.measureText(end).width, c.height - 6 * r);
}

function sensorRow(name, p, s) {
  const cells = $("sensor-" + name).querySelectorAll("td");
  const age = p ? p.age_s[name] : null;
  const flags = p ? p.flags : [];
  const silent = flags.includes(name + "_silent");
  cells[0].textContent = fix(age, 2, " s");
  const gap = name === "gyro" && flags.includes("gyro_gap");
  cells[1].textContent = !p ? "–" : silent ? "silent" : gap ? "gap" : age === null ? "unknown" : "ok";
  cells[1].className = silent ? "bad" : "";
  const k = s ? s.sensors[name] : null;
  const ks = k ? [k.received, k.rejected, k.gaps, k.deadlines_missed] : ["–", "–", "–", "–"];
  for (let i = 0; i < 4; i++) cells[2 + i].textContent = String(ks[i]);
}

function drawPanel() {
  const p = state.pose, s = state.status;
  text("pose-count", p ? String(p.n) : "0");
  text("frame-count", String(state.frames));
  text("dropped", String(state.dropped));
  if (p) {
    text("class", p["class"]);
    text("mode", p.mode);
    text("init", p.init);
    text("t", p.t_s.toFixed(2) + " s");
    text("position", p.lat_deg === null ? "unknown" : p.lat_deg.toFixed(7) + "°, " + p.lon_deg.toFixed(7) + "°");
    text("en", p.east_m === null ? "unknown" : p.east_m.toFixed(1) + " m, " + p.north_m.toFixed(1) + " m");
    text("heading", fix(p.heading_deg, 1, "°") + (p.heading_1sigma_deg !== null ? " ± " + p.heading_1sigma_deg.toFixed(2) + "°" : ""));
    text("speed", fix(p.speed_mps, 2, " m/s"));
    text("yaw", fix(p.yaw_rate_ccw_dps, 2, " °/s"));
    text("distance", fix(p.distance_m, 1, " m"));
    text("drms", fix(p.drms_m, 2, " m"));
    text("flags", p.flags.length ? p.flags.join(", ") : "none");
    text("gyro-bias", fix(p.calibration.gyro_bias_dps, 4, " °/s"));
    text("gyro-scale", fix(p.calibration.gyro_scale, 5, ""));
    text("odo-scale", fix(p.calibration.odo_scale, 5, ""));
  }
  for (const n of ["gps", "wheel", "gyro"]) sensorRow(n, p, s);
  if (s) {
    text("status-note", "status v" + s.version + ": " + s.poses_published + " poses published, UTC " + s.utc);
    text("calibrated", s.calibrated.length ? s.calibrated.join(", ") : "none yet");
    if (s.noise) {
      const rows = Object.entries(s.noise).map(([k, v]) =>
        "<tr><th>" + k + "</th><td>" + (Array.isArray(v) ? (v.join(", ") || "none") : (typeof v === "number" ? +v.toPrecision(5) : v)) + "</td></tr>");
      const html = rows.join("");
      if ($("noise").innerHTML !== html) $("noise").innerHTML = html;
    }
  }
}

function frame() {
  if (state.dirty) {
    state.dirty = false;
    drawPanel();
    drawTrack();
    drawTimeline();
  }
  requestAnimationFrame(frame);
}

window.addEventListener("resize", () => { state.dirty = true; });
connect();
requestAnimationFrame(frame);
