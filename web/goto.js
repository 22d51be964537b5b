// Send the robot somewhere and bring it home: the map's "send" and "set home" modes (click a
// point, drag for a heading), the stop, resume-exploration and return-home buttons, and home
// and the operator's goal drawn on the map. Refused goals show the server's reason. The "set
// pose" mode (rviz's 2D Pose Estimate) says where the robot stands on a known map its first
// scan did not find it on.
//
// The modes take the map's pointer events before its panning does (a capture listener on
// the canvas), so that outside them a click pans as before.

import { finite } from "./util.js";

// A drag shorter than this (CSS pixels) is a click: no heading.
const MIN_DRAG_PX = 12;
const HOME = "#4ade80";
const OPERATOR_GOAL = "#38bdf8";
const POSE = "#f472b6";
// States where a goal can be sent (the mission thread refuses the rest with the reason).
const SENDABLE = new Set(["exploring", "improving", "operator_goal", "paused", "estopped", "faulted"]);

export class OperatorPanel {
  /**
   * `api(method, path, body)` resolves to the status or rejects with the server's message;
   * `toast(text)` shows an error.
   */
  constructor({ map, api, toast, elements }) {
    this.map = map;
    this.api = api;
    this.toast = toast;
    this.el = elements;
    this.mode = null; // "goto" | "home" | "pose" | null
    this.drag = null; // { x, y, sx, sy, theta } while choosing
    this.mission = null;
    this.installButtons();
    this.installPointer();
    map.overlays.push((ctx, view) => this.draw(ctx, view));
    this.update();
  }

  installButtons() {
    const e = this.el;
    e.gotoMode.addEventListener("click", () => this.setMode(this.mode === "goto" ? null : "goto"));
    e.homeMode.addEventListener("click", () => this.setMode(this.mode === "home" ? null : "home"));
    e.poseMode.addEventListener("click", () => this.setMode(this.mode === "pose" ? null : "pose"));
    e.cancel.addEventListener("click", () => this.send("DELETE", "/api/mission/goto", undefined, "stopped"));
    e.explore.addEventListener("click", () => this.send("POST", "/api/mission/explore", undefined, "exploring again"));
    e.returnHome.addEventListener("click", () => this.send("POST", "/api/mission/home", undefined, "returning home"));
  }

  setMode(mode) {
    this.mode = mode;
    this.drag = null;
    this.map.canvas.classList.toggle("picking", mode !== null);
    this.update();
    this.map.dirty = true;
  }

  installPointer() {
    const c = this.map.canvas;
    const local = (e) => {
      const r = c.getBoundingClientRect();
      return [e.clientX - r.left, e.clientY - r.top];
    };
    c.addEventListener("pointerdown", (e) => {
      if (!this.mode || e.button !== 0) return;
      e.stopImmediatePropagation();
      const [sx, sy] = local(e);
      const [x, y] = this.map.toWorld(sx, sy);
      this.drag = { x, y, sx, sy, theta: null };
      c.setPointerCapture(e.pointerId);
      this.map.dirty = true;
    }, { capture: true });
    c.addEventListener("pointermove", (e) => {
      if (!this.mode || !this.drag) return;
      e.stopImmediatePropagation();
      const [sx, sy] = local(e);
      const d = this.drag;
      const far = Math.hypot(sx - d.sx, sy - d.sy) >= MIN_DRAG_PX;
      // Screen y grows downwards, the map's upwards.
      d.theta = far ? Math.atan2(d.sy - sy, sx - d.sx) : null;
      this.map.dirty = true;
    }, { capture: true });
    const up = (e) => {
      if (!this.mode || !this.drag) return;
      e.stopImmediatePropagation();
      if (c.hasPointerCapture(e.pointerId)) c.releasePointerCapture(e.pointerId);
      const { x, y, theta } = this.drag;
      const mode = this.mode;
      this.setMode(null);
      const body = { x, y };
      if (finite(theta)) body.theta = theta;
      const posed = { ...body, theta: finite(theta) ? theta : 0 };
      if (mode === "goto") this.send("POST", "/api/mission/goto", body, "driving there");
      else if (mode === "pose") this.send("PUT", "/api/mission/pose", posed, "pose set: the mission starts");
      else this.send("PUT", "/api/home", posed, "home set");
    };
    c.addEventListener("pointerup", up, { capture: true });
    c.addEventListener("pointercancel", () => {
      if (this.mode) this.setMode(null);
    }, { capture: true });
  }

  async send(method, path, body, done) {
    this.setStatus("…", "pending");
    try {
      const status = await this.api(method, path, body);
      this.setStatus(done, "ok");
      if (status) this.onMission(status);
    } catch (e) {
      // The server's reason, as it gave it: "the goal (3.10, 2.00) m is in a wall".
      const reason = String(e.message).replace(/^\w+ \S+: /, "");
      this.setStatus(`refused: ${reason}`, "refused");
      this.toast(`refused: ${reason}`);
    }
  }

  setStatus(text, kind) {
    const s = this.el.status;
    s.textContent = text;
    s.dataset.kind = kind;
  }

  /** The mission's status (the stream's `mission` message or a command's answer). */
  onMission(m) {
    this.mission = m && typeof m === "object" ? m : null;
    this.update();
    this.map.dirty = true;
  }

  update() {
    const m = this.mission || {};
    const state = typeof m.state === "string" ? m.state : "idle";
    const goal = m.operator_goal && typeof m.operator_goal === "object" ? m.operator_goal : null;
    const e = this.el;
    const sendable = SENDABLE.has(state);
    e.gotoMode.disabled = !sendable;
    e.homeMode.disabled = !sendable;
    e.returnHome.disabled = !sendable;
    e.gotoMode.setAttribute("aria-pressed", String(this.mode === "goto"));
    e.homeMode.setAttribute("aria-pressed", String(this.mode === "home"));
    const awaiting = m.awaiting_pose === true;
    e.poseMode.hidden = !awaiting;
    e.poseMode.disabled = !awaiting;
    e.poseMode.setAttribute("aria-pressed", String(this.mode === "pose"));
    document.body.dataset.awaitingPose = String(awaiting);
    if (awaiting && !this.mode && e.status.dataset.kind !== "pending") {
      this.setStatus("not found on the known map: Set pose, then click where the robot stands", "refused");
    }
    const own = goal && goal.kind !== "home_at_end";
    e.cancel.disabled = !(own && goal.status === "driving");
    e.explore.disabled = !own;
    document.body.dataset.operatorGoal = goal ? `${goal.kind}:${goal.status}` : "";
    if (goal && e.status.dataset.kind !== "refused" && e.status.dataset.kind !== "pending") {
      const where = `(${goal.x.toFixed(2)}, ${goal.y.toFixed(2)}) m`;
      const what = goal.kind === "point" ? "goal" : "home";
      e.status.textContent = `${what} ${where}: ${goal.status}`;
    }
    if (this.mode === "goto") this.setStatus("click the map (drag for a heading) to send the robot", "picking");
    if (this.mode === "home") this.setStatus("click the map (drag for a heading) to set home", "picking");
    if (this.mode === "pose") this.setStatus("click where the robot stands (drag for its heading)", "picking");
  }

  draw(ctx, view) {
    const m = this.mission || {};
    if (m.home && finite(m.home.x) && finite(m.home.y)) {
      marker(ctx, view, m.home.x, m.home.y, m.home.theta, HOME, "H");
    }
    const g = m.operator_goal;
    if (g && finite(g.x) && finite(g.y) && g.status === "driving") {
      marker(ctx, view, g.x, g.y, g.theta, OPERATOR_GOAL, "");
    }
    if (this.drag) {
      const [x, y] = [this.drag.x, this.drag.y];
      const colour = { home: HOME, pose: POSE }[this.mode] || OPERATOR_GOAL;
      marker(ctx, view, x, y, this.drag.theta, colour, "");
    }
  }
}

/** A diamond with an optional heading tick and a letter, at (x, y) in the map. */
function marker(ctx, view, x, y, theta, colour, letter) {
  const [sx, sy] = view.toScreen(x, y);
  ctx.save();
  ctx.strokeStyle = colour;
  ctx.fillStyle = colour;
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(sx, sy - 9);
  ctx.lineTo(sx + 9, sy);
  ctx.lineTo(sx, sy + 9);
  ctx.lineTo(sx - 9, sy);
  ctx.closePath();
  ctx.stroke();
  if (finite(theta)) {
    ctx.beginPath();
    ctx.moveTo(sx, sy);
    ctx.lineTo(sx + 22 * Math.cos(theta), sy - 22 * Math.sin(theta));
    ctx.lineWidth = 3;
    ctx.stroke();
  }
  if (letter) {
    ctx.font = "bold 11px system-ui, sans-serif";
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.fillText(letter, sx, sy + 1);
  }
  ctx.restore();
}
