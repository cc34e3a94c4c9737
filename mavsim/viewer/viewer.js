// mavsim flight viewer: draws one replication exported by mavsim.viewer.export.
// Plain browser JavaScript, no library: a 2D canvas, the data inline in the page.
"use strict";
(function () {
  // a sweep page embeds several flights and picks one by the address: #flight=K
  const pick = new URLSearchParams(location.hash.slice(1)).get("flight");
  const source = (pick !== null && document.getElementById("flight-data-" + pick)) ||
    document.getElementById("flight-data");
  const D = JSON.parse(source.textContent);
  const M = D.meta;
  const m = M.swarm_size;
  const $ = (id) => document.getElementById(id);
  const canvas = $("map");
  const ctx = canvas.getContext("2d");
  const SPEEDS = [0.25, 0.5, 1, 2, 4, 8, 16, 32, 64];
  const MARKER_PX = 7; // radius of a MAV marker
  const EVENT_STYLE = {
    split: { colour: "#6a3d9a", label: "split" },
    wrong: { colour: "#d55e00", label: "wrong decision" },
    lost: { colour: "#555555", label: "MAVs lost" },
    failed: { colour: "#555555", label: "MAVs failed" },
    arrived: { colour: "#009e73", label: "arrived" },
  };
  EVENT_STYLE.wrong_landmark = EVENT_STYLE.wrong;

  // ---------------------------------------------------------------- data, by time
  const groupById = new Map(D.groups.map((g) => [g.id, g]));
  const colour = (gid) => (groupById.get(gid) || { colour: "#000" }).colour;
  const tracks = D.tracks.map((flat) => {
    const n = flat.length / 4;
    const k = { t: new Float64Array(n), x: new Float64Array(n), y: new Float64Array(n),
      g: new Int32Array(n) };
    for (let i = 0; i < n; i++) {
      k.t[i] = flat[4 * i]; k.x[i] = flat[4 * i + 1];
      k.y[i] = flat[4 * i + 2]; k.g[i] = flat[4 * i + 3];
    }
    return k;
  });
  // per MAV: how and when its flight ended (null: still flying at the end)
  const ends = D.ends.map((e) => (e ? { t: e[0], kind: e[1] } : null));
  const decisions = D.decisions;
  const decT = decisions.map((d) => d.t);
  const duration = Math.max(M.duration_s, 1e-6);

  // upper bound: first index with a[i] > v
  function upper(a, v) {
    let lo = 0, hi = a.length;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (a[mid] <= v) lo = mid + 1; else hi = mid; }
    return lo;
  }
  function mavAt(j, t) {
    const k = tracks[j];
    const i = upper(k.t, t);
    if (i === 0) return { x: k.x[0], y: k.y[0], g: k.g[0] };
    if (i >= k.t.length) { const l = k.t.length - 1; return { x: k.x[l], y: k.y[l], g: k.g[l] }; }
    const t0 = k.t[i - 1], t1 = k.t[i];
    const f = t1 > t0 ? (t - t0) / (t1 - t0) : 1;
    return { x: k.x[i - 1] + f * (k.x[i] - k.x[i - 1]), y: k.y[i - 1] + f * (k.y[i] - k.y[i - 1]),
      g: k.g[i - 1] };
  }
  function endKind(j, t) {
    const e = ends[j];
    return e && t >= e.t ? e.kind : "active";
  }
  function energyAt(t) {
    const per = new Float64Array(m);
    let swarm = 0;
    for (const [t0, t1, j, mav] of D.energy) {
      const f = t >= t1 ? 1 : t <= t0 ? 0 : (t - t0) / Math.max(t1 - t0, 1e-12);
      const e = f * j;
      swarm += e;
      if (mav >= 0) per[mav] += e; else for (let i = 0; i < m; i++) per[i] += e / m;
    }
    return { swarm, per };
  }
  function state(t) {
    const mavs = [];
    for (let j = 0; j < m; j++) mavs.push({ ...mavAt(j, t), kind: endKind(j, t) });
    const counts = { active: 0, arrived: 0, lost: 0, wrong: 0 };
    for (const v of mavs) {
      if (v.kind === "active") counts.active++;
      else if (v.kind === "arrived") counts.arrived++;
      else if (v.kind === "lost" || v.kind === "failed") counts.lost++;
      else counts.wrong++;
    }
    const nDec = upper(decT, t);
    let wrong = 0;
    for (let i = 0; i < nDec; i++) if (!decisions[i].correct) wrong++;
    let splits = 0;
    for (const e of D.events) if (e.kind === "split" && e.t <= t) splits += e.count;
    return { t, mavs, counts, nDec, wrong, splits, energy: energyAt(t) };
  }

  // ---------------------------------------------------------------- the camera
  const nodeX = (i) => D.nodes[2 * i], nodeY = (i) => D.nodes[2 * i + 1];
  let minX = Infinity, minY = Infinity, maxX = -Infinity, maxY = -Infinity;
  for (let i = 0; i < D.nodes.length / 2; i++) {
    minX = Math.min(minX, nodeX(i)); maxX = Math.max(maxX, nodeX(i));
    minY = Math.min(minY, nodeY(i)); maxY = Math.max(maxY, nodeY(i));
  }
  const view = { cx: (minX + maxX) / 2, cy: (minY + maxY) / 2, scale: 1 }; // px per metre
  let W = 800, H = 600, dpr = 1;
  function resize() {
    const r = canvas.getBoundingClientRect();
    dpr = window.devicePixelRatio || 1;
    W = Math.max(200, r.width); H = Math.max(200, r.height);
    canvas.width = Math.round(W * dpr); canvas.height = Math.round(H * dpr);
  }
  function fitBox(x0, y0, x1, y1, pad) {
    const w = Math.max(x1 - x0, 1), h = Math.max(y1 - y0, 1);
    view.cx = (x0 + x1) / 2; view.cy = (y0 + y1) / 2;
    view.scale = Math.min((W - 2 * pad) / w, (H - 2 * pad) / h);
  }
  const sx = (x) => (x - view.cx) * view.scale + W / 2;
  const sy = (y) => H / 2 - (y - view.cy) * view.scale;
  const wx = (px) => (px - W / 2) / view.scale + view.cx;
  const wy = (py) => view.cy - (py - H / 2) / view.scale;
  // the follow camera: the active MAVs and the next waypoints in view, at least 400 m wide
  function follow(st, ease) {
    const act = st.mavs.filter((v) => v.kind === "active");
    const pts = act.length ? act : st.mavs;
    let x0 = Infinity, y0 = Infinity, x1 = -Infinity, y1 = -Infinity;
    for (const v of pts) {
      x0 = Math.min(x0, v.x); x1 = Math.max(x1, v.x); y0 = Math.min(y0, v.y); y1 = Math.max(y1, v.y);
    }
    const half = Math.max(200, (x1 - x0) / 2 + 120, (y1 - y0) / 2 + 120);
    const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
    const target = Math.min(W, H) / (2 * half);
    // while playing, ease toward the target so the camera does not jump at splits
    const a = ease;
    view.cx += a * (cx - view.cx); view.cy += a * (cy - view.cy);
    view.scale = view.scale * Math.pow(target / view.scale, a);
  }

  // ---------------------------------------------------------------- drawing
  const layer = (name) => $("layer-" + name).checked;
  const drawn = {};
  function drawStatic() {
    drawn.streets = 0; drawn.landmarks = 0; drawn.plan = 0; drawn.labels = 0;
    if (layer("streets")) {
      ctx.strokeStyle = "#c3cfdf"; ctx.lineWidth = 1.5; ctx.beginPath();
      for (let e = 0; e < D.edges.length; e += 2) {
        const a = D.edges[e], b = D.edges[e + 1];
        ctx.moveTo(sx(nodeX(a)), sy(nodeY(a))); ctx.lineTo(sx(nodeX(b)), sy(nodeY(b)));
      }
      ctx.stroke();
      drawn.streets = D.edges.length / 2;
    }
    if (layer("landmarks")) {
      ctx.fillStyle = "#8a8a8a";
      const s = view.scale > 0.5 ? 5 : 3;
      for (const i of D.landmarks.node) {
        const x = sx(nodeX(i)), y = sy(nodeY(i));
        if (x < -5 || y < -5 || x > W + 5 || y > H + 5) continue;
        ctx.fillRect(x - s / 2, y - s / 2, s, s);
        drawn.landmarks++;
      }
    }
    if (layer("plan")) {
      ctx.strokeStyle = "rgba(20,20,20,0.6)"; ctx.lineWidth = 2.5; ctx.setLineDash([8, 5]);
      ctx.beginPath();
      D.plan.forEach((i, k) => {
        const x = sx(nodeX(i)), y = sy(nodeY(i));
        if (k === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      });
      ctx.stroke(); ctx.setLineDash([]);
      ctx.fillStyle = "#222";
      for (const i of D.plan) {
        ctx.beginPath(); ctx.arc(sx(nodeX(i)), sy(nodeY(i)), 4, 0, 2 * Math.PI); ctx.fill();
      }
      const s0 = D.plan[0], t0 = D.plan[D.plan.length - 1];
      ctx.font = "bold 14px system-ui, sans-serif";
      ctx.fillText("start", sx(nodeX(s0)) + 8, sy(nodeY(s0)) - 8);
      ctx.fillText("target", sx(nodeX(t0)) + 8, sy(nodeY(t0)) - 8);
      drawn.plan = D.plan.length;
    }
    if (layer("labels") && layer("landmarks")) {
      // names where they fit: plan waypoints first, then others; a label that would
      // overlap one already drawn is skipped
      ctx.font = "12px system-ui, sans-serif"; ctx.fillStyle = "#444";
      const boxes = [];
      const free = (x, y, w) => !boxes.some((b) => x < b[0] + b[2] && b[0] < x + w && Math.abs(y - b[1]) < 14);
      const planned = new Set(D.plan);
      const order = D.landmarks.node.map((i, k) => k);
      order.sort((a, b) => planned.has(D.landmarks.node[b]) - planned.has(D.landmarks.node[a]));
      for (const k of order) {
        const i = D.landmarks.node[k];
        const x = sx(nodeX(i)) + 5, y = sy(nodeY(i)) + 13;
        if (x < 0 || y < 0 || x > W || y > H) continue;
        const name = D.landmarks.name[k];
        const w = ctx.measureText(name).width;
        if (!free(x, y, w)) continue;
        boxes.push([x, y, w]);
        ctx.fillText(name, x, y);
        drawn.labels++;
        if (boxes.length > 300) break;
      }
    }
  }
  // screen positions that keep every MAV visible: MAVs that fall within a few markers
  // of each other on screen (a group in formation, MAVs lost where it voted) are laid
  // out on hexagonal rings around their centre, flying groups first
  function markerLayout(st) {
    const near = 5 * MARKER_PX;
    const clusters = []; // greedy: a MAV joins the first cluster whose seed is near
    st.mavs.forEach((v, j) => {
      const x = sx(v.x), y = sy(v.y);
      const c = clusters.find((k) => Math.hypot(k.x - x, k.y - y) < near);
      if (c) c.members.push(j); else clusters.push({ x, y, members: [j] });
    });
    const out = new Array(m);
    const rank = (v) => (v.kind === "active" ? 0 : 1);
    for (const { members } of clusters) {
      members.sort((a, b) => rank(st.mavs[a]) - rank(st.mavs[b]) ||
        st.mavs[a].g - st.mavs[b].g || a - b);
      let cx = 0, cy = 0, spread = 0;
      for (const j of members) { cx += sx(st.mavs[j].x); cy += sy(st.mavs[j].y); }
      cx /= members.length; cy /= members.length;
      for (const j of members) {
        spread = Math.max(spread, Math.hypot(sx(st.mavs[j].x) - cx, sy(st.mavs[j].y) - cy));
      }
      if (members.length === 1 || spread >= MARKER_PX * members.length) {
        for (const j of members) out[j] = [sx(st.mavs[j].x), sy(st.mavs[j].y)];
        continue;
      }
      // ring 0 holds one marker, ring k holds 6k (a hexagonal packing)
      let ring = 0, slot = 0;
      for (const j of members) {
        const n = Math.max(1, 6 * ring), a = (2 * Math.PI * slot) / n - Math.PI / 2;
        const d = ring * 2.2 * MARKER_PX;
        out[j] = [cx + d * Math.cos(a), cy + d * Math.sin(a)];
        if (++slot >= n) { ring++; slot = 0; }
      }
    }
    return out;
  }
  function drawDynamic(st) {
    const t = st.t;
    drawn.trails = 0; drawn.radio = 0; drawn.events = 0;
    if (layer("trails")) {
      ctx.lineWidth = 3; ctx.globalAlpha = 0.55;
      const done = new Set();
      for (let j = 0; j < m; j++) {
        const k = tracks[j];
        const last = Math.min(upper(k.t, t) + 1, k.t.length); // the leg flown now too
        for (let i = 1; i < last; i++) {
          const key = k.g[i - 1] + ":" + k.t[i - 1];
          if (done.has(key) || (k.x[i] === k.x[i - 1] && k.y[i] === k.y[i - 1])) continue;
          done.add(key);
          ctx.strokeStyle = colour(k.g[i - 1]);
          ctx.beginPath(); ctx.moveTo(sx(k.x[i - 1]), sy(k.y[i - 1]));
          const p = mavAt(j, Math.min(t, k.t[i]));
          ctx.lineTo(sx(p.x), sy(p.y)); ctx.stroke();
          drawn.trails++;
        }
      }
      ctx.globalAlpha = 1;
    }
    if (layer("radio") && M.range_m) {
      ctx.lineWidth = 1; ctx.setLineDash([3, 3]);
      const seen = new Set();
      st.mavs.forEach((v) => {
        if (v.kind !== "active" || seen.has(v.g)) return;
        seen.add(v.g);
        ctx.strokeStyle = colour(v.g);
        ctx.beginPath(); ctx.arc(sx(v.x), sy(v.y), M.range_m * view.scale, 0, 2 * Math.PI);
        ctx.stroke(); drawn.radio++;
      });
      ctx.setLineDash([]);
    }
    if (layer("events")) {
      for (const e of D.events) {
        if (e.t > t) break;
        drawEventMark(e, sx(e.x), sy(e.y), t - e.t < 3);
        drawn.events++;
      }
    }
    const xy = markerLayout(st);
    drawn.mavsInView = 0;
    st.mavs.forEach((v, j) => {
      const [x, y] = xy[j];
      if (v.kind === "active" && x >= 0 && y >= 0 && x <= W && y <= H) drawn.mavsInView++;
    });
    st.mavs.forEach((v, j) => {
      const [x, y] = xy[j];
      ctx.lineWidth = 1.5; ctx.strokeStyle = "#111";
      if (v.kind === "active") {
        ctx.fillStyle = colour(v.g);
        ctx.beginPath(); ctx.arc(x, y, MARKER_PX, 0, 2 * Math.PI); ctx.fill(); ctx.stroke();
      } else if (v.kind === "arrived") {
        ctx.strokeStyle = EVENT_STYLE.arrived.colour; ctx.lineWidth = 3;
        ctx.beginPath(); ctx.arc(x, y, MARKER_PX - 1, 0, 2 * Math.PI); ctx.stroke();
      } else {
        ctx.strokeStyle = (EVENT_STYLE[v.kind] || EVENT_STYLE.lost).colour; ctx.lineWidth = 3;
        const s = MARKER_PX - 2;
        ctx.beginPath(); ctx.moveTo(x - s, y - s); ctx.lineTo(x + s, y + s);
        ctx.moveTo(x + s, y - s); ctx.lineTo(x - s, y + s); ctx.stroke();
      }
    });
  }
  function drawEventMark(e, x, y, fresh) {
    const st = EVENT_STYLE[e.kind] || EVENT_STYLE.lost;
    ctx.strokeStyle = st.colour; ctx.lineWidth = fresh ? 3 : 2;
    const r = fresh ? 16 : 11;
    ctx.beginPath();
    if (e.kind === "split") {
      ctx.moveTo(x, y - r); ctx.lineTo(x + r, y); ctx.lineTo(x, y + r); ctx.lineTo(x - r, y);
      ctx.closePath();
    } else if (e.kind === "wrong") {
      ctx.moveTo(x - r, y - r); ctx.lineTo(x + r, y + r); ctx.moveTo(x + r, y - r);
      ctx.lineTo(x - r, y + r);
    } else {
      ctx.arc(x, y, r, 0, 2 * Math.PI);
    }
    ctx.stroke();
  }

  // ---------------------------------------------------------------- the side panel
  const fmtE = (j) => (M.energy_unit === "J" ? (j / 1000).toFixed(2) + " kJ"
    : (j / 1000).toFixed(2) + " kW·m");
  const energyRows = [];
  for (let j = 0; j < m; j++) {
    const tr = document.createElement("tr");
    tr.innerHTML = "<td>MAV " + (j + 1) + "</td><td></td>";
    $("energy-mavs").appendChild(tr);
    energyRows.push(tr.lastChild);
  }
  const eventItems = D.events.map((e) => {
    const li = document.createElement("li");
    li.className = "ev-" + e.kind;
    const head = document.createElement("span");
    head.textContent = e.t.toFixed(1) + " s  " + e.text;
    li.appendChild(head);
    if (e.reason) {
      const why = document.createElement("span");
      why.className = "reason"; why.textContent = "why: " + e.reason;
      li.appendChild(why);
    }
    li.addEventListener("click", () => { pause(); seek(e.t); });
    $("events").appendChild(li);
    return li;
  });
  function text(id, v) { const el = $(id); if (el.textContent !== String(v)) el.textContent = v; }
  function panel(st) {
    text("clock", st.t.toFixed(1));
    text("clock-short", st.t.toFixed(1) + " / " + duration.toFixed(1) + " s");
    text("n-flying", st.counts.active);
    text("n-arrived", st.counts.arrived);
    text("n-lost", st.counts.lost);
    text("n-wrong-landmark", st.counts.wrong);
    text("n-decisions", st.nDec);
    text("n-wrong", st.wrong);
    text("n-splits", st.splits);
    text("energy-swarm", fmtE(st.energy.swarm));
    $("energy-swarm").dataset.joules = st.energy.swarm.toFixed(3);
    st.energy.per.forEach((e, j) => { energyRows[j].textContent = fmtE(e); });
    // groups flying now, with their sizes
    const sizes = new Map();
    for (const v of st.mavs) if (v.kind === "active") sizes.set(v.g, (sizes.get(v.g) || 0) + 1);
    const items = [...sizes.entries()].sort((a, b) => a[0] - b[0]).map(([g, n]) =>
      '<li><span class="swatch" style="background:' + colour(g) + '"></span>group ' + g +
      ": " + n + " MAV" + (n > 1 ? "s" : "") + "</li>");
    if (st.counts.arrived) items.push('<li><span class="swatch" style="border-color:#009e73;border-width:3px"></span>arrived: ' + st.counts.arrived + "</li>");
    if (st.counts.lost) items.push('<li><span class="swatch" style="background:#555"></span>lost (&#10007;): ' + st.counts.lost + "</li>");
    const html = items.join("") || "<li>none flying</li>";
    if ($("legend").innerHTML !== html) $("legend").innerHTML = html;
    voteBox(st.nDec > 0 ? decisions[st.nDec - 1] : null);
    D.events.forEach((e, i) => { eventItems[i].classList.toggle("future", e.t > st.t); });
  }
  let shownVote = null;
  function voteBox(d) {
    if (d === shownVote) return;
    shownVote = d;
    const box = $("vote");
    box.textContent = "";
    if (!d) { box.textContent = "no decision yet"; return; }
    const add = (tag, txt, cls) => {
      const el = document.createElement(tag); el.textContent = txt;
      if (cls) el.className = cls; box.appendChild(el); return el;
    };
    add("div", d.t.toFixed(1) + " s, group " + d.group + " (" + d.size + " MAVs: " +
      d.members.join(", ") + "), " + d.kind + " at " + d.where + ", segment " + (d.segment + 1));
    const tbl = document.createElement("table");
    for (const [v, n] of d.votes) {
      const tr = document.createElement("tr");
      const a = document.createElement("td"); a.textContent = v + (v === d.correct_value ? " (correct)" : "");
      const b = document.createElement("td"); b.textContent = n + " vote" + (n > 1 ? "s" : "");
      tr.append(a, b); tbl.appendChild(tr);
    }
    box.appendChild(tbl);
    const q = d.quorum;
    const need = q.of === null ? "a majority of the votes each MAV heard" : q.need + " of " + q.of;
    add("div", "quorum: " + need + " (" + q.how + ", " + q.rule + ")");
    add("div", "outcome: " + d.chosen + (d.correct ? ": correct" : ": WRONG, the correct value was " +
      d.correct_value), d.correct ? "ok" : "bad");
    for (const [where, who] of d.went) add("div", "MAV " + who.join(", ") + " \u2192 " + where);
  }

  // ---------------------------------------------------------------- time and controls
  let now = 0, playing = false, speedIx = 0, lastFrame = null;
  const slider = $("time");
  slider.max = String(duration);
  {
    // default speed: the whole flight in about 30 s
    let best = 0;
    SPEEDS.forEach((s, i) => { if (duration / s >= 20) best = i; });
    speedIx = best;
    for (const s of SPEEDS) {
      const o = document.createElement("option"); o.value = String(s); o.textContent = s + "x";
      $("speed").appendChild(o);
    }
    $("speed").selectedIndex = speedIx;
  }
  function render() {
    const st = state(now);
    if ($("follow").checked) follow(st, playing ? 0.25 : 1);
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, W, H);
    drawStatic();
    drawDynamic(st);
    panel(st);
    if (Math.abs(parseFloat(slider.value) - now) > 1e-9) slider.value = String(now);
    for (const k of Object.keys(drawn)) canvas.dataset[k] = String(drawn[k]);
    canvas.dataset.time = now.toFixed(3);
  }
  function seek(t) { now = Math.min(Math.max(t, 0), duration); render(); }
  function play() {
    if (now >= duration) now = 0;
    playing = true; $("play").textContent = "pause"; lastFrame = null;
    requestAnimationFrame(tick);
  }
  function pause() { playing = false; $("play").textContent = "play"; }
  function tick(ts) {
    if (!playing) return;
    if (lastFrame !== null) now = Math.min(duration, now + ((ts - lastFrame) / 1000) * SPEEDS[speedIx]);
    lastFrame = ts;
    render();
    if (now >= duration) { pause(); return; }
    requestAnimationFrame(tick);
  }
  function stepDecision(dir) {
    pause();
    if (!decT.length) return;
    if (dir > 0) { const i = upper(decT, now + 1e-6); if (i < decT.length) seek(decT[i]); }
    else { let i = upper(decT, now - 1e-6) - 1; if (i >= 0 && decT[i] >= now - 1e-6) i--; if (i >= 0) seek(decT[i]); else seek(0); }
  }
  function setSpeed(i) { speedIx = Math.min(Math.max(i, 0), SPEEDS.length - 1); $("speed").selectedIndex = speedIx; }
  function wholeMap() { $("follow").checked = false; fitBox(minX, minY, maxX, maxY, 20); render(); }
  $("play").addEventListener("click", () => (playing ? pause() : play()));
  $("prev").addEventListener("click", () => stepDecision(-1));
  $("next").addEventListener("click", () => stepDecision(1));
  $("speed").addEventListener("change", () => setSpeed($("speed").selectedIndex));
  slider.addEventListener("input", () => { pause(); seek(parseFloat(slider.value)); });
  $("fit").addEventListener("click", wholeMap);
  for (const el of document.querySelectorAll("#layers input")) el.addEventListener("change", render);
  document.addEventListener("keydown", (ev) => {
    if (ev.target instanceof HTMLSelectElement || ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const k = ev.key;
    if (k === " ") { playing ? pause() : play(); }
    else if (k === "ArrowRight") stepDecision(1);
    else if (k === "ArrowLeft") stepDecision(-1);
    else if (k === "+" || k === "=") setSpeed(speedIx + 1);
    else if (k === "-") setSpeed(speedIx - 1);
    else if (k === "f") { $("follow").checked = !$("follow").checked; render(); }
    else if (k === "0") wholeMap();
    else if (k === "Home") { pause(); seek(0); }
    else if (k === "End") { pause(); seek(duration); }
    else return;
    ev.preventDefault();
  });
  // pan and zoom with the mouse; either turns the follow camera off
  let drag = null;
  canvas.addEventListener("mousedown", (ev) => {
    drag = { x: ev.clientX, y: ev.clientY, cx: view.cx, cy: view.cy };
    canvas.classList.add("dragging");
  });
  window.addEventListener("mouseup", () => { drag = null; canvas.classList.remove("dragging"); });
  window.addEventListener("mousemove", (ev) => {
    if (!drag) return;
    $("follow").checked = false;
    view.cx = drag.cx - (ev.clientX - drag.x) / view.scale;
    view.cy = drag.cy + (ev.clientY - drag.y) / view.scale;
    render();
  });
  canvas.addEventListener("wheel", (ev) => {
    ev.preventDefault();
    $("follow").checked = false;
    const r = canvas.getBoundingClientRect();
    const px = ev.clientX - r.left, py = ev.clientY - r.top;
    const x = wx(px), y = wy(py);
    view.scale *= Math.exp(-ev.deltaY * 0.0015);
    view.cx = x - (px - W / 2) / view.scale; view.cy = y + (py - H / 2) / view.scale;
    render();
  }, { passive: false });
  // a tooltip names the landmark or event under the mouse
  canvas.addEventListener("mousemove", (ev) => {
    const r = canvas.getBoundingClientRect();
    const px = ev.clientX - r.left, py = ev.clientY - r.top;
    let best = null, bd = 10;
    for (const e of D.events) {
      if (e.t > now) break;
      const d = Math.hypot(sx(e.x) - px, sy(e.y) - py);
      if (d < bd) { bd = d; best = e.text + (e.reason ? " (" + e.reason + ")" : ""); }
    }
    if (!best && layer("landmarks")) {
      D.landmarks.node.forEach((i, k) => {
        const d = Math.hypot(sx(nodeX(i)) - px, sy(nodeY(i)) - py);
        if (d < bd) { bd = d; best = "landmark " + D.landmarks.name[k]; }
      });
    }
    const tip = $("tip");
    tip.hidden = !best;
    if (best) { tip.textContent = best; tip.style.left = px + 14 + "px"; tip.style.top = py + 8 + "px"; }
  });
  window.addEventListener("resize", () => { resize(); render(); });

  $("title").textContent = M.title + (M.cell !== undefined ? ", cell " + M.cell : "");
  document.title = $("title").textContent;
  $("mission").textContent = M.mission + ", " + m + " MAVs";
  $("duration").textContent = duration.toFixed(1);
  $("about").textContent = "model " + M.model + ", p = " + M.recognition + ", q = " + M.advice +
    ", on_error " + M.on_error + ", radio " + M.radio + (M.range_m ? " " + M.range_m + " m" : "") +
    (M.loss ? ", loss " + M.loss : "") + "; energy in " + M.energy_unit + ".";
  resize();
  fitBox(minX, minY, maxX, maxY, 20);
  render();
  window.mavsimViewer = { seek, play, pause, duration, data: D };
})();
