// terrapath serve: the page. Plain JavaScript, no build step, nothing fetched from outside.
// Its state is window.__terrapath (the browser tests read it back).
"use strict";
(function () {
  const $ = (id) => document.getElementById(id);
  const COLORS = ["#1769aa", "#d9480f", "#2b8a3e", "#862e9c", "#c92a2a", "#087f5b", "#5c940d"];
  const S = {
    map: null, methods: [], start: null, goal: null, plans: {}, lastPlan: null,
    timings: [], compare: [], errors: [],
    drive: null, ws: null,
  };
  window.__terrapath = S;

  const canvas = $("map");
  const ctx = canvas.getContext("2d");
  let bg = null;          // the map at cell resolution (an offscreen canvas)
  let known = null;       // cells the vehicle saw lethal / free again
  let view = { s: 1, ox: 0, oy: 0 };
  let dragging = null;
  let needDraw = true;

  // ------------------------------------------------------------------ helpers
  function status(text, isError) {
    const el = $("status");
    el.textContent = text;
    el.className = isError ? "error" : "";
    if (isError) S.errors.push(text);
  }
  async function api(path, body) {
    const init = body === undefined ? {} : {
      method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body),
    };
    const r = await fetch(path, init);
    const data = await r.json().catch(() => ({ error: `HTTP ${r.status}` }));
    if (!r.ok) throw new Error(data.error || `HTTP ${r.status}`);
    return data;
  }
  function bytes(b64) {
    const s = atob(b64); const a = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
    return a;
  }
  const fmt = (v, d) => (v === null || v === undefined || !isFinite(v) ? "–" : Number(v).toFixed(d));

  // world metres <-> canvas pixels (y up in the world, down on the canvas)
  function toCanvas(x, y) {
    const m = S.map;
    return [view.ox + (x - m.origin_m[0]) * view.s, view.oy + (m.ny * m.resolution_m - (y - m.origin_m[1])) * view.s];
  }
  function toWorld(px, py) {
    const m = S.map;
    return [m.origin_m[0] + (px - view.ox) / view.s, m.origin_m[1] + m.ny * m.resolution_m - (py - view.oy) / view.s];
  }
  function eventCanvas(ev) {
    const r = canvas.getBoundingClientRect();
    return [(ev.clientX - r.left) * canvas.width / r.width, (ev.clientY - r.top) * canvas.height / r.height];
  }
  // page (client) coordinates of a world point: for the tests' mouse
  S.toPage = function (x, y) {
    const [px, py] = toCanvas(x, y);
    const r = canvas.getBoundingClientRect();
    return [r.left + px * r.width / canvas.width, r.top + py * r.height / canvas.height];
  };

  // ------------------------------------------------------------------ the map
  function buildBackground(m) {
    const c = document.createElement("canvas");
    c.width = m.nx; c.height = m.ny;
    const g = c.getContext("2d");
    const img = g.createImageData(m.nx, m.ny);
    const cost = bytes(m.cost_u8);
    const shade = m.hillshade_u8 ? bytes(m.hillshade_u8) : null;
    for (let iy = 0; iy < m.ny; iy++) {
      for (let ix = 0; ix < m.nx; ix++) {
        const k = iy * m.nx + ix;             // row 0 south
        const o = ((m.ny - 1 - iy) * m.nx + ix) * 4;  // image row 0 north
        let r, gr, b;
        if (cost[k] === 255) { r = 40; gr = 40; b = 44; }
        else {
          const t = cost[k] / 254;
          r = 236 - 96 * t; gr = 240 - 130 * t; b = 214 - 160 * t;
        }
        if (shade) { const f = 0.55 + 0.9 * (shade[k] / 255 - 0.5); r *= f; gr *= f; b *= f; }
        img.data[o] = r; img.data[o + 1] = gr; img.data[o + 2] = b; img.data[o + 3] = 255;
      }
    }
    g.putImageData(img, 0, 0);
    return c;
  }
  function resetKnown(m) {
    known = document.createElement("canvas");
    known.width = m.nx; known.height = m.ny;
  }
  async function loadMap(name) {
    const m = await api(`/api/map?scenario=${encodeURIComponent(name)}`);
    S.map = m; S.start = m.start.slice(); S.goal = m.goal.slice();
    S.plans = {}; S.lastPlan = null; S.compare = [];
    $("heading").value = fmt(m.heading_deg, 1);
    const w = m.nx * m.resolution_m, h = m.ny * m.resolution_m;
    view.s = Math.min(canvas.width / w, canvas.height / h);
    view.ox = (canvas.width - w * view.s) / 2; view.oy = (canvas.height - h * view.s) / 2;
    bg = buildBackground(m); resetKnown(m);
    if (m.method) $("method").value = m.method;
    methodChanged();
    if (m.replanner) $("replanner").value = m.replanner;
    renderRows(); endpoints(); needDraw = true;
    status(`${name}: ${m.nx} x ${m.ny} cells of ${m.resolution_m} m`);
  }
  function endpoints() {
    $("endpoints").textContent = `start (${fmt(S.start[0], 2)}, ${fmt(S.start[1], 2)}) m, goal (${fmt(S.goal[0], 2)}, ${fmt(S.goal[1], 2)}) m`;
  }

  // ------------------------------------------------------------------ methods and options
  function methodChanged() {
    const m = S.methods.find((x) => x.name === $("method").value);
    if (!m) return;
    $("method-summary").textContent = m.summary;
    const box = $("options"); box.innerHTML = "";
    for (const o of m.options) {
      const lab = document.createElement("label");
      lab.title = o.doc;
      let input;
      if (o.kind === "bool") {
        input = document.createElement("input"); input.type = "checkbox"; input.checked = !!o.value;
      } else if (o.choices.length) {
        input = document.createElement("select");
        for (const c of o.choices) { const op = document.createElement("option"); op.textContent = c; input.appendChild(op); }
        if (o.value !== null) input.value = o.value;
      } else {
        input = document.createElement("input");
        input.type = o.kind === "int" || o.kind === "float" ? "number" : "text";
        if (o.min !== null) input.min = o.min;
        if (o.max !== null) input.max = o.max;
        input.step = o.kind === "int" ? "1" : "any";
        input.value = o.value === null ? "" : o.value;
        input.placeholder = o.optional ? "None" : "";
      }
      input.dataset.name = o.name; input.dataset.kind = o.kind; input.dataset.default = JSON.stringify(o.value);
      lab.append(`${o.name} `);
      if (o.unit) { const u = document.createElement("span"); u.className = "unit"; u.textContent = `(${o.unit}) `; lab.append(u); }
      lab.append(`[${o.range || o.kind}] `, input);
      box.appendChild(lab);
    }
    const rp = $("replanner"); rp.innerHTML = "";
    for (const r of m.replanners) { const op = document.createElement("option"); op.textContent = r; rp.appendChild(op); }
    rp.value = m.default_replanner;
  }
  function optionValues() {
    const out = {};
    for (const el of $("options").querySelectorAll("[data-name]")) {
      let v;
      if (el.type === "checkbox") v = el.checked;
      else if (el.value === "") v = null;
      else if (el.dataset.kind === "int" || el.dataset.kind === "float") v = Number(el.value);
      else v = el.value;
      if (JSON.stringify(v) !== el.dataset.default) out[el.dataset.name] = v;
    }
    return out;
  }

  // ------------------------------------------------------------------ planning
  function query() {
    const h = Number($("heading").value);
    return {
      scenario: S.map.name, start: S.start, goal: S.goal,
      heading_deg: isFinite(h) && $("heading").value !== "" ? h : null,
      objective: $("objective").value,
    };
  }
  function pathXY(res) {
    if (!res.path) return null;
    const f = res.path.features[0];
    return f.properties.xy_m || f.geometry.coordinates;
  }
  // POST /api/plan and /api/compare over one kept-open WebSocket (/ws/api): a message costs
  // the browser less than an HTTP request; fetch when the socket is not open.
  let rpcSocket = null, rpcNext = 1;
  const rpcWaiting = new Map();
  function openRpc() {
    const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws/api`);
    ws.onmessage = (ev) => {
      const msg = JSON.parse(ev.data), w = rpcWaiting.get(msg.id);
      if (!w) return;
      rpcWaiting.delete(msg.id);
      if (msg.ok) w.resolve(msg.result); else w.reject(new Error(msg.error));
    };
    ws.onclose = () => { rpcSocket = null; for (const w of rpcWaiting.values()) w.reject(new Error("the server closed the connection")); rpcWaiting.clear(); };
    return new Promise((resolve) => { ws.onopen = () => { rpcSocket = ws; resolve(); }; ws.onerror = () => resolve(); });
  }
  function call(op, body) {
    if (!rpcSocket || rpcSocket.readyState !== 1) return api(`/api/${op}`, body);
    const id = rpcNext++;
    return new Promise((resolve, reject) => {
      rpcWaiting.set(id, { resolve, reject });
      rpcSocket.send(JSON.stringify({ id, op, body }));
    });
  }
  S.plan = async function () {
    const method = $("method").value;
    const t0 = performance.now();
    let res;
    try {
      res = await call("plan", { ...query(), method, options: optionValues() });
    } catch (e) { status(e.message, true); return null; }
    const tData = performance.now();
    S.plans = { [res.method]: { ...res, xy: pathXY(res), color: COLORS[0] } };
    S.lastPlan = S.plans[res.method];
    renderRows(); draw();
    return new Promise((resolve) => requestAnimationFrame(() => {
      const t = performance.now();
      const timing = {
        method, total_ms: t - t0, data_ms: tData - t0, planner_ms: res.elapsed_s * 1e3,
        server_ms: res.server_s * 1e3, beyond_planner_ms: t - t0 - res.elapsed_s * 1e3,
      };
      S.timings.push(timing);
      status(`${res.method}: ${res.status}, ${fmt(res.length_m, 1)} m, cost ${fmt(res.cost, 1)}, planned in ${fmt(res.elapsed_s * 1e3, 1)} ms, drawn ${fmt(timing.total_ms, 0)} ms after the click`);
      resolve(timing);
    }));
  };
  S.compareMethods = async function () {
    const methods = [...$("compare-methods").querySelectorAll("input:checked")].map((x) => x.value);
    if (!methods.length) { status("compare: tick at least one method", true); return; }
    status(`comparing ${methods.length} methods…`);
    let res;
    try { res = await call("compare", { ...query(), methods }); } catch (e) { status(e.message, true); return; }
    S.plans = {};
    res.results.forEach((r, i) => { S.plans[r.label] = { ...r, xy: pathXY(r), color: COLORS[i % COLORS.length] }; });
    S.compare = res.results;
    renderRows(); needDraw = true;
    status(`compared ${methods.length} methods in ${fmt(res.server_s, 2)} s`);
  };
  function renderRows() {
    const body = $("rows").tBodies[0]; body.innerHTML = "";
    for (const [label, p] of Object.entries(S.plans)) {
      const tr = document.createElement("tr");
      const cells = [label, p.status, fmt(p.elapsed_s * 1e3, 1), fmt(p.length_m, 1), fmt(p.cost, 1), fmt(p.drive_time_s, 1)];
      const sw = document.createElement("td"); sw.innerHTML = `<span class="swatch" style="background:${p.color}"></span>`;
      tr.appendChild(sw);
      for (const c of cells) { const td = document.createElement("td"); td.textContent = c; tr.appendChild(td); }
      body.appendChild(tr);
    }
  }

  // ------------------------------------------------------------------ the live drive
  function newDrive() {
    return {
      running: true, paused: false, pose: null, v: 0, t: 0, cte: 0, path: null, paths: [],
      replans: [], events: [], dropped: [], erased: [], moving: [], trace: [], outcome: null,
      frames: 0, drawn: 0, drawnTimes: [], fps: 0, started_wall: performance.now(), newFrame: false,
    };
  }
  S.startDrive = function () {
    if (S.ws) S.ws.close();
    S.drive = newDrive(); resetKnown(S.map);
    $("replans").innerHTML = "";
    const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws/drive`);
    S.ws = ws;
    ws.onopen = () => ws.send(JSON.stringify({
      type: "start", ...query(), method: $("method").value, replanner: $("replanner").value,
      speedup: Number($("speedup").value),
    }));
    ws.onmessage = (ev) => {
      const msg = JSON.parse(ev.data);
      for (const m of msg.messages || [msg]) onDriveMessage(m);
      if (S.drive && S.drive.newFrame) draw();  // a new pose: draw it now, not a frame later
    };
    ws.onclose = () => { if (S.drive) S.drive.running = false; driveButtons(); };
    driveButtons(true);
    status("driving…");
  };
  function send(msg) { if (S.ws && S.ws.readyState === 1) S.ws.send(JSON.stringify(msg)); }
  S.send = send;
  function onDriveMessage(m) {
    const d = S.drive; if (!d) return;
    switch (m.type) {
      case "frame":
        d.pose = m.pose; d.v = m.v; d.t = m.t; d.cte = m.cte; d.replanning = m.replanning;
        d.paused = m.paused; d.moving = m.moving || [];
        for (const s of m.trace) d.trace.push(s);
        d.frames += m.trace.length; d.newFrame = true; break;
      case "path":
        d.path = m.xy; d.paths.push({ t: m.t, xy: m.xy, initial: m.initial, wall_ms: performance.now() });
        break;
      case "replan": {
        d.replans.push({ ...m, wall_ms: performance.now() });
        const li = document.createElement("li");
        li.textContent = `t=${fmt(m.t, 1)} s ${m.reason}: ${m.replanner} ${m.method} ${m.status}, ${fmt(m.elapsed_ms, 1)} ms${m.fallback ? ` (fallback ${m.fallback})` : ""}${m.adopted ? "" : ` — ${m.failure_kind}`}`;
        if (!m.adopted) li.className = "failed";
        $("replans").appendChild(li); li.scrollIntoView({ block: "nearest" });
        break;
      }
      case "cells": {
        const g = known.getContext("2d");
        for (let i = 0; i < m.ix.length; i++) {
          const x = m.ix[i], y = S.map.ny - 1 - m.iy[i];
          if (m.lethal[i]) { g.fillStyle = "rgba(214,40,40,0.85)"; g.fillRect(x, y, 1, 1); }
          else g.clearRect(x, y, 1, 1);
        }
        break;
      }
      case "state": d.paused = m.paused; driveButtons(); break;
      case "dropped": d.dropped.push({ ...m, wall_ms: performance.now() }); break;
      case "erased": d.erased.push(m); d.dropped = d.dropped.filter((o) => JSON.stringify(o.outline) !== JSON.stringify(m.outline)); break;
      case "event": d.events.push(m); if (m.kind === "goal-moved") S.goal = m.goal; break;
      case "error": status(m.message, true); break;
      case "end":
        d.running = false; d.outcome = m.outcome;
        status(`drive ${m.outcome}${m.reason ? ": " + m.reason : ""}${m.summary ? " — " + m.summary : ""}`, m.outcome !== "reached" && m.outcome !== "stopped");
        driveButtons(); break;
      default: break;
    }
    needDraw = true;
  }
  function driveButtons(on) {
    const running = on || (S.drive && S.drive.running);
    $("drive-pause").disabled = !running; $("drive-step").disabled = !running; $("drive-stop").disabled = !running;
    $("drive-pause").textContent = S.drive && S.drive.paused ? "Resume" : "Pause";
  }

  // ------------------------------------------------------------------ drawing
  function poly(pts, close) {
    ctx.beginPath();
    pts.forEach(([x, y], i) => { const [px, py] = toCanvas(x, y); if (i) ctx.lineTo(px, py); else ctx.moveTo(px, py); });
    if (close) ctx.closePath();
  }
  function marker(p, color, label) {
    const [x, y] = toCanvas(p[0], p[1]);
    ctx.beginPath(); ctx.arc(x, y, 7, 0, 2 * Math.PI);
    ctx.fillStyle = color; ctx.fill(); ctx.lineWidth = 2; ctx.strokeStyle = "#fff"; ctx.stroke();
    ctx.fillStyle = "#111"; ctx.font = "bold 11px sans-serif"; ctx.fillText(label, x + 9, y - 8);
  }
  function vehicle(pose) {
    const v = S.map.vehicle, sn = S.map.sensor;
    const [x, y, yaw] = pose, c = Math.cos(yaw), s = Math.sin(yaw);
    const at = (a, b) => [x + a * c - b * s, y + a * s + b * c];
    // sensor cone
    const [sx, sy] = at(sn.mount_offset_m, 0);
    const half = (sn.fov_deg * Math.PI / 180) / 2, cone = [[sx, sy]];
    for (let i = 0; i <= 24; i++) { const a = yaw - half + 2 * half * i / 24; cone.push([sx + sn.range_m * Math.cos(a), sy + sn.range_m * Math.sin(a)]); }
    poly(cone, true); ctx.fillStyle = "rgba(255,214,10,0.18)"; ctx.fill();
    ctx.strokeStyle = "rgba(200,160,0,0.6)"; ctx.lineWidth = 1; ctx.stroke();
    // footprint: the rear axle is the pose
    const r = v.rear_overhang_m, f = v.length_m - r, w = v.width_m / 2;
    poly([at(-r, -w), at(f, -w), at(f, w), at(-r, w)], true);
    ctx.fillStyle = "#ffd60a"; ctx.fill(); ctx.strokeStyle = "#111"; ctx.lineWidth = 1.5; ctx.stroke();
  }
  function draw() {
    needDraw = false;
    ctx.fillStyle = "#ccc"; ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (!S.map) return;
    const m = S.map, w = m.nx * m.resolution_m * view.s, h = m.ny * m.resolution_m * view.s;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(bg, view.ox, view.oy, w, h);
    ctx.drawImage(known, view.ox, view.oy, w, h);
    ctx.lineWidth = 1;
    for (const o of m.obstacles) { poly(o.outline, true); ctx.strokeStyle = "rgba(0,0,0,0.55)"; ctx.stroke(); }
    ctx.setLineDash([4, 3]);
    const gone = new Set((S.drive ? S.drive.erased : []).map((o) => JSON.stringify(o.outline)));
    for (const o of m.hidden_obstacles) {
      if (gone.has(JSON.stringify(o.outline))) continue;
      poly(o.outline, true); ctx.strokeStyle = "#a61e4d"; ctx.stroke();
    }
    ctx.setLineDash([]);
    const d = S.drive;
    if (!d || !d.path) {
      for (const p of Object.values(S.plans)) {
        if (!p.xy) continue;
        poly(p.xy); ctx.strokeStyle = p.color; ctx.lineWidth = 2.5; ctx.stroke();
      }
    }
    if (d) {
      ctx.lineWidth = 1;
      for (const p of d.paths.slice(0, -1)) { poly(p.xy); ctx.strokeStyle = "rgba(80,80,80,0.35)"; ctx.stroke(); }
      if (d.path) { poly(d.path); ctx.strokeStyle = "#1769aa"; ctx.lineWidth = 2.5; ctx.stroke(); }
      const tr = d.trace;
      for (const o of d.dropped) { poly(o.outline, true); ctx.fillStyle = "rgba(201,42,42,0.55)"; ctx.fill(); }
      for (const o of d.moving) { poly(o, true); ctx.fillStyle = "rgba(134,46,156,0.7)"; ctx.fill(); }
      if (d.pose) vehicle(d.pose);
      if (d.newFrame) {
        d.newFrame = false; d.drawn += 1;
        const now = performance.now(); d.drawnTimes.push(now);
        while (d.drawnTimes.length && d.drawnTimes[0] < now - 2000) d.drawnTimes.shift();
        const span = d.drawnTimes.length > 1 ? (now - d.drawnTimes[0]) / 1000 : 0;
        d.fps = span > 0.5 ? (d.drawnTimes.length - 1) / span : 0;
        $("drive-readout").textContent = `t ${fmt(d.t, 1)} s, ${fmt(d.v, 2)} m/s, cross-track ${fmt(d.cte, 2)} m, ${d.replans.length} re-plans${d.replanning ? " (re-planning…)" : ""}, ${fmt(d.fps, 0)} fps`;
        plot($("plot-speed"), tr, 1); plot($("plot-cte"), tr, 2);
      }
    }
    marker(S.start, "#1769aa", "start");
    marker(S.goal, "#b8282e", "goal");
  }
  function plot(c, trace, k) {
    const g = c.getContext("2d"), W = c.width, H = c.height;
    g.clearRect(0, 0, W, H);
    if (trace.length < 2) return;
    const t1 = trace[trace.length - 1][0], t0 = Math.max(trace[0][0], t1 - 120);
    let lo = 0, hi = 0.1;
    for (const s of trace) if (s[0] >= t0 && s[k] !== null) { lo = Math.min(lo, s[k]); hi = Math.max(hi, s[k]); }
    g.strokeStyle = "#bbb"; g.beginPath(); const zy = H - 4 - (0 - lo) / (hi - lo) * (H - 8); g.moveTo(0, zy); g.lineTo(W, zy); g.stroke();
    g.strokeStyle = k === 1 ? "#1769aa" : "#d9480f"; g.lineWidth = 1.5; g.beginPath();
    let first = true;
    for (const s of trace) {
      if (s[0] < t0 || s[k] === null) continue;
      const x = (s[0] - t0) / Math.max(t1 - t0, 1e-6) * (W - 4) + 2, y = H - 4 - (s[k] - lo) / (hi - lo) * (H - 8);
      if (first) { g.moveTo(x, y); first = false; } else g.lineTo(x, y);
    }
    g.stroke();
    g.fillStyle = "#444"; g.font = "10px sans-serif"; g.fillText(`${fmt(hi, 2)}`, 2, 10); g.fillText(`${fmt(lo, 2)}`, 2, H - 2);
  }
  function loop() { if (needDraw) draw(); requestAnimationFrame(loop); }

  // ------------------------------------------------------------------ input
  canvas.addEventListener("mousedown", (ev) => {
    if (!S.map) return;
    const [px, py] = eventCanvas(ev);
    for (const which of ["goal", "start"]) {
      const [mx, my] = toCanvas(S[which][0], S[which][1]);
      if (Math.hypot(px - mx, py - my) <= 12) {
        if (which === "start" && S.drive && S.drive.running) return;  // the vehicle is the start
        dragging = which; return;
      }
    }
    if (S.drive && S.drive.running) {
      const [x, y] = toWorld(px, py);
      const tool = document.querySelector("input[name=tool]:checked").value;
      if (tool === "drop") send({ type: "drop", shape: $("shape").value, x, y, size: Number($("size").value) });
      else send({ type: "erase", x, y });
    }
  });
  canvas.addEventListener("mousemove", (ev) => {
    if (!dragging) return;
    const [px, py] = eventCanvas(ev);
    S[dragging] = toWorld(px, py); endpoints(); needDraw = true;
  });
  window.addEventListener("mouseup", () => {
    if (!dragging) return;
    const which = dragging; dragging = null;
    if (which === "goal" && S.drive && S.drive.running) send({ type: "goal", x: S.goal[0], y: S.goal[1] });
  });
  $("plan").onclick = () => S.plan();
  $("compare").onclick = () => S.compareMethods();
  $("method").onchange = methodChanged;
  $("scenario").onchange = () => loadMap($("scenario").value).catch((e) => status(e.message, true));
  $("drive-start").onclick = () => S.startDrive();
  $("drive-stop").onclick = () => send({ type: "stop" });
  $("drive-step").onclick = () => send({ type: "step" });
  $("drive-pause").onclick = () => {
    if (!S.drive) return;
    send({ type: S.drive.paused ? "resume" : "pause" });
    S.drive.paused = !S.drive.paused; driveButtons();
  };
  $("speedup").onchange = () => send({ type: "speed", speedup: Number($("speedup").value) });
  $("upload").onchange = async () => {
    const f = $("upload").files[0]; if (!f) return;
    try {
      const r = await fetch(`/api/maps?filename=${encodeURIComponent(f.name)}`, { method: "POST", body: f, headers: { "content-type": "application/octet-stream" } });
      const data = await r.json();
      if (!r.ok) throw new Error(data.error);
      await listScenarios(data.name);
    } catch (e) { status(e.message, true); }
  };

  async function listScenarios(select) {
    const sc = await api("/api/scenarios");
    const sel = $("scenario"); sel.innerHTML = "";
    for (const s of sc.scenarios) { const op = document.createElement("option"); op.textContent = s.name; sel.appendChild(op); }
    sel.value = select || sc.default;
    await loadMap(sel.value);
  }
  async function init() {
    S.methods = await api("/api/methods");
    const sel = $("method"), cmp = $("compare-methods");
    for (const m of S.methods) {
      const op = document.createElement("option"); op.textContent = m.name; sel.appendChild(op);
      const lab = document.createElement("label");
      lab.innerHTML = `<input type="checkbox" value="${m.name}" ${["astar", "theta-star", "hybrid-astar"].includes(m.name) ? "checked" : ""}> ${m.name}`;
      cmp.appendChild(lab);
    }
    await listScenarios();
    await openRpc();
    S.ready = true;
    requestAnimationFrame(loop);
  }
  init().catch((e) => status(e.message, true));
})();
