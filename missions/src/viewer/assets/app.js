// The page: connects to the live stream (or drives the replay), and renders status, map,
// graph, rooms and log.
"use strict";

const $ = (id) => document.getElementById(id);
const MAX_LOG_ROWS = 400;

const state = {
  info: null,
  status: null,
  mapVersion: -1,
  structure: null,
  nodes: new Map(),   // path → structure node
  replay: null,       // {count, tEnd, t, playing, inFlight, pending}
};

const map = new MapView($("map-wrap"));
const graph = new GraphView($("graph"), showState);

function fmtTime(s) {
  if (s === null || s === undefined) return "–";
  if (s < 120) return `${s.toFixed(1)} s`;
  const m = Math.floor(s / 60);
  return `${m} min ${(s - m * 60).toFixed(0).padStart(2, "0")} s`;
}

// Robot time as m:ss.s (h:mm:ss past an hour), for the log.
function clockTime(s) {
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = s % 60;
  const ss = sec.toFixed(1).padStart(4, "0");
  return h ? `${h}:${String(m).padStart(2, "0")}:${ss}` : `${m}:${ss}`;
}

function text(id, value) {
  const el = $(id);
  if (el.textContent !== String(value)) el.textContent = value;
}

// --- structure and key details -------------------------------------------------------------

function indexNodes(node, path) {
  node.fullPath = path;
  state.nodes.set(path, node);
  for (const c of node.children || []) indexNodes(c, `${path}/${c.name}`);
}

// The top-level key name a state's own key name reaches, through each container's remapping.
function resolveKey(path, key) {
  const parts = path.split("/");
  let name = key;
  for (let i = parts.length; i >= 1; i--) {
    const node = state.nodes.get(parts.slice(0, i).join("/"));
    const hit = node && (node.remapping || []).find(([own]) => own === name);
    if (hit) name = hit[1];
  }
  return name;
}

let selected = null;
function showState(node) {
  selected = node;
  graph.select(node.path);
  renderDetail();
}

function renderDetail() {
  const box = $("state-detail");
  if (!selected) { box.hidden = true; return; }
  box.hidden = false;
  const s = state.status || {};
  const ud = s.userdata || {};
  const last = (s.last_outcomes || {})[selected.path];
  const rows = [];
  const keyRow = (dir, k) => {
    const top = resolveKey(selected.path, k.name);
    const v = ud[top];
    rows.push(`<tr><td class="dir">${dir}</td><td><code>${esc(k.name)}</code>${top !== k.name ? ` → <code>${esc(top)}</code>` : ""}</td>` +
      `<td class="type" title="${esc(k.type_name)}">${esc(shortType(k.type_name))}</td>` +
      `<td class="val"${v ? ` title="written by ${esc(v.by)} at ${v.t.toFixed(2)} s"` : ""}>${v ? `<div class="clip">${esc(v.preview)}</div>` : "<i>not written yet</i>"}</td></tr>`);
  };
  (selected.input_keys || []).forEach((k) => keyRow("in", k));
  (selected.output_keys || []).forEach((k) => keyRow("out", k));
  box.innerHTML =
    `<div class="detail-head"><code>${esc(selected.path)}</code> <span class="kind">${esc(selected.kind)}</span>` +
    `<button type="button" class="close" aria-label="close">×</button></div>` +
    `<div>outcomes: ${selected.outcomes.map((o) => `<span class="chip${o === last ? " hot" : ""}">${esc(o)}</span>`).join(" ")}</div>` +
    ((selected.notes || []).length ? `<div class="notes">${selected.notes.map(esc).join("; ")}</div>` : "") +
    (rows.length ? `<table class="keys">${rows.join("")}</table>` : `<div class="notes">no userdata keys</div>`);
  box.querySelector(".close").onclick = () => { selected = null; graph.select(null); renderDetail(); };
}

// `a::b::Ledger<c::D>` → `Ledger<D>`: the module paths say little to a user (the title has them).
function shortType(name) {
  return String(name).replace(/[A-Za-z_][A-Za-z0-9_]*::/g, "");
}

function esc(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]);
}

// A value as part of a class name: letters, digits, `-` and `_` only.
function cssName(s) {
  return String(s).replace(/[^A-Za-z0-9_-]/g, "_");
}

// --- status ---------------------------------------------------------------------------------

function renderStatus(s) {
  state.status = s;
  const phase = $("phase");
  const phaseText = s.phase === "finished" ? `finished: ${s.outcome}` : s.phase;
  text("phase", phaseText);
  phase.className = `badge phase-${s.phase}${s.outcome === "preempted" ? " phase-preempted" : ""}`;
  text("active-state", s.active_leaf || "—");
  const p = s.progress;
  text("progress", `${p.rooms_done}/${p.rooms_total}`);
  const total = Math.max(p.rooms_total, 1);
  $("rooms-bar").style.width = `${(100 * (p.rooms_done - p.rooms_unreachable)) / total}%`;
  $("rooms-bar-bad").style.width = `${(100 * p.rooms_unreachable) / total}%`;
  text("dirt-found", p.dirt_found);
  text("dirt-cleaned", p.dirt_cleaned);
  text("dirt-failed", p.dirt_failed);
  text("rooms-unreachable", p.rooms_unreachable);
  text("sim-time", s.sim_time === null ? "–" : fmtTime(s.sim_time));
  text("run-time", fmtTime(s.t));
  text("tool", s.tool || "–");
  text("detecting", s.detecting ? "on" : "off");
  $("detecting").classList.toggle("good", s.detecting);
  graph.update(s);
  map.render(s);
  renderRooms(s);
  if (selected) renderDetail();
  text("map-sub", s.rooms.length ? `${s.rooms.length} rooms` : "");
}

function renderRooms(s) {
  const body = $("room-table").tBodies[0];
  const rows = s.rooms.slice().sort((a, b) => (a.order ?? 1e9) - (b.order ?? 1e9)).map((r) => {
    const reached = r.poses.filter((p) => p.status === "reached").length;
    const skipped = r.poses.filter((p) => p.status.startsWith("skipped")).length;
    // Statuses come from the trace or the mission's events: escaped like every other text.
    return `<tr class="st-${cssName(r.status)}${s.current_room === r.id ? " current" : ""}">` +
      `<td>${r.order === null ? "" : esc(r.order + 1)}</td>` +
      `<td><i class="swatch" data-room="${esc(r.id)}"></i>${esc(r.id)}</td>` +
      `<td>${esc(r.status)}${r.planned_unreachable ? " *" : ""}</td>` +
      `<td>${r.poses.length ? `${reached}/${r.poses.length}${skipped ? ` (${skipped} skipped)` : ""}` : ""}</td>` +
      `<td>${r.area_m2 ? esc(Number(r.area_m2).toFixed(0)) : ""}</td></tr>`;
  }).join("");
  if (body.dataset.html !== rows) {
    body.innerHTML = rows;
    body.dataset.html = rows;
    for (const sw of body.querySelectorAll(".swatch")) sw.style.background = roomCss(Number(sw.dataset.room));
  }
}

// --- log ------------------------------------------------------------------------------------

function addLog(entries, replace) {
  const log = $("log");
  if (replace) log.replaceChildren();
  const frag = document.createDocumentFragment();
  for (const e of entries) {
    const row = document.createElement("div");
    row.className = `log-row lv-${e.level}`;
    const short = e.path.split("/").slice(-2).join("/");
    // The robot's time when known (what the progress strip and the replay show), else the run's.
    const t = e.sim_time === null || e.sim_time === undefined ? `${e.t.toFixed(2)} s` : clockTime(e.sim_time);
    row.innerHTML = `<span class="t" title="${e.t.toFixed(3)} s since the run started">${t}</span><span class="k">${esc(e.kind)}</span>` +
      `<span class="p" title="${esc(e.path)}">${esc(short)}</span><span class="m">${esc(e.text)}</span>`;
    frag.prepend(row);
  }
  log.prepend(frag);
  while (log.childElementCount > MAX_LOG_ROWS) log.lastElementChild.remove();
}

$("graph-fit").onclick = () => {
  const fit = $("graph-wrap").classList.toggle("fit");
  $("graph-fit").textContent = fit ? "full size" : "fit";
};

$("show-debug").onchange = (e) => $("log").classList.toggle("show-debug", e.target.checked);

// --- map ------------------------------------------------------------------------------------

async function loadMap() {
  const doc = await (await fetch("/api/map")).json();
  map.setMap(doc);
  if (state.status) map.render(state.status);
}

function maybeReloadMap(s) {
  if (s.map_version !== state.mapVersion) {
    state.mapVersion = s.map_version;
    loadMap().catch((e) => console.warn("map", e));
  }
}

// --- live -----------------------------------------------------------------------------------

function applyFrame(f) {
  if (f.status) {
    maybeReloadMap(f.status);
    renderStatus(f.status);
  }
  if (f.path && f.path.length) map.extendPath(f.path_start, f.path);
  if (f.log && f.log.length) addLog(f.log, false);
  if (f.viewer) {
    text("counters", `events lost ${f.viewer.events_lost} · frames dropped ${f.viewer.frames_dropped} · browsers ${f.viewer.clients}`);
  }
}

function connectLive() {
  const es = new EventSource("/api/events");
  es.addEventListener("open", () => text("conn", "live"));
  es.addEventListener("frame", (ev) => applyFrame(JSON.parse(ev.data)));
  es.addEventListener("end", (ev) => {
    applyFrame(JSON.parse(ev.data));
    es.close();
    text("conn", "mission ended; the server has stopped (this page keeps the last state)");
    document.body.classList.add("ended");
  });
  es.addEventListener("error", () => {
    if (es.readyState === EventSource.CLOSED) text("conn", "disconnected");
    else text("conn", "reconnecting…");
  });
}

// --- controls -------------------------------------------------------------------------------

function setupControls() {
  const tokenInput = $("token");
  const fromHash = new URLSearchParams(location.hash.slice(1)).get("token");
  if (fromHash) {
    sessionStorage.setItem("roomtour-token", fromHash);
    history.replaceState(null, "", location.pathname);
  }
  tokenInput.value = sessionStorage.getItem("roomtour-token") || "";
  tokenInput.onchange = () => sessionStorage.setItem("roomtour-token", tokenInput.value);
  for (const cmd of ["pause", "resume", "cancel", "preempt"]) {
    $(cmd).onclick = async () => {
      const headers = {};
      if (tokenInput.value) headers.Authorization = `Bearer ${tokenInput.value}`;
      const msg = $("control-msg");
      try {
        const r = await fetch(`/api/control/${cmd}`, { method: "POST", headers });
        msg.className = r.ok ? "ok" : "err";
        msg.textContent = r.ok ? `${cmd} sent`
          : r.status === 401 ? "token needed" : r.status === 403 ? "wrong token" : `${r.status} ${(await r.text()).trim()}`;
      } catch (e) {
        msg.className = "err";
        msg.textContent = "server gone";
      }
    };
  }
}

// --- replay ---------------------------------------------------------------------------------

// The replay's position is `state.replay.t`, on the trace's clock; the slider and the play
// timer move it, and the page shows the status after the last event at or before it. (It is
// not taken back from the server's answer: that is the last event's time, and playing from
// there would never get past a gap between events longer than one tick.)
async function fetchReplay(query) {
  const rp = state.replay;
  if (rp.inFlight) { rp.pending = query; return; }
  rp.inFlight = true;
  try {
    const f = await (await fetch(`/api/replay?${query}&path_from=${map.path.length}`)).json();
    rp.index = f.index;
    if (query.startsWith("i=")) { rp.t = f.t; $("slider").value = f.t; }
    const clock = f.clock === "sim" ? "sim time" : "run time";
    text("replay-time", `${clock} ${fmtTime(Math.min(rp.t, f.t_end))} / ${fmtTime(f.t_end)} · event ${f.index + 1}/${f.count}`);
    maybeReloadMap(f.status);
    renderStatus(f.status);
    if (f.path_start === 0) map.setPath(f.path); else map.extendPath(f.path_start, f.path);
    addLog(f.log, true);
  } finally {
    rp.inFlight = false;
    if (rp.pending) { const q = rp.pending; rp.pending = null; fetchReplay(q); }
  }
}

function setupReplay(info) {
  $("replay-bar").hidden = false;
  document.body.classList.add("replay");
  state.replay = { t: 0, tEnd: 0, inFlight: false, pending: null };
  const rp = state.replay;
  const slider = $("slider");
  const seek = (t) => { rp.t = t; fetchReplay(`t=${t}`); };
  slider.oninput = () => seek(Number(slider.value));
  const play = $("play");
  let timer = null;
  const stop = () => { clearInterval(timer); timer = null; play.textContent = "▶ Play"; };
  play.onclick = () => {
    if (timer) return stop();
    play.textContent = "❚❚ Pause";
    if (rp.t >= rp.tEnd) rp.t = 0;
    let last = performance.now();
    timer = setInterval(() => {
      const now = performance.now();
      const t = Math.min(rp.t + ((now - last) / 1000) * Number($("speed").value), rp.tEnd);
      last = now;
      slider.value = t;
      seek(t);
      if (t >= rp.tEnd) stop();
    }, 100);
  };
  fetch("/api/replay?i=999999999999&path_from=0").then((r) => r.json()).then((f) => {
    rp.tEnd = f.t_end;
    slider.max = f.t_end;
    slider.title = f.clock === "sim" ? "the robot's (simulated) time" : "seconds since the run started";
    // `#at=SECONDS` or `#at=end` in the address opens the replay there.
    const at = new URLSearchParams(location.hash.slice(1)).get("at");
    if (at === "end") fetchReplay(`i=${f.count - 1}`);
    else if (at) { slider.value = Number(at) || 0; seek(Number(slider.value)); }
    else fetchReplay("i=0");
  });
  text("conn", `replaying ${info.events} events`);
}

// --- start ----------------------------------------------------------------------------------

async function start() {
  const info = await (await fetch("/api/info")).json();
  state.info = info;
  text("mission-name", info.name || "");
  text("mode", info.mode);
  document.title = `roomtour · ${info.name || "viewer"}`;
  if (info.structure) {
    indexNodes(info.structure, info.structure.name);
    graph.setStructure(info.structure);
  } else {
    graph.setStructure(null);
  }
  if (info.mode === "replay") {
    $("controls").hidden = true;
    setupReplay(info);
  } else {
    setupControls();
    if (!info.controls) $("controls").classList.add("disabled");
    connectLive();
  }
  window.addEventListener("resize", () => state.status && map.render(state.status));
}

start().catch((e) => { text("conn", `failed to start: ${e}`); console.error(e); });
