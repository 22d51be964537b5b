// The coverage chart: laser and camera coverage (0-100 %) against distance travelled.
// Small on purpose: two polylines, axes with round ticks, HiDPI-aware.

import { finite } from "./util.js";

export const LASER = "#ff9f43";
export const CAMERA = "#54a0ff";
const MAX_POINTS = 4000;

export class CoverageChart {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.samples = [];
    this.dirty = true;
    new ResizeObserver(() => {
      this.dirty = true;
      this.schedule();
    }).observe(canvas);
  }

  reset(series) {
    this.samples = [];
    for (const s of Array.isArray(series) ? series : []) this.push(s);
    this.schedule();
  }

  add(sample) {
    this.push(sample);
    this.schedule();
  }

  push(s) {
    if (!s || !finite(s.distance_m)) return;
    const p = {
      t: finite(s.t) ? s.t : NaN,
      d: s.distance_m,
      laser: finite(s.laser_coverage) ? s.laser_coverage : null,
      camera: finite(s.camera_coverage) ? s.camera_coverage : null,
    };
    const last = this.samples[this.samples.length - 1];
    // Every mission message carries the latest sample; the same one twice is one point.
    if (last && (p.t === last.t || p.d < last.d)) {
      if (p.t === last.t) this.samples[this.samples.length - 1] = p;
      return;
    }
    this.samples.push(p);
    // The server sends figures several times a second: bound the series for long missions
    // by thinning it to every other point (the newest always kept).
    if (this.samples.length > MAX_POINTS) {
      this.samples = this.samples.filter((_, i, all) => i % 2 === 0 || i === all.length - 1);
    }
  }

  schedule() {
    if (this.pending) return;
    this.pending = true;
    requestAnimationFrame(() => {
      this.pending = false;
      try {
        this.render();
      } catch (e) {
        console.error("chart render failed", e);
      }
    });
  }

  render() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth || 1;
    const h = c.clientHeight || 1;
    if (c.width !== Math.round(w * dpr) || c.height !== Math.round(h * dpr)) {
      c.width = Math.round(w * dpr);
      c.height = Math.round(h * dpr);
    }
    const ctx = this.ctx;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    const pad = { l: 34, r: 8, t: 6, b: 20 };
    const pw = Math.max(1, w - pad.l - pad.r);
    const ph = Math.max(1, h - pad.t - pad.b);
    // Samples come in order of distance, so the last is the farthest.
    const last = this.samples[this.samples.length - 1];
    const far = Math.max(1, last ? last.d : 0);
    const step = niceStep(far / 4);
    const maxD = step * Math.ceil(far / step - 1e-9);
    const X = (d) => pad.l + (d / maxD) * pw;
    const Y = (v) => pad.t + (1 - v) * ph;

    ctx.font = "10px system-ui, -apple-system, 'Segoe UI', Roboto, sans-serif";
    ctx.fillStyle = "#8a93a3";
    ctx.strokeStyle = "#2a303b";
    ctx.lineWidth = 1;
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    for (const v of [0, 0.25, 0.5, 0.75, 1]) {
      const y = Math.round(Y(v)) + 0.5;
      ctx.beginPath();
      ctx.moveTo(pad.l, y);
      ctx.lineTo(pad.l + pw, y);
      ctx.stroke();
      ctx.fillText(`${v * 100}%`, pad.l - 4, y);
    }
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    const ticks = Math.round(maxD / step);
    for (let k = 0; k <= ticks; k++) {
      const d = k * step;
      // The last label ends at the plot's edge rather than spilling past it.
      ctx.textAlign = k === ticks ? "right" : k === 0 ? "left" : "center";
      ctx.fillText(k === ticks ? `${fmtTick(d)} m` : fmtTick(d), X(d) + (k === ticks ? 4 : 0), pad.t + ph + 5);
    }

    this.line(ctx, X, Y, "laser", LASER);
    this.line(ctx, X, Y, "camera", CAMERA);
    if (!this.samples.length) {
      ctx.textAlign = "center";
      ctx.textBaseline = "middle";
      ctx.fillStyle = "#5d6573";
      ctx.fillText("no samples yet", pad.l + pw / 2, pad.t + ph / 2);
    }
  }

  line(ctx, X, Y, key, color) {
    ctx.beginPath();
    let started = false;
    for (const s of this.samples) {
      if (s[key] === null) {
        started = false; // a gap (no ground truth) breaks the line
        continue;
      }
      const x = X(s.d);
      const y = Y(Math.min(1, Math.max(0, s[key])));
      if (started) ctx.lineTo(x, y);
      else ctx.moveTo(x, y);
      started = true;
    }
    ctx.strokeStyle = color;
    ctx.lineWidth = 1.8;
    ctx.lineJoin = "round";
    ctx.stroke();
  }
}

/** The smallest of 1, 2, 2.5, 5 times a power of ten that is at least `v`. */
function niceStep(v) {
  const p = 10 ** Math.floor(Math.log10(v));
  for (const k of [1, 2, 2.5, 5, 10]) if (k * p >= v - 1e-12) return k * p;
  return 10 * p;
}

function fmtTick(d) {
  return String(Number(d.toFixed(2)));
}
