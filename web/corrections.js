// The operator's corrections of the map on the page (docs/operator.md, "Correcting the
// map"): each object row's buttons (confirm, relabel, delete), and the Rooms panel: the rooms
// listed with a Rename button, and three map tools: Name (click a room), Merge (click two
// rooms that meet), Split (click two points across a room, from wall to wall). Every change
// goes through the REST API; the map, the lists and the events come back through the stream.
//
// Esc is not used here: on this page it is always the emergency stop.

import { finite } from "./util.js";

const DRAFT = "#ffffff";

/** Whether (x, y) lies in the polygon `pts` ([[x, y], ...]), even-odd rule. */
function inside(pts, x, y) {
  let hit = false;
  for (let i = 0, j = pts.length - 1; i < pts.length; j = i++) {
    const [xi, yi] = pts[i];
    const [xj, yj] = pts[j];
    if (yi > y !== yj > y && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) hit = !hit;
  }
  return hit;
}

export class Corrections {
  /**
   * `map`: the MapView; `api(method, path, body)`, `toast(text)`; `els`: the Rooms panel's
   * list, tools, hint, and the two forms (relabel an object, name a room).
   */
  constructor(map, { api, toast, els }) {
    this.map = map;
    this.api = api;
    this.toast = toast;
    this.els = els;
    this.rooms = [];
    this.active = false; // a mission exists (running, paused or ended)
    this.tool = null; // "name" | "merge" | "split"
    this.picked = []; // merge: room ids; split: points
    this.relabelId = null;
    this.renameId = null;
    map.overlays.push((_ctx, view) => this.draw(view));
    this.install();
    this.render();
  }

  setActive(active) {
    this.active = active === true;
    if (!this.active) this.setTool(null);
    this.render();
  }

  /** The stream's rooms message. */
  setRooms(msg) {
    const list = msg && Array.isArray(msg.rooms) ? msg.rooms : [];
    this.rooms = list.filter((r) => r && Number.isInteger(r.id) && Array.isArray(r.outline_m));
    this.render();
  }

  roomAt(x, y) {
    const r = this.rooms.find((room) => inside(room.outline_m, x, y));
    return r ? r.id : null;
  }

  /** The room a split line crosses most: its samples' most frequent room. */
  roomAlong([a, b]) {
    const counts = new Map();
    for (let k = 0; k <= 40; k++) {
      const t = k / 40;
      const id = this.roomAt(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]));
      if (id !== null) counts.set(id, (counts.get(id) || 0) + 1);
    }
    let best = null;
    for (const [id, n] of counts) if (best === null || n > counts.get(best)) best = id;
    return best;
  }

  install() {
    const canvas = this.map.canvas;
    const pane = canvas.parentElement || canvas;
    // Capturing on the map's parent, as the zone editor: a tool's click never pans.
    pane.addEventListener(
      "pointerdown",
      (e) => {
        if (!this.tool || e.target !== canvas || e.button !== 0) return;
        e.stopPropagation();
        e.preventDefault();
        const r = canvas.getBoundingClientRect();
        const p = this.map.toWorld(e.clientX - r.left, e.clientY - r.top);
        this.click(p);
      },
      true,
    );
    const { tools, relabel, rename } = this.els;
    tools.name.addEventListener("click", () => this.setTool("name"));
    tools.merge.addEventListener("click", () => this.setTool("merge"));
    tools.split.addEventListener("click", () => this.setTool("split"));
    tools.cancel.addEventListener("click", () => this.setTool(null));
    relabel.form.addEventListener("submit", (e) => {
      e.preventDefault();
      this.submitRelabel();
    });
    relabel.cancel.addEventListener("click", () => this.closeRelabel());
    rename.form.addEventListener("submit", (e) => {
      e.preventDefault();
      this.submitRename();
    });
    rename.cancel.addEventListener("click", () => this.closeRename());
  }

  setTool(tool) {
    this.tool = tool;
    this.picked = [];
    if (tool) this.map.canvas.dataset.drawing = "1";
    else delete this.map.canvas.dataset.drawing;
    this.map.dirty = true;
    this.render();
  }

  async click([x, y]) {
    if (this.tool === "name") {
      const id = this.roomAt(x, y);
      if (id === null) return this.toast("No room there: click inside a room.");
      this.setTool(null);
      this.openRename(id);
    } else if (this.tool === "merge") {
      const id = this.roomAt(x, y);
      if (id === null) return this.toast("No room there: click inside a room.");
      if (this.picked.includes(id)) return;
      this.picked.push(id);
      this.map.dirty = true;
      this.render();
      if (this.picked.length === 2) {
        const [a, b] = this.picked;
        this.setTool(null);
        await this.send("POST", "/api/rooms/merge", { a, b });
      }
    } else if (this.tool === "split") {
      this.picked.push([x, y]);
      this.map.dirty = true;
      this.render();
      if (this.picked.length === 2) {
        const line = this.picked;
        const id = this.roomAlong(line);
        this.setTool(null);
        if (id === null) return this.toast("The line crosses no room.");
        await this.send("POST", `/api/rooms/${id}/split`, { from: line[0], to: line[1] });
      }
    }
  }

  async send(method, path, body) {
    try {
      return await this.api(method, path, body);
    } catch (e) {
      this.toast(e.message);
      return null;
    }
  }

  // ---- objects -----------------------------------------------------------------------

  /** The buttons of one object row (`o`: the stream's object). */
  objectActions(o) {
    const span = document.createElement("span");
    span.className = "obj-actions";
    const button = (action, text, title, run) => {
      const b = document.createElement("button");
      b.type = "button";
      b.className = "btn tiny";
      b.dataset.action = action;
      b.textContent = text;
      b.title = title;
      b.setAttribute("aria-label", title);
      b.disabled = !this.active;
      b.addEventListener("click", (e) => {
        e.stopPropagation(); // not a pick of the row
        run();
      });
      span.append(b);
    };
    button("confirm", o.confirmed ? "\u2713" : "\u2714", o.confirmed ? "confirmed by the operator" : "confirm: it is there", () =>
      this.send("POST", `/api/objects/${o.id}/confirm`),
    );
    button("relabel", "\u270e", "relabel", () => this.openRelabel(o));
    button("delete", "\u2715", "delete: a false object", () => this.send("DELETE", `/api/objects/${o.id}`));
    return span;
  }

  openRelabel(o) {
    const { form, input, what } = this.els.relabel;
    this.relabelId = o.id;
    what.textContent = `object ${o.id} (${typeof o.label === "string" ? o.label : "?"})`;
    input.value = typeof o.label === "string" ? o.label : "";
    form.hidden = false;
    input.focus();
    input.select();
  }

  closeRelabel() {
    this.relabelId = null;
    this.els.relabel.form.hidden = true;
  }

  async submitRelabel() {
    const id = this.relabelId;
    const label = this.els.relabel.input.value;
    if (id === null) return;
    if (await this.send("PUT", `/api/objects/${id}/label`, { label })) this.closeRelabel();
  }

  // ---- rooms ---------------------------------------------------------------------------

  openRename(id) {
    const room = this.rooms.find((r) => r.id === id);
    const { form, input, what } = this.els.rename;
    this.renameId = id;
    what.textContent = `room ${id}`;
    input.value = room && typeof room.name === "string" ? room.name : "";
    form.hidden = false;
    input.focus();
    input.select();
  }

  closeRename() {
    this.renameId = null;
    this.els.rename.form.hidden = true;
  }

  async submitRename() {
    const id = this.renameId;
    if (id === null) return;
    const name = this.els.rename.input.value;
    if (await this.send("PUT", `/api/rooms/${id}/name`, { name })) this.closeRename();
  }

  render() {
    const { list, tools, hint } = this.els;
    for (const b of [tools.name, tools.merge, tools.split]) b.disabled = !this.active || this.tool !== null;
    tools.cancel.hidden = this.tool === null;
    hint.textContent =
      this.tool === "name"
        ? "Click the room to name."
        : this.tool === "merge"
          ? `Click two rooms that meet (${this.picked.length} of 2).`
          : this.tool === "split"
            ? `Click two points across the room, from wall to wall (${this.picked.length} of 2).`
            : "";
    list.replaceChildren(
      ...this.rooms.map((r) => {
        const li = document.createElement("li");
        li.className = "room-item";
        li.dataset.roomId = String(r.id);
        const text = document.createElement("span");
        const kind = typeof r.kind === "string" ? r.kind : "room";
        const name = typeof r.name === "string" && r.name ? r.name : `${kind} ${r.id}`;
        text.className = "room-name";
        text.textContent = name;
        const area = document.createElement("span");
        area.className = "num";
        area.textContent = finite(r.area_m2) ? `${r.area_m2.toFixed(1)} m²` : "";
        const rn = document.createElement("button");
        rn.type = "button";
        rn.className = "btn tiny";
        rn.dataset.action = "rename";
        rn.textContent = "Rename";
        rn.disabled = !this.active;
        rn.addEventListener("click", () => this.openRename(r.id));
        li.append(text, area, rn);
        return li;
      }),
    );
  }

  /** Drawn by the map after its layers: the rooms picked for a merge, a split's line. */
  draw(view) {
    if (!this.tool || !this.picked.length) return;
    const ctx = view.ctx;
    ctx.save();
    if (this.tool === "merge") {
      for (const id of this.picked) {
        const room = this.rooms.find((r) => r.id === id);
        if (!room || room.outline_m.length < 3) continue;
        ctx.beginPath();
        room.outline_m.forEach(([x, y], i) => {
          const [sx, sy] = view.toScreen(x, y);
          if (i === 0) ctx.moveTo(sx, sy);
          else ctx.lineTo(sx, sy);
        });
        ctx.closePath();
        ctx.strokeStyle = DRAFT;
        ctx.lineWidth = 3;
        ctx.stroke();
      }
    } else if (this.tool === "split") {
      const [sx, sy] = view.toScreen(this.picked[0][0], this.picked[0][1]);
      ctx.fillStyle = DRAFT;
      ctx.beginPath();
      ctx.arc(sx, sy, 4, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.restore();
  }
}
