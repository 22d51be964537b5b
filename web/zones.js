// The operator's zones on the page (docs/operator.md): drawing a keep-out zone or the
// exploration boundary on the map (click the corners; double-click or Enter closes it;
// Backspace takes the last corner back; Cancel drops it), the list with a remove button per
// zone, and the zones drawn over the map (keep-outs hatched red, the boundary dashed). The
// zones come from the mission status, so a page opened later shows them too.
//
// Esc is not used here: on this page it is always the emergency stop.

import { finite } from "./util.js";

const KEEP_OUT = "#ff4d4d";
const BOUNDARY = "#4d8dff";
const DRAFT = "#ffffff";
// Two clicks this close (CSS px) are one corner: a double-click's two clicks.
const SAME_CORNER_PX = 4;

export class ZoneEditor {
  /**
   * `map`: the MapView; `api(method, path, body)`: the page's REST call; `toast(text)`;
   * `els`: the panel's elements (list, kind, draw, cancel, hint).
   */
  constructor(map, { api, toast, els }) {
    this.map = map;
    this.api = api;
    this.toast = toast;
    this.els = els;
    this.zones = [];
    this.draft = null; // { kind, points: [[x, y], ...] } while drawing
    this.active = false; // a mission is under way (zones can be edited)
    map.overlays.push((_ctx, view) => this.draw(view));
    this.installInput();
    this.render();
  }

  /** The zones part of the mission status (`status.zones`). */
  update(status, active) {
    this.active = active === true;
    const list = status && Array.isArray(status.zones) ? status.zones : [];
    const same = JSON.stringify(list) === JSON.stringify(this.zones);
    this.zones = list.filter(
      (z) => z && Array.isArray(z.polygon) && z.polygon.every((p) => finite(p[0]) && finite(p[1])),
    );
    this.region = status && typeof status.coverage_region === "string" ? status.coverage_region : "world";
    if (!this.active && this.draft) this.cancel();
    if (!same) this.map.dirty = true;
    this.render();
  }

  installInput() {
    const canvas = this.map.canvas;
    // On the map's parent, capturing: a click that places a corner never reaches the map's
    // own pan handler.
    const pane = canvas.parentElement || canvas;
    pane.addEventListener(
      "pointerdown",
      (e) => {
        if (!this.draft || e.target !== canvas || e.button !== 0) return;
        e.stopPropagation();
        e.preventDefault();
        const r = canvas.getBoundingClientRect();
        const sx = e.clientX - r.left;
        const sy = e.clientY - r.top;
        const pts = this.draft.points;
        const last = pts[pts.length - 1];
        if (last) {
          const [lx, ly] = this.map.toScreen(last[0], last[1]);
          if (Math.hypot(lx - sx, ly - sy) < SAME_CORNER_PX) return;
        }
        pts.push(this.map.toWorld(sx, sy));
        this.map.dirty = true;
        this.render();
      },
      true,
    );
    pane.addEventListener(
      "dblclick",
      (e) => {
        if (!this.draft || e.target !== canvas) return;
        e.stopPropagation();
        e.preventDefault();
        this.close();
      },
      true,
    );
    document.addEventListener("keydown", (e) => {
      if (!this.draft) return;
      if (e.key === "Enter") {
        e.preventDefault();
        this.close();
      } else if (e.key === "Backspace") {
        e.preventDefault();
        this.draft.points.pop();
        this.map.dirty = true;
        this.render();
      }
    });
    this.els.draw.addEventListener("click", () => this.begin());
    this.els.cancel.addEventListener("click", () => this.cancel());
  }

  begin() {
    if (!this.active) {
      this.toast("Zones are drawn during a mission: start one first.");
      return;
    }
    this.draft = { kind: this.els.kind.value === "boundary" ? "boundary" : "keep_out", points: [] };
    this.map.canvas.dataset.drawing = "1";
    this.render();
  }

  cancel() {
    this.draft = null;
    delete this.map.canvas.dataset.drawing;
    this.map.dirty = true;
    this.render();
  }

  async close() {
    const draft = this.draft;
    if (!draft) return;
    if (draft.points.length < 3) {
      this.toast("A zone needs at least 3 corners.");
      return;
    }
    this.cancel();
    try {
      const body = await this.api("POST", "/api/zones", { kind: draft.kind, polygon: draft.points });
      if (body && Array.isArray(body.zones)) this.update({ zones: body.zones, coverage_region: this.region }, true);
    } catch (e) {
      this.toast(e.message);
    }
  }

  async remove(id) {
    try {
      const body = await this.api("DELETE", `/api/zones/${encodeURIComponent(id)}`);
      if (body && Array.isArray(body.zones)) this.update({ zones: body.zones, coverage_region: this.region }, true);
    } catch (e) {
      this.toast(e.message);
    }
  }

  render() {
    const { list, draw, cancel, hint, kind } = this.els;
    draw.disabled = !this.active || this.draft !== null;
    kind.disabled = this.draft !== null;
    cancel.hidden = this.draft === null;
    hint.textContent = this.draft
      ? `Click the corners (${this.draft.points.length} so far); double-click or Enter closes the zone, Backspace takes a corner back.`
      : this.region === "boundary"
        ? "Coverage is of the floor inside the boundary."
        : "";
    list.replaceChildren(
      ...this.zones.map((z) => {
        const li = document.createElement("li");
        li.className = "zone-item";
        li.dataset.zoneId = String(z.id);
        li.dataset.kind = z.kind;
        const sw = document.createElement("span");
        sw.className = `zone-sw ${z.kind === "boundary" ? "boundary" : "keep-out"}`;
        const text = document.createElement("span");
        text.textContent = `${z.kind === "boundary" ? "boundary" : "keep-out"} ${z.id} · ${z.polygon.length} corners · ${area(z.polygon).toFixed(1)} m²`;
        const rm = document.createElement("button");
        rm.type = "button";
        rm.className = "btn small";
        rm.textContent = "Remove";
        rm.disabled = !this.active;
        rm.addEventListener("click", () => this.remove(z.id));
        li.append(sw, text, rm);
        return li;
      }),
    );
  }

  /** Drawn by the map after its layers, under the robot. */
  draw(view) {
    const ctx = view.ctx;
    for (const z of this.zones) {
      const pts = z.polygon.map(([x, y]) => view.toScreen(x, y));
      if (pts.length < 3) continue;
      ctx.save();
      ctx.beginPath();
      ctx.moveTo(pts[0][0], pts[0][1]);
      for (const [x, y] of pts.slice(1)) ctx.lineTo(x, y);
      ctx.closePath();
      if (z.kind === "boundary") {
        ctx.strokeStyle = BOUNDARY;
        ctx.lineWidth = 2;
        ctx.setLineDash([8, 5]);
        ctx.stroke();
      } else {
        ctx.fillStyle = "rgba(255, 77, 77, 0.12)";
        ctx.fill();
        ctx.clip();
        hatch(ctx, pts);
        ctx.setLineDash([]);
        ctx.strokeStyle = KEEP_OUT;
        ctx.lineWidth = 2;
        ctx.beginPath();
        ctx.moveTo(pts[0][0], pts[0][1]);
        for (const [x, y] of pts.slice(1)) ctx.lineTo(x, y);
        ctx.closePath();
        ctx.stroke();
      }
      ctx.restore();
    }
    if (this.draft && this.draft.points.length) {
      const pts = this.draft.points.map(([x, y]) => view.toScreen(x, y));
      ctx.save();
      ctx.strokeStyle = this.draft.kind === "boundary" ? BOUNDARY : KEEP_OUT;
      ctx.fillStyle = DRAFT;
      ctx.lineWidth = 2;
      ctx.setLineDash([4, 3]);
      ctx.beginPath();
      ctx.moveTo(pts[0][0], pts[0][1]);
      for (const [x, y] of pts.slice(1)) ctx.lineTo(x, y);
      ctx.stroke();
      for (const [x, y] of pts) {
        ctx.beginPath();
        ctx.arc(x, y, 3.5, 0, 2 * Math.PI);
        ctx.fill();
      }
      ctx.restore();
    }
  }
}

/** Red lines at 45° over the (clipped) polygon's screen box, 8 px apart. */
function hatch(ctx, pts) {
  const xs = pts.map((p) => p[0]);
  const ys = pts.map((p) => p[1]);
  const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
  ctx.strokeStyle = KEEP_OUT;
  ctx.lineWidth = 1.2;
  ctx.beginPath();
  const span = x1 - x0 + (y1 - y0);
  for (let d = 0; d <= span && d < 20000; d += 8) {
    ctx.moveTo(x0 + d, y0);
    ctx.lineTo(x0 + d - (y1 - y0), y1);
  }
  ctx.stroke();
}

/** The polygon's area, square metres. */
function area(polygon) {
  let s = 0;
  for (let i = 0; i < polygon.length; i++) {
    const [ax, ay] = polygon[i];
    const [bx, by] = polygon[(i + 1) % polygon.length];
    s += ax * by - bx * ay;
  }
  return Math.abs(s) / 2;
}
