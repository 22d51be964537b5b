// The operator's page: wires the live stream (stream.js) to the map (map.js), the chart
// (chart.js), the figures, the objects list and the events log, and the controls to the
// REST API. Everything is served by the mission-control binary itself: no other host.

import { Stream } from "./stream.js";
import { MapView, LAYERS, scaleBar } from "./map.js";
import { CoverageChart } from "./chart.js";
import { finite, fmt, pct, duration, rgbCanvas, RAMP_CSS } from "./util.js";
import { showRecordings } from "./recordings.js";
import { showSaved } from "./saved.js";
import { ZoneEditor } from "./zones.js";
import { Corrections } from "./corrections.js";
import { OperatorPanel } from "./goto.js";
import { labelIcon } from "./icons.js";
import { ParametersPanel } from "./parameters.js";

const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.search).get("token");

const ACTIVE = new Set([
  "exploring", "improving", "operator_goal", "returning_home", "paused", "estopped", "faulted",
]);
// The saved-mission button (saved.js), once installed.
let saved = null;
const RUNNING = new Set(["exploring", "improving", "operator_goal", "returning_home"]);
const WEIGHTS = [
  ["lambda_obj", "lambda-obj"],
  ["lambda_map", "lambda-map"],
  ["lambda_dist", "lambda-dist"],
];
const MAX_EVENTS = 50;
// After the operator changes a weight or the speed, the mission messages already on their
// way still carry the old value: do not let them move the control back for this long.
const USER_HOLD_MS = 1500;
const LEGEND_KEY = "mission-control.legend-open";

const app = {
  estop: false,
  state: null,
  busy: false,
  awaitingState: null,
  worldTouched: false,
  speedTouched: false,
  weightsHeldUntil: 0,
  speedHeldUntil: 0,
  worldsLoaded: false,
  world: null,
  resync: false,
  missionId: null,
  selected: null,
  // The strategy presets by name, from the server's hello; null before the first.
  presets: null,
  strategyTouched: false,
  // The mission states in words, by wire name, from the server's hello.
  stateLabels: {},
};

// ---- errors ------------------------------------------------------------------------------

function toast(message, kind = "error") {
  const box = $("toasts");
  const el = document.createElement("div");
  el.className = `toast ${kind}`;
  const text = document.createElement("span");
  text.textContent = message;
  const close = document.createElement("button");
  close.type = "button";
  close.className = "toast-close";
  close.setAttribute("aria-label", "Dismiss");
  close.textContent = "\u00d7";
  close.addEventListener("click", () => el.remove());
  el.append(text, close);
  box.append(el);
  while (box.children.length > 4) box.firstElementChild.remove();
  setTimeout(() => el.remove(), 8000);
}

// ---- REST --------------------------------------------------------------------------------

function authHeaders() {
  return token ? { Authorization: `Bearer ${token}` } : {};
}

/** One API call; resolves to the JSON body (or null), rejects with the server's message. */
async function api(method, path, body) {
  const headers = authHeaders();
  if (body !== undefined) headers["Content-Type"] = "application/json";
  let res;
  try {
    res = await fetch(path, {
      method,
      headers,
      body: body === undefined ? undefined : JSON.stringify(body),
      cache: "no-store",
    });
  } catch (e) {
    throw new Error(`server unreachable (${method} ${path})`);
  }
  const text = await res.text();
  let data = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch {
    data = null;
  }
  if (!res.ok) {
    const msg = data && typeof data.error === "string" ? data.error : `${res.status} ${res.statusText}`;
    throw new Error(`${method} ${path}: ${msg}`);
  }
  return data;
}

async function loadWorlds() {
  let worlds;
  try {
    worlds = await api("GET", "/api/worlds");
  } catch (e) {
    toast(`Cannot list the worlds: ${e.message}`);
    return;
  }
  if (!Array.isArray(worlds)) {
    console.warn("GET /api/worlds: not a list", worlds);
    return;
  }
  const sel = $("world");
  const current = sel.value;
  sel.replaceChildren();
  for (const w of worlds) {
    if (!w || typeof w.name !== "string") continue;
    const o = document.createElement("option");
    o.value = w.name;
    const bits = [];
    if (finite(w.free_area_m2)) bits.push(`${Math.round(w.free_area_m2)} m² of floor`);
    if (finite(w.objects)) bits.push(`${w.objects} objects`);
    if (finite(w.rooms)) bits.push(`${w.rooms} rooms`);
    o.textContent = finite(w.free_area_m2) ? `${w.name} · ${Math.round(w.free_area_m2)} m²` : w.name;
    o.title = bits.join(", ");
    sel.append(o);
  }
  const want = app.worldTouched ? current : app.world || current;
  if ([...sel.options].some((o) => o.value === want)) sel.value = want;
  app.worldsLoaded = sel.options.length > 0;
}

// ---- controls ----------------------------------------------------------------------------

function weightsFromSliders() {
  const w = {};
  for (const [key, id] of WEIGHTS) w[key] = Number($(id).value);
  return w;
}

function setSliders(w) {
  for (const [key, id] of WEIGHTS) {
    if (w && finite(w[key])) $(id).value = String(w[key]);
    $(`${id}-value`).textContent = Number($(id).value).toFixed(2);
  }
}

function speedValue() {
  const v = $("speed").value;
  return v === "max" ? "max" : Number(v);
}

/** Shows a mission's speed in the select, adding an option for a value it lacks. */
function setSpeedSelect(speed) {
  const sel = $("speed");
  const value = finite(speed) ? String(speed) : "max";
  if (![...sel.options].some((o) => o.value === value)) {
    const o = document.createElement("option");
    o.value = value;
    o.textContent = `${value}x`;
    sel.append(o);
  }
  sel.value = value;
}

function updateButtons() {
  const s = app.state;
  const busy = app.busy || app.awaitingState !== null;
  $("start").disabled = busy || ACTIVE.has(s);
  $("continue").disabled = busy;
  saved?.refresh();
  $("pause").disabled = busy || !RUNNING.has(s);
  $("resume").disabled = busy || s !== "paused";
  $("stop").disabled = busy || !ACTIVE.has(s);
  // The emergency stop is never held back by a pending request.
  $("estop").disabled = app.estop;
  $("release").hidden = !app.estop;
  $("release").disabled = busy;
  // World, strategy and seed apply at Start; weights and speed can change on the way.
  for (const id of ["world", "strategy", "seed", "known-map"]) $(id).disabled = ACTIVE.has(s);
  // A saved map's world is the map's.
  if ($("known-map").value) $("world").disabled = true;
}

async function action(path, body) {
  app.busy = true;
  updateButtons();
  const before = app.state;
  try {
    await api("POST", path, body);
    // Keep the buttons off until the stream reports the new state (or a short while); the
    // stream may already have reported it before the reply came.
    if (app.state !== before) return;
    app.awaitingState = before;
    setTimeout(() => {
      if (app.awaitingState === before) {
        app.awaitingState = null;
        updateButtons();
      }
    }, 2000);
  } catch (e) {
    toast(e.message);
  } finally {
    app.busy = false;
    updateButtons();
  }
}

function startMission() {
  const seed = Number($("seed").value);
  if (!Number.isSafeInteger(seed) || seed < 0) {
    toast("The seed must be a whole number, 0 or more.");
    return;
  }
  const world = $("world").value;
  if (!world) {
    toast("No world to start in: the world list has not loaded.");
    return;
  }
  if (!$("strategy").value) {
    toast("No strategy to start with: the server has not sent its presets yet.");
    return;
  }
  const body = {
    world,
    strategy: $("strategy").value,
    ...weightsFromSliders(),
    seed,
    speed: speedValue(),
  };
  // On a saved map the robot drives in that map's world, found there by its first scan.
  const known = $("known-map").value;
  if (known) {
    delete body.world;
    body.known_map = { name: known };
  }
  action("/api/mission/start", body);
}

let weightsTimer = null;
function weightsChanged(immediate) {
  setSliders(null);
  app.weightsHeldUntil = Date.now() + USER_HOLD_MS;
  if (!ACTIVE.has(app.state)) return;
  clearTimeout(weightsTimer);
  // Dragging fires many input events; send the last one.
  const send = () => {
    app.weightsHeldUntil = Date.now() + USER_HOLD_MS;
    api("PATCH", "/api/mission", weightsFromSliders()).catch((e) => toast(e.message));
  };
  if (immediate) send();
  else weightsTimer = setTimeout(send, 200);
}

function installControls() {
  $("start").addEventListener("click", startMission);
  $("known-map").addEventListener("change", () => {
    const o = $("known-map").selectedOptions[0];
    if (o && o.dataset.world) $("world").value = o.dataset.world;
    updateButtons();
  });
  $("pause").addEventListener("click", () => action("/api/mission/pause"));
  $("resume").addEventListener("click", () => action("/api/mission/resume"));
  $("stop").addEventListener("click", () => action("/api/mission/stop"));
  const estop = () => {
    api("POST", "/api/mission/estop").catch((e) => toast(`emergency stop: ${e.message}`));
  };
  $("estop").addEventListener("click", estop);
  // Esc anywhere on the page is the emergency stop too: the safe side of a stray key.
  document.addEventListener("keydown", (e) => {
    if (e.key === "Escape" && !e.repeat) estop();
  });
  $("release").addEventListener("click", () => action("/api/mission/release"));
  $("mission-form").addEventListener("submit", (e) => e.preventDefault());
  $("world").addEventListener("change", () => {
    app.worldTouched = true;
  });
  $("strategy").addEventListener("change", () => {
    app.strategyTouched = true;
    const preset = app.presets && app.presets[$("strategy").value];
    if (preset) setSliders(preset);
  });
  for (const [, id] of WEIGHTS) {
    $(id).addEventListener("input", () => weightsChanged(false));
    $(id).addEventListener("change", () => {
      clearTimeout(weightsTimer);
      weightsChanged(true);
    });
  }
  $("speed").addEventListener("change", () => {
    app.speedTouched = true;
    app.speedHeldUntil = Date.now() + USER_HOLD_MS;
    if (ACTIVE.has(app.state)) {
      api("PATCH", "/api/mission", { speed: speedValue() }).catch((e) => toast(e.message));
    }
  });
  setSliders(null);

  for (const box of document.querySelectorAll("#layers input[data-layer]")) {
    box.addEventListener("change", () => map.setLayer(box.dataset.layer, box.checked));
  }
  // The legend folds away; the page remembers whether it was folded.
  const legend = $("legend");
  try {
    const open = localStorage.getItem(LEGEND_KEY);
    if (open !== null) legend.open = open === "1";
  } catch {
    // storage refused (private mode): the legend starts open
  }
  legend.addEventListener("toggle", () => {
    try {
      localStorage.setItem(LEGEND_KEY, legend.open ? "1" : "0");
    } catch {
      // not remembered
    }
  });
  $("fit").addEventListener("click", () => {
    map.userMoved = false;
    map.fit();
  });

  // A link cannot send the Authorization header: with a token, fetch the file and save it.
  for (const id of ["download-json", "download-pgm", "download-yaml", "download-png", "download-report"]) {
    const a = $(id);
    const path = a.getAttribute("href");
    if (!token) continue;
    a.href = `${path}${path.includes("?") ? "&" : "?"}token=${encodeURIComponent(token)}`;
    a.addEventListener("click", async (e) => {
      e.preventDefault();
      try {
        const res = await fetch(path, { headers: authHeaders(), cache: "no-store" });
        if (!res.ok) {
          let msg = `${res.status} ${res.statusText}`;
          try {
            const j = await res.json();
            if (j && typeof j.error === "string") msg = j.error;
          } catch {
            // not JSON: keep the status line
          }
          throw new Error(`GET ${path}: ${msg}`);
        }
        const url = URL.createObjectURL(await res.blob());
        const tmp = document.createElement("a");
        tmp.href = url;
        tmp.download = a.getAttribute("download") || "map";
        document.body.append(tmp);
        tmp.click();
        tmp.remove();
        setTimeout(() => URL.revokeObjectURL(url), 10000);
      } catch (err) {
        toast(err.message.startsWith("GET") ? err.message : `Download failed: ${err.message}`);
      }
    });
  }
}

// ---- figures -----------------------------------------------------------------------------

function setState(state) {
  const changed = state !== app.state;
  app.state = state;
  const el = $("state");
  // In words (the server's labels); the wire name stays in data-state for styles and tests.
  el.textContent = stateLabel(state);
  el.dataset.state = state;
  document.body.dataset.missionState = state;
  if (changed || app.awaitingState !== null) {
    if (app.awaitingState !== null && app.awaitingState !== state) app.awaitingState = null;
    updateButtons();
  }
}

function stateLabel(state) {
  const label = app.stateLabels[state];
  if (typeof label === "string" && label) return label;
  const words = String(state).replace(/_/g, " ");
  return words.charAt(0).toUpperCase() + words.slice(1);
}

function onMission(m) {
  if (!m || typeof m !== "object") return;
  setState(typeof m.state === "string" ? m.state : "idle");
  const f = m.figures && typeof m.figures === "object" ? m.figures : {};
  $("sim-time").textContent = duration(f.sim_time_s);
  $("path-length").textContent = fmt(f.path_length_m, 1, " m");
  $("decisions").textContent = finite(f.decisions) ? String(f.decisions) : "\u2014";
  $("objects-count").textContent = finite(f.objects) ? String(f.objects) : "\u2014";
  $("laser-coverage").textContent = pct(f.laser_coverage);
  $("camera-coverage").textContent = pct(f.camera_coverage);
  $("camera-known").textContent = pct(f.camera_coverage_of_known);
  $("collisions").textContent = finite(f.collisions) ? String(f.collisions) : "\u2014";

  const w = m.weights && typeof m.weights === "object" ? m.weights : null;
  const speedText = finite(m.speed) ? `${m.speed}x` : "max speed";
  const bits = [];
  if (app.state === "idle") {
    bits.push("no mission yet", `default speed ${speedText}`);
  } else {
    for (const s of [m.world, m.strategy]) if (typeof s === "string" && s) bits.push(s);
    if (finite(m.seed)) bits.push(`seed ${m.seed}`);
    if (w) bits.push(`λ ${fmt(w.lambda_obj, 2)} / ${fmt(w.lambda_map, 2)} / ${fmt(w.lambda_dist, 2)}`);
    bits.push(speedText);
  }
  $("mission-info").textContent = bits.join(" · ");
  // Why a mission failed (stalled, a driver error), when the server says.
  const err = typeof m.error === "string" && m.error ? m.error : "";
  $("mission-error").textContent = err;
  $("mission-error").hidden = !err;
  if (Number.isInteger(m.mission_id)) app.missionId = m.mission_id;
  // Why the mission waits for the robot (a link down, a sensor silent).
  const fault = typeof m.fault === "string" && m.fault ? m.fault : "";
  $("mission-fault").textContent = fault ? `waiting for the robot: ${fault}` : "";
  $("mission-fault").hidden = !fault;
  const estop = m.estop === true;
  if (estop !== app.estop) {
    app.estop = estop;
    document.body.dataset.estop = String(estop);
    updateButtons();
  }
  renderRobot(m.robot);
  zones.update(m.zones, ACTIVE.has(app.state));
  // Corrections are taken while a mission exists, running, paused or over.
  corrections.setActive(app.state !== null && app.state !== "idle");

  const now = Date.now();
  if (typeof m.world === "string" && m.world) {
    app.world = m.world;
    const sel = $("world");
    if ((ACTIVE.has(app.state) || !app.worldTouched) && [...sel.options].some((o) => o.value === m.world)) {
      sel.value = m.world;
    }
  }
  if (ACTIVE.has(app.state)) {
    if (typeof m.strategy === "string" && app.presets && app.presets[m.strategy]) $("strategy").value = m.strategy;
    if (finite(m.seed)) $("seed").value = String(m.seed);
    if (w && now > app.weightsHeldUntil) setSliders(w);
  }
  // The idle mission carries the server's default speed (--speed): adopt it until the
  // operator picks one; during a mission show the mission's own.
  if ("speed" in m && now > app.speedHeldUntil && (ACTIVE.has(app.state) || !app.speedTouched)) {
    setSpeedSelect(m.speed);
  }
  if (m.sample) chart.add(m.sample);
  operator.onMission(m);
  parameters.setActive(ACTIVE.has(app.state));
  parameters.onMission(m);
}

// The robot the server drives and each of its links.
function renderRobot(r) {
  const el = $("robot");
  el.replaceChildren();
  if (!r || typeof r !== "object") return;
  const head = document.createElement("div");
  head.textContent = `${r.name} (${r.driver})`;
  el.append(head);
  for (const d of Array.isArray(r.devices) ? r.devices : []) {
    const row = document.createElement("div");
    row.className = "link";
    row.dataset.state = String(d.state);
    let text = `${d.device}: ${d.state}`;
    if (d.state !== "up" && d.last_error) text += ` (${d.last_error})`;
    if (d.faults > 0) text += ` · ${d.faults} faults`;
    row.textContent = text;
    el.append(row);
  }
}

// ---- objects -----------------------------------------------------------------------------

function renderObjects(list) {
  const ul = $("objects-list");
  const objects = (Array.isArray(list) ? list : []).filter(
    (o) => o && Array.isArray(o.mean) && finite(o.mean[0]) && finite(o.mean[1]),
  );
  $("objects-total").textContent = objects.length ? `${objects.length}` : "";
  const items = [];
  for (const o of objects) {
    const li = document.createElement("li");
    li.className = "object";
    li.tabIndex = 0;
    li.dataset.id = String(o.id);
    if (o.id === app.selected) li.classList.add("selected");
    if (o.confirmed === true) li.classList.add("confirmed");
    // The detection's crop; without one the label's icon (icons.js), or nothing.
    const thumb = rgbCanvas(o.image);
    if (thumb) {
      thumb.className = "thumb";
      li.append(thumb);
    } else {
      const cell = document.createElement("span");
      const icon = labelIcon(o.label);
      cell.className = icon ? "thumb icon" : "thumb none";
      if (icon) cell.append(icon);
      li.append(cell);
    }
    const semi = o.ellipse && finite(o.ellipse.semi_major_m) ? o.ellipse.semi_major_m : null;
    const cells = [
      [`${typeof o.label === "string" ? o.label : "?"}`, "label", `track ${o.id}`],
      [`${o.mean[0].toFixed(2)}, ${o.mean[1].toFixed(2)}`, "num", "position x, y (m)"],
      [semi === null ? "\u2014" : (1000 * semi).toFixed(0), "num", "95 % semi-major axis (mm)"],
      [
        finite(o.hits) ? String(o.hits) : "\u2014",
        "num",
        finite(o.existence_probability)
          ? `detections associated; probability of being an object ${o.existence_probability.toFixed(2)}`
          : "detections associated",
      ],
    ];
    for (const [text, cls, title] of cells) {
      const span = document.createElement("span");
      span.className = cls;
      span.textContent = text;
      span.title = title;
      li.append(span);
    }
    li.append(corrections.objectActions(o));
    const pick = () => {
      app.selected = o.id;
      map.select(o.id);
      map.centerOn(o.mean[0], o.mean[1]);
      for (const other of ul.children) other.classList.toggle("selected", other === li);
    };
    li.addEventListener("click", pick);
    li.addEventListener("keydown", (e) => {
      if (e.key === "Enter" || e.key === " ") {
        e.preventDefault();
        pick();
      }
    });
    items.push(li);
  }
  if (!items.length) {
    const li = document.createElement("li");
    li.className = "empty muted";
    li.textContent = "No object on the map yet.";
    items.push(li);
  }
  ul.replaceChildren(...items);
}

// ---- events ------------------------------------------------------------------------------

function addEvent(m) {
  const ol = $("events-list");
  const li = document.createElement("li");
  const kind = typeof m.kind === "string" ? m.kind : "event";
  li.className = `ev ev-${kind.replace(/[^a-z_]/g, "")}`;
  if (typeof m.source === "string") li.dataset.source = m.source;
  const t = document.createElement("span");
  t.className = "ev-t";
  t.textContent = finite(m.t) ? `${m.t.toFixed(1)} s` : "";
  const k = document.createElement("span");
  k.className = "ev-kind";
  k.textContent = kind.replace(/_/g, " ");
  const msg = document.createElement("span");
  msg.className = "ev-msg";
  msg.textContent = typeof m.message === "string" ? m.message : "";
  li.append(t, k, msg);
  ol.prepend(li);
  while (ol.children.length > MAX_EVENTS) ol.lastElementChild.remove();
  if (kind === "resync") app.resync = true;
}

// ---- the stream --------------------------------------------------------------------------

const handlers = {
  hello(m) {
    applyConfig(m.config);
  },
  snapshot(m) {
    // A snapshot replaces everything. The same mission again (a resync, a reconnection)
    // keeps the operator's view; a new mission, or a first connection, frames the new map.
    const id = m.mission && Number.isInteger(m.mission.mission_id) ? m.mission.mission_id : null;
    const sameMission = id !== null ? id === app.missionId : app.resync;
    const keepView = sameMission && map.userMoved;
    app.resync = false;
    map.reset();
    map.userMoved = keepView;
    map.setGrid(m.grid);
    map.setPose(m.pose);
    map.setTrail(m.trail);
    map.setDecision(m.decision);
    map.setPath(m.path);
    map.setObjects(m.objects);
    map.setRooms(m.rooms);
    corrections.setRooms(m.rooms);
    renderObjects(m.objects);
    chart.reset(m.series);
    // The mission's latest events (oldest first), so that a page opened mid-mission or
    // after it shows what happened before: the list is the server's history again.
    if (Array.isArray(m.events)) {
      $("events-list").replaceChildren();
      for (const e of m.events) addEvent(e);
    }
    onMission(m.mission);
    if (!map.userMoved) map.fit();
  },
  snapshot_done() {
    map.dirty = true;
  },
  grid(m) {
    map.setGrid(m);
  },
  pose(m) {
    map.setPose(m);
  },
  trail(m) {
    map.appendTrail(m.points);
  },
  trail_moved(m) {
    map.setTrail(m.points);
  },
  decision(m) {
    map.setDecision(m);
  },
  path(m) {
    map.setPath(m.points);
  },
  objects(m) {
    map.setObjects(m.objects);
    renderObjects(m.objects);
  },
  rooms(m) {
    map.setRooms(m);
    corrections.setRooms(m);
  },
  mission(m) {
    onMission(m);
  },
  event(m) {
    addEvent(m);
  },
};

const CONNECTION_TEXT = {
  connecting: () => "connecting",
  live: () => "live",
  reconnecting: (d) => `reconnecting in ${Math.ceil(d.retryIn || 0)} s`,
  offline: (d) => (d.retryIn > 0 ? `offline · retry in ${Math.ceil(d.retryIn)} s` : "offline · retrying"),
};

function onConnection(state, detail) {
  document.body.dataset.connection = state;
  $("connection").dataset.state = state;
  const text = (CONNECTION_TEXT[state] || (() => state))(detail || {});
  $("connection-text").textContent = text;
  $("connection").title = detail && detail.server ? `Live stream from ${detail.server}` : "Live stream";
  if (state === "live" && !app.worldsLoaded) loadWorlds();
}

// ---- the server's config ---------------------------------------------------------------

// What the server says about itself in the stream's hello: the strategy presets (the
// engine's), the robot's size and camera, the colours it shares with the PNG snapshots.
function applyConfig(c) {
  if (!c || typeof c !== "object") {
    console.warn("hello without a config", c);
    return;
  }
  const first = app.presets === null;
  const presets = {};
  for (const p of Array.isArray(c.presets) ? c.presets : []) {
    if (p && typeof p.name === "string" && p.weights && typeof p.weights === "object") {
      presets[p.name] = p.weights;
    }
  }
  app.presets = presets;
  const sel = $("strategy");
  const current = sel.value;
  sel.replaceChildren();
  for (const name of Object.keys(presets)) {
    const o = document.createElement("option");
    o.value = name;
    o.textContent = name;
    sel.append(o);
  }
  // A reconnection keeps the operator's pick; a mission's own comes with its snapshot.
  const want = app.strategyTouched && presets[current] ? current : c.default_strategy;
  if (presets[want]) sel.value = want;
  if (first && !ACTIVE.has(app.state) && presets[sel.value]) setSliders(presets[sel.value]);
  map.setConfig(c);
  if (c.state_labels && typeof c.state_labels === "object") {
    app.stateLabels = { ...c.state_labels };
    if (app.state !== null) $("state").textContent = stateLabel(app.state);
  }
  parameters.setInfos(c.parameters);
  const colours = (c.palette && c.palette.dominant) || {};
  for (const el of document.querySelectorAll(".legend [data-dominant]")) {
    const colour = colours[el.dataset.dominant];
    if (typeof colour === "string") el.style.borderColor = colour;
  }
}

// ---- start -------------------------------------------------------------------------------

const map = new MapView($("map"), {
  onRender(view) {
    const bar = scaleBar(view.view.scale);
    $("scalebar-bar").style.width = `${bar.px.toFixed(0)}px`;
    $("scalebar-text").textContent = bar.metres >= 1 ? `${bar.metres} m` : `${Math.round(bar.metres * 100)} cm`;
    $("map-empty").hidden = view.hasMap;
    if (view.hasMap && document.body.dataset.mapDrawn !== "1") document.body.dataset.mapDrawn = "1";
  },
  onCursor(x, y) {
    $("cursor-pos").textContent = finite(x) ? `x ${x.toFixed(2)}  y ${y.toFixed(2)} m` : "";
  },
});
const chart = new CoverageChart($("chart"));
const zones = new ZoneEditor(map, {
  api,
  toast,
  els: {
    list: $("zones-list"),
    kind: $("zone-kind"),
    draw: $("zone-draw"),
    cancel: $("zone-cancel"),
    hint: $("zone-hint"),
  },
});
const corrections = new Corrections(map, {
  api,
  toast,
  els: {
    list: $("rooms-list"),
    hint: $("room-hint"),
    tools: {
      name: $("room-name-tool"),
      merge: $("room-merge-tool"),
      split: $("room-split-tool"),
      cancel: $("room-tool-cancel"),
    },
    relabel: { form: $("relabel-form"), input: $("relabel-input"), what: $("relabel-what"), cancel: $("relabel-cancel") },
    rename: { form: $("room-name-form"), input: $("room-name-input"), what: $("room-name-what"), cancel: $("room-name-cancel") },
  },
});
const operator = new OperatorPanel({
  map,
  api,
  toast,
  elements: {
    gotoMode: $("goto-mode"),
    homeMode: $("home-mode"),
    poseMode: $("pose-mode"),
    cancel: $("goto-cancel"),
    explore: $("explore"),
    returnHome: $("return-home"),
    status: $("goto-status"),
  },
});
const parameters = new ParametersPanel({ api, toast, list: $("parameters-list") });
document.querySelector(".legend .ramp").style.background = RAMP_CSS;
for (const l of LAYERS) {
  if (!document.querySelector(`#layers input[data-layer="${l}"]`)) console.warn(`no toggle for layer ${l}`);
}

// For the browser tests and the console: the map's view (toScreen, pose, trail).
window.missionControl = { map };

installControls();
renderObjects([]);
chart.reset([]);
updateButtons();
loadWorlds();
showRecordings($("recordings-list"), $("recordings-note"), token, authHeaders());
saved = showSaved($("continue"), $("known-map"), authHeaders(), () => ACTIVE.has(app.state), (name) =>
  action("/api/mission/continue", { name }),
);

const wsUrl = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws${
  token ? `?token=${encodeURIComponent(token)}` : ""
}`;
new Stream(wsUrl, {
  onState: onConnection,
  onMessage(msg) {
    const h = handlers[msg.type];
    if (h) h(msg); // unknown types (newer servers) are ignored
  },
  onTile(tile) {
    map.applyTile(tile);
  },
}).start();
