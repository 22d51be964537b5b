// The live map: occupancy and view-map layers in an offscreen image updated tile by tile,
// and everything else (rooms, frontiers, candidates, robot, objects) drawn over it in screen
// space each frame. World y is up; the screen's is down, so every world point goes through
// toScreen() and the grid image through a y-flipped transform.

import { finite, points, scoreColor, roomColor } from "./util.js";

const UNKNOWN = [59, 64, 72, 255];
const FREE = [211, 216, 223, 255];
const OCCUPIED = [5, 6, 8, 255];
const SEEN_FREE = [165, 205, 238, 255];
const SEEN_UNKNOWN = [62, 98, 132, 255];
const SEEN_ALONE = [110, 175, 230, 150]; // view-map shown without the grid under it
const CLEAR = [0, 0, 0, 0];

const FRONTIER = "#e040fb";
const TOUR = "#ff9800";
const TRAJECTORY = "#ffb347";
const PATH = "#3ddc84";
const GOAL = "#3ddc84";
const ROBOT = "#00e5ff";
const OBJECT = "#ffd600";
// A candidate whose `dominant` the server gave no colour for.
const NO_DOMINANT = "#888";

const MIN_SCALE = 2; // px per metre
const MAX_SCALE = 2000;

// Packs RGBA bytes the way this machine's Uint32Array reads them (endianness-independent).
function pack(rgba) {
  const b = new Uint8ClampedArray(rgba);
  return new Uint32Array(b.buffer)[0];
}
const PX = {
  unknown: pack(UNKNOWN),
  free: pack(FREE),
  occupied: pack(OCCUPIED),
  seenFree: pack(SEEN_FREE),
  seenUnknown: pack(SEEN_UNKNOWN),
  seenAlone: pack(SEEN_ALONE),
  clear: pack(CLEAR),
};

export const LAYERS = [
  "grid",
  "viewmap",
  "frontiers",
  "tour",
  "rooms",
  "trajectory",
  "path",
  "candidates",
  "objects",
];

export class MapView {
  constructor(canvas, { onRender, onCursor } = {}) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.onRender = onRender || (() => {});
    this.onCursor = onCursor || (() => {});
    this.layers = Object.fromEntries(LAYERS.map((l) => [l, true]));
    // View: the world point at the canvas centre and pixels per metre (CSS pixels).
    this.view = { cx: 0, cy: 0, scale: 40 };
    this.userMoved = false;
    this.selectedObject = null;
    // From the server (the stream's hello): the robot's size and camera, and the colours of
    // candidates by dominant criterion. No robot is drawn before it.
    this.robot = null;
    this.dominantColours = {};
    this.dirty = true;
    // Drawn over the map's layers, each `(ctx, view)` (zones.js: the zones; goto.js: home and
    // the operator's goal).
    this.overlays = [];
    this.reset();
    this.installInput();
    new ResizeObserver(() => this.resize()).observe(canvas);
    this.resize();
    const frame = () => {
      if (this.dirty) {
        this.dirty = false;
        try {
          this.render();
        } catch (e) {
          console.error("map render failed", e);
        }
      }
      requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);
  }

  /** A snapshot: forget everything. */
  reset() {
    this.geom = null;
    this.occ = null;
    this.seen = null;
    this.image = null;
    this.imageCtx = null;
    this.imageData = null;
    this.pixels = null;
    this.tilesApplied = 0;
    this.pose = null;
    this.trail = [];
    this.path = [];
    this.decision = null;
    this.objects = [];
    this.rooms = { rooms: [], doors: [] };
    this.userMoved = false;
    this.dirty = true;
  }

  get hasMap() {
    return this.geom !== null && this.tilesApplied > 0;
  }

  /** New grid geometry: reallocate, keeping what the old grid knew where the cells line up. */
  setGrid(g) {
    if (!g || typeof g !== "object") {
      this.geom = null;
      return;
    }
    const width = g.width | 0;
    const height = g.height | 0;
    const res = Number(g.resolution_m);
    const origin = Array.isArray(g.origin_m) ? g.origin_m.map(Number) : null;
    const tileSize = g.tile_size | 0;
    if (width <= 0 || height <= 0 || width * height > 64e6 || !(res > 0) ||
        !origin || !finite(origin[0]) || !finite(origin[1]) || tileSize <= 0) {
      // An empty grid (no mission yet) or nonsense: no map until a good one arrives.
      if (width !== 0 || height !== 0) console.warn("grid geometry ignored", g);
      this.geom = null;
      this.occ = this.seen = null;
      this.dirty = true;
      return;
    }
    const old = this.geom;
    const oldOcc = this.occ;
    const oldSeen = this.seen;
    const occ = new Uint8Array(width * height).fill(255);
    const seen = new Uint8Array(width * height);
    if (old && oldOcc && Math.abs(old.res - res) < 1e-9) {
      // Grids grow by whole cells; copy the old cells so the map does not blink while the
      // server resends every tile.
      const dx = Math.round((old.ox - origin[0]) / res);
      const dy = Math.round((old.oy - origin[1]) / res);
      for (let j = 0; j < old.height; j++) {
        const nj = j + dy;
        if (nj < 0 || nj >= height) continue;
        const i0 = Math.max(0, -dx);
        const i1 = Math.min(old.width, width - dx);
        if (i1 <= i0) continue;
        occ.set(oldOcc.subarray(j * old.width + i0, j * old.width + i1), nj * width + i0 + dx);
        seen.set(oldSeen.subarray(j * old.width + i0, j * old.width + i1), nj * width + i0 + dx);
      }
    }
    this.geom = { width, height, res, ox: origin[0], oy: origin[1], tileSize };
    this.occ = occ;
    this.seen = seen;
    this.image = document.createElement("canvas");
    this.image.width = width;
    this.image.height = height;
    this.imageCtx = this.image.getContext("2d");
    this.imageData = this.imageCtx.createImageData(width, height);
    this.pixels = new Uint32Array(this.imageData.data.buffer);
    this.recolor(0, 0, width, height);
    if (!this.userMoved) this.fit();
    this.dirty = true;
  }

  applyTile(t) {
    const g = this.geom;
    if (!g) return; // tiles before any geometry: nothing to put them in
    if (t.layer !== 0 && t.layer !== 1) {
      console.warn(`tile of unknown layer ${t.layer} skipped`);
      return;
    }
    const x0 = t.tx * g.tileSize;
    const y0 = t.ty * g.tileSize;
    // Clip to the grid: a tile from an older geometry must not write out of bounds.
    const w = Math.min(t.width, g.width - x0);
    const h = Math.min(t.height, g.height - y0);
    if (w <= 0 || h <= 0) {
      console.warn(`tile ${t.tx},${t.ty} outside the ${g.width}x${g.height} grid skipped`);
      return;
    }
    const dst = t.layer === 0 ? this.occ : this.seen;
    for (let r = 0; r < h; r++) {
      const src = t.cells.subarray(r * t.width, r * t.width + w);
      dst.set(src, (y0 + r) * g.width + x0);
    }
    this.recolor(x0, y0, w, h);
    this.tilesApplied += 1;
    this.dirty = true;
  }

  /** Recomputes the image pixels of a cell rectangle from both layers and the toggles. */
  recolor(x0, y0, w, h) {
    const g = this.geom;
    if (!g || !this.pixels) return;
    const showGrid = this.layers.grid;
    const showSeen = this.layers.viewmap;
    const px = this.pixels;
    for (let j = y0; j < y0 + h; j++) {
      // Image row j holds cell row j: the y-flipped transform puts row 0 at the bottom.
      let k = j * g.width + x0;
      for (let i = 0; i < w; i++, k++) {
        const o = this.occ[k];
        const s = showSeen && this.seen[k] === 1;
        let c;
        if (!showGrid) c = s ? PX.seenAlone : PX.clear;
        else if (o > 100) c = s ? PX.seenUnknown : PX.unknown;
        else if (o >= 50) c = PX.occupied;
        else c = s ? PX.seenFree : PX.free;
        px[k] = c;
      }
    }
    this.imageCtx.putImageData(this.imageData, 0, 0, x0, y0, w, h);
  }

  setLayer(name, on) {
    if (!(name in this.layers)) return;
    this.layers[name] = on;
    if ((name === "grid" || name === "viewmap") && this.geom) {
      this.recolor(0, 0, this.geom.width, this.geom.height);
    }
    this.dirty = true;
  }

  /** The server's config (hello): `robot` and `palette`; a bad field leaves what was there. */
  setConfig(c) {
    const r = c && c.robot;
    if (r && r.radius_m > 0 && r.camera_hfov_rad > 0 && r.camera_range_m > 0) {
      this.robot = { radiusM: r.radius_m, hfovRad: r.camera_hfov_rad, rangeM: r.camera_range_m };
    } else {
      console.warn("robot shape ignored", r);
    }
    const d = c && c.palette && c.palette.dominant;
    if (d && typeof d === "object") this.dominantColours = { ...d };
    this.dirty = true;
  }

  setPose(p) {
    if (p && finite(p.x) && finite(p.y) && finite(p.theta)) {
      this.pose = { x: p.x, y: p.y, theta: p.theta, pan: finite(p.pan_rad) ? p.pan_rad : 0 };
    } else {
      this.pose = null;
    }
    this.dirty = true;
  }

  setTrail(pts) {
    this.trail = points(pts);
    this.dirty = true;
  }

  appendTrail(pts) {
    for (const p of points(pts)) this.trail.push(p);
    this.dirty = true;
  }

  setPath(pts) {
    this.path = points(pts);
    this.dirty = true;
  }

  setDecision(d) {
    if (!d || typeof d !== "object") {
      this.decision = null;
      this.dirty = true;
      return;
    }
    const cands = (Array.isArray(d.candidates) ? d.candidates : []).filter(
      (c) => c && finite(c.x) && finite(c.y),
    );
    const scores = cands.map((c) => c.score).filter(finite);
    const lo = scores.length ? Math.min(...scores) : 0;
    const hi = scores.length ? Math.max(...scores) : 1;
    const chosenIndex = Number.isInteger(d.chosen) ? d.chosen : -1;
    const chosen = chosenIndex >= 0 && chosenIndex < (d.candidates || []).length
      ? d.candidates[chosenIndex]
      : null;
    const goal = d.goal && finite(d.goal.x) && finite(d.goal.y) ? d.goal : null;
    const frontiers = (Array.isArray(d.frontiers) ? d.frontiers : []).map(points);
    const tour = points(Array.isArray(d.tour) ? d.tour : []);
    this.decision = { cands, lo, hi, chosen, goal, frontiers, tour };
    this.dirty = true;
  }

  setObjects(list) {
    this.objects = (Array.isArray(list) ? list : []).filter(
      (o) => o && Array.isArray(o.mean) && finite(o.mean[0]) && finite(o.mean[1]),
    );
    this.dirty = true;
  }

  setRooms(r) {
    const rooms = r && Array.isArray(r.rooms) ? r.rooms.filter((x) => x && typeof x === "object") : [];
    const doors = r && Array.isArray(r.doors) ? r.doors.filter((x) => x && typeof x === "object") : [];
    this.rooms = { rooms, doors };
    this.dirty = true;
  }

  select(id) {
    this.selectedObject = id;
    this.dirty = true;
  }

  // ---- view ------------------------------------------------------------------------------

  resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = Math.max(1, Math.round(this.canvas.clientWidth * dpr));
    const h = Math.max(1, Math.round(this.canvas.clientHeight * dpr));
    if (this.canvas.width !== w || this.canvas.height !== h) {
      this.canvas.width = w;
      this.canvas.height = h;
    }
    if (!this.userMoved) this.fit();
    this.dirty = true;
  }

  size() {
    return { w: this.canvas.clientWidth || 1, h: this.canvas.clientHeight || 1 };
  }

  toScreen(x, y) {
    const { w, h } = this.size();
    const v = this.view;
    return [w / 2 + (x - v.cx) * v.scale, h / 2 - (y - v.cy) * v.scale];
  }

  toWorld(sx, sy) {
    const { w, h } = this.size();
    const v = this.view;
    return [v.cx + (sx - w / 2) / v.scale, v.cy - (sy - h / 2) / v.scale];
  }

  /** Frames the known map (or, without one, what the robot has done) in the window. */
  fit() {
    let box = null;
    const g = this.geom;
    if (g) {
      box = [g.ox, g.oy, g.ox + g.width * g.res, g.oy + g.height * g.res];
    } else {
      const pts = this.trail.slice();
      if (this.pose) pts.push([this.pose.x, this.pose.y]);
      if (pts.length) {
        box = [Infinity, Infinity, -Infinity, -Infinity];
        for (const [x, y] of pts) {
          box = [Math.min(box[0], x - 3), Math.min(box[1], y - 3), Math.max(box[2], x + 3), Math.max(box[3], y + 3)];
        }
      }
    }
    if (!box) return;
    const { w, h } = this.size();
    const margin = 24;
    const bw = Math.max(box[2] - box[0], 1);
    const bh = Math.max(box[3] - box[1], 1);
    const scale = Math.min((w - 2 * margin) / bw, (h - 2 * margin) / bh);
    this.view = {
      cx: (box[0] + box[2]) / 2,
      cy: (box[1] + box[3]) / 2,
      scale: clamp(scale, MIN_SCALE, MAX_SCALE),
    };
    this.dirty = true;
  }

  centerOn(x, y, minScale = 80) {
    if (!finite(x) || !finite(y)) return;
    this.view.cx = x;
    this.view.cy = y;
    this.view.scale = clamp(Math.max(this.view.scale, minScale), MIN_SCALE, MAX_SCALE);
    this.userMoved = true;
    this.dirty = true;
  }

  installInput() {
    const c = this.canvas;
    let drag = null;
    c.addEventListener("pointerdown", (e) => {
      if (e.button !== 0) return;
      drag = { x: e.clientX, y: e.clientY, cx: this.view.cx, cy: this.view.cy };
      c.setPointerCapture(e.pointerId);
      c.classList.add("dragging");
    });
    c.addEventListener("pointermove", (e) => {
      const r = c.getBoundingClientRect();
      const [wx, wy] = this.toWorld(e.clientX - r.left, e.clientY - r.top);
      this.onCursor(wx, wy);
      if (!drag) return;
      this.view.cx = drag.cx - (e.clientX - drag.x) / this.view.scale;
      this.view.cy = drag.cy + (e.clientY - drag.y) / this.view.scale;
      this.userMoved = true;
      this.dirty = true;
    });
    const end = (e) => {
      drag = null;
      c.classList.remove("dragging");
      if (c.hasPointerCapture(e.pointerId)) c.releasePointerCapture(e.pointerId);
    };
    c.addEventListener("pointerup", end);
    c.addEventListener("pointercancel", end);
    c.addEventListener("pointerleave", () => this.onCursor(null, null));
    c.addEventListener(
      "wheel",
      (e) => {
        e.preventDefault();
        const r = c.getBoundingClientRect();
        const sx = e.clientX - r.left;
        const sy = e.clientY - r.top;
        // Zoom about the cursor: the world point under it stays under it.
        const [wx, wy] = this.toWorld(sx, sy);
        const unit = e.deltaMode === 1 ? 16 : e.deltaMode === 2 ? 400 : 1;
        const factor = Math.exp(-e.deltaY * unit * 0.0015);
        const scale = clamp(this.view.scale * factor, MIN_SCALE, MAX_SCALE);
        const { w, h } = this.size();
        this.view.scale = scale;
        this.view.cx = wx - (sx - w / 2) / scale;
        this.view.cy = wy + (sy - h / 2) / scale;
        this.userMoved = true;
        this.dirty = true;
      },
      { passive: false },
    );
  }

  // ---- drawing ---------------------------------------------------------------------------

  render() {
    const ctx = this.ctx;
    const dpr = window.devicePixelRatio || 1;
    const { w, h } = this.size();
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.fillStyle = "#14171c";
    ctx.fillRect(0, 0, w, h);
    const v = this.view;
    const g = this.geom;

    if (g && this.image && (this.layers.grid || this.layers.viewmap)) {
      // World to screen with y flipped, so image row 0 (cell row 0) lands at the bottom.
      ctx.save();
      ctx.setTransform(
        dpr * v.scale, 0, 0, -dpr * v.scale,
        dpr * (w / 2 - v.cx * v.scale), dpr * (h / 2 + v.cy * v.scale),
      );
      ctx.imageSmoothingEnabled = false;
      ctx.drawImage(this.image, g.ox, g.oy, g.width * g.res, g.height * g.res);
      ctx.restore();
    }

    if (this.layers.rooms) this.drawRooms();
    if (this.layers.frontiers) this.drawFrontiers();
    if (this.layers.tour) this.drawTour();
    if (this.layers.trajectory) this.drawPolyline(this.trail, TRAJECTORY, 1.6, []);
    if (this.layers.path) this.drawPolyline(this.path, PATH, 2, [6, 4]);
    if (this.layers.candidates) this.drawCandidates();
    this.drawGoal();
    if (this.layers.objects) this.drawObjects();
    for (const draw of this.overlays) draw(ctx, this);
    this.drawRobot();
    if (this.layers.rooms) this.drawRoomLabels();

    this.onRender(this);
  }

  drawPolyline(pts, color, width, dash) {
    if (pts.length < 2) return;
    const ctx = this.ctx;
    ctx.save();
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.lineJoin = "round";
    ctx.lineCap = "round";
    ctx.setLineDash(dash);
    ctx.beginPath();
    let [sx, sy] = this.toScreen(pts[0][0], pts[0][1]);
    ctx.moveTo(sx, sy);
    for (let i = 1; i < pts.length; i++) {
      [sx, sy] = this.toScreen(pts[i][0], pts[i][1]);
      ctx.lineTo(sx, sy);
    }
    ctx.stroke();
    ctx.restore();
  }

  drawRooms() {
    const ctx = this.ctx;
    ctx.save();
    for (const room of this.rooms.rooms) {
      const outline = points(room.outline_m);
      if (outline.length < 3) continue;
      const col = roomColor(room.id);
      ctx.beginPath();
      outline.forEach(([x, y], i) => {
        const [sx, sy] = this.toScreen(x, y);
        if (i === 0) ctx.moveTo(sx, sy);
        else ctx.lineTo(sx, sy);
      });
      ctx.closePath();
      ctx.fillStyle = col(0.16);
      ctx.fill();
      ctx.strokeStyle = col(0.85);
      ctx.lineWidth = 1.5;
      ctx.stroke();
    }
    for (const door of this.rooms.doors) {
      const c = door.center_m;
      if (!Array.isArray(c) || !finite(c[0]) || !finite(c[1])) continue;
      const [sx, sy] = this.toScreen(c[0], c[1]);
      const r = Math.max(3, (finite(door.width_m) ? door.width_m / 2 : 0.4) * this.view.scale);
      ctx.beginPath();
      ctx.arc(sx, sy, r, 0, 2 * Math.PI);
      ctx.setLineDash([3, 3]);
      ctx.strokeStyle = "rgba(255,255,255,0.75)";
      ctx.lineWidth = 1;
      ctx.stroke();
      ctx.setLineDash([]);
      // A door: a small white diamond at its centre.
      ctx.beginPath();
      ctx.moveTo(sx, sy - 5);
      ctx.lineTo(sx + 5, sy);
      ctx.lineTo(sx, sy + 5);
      ctx.lineTo(sx - 5, sy);
      ctx.closePath();
      ctx.fillStyle = "#ffffff";
      ctx.fill();
      ctx.strokeStyle = "#101215";
      ctx.stroke();
    }
    ctx.restore();
  }

  drawRoomLabels() {
    const ctx = this.ctx;
    ctx.save();
    ctx.font = "600 12px system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif";
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    for (const room of this.rooms.rooms) {
      const c = room.centroid_m;
      if (!Array.isArray(c) || !finite(c[0]) || !finite(c[1])) continue;
      const [sx, sy] = this.toScreen(c[0], c[1]);
      const kind = typeof room.kind === "string" ? room.kind : "room";
      const area = finite(room.area_m2) ? ` · ${room.area_m2.toFixed(1)} m²` : "";
      // The operator's name where there is one (corrections.js).
      const title = typeof room.name === "string" && room.name ? room.name : `${kind} ${room.id}`;
      haloText(ctx, `${title}${area}`, sx, sy, roomColor(room.id)(1));
    }
    ctx.restore();
  }

  drawFrontiers() {
    const d = this.decision;
    if (!d || !d.frontiers.length) return;
    const ctx = this.ctx;
    const res = this.geom ? this.geom.res : 0.05;
    const size = Math.max(1.5, res * this.view.scale);
    ctx.save();
    ctx.fillStyle = FRONTIER;
    for (const region of d.frontiers) {
      for (const [x, y] of region) {
        const [sx, sy] = this.toScreen(x, y);
        ctx.fillRect(sx - size / 2, sy - size / 2, size, size);
      }
    }
    ctx.restore();
  }

  // The global tour: a dashed line from the robot through the stops, the first one larger.
  drawTour() {
    const d = this.decision;
    if (!d || !d.tour.length) return;
    const ctx = this.ctx;
    ctx.save();
    ctx.strokeStyle = TOUR;
    ctx.fillStyle = TOUR;
    ctx.lineWidth = 1.5;
    ctx.setLineDash([6, 4]);
    ctx.beginPath();
    if (this.pose) {
      const [rx, ry] = this.toScreen(this.pose.x, this.pose.y);
      ctx.moveTo(rx, ry);
    }
    for (const [x, y] of d.tour) {
      const [sx, sy] = this.toScreen(x, y);
      ctx.lineTo(sx, sy);
    }
    ctx.stroke();
    ctx.setLineDash([]);
    d.tour.forEach(([x, y], i) => {
      const [sx, sy] = this.toScreen(x, y);
      ctx.beginPath();
      ctx.arc(sx, sy, i === 0 ? 5 : 3, 0, 2 * Math.PI);
      ctx.fill();
    });
    ctx.restore();
  }

  drawCandidates() {
    const d = this.decision;
    if (!d) return;
    const ctx = this.ctx;
    const span = d.hi - d.lo;
    ctx.save();
    for (const c of d.cands) {
      const [sx, sy] = this.toScreen(c.x, c.y);
      const t = finite(c.score) ? (span > 0 ? (c.score - d.lo) / span : 1) : 0;
      if (finite(c.theta)) {
        ctx.beginPath();
        ctx.moveTo(sx, sy);
        ctx.lineTo(sx + 9 * Math.cos(c.theta), sy - 9 * Math.sin(c.theta));
        ctx.strokeStyle = "rgba(255,255,255,0.55)";
        ctx.lineWidth = 1;
        ctx.stroke();
      }
      ctx.beginPath();
      ctx.arc(sx, sy, 4, 0, 2 * Math.PI);
      ctx.fillStyle = scoreColor(t);
      ctx.fill();
      // The dominant criterion as the ring's colour (paper, Fig. 4).
      ctx.lineWidth = 1.8;
      ctx.strokeStyle = this.dominantColours[c.dominant] || NO_DOMINANT;
      ctx.stroke();
    }
    const ch = d.chosen;
    if (ch && finite(ch.x) && finite(ch.y)) {
      const [sx, sy] = this.toScreen(ch.x, ch.y);
      ctx.beginPath();
      ctx.arc(sx, sy, 10, 0, 2 * Math.PI);
      ctx.strokeStyle = "#ffffff";
      ctx.lineWidth = 2.5;
      ctx.stroke();
    }
    ctx.restore();
  }

  drawGoal() {
    const g = this.decision && this.decision.goal;
    if (!g) return;
    const ctx = this.ctx;
    const [sx, sy] = this.toScreen(g.x, g.y);
    ctx.save();
    ctx.strokeStyle = GOAL;
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.arc(sx, sy, 7, 0, 2 * Math.PI);
    ctx.moveTo(sx - 12, sy);
    ctx.lineTo(sx + 12, sy);
    ctx.moveTo(sx, sy - 12);
    ctx.lineTo(sx, sy + 12);
    ctx.stroke();
    if (finite(g.theta)) {
      ctx.beginPath();
      ctx.moveTo(sx, sy);
      ctx.lineTo(sx + 20 * Math.cos(g.theta), sy - 20 * Math.sin(g.theta));
      ctx.lineWidth = 3;
      ctx.stroke();
    }
    ctx.restore();
  }

  drawObjects() {
    const ctx = this.ctx;
    const s = this.view.scale;
    ctx.save();
    ctx.font = "12px system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif";
    ctx.textBaseline = "middle";
    for (const o of this.objects) {
      const [sx, sy] = this.toScreen(o.mean[0], o.mean[1]);
      const selected = o.id === this.selectedObject;
      const e = o.ellipse;
      if (e && finite(e.semi_major_m) && finite(e.semi_minor_m)) {
        const c = Array.isArray(e.center) && finite(e.center[0]) && finite(e.center[1]) ? e.center : o.mean;
        const [ex, ey] = this.toScreen(c[0], c[1]);
        const angle = finite(e.angle_rad) ? e.angle_rad : 0;
        ctx.beginPath();
        // Screen y is down, so a counter-clockwise world angle is a clockwise screen one.
        ctx.ellipse(ex, ey, Math.max(0.5, e.semi_major_m * s), Math.max(0.5, e.semi_minor_m * s),
          -angle, 0, 2 * Math.PI);
        ctx.fillStyle = "rgba(255,214,0,0.18)";
        ctx.fill();
        ctx.strokeStyle = OBJECT;
        ctx.lineWidth = 1.5;
        ctx.stroke();
      }
      // A marker of fixed size, since most ellipses are a couple of centimetres.
      ctx.beginPath();
      ctx.rect(sx - 3, sy - 3, 6, 6);
      ctx.fillStyle = selected ? "#ffffff" : OBJECT;
      ctx.fill();
      ctx.strokeStyle = "#101215";
      ctx.lineWidth = 1;
      ctx.stroke();
      if (selected) {
        ctx.beginPath();
        ctx.arc(sx, sy, 12, 0, 2 * Math.PI);
        ctx.strokeStyle = "#ffffff";
        ctx.lineWidth = 2;
        ctx.stroke();
      }
      const label = typeof o.label === "string" ? o.label : "?";
      ctx.textAlign = "left";
      haloText(ctx, `${label} ${o.id}`, sx + 7, sy - 8, selected ? "#ffffff" : "#ffe57f");
    }
    ctx.restore();
  }

  drawRobot() {
    const p = this.pose;
    const robot = this.robot;
    if (!p || !robot) return;
    const ctx = this.ctx;
    const s = this.view.scale;
    const [sx, sy] = this.toScreen(p.x, p.y);
    ctx.save();
    // Camera field of view: pan is relative to the heading; screen angles go clockwise.
    const a = p.theta + p.pan;
    const half = robot.hfovRad / 2;
    ctx.beginPath();
    ctx.moveTo(sx, sy);
    ctx.arc(sx, sy, robot.rangeM * s, -(a + half), -(a - half));
    ctx.closePath();
    ctx.fillStyle = "rgba(255,230,120,0.16)";
    ctx.fill();
    ctx.strokeStyle = "rgba(255,230,120,0.7)";
    ctx.lineWidth = 1;
    ctx.stroke();

    const r = Math.max(5, robot.radiusM * s);
    ctx.beginPath();
    ctx.arc(sx, sy, r, 0, 2 * Math.PI);
    ctx.fillStyle = "rgba(0,229,255,0.35)";
    ctx.fill();
    ctx.strokeStyle = ROBOT;
    ctx.lineWidth = 2;
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(sx, sy);
    ctx.lineTo(sx + r * 1.6 * Math.cos(p.theta), sy - r * 1.6 * Math.sin(p.theta));
    ctx.strokeStyle = "#ffffff";
    ctx.lineWidth = 2.5;
    ctx.stroke();
    ctx.restore();
  }
}

function haloText(ctx, text, x, y, color) {
  ctx.lineWidth = 3;
  ctx.strokeStyle = "rgba(10,12,16,0.85)";
  ctx.strokeText(text, x, y);
  ctx.fillStyle = color;
  ctx.fillText(text, x, y);
}

function clamp(v, lo, hi) {
  return Math.min(hi, Math.max(lo, v));
}

/** A round scale-bar length (1, 2 or 5 times a power of ten metres) near `targetPx`. */
export function scaleBar(pxPerM, targetPx = 120) {
  const raw = targetPx / pxPerM;
  const p = 10 ** Math.floor(Math.log10(raw));
  const m = [1, 2, 5, 10].map((k) => k * p).filter((x) => x <= raw).pop() || p;
  return { metres: m, px: m * pxPerM };
}
