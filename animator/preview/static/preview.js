// animator preview: the page. Plain JavaScript, no build step, nothing from elsewhere.
//
// Every picture is the server's frame (GET /api/frame: render_frame, as PNG); the
// curves are drawn here from GET /api/curves (Timeline.sample); the words under the
// pointer are GET /api/explain. The server's events (GET /api/events) say when the
// storyboard was saved: `reload` (it loads) or `error` (shown over the last picture).
//
// Scrubbing sends a request per pointer move, named with this page's client id: the
// server draws one frame at a time and answers an older waiting request 204 when a
// newer one arrives, so a fast scrub never queues frames. Playback keeps real time:
// the playhead follows the clock, the page asks for the frame that will be due when
// its answer arrives (two requests at most in flight), paints the newest frame that is
// due, and drops the rest; the frames painted per second are shown.
"use strict";

(function () {
  const $ = (id) => document.getElementById(id);
  const el = {
    title: $("title"), file: $("file"), play: $("play"), clock: $("clock"), fps: $("fps"),
    size: $("size"), link: $("link"), viewport: $("viewport"), frame: $("frame"),
    error: $("error"), errorText: $("error-text"), marks: $("marks"), track: $("track"),
    ticks: $("ticks"), playhead: $("playhead"), end: $("end"), tooltip: $("tooltip"),
    sheet: $("sheet"), explain: $("explain"), explainText: $("explain-text"), curves: $("curves"),
  };
  const ctx = el.frame.getContext("2d", { alpha: false });
  // behind a transparent storyboard's frames (RGBA, straight alpha): the checkerboard
  // the storyboard sheet shows them over, so no part of the last frame shows through
  const checker = (() => {
    const tile = document.createElement("canvas");
    tile.width = tile.height = 16;
    const g = tile.getContext("2d");
    g.fillStyle = "rgb(236, 236, 236)";
    g.fillRect(0, 0, 16, 16);
    g.fillStyle = "rgb(206, 206, 206)";
    g.fillRect(8, 0, 8, 8);
    g.fillRect(0, 8, 8, 8);
    return ctx.createPattern(tile, "repeat");
  })();
  const CHANNEL_COLORS = { x: "#e0574f", y: "#55b063", z: "#5a8ae6", w: "#9a9a9a",
    r: "#e0574f", g: "#55b063", b: "#5a8ae6", u: "#e0574f", v: "#55b063", "": "#d8dbe2" };
  const PLOT_PAD = { left: 4, right: 4, top: 8, bottom: 14 };

  const state = {
    board: null,          // GET /api/storyboard
    time: 0,              // seconds: the playhead
    frame: 0,             // the frame the playhead is on (null between frames)
    client: makeClientId(),
    seq: 0,               // requests sent
    superseded: 0,        // of them, answered 204: a newer request of this page took their place
    shownSeq: 0,          // the request whose picture is on the canvas
    shown: null,          // {time, frame, width, seq} of the picture on the canvas
    playing: false,
    play: null,           // playback state (see play())
    epoch: 0,             // bumped when playback stops: late answers are dropped
    curves: new Map(),    // track -> {data, row, value, speed}
    errors: [],
    explainSeq: 0,
    hoverTrack: null,
    lastFps: null,
  };
  // what tests and benchmarks read: window.preview
  const paints = [];      // {seq, kind, eventAt, requestedAt, paintedAt, frame, time}
  const consoleErrors = [];

  function makeClientId() {
    const bytes = new Uint8Array(9);
    crypto.getRandomValues(bytes);
    return "page-" + Array.from(bytes, (b) => b.toString(16).padStart(2, "0")).join("");
  }

  // ------------------------------------------------------------------ time helpers
  const fps = () => state.board.fps;
  const lastFrame = () => state.board.frame_count - 1;
  const lastFrameTime = () => lastFrame() / fps();
  function onFrame(t) {
    const f = t * fps();
    const r = Math.round(f);
    return Math.abs(f - r) < 1e-6 ? r : null;
  }
  function seconds(t) {
    if (Math.abs(t - Math.round(t)) < 1e-9) return `${Math.round(t)} s`;
    return `${t.toFixed(3).replace(/0+$/, "").replace(/\.$/, "")} s`;
  }
  function frameText(t) {
    const f = onFrame(t);
    return f !== null ? `frame ${f}` : `frame ${(t * fps()).toFixed(2)}`;
  }
  function keyTimes() {
    const times = [...new Set(state.board.keyframes.map((k) => k.time))];
    return times.sort((a, b) => a - b);
  }

  // ------------------------------------------------------------------ the frame
  function requestWidth() {
    const [w] = state.board.size;
    const mode = el.size.value;
    if (mode !== "fit") return Math.max(1, Math.round(w * Number(mode)));
    const shown = Math.min(el.viewport.clientWidth - 2, w);
    const wanted = Math.floor((shown * (window.devicePixelRatio || 1)) / 8) * 8;
    return Math.max(Math.min(w, 16), Math.min(w, wanted));
  }

  function frameQuery(t) {
    const f = onFrame(t);
    return f !== null && f <= lastFrame() ? `frame=${f}` : `t=${t}`;
  }

  // Ask for the picture at time t; `meta` is kept with it (kind, eventAt for latency).
  function fetchFrame(t, meta) {
    const seq = ++state.seq;
    const width = requestWidth();
    const requestedAt = performance.now();
    const url = `/api/frame?${frameQuery(t)}&width=${width}&client=${state.client}`;
    return fetch(url).then((response) => {
      if (response.status === 204) { state.superseded++; return null; }  // a newer one took its place
      if (!response.ok) {
        return response.json().then((body) => { throw new Error(body.error || response.statusText); });
      }
      return response.blob();
    }).then((blob) => blob && createImageBitmap(blob, {
      colorSpaceConversion: "none", premultiplyAlpha: "none" }))
      .then((bitmap) => bitmap && { bitmap, seq, t, width, requestedAt, meta })
      .catch((error) => { noteError(`frame ${t}: ${error.message}`); return null; });
  }

  function paint(answer) {
    const { bitmap } = answer;
    if (el.frame.width !== bitmap.width || el.frame.height !== bitmap.height) {
      el.frame.width = bitmap.width;
      el.frame.height = bitmap.height;
    }
    if (state.board && state.board.transparent) {
      ctx.fillStyle = checker;
      ctx.fillRect(0, 0, el.frame.width, el.frame.height);
    }
    ctx.drawImage(bitmap, 0, 0);
    bitmap.close();
    state.shownSeq = answer.seq;
    state.shown = { time: answer.t, frame: onFrame(answer.t), width: answer.width, seq: answer.seq };
    const record = { seq: answer.seq, kind: answer.meta.kind, eventAt: answer.meta.eventAt ?? null,
      requestedAt: answer.requestedAt, drawnAt: performance.now(), paintedAt: null,
      frame: onFrame(answer.t), time: answer.t };
    paints.push(record);
    if (paints.length > 500) paints.shift();
    // the callback runs at the next rendering step, the one that paints this canvas
    requestAnimationFrame(() => { record.paintedAt = performance.now(); });
  }

  // Show the frame at the playhead (not while playing: playback asks for its own).
  function showCurrent(meta) {
    if (!state.board || state.playing) return;
    fetchFrame(state.time, meta || { kind: "show" }).then((answer) => {
      if (!answer) return;
      if (answer.seq < state.shownSeq || state.playing) { answer.bitmap.close(); return; }
      paint(answer);
    });
  }

  function fitCanvas() {
    if (!state.board) return;
    const [w, h] = state.board.size;
    el.frame.style.aspectRatio = `${w} / ${h}`;
    const mode = el.size.value;
    // fit: shown at the size it is rendered at; else at that share of the output's size
    const cssWidth = mode === "fit" ? requestWidth() / (window.devicePixelRatio || 1)
      : Math.round(w * Number(mode));
    el.frame.style.width = `${Math.min(cssWidth, el.viewport.clientWidth - 2)}px`;
  }

  // ------------------------------------------------------------------ the playhead
  function setTime(t, meta) {
    const board = state.board;
    if (!board) return;
    t = Math.min(Math.max(t, 0), board.duration);
    state.time = t;
    state.frame = onFrame(t);
    drawPlayhead();
    showCurrent(meta);
  }

  function drawPlayhead() {
    const board = state.board;
    const share = board.duration > 0 ? state.time / board.duration : 0;
    el.playhead.style.left = `${share * 100}%`;
    for (const c of state.curves.values()) {
      for (const plot of [c.value, c.speed]) {
        if (plot) plot.cursor.style.left = `${plot.x(state.time)}px`;
      }
    }
    const t = state.playing && state.shown ? state.shown.time : state.time;
    el.clock.textContent = `${seconds(state.time)} · ${frameText(t)} of ${lastFrame()}`;
    const here = board.keyframes.map((k) => Math.abs(k.time - state.time) < 1e-9);
    el.marks.querySelectorAll(".mark").forEach((m, i) => m.classList.toggle("current", here[i]));
    el.sheet.querySelectorAll(".thumb").forEach((m, i) => m.classList.toggle("current", here[i]));
  }

  function nearestFrameTime(t) {
    const f = Math.min(Math.max(Math.round(t * fps()), 0), lastFrame());
    return f / fps();
  }

  function trackTime(clientX) {
    const box = el.track.getBoundingClientRect();
    const share = Math.min(Math.max((clientX - box.left) / box.width, 0), 1);
    return share * state.board.duration;
  }

  function scrub(event) {
    const t = nearestFrameTime(trackTime(event.clientX));
    if (Math.abs(t - state.time) < 1e-9 && state.shown && onFrame(state.shown.time) === onFrame(t)) return;
    setTime(t, { kind: "scrub", eventAt: event.timeStamp });
  }

  // ------------------------------------------------------------------ playback
  function play() {
    const board = state.board;
    if (!board || state.playing) return;
    let start = state.time;
    if (!board.loop && start >= lastFrameTime() - 1e-9) start = 0;
    state.playing = true;
    state.play = {
      epoch: ++state.epoch, t0: start, wall0: performance.now(), requested: -1, inflight: 0,
      buffer: [], shownIndex: -1, latency: 2000 / fps(), painted: [], due: 0, startIndex: null,
    };
    el.play.classList.add("playing");
    el.play.innerHTML = "&#10073;&#10073;";
    el.play.setAttribute("aria-label", "pause");
    requestAnimationFrame(tick);
  }

  function pause() {
    if (!state.playing) return;
    const p = state.play;
    state.playing = false;
    state.epoch++;
    for (const item of p.buffer) item.bitmap.close();
    p.buffer = [];
    el.play.classList.remove("playing");
    el.play.innerHTML = "&#9654;";
    el.play.setAttribute("aria-label", "play");
    showFps(p, true);
    // the playhead stays where the clock was, on a frame
    setTime(Math.min(nearestFrameTime(state.time), lastFrameTime()), { kind: "pause" });
  }

  // Frame i of playback (counted from 0 s, past the end when looping) as a time.
  function playbackTime(i) {
    const board = state.board;
    const t = i / fps();
    return board.loop && board.duration > 0 ? t % board.duration : t;
  }

  function tick(now) {
    if (!state.playing) return;
    const board = state.board;
    const p = state.play;
    const clock = p.t0 + (now - p.wall0) / 1000;  // seconds since 0, unwrapped
    if (!board.loop && clock >= lastFrameTime()) {
      state.time = lastFrameTime();
      pause();
      return;
    }
    state.time = playbackTime(clock * fps());
    const due = Math.floor(clock * fps() + 1e-6);
    if (p.startIndex === null) p.startIndex = due;
    p.due = due;
    // ask for the frame that will be due when its answer arrives
    while (p.inflight < 2) {
      const wanted = Math.floor((clock + p.latency / 1000) * fps() + 1e-6);
      const index = board.loop ? wanted : Math.min(wanted, lastFrame());
      if (index <= p.requested) break;
      p.requested = index;
      p.inflight++;
      const sent = performance.now();
      fetchFrame(playbackTime(index), { kind: "play" }).then((answer) => {
        if (p.epoch !== state.epoch) { if (answer) answer.bitmap.close(); return; }
        p.inflight--;
        p.latency = 0.75 * p.latency + 0.25 * (performance.now() - sent);
        if (answer) p.buffer.push({ index, bitmap: answer.bitmap, answer });
      });
    }
    // paint the newest frame that is due; drop older ones
    let best = null;
    for (const item of p.buffer) if (item.index <= due && (!best || item.index > best.index)) best = item;
    if (best && best.index > p.shownIndex) {
      p.shownIndex = best.index;
      paint(best.answer);
      p.painted.push(now);
    }
    p.buffer = p.buffer.filter((item) => {
      if (item.index > due) return true;
      if (item !== best) item.bitmap.close();
      return false;
    });
    while (p.painted.length && p.painted[0] < now - 1000) p.painted.shift();
    showFps(p, false);
    drawPlayhead();
    requestAnimationFrame(tick);
  }

  function showFps(p, stopped) {
    const elapsed = (performance.now() - p.wall0) / 1000;
    const windowSeconds = Math.min(1, elapsed);
    if (windowSeconds < 0.25 && !stopped) return;
    const achieved = stopped ? state.lastFps : p.painted.length / windowSeconds;
    if (achieved === null || achieved === undefined) return;
    state.lastFps = achieved;
    el.fps.textContent = `${stopped ? "played" : "playing"} ${achieved.toFixed(1)} / ${state.board.fps_text} fps`;
    el.fps.classList.toggle("behind", achieved < 0.9 * fps());
  }

  // ------------------------------------------------------------------ the timeline
  function buildTimeline() {
    const board = state.board;
    el.end.textContent = seconds(board.duration);
    el.marks.textContent = "";
    board.keyframes.forEach((k) => {
      const mark = document.createElement("button");
      mark.type = "button";
      mark.className = "mark";
      mark.dataset.index = String(k.index);
      mark.dataset.time = String(k.time);
      const label = k.label || k.heading;
      mark.setAttribute("aria-label", `${label}, ${seconds(k.time)}`);
      mark.style.left = `${board.duration > 0 ? (k.time / board.duration) * 100 : 0}%`;
      mark.addEventListener("pointerenter", () => showTooltip(mark, `${label} · ${seconds(k.time)} · ${frameText(k.time)}`));
      mark.addEventListener("pointerleave", hideTooltip);
      mark.addEventListener("click", () => { pause(); setTime(k.time, { kind: "key" }); });
      el.marks.appendChild(mark);
    });
    drawTicks();
  }

  function drawTicks() {
    const board = state.board;
    if (!board) return;
    const dpr = window.devicePixelRatio || 1;
    const w = el.track.clientWidth, h = el.track.clientHeight;
    el.ticks.width = Math.max(1, Math.round(w * dpr));
    el.ticks.height = Math.max(1, Math.round(h * dpr));
    const g = el.ticks.getContext("2d");
    g.scale(dpr, dpr);
    const x = (t) => (board.duration > 0 ? (t / board.duration) * w : 0);
    const every = Math.max(1, Math.ceil(board.frame_count / (w / 3)));  // frames 3 px apart at least
    g.fillStyle = "#4a5263";
    for (let i = 0; i < board.frame_count; i += every) g.fillRect(Math.round(x(i / fps())), h - 7, 1, 7);
    g.fillStyle = "#7d8698";
    for (let s = 0; s <= board.duration + 1e-9; s += 1) g.fillRect(Math.round(x(s)), 0, 1, h);
    g.fillStyle = "rgba(242, 193, 78, 0.55)";
    for (const t of keyTimes()) g.fillRect(Math.round(x(t)) - 1, 0, 2, h);
  }

  function showTooltip(anchor, text) {
    el.tooltip.textContent = text;
    el.tooltip.hidden = false;
    const outer = el.marks.parentElement.getBoundingClientRect();  // #timeline
    const a = anchor.getBoundingClientRect();
    const left = a.left + a.width / 2 - outer.left;
    const half = el.tooltip.offsetWidth / 2;
    el.tooltip.style.left = `${Math.min(Math.max(left, half), outer.width - half)}px`;
  }
  function hideTooltip() { el.tooltip.hidden = true; }

  // ------------------------------------------------------------------ the sheet strip
  function buildSheet() {
    const board = state.board;
    el.sheet.textContent = "";
    const thumbWidth = Math.min(board.size[0], Math.round(158 * (window.devicePixelRatio || 1)));
    board.keyframes.forEach((k) => {
      const thumb = document.createElement("button");
      thumb.type = "button";
      thumb.className = "thumb";
      thumb.dataset.index = String(k.index);
      const img = document.createElement("img");
      img.alt = k.heading;
      img.width = 158;
      img.height = Math.max(1, Math.round((158 * board.size[1]) / board.size[0]));
      img.src = `/api/frame?t=${k.shown}&width=${thumbWidth}&gen=${board.generation}`;
      const cap = document.createElement("span");
      cap.className = "cap";
      const head = document.createElement("b");
      head.textContent = k.heading;
      cap.appendChild(head);
      cap.appendChild(document.createTextNode(k.caption[0]));
      thumb.title = [k.heading, ...k.caption].join("\n");
      thumb.append(img, cap);
      thumb.addEventListener("click", () => { pause(); setTime(k.time, { kind: "key" }); });
      el.sheet.appendChild(thumb);
    });
  }

  // ------------------------------------------------------------------ the curve atlas
  function buildCurves() {
    const board = state.board;
    const generation = board.generation;
    el.curves.textContent = "";
    state.curves.clear();
    if (!board.tracks.length) {
      const empty = document.createElement("p");
      empty.textContent = "Nothing is animated: no property has keys.";
      el.curves.appendChild(empty);
      return;
    }
    for (const name of board.tracks) {
      const row = document.createElement("div");
      row.className = "curve";
      row.dataset.track = name;
      row.innerHTML = '<div class="curve-head"><span class="name"></span><span class="legend"></span></div>' +
        '<div class="plots"><div class="plot value"><canvas></canvas><div class="hover"></div><div class="cursor"></div></div>' +
        '<div class="plot speed"><canvas></canvas><div class="hover"></div><div class="cursor"></div></div></div>';
      row.querySelector(".name").textContent = name;
      el.curves.appendChild(row);
      const entry = { name, row, data: null, value: null, speed: null };
      state.curves.set(name, entry);
      fetch(`/api/curves?track=${encodeURIComponent(name)}&gen=${generation}`)
        .then((r) => r.json().then((body) => { if (!r.ok) throw new Error(body.error); return body; }))
        .then((data) => {
          if (!state.board || state.board.generation !== generation) return;
          entry.data = data;
          drawCurve(entry);
        })
        .catch((error) => noteError(`curves of ${name}: ${error.message}`));
    }
  }

  function drawCurves() { for (const entry of state.curves.values()) if (entry.data) drawCurve(entry); }

  function plotBox(div) {
    const canvas = div.querySelector("canvas");
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(10, div.clientWidth), h = Math.max(10, div.clientHeight);
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
    const g = canvas.getContext("2d");
    g.scale(dpr, dpr);
    const duration = state.board.duration || 1;
    const x = (t) => PLOT_PAD.left + (t / duration) * (w - PLOT_PAD.left - PLOT_PAD.right);
    const time = (px) => ((px - PLOT_PAD.left) / (w - PLOT_PAD.left - PLOT_PAD.right)) * duration;
    return { div, g, w, h, x, time, cursor: div.querySelector(".cursor"), hover: div.querySelector(".hover") };
  }

  // values lo..hi (the labels) drawn with 8 % to spare above and below
  function yScale(box, lo, hi) {
    const low = lo, high = hi;
    if (!(hi > lo)) { const mid = Number.isFinite(lo) ? lo : 0; lo = mid - 1; hi = mid + 1; }
    const pad = (hi - lo) * 0.08;
    lo -= pad; hi += pad;
    const top = PLOT_PAD.top, bottom = box.h - PLOT_PAD.bottom;
    return { y: (v) => bottom - ((v - lo) / (hi - lo)) * (bottom - top), lo: low, hi: high };
  }

  function timeAxis(box) {
    const { g, x, h, w } = box;
    const duration = state.board.duration;
    g.fillStyle = "#667080";
    g.font = "10px system-ui, sans-serif";
    g.textBaseline = "bottom";
    const step = duration > 20 ? 5 : duration > 8 ? 2 : 1;
    for (let s = 0; s <= duration + 1e-9; s += step) {
      g.fillRect(Math.round(x(s)), h - PLOT_PAD.bottom, 1, 3);
      const text = `${s} s`;
      const tx = Math.min(Math.max(x(s) - g.measureText(text).width / 2, 0), w - g.measureText(text).width);
      g.fillText(text, tx, h);
    }
    g.strokeStyle = "#3a4150";
    g.setLineDash([3, 3]);
    g.lineWidth = 1;
    for (const k of box.keys) {
      g.beginPath();
      g.moveTo(Math.round(x(k)) + 0.5, PLOT_PAD.top - 4);
      g.lineTo(Math.round(x(k)) + 0.5, h - PLOT_PAD.bottom);
      g.stroke();
    }
    g.strokeStyle = "#d6453d";
    g.setLineDash([1, 3]);
    for (const j of box.jumps) {
      g.beginPath();
      g.moveTo(Math.round(x(j)) + 0.5, PLOT_PAD.top - 4);
      g.lineTo(Math.round(x(j)) + 0.5, h - PLOT_PAD.bottom);
      g.stroke();
    }
    g.setLineDash([]);
  }

  function rangeLabels(box, scale, unit) {
    const { g } = box;
    g.fillStyle = "#8a92a1";
    g.font = "10px system-ui, sans-serif";
    g.textBaseline = "top";
    const fmt = (v) => (Math.abs(v) >= 1000 || (Math.abs(v) < 0.01 && v !== 0) ? v.toExponential(1) : +v.toFixed(3));
    g.fillText(`${fmt(scale.hi)}${unit || ""}`, PLOT_PAD.left + 2, 0);
    if (scale.lo === scale.hi) return;
    g.textBaseline = "bottom";
    g.fillText(`${fmt(scale.lo)}`, PLOT_PAD.left + 2, box.h - PLOT_PAD.bottom - 1);
  }

  function drawCurve(entry) {
    const data = entry.data;
    const valueBox = plotBox(entry.row.querySelector(".plot.value"));
    const speedBox = plotBox(entry.row.querySelector(".plot.speed"));
    const keys = data.keys.map((k) => k.time);
    for (const box of [valueBox, speedBox]) { box.keys = keys; box.jumps = data.jumps; }
    const legend = entry.row.querySelector(".legend");
    legend.textContent = "";
    if (data.kind === "discrete") drawDiscrete(valueBox, data);
    else drawChannels(valueBox, data, legend);
    drawSpeed(speedBox, data);
    entry.value = valueBox;
    entry.speed = speedBox;
    for (const box of [valueBox, speedBox]) bindPlot(entry, box);
    drawPlayhead();
  }

  function columns(data) {
    const n = data.times.length;
    const first = data.values[0];
    const width = Array.isArray(first) ? first.length : 1;
    const cols = [];
    for (let c = 0; c < width; c++) {
      const col = new Float64Array(n);
      for (let i = 0; i < n; i++) col[i] = width === 1 && !Array.isArray(data.values[i]) ? data.values[i] : data.values[i][c];
      cols.push(col);
    }
    return cols;
  }

  function drawChannels(box, data, legend) {
    const { g, x } = box;
    const cols = columns(data);
    const keyCols = data.keys.map((k) => (Array.isArray(k.value) ? k.value : [k.value]));
    let lo = Infinity, hi = -Infinity;
    for (const col of cols) for (const v of col) { if (v < lo) lo = v; if (v > hi) hi = v; }
    for (const kv of keyCols) for (const v of kv) { if (v < lo) lo = v; if (v > hi) hi = v; }
    const scale = yScale(box, lo, hi);
    timeAxis(box);
    // overshoot: past the keys the value moves between
    g.strokeStyle = "rgba(240, 160, 32, 0.75)";
    g.lineWidth = 5;
    for (const [c, a, b] of data.overshoot) {
      g.beginPath();
      for (let i = a; i <= b; i++) {
        const px = x(data.times[i]), py = scale.y(cols[c][i]);
        if (i === a) g.moveTo(px, py); else g.lineTo(px, py);
      }
      g.stroke();
    }
    cols.forEach((col, c) => {
      const channel = data.channels[c] ?? "";
      const color = CHANNEL_COLORS[cols.length === 1 ? "" : channel] || CHANNEL_COLORS[""];
      let min = Infinity, max = -Infinity;
      for (const v of col) { if (v < min) min = v; if (v > max) max = v; }
      const constant = max - min <= 1e-12 * (Math.abs(min) + 1);
      g.strokeStyle = color;
      g.globalAlpha = constant ? 0.55 : 1;
      g.lineWidth = constant ? 1 : 1.6;
      g.setLineDash(constant ? [2, 3] : []);
      g.beginPath();
      let open = false;
      for (let i = 0; i < col.length; i++) {
        const px = x(data.times[i]), py = scale.y(col[i]);
        // a jump is drawn as a jump: no line across it
        const jumped = open && data.jumps.some((j) => j > data.times[i - 1] && j <= data.times[i]);
        if (!open || jumped) { g.moveTo(px, py); open = true; } else g.lineTo(px, py);
      }
      g.stroke();
      g.setLineDash([]);
      g.globalAlpha = 1;
      if (!constant) {
        // the frames as dots: their spacing is the easing
        g.fillStyle = color;
        for (let i = 0; i < col.length; i++) {
          if (onFrame(data.times[i]) === null) continue;
          g.fillRect(x(data.times[i]) - 1, scale.y(col[i]) - 1, 2, 2);
        }
        g.lineWidth = 1.3;
        keyCols.forEach((kv, k) => diamond(g, x(data.keys[k].time), scale.y(kv[c]), 4, color));
      }
      if (legend && cols.length > 1) {
        const item = document.createElement("i");
        item.style.color = color;
        item.textContent = constant ? `${channel} = ${+col[0].toFixed(4)}` : channel;
        legend.appendChild(item);
      }
    });
    rangeLabels(box, scale, "");
  }

  function diamond(g, cx, cy, r, color) {
    g.beginPath();
    g.moveTo(cx, cy - r); g.lineTo(cx + r, cy); g.lineTo(cx, cy + r); g.lineTo(cx - r, cy);
    g.closePath();
    g.fillStyle = "#1d212b";
    g.fill();
    g.strokeStyle = color;
    g.stroke();
  }

  const label = (v) => String(v);  // true, false, phong: as a storyboard writes them

  function drawDiscrete(box, data) {
    const { g, x } = box;
    const labels = [];
    for (const v of [...data.values, ...data.keys.map((k) => k.value)]) if (!labels.includes(label(v))) labels.push(label(v));
    const scale = yScale(box, -0.3, labels.length - 0.7);
    timeAxis(box);
    g.fillStyle = "#8a92a1";
    g.font = "10px system-ui, sans-serif";
    g.textBaseline = "middle";
    labels.forEach((name, i) => g.fillText(name, PLOT_PAD.left + 2, scale.y(i) - 8));
    g.strokeStyle = CHANNEL_COLORS[""];
    g.lineWidth = 1.6;
    g.beginPath();
    data.times.forEach((t, i) => {
      const py = scale.y(labels.indexOf(label(data.values[i])));
      if (i === 0) g.moveTo(x(t), py);
      else { g.lineTo(x(t), scale.y(labels.indexOf(label(data.values[i - 1])))); g.lineTo(x(t), py); }
    });
    g.stroke();
    data.keys.forEach((k) => diamond(g, x(k.time), scale.y(labels.indexOf(label(k.value))), 4, CHANNEL_COLORS[""]));
  }

  function drawSpeed(box, data) {
    const { g, x, w, h } = box;
    if (data.kind === "discrete" || !data.speed) {
      timeAxis(box);
      g.fillStyle = "#667080";
      g.font = "11px system-ui, sans-serif";
      g.textAlign = "center";
      g.fillText("switches: no speed", w / 2, h / 2);
      g.textAlign = "start";
      return;
    }
    let hi = 0;
    for (const v of data.speed) if (v !== null && v > hi) hi = v;
    const scale = yScale(box, 0, hi > 0 ? hi : 1);
    timeAxis(box);
    g.strokeStyle = "#aab1bf";
    g.fillStyle = "rgba(170, 177, 191, 0.12)";
    g.lineWidth = 1.3;
    let run = [];
    const flush = () => {
      if (run.length > 1) {
        g.beginPath();
        run.forEach(([px, py], i) => (i ? g.lineTo(px, py) : g.moveTo(px, py)));
        g.stroke();
        g.lineTo(run[run.length - 1][0], scale.y(0));
        g.lineTo(run[0][0], scale.y(0));
        g.closePath();
        g.fill();
      }
      run = [];
    };
    data.speed.forEach((v, i) => { if (v === null) flush(); else run.push([x(data.times[i]), scale.y(v)]); });
    flush();
    rangeLabels(box, scale, ` ${data.speed_unit}`);
  }

  function bindPlot(entry, box) {
    const div = box.div;
    div.onpointermove = (event) => {
      const rect = div.getBoundingClientRect();
      const t = nearestFrameTime(Math.min(Math.max(box.time(event.clientX - rect.left), 0), state.board.duration));
      div.classList.add("hovering");
      box.hover.style.left = `${box.x(t)}px`;
      entry.row.classList.add("hover");
      explainAt(entry.name, t);
    };
    div.onpointerleave = () => { div.classList.remove("hovering"); entry.row.classList.remove("hover"); };
    div.onclick = (event) => {
      const rect = div.getBoundingClientRect();
      pause();
      setTime(nearestFrameTime(box.time(event.clientX - rect.left)), { kind: "curve" });
    };
  }

  let explainKey = "";
  function explainAt(name, t) {
    const key = `${name}@${t}`;
    if (key === explainKey) return;
    explainKey = key;
    const seq = ++state.explainSeq;
    fetch(`/api/explain?track=${encodeURIComponent(name)}&${frameQuery(t)}`)
      .then((r) => r.json().then((body) => { if (!r.ok) throw new Error(body.error); return body; }))
      .then((data) => {
        if (seq !== state.explainSeq) return;
        el.explainText.textContent = data.text;
        el.explain.classList.add("active");
        el.explain.dataset.track = name;
        el.explain.dataset.time = String(data.time);
      })
      .catch((error) => noteError(`explain ${name}: ${error.message}`));
  }

  // ------------------------------------------------------------------ errors and reloads
  function showErrors(errors) {
    state.errors = errors || [];
    el.errorText.textContent = state.errors.map((e) => e.text).join("\n");
    el.error.hidden = state.errors.length === 0;
  }

  function noteError(text) { consoleErrors.push(text); }

  function loadBoard() {
    return fetch("/api/storyboard").then((r) => r.json()).then((board) => {
      const first = !state.board;
      state.board = board;
      document.title = `${board.title} · animator preview`;
      el.title.textContent = board.title;
      el.file.textContent = `${board.file} · ${seconds(board.duration)}, ${board.frame_count} frames at ${board.fps_text} fps · ${board.size[0]}x${board.size[1]}`;
      showErrors(board.errors);
      buildTimeline();
      buildSheet();
      buildCurves();
      fitCanvas();
      if (state.playing) pause();
      setTime(first ? 0 : Math.min(state.time, board.duration), { kind: first ? "load" : "reload" });
    });
  }

  function connect() {
    const events = new EventSource("/api/events");
    events.addEventListener("open", () => { el.link.className = "link on"; el.link.title = "connected: reloads on every save"; });
    let instance = null;
    events.addEventListener("hello", (event) => {  // on every (re)connection
      const hello = JSON.parse(event.data);
      const restarted = instance !== null && hello.instance !== instance;
      instance = hello.instance;
      if (restarted || hello.generation !== state.board.generation) loadBoard();
      showErrors(hello.errors);
    });
    events.addEventListener("reload", () => loadBoard());
    events.addEventListener("error", (event) => {
      if (event instanceof MessageEvent && event.data) {  // the storyboard's error
        showErrors(JSON.parse(event.data).errors);
      } else {  // the connection's: EventSource tries again every second
        el.link.className = "link off";
        el.link.title = "not connected: is animator preview still running?";
      }
    });
  }

  // ------------------------------------------------------------------ input
  function onKey(event) {
    if (!state.board) return;
    const target = event.target;
    if (target instanceof HTMLSelectElement || target instanceof HTMLInputElement) return;
    const frameNow = state.frame !== null ? state.frame : state.time * fps();
    let handled = true;
    if (event.key === " " || event.code === "Space") {
      if (state.playing) pause(); else play();
    } else if (event.key === "ArrowRight" || event.key === "ArrowLeft") {
      pause();
      const right = event.key === "ArrowRight";
      if (event.shiftKey) {
        const times = keyTimes();
        const next = right ? times.find((t) => t > state.time + 1e-9) : [...times].reverse().find((t) => t < state.time - 1e-9);
        if (next !== undefined) setTime(next, { kind: "key" });
      } else {
        const f = right ? Math.floor(frameNow + 1e-6) + 1 : Math.ceil(frameNow - 1e-6) - 1;
        setTime(Math.min(Math.max(f, 0), lastFrame()) / fps(), { kind: "step" });
      }
    } else if (event.key === "Home") {
      pause(); setTime(0, { kind: "step" });
    } else if (event.key === "End") {
      pause(); setTime(lastFrameTime(), { kind: "step" });
    } else handled = false;
    if (handled) event.preventDefault();
  }

  let dragging = false;
  el.track.addEventListener("pointerdown", (event) => {
    if (!state.board || event.button !== 0) return;
    pause();
    dragging = true;
    el.track.setPointerCapture(event.pointerId);
    scrub(event);
  });
  el.track.addEventListener("pointermove", (event) => { if (dragging) scrub(event); });
  const stopDrag = (event) => {
    if (!dragging) return;
    dragging = false;
    if (el.track.hasPointerCapture(event.pointerId)) el.track.releasePointerCapture(event.pointerId);
  };
  el.track.addEventListener("pointerup", stopDrag);
  el.track.addEventListener("pointercancel", stopDrag);
  el.play.addEventListener("click", (event) => {
    event.preventDefault();
    if (state.playing) pause(); else play();
    el.play.blur();
  });
  el.size.addEventListener("change", () => { fitCanvas(); showCurrent({ kind: "size" }); el.size.blur(); });
  document.addEventListener("keydown", onKey);
  // space plays; it does not also press the button (a key mark, a thumbnail) in focus
  document.addEventListener("keyup", (event) => {
    if (event.key === " " && event.target instanceof HTMLButtonElement) event.preventDefault();
  });

  let resizeTimer = 0;
  window.addEventListener("resize", () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => {
      if (!state.board) return;
      fitCanvas(); drawTicks(); drawCurves();
      if (el.size.value === "fit") showCurrent({ kind: "size" });
    }, 150);
  });

  window.preview = {
    state: () => ({
      time: state.time, frame: state.frame, playing: state.playing,
      shown: state.shown && { ...state.shown }, errors: state.errors.map((e) => ({ ...e })),
      generation: state.board && state.board.generation, lastFps: state.lastFps,
      due: state.play && state.play.due, requested: state.play && state.play.requested,
      curvesDrawn: [...state.curves.values()].filter((c) => c.value).length,
      requests: state.seq, superseded: state.superseded,
    }),
    paints,
    errors: consoleErrors,
    pixels: () => el.frame.toDataURL("image/png"),
    setTime: (t) => setTime(t, { kind: "api" }),
    play, pause,
  };

  loadBoard().then(connect);
})();
