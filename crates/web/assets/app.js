// teachbots teaching page: one WebSocket, a canvas drawn at the display's frame rate, and a
// remote control (keys and touch buttons: hold to act, release to let go).
"use strict";
(() => {
  const SPEEDS = [0.25, 0.5, 1, 2, 4];
  const ACTIONS = ["right", "left", "forward", "stop"];
  const ARROWS = ["▶", "◀", "▲", "■"];
  const KEYS = { ArrowRight: "right", ArrowLeft: "left", ArrowUp: "forward", ArrowDown: "stop", " ": "stop", Spacebar: "stop" };
  const $ = (id) => document.getElementById(id);

  const S = { // everything the page knows (also read by the browser tests as window.__teach)
    ws: null, role: null, welcome: null, frame: null, prev: null, prevAt: 0, lastAt: 0,
    trails: [], rewards: [], held: null, keys: [], frames: 0, errors: [], busy: false, dirty: true,
    pressAt: null, pressWant: null, lat: [], // key down → first frame with the button held, ms
  };
  window.__teach = S;

  function send(m) { if (S.ws && S.ws.readyState === 1) S.ws.send(JSON.stringify(m)); }

  function connect() {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const ws = new WebSocket(`${proto}//${location.host}/ws${location.search}`);
    S.ws = ws;
    ws.onopen = () => send({ type: "hello", role: "control" });
    ws.onmessage = (ev) => { try { onMessage(JSON.parse(ev.data)); } catch (e) { console.error(e); } };
    ws.onclose = () => { S.role = null; banner("disconnected from the server — reconnecting…"); setTimeout(connect, 1000); };
  }

  function banner(text) { const b = $("banner"); b.hidden = !text; b.textContent = text || ""; }

  function onMessage(m) {
    switch (m.type) {
      case "welcome":
        S.welcome = m; S.role = m.role || S.role; // a reset's welcome is broadcast without a role
        S.trails = m.robots.map((r) => r.trail.slice()); S.trailsReset = true;
        S.rewards = m.rewards.slice();
        if (m.role === "control") S.busy = false;
        buildTable(); setRole(); S.dirty = true;
        break;
      case "frame": onFrame(m); break;
      case "reset": S.trails = []; S.rewards = [[0, 0]]; S.trailsReset = true; break;
      case "saved": $("saved").textContent = "saved: " + m.path; break;
      case "error":
        S.errors.push(m);
        if (m.code === "controller-busy") { S.busy = true; banner("Another tab is teaching: this one watches. (Take control when it is closed.)"); }
        else if (m.code === "not-controller") banner("This tab only watches: " + m.message);
        else console.warn("server:", m.code, m.message);
        break;
    }
  }

  function onFrame(f) {
    S.prev = S.frame; S.prevAt = S.lastAt; S.frame = f; S.lastAt = performance.now(); S.frames++;
    if (S.pressAt != null && f.held === S.pressWant) {
      S.lat.push(+(S.lastAt - S.pressAt).toFixed(1)); if (S.lat.length > 200) S.lat.shift(); S.pressAt = null;
    }
    if (S.trails.length === f.robots.length) {
      f.robots.forEach((p, i) => {
        const t = S.trails[i], last = t[t.length - 1];
        if (!last || Math.hypot(p[0] - last[0], p[1] - last[1]) >= 0.5) t.push([p[0], p[1]]);
        if (t.length > 20000) { t.splice(0, t.length - 10000); S.trailsReset = true; }
      });
    }
    if (f.t % 1000 < (S.welcome ? S.welcome.step_ms : 32)) {
      const last = S.rewards[S.rewards.length - 1];
      if (!last || last[0] < f.t / 1000) S.rewards.push([f.t / 1000, f.cum_reward]);
    }
    S.dirty = true;
  }

  // ---- the remote -------------------------------------------------------------------------
  function press(action) {
    if (S.role !== "control") return;
    S.held = action; send({ type: "press", action }); showHeld();
    S.pressAt = performance.now(); S.pressWant = action == null ? null : ACTIONS.indexOf(action);
  }
  function showHeld() {
    document.querySelectorAll(".btn").forEach((b) => b.classList.toggle("held", b.dataset.action === S.held));
  }
  addEventListener("keydown", (e) => {
    const a = KEYS[e.key];
    if (!a || e.target.tagName === "INPUT") return;
    e.preventDefault();
    if (e.repeat) return;
    S.keys = S.keys.filter((k) => k !== e.key); S.keys.push(e.key);
    press(a);
  });
  addEventListener("keyup", (e) => {
    const a = KEYS[e.key];
    if (!a) return;
    e.preventDefault();
    S.keys = S.keys.filter((k) => k !== e.key);
    press(S.keys.length ? KEYS[S.keys[S.keys.length - 1]] : null);
  });
  addEventListener("blur", () => { S.keys = []; if (S.held) press(null); });
  document.querySelectorAll(".btn").forEach((b) => {
    const down = (e) => { e.preventDefault(); b.setPointerCapture && b.setPointerCapture(e.pointerId); press(b.dataset.action); };
    const up = (e) => { e.preventDefault(); if (S.held === b.dataset.action) press(null); };
    b.addEventListener("pointerdown", down);
    b.addEventListener("pointerup", up);
    b.addEventListener("pointercancel", up);
    b.addEventListener("lostpointercapture", up);
    b.addEventListener("contextmenu", (e) => e.preventDefault());
  });

  // ---- the other controls -----------------------------------------------------------------
  $("mode-learn").onclick = () => send({ type: "mode", learn: true });
  $("mode-test").onclick = () => { press(null); send({ type: "mode", learn: false }); };
  $("pause").onclick = () => send({ type: "pause", paused: !(S.frame && S.frame.paused) });
  $("reset").onclick = () => { if (confirm("Start the teaching over? The table learned so far is discarded (the log keeps it).")) send({ type: "reset" }); };
  $("save").onclick = () => send({ type: "save" });
  $("take").onclick = () => send({ type: "hello", role: "control" });
  $("speed").oninput = (e) => { const v = SPEEDS[+e.target.value]; $("speed-out").textContent = v + "×"; send({ type: "speed", value: v }); };
  $("download").href = "table.json" + location.search;

  function setRole() {
    const r = $("role"), c = S.role === "control";
    r.textContent = c ? "you are teaching" : "watching";
    r.className = "role " + (c ? "control" : "watch");
    document.querySelectorAll(".btn, .controls button, .controls input").forEach((el) => { el.disabled = !c; });
    $("take").hidden = c;
    if (c) banner("");
  }

  // ---- panels (updated once per animation frame) ------------------------------------------
  function buildTable() {
    const tb = document.querySelector("#q tbody"); tb.innerHTML = "";
    S.welcome.states.forEach((s, i) => {
      const tr = document.createElement("tr"); tr.id = "q" + i;
      tr.innerHTML = `<td class="label"><span class="unmet">○</span>${s.label}</td>` +
        ACTIONS.map((_, a) => `<td data-a="${a}"></td>`).join("") + `<td class="mark"></td>`;
      tb.appendChild(tr);
    });
  }

  function heat(v, top) { // 0..top → dark blue … orange (top: the table's largest value, at least 20)
    const x = Math.max(0, Math.min(1, v / top));
    const h = 220 - 190 * x, l = 16 + 38 * x;
    return `hsl(${h} 70% ${l}%)`;
  }

  function panels() {
    const f = S.frame, w = S.welcome;
    if (!f || !w) return;
    document.querySelectorAll("#lights .led").forEach((el) => el.classList.toggle("on", (f.lights & +el.dataset.bit) !== 0));
    $("state").textContent = f.state == null ? "no target" : w.states[f.state].label;
    $("action").textContent = f.action == null ? "—" : ACTIONS[f.action] + (f.advised ? " (yours)" : "");
    $("reward").textContent = f.reward == null ? "—" : (f.reward > 0 ? "+" : "") + f.reward;
    const top = Math.max(20, ...f.table.map((r) => Math.max(...r)));
    f.table.forEach((row, s) => {
      const tr = $("q" + s); if (!tr) return;
      let g = 0; row.forEach((v, a) => { if (v > row[g]) g = a; });
      row.forEach((v, a) => {
        const td = tr.children[a + 1];
        td.textContent = v; td.style.background = heat(v, top); td.classList.toggle("greedy", a === g);
      });
      const ok = g === w.states[s].expert;
      const m = tr.lastElementChild; m.textContent = ok ? "✓" : "✗ " + ARROWS[w.states[s].expert]; m.className = "mark " + (ok ? "ok" : "bad");
      tr.children[0].firstChild.className = f.met[s] ? "met" : "unmet";
      tr.children[0].firstChild.textContent = f.met[s] ? "●" : "○";
      tr.classList.toggle("now", f.state === s);
    });
    const met = f.met.filter(Boolean).length;
    const mmss = (ms) => { const s = Math.floor(ms / 1000); return `${Math.floor(s / 60)}:${String(s % 60).padStart(2, "0")}`; };
    $("status").innerHTML = `time taught <b>${mmss(f.taught_ms)}</b> · states met <b>${met}/9</b> · like the expert <b>${f.like_expert}/9</b> · follow criterion ` +
      (f.criterion ? `<span class="ok">reached${f.criterion_ms != null ? " at " + mmss(f.criterion_ms) : ""}</span>` : `<span class="no">not yet</span>`) +
      ` · ${f.learn ? "learning" : "test"} mode${f.paused ? " · <b>paused</b>" : ""}`;
    $("mode-learn").classList.toggle("on", f.learn); $("mode-test").classList.toggle("on", !f.learn);
    $("pause").textContent = f.paused ? "go on" : "pause";
    const si = SPEEDS.indexOf(f.speed); if (si >= 0 && document.activeElement !== $("speed")) { $("speed").value = si; $("speed-out").textContent = f.speed + "×"; }
    if (S.role !== "control") // a watching tab shows the button the teacher holds
      document.querySelectorAll(".btn").forEach((b) => b.classList.toggle("held", f.held != null && ACTIONS[f.held] === b.dataset.action));
    const l = f.latency_us;
    $("foot").textContent = `sim ${(f.t / 1000).toFixed(1)} s · key → brain latency: last ${(l.last / 1000).toFixed(1)} ms, mean ${(l.mean / 1000).toFixed(1)} ms, max ${(l.max / 1000).toFixed(1)} ms over ${l.n} presses` +
      (f.controlled ? "" : " · no tab is teaching");
  }

  // ---- drawing ----------------------------------------------------------------------------
  const cv = $("arena"), g = cv.getContext("2d");
  // Keep the canvas sharp, the arena's aspect ratio, and the whole arena on the screen: as wide
  // as its card, but no taller than the window leaves below the card's top (at the page's top),
  // less what the card shows under it (the legend) and, when the lights and the remote are
  // stacked under the arena (a narrow window, a phone), less them too.
  const side = document.querySelector(".side"), remote = document.querySelector(".remote");
  function fit() {
    if (!S.welcome) return;
    const b = S.welcome.world.bounds, ar = (b[2] - b[0]) / (b[3] - b[1]);
    const stage = cv.parentElement, card = stage.parentElement;
    const sr = stage.getBoundingClientRect(), cr = card.getBoundingClientRect();
    const under = cr.bottom - sr.bottom; // the legend and the card's padding
    const stacked = side.getBoundingClientRect().top >= cr.bottom - 1;
    const below = stacked ? remote.getBoundingClientRect().bottom - cr.bottom : 0;
    const top = sr.top + scrollY;
    const availH = Math.max(120, innerHeight - top - under - below - 8);
    const wcss = Math.max(60, Math.floor(Math.min(stage.clientWidth || 900, availH * ar)));
    const hcss = Math.floor(wcss / ar), dpr = devicePixelRatio || 1;
    if (cv.style.width !== wcss + "px") { cv.style.width = wcss + "px"; cv.style.height = hcss + "px"; }
    const W = Math.round(wcss * dpr), H = Math.round(hcss * dpr);
    if (cv.width !== W || cv.height !== H) { cv.width = W; cv.height = H; }
  }

  // The walls, the floor grid and the pens live on a layer of their own: drawn once, then each
  // new pen point adds one segment, so a frame costs the same after an hour as after a second.
  const layer = document.createElement("canvas"), lg = layer.getContext("2d");
  let layerKey = "", drawnTo = [];
  function toWorld(c) {
    const b = S.welcome.world.bounds, k = cv.width / (b[2] - b[0]);
    c.setTransform(k, 0, 0, -k, -b[0] * k, b[3] * k); // world cm, y up
  }
  function penStyle(i) {
    lg.strokeStyle = S.welcome.robots[i].kind === "chaser" ? "rgba(255,138,61,.6)" : "rgba(77,163,255,.6)";
    lg.lineWidth = 0.5; lg.lineJoin = "round"; lg.lineCap = "round";
  }
  function redrawLayer() {
    const w = S.welcome, b = w.world.bounds;
    layer.width = cv.width; layer.height = cv.height;
    lg.setTransform(1, 0, 0, 1, 0, 0);
    lg.fillStyle = "#101723"; lg.fillRect(0, 0, layer.width, layer.height);
    toWorld(lg);
    lg.lineWidth = 0.15; lg.strokeStyle = "#1b2536";
    for (let x = Math.ceil(b[0] / 10) * 10; x <= b[2]; x += 10) { lg.beginPath(); lg.moveTo(x, b[1]); lg.lineTo(x, b[3]); lg.stroke(); }
    for (let y = Math.ceil(b[1] / 10) * 10; y <= b[3]; y += 10) { lg.beginPath(); lg.moveTo(b[0], y); lg.lineTo(b[2], y); lg.stroke(); }
    lg.strokeStyle = "#c8d2e6"; lg.lineWidth = 1.0; lg.lineCap = "round"; lg.fillStyle = "#3a4660";
    for (const s of w.statics) {
      if (s.seg) { lg.beginPath(); lg.moveTo(s.seg[0], s.seg[1]); lg.lineTo(s.seg[2], s.seg[3]); lg.stroke(); }
      else if (s.circle) { lg.beginPath(); lg.arc(s.circle[0], s.circle[1], s.circle[2], 0, 2 * Math.PI); lg.fill(); lg.stroke(); }
    }
    drawnTo = S.trails.map(() => 0);
    S.trailsReset = false;
  }
  const PEN_JUMP_CM = 15; // farther than any robot drives between two frames
  function extendPens() {
    S.trails.forEach((t, i) => {
      const from = Math.max(0, (drawnTo[i] || 0) - 1);
      if (t.length - from < 2) { drawnTo[i] = t.length; return; }
      penStyle(i); lg.beginPath(); lg.moveTo(t[from][0], t[from][1]);
      // A jump (the training target set down elsewhere, or dragged) lifts the pen.
      for (let j = from + 1; j < t.length; j++) {
        const jump = Math.hypot(t[j][0] - t[j - 1][0], t[j][1] - t[j - 1][1]) > PEN_JUMP_CM;
        if (jump) lg.moveTo(t[j][0], t[j][1]); else lg.lineTo(t[j][0], t[j][1]);
      }
      lg.stroke(); drawnTo[i] = t.length;
    });
  }

  function draw(now) {
    const w = S.welcome, f = S.frame;
    fit();
    g.setTransform(1, 0, 0, 1, 0, 0);
    if (!w) { g.fillStyle = "#101723"; g.fillRect(0, 0, cv.width, cv.height); return; }
    const key = cv.width + "x" + cv.height + ":" + w.t0;
    if (key !== layerKey || S.trailsReset) { layerKey = key; redrawLayer(); }
    extendPens();
    g.drawImage(layer, 0, 0);
    toWorld(g);
    if (!f) return;
    // robots, interpolated between the last two frames
    const span = S.lastAt - S.prevAt, a = S.prev && span > 0 ? Math.min(1, (now - S.lastAt) / span) : 1;
    f.robots.forEach((p, i) => {
      let [x, y, h] = p;
      if (S.prev && S.prev.robots[i] && a < 1 && !f.paused) {
        const q = S.prev.robots[i]; let dh = h - q[2];
        if (dh > Math.PI) dh -= 2 * Math.PI; if (dh < -Math.PI) dh += 2 * Math.PI;
        x = q[0] + (x - q[0]) * a; y = q[1] + (y - q[1]) * a; h = q[2] + dh * a;
      }
      const r = w.radius, chaser = w.robots[i].kind === "chaser";
      g.save(); g.translate(x, y); g.rotate(h);
      g.fillStyle = chaser ? "#ff8a3d" : "#4da3ff"; g.strokeStyle = "#0b0f18"; g.lineWidth = 0.4;
      g.beginPath(); g.arc(0, 0, r, 0, 2 * Math.PI); g.fill(); g.stroke();
      g.fillStyle = "#0b0f18"; g.beginPath(); g.moveTo(r * 0.95, 0); g.lineTo(r * 0.15, r * 0.5); g.lineTo(r * 0.15, -r * 0.5); g.closePath(); g.fill();
      if (chaser) { // the small light system on the robot: left, right (sides), far (front), close (back)
        const on = (bit) => (f.lights & bit) !== 0, led = (lx, ly, bit, col) => {
          g.fillStyle = on(bit) ? col : "#2a2f3a"; g.beginPath(); g.arc(lx, ly, 0.7, 0, 2 * Math.PI); g.fill();
        };
        led(-r * 0.35, r * 0.55, 2, "#ffcc4d"); led(-r * 0.35, -r * 0.55, 4, "#ffcc4d");
        led(-r * 0.05, 0, 16, "#ff5d5d"); led(-r * 0.65, 0, 8, "#ff5d5d");
        led(-r * 0.35, 0, 1, "#3ddc84");
      }
      g.restore();
    });
  }

  function graph() {
    const c = $("graph"), x = c.getContext("2d"), pts = S.rewards;
    const W = c.width, H = c.height, L = 48, B = 24, T = 10, R = 10;
    x.clearRect(0, 0, W, H);
    x.fillStyle = "#8b97ad"; x.font = "14px system-ui, sans-serif";
    if (!pts.length) return;
    const tmax = Math.max(10, pts[pts.length - 1][0]);
    let lo = 0, hi = 1; for (const p of pts) { lo = Math.min(lo, p[1]); hi = Math.max(hi, p[1]); }
    const sx = (t) => L + (t / tmax) * (W - L - R), sy = (v) => H - B - ((v - lo) / (hi - lo)) * (H - B - T);
    x.strokeStyle = "#2a3548"; x.lineWidth = 1;
    x.beginPath(); x.moveTo(L, sy(0)); x.lineTo(W - R, sy(0)); x.stroke();
    x.beginPath(); x.moveTo(L, T); x.lineTo(L, H - B); x.stroke();
    x.fillText(String(hi), 4, T + 8); x.fillText(String(lo), 4, H - B); x.fillText("0 s", L, H - 6);
    x.fillText(`${Math.round(tmax)} s`, W - R - 44, H - 6);
    x.strokeStyle = "#3ddc84"; x.lineWidth = 2; x.beginPath();
    pts.forEach((p, i) => (i ? x.lineTo(sx(p[0]), sy(p[1])) : x.moveTo(sx(p[0]), sy(p[1]))));
    x.stroke();
  }

  let lastPanel = 0;
  function loop(now) {
    draw(now);
    if (S.dirty && now - lastPanel > 30) { panels(); graph(); S.dirty = false; lastPanel = now; }
    requestAnimationFrame(loop);
  }
  requestAnimationFrame(loop);
  connect();
})();
