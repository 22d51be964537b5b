// The parameters panel: the engine's tunable parameters (coverage goal, sweep policy, speed
// limits, perception band), described by the server (`config.parameters` in the stream's
// hello: name, title, unit, range, explanation), shown with the mission's values, and sent
// with PATCH /api/parameters when the operator changes one. They take effect at the next
// decision; the server refuses a value out of range with the reason, and the field goes back
// to the value in force.

import { finite } from "./util.js";

// After an edit, the field keeps the operator's value this long before a status may
// overwrite it (a status in flight still carries the old value).
const USER_HOLD_MS = 1500;

export class ParametersPanel {
  constructor({ api, toast, list }) {
    this.api = api;
    this.toast = toast;
    this.list = list;
    this.infos = [];
    this.inputs = new Map(); // name -> input or select
    this.heldUntil = 0;
    this.active = false;
  }

  /** The server's descriptions (from the hello's config). */
  setInfos(infos) {
    this.infos = Array.isArray(infos) ? infos.filter((p) => p && typeof p.name === "string") : [];
    this.inputs.clear();
    this.list.replaceChildren();
    for (const p of this.infos) this.list.append(this.row(p));
    this.setActive(this.active);
  }

  row(p) {
    const li = document.createElement("li");
    li.className = "param";
    li.dataset.param = p.name;
    const label = document.createElement("label");
    const title = document.createElement("span");
    title.className = "param-title";
    title.textContent = typeof p.title === "string" ? p.title : p.name;
    let input;
    if (p.kind === "choice") {
      input = document.createElement("select");
      for (const c of Array.isArray(p.choices) ? p.choices : []) {
        const o = document.createElement("option");
        o.value = String(c);
        o.textContent = String(c);
        input.append(o);
      }
    } else {
      input = document.createElement("input");
      input.type = "number";
      if (finite(p.min)) input.min = String(p.min);
      if (finite(p.max)) input.max = String(p.max);
      if (finite(p.step)) input.step = String(p.step);
    }
    input.name = p.name;
    input.addEventListener("change", () => this.changed(p, input));
    const unit = document.createElement("span");
    unit.className = "param-unit muted small";
    unit.textContent = typeof p.unit === "string" ? p.unit : "";
    label.append(title, input, unit);
    const help = document.createElement("div");
    help.className = "param-help muted small";
    const range = p.kind === "number" && finite(p.min) && finite(p.max) ? ` (${p.min}–${p.max})` : "";
    help.textContent = `${typeof p.explanation === "string" ? p.explanation : ""}${range}`;
    label.title = help.textContent;
    li.append(label, help);
    this.inputs.set(p.name, input);
    return li;
  }

  changed(p, input) {
    let value;
    if (p.kind === "choice") {
      value = input.value;
    } else {
      value = Number(input.value);
      if (input.value === "" || !Number.isFinite(value)) {
        this.toast(`${p.title || p.name}: not a number`);
        return;
      }
    }
    this.heldUntil = Date.now() + USER_HOLD_MS;
    this.api("PATCH", "/api/parameters", { [p.name]: value }).then(
      (status) => this.onMission(status, true),
      (e) => {
        this.heldUntil = 0;
        this.toast(e.message);
        if (this.lastValues) this.show(this.lastValues);
      },
    );
  }

  setActive(active) {
    this.active = active;
    for (const input of this.inputs.values()) input.disabled = !active;
  }

  /** A status: the values in force, and whether a mission runs to take changes. */
  onMission(m, fromEdit = false) {
    if (!m || typeof m !== "object") return;
    const values = m.parameters && typeof m.parameters === "object" ? m.parameters : null;
    if (values) this.lastValues = values;
    if (values && (fromEdit || Date.now() > this.heldUntil)) this.show(values);
  }

  show(values) {
    for (const [name, input] of this.inputs) {
      const v = values[name];
      if (document.activeElement === input) continue;
      if (typeof v === "string") input.value = v;
      else if (finite(v)) input.value = String(Math.round(v * 1000) / 1000);
    }
  }
}
